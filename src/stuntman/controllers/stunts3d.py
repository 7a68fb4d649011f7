"""Stunts on the 3D skeleton (paper 6.2): ``plunge-and-roll``.

``plunge-and-roll`` (paper 6.2.2, Fig. 10) is a state-triggered FSM over keyframe poses: every phase change is
triggered by a sensed event (the pelvis has dropped into the crouch, the body leans past the takeoff lean, the
feet have left the ground, a hand touches down, the trunk has turned upside down, the back is on the ground);
elapsed time only bounds each phase as a safeguard. The keyframes and gains are module-level tables below.

Sign conventions (``characters.joints``): positive = the named anatomical motion; ``neck_flexion`` > 0 tucks
the chin, ``shoulder_flexion`` > 0 raises the arm forward, ``ankle_dorsiflexion`` < 0 points the foot.
"""

from __future__ import annotations

import math

import numpy as np

from stuntman.control import conditions as C
from stuntman.control.conditions import Condition
from stuntman.control.controller import Command, Controller, GainRow, Goal, StartSpec, gain_vectors
from stuntman.controllers.balance import BalanceParams

CHARACTERS = ("skeleton3d",)
HAND_BODIES = ("hand_l", "hand_r", "forearm_l", "forearm_r")

# --- the takeoff angle ------------------------------------------------------------------------------------
TAKEOFF_DEG_DEFAULT = 30.0  # launch direction above the horizontal when the command gives none
TAKEOFF_DEG_RANGE = (10.0, 60.0)  # accepted "plunge-and-roll ANGLE" arguments (deg)
# The body leaves the crouch for the push-off once the COM leans this far ahead of the toes' vertical
# (deg, measured from vertical at the toes): a flatter takeoff needs more forward lean before the push.
LAUNCH_LEAN_AT_0_DEG = 31.8
LAUNCH_LEAN_PER_DEG = -0.45  # change of that lean per degree of takeoff angle

# --- keyframes (deg; joints not listed are 0; a name without _l/_r applies to both sides) ----------------
# Values with decimals were tuned by a small CMA-ES (14 parameters, 30 generations x 8 candidates, scored over
# 2 seeds x takeoff angles 20/35/50 deg by success, takeoff-angle error and flight time).
CROUCH_DEG = {"hip_flexion": 62.6, "knee_flexion": 88.8, "ankle_dorsiflexion": 30.0, "waist_flexion": 1.7,
              "shoulder_flexion": 20.0, "elbow_flexion": 20.0, "neck_flexion": -10.0}
PUSH_DEG = {"hip_flexion": 10.8, "knee_flexion": 0.0, "ankle_dorsiflexion": -36.3, "waist_flexion": 0.0,
            "shoulder_flexion": 160.0, "elbow_flexion": 5.0, "neck_flexion": -20.0}
FLIGHT_DEG = {"hip_flexion": 54.0, "knee_flexion": 10.0, "ankle_dorsiflexion": -40.0, "waist_flexion": 10.0,
              "shoulder_flexion": 118.5, "shoulder_abduction": 10.0, "elbow_flexion": 10.0,
              "wrist_flexion": -30.0, "neck_flexion": -15.0}
TUCK_DEG = {"hip_flexion": 91.9, "knee_flexion": 120.6, "ankle_dorsiflexion": -20.0, "waist_flexion": 52.0,
            "shoulder_flexion": 105.6, "shoulder_abduction": 20.0, "elbow_flexion": 61.3, "neck_flexion": 58.0,
            "head_flexion": 20.0}
OPEN_DEG = {"hip_flexion": 80.0, "knee_flexion": 90.0, "ankle_dorsiflexion": 0.0, "waist_flexion": 30.0,
            "shoulder_flexion": 30.0, "shoulder_abduction": 20.0, "elbow_flexion": 30.0, "neck_flexion": 30.0}

# --- gains (per N m of strength) --------------------------------------------------------------------------
STIFF = (GainRow("*", 4.0, 0.15),)
ARM_YIELD = (GainRow("*", 4.0, 0.15), GainRow("elbow_flexion", 0.8, 0.08), GainRow("shoulder_flexion", 1.5, 0.1))
SOFT = (GainRow("*", 0.8, 0.08),)
ANKLES_FREE = (GainRow("*", 4.0, 0.15), GainRow("ankle_dorsiflexion", 0.2, 0.03))  # the lean: tip over the feet

# --- triggers and safeguards ------------------------------------------------------------------------------
TIP_LEAN_DEG = -2.0  # lean -> crouch once the COM is nearly over the toes (deg, as LAUNCH_LEAN)
CROUCH_RATE_RAD_S = 4.0  # the crouch targets move at most this fast while the body tips
CROUCH_PELVIS_FRAC = 0.80  # crouch -> push only once the pelvis is below this share of its standing height
LEAN_MAX_S = 1.5  # safeguards (s)
CROUCH_MAX_S = 1.0
PUSH_MAX_S = 0.6  # feet still down this long after the push began: the takeoff failed
FLIGHT_MAX_S = 1.5
INVERTED_UP_Z = -0.2  # trunk long axis z below this: upside down (over the shoulders)
ROLL_MAX_S = 2.0
SUPINE_FWD_Z = 0.3  # anterior axis z above this after inversion: on the back, the roll is over
SETTLE_MAX_S = 4.0
REST_COM_SPEED = 0.1  # m/s: post-condition
MIN_TRAVEL_M = 0.8  # the COM travels at least this far forward from the takeoff


