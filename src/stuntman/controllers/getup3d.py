"""Getting up on the 3D skeleton (paper Fig. 1, frames 4-9): ``rollover``, ``prone-to-standing`` (and its
first stage ``prone-to-all-fours``) and the composite ``supine-to-standing``.

The first three are closed-loop finite state machines over keyframe poses (module-level dicts of degrees below): each
phase drives the PD servos toward its keyframe, and the phase changes when a *sensed* event happens (the
trunk has turned past its side, the hands touch the floor, the knees carry the weight, the centre of
mass (COM) is over the support formed by the current contact points); elapsed time is only a safeguard
(each phase has a maximum duration after which the controller reports failure). The keyframe angles and
gains marked "(CMA-ES)" were found by ``benchmarks/optimise_getup3d.py`` and
``benchmarks/getup3d_squat_probe.py`` (a compact CMA-ES scored by the post-conditions, or by progress toward
them, over several perturbed starts).

Orientation of a lying body: ``Sensors.heading`` (the pelvis yaw) is undefined when the pelvis is on its
back or front, so these controllers use the torso's axes instead: ``trunk_fwd[2]`` (the anterior axis' z
component) is +1 supine, 0 on a side and -1 prone.

Status (``stuntman evaluate ... --trials 20``, pushes U[0, 40] N): ``rollover``, ``prone-to-all-fours``,
``prone-to-standing`` and ``supine-to-standing`` 20/20 each (``prone-to-standing`` also 40/40 with seed 1).
The get-up goes all fours -> knees-out squat on hands and feet -> hips back over the feet (COM speed
servoed by the arms) -> deep crouch on the feet alone -> rise with the ankle COP law -> settle -> a small
hop that brings the feet from ~0.75 m to hip width ("narrow") -> settle -> ``balance``. The knees-out tuck
still lets the feet slide apart (0.18 -> 0.54 m, then ~0.75 m in the rise); the hop brings them to
0.25-0.33 m (mean 0.29 m over 40 perturbed starts, ``benchmarks/getup3d_narrow_probe.py``), and the
post-condition requires ``STANCE_MAX_M``.

Sign conventions (``characters.joints``): positive = the named anatomical motion; ``waist_rotation`` > 0
turns the chest to the left, ``hip_abduction`` < 0 adducts (crosses the leg over the other one).
"""

from __future__ import annotations

import math

import numpy as np

from stuntman.control import conditions as C
from stuntman.control.composite import CompositeController
from stuntman.control.conditions import Condition
from stuntman.control.controller import Command, Controller, GainRow, Goal, StartSpec, gain_vectors, torque_target
from stuntman.sim.constants import CONTROL_DT_S, GRAVITY
from stuntman.sim.geometry import convex_hull, signed_distance

CHARACTERS = ("skeleton3d",)

# --- poses (degrees; joints not listed are 0) -------------------------------------------------------------
# Lying on the back at rest (the nominal start of rollover, as ``default`` leaves a supine body).
SUPINE_LYING_DEG = {"ankle_dorsiflexion": -20.0, "shoulder_abduction": 10.0, "elbow_flexion": 10.0}


def two_stage_path(q0: np.ndarray, q1: np.ndarray, q2: np.ndarray, p: float) -> np.ndarray:
    """Joint targets along q0 -> q1 -> q2 at progress p in [0, 1] (linear, q1 at p = 0.5): the rise paths."""
    if p < 0.5:
        a = 2.0 * p
        return (1.0 - a) * q0 + a * q1
    a = 2.0 * p - 1.0
    return (1.0 - a) * q1 + a * q2


def supine_config(kind: str, name: str = "c0"):
    """A character lying on its back at rest in ``SUPINE_LYING_DEG`` (the start of rollover, supine-to-standing,
    kip and the supine scenarios)."""
    from stuntman.sim.world import CharacterConfig

    return CharacterConfig(kind=kind, name=name, pose=dict(SUPINE_LYING_DEG), placement="ground", pitch_deg=-90.0)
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
ROLL_RESET_MAX_S = 3.0  # safeguard of the relax-before-retry phase
ROLL_ATTEMPTS = 2  # a roll that reaches the side and falls back onto the back is tried once more
ROLL_SIDE_COS = 0.0  # trunk_fwd z below this: the trunk has turned onto its side -> ROLL_OVER
ROLL_PRONE_COS = -0.7  # below this: face down -> ROLL_LAND
ROLL_COIL_TOL_RAD = 0.15  # coil -> prep once the mean |q - coil| of the moving joints is below this ...
ROLL_COIL_MAX_S = 0.8  # ... or after this long (the coil only readies the limbs; nothing is judged by it)
ROLL_PREP_MAX_S = 2.5  # safeguards: a phase that lasts longer has failed
ROLL_OVER_MAX_S = 2.5
ROLL_LAND_MEDIUM_S = 0.6  # after landing: medium gains this long, then soft (lets the body settle)
ROLL_GAINS = STIFF
ROLL_FREE_ABD_DEG = 70.0  # "free": an arm the body came to rest on (adducted under it) is drawn out sideways ...
ROLL_FREE_DONE_DEG = 30.0  # ... until both shoulders are abducted this far, then "land" again
ROLL_FREE_MAX_S = 2.0
ROLL_FREE_GAINS = SOFT
ROLL_FREE_FLEX_DEG = 60.0  # shoulder flexion of the arm being drawn out

# rollover post-condition: prone, extended and fairly straight, at rest
STRAIGHT_HIP_FLEX_DEG = (-20.0, 30.0)
STRAIGHT_KNEE_MAX_DEG = 35.0
STRAIGHT_HIP_ABD_DEG = (-12.0, 30.0)  # no crossed legs
STRAIGHT_SHOULDER_ABD_MIN_DEG = -10.0  # no arm across (under) the body
STRAIGHT_SHOULDER_FLEX_DEG = (-60.0, 60.0)  # arms along the trunk (not overhead, not under the chest)
STRAIGHT_WAIST_ROT_MAX_DEG = 15.0


MIRROR_NEGATE = ("waist_rotation", "waist_lateral", "neck_rotation", "neck_lateral")  # odd under left <-> right


def _mirror(pose: dict) -> dict:
    """The left-right mirror image of a pose (swap _l and _r; negate the trunk's rotations and side bends)."""
    out = {}
    for k, v in pose.items():
        if k.endswith("_l"):
            out[k[:-2] + "_r"] = v
        elif k.endswith("_r"):
            out[k[:-2] + "_l"] = v
        else:
            out[k] = -v if k in MIRROR_NEGATE else v
    return out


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
SIDE = Condition("side_lying", "C_e", lambda s, g: s.orientation == "side" and s.lying)
PRONE = Condition("prone_lying", "C_e", lambda s, g: s.orientation == "prone" and s.lying)
STRAIGHT = Condition("extended_straight(no crossed legs/arms)", "R(q)", lambda s, g: _straight(s))
COM_STILL = C.com_speed_below(0.1)
ROLL_STILL_COM_SPEED = 0.02  # rollover's pre: the body lies still (the paper: "no movement of the COM") ...
ROLL_STILL_JOINT_SPEED = 0.05  # ... and the limbs have settled (mean |qd|, rad/s): after a fall, ``default``
# relaxes the body first (Fig. 3: fall -> default -> rollover)
LYING_STILL = Condition(f"lying_still(|com_vel|<{ROLL_STILL_COM_SPEED}m/s, mean|qd|<{ROLL_STILL_JOINT_SPEED}rad/s)",
                        "C_b", lambda s, g: s.com_speed < ROLL_STILL_COM_SPEED
                        and float(np.mean(np.abs(s.qd))) < ROLL_STILL_JOINT_SPEED)
