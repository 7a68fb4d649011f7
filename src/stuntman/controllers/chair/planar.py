"""The chair family: ``sit`` [StandToSit], ``lean-forward`` and ``rise`` [BendToStand] (paper 6.1.3, 6.3).

Sitting down on a chair behind the character and rising from it again, as in the paper's 2D sequence
balance -> sit -> lean-forward -> rise -> balance (section 6.3). All three are closed-loop pose
controllers: the joint targets move along a path of keyframes (the poses of ``Chair2DParams``) at a bounded
rate, and the progress along the path is gated by the sensed centre of mass (COM) relative to the feet,
so the body only goes on lowering (or rising) while the COM stays where the feet can hold it. While the
feet carry the weight the ankles work as in ``balance``: each tick they realise a centre of pressure (COP)
inside the feet that drives the COM toward a reference point over the feet, and a hip strategy adds trunk
lean when the COM falls behind that reference.

The planar character faces +x; the chair stands behind it (``PropConfig("chair", x=-0.35)``: the seat's
front edge 4.5 cm behind the heels, seat top 0.45 m). Its seat is just low enough that, seated with the
thighs level, the feet hang a few centimetres above the floor; leaning forward brings them down.
Transitions: ``sit`` is commanded from ``balance``; ``lean-forward`` is commanded while ``sit`` holds;
``rise`` (weight 12) takes over from ``lean-forward`` (weight 10) by itself once its post-condition holds,
and ends in ``balance``'s pre-conditions, so ``balance`` (weight 15) takes over.
"""


from __future__ import annotations

import dataclasses
import math

import numpy as np

from stuntman.characters import anthropometry as anth
from stuntman.control import conditions as C
from stuntman.control.conditions import Condition
from stuntman.control.controller import Command, GainRow
from stuntman.control.params import FrozenMap
from stuntman.controllers.chair import common as K
from stuntman.sim.constants import CONTROL_DT_S

CHARACTERS = ("terminator2d",)
SEAT_LEG_JOINTS = ("knee_flexion", "ankle_dorsiflexion")  # sit's settling keeps these where they landed


