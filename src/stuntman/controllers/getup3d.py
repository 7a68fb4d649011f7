"""Getting up on the 3D skeleton (paper Fig. 1, frames 4-9): ``rollover`` and ``prone-to-standing``.

Both are closed-loop finite state machines over keyframe poses (module-level dicts of degrees below): each
phase drives the PD servos toward its keyframe, and the phase changes when a *sensed* event happens (the
trunk has turned past its side, the hands touch the floor, the knees carry the weight, the centre of
mass (COM) is over the support formed by the current contact points); elapsed time is only a safeguard
(each phase has a maximum duration after which the controller reports failure). The keyframe angles and
gains marked "(CMA-ES)" were found by ``benchmarks/optimise_getup3d.py`` (a compact CMA-ES scored by the
post-conditions over several perturbed starts).

Orientation of a lying body: ``Sensors.heading`` (the pelvis yaw) is undefined when the pelvis is on its
back or front, so these controllers use the torso's axes instead: ``trunk_fwd[2]`` (the anterior axis' z
component) is +1 supine, 0 on a side and -1 prone.

Status: ``rollover`` and the first stage of ``prone-to-standing`` (``prone-to-all-fours``) are reliable
(20/20 under ``stuntman evaluate``'s small perturbations). ``prone-to-standing`` does not reach standing
yet: the push ends on hands and tucked toes with the COM about 0.6 m ahead of the feet, and its "stoop"
phase cannot bring the COM back over the feet; it reports failure (``on_feet_ok``) instead.

Sign conventions (``characters.joints``): positive = the named anatomical motion; ``waist_rotation`` > 0
turns the chest to the left, ``hip_abduction`` < 0 adducts (crosses the leg over the other one).
"""

from __future__ import annotations

import math

import numpy as np

from stuntman.control import conditions as C
from stuntman.control.conditions import Condition
from stuntman.control.controller import Command, Controller, GainRow, Goal, StartSpec, gain_vectors
from stuntman.sim.geometry import convex_hull, signed_distance

CHARACTERS = ("skeleton3d",)
CONTROL_DT_S = 0.02

# --- poses (degrees; joints not listed are 0) -------------------------------------------------------------
# Lying on the back at rest (the nominal start of rollover, as ``default`` leaves a supine body).
SUPINE_LYING_DEG = {"ankle_dorsiflexion": -20.0, "shoulder_abduction": 10.0, "elbow_flexion": 10.0}
# Lying face down, extended: arms along the trunk, feet pointed (instep down). The end pose of rollover
# and the nominal start of prone-to-standing.
PRONE_LYING_DEG = {"ankle_dorsiflexion": -40.0, "shoulder_abduction": 10.0, "elbow_flexion": 10.0}

# --- gains (per N m of strength) -------------------------------------------------------------------------
STIFF = (GainRow("*", 4.0, 0.15),)
MEDIUM = (GainRow("*", 2.0, 0.12),)
SOFT = (GainRow("*", 0.6, 0.06),)


def _body(s, name: str) -> bool:
    return bool(s.body_contact[s.character.body_index[name]])


def _any_body(s, names) -> bool:
    bi = s.character.body_index
    return any(bool(s.body_contact[bi[n]]) for n in names)


def _deg_vec(info, pose: dict) -> np.ndarray:
    return info.pose_vector(dict(pose))


class _KeyframeFSM(Controller):
    """Shared machinery: phase bookkeeping and a rate-limited move toward each phase's keyframe."""

    characters = CHARACTERS
    sustaining = False

    def __init__(self, info):
        super().__init__(info)
        self.idx = {n: i for i, n in enumerate(info.hinges)}
        self.lo, self.hi = info.range_rad[:, 0], info.range_rad[:, 1]
        self.phase = None
        self.t_phase = 0.0

    def _go(self, phase: str, s) -> None:
        self.phase = phase
        self.t_phase = s.t

    def phase_time(self, s) -> float:
        return s.t - self.t_phase

    def _j(self, name: str) -> int:
        return self.idx[name]