FEET_UP = Condition("pelvis_below_0.35m", "C_e", lambda s, g: s.pelvis_height < 0.35)


class Rollover(_KeyframeFSM):
    """``rollover``: from lying on the back to lying face down (paper 6.1.5, Fig. 1 frame 4).

    Description
        A three-keyframe roll to the left, each keyframe held until a sensed event: ``ROLL_PREP_DEG``
        (left arm overhead, right arm and right leg reaching across, chest and head turned left) until the
        trunk has turned onto its side (``trunk_fwd`` z < ``ROLL_SIDE_COS``); ``ROLL_OVER_DEG`` (right leg
        and arm carry on over) until it faces down (z < ``ROLL_PRONE_COS``); then ``ROLL_LAND_DEG``
        (extended prone, arms along the trunk) with medium, then soft gains until the body comes to rest.
        If it comes to rest lying on an arm (shoulder adducted under the trunk), "free" draws that arm
        out sideways (``ROLL_FREE_*``, soft gains) and lands again.

    Pre-conditions
        ``C_e``: lying supine or on a side (``orientation`` "supine" or "side" and ``lying``; from a side it
        starts at "over", with ``ROLL_OVER_DEG`` or its mirror image for the side that is down). ``C_b``:
        lying still:
        |COM velocity| < ``ROLL_STILL_COM_SPEED`` and mean |qd| < ``ROLL_STILL_JOINT_SPEED`` (no movement
        of the COM, as in the paper; after a fall ``default`` relaxes the body first, Fig. 3).

    Post-conditions
        ``C_e``: lying prone. ``R(q)``: extended and fairly straight: hips within
        ``STRAIGHT_HIP_FLEX_DEG`` / ``STRAIGHT_HIP_ABD_DEG`` (no crossed legs), knees below
        ``STRAIGHT_KNEE_MAX_DEG``, arms along the trunk (``STRAIGHT_SHOULDER_*``), waist untwisted;
        at rest (``Sensors.at_rest``).

    Expected performance (failure test)
        Fails when the body gets up off the ground (pelvis above 0.35 m: something pushed it), when a phase
        outlasts its safeguard (``ROLL_PREP_MAX_S``, ``ROLL_OVER_MAX_S``: the roll stalled, e.g. pinned
        by a push; ``ROLL_FREE_MAX_S``), or when it rolls back to supine after having reached its side on its
        last attempt (``ROLL_ATTEMPTS``: a roll that falls back relaxes until still, then starts again from the coil); and when
        ``time_budget_s`` passes.

    Parameters
        Keyframes ``ROLL_PREP_DEG``, ``ROLL_OVER_DEG``, ``ROLL_LAND_DEG`` (CMA-ES), thresholds
        ``ROLL_SIDE_COS``, ``ROLL_PRONE_COS``, ``ROLL_STILL_*``, arm release ``ROLL_FREE_*``, gains
        ``ROLL_GAINS``, ``SOFT``.

    Source
        Paper section 6.1.5, Fig. 1 (frame 4), Fig. 3 (default -> rollover -> prone-to-standing).
    """

    __doc__ = __doc__
    name = "rollover"
    weight = 12
    time_budget_s = 8.0
    eval_horizon_s = 8.0

    pre = (SUPINE | SIDE) & LYING_STILL
    post = PRONE & STRAIGHT & C.at_rest()

    @classmethod
    def nominal_start(cls, kind: str) -> StartSpec:
        return StartSpec(supine_config(kind), goal=Goal("rollover"))

    def __init__(self, info):
        super().__init__(info)
        self.kp, self.kv = gain_vectors(info, ROLL_GAINS)
        self.kp_soft, self.kv_soft = gain_vectors(info, SOFT)
        self.q_coil = _deg_vec(info, ROLL_COIL_DEG)
        self.i_coil = np.array([self.idx[k if k in self.idx else k + "_l"] for k in ROLL_COIL_DEG
                                if (k in self.idx or k + "_l" in self.idx)])
        self.q_prep = _deg_vec(info, ROLL_PREP_DEG)
        self.q_over_l = _deg_vec(info, ROLL_OVER_DEG)  # rolling with the left side down ...
        self.q_over_r = _deg_vec(info, _mirror(ROLL_OVER_DEG))  # ... and its mirror image (right side down)
        self.q_over = self.q_over_l
        self.q_land = _deg_vec(info, ROLL_LAND_DEG)
        self.q_reset = _deg_vec(info, SUPINE_LYING_DEG)
        self.q_free = self.q_land.copy()
        self.kp_free, self.kv_free = gain_vectors(info, ROLL_FREE_GAINS)
        self.free_below = math.radians(STRAIGHT_SHOULDER_ABD_MIN_DEG)
        self.max_reached_side = False
        self.attempts = 1
        rolled_back = Condition("not_rolled_back_to_supine", "C_e",
                                lambda s, g: not (self.max_reached_side and s.orientation == "supine"
                                                  and self.attempts >= ROLL_ATTEMPTS))
        stalled = Condition("phase_within_safeguard", "R(q)", lambda s, g: not self._stalled(s))
        self.perf = FEET_UP & rolled_back & stalled
        self.phase = "coil"

    def on_activate(self, s) -> None:
        self._go("coil", s)
        self.max_reached_side = False
        self.attempts = 1
        self.q_over = self.q_over_l
        if s.orientation == "side":  # already on a side: carry on over onto the front from here
            left_axis = np.cross(np.asarray(s.trunk_up), np.asarray(s.trunk_fwd))
            self.q_over = self.q_over_l if left_axis[2] < 0.0 else self.q_over_r  # which side is down
            self.max_reached_side = True
            self._go("over", s)

    def _stalled(self, s) -> bool:
        t = s.t - self.t_phase
        return ((self.phase == "prep" and t > ROLL_PREP_MAX_S) or (self.phase == "over" and t > ROLL_OVER_MAX_S)
                or (self.phase == "free" and t > ROLL_FREE_MAX_S) or (self.phase == "reset" and t > ROLL_RESET_MAX_S))

    def step(self, s) -> Command:
        fz = float(s.trunk_fwd[2])
        if self.phase == "coil":
            err = float(np.mean(np.abs(s.q[self.i_coil] - self.q_coil[self.i_coil])))
            if err < ROLL_COIL_TOL_RAD or self.phase_time(s) > ROLL_COIL_MAX_S:
                self._go("prep", s)
            else:
                return Command("pd", self.q_coil, self.kp, self.kv)
        if self.max_reached_side and s.orientation == "supine" and self.attempts < ROLL_ATTEMPTS:
            # reached the side but fell back onto the back: coil and heave again (a second attempt)
            self.attempts += 1
            self.max_reached_side = False
            self._go("reset", s)
        if self.phase == "reset":  # relax onto the back until still, then coil again as from the start
            if s.at_rest and s.com_speed < ROLL_STILL_COM_SPEED:
                self._go("coil", s)
            else:
                return Command("pd", self.q_reset, self.kp_soft, self.kv_soft)
        if self.phase == "prep" and fz < ROLL_SIDE_COS:
            self._go("over", s)
            self.max_reached_side = True
        if self.phase == "over" and fz < ROLL_PRONE_COS:
            self._go("land", s)
        if self.phase == "prep":
            return Command("pd", self.q_prep, self.kp, self.kv)
        if self.phase == "over":
            return Command("pd", self.q_over, self.kp, self.kv)
        if self.phase == "land" and self.phase_time(s) > ROLL_LAND_MEDIUM_S and s.at_rest:
            pinned = [x for x in "lr" if s.q[self.idx[f"shoulder_abduction_{x}"]] < self.free_below]
            if pinned:  # came to rest on an arm: draw it out sideways ("free"), then land again
                self._go("free", s)
                self.q_free[:] = self.q_land
                for x in pinned:
                    self.q_free[self.idx[f"shoulder_abduction_{x}"]] = math.radians(ROLL_FREE_ABD_DEG)
                    self.q_free[self.idx[f"shoulder_flexion_{x}"]] = math.radians(ROLL_FREE_FLEX_DEG)
        if self.phase == "free":
            if all(s.q[self.idx[f"shoulder_abduction_{x}"]] > math.radians(ROLL_FREE_DONE_DEG) for x in "lr"):
                self._go("land", s)
            else:
                return Command("pd", self.q_free, self.kp_free, self.kv_free)
        if self.phase_time(s) < ROLL_LAND_MEDIUM_S:
            return Command("pd", self.q_land, self.kp, self.kv)
        return Command("pd", self.q_land, self.kp_soft, self.kv_soft)


