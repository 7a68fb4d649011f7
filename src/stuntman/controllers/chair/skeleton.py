"""The 3D chair family on skeleton3d: ``sit`` [StandToSit], ``lean-forward`` and ``rise`` [BendToStand]
(paper 6.1.3, Fig. 7; 6.3).

Sitting down on a chair behind the character and rising from it again, as in the paper's sequence
balance -> sit -> rise -> balance. Both are closed-loop pose controllers: the joint targets move along a
path of keyframes (the poses of ``Chair3DParams``) at a bounded rate, and the progress along the path is gated
by the sensed centre of mass (COM) relative to the feet, so the body only goes on lowering (or rising)
while the COM stays where the feet can hold it. While the feet carry the weight the ankles work as in
``balance``: each tick they realise a centre of pressure (COP) inside the feet that drives the COM toward a
reference point over the feet (sagittal plane), a hip strategy adds trunk lean when the COM falls behind
that reference, and in the frontal plane hip ab/adduction shifts the pelvis over the feet while the
inversion joints place a clamped lateral COP under each foot (``balance``'s frontal-plane strategy). The
feet stay where they stood, about hip width apart.

Geometry is taken in the character's heading frame (``Sensors.heading``): forward d, left l, relative to
the midpoint of the ankle joints. The chair faces the character's heading with its seat behind the heels
(``PropConfig("chair", x=-0.35)`` for a character standing at the origin facing +x: the seat's front edge
4.5 cm behind the heels, seat top 0.45 m). The lean forward before the rise is folded into ``rise`` (its
first phase, ended by the COM's position over the feet, not by time), so "sit" then "rise" is the whole
sequence; as in 2D, ``lean-forward`` can also be commanded on its own while seated: it leans until the COM
is over the feet and holds there, and ``rise`` (weight 12, no command needed when the COM is over the
feet) then takes over from it (weight 10) by itself: balance -> sit -> lean-forward -> rise -> balance.
"""

from __future__ import annotations

import dataclasses
import math
from typing import NamedTuple

import numpy as np

from stuntman.control import conditions as C
from stuntman.control.conditions import Condition
from stuntman.control.controller import Command, GainRow, torque_target
from stuntman.control.laws import clamp, cop_offset_m
from stuntman.control.params import FrozenMap
from stuntman.controllers.chair import common as K
from stuntman.sim.constants import CONTROL_DT_S

CHARACTERS = ("skeleton3d",)


