"""Shared machinery of the chair family (``sit``, ``lean-forward``, ``rise``; paper 6.1.3, 6.3).

``planar.py`` (terminator2d) and ``skeleton.py`` (skeleton3d) implement the same three closed-loop pose
controllers; this common module (the registry skips it) holds what is the same law in both: the seat and
contact tests, the conditions built from them, the seated nominal start, the ankle centre-of-pressure (COP)
law and the hip strategy, the keyframe blend, and the finite-state machines of ``sit``, ``lean-forward`` and
the keyframe-path part of ``rise``, and ``ChairParams``, the tunables both share, which each family
module's params dataclass extends with its own keyframes, gains, rates, gates and geometry. Each family
module keeps its docstrings and the geometry that differs between the plane and 3D (where the COM is
relative to the feet, whether the hip joint is over the seat, where the chair stands), and passes it in
through the small hook methods of ``_ChairBase``.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Callable, NamedTuple

import numpy as np

from stuntman.control import conditions as C
from stuntman.control.conditions import Condition
from stuntman.control.controller import Command, Controller, Goal, StartSpec, gain_vectors, torque_target
from stuntman.control.laws import clamp, cop_ankle_torque_nm, cop_offset_m
from stuntman.control.params import Params
from stuntman.sim.constants import CONTROL_DT_S, GRAVITY



@dataclasses.dataclass(frozen=True)
class ChairParams(Params):
    """Tunables the chair family shares in the plane and in 3D; a family module's params dataclass extends
    it (and names its gain tables ``stiff_gains`` / ``seated_gains`` and its sit keyframes and rates
    ``sit_crouch_deg``, ``seated_deg``, ``sit_descend_rate_per_s``, ``sit_settle_rate_per_s``, ``sit_gate_m``).
    Defaults: the values it was written and tested with."""

    # --- ankle COP control (as in balance) and hip strategy ---
    cop_kx_m_per_m: float = 1.5  # COP beyond the COM per m of COM offset from the reference (m/m)
    cop_kv_s: float = 0.35  # per m/s of COM velocity (s)
    cop_margin_m: float = 0.015  # COP kept this far inside the heel and toe contact points
    trunk_kx_rad_per_m: float = 2.0  # extra hip flexion (rad) per m of COM behind its reference (rad/m)
    trunk_kv_rad_s_per_m: float = 0.4  # per m/s (rad s/m)
    trunk_max_rad: float = 0.35
    stand_ref_ahead_m: float = 0.04  # standing COM reference ahead of the ankles (m), as in balance
    crouch_ref_ahead_m: float = 0.0  # crouched: COM reference right over the ankles
    # --- condition thresholds ---
    chair_gap_m: tuple[float, float] = (-0.02, 0.15)  # seat front edge this far behind the heels (m)
    seat_height_range_m: tuple[float, float] = (0.35, 0.60)
    seated_pelvis_above_seat_m: float = 0.25  # hip joint at most this far above the seat top when seated
    seated_x_margin_m: float = 0.10  # the hip joint may be this far ahead of the seat's front edge
    seated_com_speed_m_s: float = 0.1
    seated_joint_speed_rad_s: float = 0.3  # mean |qd|
    seated_tilt_deg: float = 30.0
    slow_com_speed_m_s: float = 0.1
    fail_tilt_deg: float = 88.0
    resit_height_m: float = 0.12  # rise: dropping back onto the seat from below this hip height (above it) is no failure
    fail_pelvis_below_seat_m: float = 0.05
    capture_tolerance_m: float = 0.05
    standing_com_speed_m_s: float = 0.3  # Appendix A (balance's pre-condition)
    standing_tilt_deg: float = 20.0  # Appendix A
    standing_com_acc_m_s2: float = 0.1  # Appendix A
    standing_posture_tol_rad: float = 0.1  # Appendix A
    stand_posture_joints: tuple[str, ...] = ("hip_flexion", "knee_flexion", "waist_flexion")
    # --- sit: upright on a seat that is high for the body ---
    # once settled (the blend to the seated pose done), while the trunk still leans forward more than
    # sit_upright_tilt_deg (a short body on the 0.45 m seat: the thighs slope down to the feet and tip the
    # pelvis forward), the hip targets extend by an integral of the excess (sit_upright_rate_per_s rad per rad
    # and second, at most sit_upright_max_deg); a body that settles upright is untouched
    sit_upright_tilt_deg: float = 20.0
    sit_upright_rate_per_s: float = 1.0
    sit_upright_max_deg: float = 30.0
    # sit: the descent may go on beyond the crouch keyframe (progress up to this; 1.0 = the keyframe, the
    # targets extrapolated along the same path within the joint ranges) while the seat is not yet touched
    # (a tall body whose crouch keyframe leaves its pelvis above the fixed seat)
    sit_descend_progress_max: float = 1.2
    # lean-forward: the lean may go on beyond its keyframe (progress up to this, 1.0 = the keyframe; the
    # targets extrapolated along the same path, within the joint ranges) while the COM is not yet far enough
    # inside the feet (a tall body, whose feet stand further ahead of the seat)
    lean_progress_max: float = 1.5
    # --- nominal scenes ---
    chair_x_m: float = -0.35  # the chair's centre (its seat front 4-4.5 cm behind the standing heels)
    seated_root_x_m: float = -0.31  # pelvis x of the seated nominal starts (feet under the knees, heels at the seat)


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


def low_over_seat(s, p: ChairParams) -> bool:
    """The hips are less than ``p.resit_height_m`` above a chair's seat (dropping back is sitting again)."""
    ch = chair_prop(s)
    return ch is not None and s.pelvis_height < ch.seat_height_m + p.resit_height_m


