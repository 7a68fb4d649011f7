"""Stunts on the 3D skeleton (paper 6.2): ``plunge-and-roll``.

``plunge-and-roll`` (paper 6.2.2, Fig. 10) is a state-triggered FSM over keyframe poses: every phase change is
triggered by a sensed event (the pelvis has dropped into the crouch, the body leans past the takeoff lean, the
feet have left the ground, a hand touches down, the trunk has turned upside down, the back is on the ground);
elapsed time only bounds each phase as a safeguard. The keyframes and gains are fields of ``PlungeAndRollParams``.

Sign conventions (``characters.joints``): positive = the named anatomical motion; ``neck_flexion`` > 0 tucks
the chin, ``shoulder_flexion`` > 0 raises the arm forward, ``ankle_dorsiflexion`` < 0 points the foot.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from stuntman.control import conditions as C
from stuntman.control.conditions import Condition
from stuntman.control.controller import Command, Controller, GainRow, Goal, StartSpec, gain_vectors
from stuntman.control.params import FrozenMap, Params
from stuntman.control.phases import PhaseMachine
from stuntman.sim.constants import CONTROL_DT_S

CHARACTERS = ("skeleton3d",)
HAND_BODIES = ("hand_l", "hand_r", "forearm_l", "forearm_r")


@dataclasses.dataclass(frozen=True)
class PlungeAndRollParams(Params):
    """Tunables of ``plunge-and-roll`` (and the takeoff that ``tackle`` shares: ``TackleParams`` extends this).
    Defaults: the values it was written and tested with (poses in degrees, joints not listed are 0, a name
    without _l/_r applies to both sides; gains per N m of strength)."""

    # --- the takeoff angle ---
    takeoff_deg_default: float = 30.0  # launch direction above the horizontal when the command gives none
    takeoff_deg_range: tuple[float, float] = (10.0, 60.0)  # accepted "plunge-and-roll ANGLE" arguments (deg)
    # The body leaves the crouch for the push-off once the COM leans this far ahead of the toes' vertical
    # (deg, measured from vertical at the toes): a flatter takeoff needs more forward lean before the push.
    launch_lean_at_0_deg: float = 31.8
    launch_lean_per_deg: float = -0.45  # change of that lean per degree of takeoff angle (deg per deg)
    # --- keyframes ---
    # Values with decimals were tuned by a small CMA-ES (14 parameters, 30 generations x 8 candidates, scored
    # over 2 seeds x takeoff angles 20/35/50 deg by success, takeoff-angle error and flight time).
    crouch_deg: FrozenMap = FrozenMap({"hip_flexion": 62.6, "knee_flexion": 88.8, "ankle_dorsiflexion": 30.0,
                                       "waist_flexion": 1.7, "shoulder_flexion": 20.0, "elbow_flexion": 20.0,
                                       "neck_flexion": -10.0})
    push_deg: FrozenMap = FrozenMap({"hip_flexion": 10.8, "knee_flexion": 0.0, "ankle_dorsiflexion": -36.3,
                                     "waist_flexion": 0.0, "shoulder_flexion": 160.0, "elbow_flexion": 5.0,
                                     "neck_flexion": -20.0})
    flight_deg: FrozenMap = FrozenMap({"hip_flexion": 54.0, "knee_flexion": 10.0, "ankle_dorsiflexion": -40.0,
                                       "waist_flexion": 10.0, "shoulder_flexion": 118.5, "shoulder_abduction": 10.0,
                                       "elbow_flexion": 10.0, "wrist_flexion": -30.0, "neck_flexion": -15.0})
    tuck_deg: FrozenMap = FrozenMap({"hip_flexion": 91.9, "knee_flexion": 120.6, "ankle_dorsiflexion": -20.0,
                                     "waist_flexion": 52.0, "shoulder_flexion": 105.6, "shoulder_abduction": 20.0,
                                     "elbow_flexion": 61.3, "neck_flexion": 58.0, "head_flexion": 20.0})
    open_deg: FrozenMap = FrozenMap({"hip_flexion": 80.0, "knee_flexion": 90.0, "ankle_dorsiflexion": 0.0,
                                     "waist_flexion": 30.0, "shoulder_flexion": 30.0, "shoulder_abduction": 20.0,
                                     "elbow_flexion": 30.0, "neck_flexion": 30.0})
    # --- gains ---
    stiff_gains: tuple[GainRow, ...] = (GainRow("*", 4.0, 0.15),)
    arm_yield_gains: tuple[GainRow, ...] = (GainRow("*", 4.0, 0.15), GainRow("elbow_flexion", 0.8, 0.08),
                                            GainRow("shoulder_flexion", 1.5, 0.1))
    soft_gains: tuple[GainRow, ...] = (GainRow("*", 0.8, 0.08),)
    ankles_free_gains: tuple[GainRow, ...] = (  # the lean: tip over the feet
        GainRow("*", 4.0, 0.15), GainRow("ankle_dorsiflexion", 0.2, 0.03))
    # --- triggers and safeguards ---
    tip_lean_deg: float = -2.0  # lean -> crouch once the COM is nearly over the toes (deg, as the launch lean)
    crouch_rate_rad_s: float = 4.0  # the crouch targets move at most this fast while the body tips
    crouch_pelvis_frac: float = 0.80  # crouch -> push only once the pelvis is below this share of its standing height
    lean_max_s: float = 1.5  # safeguards (s)
    crouch_max_s: float = 1.0
    push_max_s: float = 0.6  # feet still down this long after the push began: the takeoff failed
    flight_max_s: float = 1.5
    inverted_up_z: float = -0.2  # trunk long axis z below this: upside down (over the shoulders)
    roll_max_s: float = 2.0
    supine_fwd_z: float = 0.3  # anterior axis z above this after inversion: on the back, the roll is over
    settle_max_s: float = 4.0
    # --- conditions ---
    still_com_speed_m_s: float = 0.1  # pre: standing still (COM slower than this)
    posture_joints: tuple[str, ...] = ("hip_flexion", "knee_flexion", "waist_flexion")  # pre: as balance's R(q)
    posture_tol_rad: float = 0.1
    rest_com_speed_m_s: float = 0.1  # post-condition: at rest
    min_travel_m: float = 0.8  # the COM travels at least this far forward from the takeoff
    on_back_fwd_z: float = -0.3  # on the back or sitting: the anterior axis z above this ...
    on_back_pelvis_max_m: float = 0.5  # ... and the pelvis below this


def _lean_deg(s) -> float:
    """Lean of the COM ahead of the toes (deg from vertical, + forward in the heading direction)."""
    c, sn = math.cos(s.heading), math.sin(s.heading)
    toes = []
    for side in ("l", "r"):
        a = s.ankle_pos[side]
        toes.append(a[0] * c + a[1] * sn)
    fwd = float(s.com[0] * c + s.com[1] * sn) - (max(toes) + s.info.foot_toe_x)
    return math.degrees(math.atan2(fwd, max(1e-3, float(s.com[2]))))


def standing_still(p: PlungeAndRollParams) -> Condition:
    """Standing balanced (``Sensors.standing``) with the COM slower than ``still_com_speed_m_s``."""
    return Condition("standing_still", "C_b", lambda s, g: s.standing and s.com_speed < p.still_com_speed_m_s)


def pre_condition(p: PlungeAndRollParams) -> Condition:
    """``plunge-and-roll``'s pre-condition for params ``p``."""
    return (standing_still(p) & C.posture_near("stand", p.posture_joints, p.posture_tol_rad)
            & C.commanded("plunge-and-roll"))