@dataclasses.dataclass(frozen=True)
class Chair3DParams(K.ChairParams):
    """Tunables of the chair family on skeleton3d (``sit``, ``lean-forward``, ``rise``; one dataclass, each
    controller loads its own file ``<name>-3d.json``), with the shared ones of ``ChairParams`` (the ankle COP
    law ``cop_*``, the hip strategy ``trunk_*``, the condition thresholds and the nominal scene).
    Defaults: the values they were written and tested with."""

    # --- keyframes (degrees; positive = the named anatomical motion; joints not listed are 0) ---
    # Crouched over the feet with the thighs at the seat: shanks forward, trunk leaning forward, arms reaching
    # forward (shoulder flexion 80, abduction 8, elbow 20) so the COM stays over the feet while the hips go
    # back and down.
    sit_crouch_deg: FrozenMap = FrozenMap({"ankle_dorsiflexion": 20.0, "knee_flexion": 105.0, "hip_flexion": 110.0,
                                           "waist_flexion": 25.0, "shoulder_flexion": 80.0,
                                           "shoulder_abduction": 8.0, "elbow_flexion": 20.0})
    # Seated upright, trunk a little forward, hands on the thighs. The thighs rest level on the seat, where the
    # feet would hang a centimetre or two above the floor (seat 0.45 m; shank and foot 0.50 m): the shanks
    # tuck slightly back and the feet point so that the balls of the feet rest on the floor.
    seated_deg: FrozenMap = FrozenMap({"ankle_dorsiflexion": -15.0, "knee_flexion": 100.0, "hip_flexion": 92.0,
                                       "waist_flexion": 8.0, "shoulder_flexion": 30.0, "shoulder_abduction": 10.0,
                                       "elbow_flexion": 60.0})
    # The rise path (``rise_path(p)``): lean the trunk forward over the feet (knees tucked, arms forward), then
    # extend through the mid and high keyframes (COM references ahead of the ankles, m) to ``stand``.
    rise_lean_deg: FrozenMap = FrozenMap({"ankle_dorsiflexion": 20.0, "knee_flexion": 105.0, "hip_flexion": 125.0,
                                          "waist_flexion": 15.0, "shoulder_flexion": 110.0,
                                          "shoulder_abduction": 8.0, "elbow_flexion": 10.0})
    rise_mid_deg: FrozenMap = FrozenMap({"ankle_dorsiflexion": 17.0, "knee_flexion": 75.0, "hip_flexion": 105.0,
                                         "waist_flexion": 10.0, "shoulder_flexion": 110.0,
                                         "shoulder_abduction": 8.0, "elbow_flexion": 10.0})
    rise_mid_ref_m: float = 0.030
    rise_high_deg: FrozenMap = FrozenMap({"ankle_dorsiflexion": 12.0, "knee_flexion": 45.0, "hip_flexion": 62.0,
                                          "waist_flexion": 5.0, "shoulder_flexion": 60.0,
                                          "shoulder_abduction": 10.0, "elbow_flexion": 12.0})
    rise_high_ref_m: float = 0.036
    seated_start_pitch_deg: float = 0.0  # pelvis pitch of the seated nominal start (in the seated_deg posture)
    # --- gains (per N m of strength) ---
    stiff_gains: tuple[GainRow, ...] = (GainRow("*", 4.0, 0.15), GainRow("ankle_dorsiflexion", 2.0, 0.10),
                                        GainRow("ankle_inversion", 2.0, 0.10))
    seated_gains: tuple[GainRow, ...] = (GainRow("*", 4.0, 0.15), GainRow("knee_flexion", 1.0, 0.08),
                                         GainRow("ankle_dorsiflexion", 1.0, 0.08),
                                         GainRow("ankle_inversion", 1.0, 0.08), GainRow("shoulder_flexion", 1.0, 0.08),
                                         GainRow("elbow_flexion", 1.0, 0.08))
    # --- rates and gates ---
    sit_descend_rate_per_s: float = 0.6  # keyframe progress per second while lowering (about 1.7 s down)
    sit_settle_rate_per_s: float = 0.5
    rise_lean_rate_per_s: float = 0.8  # the lean phase (seated, trunk forward over the feet)
    rise_rate_per_s: float = 1.0  # per keyframe segment of the extension
    lean_done_margin_m: float = 0.015  # the lean ends once the COM is this far inside the feet's area
    lean_hold_margin_m: float = 0.025  # lean-forward leans on until the COM is this far inside the feet ...
    lean_back_off_margin_m: float = 0.06  # ... and straightens a little if it runs further than this
    sit_gate_m: float = 0.04  # lowering pauses while the COM is further than this behind its reference (m) ...
    sit_lateral_gate_m: float = 0.04  # ... or the sideways capture point further than this from the feet's middle
    rise_gate_m: float = 0.02  # rising pauses unless the COM and the capture point are this far inside the feet
    # the lean of rise and of lean-forward on a seat that is high for the body (its feet hang a centimetre or two
    # above the floor): once neither foot has touched the ground for rise_hang_s, the lean does not advance and
    # the ankles point the feet further down (an integral at rise_reach_rate_deg_s, at most rise_reach_max_deg;
    # it eases off at the same rate once both feet are down); a body whose feet rest on the floor is untouched
    rise_hang_s: float = 0.1
    rise_reach_rate_deg_s: float = 40.0
    rise_reach_max_deg: float = 30.0
    # rise's lean beyond its keyframe (progress above 1.0, up to lean_progress_max, while the COM is not yet over
    # the feet: a tall body, whose feet stand further ahead of the seat): besides the extrapolated path these
    # joints move on by this much per unit of progress (deg): the trunk bends further and the feet tuck back
    rise_lean_beyond_deg: FrozenMap = FrozenMap({"waist_flexion": 40.0})
    # lean-forward's lean beyond its keyframe: the same, its own amounts (deg per unit of progress beyond 1.0)
    lean_forward_beyond_deg: FrozenMap = FrozenMap({"waist_flexion": 20.0})
    # rise's extension when a shank touches something (a short body, whose calves meet the seat's front edge as
    # the knees straighten): the knee targets stay flexed by an integral at rise_clear_rate_deg_s (at most
    # rise_clear_max_deg, inside balance's posture tolerance), which keeps the shanks forward, off the edge
    rise_clear_rate_deg_s: float = 20.0
    rise_clear_max_deg: float = 10.0
    # --- frontal plane (the sagittal ankle COP law and hip strategy: ChairParams) ---
    lateral_ky_rad_per_m: float = 3.0  # hip ab/adduction offset per m of lateral COM offset (rad/m), as in balance
    lateral_kv_rad_s_per_m: float = 0.8  # per m/s
    max_hip_offset_rad: float = 0.25
    lateral_cop_ky_m_per_m: float = 2.0  # lateral COP beyond the COM per m of lateral COM offset (m/m)
    lateral_cop_kv_s: float = 0.5  # per m/s (s)
    lateral_cop_max_m: float = 0.03  # lateral COP under each foot within this of the ankle
    # --- condition thresholds (the shared ones: ChairParams) ---
    chair_lateral_m: float = 0.12  # the chair's centre within this of the ankle midpoint sideways
    chair_facing_tol_deg: float = 30.0  # the chair faces the character's heading within this
    seat_half_m: float = 0.22  # the chair prop's seat half-size (m)
    backrest_front_x_m: float = -0.18  # the backrest's front face lies behind this (chair frame, from its centre; m)
    backrest_tol_m: float = 0.03
    foot_half_width_m: float = 0.03  # a foot's sole reaches this far sideways beyond its ankle joint


