"""``protective-step`` [StandToStep, 3D]: protective steps toward the capture point, then balance.

Description
    A push too large for the ankle strategy of ``balance`` sends the capture point (COM + velocity /
    omega0) out of the support polygon. This controller takes a step so that the new, wider support
    contains it (and further steps while it does not), stops the body over that support with the ankles and hands it back to ``balance`` in
    the step stance (balance's posture test checks only hip, knee and waist flexion, and it holds a
    staggered or wide stance). A closed-loop, state-triggered FSM in the heading frame (x forward, y
    left); time only shapes the swing path and bounds the whole (``time_budget_s``):

    SWING: the stepping leg is the one on the side to which the capture point lies (a sideways fall
    steps with the leg on that side; a forward or backward fall with the leg on the side it leans to,
    the left one on a tie), except on a slow topple over one foot's edge taken over while the capture
    point is still inside (``tipping_free_foot``): then the lifted foot steps. Its ankle follows a
    lift-and-reach path to a
    target re-planned every tick from the current capture point (``step_gain_m_per_m`` x its offset from the
    stance ankle plus ``step_beyond_m`` in the fall direction; at least ``min_step_sagittal_m`` along
    the heading, at least the hip width sideways, clamped to ``max_step_*``; where the capture point lies
    more than ``cross_beyond_m`` beyond the stance ankle on its far side, a crossover step in front of or
    behind the stance foot, ``cross_fwd_m`` clear of it and at most ``max_cross_m`` across), by an analytic leg
    inverse kinematics from the sensed pelvis pose; late in the swing an out-of-reach target is pulled
    in horizontally, so the foot still reaches the floor. The stance leg keeps the pelvis level (its
    targets are the inverse kinematics for an upright pelvis, plus a hip-abductor feed-forward against
    the pelvis drop; a stance foot already tipped off the floor is pressed back onto it, sole level; the
    stance knee lowers the pelvis by ``stance_drop_m`` over the path and, while the swing foot has not
    reached the floor after it, further at ``late_drop_speed_m_s``, up to ``max_late_drop_m``),
    (opt-in ``stance_heel_down``, off in the shipped params: falling forward, a stance foot rolled onto its
    toes gets its ankle target at the floor, so the stance leg reaches down instead of bending its knee with the
    raised ankle), the waist keeps the trunk vertical, and the stance ankle puts the centre of
    pressure (COP) under the COM with feedback, clamped ``swing_cop_margin_m`` inside the foot (no
    push-off; opt-in heel braking, off in the shipped params: while the COM moves backward faster than ``heel_brake_froude`` x
    sqrt(g x leg length), the COP may go back to ``swing_cop_heel_frac`` of the heel's distance behind the
    ankle, so a backward fall is braked during the swing; with the shipped margin the small body's COP could
    not go behind its ankle at all). Touch-down is the swing foot's ground contact after lift-off, once the foot is within
    ``touchdown_near_m`` of its target past ``touchdown_min_frac`` of the path (an earlier contact is a
    scuff and the swing goes on).
    CATCH: both feet down: the ``balance`` law itself (stiff ``stand`` servos, COP control of the
    centre of mass over the new support polygon with both ankles, lateral hip strategy), except that a
    foot rocked off the floor is pressed back down where it stood at touch-down, until the
    post-condition holds (opt-in ``catch_line_lateral``, off in the shipped params: the frontal-plane part of that
    law measures the lateral COM offset from the line through the two ankles instead of their midpoint, which in
    a staggered stance after a long step is where the narrow support lies). FURTHER STEP: from the catch, when the capture point (``lookahead_s`` ahead)
    lies more than ``restep_margin_m`` outside the support the two soles give where they landed, the COM
    moves faster than ``restep_min_speed_m_s`` and the last foot has carried weight ``restep_delay_s``,
    the foot farther from the capture point swings again (up to ``max_steps`` touch-downs), its target
    from the capture point with ``restep_gain_m_per_m`` (default: ``step_gain_m_per_m``).

Pre-conditions
    ``C_b``: the capture point is outside the support polygon, or will be within ``lookahead_s``
    (1.5 x the supervisor's poll interval) at its current rate com_vel + com_acc / omega0, or the COM is
    outside it, or the body topples sideways over one foot's edge (trunk rolled more than
    ``tip_tilt_deg`` toward one side, the other ankle ``tip_lift_m`` higher: the COM and capture point
    can stay inside while this happens), or the COM lies less than ``com_side_edge_m`` inside the support's
    edge to its left or right (a body released from a sideways lean over one foot's outer edge: balance's
    pre-condition fails on its COM-acceleration test, and without this the limp ``default`` ran until the next
    poll); and the capture point is less than ``reach_m`` beyond it. ``R(q)``: trunk within ``pre_tilt_deg`` of vertical. ``C_e``: both feet on
    the ground, or one on it and the other less than ``lifted_tol_m`` above its standing height (a
    sideways push tips the body onto one foot's outer edge, and balance fails on its COM test, before
    the next poll), nothing else touching. (Weight 16, one above balance: the supervisor polls a
    holding balance every 0.1 s and the step must take over before balance declares failure.)

Post-conditions
    ``balance``'s pre-conditions (Appendix A): |COM acc| < 0.1 m/s^2, |COM vel| < 0.3 m/s, COM
    inside the support polygon, mean |q - q_stand| of hips, knees and waist flexion < 0.1 rad, trunk
    within 20 deg of vertical, both feet on the ground and nothing else touching; and this controller's
    ``C_b`` false (no step needed: else a balance taking over fails at once and this step, ended, is not
    eligible again until its pre-conditions lapse). ``balance`` then takes over (this controller is a
    transition, ``sustaining = False``).

Expected performance (failure test)
    Fails if anything but the feet touches the ground, the trunk tilts beyond ``fail_tilt_deg``, the
    pelvis drops below ``fail_pelvis_frac`` of its standing height, while a foot is down the capture
    point runs more than ``fail_reach_m`` beyond the support (no step reaches it), after the last allowed
    touch-down (``max_steps``) the capture point leaves the two-foot support by more than
    ``capture_tolerance_m`` (the steps were not enough), or ``time_budget_s`` passes.

Parameters
    ``ProtectiveStepParams``: foot placement ``step_gain_m_per_m``, ``step_beyond_m``, ``min_step_sagittal_m``,
    ``max_step_fwd_m``,
    ``max_step_back_m``, ``max_step_side_m``; swing ``swing_time_s`` (the reference body's: another body's swing
    lasts this x its pendulum time unit sqrt(l / g) over the reference's, ``characters.body.time_scale``), ``lift_m``,
    ``swing_knee_deg``, ``press_m``, ``lower_speed_m_s``, ``touchdown_*``, ``stance_drop_m``, ``lifted_tol_m``,
    ``stance_abd_ff_frac``; stance ankle ``cop_kx_m_per_m``, ``cop_kv_s``, ``cop_lat_*``, ``swing_cop_margin_m``,
    ``swing_cop_heel_frac``, ``heel_brake_froude`` (heel braking, off by default: see below);
    further steps ``max_steps``, ``restep_*``, ``foot_half_width_m``; crossover ``cross_*``, ``max_cross_m``;
    take-over on a topple ``tip_lift_m``, ``tip_tilt_deg``, ``tipping_free_foot``;
    gain tables ``gains`` and ``swing_gains(params)`` (the swinging leg only). ``step_gain_m_per_m`` and
    ``lookahead_s`` were then set by hand from the 8-direction push table (``benchmarks/step3d_push8.py``);
    ``tools/probes/step3d_push_search.py`` runs a CMA-ES search over that table. The other swing and placement values
    were found by random search (then ``benchmarks/step3d_search.py``: 120 candidates scored by the chain
    balance -> protective-step -> balance over 7 pushes x 2 seeds; now the tuning specs ``protective-step``
    and ``protective-step-lean`` of ``stuntman tune``). The shipped values (``controllers/params/
    protective-step.json``) are part of a ``stuntman tune`` result over the spec ``protective-step-lean3``
    (the lean-and-release starts ``lean``, ``lean-back``, ``lean-side`` and the just-pushed nominal start):
    its placement and stance fields and its faster swing; the file's provenance says which and what they
    measured (largest lean recovered in 5 of 6 seeds: forward 7 -> 8 deg, backward 6 -> 12, sideways 2 -> 3).
    Heel braking and ``restep_gain_m_per_m`` are off by default: ``tools/probes/step3d_push_bodies_search.py``
    (a random search over the push table of the default and the two extreme bodies) found
    ``HEEL_BRAKE_OVERRIDES`` (tests/test_step3d.py), which takes the small body (1.55 m, 44.4 kg) from 16 to
    23 of 24 at 150 N (backward and back-diagonal 1 -> 8 of 9) and the large body from 20 to 23 at 200 N, but
    the default body from 24 to 22 at 150 N (two backward pushes: one falls, one still settling at 4.5 s),
    so it is not shipped.

Source
    Paper section 6.1 ("shifting its weight, taking a step"), Table 1 (StandToStep), section 6.3 and
    Appendix A (balance's pre-conditions as post-condition); foot placement at the capture point after
    Pratt et al. 2006; the lean-and-release test after Thelen et al. 1997.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from stuntman.characters.joints import DEFAULT_ANKLE_ROM, HINGES, range_deg
from stuntman.characters.poses import STAND_DEG
from stuntman.control import conditions as C
from stuntman.control.conditions import Condition
from stuntman.control.controller import Command, Controller, GainRow, StartSpec, gain_vectors, torque_target
from stuntman.control.kinematics import Legs3D, rz
from stuntman.control.laws import clamp, cop_ankle_torque_nm, cop_offset_m
from stuntman.control.params import FrozenMap, Params
from stuntman.control.phases import PhaseMachine
from stuntman.controllers.standing import balance as B
from stuntman.sim.constants import GRAVITY
from stuntman.sim.geometry import convex_hull, signed_distance

@dataclasses.dataclass(frozen=True)
class ProtectiveStepParams(Params):
    """Tunables of ``protective-step`` (skeleton3d). Defaults: the values it was written and tested with (the
    swing and placement values from a random search, once ``benchmarks/step3d_search.py``, now the tuning specs
    ``protective-step`` and ``protective-step-lean``)."""

    # --- gains (per N m of strength) --------------------------------------------------------------------
    gains: tuple[GainRow, ...] = (GainRow("*", 4.0, 0.15), GainRow("ankle_dorsiflexion", 2.0, 0.10),
                                  GainRow("ankle_inversion", 2.0, 0.10), GainRow("shoulder_flexion", 1.0, 0.08),
                                  GainRow("shoulder_abduction", 1.0, 0.08), GainRow("elbow_flexion", 1.0, 0.08))
    # the swinging leg's rows, appended to ``gains`` for its joints only (``swing_gains``)
    # (the params file ships a stiffer hip_abduction row: see its provenance)
    swing_leg_gains: tuple[GainRow, ...] = (GainRow("hip_flexion", 6.0, 0.2), GainRow("hip_abduction", 6.0, 0.2),
                                            GainRow("knee_flexion", 6.0, 0.2))

    # --- poses (degrees) --------------------------------------------------------------------------------
    stand_deg: FrozenMap = FrozenMap(STAND_DEG)  # characters.poses "stand"
    nominal_lean_deg: float = 12.0  # lean start: the whole body leans forward this much over flat feet
    nominal_lean_back_deg: float = 10.0  # start "lean-back": leaning backward this much over flat feet
    nominal_lean_side_deg: float = 6.0  # start "lean-side": leaning to the right this much over flat feet
    nominal_start_velocity_m_s: tuple[float, float] = (-0.25, 0.0)  # nominal start: moving backward (heading frame)

    # --- foot placement -----------------------------------------------------------------------------------
    step_gain_m_per_m: float = 1.9  # step (ankle to ankle) per m of capture point offset from the stance ankle
    # (1.65 from the search; 1.9 from the 8-direction push table, benchmarks/step3d_push8.py)
    step_beyond_m: float = 0.0294  # plus this, in the fall direction (m)
    restep_gain_m_per_m: float = -1.0  # a further step's gain instead (negative: step_gain_m_per_m)
    foot_centre_m: float = 0.06  # the foot's centre of pressure at rest lies this far ahead of the ankle (m)
    max_step_fwd_m: float = 0.60  # ankle-to-ankle limits of the step in the heading frame (m)
    max_step_back_m: float = 0.45
    max_step_side_m: float = 0.55  # lateral ankle distance, at most (m)
    min_step_sagittal_m: float = 0.152  # a forward / back step moves the foot at least this far (m)

    # --- swing --------------------------------------------------------------------------------------------
    swing_time_s: float = 0.203  # lift-off to target (s), for the reference body: another body's swing takes
    # this x its pendulum time unit sqrt(l / g) over the reference's (characters.body.time_scale)
    lift_m: float = 0.0518  # clearance at mid-swing (m)
    swing_knee_deg: float = 32.8  # at least this knee bend at mid-swing (deg)
    press_m: float = 0.0399  # after the path the ankle target sinks this far below the floor until contact (m)
    lower_speed_m_s: float = 1.0  # at this speed (m/s)
    touchdown_min_frac: float = 0.5  # contact counts as touch-down after this fraction of the path, with the foot
    touchdown_near_m: float = 0.15  # within this of its target (else at the end of the path; earlier: a scuff) (m)
    stance_drop_m: float = 0.00563  # the stance knee lowers the pelvis this much during the swing (m)
    late_drop_speed_m_s: float = 0.3  # after the path, until touch-down, it lowers it further at this speed (m/s)
    max_late_drop_m: float = 0.1  # by at most this much (m)
    reach_frac: float = 0.9995  # inverse kinematics asks for at most this fraction of the full leg length
    stance_abd_ff_frac: float = 0.655  # stance hip abduction feed-forward (fraction of body weight x hip half width)
    trunk_gain_rad_per_rad: float = 1.0  # waist target correction per rad of trunk tilt

    # --- stance ankle during the swing (the law of balance, on one foot) ------------------------------------
    ref_ahead_m: float = 0.04  # COM reference ahead of the stance ankle (m)
    cop_kx_m_per_m: float = 1.5  # COP offset per m of COM offset from the reference
    cop_kv_s: float = 0.35  # per m/s of COM velocity (s)
    swing_cop_margin_m: float = 0.0342  # the stance foot's COP stays this far inside heel and toe (no push-off)
    # ... toward the heel, down to this fraction of the heel's distance behind the ankle instead (a backward
    # fall is braked by the heel; negative: swing_cop_margin_m inside the heel, as toward the toe)
    swing_cop_heel_frac: float = -1.0
    # ... only while the COM moves backward faster than this x sqrt(g x leg length) (a Froude number: a slow
    # backward drift keeps the toe-side margin at the heel too)
    heel_brake_froude: float = 0.0
    cop_lat_ky_m_per_m: float = 1.5
    cop_lat_kv_s: float = 0.35
    cop_lat_max_m: float = 0.015  # lateral COP within this of the ankle (the contact spheres sit at 0.028 m)

    # falling forward (the COM moving forward), a stance foot rolled onto its toes during the swing: the stance
    # leg's target puts its ankle at the floor height (the leg straightens) instead of where the raised ankle is
    # (the knee bent with it and the stance leg buckled)
    stance_heel_down: bool = False
    # the catch's frontal-plane law measures the lateral COM offset from the line through the two ankles (at the
    # COM's place along the heading), not from their midpoint (False: balance's law as it is)
    catch_line_lateral: bool = False

    # --- more than one step ----------------------------------------------------------------------------
    max_steps: int = 4  # touch-downs at most in one activation (the first step and up to three more)
    restep_margin_m: float = 0.085  # after touch-down, a further step when the capture point lies this far
    # outside the two-foot support (m)
    restep_delay_s: float = 0.1  # ... and the new foot has carried weight this long (s)
    foot_half_width_m: float = 0.04  # half the sole's width, for the two-foot support of that test (m)
    restep_min_speed_m_s: float = 0.15  # ... and the COM moves at least this fast (a trailing heel that lifts in
    # a long stance shrinks the support polygon, but a body at rest over it needs no step) (m/s)
    cross_fwd_m: float = 0.24  # a crossover step (the swing foot to the far side of the stance foot) lands at
    # least this far ahead of (or behind) the stance ankle, clear of the stance foot (m)
    max_cross_m: float = 0.12  # and at most this far across the stance ankle (m); taken only when the
    cross_beyond_m: float = 0.07  # capture point lies this far beyond the stance ankle, on its far side (m)

    # --- conditions ---------------------------------------------------------------------------------------
    lookahead_s: float = 0.15  # predicted capture point: 1.5 x the supervisor's poll interval (0.1 s: the push
    # table, benchmarks/step3d_push8.py, recovers more with the earlier take-over) (s)
    lifted_tol_m: float = 0.05  # pre: a foot lifted less than this counts as down (m)
    tipping_free_foot: bool = True  # taken over on a slow topple over one foot's edge (capture point still
    # inside), the first step is the lifted foot's (else: the leg on the side to which the capture point lies)
    tip_lift_m: float = 0.015  # pre: tipping over a foot's edge: one ankle this much above the other (m) ...
    tip_tilt_deg: float = 6.0  # ... with the trunk tilted more than this (deg)
    # pre: a step is also needed when the COM lies less than this inside the support's edge to its left or right
    # (a body released from a sideways lean over one foot's outer edge, not yet moving: neither balance, whose
    # COM-acceleration test fails, nor the capture point says so, and the body sags for a poll; 0: off) (m)
    com_side_edge_m: float = 0.0
    reach_m: float = 0.6  # pre: the capture point at most this far beyond the support (m)
    pre_tilt_deg: float = 30.0
    fail_tilt_deg: float = 40.0
    fail_pelvis_frac: float = 0.7
    fail_reach_m: float = 0.8  # (m)
    capture_tolerance_m: float = 0.0849  # after touch-down (m)


def swing_gains(p: ProtectiveStepParams) -> tuple[GainRow, ...]:
    """The swinging leg's gain table: ``gains`` followed by ``swing_leg_gains``."""
    return p.gains + p.swing_leg_gains