class PlungeAndRoll(PhaseMachine, Controller):
    """``plunge-and-roll``: a lunge forward and upward at a given takeoff angle, a landing on the hands and a
    front roll (paper 6.2.2, Fig. 10).

    Description
        From quiet standing, on the command ``plunge-and-roll [ANGLE]`` (takeoff angle above the horizontal,
        deg, default ``takeoff_deg_default``, clamped to ``takeoff_deg_range``): "lean" (the stand pose with
        free ankles: the straight body tips forward over the feet) until the COM is nearly over the toes;
        "crouch" (hips, knees and ankles flex at ``crouch_rate_rad_s`` while the body keeps tipping) until
        the pelvis is below ``crouch_pelvis_frac`` of its standing height and the COM leans
        ``launch_lean_at_0_deg + launch_lean_per_deg * ANGLE`` ahead of the toes (a flatter takeoff waits for
        a larger lean); "push" (explosive extension of hips, knees and ankles, arms thrown forward and up)
        until both feet leave the ground; "flight" (arms reach forward for the ground, a slight pike) until a
        hand or forearm touches; "roll" (elbows yield, chin tucked, hips and knees tucked) until the trunk has
        turned upside down and then faces up; "settle" (soft, open tuck) until at rest. The measured takeoff
        (direction and speed of the COM when the feet leave) and the flight time are kept as
        ``takeoff_measured_deg``, ``takeoff_speed`` and ``flight_s``.

    Pre-conditions
        ``C_b``: standing balanced (``Sensors.standing``, COM speed < ``still_com_speed_m_s``). ``R(q)``: hips, knees and
        waist near the stand pose (as ``balance``). ``R(q_t)``: commanded.

    Post-conditions
        ``C_e``: the trunk went upside down after the hands touched (the roll happened, sensed from the
        torso's axis) and the body is now on its back or sitting (anterior axis not facing down), not
        standing; ``C_b``: COM at rest (< ``rest_com_speed_m_s``) at least ``min_travel_m`` ahead of the takeoff.

    Expected performance (failure test)
        Fails when the head touches the ground before any hand or forearm, when the body comes to rest
        face down after the hands touched (no roll), or when a phase outlasts its safeguard (``*_max_s``: the
        takeoff or the roll stalled, e.g. a push back during the crouch); and when ``time_budget_s`` passes.

    Parameters
        ``PlungeAndRollParams``: keyframes ``crouch_deg``, ``push_deg``, ``flight_deg``, ``tuck_deg``,
        ``open_deg`` (CMA-ES); gains ``stiff_gains``, ``ankles_free_gains``, ``arm_yield_gains``, ``soft_gains``;
        triggers ``tip_lean_deg``, ``crouch_pelvis_frac``, ``launch_lean_*``, ``inverted_up_z``,
        ``supine_fwd_z``; safeguards ``*_max_s``.

    Measured
        ``stuntman evaluate plunge-and-roll --character skeleton3d --trials 20``: 19/20. From standing, 10
        seeds each at takeoff angles 15/25/35/45/55 deg: 50/50 rolled, measured takeoff 14/17/36/44/50 deg,
        flight 0.20-0.59 s. ``stairs-dive`` (from the 0.85 m landing) at 20/30/45 deg: 29/30.

    Source
        Paper section 6.2.2 and Fig. 10.
    """

    name = "plunge-and-roll"
    characters = CHARACTERS
    weight = 12
    sustaining = False
    accepts = ()
    time_budget_s = 10.0
    eval_horizon_s = 10.0
    params_cls = PlungeAndRollParams
    pre = pre_condition(PlungeAndRollParams())  # the defaults'; an instance rebuilds it from its params

    @classmethod
    def nominal_start(cls, kind: str) -> StartSpec:
        from stuntman.sim.world import CharacterConfig

        return StartSpec(CharacterConfig(kind=kind, name="c0"), goal=Goal("plunge-and-roll"))

    def __init__(self, info, params=None):
        super().__init__(info, params)
        p = self.params
        if p != PlungeAndRollParams():  # the class-level condition is the defaults'
            self.adopt_conditions(PlungeAndRoll, (pre_condition(p),))
        self.kp, self.kv = gain_vectors(info, p.stiff_gains)
        self.kp_y, self.kv_y = gain_vectors(info, p.arm_yield_gains)
        self.kp_s, self.kv_s = gain_vectors(info, p.soft_gains)
        self.kp_a, self.kv_a = gain_vectors(info, p.ankles_free_gains)
        self.q = {"stand": info.pose_vector("stand")}
        self.q.update({k: info.pose_vector(dict(v)) for k, v in (("crouch", p.crouch_deg), ("push", p.push_deg),
                       ("flight", p.flight_deg), ("tuck", p.tuck_deg), ("open", p.open_deg))})
        self.stand_pelvis = None
        self.target = np.zeros(info.nu)
        self.phase = "lean"
        self.t_phase = 0.0
        self.hands_down = False
        self.inverted = False
        self.head_first = False
        self.x0 = np.zeros(2)
        self.fwd = np.array([1.0, 0.0])
        self.takeoff_deg = p.takeoff_deg_default
        self.takeoff_measured_deg = self.takeoff_speed = self.flight_s = math.nan
        stalled = Condition("phase_within_safeguard", "R(q)", lambda s, g: not self._stalled(s))
        no_head = Condition("hands_before_head", "C_e", lambda s, g: not self.head_first)
        not_prone = Condition("not_at_rest_face_down", "C_e",
                              lambda s, g: not (self.hands_down and s.orientation == "prone"
                                                   and s.com_speed < p.rest_com_speed_m_s))
        self.perf = stalled & no_head & not_prone
        rolled = Condition("rolled_over(inverted_after_hand_contact)", "C_e", lambda s, g: self.inverted)
        on_back = Condition("on_back_or_sitting", "C_e",
                            lambda s, g: s.trunk_fwd[2] > p.on_back_fwd_z and not s.standing
                            and s.pelvis_height < p.on_back_pelvis_max_m)
        travelled = Condition(f"travelled>{p.min_travel_m}m", "C_b",
                              lambda s, g: float(np.dot(s.com[:2] - self.x0, self.fwd)) > p.min_travel_m)
        self.post = rolled & on_back & travelled & C.com_speed_below(p.rest_com_speed_m_s)

    # --- bookkeeping -------------------------------------------------------------------------------------
    def _stalled(self, s) -> bool:
        p = self.params
        limit = {"crouch": p.crouch_max_s, "lean": p.lean_max_s, "push": p.push_max_s, "flight": p.flight_max_s,
                 "roll": p.roll_max_s, "settle": p.settle_max_s}[self.phase]
        return s.t - self.t_phase > limit

    def on_activate(self, s) -> None:
        self.stand_pelvis = float(s.pelvis_height)
        self.x0 = np.array(s.com[:2], dtype=float)
        self.fwd = np.array([math.cos(s.heading), math.sin(s.heading)])
        self.hands_down = self.inverted = self.head_first = False
        self.takeoff_measured_deg = self.takeoff_speed = self.flight_s = math.nan
        self.takeoff_deg = self.params.takeoff_deg_default
        if self.goal is not None and self.goal.args:
            try:
                self.takeoff_deg = float(self.goal.args[0])
            except ValueError:
                pass
        lo, hi = self.params.takeoff_deg_range
        self.takeoff_deg = min(hi, max(lo, self.takeoff_deg))
        self.target[:] = s.q
        self._go("lean", s)

    def _takeoff_transitions(self, s) -> None:
        """lean -> crouch -> push -> flight, on the sensed lean, pelvis height and foot contacts; the takeoff
        is measured when the feet leave the ground."""
        p = self.params
        if self.phase == "lean" and _lean_deg(s) > p.tip_lean_deg:
            self._go("crouch", s)
        if (self.phase == "crouch" and s.pelvis_height < p.crouch_pelvis_frac * self.stand_pelvis
                and _lean_deg(s) > self.launch_lean_deg()):
            self._go("push", s)
        if self.phase == "push" and not (s.foot_contact["l"] or s.foot_contact["r"]):
            self._go("flight", s)
            v_fwd = float(np.dot(s.com_vel[:2], self.fwd))
            self.takeoff_measured_deg = math.degrees(math.atan2(float(s.com_vel[2]), max(1e-6, v_fwd)))
            self.takeoff_speed = math.hypot(v_fwd, float(s.com_vel[2]))

    def _takeoff_command(self, s) -> Command | None:
        """The servo command of the lean, crouch and push phases (None in the later phases)."""
        if self.phase == "lean":  # ankles free: the straight body tips forward over the toes
            return Command("pd", self.q["stand"], self.kp_a, self.kv_a)
        if self.phase == "crouch":  # sink into the crouch while tipping
            step = self.params.crouch_rate_rad_s * CONTROL_DT_S
            self.target += np.clip(self.q["crouch"] - self.target, -step, step)
            return Command("pd", self.target, self.kp_a, self.kv_a)
        if self.phase == "push":
            return Command("pd", self.q["push"], self.kp, self.kv)
        return None

    def launch_lean_deg(self) -> float:
        p = self.params
        return p.launch_lean_at_0_deg + p.launch_lean_per_deg * self.takeoff_deg

    def _contact(self, s, names) -> bool:
        bi = s.character.body_index
        return any(bool(s.body_contact[bi[n]]) for n in names)

    # --- control ------------------------------------------------------------------------------------------
    def step(self, s) -> Command:
        p = self.params
        hands = self._contact(s, HAND_BODIES)
        if not self.hands_down and self._contact(s, ("head",)) and not hands:
            self.head_first = True
        if hands and self.phase in ("push", "flight", "lean"):
            self.hands_down = True
            self.flight_s = s.t - self.t_phase if self.phase == "flight" else 0.0
            self._go("roll", s)
        self._takeoff_transitions(s)
        if self.phase == "roll" and s.trunk_up[2] < p.inverted_up_z:
            self.inverted = True
        if self.phase == "roll" and self.inverted and s.trunk_fwd[2] > p.supine_fwd_z:
            self._go("settle", s)
        cmd = self._takeoff_command(s)
        if cmd is not None:
            return cmd
        if self.phase == "flight":
            return Command("pd", self.q["flight"], self.kp, self.kv)
        if self.phase == "roll":
            return Command("pd", self.q["tuck"], self.kp_y, self.kv_y)
        return Command("pd", self.q["open"], self.kp_s, self.kv_s)