@dataclasses.dataclass(frozen=True)
class Chair2DParams(K.ChairParams):
    """Tunables of the chair family on terminator2d (``sit``, ``lean-forward``, ``rise``; one dataclass, each
    controller loads its own file ``<name>-2d.json``), with the shared ones of ``ChairParams`` (the ankle COP
    law ``cop_*``, the hip strategy ``trunk_*``, the condition thresholds and the nominal scene).
    Defaults: the values they were written and tested with."""

    # --- keyframes (degrees; positive = the named anatomical motion) ---
    # Crouched over the feet with the thighs on the seat: shanks 20 deg forward, trunk 55 deg forward, arms
    # reaching forward; its COM lies over the heels (about 3 cm inside them).
    sit_crouch_deg: FrozenMap = FrozenMap({"ankle_dorsiflexion": 20.0, "knee_flexion": 108.0, "hip_flexion": 112.0,
                                           "waist_flexion": 30.0, "neck_flexion": 0.0, "shoulder_flexion": 80.0,
                                           "elbow_flexion": 20.0})
    # Seated upright, trunk 10-15 deg forward, hands on the lap (knees and ankles stay where they landed).
    seated_deg: FrozenMap = FrozenMap({"ankle_dorsiflexion": 5.0, "knee_flexion": 95.0, "hip_flexion": 92.0,
                                       "waist_flexion": 8.0, "shoulder_flexion": 30.0, "elbow_flexion": 60.0})
    # Seated and leaning forward over the feet (COM about 3 cm inside the heels).
    lean_deg: FrozenMap = FrozenMap({"ankle_dorsiflexion": 20.0, "knee_flexion": 105.0, "hip_flexion": 115.0,
                                     "waist_flexion": 35.0, "shoulder_flexion": 80.0, "elbow_flexion": 20.0})
    # The rise path (``rise_path(p)``; with feet flat, the COM of each keyframe lies the given distance ahead
    # of the ankles, m): the trunk first leans further forward with the knees still (seat-off), then hips and
    # knees extend, to ``stand`` (COM reference ``stand_ref_ahead_m``).
    rise_seat_off_deg: FrozenMap = FrozenMap({"ankle_dorsiflexion": 20.0, "knee_flexion": 101.0, "hip_flexion": 115.0,
                                              "waist_flexion": 35.0, "shoulder_flexion": 90.0, "elbow_flexion": 10.0})
    rise_seat_off_ref_m: float = 0.010
    rise_mid_deg: FrozenMap = FrozenMap({"ankle_dorsiflexion": 17.0, "knee_flexion": 75.0, "hip_flexion": 95.0,
                                         "waist_flexion": 35.0, "shoulder_flexion": 70.0, "elbow_flexion": 10.0})
    rise_mid_ref_m: float = 0.030
    rise_high_deg: FrozenMap = FrozenMap({"ankle_dorsiflexion": 12.0, "knee_flexion": 45.0, "hip_flexion": 55.0,
                                          "waist_flexion": 20.0, "shoulder_flexion": 40.0, "elbow_flexion": 12.0})
    rise_high_ref_m: float = 0.036
    # Nominal starts for evaluation, as ``sit`` and ``lean-forward`` leave the body (pelvis pitch in degrees):
    # seated upright, feet tucked just above the floor; and seated leaning forward, feet flat, COM over the heels.
    seated_start_deg: FrozenMap = FrozenMap({"ankle_dorsiflexion": 18.0, "knee_flexion": 100.0, "hip_flexion": 93.0,
                                             "waist_flexion": 10.0, "shoulder_flexion": 30.0, "elbow_flexion": 60.0})
    seated_start_pitch_deg: float = 3.0
    lean_start_deg: FrozenMap = FrozenMap({"ankle_dorsiflexion": 20.0, "knee_flexion": 101.0, "hip_flexion": 107.0,
                                           "waist_flexion": 28.0, "shoulder_flexion": 55.0, "elbow_flexion": 40.0})
    lean_start_pitch_deg: float = 27.0
    # --- gains (per N m of strength) ---
    stiff_gains: tuple[GainRow, ...] = (GainRow("*", 4.0, 0.15), GainRow("ankle_dorsiflexion", 2.0, 0.10))
    seated_gains: tuple[GainRow, ...] = (GainRow("*", 4.0, 0.15), GainRow("knee_flexion", 1.0, 0.08),
                                         GainRow("ankle_dorsiflexion", 1.0, 0.08),
                                         GainRow("shoulder_flexion", 1.0, 0.08), GainRow("elbow_flexion", 1.0, 0.08))
    # --- rates and gates ---
    sit_descend_rate_per_s: float = 0.6  # keyframe progress per second while lowering (about 1.7 s down)
    sit_settle_rate_per_s: float = 0.5
    lean_rate_per_s: float = 0.6
    lean_target_margin_m: float = 0.035  # lean-forward leans on until the COM is this far inside the heels ...
    lean_back_off_margin_m: float = 0.07  # ... and straightens a little if it runs further than this
    rise_rate_per_s: float = 1.0  # per keyframe segment of the extension
    rise_lean_rate_per_s: float = 1.5  # the seat-off lean (first segment)
    sit_gate_m: float = 0.04  # lowering pauses while the COM is further than this behind its reference (m)
    rise_gate_m: float = 0.02  # rising pauses unless the COM and capture point are this far inside the feet
    # --- condition thresholds (the shared ones: ChairParams) ---
    com_over_feet_margin_m: float = 0.01  # COM inside the foot interval by this (m)
    # lean-forward starts from a seated body slower than this (m/s). Once sit's trunk comes upright the
    # unloaded feet lift and the body settles back into the seat at up to about 0.16 m/s (the reference body
    # too, about 3.6-4.0 s after sit began; a body short for the seat keeps sliding until about 4.6 s), which
    # is harmless seated; with slow_com_speed_m_s (0.1) a command arriving then was refused and lost
    lean_pre_com_speed_m_s: float = 0.2
    # --- a seat that is high for the body (a short body's feet hang above the floor from the 0.45 m seat) ---
    # lean-forward's lean: once neither foot has touched the ground for rise_hang_s since it took over, the
    # lean does not advance and the ankles point the feet down (an integral at rise_reach_rate_deg_s, at most
    # rise_reach_max_deg, 0 = off; it eases off at the same rate once both feet are down) ...
    rise_hang_s: float = 0.1
    rise_reach_rate_deg_s: float = 40.0
    rise_reach_max_deg: float = 45.0
    # ... only on a body whose lower leg (shank + the sole below the ankle) is shorter than the seat's height
    # plus this (m): the seat is high for it (the reference body's lower leg is 0.502 m, 5.2 cm more than the
    # 0.45 m seat: the law is off for it; on drawn bodies it is on from about 1.73 m down)
    reach_seat_clearance_m: float = 0.05
    # rise on such a seat (armed as the reach): its start finds the body on its toes, the COM already over the
    # stance and often moving forward; once a foot touches with the COM this far inside the stance (heel..toe
    # from the ankle positions) the seat-off lean ends where it is (its COM reference no further ahead than
    # rise_seat_off_ref_m) and the extension begins (waiting, as always, for both feet and the COM)
    rise_over_stance_margin_m: float = 0.03
    # rise's extension while a shank touches something (a short body's calves meet the seat's front edge as the
    # knees straighten): the knee targets stay flexed by an integral at rise_clear_rate_deg_s (at most
    # rise_clear_max_deg, inside balance's posture tolerance), which keeps the shanks forward, off the edge
    rise_clear_rate_deg_s: float = 20.0
    rise_clear_max_deg: float = 10.0