# =========================================================================================================
# prone-to-standing
# =========================================================================================================
# Phase keyframes (CMA-ES where marked). "hands": the hands go to the floor beside the chest (elbows up and
# back). "push": the arms straighten and the hips and knees fold under the body: hands and knees (toes
# tucked). Then the squat route below (see ProneToStanding).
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
PTS_PUSH_PELVIS_M = 0.38  # push -> tuck: hands and knees (or feet) carry the body, pelvis above this
PTS_REF_AHEAD_M = 0.05  # COM reference ahead of the ankles during the crouch, rise and settle (m)
PTS_COP_KX = 1.5  # COP law of the rise (as balance): m/m and s
PTS_COP_KV = 0.35
PTS_COP_MARGIN_M = 0.015
PTS_HIP_KX = 2.0  # hip flexion offset per m of COM error (COM ahead of the reference -> flex, hips back)
PTS_HIP_KV = 0.5
PTS_FAIL_PELVIS_M = 0.25  # holding all fours: trunk down and the pelvis below this -> collapsed
ALL_FOURS_COM_SPEED = 0.1  # m/s: on all fours and this still -> prone-to-all-fours' post-condition

# --- the squat route from all fours (paper Fig. 1 frames 6-9) -----------------------------------------
# "tuck": knees out (hips abducted), hips and knees folded, toes tucked, arms straight forward-overhead
#         (CMA-ES, ``benchmarks/getup3d_squat_probe.py``): the body rises onto hands and tucked toes.
# "back": the hips are pushed back over the feet (toward SQUAT_BACK_DEG) while the elbows and shoulders
#         servo the COM's backward speed: SQUAT_BACK_SPEED far from the feet, falling to 0 as the COM
#         reaches SQUAT_MARGIN_M inside the feet's support polygon (a COM that arrives fast cannot be
#         stopped by the ankles: dorsiflexors are 50 N m).
# "crouch": the COM is over the feet and still: hold that posture with the ankle COP law until the hands
#         are off the floor (after at least SQUAT_CROUCH_MIN_S).
# "rise": targets follow crouch -> SQUAT_UP_DEG (legs straightening, trunk folded) -> stand; the progress
#         advances only while the COM is not behind its reference over the ankles and not moving back,
#         with the ankle COP law and hip feedback.
# "settle": balance's own control law until balance's pre-conditions hold and the body has settled.
SQUAT_TUCK_DEG = {"shoulder_flexion": 140.3, "shoulder_abduction": 5.0, "elbow_flexion": -26.0,
                  "wrist_flexion": -25.9, "hip_flexion": 128.6, "knee_flexion": 96.9, "ankle_dorsiflexion": 63.4,
                  "waist_flexion": 81.5, "hip_abduction": 73.4, "hip_rotation": -38.5,
                  "neck_flexion": -1.4}  # (CMA-ES; targets beyond a range press that joint on its limit)
SQUAT_BACK_DEG = {"shoulder_flexion": 152.6, "shoulder_abduction": 0.8, "elbow_flexion": -42.6, "wrist_flexion": 5.4,
                  "hip_flexion": 118.9, "knee_flexion": 105.4, "ankle_dorsiflexion": 28.3, "waist_flexion": 77.6,
                  "hip_abduction": 44.7, "hip_rotation": 8.2, "neck_flexion": -22.4}  # (CMA-ES)
SQUAT_UP_DEG = {"shoulder_flexion": 60.0, "shoulder_abduction": 10.0, "elbow_flexion": 10.0, "hip_flexion": 110.0,
                "knee_flexion": 30.0, "ankle_dorsiflexion": 0.0, "waist_flexion": 60.0, "hip_abduction": 10.0}
SQUAT_MOVE_RATE_RAD_S = 1.5  # tuck: targets move toward the keyframe at most this fast
SQUAT_TUCK_PELVIS_M = 0.65  # tuck -> back: on hands and feet (knees off), pelvis above this
# ... and not before this: the fold of the waist must be complete. In nominal runs the state tests hold
# from about 1.3 s, so this minimum times the transition; starting "back" earlier (tried: waist angle and
# waist-rate triggers) lets the head hit the floor when the hands unload.
SQUAT_TUCK_MIN_S = 1.5
SQUAT_BACK_RATE = 0.5  # back: blend progress per s toward SQUAT_BACK_DEG
SQUAT_BACK_SPEED = 0.2  # m/s: desired backward COM speed far from the feet ...
SQUAT_APPROACH_M = -0.15  # ... falling linearly between this feet margin and SQUAT_MARGIN_M ...
SQUAT_BACK_MIN_SPEED = 0.0  # ... to no less than this (m/s)
SQUAT_MARGIN_M = 0.03  # back -> crouch: the COM this far inside the feet's support polygon ...
SQUAT_STILL_SPEED = 0.1  # ... and slower than this (m/s)
SQUAT_ELBOW_KV = 3.0  # elbow target offset per m/s of backward-speed error (rad per m/s)
SQUAT_ELBOW_STRAIGHT_DEG = 8.0  # once the elbows are this straight, the shoulders take over the servo ...
SQUAT_SHOULDER_RATE = 1.0  # ... moving their targets at this rate (rad/s; less flexion -> COM back)
SQUAT_SHOULDER_MAX_RAD = 0.8  # ... at most this far from SQUAT_BACK_DEG
SQUAT_CROUCH_MIN_S = 0.5  # crouch -> rise: hands off, COM inside the feet by CROUCH_MARGIN, after this long
SQUAT_CROUCH_MARGIN_M = 0.02
SQUAT_RISE_RATE = 0.4  # rise: path progress per s while the COM is not behind its reference
SQUAT_RISE_BEHIND_M = -0.05  # progress only while (COM - ankles) - PTS_REF_AHEAD_M exceeds this ...
SQUAT_RISE_BACK_SPEED = 0.075  # ... and the COM moves back slower than this (m/s)
SQUAT_UNFOLD_RATE = 0.25  # ... in the second half (SQUAT_UP_DEG -> stand: the trunk unfolds)
SQUAT_RISE_TOE_MARGIN_M = 0.0  # rise: the commanded COP stays this much further back from the toes
SQUAT_RISE_HIP_KX = 1.5  # hip feedback during the rise (rad per m and per m/s of COM error)
SQUAT_RISE_HIP_KV = 0.375
SQUAT_TUCK_MAX_S = 3.0  # safeguards (s)
SQUAT_BACK_MAX_S = 8.0
SQUAT_CROUCH_MAX_S = 3.0
SQUAT_RISE_MAX_S = 6.0
SQUAT_SETTLE_MAX_S = 4.0
SETTLE_WITH_BALANCE_LAW = True  # settle: run balance's ankle/hip law (else the rise's sagittal law at stand)
SQUAT_SUPPORT_LOSS_M = 0.05  # back: the COM this far outside the hull of all contacts ...
SQUAT_SUPPORT_LOSS_S = 0.3  # ... for this long: the route has failed
RETREAT_MAX_S = 3.0  # a failed route lowers the body toward prone lying for at most this long ...
RETREAT_SPEED = 0.1  # ... and reports failure once lying with the COM slower than this (m/s)
SQUAT_PHASES = ("tuck", "back", "crouch", "rise", "settle", "narrow")
ON_FEET_PHASES = ("crouch", "rise", "settle", "narrow")  # the body stands on its feet alone
SQUAT_CAPTURE_TOLERANCE_M = 0.03  # on the feet: the capture point this far outside the feet ...
SQUAT_CAPTURE_LOSS_S = 0.12  # ... for this long -> failed (falling; a foot that rocks for a tick is no fall)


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


