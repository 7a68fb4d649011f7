"""``protective-step`` [StandToStep, 3D]: one protective step toward the capture point, then balance.

Description
    A push too large for the ankle strategy of ``balance`` sends the capture point (COM + velocity /
    omega0) out of the support polygon. This controller takes one step so that the new, wider support
    contains it, stops the body over that support with the ankles and hands it back to ``balance`` in
    the step stance (balance's posture test checks only hip, knee and waist flexion, and it holds a
    staggered or wide stance). A closed-loop, state-triggered FSM in the heading frame (x forward, y
    left); time only shapes the swing path and bounds the whole (``time_budget_s``):

    SWING: the stepping leg is the one on the side to which the capture point lies (a sideways fall
    steps with the leg on that side; a forward or backward fall with the leg on the side it leans to,
    the left one on a tie). Its ankle follows a lift-and-reach path to a
    target re-planned every tick from the current capture point (``STEP_GAIN`` x its offset from the
    stance ankle plus ``STEP_BEYOND_M`` in the fall direction; at least ``MIN_STEP_SAGITTAL_M`` along
    the heading, at least the hip width sideways, clamped to ``MAX_STEP_*``), by an analytic leg
    inverse kinematics from the sensed pelvis pose; late in the swing an out-of-reach target is pulled
    in horizontally, so the foot still reaches the floor. The stance leg keeps the pelvis level (its
    targets are the inverse kinematics for an upright pelvis, plus a hip-abductor feed-forward against
    the pelvis drop; a stance foot already tipped off the floor is pressed back onto it, sole level),
    the waist keeps the trunk vertical, and the stance ankle puts the centre of
    pressure (COP) under the COM with feedback, clamped ``SWING_COP_MARGIN_M`` inside the foot (no
    push-off). Touch-down is the swing foot's ground contact after lift-off, once the foot is within
    ``TOUCHDOWN_NEAR_M`` of its target past ``TOUCHDOWN_MIN_U`` of the path (an earlier contact is a
    scuff and the swing goes on).
    CATCH: both feet down: the ``balance`` law itself (stiff ``stand`` servos, COP control of the
    centre of mass over the new support polygon with both ankles, lateral hip strategy) until
    ``balance``'s pre-conditions hold.

Pre-conditions
    ``C_b``: the capture point is outside the support polygon, or will be within ``LOOKAHEAD_S`` (the
    supervisor's poll interval) at its current rate com_vel + com_acc / omega0, but less than
    ``REACH_M`` beyond it. ``R(q)``: trunk within ``PRE_TILT_DEG`` of vertical. ``C_e``: both feet on
    the ground, or one on it and the other less than ``LIFTED_TOL_M`` above its standing height (a
    sideways push tips the body onto one foot's outer edge, and balance fails on its COM test, before
    the next poll), nothing else touching. (Weight 16, one above balance: the supervisor polls a
    holding balance every 0.1 s and the step must take over before balance declares failure.)

Post-conditions
    Exactly ``balance``'s pre-conditions (Appendix A): |COM acc| < 0.1 m/s^2, |COM vel| < 0.3 m/s, COM
    inside the support polygon, mean |q - q_stand| of hips, knees and waist flexion < 0.1 rad, trunk
    within 20 deg of vertical, both feet on the ground and nothing else touching. ``balance`` then takes
    over (this controller is a transition, ``sustaining = False``).

Expected performance (failure test)
    Fails if anything but the feet touches the ground, the trunk tilts beyond ``FAIL_TILT_DEG``, the
    pelvis drops below ``FAIL_PELVIS_FRAC`` of its standing height, while a foot is down the capture
    point runs more than ``FAIL_REACH_M`` beyond the support (no step reaches it), after touch-down the
    capture point leaves the two-foot support by more than ``CAPTURE_TOLERANCE_M`` (one step was not
    enough), or ``time_budget_s`` passes.

Parameters
    Foot placement ``STEP_GAIN``, ``STEP_BEYOND_M``, ``MIN_STEP_SAGITTAL_M``, ``MAX_STEP_FWD_M``,
    ``MAX_STEP_BACK_M``, ``MAX_STEP_SIDE_M``; swing ``SWING_TIME_S``, ``LIFT_M``,
    ``SWING_KNEE_DEG``, ``PRESS_M``, ``LOWER_SPEED_M_S``, ``TOUCHDOWN_*``, ``STANCE_DROP_M``, ``LIFTED_TOL_M``,
    ``STANCE_ABD_FF``; stance ankle ``COP_KX``, ``COP_KV``, ``COP_LAT_*``, ``SWING_COP_MARGIN_M``;
    gain tables ``GAINS`` and ``SWING_GAINS`` (the swinging leg only). The swing and placement values
    were found by random search (``benchmarks/step3d_search.py``: 120 candidates scored by the chain
    balance -> protective-step -> balance over 7 pushes x 2 seeds).

Source
    Paper section 6.1 ("shifting its weight, taking a step"), Table 1 (StandToStep), section 6.3 and
    Appendix A (balance's pre-conditions as post-condition); foot placement at the capture point after
    Pratt et al. 2006; the lean-and-release test after Thelen et al. 1997.
"""