# =========================================================================================================
# rollover
# =========================================================================================================
# Rolls to the left (the body turns about its long axis, left side down). Three keyframes (CMA-ES):
#   ROLL_PREP: left arm overhead (the body rolls over it, not onto it), right arm and right leg reach
#              across the body, chest and head turn left; held until the trunk has turned ROLL_SIDE_COS.
#   ROLL_OVER: the right leg and arm carry on over; held until the anterior axis points down
#              (trunk_fwd z < ROLL_PRONE_COS).
#   ROLL_LAND: extend into PRONE_LYING_DEG with medium then soft gains until at rest.
ROLL_COIL_DEG = {"shoulder_flexion_l": 142.9, "shoulder_abduction_l": 26.0, "elbow_flexion_l": 0.6,
                 "shoulder_flexion_r": 31.7, "shoulder_abduction_r": 26.1, "elbow_flexion_r": 69.0,
                 "hip_flexion_r": 99.4, "hip_abduction_r": -11.6, "hip_rotation_r": 8.6, "knee_flexion_r":
                 95.6, "hip_flexion_l": 38.7, "knee_flexion_l": 5.9, "waist_rotation": 28.1, "waist_lateral":
                 2.0, "neck_rotation": -5.1, "neck_flexion": 45, "ankle_dorsiflexion": -16.8}  # (CMA-ES)
ROLL_PREP_DEG = {"shoulder_flexion_l": 160.4, "shoulder_abduction_l": 1.7, "elbow_flexion_l": 0,
                 "shoulder_flexion_r": 109.6, "shoulder_abduction_r": -14.5, "elbow_flexion_r": 3.5,
                 "hip_flexion_r": 68.5, "hip_abduction_r": -5.2, "hip_rotation_r": 40, "knee_flexion_r": 77.6,
                 "hip_flexion_l": 69.3, "knee_flexion_l": 0, "waist_rotation": 30, "waist_lateral": 10.9,
                 "neck_rotation": 63.9, "neck_flexion": -45, "ankle_dorsiflexion": -21.7}  # (CMA-ES)
ROLL_OVER_DEG = {"shoulder_flexion_l": 176.3, "shoulder_abduction_l": 5.5, "elbow_flexion_l": 0,
                 "shoulder_flexion_r": 149.9, "shoulder_abduction_r": 8.7, "elbow_flexion_r": 11.4,
                 "hip_flexion_r": 18.9, "hip_abduction_r": -21.2, "hip_rotation_r": -12.5, "knee_flexion_r":
                 19.8, "hip_flexion_l": 29.9, "knee_flexion_l": 65.1, "waist_rotation": 30, "waist_lateral":
                 2.4, "neck_rotation": 6.1, "neck_flexion": -7.1, "ankle_dorsiflexion": -34.0}  # (CMA-ES)
ROLL_LAND_DEG = dict(PRONE_LYING_DEG)
ROLL_SIDE_COS = 0.0  # trunk_fwd z below this: the trunk has turned onto its side -> ROLL_OVER
ROLL_PRONE_COS = -0.7  # below this: face down -> ROLL_LAND
ROLL_COIL_TOL_RAD = 0.15  # coil -> prep once the mean |q - coil| of the moving joints is below this ...
ROLL_COIL_MAX_S = 0.8  # ... or after this long (the coil only readies the limbs; nothing is judged by it)
ROLL_PREP_MAX_S = 2.5  # safeguards: a phase that lasts longer has failed
ROLL_OVER_MAX_S = 2.5
ROLL_LAND_MEDIUM_S = 0.6  # after landing: medium gains this long, then soft (lets the body settle)
ROLL_GAINS = STIFF

# rollover post-condition: prone, extended and fairly straight, at rest
STRAIGHT_HIP_FLEX_DEG = (-20.0, 30.0)
STRAIGHT_KNEE_MAX_DEG = 35.0
STRAIGHT_HIP_ABD_DEG = (-12.0, 30.0)  # no crossed legs
STRAIGHT_SHOULDER_ABD_MIN_DEG = -10.0  # no arm across (under) the body
STRAIGHT_SHOULDER_FLEX_DEG = (-60.0, 60.0)  # arms along the trunk (not overhead, not under the chest)
STRAIGHT_WAIST_ROT_MAX_DEG = 15.0