def rise_path(p: Chair3DParams) -> tuple:
    """``rise``'s extension path after the lean: ((pose, COM reference ahead of the ankles m), ...)."""
    return ((p.rise_mid_deg, p.rise_mid_ref_m), (p.rise_high_deg, p.rise_high_ref_m), ("stand", p.stand_ref_ahead_m))


# --- sensing helpers ---------------------------------------------------------------------------------------
def _heading_rel(s, x: float, y: float) -> tuple[float, float]:
    """(forward, left) of a world point relative to the ankle midpoint, in the heading frame."""
    c, sn = math.cos(s.heading), math.sin(s.heading)
    ex, ey = x - float(s.ankle_mid[0]), y - float(s.ankle_mid[1])
    return c * ex + sn * ey, -sn * ex + c * ey


def _com_rel(s) -> tuple[float, float, float, float]:
    """COM (d, l) relative to the ankle midpoint and its velocity (vd, vl), heading frame."""
    c, sn = math.cos(s.heading), math.sin(s.heading)
    d, l = _heading_rel(s, float(s.com[0]), float(s.com[1]))
    vx, vy = float(s.com_vel[0]), float(s.com_vel[1])
    return d, l, c * vx + sn * vy, -sn * vx + c * vy


def _seat_frame(ch, x: float, y: float) -> tuple[float, float]:
    """A world point in the chair's frame (forward = toward the seat's front edge, left)."""
    a = math.radians(ch.yaw_deg)
    c, sn = math.cos(a), math.sin(a)
    ex, ey = x - ch.x, y - ch.y
    return c * ex + sn * ey, -sn * ex + c * ey


def _over_seat(s, p: Chair3DParams) -> bool:
    """The hip joint is just above a chair's seat and over it (touching or not)."""
    ch = K.chair_prop(s)
    if ch is None:
        return False
    fx, fy = _seat_frame(ch, float(s.root_pos[0]), float(s.root_pos[1]))
    return (ch.seat_height_m < s.pelvis_height < ch.seat_height_m + p.seated_pelvis_above_seat_m
            and -p.seat_half_m < fx < p.seat_half_m + p.seated_x_margin_m and abs(fy) < p.seat_half_m)


def _chair_behind(s, p: Chair3DParams) -> bool:
    """A chair whose seat's front edge lies just behind the heels, facing the character's way."""
    ch = K.chair_prop(s)
    if ch is None or not (p.seat_height_range_m[0] < ch.seat_height_m < p.seat_height_range_m[1]):
        return False
    a = math.radians(ch.yaw_deg)
    front_x, front_y = ch.x + p.seat_half_m * math.cos(a), ch.y + p.seat_half_m * math.sin(a)
    d, l = _heading_rel(s, front_x, front_y)
    gap = s.info.foot_heel_x - d  # how far the front edge is behind the heels
    facing = math.cos(s.heading - a) > math.cos(math.radians(p.chair_facing_tol_deg))
    return facing and p.chair_gap_m[0] < gap < p.chair_gap_m[1] and abs(l) < p.chair_lateral_m


def _on_backrest(s, pts, p: Chair3DParams) -> bool:
    """Every contact point lies on the chair's backrest (leaning back on it while seated)."""
    ch = K.chair_prop(s)
    if ch is None or not pts:
        return False
    for pt in pts:
        fx, fy = _seat_frame(ch, pt[0], pt[1])
        if not (fx < p.backrest_front_x_m and abs(fy) < p.seat_half_m + p.backrest_tol_m
                and pt[2] > ch.seat_height_m):
            return False
    return True


def _bad_contact(s, p: Chair3DParams) -> bool:
    """The head or the torso touches something (the torso leaning on the backrest excepted)."""
    idx = s.character.body_index
    if s.body_contact[idx["head"]]:
        return True
    return bool(s.body_contact[idx["torso"]]) and not _on_backrest(s, s.contact_points.get("torso", ()), p)


def _capture_d(s) -> float:
    """Forward position of the capture point relative to the ankle midpoint (m)."""
    d, _, vd, _ = _com_rel(s)
    return d + vd / s.omega0


def _not_falling_forward(s, p: Chair3DParams) -> bool:
    """While the feet alone carry the body: the capture point is not beyond the toes (foot geometry)."""
    if not K.feet_carry(s):
        return True
    return _capture_d(s) < s.info.foot_toe_x + p.capture_tolerance_m