def rise_path(p: Chair2DParams) -> tuple:
    """``rise``'s keyframe path: ((pose, COM reference ahead of the ankles m), ...)."""
    return ((p.rise_seat_off_deg, p.rise_seat_off_ref_m), (p.rise_mid_deg, p.rise_mid_ref_m),
            (p.rise_high_deg, p.rise_high_ref_m), ("stand", p.stand_ref_ahead_m))


# --- sensing helpers (planar: x forward) -------------------------------------------------------------------
def _over_seat(s, p: Chair2DParams) -> bool:
    """The hip joint is just above a chair's seat and over it (touching or not)."""
    ch = K.chair_prop(s)
    if ch is None:
        return False
    back = 2.0 * ch.x - ch.seat_front_x
    x = float(s.root_pos[0])
    return (ch.seat_height_m < s.pelvis_height < ch.seat_height_m + p.seated_pelvis_above_seat_m
            and back < x < ch.seat_front_x + p.seated_x_margin_m)


def _chair_behind(s, p: Chair2DParams) -> bool:
    ch = K.chair_prop(s)
    if ch is None or ch.seat_height_m is None:
        return False
    heel = float(s.ankle_mid[0]) + s.info.foot_heel_x
    gap = heel - ch.seat_front_x
    return (p.chair_gap_m[0] <= gap <= p.chair_gap_m[1]
            and p.seat_height_range_m[0] <= ch.seat_height_m <= p.seat_height_range_m[1])


def _bad_contact(s) -> bool:
    idx = s.character.body_index
    return bool(s.body_contact[idx["head"]] or s.body_contact[idx["torso"]])


def _capture_x(s) -> float:
    return s.capture_point[0]


def _not_falling_forward(s, p: Chair2DParams) -> bool:
    """While the feet alone carry the body: the capture point is not beyond the toes (foot geometry, so a
    heel or toe rocking off the floor does not count)."""
    if not K.feet_carry(s):
        return True
    return _capture_x(s) < float(s.ankle_mid[0]) + s.info.foot_toe_x + p.capture_tolerance_m


def _not_falling_back(s, p: Chair2DParams) -> bool:
    """While the feet alone carry the body and the pelvis is well above the seat: the capture point is not
    behind the heels (lower down, dropping back means sitting down again, from where rise goes on)."""
    if not K.feet_carry(s) or K.low_over_seat(s, p):
        return True
    return _capture_x(s) > float(s.ankle_mid[0]) + s.info.foot_heel_x - p.capture_tolerance_m


def _feet_margin(s) -> float:
    """Signed distance (m) of the COM's projection inside the feet's [heel, toe] interval (from the ankle
    positions and the foot geometry, so a heel rocking off the floor does not move it); -inf unless both
    feet touch the ground."""
    if not s.feet_on_ground:
        return -math.inf
    dx = float(s.com[0]) - float(s.ankle_mid[0])
    return min(dx - s.info.foot_heel_x, s.info.foot_toe_x - dx)