def _lean_deg(s) -> float:
    """Lean of the COM ahead of the toes (deg from vertical, + forward in the heading direction)."""
    c, sn = math.cos(s.heading), math.sin(s.heading)
    toes = []
    for side in ("l", "r"):
        a = s.ankle_pos[side]
        toes.append(a[0] * c + a[1] * sn)
    fwd = float(s.com[0] * c + s.com[1] * sn) - (max(toes) + s.info.foot_toe_x)
    return math.degrees(math.atan2(fwd, max(1e-3, float(s.com[2]))))


def _standing_still(s, g) -> bool:
    return s.standing and s.com_speed < 0.1


class PlungeAndRoll(Controller):
    """``plunge-and-roll``: a lunge forward and upward at a given takeoff angle, a landing on the hands and a
    front roll (paper 6.2.2, Fig. 10).

    Description
        From quiet standing, on the command ``plunge-and-roll [ANGLE]`` (takeoff angle above the horizontal,
        deg, default ``TAKEOFF_DEG_DEFAULT``, clamped to ``TAKEOFF_DEG_RANGE``): "lean" (the stand pose with
        free ankles: the straight body tips forward over the feet) until the COM is nearly over the toes;
        "crouch" (hips, knees and ankles flex at ``CROUCH_RATE_RAD_S`` while the body keeps tipping) until
        the pelvis is below ``CROUCH_PELVIS_FRAC`` of its standing height and the COM leans
        ``LAUNCH_LEAN_AT_0_DEG + LAUNCH_LEAN_PER_DEG * ANGLE`` ahead of the toes (a flatter takeoff waits for
        a larger lean); "push" (explosive extension of hips, knees and ankles, arms thrown forward and up)
        until both feet leave the ground; "flight" (arms reach forward for the ground, a slight pike) until a
        hand or forearm touches; "roll" (elbows yield, chin tucked, hips and knees tucked) until the trunk has
        turned upside down and then faces up; "settle" (soft, open tuck) until at rest. The measured takeoff
        (direction and speed of the COM when the feet leave) and the flight time are kept as
        ``takeoff_measured_deg``, ``takeoff_speed`` and ``flight_s``.

    Pre-conditions
        ``C_b``: standing balanced (``Sensors.standing``, COM speed < 0.1 m/s). ``R(q)``: hips, knees and
        waist near the stand pose (as ``balance``). ``R(q_t)``: commanded.

    Post-conditions
        ``C_e``: the trunk went upside down after the hands touched (the roll happened, sensed from the
        torso's axis) and the body is now on its back or sitting (anterior axis not facing down), not
        standing; ``C_b``: COM at rest (< ``REST_COM_SPEED``) at least ``MIN_TRAVEL_M`` ahead of the takeoff.

    Expected performance (failure test)
        Fails when the head touches the ground before any hand or forearm, when the body comes to rest
        face down after the hands touched (no roll), or when a phase outlasts its safeguard (``*_MAX_S``: the
        takeoff or the roll stalled, e.g. a push back during the crouch); and when ``time_budget_s`` passes.

    Parameters
        Keyframes ``CROUCH_DEG``, ``PUSH_DEG``, ``FLIGHT_DEG``, ``TUCK_DEG``, ``OPEN_DEG`` (CMA-ES); gains
        ``STIFF``, ``ANKLES_FREE``, ``ARM_YIELD``, ``SOFT``; triggers ``TIP_LEAN_DEG``, ``CROUCH_PELVIS_FRAC``,
        ``LAUNCH_LEAN_*``, ``INVERTED_UP_Z``, ``SUPINE_FWD_Z``; safeguards ``*_MAX_S``.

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
    takeoff_default_deg = TAKEOFF_DEG_DEFAULT

    pre = (Condition("standing_still", "C_b", _standing_still)
           & C.posture_near("stand", BalanceParams().posture_joints, BalanceParams().posture_tol_rad)
           & C.commanded("plunge-and-roll"))

    @classmethod
    def nominal_start(cls, kind: str) -> StartSpec:
        from stuntman.sim.world import CharacterConfig

        return StartSpec(CharacterConfig(kind=kind, name="c0"), goal=Goal("plunge-and-roll"))

    def __init__(self, info):
        super().__init__(info)
        self.kp, self.kv = gain_vectors(info, STIFF)
        self.kp_y, self.kv_y = gain_vectors(info, ARM_YIELD)
        self.kp_s, self.kv_s = gain_vectors(info, SOFT)
        self.kp_a, self.kv_a = gain_vectors(info, ANKLES_FREE)
        self.q = {"stand": info.pose_vector("stand")}
        self.q.update({k: info.pose_vector(dict(v)) for k, v in (("crouch", CROUCH_DEG), ("push", PUSH_DEG),
                       ("flight", FLIGHT_DEG), ("tuck", TUCK_DEG), ("open", OPEN_DEG))})
        self.stand_pelvis = None
        self.target = np.zeros(info.nu)
        self.phase = "lean"
        self.t_phase = 0.0
        self.hands_down = False
        self.inverted = False
        self.head_first = False
        self.x0 = np.zeros(2)
        self.fwd = np.array([1.0, 0.0])
        self.takeoff_deg = TAKEOFF_DEG_DEFAULT
        self.takeoff_measured_deg = self.takeoff_speed = self.flight_s = math.nan
        stalled = Condition("phase_within_safeguard", "R(q)", lambda s, g: not self._stalled(s))
        no_head = Condition("hands_before_head", "C_e", lambda s, g: not self.head_first)
        not_prone = Condition("not_at_rest_face_down", "C_e",
                              lambda s, g: not (self.hands_down and s.orientation == "prone"
                                                   and s.com_speed < REST_COM_SPEED))
        self.perf = stalled & no_head & not_prone
        rolled = Condition("rolled_over(inverted_after_hand_contact)", "C_e", lambda s, g: self.inverted)
        on_back = Condition("on_back_or_sitting", "C_e",
                            lambda s, g: s.trunk_fwd[2] > -0.3 and not s.standing and s.pelvis_height < 0.5)
        travelled = Condition(f"travelled>{MIN_TRAVEL_M}m", "C_b",
                              lambda s, g: float(np.dot(s.com[:2] - self.x0, self.fwd)) > MIN_TRAVEL_M)
        self.post = rolled & on_back & travelled & C.com_speed_below(REST_COM_SPEED)

    # --- bookkeeping -------------------------------------------------------------------------------------
    def _go(self, phase: str, s) -> None:
        self.phase, self.t_phase = phase, s.t

    def _stalled(self, s) -> bool:
        limit = {"crouch": CROUCH_MAX_S, "lean": LEAN_MAX_S, "push": PUSH_MAX_S, "flight": FLIGHT_MAX_S,
                 "roll": ROLL_MAX_S, "settle": SETTLE_MAX_S}[self.phase]
        return s.t - self.t_phase > limit

    def on_activate(self, s) -> None:
        self.stand_pelvis = float(s.pelvis_height)
        self.x0 = np.array(s.com[:2], dtype=float)
        self.fwd = np.array([math.cos(s.heading), math.sin(s.heading)])
        self.hands_down = self.inverted = self.head_first = False
        self.takeoff_measured_deg = self.takeoff_speed = self.flight_s = math.nan
        self.takeoff_deg = self.takeoff_default_deg
        if self.goal is not None and self.goal.args:
            try:
                self.takeoff_deg = float(self.goal.args[0])
            except ValueError:
                pass
        lo, hi = TAKEOFF_DEG_RANGE
        self.takeoff_deg = min(hi, max(lo, self.takeoff_deg))
        self.target[:] = s.q
        self._go("lean", s)

    def _takeoff_transitions(self, s) -> None:
        """lean -> crouch -> push -> flight, on the sensed lean, pelvis height and foot contacts; the takeoff
        is measured when the feet leave the ground."""
        if self.phase == "lean" and _lean_deg(s) > TIP_LEAN_DEG:
            self._go("crouch", s)
        if (self.phase == "crouch" and s.pelvis_height < CROUCH_PELVIS_FRAC * self.stand_pelvis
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
            step = CROUCH_RATE_RAD_S * 0.02
            self.target += np.clip(self.q["crouch"] - self.target, -step, step)
            return Command("pd", self.target, self.kp_a, self.kv_a)
        if self.phase == "push":
            return Command("pd", self.q["push"], self.kp, self.kv)
        return None

    def launch_lean_deg(self) -> float:
        return LAUNCH_LEAN_AT_0_DEG + LAUNCH_LEAN_PER_DEG * self.takeoff_deg

    def _contact(self, s, names) -> bool:
        bi = s.character.body_index
        return any(bool(s.body_contact[bi[n]]) for n in names)

    # --- control ------------------------------------------------------------------------------------------
    def step(self, s) -> Command:
        hands = self._contact(s, HAND_BODIES)
        if not self.hands_down and self._contact(s, ("head",)) and not hands:
            self.head_first = True
        if hands and self.phase in ("push", "flight", "lean"):
            self.hands_down = True
            self.flight_s = s.t - self.t_phase if self.phase == "flight" else 0.0
            self._go("roll", s)
        self._takeoff_transitions(s)
        if self.phase == "roll" and s.trunk_up[2] < INVERTED_UP_Z:
            self.inverted = True
        if self.phase == "roll" and self.inverted and s.trunk_fwd[2] > SUPINE_FWD_Z:
            self._go("settle", s)
        cmd = self._takeoff_command(s)
        if cmd is not None:
            return cmd
        if self.phase == "flight":
            return Command("pd", self.q["flight"], self.kp, self.kv)
        if self.phase == "roll":
            return Command("pd", self.q["tuck"], self.kp_y, self.kv_y)
        return Command("pd", self.q["open"], self.kp_s, self.kv_s)
