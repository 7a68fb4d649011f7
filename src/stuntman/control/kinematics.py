"""Rotation matrices and the leg kinematics of the 3D skeleton, read from its sensors (no controller).

``rx``, ``ry``, ``rz``: rotations about the world axes (radians). ``Legs3D``: pelvis orientation from the
torso and waist angles, hip positions, analytic leg inverse kinematics and the ankle angles that level a
sole; used by ``protective-step`` and by ``prone-to-standing``'s hop.
"""

from __future__ import annotations

import math

import numpy as np

from stuntman.characters import anthropometry as anth


def rx(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def ry(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rz(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


class Legs3D:
    """Leg kinematics of one skeleton3d from its sensors (not a controller): pelvis orientation from the
    torso and waist angles, hip joints, analytic inverse kinematics (hip flexion, abduction, knee) and the
    ankle angles that level a sole. ``reach_frac``: the inverse kinematics asks for at most this fraction of
    the full leg length."""

    def __init__(self, info, reach_frac: float):
        self.reach_frac = reach_frac
        sh = info.height_m / anth.REFERENCE_HEIGHT_M
        self.lt = anth.SEGMENTS["thigh"].length_m * sh
        self.ls = anth.SEGMENTS["shank"].length_m * sh
        self.hip_w = anth.HIP_HALF_WIDTH_FRAC * info.height_m
        self.ankle_h = float(info.foot_sole_z)
        self.heel, self.toe = float(info.foot_heel_x), float(info.foot_toe_x)
        idx = {n: i for i, n in enumerate(info.hinges)}
        self.idx = idx
        self.waist = [idx["waist_flexion"], idx["waist_lateral"], idx["waist_rotation"]]
        self.j = {k: {n: idx[f"{n}_{k}"] for n in ("hip_flexion", "hip_abduction", "hip_rotation",
                                                    "knee_flexion", "ankle_dorsiflexion", "ankle_inversion")}
                  for k in "lr"}
        self.lo, self.hi = info.range_rad[:, 0], info.range_rad[:, 1]

    def pelvis_R(self, s) -> np.ndarray:
        up, fwd = np.asarray(s.trunk_up, float), np.asarray(s.trunk_fwd, float)
        Rt = np.column_stack([fwd, np.cross(up, fwd), up])
        q = s.q
        Rw = ry(float(q[self.waist[0]])) @ rx(-float(q[self.waist[1]])) @ rz(float(q[self.waist[2]]))
        return Rt @ Rw.T

    def hip(self, root, R, side) -> np.ndarray:
        sg = 1.0 if side == "l" else -1.0
        return np.asarray(root, float) + R @ np.array([0.0, sg * self.hip_w, 0.0])

    def ik(self, side, rel) -> tuple[float, float, float]:
        """(hip flexion, hip abduction, knee flexion) for an ankle at ``rel`` from the hip, pelvis frame."""
        dx, dy, dz = float(rel[0]), float(rel[1]), float(rel[2])
        if side == "r":
            dy = -dy
        lt, ls = self.lt, self.ls
        d = math.sqrt(dx * dx + dy * dy + dz * dz)
        dmax = self.reach_frac * (lt + ls)
        if d > dmax:
            dx, dy, dz, d = dx * dmax / d, dy * dmax / d, dz * dmax / d, dmax
        d = max(d, abs(lt - ls) + 0.05)
        cos_k = (d * d - lt * lt - ls * ls) / (2 * lt * ls)
        knee = math.acos(max(-1.0, min(1.0, cos_k)))
        vx, vz = -ls * math.sin(knee), -lt - ls * math.cos(knee)
        abd = math.asin(max(-1.0, min(1.0, dy / -vz)))
        zc = vz * math.cos(abd)
        flex = math.atan2(dx, -dz) - math.atan2(vx, -zc)
        return flex, abd, knee

    def level_ankle(self, side, R, flex, abd, knee) -> tuple[float, float]:
        """(dorsiflexion, inversion) that put the sole level for a pelvis at R and these leg angles."""
        ab = rx(abd) if side == "l" else rx(-abd)
        S = R @ ry(-flex) @ ab @ ry(knee)
        u = S[2]  # S^T e_z
        dorsi = math.atan2(-float(u[0]), float(u[2]))
        inv = math.asin(max(-1.0, min(1.0, float(u[1]))))
        return dorsi, (inv if side == "l" else -inv)

    def set_leg(self, t, side, R, hip_world, ankle_world, level=True, knee_min=0.0, keep_height=False) -> None:
        """Targets of one leg for its ankle at ``ankle_world`` (hip at ``hip_world``, pelvis at R). With
        ``keep_height`` an out-of-reach target is pulled in horizontally (the foot still reaches the
        floor, nearer), otherwise along the line to the hip."""
        d = np.asarray(ankle_world, float) - hip_world
        if keep_height:
            dmax = self.reach_frac * (self.lt + self.ls)
            horiz = math.hypot(float(d[0]), float(d[1]))
            if horiz > 1e-9 and horiz * horiz + float(d[2]) ** 2 > dmax * dmax:
                k = math.sqrt(max(0.0, dmax * dmax - float(d[2]) ** 2)) / horiz
                d = np.array([d[0] * k, d[1] * k, d[2]])
        rel = R.T @ d
        flex, abd, knee = self.ik(side, rel)
        knee = max(knee, knee_min)
        j = self.j[side]
        t[j["hip_flexion"]] = flex
        t[j["hip_abduction"]] = abd
        t[j["hip_rotation"]] = 0.0
        t[j["knee_flexion"]] = knee
        if level:
            dorsi, inv = self.level_ankle(side, R, flex, abd, knee)
            t[j["ankle_dorsiflexion"]] = dorsi
            t[j["ankle_inversion"]] = inv