def sit_conditions(p: Chair2DParams) -> tuple[Condition, Condition, Condition]:
    """(pre, post, perf) of ``sit`` for params ``p``."""
    sh, k = _conditions(p)
    pre = C.commanded("sit") & sh.standing_balanced & k.chair_behind
    post = (k.seated & C.com_speed_below(p.seated_com_speed_m_s) & sh.joints_slow
            & C.trunk_tilt_below(p.seated_tilt_deg))
    perf = k.common_perf & k.not_falling_forward
    return pre, post, perf


def lean_forward_conditions(p: Chair2DParams) -> tuple[Condition, Condition, Condition]:
    """(pre, post, perf) of ``lean-forward`` for params ``p``."""
    sh, k = _conditions(p)
    pre = C.commanded("lean-forward") & k.seated & C.com_speed_below(p.lean_pre_com_speed_m_s)
    post = k.seated & C.feet_on_ground() & _com_over_feet(p) & sh.slow
    perf = k.common_perf & k.on_chair & k.not_falling_forward
    return pre, post, perf


def rise_conditions(p: Chair2DParams) -> tuple[Condition, Condition, Condition]:
    """(pre, post, perf) of ``rise`` for params ``p``."""
    sh, k = _conditions(p)
    pre = k.seated & C.feet_on_ground() & _com_over_feet(p) & sh.slow
    post = sh.balance_pre
    perf = k.common_perf & k.not_falling_forward & k.not_falling_back
    return pre, post, perf


def _conditions(p: Chair2DParams) -> tuple[K.SharedConditions, K.ChairConditions]:
    sh = K.shared_conditions(p)
    return sh, K.chair_conditions(p, sh, lambda s: _over_seat(s, p), lambda s: _chair_behind(s, p), _bad_contact,
                                  lambda s: _not_falling_forward(s, p), lambda s: _not_falling_back(s, p))


def _com_over_feet(p: Chair2DParams) -> Condition:
    return Condition(f"com_over_feet(heel..toe,margin>{p.com_over_feet_margin_m:g}m)", "C_b",
                     lambda s, g: _feet_margin(s) > p.com_over_feet_margin_m)


# --- the controllers ---------------------------------------------------------------------------------------
class _ChairController(K._ChairBase):
    """Shared machinery (chair.common) in the plane: the COM relative to the ankles along x."""

    _reach_remembers_touch = True  # a bounce after the first touch is no hanging (K._ChairBase._reach_advance)

    builtin = False
    characters = CHARACTERS
    params_cls = Chair2DParams

    def __init__(self, info, params=None):
        super().__init__(info, params)
        p = self.params
        if p != Chair2DParams():  # the class-level conditions are those of the defaults
            owner = next(c for c in type(self).__mro__ if c in _CONDITIONS)
            self.adopt_conditions(owner, _CONDITIONS[owner](p))
        self.i_waist = [self.idx["waist_flexion"]]
        # shank (the body's own segment table, scaled to its height) + the sole below the ankle (m)
        self.lower_leg_m = (anth.segments(info.sex)["shank"].length_m * info.height_m / anth.REFERENCE_HEIGHT_M
                            + info.foot_sole_z)
        self.reach_armed = False
        self._reach_reset()

    def _com_sagittal(self, s) -> tuple[float, float]:
        return float(s.com[0]) - float(s.ankle_mid[0]), float(s.com_vel[0])

    def _feet_margin(self, s) -> float:
        return _feet_margin(s)

    def _reach_arm(self, s) -> None:
        """Arm the reach (see ``reach_seat_clearance_m``) for the chair in the scene, and reset it."""
        ch = K.chair_prop(s)
        self.reach_armed = (ch is not None and ch.seat_height_m is not None
                            and ch.seat_height_m + self.params.reach_seat_clearance_m > self.lower_leg_m)
        self._reach_reset()

    def _reach_reset(self) -> None:
        self.reach = 0.0  # the ankles' extra plantarflexion (rad) reaching hanging feet down to the floor
        self.hang_s = 0.0  # how long (s) neither foot has touched the ground since the activation
        self.touched = False  # a foot has touched the ground since the activation

    def _reach_update(self, s) -> bool:
        """Update the feet's reach (``rise_hang_s``, ``reach_seat_clearance_m``, ``rise_reach_*``); True while the
        lean may advance (the reach is not armed, a foot has touched, or the feet have hung less than
        ``rise_hang_s``)."""
        if not self.reach_armed:
            return True
        return self._reach_advance(s)  # (chair.common; feet that came down once and lift again do not hang)