def _straight(s) -> bool:
    q = s.q
    ix = s.character.info.hinges.index
    d = math.degrees
    for side in ("l", "r"):
        hf, ha = d(q[ix(f"hip_flexion_{side}")]), d(q[ix(f"hip_abduction_{side}")])
        if not (STRAIGHT_HIP_FLEX_DEG[0] < hf < STRAIGHT_HIP_FLEX_DEG[1]):
            return False
        if not (STRAIGHT_HIP_ABD_DEG[0] < ha < STRAIGHT_HIP_ABD_DEG[1]):
            return False
        if d(q[ix(f"knee_flexion_{side}")]) > STRAIGHT_KNEE_MAX_DEG:
            return False
        if d(q[ix(f"shoulder_abduction_{side}")]) < STRAIGHT_SHOULDER_ABD_MIN_DEG:
            return False
        sf = d(q[ix(f"shoulder_flexion_{side}")])
        if not (STRAIGHT_SHOULDER_FLEX_DEG[0] < sf < STRAIGHT_SHOULDER_FLEX_DEG[1]):
            return False
    return abs(d(q[ix("waist_rotation")])) < STRAIGHT_WAIST_ROT_MAX_DEG


SUPINE = Condition("supine_lying", "C_e", lambda s, g: s.orientation == "supine" and s.lying)
PRONE = Condition("prone_lying", "C_e", lambda s, g: s.orientation == "prone" and s.lying)
STRAIGHT = Condition("extended_straight(no crossed legs/arms)", "R(q)", lambda s, g: _straight(s))
COM_STILL = C.com_speed_below(0.1)
FEET_UP = Condition("pelvis_below_0.35m", "C_e", lambda s, g: s.pelvis_height < 0.35)