def _not_falling_back(s, p: Chair3DParams) -> bool:
    """While the feet alone carry the body and the pelvis is well above the seat: the capture point is not
    behind the heels (lower down, dropping back means sitting down again, from where rise goes on)."""
    if not K.feet_carry(s) or K.low_over_seat(s, p):
        return True
    return _capture_d(s) > s.info.foot_heel_x - p.capture_tolerance_m


def _not_falling_sideways(s, p: Chair3DParams) -> bool:
    """While the feet alone carry the body: the capture point stays within the feet's outer edges (the
    ankles plus ``foot_half_width_m``) by ``capture_tolerance_m``."""
    if not K.feet_carry(s):
        return True
    _, l, _, vl = _com_rel(s)
    return abs(l + vl / s.omega0) < 0.5 * _stance_width(s) + p.foot_half_width_m + p.capture_tolerance_m


def _stance_width(s) -> float:
    al, ar = s.ankle_pos["l"], s.ankle_pos["r"]
    return math.hypot(al[0] - ar[0], al[1] - ar[1])


def _stance_margin(s) -> float:
    """``_feet_margin`` from the ankle positions alone, whichever feet touch."""
    d, l, _, _ = _com_rel(s)
    return min(d - s.info.foot_heel_x, s.info.foot_toe_x - d, 0.5 * _stance_width(s) - abs(l))


def _feet_margin(s) -> float:
    """Signed distance (m) of the COM's projection inside the feet's area: along the heading between the
    heels and the toes, sideways between the ankles (from the ankle positions and the foot geometry, so
    heels not yet pressed down onto the floor, which leave only the toes' contacts in the support polygon,
    do not move it); -inf unless both feet touch the ground."""
    if not s.feet_on_ground:
        return -math.inf
    d, l, _, _ = _com_rel(s)
    return min(d - s.info.foot_heel_x, s.info.foot_toe_x - d, 0.5 * _stance_width(s) - abs(l))


def _capture_margin_feet(s) -> float:
    """The same for the capture point (COM + velocity / omega0)."""
    if not s.feet_on_ground:
        return -math.inf
    d, l, vd, vl = _com_rel(s)
    omega = s.omega0
    d, l = d + vd / omega, l + vl / omega
    return min(d - s.info.foot_heel_x, s.info.foot_toe_x - d, 0.5 * _stance_width(s) - abs(l))


class Chair3DConditions(NamedTuple):
    seated: Condition
    on_chair: Condition
    chair_behind: Condition
    com_over_feet: Condition
    common_perf: Condition  # no head/torso contact (but the backrest), trunk not toppled, pelvis not below the
    # seat, capture point not ahead of the toes nor beside the feet
    not_falling_back: Condition
    shared: K.SharedConditions


def family_conditions(p: Chair3DParams) -> Chair3DConditions:
    """The family's named conditions on skeleton3d for params ``p``."""
    sh = K.shared_conditions(p)
    k = K.chair_conditions(p, sh, lambda s: _over_seat(s, p), lambda s: _chair_behind(s, p),
                           lambda s: _bad_contact(s, p), lambda s: _not_falling_forward(s, p),
                           lambda s: _not_falling_back(s, p))
    com_over_feet = Condition(f"com_over_feet(margin>{p.lean_done_margin_m:g}m)", "C_b",
                              lambda s, g: _feet_margin(s) > p.lean_done_margin_m)
    not_falling_sideways = Condition("capture_point_not_beside_feet", "C_b",
                                     lambda s, g: _not_falling_sideways(s, p))
    return Chair3DConditions(seated=k.seated, on_chair=k.on_chair, chair_behind=k.chair_behind,
                             com_over_feet=com_over_feet,
                             common_perf=k.common_perf & k.not_falling_forward & not_falling_sideways,
                             not_falling_back=k.not_falling_back, shared=sh)


def sit_conditions(p: Chair3DParams) -> tuple[Condition, Condition, Condition, Condition]:
    """(pre, post, perf, budget_lifted_by) of ``sit`` on skeleton3d for params ``p``."""
    k = family_conditions(p)
    pre = C.commanded("sit") & k.shared.standing_balanced & k.chair_behind
    post = (k.seated & C.feet_on_ground() & C.com_speed_below(p.seated_com_speed_m_s) & k.shared.joints_slow
            & C.trunk_tilt_below(p.seated_tilt_deg))
    return pre, post, k.common_perf, k.seated  # the budget bounds the way down only


def lean_forward_conditions(p: Chair3DParams) -> tuple[Condition, Condition, Condition, Condition]:
    """(pre, post, perf, budget_lifted_by) of ``lean-forward`` on skeleton3d for params ``p``."""
    k = family_conditions(p)
    pre = C.commanded("lean-forward") & k.seated & k.shared.slow
    post = k.seated & C.feet_on_ground() & k.com_over_feet & k.shared.slow
    return pre, post, k.common_perf & k.on_chair, post  # the budget bounds the way into the lean only