def _stance_margin(s) -> float:
    """``_feet_margin`` from the ankle positions alone, whichever feet touch."""
    dx = float(s.com[0]) - float(s.ankle_mid[0])
    return min(dx - s.info.foot_heel_x, s.info.foot_toe_x - dx)


class Sit(_ChairController, K._SitBase):
    """``sit`` [StandToSit]: sit down on a chair behind the character.

    Description
        ``descend``: the targets blend from the current posture to ``sit_crouch_deg`` (hips and knees flex,
        trunk leans forward, arms reach forward) at ``sit_descend_rate_per_s``; the ankles keep the COM at
        a reference that moves from ahead of the ankles (standing) to over them (crouched), the hip strategy
        adds lean if it falls behind, and lowering pauses while the COM is more than ``sit_gate_m`` behind the
        reference. On contact of the pelvis or a thigh with the seat it ``settle``s: the trunk comes up to
        the seated pose (``seated_deg``) while the knees and ankles stay where they landed, with softer
        legs and arms. It keeps holding the seated posture (sustaining) until a command.

    Pre-conditions
        ``R(q_t)``: commanded ("sit"). ``C_b``/``C_e``/``R(q)``: balanced standing (both feet on the ground
        and nothing else touching, COM inside the support, |COM vel| < 0.3 m/s, trunk within 20 deg).
        ``C_e``: a chair behind: its seat's front edge ``chair_gap_m`` behind the heels, seat top within
        ``seat_height_range_m``.

    Post-conditions
        Seated (pelvis or a thigh touching, the hip joint over the seat and less than
        ``seated_pelvis_above_seat_m`` above it), |COM vel| < ``seated_com_speed_m_s``, mean joint speed below
        ``seated_joint_speed_rad_s``, trunk within ``seated_tilt_deg`` of vertical.

    Expected performance (failure test)
        Fails when, with the feet alone carrying the body, the capture point runs more than
        ``capture_tolerance_m`` ahead of the toes (falling forward; dropping back is the goal), when the
        head or torso touches anything, the trunk tilts beyond ``fail_tilt_deg``, the pelvis drops below the
        seat (missed the chair), or after ``time_budget_s``.

    Parameters
        ``Chair2DParams`` (file ``sit-2d.json``): ``sit_crouch_deg``, ``seated_deg``,
        ``sit_descend_rate_per_s``, ``sit_settle_rate_per_s``, ``sit_gate_m``, ``stiff_gains``, ``seated_gains``,
        ``cop_*``, ``trunk_*``, thresholds above.

    Source
        Paper section 6.1.3 (sitting, Fig. 7) and 6.3.
    """

    builtin = True
    params_name = "sit-2d"  # skeleton.py's Sit3D is also "sit"
    time_budget_s = 6.0
    eval_horizon_s = 6.0

    pre, post, perf = sit_conditions(Chair2DParams())

    def __init__(self, info, params=None):
        super().__init__(info, params)
        self.i_legs = [i for i, n in enumerate(info.hinges) if n[:-2] in SEAT_LEG_JOINTS]

    def _seated_target(self, s):
        """The seated pose with the knees and ankles where they landed."""
        q_end = self.q_seated.copy()
        q_end[self.i_legs] = s.q[self.i_legs]
        return q_end