class Rollover(_KeyframeFSM):
    """``rollover``: from lying on the back to lying face down (paper 6.1.5, Fig. 1 frame 4).

    Description
        A three-keyframe roll to the left, each keyframe held until a sensed event: ``ROLL_PREP_DEG``
        (left arm overhead, right arm and right leg reaching across, chest and head turned left) until the
        trunk has turned onto its side (``trunk_fwd`` z < ``ROLL_SIDE_COS``); ``ROLL_OVER_DEG`` (right leg
        and arm carry on over) until it faces down (z < ``ROLL_PRONE_COS``); then ``ROLL_LAND_DEG``
        (extended prone, arms along the trunk) with medium, then soft gains until the body comes to rest.

    Pre-conditions
        ``C_e``: lying supine (``orientation == "supine"`` and ``lying``). ``C_b``: |COM velocity| < 0.1 m/s
        (no movement of the COM, as in the paper).

    Post-conditions
        ``C_e``: lying prone. ``R(q)``: extended and fairly straight: hips within
        ``STRAIGHT_HIP_FLEX_DEG`` / ``STRAIGHT_HIP_ABD_DEG`` (no crossed legs), knees below
        ``STRAIGHT_KNEE_MAX_DEG``, arms along the trunk (``STRAIGHT_SHOULDER_*``), waist untwisted;
        at rest (``Sensors.at_rest``).

    Expected performance (failure test)
        Fails when the body gets up off the ground (pelvis above 0.35 m: something pushed it), when a phase
        outlasts its safeguard (``ROLL_PREP_MAX_S``, ``ROLL_OVER_MAX_S``: the roll stalled, e.g. pinned
        by a push), or when it rolls back to supine after having reached its side; and when
        ``time_budget_s`` passes.

    Parameters
        Keyframes ``ROLL_PREP_DEG``, ``ROLL_OVER_DEG``, ``ROLL_LAND_DEG`` (CMA-ES), thresholds
        ``ROLL_SIDE_COS``, ``ROLL_PRONE_COS``, gains ``ROLL_GAINS``, ``SOFT``.

    Source
        Paper section 6.1.5, Fig. 1 (frame 4), Fig. 3 (default -> rollover -> prone-to-standing).
    """

    __doc__ = __doc__
    name = "rollover"
    weight = 12
    time_budget_s = 8.0
    eval_horizon_s = 8.0

    pre = SUPINE & COM_STILL
    post = PRONE & STRAIGHT & C.at_rest()

    @classmethod
    def nominal_start(cls, kind: str) -> StartSpec:
        from stuntman.sim.world import CharacterConfig

        return StartSpec(CharacterConfig(kind=kind, name="c0", pose=dict(SUPINE_LYING_DEG), placement="ground",
                                         pitch_deg=-90.0), goal=Goal("rollover"))

    def __init__(self, info):
        super().__init__(info)
        self.kp, self.kv = gain_vectors(info, ROLL_GAINS)
        self.kp_soft, self.kv_soft = gain_vectors(info, SOFT)
        self.q_coil = _deg_vec(info, ROLL_COIL_DEG)
        self.i_coil = np.array([self.idx[k if k in self.idx else k + "_l"] for k in ROLL_COIL_DEG
                                if (k in self.idx or k + "_l" in self.idx)])
        self.q_prep = _deg_vec(info, ROLL_PREP_DEG)
        self.q_over = _deg_vec(info, ROLL_OVER_DEG)
        self.q_land = _deg_vec(info, ROLL_LAND_DEG)
        self.max_reached_side = False
        rolled_back = Condition("not_rolled_back_to_supine", "C_e",
                                lambda s, g: not (self.max_reached_side and s.orientation == "supine"))
        stalled = Condition("phase_within_safeguard", "R(q)", lambda s, g: not self._stalled(s))
        self.perf = FEET_UP & rolled_back & stalled
        self.phase = "coil"

    def on_activate(self, s) -> None:
        self._go("coil", s)
        self.max_reached_side = False

    def _stalled(self, s) -> bool:
        t = s.t - self.t_phase
        return (self.phase == "prep" and t > ROLL_PREP_MAX_S) or (self.phase == "over" and t > ROLL_OVER_MAX_S)

    def step(self, s) -> Command:
        fz = float(s.trunk_fwd[2])
        if self.phase == "coil":
            err = float(np.mean(np.abs(s.q[self.i_coil] - self.q_coil[self.i_coil])))
            if err < ROLL_COIL_TOL_RAD or self.phase_time(s) > ROLL_COIL_MAX_S:
                self._go("prep", s)
            else:
                return Command("pd", self.q_coil, self.kp, self.kv)
        if self.phase == "prep" and fz < ROLL_SIDE_COS:
            self._go("over", s)
            self.max_reached_side = True
        if self.phase == "over" and fz < ROLL_PRONE_COS:
            self._go("land", s)
        if self.phase == "prep":
            return Command("pd", self.q_prep, self.kp, self.kv)
        if self.phase == "over":
            return Command("pd", self.q_over, self.kp, self.kv)
        if self.phase_time(s) < ROLL_LAND_MEDIUM_S:
            return Command("pd", self.q_land, self.kp, self.kv)
        return Command("pd", self.q_land, self.kp_soft, self.kv_soft)


# =========================================================================================================
# prone-to-standing
# =========================================================================================================
# Phase keyframes (CMA-ES where marked). "hands": the hands go to the floor beside the chest (elbows up and
# back). "push": the arms straighten and the hips and knees fold under the body: hands and knees (toes
# tucked). "squat": the knees extend onto the tucked toes and the hips go up and back (hands + feet).
# "stoop" and the rise: closed loop over the feet (see ProneToStanding).
PTS_HANDS_DEG = {"shoulder_flexion": -56.4, "shoulder_abduction": 120.3, "elbow_flexion": 138.8,
                 "elbow_pronation": -13.2, "wrist_flexion": -55.9, "ankle_dorsiflexion": -45, "neck_flexion":
                 -45}  # (CMA-ES)
PTS_PUSH_DEG = {"shoulder_flexion": 81.5, "shoulder_abduction": 7.6, "elbow_flexion": 3.9, "wrist_flexion":
                -50.3, "hip_flexion": 125, "knee_flexion": 100.1, "ankle_dorsiflexion": 20, "waist_flexion":
                -29.0, "neck_flexion": -19.6}  # (CMA-ES)