def max_lean_deg(p: ProtectiveStepParams, ankle_rom: str = DEFAULT_ANKLE_ROM) -> float:
    """The largest forward lean over flat feet that can be set up: the ankle's dorsiflexion range for the
    body's ``ankle_rom`` (characters/joints.py) minus the stand pose's dorsiflexion (deg)."""
    hi = next(range_deg(h, ankle_rom)[1] for h in HINGES if h.name == "ankle_dorsiflexion")
    return float(hi) - float(p.stand_deg["ankle_dorsiflexion"])


def lean_pose_deg(lean_deg: float, p: ProtectiveStepParams, ankle_rom: str = DEFAULT_ANKLE_ROM) -> dict[str, float]:
    """The stand pose with the ankles dorsiflexed by ``lean_deg``: with ``pitch_deg=lean_deg`` and the
    "stand" placement the body leans forward by that angle over flat feet (up to ``max_lean_deg(p, ankle_rom)``)."""
    top = max_lean_deg(p, ankle_rom)
    if not 0.0 <= lean_deg <= top:
        raise ValueError(f"lean {lean_deg} deg outside [0, {top:g}] (the ankle's range)")
    out = dict(p.stand_deg)
    out["ankle_dorsiflexion"] = p.stand_deg["ankle_dorsiflexion"] + lean_deg
    return out