# Handed over only once settled well inside the feet (a hand-over at the edge of balance's pre-conditions,
# COM near the support boundary or still moving, was seen to fail balance's capture-point test at once).
HANDOVER_MARGIN_M = 0.02  # COM and capture point at least this far inside the feet's support polygon
HANDOVER_COM_SPEED = 0.1  # m/s
HANDOVER_POSTURE_RAD = 0.05  # mean |q - q_stand| over hips, knees and waist (half of balance's tolerance)
SETTLED_ON_FEET = (C.com_in_support(HANDOVER_MARGIN_M) & C.capture_point_in_support(HANDOVER_MARGIN_M)
                   & C.com_speed_below(HANDOVER_COM_SPEED)
                   & C.posture_near("stand", ("hip_flexion", "knee_flexion", "waist_flexion"), HANDOVER_POSTURE_RAD))

# --- "narrow": bring the feet to hip width after the rise (the tuck leaves them ~0.75 m apart) -----------------
# A small two-footed hop, each sub-phase ended by a sensed state: "dip" (both feet planted; leg inverse
# kinematics lowers a pelvis reference by HOP_DIP_M while it centres the COM between the feet and the ankle COP
# law holds it over them) -> "push" once the pelvis is down, the COM centred and still (legs extend, ankles
# plantarflex) -> "flight" once neither foot touches (the legs put the feet NARROW_STEP_M apart under the
# predicted COM, soles level) -> "land" (one foot down) -> "center" once both touch (the pelvis reference
# rises to standing and centres the COM over the new support) -> phase "settle" again (balance's law).
# Why a hop and not a step: at ~0.75 m the legs are straight in an A-frame (0.86 m long, hips 0.18 m
# apart), so any weight shift toward one foot needs the pelvis lower; carrying the COM over one foot needs
# ~0.2 m lower, a single-leg squat that the ankle's 20 deg dorsiflexion range does not allow (measured: the
# shifts tried fell backward with the ankles on their limit, or slid the unloaded foot outward). A hop
# only needs a 3.5 cm dip.
STANCE_MAX_M = 0.40  # post-condition: ankle-to-ankle distance (horizontal) below this (a human stance)
NARROW_STEP_M = 0.18  # the feet land this far apart (ankle to ankle, heading frame lateral, m)
NARROW_DROP_M = 0.01  # center: the pelvis reference rises to this much below the standing height (m)
NARROW_SHIFT_RATE_M_S = 0.15  # the pelvis reference moves at most this fast (m/s) ...
NARROW_SHIFT_GAIN = 2.0  # ... toward the COM target: reference speed per m of lateral COM error (1/s)
NARROW_SHIFT_KV = 0.5  # ... less this per m/s of lateral COM velocity (damping, m per m/s per s)
NARROW_Z_RATE_M_S = 0.15  # the pelvis reference's height moves at most this fast (m/s)
NARROW_REACH_FRAC = 0.995  # a planted leg is never asked to reach beyond this fraction of its length
NARROW_CENTER_M = 0.02  # center -> settle: the COM within this of the ankles' midpoint (lateral, m) ...
NARROW_CENTER_SPEED = 0.1  # ... and slower than this (m/s)
HOP_CENTER_MIN_S = 0.3  # ... at least this long after landing
HOP_DIP_M = 0.035  # dip: the pelvis reference comes down this far (m) ...
HOP_DIP_TOL_M = 0.01  # ... push once the pelvis is within this of it ...
HOP_CENTER_M = 0.03  # ... the COM within this of the feet's midpoint (lateral, m) ...
HOP_STILL_SPEED = 0.1  # ... and slower than this (m/s)
HOP_PUSH_M = 0.10  # push: the legs extend toward a pelvis this far above its standing height (m) ...
HOP_PUSH_ANKLE_DEG = -15.0  # ... with the ankles plantarflexed to this (deg)
HOP_LAND_LEAD_S = 0.1  # flight: the feet go under the COM predicted this far ahead (s) ...
HOP_ANKLE_BEHIND_M = -0.02  # ... the ankles this far behind it (m) ...
HOP_LEG_Z_M = 0.85  # ... and this far below the pelvis (legs almost straight, m)
HOP_FLIGHT_MAX_S = 0.35  # from take-off until both feet are down the capture-point test is suspended, at most
# this long (s)
NARROW_MAX_S = 6.0  # safeguard of the whole narrowing (s)
NARROW_ATTEMPTS = 2  # a stance still wider than STANCE_MAX_M after a hop is hopped once more
NARROW_BLEND_S = 0.5  # the targets blend in from the posture at the start of the narrowing over this (s)
NARROW_GAINS = (GainRow("*", 4.0, 0.15), GainRow("ankle_dorsiflexion", 2.0, 0.10),
                GainRow("ankle_inversion", 2.0, 0.10))
HOP_GAINS = (GainRow("*", 4.0, 0.15), GainRow("hip_abduction", 6.0, 0.5), GainRow("hip_flexion", 6.0, 0.2),
             GainRow("knee_flexion", 6.0, 0.2))  # push, flight, landing


def _ankle_distance(s) -> float:
    a, b = s.ankle_pos["l"], s.ankle_pos["r"]
    return math.hypot(float(a[0]) - float(b[0]), float(a[1]) - float(b[1]))


NARROW_STANCE = Condition(f"ankle_distance<{STANCE_MAX_M:g}m", "R(q)", lambda s, g: _ankle_distance(s) < STANCE_MAX_M)