PTS_SQUAT_DEG = {"shoulder_flexion": 109.2, "shoulder_abduction": 34.2, "elbow_flexion": 0.4, "wrist_flexion":
                 -70, "hip_flexion": 91.1, "knee_flexion": 58.2, "ankle_dorsiflexion": 20, "waist_flexion":
                 10.3, "neck_flexion": -1.4}  # (CMA-ES)
# The stoop: feet flat, knees bent, trunk folded over the thighs, hands near the floor; the rise path goes
# from here to ``stand`` (COM over the feet all along).
PTS_STOOP_DEG = {"shoulder_flexion": 90.0, "shoulder_abduction": 10.0, "elbow_flexion": 5.0,
                 "hip_flexion": 115.0, "knee_flexion": 50.0, "ankle_dorsiflexion": 20.0, "waist_flexion": 40.0,
                 "neck_flexion": 0.0}
PTS_MID_DEG = {"shoulder_flexion": 60.0, "shoulder_abduction": 10.0, "elbow_flexion": 10.0,
               "hip_flexion": 80.0, "knee_flexion": 35.0, "ankle_dorsiflexion": 15.0, "waist_flexion": 25.0}
PTS_STAND_DEG = {"ankle_dorsiflexion": 5.0, "knee_flexion": 5.0, "hip_flexion": 0.0,
                 "shoulder_abduction": 11.0, "elbow_flexion": 12.0}  # = characters.poses "stand"
PTS_GAINS = STIFF
PTS_MOVE_RATE_RAD_S = 2.5  # keyframe phases: the targets move toward the keyframe at most this fast
PTS_HANDS_MAX_S = 1.5  # safeguards (s)
PTS_HANDS_TOL_RAD = 0.25  # hands -> push: both hands touch and the arms are within this (mean) of HANDS
PTS_PUSH_MAX_S = 3.0
PTS_PUSH_PELVIS_M = 0.38  # push -> squat: hands and knees (or feet) carry the body, pelvis above this
PTS_SQUAT_MAX_S = 3.0
PTS_STOOP_MAX_S = 3.0
PTS_RISE_MAX_S = 5.0
PTS_FEET_MARGIN_M = 0.02  # stoop -> rise: the COM is this far inside the feet's support polygon
PTS_RISE_RATE = 0.5  # path progress per s while the COM is over the feet
PTS_RISE_GATE_M = 0.0  # progress only while the COM is at least this far inside the feet's support
PTS_REF_AHEAD_M = 0.05  # COM reference ahead of the ankles during the rise (m)
PTS_COP_KX = 1.5  # COP law of the rise (as balance): m/m and s
PTS_COP_KV = 0.35
PTS_COP_MARGIN_M = 0.015
PTS_HIP_KX = 2.0  # hip flexion offset per m of COM error (COM ahead of the reference -> flex, hips back)
PTS_HIP_KV = 0.5
PTS_ON_FEET_PELVIS_M = 0.4  # activated with both feet down and the pelvis above this: start at the stoop
PTS_FAIL_PELVIS_M = 0.25
ALL_FOURS_COM_SPEED = 0.1  # once on hands and knees, the pelvis below this: collapsed
GRAVITY = 9.81


def _hands_down(s) -> bool:
    return s.hand_contact["l"] or s.hand_contact["r"] or _any_body(s, ("forearm_l", "forearm_r"))


def _knees_down(s) -> bool:
    return _body(s, "shank_l") and _body(s, "shank_r")


def _trunk_down(s) -> bool:
    return _any_body(s, ("pelvis", "torso", "head"))


def _not_on_arms(s) -> bool:
    """Prone and not lying on the arms: the upper arms are beside the trunk (not adducted under it)."""
    q, ix = s.q, s.character.info.hinges.index
    return all(q[ix(f"shoulder_abduction_{x}")] > math.radians(STRAIGHT_SHOULDER_ABD_MIN_DEG) for x in "lr")


