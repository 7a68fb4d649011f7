"""The kip-up on the 3D skeleton (paper 6.2.1, Fig. 9): ``kip``.

A state-triggered FSM over keyframe poses, from lying on the back to standing. Every phase change is
triggered by a sensed event (the trunk has rolled back onto the shoulders, the body has rotated forward past
a pitch, a foot touches the floor, the COM is over the feet); elapsed time only bounds each phase as a
safeguard. The keyframes, triggers and gains marked "(CMA-ES)" were tuned by ``benchmarks/kip_cma.py``.

Body pitch ``phi`` (deg): the angle of the trunk's long axis (pelvis -> head) above the horizontal, measured in
the sagittal plane of the start, positive when the head is up on the side away from the feet' start
direction: 0 lying supine, < 0 rolled back onto the shoulders (head low, hips high), 90 upright.

Sign conventions (``characters.joints``): positive = the named anatomical motion; ``shoulder_flexion`` > 0
raises the arm forward (180: overhead), ``waist_flexion`` < 0 arches the back, ``wrist_flexion`` < 0 bends
the palm back.

Status: the roll back, the kick, the flight and the touchdown on the feet work; an in-flight tuck with
capture-point foot placement (``TUCK_*``, ``FLIGHT_*``, tuned by ``benchmarks/kip_flight_cma.py``) lands the body in
a deep crouch over the feet, from which the rise (with a crouch guard against sitting back) stands up in most of the
trials (see ``Kip``'s "Measured").
"""

from __future__ import annotations

import math

import numpy as np

from stuntman.control import conditions as C
from stuntman.control.conditions import Condition
from stuntman.control.controller import Command, Controller, GainRow, Goal, StartSpec, gain_vectors, torque_target
from stuntman.controllers.getup3d import SUPINE_LYING_DEG, supine_config, two_stage_path
from stuntman.sim.constants import CONTROL_DT_S, GRAVITY

CHARACTERS = ("skeleton3d",)

# --- poses (deg; joints not listed are 0; a name without _l/_r applies to both sides) ---------------------
# prepare: knees to the chest and the pelvis curled up (waist flexed) so the body rocks back onto the shoulders
# and the back of the head. The hand-written start had the hands planted beside the head (shoulders 170, elbows
# 130); CMA-ES preferred the arms pressing down beside the hips (shoulder_flexion -60), a head-kip support.
PREP_DEG = {"hip_flexion": 40.0, "knee_flexion": 140.0, "ankle_dorsiflexion": -30.0, "waist_flexion": 90.0,
    "shoulder_flexion": -60.0, "shoulder_abduction": 20.0, "elbow_flexion": 0.0, "wrist_flexion": -60.0,
    "neck_flexion": 45.0}  # (CMA-ES)
# kick: explosive hip extension up and forward (knees tucked), arms thrown forward
KICK_DEG = {"hip_flexion": -30.0, "knee_flexion": 140.0, "ankle_dorsiflexion": -45.0, "waist_flexion": 60.0,
    "shoulder_flexion": 58.0, "shoulder_abduction": 20.0, "elbow_flexion": 0.0, "wrist_flexion": -30.0,
    "neck_flexion": -30.0}  # (CMA-ES)
# land: the legs fold under the body, feet flat, arms forward (counterweight)
LAND_DEG = {"hip_flexion": 20.0, "knee_flexion": 140.0, "ankle_dorsiflexion": -4.3, "waist_flexion": -10.0,
    "shoulder_flexion": 180.0, "shoulder_abduction": 90.0, "elbow_flexion": 10.0, "neck_flexion": 0.0}  # (CMA-ES)
# tuck: in the flight, once the body has rotated up past TUCK_PHI_DEG, the legs fold into a crouch (hips and
# knees flexed, feet dorsiflexed to land flat, waist flexed): tucking speeds the forward rotation and puts the
# feet under the buttocks for the touchdown; the hip angles then follow the capture-point feedback (CMA-ES)
TUCK_DEG = {"hip_flexion": 65.5, "knee_flexion": 135.1, "ankle_dorsiflexion": 8.0, "waist_flexion": 49.0,
            "shoulder_flexion": -41.0, "shoulder_abduction": 10.0, "elbow_flexion": 10.0}