from __future__ import annotations

import math

import numpy as np

from stuntman.characters import anthropometry as anth
from stuntman.control import conditions as C
from stuntman.control.conditions import Condition
from stuntman.control.controller import Command, Controller, GainRow, StartSpec, gain_vectors, torque_target
from stuntman.controllers import balance as B
from stuntman.sim.constants import GRAVITY
from stuntman.sim.geometry import signed_distance


# --- gains (per N m of strength) ------------------------------------------------------------------------
GAINS = (GainRow("*", 4.0, 0.15), GainRow("ankle_dorsiflexion", 2.0, 0.10),
         GainRow("ankle_inversion", 2.0, 0.10), GainRow("shoulder_flexion", 1.0, 0.08),
         GainRow("shoulder_abduction", 1.0, 0.08), GainRow("elbow_flexion", 1.0, 0.08))
SWING_GAINS = GAINS + (GainRow("hip_flexion", 6.0, 0.2), GainRow("hip_abduction", 6.0, 0.2),
                       GainRow("knee_flexion", 6.0, 0.2))  # applied to the swinging leg only

# --- poses (degrees) ------------------------------------------------------------------------------------
STAND_DEG = {"ankle_dorsiflexion": 5.0, "knee_flexion": 5.0, "hip_flexion": 0.0,
             "shoulder_abduction": 11.0, "elbow_flexion": 12.0}
NOMINAL_LEAN_DEG = 12.0  # nominal start: the whole body leans forward this much over flat feet
MAX_LEAN_DEG = 15.0  # the ankle's dorsiflexion range (20 deg) minus the stand pose's 5 deg


def lean_pose_deg(lean_deg: float) -> dict[str, float]:
    """The stand pose with the ankles dorsiflexed by ``lean_deg``: with ``pitch_deg=lean_deg`` and the
    "stand" placement the body leans forward by that angle over flat feet (up to ``MAX_LEAN_DEG``)."""
    if not 0.0 <= lean_deg <= MAX_LEAN_DEG:
        raise ValueError(f"lean {lean_deg} deg outside [0, {MAX_LEAN_DEG}] (the ankle's range)")
    out = dict(STAND_DEG)
    out["ankle_dorsiflexion"] = STAND_DEG["ankle_dorsiflexion"] + lean_deg
    return out


# --- foot placement ---------------------------------------------------------------------------------------
STEP_GAIN = 1.65  # step (ankle to ankle) per m of capture point offset from the stance ankle (m/m)
STEP_BEYOND_M = 0.0294  # plus this, in the fall direction (m)
FOOT_CENTRE_M = 0.06  # the foot's centre of pressure at rest lies this far ahead of the ankle (m)
MAX_STEP_FWD_M = 0.60  # ankle-to-ankle limits of the step in the heading frame (m)
MAX_STEP_BACK_M = 0.45
MAX_STEP_SIDE_M = 0.55  # lateral ankle distance, at most (m)
MIN_STEP_SAGITTAL_M = 0.152  # a forward / back step moves the foot at least this far (m)

