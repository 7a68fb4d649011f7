"""``balance`` [StandInPlace]: quiet standing by the inverted-pendulum ankle strategy.

Description
    Holds the ``stand`` pose with stiff position servos and balances the body like an inverted pendulum
    on the ankles (paper 6.1.1, after Fitzpatrick et al. 1992). Each tick it chooses where the centre of
    pressure (COP) under the feet should be: at the COM's projection (which holds the body still) plus a
    PD term on the COM's offset from a reference point just ahead of the ankles and on the COM velocity
    (which pushes the body back toward the reference). The COP is clamped inside the feet with a margin,
    so the ankle torque never rolls the feet onto their heels or toes; the ankle torque that puts the COP
    there is M g (COP - ankle), shared by both ankles, and is realised by the ankle servos. On the 3D
    skeleton the frontal plane gets the same treatment: hip ab/adduction shifts the pelvis over the feet
    and the inversion joints place a clamped lateral COP under each foot.

Pre-conditions (Appendix A)
    ``C_b``: |COM acceleration| < 0.1 m/s^2, |COM velocity| < 0.3 m/s, COM projection inside the support
    polygon. ``R(q)``: mean |q - q_stand| over hips, knees and waist < 0.1 rad; trunk within 20 deg of
    vertical. ``C_e``: both feet on the ground and nothing else touching it.

Post-conditions (Appendix A)
    |COM acceleration| < 0.01 m/s^2, |COM velocity| < 0.05 m/s, COM inside the support polygon, posture
    as above. Balance holds its post-condition and keeps control until a command or a failure.

Expected performance (failure test)
    Fails when the capture point (COM + velocity / omega0) leaves the support polygon by more than
    ``CAPTURE_TOLERANCE_M`` (the ankles cannot stop the body inside it any more: a step is needed), when
    the COM projection is more than ``COM_TOLERANCE_M`` outside it, when a body other than the feet
    touches the ground, or when the trunk tilts more than ``FAIL_TILT_DEG``.

Parameters
    ``GAINS`` (servo gains per N m of strength), ``COP_KX`` / ``COP_KV`` (COP offset per m of COM offset
    and per m/s of COM velocity), ``COP_MARGIN_M``, ``LATERAL_KY`` / ``LATERAL_KV`` (hips), ``LATERAL_COP_KY`` / ``LATERAL_COP_KV`` /
    ``LATERAL_COP_MAX_M`` (inversion), ``REF_AHEAD_M``.

Source
    Paper section 6.1.1 and Appendix A.
"""

from __future__ import annotations

import math

from stuntman.control import conditions as C
from stuntman.control.controller import Command, Controller, GainRow, gain_vectors, torque_target