# squat: after the touchdown, a deep crouch with the trunk folded forward over the knees (the ankle's
# dorsiflexion range, 20 deg, keeps the shank near vertical with the foot flat, so the COM is brought over the
# feet by the hips and waist) and the arms forward as a counterweight; balance feedback below (CMA-ES)
SQUAT_DEG = {"hip_flexion": 125.0, "knee_flexion": 84.3, "ankle_dorsiflexion": 9.0, "waist_flexion": 66.5,
             "shoulder_flexion": 121.9, "shoulder_abduction": 10.0, "elbow_flexion": 10.0}
# rise: half way (legs straightening, trunk folded over the feet), then stand
RISE_MID_DEG = {"hip_flexion": 80.0, "knee_flexion": 50.0, "ankle_dorsiflexion": 10.0, "waist_flexion": 30.0,
                "shoulder_flexion": 60.0, "shoulder_abduction": 10.0, "elbow_flexion": 10.0}
STAND_DEG = {"ankle_dorsiflexion": 5.0, "knee_flexion": 5.0, "hip_flexion": 0.0,
             "shoulder_abduction": 11.0, "elbow_flexion": 12.0}  # = characters.poses "stand"

# --- gains (per N m of strength) -------------------------------------------------------------------------
STIFF = (GainRow("*", 4.0, 0.15),)
KICK_GAINS = (GainRow("*", 6.0, 0.15),)  # stiffer than STIFF: the kick saturates the strength limits at once
LAND_KP_PER_NM = 5.806  # land and squat gains (per N m of strength): the knees absorb the landing
LAND_KV_PER_NM = 0.249

