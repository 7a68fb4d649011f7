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

Status: ``rollover`` and the first stage of ``prone-to-standing`` (``prone-to-all-fours``, which then holds
all fours) are reliable under ``stuntman evaluate``'s small perturbations. ``prone-to-standing`` does not
reach standing yet: its half-kneel (lunge) route from all fours tips over during the step of the right
foot; it then lowers the body back toward prone and reports failure (never a false success).

Sign conventions (``characters.joints``): positive = the named anatomical motion; ``waist_rotation`` > 0
turns the chest to the left, ``hip_abduction`` < 0 adducts (crosses the leg over the other one).
"""

from __future__ import annotations

import math

import numpy as np

from stuntman.control import conditions as C
from stuntman.control.conditions import Condition
from stuntman.control.controller import Command, Controller, GainRow, Goal, StartSpec, gain_vectors, torque_target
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
# tucked). Then the half-kneel (lunge) route below (see ProneToStanding).
PTS_HANDS_DEG = {"shoulder_flexion": -56.4, "shoulder_abduction": 120.3, "elbow_flexion": 138.8,
                 "elbow_pronation": -13.2, "wrist_flexion": -55.9, "ankle_dorsiflexion": -45, "neck_flexion":
                 -45}  # (CMA-ES)
PTS_PUSH_DEG = {"shoulder_flexion": 81.5, "shoulder_abduction": 7.6, "elbow_flexion": 3.9, "wrist_flexion":
                -50.3, "hip_flexion": 125, "knee_flexion": 100.1, "ankle_dorsiflexion": 20, "waist_flexion":
                -29.0, "neck_flexion": -19.6}  # (CMA-ES)
PTS_STAND_DEG = {"ankle_dorsiflexion": 5.0, "knee_flexion": 5.0, "hip_flexion": 0.0,
                 "shoulder_abduction": 11.0, "elbow_flexion": 12.0}  # = characters.poses "stand"
PTS_GAINS = STIFF
PTS_MOVE_RATE_RAD_S = 2.5  # keyframe phases: the targets move toward the keyframe at most this fast
PTS_HANDS_MAX_S = 1.5  # safeguards (s)
PTS_HANDS_TOL_RAD = 0.25  # hands -> push: both hands touch and the arms are within this (mean) of HANDS
PTS_PUSH_MAX_S = 3.0
PTS_PUSH_PELVIS_M = 0.38  # push -> squat: hands and knees (or feet) carry the body, pelvis above this
PTS_RISE_GATE_M = 0.0  # the rise advances only while the COM is at least this far inside the contacts
PTS_REF_AHEAD_M = 0.05  # COM reference ahead of the stance ankle(s) during the rise (m)
PTS_COP_KX = 1.5  # COP law of the rise (as balance): m/m and s
PTS_COP_KV = 0.35
PTS_COP_MARGIN_M = 0.015
PTS_HIP_KX = 2.0  # hip flexion offset per m of COM error (COM ahead of the reference -> flex, hips back)
PTS_HIP_KV = 0.5
PTS_ON_FEET_PELVIS_M = 0.4  # activated with both feet down, hands up and the pelvis above this: settle
PTS_FAIL_PELVIS_M = 0.25  # holding all fours: trunk down and the pelvis below this -> collapsed
ALL_FOURS_COM_SPEED = 0.1  # m/s: on all fours and this still -> prone-to-all-fours' post-condition
GRAVITY = 9.81

# --- the half-kneel (lunge) route from hands and knees (right foot forward, left knee down) -------------
# "lean": weight over the hands and the left knee (the right leg unloads).
LUNGE_LEAN_DEG = {"shoulder_flexion": 74.8, "shoulder_abduction": 16.8, "elbow_flexion": 9.1,
                  "wrist_flexion": -40.9, "hip_flexion": 124.7, "knee_flexion": 84.8, "ankle_dorsiflexion": 20.0,
                  "waist_flexion": -30.0, "waist_lateral": 11.8, "hip_abduction_l": -25.0, "hip_abduction_r": 6.3,
                  "neck_flexion": -28.1}  # (CMA-ES)
# "step": the right thigh swings forward and the shank folds, so the foot passes under the body
LUNGE_STEP_DEG = {"shoulder_flexion": 76.6, "shoulder_abduction": 0.5, "elbow_flexion": 0.0,
                  "wrist_flexion": -36.1, "hip_flexion_l": 79.8, "hip_flexion_r": 110.5, "knee_flexion_l": 82.5,
                  "knee_flexion_r": 114.7, "ankle_dorsiflexion_l": 10.0, "ankle_dorsiflexion_r": 17.0,
                  "hip_abduction_l": 3.5, "hip_abduction_r": 18.8, "waist_flexion": 66.8, "waist_lateral": -11.0,
                  "neck_flexion": -22.7}  # (CMA-ES)
# "plant": the right shank opens so the foot lands flat in front of the knee, beside the hands
LUNGE_PLANT_DEG = {"shoulder_flexion": 79.4, "shoulder_abduction": 16.2, "elbow_flexion": 0.0,
                   "wrist_flexion": -47.3, "hip_flexion_l": 94.3, "hip_flexion_r": 125.0, "knee_flexion_l": 81.7,
                   "knee_flexion_r": 127.2, "ankle_dorsiflexion_l": -31.9, "ankle_dorsiflexion_r": 6.1,
                   "hip_abduction_l": -24.3, "hip_abduction_r": -7.1, "waist_flexion": 25.4,
                   "waist_lateral": -10.0, "neck_flexion": -25.8}  # (CMA-ES)
# "kneel": the arms push the chest up and back, the COM moves over the front foot (half-kneel)
LUNGE_KNEEL_DEG = {"shoulder_flexion": 40.0, "shoulder_abduction": 8.0, "elbow_flexion": 0.0, "wrist_flexion": -40.0,
                   "hip_flexion_l": 10.0, "hip_flexion_r": 110.0, "knee_flexion_l": 95.0, "knee_flexion_r": 110.0,
                   "ankle_dorsiflexion_l": -40.0, "ankle_dorsiflexion_r": 15.0, "hip_abduction_r": 8.0,
                   "waist_flexion": 35.0, "neck_flexion": -10.0}
# "rise": path half-kneel -> step stance (front leg straight, rear leg behind on its toes)
LUNGE_UP_DEG = {"shoulder_flexion": 60.0, "shoulder_abduction": 10.0, "elbow_flexion": 10.0,
                "hip_flexion_l": -5.0, "hip_flexion_r": 60.0, "knee_flexion_l": 60.0, "knee_flexion_r": 60.0,
                "ankle_dorsiflexion_l": 0.0, "ankle_dorsiflexion_r": 15.0, "waist_flexion": 25.0}
LUNGE_STANCE_DEG = {"shoulder_abduction": 11.0, "elbow_flexion": 12.0, "hip_flexion_l": -10.0, "hip_flexion_r": 10.0,
                    "knee_flexion_l": 20.0, "knee_flexion_r": 5.0, "ankle_dorsiflexion_l": -10.0,
                    "ankle_dorsiflexion_r": 5.0, "waist_flexion": 5.0}
# "gather": the rear (left) foot lifts and swings forward beside the front one, then "settle" at stand
LUNGE_SWING_DEG = {"shoulder_abduction": 11.0, "elbow_flexion": 12.0, "hip_flexion_l": 35.0, "hip_flexion_r": 5.0,
                   "knee_flexion_l": 60.0, "knee_flexion_r": 5.0, "ankle_dorsiflexion_l": 10.0,
                   "ankle_dorsiflexion_r": 5.0, "waist_flexion": 5.0}
LUNGE_LEAN_MARGIN_M = 0.07  # lean -> step: the COM this far inside the hull of the hands and the left knee
LUNGE_LEAN_MAX_S = 2.0
LUNGE_LEAN_MIN_S = 0.5  # lean -> step no earlier than this (the lean must have moved the body)
LUNGE_STEP_AHEAD_M = 0.25  # step -> plant: the right ankle this far ahead of the left knee (or left toes)
LUNGE_STEP_MAX_S = 2.0
LUNGE_PLANT_MAX_S = 2.0
LUNGE_PLANT_AHEAD_M = 0.05  # plant -> kneel: right foot down this far ahead of the pelvis (a real half-kneel)
LUNGE_KNEEL_MARGIN_M = 0.02  # kneel -> rise: COM this far inside the hull of the right foot and the left knee
LUNGE_KNEEL_MAX_S = 3.0
LUNGE_RISE_RATE = 0.5  # path progress per s while the COM is over the contacts
LUNGE_RISE_MAX_S = 5.0
LUNGE_GATHER_MAX_S = 3.0
LUNGE_SETTLE_MAX_S = 4.0
LUNGE_RETREAT_MAX_S = 3.0  # a failed route lowers the body toward prone lying for at most this long ...
LUNGE_RETREAT_SPEED = 0.1  # ... and reports failure once lying with the COM slower than this (m/s)
LUNGE_SUPPORT_LOSS_M = 0.05  # lean..kneel: the COM this far outside the hull of all contacts -> retreat
LUNGE_SUPPORT_LOSS_S = 0.1  # ... for this long
LUNGE_PHASES = ("lean", "step", "plant", "kneel", "rise", "gather", "settle")
LUNGE_GATHER_MIN_S = 0.4  # the swing lasts at least this long (the foot must leave the floor first)
LUNGE_GATHER_NEAR_M = 0.12  # gather -> settle: left foot down within this of the right one (forward axis)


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
        A state-triggered FSM (Fig. 1 frames 5-9) along a half-kneel (lunge) route. "hands": the hands go
        to the floor beside the chest; once both touch, "push": the arms straighten while hips and knees
        fold under the body. Once hands and knees/toes carry the body (``ALL_FOURS``): "lean" (weight
        shifted over the hands and the left leg) until the COM is ``LUNGE_LEAN_MARGIN_M`` inside the hull
        of the hands and the left leg's contacts; "step": the right thigh swings forward, the shank
        folded, until the right ankle is ``LUNGE_STEP_AHEAD_M`` ahead of the left knee with hands and left
        leg still down; "plant": the right foot goes down flat ahead of the left knee; "kneel": the arms
        push the chest up and back until the COM is inside the hull of the right foot and the left leg
        (half-kneel); "rise": the targets follow kneel -> up -> step stance, advancing only while the COM
        is over the contacts, with an ankle centre-of-pressure law (as ``balance``) and hip feedback on
        the front foot; "gather": the rear foot swings beside the front one; "settle": both feet, ankle
        and hip feedback toward ``stand`` until ``balance``'s pre-conditions hold.
        Status: the route does not reach standing yet. From the nominal start it reaches "plant" in every
        trial measured: a stable crouch on both hands and both feet, but with the right foot about 0.25 m
        *behind* the pelvis (the hip is at its 125 deg flexion limit with the pelvis 0.45 m high on the
        left toes), not ahead of it as a half-kneel needs; the plant safeguard then fails the route and
        the controller reports failure honestly (see below), never success.

    Pre-conditions
        ``C_e``: lying prone, not lying on the arms. ``C_b``: |COM velocity| < 0.1 m/s.

    Post-conditions
        ``balance``'s pre-conditions (Appendix A): |COM acc| < 0.1 m/s^2, |COM vel| < 0.3 m/s, COM inside
        the feet's support polygon, hips/knees/waist within 0.1 rad of ``stand``, trunk within 20 deg of
        vertical, both feet on the ground and nothing else touching.

    Expected performance (failure test)
        In "hands"/"push": fails at once when a phase outlasts its safeguard (``PTS_*_MAX_S``). On the
        lunge route the route has failed when a phase outlasts its safeguard (``LUNGE_*_MAX_S``), the
        trunk touches the floor, the COM stays more than ``LUNGE_SUPPORT_LOSS_M`` outside the hull of all
        contact points for ``LUNGE_SUPPORT_LOSS_S`` (lean..kneel), or once up (rise/gather/settle) the COM
        leaves the contacts by more than 5 cm or a knee or the trunk touches; the controller then lowers
        the body toward prone lying ("retreat") and reports failure once lying with the COM still (or
        after ``LUNGE_RETREAT_MAX_S``); and when ``time_budget_s`` passes.

    Parameters
        Keyframes ``PTS_HANDS_DEG``, ``PTS_PUSH_DEG`` (CMA-ES), ``LUNGE_LEAN/STEP/PLANT_DEG`` (CMA-ES from
        hand-set starts, ``benchmarks/optimise_getup3d.py lunge``), ``LUNGE_KNEEL/UP/STANCE/SWING_DEG``
        (hand-set; not reached yet, so untested), thresholds
        ``LUNGE_*_M``, safeguards ``LUNGE_*_MAX_S``, rise law ``PTS_COP_*``, ``PTS_HIP_*``, ``LUNGE_RISE_RATE``.

    Source
        Paper section 6.1.6, Fig. 1 (frames 5-9), Fig. 3.
    """

    __doc__ = __doc__
    name = "prone-to-standing"
    weight = 12
    stop_on_all_fours = False  # prone-to-all-fours: hold the push keyframe there
    retreat_on_failure = True  # a failed lunge route lowers the body back to prone before reporting failure
    time_budget_s = 15.0
    eval_horizon_s = 15.0

    pre = PRONE & NOT_ON_ARMS & COM_STILL
    post = BALANCE_READY

    @classmethod
    def nominal_start(cls, kind: str) -> StartSpec:
        from stuntman.sim.world import CharacterConfig

        return StartSpec(CharacterConfig(kind=kind, name="c0", pose=dict(PRONE_LYING_DEG), placement="ground",
                                         pitch_deg=90.0), goal=Goal("prone-to-standing"))

    def __init__(self, info):
        super().__init__(info)
        self.kp, self.kv = gain_vectors(info, PTS_GAINS)
        self.q_hands = _deg_vec(info, PTS_HANDS_DEG)
        self.q_push = _deg_vec(info, PTS_PUSH_DEG)
        self.q_lean = _deg_vec(info, LUNGE_LEAN_DEG)
        self.q_step = _deg_vec(info, LUNGE_STEP_DEG)
        self.q_plant = _deg_vec(info, LUNGE_PLANT_DEG)
        self.q_kneel = _deg_vec(info, LUNGE_KNEEL_DEG)
        self.path = [self.q_kneel, _deg_vec(info, LUNGE_UP_DEG), _deg_vec(info, LUNGE_STANCE_DEG)]
        self.q_swing = _deg_vec(info, LUNGE_SWING_DEG)
        self.q_stand = _deg_vec(info, PTS_STAND_DEG)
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
        self.kp_med, self.kv_med = gain_vectors(info, MEDIUM)
        self.q_lying = _deg_vec(info, PRONE_LYING_DEG)
        self.route_failure = ""  # which test of the lunge route failed (kept for traces)
        self.n_out = 0  # ticks in a row with the COM outside the contacts' hull
        self.fwd0 = None  # forward direction frozen at the start of the lunge route
        # In the hands/push phases a failed test ends the controller at once; on the lunge route (body up
        # off the floor) it first lowers itself toward prone lying (medium gains) and reports failure once
        # lying with the COM still, or after LUNGE_RETREAT_MAX_S: the pool then starts from a body at rest.
        direct = lambda: self.phase in ("hands", "push", "hold") or not self.retreat_on_failure  # noqa: E731
        stalled = Condition("phase_within_safeguard", "R(q)", lambda s, g: not (direct() and self._stalled(s)))
        collapsed = Condition("not_collapsed", "C_e", lambda s, g: not (direct() and self._collapsed(s)))
        on_feet = Condition("on_feet_ok", "C_b", lambda s, g: not direct() or self._on_feet_ok(s))
        retreated = Condition("not(lowered_back_to_lying_after_failed_route)", "C_b",
                              lambda s, g: not self._retreat_done(s))
        self.perf = stalled & collapsed & on_feet & retreated

    def _route_failed(self, s) -> str:
        if self._stalled(s):
            return "phase_within_safeguard"
        if self._collapsed(s):
            return "not_collapsed"
        if not self._on_feet_ok(s):
            return "on_feet_ok"
        out = self.phase in ("lean", "step", "plant", "kneel") and self._hull_margin(s) < -LUNGE_SUPPORT_LOSS_M
        self.n_out = self.n_out + 1 if out else 0  # contacts flicker: the COM must stay outside a while
        if self.n_out * CONTROL_DT_S >= LUNGE_SUPPORT_LOSS_S:
            return "com_over_contacts"
        return ""

    def _retreat_done(self, s) -> bool:
        if self.phase != "retreat":
            return False
        back = s.lying
        return (back and s.com_speed < LUNGE_RETREAT_SPEED) or self.phase_time(s) > LUNGE_RETREAT_MAX_S

    def on_activate(self, s) -> None:
        # entered on the feet (e.g. after a stumble): go straight to settling over the feet
        on_feet = s.feet_on_ground and not s.lying and s.pelvis_height > PTS_ON_FEET_PELVIS_M
        if _all_fours(s):  # already on all fours: skip the push
            self._go("hold" if self.stop_on_all_fours else "lean", s)
            self.fwd0 = self._trunk_fwd(s)
        else:
            self._go("settle" if on_feet and not _hands_down(s) else "hands", s)
        self.p = 0.0
        self.route_failure = ""
        self.n_out = 0
        self.fwd0 = None
        self.cur[:] = s.q

    # --- failure tests -------------------------------------------------------------------------------
    LIMITS = {"hands": PTS_HANDS_MAX_S, "push": PTS_PUSH_MAX_S, "lean": LUNGE_LEAN_MAX_S, "step": LUNGE_STEP_MAX_S,
              "plant": LUNGE_PLANT_MAX_S, "kneel": LUNGE_KNEEL_MAX_S, "rise": LUNGE_RISE_MAX_S,
              "gather": LUNGE_GATHER_MAX_S, "settle": LUNGE_SETTLE_MAX_S, "retreat": math.inf, "hold": math.inf}

    def _stalled(self, s) -> bool:
        return s.t - self.t_phase > self.LIMITS[self.phase]

    def _collapsed(self, s) -> bool:
        if self.phase == "hold":
            return _trunk_down(s) and s.pelvis_height < PTS_FAIL_PELVIS_M
        return self.phase not in ("hands", "push", "retreat") and _trunk_down(s)

    def _on_feet_ok(self, s) -> bool:
        if self.phase not in ("rise", "gather", "settle"):
            return True
        if _trunk_down(s) or (self.phase != "rise" and _knees_down(s)):
            return False
        return self._hull_margin(s) > -0.05

    def _hull_margin(self, s, bodies=None) -> float:
        pts = [(p[0], p[1]) for b, ps in s.contact_points.items() if bodies is None or b in bodies for p in ps]
        hull = convex_hull(pts) if pts else []
        return signed_distance(hull, (float(s.com[0]), float(s.com[1]))) if hull else -math.inf

    # --- geometry in the body's own forward frame -------------------------------------------------------
    def _fwd(self, s) -> tuple[float, float]:
        """The route's forward direction: the trunk's, frozen when the lunge starts (so a twist of the
        trunk does not count as the foot coming forward)."""
        return self.fwd0 if self.fwd0 is not None else self._trunk_fwd(s)

    @staticmethod
    def _trunk_fwd(s) -> tuple[float, float]:
        """Horizontal forward direction of the trunk (valid lying prone, on all fours and upright)."""
        fx = float(s.trunk_up[0]) + float(s.trunk_fwd[0])
        fy = float(s.trunk_up[1]) + float(s.trunk_fwd[1])
        n = math.hypot(fx, fy) or 1.0
        return fx / n, fy / n

    def _ahead(self, s, body: str, ref) -> float:
        """How far the contacts of ``body`` are ahead of the point ``ref`` along the forward axis (m)."""
        ps = s.contact_points.get(body)
        if not ps:
            return -math.inf
        fx, fy = self._fwd(s)
        x = float(np.mean([p[0] for p in ps])) - ref[0]
        y = float(np.mean([p[1] for p in ps])) - ref[1]
        return fx * x + fy * y

    # --- control -------------------------------------------------------------------------------------
    def _feet_control(self, s, t: np.ndarray, sides=("l", "r")) -> None:
        """Ankle COP law and hip feedback keeping the COM over the stance foot/feet (trunk forward frame)."""
        fx, fy = self._fwd(s)
        a = np.mean([s.ankle_pos[x] for x in sides], axis=0)
        ex, ey = float(s.com[0]) - float(a[0]), float(s.com[1]) - float(a[1])
        dx = fx * ex + fy * ey
        vx = fx * float(s.com_vel[0]) + fy * float(s.com_vel[1])
        err = dx - PTS_REF_AHEAD_M
        cop = max(self.cop_lo, min(self.cop_hi, dx + PTS_COP_KX * err + PTS_COP_KV * vx))
        tau = -self.weight_n * cop / len(sides)
        for x in sides:
            i = self.idx[f"ankle_dorsiflexion_{x}"]
            t[i] = min(self.hi[i], max(self.lo[i], torque_target(s.q[i], s.qd[i], tau, self.kp[i], self.kv[i])))
            j = self.idx[f"hip_flexion_{x}"]
            t[j] = min(self.hi[j], max(self.lo[j], t[j] + PTS_HIP_KX * err + PTS_HIP_KV * vx))

    def _path(self, p: float) -> np.ndarray:
        k = min(len(self.path) - 2, int(p * (len(self.path) - 1)))
        a = p * (len(self.path) - 1) - k
        return (1 - a) * self.path[k] + a * self.path[k + 1]

    def _toward(self, q_key: np.ndarray) -> Command:
        step = PTS_MOVE_RATE_RAD_S * CONTROL_DT_S
        self.cur += np.clip(q_key - self.cur, -step, step)
        return Command("pd", self.cur, self.kp, self.kv)

    @staticmethod
    def _quad_ok(s) -> bool:
        """Both hands and the left knee carry the body, the trunk is off the floor."""
        return (s.hand_contact["l"] and s.hand_contact["r"] and (_body(s, "shank_l") or s.foot_contact["l"])
                and not _trunk_down(s))

    def _knee_l(self, s):
        ps = s.contact_points.get("shank_l") or s.contact_points.get("foot_l")
        return np.mean(ps, axis=0)[:2] if ps else None

    def step(self, s) -> Command:
        t = self.target
        if self.phase in LUNGE_PHASES and self.retreat_on_failure:
            why = self._route_failed(s)
            if why:
                self.route_failure = f"{self.phase}: {why}"
                self._go("retreat", s)
                self.cur[:] = s.q
        if self.phase == "retreat":
            step = PTS_MOVE_RATE_RAD_S * CONTROL_DT_S
            self.cur += np.clip(self.q_lying - self.cur, -step, step)
            return Command("pd", self.cur, self.kp_med, self.kv_med)
        if self.phase == "hold":
            return self._toward(self.q_push)
        if self.phase == "hands":
            err = float(np.mean(np.abs(s.q[self.i_arm] - self.q_hands[self.i_arm])))
            if s.hand_contact["l"] and s.hand_contact["r"] and err < PTS_HANDS_TOL_RAD:
                self._go("push", s)
            else:
                return self._toward(self.q_hands)
        if self.phase == "push":
            if _all_fours(s):
                self._go("hold" if self.stop_on_all_fours else "lean", s)
                self.fwd0 = self._trunk_fwd(s)
                if self.stop_on_all_fours:
                    return self._toward(self.q_push)
            else:
                return self._toward(self.q_push)
        if self.phase == "lean":
            m = self._hull_margin(s, ("hand_l", "hand_r", "forearm_l", "forearm_r", "shank_l", "foot_l"))
            if self._quad_ok(s) and m > LUNGE_LEAN_MARGIN_M and self.phase_time(s) > LUNGE_LEAN_MIN_S:
                self._go("step", s)
            else:
                return self._toward(self.q_lean)
        knee = self._knee_l(s)
        if self.phase == "step":
            ahead = float(np.dot(self._fwd(s), np.asarray(s.ankle_pos["r"][:2]) - knee)) if knee is not None \
                else -math.inf
            if ahead > LUNGE_STEP_AHEAD_M and self._quad_ok(s):
                self._go("plant", s)
            else:
                return self._toward(self.q_step)
        if self.phase == "plant":
            if s.foot_contact["r"] and self._ahead(s, "foot_r", s.root_pos[:2]) > LUNGE_PLANT_AHEAD_M:
                self._go("kneel", s)
            else:
                return self._toward(self.q_plant)
        if self.phase == "kneel":
            m = self._hull_margin(s, ("foot_r", "shank_l", "foot_l"))
            if s.foot_contact["r"] and m > LUNGE_KNEEL_MARGIN_M:
                self._go("rise", s)
                self.p = 0.0
            else:
                return self._toward(self.q_kneel)
        if self.phase == "rise":
            if s.foot_contact["r"] and self._hull_margin(s) > PTS_RISE_GATE_M:
                self.p = min(1.0, self.p + LUNGE_RISE_RATE * CONTROL_DT_S)
            t[:] = self._path(self.p)
            self._feet_control(s, t, ("r",))
            if self.p >= 1.0 and s.feet_on_ground and not _knees_down(s):
                self._go("gather", s)
            self.cur[:] = t
            return Command("pd", t, self.kp, self.kv)
        if self.phase == "gather":
            t[:] = self.q_swing
            self._feet_control(s, t, ("r",))
            near = abs(float(np.dot(self._fwd(s), np.asarray(s.ankle_pos["l"][:2]) - s.ankle_pos["r"][:2])))
            if self.phase_time(s) > LUNGE_GATHER_MIN_S and s.foot_contact["l"] and near < LUNGE_GATHER_NEAR_M:
                self._go("settle", s)
            return Command("pd", t, self.kp, self.kv)
        t[:] = self.q_stand
        self._feet_control(s, t)
        return Command("pd", t, self.kp, self.kv)