def rise_conditions(p: Chair3DParams) -> tuple[Condition, Condition, Condition, None]:
    """(pre, post, perf, budget_lifted_by) of ``rise`` on skeleton3d for params ``p``."""
    k = family_conditions(p)
    pre = k.seated & k.shared.slow & (C.commanded("rise") | (C.feet_on_ground() & k.com_over_feet))
    return pre, k.shared.balance_pre, k.common_perf & k.not_falling_back, None


def _beyond_vector(info, m) -> np.ndarray:
    """A ``*_beyond_deg`` map as a per-hinge vector (rad; a name without side applies to both sides)."""
    return np.array([math.radians(m.get(n, m.get(n.removesuffix("_l").removesuffix("_r"), 0.0)))
                     for n in info.hinges])


# --- the controllers ---------------------------------------------------------------------------------------
class _Chair3DController(K._ChairBase):
    """Shared machinery (chair.common) in the heading frame, plus frontal-plane balance and a time budget
    that a holding posture may lift."""

    builtin = False
    characters = CHARACTERS
    # while this physical condition holds the time budget no longer applies (a sustaining controller
    # holding its posture); None: the budget always applies
    budget_lifted_by: Condition | None = None
    params_cls = Chair3DParams

    @classmethod
    def _start_pose(cls, p) -> tuple:
        return p.seated_deg, p.seated_start_pitch_deg  # seated upright, as sit leaves the body

    def _budget_ok(self, s, t: float) -> bool:
        return t <= self.time_budget_s or (self.budget_lifted_by is not None and self.budget_lifted_by.holds(s))

    def expected_performance(self, s, t: float) -> bool:
        return self._budget_ok(s, t) and self.perf.holds(s, None)

    def why_failed(self, s, t: float) -> str:
        if not self._budget_ok(s, t):
            return f"time budget {self.time_budget_s:g}s exceeded"
        failed = self.perf.failed(s, None)
        return "expected performance failed: " + (", ".join(failed) if failed else "unspecified")

    def __init__(self, info, params=None):
        super().__init__(info, params)
        p = self.params
        if p != Chair3DParams():  # the class-level conditions are those of the defaults
            owner = next(c for c in type(self).__mro__ if c in _CONDITIONS)
            *built, lifted_by = _CONDITIONS[owner](p)
            self.adopt_conditions(owner, tuple(built))
            if type(self).budget_lifted_by is owner.budget_lifted_by:
                self.budget_lifted_by = lifted_by
        self.i_abd = [self.idx["hip_abduction_l"], self.idx["hip_abduction_r"]]
        self.i_inv = [self.idx["ankle_inversion_l"], self.idx["ankle_inversion_r"]]
        self.reach = 0.0  # the ankles' extra plantarflexion (rad) reaching hanging feet down to the floor
        self.hang_s = 0.0  # how long (s) neither foot has touched the ground

    def _reach_update(self, s) -> bool:
        """Update the feet's reach (``rise_hang_s``, ``rise_reach_*``); True while the lean may advance (a foot
        touches, or has touched within ``rise_hang_s``)."""
        return self._reach_advance(s)  # (chair.common)

    def _com_sagittal(self, s) -> tuple[float, float]:
        d, _, vd, _ = _com_rel(s)
        return d, vd

    def _feet_margin(self, s) -> float:
        return _feet_margin(s)

    def _feet_balance(self, s, ref: float) -> None:
        self._ankle_cop(s, ref)
        self._frontal(s)

    def _frontal(self, s) -> None:
        """balance's frontal-plane strategy: hip ab/adduction shifts the pelvis over the feet, the
        inversion joints place a clamped lateral COP under each foot."""
        _, l, _, vl = _com_rel(s)
        p = self.params
        w = max(-p.max_hip_offset_rad,
                min(p.max_hip_offset_rad, p.lateral_ky_rad_per_m * l + p.lateral_kv_rad_s_per_m * vl))
        for sign, i in ((1.0, self.i_abd[0]), (-1.0, self.i_abd[1])):
            self.target[i] = self._clip(i, self.target[i] + sign * w)
        cop_y = clamp(cop_offset_m(l, vl, p.lateral_cop_ky_m_per_m, p.lateral_cop_kv_s),
                      -p.lateral_cop_max_m, p.lateral_cop_max_m)
        tau = 0.5 * self.weight_n * cop_y
        kp, kv = self.stiff
        for sign, i in ((1.0, self.i_inv[0]), (-1.0, self.i_inv[1])):
            self.target[i] = self._clip(i, torque_target(s.q[i], s.qd[i], sign * tau, kp[i], kv[i]))