def _predicted_capture_margin(s, lookahead_s: float) -> float:
    """Signed distance to the support of the capture point ``lookahead_s`` ahead (rate com_vel + com_acc /
    omega0)."""
    w = s.omega0
    cx, cy = s.capture_point
    cx += lookahead_s * (float(s.com_vel[0]) + float(s.com_acc[0]) / w)
    cy += lookahead_s * (float(s.com_vel[1]) + float(s.com_acc[1]) / w)
    return signed_distance(s.support, (cx, cy)) if s.support else -math.inf


def _tipping(s, tip_lift_m: float, tip_tilt_deg: float) -> bool:
    """The body rolls sideways over one foot's edge: the trunk rolled more than ``tip_tilt_deg`` toward one
    side (heading frame) and the other foot's ankle more than ``tip_lift_m`` above this one's (the COM can
    stay inside the support while this happens, so the capture point alone misses it; a foot rocking on heel
    or toe in a long stance is not this)."""
    up = s.trunk_up
    c, sn = math.cos(s.heading), math.sin(s.heading)
    roll = math.atan2(-sn * float(up[0]) + c * float(up[1]), float(up[2]))  # + rolled toward the left
    if abs(roll) < math.radians(tip_tilt_deg):
        return False
    dz = float(s.ankle_pos["r"][2]) - float(s.ankle_pos["l"][2])  # + the right foot higher
    return dz > tip_lift_m if roll > 0 else -dz > tip_lift_m