# --- swing ------------------------------------------------------------------------------------------------
SWING_TIME_S = 0.203  # lift-off to target (s)
LIFT_M = 0.0518  # clearance at mid-swing (m)
SWING_KNEE_DEG = 32.8  # at least this knee bend at mid-swing (deg)
PRESS_M = 0.0399  # after the path the ankle target sinks this far below the floor until contact (m)
LOWER_SPEED_M_S = 1.0  # at this speed (m/s)
TOUCHDOWN_MIN_U = 0.5  # contact counts as touch-down after this fraction of the path, with the foot
TOUCHDOWN_NEAR_M = 0.15  # within this of its target (else at the end of the path; earlier: a scuff) (m)
STANCE_DROP_M = 0.00563  # the stance knee lowers the pelvis this much during the swing (m)
REACH_FRAC = 0.9995  # inverse kinematics asks for at most this fraction of the full leg length
STANCE_ABD_FF = 0.655  # stance hip abduction feed-forward (units of body weight x hip half width)
TRUNK_GAIN = 1.0  # waist target correction per rad of trunk tilt (rad/rad)

# --- stance ankle during the swing (the law of balance, on one foot) ----------------------------------------
REF_AHEAD_M = 0.04  # COM reference ahead of the stance ankle (m)
COP_KX = 1.5  # COP offset per m of COM offset from the reference (m/m)
COP_KV = 0.35  # per m/s of COM velocity (s)
SWING_COP_MARGIN_M = 0.0342  # the stance foot's COP stays this far inside heel and toe (no push-off)
COP_LAT_KY = 1.5
COP_LAT_KV = 0.35
COP_LAT_MAX_M = 0.015  # lateral COP within this of the ankle (the contact spheres sit at 0.028 m)

# --- conditions -------------------------------------------------------------------------------------------
LOOKAHEAD_S = 0.1  # predicted capture point: the supervisor's poll interval (s)
LIFTED_TOL_M = 0.05  # pre: a foot lifted less than this counts as down (m)
REACH_M = 0.6  # pre: the capture point at most this far beyond the support (m)
PRE_TILT_DEG = 30.0
FAIL_TILT_DEG = 40.0
FAIL_PELVIS_FRAC = 0.7
FAIL_REACH_M = 0.8  # (m)
CAPTURE_TOLERANCE_M = 0.0849  # after touch-down (m)