class Sit3D(_Chair3DController, K._SitBase):
    """``sit`` [StandToSit] on skeleton3d: sit down on a chair behind the character.

    Description
        ``descend``: the targets blend from the current posture to ``sit_crouch_deg`` (hips, knees and
        ankles flex, the trunk leans forward, arms reach forward) at ``sit_descend_rate_per_s``; the ankles
        keep the COM at a reference that moves from ahead of the ankles (standing) to over them
        (crouched), the hip strategy adds lean if it falls behind, the frontal-plane strategy keeps the COM
        between the feet, and lowering pauses while the COM is more than ``sit_gate_m`` behind the
        reference, or while the sideways capture point is more than ``sit_lateral_gate_m`` off the feet's
        middle. On contact of the pelvis or a thigh with the seat it ``settle``s: the targets blend to the
        seated pose (``seated_deg``: trunk up, hands on the thighs, the balls of the feet on the floor) with
        softer legs and arms. It keeps holding the seated posture (sustaining) until a command.

    Pre-conditions
        ``R(q_t)``: commanded ("sit"). ``C_b``/``C_e``/``R(q)``: balanced standing (both feet on the ground
        and nothing else touching, COM inside the support, |COM vel| < 0.3 m/s, trunk within 20 deg).
        ``C_e``: a chair behind, facing the same way: its seat's front edge ``chair_gap_m`` behind the
        heels, its centre within ``chair_lateral_m`` sideways, seat top within ``seat_height_range_m``.

    Post-conditions
        Seated (pelvis or a thigh touching, the hip joint over the seat and less than
        ``seated_pelvis_above_seat_m`` above it), both feet on the floor, |COM vel| < ``seated_com_speed_m_s``,
        mean joint speed below ``seated_joint_speed_rad_s``, trunk within ``seated_tilt_deg`` of vertical.

    Expected performance (failure test)
        Fails when, with the feet alone carrying the body, the capture point runs more than
        ``capture_tolerance_m`` ahead of the toes or beside the feet (dropping back is the goal), when
        the head or torso touches anything (but the chair's backrest), the trunk tilts beyond
        ``fail_tilt_deg``, the pelvis drops below the seat (missed the chair), or after ``time_budget_s``
        without being seated (once seated, sit holds the posture for as long as it is left in control).

    Parameters
        ``Chair3DParams`` (file ``sit-3d.json``): ``sit_crouch_deg``, ``seated_deg``,
        ``sit_descend_rate_per_s``, ``sit_settle_rate_per_s``, ``sit_gate_m``, ``sit_lateral_gate_m``,
        ``stiff_gains``, ``seated_gains``, ``cop_*``, ``trunk_*``, ``lateral_*``.

    Source
        Paper section 6.1.3 (sitting, Fig. 7) and 6.3.
    """

    builtin = True
    params_name = "sit-3d"  # chair's Sit (terminator2d) is also "sit"
    time_budget_s = 6.0
    eval_horizon_s = 6.0

    # budget_lifted_by: seated (the budget bounds the way down only; seated, it holds until a command)
    pre, post, perf, budget_lifted_by = sit_conditions(Chair3DParams())

    def _may_lower(self, s, ref: float) -> bool:
        """As in 2D, and only while the sideways capture point is near the feet's middle."""
        d, l, _, vl = _com_rel(s)
        p = self.params
        steady = abs(l + vl / s.omega0) < p.sit_lateral_gate_m  # sideways capture point near the middle
        return d - ref > -p.sit_gate_m and steady  # ahead of the reference is fine: lowering moves it back


