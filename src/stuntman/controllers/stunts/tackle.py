"""``tackle`` on the 3D skeleton (paper 6.2.2, Fig. 11): a diving tackle into another character.

From standing, the takeoff is ``plunge-and-roll``'s (lean, crouch, push: ``plunge_and_roll.py``), at a flat takeoff
angle; from a walk it is a lunge step and a drive off the lead foot (``stride_*``, ``drive_*`` of ``TackleParams``); then the
arms reach forward at chest height, close around whatever they strike (another character, sensed as a
contact well above the floor) and the body falls with the struck one; the hands then brace the landing and
the body relaxes until at rest. Every phase change is a sensed event; time only bounds each phase.
"""

from __future__ import annotations

import dataclasses
import math

from stuntman.control import conditions as C
from stuntman.control.conditions import Condition
from stuntman.control.controller import Command, GainRow, Goal, StartSpec, gain_vectors
from stuntman.control.params import FrozenMap
from stuntman.controllers.stunts import plunge_and_roll as P

STRIKE_BODIES = ("hand_l", "hand_r", "forearm_l", "forearm_r", "upper_arm_l", "upper_arm_r", "torso", "head")


@dataclasses.dataclass(frozen=True)
class TackleParams(P.PlungeAndRollParams):
    """Tunables of ``tackle``: its own below, and the takeoff's (lean, crouch, push: ``PlungeAndRollParams``,
    whose defaults it shares except ``takeoff_deg_default``). Defaults: the values it was written and tested
    with (poses in degrees, gains per N m of strength)."""

    takeoff_deg_default: float = 12.0  # flat: at the other character's waist and chest
    strike_min_z_m: float = 0.45  # a contact this high above the floor during the flight is a strike (a body, not the floor)
    floor_z_m: float = 0.15  # a contact below this is the floor
    nominal_target_distance_m: float = 1.5  # nominal start: the other character this far ahead (pelvis to pelvis) ...
    nominal_target_yaw_deg: float = 90.0  # ... facing across the tackler's path
    down_pelvis_max_m: float = 0.4  # post: lying, or not standing with the pelvis below this
    # --- keyframes ---
    reach_deg: FrozenMap = FrozenMap({"hip_flexion": 20.0, "knee_flexion": 20.0, "ankle_dorsiflexion": -30.0,
                                      "waist_flexion": 10.0, "shoulder_flexion": 85.0, "shoulder_abduction": 25.0,
                                      "elbow_flexion": 20.0, "neck_flexion": 10.0})
    wrap_deg: FrozenMap = FrozenMap({"hip_flexion": 30.0, "knee_flexion": 30.0, "ankle_dorsiflexion": -20.0,
                                     "waist_flexion": 20.0, "shoulder_flexion": 80.0, "shoulder_abduction": -10.0,
                                     "elbow_flexion": 90.0, "neck_flexion": 30.0})
    brace_deg: FrozenMap = FrozenMap({"hip_flexion": 30.0, "knee_flexion": 40.0, "waist_flexion": 10.0,
                                      "shoulder_flexion": 90.0, "shoulder_abduction": 20.0, "elbow_flexion": 30.0,
                                      "wrist_flexion": -30.0, "neck_flexion": -20.0})
    wrap_gains: tuple[GainRow, ...] = (GainRow("*", 4.0, 0.15), GainRow("elbow_flexion", 2.0, 0.1),
                                       GainRow("shoulder_flexion", 2.0, 0.1))
    brace_gains: tuple[GainRow, ...] = (GainRow("*", 1.0, 0.08), GainRow("elbow_flexion", 0.8, 0.08),
                                        GainRow("shoulder_flexion", 1.5, 0.1))
    # --- safeguards (s) ---
    reach_max_s: float = 1.0  # airborne this long without striking anything: missed
    wrap_max_s: float = 2.0
    brace_max_s: float = 5.0
    # --- the moving start (pre-condition) ---
    moving_speed_m_s: tuple[float, float] = (0.4, 3.0)  # forward COM speed of a walking or running start
    moving_max_tilt_deg: float = 25.0
    moving_pelvis_frac: float = 0.85  # the pelvis above this share of its standing height
    # --- the moving takeoff (from a walk or run): one long lunge step, then the drive off the front foot ---
    # Keyframes by leg role: "lead" is the leg that steps (the swing leg when the command comes), "trail" the
    # stance leg that pushes the lunge step; in the drive the lead knee stays bent and the trail leg extends hard.
    stride_deg: FrozenMap = FrozenMap({"waist_flexion": 25.0, "shoulder_flexion": 80.0, "shoulder_abduction": 20.0,
                                       "elbow_flexion": 20.0, "neck_flexion": -10.0})
    stride_lead_deg: FrozenMap = FrozenMap({"hip_flexion": 55.0, "knee_flexion": 25.0, "ankle_dorsiflexion": 5.0})
    stride_trail_deg: FrozenMap = FrozenMap({"hip_flexion": -15.0, "knee_flexion": 5.0, "ankle_dorsiflexion": -25.0})
    drive_deg: FrozenMap = FrozenMap({"waist_flexion": 30.0, "shoulder_flexion": 85.0, "shoulder_abduction": 25.0,
                                      "elbow_flexion": 20.0, "neck_flexion": -10.0})
    drive_lead_deg: FrozenMap = FrozenMap({"hip_flexion": 40.0, "knee_flexion": 30.0, "ankle_dorsiflexion": 0.0})
    drive_trail_deg: FrozenMap = FrozenMap({"hip_flexion": -20.0, "knee_flexion": 0.0, "ankle_dorsiflexion": -40.0})
    stride_min_s: float = 0.15  # a lead-foot contact counts as the lunge step's landing only after this long
    stride_max_s: float = 0.8  # safeguards (s)
    drive_max_s: float = 0.8
    drive_lean_deg: float = 5.0  # drive -> reach once the COM leans this far ahead of the lead toes (deg from vertical) ...
    drive_min_s: float = 0.1  # ... or both feet are off the ground after this long (a bounce at the landing is no takeoff)


