"""Shared machinery of the chair family (``sit``, ``lean-forward``, ``rise``; paper 6.1.3, 6.3).

``chair.py`` (terminator2d) and ``chair3d.py`` (skeleton3d) implement the same three closed-loop pose
controllers; this private module (the registry skips it) holds what is the same law in both: the seat and
contact tests, the conditions built from them, the seated nominal start, the ankle centre-of-pressure (COP)
law and the hip strategy, the keyframe blend, and the finite-state machines of ``sit``, ``lean-forward`` and
the keyframe-path part of ``rise``. Each family module keeps its own keyframes, gains, rates, gates,
budgets, docstrings and the geometry that differs between the plane and 3D (where the COM is relative to
the feet, whether the hip joint is over the seat, where the chair stands), and passes them in: the
geometry through the small hook methods of ``_ChairBase``, the tuned numbers as class attributes.
"""

from __future__ import annotations

import math
from typing import Callable, NamedTuple

import numpy as np

from stuntman.control import conditions as C
from stuntman.control.conditions import Condition
from stuntman.control.controller import Command, Controller, Goal, StartSpec, gain_vectors, torque_target

GRAVITY = 9.81
CONTROL_DT_S = 0.02  # the supervisor's tick (50 Hz): keyframe progress advances by rate * this per step

# --- ankle COP control (as in balance) and hip strategy --------------------------------------------------
COP_KX = 1.5  # COP beyond the COM per m of COM offset from the reference (m/m)
COP_KV = 0.35  # per m/s of COM velocity (s)
COP_MARGIN_M = 0.015  # COP kept this far inside the heel and toe contact points
TRUNK_KX = 2.0  # extra hip flexion (rad) per m of COM behind its reference (rad/m)
TRUNK_KV = 0.4  # per m/s (rad s/m)
TRUNK_MAX_RAD = 0.35
STAND_REF_AHEAD_M = 0.04  # standing COM reference ahead of the ankles (m), as in balance
CROUCH_REF_AHEAD_M = 0.0  # crouched: COM reference right over the ankles

# --- condition thresholds ----------------------------------------------------------------------------------
CHAIR_GAP_M = (-0.02, 0.15)  # seat front edge this far behind the heels (m)
SEAT_HEIGHT_RANGE_M = (0.35, 0.60)
SEATED_PELVIS_ABOVE_SEAT_M = 0.25  # hip joint at most this far above the seat top when seated
SEATED_X_MARGIN_M = 0.10  # the hip joint may be this far ahead of the seat's front edge
SEATED_COM_SPEED = 0.1  # m/s
SEATED_JOINT_SPEED = 0.3  # rad/s, mean |qd|
SEATED_TILT_DEG = 30.0
SLOW_COM_SPEED = 0.1  # m/s
FAIL_TILT_DEG = 88.0
RESIT_HEIGHT_M = 0.12  # rise: dropping back onto the seat from below this hip height (above the seat) is no failure
FAIL_PELVIS_BELOW_SEAT_M = 0.05
CAPTURE_TOLERANCE_M = 0.05
MIN_COM_HEIGHT_M = 0.05  # floor of the COM height in the pendulum frequency
STANDING_COM_SPEED = 0.3  # m/s, Appendix A (balance's pre-condition)
STANDING_TILT_DEG = 20.0  # Appendix A
STANDING_COM_ACC = 0.1  # m/s^2, Appendix A
STANDING_POSTURE_TOL_RAD = 0.1  # Appendix A
STAND_POSTURE_JOINTS = ("hip_flexion", "knee_flexion", "waist_flexion")

CHAIR_X_M = -0.35  # nominal scenes: the chair's centre (its seat front 4-4.5 cm behind the standing heels)
SEATED_ROOT_X_M = -0.31  # pelvis x of the seated nominal starts (feet under the knees, heels at the seat)


# --- sensing helpers (the same in the plane and in 3D) -----------------------------------------------------
def chair_prop(s):
    """The first chair among the scene's props, or None."""
    for p in s.props:
        if p.kind == "chair":
            return p
    return None


def seat_touch(s) -> bool:
    """The pelvis or a thigh touches something (the seat)."""
    idx = s.character.body_index
    bc = s.body_contact
    return bool(bc[idx["pelvis"]] or bc[idx["thigh_l"]] or bc[idx["thigh_r"]])