def pelvis_above_seat_test(s, p: ChairParams) -> bool:
    ch = chair_prop(s)
    floor = ch.seat_height_m if ch is not None else 0.0
    return s.pelvis_height > floor - p.fail_pelvis_below_seat_m


def mean_joint_speed(s) -> float:
    return float(np.mean(np.abs(s.qd)))


# --- conditions ----------------------------------------------------------------------------------------------
class SharedConditions(NamedTuple):
    slow: Condition
    pelvis_above_seat: Condition
    joints_slow: Condition
    standing_balanced: Condition
    balance_pre: Condition  # balance's pre-conditions (Appendix A), the post-condition of rise


def shared_conditions(p: ChairParams) -> SharedConditions:
    """The conditions without geometry, for params ``p``."""
    return SharedConditions(
        slow=C.com_speed_below(p.slow_com_speed_m_s),
        pelvis_above_seat=Condition("pelvis_not_below_seat", "R(q)", lambda s, g: pelvis_above_seat_test(s, p)),
        joints_slow=Condition(f"mean|qd|<{p.seated_joint_speed_rad_s:g}rad/s", "R(q)",
                              lambda s, g: mean_joint_speed(s) < p.seated_joint_speed_rad_s),
        standing_balanced=(C.feet_on_ground() & C.only_feet_touch() & C.com_in_support()
                           & C.com_speed_below(p.standing_com_speed_m_s) & C.trunk_tilt_below(p.standing_tilt_deg)),
        balance_pre=(C.com_acc_below(p.standing_com_acc_m_s2) & C.com_speed_below(p.standing_com_speed_m_s)
                     & C.com_in_support()
                     & C.posture_near("stand", p.stand_posture_joints, p.standing_posture_tol_rad)
                     & C.trunk_tilt_below(p.standing_tilt_deg) & C.feet_on_ground() & C.only_feet_touch()))


class ChairConditions(NamedTuple):
    seated: Condition
    on_chair: Condition
    chair_behind: Condition
    no_head_torso_contact: Condition
    not_falling_forward: Condition
    not_falling_back: Condition
    common_perf: Condition  # no head/torso contact, trunk not toppled, pelvis not below the seat


def chair_conditions(p: ChairParams, shared: SharedConditions, over_seat: Callable, chair_behind: Callable,
                     bad_contact: Callable, not_falling_forward: Callable,
                     not_falling_back: Callable) -> ChairConditions:
    """The family's named conditions for params ``p``, from the geometry tests of one character kind (each
    ``fn(s)``, made for ``p``) and the ``shared`` conditions of ``p``."""
    no_contact = Condition("head_and_torso_touch_nothing", "C_e", lambda s, g: not bad_contact(s))
    return ChairConditions(
        seated=Condition("seated_on_chair", "C_e", lambda s, g: seat_touch(s) and over_seat(s)),
        on_chair=Condition("pelvis_over_chair_seat", "C_e", lambda s, g: over_seat(s)),
        chair_behind=Condition(f"chair_behind_heels({p.chair_gap_m[0]:g}..{p.chair_gap_m[1]:g}m)", "C_e",
                               lambda s, g: chair_behind(s)),
        no_head_torso_contact=no_contact,
        not_falling_forward=Condition("capture_point_not_ahead_of_toes", "C_b",
                                      lambda s, g: not_falling_forward(s)),
        not_falling_back=Condition("capture_point_not_behind_heels", "C_b", lambda s, g: not_falling_back(s)),
        common_perf=no_contact & C.trunk_tilt_below(p.fail_tilt_deg) & shared.pelvis_above_seat)


