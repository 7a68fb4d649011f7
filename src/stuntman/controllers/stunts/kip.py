"""The kip-up on the 3D skeleton (paper 6.2.1, Fig. 9): ``kip``.

A state-triggered FSM over keyframe poses, from lying on the back to standing. Every phase change is
triggered by a sensed event (the trunk has rolled back onto the shoulders, the body has rotated forward past
a pitch, a foot touches the floor, the COM is over the feet); elapsed time only bounds each phase as a
safeguard. The keyframes, triggers and gains marked "(CMA-ES)" were tuned by the former ``benchmarks/kip_cma.py``
(now the tuning spec ``kip-landing`` of ``stuntman tune``).

Body pitch ``phi`` (deg): the angle of the trunk's long axis (pelvis -> head) above the horizontal, measured in
the sagittal plane of the start, positive when the head is up on the side away from the feet' start
direction: 0 lying supine, < 0 rolled back onto the shoulders (head low, hips high), 90 upright.

Sign conventions (``characters.joints``): positive = the named anatomical motion; ``shoulder_flexion`` > 0
raises the arm forward (180: overhead), ``waist_flexion`` < 0 arches the back, ``wrist_flexion`` < 0 bends
the palm back.

Status: the roll back, the kick, the flight and the touchdown on the feet work; an in-flight tuck with
capture-point foot placement (``tuck_*``, ``flight_*`` of ``KipParams``, tuned by the former ``benchmarks/kip_flight_cma.py``, now the
tuning spec ``kip-flight``) lands the body in
a deep crouch over the feet, from which the rise (with a crouch guard against sitting back) stands up in most of the
trials (see ``Kip``'s "Measured").
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from stuntman.characters.poses import STAND_DEG
from stuntman.control import body_scale
from stuntman.control import conditions as C
from stuntman.control.conditions import Condition
from stuntman.control.controller import Command, Controller, GainRow, Goal, StartSpec, gain_vectors, torque_target
from stuntman.control.laws import clamp, cop_ankle_torque_nm, cop_offset_m
from stuntman.control.params import FrozenMap, Params, get_path, set_path
from stuntman.control.phases import PhaseMachine
from stuntman.controllers.getup.common import two_stage_path
from stuntman.controllers.getup.rollover import supine_config
from stuntman.sim.constants import CONTROL_DT_S, GRAVITY

CHARACTERS = ("skeleton3d",)


@dataclasses.dataclass(frozen=True)
class KipParams(Params):
    """Tunables of ``kip``. Defaults: the values it was written and tested with (poses in degrees, joints not
    listed are 0, a name without _l/_r applies to both sides; gains per N m of strength)."""

    # --- poses ---
    # lying on the back at rest: "ready" straightens into it first (rollover's supine lying pose)
    lying_deg: FrozenMap = FrozenMap({"ankle_dorsiflexion": -20.0, "shoulder_abduction": 10.0, "elbow_flexion": 10.0})
    # prepare: knees to the chest and the pelvis curled up (waist flexed) so the body rocks back onto the shoulders
    # and the back of the head. The hand-written start had the hands planted beside the head (shoulders 170,
    # elbows 130); CMA-ES preferred the arms pressing down beside the hips (shoulder_flexion -60), a head-kip support.
    prep_deg: FrozenMap = FrozenMap({  # (CMA-ES)
        "hip_flexion": 40.0, "knee_flexion": 140.0, "ankle_dorsiflexion": -30.0, "waist_flexion": 90.0,
        "shoulder_flexion": -60.0, "shoulder_abduction": 20.0, "elbow_flexion": 0.0, "wrist_flexion": -60.0,
        "neck_flexion": 45.0})
    # kick: explosive hip extension up and forward (knees tucked), arms thrown forward
    kick_deg: FrozenMap = FrozenMap({  # (CMA-ES)
        "hip_flexion": -30.0, "knee_flexion": 140.0, "ankle_dorsiflexion": -45.0, "waist_flexion": 60.0,
        "shoulder_flexion": 58.0, "shoulder_abduction": 20.0, "elbow_flexion": 0.0, "wrist_flexion": -30.0,
        "neck_flexion": -30.0})
    # land: the legs fold under the body, feet flat, arms forward (counterweight)
    land_deg: FrozenMap = FrozenMap({  # (CMA-ES)
        "hip_flexion": 20.0, "knee_flexion": 140.0, "ankle_dorsiflexion": -4.3, "waist_flexion": -10.0,
        "shoulder_flexion": 180.0, "shoulder_abduction": 90.0, "elbow_flexion": 10.0, "neck_flexion": 0.0})
    # tuck: in the flight, once the body has rotated up past tuck_phi_deg, the legs fold into a crouch (hips and
    # knees flexed, feet dorsiflexed to land flat, waist flexed): tucking speeds the forward rotation and puts the
    # feet under the buttocks for the touchdown; the hip angles then follow the capture-point feedback (CMA-ES)
    tuck_deg: FrozenMap = FrozenMap({
        "hip_flexion": 65.5, "knee_flexion": 135.1, "ankle_dorsiflexion": 8.0, "waist_flexion": 49.0,
        "shoulder_flexion": -41.0, "shoulder_abduction": 10.0, "elbow_flexion": 10.0})
    # squat: after the touchdown, a deep crouch with the trunk folded forward over the knees (the ankle's
    # dorsiflexion range, 20 deg, keeps the shank near vertical with the foot flat, so the COM is brought over the
    # feet by the hips and waist) and the arms forward as a counterweight; balance feedback below (CMA-ES)
    squat_deg: FrozenMap = FrozenMap({
        "hip_flexion": 125.0, "knee_flexion": 84.3, "ankle_dorsiflexion": 9.0, "waist_flexion": 66.5,
        "shoulder_flexion": 121.9, "shoulder_abduction": 10.0, "elbow_flexion": 10.0})
    # rise: half way (legs straightening, trunk folded over the feet), then stand
    rise_mid_deg: FrozenMap = FrozenMap({
        "hip_flexion": 80.0, "knee_flexion": 50.0, "ankle_dorsiflexion": 10.0, "waist_flexion": 30.0,
        "shoulder_flexion": 60.0, "shoulder_abduction": 10.0, "elbow_flexion": 10.0})
    stand_deg: FrozenMap = FrozenMap(STAND_DEG)  # = characters.poses "stand"
    # --- gains ---
    stiff_gains: tuple[GainRow, ...] = (GainRow("*", 4.0, 0.15),)
    # "ready" (straightening into lying_deg from whatever default relaxed into): its servo gains
    ready_gains: tuple[GainRow, ...] = (GainRow("*", 4.0, 0.15),)
    kick_gains: tuple[GainRow, ...] = (GainRow("*", 6.0, 0.15),)  # stiffer: the kick saturates the strength limits at once
    land_kp_per_nm: float = 5.806  # land and squat gains (per N m of strength): the knees absorb the landing
    land_kv_per_nm: float = 0.249
    # --- triggers and safeguards ---
    prep_rate_rad_s: float = 3.3  # prepare: the targets move toward prep_deg at most this fast
    kick_phi_deg: float = -41.4  # prepare -> kick: rolled back onto the shoulders (phi below this) ...
    kick_hip_deg: float = 40.0  # ... with the hips flexed at least this much (deg, mean of both)
    tuck_phi_deg: float = -13.434  # (CMA-ES) land -> tuck (in the flight): the body pitch has risen past this (deg)
    flight_foot_k_rad_per_m: float = 12.0  # tuck: hip flexion offset (rad) per m of capture-point-ahead-of-ankles
    #   error (feet ahead of it -> extend the hips, swinging the feet back under the body) (CMA-ES, at its bound)
    flight_dx_ref_m: float = -0.1  # tuck: the capture point this far ahead of the ankle midpoint at the touchdown (m)
    flight_rot_k_rad_per_rad: float = 0.0  # tuck: waist and knee flexion offset (rad) per rad of predicted
    #   touchdown pitch short of ...
    flight_phi_td_deg: float = 106.644  # ... this body pitch at the touchdown (deg; tucking speeds the forward rotation)
    flight_rot_max_rad: float = 0.6  # the rotation feedback's offset is clamped to this (rad)
    land_com_height_m: float = 0.5  # COM height at the touchdown in the squat (m), for the capture point
    land_phi_deg: float = 77.3  # kick -> land: the body has rotated forward past this pitch ...
    land_hands_off: bool = True  # ... (or the hands have left the floor after pushing ...
    land_hands_off_min_s: float = 0.1  # ... and the kick has lasted this long)
    ready_first: bool = True  # "ready": first straighten into lying_deg (a relaxed start, e.g. after default)...
    ready_pose_rad: float = 0.1  # ... until every |q - q_lying| is below this (rad) ...
    ready_joint_speed_rad_s: float = 0.05  # ... and the mean |qd| below this (rad/s)
    prep_max_s: float = 2.0  # safeguards (s)
    ready_max_s: float = 1.5
    kick_max_s: float = 1.0
    land_max_s: float = 1.5
    squat_max_s: float = 3.0
    rise_max_s: float = 5.0
    settle_max_s: float = 4.0
    # squat and rise: ankle COP law (as balance) and hip strategy, forward axis frozen at activation (the values
    # with three decimals are from the former benchmarks/kip_flight_cma.py: tuning spec kip-flight)
    ref_ahead_m: float = 0.048
    cop_kx_m_per_m: float = 2.102
    cop_kv_s: float = 0.35
    cop_margin_m: float = 0.015
    hip_kx_rad_per_m: float = -1.711  # hip flexion offset (rad) per m of COM-ahead error (signed; CMA-ES)
    hip_kv_rad_s_per_m: float = -0.561  # ... and per m/s of COM velocity
    waist_kx_rad_per_m: float = -2.838  # waist extension offset (rad) per m of COM-ahead error (signed; CMA-ES:
    #   < 0, COM ahead -> flex)
    waist_kv_rad_s_per_m: float = -0.912  # ... and per m/s of COM velocity
    squat_still_speed_m_s: float = 0.6  # squat -> rise: COM this slow (m/s) and inside the feet by squat_margin_m
    squat_margin_m: float = 0.0
    # trunk pitch feedback in the squat and the rise: phi below its reference (trunk leaning back) -> flex the hips
    # and the waist (rad per rad of phi error, and per rad/s of phi rate); the reference goes from
    # squat_phi_ref_deg in the squat to upright (90) at the end of the rise
    squat_phi_ref_deg: float = 122.775
    trunk_k_hip_rad_per_rad: float = 0.446
    trunk_k_waist_rad_per_rad: float = 0.3
    trunk_kd_s: float = 0.1
    trunk_max_rad: float = 0.5  # the trunk feedback's offset is clamped to this (rad)
    rise_hip_kx_rad_per_m: float = -0.583  # rise: hip strategy gains (rad per m, per m/s)
    rise_hip_kv_rad_s_per_m: float = 0.4
    rise_rate_per_s: float = 0.425  # rise: path progress per s while the COM is not behind its reference
    rise_behind_m: float = -0.05
    rise_back_speed_m_s: float = 0.1
    # crouch guard (squat and rise): once the COM has drifted more than guard_start_m behind its reference over
    # the feet (ref_ahead_m), the trunk-pitch feedback may only flex the trunk (extending it carries the COM
    # further back over the heels: the sit-back failure), the arms may swing forward (guard_k_shoulder_rad_per_m),
    # and the rise does not start until the COM is back within rise_start_behind_m of the reference. Measured
    # (grid over the guard, see the Kip docstring): guard_start_m 0.04-0.07 best; a waist guard (guard_waist:
    # the COM feedback on the waist only flexing; from 0-0.04 m behind: 5-13/20, from 0.08: 14/20, from 0.12: no
    # change), arm offsets (guard_k_shoulder_rad_per_m 3: slightly worse) and guard offsets on the hips (at their
    # 125 deg range in the squat: no effect) did not help; a CMA-ES over the guard and squat gains
    # (the former benchmarks/kip_guard_cma.py, 6 min; tuning spec kip-guard) did not beat these values either.
    guard_start_m: float = 0.05
    guard_k_shoulder_rad_per_m: float = 0.0  # shoulder flexion offset (rad) per m of COM behind (beyond guard_start_m)
    guard_max_rad: float = 0.6  # the shoulder guard offset is clamped to this (rad)
    guard_no_extend: bool = True  # with the COM behind, the trunk-pitch feedback only flexes
    guard_waist: bool = False  # with the COM behind, the COM feedback on the waist only flexes (measured worse: off) ...
    guard_waist_start_m: float = 0.05  # ... once the COM is this far behind ref_ahead_m (m)
    rise_start_behind_m: float = -0.05  # squat -> rise: also the COM no further behind ref_ahead_m than this (m)
    # --- conditions ---
    pre_com_speed_max_m_s: float = 0.1  # pre: lying still
    down_pelvis_m: float = 0.25  # failure after the kick: pelvis below this and trunk lying (tilt > down_tilt_deg)
    down_tilt_deg: float = 60.0
    head_impact_speed_m_s: float = 1.5  # the head touches the floor after the kick while the COM falls faster
    # post-condition (hand-over to balance), as prone-to-standing's: balance's pre-conditions (Appendix A) ...
    ready_com_acc_max_m_s2: float = 0.1
    ready_com_speed_max_m_s: float = 0.3
    posture_joints: tuple[str, ...] = ("hip_flexion", "knee_flexion", "waist_flexion")
    ready_posture_tol_rad: float = 0.1
    ready_tilt_max_deg: float = 20.0
    # ... and settled
    handover_margin_m: float = 0.02
    handover_com_speed_m_s: float = 0.1
    handover_posture_rad: float = 0.05
    # shaped-score bookkeeping (benchmarks, tuning): time "on the feet" counts while the pelvis is above this
    # and the trunk within this of vertical
    on_feet_pelvis_min_m: float = 0.35
    on_feet_tilt_max_deg: float = 45.0
    # --- body (``body_law``): the law's dimensional numbers (``KIP_BODY_DIMS``: flight and crouch distances,
    # speeds, rates and the gains per m or per m/s) are the reference body's and are rescaled to the body
    # (``control.body_scale``; every factor 1.0 on the reference body); the conditions are not
    scale_to_body: bool = True
    # per-body corrections (``body_adjusted``; applied before ``body_law``): each {field path: delta} map is added
    # to the fields (paths as a tuning spec names them, ``kick_deg.hip_flexion``) per unit of its feature: a female
    # body 1 (the weaker strength table of ``characters.body.SEX_STRENGTH_FACTOR``: the kick saturates every joint,
    # so the flight is lower and rotates less); a leg longer than the reference's leg / leg_ref - 1, a shorter one
    # 1 - leg / leg_ref; a floor of friction mu below ``adjust_friction_ref`` ref - mu. The conditions are not
    # adjusted. Every feature is 0 on the reference body on a friction-1.0 floor: the tuned law, bit for bit
    female_adjust: FrozenMap = FrozenMap({})
    long_leg_adjust: FrozenMap = FrozenMap({})
    short_leg_adjust: FrozenMap = FrozenMap({})
    low_friction_adjust: FrozenMap = FrozenMap({})
    adjust_friction_ref: float = 1.0


# {field: dimension} of kip's law rescaled to the body (``control.body_scale.scaled``)
KIP_BODY_DIMS = FrozenMap({
    "prep_rate_rad_s": "rate", "land_hands_off_min_s": "time",
    "flight_foot_k_rad_per_m": "per_length", "flight_dx_ref_m": "leg", "land_com_height_m": "leg",
    "ref_ahead_m": "length", "cop_kv_s": "time", "cop_margin_m": "length",
    "hip_kx_rad_per_m": "per_length", "hip_kv_rad_s_per_m": "per_speed",
    "waist_kx_rad_per_m": "per_length", "waist_kv_rad_s_per_m": "per_speed",
    "squat_still_speed_m_s": "speed", "trunk_kd_s": "time",
    "rise_hip_kx_rad_per_m": "per_length", "rise_hip_kv_rad_s_per_m": "per_speed", "rise_rate_per_s": "rate",
    "rise_behind_m": "length", "rise_back_speed_m_s": "speed", "guard_start_m": "length",
    "guard_k_shoulder_rad_per_m": "per_length", "guard_waist_start_m": "length", "rise_start_behind_m": "length"})


ADJUST_MAPS = ("female_adjust", "long_leg_adjust", "short_leg_adjust", "low_friction_adjust")


def adjust_features(p: KipParams, info, friction: float) -> tuple[float, float, float, float]:
    """(female, long leg, short leg, low friction) features of the body ``info`` on a floor of ``friction``."""
    leg = body_scale.leg_length_m(info) / body_scale.REFERENCE_LEG_M
    return (1.0 if info.sex == "female" else 0.0, max(0.0, leg - 1.0), max(0.0, 1.0 - leg),
            max(0.0, p.adjust_friction_ref - friction))


def body_adjusted(p: KipParams, info, friction: float) -> KipParams:
    """``p`` with its per-body corrections (``ADJUST_MAPS``) added, each per unit of its feature
    (``adjust_features``); ``p`` itself where every feature or every correction is 0."""
    d: dict[str, float] = {}
    for name, w in zip(ADJUST_MAPS, adjust_features(p, info, friction)):
        for path, dv in getattr(p, name).items():
            if path.split(".")[0] in ADJUST_MAPS:
                raise ValueError(f"kip {name}: a correction cannot adjust {path!r}")
            if w != 0.0 and dv != 0.0:
                d[path] = d.get(path, 0.0) + w * dv
    for path, dv in d.items():
        p = set_path(p, path, get_path(p, path, where="kip corrections") + dv, where="kip corrections")
    return p


def body_law(p: KipParams, info) -> KipParams:
    """``p`` with its dimensional numbers (``KIP_BODY_DIMS``) rescaled to the body ``info`` (``scale_to_body``;
    ``p`` itself on the reference body, where every factor is 1.0)."""
    return body_scale.scaled(p, info, KIP_BODY_DIMS) if p.scale_to_body else p


DOWN_BODIES = ("pelvis", "torso", "head", "thigh_l", "thigh_r", "shank_l", "shank_r")  # after the landing
KNEEL_BODIES = ("thigh_l", "thigh_r", "shank_l", "shank_r")  # in flight: a knee landing is a failure
PHASES = ("ready", "prep", "kick", "land", "squat", "rise", "settle")


def _body(s, name: str) -> bool:
    return bool(s.body_contact[s.character.body_index[name]])


SUPINE = C.lying("supine")
STANDING = C.standing()


def conditions(p: KipParams) -> tuple[Condition, Condition]:
    """(pre, post) of ``kip`` for params ``p`` (its perf is built per instance: it reads the phase)."""
    pre = SUPINE & C.com_speed_below(p.pre_com_speed_max_m_s) & C.commanded("kip")
    balance_ready = (C.com_acc_below(p.ready_com_acc_max_m_s2) & C.com_speed_below(p.ready_com_speed_max_m_s)
                     & C.com_in_support() & C.posture_near("stand", p.posture_joints, p.ready_posture_tol_rad)
                     & C.trunk_tilt_below(p.ready_tilt_max_deg) & C.feet_on_ground() & C.only_feet_touch())
    settled = (C.com_in_support(p.handover_margin_m) & C.capture_point_in_support(p.handover_margin_m)
               & C.com_speed_below(p.handover_com_speed_m_s)
               & C.posture_near("stand", p.posture_joints, p.handover_posture_rad))
    post = balance_ready & settled & STANDING
    return pre, post



class Kip(PhaseMachine, Controller):
    """``kip``: the kip-up, from lying on the back to standing (paper 6.2.1, Fig. 9).

    Description
        On the command ``kip`` from lying supine at rest: "ready" (straighten into ``lying_deg`` and
        wait until every joint is within ``ready_pose_rad`` of it and the joints are still: a canonical start
        whatever posture ``default`` relaxed into); "prep" (knees to the chest, pelvis curled up, arms
        pressing down beside the hips: the body rocks back onto the shoulders and the back of the head) until
        the trunk has rolled back past ``kick_phi_deg`` with the hips flexed past ``kick_hip_deg``; "kick"
        (explosive hip extension, arms thrown forward) until the body has rotated forward past ``land_phi_deg``
        or the hands are off the floor; "land" (a flight with the pelvis up to about 1 m; once the body pitch
        has risen past ``tuck_phi_deg`` with nothing touching, the body tucks into ``tuck_deg`` -- the tuck
        speeds the forward rotation -- and the hips place the feet by feedback from the sensed capture point
        (COM + v / omega0 ahead of the ankles, target ``flight_dx_ref_m``, gain ``flight_foot_k_rad_per_m``), so that the
        feet land under the COM with the trunk folded forward over the knees) until a foot touches; "squat"
        (deep crouch with the ankle COP law of ``balance``, the hip
        strategy and trunk-pitch feedback on hips and waist; the crouch guard: once the COM is more than
        ``guard_start_m`` behind its reference the trunk feedback may only flex, since extending the trunk
        carries the COM back over the heels) until the COM is over the feet, within ``rise_start_behind_m`` of its
        reference and slow; "rise"
        (targets follow squat -> ``rise_mid_deg`` -> stand, advancing only while the COM is not behind its
        reference); "settle" (stand with COM feedback) until ``balance``'s pre-conditions hold, when the
        supervisor hands over. The ballistic part (kick, land) is open loop except for its state triggers, as
        in the paper.

    Pre-conditions
        ``C_e``: lying supine. ``C_b``: |COM velocity| < ``pre_com_speed_max_m_s``. ``R(q_t)``: commanded ``kip``.

    Post-conditions
        ``balance``'s pre-conditions (Appendix A) and settled: COM and capture point ``handover_margin_m``
        inside the feet, |COM vel| < ``handover_com_speed_m_s``, hips/knees/waist within ``handover_posture_rad``
        of ``stand``; ``Sensors.standing``.

    Expected performance (failure test)
        Fails when, after the kick began, the body is back down lying (pelvis below ``down_pelvis_m`` and trunk
        tilt above ``down_tilt_deg``), when the head touches the floor after the kick with the COM falling
        faster than ``head_impact_speed_m_s``, when the pelvis, torso, head, a thigh or a shank touches the floor
        after the feet landed (``DOWN_BODIES``: sat back down, knelt or tumbled), when a thigh or shank touches
        before the feet (a knee landing), or when a phase outlasts its safeguard (``*_max_s``); and when
        ``time_budget_s`` passes.

    Measured (with ``controllers/params/kip.json``: the roll back, the neck and head servos and the kick tuned
    against the loads audit by ``tools/probes/kip_loads_cma.py``; its provenance says how)
        ``kip`` scenario seeds 0-9 (``tools/probes/kip_loads_cma.py report``): 10/10 end in ``balance``; "ready"
        straightens on soft servos (``ready_gains``), so the pelvis no longer slams into the floor (2.2-2.3 BW,
        before 5.4-5.8); the body kicks earlier in the roll back (deepest pitch about -39 deg instead of -51 to
        -56) with the chin tucked by the neck's own servos (``prep_deg`` neck_flexion 42 deg, short of the 45 deg
        stop) and the arms pressing less far back, so the back of the head carries less of the rock (it still
        touches, and the neck still reaches its stop during the kick): neck-flexion stop moment 217-239 N m
        (tolerance 310; before 707-860), head contact 3.1-3.6 BW (before 5.3-7.1), torso 11.7-29.0 BW (before
        33.3-55.2: the chest landing on the thighs in the touchdown's fold), hands 4.1-4.3 BW (before 4.5-5.9;
        the wrist force is still over its 2 kN tolerance, 2.9-3.1 kN, and seed 9 lands at 10 BW per foot).
        ``stuntman evaluate kip --character skeleton3d --trials 20``: 18/20 (before 15/20). With the human limits
        (scenario parameters ``torque_velocity=1 floor_contact=damped``): 0/10, as before: the kick saturates the
        joints' torque-velocity lines (waist 850 W, hips 569 W, shoulders 440 W, knees 1.1 kW), the pelvis rises
        to about 0.7-0.8 m instead of 0.92 and the body touches down with its pitch near 0 deg instead of about
        90, the COM about 0.3 m behind the feet, and falls back (onto the head: head-flexion extension stop
        250-270 N m against a 135 N m tolerance). Freeing any one joint group of its limit (shoulders, waist,
        hips, knees, or the rest) does not bring the flight back; the damped floor alone costs one of four
        landings (seed 1 of 0-3).

    Measured on drawn bodies (issue 14; ``stuntman evaluate kip --vary --trials 40``, seed 0 / seed 1): before
        7/40 / 13/40 (female 0/28 / 0/23: the female strength table, 0.61-0.78 of the male's per unit of size,
        leaves the kick short -- the same bodies with the male strength stand in 5 of 13 -- so the flight rises
        to ~0.78 m instead of ~0.93 and touches down with the body pitch ~50 deg and the COM ~0.23 m behind the
        ankles, and the body sits back); after (the law rescaled to the body, ``body_law``, and ``female_adjust``
        from ``tools/probes/kip_female_cma.py``, see params/kip.json): 22/40 / 24/40 (female 13/28 / 12/23, male
        9/12 / 12/17). The female bodies now touch down with the COM ~0.08 m behind the ankles. What still
        fails: the female crouch sits back in about half of the bodies (touchdown pitch ~50-60 deg); tall male
        bodies (1.88-1.95 m) touch down rotated only ~60-70 deg and sit back; male bodies on floors of friction
        below ~0.7 slip in the crouch. Per-body corrections for the leg length and the floor
        (``long_leg_adjust``, ``low_friction_adjust``; a CMA-ES over them, ``tools/probes/kip_male_cma.py``, won
        11/12 in training but 23/29 against 22/29 held out) are left empty. Default body: unchanged bit for bit.

    Measured before the params file (the dataclass defaults)
        ``stuntman evaluate kip --character skeleton3d --trials 20`` (pelvis push U[0, 40] N for 0.3 s, PD
        target offsets U[-0.03, 0.03] rad): 15/20 (75 %); ``--trials 40 --seed 1``: 33/40 (82 %); ``--seed 2``:
        30/40 (75 %) (before the crouch guard: 14/20, 32/40, 28/40). The ``kip`` scenario (``default`` holding
        the body relaxed for 1 s first) ends standing in ``balance`` for 10 of seeds 0-9 (before: 7; seeds 5, 7,
        9 sat back onto the seat in the crouch or early rise). Typical run: flight with the pelvis up to ~1.05 m,
        touchdown with the body pitch ~95-120 deg
        (trunk folded forward over the knees) and the COM within a few cm of the ankles, crouch, rise in ~3 s.
        The remaining failures land with the body pitch only ~95-105 deg and the COM 2-5 cm behind the ankles,
        and fall back onto the seat within ~1 s of the touchdown (the ankles at their dorsiflexion limit, the
        waist's COM-velocity feedback extending the trunk);
        kip then reports failure (never a false success: success is ``balance``'s pre-conditions and
        ``Sensors.standing``). Target was >= 50 %.

    Parameters
        ``KipParams``: start ``ready_*``, ``lying_deg``; keyframes ``prep_deg``, ``kick_deg``, ``land_deg``, ``tuck_deg``, ``squat_deg``,
        ``rise_mid_deg`` (CMA-ES); flight control ``tuck_phi_deg``, ``flight_foot_k_rad_per_m``, ``flight_dx_ref_m``,
        ``land_com_height_m``, ``flight_rot_k_rad_per_rad`` (rotation feedback from the predicted touchdown pitch; CMA-ES
        set it to 0, kept as a parameter), ``flight_phi_td_deg``, ``flight_rot_max_rad``; gains ``kick_gains``,
        ``land_kp_per_nm``, ``land_kv_per_nm``, ``stiff_gains``; triggers ``kick_phi_deg``, ``kick_hip_deg``,
        ``land_phi_deg``; COP law ``cop_*``, ``ref_ahead_m``; crouch balance: hip strategy ``hip_*``, waist
        ``waist_kx_rad_per_m``, ``waist_kv_rad_s_per_m``, trunk feedback ``trunk_*``, ``squat_phi_ref_deg``; crouch guard ``guard_*``,
        ``rise_start_behind_m``; rise ``rise_*``;
        safeguards ``*_max_s``; body: ``scale_to_body`` (``KIP_BODY_DIMS``), per-body corrections ``female_adjust``,
        ``long_leg_adjust``, ``short_leg_adjust``, ``low_friction_adjust``, ``adjust_friction_ref``.

    Source
        Paper section 6.2.1 and Fig. 9.
    """

    name = "kip"
    characters = CHARACTERS
    weight = 12
    sustaining = False
    time_budget_s = 12.0
    eval_horizon_s = 12.0

    params_cls = KipParams
    pre, post = conditions(KipParams())  # the defaults'; an instance rebuilds them from its params

    @classmethod
    def nominal_start(cls, kind: str) -> StartSpec:
        return StartSpec(supine_config(kind, pose_deg=cls.default_params().lying_deg), goal=Goal("kip"))

    def __init__(self, info, params=None):
        super().__init__(info, params)
        prm = self.params  # (``self.p`` is the rise's progress)
        if prm != KipParams():  # the class-level conditions are those of the defaults
            self.adopt_conditions(Kip, conditions(prm))
        self._given = prm  # the params before the body's corrections (``on_activate`` adds the floor's)
        self._use(body_law(body_adjusted(prm, info, prm.adjust_friction_ref), info))
        self.idx = {n: i for i, n in enumerate(info.hinges)}
        self.lo, self.hi = info.range_rad[:, 0], info.range_rad[:, 1]
        self.tucked = False
        self.i_waist = self.idx["waist_flexion"]
        self.phi_prev = 0.0
        self.i_hip = [self.idx["hip_flexion_l"], self.idx["hip_flexion_r"]]
        self.i_sh = [self.idx["shoulder_flexion_l"], self.idx["shoulder_flexion_r"]]
        self.weight_n = info.mass_kg * GRAVITY
        self.target = np.zeros(info.nu)
        self.cur = np.zeros(info.nu)
        self.q_from = np.zeros(info.nu)
        self.p = 0.0
        self.phase = "prep"
        self.t_phase = 0.0
        self.kicked = False
        self.landed = False
        self.fwd = (1.0, 0.0)
        self.max_pelvis = 0.0  # shaped-score bookkeeping (benchmarks): highest pelvis after the kick
        self.min_phi = 0.0  # ... and the deepest roll back (deg)
        self.land_capture = math.nan  # ... capture-point margin over the feet at the touchdown (m)
        self.land_speed = math.nan  # ... horizontal COM speed at the touchdown (m/s)
        self.t_on_feet = 0.0  # ... time on both feet after the landing (s)
        self.landed_clean = False  # ... and whether the feet touched with the pelvis and torso off the floor
        self.land_margin = math.nan  # COM support margin when the feet first touched
        self.land_phi = math.nan  # ... the body pitch (deg) and the COM ahead of the ankles (m) then
        self.land_dx = math.nan
        self.failure = ""
        self.perf = (Condition("phase_within_safeguard", "R(q)", lambda s, g: not self._stalled(s))
                     & Condition("not_back_down_lying", "C_e", lambda s, g: not self._back_down(s))
                     & Condition("no_hard_head_impact", "C_e", lambda s, g: not self._head_impact(s))
                     & Condition("not_down_after_landing", "C_e", lambda s, g: not self._sat_down(s)))

    def _use(self, prm: KipParams) -> None:
        """Run with ``prm`` (the law on this body; the conditions stay those of the given params): the phase
        safeguards, servo gains, pose vectors and COP bounds that follow from it."""
        info = self.info
        self.params = prm
        self.limits = {"ready": prm.ready_max_s, "prep": prm.prep_max_s, "kick": prm.kick_max_s,
                       "land": prm.land_max_s, "squat": prm.squat_max_s, "rise": prm.rise_max_s,
                       "settle": prm.settle_max_s}  # phase safeguards (s)
        self.kp, self.kv = gain_vectors(info, prm.stiff_gains)
        self.kp_r, self.kv_r = gain_vectors(info, prm.ready_gains)
        self.kp_k, self.kv_k = gain_vectors(info, prm.kick_gains)
        self.kp_l, self.kv_l = gain_vectors(info, (GainRow("*", prm.land_kp_per_nm, prm.land_kv_per_nm),))
        pv = lambda d: info.pose_vector(dict(d))  # noqa: E731
        self.q_prep, self.q_kick, self.q_land = pv(prm.prep_deg), pv(prm.kick_deg), pv(prm.land_deg)
        self.q_mid, self.q_stand = pv(prm.rise_mid_deg), pv(prm.stand_deg)
        self.q_squat = pv(prm.squat_deg)
        self.q_tuck = pv(prm.tuck_deg)
        self.q_lying = pv(prm.lying_deg)
        self.cop_lo = info.foot_heel_x + prm.cop_margin_m
        self.cop_hi = info.foot_toe_x - prm.cop_margin_m

    # --- sensing ------------------------------------------------------------------------------------------
    def phi_deg(self, s) -> float:
        """Body pitch (deg): 0 supine, < 0 rolled back onto the shoulders, 90 upright (see module doc)."""
        u = s.trunk_up
        back = -(self.fwd[0] * float(u[0]) + self.fwd[1] * float(u[1]))  # toward the head's start side
        return math.degrees(math.atan2(float(u[2]), back))

    def _com_fwd(self, s) -> tuple[float, float]:
        fx, fy = self.fwd
        a = s.ankle_mid
        dx = fx * (float(s.com[0]) - float(a[0])) + fy * (float(s.com[1]) - float(a[1]))
        return dx, fx * float(s.com_vel[0]) + fy * float(s.com_vel[1])

    # --- failure tests ------------------------------------------------------------------------------------
    def _stalled(self, s) -> bool:
        return s.t - self.t_phase > self.limits[self.phase]

    def _back_down(self, s) -> bool:
        prm = self.params
        return (self.kicked and s.pelvis_height < prm.down_pelvis_m and s.trunk_tilt > math.radians(prm.down_tilt_deg)
                and (_body(s, "torso") or _body(s, "pelvis")) and self.phase != "kick")

    def _head_impact(self, s) -> bool:
        prm = self.params
        return self.kicked and _body(s, "head") and float(s.com_vel[2]) < -prm.head_impact_speed_m_s

    def _sat_down(self, s) -> bool:
        """After the feet landed: the pelvis, torso or head touches the floor (sat back down or tumbled)."""
        if self.phase == "land" and any(_body(s, b) for b in KNEEL_BODIES):
            return True  # came down on the knees before the feet
        return self.landed and any(_body(s, b) for b in DOWN_BODIES)

    # --- bookkeeping -----------------------------------------------------------------------------------
    def on_activate(self, s) -> None:
        if self._given.low_friction_adjust and s.floor_friction < self._given.adjust_friction_ref:  # the floor's
            self._use(body_law(body_adjusted(self._given, self.info, s.floor_friction), self.info))
        u = s.trunk_up
        fx, fy = -float(u[0]), -float(u[1])  # from the head toward the feet: the direction it will face
        n = math.hypot(fx, fy) or 1.0
        self.fwd = (fx / n, fy / n)
        self.kicked = self.landed = self.tucked = False
        self.max_pelvis = 0.0
        self.min_phi = 0.0
        self.landed_clean = False
        self.t_on_feet = 0.0
        self.land_speed = math.nan
        self.land_capture = math.nan
        self.land_margin = math.nan
        self.p = 0.0
        self.cur[:] = s.q
        self._go("ready", s)

    # --- control ------------------------------------------------------------------------------------------
    def _feet_control(self, s, t: np.ndarray, hip_kx: float, hip_kv: float) -> None:
        """Ankle COP law (as ``balance``) and hip strategy keeping the COM over the feet (forward axis)."""
        prm = self.params
        dx, vx = self._com_fwd(s)
        err = dx - prm.ref_ahead_m
        cop = clamp(cop_offset_m(dx, vx, prm.cop_kx_m_per_m, prm.cop_kv_s, prm.ref_ahead_m), self.cop_lo, self.cop_hi)
        tau = cop_ankle_torque_nm(cop, self.weight_n)
        for x in "lr":
            i = self.idx[f"ankle_dorsiflexion_{x}"]
            t[i] = min(self.hi[i], max(self.lo[i], torque_target(s.q[i], s.qd[i], tau, self.kp[i], self.kv[i])))
            j = self.idx[f"hip_flexion_{x}"]
            t[j] = min(self.hi[j], max(self.lo[j], t[j] + hip_kx * err + hip_kv * vx))
        w = self.i_waist
        du = -prm.waist_kx_rad_per_m * err - prm.waist_kv_rad_s_per_m * vx
        if prm.guard_waist and err < -prm.guard_waist_start_m:
            du = max(du, 0.0)  # crouch guard: with the COM behind, the waist may not extend (it carries the COM back)
        t[w] = min(self.hi[w], max(self.lo[w], t[w] + du))

    def _trunk_control(self, s, t: np.ndarray, p: float) -> None:
        """Trunk pitch feedback (hips and waist), reference blending from the squat's to upright by ``p``; and the
        crouch guard (``guard_*``) while the COM is behind its reference over the feet.

        ``phi_deg`` wraps at 180: a trunk folded head-down past the horizontal reads as a negative pitch, so the
        feedback saturates at full flexion (``trunk_max_rad``) there -- the tuned behaviour that the deep squat
        relies on (an unwrapped pitch measured no better and worse with the guard)."""
        prm = self.params
        phi = self.phi_deg(s)
        rate = math.radians(phi - self.phi_prev) / CONTROL_DT_S
        self.phi_prev = phi
        ref = (1.0 - p) * prm.squat_phi_ref_deg + p * 90.0
        e = math.radians(ref - phi) - prm.trunk_kd_s * rate
        e = max(-prm.trunk_max_rad, min(prm.trunk_max_rad, e))
        dx, _ = self._com_fwd(s)
        behind = max(0.0, (prm.ref_ahead_m - dx) - prm.guard_start_m)
        if behind > 0.0 and prm.guard_no_extend:
            e = max(e, 0.0)
        for j in self.i_hip:
            t[j] = min(self.hi[j], max(self.lo[j], t[j] + prm.trunk_k_hip_rad_per_rad * e))
        w = self.i_waist
        t[w] = min(self.hi[w], max(self.lo[w], t[w] + prm.trunk_k_waist_rad_per_rad * e))
        arms = min(prm.guard_max_rad, prm.guard_k_shoulder_rad_per_m * behind)
        for j in self.i_sh:
            t[j] = min(self.hi[j], max(self.lo[j], t[j] + arms))

    def step(self, s) -> Command:
        prm = self.params
        t = self.target
        if (self.landed and s.feet_on_ground and not s.non_foot_contact and s.pelvis_height > prm.on_feet_pelvis_min_m
                and s.trunk_tilt < math.radians(prm.on_feet_tilt_max_deg)):
            self.t_on_feet += CONTROL_DT_S
        if self.kicked:
            self.max_pelvis = max(self.max_pelvis, float(s.pelvis_height))
        feet = s.foot_contact["l"] or s.foot_contact["r"]
        if self.phase == "ready":
            dev = float(np.max(np.abs(s.q - self.q_lying)))
            if (dev < prm.ready_pose_rad and float(np.mean(np.abs(s.qd))) < prm.ready_joint_speed_rad_s) or not prm.ready_first:
                self._go("prep", s)
                self.cur[:] = s.q
            else:
                return Command("pd", self.q_lying, self.kp_r, self.kv_r)
        if self.phase == "prep":
            hip = math.degrees(float(np.mean(s.q[self.i_hip])))
            self.min_phi = min(self.min_phi, self.phi_deg(s))
            if self.phi_deg(s) < prm.kick_phi_deg and hip > prm.kick_hip_deg:
                self._go("kick", s)
                self.kicked = True
            else:
                step = prm.prep_rate_rad_s * CONTROL_DT_S
                self.cur += np.clip(self.q_prep - self.cur, -step, step)
                return Command("pd", self.cur, self.kp, self.kv)
        if self.phase == "kick":
            hands = s.hand_contact["l"] or s.hand_contact["r"]
            if self.phi_deg(s) > prm.land_phi_deg or (prm.land_hands_off and not hands and self.phase_time(s) > prm.land_hands_off_min_s):
                self._go("land", s)
                self.phi_prev = self.phi_deg(s)
            else:
                return Command("pd", self.q_kick, self.kp_k, self.kv_k)
        if self.phase == "land":
            if feet:
                self.landed = True
                self.land_margin = float(s.support_margin)
                self.land_capture = float(s.capture_margin)
                self.land_speed = float(np.hypot(s.com_vel[0], s.com_vel[1]))
                self.landed_clean = not (_body(s, "pelvis") or _body(s, "torso"))
                self.land_phi = self.phi_deg(s)
                self.land_dx = self._com_fwd(s)[0]
                self._go("squat", s)
                self.phi_prev = self.phi_deg(s)
            else:
                if not self.tucked and self.phi_deg(s) > prm.tuck_phi_deg and not s.body_contact.any():
                    self.tucked = True
                phi = self.phi_deg(s)
                rate = math.radians(phi - self.phi_prev) / CONTROL_DT_S
                self.phi_prev = phi
                if not self.tucked:
                    return Command("pd", self.q_land, self.kp_l, self.kv_l)
                t[:] = self.q_tuck
                # predicted pitch at the touchdown (COM falling ballistically to land_com_height_m)
                z, vz = float(s.com[2]) - prm.land_com_height_m, float(s.com_vel[2])
                t_td = (vz + math.sqrt(max(0.0, vz * vz + 2.0 * GRAVITY * z))) / GRAVITY
                short = math.radians(prm.flight_phi_td_deg) - (math.radians(phi) + rate * t_td)
                u = max(-prm.flight_rot_max_rad, min(prm.flight_rot_max_rad, prm.flight_rot_k_rad_per_rad * short))
                for j in [self.i_waist, self.idx["knee_flexion_l"], self.idx["knee_flexion_r"]]:
                    t[j] = min(self.hi[j], max(self.lo[j], t[j] + u))
                dx, v = self._com_fwd(s)
                xcp = dx + v / math.sqrt(GRAVITY / prm.land_com_height_m)  # capture point at the touchdown height
                for j in self.i_hip:
                    t[j] = min(self.hi[j], max(self.lo[j], t[j] + prm.flight_foot_k_rad_per_m * (xcp - prm.flight_dx_ref_m)))
                return Command("pd", t, self.kp_l, self.kv_l)
        if self.phase == "squat":
            dx, v = self._com_fwd(s)
            if (s.feet_on_ground and s.support_margin > prm.squat_margin_m and s.com_speed < prm.squat_still_speed_m_s
                    and dx - prm.ref_ahead_m > prm.rise_start_behind_m):
                self._go("rise", s)
                self.q_from[:] = self.q_squat
                self.p = 0.0
            else:
                t[:] = self.q_squat
                self._feet_control(s, t, prm.hip_kx_rad_per_m, prm.hip_kv_rad_s_per_m)
                self._trunk_control(s, t, 0.0)
                return Command("pd", t, self.kp_l, self.kv_l)
        if self.phase == "rise":
            dx, v = self._com_fwd(s)
            if s.feet_on_ground and dx - prm.ref_ahead_m > prm.rise_behind_m and v > -prm.rise_back_speed_m_s:
                self.p = min(1.0, self.p + prm.rise_rate_per_s * CONTROL_DT_S)
            t[:] = two_stage_path(self.q_from, self.q_mid, self.q_stand, self.p)
            self._feet_control(s, t, prm.rise_hip_kx_rad_per_m, prm.rise_hip_kv_rad_s_per_m)
            self._trunk_control(s, t, self.p)
            if self.p >= 1.0:
                self._go("settle", s)
            return Command("pd", t, self.kp, self.kv)
        t[:] = self.q_stand
        self._feet_control(s, t, prm.hip_kx_rad_per_m, prm.hip_kv_rad_s_per_m)
        return Command("pd", t, self.kp, self.kv)

    def phase_time(self, s) -> float:
        return s.t - self.t_phase