# --- triggers and safeguards ------------------------------------------------------------------------------
PREP_RATE_RAD_S = 3.3  # prepare: the targets move toward PREP_DEG at most this fast
KICK_PHI_DEG = -41.4  # prepare -> kick: rolled back onto the shoulders (phi below this) ...
KICK_HIP_DEG = 40.0  # ... with the hips flexed at least this much (deg, mean of both)
TUCK_PHI_DEG = -13.434  # (CMA-ES) land -> tuck (in the flight): the body pitch has risen past this (deg)
FLIGHT_FOOT_K = 12.0  # tuck: hip flexion offset (rad) per m of capture-point-ahead-of-ankles error (feet ahead
#   of it -> extend the hips, swinging the feet back under the body) (CMA-ES, at its bound)
FLIGHT_DX_REF_M = -0.1  # tuck: the capture point this far ahead of the ankle midpoint at the touchdown (m)
FLIGHT_ROT_K = 0.0  # tuck: waist and knee flexion offset (rad) per rad of predicted touchdown pitch short of ...
FLIGHT_PHI_TD_DEG = 106.644  # ... this body pitch at the touchdown (deg; tucking speeds the forward rotation)
FLIGHT_ROT_MAX_RAD = 0.6  # the rotation feedback's offset is clamped to this (rad)
LAND_COM_HEIGHT_M = 0.5  # COM height at the touchdown in the squat (m), for the capture point
LAND_PHI_DEG = 77.3  # kick -> land: the body has rotated forward past this pitch ...
LAND_HANDS_OFF = True  # ... (or the hands have left the floor after pushing)
READY_FIRST = True  # "ready": first straighten into SUPINE_LYING_DEG (a relaxed start, e.g. after default)...
READY_POSE_RAD = 0.1  # ... until every |q - q_lying| is below this (rad) ...
READY_JOINT_SPEED = 0.05  # ... and the mean |qd| below this (rad/s)
PREP_MAX_S = 2.0  # safeguards (s)
READY_MAX_S = 1.5
KICK_MAX_S = 1.0
LAND_MAX_S = 1.5
SQUAT_MAX_S = 3.0
RISE_MAX_S = 5.0
SETTLE_MAX_S = 4.0
# squat and rise: ankle COP law (as balance) and hip strategy, forward axis frozen at activation (the values
# with three decimals are from benchmarks/kip_flight_cma.py)
REF_AHEAD_M = 0.048
COP_KX = 2.102
COP_KV = 0.35
COP_MARGIN_M = 0.015
HIP_KX = -1.711  # hip flexion offset (rad) per m of COM-ahead error (signed; CMA-ES)
HIP_KV = -0.561  # ... and per m/s of COM velocity
WAIST_KX = -2.838  # waist extension offset (rad) per m of COM-ahead error (signed; CMA-ES: < 0, COM ahead -> flex)
WAIST_KV = -0.912  # ... and per m/s of COM velocity
SQUAT_STILL_SPEED = 0.6  # squat -> rise: COM this slow (m/s) and inside the feet by SQUAT_MARGIN_M
SQUAT_MARGIN_M = 0.0
# trunk pitch feedback in the squat and the rise: phi below its reference (trunk leaning back) -> flex the hips
# and the waist (rad per rad of phi error, and per rad/s of phi rate); the reference goes from SQUAT_PHI_REF_DEG
# in the squat to upright (90) at the end of the rise
SQUAT_PHI_REF_DEG = 122.775
TRUNK_K_HIP = 0.446
TRUNK_K_WAIST = 0.3
TRUNK_KD = 0.1
TRUNK_MAX_RAD = 0.5  # the trunk feedback's offset is clamped to this (rad)
RISE_HIP_KX = -0.583  # rise: hip strategy gains (rad per m, per m/s)
RISE_HIP_KV = 0.4
RISE_RATE = 0.425  # rise: path progress per s while the COM is not behind its reference
RISE_BEHIND_M = -0.05
RISE_BACK_SPEED = 0.1
# crouch guard (squat and rise): once the COM has drifted more than GUARD_START_M behind its reference over the
# feet (REF_AHEAD_M), the trunk-pitch feedback may only flex the trunk (extending it carries the COM further back
# over the heels: the sit-back failure), the arms may swing forward (GUARD_K_SHOULDER), and the rise does not
# start until the COM is back within RISE_START_BEHIND_M of the reference. Measured (grid over the guard, see
# the Kip docstring): GUARD_START_M 0.04-0.07 best; a waist guard (GUARD_WAIST: the COM feedback on the waist
# only flexing; from 0-0.04 m behind: 5-13/20, from 0.08: 14/20, from 0.12: no change), arm offsets
# (GUARD_K_SHOULDER 3: slightly worse) and guard offsets on the hips (at their 125 deg range in the squat: no
# effect) did not help; a CMA-ES over the guard and squat gains (benchmarks/kip_guard_cma.py, 6 min) did not
# beat these values either.
GUARD_START_M = 0.05
GUARD_K_SHOULDER = 0.0  # shoulder flexion offset (rad) per m of COM behind (beyond GUARD_START_M)
GUARD_MAX_RAD = 0.6  # the shoulder guard offset is clamped to this (rad)
GUARD_NO_EXTEND = True  # with the COM behind, the trunk-pitch feedback only flexes
GUARD_WAIST = False  # with the COM behind, the COM feedback on the waist only flexes (measured worse: off) ...
GUARD_WAIST_START_M = 0.05  # ... once the COM is this far behind REF_AHEAD_M (m)
RISE_START_BEHIND_M = -0.05  # squat -> rise: also the COM no further behind REF_AHEAD_M than this (m)
# failure tests
DOWN_PELVIS_M = 0.25  # after the kick: pelvis below this and trunk lying (tilt > DOWN_TILT_DEG): back down
DOWN_TILT_DEG = 60.0
HEAD_IMPACT_SPEED = 1.5  # m/s: the head touches the floor after the kick while the COM falls faster
# post-condition (hand-over to balance), as prone-to-standing's
HANDOVER_MARGIN_M = 0.02
HANDOVER_COM_SPEED = 0.1
HANDOVER_POSTURE_RAD = 0.05
POSTURE_JOINTS = ("hip_flexion", "knee_flexion", "waist_flexion")

DOWN_BODIES = ("pelvis", "torso", "head", "thigh_l", "thigh_r", "shank_l", "shank_r")  # after the landing
KNEEL_BODIES = ("thigh_l", "thigh_r", "shank_l", "shank_r")  # in flight: a knee landing is a failure
PHASES = ("ready", "prep", "kick", "land", "squat", "rise", "settle")