class LeanForward(_ChairController, K._LeanForwardBase):
    """``lean-forward``: seated, lean the trunk forward until the COM is over the feet.

    Description
        The targets blend from the seated posture toward ``lean_deg`` (hips and waist flex, arms forward,
        knees tucked so the feet come down under the seat's front edge). The progress is closed-loop on the
        COM's margin inside the feet's [heel, toe] interval: it advances while the margin is below
        ``lean_target_margin_m``, stops there and backs off beyond ``lean_back_off_margin_m``, so it holds
        the lean (sustaining) until ``rise`` takes over. On a seat high for the body (its lower leg shorter
        than the seat's height plus ``reach_seat_clearance_m``), while neither foot has touched the floor for
        ``rise_hang_s`` the lean does not advance and the ankles point the feet down (``rise_reach_*``); until
        both are down the margin is then measured from the ankle positions.

    Pre-conditions
        ``R(q_t)``: commanded ("lean-forward"). ``C_e``: seated. ``C_b``: |COM vel| < ``lean_pre_com_speed_m_s``
        (0.2: a body still settling back into the seat after sit, harmless seated, is accepted).

    Post-conditions
        Seated, both feet on the ground, the COM's projection inside the feet's [heel, toe] interval by
        ``com_over_feet_margin_m``, |COM vel| < ``slow_com_speed_m_s`` (exactly ``rise``'s pre-condition).

    Expected performance (failure test)
        Fails when the pelvis leaves the chair (no longer over the seat and just above it), when the
        capture point runs ahead of the toes while the feet alone carry the body, when the head or torso
        touches anything, the trunk tilts beyond ``fail_tilt_deg``, or after ``time_budget_s``.

    Parameters
        ``Chair2DParams`` (file ``lean-forward-2d.json``): ``lean_deg``, ``lean_rate_per_s``,
        ``lean_target_margin_m``, ``lean_back_off_margin_m``, ``lean_progress_max``, ``rise_hang_s``,
        ``rise_reach_*``, ``reach_seat_clearance_m``, ``stiff_gains``.

    Source
        Paper section 6.3 (the 2D sequence's lean-forward).
    """

    builtin = True
    params_name = "lean-forward-2d"  # skeleton.py's LeanForward3D is also "lean-forward"
    time_budget_s = 4.0
    eval_horizon_s = 4.0

    pre, post, perf = lean_forward_conditions(Chair2DParams())

    @classmethod
    def _start_pose(cls, p) -> tuple:
        return p.seated_start_deg, p.seated_start_pitch_deg

    @staticmethod
    def _lean_settings(p) -> tuple:
        return p.lean_deg, p.lean_rate_per_s, p.lean_target_margin_m, p.lean_back_off_margin_m

    def on_activate(self, s) -> None:
        super().on_activate(s)
        self._reach_arm(s)

    def _lean_inputs(self, s) -> tuple[float, bool]:
        """``_LeanForwardBase``'s lean does not advance while both feet hang (they reach down); after a reach,
        with the feet not both down, the margin is measured from the ankle positions."""
        margin = self._feet_margin(s)
        may_lean = self._reach_update(s)
        if self.reach > 0.0 and not s.feet_on_ground:
            margin = _stance_margin(s)
        return margin, may_lean

    def _finish_targets(self) -> None:
        self._apply_reach()