def _needs_step(s, p: "ProtectiveStepParams") -> bool:
    """The capture point is outside the support now or within ``lookahead_s``, or the COM is, or the body is
    tipping over one foot's edge (a step with the lifted foot widens the support again)."""
    return (min(s.capture_margin, _predicted_capture_margin(s, p.lookahead_s), s.support_margin) < 0.0
            or _tipping(s, p.tip_lift_m, p.tip_tilt_deg)
            or (p.com_side_edge_m > 0.0 and _com_near_side_edge(s, p.com_side_edge_m)))


def _com_near_side_edge(s, edge_m: float) -> bool:
    """The COM lies less than ``edge_m`` inside the support's edge to its left or right (heading frame): a
    body released from a sideways lean over one foot's outer edge, not yet moving."""
    if not s.support:
        return False
    c, sn = math.cos(s.heading), math.sin(s.heading)
    cx, cy = float(s.com[0]), float(s.com[1])
    return any(signed_distance(s.support, (cx - k * sn * edge_m, cy + k * c * edge_m)) < 0.0 for k in (1.0, -1.0))


def _feet_down_or_just_lifted(s, lifted_tol_m: float) -> bool:
    """Both feet on the ground, or one of them and the other less than ``lifted_tol_m`` above its standing
    height (a sideways push tips the body onto one foot's edge before the supervisor's next poll)."""
    if s.feet_on_ground:
        return True
    fc = s.foot_contact
    if not (fc["l"] or fc["r"]):
        return False
    up = "r" if fc["l"] else "l"
    return float(s.ankle_pos[up][2]) - float(s.info.foot_sole_z) < lifted_tol_m