def _moving_forward(s, p: TackleParams) -> bool:
    """Upright, on at least one foot, nothing else touching, the COM moving forward (walking, running)."""
    v = float(s.com_vel[0]) * math.cos(s.heading) + float(s.com_vel[1]) * math.sin(s.heading)
    return (p.moving_speed_m_s[0] < v < p.moving_speed_m_s[1] and math.degrees(s.trunk_tilt) < p.moving_max_tilt_deg
            and (s.foot_contact["l"] or s.foot_contact["r"]) and not s.non_foot_contact
            and s.pelvis_height > p.moving_pelvis_frac * s.info.standing_pelvis_height_m)


def pre_condition(p: TackleParams) -> Condition:
    """``tackle``'s pre-condition for params ``p``: standing still (as ``plunge-and-roll``) or moving forward."""
    return (((P.standing_still(p) & C.posture_near("stand", p.posture_joints, p.posture_tol_rad))
             | Condition("walking_or_running_forward", "C_b", lambda s, g: _moving_forward(s, p)))
            & C.commanded("tackle"))


class Tackle(P.PlungeAndRoll):
    """``tackle``: a diving tackle into another character (paper 6.2.2, Fig. 11; timing scripted).

    Description
        On the command ``tackle [ANGLE]`` (takeoff above the horizontal, deg, default
        ``takeoff_deg_default``) from standing: ``plunge-and-roll``'s lean, crouch and push. From a walk or
        run (the moving takeoff): "stride" (one long lunge step: the airborne foot, or the rear one if both
        are down, is the lead leg and swings far forward, the trailing stance leg extends and pushes, the trunk
        pitches forward and the arms reach: ``stride_deg``/``stride_lead_deg``/``stride_trail_deg``) until the lead foot lands
        (after ``stride_min_s``); "drive" (a lunge: lead knee bent, the trailing leg extends hard at hip,
        knee and ankle, trunk pitched further: ``drive_deg``/``drive_lead_deg``/``drive_trail_deg``) until the feet leave the
        ground (after ``drive_min_s``) or the COM leans ``drive_lean_deg`` ahead of the lead toes; a strike
        during the stride or the drive goes straight to "wrap". Then "reach"
        (arms forward at chest height, ``reach_deg``) until an arm, the torso or the head strikes something
        at least ``strike_min_z_m`` above the floor (the other character: the floor is lower); "wrap" (the
        arms close, elbows bend, chin tucked, ``wrap_deg``) until the body reaches the floor; "brace" (soft
        arms ahead, ``brace_deg``) until at rest. The struck character is another character with its own
        supervisor; nothing but the contact forces of the simulation passes between them.

    Pre-conditions
        ``C_b``/``R(q)``: as ``plunge-and-roll`` (standing still and balanced, hips/knees/waist near the stand
        pose), or walking/running forward: forward COM speed in ``moving_speed_m_s``, trunk within
        ``moving_max_tilt_deg``, a foot down and nothing else touching, pelvis high. ``R(q_t)``: commanded.

    Post-conditions
        ``C_e``: struck something above the floor during the flight (sensed contact), now lying on the
        ground; ``C_b``: COM at rest (< ``rest_com_speed_m_s``).

    Expected performance (failure test)
        Fails when the hands or the body reach the floor without a strike (missed: nobody was there), or
        when a phase outlasts its safeguard (``*_max_s``); and when ``time_budget_s`` passes.

    Parameters
        ``TackleParams``: ``takeoff_deg_default``, ``strike_min_z_m``, ``floor_z_m``, keyframes ``reach_deg``,
        ``wrap_deg``, moving takeoff ``stride_*``, ``drive_*`` (hand-set, role-based: lead/trail leg),
        ``brace_deg``, gains ``wrap_gains``, ``brace_gains``, safeguards; the takeoff's parameters are
        ``PlungeAndRollParams``' (inherited fields).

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
    params_cls = TackleParams
    pre = pre_condition(TackleParams())  # the defaults'; an instance rebuilds it from its params

    @classmethod
    def nominal_start(cls, kind: str) -> StartSpec:
        """Standing, with another standing character ``nominal_target_distance_m`` ahead, side on (as the
        ``tackle`` scenario); ``stuntman evaluate`` runs that one with ``balance``."""
        from stuntman.sim.world import CharacterConfig

        p = cls.default_params()
        return StartSpec(CharacterConfig(kind=kind, name="c0"), goal=Goal("tackle"),
                         others=[CharacterConfig(kind=kind, name="target", x=p.nominal_target_distance_m,
                                                 yaw_deg=p.nominal_target_yaw_deg)])

    def __init__(self, info, params=None):
        super().__init__(info, params)
        p = self.params
        if p != TackleParams():  # the class-level condition is the defaults'
            self.adopt_conditions(Tackle, (pre_condition(p),))
        self.q.update({k: info.pose_vector(dict(v)) for k, v in (("reach", p.reach_deg), ("wrap", p.wrap_deg),
                                                                  ("brace", p.brace_deg))})
        self.kp_w, self.kv_w = gain_vectors(info, p.wrap_gains)
        self.kp_b, self.kv_b = gain_vectors(info, p.brace_gains)
        stride_legs = {"lead": p.stride_lead_deg, "trail": p.stride_trail_deg}
        drive_legs = {"lead": p.drive_lead_deg, "trail": p.drive_trail_deg}
        for phase, upper, legs in (("stride", p.stride_deg, stride_legs), ("drive", p.drive_deg, drive_legs)):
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
        struck = Condition(f"struck_above_{p.strike_min_z_m}m", "C_e", lambda s, g: self.struck)
        down = Condition("on_the_ground", "C_e",
                         lambda s, g: s.lying or (not s.standing and s.pelvis_height < p.down_pelvis_max_m))
        self.post = struck & down & C.com_speed_below(p.rest_com_speed_m_s)

    def _stalled(self, s) -> bool:
        p = self.params
        limits = {"reach": p.reach_max_s, "wrap": p.wrap_max_s, "brace": p.brace_max_s, "stride": p.stride_max_s,
                  "drive": p.drive_max_s}
        if self.phase in limits:
            return s.t - self.t_phase > limits[self.phase]
        return super()._stalled(s)

    def on_activate(self, s) -> None:
        super().on_activate(s)
        self.struck = self.missed = False
        if _moving_forward(s, self.params):  # already on the move: one long lunge step with the swing leg
            fc = s.foot_contact
            if fc["l"] != fc["r"]:
                self.lead = "r" if fc["l"] else "l"  # the airborne foot steps
            else:  # both down: the rear foot steps
                c, sn = math.cos(s.heading), math.sin(s.heading)
                ahead = {k: float(s.ankle_pos[k][0] * c + s.ankle_pos[k][1] * sn) for k in ("l", "r")}
                self.lead = "l" if ahead["l"] < ahead["r"] else "r"
            self._go("stride", s)

    def _contacts(self, s):
        prm = self.params
        pts = s.contact_points
        high = low = False
        for b in STRIKE_BODIES:
            for p in pts.get(b, ()):
                if p[2] > prm.strike_min_z_m:
                    high = True
                elif p[2] < prm.floor_z_m:
                    low = True
        return high, low

    def _lead_lean_deg(self, s) -> float:
        """Lean of the COM ahead of the lead foot's toes (deg from vertical, + forward)."""
        c, sn = math.cos(s.heading), math.sin(s.heading)
        a = s.ankle_pos[self.lead]
        fwd = float(s.com[0] * c + s.com[1] * sn) - (float(a[0] * c + a[1] * sn) + s.info.foot_toe_x)
        return math.degrees(math.atan2(fwd, max(1e-3, float(s.com[2]))))

    def step(self, s) -> Command:
        p = self.params
        if self.phase in ("stride", "drive"):  # the moving takeoff; a strike may come before the feet leave
            high, low = self._contacts(s)
            if high:
                self.struck = True
                self._go("wrap", s)
            elif low:
                self.missed = True
                self._go("brace", s)
            elif (self.phase == "stride" and s.t - self.t_phase > p.stride_min_s and s.foot_contact[self.lead]):
                self._go("drive", s)
            elif self.phase == "drive" and (self._lead_lean_deg(s) > p.drive_lean_deg
                                            or (s.t - self.t_phase > p.drive_min_s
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
