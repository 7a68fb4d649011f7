"""``tackle`` on the 3D skeleton (paper 6.2.2, Fig. 11): a diving tackle into another character.

The takeoff is ``plunge-and-roll``'s (lean, crouch, push: ``stunts3d``), at a flat takeoff angle; then the
arms reach forward at chest height, close around whatever they strike (another character, sensed as a
contact well above the floor) and the body falls with the struck one; the hands then brace the landing and
the body relaxes until at rest. Every phase change is a sensed event; time only bounds each phase.
"""

from __future__ import annotations

import math

from stuntman.control import conditions as C
from stuntman.control.conditions import Condition
from stuntman.control.controller import Command, GainRow, Goal, StartSpec, gain_vectors
from stuntman.controllers import stunts3d as P

STRIKE_BODIES = ("hand_l", "hand_r", "forearm_l", "forearm_r", "upper_arm_l", "upper_arm_r", "torso", "head")
STRIKE_MIN_Z_M = 0.45  # a contact this high above the floor during the flight is a strike (a body, not the floor)
FLOOR_Z_M = 0.15  # a contact below this is the floor
TAKEOFF_DEG_DEFAULT = 12.0  # flat: at the other character's waist and chest
NOMINAL_TARGET_DISTANCE_M = 1.5  # nominal start: the other character this far ahead (pelvis to pelvis) ...
NOMINAL_TARGET_YAW_DEG = 90.0  # ... facing across the tackler's path
REST_COM_SPEED = 0.1
# --- keyframes (deg) -------------------------------------------------------------------------------------
REACH_DEG = {"hip_flexion": 20.0, "knee_flexion": 20.0, "ankle_dorsiflexion": -30.0, "waist_flexion": 10.0,
             "shoulder_flexion": 85.0, "shoulder_abduction": 25.0, "elbow_flexion": 20.0, "neck_flexion": 10.0}
WRAP_DEG = {"hip_flexion": 30.0, "knee_flexion": 30.0, "ankle_dorsiflexion": -20.0, "waist_flexion": 20.0,
            "shoulder_flexion": 80.0, "shoulder_abduction": -10.0, "elbow_flexion": 90.0, "neck_flexion": 30.0}
BRACE_DEG = {"hip_flexion": 30.0, "knee_flexion": 40.0, "waist_flexion": 10.0, "shoulder_flexion": 90.0,
             "shoulder_abduction": 20.0, "elbow_flexion": 30.0, "wrist_flexion": -30.0, "neck_flexion": -20.0}
WRAP_GAINS = (GainRow("*", 4.0, 0.15), GainRow("elbow_flexion", 2.0, 0.1), GainRow("shoulder_flexion", 2.0, 0.1))
BRACE_GAINS = (GainRow("*", 1.0, 0.08), GainRow("elbow_flexion", 0.8, 0.08), GainRow("shoulder_flexion", 1.5, 0.1))
# --- safeguards (s) ----------------------------------------------------------------------------------------
REACH_MAX_S = 1.0  # airborne this long without striking anything: missed
WRAP_MAX_S = 2.0
SETTLE_MAX_S = 5.0


MOVING_SPEED_MPS = (0.4, 3.0)  # forward COM speed of a walking or running start
MOVING_MAX_TILT_DEG = 25.0


def _moving_forward(s, g) -> bool:
    """Upright, on at least one foot, nothing else touching, the COM moving forward (walking, running)."""
    v = float(s.com_vel[0]) * math.cos(s.heading) + float(s.com_vel[1]) * math.sin(s.heading)
    return (MOVING_SPEED_MPS[0] < v < MOVING_SPEED_MPS[1] and math.degrees(s.trunk_tilt) < MOVING_MAX_TILT_DEG
            and (s.foot_contact["l"] or s.foot_contact["r"]) and not s.non_foot_contact
            and s.pelvis_height > 0.85 * s.info.standing_pelvis_height_m)