def _all_fours(s) -> bool:
    """Hands and knees (or tucked toes) carry the body; pelvis, torso and head are off the floor."""
    legs = _knees_down(s) or s.feet_on_ground
    return (s.hand_contact["l"] and s.hand_contact["r"] and legs and not _trunk_down(s)
            and s.pelvis_height > PTS_PUSH_PELVIS_M)


ALL_FOURS = Condition("on_all_fours(hands+knees|feet, trunk off, pelvis>0.38m)", "C_e", lambda s, g: _all_fours(s))
NOT_ON_ARMS = Condition("not_lying_on_arms", "R(q)", lambda s, g: _not_on_arms(s))
BALANCE_READY = (C.com_acc_below(0.1) & C.com_speed_below(0.3) & C.com_in_support()
                 & C.posture_near("stand", ("hip_flexion", "knee_flexion", "waist_flexion"), 0.1)
                 & C.trunk_tilt_below(20.0) & C.feet_on_ground() & C.only_feet_touch())


class ProneToStanding(_KeyframeFSM):
    """``prone-to-standing``: from lying face down to standing, handing over to ``balance`` (paper 6.1.6).

    Description
        A state-triggered FSM (Fig. 1 frames 5-9). "hands": the hands go to the floor beside the chest;
        once both touch, "push": the arms straighten while hips and knees fold under the body (hands and
        knees). Once the knees and hands carry the body (pelvis above ``PTS_PUSH_PELVIS_M``, trunk off the
        floor), "squat": the knees extend onto the tucked toes and the hips go up and back; once both
        feet carry weight and the knees are off the floor, "stoop": the COM is moved back over the feet
        (ankle centre-of-pressure law as in ``balance``, hip flexion feedback) until it is
        ``PTS_FEET_MARGIN_M`` inside the feet's support polygon; then "rise": the targets follow the path
        stoop -> mid -> stand, advancing only while the COM stays over the feet, with the same ankle and
        hip feedback, until ``balance``'s pre-conditions hold.

    Pre-conditions
        ``C_e``: lying prone, not lying on the arms. ``C_b``: |COM velocity| < 0.1 m/s.

    Post-conditions
        ``balance``'s pre-conditions (Appendix A): |COM acc| < 0.1 m/s^2, |COM vel| < 0.3 m/s, COM inside
        the feet's support polygon, hips/knees/waist within 0.1 rad of ``stand``, trunk within 20 deg of
        vertical, both feet on the ground and nothing else touching.

    Expected performance (failure test)
        Fails when a phase outlasts its safeguard (``PTS_*_MAX_S``), when the body collapses after the
        push (pelvis below ``PTS_FAIL_PELVIS_M`` with the trunk on the floor), or once on the feet
        (phases stoop/rise) when the COM leaves the support formed by all current contact points (feet
        and hands) by more than 5 cm, or the trunk or a knee touches the floor; and when
        ``time_budget_s`` passes.

    Parameters
        Keyframes ``PTS_HANDS_DEG``, ``PTS_PUSH_DEG``, ``PTS_SQUAT_DEG`` (CMA-ES), path ``PTS_STOOP_DEG``,
        ``PTS_MID_DEG``, ``PTS_STAND_DEG``; rise law ``PTS_RISE_*``, ``PTS_COP_*``, ``PTS_HIP_*``.

    Source
        Paper section 6.1.6, Fig. 1 (frames 5-9), Fig. 3.
    """

    __doc__ = __doc__
    name = "prone-to-standing"
    weight = 12
    stop_on_all_fours = False  # prone-to-all-fours: hold the push keyframe there
    time_budget_s = 15.0
    eval_horizon_s = 15.0

    pre = PRONE & NOT_ON_ARMS & COM_STILL
    post = BALANCE_READY

    @classmethod
    def nominal_start(cls, kind: str) -> StartSpec:
        from stuntman.sim.world import CharacterConfig

        return StartSpec(CharacterConfig(kind=kind, name="c0", pose=dict(PRONE_LYING_DEG), placement="ground",
                                         pitch_deg=90.0), goal=Goal("prone-to-standing"))

    @classmethod
    def start_variants(cls, kind: str) -> dict[str, StartSpec]:
        """"stoop": on the feet, folded over them (the last stage alone)."""
        from stuntman.sim.world import CharacterConfig

        return {"stoop": StartSpec(CharacterConfig(kind=kind, name="c0", pose=dict(PTS_STOOP_DEG)),
                                   goal=Goal("prone-to-standing"))}

    def __init__(self, info):
        super().__init__(info)
        self.kp, self.kv = gain_vectors(info, PTS_GAINS)
        self.q_hands = _deg_vec(info, PTS_HANDS_DEG)
        self.q_push = _deg_vec(info, PTS_PUSH_DEG)
        self.q_squat = _deg_vec(info, PTS_SQUAT_DEG)
        self.path = [_deg_vec(info, PTS_STOOP_DEG), _deg_vec(info, PTS_MID_DEG), _deg_vec(info, PTS_STAND_DEG)]
        ix = self.idx
        self.i_arm = np.array([ix[f"{j}_{x}"] for j in ("shoulder_flexion", "shoulder_abduction", "elbow_flexion")
                               for x in "lr"])
        self.i_ankle = [ix["ankle_dorsiflexion_l"], ix["ankle_dorsiflexion_r"]]
        self.i_hip = [ix["hip_flexion_l"], ix["hip_flexion_r"]]
        self.weight_n = info.mass_kg * GRAVITY
        self.cop_lo = info.foot_heel_x + PTS_COP_MARGIN_M
        self.cop_hi = info.foot_toe_x - PTS_COP_MARGIN_M
        self.target = np.zeros(info.nu)
        self.cur = np.zeros(info.nu)
        self.p = 0.0
        self.phase = "hands"
        stalled = Condition("phase_within_safeguard", "R(q)", lambda s, g: not self._stalled(s))
        collapsed = Condition("not_collapsed", "C_e", lambda s, g: not self._collapsed(s))
        on_feet = Condition("on_feet_ok", "C_b", lambda s, g: self._on_feet_ok(s))
        self.perf = stalled & collapsed & on_feet

    def on_activate(self, s) -> None:
        # entered on the feet (a crouch or stoop, e.g. after a stumble): go straight to the rise
        on_feet = s.feet_on_ground and not s.lying and s.pelvis_height > PTS_ON_FEET_PELVIS_M
        self._go("stoop" if on_feet else "hands", s)
        self.p = 0.0
        self.cur[:] = s.q

    # --- failure tests -------------------------------------------------------------------------------
    def _stalled(self, s) -> bool:
        lim = {"hands": PTS_HANDS_MAX_S, "push": PTS_PUSH_MAX_S, "squat": PTS_SQUAT_MAX_S,
               "stoop": PTS_STOOP_MAX_S, "rise": PTS_RISE_MAX_S}[self.phase]
        return s.t - self.t_phase > lim

    def _collapsed(self, s) -> bool:
        return self.phase in ("squat", "stoop", "rise") and s.pelvis_height < PTS_FAIL_PELVIS_M and _trunk_down(s)

    def _on_feet_ok(self, s) -> bool:
        if self.phase not in ("stoop", "rise"):
            return True
        if _trunk_down(s) or _knees_down(s):
            return False
        return self._contact_margin(s) > -0.05

    def _contact_margin(self, s) -> float:
        pts = [(p[0], p[1]) for ps in s.contact_points.values() for p in ps]
        hull = convex_hull(pts) if pts else []
        return signed_distance(hull, (float(s.com[0]), float(s.com[1]))) if hull else -math.inf

    # --- control -------------------------------------------------------------------------------------
    def _feet_control(self, s, t: np.ndarray) -> None:
        """Ankle COP law and hip feedback keeping the COM over the feet (heading frame)."""
        c, sn = math.cos(s.heading), math.sin(s.heading)
        ex, ey = float(s.com[0]) - float(s.ankle_mid[0]), float(s.com[1]) - float(s.ankle_mid[1])
        dx = c * ex + sn * ey
        vx = c * float(s.com_vel[0]) + sn * float(s.com_vel[1])
        err = dx - PTS_REF_AHEAD_M
        cop = max(self.cop_lo, min(self.cop_hi, dx + PTS_COP_KX * err + PTS_COP_KV * vx))
        tau = -0.5 * self.weight_n * cop
        for i in self.i_ankle:
            t[i] = min(self.hi[i], max(self.lo[i], s.q[i] + (tau + self.kv[i] * s.qd[i]) / self.kp[i]))
        for i in self.i_hip:
            t[i] = min(self.hi[i], max(self.lo[i], t[i] + PTS_HIP_KX * err + PTS_HIP_KV * vx))

    def _path(self, p: float) -> np.ndarray:
        k = min(len(self.path) - 2, int(p * (len(self.path) - 1)))
        a = p * (len(self.path) - 1) - k
        return (1 - a) * self.path[k] + a * self.path[k + 1]

    def _toward(self, q_key: np.ndarray) -> Command:
        step = PTS_MOVE_RATE_RAD_S * CONTROL_DT_S
        self.cur += np.clip(q_key - self.cur, -step, step)
        return Command("pd", self.cur, self.kp, self.kv)

    def step(self, s) -> Command:
        t = self.target
        if self.phase == "hands":
            err = float(np.mean(np.abs(s.q[self.i_arm] - self.q_hands[self.i_arm])))
            if s.hand_contact["l"] and s.hand_contact["r"] and err < PTS_HANDS_TOL_RAD:
                self._go("push", s)
            else:
                return self._toward(self.q_hands)
        if self.phase == "push":
            if _all_fours(s) and not self.stop_on_all_fours:
                self._go("squat", s)
            else:
                return self._toward(self.q_push)
        if self.phase == "squat":
            if s.feet_on_ground and not _any_body(s, ("shank_l", "shank_r")):
                self._go("stoop", s)
            else:
                return self._toward(self.q_squat)
        if self.phase == "stoop":
            t[:] = self.path[0]
            self._feet_control(s, t)
            if s.feet_on_ground and s.support_margin > PTS_FEET_MARGIN_M:
                self._go("rise", s)
            return Command("pd", t, self.kp, self.kv)
        # rise: advance along the path while the COM is over the feet
        if s.feet_on_ground and s.support_margin > PTS_RISE_GATE_M:
            self.p = min(1.0, self.p + PTS_RISE_RATE * CONTROL_DT_S)
        t[:] = self._path(self.p)
        self._feet_control(s, t)
        return Command("pd", t, self.kp, self.kv)