class Rise(_ChairController, K._RiseBase):
    """``rise`` [BendToStand]: from the seated forward lean, rise to a balanced stance.

    Description
        The targets follow ``rise_path(p)``: first the trunk leans further forward with the knees still
        (``rise_seat_off_deg``, at ``rise_lean_rate_per_s``), then hips and knees extend through
        ``rise_mid_deg`` and ``rise_high_deg`` to ``stand`` (``rise_rate_per_s`` per segment). Extension
        only progresses while both feet are down and the COM and the capture point are ``rise_gate_m``
        inside the feet; the ankles drive the COM toward each keyframe's reference over the feet and the hip
        strategy adds trunk lean when it falls behind. On a seat high for the body (its lower leg shorter
        than the seat's height plus ``reach_seat_clearance_m``: it starts on its toes), the seat-off lean ends
        where it is once a foot touches with the COM ``rise_over_stance_margin_m`` inside the stance. While a
        shank touches something (a short body's calves at the seat's front edge) the knees stay bent by up
        to ``rise_clear_max_deg``. Standing, the ankles balance it until ``balance``'s pre-conditions hold; it
        then hands over (a transition controller).

    Pre-conditions
        Seated, both feet on the ground, the COM inside the feet's [heel, toe] interval by
        ``com_over_feet_margin_m``, |COM vel| < ``slow_com_speed_m_s`` (``lean-forward``'s post-condition; no
        command needed: its weight 12 beats ``lean-forward``'s 10).

    Post-conditions
        ``balance``'s pre-conditions (Appendix A): |COM acc| < 0.1 m/s^2, |COM vel| < 0.3 m/s, COM inside the
        support, mean |q - q_stand| of hips, knees, waist < 0.1 rad, trunk within 20 deg of vertical, both
        feet on the ground and nothing else touching.

    Expected performance (failure test)
        Fails when, with the feet alone carrying the body, the capture point runs more than
        ``capture_tolerance_m`` ahead of the toes, or behind the heels while the hips are more than
        ``resit_height_m`` above the seat (lower down, dropping back onto the seat is harmless and rise goes
        on), when the head or torso touches anything, the trunk tilts beyond ``fail_tilt_deg``, or after
        ``time_budget_s``.

    Parameters
        ``Chair2DParams`` (file ``rise-2d.json``): ``rise_path(p)`` (keyframes and COM references),
        ``rise_lean_rate_per_s``, ``rise_rate_per_s``, ``rise_gate_m``, ``reach_seat_clearance_m``,
        ``rise_over_stance_margin_m``, ``rise_clear_*``, ``stiff_gains``, ``cop_*``, ``trunk_*``, thresholds.

    Source
        Paper section 6.3 (the 2D sequence's rise) and Appendix A.
    """

    builtin = True
    params_name = "rise-2d"  # skeleton.py's Rise3D is also "rise"
    time_budget_s = 6.0
    eval_horizon_s = 6.0

    pre, post, perf = rise_conditions(Chair2DParams())

    @classmethod
    def _start_pose(cls, p) -> tuple:
        return p.lean_start_deg, p.lean_start_pitch_deg

    @staticmethod
    def _rise_path(p) -> tuple:
        return rise_path(p)

    def __init__(self, info, params=None):
        super().__init__(info, params)
        self.lam, self.start = 0.0, (self.q_stand.copy(), self.params.stand_ref_ahead_m)
        self.path_seat_off = self.path[0]
        self.clear = 0.0  # the knees' flexion (rad) keeping the shanks off the seat's edge
        self.i_knee = [self.idx["knee_flexion_l"], self.idx["knee_flexion_r"]]

    def _feet_ok(self, s) -> bool:
        """Extension may go on: the COM and the capture point are over the feet with a margin."""
        if not s.feet_on_ground:
            return False
        heel = float(s.ankle_mid[0]) + s.info.foot_heel_x
        toe = float(s.ankle_mid[0]) + s.info.foot_toe_x
        cx = _capture_x(s)
        gate = self.params.rise_gate_m
        return (_feet_margin(s) > gate and heel + gate < cx < toe - gate)

    def on_activate(self, s) -> None:
        self.lam = 0.0  # progress along the path: segment index + fraction
        dx = float(s.com[0]) - float(s.ankle_mid[0])
        self.start = (np.array(s.q), dx)
        self.path[0] = self.path_seat_off
        self._reach_arm(s)
        self.clear = 0.0

    def step(self, s) -> Command:
        dt = CONTROL_DT_S
        p = self.params
        n = len(self.path)
        seg = min(int(self.lam), n - 1)
        if seg == 0:  # lean further forward over the feet, knees still
            self.lam = min(float(n), self.lam + p.rise_lean_rate_per_s * dt)
            if (self.reach_armed and (s.foot_contact["l"] or s.foot_contact["r"])
                    and _stance_margin(s) > p.rise_over_stance_margin_m):  # on a high seat, already over the feet
                dx = float(s.com[0]) - float(s.ankle_mid[0])
                self.path[0] = (np.array(s.q), min(p.rise_seat_off_ref_m, dx))
                self.lam = 1.0
        elif self._feet_ok(s):  # extend only while the COM is safely over the feet
            self.lam = min(float(n), self.lam + p.rise_rate_per_s * dt)
        cmd = self._follow_path(s)
        bi, bc = s.character.body_index, s.body_contact
        if bc[bi["shank_l"]] or bc[bi["shank_r"]]:  # a calf against the seat's edge: keep the knees bent
            self.clear = min(math.radians(p.rise_clear_max_deg),
                             self.clear + math.radians(p.rise_clear_rate_deg_s) * dt)
        if self.clear > 0.0:
            for i in self.i_knee:
                self.target[i] = self._clip(i, self.target[i] + self.clear)
        return cmd


_CONDITIONS = {Sit: sit_conditions, LeanForward: lean_forward_conditions, Rise: rise_conditions}
