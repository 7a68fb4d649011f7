"""``walk`` [Table 1 Walk, 3D]: a SIMBICON-style walking gait for the 3D skeleton, with a stop.

Description
    A pose-control finite-state machine with balance feedback (Yin, Loken and van de Panne 2007, the
    3D version). Each step has a stance leg and a swing leg and two states: LIFT (the swing knee folds,
    the swing thigh is driven forward) and STRIKE (the swing knee extends and the foot reaches for the
    ground). LIFT ends after ``Gait.t_lift_s`` (the swing phase shaping), STRIKE ends on sensed swing-foot
    contact after ``T_STEP_MIN_S``; then the legs swap roles (state-triggered; ``T_STEP_MAX_S`` is the
    safeguard). In the heading frame (x forward, y left) the swing thigh's *world* angles are servoed to

        theta_sag = theta_0 + c_d * d_x + c_v * v_x        theta_cor = theta_0' + c_d' * d_y + c_v' * v_y

    where d is the horizontal COM offset from the stance ankle and v the COM velocity (the lateral
    feedback is what keeps the 3D gait from toppling sideways). The trunk's pitch and roll are held in
    the world frame by a virtual torso torque realised through the stance hip (stance hip torque =
    -torso torque - swing hip torque, per axis, written with each hinge's sign convention), and the
    heading by the stance hip's rotation. Torque-controlled joints use the servo target trick
    q + (tau + kv qd) / kp. The swing foot is kept level; the stance knee is nearly straight; the arms
    swing opposite to the legs. From standing, LAUNCH lets the body tip forward over the feet (COP at
    the heels) while shifting the COM toward the first stance foot, until the COM moves fast enough.

    ``stop`` (``accepts``): the next steps brake (``BRAKE_GAIT``: the foot lands further ahead, the trunk
    comes upright) until the COM is slower than ``STOP_SPEED_MPS`` at a strike (or ``STOP_MAX_STEPS``
    braking steps); then one CLOSE step puts the swing foot beside the stance foot (ankle targets from
    the sensed pelvis position), and SETTLE runs the ``balance`` law on both feet (COP control of the COM
    over the two-foot support, stiff ``stand`` servos) until the post-conditions hold. A goal with an
    integer argument (``Goal("walk", ("20",))``, as ``nominal_start`` uses) means "walk that many steps,
    then stop"; steps are counted from sensed swing-foot strikes.

Pre-conditions
    ``R(q_t)``: the user commanded ``walk``. ``C_b``/``C_e``/``R(q)``: balanced standing
    (``Sensors.standing``: both feet down, COM over the support, trunk < 20 deg, pelvis > 85 % of its
    standing height, |COM vel| < 0.3 m/s, only the feet touching).

Post-conditions (checked only after ``stop`` was received)
    ``balance``'s pre-conditions (Appendix A): |COM acc| < 0.1 m/s^2, |COM vel| < 0.3 m/s, COM inside the
    support polygon, mean |q - q_stand| of hips, knees and waist flexion < 0.1 rad, trunk within 20 deg,
    both feet on the ground and nothing else touching, plus ``Sensors.standing``. ``walk`` is a
    transition controller (``sustaining = False``): on success ``balance`` takes over.

Expected performance (failure test)
    Fails when the trunk tilts more than ``FAIL_TILT_DEG``, when a body other than the feet touches the
    ground, or when the pelvis drops below ``FAIL_PELVIS_FRAC`` of its standing height.

Parameters
    ``WALK_GAIT`` / ``BRAKE_GAIT`` (``Gait`` tables: keyframes and the feedback gains of each state;
    braking blends from one to the other over ``BRAKE_RAMP_STEPS`` steps), ``SWING_MAX_RAD`` and
    ``LATERAL_*_RAD`` (swing thigh clamps), ``GAINS_BASE`` and the ``SWING_*`` / ``STANCE_*`` gain pairs
    (per N m of strength), ``TORSO_*`` / ``ROLL_*`` / ``YAW_*`` (virtual trunk and heading PD),
    ``LAUNCH_*``, ``STOP_*``, ``CLOSE_*``, ``T_*``; all named below with units. The gait and the stop were
    found by CMA-ES (``benchmarks/walk3d_cma.py``, ``benchmarks/walk3d_stop_cma.py``).

Measured (this machine; seeds 0-9 of the ``walk-3d`` scenario: ``1.0 walk`` / ``20.0 stop``)
    Steady speed 1.03-1.07 m/s (steps of 0.37 m every 0.36 s), 51-52 steps before the stop; all ten
    stop and chain balance -> walk -> balance with a clean audit (walk's success 2.6-3.9 s after the
    stop). ``stuntman evaluate walk --character skeleton3d --trials 20`` (20 steps, then stop; pelvis
    push U[0, 40] N for 0.3 s, target offsets U[-0.03, 0.03] rad): 19/20 (48/50 with seed 1). 0.2 s
    pelvis pushes mid-gait (3 seeds each): 100 N forward 3/3, 200 N back 3/3, 150 N left 3/3,
    50 N right 2/3, 150 N right 0/3 (a push to the right while on the left stance is the weak case).

Source
    Paper section 6.3 and Table 1 (Walk); the gait follows SIMBICON (Yin et al., SIGGRAPH 2007).
"""