def _rx(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _ry(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rz(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _omega(s) -> float:
    return math.sqrt(GRAVITY / max(float(s.com[2]), 0.05))


def _capture_point(s) -> tuple[float, float]:
    w = _omega(s)
    return float(s.com[0]) + float(s.com_vel[0]) / w, float(s.com[1]) + float(s.com_vel[1]) / w


def _predicted_capture_margin(s) -> float:
    """Signed distance to the support of the capture point LOOKAHEAD_S ahead (rate com_vel + com_acc /
    omega0)."""
    w = _omega(s)
    cx, cy = _capture_point(s)
    cx += LOOKAHEAD_S * (float(s.com_vel[0]) + float(s.com_acc[0]) / w)
    cy += LOOKAHEAD_S * (float(s.com_vel[1]) + float(s.com_acc[1]) / w)
    return signed_distance(s.support, (cx, cy)) if s.support else -math.inf


def _needs_step(s) -> bool:
    return min(s.capture_margin, _predicted_capture_margin(s)) < 0.0


class _Legs3D:
    """Leg kinematics of one skeleton3d from its sensors (not a controller): pelvis orientation from the
    torso and waist angles, hip joints, analytic inverse kinematics (hip flexion, abduction, knee) and the
    ankle angles that level a sole."""

    def __init__(self, info):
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
        Rw = _ry(float(q[self.waist[0]])) @ _rx(-float(q[self.waist[1]])) @ _rz(float(q[self.waist[2]]))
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
        dmax = REACH_FRAC * (lt + ls)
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
        ab = _rx(abd) if side == "l" else _rx(-abd)
        S = R @ _ry(-flex) @ ab @ _ry(knee)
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
            dmax = REACH_FRAC * (self.lt + self.ls)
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


def _feet_down_or_just_lifted(s) -> bool:
    """Both feet on the ground, or one of them and the other less than LIFTED_TOL_M above its standing
    height (a sideways push tips the body onto one foot's edge before the supervisor's next poll)."""
    if s.feet_on_ground:
        return True
    fc = s.foot_contact
    if not (fc["l"] or fc["r"]):
        return False
    up = "r" if fc["l"] else "l"
    return float(s.ankle_pos[up][2]) - float(s.info.foot_sole_z) < LIFTED_TOL_M


feet_down_or_just_lifted = Condition(f"both_feet_down(or_one_lifted<{LIFTED_TOL_M:g}m)", "C_e",
                                     lambda s, g: _feet_down_or_just_lifted(s))
needs_step = Condition(f"capture_point_leaving_support(now or within {LOOKAHEAD_S:g}s)", "C_b",
                       lambda s, g: _needs_step(s))
within_reach = C.capture_point_in_support(-REACH_M)


NOMINAL_START_VELOCITY_MPS = (-0.25, 0.0)  # nominal start: moving backward (m/s, heading frame)


class ProtectiveStep(Controller):
    __doc__ = __doc__
    name = "protective-step"
    # one above balance (15): the supervisor polls a holding balance every 0.1 s, and the step must take
    # over while the capture point is leaving the support, before balance declares failure (a failed
    # balance is not eligible again until its pre-conditions lapse at a poll: the chain would end in
    # default)
    weight = 16
    characters = ("skeleton3d",)
    sustaining = False
    time_budget_s = 5.0
    eval_horizon_s = 5.0

    pre = (needs_step & within_reach & C.trunk_tilt_below(PRE_TILT_DEG) & feet_down_or_just_lifted
           & C.only_feet_touch())
    post = B.Balance.pre

    @classmethod
    def nominal_start(cls, kind: str) -> StartSpec:
        """Standing, just pushed: the whole body moving at NOMINAL_START_VELOCITY_MPS (heading frame), so the
        capture point is outside the support and a step is needed. (The lean-and-release start,
        ``lean_start``, is the harder test reported separately.)"""
        from stuntman.sim.world import CharacterConfig
        return StartSpec(CharacterConfig(kind=kind, name="c0", velocity=NOMINAL_START_VELOCITY_MPS))

    @classmethod
    def lean_start(cls, kind: str) -> StartSpec:
        """Lean-and-release: standing tilted forward by NOMINAL_LEAN_DEG over flat feet, held there by
        the PD servos during the perturbation process, then released to this controller."""
        from stuntman.sim.world import CharacterConfig
        return StartSpec(CharacterConfig(kind=kind, name="c0", pose=lean_pose_deg(NOMINAL_LEAN_DEG),
                                         pitch_deg=NOMINAL_LEAN_DEG))

    @classmethod
    def start_variants(cls, kind: str) -> dict:
        return {"lean": cls.lean_start(kind)}

    def __init__(self, info):
        super().__init__(info)
        self.legs = _Legs3D(info)
        self.kp, self.kv = gain_vectors(info, GAINS)
        self.q_stand = info.pose_vector(STAND_DEG)
        self.target = self.q_stand.copy()
        # swing-leg gain vectors: SWING_GAINS on the joints of the swinging leg only
        kps, kvs = gain_vectors(info, SWING_GAINS)
        self._swing_cmd = {}
        for k in "lr":
            kp, kv = self.kp.copy(), self.kv.copy()
            for i, n in enumerate(info.hinges):
                if n.endswith("_" + k) and n.split("_")[0] in ("hip", "knee", "ankle"):
                    kp[i], kv[i] = kps[i], kvs[i]
            kp.setflags(write=False)
            kv.setflags(write=False)
            self._swing_cmd[k] = Command("pd", self.target, kp, kv)
        self.weight_n = info.mass_kg * GRAVITY
        self.width = 2.0 * self.legs.hip_w
        self.abd_ff_nm = STANCE_ABD_FF * self.weight_n * self.legs.hip_w
        self.balance = B.Balance(info)  # the catch runs balance's own law over the new support
        self.phase = "swing"
        self.landed = False
        self.swing, self.stance = "l", "r"
        pelvis_up = Condition(f"pelvis>{FAIL_PELVIS_FRAC:g}*standing", "R(q)",
                              lambda s, g: s.pelvis_height > FAIL_PELVIS_FRAC * info.standing_pelvis_height_m)
        self.perf = (C.only_feet_touch() & C.trunk_tilt_below(FAIL_TILT_DEG) & pelvis_up
                     & Condition(f"capture_point_within_reach(margin>-{FAIL_REACH_M:g}m;foot_down)", "C_b",
                                 lambda s, g: not s.support or s.capture_margin > -FAIL_REACH_M)
                     & Condition(f"after_touchdown:capture_point_in_support(margin>-{CAPTURE_TOLERANCE_M:g}m)",
                                 "C_b", lambda s, g: not (self.landed and s.feet_on_ground)
                                 or s.capture_margin > -CAPTURE_TOLERANCE_M))

    # --- heading frame ----------------------------------------------------------------------------------
    @staticmethod
    def _to_h(s, x, y):
        c, sn = math.cos(s.heading), math.sin(s.heading)
        return c * x + sn * y, -sn * x + c * y

    @staticmethod
    def _from_h(s, x, y):
        c, sn = math.cos(s.heading), math.sin(s.heading)
        return c * x - sn * y, sn * x + c * y

    def on_activate(self, s) -> None:
        cx, cy = _capture_point(s)
        am = s.ankle_mid
        _, uy = self._to_h(s, cx - float(am[0]), cy - float(am[1]))
        self.swing = "l" if uy >= 0 else "r"  # the leg on the side to which the capture point lies
        self.stance = "r" if self.swing == "l" else "l"
        self.phase = "swing"
        self.t_phase = s.t
        self.lifted = False
        self.landed = False
        self.start = np.array(s.ankle_pos[self.swing], float)
        self.hip_z0 = float(s.root_pos[2])

    def explain_post(self, s) -> str:
        return "touched down and balanced over the new support; " + super().explain_post(s)

    # --- pieces -------------------------------------------------------------------------------------------
    def _step_target(self, s) -> np.ndarray:
        """World ankle target of the swing foot from the current capture point."""
        st = np.array(s.ankle_pos[self.stance], float)
        cx, cy = _capture_point(s)
        rx, ry = self._to_h(s, cx - st[0], cy - st[1])
        rx -= FOOT_CENTRE_M
        sg = 1.0 if self.swing == "l" else -1.0
        dx = STEP_GAIN * rx + STEP_BEYOND_M * (1.0 if rx >= 0 else -1.0)
        dy = STEP_GAIN * ry
        if abs(dx) < MIN_STEP_SAGITTAL_M and abs(sg * dy) < 1.5 * self.width:
            dx = MIN_STEP_SAGITTAL_M * (1.0 if rx >= 0 else -1.0)
        dx = max(-MAX_STEP_BACK_M, min(MAX_STEP_FWD_M, dx))
        dy = sg * max(self.width, min(MAX_STEP_SIDE_M, sg * dy))
        wx, wy = self._from_h(s, dx, dy)
        return np.array([st[0] + wx, st[1] + wy, self.legs.ankle_h])

    def _stance_ankle(self, s, side) -> None:
        """The ankle law of balance on the one stance foot (full body weight): COP under the COM plus
        feedback, clamped SWING_COP_MARGIN_M inside the foot, in both planes."""
        L = self.legs
        a = s.ankle_pos[side]
        dx, dy = self._to_h(s, float(s.com[0]) - float(a[0]), float(s.com[1]) - float(a[1]))
        vx, vy = self._to_h(s, float(s.com_vel[0]), float(s.com_vel[1]))
        cop = dx + COP_KX * (dx - REF_AHEAD_M) + COP_KV * vx
        cop = max(L.heel + SWING_COP_MARGIN_M, min(L.toe - SWING_COP_MARGIN_M, cop))
        t = self.target
        j = L.j[side]
        i = j["ankle_dorsiflexion"]
        t[i] = torque_target(s.q[i], s.qd[i], -self.weight_n * cop, self.kp[i], self.kv[i])
        cy = dy + COP_LAT_KY * dy + COP_LAT_KV * vy
        cy = max(-COP_LAT_MAX_M, min(COP_LAT_MAX_M, cy))
        i = j["ankle_inversion"]
        tau = self.weight_n * cy * (1.0 if side == "l" else -1.0)
        t[i] = torque_target(s.q[i], s.qd[i], tau, self.kp[i], self.kv[i])

    def _stance_hip_ff(self, side) -> None:
        """Single support: the stance hip abductors carry the pelvis and trunk on the other side (a
        feed-forward torque, so the servo does not let the pelvis sag toward the swing leg)."""
        i = self.legs.j[side]["hip_abduction"]
        self.target[i] += self.abd_ff_nm / self.kp[i]

    def _trunk_upright(self, s) -> None:
        """Waist targets that put the torso's long axis vertical (whatever the pelvis does)."""
        up = s.trunk_up
        ux, uy = self._to_h(s, float(up[0]), float(up[1]))
        uz = float(up[2])
        w = self.legs.waist
        self.target[w[0]] = float(s.q[w[0]]) - TRUNK_GAIN * math.atan2(ux, uz)
        self.target[w[1]] = float(s.q[w[1]]) - TRUNK_GAIN * math.atan2(uy, uz)

    # --- the FSM --------------------------------------------------------------------------------------------
    def step(self, s) -> Command:
        if self.phase == "catch":
            return self.balance.step(s)
        L = self.legs
        t = self.target
        t[:] = self.q_stand
        R = L.pelvis_R(s)
        Rl = _rz(s.heading)  # an upright pelvis with the current heading
        root = np.asarray(s.root_pos, float)
        el = s.t - self.t_phase
        sw, st = self.swing, self.stance
        if not s.foot_contact[sw]:
            self.lifted = True
        u = min(1.0, el / SWING_TIME_S)
        goal = self._step_target(s)
        blend = 0.5 - 0.5 * math.cos(math.pi * u)
        a = self.start + (goal - self.start) * blend
        if u < 1.0:
            a[2] = self.start[2] + (L.ankle_h - self.start[2]) * blend + LIFT_M * math.sin(math.pi * u)
        else:
            a[2] = L.ankle_h - min(PRESS_M, LOWER_SPEED_M_S * (el - SWING_TIME_S))
        knee_min = math.radians(SWING_KNEE_DEG) * math.sin(math.pi * u) if u < 1.0 else 0.0
        L.set_leg(t, sw, R, L.hip(root, R, sw), a, knee_min=knee_min, keep_height=u >= 0.5)
        # stance leg: level the pelvis (targets for an upright pelvis), lowered a little for reach
        drop = STANCE_DROP_M * u
        hip_st = np.array([root[0], root[1], min(float(root[2]), self.hip_z0 - drop)])
        a_st = np.array(s.ankle_pos[st], float)
        if not s.foot_contact[st]:  # a stance foot tipped off the floor is pressed back onto it
            a_st[2] = L.ankle_h - PRESS_M
        L.set_leg(t, st, Rl, L.hip(hip_st, Rl, st), a_st, level=not s.foot_contact[st])
        self._stance_hip_ff(st)
        self._stance_ankle(s, st)
        self._trunk_upright(s)
        np.clip(t, L.lo, L.hi, out=t)
        fa = s.ankle_pos[sw]
        near = math.hypot(float(fa[0]) - goal[0], float(fa[1]) - goal[1]) < TOUCHDOWN_NEAR_M
        if self.lifted and s.foot_contact[sw] and (u >= 1.0 or (u >= TOUCHDOWN_MIN_U and near)):
            self.landed = True  # touch-down: balance's law over the two-foot support from now on
            self.phase, self.t_phase = "catch", s.t
            self.balance.on_activate(s)
            return self.balance.step(s)
        return self._swing_cmd[sw]
