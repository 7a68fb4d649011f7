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

import dataclasses
import math

from stuntman.control import conditions as C
from stuntman.control.controller import Command, Controller, GainRow, gain_vectors, torque_target
from stuntman.control.laws import clamp, cop_ankle_torque_nm, cop_offset_m
from stuntman.control.params import Params
from stuntman.sim.constants import GRAVITY

@dataclasses.dataclass(frozen=True)
class BalanceParams(Params):
    """Tunables of ``balance`` (both characters). Defaults: the values it was written and tested with."""

    gains: tuple[GainRow, ...] = (  # servo gains per N m of strength
        GainRow("*", 4.0, 0.15),
        GainRow("ankle_dorsiflexion", 2.0, 0.10),
        GainRow("ankle_inversion", 2.0, 0.10),
    )
    posture_joints: tuple[str, ...] = ("hip_flexion", "knee_flexion", "waist_flexion")  # Appendix A: thigh, knee, waist
    posture_tol_rad: float = 0.1  # R(q): mean |q - q_stand| over posture_joints
    pre_com_acc_max_m_s2: float = 0.1  # C_b (Appendix A)
    pre_com_speed_max_m_s: float = 0.3
    pre_tilt_max_deg: float = 20.0  # R(q): trunk within this of vertical
    post_com_acc_max_m_s2: float = 0.01  # post-conditions (Appendix A)
    post_com_speed_max_m_s: float = 0.05
    ref_ahead_m: float = 0.04  # COM reference point ahead of the ankle joints (m)
    cop_kx_m_per_m: float = 1.5  # COP offset beyond the COM per m of COM offset from the reference
    cop_kv_s: float = 0.35  # per m/s of COM velocity
    cop_margin_m: float = 0.015  # keep the COP this far inside the heel and toe contact lines
    lateral_ky_rad_per_m: float = 3.0  # hip ab/adduction target offset per m of lateral COM offset
    lateral_kv_rad_s_per_m: float = 0.8  # per m/s of lateral COM velocity
    lateral_cop_ky_m_per_m: float = 2.0  # lateral COP offset beyond the COM per m of lateral COM offset
    lateral_cop_kv_s: float = 0.5  # per m/s
    lateral_cop_max_m: float = 0.03  # the lateral COP under each foot stays within this of the ankle
    max_hip_offset_rad: float = 0.25  # the hip ab/adduction offset at most this
    capture_tolerance_m: float = 0.03  # failure: capture point this far outside the support
    com_tolerance_m: float = 0.03  # the polygon shrinks for a moment when a foot edge rocks; that alone is no failure
    fail_tilt_deg: float = 30.0  # failure: trunk tilt beyond this


def conditions(p: BalanceParams) -> tuple[C.Condition, C.Condition, C.Condition]:
    """(pre, post, perf) of ``balance`` for params ``p`` (Appendix A)."""
    posture = C.posture_near("stand", p.posture_joints, p.posture_tol_rad)
    pre = (C.com_acc_below(p.pre_com_acc_max_m_s2) & C.com_speed_below(p.pre_com_speed_max_m_s)
           & C.com_in_support() & posture & C.trunk_tilt_below(p.pre_tilt_max_deg)
           & C.feet_on_ground() & C.only_feet_touch())
    post = (C.com_acc_below(p.post_com_acc_max_m_s2) & C.com_speed_below(p.post_com_speed_max_m_s)
            & C.com_in_support() & posture)
    perf = (C.capture_point_in_support(-p.capture_tolerance_m) & C.com_in_support(-p.com_tolerance_m)
            & C.only_feet_touch() & C.trunk_tilt_below(p.fail_tilt_deg))
    return pre, post, perf


class Balance(Controller):
    __doc__ = __doc__
    name = "balance"
    weight = 15  # can guarantee the goal "stay standing" when its pre-conditions hold
    params_cls = BalanceParams
    # class-level conditions (for the supervisor's explanations and other controllers' contracts) are
    # those of the default params; an instance rebuilds them from its own params
    pre, post, perf = conditions(BalanceParams())

    def __init__(self, info, params=None):
        super().__init__(info, params)
        p = self.params
        if p != BalanceParams():  # the class-level conditions are those of the defaults
            self.adopt_conditions(Balance, conditions(p))
        self.kp, self.kv = gain_vectors(info, p.gains)
        self.q_stand = info.pose_vector("stand")
        self.target = self.q_stand.copy()
        idx = {n: i for i, n in enumerate(info.hinges)}
        self.i_ankle = [idx["ankle_dorsiflexion_l"], idx["ankle_dorsiflexion_r"]]
        self.planar = info.planar
        if not self.planar:
            self.i_abd = [idx["hip_abduction_l"], idx["hip_abduction_r"]]
            self.i_inv = [idx["ankle_inversion_l"], idx["ankle_inversion_r"]]
        self.weight_n = info.mass_kg * GRAVITY
        self.cop_lo = info.foot_heel_x + p.cop_margin_m  # relative to the ankle, along the heading
        self.cop_hi = info.foot_toe_x - p.cop_margin_m
        self.cop_y_max = p.lateral_cop_max_m
        self.lo, self.hi = info.range_rad[:, 0].tolist(), info.range_rad[:, 1].tolist()
        self._cmd = Command("pd", self.target, self.kp, self.kv)

    def step(self, s) -> Command:
        c, sn = math.cos(s.heading), math.sin(s.heading)
        ax, ay = float(s.ankle_mid[0]), float(s.ankle_mid[1])
        ex, ey = float(s.com[0]) - ax, float(s.com[1]) - ay
        dx, dy = c * ex + sn * ey, -sn * ex + c * ey  # COM relative to the ankles, heading frame
        vx = c * float(s.com_vel[0]) + sn * float(s.com_vel[1])
        vy = -sn * float(s.com_vel[0]) + c * float(s.com_vel[1])
        p = self.params
        t = self.target
        t[:] = self.q_stand
        # desired COP (ahead of the ankles), clamped inside the feet
        cop = clamp(cop_offset_m(dx, vx, p.cop_kx_m_per_m, p.cop_kv_s, p.ref_ahead_m), self.cop_lo, self.cop_hi)
        tau_dorsi = cop_ankle_torque_nm(cop, self.weight_n)  # per ankle: a COP ahead needs plantarflexion
        lo, hi = self.lo, self.hi
        for i in self.i_ankle:
            t[i] = min(hi[i], max(lo[i], torque_target(s.q[i], s.qd[i], tau_dorsi, self.kp[i], self.kv[i])))
        if not self.planar:
            # frontal plane: hip ab/adduction moves the pelvis over the feet ...
            w = p.lateral_ky_rad_per_m * dy + p.lateral_kv_rad_s_per_m * vy  # COM to the left -> shift the pelvis right
            w = max(-p.max_hip_offset_rad, min(p.max_hip_offset_rad, w))
            for sign, i in ((1.0, self.i_abd[0]), (-1.0, self.i_abd[1])):
                t[i] = min(hi[i], max(lo[i], t[i] + sign * w))
            # ... and the inversion joints place the lateral COP under each foot, clamped inside it
            cop_y = clamp(cop_offset_m(dy, vy, p.lateral_cop_ky_m_per_m, p.lateral_cop_kv_s),
                          -self.cop_y_max, self.cop_y_max)
            tau = 0.5 * self.weight_n * cop_y
            for sign, i in ((1.0, self.i_inv[0]), (-1.0, self.i_inv[1])):
                t[i] = min(hi[i], max(lo[i], torque_target(s.q[i], s.qd[i], sign * tau, self.kp[i], self.kv[i])))
        return self._cmd