from __future__ import annotations

import dataclasses
import math

from stuntman.control import conditions as C
from stuntman.control.controller import Command, GainRow, torque_target
from stuntman.controllers import _gait_common as G
from stuntman.controllers import balance as B
from stuntman.controllers._gait_common import GRAVITY, LEFT, OTHER, RIGHT, leg_lengths

# --- servo gains (per N m of the joint's strength) --------------------------------------------------
GAINS_BASE = (
    GainRow("*", 4.0, 0.15),
    GainRow("shoulder_flexion", 1.0, 0.08),
    GainRow("shoulder_abduction", 1.0, 0.08),
    GainRow("elbow_flexion", 1.0, 0.06),
    GainRow("ankle_dorsiflexion", 2.0, 0.10),
    GainRow("ankle_inversion", 1.0, 0.05),
)
SWING_HIP_GAINS = (1.6, 0.10)  # swing hip flexion / abduction kp, kv per N m
SWING_KNEE_GAINS = (1.0, 0.06)
SWING_ANKLE_GAINS = (1.0, 0.05)
STANCE_ANKLE_GAINS = (2.0, 0.10)
STANCE_INV_GAINS = (0.5, 0.04)  # compliant stance inversion: the sole settles flat on the floor
STANCE_HIP_GAINS = (4.0, 0.15)  # servo gains through which the stance hip torques are realised
TORSO_KP_NM_PER_RAD = 900.0  # trunk pitch PD realised by the stance hip (N m / rad, N m s / rad)
TORSO_KV_NMS_PER_RAD = 90.0
ROLL_KP_NM_PER_RAD = 812.5  # trunk roll PD realised by the stance hip ab/adduction
ROLL_KV_NMS_PER_RAD = 81.25
YAW_KP_NM_PER_RAD = 283.7  # heading PD realised by the stance hip rotation
YAW_KV_NMS_PER_RAD = 28.37

# --- upper body (degrees; joints not listed are 0) -----------------------------------------------------
POSE_UPPER = {"shoulder_abduction": 11.0, "elbow_flexion": 15.0}
ARM_SWING = 0.8  # shoulder flexion per rad of the opposite thigh's world angle


@dataclasses.dataclass(frozen=True)
class Gait(G.GaitKeyframes):
    """One gait's keyframes and feedback gains (angles in rad unless the name says deg): the shared fields
    (``lift``, ``strike``: swing-thigh sagittal theta_0 (rad), c_d (rad/m), c_v (rad s/m); knee, ankle and
    lean keyframes) and these."""

    lateral: tuple[float, float, float]  # swing-thigh coronal theta_0 (rad, outward), c_d, c_v
    t_lift_s: float  # LIFT duration