def _needs_step_condition(p: ProtectiveStepParams) -> Condition:
    side = f";or com_within_{p.com_side_edge_m:g}m_of_side_edge" if p.com_side_edge_m > 0.0 else ""
    return Condition(f"capture_point_leaving_support(now or within {p.lookahead_s:g}s;or com_outside;"
                     f"or tipping(ankle>{p.tip_lift_m:g}m,roll>{p.tip_tilt_deg:g}deg){side})", "C_b",
                     lambda s, g: _needs_step(s, p))


def pre_condition(p: ProtectiveStepParams) -> Condition:
    """The pre-condition of ``protective-step`` for params ``p`` (its post-condition is balance's pre; an
    instance builds its performance test)."""
    feet_down_or_just_lifted = Condition(f"both_feet_down(or_one_lifted<{p.lifted_tol_m:g}m)", "C_e",
                                         lambda s, g: _feet_down_or_just_lifted(s, p.lifted_tol_m))
    needs_step = _needs_step_condition(p)
    within_reach = C.capture_point_in_support(-p.reach_m)
    return (needs_step & within_reach & C.trunk_tilt_below(p.pre_tilt_deg) & feet_down_or_just_lifted
            & C.only_feet_touch())


def post_condition(p: ProtectiveStepParams) -> Condition:
    """Balance's pre-conditions, and no step needed any more (this controller's ``C_b`` false: else a
    balance taking over fails at once on its capture-point test, and this step, ended, cannot be chosen
    again until its pre-conditions lapse)."""
    return B.Balance.pre & ~_needs_step_condition(p)