# --- nominal starts ------------------------------------------------------------------------------------------
def standing_start(kind: str, goal: str, p: ChairParams) -> StartSpec:
    """Standing at the origin with the chair behind (the nominal start of sit)."""
    from stuntman.sim.world import CharacterConfig, PropConfig

    return StartSpec(CharacterConfig(kind=kind, name="c0"), props=[PropConfig("chair", x=p.chair_x_m)],
                     goal=Goal(goal))


def seated_start(kind: str, pose, pitch_deg: float, goal: str, p: ChairParams) -> StartSpec:
    """Seated on the chair in ``pose`` ({joint: deg}) with the pelvis pitched by ``pitch_deg``."""
    from stuntman.sim.world import CharacterConfig, PropConfig

    return StartSpec(CharacterConfig(kind=kind, name="c0", pose=dict(pose), placement="seat",
                                     x=p.seated_root_x_m, pitch_deg=pitch_deg),
                     props=[PropConfig("chair", x=p.chair_x_m)], goal=Goal(goal))


# --- the controllers' shared machinery ---------------------------------------------------------------------
class _ChairBase(Controller):
    """Keyframe blending, ankle COP control and hip strategy. A family module's base subclasses it with
    ``params_cls`` (a ``ChairParams`` with ``stiff_gains`` / ``seated_gains`` GainRow tables),
    ``_com_sagittal`` (and ``_feet_margin`` for lean-forward), and may extend ``_feet_balance``; a
    controller with a seated nominal start sets ``_start_pose``."""

    builtin = False
    # the hanging feet's reach (``_reach_advance``): True where feet that touched once and lift again (a bounce)
    # no longer count as hanging (the 2D chair); False: any tick without a foot contact counts (the 3D chair)
    _reach_remembers_touch = False

    def _reach_advance(self, s) -> bool:
        """The reach of feet that hang from the seat, for a family whose params have ``rise_hang_s``,
        ``rise_reach_rate_deg_s`` and ``rise_reach_max_deg`` and whose controller keeps ``reach``, ``hang_s``
        (and ``touched``): while neither foot has touched the ground for ``rise_hang_s`` the ankles point the
        feet down (``reach`` grows to ``rise_reach_max_deg``) and the lean may not advance; once both feet are
        down the reach eases off. Returns whether the lean may advance."""
        p = self.params
        rate = math.radians(p.rise_reach_rate_deg_s) * CONTROL_DT_S
        if s.foot_contact["l"] or s.foot_contact["r"]:
            self.hang_s, self.touched = 0.0, True
        elif not (self._reach_remembers_touch and self.touched):
            self.hang_s += CONTROL_DT_S
        if self.hang_s <= p.rise_hang_s:
            if s.feet_on_ground:  # both down: the reach eases off again
                self.reach = max(0.0, self.reach - rate)
            return True
        self.reach = min(math.radians(p.rise_reach_max_deg), self.reach + rate)  # both feet hang: reach down
        return False

    def _apply_reach(self) -> None:
        """The reach on the ankle targets (plantarflexion)."""
        if self.reach > 0.0:
            for i in self.i_ankle:
                self.target[i] = self._clip(i, self.target[i] - self.reach)

    @classmethod
    def _start_pose(cls, p) -> tuple:
        """The seated nominal start (evaluation) for params ``p``: (posture {joint: deg}, pelvis pitch deg)."""
        raise NotImplementedError

    @classmethod
    def nominal_start(cls, kind: str) -> StartSpec:
        p = cls.default_params()
        pose, pitch_deg = cls._start_pose(p)
        return seated_start(kind, pose, pitch_deg, cls.name, p)

    def __init__(self, info, params=None):
        super().__init__(info, params)
        p = self.params
        self.idx = {n: i for i, n in enumerate(info.hinges)}
        self.i_ankle = [self.idx["ankle_dorsiflexion_l"], self.idx["ankle_dorsiflexion_r"]]
        self.i_hip = [self.idx["hip_flexion_l"], self.idx["hip_flexion_r"]]
        self.lo, self.hi = info.range_rad[:, 0], info.range_rad[:, 1]
        self.weight_n = info.mass_kg * GRAVITY
        self.cop_lo = info.foot_heel_x + p.cop_margin_m
        self.cop_hi = info.foot_toe_x - p.cop_margin_m
        self.stiff = gain_vectors(info, p.stiff_gains)
        self.soft = gain_vectors(info, p.seated_gains)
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
        p = self.params
        cop = clamp(cop_offset_m(d, vd, p.cop_kx_m_per_m, p.cop_kv_s, ref), self.cop_lo, self.cop_hi)
        tau = cop_ankle_torque_nm(cop, self.weight_n)
        kp, kv = self.stiff
        for i in self.i_ankle:
            self.target[i] = self._clip(i, torque_target(s.q[i], s.qd[i], tau, kp[i], kv[i]))

    def _hip_strategy(self, s, ref: float) -> None:
        """Lean the trunk further forward (hip flexion) when the COM falls behind its reference."""
        d, vd = self._com_sagittal(s)
        p = self.params
        extra = max(-p.trunk_max_rad,
                    min(p.trunk_max_rad, p.trunk_kx_rad_per_m * (ref - d) - p.trunk_kv_rad_s_per_m * vd))
        for i in self.i_hip:
            self.target[i] = self._clip(i, self.target[i] + extra)

    def _feet_balance(self, s, ref: float) -> None:
        """Balance on the feet toward the sagittal reference ``ref`` (the ankle COP law)."""
        self._ankle_cop(s, ref)