class LeanForward3D(_Chair3DController, K._LeanForwardBase):
    """``lean-forward`` on skeleton3d: seated, lean the trunk forward until the COM is over the feet.

    Description
        The targets blend from the seated posture toward ``rise_lean_deg`` (hips flex, arms forward, knees
        tucked so the feet come down under the knees). The progress is closed-loop on the COM's margin
        inside the feet's area (heels to toes, between the ankles): it advances while the margin is below
        ``lean_hold_margin_m``, stops there and backs off beyond ``lean_back_off_margin_m``, so it holds
        the lean (sustaining) until ``rise`` takes over. While both feet hang above the floor (a short body on
        the seat: neither foot touching for ``rise_hang_s``) it does not lean on but points the feet down
        (``rise_reach_*``, as ``rise``) until they touch; while they reach and are not both down, the margin
        it holds at is the COM's inside the stance (ankle positions). Beyond its keyframe (a tall body) the trunk bends on
        by ``lean_forward_beyond_deg`` (as ``rise`` by ``rise_lean_beyond_deg``).

    Pre-conditions
        ``R(q_t)``: commanded ("lean-forward"). ``C_e``: seated. ``C_b``: |COM vel| < ``slow_com_speed_m_s``.

    Post-conditions
        Seated, both feet on the ground, the COM ``lean_done_margin_m`` inside the feet's area, |COM vel| <
        ``slow_com_speed_m_s`` (``rise``'s pre-condition without a command).

    Expected performance (failure test)
        Fails when the pelvis leaves the chair (no longer over the seat and just above it), when the
        capture point runs ahead of the toes or beside the feet while the feet alone carry the body, when
        the head or torso touches anything (but the backrest), the trunk tilts beyond ``fail_tilt_deg``,
        or after ``time_budget_s`` without reaching the lean (once there it holds it).

    Parameters
        ``Chair3DParams`` (file ``lean-forward-3d.json``): ``rise_lean_deg``, ``rise_lean_rate_per_s``,
        ``lean_hold_margin_m``, ``lean_back_off_margin_m``, ``lean_progress_max``, ``rise_hang_s``,
        ``rise_reach_*``, ``lean_forward_beyond_deg``, ``stiff_gains``.

    Source
        Paper section 6.3 (the 2D sequence's lean-forward).
    """

    builtin = True
    params_name = "lean-forward-3d"  # chair's LeanForward (terminator2d) is also "lean-forward"
    time_budget_s = 4.0
    eval_horizon_s = 4.0

    # budget_lifted_by: post (the budget bounds the way into the lean only; leaned over the feet it holds)
    pre, post, perf, budget_lifted_by = lean_forward_conditions(Chair3DParams())

    @staticmethod
    def _lean_settings(p) -> tuple:
        return p.rise_lean_deg, p.rise_lean_rate_per_s, p.lean_hold_margin_m, p.lean_back_off_margin_m

    def __init__(self, info, params=None):
        super().__init__(info, params)
        self.q_beyond = _beyond_vector(info, self.params.lean_forward_beyond_deg)

    def on_activate(self, s) -> None:
        super().on_activate(s)
        self.reach, self.hang_s = 0.0, 0.0

    def _lean_inputs(self, s) -> tuple[float, bool]:
        """``_LeanForwardBase``'s lean does not advance while both feet hang (they reach down)."""
        margin = self._feet_margin(s)
        if self.reach > 0.0 and margin == -math.inf:  # feet reaching down, not both on the floor yet: the lean
            margin = _stance_margin(s)  # holds once the COM is over the stance they will stand on
        return margin, self._reach_update(s)

    def _beyond_keyframe(self) -> None:
        self.target += (self.lam - 1.0) * self.q_beyond

    def _finish_targets(self) -> None:
        self._apply_reach()