class Tackle(P.PlungeAndRoll):
    """``tackle``: a diving tackle into another character (paper 6.2.2, Fig. 11; timing scripted).

    Description
        On the command ``tackle [ANGLE]`` (takeoff above the horizontal, deg, default
        ``TAKEOFF_DEG_DEFAULT``) from standing: ``plunge-and-roll``'s lean, crouch and push (from a walk or
        run the lean and crouch are skipped: the body already moves forward and drives off its stance foot); then "reach"
        (arms forward at chest height, ``REACH_DEG``) until an arm, the torso or the head strikes something
        at least ``STRIKE_MIN_Z_M`` above the floor (the other character: the floor is lower); "wrap" (the
        arms close, elbows bend, chin tucked, ``WRAP_DEG``) until the body reaches the floor; "brace" (soft
        arms ahead, ``BRACE_DEG``) until at rest. The struck character is another character with its own
        supervisor; nothing but the contact forces of the simulation passes between them.

    Pre-conditions
        ``C_b``/``R(q)``: as ``plunge-and-roll`` (standing still and balanced, hips/knees/waist near the stand
        pose), or walking/running forward: forward COM speed in ``MOVING_SPEED_MPS``, trunk within
        ``MOVING_MAX_TILT_DEG``, a foot down and nothing else touching, pelvis high. ``R(q_t)``: commanded.

    Post-conditions
        ``C_e``: struck something above the floor during the flight (sensed contact), now lying on the
        ground; ``C_b``: COM at rest (< ``REST_COM_SPEED``).

    Expected performance (failure test)
        Fails when the hands or the body reach the floor without a strike (missed: nobody was there), or
        when a phase outlasts its safeguard (``*_MAX_S``); and when ``time_budget_s`` passes.

    Parameters
        ``TAKEOFF_DEG_DEFAULT``, ``STRIKE_MIN_Z_M``, ``FLOOR_Z_M``, keyframes ``REACH_DEG``, ``WRAP_DEG``,
        ``BRACE_DEG``, gains ``WRAP_GAINS``, ``BRACE_GAINS``, safeguards; the takeoff's parameters are
        ``stunts3d``'s.

    Source
        Paper section 6.2.2 (Fig. 11: "one character tackling another ... the timing of the tackle is
        scripted").
    """

    name = "tackle"
    weight = 12
    time_budget_s = 10.0
    eval_horizon_s = 10.0
    takeoff_default_deg = TAKEOFF_DEG_DEFAULT
    pre = (((Condition("standing_still", "C_b", P._standing_still)
             & C.posture_near("stand", P.POSTURE_JOINTS, P.POSTURE_TOL_RAD))
            | Condition("walking_or_running_forward", "C_b", _moving_forward))
           & C.commanded("tackle"))

    @classmethod
    def nominal_start(cls, kind: str) -> StartSpec:
        """Standing, with another standing character ``NOMINAL_TARGET_DISTANCE_M`` ahead, side on (as the
        ``tackle`` scenario); ``stuntman evaluate`` runs that one with ``balance``."""
        from stuntman.sim.world import CharacterConfig

        return StartSpec(CharacterConfig(kind=kind, name="c0"), goal=Goal("tackle"),
                         others=[CharacterConfig(kind=kind, name="target", x=NOMINAL_TARGET_DISTANCE_M,
                                                 yaw_deg=NOMINAL_TARGET_YAW_DEG)])

    def __init__(self, info):
        super().__init__(info)
        self.q.update({k: info.pose_vector(dict(v)) for k, v in (("reach", REACH_DEG), ("wrap", WRAP_DEG),
                                                                  ("brace", BRACE_DEG))})
        self.kp_w, self.kv_w = gain_vectors(info, WRAP_GAINS)
        self.kp_b, self.kv_b = gain_vectors(info, BRACE_GAINS)
        self.struck = False
        self.missed = False
        stalled = Condition("phase_within_safeguard", "R(q)", lambda s, g: not self._stalled(s))
        hit = Condition("no_miss(floor before any strike)", "C_e", lambda s, g: not self.missed)
        self.perf = stalled & hit
        struck = Condition(f"struck_above_{STRIKE_MIN_Z_M}m", "C_e", lambda s, g: self.struck)
        down = Condition("on_the_ground", "C_e", lambda s, g: s.lying or (not s.standing and s.pelvis_height < 0.4))
        self.post = struck & down & C.com_speed_below(REST_COM_SPEED)

    def _stalled(self, s) -> bool:
        limits = {"reach": REACH_MAX_S, "wrap": WRAP_MAX_S, "brace": SETTLE_MAX_S}
        if self.phase in limits:
            return s.t - self.t_phase > limits[self.phase]
        return super()._stalled(s)

    def on_activate(self, s) -> None:
        super().on_activate(s)
        self.struck = self.missed = False
        if _moving_forward(s, None):  # already on the move: drive off the stance foot at once
            self._go("push", s)

    def _contacts(self, s):
        pts = s.contact_points
        high = low = False
        for b in STRIKE_BODIES:
            for p in pts.get(b, ()):
                if p[2] > STRIKE_MIN_Z_M:
                    high = True
                elif p[2] < FLOOR_Z_M:
                    low = True
        return high, low

    def step(self, s) -> Command:
        if self.phase in ("lean", "crouch", "push"):
            self._takeoff_transitions(s)
            if self.phase == "flight":
                return Command("pd", self.q["reach"], self.kp, self.kv)
            return self._takeoff_command(s)
        high, low = self._contacts(s)
        if self.phase == "flight":
            self._go("reach", s)
        if self.phase == "reach":
            if high:
                self.struck = True
                self._go("wrap", s)
            elif low:
                self.missed = True
                self._go("brace", s)
        if self.phase == "wrap" and (low or s.lying):
            self._go("brace", s)
        if self.phase == "reach":
            return Command("pd", self.q["reach"], self.kp, self.kv)
        if self.phase == "wrap":
            return Command("pd", self.q["wrap"], self.kp_w, self.kv_w)
        return Command("pd", self.q["brace"], self.kp_b, self.kv_b)
