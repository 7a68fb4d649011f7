"""``balance`` [StandInPlace]: quiet standing by the inverted-pendulum ankle strategy.

Description
    Holds the ``stand`` pose with stiff position servos and moves the body like an inverted pendulum
    about the ankles (paper 6.1.1, after Fitzpatrick et al. 1992): the ankle pitch targets are offset by
    a PD law on the COM's horizontal offset from a reference point just ahead of the ankles and on the
    COM velocity. On the 3D skeleton the same law on the lateral offset drives the hip ab/adduction
    targets (a hip strategy in the frontal plane) and keeps the feet flat with the ankle inversion joints.

Pre-conditions (Appendix A)
    ``C_b``: |COM acceleration| < 0.1 m/s^2, |COM velocity| < 0.3 m/s, COM projection inside the support
    polygon. ``R(q)``: mean |q - q_stand| over hips, knees and waist < 0.1 rad; trunk within 20 deg of
    vertical. ``C_e``: both feet on the ground and nothing else touching it.

Post-conditions (Appendix A)
    |COM acceleration| < 0.01 m/s^2, |COM velocity| < 0.05 m/s, COM inside the support polygon, posture
    as above. Balance holds its post-condition and keeps control until a command or a failure.

Expected performance (failure test)
    Fails when the capture point (COM + velocity / omega0) leaves the support polygon by more than
    ``CAPTURE_TOLERANCE_M`` (the ankle strategy cannot stop the body inside it any more), when the COM
    projection leaves it, when a body other than the feet touches the ground, or when the trunk tilts
    more than ``FAIL_TILT_DEG``.

Parameters
    ``GAINS`` (servo gains per N m of strength), ``SAGITTAL_KX`` / ``SAGITTAL_KV`` (ankle offset per m and
    per m/s), ``LATERAL_KY`` / ``LATERAL_KV``, ``ANKLE_REF_AHEAD_M``.

Source
    Paper section 6.1.1 and Appendix A.
"""

from __future__ import annotations

import math

import numpy as np

from stuntman.control import conditions as C
from stuntman.control.controller import Command, Controller, GainRow, gain_vectors

GAINS = (
    GainRow("*", 4.0, 0.15),
    GainRow("ankle_dorsiflexion", 4.0, 0.20),
    GainRow("ankle_inversion", 2.0, 0.10),
)
POSTURE_JOINTS = ("hip_flexion", "knee_flexion", "waist_flexion")  # Appendix A: thigh, knee, waist
POSTURE_TOL_RAD = 0.1
ANKLE_REF_AHEAD_M = 0.04  # COM reference point ahead of the ankle joints (m)
SAGITTAL_KX = 2.0  # ankle pitch target offset per m of COM offset (rad/m)
SAGITTAL_KV = 0.8  # per m/s of COM velocity (rad s/m)
LATERAL_KY = 3.0  # hip ab/adduction target offset per m of lateral COM offset (rad/m)
LATERAL_KV = 0.8
MAX_ANKLE_OFFSET_RAD = 0.35
MAX_HIP_OFFSET_RAD = 0.25
CAPTURE_TOLERANCE_M = 0.03
FAIL_TILT_DEG = 30.0


class Balance(Controller):
    __doc__ = __doc__
    name = "balance"
    weight = 15  # can guarantee the goal "stay standing" when its pre-conditions hold

    pre = (C.com_acc_below(0.1) & C.com_speed_below(0.3) & C.com_in_support()
           & C.posture_near("stand", POSTURE_JOINTS, POSTURE_TOL_RAD) & C.trunk_tilt_below(20.0)
           & C.feet_on_ground() & C.only_feet_touch())
    post = (C.com_acc_below(0.01) & C.com_speed_below(0.05) & C.com_in_support()
            & C.posture_near("stand", POSTURE_JOINTS, POSTURE_TOL_RAD))
    perf = (C.capture_point_in_support(-CAPTURE_TOLERANCE_M) & C.com_in_support()
            & C.only_feet_touch() & C.trunk_tilt_below(FAIL_TILT_DEG))

    def __init__(self, info):
        super().__init__(info)
        self.kp, self.kv = gain_vectors(info, GAINS)
        self.q_stand = info.pose_vector("stand")
        self.target = self.q_stand.copy()
        idx = {n: i for i, n in enumerate(info.hinges)}
        self.i_ankle = np.array([idx["ankle_dorsiflexion_l"], idx["ankle_dorsiflexion_r"]])
        self.planar = info.planar
        if not self.planar:
            self.i_abd = np.array([idx["hip_abduction_l"], idx["hip_abduction_r"]])
            self.i_inv = np.array([idx["ankle_inversion_l"], idx["ankle_inversion_r"]])
        self._cmd = Command("pd", self.target, self.kp, self.kv)
        self._ref_xy = np.zeros(2)

    def _reference(self, s) -> np.ndarray:
        """Point ANKLE_REF_AHEAD_M ahead of the mean ankle position, in the ground plane."""
        d = s.ankle_mid
        c, sn = math.cos(s.heading), math.sin(s.heading)
        self._ref_xy[0] = d[0] + ANKLE_REF_AHEAD_M * c
        self._ref_xy[1] = d[1] + ANKLE_REF_AHEAD_M * sn
        return self._ref_xy

    def step(self, s) -> Command:
        ref = self._reference(s)
        c, sn = math.cos(s.heading), math.sin(s.heading)
        ex, ey = s.com[0] - ref[0], s.com[1] - ref[1]
        dx, dy = c * ex + sn * ey, -sn * ex + c * ey  # heading frame: forward, left
        vx = c * s.com_vel[0] + sn * s.com_vel[1]
        vy = -sn * s.com_vel[0] + c * s.com_vel[1]
        t = self.target
        t[:] = self.q_stand
        u = -(SAGITTAL_KX * dx + SAGITTAL_KV * vx)  # COM ahead -> plantarflex (negative dorsiflexion)
        t[self.i_ankle] += max(-MAX_ANKLE_OFFSET_RAD, min(MAX_ANKLE_OFFSET_RAD, u))
        if not self.planar:
            w = LATERAL_KY * dy + LATERAL_KV * vy  # COM to the left -> shift the pelvis right
            w = max(-MAX_HIP_OFFSET_RAD, min(MAX_HIP_OFFSET_RAD, w))
            t[self.i_abd[0]] += w
            t[self.i_abd[1]] -= w
            t[self.i_inv[0]] += w  # keep the soles flat while the legs tilt
            t[self.i_inv[1]] -= w
        np.clip(t, self.info.range_rad[:, 0], self.info.range_rad[:, 1], out=t)
        return self._cmd