class _SitBase(_ChairBase):
    """``sit``'s machine: ``descend`` (blend to the crouch, COM-gated) then ``settle`` (blend to the
    seated pose on seat contact). Parameters: ``sit_crouch_deg``, ``seated_deg`` (degrees),
    ``sit_descend_rate_per_s``, ``sit_settle_rate_per_s`` (progress per s), ``sit_gate_m``."""

    builtin = False
    name = "sit"
    sustaining = True  # holds the seated posture until a command
    weight = 12

    @classmethod
    def nominal_start(cls, kind: str) -> StartSpec:
        return standing_start(kind, cls.name, cls.default_params())

    def __init__(self, info, params=None):
        super().__init__(info, params)
        p = self.params
        self.descend_rate, self.settle_rate, self.gate_m = (p.sit_descend_rate_per_s, p.sit_settle_rate_per_s,
                                                            p.sit_gate_m)
        self.q_crouch = info.pose_vector(p.sit_crouch_deg)
        self.q_seated = info.pose_vector(p.seated_deg)
        self.phase, self.lam, self.q0, self.q_end = "descend", 0.0, self.q_stand.copy(), self.q_seated
        self.i_hip_flex = [i for i, n in enumerate(info.hinges) if n.startswith("hip_flexion")]
        self.range_lo, self.range_hi = info.range_rad[:, 0].copy(), info.range_rad[:, 1].copy()
        self.hip_upright = 0.0  # the settled hips' extension (rad) toward an upright trunk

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
        self.hip_upright = 0.0

    def _upright(self, s) -> None:
        """Settled: extend the hip targets by the integral of the trunk's forward lean beyond
        ``sit_upright_tilt_deg`` (see ``ChairParams``)."""
        p = self.params
        up = s.trunk_up
        fwd = float(up[0]) * math.cos(s.heading) + float(up[1]) * math.sin(s.heading)
        pitch = math.atan2(fwd, float(up[2]))  # forward lean of the trunk (rad)
        err = pitch - math.radians(p.sit_upright_tilt_deg)
        self.hip_upright = min(math.radians(p.sit_upright_max_deg),
                               max(0.0, self.hip_upright + p.sit_upright_rate_per_s * err * CONTROL_DT_S))
        if self.hip_upright > 0.0:
            for i in self.i_hip_flex:
                self.target[i] = min(self.range_hi[i], max(self.range_lo[i], self.target[i] - self.hip_upright))

    def step(self, s) -> Command:
        dt = CONTROL_DT_S
        if self.phase == "descend":
            if seat_touch(s):
                self.phase, self.lam, self.q0 = "settle", 0.0, np.array(s.q)
                self.q_end = self._seated_target(s)
            else:
                p = self.params
                f = min(1.0, self.lam)  # beyond the keyframe the COM reference stays the crouch's
                ref = (1 - f) * p.stand_ref_ahead_m + f * p.crouch_ref_ahead_m
                if self._may_lower(s, ref):
                    self.lam = min(p.sit_descend_progress_max, self.lam + self.descend_rate * dt)
                self._blend(self.q0, self.q_crouch, self.lam)
                if self.lam > 1.0:  # beyond the keyframe: the extrapolated targets stay inside the joint ranges
                    np.clip(self.target, self.range_lo, self.range_hi, out=self.target)
                self._hip_strategy(s, ref)
                self._feet_balance(s, ref)
                return Command("pd", self.target, *self.stiff)
        self.lam = min(1.0, self.lam + self.settle_rate * dt)
        self._blend(self.q0, self.q_end, self.lam)
        if self.lam >= 1.0 and self.params.sit_upright_rate_per_s > 0.0:
            self._upright(s)
        return Command("pd", self.target, *self.soft)