# Found by CMA-ES (benchmarks/walk3d_cma.py: 40 generations x 12 candidates x 3 seeds of 13 s walks,
# scored by distance walked without falling, speed error from 1.0 m/s and lateral drift).
WALK_GAIT = Gait(lift=(0.3941, 0.0, 0.1674), strike=(-0.1107, 2.6024, 0.0931), lateral=(-0.0116, 0.9238, 0.0475),
                 lift_knee_deg=68.18, strike_knee_deg=3.0, stance_knee_deg=6.93, stance_ankle_deg=-1.19,
                 lean_deg=10.24, t_lift_s=0.2755)
# Braking steps after "stop": the foot lands further ahead of the COM, the stance ankle is set toe-down.
# Found by CMA-ES (benchmarks/walk3d_stop_cma.py: 25 generations x 12 candidates x 3 seeds, scored by the
# hand-over walk -> balance after "stop" and its delay) together with the STOP_* and CLOSE_* values below.
BRAKE_GAIT = dataclasses.replace(WALK_GAIT, lift=(0.3578, 0.0, WALK_GAIT.lift[2]),
                                 strike=(WALK_GAIT.strike[0] + 0.3016, 2.8361, -0.2951), lean_deg=10.19,
                                 stance_ankle_deg=-12.0)
BRAKE_RAMP_STEPS = 3  # the gait moves from WALK_GAIT to BRAKE_GAIT over this many braking steps


def blend_gait(a: Gait, b: Gait, u: float) -> Gait:
    """The gait a fraction u of the way from a to b (every field interpolated linearly)."""
    out = {}
    for f in dataclasses.fields(Gait):
        x, y = getattr(a, f.name), getattr(b, f.name)
        out[f.name] = (tuple(p + u * (q - p) for p, q in zip(x, y)) if isinstance(x, tuple)
                       else x + u * (y - x))
    return Gait(**out)


LIFT_SWING_ANKLE_DEG = 15.0  # swing sole pitched toe-up by this in LIFT ...
STRIKE_SWING_ANKLE_DEG = 5.0  # ... and in STRIKE
SWING_MAX_RAD = 0.65  # swing thigh sagittal target clamp (rad from vertical)
LATERAL_MIN_RAD = -0.15  # swing thigh coronal target clamp (rad, + outward): no crossing under the body
LATERAL_MAX_RAD = 0.4

# --- state machine ------------------------------------------------------------------------------------
T_STEP_MIN_S = 0.2  # a swing-foot contact counts as a strike only after this long in the step
T_STEP_MAX_S = 1.0  # safeguard: a strike is forced after this long (the foot is down or the perf test fails)

# --- launch from standing (LAUNCH_COP_M, LAUNCH_SPEED_MPS, LAUNCH_AHEAD_M, T_LAUNCH_MAX_S: _gait_common) ----
LAUNCH_SHIFT_M = 0.03  # COM shift toward the first stance (left) foot during LAUNCH (m)

# --- stop ---------------------------------------------------------------------------------------------
STOP_SPEED_MPS = 0.331  # a strike below this COM speed (after "stop") starts the CLOSE step
STOP_MAX_STEPS = 9  # at most this many braking steps
CLOSE_WIDTH_M = 0.239  # CLOSE: the swing ankle lands this far from the stance ankle, sideways (m)
CLOSE_CAPTURE_GAIN = 0.64  # ... and ahead of it by this fraction of the capture point's lead over it ...
CLOSE_CAPTURE_OFFSET_M = 0.012  # ... less this (the capture point should end over the middle of the feet)
CLOSE_MAX_AHEAD_M = 0.25  # clamp of that lead (m)
CLOSE_LIFT_M = 0.05  # swing ankle clearance during CLOSE (m)
T_CLOSE_LIFT_S = 0.25  # CLOSE: lift for this long, then lower until contact
EVAL_STEPS = 20  # steps the evaluation goal asks for

# --- conditions ---------------------------------------------------------------------------------------
FAIL_TILT_DEG = 35.0
_BALANCE = B.BalanceParams()  # balance's values this module shares (its defaults; move into this controller's params when converting it)
FAIL_PELVIS_FRAC = 0.70
HIP_HALF_WIDTH_M = 0.0905  # lateral distance of each hip joint from the pelvis centre (m)

SGN = {LEFT: 1.0, RIGHT: -1.0}  # + y side