GAINS = (
    GainRow("*", 4.0, 0.15),
    GainRow("ankle_dorsiflexion", 2.0, 0.10),
    GainRow("ankle_inversion", 2.0, 0.10),
)
POSTURE_JOINTS = ("hip_flexion", "knee_flexion", "waist_flexion")  # Appendix A: thigh, knee, waist
POSTURE_TOL_RAD = 0.1
GRAVITY = 9.81
REF_AHEAD_M = 0.04  # COM reference point ahead of the ankle joints (m)
COP_KX = 1.5  # COP offset beyond the COM per m of COM offset from the reference (m/m)
COP_KV = 0.35  # per m/s of COM velocity (s)
COP_MARGIN_M = 0.015  # keep the COP this far inside the heel and toe contact lines
LATERAL_KY = 3.0  # hip ab/adduction target offset per m of lateral COM offset (rad/m)
LATERAL_KV = 0.8
LATERAL_COP_KY = 2.0  # lateral COP offset beyond the COM per m of lateral COM offset (m/m)
LATERAL_COP_KV = 0.5  # per m/s (s)
LATERAL_COP_MAX_M = 0.03  # the lateral COP under each foot stays within this of the ankle
MAX_HIP_OFFSET_RAD = 0.25
CAPTURE_TOLERANCE_M = 0.03
COM_TOLERANCE_M = 0.03  # the polygon shrinks for a moment when a foot edge rocks; that alone is no failure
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
    perf = (C.capture_point_in_support(-CAPTURE_TOLERANCE_M) & C.com_in_support(-COM_TOLERANCE_M)
            & C.only_feet_touch() & C.trunk_tilt_below(FAIL_TILT_DEG))

    def __init__(self, info):
        super().__init__(info)
        self.kp, self.kv = gain_vectors(info, GAINS)
        self.q_stand = info.pose_vector("stand")
        self.target = self.q_stand.copy()
        idx = {n: i for i, n in enumerate(info.hinges)}
        self.i_ankle = [idx["ankle_dorsiflexion_l"], idx["ankle_dorsiflexion_r"]]
        self.planar = info.planar
        if not self.planar:
            self.i_abd = [idx["hip_abduction_l"], idx["hip_abduction_r"]]
            self.i_inv = [idx["ankle_inversion_l"], idx["ankle_inversion_r"]]
        self.weight_n = info.mass_kg * GRAVITY
        self.cop_lo = info.foot_heel_x + COP_MARGIN_M  # relative to the ankle, along the heading
        self.cop_hi = info.foot_toe_x - COP_MARGIN_M
        self.cop_y_max = LATERAL_COP_MAX_M
        self.lo, self.hi = info.range_rad[:, 0].tolist(), info.range_rad[:, 1].tolist()
        self._cmd = Command("pd", self.target, self.kp, self.kv)

    def step(self, s) -> Command:
        c, sn = math.cos(s.heading), math.sin(s.heading)
        ax, ay = float(s.ankle_mid[0]), float(s.ankle_mid[1])
        ex, ey = float(s.com[0]) - ax, float(s.com[1]) - ay
        dx, dy = c * ex + sn * ey, -sn * ex + c * ey  # COM relative to the ankles, heading frame
        vx = c * float(s.com_vel[0]) + sn * float(s.com_vel[1])
        vy = -sn * float(s.com_vel[0]) + c * float(s.com_vel[1])
        t = self.target
        t[:] = self.q_stand
        # desired COP (ahead of the ankles), clamped inside the feet
        cop = dx + COP_KX * (dx - REF_AHEAD_M) + COP_KV * vx
        cop = max(self.cop_lo, min(self.cop_hi, cop))
        tau_dorsi = -0.5 * self.weight_n * cop  # per ankle: a COP ahead of the ankle needs plantarflexion
        lo, hi = self.lo, self.hi
        for i in self.i_ankle:
            t[i] = min(hi[i], max(lo[i], torque_target(s.q[i], s.qd[i], tau_dorsi, self.kp[i], self.kv[i])))
        if not self.planar:
            # frontal plane: hip ab/adduction moves the pelvis over the feet ...
            w = LATERAL_KY * dy + LATERAL_KV * vy  # COM to the left -> shift the pelvis right
            w = max(-MAX_HIP_OFFSET_RAD, min(MAX_HIP_OFFSET_RAD, w))
            for sign, i in ((1.0, self.i_abd[0]), (-1.0, self.i_abd[1])):
                t[i] = min(hi[i], max(lo[i], t[i] + sign * w))
            # ... and the inversion joints place the lateral COP under each foot, clamped inside it
            cop_y = dy + LATERAL_COP_KY * dy + LATERAL_COP_KV * vy
            cop_y = max(-self.cop_y_max, min(self.cop_y_max, cop_y))
            tau = 0.5 * self.weight_n * cop_y
            for sign, i in ((1.0, self.i_inv[0]), (-1.0, self.i_inv[1])):
                t[i] = min(hi[i], max(lo[i], torque_target(s.q[i], s.qd[i], sign * tau, self.kp[i], self.kv[i])))
        return self._cmd