class ProneToAllFours(ProneToStanding):
    """``prone-to-all-fours``: the first, reliable stage of ``prone-to-standing`` on its own.

    Description
        The "hands" and "push" phases of ``prone-to-standing`` (same keyframes, same state triggers): the
        hands go to the floor beside the chest, then the arms straighten while the hips and knees fold
        under the body, until the body rests on hands and knees (or on hands and tucked toes).

    Pre-conditions
        As ``prone-to-standing``: lying prone, not lying on the arms, |COM velocity| < 0.1 m/s.

    Post-conditions
        ``C_e``: both hands and both knees (or both feet) on the floor, pelvis, torso and head off it, pelvis
        above ``PTS_PUSH_PELVIS_M``. ``C_b``: |COM velocity| < ``ALL_FOURS_COM_SPEED``.

    Expected performance (failure test)
        As ``prone-to-standing`` (phase safeguards ``PTS_HANDS_MAX_S``, ``PTS_PUSH_MAX_S``), and
        ``time_budget_s``.

    Parameters
        ``PTS_HANDS_DEG``, ``PTS_PUSH_DEG`` (CMA-ES), ``PTS_MOVE_RATE_RAD_S``, ``PTS_PUSH_PELVIS_M``.

    Source
        Paper section 6.1.6 (Fig. 1 frames 5-6: "pushes itself up on all fours").
    """

    __doc__ = __doc__
    name = "prone-to-all-fours"
    weight = 10
    stop_on_all_fours = True
    time_budget_s = 6.0
    eval_horizon_s = 6.0
    post = ALL_FOURS & C.com_speed_below(ALL_FOURS_COM_SPEED)

    @classmethod
    def start_variants(cls, kind: str) -> dict[str, StartSpec]:
        return {}