class ProneToStanding(_KeyframeFSM):
    """``prone-to-standing``: from lying face down to standing, handing over to ``balance`` (paper 6.1.6).

    Description
        A state-triggered FSM (Fig. 1 frames 5-9) along a squat route. "hands": the hands go to the floor beside
        the chest; once both touch, "push": the arms straighten while hips and knees fold under the body. Once
        hands and knees/toes carry the body (``ALL_FOURS``), "tuck": knees out, hips and knees folded, toes
        tucked, arms straight ahead (``SQUAT_TUCK_DEG``) until the body rests on hands and feet with the knees
        off the floor and the pelvis above ``SQUAT_TUCK_PELVIS_M``, after at least ``SQUAT_TUCK_MIN_S`` (in
        nominal runs this minimum, not the state, times the transition). "back": the hips move back over the
        feet toward ``SQUAT_BACK_DEG`` while the elbows (then the shoulders, once the elbows are straight) servo
        the COM's backward speed, which is brought to zero as the COM reaches ``SQUAT_MARGIN_M`` inside the
        feet's support polygon. "crouch": a deep squat on the feet alone, held with the ankle centre-of-pressure
        (COP) law of ``balance``, until the hands are off the floor. "rise": the targets follow crouch ->
        ``SQUAT_UP_DEG`` (legs straightening, trunk still folded) -> ``stand``, advancing only while the COM is
        not behind its reference over the ankles and not moving back, with the COP law and hip feedback.
        "settle": ``balance``'s own control law (stand pose, ankle COP and lateral hip/inversion feedback).
        The rise leaves the feet ~0.75 m apart, so once settled wide (all post-conditions but the stance
        width) "narrow" brings them to hip width with a small two-footed hop (sub-phases, each ended by a
        sensed state: "dip" -- leg inverse kinematics (``step3d._Legs3D``) lowers a pelvis reference by
        ``HOP_DIP_M`` and centres the COM between the planted feet, ankle COP law in the sagittal plane;
        "push" once down, centred and still -- legs extend, ankles plantarflex; "flight" once neither foot
        touches -- the feet go ``NARROW_STEP_M`` apart under the predicted COM, soles level; "land";
        "center" once both feet touch -- the pelvis reference rises and centres the COM over the new
        support; see the comment at ``STANCE_MAX_M`` for why a hop and not a step). Then "settle" again,
        so the hand-over is bumpless, until ``balance``'s pre-conditions hold, the body has settled and the
        stance is narrow (then the supervisor hands over to ``balance``).

    Pre-conditions
        ``C_e``: lying prone, not lying on the arms. ``C_b``: |COM velocity| < 0.1 m/s.

    Post-conditions
        ``balance``'s pre-conditions (Appendix A): |COM acc| < 0.1 m/s^2, |COM vel| < 0.3 m/s, COM inside
        the feet's support polygon, hips/knees/waist within 0.1 rad of ``stand``, trunk within 20 deg of
        vertical, both feet on the ground and nothing else touching; and settled (``SETTLED_ON_FEET``):
        COM and capture point ``HANDOVER_MARGIN_M`` inside the feet, |COM vel| < ``HANDOVER_COM_SPEED``,
        hips/knees/waist within ``HANDOVER_POSTURE_RAD`` of ``stand``; and a human stance
        (``NARROW_STANCE``): ankles less than ``STANCE_MAX_M`` apart.

    Expected performance (failure test)
        In "hands"/"push": fails at once when a phase outlasts its safeguard (``PTS_*_MAX_S``). On the feet
        (crouch, rise, settle, narrow): fails at once when the capture point stays more than
        ``SQUAT_CAPTURE_TOLERANCE_M`` outside the feet's support polygon for ``SQUAT_CAPTURE_LOSS_S`` (falling:
        a protective ``fall`` can take over; suspended from the hop's take-off until both feet are down
        again, for at most ``HOP_FLIGHT_MAX_S``), when the pelvis, trunk, head, a thigh or a knee touches, or
        when a safeguard passes (``NARROW_MAX_S`` for the narrowing; a stance still wide after
        ``NARROW_ATTEMPTS`` hops fails by the settle safeguard). On hands and feet (tuck, back) the route has
        failed when a phase outlasts its safeguard (``SQUAT_*_MAX_S``), the pelvis or torso (after the tuck
        also the head, a thigh or a knee) touches the floor, or (back) the COM stays more than
        ``SQUAT_SUPPORT_LOSS_M`` outside the hull of all contact points for ``SQUAT_SUPPORT_LOSS_S``; the
        controller then lowers the body toward prone lying ("retreat") and reports failure once lying with
        the COM still (or after ``RETREAT_MAX_S``). And when ``time_budget_s`` passes.

    Parameters
        Keyframes ``PTS_HANDS_DEG``, ``PTS_PUSH_DEG``, ``SQUAT_TUCK_DEG``, ``SQUAT_BACK_DEG`` (CMA-ES),
        ``SQUAT_UP_DEG``; speed servo ``SQUAT_BACK_*``, ``SQUAT_ELBOW_*``, ``SQUAT_SHOULDER_*``; rise
        ``SQUAT_RISE_*``, ``SQUAT_UNFOLD_RATE``, COP law ``PTS_COP_*``, ``PTS_REF_AHEAD_M``; settle law
        ``SETTLE_WITH_BALANCE_LAW``; hand-over ``HANDOVER_*``; thresholds and safeguards ``SQUAT_*``;
        narrowing ``STANCE_MAX_M``, ``NARROW_*``, ``HOP_*`` (hand-tuned on ``benchmarks/getup3d_narrow_probe.py``).

    Source
        Paper section 6.1.6, Fig. 1 (frames 5-9), Fig. 3.
    """

    __doc__ = __doc__
    name = "prone-to-standing"
    weight = 12
    stop_on_all_fours = False  # prone-to-all-fours: hold the push keyframe there
    retreat_on_failure = True  # a failed squat route lowers the body back to prone before reporting failure
    time_budget_s = 20.0
    eval_horizon_s = 20.0

    pre = PRONE & NOT_ON_ARMS & COM_STILL
    post = BALANCE_READY & SETTLED_ON_FEET & NARROW_STANCE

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
        self.q_tuck = _deg_vec(info, SQUAT_TUCK_DEG)
        self.q_back = _deg_vec(info, SQUAT_BACK_DEG)
        self.q_up = _deg_vec(info, SQUAT_UP_DEG)
        self.q_stand = _deg_vec(info, PTS_STAND_DEG)
        from stuntman.controllers.balance import Balance

        self.settle_law = Balance(info)  # "settle" runs balance's control law (not its conditions)
        from stuntman.controllers.step3d import _Legs3D

        self.legs = _Legs3D(info)  # leg inverse kinematics for "narrow"
        self.kp_n, self.kv_n = gain_vectors(info, NARROW_GAINS)
        self.kp_hop, self.kv_hop = gain_vectors(info, HOP_GAINS)
        self.q_narrow = self.q_stand.copy()  # "narrow": joint targets
        self.nphase = ""  # "narrow": sub-phase (dip, push, flight, land, center)
        self.t_takeoff = -math.inf  # "narrow": when both feet left the floor
        self.narrowed = 0  # narrowing attempts made
        self.p_ref = np.zeros(3)
        ix = self.idx
        self.i_arm = np.array([ix[f"{j}_{x}"] for j in ("shoulder_flexion", "shoulder_abduction", "elbow_flexion")
                               for x in "lr"])
        self.i_elbow = [ix["elbow_flexion_l"], ix["elbow_flexion_r"]]
        self.i_shoulder = [ix["shoulder_flexion_l"], ix["shoulder_flexion_r"]]
        self.weight_n = info.mass_kg * GRAVITY
        self.cop_lo = info.foot_heel_x + PTS_COP_MARGIN_M
        self.cop_hi = info.foot_toe_x - PTS_COP_MARGIN_M
        self.target = np.zeros(info.nu)
        self.cur = np.zeros(info.nu)
        self.q_from = np.zeros(info.nu)  # back: the blend starts here; rise: the crouch posture
        self.p = 0.0  # back / rise: blend progress
        self.d_shoulder = 0.0  # back: shoulder target offset from SQUAT_BACK_DEG (rad)
        self.phase = "hands"
        self.kp_med, self.kv_med = gain_vectors(info, MEDIUM)
        self.q_lying = _deg_vec(info, PRONE_LYING_DEG)
        self.route_failure = ""  # which test of the squat route failed (kept for traces)
        self.n_out = 0  # ticks in a row with the COM outside the contacts' hull
        self.n_capture_out = 0  # on the feet: ticks in a row with the capture point outside the feet
        self.fwd0 = None  # forward direction frozen when the body is on all fours
        # In the hands/push phases a failed test ends the controller at once; on the squat route (body up
        # off the floor) it first lowers itself toward prone lying (medium gains) and reports failure once
        # lying with the COM still, or after RETREAT_MAX_S: the pool then starts from a body at rest.
        # On the feet (crouch, rise, settle) a failure is reported at once, so that a protective ``fall``
        # can take over while the body is still going down.
        direct = lambda: (self.phase in ("hands", "push", "hold") + ON_FEET_PHASES  # noqa: E731
                          or not self.retreat_on_failure)
        stalled = Condition("phase_within_safeguard", "R(q)", lambda s, g: not (direct() and self._stalled(s)))
        collapsed = Condition("not_collapsed", "C_e", lambda s, g: not (direct() and self._collapsed(s)))
        on_feet = Condition(f"on_feet: capture_point_in_feet(margin>-{SQUAT_CAPTURE_TOLERANCE_M:g}m"
                            f" within {SQUAT_CAPTURE_LOSS_S:g}s)", "C_b",
                            lambda s, g: self.n_capture_out * CONTROL_DT_S < SQUAT_CAPTURE_LOSS_S)
        retreated = Condition("not(lowered_back_to_lying_after_failed_route)", "C_b",
                              lambda s, g: not self._retreat_done(s))
        self.perf = stalled & collapsed & on_feet & retreated

    # --- failure tests -------------------------------------------------------------------------------
    LIMITS = {"hands": PTS_HANDS_MAX_S, "push": PTS_PUSH_MAX_S, "tuck": SQUAT_TUCK_MAX_S, "back": SQUAT_BACK_MAX_S,
              "crouch": SQUAT_CROUCH_MAX_S, "rise": SQUAT_RISE_MAX_S, "settle": SQUAT_SETTLE_MAX_S,
              "narrow": NARROW_MAX_S, "retreat": math.inf, "hold": math.inf}

    def _stalled(self, s) -> bool:
        return s.t - self.t_phase > self.LIMITS[self.phase]

    def _collapsed(self, s) -> bool:
        if self.phase == "hold":
            return _trunk_down(s) and s.pelvis_height < PTS_FAIL_PELVIS_M
        if self.phase in ("hands", "push", "retreat"):
            return False
        if self.phase == "tuck":  # the head may brush the floor while the hips rise over it
            return _any_body(s, ("pelvis", "torso"))
        return _trunk_down(s) or _any_body(s, ("shank_l", "shank_r", "thigh_l", "thigh_r"))

    def _route_failed(self, s) -> str:
        if self._stalled(s):
            return "phase_within_safeguard"
        if self._collapsed(s):
            return "not_collapsed"
        out = self.phase != "tuck" and self._hull_margin(s) < -SQUAT_SUPPORT_LOSS_M
        self.n_out = self.n_out + 1 if out else 0  # contacts flicker: the COM must stay outside a while
        if self.n_out * CONTROL_DT_S >= SQUAT_SUPPORT_LOSS_S:
            return "com_over_contacts"
        return ""

    def _retreat_done(self, s) -> bool:
        if self.phase != "retreat":
            return False
        return (s.lying and s.com_speed < RETREAT_SPEED) or self.phase_time(s) > RETREAT_MAX_S

    def on_activate(self, s) -> None:
        self.p = 0.0
        self.d_shoulder = 0.0
        self.nphase = ""
        self.narrowed = 0
        self.route_failure = ""
        self.n_out = 0
        self.n_capture_out = 0
        self.fwd0 = None
        self.cur[:] = s.q
        if _all_fours(s):  # already on all fours: skip the push
            self._start_route(s)
        else:
            self._go("hands", s)

    def _start_route(self, s) -> None:
        self.fwd0 = self._trunk_fwd(s)
        self._go("hold" if self.stop_on_all_fours else "tuck", s)

    def _hull_margin(self, s) -> float:
        pts = [(p[0], p[1]) for ps in s.contact_points.values() for p in ps]
        hull = convex_hull(pts) if pts else []
        return signed_distance(hull, (float(s.com[0]), float(s.com[1]))) if hull else -math.inf

    # --- geometry in the body's own forward frame -------------------------------------------------------
    def _fwd(self, s) -> tuple[float, float]:
        """The route's forward direction: the trunk's, frozen once on all fours (a folded or rising trunk
        does not define one)."""
        return self.fwd0 if self.fwd0 is not None else self._trunk_fwd(s)

    @staticmethod
    def _trunk_fwd(s) -> tuple[float, float]:
        """Horizontal forward direction of the trunk (valid lying prone, on all fours and upright)."""
        fx = float(s.trunk_up[0]) + float(s.trunk_fwd[0])
        fy = float(s.trunk_up[1]) + float(s.trunk_fwd[1])
        n = math.hypot(fx, fy) or 1.0
        return fx / n, fy / n

    def _com_fwd(self, s) -> tuple[float, float]:
        """(COM ahead of the ankles' midpoint, COM velocity), both along the forward axis."""
        fx, fy = self._fwd(s)
        a = s.ankle_mid
        dx = fx * (float(s.com[0]) - float(a[0])) + fy * (float(s.com[1]) - float(a[1]))
        return dx, fx * float(s.com_vel[0]) + fy * float(s.com_vel[1])

    # --- control -------------------------------------------------------------------------------------
    def _feet_control(self, s, t: np.ndarray, hip_kx: float, hip_kv: float, toe_margin: float = 0.0) -> None:
        """Ankle COP law (as ``balance``) and hip feedback keeping the COM over the feet (forward frame);
        ``toe_margin`` keeps the commanded COP that much further back from the toes."""
        dx, vx = self._com_fwd(s)
        err = dx - PTS_REF_AHEAD_M
        cop = max(self.cop_lo, min(self.cop_hi - toe_margin, dx + PTS_COP_KX * err + PTS_COP_KV * vx))
        tau = -0.5 * self.weight_n * cop
        for x in "lr":
            i = self.idx[f"ankle_dorsiflexion_{x}"]
            t[i] = min(self.hi[i], max(self.lo[i], torque_target(s.q[i], s.qd[i], tau, self.kp[i], self.kv[i])))
            j = self.idx[f"hip_flexion_{x}"]
            t[j] = min(self.hi[j], max(self.lo[j], t[j] + hip_kx * err + hip_kv * vx))

    def _toward(self, q_key: np.ndarray, rate: float = PTS_MOVE_RATE_RAD_S) -> Command:
        step = rate * CONTROL_DT_S
        self.cur += np.clip(q_key - self.cur, -step, step)
        return Command("pd", self.cur, self.kp, self.kv)

    def _back(self, s) -> Command:
        """Hips back over the feet, the COM's backward speed servoed by the arms."""
        dx, v = self._com_fwd(s)
        m = s.support_margin if math.isfinite(s.support_margin) else -1.0
        frac = (SQUAT_MARGIN_M - m) / (SQUAT_MARGIN_M - SQUAT_APPROACH_M)
        v_des = max(SQUAT_BACK_MIN_SPEED, SQUAT_BACK_SPEED * min(1.0, max(0.0, frac)))  # desired backward speed
        self.p = min(1.0, self.p + SQUAT_BACK_RATE * CONTROL_DT_S)
        c = self.cur
        c[:] = (1.0 - self.p) * self.q_from + self.p * self.q_back
        for i in self.i_elbow:  # too fast backward -> bend the elbows (push less), too slow -> straighten
            c[i] = min(self.hi[i], max(self.lo[i], s.q[i] + SQUAT_ELBOW_KV * (-v - v_des)))
        if max(s.q[self.i_elbow]) < math.radians(SQUAT_ELBOW_STRAIGHT_DEG):
            step = SQUAT_SHOULDER_RATE * CONTROL_DT_S
            self.d_shoulder += -step if -v < v_des else step
            self.d_shoulder = max(-SQUAT_SHOULDER_MAX_RAD, min(SQUAT_SHOULDER_MAX_RAD, self.d_shoulder))
        for i in self.i_shoulder:
            c[i] = self.q_back[i] + self.d_shoulder
        return Command("pd", c, self.kp, self.kv)

    # --- narrowing the stance (after the rise) -------------------------------------------------------
    def _narrow_ready(self, s) -> bool:
        """settle -> narrow: the stance is wider than STANCE_MAX_M and the body has settled over the feet
        (all of the post-conditions but the stance width hold)."""
        return (self.narrowed < NARROW_ATTEMPTS and _ankle_distance(s) >= STANCE_MAX_M
                and BALANCE_READY.holds(s, None) and SETTLED_ON_FEET.holds(s, None))

    def _start_narrow(self, s) -> None:
        self._go("narrow", s)
        self.narrowed += 1
        self.nphase = "dip"
        self.t_sub = s.t
        self.p_ref[:] = s.root_pos
        self.z_stand = float(s.root_pos[2])
        self.z_top = self.z_stand - HOP_DIP_M  # the dip: the pelvis reference comes down to here
        # the planted feet: where the inverse kinematics keeps them (flat on the floor; a foot that tips
        # must not drag the targets with it)
        self.planted = {x: np.array([s.ankle_pos[x][0], s.ankle_pos[x][1], self.legs.ankle_h]) for x in "lr"}
        self.q_n0 = np.array(s.q, float)  # the targets blend in from the posture at the start

    def _lateral(self, s, x: float, y: float) -> float:
        """Lateral (heading-frame y) component of the world vector (x, y)."""
        return -math.sin(s.heading) * x + math.cos(s.heading) * y

    def _z_goal(self, s, p, planted) -> float:
        """Highest pelvis height (at most ``z_top``) at which every planted leg reaches its foot from ``p``."""
        from stuntman.controllers.step3d import _rz

        L = self.legs
        Rl = _rz(s.heading)
        z = self.z_top
        lmax = NARROW_REACH_FRAC * (L.lt + L.ls)
        for x in planted:
            h = L.hip(np.array([p[0], p[1], 0.0]), Rl, x)
            a = self.planted[x]
            r2 = (a[0] - h[0]) ** 2 + (a[1] - h[1]) ** 2
            z = min(z, float(a[2]) + math.sqrt(max(0.0, lmax * lmax - r2)) - float(h[2]))
        return z

    def _servo_pelvis(self, s, target_xy, planted) -> float:
        """Moves the pelvis reference so that the COM goes (laterally) to ``target_xy``, lowering it where
        a planted leg could not reach its foot; returns the lateral COM error."""
        e = self._lateral(s, target_xy[0] - float(s.com[0]), target_xy[1] - float(s.com[1]))
        v = self._lateral(s, float(s.com_vel[0]), float(s.com_vel[1]))
        rate = max(-NARROW_SHIFT_RATE_M_S, min(NARROW_SHIFT_RATE_M_S, NARROW_SHIFT_GAIN * e - NARROW_SHIFT_KV * v))
        p = self.p_ref.copy()
        p[0] += -math.sin(s.heading) * rate * CONTROL_DT_S
        p[1] += math.cos(s.heading) * rate * CONTROL_DT_S
        zg = self._z_goal(s, p, planted)
        step = NARROW_Z_RATE_M_S * CONTROL_DT_S
        if zg < self.p_ref[2] - step:  # the pelvis must come down first: hold it laterally meanwhile
            p[:2] = self.p_ref[:2]
            zg = self._z_goal(s, p, planted)
        self.p_ref[:2] = p[:2]
        self.p_ref[2] += max(-step, min(step, zg - self.p_ref[2]))
        return e

    def _sagittal_ankles(self, s, t, sides, origin) -> None:
        """Ankle COP law (as ``balance``) in the heading frame about ``origin``, the load shared by ``sides``."""
        c, sn = math.cos(s.heading), math.sin(s.heading)
        dx = c * (float(s.com[0]) - origin[0]) + sn * (float(s.com[1]) - origin[1])
        vx = c * float(s.com_vel[0]) + sn * float(s.com_vel[1])
        cop = max(self.cop_lo, min(self.cop_hi, dx + PTS_COP_KX * (dx - PTS_REF_AHEAD_M) + PTS_COP_KV * vx))
        w = self.weight_n / len(sides)
        for x in sides:
            i = self.idx[f"ankle_dorsiflexion_{x}"]
            t[i] = torque_target(s.q[i], s.qd[i], -w * cop, self.kp_n[i], self.kv_n[i])

    def _narrow(self, s):
        """One tick of "narrow" (a hop that brings the feet together); None once it is over (then "settle"
        runs balance's law)."""
        from stuntman.controllers.step3d import _rz

        L = self.legs
        t = self.q_narrow
        t[:] = self.q_stand
        Rl = _rz(s.heading)  # an upright pelvis with the current heading
        c, sn = math.cos(s.heading), math.sin(s.heading)
        el = s.t - self.t_sub
        mid = 0.5 * (self.planted["l"] + self.planted["r"])
        if self.nphase == "dip":  # knees bend, COM centred between the feet, still
            e = self._servo_pelvis(s, mid, ("l", "r"))
            if (self.p_ref[2] <= self.z_top + 1e-6 and float(s.root_pos[2]) < self.z_top + HOP_DIP_TOL_M
                    and abs(e) < HOP_CENTER_M and s.com_speed < HOP_STILL_SPEED
                    and s.t - self.t_phase > NARROW_BLEND_S):
                self.nphase, self.t_sub = "push", s.t
        if self.nphase == "push":  # legs extend fast, ankles plantarflex: take-off
            if not (s.foot_contact["l"] or s.foot_contact["r"]):
                self.nphase, self.t_sub = "flight", s.t
                self.t_takeoff = s.t
            else:
                up = np.array([self.p_ref[0], self.p_ref[1], self.z_stand + HOP_PUSH_M])
                for x in "lr":
                    L.set_leg(t, x, Rl, L.hip(up, Rl, x), self.planted[x])
                    t[L.j[x]["ankle_dorsiflexion"]] = math.radians(HOP_PUSH_ANKLE_DEG)
                np.clip(t, self.lo, self.hi, out=t)
                return Command("pd", t, self.kp_hop, self.kv_hop)
        if self.nphase in ("flight", "land"):  # feet NARROW_STEP_M apart under the predicted COM, soles level
            R = L.pelvis_R(s)
            root = np.asarray(s.root_pos, float)
            cx = float(s.com[0]) + HOP_LAND_LEAD_S * float(s.com_vel[0])
            cy = float(s.com[1]) + HOP_LAND_LEAD_S * float(s.com_vel[1])
            for x in "lr":
                sg = 1.0 if x == "l" else -1.0
                a = np.array([cx - sn * sg * 0.5 * NARROW_STEP_M - c * HOP_ANKLE_BEHIND_M,
                              cy + c * sg * 0.5 * NARROW_STEP_M - sn * HOP_ANKLE_BEHIND_M,
                              root[2] - HOP_LEG_Z_M])
                L.set_leg(t, x, R, L.hip(root, R, x), a)
            if s.foot_contact["l"] and s.foot_contact["r"]:
                self.nphase, self.t_sub = "center", s.t
                self.planted = {x: np.array([s.ankle_pos[x][0], s.ankle_pos[x][1], L.ankle_h]) for x in "lr"}
                self.p_ref[:] = s.root_pos
                self.z_top = self.info.standing_pelvis_height_m - NARROW_DROP_M  # (the legs' reach limits it)
            else:
                if s.foot_contact["l"] or s.foot_contact["r"]:
                    self.nphase = "land"
                np.clip(t, self.lo, self.hi, out=t)
                return Command("pd", t, self.kp_hop, self.kv_hop)
        if self.nphase == "center":
            mid = 0.5 * (self.planted["l"] + self.planted["r"])
            e = self._servo_pelvis(s, mid, ("l", "r"))
            if abs(e) < NARROW_CENTER_M and s.com_speed < NARROW_CENTER_SPEED and el > HOP_CENTER_MIN_S:
                self.nphase = ""
                self._go("settle", s)
                return None
        for x in "lr":  # double support: both legs hold their planted feet under the pelvis reference
            L.set_leg(t, x, Rl, L.hip(self.p_ref, Rl, x), self.planted[x])
        self._sagittal_ankles(s, t, ("l", "r"), mid)
        return self._narrow_cmd(s, t)

    def _narrow_cmd(self, s, t) -> Command:
        b = min(1.0, (s.t - self.t_phase) / NARROW_BLEND_S)  # blend in from the posture at the start
        if b < 1.0:
            t[:] = self.q_n0 + b * (t - self.q_n0)
        np.clip(t, self.lo, self.hi, out=t)
        return Command("pd", t, self.kp_n, self.kv_n)

    def step(self, s) -> Command:
        t = self.target
        flying = (self.phase == "narrow" and self.nphase in ("flight", "land")
                  and s.t - self.t_takeoff < HOP_FLIGHT_MAX_S)  # a hop: no (or one-foot) support for a moment
        out = self.phase in ON_FEET_PHASES and s.capture_margin < -SQUAT_CAPTURE_TOLERANCE_M and not flying
        self.n_capture_out = self.n_capture_out + 1 if out else 0
        if self.phase in SQUAT_PHASES and self.phase not in ON_FEET_PHASES and self.retreat_on_failure:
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
            if not _all_fours(s):
                return self._toward(self.q_push)
            self._start_route(s)
            if self.phase == "hold":
                return self._toward(self.q_push)
        if self.phase == "tuck":
            on_hands_and_feet = (s.feet_on_ground and (s.hand_contact["l"] or s.hand_contact["r"])
                                 and not _any_body(s, ("shank_l", "shank_r")))
            if (on_hands_and_feet and s.pelvis_height > SQUAT_TUCK_PELVIS_M
                    and self.phase_time(s) > SQUAT_TUCK_MIN_S):
                self._go("back", s)
                self.q_from[:] = self.cur
                self.p = 0.0
                self.d_shoulder = 0.0
            else:
                return self._toward(self.q_tuck, SQUAT_MOVE_RATE_RAD_S)
        if self.phase == "back":
            dx, v = self._com_fwd(s)
            if s.feet_on_ground and s.support_margin > SQUAT_MARGIN_M and abs(v) < SQUAT_STILL_SPEED:
                self._go("crouch", s)
                self.q_from[:] = s.q  # hold the posture in which the COM arrived over the feet
            else:
                return self._back(s)
        if self.phase == "crouch":
            t[:] = self.q_from
            self._feet_control(s, t, 0.0, 0.0)
            hands_off = not (s.hand_contact["l"] or s.hand_contact["r"])
            if (self.phase_time(s) > SQUAT_CROUCH_MIN_S and hands_off
                    and s.support_margin > SQUAT_CROUCH_MARGIN_M):
                self._go("rise", s)
                self.p = 0.0
            else:
                return Command("pd", t, self.kp, self.kv)
        if self.phase == "rise":
            dx, v = self._com_fwd(s)
            if s.feet_on_ground and dx - PTS_REF_AHEAD_M > SQUAT_RISE_BEHIND_M and v > -SQUAT_RISE_BACK_SPEED:
                rate = SQUAT_RISE_RATE if self.p < 0.5 else SQUAT_UNFOLD_RATE
                self.p = min(1.0, self.p + rate * CONTROL_DT_S)
            t[:] = two_stage_path(self.q_from, self.q_up, self.q_stand, self.p)
            self._feet_control(s, t, SQUAT_RISE_HIP_KX, SQUAT_RISE_HIP_KV, SQUAT_RISE_TOE_MARGIN_M)
            if self.p >= 1.0:
                self._go("settle", s)
            return Command("pd", t, self.kp, self.kv)
        if self.phase == "settle" and self._narrow_ready(s):
            self._start_narrow(s)
        if self.phase == "narrow":
            cmd = self._narrow(s)
            if cmd is not None:
                return cmd
        if SETTLE_WITH_BALANCE_LAW:  # the same law balance will run: the hand-over is bumpless
            return self.settle_law.step(s)
        t[:] = self.q_stand
        self._feet_control(s, t, PTS_HIP_KX, PTS_HIP_KV)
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