def _heading_frame(s, v) -> tuple[float, float]:
    c, sn = math.cos(s.heading), math.sin(s.heading)
    return c * float(v[0]) + sn * float(v[1]), -sn * float(v[0]) + c * float(v[1])


def trunk_angles(s) -> tuple[float, float]:
    """Trunk pitch (+ forward) and roll (+ about the heading x axis, i.e. leaning right) in rad."""
    up = s.trunk_up
    ux, uy = _heading_frame(s, up)
    uz = float(up[2])
    return math.atan2(ux, uz), math.atan2(-uy, uz)


STANDING = C.Condition("standing", "C_b", lambda s, g: s.standing)
PELVIS_UP = C.Condition(f"pelvis>{FAIL_PELVIS_FRAC:g}*standing", "R(q)",
                        lambda s, g: s.pelvis_height > FAIL_PELVIS_FRAC * s.info.standing_pelvis_height_m)


class Walk3D(G._GaitController):
    __doc__ = __doc__
    name = "walk"
    builtin = True
    weight = 12
    characters = ("skeleton3d",)
    accepts = ("stop",)
    sustaining = False  # a transition: on success it hands over to balance, whose pre it meets
    eval_horizon_s = 30.0
    eval_steps = EVAL_STEPS

    pre = C.commanded("walk") & STANDING
    post = B.Balance.pre & STANDING
    perf = C.trunk_tilt_below(FAIL_TILT_DEG) & C.only_feet_touch() & PELVIS_UP

    def __init__(self, info):
        super().__init__(info, GAINS_BASE, POSE_UPPER, _BALANCE.cop_margin_m)
        ix = self.idx
        self.i_wf, self.i_wl = ix["waist_flexion"], ix["waist_lateral"]
        sides = (LEFT, RIGHT)
        self.i_abd = {s: ix[f"hip_abduction_{s}"] for s in sides}
        self.i_rot = {s: ix[f"hip_rotation_{s}"] for s in sides}
        self.i_inv = {s: ix[f"ankle_inversion_{s}"] for s in sides}
        self.l_thigh, self.l_shank = leg_lengths(info)
        self._build_stance_gains(info, GAINS_BASE)
        self.balance = B.Balance(info)
        self._reset()

    def _stance_gain_rows(self, st: str, sw: str):
        """Swing leg, stance ankle and the stance hip (through which the trunk torques act) per N m."""
        per_nm = ((self.i_hip[sw], SWING_HIP_GAINS), (self.i_abd[sw], SWING_HIP_GAINS),
                  (self.i_knee[sw], SWING_KNEE_GAINS), (self.i_ankle[sw], SWING_ANKLE_GAINS),
                  (self.i_ankle[st], STANCE_ANKLE_GAINS), (self.i_inv[st], STANCE_INV_GAINS),
                  (self.i_hip[st], STANCE_HIP_GAINS), (self.i_abd[st], STANCE_HIP_GAINS),
                  (self.i_rot[st], STANCE_HIP_GAINS))
        return (), per_nm

    # --- bookkeeping --------------------------------------------------------------------------------
    def _reset(self) -> None:
        super()._reset()
        self.gait = WALK_GAIT
        self._prev = None
        self.heading0 = 0.0
        self.strike_v: list[float] = []

    def on_activate(self, s) -> None:
        super().on_activate(s)
        self.heading0 = s.heading

    # --- control ------------------------------------------------------------------------------------
    def _rates(self, s, pitch, roll):
        t, h = s.t, s.heading
        if self._prev is None or t <= self._prev[0]:
            rates = (0.0, 0.0, 0.0)
        else:
            dt = t - self._prev[0]
            dh = math.remainder(h - self._prev[3], 2 * math.pi)
            rates = ((pitch - self._prev[1]) / dt, (roll - self._prev[2]) / dt, dh / dt)
        self._prev = (t, pitch, roll, h)
        return rates

    def step(self, s) -> Command:
        t = s.t
        pitch, roll = trunk_angles(s)
        pitch_rate, roll_rate, yaw_rate = self._rates(s, pitch, roll)
        q, qd = s.q, s.qd
        tgt = self.target
        tgt[:] = self.q_upper

        if self.phase == "launch":
            return self._launch(s)
        if self.phase == "settle":
            return self.balance.step(s)

        st, sw = self.stance, OTHER[self.stance]
        g = self.gait
        # --- transitions ---
        dt_step = t - self.t_step
        if self.phase == "lift" and t - self.t_phase >= g.t_lift_s:
            self.phase, self.t_phase = "strike", t
        if self.phase in ("strike", "close") and dt_step >= T_STEP_MIN_S:
            if s.foot_contact[sw] or dt_step >= T_STEP_MAX_S:
                self._on_strike(s)
                if self.phase == "settle":
                    return self.balance.step(s)
                st, sw = self.stance, OTHER[self.stance]
                g = self.gait

        p_pelvis = pitch - q[self.i_wf]
        r_pelvis = roll + q[self.i_wl]
        com_x, com_y = _heading_frame(s, s.com)
        vx, vy = _heading_frame(s, s.com_vel)
        ast = s.ankle_pos[st]
        ax_st, ay_st = _heading_frame(s, ast)
        dx, dy = com_x - ax_st, com_y - ay_st
        ih, ia_b, ik = self.i_hip[sw], self.i_abd[sw], self.i_knee[sw]
        kp, kv = self.gains[st]
        lift = self.phase == "lift"
        # --- swing thigh world angles ---
        if self.phase == "close":
            th_sag, th_out, knee = self._close_angles(s, st, sw, t)
        else:
            th0, cd, cv = g.lift if lift else g.strike
            th_sag = th0 + cd * dx + cv * vx
            l0, lcd, lcv = g.lateral
            th_out = l0 + SGN[sw] * (lcd * dy + lcv * vy)  # COM drifting toward the swing side: step wider
            knee = math.radians(g.lift_knee_deg if lift else g.strike_knee_deg)
        th_sag = max(-SWING_MAX_RAD, min(SWING_MAX_RAD, th_sag))
        th_out = max(LATERAL_MIN_RAD, min(LATERAL_MAX_RAD, th_out))
        tgt[ih] = th_sag + p_pelvis
        tgt[ia_b] = th_out - SGN[sw] * r_pelvis
        tgt[ik] = knee
        tgt[self.i_rot[sw]] = 0.0
        # swing foot level: sagittal from the leg's pitch chain, coronal from the hip's outward angle
        self._level_swing_foot(q, sw, p_pelvis, LIFT_SWING_ANKLE_DEG if lift else STRIKE_SWING_ANKLE_DEG)
        tgt[self.i_inv[sw]] = q[ia_b] + SGN[sw] * r_pelvis
        # --- stance leg ---
        tgt[self.i_knee[st]] = math.radians(g.stance_knee_deg)
        tgt[self.i_ankle[st]] = math.radians(g.stance_ankle_deg)
        tgt[self.i_inv[st]] = 0.0
        # virtual trunk torques through the stance hip: pitch, roll and heading
        lean = math.radians(g.lean_deg)
        tau_pitch = TORSO_KP_NM_PER_RAD * (lean - pitch) - TORSO_KV_NMS_PER_RAD * pitch_rate
        tau_roll = ROLL_KP_NM_PER_RAD * (0.0 - roll) - ROLL_KV_NMS_PER_RAD * roll_rate
        dyaw = math.remainder(self.heading0 - s.heading, 2 * math.pi)
        tau_yaw = YAW_KP_NM_PER_RAD * dyaw - YAW_KV_NMS_PER_RAD * yaw_rate
        tau_sw = {}
        for name, i in (("flex", ih), ("abd", ia_b), ("rot", self.i_rot[sw])):
            tau_sw[name] = self._servo_torque(i, q, qd, kp, kv)
        js = self.i_hip[st]
        tgt[js] = torque_target(q[js], qd[js], tau_pitch - tau_sw["flex"], kp[js], kv[js])
        js = self.i_abd[st]
        tgt[js] = torque_target(q[js], qd[js], -SGN[st] * tau_roll + tau_sw["abd"], kp[js], kv[js])
        js = self.i_rot[st]
        tgt[js] = torque_target(q[js], qd[js], SGN[st] * tau_yaw + tau_sw["rot"], kp[js], kv[js])
        self._swing_arms(q, p_pelvis, ARM_SWING)  # arms swing opposite to the legs
        return self._clipped(kp, kv)

    def _close_angles(self, s, st, sw, t):
        """CLOSE step: swing thigh world angles that put the ankle beside the stance ankle."""
        hx, hy = _heading_frame(s, s.root_pos)
        hy += SGN[sw] * HIP_HALF_WIDTH_M
        ax_st, ay_st = _heading_frame(s, s.ankle_pos[st])
        cx, _ = _heading_frame(s, s.com)
        vx, _ = _heading_frame(s, s.com_vel)
        lead = CLOSE_CAPTURE_GAIN * (cx + vx / math.sqrt(GRAVITY / max(float(s.com[2]), 0.05)) - ax_st)
        x_goal = ax_st + max(0.0, min(CLOSE_MAX_AHEAD_M, lead - CLOSE_CAPTURE_OFFSET_M))
        y_goal = ay_st + SGN[sw] * CLOSE_WIDTH_M
        u = t - self.t_phase
        up = u < T_CLOSE_LIFT_S
        leg = self.l_thigh + self.l_shank
        h = float(s.root_pos[2]) - self.info.foot_sole_z - (CLOSE_LIFT_M if up else 0.0)
        h = max(0.5 * leg, min(0.999 * leg, h))
        ex, ey = x_goal - hx, SGN[sw] * (y_goal - hy)
        th_sag = math.atan2(ex, h)
        th_out = math.atan2(ey, h)
        r = min(0.999 * leg, math.sqrt(h * h + ex * ex))
        # knee bend that shortens the leg to r (law of cosines)
        c = (self.l_thigh ** 2 + self.l_shank ** 2 - r * r) / (2 * self.l_thigh * self.l_shank)
        knee = math.pi - math.acos(max(-1.0, min(1.0, c)))
        # the thigh leans forward by the knee's half-bend so the ankle stays on the line
        a = math.acos(max(-1.0, min(1.0, (self.l_thigh ** 2 + r * r - self.l_shank ** 2)
                                    / (2 * self.l_thigh * r))))
        return th_sag + a, th_out, knee

    def _on_strike(self, s) -> None:
        self._count_strike(s, _heading_frame(s, s.ankle_pos[OTHER[self.stance]])[0])
        self.strike_v.append(_heading_frame(s, s.com_vel)[0])
        if self.phase == "close":
            self.phase, self.t_phase = "settle", s.t
            return
        self._check_step_goal()
        self.stance = OTHER[self.stance]
        self.t_phase = self.t_step = s.t
        if self.stop_requested:
            v = _heading_frame(s, s.com_vel)[0]
            if abs(v) < STOP_SPEED_MPS or self.braking_steps >= STOP_MAX_STEPS:
                self.phase = "close"
                return
            self.braking_steps += 1
            self.gait = blend_gait(WALK_GAIT, BRAKE_GAIT, min(1.0, self.braking_steps / max(1, BRAKE_RAMP_STEPS)))
        self.phase = "lift"

    def _launch(self, s) -> Command:
        tgt = self.target
        tgt[:] = self.q_stand
        kp, kv = self.gains_double
        ax, ay = _heading_frame(s, s.ankle_mid)
        cx, cy = _heading_frame(s, s.com)
        vx, vy = _heading_frame(s, s.com_vel)
        self._launch_ankles(s, kp, kv)
        # lateral: shift the pelvis toward the first stance foot (left) with the hips, as balance does
        dy = cy - (ay + LAUNCH_SHIFT_M)
        bp = _BALANCE
        w = bp.lateral_ky_rad_per_m * dy + bp.lateral_kv_rad_s_per_m * vy
        w = max(-bp.max_hip_offset_rad, min(bp.max_hip_offset_rad, w))
        tgt[self.i_abd[LEFT]] += w
        tgt[self.i_abd[RIGHT]] -= w
        return self._launch_finish(s, vx, cx - ax, kp, kv)