def feet_carry(s) -> bool:
    """The feet alone carry the body: a foot touches and neither the pelvis nor a thigh does."""
    return not seat_touch(s) and (s.foot_contact["l"] or s.foot_contact["r"])


def low_over_seat(s) -> bool:
    """The hips are less than ``RESIT_HEIGHT_M`` above a chair's seat (dropping back is sitting again)."""
    ch = chair_prop(s)
    return ch is not None and s.pelvis_height < ch.seat_height_m + RESIT_HEIGHT_M


def pelvis_above_seat_test(s) -> bool:
    ch = chair_prop(s)
    floor = ch.seat_height_m if ch is not None else 0.0
    return s.pelvis_height > floor - FAIL_PELVIS_BELOW_SEAT_M


def omega(s) -> float:
    """The inverted pendulum's natural frequency sqrt(g / COM height) (1/s)."""
    return math.sqrt(GRAVITY / max(float(s.com[2]), MIN_COM_HEIGHT_M))


def mean_joint_speed(s) -> float:
    return float(np.mean(np.abs(s.qd)))


# --- conditions ----------------------------------------------------------------------------------------------
slow = C.com_speed_below(SLOW_COM_SPEED)
pelvis_above_seat = Condition("pelvis_not_below_seat", "R(q)", lambda s, g: pelvis_above_seat_test(s))
joints_slow = Condition(f"mean|qd|<{SEATED_JOINT_SPEED:g}rad/s", "R(q)",
                        lambda s, g: mean_joint_speed(s) < SEATED_JOINT_SPEED)
standing_balanced = (C.feet_on_ground() & C.only_feet_touch() & C.com_in_support()
                     & C.com_speed_below(STANDING_COM_SPEED) & C.trunk_tilt_below(STANDING_TILT_DEG))
# balance's pre-conditions (Appendix A), the post-condition of rise
balance_pre = (C.com_acc_below(STANDING_COM_ACC) & C.com_speed_below(STANDING_COM_SPEED) & C.com_in_support()
               & C.posture_near("stand", STAND_POSTURE_JOINTS, STANDING_POSTURE_TOL_RAD)
               & C.trunk_tilt_below(STANDING_TILT_DEG) & C.feet_on_ground() & C.only_feet_touch())


class ChairConditions(NamedTuple):
    seated: Condition
    on_chair: Condition
    chair_behind: Condition
    no_head_torso_contact: Condition
    not_falling_forward: Condition
    not_falling_back: Condition
    common_perf: Condition  # no head/torso contact, trunk not toppled, pelvis not below the seat


def chair_conditions(over_seat: Callable, chair_behind: Callable, bad_contact: Callable,
                     not_falling_forward: Callable, not_falling_back: Callable) -> ChairConditions:
    """The family's named conditions, from the geometry tests of one character kind (each ``fn(s)``)."""
    no_contact = Condition("head_and_torso_touch_nothing", "C_e", lambda s, g: not bad_contact(s))
    return ChairConditions(
        seated=Condition("seated_on_chair", "C_e", lambda s, g: seat_touch(s) and over_seat(s)),
        on_chair=Condition("pelvis_over_chair_seat", "C_e", lambda s, g: over_seat(s)),
        chair_behind=Condition(f"chair_behind_heels({CHAIR_GAP_M[0]:g}..{CHAIR_GAP_M[1]:g}m)", "C_e",
                               lambda s, g: chair_behind(s)),
        no_head_torso_contact=no_contact,
        not_falling_forward=Condition("capture_point_not_ahead_of_toes", "C_b",
                                      lambda s, g: not_falling_forward(s)),
        not_falling_back=Condition("capture_point_not_behind_heels", "C_b", lambda s, g: not_falling_back(s)),
        common_perf=no_contact & C.trunk_tilt_below(FAIL_TILT_DEG) & pelvis_above_seat)


# --- nominal starts ------------------------------------------------------------------------------------------
def standing_start(kind: str, goal: str) -> StartSpec:
    """Standing at the origin with the chair behind (the nominal start of sit)."""
    from stuntman.sim.world import CharacterConfig, PropConfig

    return StartSpec(CharacterConfig(kind=kind, name="c0"), props=[PropConfig("chair", x=CHAIR_X_M)],
                     goal=Goal(goal))