class SupineToStanding(CompositeController):
    """``supine-to-standing``: from lying on the back to standing, one controller to the supervisor.

    Description
        A composite (paper 3.1) of ``rollover`` (supine -> prone, extended and still) and
        ``prone-to-standing`` (prone -> all fours -> squat -> stand). Its arbitration among the two is the
        supervisor's: when ``rollover`` succeeds, ``prone-to-standing``'s pre-conditions hold and it takes
        over; when that succeeds no child applies and the composite has succeeded. Child transitions are
        logged as ``supine-to-standing/<child>``.

    Pre-conditions
        Those of ``rollover``: lying supine and still.

    Post-conditions
        ``prone-to-standing`` has succeeded: ``balance``'s pre-conditions hold, settled on the feet.

    Expected performance (failure test)
        A child fails and the other cannot continue (e.g. a roll stalled by a push, a failed rise).

    Parameters
        Those of the children.

    Source
        Paper section 6.1.5-6.1.6 and Fig. 3 (default -> rollover -> prone-to-standing -> balance), 3.1.
    """

    name = "supine-to-standing"
    characters = CHARACTERS
    sustaining = False
    time_budget_s = math.inf  # the children's budgets and safeguards bound it
    eval_horizon_s = Rollover.eval_horizon_s + ProneToStanding.eval_horizon_s

    def __init__(self, info):
        self.roll = Rollover(info)
        super().__init__(info, "supine-to-standing", [self.roll, ProneToStanding(info)], weight=Rollover.weight)
        self.pre = self.roll.pre

    def preconditions(self, s, goal=None) -> int:
        return self.roll.preconditions(s, goal)

    @classmethod
    def nominal_start(cls, kind: str) -> StartSpec:
        return StartSpec(supine_config(kind), goal=Goal("supine-to-standing"))
