"""``tackle`` on the 3D skeleton (paper 6.2.2, Fig. 11): a diving tackle into another character.

From standing, the takeoff is ``plunge-and-roll``'s (lean, crouch, push: ``stunts3d``), at a flat takeoff
angle; from a walk it is a lunge step and a drive off the lead foot (``STRIDE_*``, ``DRIVE_*``); then the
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
# --- the moving takeoff (from a walk or run): one long lunge step, then the drive off the front foot ----------
# Keyframes by leg role: "lead" is the leg that steps (the swing leg when the command comes), "trail" the
# stance leg that pushes the lunge step; in the drive the lead knee stays bent and the trail leg extends hard.
STRIDE_DEG = {"waist_flexion": 25.0, "shoulder_flexion": 80.0, "shoulder_abduction": 20.0, "elbow_flexion": 20.0,
              "neck_flexion": -10.0}
STRIDE_LEG_DEG = {"lead": {"hip_flexion": 55.0, "knee_flexion": 25.0, "ankle_dorsiflexion": 5.0},
                  "trail": {"hip_flexion": -15.0, "knee_flexion": 5.0, "ankle_dorsiflexion": -25.0}}
DRIVE_DEG = {"waist_flexion": 30.0, "shoulder_flexion": 85.0, "shoulder_abduction": 25.0, "elbow_flexion": 20.0,
             "neck_flexion": -10.0}
DRIVE_LEG_DEG = {"lead": {"hip_flexion": 40.0, "knee_flexion": 30.0, "ankle_dorsiflexion": 0.0},
                 "trail": {"hip_flexion": -20.0, "knee_flexion": 0.0, "ankle_dorsiflexion": -40.0}}
STRIDE_MIN_S = 0.15  # a lead-foot contact counts as the lunge step's landing only after this long
STRIDE_MAX_S = 0.8  # safeguards (s)
DRIVE_MAX_S = 0.8
DRIVE_LEAN_DEG = 5.0  # drive -> reach once the COM leans this far ahead of the lead toes (deg from vertical) ...
DRIVE_MIN_S = 0.1  # ... or both feet are off the ground after this long (a bounce at the landing is no takeoff)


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
        ``TAKEOFF_DEG_DEFAULT``) from standing: ``plunge-and-roll``'s lean, crouch and push. From a walk or
        run (the moving takeoff): "stride" (one long lunge step: the airborne foot, or the rear one if both
        are down, is the lead leg and swings far forward, the trailing stance leg extends and pushes, the trunk
        pitches forward and the arms reach: ``STRIDE_DEG``/``STRIDE_LEG_DEG``) until the lead foot lands
        (after ``STRIDE_MIN_S``); "drive" (a lunge: lead knee bent, the trailing leg extends hard at hip,
        knee and ankle, trunk pitched further: ``DRIVE_DEG``/``DRIVE_LEG_DEG``) until the feet leave the
        ground (after ``DRIVE_MIN_S``) or the COM leans ``DRIVE_LEAN_DEG`` ahead of the lead toes; a strike
        during the stride or the drive goes straight to "wrap". Then "reach"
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
        moving takeoff ``STRIDE_*``, ``DRIVE_*`` (hand-set, role-based: lead/trail leg),
        ``BRACE_DEG``, gains ``WRAP_GAINS``, ``BRACE_GAINS``, safeguards; the takeoff's parameters are
        ``stunts3d``'s.

    Measured
        ``stuntman evaluate tackle --character skeleton3d --trials 20`` (standing start, target 1.5 m ahead
        side on): 19/20 (unchanged by the moving takeoff). ``tackle`` scenario (walk, then tackle from the
        walk; seeds 0-9): struck 10/10 (8 at the end of the lunge step, 2 early in the drive), the target back
        in balance 10/10. The drive is weak: it slows the body (the strike from 2.6 m comes at ~0.8 m/s).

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
             & C.posture_near("stand", P.BalanceParams().posture_joints, P.BalanceParams().posture_tol_rad))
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
        for phase, upper, legs in (("stride", STRIDE_DEG, STRIDE_LEG_DEG), ("drive", DRIVE_DEG, DRIVE_LEG_DEG)):
            for lead, trail in (("l", "r"), ("r", "l")):
                pose = dict(upper)
                for role, side in (("lead", lead), ("trail", trail)):
                    pose.update({f"{j}_{side}": v for j, v in legs[role].items()})
                self.q[f"{phase}_{lead}"] = info.pose_vector(pose)
        self.lead = "l"
        self.struck = False
        self.missed = False
        stalled = Condition("phase_within_safeguard", "R(q)", lambda s, g: not self._stalled(s))
        hit = Condition("no_miss(floor before any strike)", "C_e", lambda s, g: not self.missed)
        self.perf = stalled & hit
        struck = Condition(f"struck_above_{STRIKE_MIN_Z_M}m", "C_e", lambda s, g: self.struck)
        down = Condition("on_the_ground", "C_e", lambda s, g: s.lying or (not s.standing and s.pelvis_height < 0.4))
        self.post = struck & down & C.com_speed_below(REST_COM_SPEED)

    def _stalled(self, s) -> bool:
        limits = {"reach": REACH_MAX_S, "wrap": WRAP_MAX_S, "brace": SETTLE_MAX_S, "stride": STRIDE_MAX_S,
                  "drive": DRIVE_MAX_S}
        if self.phase in limits:
            return s.t - self.t_phase > limits[self.phase]
        return super()._stalled(s)

    def on_activate(self, s) -> None:
        super().on_activate(s)
        self.struck = self.missed = False
        if _moving_forward(s, None):  # already on the move: one long lunge step with the swing leg
            fc = s.foot_contact
            if fc["l"] != fc["r"]:
                self.lead = "r" if fc["l"] else "l"  # the airborne foot steps
            else:  # both down: the rear foot steps
                c, sn = math.cos(s.heading), math.sin(s.heading)
                ahead = {k: float(s.ankle_pos[k][0] * c + s.ankle_pos[k][1] * sn) for k in ("l", "r")}
                self.lead = "l" if ahead["l"] < ahead["r"] else "r"
            self._go("stride", s)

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

    def _lead_lean_deg(self, s) -> float:
        """Lean of the COM ahead of the lead foot's toes (deg from vertical, + forward)."""
        c, sn = math.cos(s.heading), math.sin(s.heading)
        a = s.ankle_pos[self.lead]
        fwd = float(s.com[0] * c + s.com[1] * sn) - (float(a[0] * c + a[1] * sn) + s.info.foot_toe_x)
        return math.degrees(math.atan2(fwd, max(1e-3, float(s.com[2]))))

    def step(self, s) -> Command:
        if self.phase in ("stride", "drive"):  # the moving takeoff; a strike may come before the feet leave
            high, low = self._contacts(s)
            if high:
                self.struck = True
                self._go("wrap", s)
            elif low:
                self.missed = True
                self._go("brace", s)
            elif (self.phase == "stride" and s.t - self.t_phase > STRIDE_MIN_S and s.foot_contact[self.lead]):
                self._go("drive", s)
            elif self.phase == "drive" and (self._lead_lean_deg(s) > DRIVE_LEAN_DEG
                                            or (s.t - self.t_phase > DRIVE_MIN_S
                                                and not (s.foot_contact["l"] or s.foot_contact["r"]))):
                self._go("reach", s)
            if self.phase in ("stride", "drive"):
                return Command("pd", self.q[f"{self.phase}_{self.lead}"], self.kp, self.kv)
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