def seated_start(kind: str, pose: dict, pitch_deg: float, goal: str) -> StartSpec:
    """Seated on the chair in ``pose`` with the pelvis pitched by ``pitch_deg``."""
    from stuntman.sim.world import CharacterConfig, PropConfig

    return StartSpec(CharacterConfig(kind=kind, name="c0", pose=pose, placement="seat", x=SEATED_ROOT_X_M,
                                     pitch_deg=pitch_deg),
                     props=[PropConfig("chair", x=CHAIR_X_M)], goal=Goal(goal))


# --- the controllers' shared machinery ---------------------------------------------------------------------
class _ChairBase(Controller):
    """Keyframe blending, ankle COP control and hip strategy. A family module's base subclasses it with
    ``stiff_gains`` / ``seated_gains`` (GainRow tables), ``_com_sagittal`` (and ``_feet_margin`` for
    lean-forward), and may extend ``_feet_balance``; a controller sets the seated nominal start's
    ``start_pose`` and ``start_pitch_deg``."""

    builtin = False
    stiff_gains: tuple
    seated_gains: tuple
    start_pose: dict | None = None  # the seated nominal start (evaluation): posture (degrees) ...
    start_pitch_deg = 0.0  # ... and pelvis pitch

    @classmethod
    def nominal_start(cls, kind: str) -> StartSpec:
        return seated_start(kind, cls.start_pose, cls.start_pitch_deg, cls.name)

    def __init__(self, info):
        super().__init__(info)
        self.idx = {n: i for i, n in enumerate(info.hinges)}
        self.i_ankle = [self.idx["ankle_dorsiflexion_l"], self.idx["ankle_dorsiflexion_r"]]
        self.i_hip = [self.idx["hip_flexion_l"], self.idx["hip_flexion_r"]]
        self.lo, self.hi = info.range_rad[:, 0], info.range_rad[:, 1]
        self.weight_n = info.mass_kg * GRAVITY
        self.cop_lo = info.foot_heel_x + COP_MARGIN_M
        self.cop_hi = info.foot_toe_x - COP_MARGIN_M
        self.stiff = gain_vectors(info, self.stiff_gains)
        self.soft = gain_vectors(info, self.seated_gains)
        self.target = np.zeros(info.nu)
        self.q_stand = info.pose_vector("stand")

    def _com_sagittal(self, s) -> tuple[float, float]:
        """COM distance ahead of the ankles (m) and its forward velocity (m/s)."""
        raise NotImplementedError

    def _feet_margin(self, s) -> float:
        """Signed distance (m) of the COM inside the feet's support (-inf unless both feet touch)."""
        raise NotImplementedError

    def _clip(self, i: int, v: float) -> float:
        return min(self.hi[i], max(self.lo[i], v))

    def _blend(self, qa, qb, f: float) -> None:
        """Targets a fraction ``f`` of the way from ``qa`` to ``qb``."""
        self.target[:] = (1 - f) * qa + f * qb

    def _ankle_cop(self, s, ref: float) -> None:
        """Ankle servo targets that realise a COP driving the COM toward ``ref`` (m ahead of the ankles)."""
        d, vd = self._com_sagittal(s)
        cop = d + COP_KX * (d - ref) + COP_KV * vd
        cop = max(self.cop_lo, min(self.cop_hi, cop))
        tau = -0.5 * self.weight_n * cop
        kp, kv = self.stiff
        for i in self.i_ankle:
            self.target[i] = self._clip(i, torque_target(s.q[i], s.qd[i], tau, kp[i], kv[i]))

    def _hip_strategy(self, s, ref: float) -> None:
        """Lean the trunk further forward (hip flexion) when the COM falls behind its reference."""
        d, vd = self._com_sagittal(s)
        extra = max(-TRUNK_MAX_RAD, min(TRUNK_MAX_RAD, TRUNK_KX * (ref - d) - TRUNK_KV * vd))
        for i in self.i_hip:
            self.target[i] = self._clip(i, self.target[i] + extra)

    def _feet_balance(self, s, ref: float) -> None:
        """Balance on the feet toward the sagittal reference ``ref`` (the ankle COP law)."""
        self._ankle_cop(s, ref)