class ProneToAllFours(ProneToStanding):
    """``prone-to-all-fours``: the first, reliable stage of ``prone-to-standing`` on its own, held.

    Description
        The "hands" and "push" phases of ``prone-to-standing`` (same keyframes, same state triggers): the
        hands go to the floor beside the chest, then the arms straighten while the hips and knees fold
        under the body, until the body rests on hands and knees (or on hands and tucked toes). It is a
        *sustaining* controller (paper 3.5, like ``balance``): once there it holds the all-fours keyframe
        ("hold") until a controller that can do better wins, so the pool does not drop the body back
        to the floor and start over.

    Pre-conditions
        As ``prone-to-standing``: lying prone, not lying on the arms, |COM velocity| < 0.1 m/s.

    Post-conditions
        ``C_e``: both hands and both knees (or both feet) on the floor, pelvis, torso and head off it, pelvis
        above ``PTS_PUSH_PELVIS_M``. ``C_b``: |COM velocity| < ``ALL_FOURS_COM_SPEED``.

    Expected performance (failure test)
        Phase safeguards ``PTS_HANDS_MAX_S``, ``PTS_PUSH_MAX_S`` (a push that stalls, e.g. knocked off
        its route); while holding: the trunk on the floor with the pelvis below ``PTS_FAIL_PELVIS_M``.

    Parameters
        ``PTS_HANDS_DEG``, ``PTS_PUSH_DEG`` (CMA-ES), ``PTS_MOVE_RATE_RAD_S``, ``PTS_PUSH_PELVIS_M``.

    Source
        Paper section 6.1.6 (Fig. 1 frames 5-6: "pushes itself up on all fours").
    """

    __doc__ = __doc__
    name = "prone-to-all-fours"
    weight = 10
    stop_on_all_fours = True
    retreat_on_failure = False
    sustaining = True  # holds the all-fours posture (paper 3.5) until a controller that can do better wins
    time_budget_s = math.inf  # sustaining: the phase safeguards bound the push; the hold has no end
    eval_horizon_s = 6.0
    post = ALL_FOURS & C.com_speed_below(ALL_FOURS_COM_SPEED)