class ProtectiveStep(PhaseMachine, Controller):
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

    params_cls = ProtectiveStepParams
    pre = pre_condition(ProtectiveStepParams())  # the defaults'; an instance rebuilds it from its own params
    post = post_condition(ProtectiveStepParams())

    @classmethod
    def nominal_start(cls, kind: str) -> StartSpec:
        """Standing, just pushed: the whole body moving at ``nominal_start_velocity_m_s`` (heading frame), so the
        capture point is outside the support and a step is needed. (The lean-and-release start,
        ``lean_start``, is the harder test reported separately.)"""
        from stuntman.sim.world import CharacterConfig
        v = cls.default_params().nominal_start_velocity_m_s
        return StartSpec(CharacterConfig(kind=kind, name="c0", velocity=v))

    @classmethod
    def lean_start(cls, kind: str) -> StartSpec:
        """Lean-and-release: standing tilted forward by ``nominal_lean_deg`` over flat feet, held there by
        the PD servos during the perturbation process, then released to this controller."""
        from stuntman.sim.world import CharacterConfig
        p = cls.default_params()
        return StartSpec(CharacterConfig(kind=kind, name="c0", pose=lean_pose_deg(p.nominal_lean_deg, p),
                                         pitch_deg=p.nominal_lean_deg))

    @classmethod
    def start_variants(cls, kind: str) -> dict:
        """``lean`` (forward, ``lean_start``), ``lean-back`` and ``lean-side``: the lean-and-release starts of
        benchmarks/motion_quality.py's lean section (the stand pose, the whole body tilted about the ankles by
        ``nominal_lean_back_deg`` backward or ``nominal_lean_side_deg`` to the right over levelled soles)."""
        from stuntman.sim.world import CharacterConfig
        p = cls.default_params()
        return {"lean": cls.lean_start(kind),
                "lean-back": StartSpec(CharacterConfig(kind=kind, name="c0", pitch_deg=-p.nominal_lean_back_deg)),
                "lean-side": StartSpec(CharacterConfig(kind=kind, name="c0", roll_deg=p.nominal_lean_side_deg))}

    def __init__(self, info, params=None):
        super().__init__(info, params)
        p = self.params
        if p != ProtectiveStepParams():  # the class level already holds the defaults'
            self.adopt_conditions(ProtectiveStep, (pre_condition(p), post_condition(p), ProtectiveStep.perf))
        self.legs = Legs3D(info, p.reach_frac)
        ts = float(getattr(info, "time_scale", 1.0))  # the body's pendulum time unit over the reference's
        self.swing_time_s = p.swing_time_s * ts
        self.kp, self.kv = gain_vectors(info, p.gains)
        self.q_stand = info.pose_vector(p.stand_deg)
        self.target = self.q_stand.copy()
        # swing-leg gain vectors: swing_gains(p) on the joints of the swinging leg only
        kps, kvs = gain_vectors(info, swing_gains(p))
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
        heel = self.legs.heel
        self.cop_heel_margin_m = heel + p.swing_cop_margin_m
        self.cop_heel_m = p.swing_cop_heel_frac * heel if p.swing_cop_heel_frac >= 0.0 else self.cop_heel_margin_m
        self.heel_brake_speed_m_s = p.heel_brake_froude * math.sqrt(GRAVITY * (self.legs.lt + self.legs.ls))
        self.width = 2.0 * self.legs.hip_w
        self.abd_ff_nm = p.stance_abd_ff_frac * self.weight_n * self.legs.hip_w
        self.balance = B.Balance(info)  # the catch runs balance's own law over the new support
        self.phase = "swing"
        self.landed = False
        self.steps = 0
        self.swing, self.stance = "l", "r"
        pelvis_up = Condition(f"pelvis>{p.fail_pelvis_frac:g}*standing", "R(q)",
                              lambda s, g: s.pelvis_height > p.fail_pelvis_frac * info.standing_pelvis_height_m)
        self.perf = (C.only_feet_touch() & C.trunk_tilt_below(p.fail_tilt_deg) & pelvis_up
                     & Condition(f"capture_point_within_reach(margin>-{p.fail_reach_m:g}m;foot_down)", "C_b",
                                 lambda s, g: not s.support or s.capture_margin > -p.fail_reach_m)
                     & Condition(f"after_last_touchdown:capture_point_in_support(margin>-{p.capture_tolerance_m:g}m)",
                                 "C_b", lambda s, g: not (self.landed and s.feet_on_ground
                                                          and self.steps >= p.max_steps)
                                 or s.capture_margin > -p.capture_tolerance_m))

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
        p = self.params
        if p.tipping_free_foot and s.capture_margin >= 0.0 and _tipping(s, p.tip_lift_m, p.tip_tilt_deg):
            # a slow topple over one foot's edge (the capture point still inside): the lifted foot is free
            dz = float(s.ankle_pos["l"][2]) - float(s.ankle_pos["r"][2])
            swing = "l" if dz > 0 else "r"
        else:
            cx, cy = s.capture_point
            am = s.ankle_mid
            _, uy = self._to_h(s, cx - float(am[0]), cy - float(am[1]))
            swing = "l" if uy >= 0 else "r"  # the leg on the side to which the capture point lies
        self.steps = 0
        self.landed = False
        self.hip_z0 = float(s.root_pos[2])
        self._begin_swing(s, swing)

    def _footprint_hull(self, s) -> list:
        """The support the two feet give when both are flat on the floor where they stood at the last
        touch-down (their sole rectangles, heading-aligned): a foot rocking on its edge for a moment does not
        shrink it."""
        L = self.legs
        hw = self.params.foot_half_width_m
        c, sn = math.cos(s.heading), math.sin(s.heading)
        pts = []
        for k in "lr":
            ax, ay = float(self.foot_at_touchdown[k][0]), float(self.foot_at_touchdown[k][1])
            for fx in (L.heel, L.toe):
                for fy in (-hw, hw):
                    pts.append((ax + c * fx - sn * fy, ay + sn * fx + c * fy))
        return convex_hull(pts)

    def _begin_swing(self, s, swing: str) -> None:
        self.swing = swing
        self.stance = "r" if swing == "l" else "l"
        self._go("swing", s)
        self.lifted = False
        self.start = np.array(s.ankle_pos[swing], float)

    def _further_step_leg(self, s) -> str | None:
        """After a touch-down: the leg for a further step, or None. A further step is taken when the capture
        point (``lookahead_s`` ahead) lies more than ``restep_margin_m`` outside the support of both soles where
        they stand (``_footprint_hull``), the COM moves at ``restep_min_speed_m_s`` or more, the last foot has carried weight
        ``restep_delay_s`` and fewer than ``max_steps`` were taken; the stepping leg is the one farther from
        the capture point (the nearer one carries the body toward it)."""
        p = self.params
        if self.steps >= p.max_steps or s.t - self.t_phase < p.restep_delay_s:
            return None
        if s.com_speed < p.restep_min_speed_m_s or not (s.foot_contact["l"] or s.foot_contact["r"]):
            return None
        w = s.omega0
        cx, cy = s.capture_point
        cx += p.lookahead_s * (float(s.com_vel[0]) + float(s.com_acc[0]) / w)
        cy += p.lookahead_s * (float(s.com_vel[1]) + float(s.com_acc[1]) / w)
        if signed_distance(self._footprint_hull(s), (cx, cy)) > -p.restep_margin_m:
            return None
        cx, cy = s.capture_point
        d = {k: math.hypot(cx - float(s.ankle_pos[k][0]), cy - float(s.ankle_pos[k][1])) for k in "lr"}
        return "l" if d["l"] > d["r"] else "r"

    def explain_post(self, s) -> str:
        return "touched down and balanced over the new support; " + super().explain_post(s)

    # --- pieces -------------------------------------------------------------------------------------------
    def _step_target(self, s) -> np.ndarray:
        """World ankle target of the swing foot from the current capture point."""
        p = self.params
        st = np.array(s.ankle_pos[self.stance], float)
        cx, cy = s.capture_point
        rx, ry = self._to_h(s, cx - st[0], cy - st[1])
        rx -= p.foot_centre_m
        sg = 1.0 if self.swing == "l" else -1.0
        gain = p.restep_gain_m_per_m if self.steps and p.restep_gain_m_per_m >= 0.0 else p.step_gain_m_per_m
        dx = gain * rx + p.step_beyond_m * (1.0 if rx >= 0 else -1.0)
        dy = gain * ry
        if sg * ry < -p.cross_beyond_m:
            # the capture point lies beyond the stance foot, on its far side: a crossover step, in front of
            # (or behind) the stance foot and clear of it
            dy = sg * max(-p.max_cross_m, sg * dy)
            dx = max(p.cross_fwd_m, abs(dx)) * (1.0 if rx >= -p.foot_centre_m else -1.0)
        else:
            if abs(dx) < p.min_step_sagittal_m and abs(sg * dy) < 1.5 * self.width:
                dx = p.min_step_sagittal_m * (1.0 if rx >= 0 else -1.0)
            dy = sg * max(self.width, min(p.max_step_side_m, sg * dy))
        dx = max(-p.max_step_back_m, min(p.max_step_fwd_m, dx))
        wx, wy = self._from_h(s, dx, dy)
        return np.array([st[0] + wx, st[1] + wy, self.legs.ankle_h])

    def _stance_ankle(self, s, side) -> None:
        """The ankle law of balance on the one stance foot (full body weight): COP under the COM plus
        feedback, clamped ``swing_cop_margin_m`` inside the foot (toward the heel: ``cop_heel_m`` while the
        COM moves backward faster than ``heel_brake_speed_m_s``), in both planes."""
        p = self.params
        L = self.legs
        a = s.ankle_pos[side]
        dx, dy = self._to_h(s, float(s.com[0]) - float(a[0]), float(s.com[1]) - float(a[1]))
        vx, vy = self._to_h(s, float(s.com_vel[0]), float(s.com_vel[1]))
        cop = clamp(cop_offset_m(dx, vx, p.cop_kx_m_per_m, p.cop_kv_s, p.ref_ahead_m),
                    self.cop_heel_m if -vx > self.heel_brake_speed_m_s else self.cop_heel_margin_m,
                    L.toe - p.swing_cop_margin_m)
        t = self.target
        j = L.j[side]
        i = j["ankle_dorsiflexion"]
        t[i] = torque_target(s.q[i], s.qd[i], cop_ankle_torque_nm(cop, self.weight_n, 1.0), self.kp[i], self.kv[i])
        cy = clamp(cop_offset_m(dy, vy, p.cop_lat_ky_m_per_m, p.cop_lat_kv_s), -p.cop_lat_max_m, p.cop_lat_max_m)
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
        gain = self.params.trunk_gain_rad_per_rad
        self.target[w[0]] = float(s.q[w[0]]) - gain * math.atan2(ux, uz)
        self.target[w[1]] = float(s.q[w[1]]) - gain * math.atan2(uy, uz)

    def _catch(self, s) -> Command:
        """Both feet placed: balance's law over the new support, except that a foot rocked off the floor is
        pressed back down where it stood at touch-down (balance's stand servos would pull an unloaded foot of a
        wide or long stance in toward the other)."""
        cmd = self.balance.step(s)
        if self.params.catch_line_lateral:
            self._catch_lateral_to_line(s)
        fc = s.foot_contact
        if fc["l"] == fc["r"]:
            return cmd
        side = "r" if fc["l"] else "l"
        L = self.legs
        R = L.pelvis_R(s)
        a = self.foot_at_touchdown[side].copy()
        a[2] = L.ankle_h - self.params.press_m
        t = self.balance.target
        L.set_leg(t, side, R, L.hip(np.asarray(s.root_pos, float), R, side), a, level=True)
        np.clip(t, L.lo, L.hi, out=t)
        return cmd

    def _catch_lateral_to_line(self, s) -> None:
        """Balance's frontal-plane law (hip ab/adduction shift and lateral COP under each foot, its own gains and
        clamps) with the lateral COM offset measured from the line through the two ankles at the COM's place
        along the heading instead of from their midpoint: in a staggered step stance the support is a narrow
        diagonal there, and a COM off it but beside the midpoint drifts out while balance sees no error."""
        bp = self.balance.params
        t = self.balance.target
        lo, hi = self.legs.lo, self.legs.hi
        (lx, ly), (rx, ry) = (self._to_h(s, float(s.ankle_pos[k][0]), float(s.ankle_pos[k][1])) for k in "lr")
        cx, cy = self._to_h(s, float(s.com[0]), float(s.com[1]))
        _, vy = self._to_h(s, float(s.com_vel[0]), float(s.com_vel[1]))
        # the line's reference at the COM, blended in with the stagger (none for feet side by side, all of it from
        # one foot length of stagger on: there the midpoint is the reference, as in balance)
        foot_len = self.legs.toe - self.legs.heel
        k = clamp((abs(lx - rx) - 0.5 * foot_len) / (0.5 * foot_len), 0.0, 1.0)
        y_ref = 0.5 * (ly + ry)
        if k > 0.0:
            u = clamp((cx - rx) / (lx - rx), 0.0, 1.0)
            y_ref += k * (ry + u * (ly - ry) - y_ref)
        dy = cy - y_ref
        w = clamp(bp.lateral_ky_rad_per_m * dy + bp.lateral_kv_rad_s_per_m * vy, -bp.max_hip_offset_rad,
                  bp.max_hip_offset_rad)
        cop_y = clamp(cop_offset_m(dy, vy, bp.lateral_cop_ky_m_per_m, bp.lateral_cop_kv_s),
                      -bp.lateral_cop_max_m, bp.lateral_cop_max_m)
        tau = 0.5 * self.weight_n * cop_y
        q_stand = self.balance.q_stand
        for sign, k in ((1.0, "l"), (-1.0, "r")):
            i = self.legs.j[k]["hip_abduction"]
            t[i] = min(hi[i], max(lo[i], q_stand[i] + sign * w))
            i = self.legs.j[k]["ankle_inversion"]
            t[i] = min(hi[i], max(lo[i], torque_target(s.q[i], s.qd[i], sign * tau, self.balance.kp[i],
                                                      self.balance.kv[i])))

    # --- the FSM --------------------------------------------------------------------------------------------
    def step(self, s) -> Command:
        if self.phase == "catch":
            leg = self._further_step_leg(s)
            if leg is None:
                return self._catch(s)
            self._begin_swing(s, leg)
            self.hip_z0 = float(s.root_pos[2])
        p = self.params
        L = self.legs
        t = self.target
        t[:] = self.q_stand
        R = L.pelvis_R(s)
        Rl = rz(s.heading)  # an upright pelvis with the current heading
        root = np.asarray(s.root_pos, float)
        el = s.t - self.t_phase
        sw, st = self.swing, self.stance
        if not s.foot_contact[sw]:
            self.lifted = True
        T = self.swing_time_s
        u = min(1.0, el / T)
        goal = self._step_target(s)
        blend = 0.5 - 0.5 * math.cos(math.pi * u)
        a = self.start + (goal - self.start) * blend
        if u < 1.0:
            a[2] = self.start[2] + (L.ankle_h - self.start[2]) * blend + p.lift_m * math.sin(math.pi * u)
        else:
            a[2] = L.ankle_h - min(p.press_m, p.lower_speed_m_s * (el - T))
        knee_min = math.radians(p.swing_knee_deg) * math.sin(math.pi * u) if u < 1.0 else 0.0
        L.set_leg(t, sw, R, L.hip(root, R, sw), a, knee_min=knee_min, keep_height=u >= 0.5)
        # stance leg: level the pelvis (targets for an upright pelvis), lowered a little for reach
        # ... and further, at late_drop_speed_m_s, while the swing foot has not reached the floor after its path
        # (a body rolled away from the swing side holds that hip too high for the leg to reach the floor)
        drop = p.stance_drop_m * u + min(p.max_late_drop_m, p.late_drop_speed_m_s * max(0.0, el - T))
        hip_st = np.array([root[0], root[1], min(float(root[2]), self.hip_z0 - drop)])
        a_st = np.array(s.ankle_pos[st], float)
        if not s.foot_contact[st]:  # a stance foot tipped off the floor is pressed back onto it
            a_st[2] = L.ankle_h - p.press_m
        elif p.stance_heel_down and self._to_h(s, float(s.com_vel[0]), float(s.com_vel[1]))[0] > 0.0:
            # falling forward, the stance foot rolls onto its toes: the leg reaches its ankle to the floor
            a_st[2] = L.ankle_h
        L.set_leg(t, st, Rl, L.hip(hip_st, Rl, st), a_st, level=not s.foot_contact[st])
        self._stance_hip_ff(st)
        self._stance_ankle(s, st)
        self._trunk_upright(s)
        np.clip(t, L.lo, L.hi, out=t)
        fa = s.ankle_pos[sw]
        near = math.hypot(float(fa[0]) - goal[0], float(fa[1]) - goal[1]) < p.touchdown_near_m
        if self.lifted and s.foot_contact[sw] and (u >= 1.0 or (u >= p.touchdown_min_frac and near)):
            self.landed = True  # touch-down: balance's law over the two-foot support from now on
            self.steps += 1
            self._go("catch", s)
            self.balance.on_activate(s)
            self.foot_at_touchdown = {k: np.array(s.ankle_pos[k], float) for k in "lr"}
            return self._catch(s)
        return self._swing_cmd[sw]