class _LeanForwardBase(_ChairBase):
    """``lean-forward``'s machine: blend toward the lean pose while the COM's margin inside the feet is
    below ``hold_margin``, back off beyond ``back_off_margin`` (``lean_pose`` in degrees, ``lean_rate``
    progress per s), as a family module's ``_lean_settings`` picks them from the params."""

    builtin = False
    name = "lean-forward"
    sustaining = True  # holds the lean until rise (which scores higher there) takes over
    weight = 10

    @staticmethod
    def _lean_settings(p) -> tuple:
        """(lean_pose {joint: deg}, lean_rate per s, hold_margin m, back_off_margin m) of params ``p``."""
        raise NotImplementedError

    def __init__(self, info, params=None):
        super().__init__(info, params)
        lean_pose, self.lean_rate, self.hold_margin, self.back_off_margin = self._lean_settings(self.params)
        self.q_lean = info.pose_vector(lean_pose)
        self.range_lo, self.range_hi = info.range_rad[:, 0].copy(), info.range_rad[:, 1].copy()
        self.lam, self.q0 = 0.0, self.q_stand.copy()

    def on_activate(self, s) -> None:
        self.lam = 0.0
        self.q0 = np.array(s.q)

    def _lean_inputs(self, s) -> tuple[float, bool]:
        """(the COM's margin the lean is held at, whether the lean may advance this tick); a family module
        may measure the margin otherwise or pause the lean (feet that hang from the seat reach down first)."""
        return self._feet_margin(s), True

    def _beyond_keyframe(self) -> None:
        """Targets beyond the keyframe (progress above 1), before they are clipped to the joint ranges."""

    def _finish_targets(self) -> None:
        """Last changes to the tick's targets (the feet's reach)."""

    def step(self, s) -> Command:
        dt = CONTROL_DT_S
        margin, may_lean = self._lean_inputs(s)
        if margin < self.hold_margin:
            if may_lean:
                self.lam = min(self.params.lean_progress_max, self.lam + self.lean_rate * dt)
        elif margin > self.back_off_margin:
            self.lam = max(0.0, self.lam - self.lean_rate * dt)
        self._blend(self.q0, self.q_lean, self.lam)
        if self.lam > 1.0:  # beyond the keyframe: the extrapolated targets stay inside the joint ranges
            self._beyond_keyframe()
            np.clip(self.target, self.range_lo, self.range_hi, out=self.target)
        self._finish_targets()
        return Command("pd", self.target, *self.stiff)


class _RiseBase(_ChairBase):
    """``rise``'s keyframe path: ``_rise_path(params)`` [(pose, COM reference ahead of the ankles)] from
    ``self.start``, followed at progress ``self.lam`` (a family module advances it and sets ``start``)."""

    builtin = False
    name = "rise"
    sustaining = False  # a transition: standing, it hands over to balance
    weight = 12

    @staticmethod
    def _rise_path(p) -> tuple:
        """((pose name or {joint: deg}, COM reference ahead of the ankles m), ...) of params ``p``."""
        raise NotImplementedError

    def __init__(self, info, params=None):
        super().__init__(info, params)
        self.path = [(info.pose_vector(pose), ref) for pose, ref in self._rise_path(self.params)]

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