def _body(s, name: str) -> bool:
    return bool(s.body_contact[s.character.body_index[name]])


SUPINE = Condition("supine_lying", "C_e", lambda s, g: s.orientation == "supine" and s.lying)
STILL = C.com_speed_below(0.1)
BALANCE_READY = (C.com_acc_below(0.1) & C.com_speed_below(0.3) & C.com_in_support()
                 & C.posture_near("stand", POSTURE_JOINTS, 0.1) & C.trunk_tilt_below(20.0)
                 & C.feet_on_ground() & C.only_feet_touch())
SETTLED = (C.com_in_support(HANDOVER_MARGIN_M) & C.capture_point_in_support(HANDOVER_MARGIN_M)
           & C.com_speed_below(HANDOVER_COM_SPEED) & C.posture_near("stand", POSTURE_JOINTS, HANDOVER_POSTURE_RAD))
STANDING = Condition("standing", "C_b", lambda s, g: s.standing)


class Kip(Controller):
    """``kip``: the kip-up, from lying on the back to standing (paper 6.2.1, Fig. 9).

    Description
        On the command ``kip`` from lying supine at rest: "ready" (straighten into ``SUPINE_LYING_DEG`` and
        wait until every joint is within ``READY_POSE_RAD`` of it and the joints are still: a canonical start
        whatever posture ``default`` relaxed into); "prep" (knees to the chest, pelvis curled up, arms
        pressing down beside the hips: the body rocks back onto the shoulders and the back of the head) until
        the trunk has rolled back past ``KICK_PHI_DEG`` with the hips flexed past ``KICK_HIP_DEG``; "kick"
        (explosive hip extension, arms thrown forward) until the body has rotated forward past ``LAND_PHI_DEG``
        or the hands are off the floor; "land" (a flight with the pelvis up to about 1 m; once the body pitch
        has risen past ``TUCK_PHI_DEG`` with nothing touching, the body tucks into ``TUCK_DEG`` -- the tuck
        speeds the forward rotation -- and the hips place the feet by feedback from the sensed capture point
        (COM + v / omega0 ahead of the ankles, target ``FLIGHT_DX_REF_M``, gain ``FLIGHT_FOOT_K``), so that the
        feet land under the COM with the trunk folded forward over the knees) until a foot touches; "squat"
        (deep crouch with the ankle COP law of ``balance``, the hip
        strategy and trunk-pitch feedback on hips and waist; the crouch guard: once the COM is more than
        ``GUARD_START_M`` behind its reference the trunk feedback may only flex, since extending the trunk
        carries the COM back over the heels) until the COM is over the feet, within ``RISE_START_BEHIND_M`` of its
        reference and slow; "rise"
        (targets follow squat -> ``RISE_MID_DEG`` -> stand, advancing only while the COM is not behind its
        reference); "settle" (stand with COM feedback) until ``balance``'s pre-conditions hold, when the
        supervisor hands over. The ballistic part (kick, land) is open loop except for its state triggers, as
        in the paper.

    Pre-conditions
        ``C_e``: lying supine. ``C_b``: |COM velocity| < 0.1 m/s. ``R(q_t)``: commanded ``kip``.

    Post-conditions
        ``balance``'s pre-conditions (Appendix A) and settled: COM and capture point ``HANDOVER_MARGIN_M``
        inside the feet, |COM vel| < ``HANDOVER_COM_SPEED``, hips/knees/waist within ``HANDOVER_POSTURE_RAD``
        of ``stand``; ``Sensors.standing``.

    Expected performance (failure test)
        Fails when, after the kick began, the body is back down lying (pelvis below ``DOWN_PELVIS_M`` and trunk
        tilt above ``DOWN_TILT_DEG``), when the head touches the floor after the kick with the COM falling
        faster than ``HEAD_IMPACT_SPEED``, when the pelvis, torso, head, a thigh or a shank touches the floor
        after the feet landed (``DOWN_BODIES``: sat back down, knelt or tumbled), when a thigh or shank touches
        before the feet (a knee landing), or when a phase outlasts its safeguard (``*_MAX_S``); and when
        ``time_budget_s`` passes.

    Measured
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
        Start ``READY_*``; keyframes ``PREP_DEG``, ``KICK_DEG``, ``LAND_DEG``, ``TUCK_DEG``, ``SQUAT_DEG``,
        ``RISE_MID_DEG`` (CMA-ES); flight control ``TUCK_PHI_DEG``, ``FLIGHT_FOOT_K``, ``FLIGHT_DX_REF_M``,
        ``LAND_COM_HEIGHT_M``, ``FLIGHT_ROT_K`` (rotation feedback from the predicted touchdown pitch; CMA-ES
        set it to 0, kept as a parameter), ``FLIGHT_PHI_TD_DEG``, ``FLIGHT_ROT_MAX_RAD``; gains ``KICK_GAINS``,
        ``LAND_KP_PER_NM``, ``LAND_KV_PER_NM``, ``STIFF``; triggers ``KICK_PHI_DEG``, ``KICK_HIP_DEG``,
        ``LAND_PHI_DEG``; COP law ``COP_*``, ``REF_AHEAD_M``; crouch balance: hip strategy ``HIP_*``, waist
        ``WAIST_KX``, ``WAIST_KV``, trunk feedback ``TRUNK_*``, ``SQUAT_PHI_REF_DEG``; crouch guard ``GUARD_*``,
        ``RISE_START_BEHIND_M``; rise ``RISE_*``;
        safeguards ``*_MAX_S``.

    Source
        Paper section 6.2.1 and Fig. 9.
    """

    name = "kip"
    characters = CHARACTERS
    weight = 12
    sustaining = False
    time_budget_s = 12.0
    eval_horizon_s = 12.0

    pre = SUPINE & STILL & C.commanded("kip")
    post = BALANCE_READY & SETTLED & STANDING

    @classmethod
    def nominal_start(cls, kind: str) -> StartSpec:
        return StartSpec(supine_config(kind), goal=Goal("kip"))

    def __init__(self, info):
        super().__init__(info)
        self.idx = {n: i for i, n in enumerate(info.hinges)}
        self.lo, self.hi = info.range_rad[:, 0], info.range_rad[:, 1]
        self.kp, self.kv = gain_vectors(info, STIFF)
        self.kp_k, self.kv_k = gain_vectors(info, KICK_GAINS)
        self.kp_l, self.kv_l = gain_vectors(info, (GainRow("*", LAND_KP_PER_NM, LAND_KV_PER_NM),))
        pv = lambda d: info.pose_vector(dict(d))  # noqa: E731
        self.q_prep, self.q_kick, self.q_land = pv(PREP_DEG), pv(KICK_DEG), pv(LAND_DEG)
        self.q_mid, self.q_stand = pv(RISE_MID_DEG), pv(STAND_DEG)
        self.q_squat = pv(SQUAT_DEG)
        self.q_tuck = pv(TUCK_DEG)
        self.q_lying = pv(SUPINE_LYING_DEG)
        self.tucked = False
        self.i_waist = self.idx["waist_flexion"]
        self.phi_prev = 0.0
        self.i_hip = [self.idx["hip_flexion_l"], self.idx["hip_flexion_r"]]
        self.i_sh = [self.idx["shoulder_flexion_l"], self.idx["shoulder_flexion_r"]]
        self.weight_n = info.mass_kg * GRAVITY
        self.cop_lo = info.foot_heel_x + COP_MARGIN_M
        self.cop_hi = info.foot_toe_x - COP_MARGIN_M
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
    LIMITS = {"ready": READY_MAX_S, "prep": PREP_MAX_S, "kick": KICK_MAX_S, "land": LAND_MAX_S, "squat": SQUAT_MAX_S,
              "rise": RISE_MAX_S, "settle": SETTLE_MAX_S}

    def _stalled(self, s) -> bool:
        return s.t - self.t_phase > self.LIMITS[self.phase]

    def _back_down(self, s) -> bool:
        return (self.kicked and s.pelvis_height < DOWN_PELVIS_M and s.trunk_tilt > math.radians(DOWN_TILT_DEG)
                and (_body(s, "torso") or _body(s, "pelvis")) and self.phase != "kick")

    def _head_impact(self, s) -> bool:
        return self.kicked and _body(s, "head") and float(s.com_vel[2]) < -HEAD_IMPACT_SPEED

    def _sat_down(self, s) -> bool:
        """After the feet landed: the pelvis, torso or head touches the floor (sat back down or tumbled)."""
        if self.phase == "land" and any(_body(s, b) for b in KNEEL_BODIES):
            return True  # came down on the knees before the feet
        return self.landed and any(_body(s, b) for b in DOWN_BODIES)

    # --- bookkeeping -----------------------------------------------------------------------------------
    def _go(self, phase: str, s) -> None:
        self.phase, self.t_phase = phase, s.t

    def on_activate(self, s) -> None:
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
        dx, vx = self._com_fwd(s)
        err = dx - REF_AHEAD_M
        cop = max(self.cop_lo, min(self.cop_hi, dx + COP_KX * err + COP_KV * vx))
        tau = -0.5 * self.weight_n * cop
        for x in "lr":
            i = self.idx[f"ankle_dorsiflexion_{x}"]
            t[i] = min(self.hi[i], max(self.lo[i], torque_target(s.q[i], s.qd[i], tau, self.kp[i], self.kv[i])))
            j = self.idx[f"hip_flexion_{x}"]
            t[j] = min(self.hi[j], max(self.lo[j], t[j] + hip_kx * err + hip_kv * vx))
        w = self.i_waist
        du = -WAIST_KX * err - WAIST_KV * vx
        if GUARD_WAIST and err < -GUARD_WAIST_START_M:
            du = max(du, 0.0)  # crouch guard: with the COM behind, the waist may not extend (it carries the COM back)
        t[w] = min(self.hi[w], max(self.lo[w], t[w] + du))

    def _trunk_control(self, s, t: np.ndarray, p: float) -> None:
        """Trunk pitch feedback (hips and waist), reference blending from the squat's to upright by ``p``; and the
        crouch guard (``GUARD_*``) while the COM is behind its reference over the feet.

        ``phi_deg`` wraps at 180: a trunk folded head-down past the horizontal reads as a negative pitch, so the
        feedback saturates at full flexion (``TRUNK_MAX_RAD``) there -- the tuned behaviour that the deep squat
        relies on (an unwrapped pitch measured no better and worse with the guard)."""
        phi = self.phi_deg(s)
        rate = math.radians(phi - self.phi_prev) / CONTROL_DT_S
        self.phi_prev = phi
        ref = (1.0 - p) * SQUAT_PHI_REF_DEG + p * 90.0
        e = math.radians(ref - phi) - TRUNK_KD * rate
        e = max(-TRUNK_MAX_RAD, min(TRUNK_MAX_RAD, e))
        dx, _ = self._com_fwd(s)
        behind = max(0.0, (REF_AHEAD_M - dx) - GUARD_START_M)
        if behind > 0.0 and GUARD_NO_EXTEND:
            e = max(e, 0.0)
        for j in self.i_hip:
            t[j] = min(self.hi[j], max(self.lo[j], t[j] + TRUNK_K_HIP * e))
        w = self.i_waist
        t[w] = min(self.hi[w], max(self.lo[w], t[w] + TRUNK_K_WAIST * e))
        arms = min(GUARD_MAX_RAD, GUARD_K_SHOULDER * behind)
        for j in self.i_sh:
            t[j] = min(self.hi[j], max(self.lo[j], t[j] + arms))

    def step(self, s) -> Command:
        t = self.target
        if (self.landed and s.feet_on_ground and not s.non_foot_contact and s.pelvis_height > 0.35
                and s.trunk_tilt < math.radians(45.0)):
            self.t_on_feet += CONTROL_DT_S
        if self.kicked:
            self.max_pelvis = max(self.max_pelvis, float(s.pelvis_height))
        feet = s.foot_contact["l"] or s.foot_contact["r"]
        if self.phase == "ready":
            dev = float(np.max(np.abs(s.q - self.q_lying)))
            if (dev < READY_POSE_RAD and float(np.mean(np.abs(s.qd))) < READY_JOINT_SPEED) or not READY_FIRST:
                self._go("prep", s)
                self.cur[:] = s.q
            else:
                return Command("pd", self.q_lying, self.kp, self.kv)
        if self.phase == "prep":
            hip = math.degrees(float(np.mean(s.q[self.i_hip])))
            self.min_phi = min(self.min_phi, self.phi_deg(s))
            if self.phi_deg(s) < KICK_PHI_DEG and hip > KICK_HIP_DEG:
                self._go("kick", s)
                self.kicked = True
            else:
                step = PREP_RATE_RAD_S * CONTROL_DT_S
                self.cur += np.clip(self.q_prep - self.cur, -step, step)
                return Command("pd", self.cur, self.kp, self.kv)
        if self.phase == "kick":
            hands = s.hand_contact["l"] or s.hand_contact["r"]
            if self.phi_deg(s) > LAND_PHI_DEG or (LAND_HANDS_OFF and not hands and self.phase_time(s) > 0.1):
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
                if not self.tucked and self.phi_deg(s) > TUCK_PHI_DEG and not s.body_contact.any():
                    self.tucked = True
                phi = self.phi_deg(s)
                rate = math.radians(phi - self.phi_prev) / CONTROL_DT_S
                self.phi_prev = phi
                if not self.tucked:
                    return Command("pd", self.q_land, self.kp_l, self.kv_l)
                t[:] = self.q_tuck
                # predicted pitch at the touchdown (COM falling ballistically to LAND_COM_HEIGHT_M)
                z, vz = float(s.com[2]) - LAND_COM_HEIGHT_M, float(s.com_vel[2])
                t_td = (vz + math.sqrt(max(0.0, vz * vz + 2.0 * GRAVITY * z))) / GRAVITY
                short = math.radians(FLIGHT_PHI_TD_DEG) - (math.radians(phi) + rate * t_td)
                u = max(-FLIGHT_ROT_MAX_RAD, min(FLIGHT_ROT_MAX_RAD, FLIGHT_ROT_K * short))
                for j in [self.i_waist, self.idx["knee_flexion_l"], self.idx["knee_flexion_r"]]:
                    t[j] = min(self.hi[j], max(self.lo[j], t[j] + u))
                dx, v = self._com_fwd(s)
                xcp = dx + v / math.sqrt(GRAVITY / LAND_COM_HEIGHT_M)  # capture point at the touchdown height
                for j in self.i_hip:
                    t[j] = min(self.hi[j], max(self.lo[j], t[j] + FLIGHT_FOOT_K * (xcp - FLIGHT_DX_REF_M)))
                return Command("pd", t, self.kp_l, self.kv_l)
        if self.phase == "squat":
            dx, v = self._com_fwd(s)
            if (s.feet_on_ground and s.support_margin > SQUAT_MARGIN_M and s.com_speed < SQUAT_STILL_SPEED
                    and dx - REF_AHEAD_M > RISE_START_BEHIND_M):
                self._go("rise", s)
                self.q_from[:] = self.q_squat
                self.p = 0.0
            else:
                t[:] = self.q_squat
                self._feet_control(s, t, HIP_KX, HIP_KV)
                self._trunk_control(s, t, 0.0)
                return Command("pd", t, self.kp_l, self.kv_l)
        if self.phase == "rise":
            dx, v = self._com_fwd(s)
            if s.feet_on_ground and dx - REF_AHEAD_M > RISE_BEHIND_M and v > -RISE_BACK_SPEED:
                self.p = min(1.0, self.p + RISE_RATE * CONTROL_DT_S)
            t[:] = two_stage_path(self.q_from, self.q_mid, self.q_stand, self.p)
            self._feet_control(s, t, RISE_HIP_KX, RISE_HIP_KV)
            self._trunk_control(s, t, self.p)
            if self.p >= 1.0:
                self._go("settle", s)
            return Command("pd", t, self.kp, self.kv)
        t[:] = self.q_stand
        self._feet_control(s, t, HIP_KX, HIP_KV)
        return Command("pd", t, self.kp, self.kv)

    def phase_time(self, s) -> float:
        return s.t - self.t_phase