class _SitBase(_ChairBase):
    """``sit``'s machine: ``descend`` (blend to the crouch, COM-gated) then ``settle`` (blend to the
    seated pose on seat contact). Parameters: ``crouch_pose``, ``seated_pose`` (degrees),
    ``descend_rate``, ``settle_rate`` (progress per s), ``gate_m``."""

    builtin = False
    name = "sit"
    sustaining = True  # holds the seated posture until a command
    weight = 12
    crouch_pose: dict
    seated_pose: dict
    descend_rate: float
    settle_rate: float
    gate_m: float

    @classmethod
    def nominal_start(cls, kind: str) -> StartSpec:
        return standing_start(kind, cls.name)

    def __init__(self, info):
        super().__init__(info)
        self.q_crouch = info.pose_vector(self.crouch_pose)
        self.q_seated = info.pose_vector(self.seated_pose)
        self.phase, self.lam, self.q0, self.q_end = "descend", 0.0, self.q_stand.copy(), self.q_seated

    def _may_lower(self, s, ref: float) -> bool:
        """Lowering may go on: the COM is not more than ``gate_m`` behind ``ref`` (ahead of the reference
        is fine: lowering moves the COM back)."""
        d, _ = self._com_sagittal(s)
        return d - ref > -self.gate_m

    def _seated_target(self, s):
        """The settle phase's end pose, chosen on seat contact."""
        return self.q_seated

    def on_activate(self, s) -> None:
        self.phase = "descend"
        self.lam = 0.0
        self.q0 = np.array(s.q)

    def step(self, s) -> Command:
        dt = CONTROL_DT_S
        if self.phase == "descend":
            if seat_touch(s):
                self.phase, self.lam, self.q0 = "settle", 0.0, np.array(s.q)
                self.q_end = self._seated_target(s)
            else:
                ref = (1 - self.lam) * STAND_REF_AHEAD_M + self.lam * CROUCH_REF_AHEAD_M
                if self._may_lower(s, ref):
                    self.lam = min(1.0, self.lam + self.descend_rate * dt)
                self._blend(self.q0, self.q_crouch, self.lam)
                self._hip_strategy(s, ref)
                self._feet_balance(s, ref)
                return Command("pd", self.target, *self.stiff)
        self.lam = min(1.0, self.lam + self.settle_rate * dt)
        self._blend(self.q0, self.q_end, self.lam)
        return Command("pd", self.target, *self.soft)


class _LeanForwardBase(_ChairBase):
    """``lean-forward``'s machine: blend toward the lean pose while the COM's margin inside the feet is
    below ``hold_margin``, back off beyond ``back_off_margin`` (``lean_pose`` in degrees, ``lean_rate``
    progress per s)."""

    builtin = False
    name = "lean-forward"
    sustaining = True  # holds the lean until rise (which scores higher there) takes over
    weight = 10
    lean_pose: dict
    lean_rate: float
    hold_margin: float
    back_off_margin: float

    def __init__(self, info):
        super().__init__(info)
        self.q_lean = info.pose_vector(self.lean_pose)
        self.lam, self.q0 = 0.0, self.q_stand.copy()

    def on_activate(self, s) -> None:
        self.lam = 0.0
        self.q0 = np.array(s.q)

    def step(self, s) -> Command:
        dt = CONTROL_DT_S
        margin = self._feet_margin(s)
        if margin < self.hold_margin:
            self.lam = min(1.0, self.lam + self.lean_rate * dt)
        elif margin > self.back_off_margin:
            self.lam = max(0.0, self.lam - self.lean_rate * dt)
        self._blend(self.q0, self.q_lean, self.lam)
        return Command("pd", self.target, *self.stiff)


class _RiseBase(_ChairBase):
    """``rise``'s keyframe path: ``rise_path`` [(pose, COM reference ahead of the ankles)] from
    ``self.start``, followed at progress ``self.lam`` (a family module advances it and sets ``start``)."""

    builtin = False
    name = "rise"
    sustaining = False  # a transition: standing, it hands over to balance
    weight = 12
    rise_path: tuple

    def __init__(self, info):
        super().__init__(info)
        self.path = [(info.pose_vector(pose), ref) for pose, ref in self.rise_path]

    def _follow_path(self, s) -> Command:
        """Targets and COM reference at progress ``self.lam`` along ``self.start`` -> ``self.path``
        (segment index + fraction), with the hip strategy (until the end) and the feet's balance."""
        n = len(self.path)
        seg = min(int(self.lam), n - 1)
        f = min(1.0, self.lam - seg)
        (qa, ra) = self.start if seg == 0 else self.path[seg - 1]
        (qb, rb) = self.path[seg]
        self._blend(qa, qb, f)
        ref = (1 - f) * ra + f * rb
        if self.lam < n:
            self._hip_strategy(s, ref)
        self._feet_balance(s, ref)
        return Command("pd", self.target, *self.stiff)