class Rise3D(_Chair3DController, K._RiseBase):
    """``rise`` [BendToStand] on skeleton3d: from sitting on a chair, lean forward and rise to standing.

    Description
        ``lean``: seated, the targets blend toward ``rise_lean_deg`` (hips and waist flex, arms forward,
        knees tucked so the feet come down flat under the knees) at ``rise_lean_rate_per_s``; the phase
        ends when both feet are on the ground and the COM's projection lies ``lean_done_margin_m`` inside
        their support polygon (a sensed state; the lean blend only stops it at full lean as a limit). A tall
        body may lean on beyond the keyframe (``lean_progress_max``, the extra ``rise_lean_beyond_deg``); a
        short body whose feet hang above the floor (neither foot touching for ``rise_hang_s``) does not lean
        but points its feet down (``rise_reach_*``) until they touch; its lean also ends once one foot
        touches with the COM over the stance (the extension waits for the other).
        ``extend``: hips and knees extend through ``rise_mid_deg`` and ``rise_high_deg`` to ``stand``
        (``rise_rate_per_s`` per segment), progressing only while both feet are down and the COM and the
        capture point are ``rise_gate_m`` inside the feet; the ankles drive the COM toward each keyframe's
        reference over the feet, the hip strategy adds trunk lean when it falls behind, and the frontal-plane
        strategy keeps the COM between the feet. While a shank touches something (a short body's calves at
        the seat's front edge) the knees stay bent by up to ``rise_clear_max_deg``. Standing, the ankles
        balance it until ``balance``'s pre-conditions hold; it then hands over (a transition controller).

    Pre-conditions
        ``C_e``: seated (pelvis or a thigh on the seat, hip joint over it). ``C_b``: |COM vel| <
        ``slow_com_speed_m_s``. And either ``R(q_t)``: commanded ("rise"), or ``C_e``/``C_b``: both feet on
        the ground with the COM ``lean_done_margin_m`` inside them (``lean-forward``'s post-condition; its
        weight 12 then beats ``lean-forward``'s 10 without a command).

    Post-conditions
        ``balance``'s pre-conditions (Appendix A): |COM acc| < 0.1 m/s^2, |COM vel| < 0.3 m/s, COM inside the
        support, mean |q - q_stand| of hips, knees, waist < 0.1 rad, trunk within 20 deg of vertical, both
        feet on the ground and nothing else touching.

    Expected performance (failure test)
        Fails when, with the feet alone carrying the body, the capture point runs more than
        ``capture_tolerance_m`` ahead of the toes or beside the feet, or behind the heels while the hips
        are more than ``resit_height_m`` above the seat (lower down, dropping back onto the seat is
        harmless and rise goes on), when the head or torso touches anything (but the chair's backrest),
        the trunk tilts beyond ``fail_tilt_deg``, the pelvis drops below the seat, or after
        ``time_budget_s``.

    Parameters
        ``Chair3DParams`` (file ``rise-3d.json``): ``rise_lean_deg``, ``rise_path(p)`` (keyframes and COM
        references), ``rise_lean_rate_per_s``, ``rise_rate_per_s``, ``lean_done_margin_m``, ``rise_gate_m``,
        ``lean_progress_max``, ``rise_lean_beyond_deg``, ``rise_hang_s``, ``rise_reach_*``, ``rise_clear_*``,
        ``stiff_gains``, ``cop_*``, ``trunk_*``, ``lateral_*``.

    Source
        Paper section 6.1.3 (Fig. 7), 6.3 (lean-forward and rise) and Appendix A.
    """

    builtin = True
    params_name = "rise-3d"  # chair's Rise (terminator2d) is also "rise"
    time_budget_s = 7.0
    eval_horizon_s = 7.0

    pre, post, perf, _ = rise_conditions(Chair3DParams())

    @staticmethod
    def _rise_path(p) -> tuple:
        return rise_path(p)

    def __init__(self, info, params=None):
        super().__init__(info, params)
        p = self.params
        self.q_lean = info.pose_vector(p.rise_lean_deg)
        self.phase, self.lam = "lean", 0.0
        self.q0 = self.q_stand.copy()
        self.start = (self.q_stand.copy(), p.stand_ref_ahead_m)
        self.clear = 0.0  # the knees' flexion (rad) keeping the shanks off the seat's edge
        self.i_knee = [self.idx["knee_flexion_l"], self.idx["knee_flexion_r"]]
        self.q_beyond = _beyond_vector(info, p.rise_lean_beyond_deg)

    def _feet_ok(self, s) -> bool:
        """Extension may go on: the COM and the capture point are over the feet with a margin."""
        if not s.feet_on_ground:
            return False
        gate = self.params.rise_gate_m
        return _feet_margin(s) > gate and _capture_margin_feet(s) > gate

    def on_activate(self, s) -> None:
        self.phase, self.lam = "lean", 0.0
        self.q0 = np.array(s.q)
        self.reach = 0.0
        self.hang_s = 0.0
        self.clear = 0.0

    def step(self, s) -> Command:
        dt = CONTROL_DT_S
        p = self.params
        if self.phase == "lean":
            # feet that had to reach down may touch one at a time: once one does and the COM is over the stance,
            # the lean ends (the extension then waits for both feet)
            reached_over = (self.reach > 0.0 and (s.foot_contact["l"] or s.foot_contact["r"])
                            and _stance_margin(s) > p.lean_done_margin_m)
            if reached_over or _feet_margin(s) > p.lean_done_margin_m:
                self.phase, self.lam = "extend", 0.0
                self.start = (np.array(s.q), _com_rel(s)[0])
            else:
                if self._reach_update(s):  # (both feet hanging: reach them down before leaning)
                    self.lam = min(p.lean_progress_max, self.lam + p.rise_lean_rate_per_s * dt)
                self._blend(self.q0, self.q_lean, self.lam)
                if self.lam > 1.0:  # beyond the keyframe: the extrapolated targets stay inside the joint ranges
                    self.target += (self.lam - 1.0) * self.q_beyond
                    np.clip(self.target, self.lo, self.hi, out=self.target)
                self._apply_reach()
                return Command("pd", self.target, *self.stiff)
        n = len(self.path)
        if self._feet_ok(s):  # extend only while the COM is safely over the feet
            self.lam = min(float(n), self.lam + p.rise_rate_per_s * dt)
        cmd = self._follow_path(s)
        bi, bc = s.character.body_index, s.body_contact
        if bc[bi["shank_l"]] or bc[bi["shank_r"]]:  # a calf against the seat's edge: keep the knees bent
            self.clear = min(math.radians(p.rise_clear_max_deg), self.clear + math.radians(p.rise_clear_rate_deg_s) * dt)
        if self.clear > 0.0:
            for i in self.i_knee:
                self.target[i] = self._clip(i, self.target[i] + self.clear)
        return cmd


_CONDITIONS = {Sit3D: sit_conditions, LeanForward3D: lean_forward_conditions, Rise3D: rise_conditions}
