"""``kneel`` on the 3D skeleton: from lying face down to upright kneeling, with little work for the arms
(issue 14 item 4, a route up via kneeling; the planar ``kneel`` of ``terminator2d`` is in ``kneeling.py``).

Why: ``prone-to-standing``'s squat route needs the arms to carry the body over the feet (the "tuck" and
"back" phases on hands and tucked toes); a female body (upper-body strength ``characters.body``
``SEX_STRENGTH_FACTOR`` 0.61 of a male's of the same size) stalls there with the elbows bent ~140 deg and the
tuck ends on the forearms. Kneeling needs the arms only to steady the chest while the hips go back: the
legs carry the body.

Route (a closed-loop state machine, ``control.phases``; every exit is a sensed state, time is a safeguard):
``prone-to-all-fours`` itself (its own params file, run as a child: "fours") -> "sit": hips and knees fold
(knees 140 deg, the model's limit), feet pointed, arms straight forward: the pelvis goes back behind the knees
and the chest comes down onto straight arms -> once both knees are down and the centre of mass (COM) is over
the support of the knees and feet (``common.contact_hull_margin``), "lift": the trunk rises to upright at
knees 140 deg (the COM moves further back over the shins), then the pelvis rises (knees toward
``tall_deg``), the progress of that second half advancing only while the capture point (COM + v / omega,
omega = sqrt(g / COM height), the kneeling body's pendulum) stays inside that support -> "hold": upright
kneeling, toes tucked, held (a sustaining controller, like ``prone-to-all-fours``).

What the model allows, measured while writing this (female 1.65 m / 60 kg, seed 0; ``tools/probes/kneel3d_probe.py``):
with the ankle's plantarflexion range (-45 deg) a shin never lies flat: the foot props the ankle up, so the
shins slope and a knee angle of ~130 deg (not 90) puts the thigh upright; with the knees at 105 deg the
thighs lean forward of the knees and the body tips onto them. The next stage of a kneeling route, the
half-kneel (one foot forward), is not built: the swing foot's toes stay 0.40-0.47 m below the hip whatever
the swing thigh's angle (knee flexion limit 140 deg, plantarflexion -45 deg), and kneeling holds the hip at
most ~0.44 m up, so the toes drag on the floor and, tried with a lateral weight shift over the stance knee
(which works: a servo of both hips' abduction on the COM's lateral offset from the stance knee, ~1.4 s), the
drag either launched the body off the stance knee (toes tucked: the stance knee lifts about its toes as the
stance knee extends) or tipped it forward (feet pointed). Nor does a kneel rock back onto the feet: sitting
back on the heels with the toes tucked (knees 140 deg) leaves the COM ~0.35 m ahead of the toes' contacts
(the ankle's 20 deg dorsiflexion stop keeps the foot at a wide angle to the shin), so the body has to go
forward onto the hands to lift the knees and ends in the same forearms-and-feet pike in which
``prone-to-standing``'s tuck fails on the same bodies (tried: a rock through heels-sit to a crouch keyframe,
female 1.65 m / 60 kg). So ``kneel`` is a terminal, held posture for now: no controller rises from it, and
it is in no scenario pool (only ``play-3d``'s pool of every controller has it, below the other get-ups).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from stuntman.control import body_scale
from stuntman.control.conditions import Condition
from stuntman.control.controller import Command, GainRow, Goal, StartSpec, gain_vectors
from stuntman.control.params import FrozenMap, Params
from stuntman.controllers.getup.common import (CHARACTERS, KeyframeFSM, any_body_touches, contact_hull_margin,
                                               deg_vec, two_stage_path)
from stuntman.controllers.getup.prone_to_standing import ProneToAllFours
from stuntman.sim.constants import CONTROL_DT_S, GRAVITY

KNEEL_SUPPORT = ("shank_l", "shank_r", "foot_l", "foot_r")  # the bodies a kneeling body stands on
NOT_ON = ("pelvis", "torso", "head", "thigh_l", "thigh_r", "hand_l", "hand_r", "forearm_l", "forearm_r",
          "upper_arm_l", "upper_arm_r")  # none of these touches a body kneeling upright

# body_scale dimension of each length, speed, time and rate field (identity on the reference body)
BODY_DIMS = {"sit_margin_m": "leg", "lift_margin_m": "leg", "hold_margin_m": "leg", "hold_loss_m": "leg",
             "hold_loss_s": "time", "still_speed_m_s": "speed",
             "move_rate_rad_s": "rate", "lift_rate_per_s": "rate", "sit_push_rate_rad_s": "rate", "unfold_rate_per_s": "rate",
             "sit_min_s": "time", "sit_max_s": "time", "lift_max_s": "time"}


@dataclasses.dataclass(frozen=True)
class Kneel3DParams(Params):
    """Tunables of the 3D ``kneel`` (poses in degrees, joints not listed are 0; gains per N m of strength).
    Lengths, speeds, times and rates are for the reference body and are rescaled to a body's leg length and
    pendulum (``BODY_DIMS``, ``control.body_scale``). Defaults: the values it was written and tested with
    (hand-set on a 1.65 m / 60 kg female body, seed 0, and checked on the default male body)."""

    # "sit": knees folded to their limit, hips flexed, trunk straight, feet pointed, arms straight forward
    sit_deg: FrozenMap = FrozenMap({
        "shoulder_flexion": 80.0, "shoulder_abduction": 5.0, "elbow_flexion": 0.0, "wrist_flexion": -30.0,
        "hip_flexion": 90.0, "knee_flexion": 140.0, "ankle_dorsiflexion": -45.0, "neck_flexion": -20.0})
    # "lift", first half: the trunk upright at the same knee angle (the COM goes back over the shins)
    upsit_deg: FrozenMap = FrozenMap({
        "shoulder_flexion": 60.0, "elbow_flexion": 30.0, "hip_flexion": 30.0, "knee_flexion": 140.0,
        "ankle_dorsiflexion": -45.0})
    # upright kneeling (second half and "hold"): thighs about upright over the sloping shins, toes tucked
    tall_deg: FrozenMap = FrozenMap({
        "shoulder_flexion": 20.0, "elbow_flexion": 20.0, "hip_flexion": 20.0, "knee_flexion": 130.0,
        "ankle_dorsiflexion": 20.0})
    gains: tuple[GainRow, ...] = (GainRow("*", 4.0, 0.15),)
    move_rate_rad_s: float = 1.5  # "sit": the targets move toward sit_deg at most this fast
    sit_min_s: float = 0.3  # sit -> lift: at least this long in "sit", both knees down ...
    sit_margin_m: float = 0.0  # ... the COM at least this far inside the hull of the knees' and feet's contacts ...
    still_speed_m_s: float = 0.1  # ... and slower than this (also the post-condition's stillness)
    sit_push_rate_rad_s: float = 0.3  # while the knees are down (after sit_min_s) and the COM is not yet over them,
    sit_push_max_deg: float = 40.0  # the shoulders extend (less flexion) at this rate, at most this far: the arms push back
    lift_rate_per_s: float = 0.6  # lift: path progress per s, first half (the trunk rises: always safe) ...
    unfold_rate_per_s: float = 0.6  # ... second half (the pelvis rises over the knees) ...
    lift_margin_m: float = 0.0  # ... which advances only while the capture point is this far inside that hull
    hold_margin_m: float = 0.02  # post-condition: the COM this far inside the hull of the knees and feet ...
    hold_tilt_max_deg: float = 25.0  # ... the trunk within this of vertical
    hold_fail_tilt_deg: float = 40.0  # failure test while holding: the trunk tilted beyond this, or the COM more
    hold_loss_m: float = 0.05  # than this outside the knees' and feet's support ...
    hold_loss_s: float = 0.2  # ... for this long
    sit_max_s: float = 4.0  # safeguards (s)
    lift_max_s: float = 5.0

    def for_body(self, info) -> "Kneel3DParams":
        """These params in the body's units (``BODY_DIMS``; unchanged on the reference body)."""
        return body_scale.scaled(self, info, BODY_DIMS)


