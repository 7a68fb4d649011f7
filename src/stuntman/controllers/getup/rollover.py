"""``rollover`` on the 3D skeleton (paper 6.1.5, Fig. 1 frame 4): from lying on the back to lying face
down, a closed-loop finite state machine over keyframe poses (degrees, in ``RolloverParams``): each phase
drives the PD servos toward its keyframe, and the phase changes when a *sensed* event happens (the trunk
has turned past its side, it faces down, the body is at rest); elapsed time is only a safeguard. The
keyframe angles marked "(CMA-ES)" were found by the former ``benchmarks/optimise_getup3d.py`` (now the
tuning spec ``rollover`` of ``stuntman tune``). Also ``supine_config``, the supine start of the get-up
scenarios and of ``kip``.

Status (``stuntman evaluate rollover --trials 20``, pushes U[0, 40] N): 20/20. Over drawn bodies and floors
(``--vary --trials 40``): seed 0 40/40, seed 1 40/40 (25/40 and 25/40 before the landing's "sweep", "spread" and
the "free" fix; every failure was a female body: her shoulders, 0.61 as strong as a male's of her size, could not
lever the chest up over the arm left overhead, or dragged it along the floor and twisted the trunk; or, on
slippery floors, her left hip came to rest adducted past ``straight_hip_abd_deg``).

Its params file (``params/rollover.json``) lands the roll with hips 25 and knees 40 deg flexed (the landing of
``supine-to-standing``, the posture ``prone-to-standing`` starts well from) instead of the straight-legged
default: from the straight legs, under the human torque-velocity limits on the damped floor, ``fig1``'s first
``prone-to-standing`` attempt collapsed in the tuck (seeds 0-4: 0/5 standing); from the bent legs its squat
route holds and the rise is reached (seeds 0-9: 0/10 -> 4/10 standing; with ``prone-to-standing``'s own
params file, which keeps the rise's stance narrower, 10/10). Without the limits ``fig1`` (10/10) and
``evaluate rollover`` (10/10) are unchanged; the get-up starts ~0.4 s later.

Sign conventions (``characters.joints``): positive = the named anatomical motion; ``waist_rotation`` > 0
turns the chest to the left, ``hip_abduction`` < 0 adducts (crosses the leg over the other one).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from stuntman.characters.poses import mirror
from stuntman.control import conditions as C
from stuntman.control.conditions import Condition
from stuntman.control.controller import Command, GainRow, Goal, StartSpec, gain_vectors
from stuntman.control.params import FrozenMap, Params
from stuntman.controllers.getup.common import PRONE, SIDE, SUPINE, KeyframeFSM, deg_vec


@dataclasses.dataclass(frozen=True)
class RolloverParams(Params):
    """Tunables of ``rollover``. Defaults: the values it was written and tested with (poses in degrees;
    joints not listed are 0; gains per N m of strength).

    Rolls to the left (the body turns about its long axis, left side down). Three keyframes (CMA-ES) after
    a coil that readies the limbs: ``roll_prep_deg``: left arm overhead (the body rolls over it, not onto
    it), right arm and right leg reach across the body, chest and head turn left; held until the trunk has
    turned ``roll_side_cos``. ``roll_over_deg``: the right leg and arm carry on over; held until the
    anterior axis points down (trunk_fwd z < ``roll_prone_cos``). ``roll_land_deg``: extend into prone
    lying with medium then soft gains until at rest (the params file bends hips and knees a little; the
    post-condition's ``straight_knee_max_deg`` / ``straight_hip_flex_deg`` are widened to match)."""

    # Lying on the back at rest (the nominal start of rollover, as ``default`` leaves a supine body; the pose
    # rollover relaxes into before a second attempt). ``supine_config`` uses the defaults' value.
    supine_lying_deg: FrozenMap = FrozenMap({"ankle_dorsiflexion": -20.0, "shoulder_abduction": 10.0,
                                             "elbow_flexion": 10.0})
    roll_coil_deg: FrozenMap = FrozenMap({  # (CMA-ES)
        "shoulder_flexion_l": 142.9, "shoulder_abduction_l": 26.0, "elbow_flexion_l": 0.6,
        "shoulder_flexion_r": 31.7, "shoulder_abduction_r": 26.1, "elbow_flexion_r": 69.0,
        "hip_flexion_r": 99.4, "hip_abduction_r": -11.6, "hip_rotation_r": 8.6, "knee_flexion_r": 95.6,
        "hip_flexion_l": 38.7, "knee_flexion_l": 5.9, "waist_rotation": 28.1, "waist_lateral": 2.0,
        "neck_rotation": -5.1, "neck_flexion": 45.0, "ankle_dorsiflexion": -16.8})
    roll_prep_deg: FrozenMap = FrozenMap({  # (CMA-ES)
        "shoulder_flexion_l": 160.4, "shoulder_abduction_l": 1.7, "elbow_flexion_l": 0.0,
        "shoulder_flexion_r": 109.6, "shoulder_abduction_r": -14.5, "elbow_flexion_r": 3.5,
        "hip_flexion_r": 68.5, "hip_abduction_r": -5.2, "hip_rotation_r": 40.0, "knee_flexion_r": 77.6,
        "hip_flexion_l": 69.3, "knee_flexion_l": 0.0, "waist_rotation": 30.0, "waist_lateral": 10.9,
        "neck_rotation": 63.9, "neck_flexion": -45.0, "ankle_dorsiflexion": -21.7})
    roll_over_deg: FrozenMap = FrozenMap({  # (CMA-ES)
        "shoulder_flexion_l": 176.3, "shoulder_abduction_l": 5.5, "elbow_flexion_l": 0.0,
        "shoulder_flexion_r": 149.9, "shoulder_abduction_r": 8.7, "elbow_flexion_r": 11.4,
        "hip_flexion_r": 18.9, "hip_abduction_r": -21.2, "hip_rotation_r": -12.5, "knee_flexion_r": 19.8,
        "hip_flexion_l": 29.9, "knee_flexion_l": 65.1, "waist_rotation": 30.0, "waist_lateral": 2.4,
        "neck_rotation": 6.1, "neck_flexion": -7.1, "ankle_dorsiflexion": -34.0})
    # lying face down, extended: arms along the trunk, feet pointed (instep down); the end pose of rollover
    roll_land_deg: FrozenMap = FrozenMap({"ankle_dorsiflexion": -40.0, "shoulder_abduction": 10.0,
                                          "elbow_flexion": 10.0})
    roll_reset_max_s: float = 3.0  # safeguard of the relax-before-retry phase
    roll_attempts: int = 2  # a roll that reaches the side and falls back onto the back is tried once more
    roll_side_cos: float = 0.0  # trunk_fwd z below this: the trunk has turned onto its side -> over
    roll_prone_cos: float = -0.7  # below this: face down -> land
    roll_coil_tol_rad: float = 0.15  # coil -> prep once the mean |q - coil| of the moving joints is below this ...
    roll_coil_max_s: float = 0.8  # ... or after this long (the coil only readies the limbs; nothing is judged by it)
    roll_prep_max_s: float = 2.5  # safeguards: a phase that lasts longer has failed
    roll_over_max_s: float = 2.5
    roll_land_medium_s: float = 0.6  # after landing: medium gains this long, then soft (lets the body settle)
    roll_gains: tuple[GainRow, ...] = (GainRow("*", 4.0, 0.15),)  # coil, prep, over, the start of land
    soft_gains: tuple[GainRow, ...] = (GainRow("*", 0.6, 0.06),)  # land (after roll_land_medium_s), reset
    roll_free_abd_deg: float = 70.0  # "free": an arm the body came to rest on (adducted under it) is drawn out sideways ...
    roll_free_done_deg: float = 30.0  # ... until each arm being drawn out is abducted this far, then "land" again
    roll_free_max_s: float = 2.0
    roll_free_gains: tuple[GainRow, ...] = (GainRow("*", 0.6, 0.06),)
    roll_free_flex_deg: float = 60.0  # shoulder flexion of the arm being drawn out
    # "sweep": an arm left overhead after the landing (shoulder flexion above ``straight_shoulder_flex_deg``) that
    # comes down less than ``roll_sweep_progress_deg`` in ``roll_sweep_stall_s`` (too weak to lever the chest up
    # over it, the direct way down), or while the waist has been twisted past ``roll_sweep_twist_deg`` for
    # ``roll_sweep_twist_s``, is swept
    # along the floor instead: abducted to ``roll_sweep_abd_deg`` (out sideways, flexion held), then its flexion
    # brought down there, then "land" again (gains ``roll_sweep_gains``)
    roll_sweep_stall_s: float = 0.5
    roll_sweep_progress_deg: float = 10.0
    roll_sweep_abd_deg: float = 90.0
    roll_sweep_out_tol_deg: float = 20.0  # out sideways: abduction within this of roll_sweep_abd_deg
    roll_sweep_max_s: float = 3.0
    roll_sweep_twist_deg: float = 15.0  # "twisted" (the second trigger): |waist rotation| above this ...
    roll_sweep_twist_s: float = 0.2  # ... for this long
    roll_sweep_gains: tuple[GainRow, ...] = (GainRow("*", 4.0, 0.15),)
    # "spread": at rest with a hip adducted past ``straight_hip_abd_deg`` (legs crossing), that leg is abducted to
    # ``roll_spread_abd_deg`` (gains ``roll_sweep_gains``) until it is ``roll_spread_done_deg`` inside the limit, then
    # "land" again
    roll_spread_abd_deg: float = 10.0
    roll_spread_done_deg: float = 4.0
    roll_spread_max_s: float = 1.5
    # post-condition: prone, extended and fairly straight, at rest
    straight_hip_flex_deg: tuple[float, float] = (-20.0, 30.0)
    straight_knee_max_deg: float = 35.0
    straight_hip_abd_deg: tuple[float, float] = (-12.0, 30.0)  # no crossed legs
    straight_shoulder_abd_min_deg: float = -10.0  # no arm across (under) the body
    straight_shoulder_flex_deg: tuple[float, float] = (-60.0, 60.0)  # arms along the trunk (not overhead, not under the chest)
    straight_waist_rot_max_deg: float = 15.0
    roll_still_com_speed_m_s: float = 0.02  # pre: the body lies still (the paper: "no movement of the COM") ...
    roll_still_joint_speed_rad_s: float = 0.05  # ... and the limbs have settled (mean |qd|): after a fall, ``default``
    # relaxes the body first (Fig. 3: fall -> default -> rollover)
    roll_fail_pelvis_m: float = 0.35  # failure: the pelvis above this (something pushed the body up)


_ROLL = RolloverParams()  # the defaults: the supine start of the scenarios and nominal starts (supine_config)


def supine_config(kind: str, name: str = "c0", pose_deg=None):
    """A character lying on its back at rest in ``pose_deg`` (default: ``RolloverParams().supine_lying_deg``;
    the start of rollover, supine-to-standing, kip and the supine scenarios)."""
    from stuntman.sim.world import CharacterConfig

    pose = _ROLL.supine_lying_deg if pose_deg is None else pose_deg
    return CharacterConfig(kind=kind, name=name, pose=dict(pose), placement="ground", pitch_deg=-90.0)


def _straight(s, p: RolloverParams) -> bool:
    q = s.q
    ix = s.character.info.hinges.index
    d = math.degrees
    for side in ("l", "r"):
        hf, ha = d(q[ix(f"hip_flexion_{side}")]), d(q[ix(f"hip_abduction_{side}")])
        if not (p.straight_hip_flex_deg[0] < hf < p.straight_hip_flex_deg[1]):
            return False
        if not (p.straight_hip_abd_deg[0] < ha < p.straight_hip_abd_deg[1]):
            return False
        if d(q[ix(f"knee_flexion_{side}")]) > p.straight_knee_max_deg:
            return False
        if d(q[ix(f"shoulder_abduction_{side}")]) < p.straight_shoulder_abd_min_deg:
            return False
        sf = d(q[ix(f"shoulder_flexion_{side}")])
        if not (p.straight_shoulder_flex_deg[0] < sf < p.straight_shoulder_flex_deg[1]):
            return False
    return abs(d(q[ix("waist_rotation")])) < p.straight_waist_rot_max_deg


def rollover_conditions(p: RolloverParams) -> tuple[Condition, Condition]:
    """(pre, post) of ``rollover`` for params ``p`` (its perf is built per instance: it reads the phase)."""
    straight = Condition("extended_straight(no crossed legs/arms)", "R(q)", lambda s, g: _straight(s, p))
    lying_still = Condition(f"lying_still(|com_vel|<{p.roll_still_com_speed_m_s}m/s, "
                            f"mean|qd|<{p.roll_still_joint_speed_rad_s}rad/s)",
                            "C_b", lambda s, g: s.com_speed < p.roll_still_com_speed_m_s
                            and float(np.mean(np.abs(s.qd))) < p.roll_still_joint_speed_rad_s)
    pre = (SUPINE | SIDE) & lying_still
    post = PRONE & straight & C.at_rest()
    return pre, post


class Rollover(KeyframeFSM):
    """``rollover``: from lying on the back to lying face down (paper 6.1.5, Fig. 1 frame 4).

    Description
        A three-keyframe roll to the left, each keyframe held until a sensed event: ``roll_prep_deg``
        (left arm overhead, right arm and right leg reaching across, chest and head turned left) until the
        trunk has turned onto its side (``trunk_fwd`` z < ``roll_side_cos``); ``roll_over_deg`` (right leg
        and arm carry on over) until it faces down (z < ``roll_prone_cos``); then ``roll_land_deg``
        (extended prone, arms along the trunk) with medium, then soft gains until the body comes to rest.
        If it comes to rest lying on an arm (shoulder adducted under the trunk), "free" draws that arm
        out sideways (``roll_free_*``, soft gains) and lands again. An arm still above the post-condition's
        shoulder flexion that stops coming down (less than ``roll_sweep_progress_deg`` in
        ``roll_sweep_stall_s``), or while the waist has been twisted past ``roll_sweep_twist_deg`` for
        ``roll_sweep_twist_s`` (the arm
        dragged along the floor turns the chest), is swept out sideways along the floor ("sweep": abducted to
        ``roll_sweep_abd_deg``), brought down there ("sweep_down") and the body lands again. At rest with a hip
        adducted past ``straight_hip_abd_deg`` (a leg across), "spread" abducts that leg to
        ``roll_spread_abd_deg`` and the body lands again. The reference body's arm comes down the direct way and
        its legs rest apart, so its runs never enter these phases.

    Pre-conditions
        ``C_e``: lying supine or on a side (``orientation`` "supine" or "side" and ``lying``; from a side it
        starts at "over", with ``roll_over_deg`` or its mirror image for the side that is down). ``C_b``:
        lying still:
        |COM velocity| < ``roll_still_com_speed_m_s`` and mean |qd| < ``roll_still_joint_speed_rad_s`` (no movement
        of the COM, as in the paper; after a fall ``default`` relaxes the body first, Fig. 3).

    Post-conditions
        ``C_e``: lying prone. ``R(q)``: extended and fairly straight: hips within
        ``straight_hip_flex_deg`` / ``straight_hip_abd_deg`` (no crossed legs), knees below
        ``straight_knee_max_deg``, arms along the trunk (``straight_shoulder_*``), waist untwisted;
        at rest (``Sensors.at_rest``).

    Expected performance (failure test)
        Fails when the body gets up off the ground (pelvis above ``roll_fail_pelvis_m``: something pushed it), when a phase
        outlasts its safeguard (``roll_prep_max_s``, ``roll_over_max_s``: the roll stalled, e.g. pinned
        by a push; ``roll_free_max_s``, ``roll_sweep_max_s``, ``roll_spread_max_s``), or when it rolls back to supine after having reached its side on its
        last attempt (``roll_attempts``: a roll that falls back relaxes until still, then starts again from the coil); and when
        ``time_budget_s`` passes.

    Parameters
        ``RolloverParams``: keyframes ``roll_prep_deg``, ``roll_over_deg``, ``roll_land_deg`` (CMA-ES), thresholds
        ``roll_side_cos``, ``roll_prone_cos``, ``roll_still_*``, arm release ``roll_free_*``, gains
        ``roll_gains``, ``soft_gains``.

    Source
        Paper section 6.1.5, Fig. 1 (frame 4), Fig. 3 (default -> rollover -> prone-to-standing).
    """

    __doc__ = __doc__
    name = "rollover"
    weight = 12
    time_budget_s = 8.0
    eval_horizon_s = 8.0

    params_cls = RolloverParams
    pre, post = rollover_conditions(RolloverParams())  # the defaults'; an instance rebuilds them from its params

    @classmethod
    def nominal_start(cls, kind: str) -> StartSpec:
        return StartSpec(supine_config(kind, pose_deg=cls.default_params().supine_lying_deg), goal=Goal("rollover"))

    def __init__(self, info, params=None):
        super().__init__(info, params)
        p = self.params
        if p != RolloverParams():  # the class-level conditions are those of the defaults
            self.adopt_conditions(Rollover, rollover_conditions(p))
        self.kp, self.kv = gain_vectors(info, p.roll_gains)
        self.kp_soft, self.kv_soft = gain_vectors(info, p.soft_gains)
        self.q_coil = deg_vec(info, p.roll_coil_deg)
        self.i_coil = np.array([self.idx[k if k in self.idx else k + "_l"] for k in p.roll_coil_deg
                                if (k in self.idx or k + "_l" in self.idx)])
        self.q_prep = deg_vec(info, p.roll_prep_deg)
        self.q_over_l = deg_vec(info, p.roll_over_deg)  # rolling with the left side down ...
        self.q_over_r = deg_vec(info, mirror(p.roll_over_deg))  # ... and its mirror image (right side down)
        self.q_over = self.q_over_l
        self.q_land = deg_vec(info, p.roll_land_deg)
        self.q_reset = deg_vec(info, p.supine_lying_deg)
        self.q_free = self.q_land.copy()
        self.free_arms: list[str] = []
        self.kp_free, self.kv_free = gain_vectors(info, p.roll_free_gains)
        self.free_below = math.radians(p.straight_shoulder_abd_min_deg)
        self.q_sweep = self.q_land.copy()
        self.kp_sweep, self.kv_sweep = gain_vectors(info, p.roll_sweep_gains)
        self.sweep_arms: list[str] = []
        self.flex_above = math.radians(p.straight_shoulder_flex_deg[1])
        self.arm_ref: dict[str, tuple[float, float]] = {}  # arm -> (shoulder flexion, time) of its last progress
        self.twist_max = math.radians(p.roll_sweep_twist_deg)
        self.twist_since: float | None = None  # since when the waist has been twisted past roll_sweep_twist_deg
        self.q_spread = self.q_land.copy()
        self.spread_legs: list[str] = []
        self.adducted_below = math.radians(p.straight_hip_abd_deg[0])
        self.max_reached_side = False
        self.attempts = 1
        rolled_back = Condition("not_rolled_back_to_supine", "C_e",
                                lambda s, g: not (self.max_reached_side and s.orientation == "supine"
                                                  and self.attempts >= p.roll_attempts))
        stalled = Condition("phase_within_safeguard", "R(q)", lambda s, g: not self._stalled(s))
        feet_up = Condition(f"pelvis_below_{p.roll_fail_pelvis_m:g}m", "C_e",
                            lambda s, g: s.pelvis_height < p.roll_fail_pelvis_m)
        self.perf = feet_up & rolled_back & stalled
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
        p = self.params
        t = s.t - self.t_phase
        return ((self.phase == "prep" and t > p.roll_prep_max_s) or (self.phase == "over" and t > p.roll_over_max_s)
                or (self.phase == "free" and t > p.roll_free_max_s) or (self.phase == "reset" and t > p.roll_reset_max_s)
                or (self.phase in ("sweep", "sweep_down") and t > p.roll_sweep_max_s)
                or (self.phase == "spread" and t > p.roll_spread_max_s))

    def _stalled_arms(self, s) -> list[str]:
        """The arms still above the post-condition's shoulder flexion that have come down less than
        ``roll_sweep_progress_deg`` in the last ``roll_sweep_stall_s`` (progress is tracked per arm)."""
        p = self.params
        out = []
        if abs(float(s.q[self.idx["waist_rotation"]])) > self.twist_max:
            if self.twist_since is None or self.twist_since < self.t_phase:
                self.twist_since = s.t
        else:
            self.twist_since = None
        twisted = self.twist_since is not None and s.t - self.twist_since > p.roll_sweep_twist_s
        for x in "lr":
            f = float(s.q[self.idx[f"shoulder_flexion_{x}"]])
            ref = self.arm_ref.get(x)
            if twisted and f > self.flex_above:
                out.append(x)
            elif ref is None or f < ref[0] - math.radians(p.roll_sweep_progress_deg) or ref[1] < self.t_phase:
                self.arm_ref[x] = (f, s.t)
            elif f > self.flex_above and s.t - ref[1] > p.roll_sweep_stall_s:
                out.append(x)
        return out

    def step(self, s) -> Command:
        p = self.params
        fz = float(s.trunk_fwd[2])
        if self.phase == "coil":
            err = float(np.mean(np.abs(s.q[self.i_coil] - self.q_coil[self.i_coil])))
            if err < p.roll_coil_tol_rad or self.phase_time(s) > p.roll_coil_max_s:
                self._go("prep", s)
            else:
                return Command("pd", self.q_coil, self.kp, self.kv)
        if self.max_reached_side and s.orientation == "supine" and self.attempts < p.roll_attempts:
            # reached the side but fell back onto the back: coil and heave again (a second attempt)
            self.attempts += 1
            self.max_reached_side = False
            self._go("reset", s)
        if self.phase == "reset":  # relax onto the back until still, then coil again as from the start
            if s.at_rest and s.com_speed < p.roll_still_com_speed_m_s:
                self._go("coil", s)
            else:
                return Command("pd", self.q_reset, self.kp_soft, self.kv_soft)
        if self.phase == "prep" and fz < p.roll_side_cos:
            self._go("over", s)
            self.max_reached_side = True
        if self.phase == "over" and fz < p.roll_prone_cos:
            self._go("land", s)
        if self.phase == "prep":
            return Command("pd", self.q_prep, self.kp, self.kv)
        if self.phase == "over":
            return Command("pd", self.q_over, self.kp, self.kv)
        if self.phase == "land" and self.phase_time(s) > p.roll_land_medium_s and s.at_rest:
            pinned = [x for x in "lr" if s.q[self.idx[f"shoulder_abduction_{x}"]] < self.free_below]
            if pinned:  # came to rest on an arm: draw it out sideways ("free"), then land again
                self._go("free", s)
                self.free_arms = pinned
                self.q_free[:] = self.q_land
                for x in pinned:
                    self.q_free[self.idx[f"shoulder_abduction_{x}"]] = math.radians(p.roll_free_abd_deg)
                    self.q_free[self.idx[f"shoulder_flexion_{x}"]] = math.radians(p.roll_free_flex_deg)
            else:
                crossed = [x for x in "lr" if s.q[self.idx[f"hip_abduction_{x}"]] < self.adducted_below]
                if crossed:  # came to rest with a leg across: spread it, then land again
                    self._go("spread", s)
                    self.spread_legs = crossed
                    self.q_spread[:] = self.q_land
                    for x in crossed:
                        self.q_spread[self.idx[f"hip_abduction_{x}"]] = math.radians(p.roll_spread_abd_deg)
        if self.phase == "spread":
            done = self.adducted_below + math.radians(p.roll_spread_done_deg)
            if all(s.q[self.idx[f"hip_abduction_{x}"]] > done for x in self.spread_legs):
                self._go("land", s)
            else:
                return Command("pd", self.q_spread, self.kp_sweep, self.kv_sweep)
        if self.phase == "land" and self.phase_time(s) > p.roll_land_medium_s:
            stalled = self._stalled_arms(s)
            if stalled:  # an arm stuck overhead: sweep it out sideways along the floor, then down
                self._go("sweep", s)
                self.sweep_arms = stalled
                self.q_sweep[:] = self.q_land
                for x in stalled:
                    self.q_sweep[self.idx[f"shoulder_abduction_{x}"]] = math.radians(p.roll_sweep_abd_deg)
                    self.q_sweep[self.idx[f"shoulder_flexion_{x}"]] = s.q[self.idx[f"shoulder_flexion_{x}"]]
        if self.phase == "sweep":
            out = math.radians(p.roll_sweep_abd_deg - p.roll_sweep_out_tol_deg)
            if all(s.q[self.idx[f"shoulder_abduction_{x}"]] > out for x in self.sweep_arms):
                self._go("sweep_down", s)
                for x in self.sweep_arms:
                    i = self.idx[f"shoulder_flexion_{x}"]
                    self.q_sweep[i] = self.q_land[i]
            else:
                return Command("pd", self.q_sweep, self.kp_sweep, self.kv_sweep)
        if self.phase == "sweep_down":
            if all(s.q[self.idx[f"shoulder_flexion_{x}"]] < self.flex_above for x in self.sweep_arms):
                self._go("land", s)
            else:
                return Command("pd", self.q_sweep, self.kp_sweep, self.kv_sweep)
        if self.phase == "free":
            if all(s.q[self.idx[f"shoulder_abduction_{x}"]] > math.radians(p.roll_free_done_deg)
                   for x in self.free_arms):
                self._go("land", s)
            else:
                return Command("pd", self.q_free, self.kp_free, self.kv_free)
        if self.phase_time(s) < p.roll_land_medium_s:
            return Command("pd", self.q_land, self.kp, self.kv)
        return Command("pd", self.q_land, self.kp_soft, self.kv_soft)