def _kneeling_upright(s, p: Kneel3DParams) -> bool:
    """Both knees down, nothing but shins and feet touching, trunk near vertical, COM over the knees and feet."""
    return (any_body_touches(s, ("shank_l",)) and any_body_touches(s, ("shank_r",))
            and not any_body_touches(s, NOT_ON) and s.trunk_tilt < math.radians(p.hold_tilt_max_deg)
            and contact_hull_margin(s, KNEEL_SUPPORT, s.com) > p.hold_margin_m)


def kneeling(p: Kneel3DParams) -> Condition:
    """Kneeling upright and still (the post-condition of the 3D ``kneel``)."""
    return (Condition(f"kneeling_upright(knees down, only shins+feet touch, tilt<{p.hold_tilt_max_deg:g}deg, "
                      f"com_in(knees+feet, margin>{p.hold_margin_m:g}m))", "C_e",
                      lambda s, g: _kneeling_upright(s, p))
            & Condition(f"|com_vel|<{p.still_speed_m_s:g}m/s", "C_b", lambda s, g: s.com_speed < p.still_speed_m_s))


class Kneel3D(KeyframeFSM):
    """``kneel`` (skeleton3d): from lying face down to upright kneeling, held.

    Description
        See the module docstring: "fours" (``prone-to-all-fours`` as a child, its own params) -> "sit"
        (knees folded, hips back behind the knees, chest on straight arms) -> "lift" (the trunk rises, then the
        pelvis, gated on the capture point over the knees' and feet's support) -> "hold" (upright kneeling).
        A sustaining controller (paper 3.5): it holds the kneel until a controller that can do better wins.

    Pre-conditions
        Those of ``prone-to-all-fours`` (and ``prone-to-standing``): lying prone, not lying on an arm, |COM
        velocity| below its ``pre_com_speed_max_m_s``.

    Post-conditions
        Kneeling upright and still (``kneeling``): both shins touch, nothing but shins and feet touches (no
        hand, arm, thigh, trunk or head), the trunk within ``hold_tilt_max_deg`` of vertical, the COM at least
        ``hold_margin_m`` inside the hull of the shins' and feet's contacts, |COM velocity| below
        ``still_speed_m_s``.

    Expected performance (failure test)
        In "fours": ``prone-to-all-fours``' own failure test. After it: a phase outlasts its safeguard
        (``sit_max_s``, ``lift_max_s``); the pelvis, torso or head touches, or a thigh does (tipped forward
        over the knees); while holding: a hand, an arm or the trunk touches, the trunk tilts beyond
        ``hold_fail_tilt_deg``, or the COM stays more than ``hold_loss_m`` outside the shins' and feet's support
        for ``hold_loss_s`` (contacts flicker as the toes tuck under).

    Parameters
        ``Kneel3DParams`` (params name ``kneel-3d``): keyframes ``sit_deg``, ``upsit_deg``, ``tall_deg``; gates
        ``sit_*``, ``lift_*``; post-condition ``hold_*``; safeguards.

    Source
        Paper Table 1 (LyingOnBellyToKneel, for the planar character) and section 6.1; issue 14 item 4.
    """

    __doc__ = __doc__
    name = "kneel"
    params_name = "kneel-3d"  # kneeling.Kneel (terminator2d) is also "kneel", with other params
    characters = CHARACTERS
    weight = 9  # below prone-to-all-fours (10) and prone-to-standing (12): where they apply they are chosen
    sustaining = True
    time_budget_s = math.inf  # the phase safeguards bound the motion; the hold has no end
    eval_horizon_s = 10.0
    params_cls = Kneel3DParams
    pre = ProneToAllFours.pre
    post = kneeling(Kneel3DParams())

    @classmethod
    def nominal_start(cls, kind: str) -> StartSpec:
        return StartSpec(ProneToAllFours.nominal_start(kind).character, goal=Goal("kneel"))

    def __init__(self, info, params=None):
        super().__init__(info, params)
        prm = self.params = self.params.for_body(info)
        self.fours = ProneToAllFours(info)
        self.pre = self.fours.pre
        if prm != Kneel3DParams():
            self.post = kneeling(prm)
        self.kp, self.kv = gain_vectors(info, prm.gains)
        self.q_sit = deg_vec(info, prm.sit_deg)
        self.q_upsit = deg_vec(info, prm.upsit_deg)
        self.q_tall = deg_vec(info, prm.tall_deg)
        self.cur = np.zeros(info.nu)
        self.q_from = np.zeros(info.nu)
        self.p = 0.0
        self.n_out = 0  # "hold": ticks in a row with the COM outside the knees' and feet's support
        self.d_push = 0.0  # "sit": shoulder flexion added while the COM is still ahead of the knees (rad)
        self.i_shoulder = [self.idx["shoulder_flexion_l"], self.idx["shoulder_flexion_r"]]
        self.phase_limits_s = {"sit": prm.sit_max_s, "lift": prm.lift_max_s}
        self.perf = Condition("kneel_route_holds", "C_e", lambda s, g: not self.failure(s))

    # --- failure test --------------------------------------------------------------------------------
    def failure(self, s) -> str:
        """Why the route has failed now ("" while it has not)."""
        if self.phase == "fours":
            return "" if self.fours.perf.holds(s, None) else "prone-to-all-fours: " + ", ".join(
                self.fours.perf.failed(s, None))
        if self.phase_overran(s):
            return f"{self.phase} outlasted {self.phase_limit():g}s"
        if any_body_touches(s, ("pelvis", "torso", "head", "thigh_l", "thigh_r")):
            return f"{self.phase}: pelvis, torso, head or a thigh on the floor"
        prm = self.params
        if self.phase == "hold":
            if any_body_touches(s, NOT_ON) or s.trunk_tilt > math.radians(prm.hold_fail_tilt_deg):
                return "kneel lost (a hand, an arm or the trunk down, or the trunk tilted)"
            if self.n_out * CONTROL_DT_S >= prm.hold_loss_s:
                return f"kneel lost (COM outside the knees and feet for {prm.hold_loss_s:g}s)"
        return ""

    def why_failed(self, s, t: float) -> str:
        return "expected performance failed: " + (self.failure(s) or "unspecified")

    # --- geometry --------------------------------------------------------------------------------------
    @staticmethod
    def capture_point(s) -> tuple[float, float]:
        """COM + v / omega (horizontal), omega = sqrt(g / COM height): the pendulum of a body on its knees."""
        w = math.sqrt(GRAVITY / max(0.05, float(s.com[2])))
        return float(s.com[0]) + float(s.com_vel[0]) / w, float(s.com[1]) + float(s.com_vel[1]) / w

    # --- control ---------------------------------------------------------------------------------------
    def on_activate(self, s) -> None:
        self.fours.on_activate(s)
        self._go("fours", s)
        self.cur[:] = s.q
        self.p = 0.0
        self.n_out = 0
        self.d_push = 0.0

    def _toward(self, q_key) -> Command:
        step = self.params.move_rate_rad_s * CONTROL_DT_S
        self.cur += np.clip(q_key - self.cur, -step, step)
        return Command("pd", self.cur, self.kp, self.kv)

    def step(self, s) -> Command:
        prm = self.params
        if self.phase == "fours":
            if not self.fours.postconditions(s):
                return self.fours.step(s)
            self.cur[:] = self.fours.cur
            self._go("sit", s)

        if self.phase == "sit":
            knees = any_body_touches(s, ("shank_l",)) and any_body_touches(s, ("shank_r",))
            if (knees and self.phase_time(s) > prm.sit_min_s and s.com_speed < prm.still_speed_m_s
                    and contact_hull_margin(s, KNEEL_SUPPORT, s.com) > prm.sit_margin_m):
                self._go("lift", s)
                self.cur[self.i_shoulder] -= self.d_push
                self.q_from[:] = self.cur
                self.p = 0.0
            else:
                cmd = self._toward(self.q_sit)
                if knees and self.phase_time(s) > prm.sit_min_s:  # the COM still ahead of the knees: the arms push
                    # the chest back (less shoulder flexion on planted hands: measured; more moves the COM forward)
                    lim = math.radians(prm.sit_push_max_deg)
                    self.d_push = min(lim, self.d_push + prm.sit_push_rate_rad_s * CONTROL_DT_S)
                t = cmd.target.copy()
                t[self.i_shoulder] -= self.d_push
                return Command("pd", t, self.kp, self.kv)
        if self.phase == "lift":
            if self.p < 0.5:  # the trunk rises: the COM moves back over the shins
                self.p = min(0.5, self.p + prm.lift_rate_per_s * CONTROL_DT_S)
            elif contact_hull_margin(s, KNEEL_SUPPORT, self.capture_point(s)) > prm.lift_margin_m:
                self.p = min(1.0, self.p + prm.unfold_rate_per_s * CONTROL_DT_S)
            self.cur[:] = two_stage_path(self.q_from, self.q_upsit, self.q_tall, self.p)
            if self.p >= 1.0:
                self._go("hold", s)
        if self.phase == "hold":  # contacts flicker as the toes tuck: the COM must stay outside a while
            out = contact_hull_margin(s, KNEEL_SUPPORT, s.com) < -prm.hold_loss_m
            self.n_out = self.n_out + 1 if out else 0
        return Command("pd", self.cur, self.kp, self.kv)

