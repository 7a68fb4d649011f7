"""Falling and diving on the planar terminator: ``fall`` (protective fall) and ``dive`` (lunge onto the hands).

Both are short state-triggered FSMs: ``fall`` ends with the body lying on the ground at rest, ``dive`` once it
has landed (the hands took the impact, the body is down, prone, no longer sinking); the supervisor then hands
over to ``default``, which relaxes the body while it comes to rest, and from there to a get-up controller such
as ``kneel`` once that one's pre-conditions (prone, at rest) hold. Every phase change is
triggered by a sensed contact, angle or COM state; time only bounds a phase as a safeguard.

Sign conventions (``characters.joints``): positive = the named anatomical motion; ``neck_flexion`` > 0
tucks the chin, < 0 lifts the head; ``shoulder_flexion`` > 0 swings the arm forward, < 0 back.
"""

from __future__ import annotations

import math

import numpy as np

from stuntman.control import conditions as C
from stuntman.control.conditions import Condition
from stuntman.control.controller import Command, Controller, GainRow, StartSpec, gain_vectors, torque_target
from stuntman.controllers.balance import BalanceParams
from stuntman.sim.constants import GRAVITY

# --- shared sensing -----------------------------------------------------------------------------------------
ARM_BODIES = ("forearm_l", "forearm_r", "upper_arm_l", "upper_arm_r")  # the hands are forearm geoms
HEAD_BODIES = ("head",)
TRUNK_BODIES = ("torso", "pelvis")
LEG_BODIES = ("thigh_l", "thigh_r", "shank_l", "shank_r")
REST_COM_SPEED = 0.08  # m/s: post-condition "at rest" on the ground (|COM velocity| below this)
REST_JOINT_SPEED = 0.5  # rad/s, mean |qd|


def _touching(s, bodies: tuple[str, ...]) -> bool:
    idx = s.character.body_index
    bc = s.body_contact
    return any(bc[idx[b]] for b in bodies)


def _rest(s) -> bool:
    return s.com_speed < REST_COM_SPEED and float(np.mean(np.abs(s.qd))) < REST_JOINT_SPEED


def _head_only_impact(s) -> bool:
    """The head (or neck) touches the ground while nothing that could have protected it does."""
    return (_touching(s, HEAD_BODIES) and not _touching(s, ARM_BODIES) and not _touching(s, TRUNK_BODIES)
            and not _touching(s, LEG_BODIES))


lying_at_rest = (Condition("lying", "C_e", lambda s, g: s.lying)
                 & Condition(f"|com_vel|<{REST_COM_SPEED:g}m/s", "C_b", lambda s, g: s.com_speed < REST_COM_SPEED)
                 & Condition(f"mean|qd|<{REST_JOINT_SPEED:g}rad/s", "R(q)",
                             lambda s, g: float(np.mean(np.abs(s.qd))) < REST_JOINT_SPEED))
no_head_first_impact = Condition("no_head_first_impact", "C_e", lambda s, g: not _head_only_impact(s))
not_inverted = Condition("not_inverted", "R(q)", lambda s, g: s.orientation != "inverted")


class _Phased(Controller):
    """Helper (abstract, so the registry skips it): PD targets and gains from per-phase tables."""

    characters = ("terminator2d",)

    def _gains(self, rows):
        key = id(rows)
        g = self._gain_cache.get(key)
        if g is None:
            g = self._gain_cache[key] = gain_vectors(self.info, rows)
        return g

    def _setup(self):
        self._gain_cache: dict = {}
        self._pose_cache: dict = {}
        self.idx = {n: i for i, n in enumerate(self.info.hinges)}
        self.lo, self.hi = self.info.range_rad[:, 0], self.info.range_rad[:, 1]
        self.phase = ""
        self.history: list[tuple[float, str, str]] = []
        self.t_phase = 0.0
        self.t_act = 0.0


    def _pose(self, deg: dict) -> np.ndarray:
        key = id(deg)
        v = self._pose_cache.get(key)
        if v is None:
            v = self._pose_cache[key] = self.info.pose_vector(deg)
        return v

    def _enter(self, s, phase: str, why: str) -> None:
        self.phase, self.t_phase = phase, s.t
        self.history.append((round(s.t, 3), phase, why))  # kept for inspection; the event log has fixed kinds

    def _cmd(self, target: np.ndarray, rows) -> Command:
        kp, kv = self._gains(rows)
        return Command("pd", np.clip(target, self.lo, self.hi), kp, kv)

    # A fall or a dive is a transient: once it has put the body on the ground at rest there is nothing left
    # for it to hold, so it hands over (paper Fig. 4: dive -> default, fall -> default).
    sustaining = False

    def on_activate(self, s) -> None:
        self.t_act = s.t
        self.history = []


# ============================================================================================================
# fall
# ============================================================================================================
FALL_MIN_SPEED = 0.15  # m/s: the COM must be moving (paper 3: "the centre of mass be moving")
FALL_MAX_TILT_DEG = 75.0  # beyond this the body is nearly down: too late for a protective reaction
FALL_MAX_COM_SPEED = 4.0  # m/s: faster than this (thrown, not fallen) the arms cannot absorb the impact
FALL_TIME_BUDGET_S = 5.0
FALL_DIR_MIN_SPEED = 0.1  # m/s: below this the direction comes from the trunk tilt instead of the velocity
IMPACT_SAFEGUARD_S = 0.8  # s after the first protective contact the settle phase starts at the latest
BRACE_SAFEGUARD_S = 1.5  # s without any contact: settle anyway

# forward fall: arms forward to meet the ground, elbows slightly bent, knees flex, head up
FWD_BRACE_DEG = {"waist_flexion": 5.0, "neck_flexion": -35.0, "head_flexion": -15.0, "shoulder_flexion": 80.0,
                 "elbow_flexion": 15.0, "hip_flexion": 25.0, "knee_flexion": 45.0, "ankle_dorsiflexion": 0.0}
FWD_IMPACT_DEG = {"waist_flexion": 5.0, "neck_flexion": -35.0, "head_flexion": -15.0, "shoulder_flexion": 100.0,
                  "elbow_flexion": 90.0, "hip_flexion": 15.0, "knee_flexion": 30.0, "ankle_dorsiflexion": -10.0}
FWD_SETTLE_DEG = {"waist_flexion": 0.0, "neck_flexion": -30.0, "head_flexion": -10.0, "shoulder_flexion": 160.0,
                  "elbow_flexion": 40.0, "hip_flexion": -5.0, "knee_flexion": 20.0, "ankle_dorsiflexion": -20.0}
# backward fall: sit back (hips and knees flex), trunk curled, arms reach back, chin tucked
BACK_BRACE_DEG = {"waist_flexion": 35.0, "neck_flexion": 40.0, "head_flexion": 20.0, "shoulder_flexion": -45.0,
                  "elbow_flexion": 20.0, "hip_flexion": 80.0, "knee_flexion": 100.0, "ankle_dorsiflexion": 15.0}
BACK_IMPACT_DEG = {"waist_flexion": 35.0, "neck_flexion": 40.0, "head_flexion": 20.0, "shoulder_flexion": -45.0,
                   "elbow_flexion": 50.0, "hip_flexion": 70.0, "knee_flexion": 90.0, "ankle_dorsiflexion": 10.0}
BACK_SETTLE_DEG = {"waist_flexion": 20.0, "neck_flexion": 35.0, "head_flexion": 15.0, "shoulder_flexion": -20.0,
                   "elbow_flexion": 40.0, "hip_flexion": 50.0, "knee_flexion": 70.0, "ankle_dorsiflexion": 0.0}

BRACE_GAINS = (GainRow("*", 2.0, 0.12), GainRow("shoulder_flexion", 2.0, 0.12), GainRow("elbow_flexion", 1.0, 0.10),
               GainRow("neck_flexion", 4.0, 0.15), GainRow("head_flexion", 4.0, 0.15))
IMPACT_GAINS = (GainRow("*", 1.0, 0.10), GainRow("shoulder_flexion", 1.0, 0.10), GainRow("elbow_flexion", 0.6, 0.10),
                GainRow("neck_flexion", 4.0, 0.15), GainRow("head_flexion", 4.0, 0.15))
SETTLE_GAINS = (GainRow("*", 0.5, 0.10), GainRow("neck_flexion", 2.0, 0.12), GainRow("head_flexion", 2.0, 0.12))

FALL_NOMINAL_PITCH_DEG = 15.0  # nominal start: standing, tipped forward past the toes (feet flat)
FALL_NOMINAL_POSE_DEG = {"ankle_dorsiflexion": 5.0, "knee_flexion": 5.0}


def _fall_direction(s) -> float:
    """+1 forward (+x), -1 backward, from the COM velocity, else from the trunk's lean."""
    vx = float(s.com_vel[0])
    if abs(vx) > FALL_DIR_MIN_SPEED:
        return 1.0 if vx > 0 else -1.0
    return 1.0 if float(s.trunk_up[0]) >= 0 else -1.0


_BALANCE = BalanceParams()  # balance's values this module shares (its defaults; move into this controller's params when converting it)
balance_lost = (Condition(f"capture_point_outside_support(margin<-{_BALANCE.capture_tolerance_m:g}m)", "C_b",
                          lambda s, g: s.capture_margin < -_BALANCE.capture_tolerance_m)
                | Condition(f"trunk_tilt>{_BALANCE.fail_tilt_deg:g}deg", "R(q)",
                            lambda s, g: s.trunk_tilt > math.radians(_BALANCE.fail_tilt_deg)))
com_moving = Condition(f"|com_vel|>{FALL_MIN_SPEED:g}m/s", "C_b", lambda s, g: s.com_speed > FALL_MIN_SPEED)
upright_ish = (Condition(f"trunk_tilt<{FALL_MAX_TILT_DEG:g}deg", "R(q)",
                         lambda s, g: s.trunk_tilt < math.radians(FALL_MAX_TILT_DEG))
               & Condition("not_lying", "C_e", lambda s, g: not s.lying))
not_landed = Condition("trunk_and_pelvis_free", "C_e", lambda s, g: not _touching(s, TRUNK_BODIES))
# a body whose pelvis is already near the floor is down, not falling (e.g. prone, propped on its forearms)
FALL_MIN_PELVIS_FRAC = 0.3  # of the standing pelvis height (0.28 m)
pelvis_up = Condition(f"pelvis>{FALL_MIN_PELVIS_FRAC:g}xstanding", "R(q)",
                      lambda s, g: s.pelvis_height > FALL_MIN_PELVIS_FRAC * s.info.standing_pelvis_height_m)
fall_speed_ok = Condition(f"|com_vel|<{FALL_MAX_COM_SPEED:g}m/s", "C_b", lambda s, g: s.com_speed < FALL_MAX_COM_SPEED)


class Fall(_Phased):
    """``fall``: a protective fall forward or backward that absorbs the impact mostly with the hands.

    Description
        Reads the fall direction from the COM velocity (the trunk's lean when nearly still). Forward: the
        arms swing forward to meet the ground with the elbows slightly bent, the knees flex (lowering the
        hips), the head is lifted. Backward: the character sits back (hips and knees flex, lowering the
        pelvis), the trunk curls, the arms reach back and the chin is tucked so the head stays off the
        floor while the back rolls down. FSM: ``brace`` -> (hands, forearms, pelvis or knees touch)
        ``impact`` with compliant arms that yield and absorb the shock -> (trunk or pelvis touches, or a
        safeguard time) ``settle``: soft servos toward a lying pose until the body is at rest.

    Pre-conditions
        ``C_b``: balance is lost in the sense of the balance controller's failure test (paper 6.1.2: "in
        accordance with those of the balance controller"): the capture point is more than
        ``balance``'s ``capture_tolerance_m`` outside the support, or the trunk tilts more than
        ``balance``'s ``fail_tilt_deg``; and the COM moves faster than ``FALL_MIN_SPEED``. ``R(q)``: upright-ish
        (trunk within ``FALL_MAX_TILT_DEG`` of vertical, not lying, pelvis above ``FALL_MIN_PELVIS_FRAC`` of
        its standing height). ``C_e``: neither trunk nor pelvis
        touches anything yet. Weight 8: a protective step (``stand-to-step``, weight ~12) outranks it
        wherever its own pre-conditions say a step can still help; fall wins the arbitration after
        balance's (or the step's) failure when no step can.

    Post-conditions
        Lying (trunk near horizontal, trunk or pelvis on the ground) and at rest: |COM velocity| <
        ``REST_COM_SPEED``, mean joint speed < ``REST_JOINT_SPEED``. Then ``default`` takes over.

    Expected performance (failure test)
        Fails if the head strikes the ground while no arm, leg, trunk or pelvis touches it (a head-first
        impact: the protective reaction did not work), if the body turns upside down, if the COM moves
        faster than ``FALL_MAX_COM_SPEED`` (thrown rather than fallen), or after ``FALL_TIME_BUDGET_S``.

    Parameters
        Keyframes ``FWD_*_DEG`` and ``BACK_*_DEG`` (brace / impact / settle), gain tables
        ``BRACE_GAINS`` / ``IMPACT_GAINS`` / ``SETTLE_GAINS``, ``IMPACT_SAFEGUARD_S``, ``BRACE_SAFEGUARD_S``.
        ``evaluate fall`` starts from standing tipped ``FALL_NOMINAL_PITCH_DEG`` forward (feet flat).

    Source
        Paper section 6.1.2 (falling), Figs. 3-4 (balance -> fall -> default).
    """

    name = "fall"
    weight = 8
    time_budget_s = FALL_TIME_BUDGET_S
    eval_horizon_s = FALL_TIME_BUDGET_S
    pre = balance_lost & com_moving & upright_ish & not_landed & pelvis_up
    post = lying_at_rest
    perf = no_head_first_impact & not_inverted & fall_speed_ok

    @classmethod
    def nominal_start(cls, kind: str) -> StartSpec:
        from stuntman.sim.world import CharacterConfig

        return StartSpec(CharacterConfig(kind=kind, name="c0", pose=FALL_NOMINAL_POSE_DEG,
                                         pitch_deg=FALL_NOMINAL_PITCH_DEG))

    def __init__(self, info):
        super().__init__(info)
        self._setup()
        self.direction = 1.0

    def on_activate(self, s) -> None:
        super().on_activate(s)
        self.direction = _fall_direction(s)
        self._enter(s, "brace", f"falling {'forward' if self.direction > 0 else 'backward'}")

    def _frames(self):
        if self.direction > 0:
            return FWD_BRACE_DEG, FWD_IMPACT_DEG, FWD_SETTLE_DEG
        return BACK_BRACE_DEG, BACK_IMPACT_DEG, BACK_SETTLE_DEG

    def step(self, s) -> Command:
        brace, impact, settle = self._frames()
        if self.phase == "brace":
            protective = ARM_BODIES + LEG_BODIES + (("pelvis",) if self.direction < 0 else ())
            if _touching(s, protective):
                self._enter(s, "impact", "protective contact with the ground")
            elif _touching(s, TRUNK_BODIES + HEAD_BODIES):
                self._enter(s, "settle", "trunk or head on the ground")
            elif s.t - self.t_phase > BRACE_SAFEGUARD_S:
                self._enter(s, "settle", "safeguard: no contact")
        if self.phase == "impact":
            if _touching(s, ("torso",)) or s.lying:
                self._enter(s, "settle", "trunk on the ground")
            elif s.t - self.t_phase > IMPACT_SAFEGUARD_S:
                self._enter(s, "settle", "safeguard after impact")
        if self.phase == "brace":
            return self._cmd(self._pose(brace), BRACE_GAINS)
        if self.phase == "impact":
            return self._cmd(self._pose(impact), IMPACT_GAINS)
        return self._cmd(self._pose(settle), SETTLE_GAINS)


# ============================================================================================================
# dive
# ============================================================================================================
DIVE_TIME_BUDGET_S = 6.0
DIVE_MAX_BACK_TILT_DEG = 30.0  # trunk leaning back beyond this: the dive has turned into a backward fall
CROUCH_KNEE_DEG = 20.0  # crouch -> launch once both knees are bent this far ...
CROUCH_SAFEGUARD_S = 0.8  # ... or after this long
CROUCH_RAMP_S = 0.4  # the crouch targets move from the standing posture to DIVE_CROUCH_DEG over this time
LEAN_CAPTURE_M = 0.25  # lean -> launch once the capture point is this far past the toe line (moving forward) ...
LEAN_COP_HEEL_M = 0.015  # while leaning, the ankles put the centre of pressure this far in front of the heels
LEGS_EXTENDED_DEG = 10.0  # launch -> flight also when knees and hips are straighter than this (and a
LAUNCH_TILT_MIN_S = 0.15  # forward lean of LAUNCH_TILT_DEG), after at least this long pushing
LEAN_SAFEGUARD_S = 1.5  # ... or after this long
LAUNCH_MIN_S = 0.1  # the feet must push at least this long before a lift-off counts
LAUNCH_TILT_DEG = 45.0  # launch -> flight when the feet leave the ground or the trunk leans this far forward
LAUNCH_SAFEGUARD_S = 0.5
FLIGHT_SAFEGUARD_S = 1.2
LAND_SAFEGUARD_S = 0.8
REACH_AHEAD_DEG = 25.0  # in flight the arms point this far ahead of straight down (world frame)
REACH_MAX_DEG = 170.0

DIVE_CROUCH_DEG = {"waist_flexion": 15.0, "neck_flexion": -20.0, "shoulder_flexion": 70.0, "elbow_flexion": 20.0,
                   "hip_flexion": 35.0, "knee_flexion": 30.0, "ankle_dorsiflexion": 20.0}
DIVE_LAUNCH_DEG = {"waist_flexion": 10.0, "neck_flexion": -30.0, "head_flexion": -10.0, "shoulder_flexion": 150.0,
                   "elbow_flexion": 10.0, "hip_flexion": -10.0, "knee_flexion": 0.0, "ankle_dorsiflexion": -40.0}
DIVE_FLIGHT_DEG = {"waist_flexion": 0.0, "neck_flexion": -35.0, "head_flexion": -15.0, "shoulder_flexion": 110.0,
                   "elbow_flexion": 15.0, "hip_flexion": 0.0, "knee_flexion": 10.0, "ankle_dorsiflexion": -30.0}
DIVE_LAND_DEG = {"waist_flexion": 0.0, "neck_flexion": -35.0, "head_flexion": -15.0, "shoulder_flexion": 110.0,
                 "elbow_flexion": 90.0, "hip_flexion": 0.0, "knee_flexion": 15.0, "ankle_dorsiflexion": -30.0}
DIVE_SETTLE_DEG = FWD_SETTLE_DEG

DIVE_CROUCH_GAINS = (GainRow("*", 1.5, 0.15), GainRow("ankle_dorsiflexion", 2.0, 0.10))
DIVE_LEAN_GAINS = (GainRow("*", 2.0, 0.15), GainRow("ankle_dorsiflexion", 2.0, 0.10))
DIVE_LAUNCH_GAINS = (GainRow("*", 4.0, 0.12), GainRow("shoulder_flexion", 2.0, 0.12))
DIVE_FLIGHT_GAINS = (GainRow("*", 2.0, 0.12), GainRow("shoulder_flexion", 3.0, 0.12))
DIVE_LAND_GAINS = IMPACT_GAINS
DIVE_SETTLE_GAINS = SETTLE_GAINS


def _trunk_pitch(s) -> float:
    """Forward lean of the trunk's long axis from vertical (rad; > 0 toward +x, the facing direction)."""
    up = s.trunk_up
    return math.atan2(float(up[0]), float(up[2]))


standing = Condition("standing", "C_b", lambda s, g: s.standing)
not_falling_back = Condition(f"trunk_back_lean<{DIVE_MAX_BACK_TILT_DEG:g}deg", "R(q)",
                             lambda s, g: _trunk_pitch(s) > -math.radians(DIVE_MAX_BACK_TILT_DEG)
                             and s.orientation != "supine")
LANDED_MAX_SINK_SPEED = 0.3  # m/s: the COM no longer drops faster than this: the impact has been absorbed
LANDED_MAX_PELVIS_FRAC = 0.5  # of the standing pelvis height: the body is down, not still on its knees or feet


class Dive(_Phased):
    """``dive``: on command, a forward lunge-dive from standing onto the hands, ending prone on the ground.

    Description
        FSM: ``crouch`` (hips, knees and ankles flex, trunk leans forward, arms swing back) -> (both knees
        bent ``CROUCH_KNEE_DEG``) ``launch`` (hips, knees and ankles extend hard, arms swing forward and up,
        head up) -> (both feet off the ground, or the trunk leans ``LAUNCH_TILT_DEG`` forward) ``flight``:
        the arms track the ground, pointing ``REACH_AHEAD_DEG`` ahead of straight down whatever the trunk's
        pitch, elbows slightly bent, body straight -> (hands or forearms touch) ``land``: compliant arms
        yield and lower the chest -> (trunk on the ground) ``settle``: soft servos toward a prone lying pose
        until at rest. Each phase has a safeguard time.

    Pre-conditions
        ``R(q_t)``: the user commanded ``dive``. ``C_b``: balanced standing (``Sensors.standing``: feet on
        the ground, COM over the support, trunk within 20 deg, pelvis high, COM speed < 0.3 m/s, only the
        feet touching); paper 6.3: "an upright position and little movement of the center of mass".

    Post-conditions
        Landed (paper Fig. 4: dive -> default -> kneel): prone (face down) and lying (``Sensors.lying``); the
        hands took the impact (the forearms touched the ground in flight before trunk or head did: the FSM
        recorded that sensed contact); the trunk or pelvis is on the ground; the pelvis is below
        ``LANDED_MAX_PELVIS_FRAC`` of its standing height; and the COM no longer sinks faster than
        ``LANDED_MAX_SINK_SPEED`` (the impact has been absorbed). The body need not be at rest yet: ``default``
        relaxes it while it comes to rest, and ``kneel`` takes over once lying prone at rest.

    Expected performance (failure test)
        Fails if the trunk leans back more than ``DIVE_MAX_BACK_TILT_DEG`` or the body ends supine (pushed
        back, the dive became a backward fall: ``fall`` can take over), on a head-first impact, if the body
        turns upside down, or after ``DIVE_TIME_BUDGET_S``.

    Parameters
        Keyframes ``DIVE_*_DEG``, gain tables ``DIVE_*_GAINS``, phase triggers ``CROUCH_KNEE_DEG``,
        ``LAUNCH_TILT_DEG``, ``REACH_AHEAD_DEG``, the ``*_SAFEGUARD_S`` times; landing test
        ``LANDED_MAX_SINK_SPEED``, ``LANDED_MAX_PELVIS_FRAC``.

    Source
        Paper section 6.3 (dive; Fig. 10) and Fig. 4 / section 7 (balance -> dive -> default -> kneel).
    """

    name = "dive"
    weight = 10
    time_budget_s = DIVE_TIME_BUDGET_S
    eval_horizon_s = DIVE_TIME_BUDGET_S
    pre = C.commanded("dive") & standing
    perf = not_falling_back & no_head_first_impact & not_inverted

    @classmethod
    def nominal_start(cls, kind: str) -> StartSpec:
        from stuntman.control.controller import Goal
        from stuntman.sim.world import CharacterConfig

        return StartSpec(CharacterConfig(kind=kind, name="c0"), goal=Goal("dive"))

    def __init__(self, info):
        super().__init__(info)
        self._setup()
        self.i_knee = [self.idx["knee_flexion_l"], self.idx["knee_flexion_r"]]
        self.i_shoulder = [self.idx["shoulder_flexion_l"], self.idx["shoulder_flexion_r"]]
        self.i_hip = [self.idx["hip_flexion_l"], self.idx["hip_flexion_r"]]
        self.i_ankle = [self.idx["ankle_dorsiflexion_l"], self.idx["ankle_dorsiflexion_r"]]
        self._target = np.zeros(info.nu)
        self.hands_first = False  # the hands (forearms) touched the ground before trunk, head or legs
        # landed (paper Fig. 4: dive -> default): the hands took the impact, then the trunk came down
        # and the fall is arrested; ``default`` then relaxes the body while it comes to rest
        hands_took_impact = Condition("hands_took_the_impact", "C_e", lambda s, g: self.hands_first)
        self.post = (Condition("prone", "R(q)", lambda s, g: s.orientation == "prone")
                     & Condition("lying", "C_e", lambda s, g: s.lying)
                     & hands_took_impact
                     & Condition("trunk_or_pelvis_on_ground", "C_e", lambda s, g: _touching(s, TRUNK_BODIES))
                     & Condition(f"pelvis<{LANDED_MAX_PELVIS_FRAC:g}xstanding", "R(q)",
                                 lambda s, g: s.pelvis_height < LANDED_MAX_PELVIS_FRAC
                                 * s.info.standing_pelvis_height_m)
                     & Condition(f"com_sink_speed<{LANDED_MAX_SINK_SPEED:g}m/s", "C_b",
                                 lambda s, g: float(s.com_vel[2]) > -LANDED_MAX_SINK_SPEED))

    def on_activate(self, s) -> None:
        super().on_activate(s)
        self._q0 = np.array(s.q)
        self.hands_first = False
        self._enter(s, "crouch", "dive commanded")

    def _transitions(self, s) -> None:
        dt = s.t - self.t_phase
        if self.phase == "crouch":
            if (min(s.q[i] for i in self.i_knee) > math.radians(CROUCH_KNEE_DEG) and s.feet_on_ground
                    and dt >= CROUCH_RAMP_S):
                self._enter(s, "lean", "knees bent")
            elif dt > CROUCH_SAFEGUARD_S:
                self._enter(s, "lean", "safeguard")
        elif self.phase == "lean":
            omega = math.sqrt(GRAVITY / max(float(s.com[2]), 0.05))
            capture_x = float(s.com[0]) + float(s.com_vel[0]) / omega - float(s.ankle_mid[0])
            if s.feet_on_ground and capture_x > self.info.foot_toe_x + LEAN_CAPTURE_M and s.com_vel[0] > 0:
                self._enter(s, "launch", "capture point past the toes")
            elif dt > LEAN_SAFEGUARD_S:
                self._enter(s, "launch", "safeguard")
        elif self.phase == "launch":
            if not (s.foot_contact["l"] or s.foot_contact["r"]) and dt > LAUNCH_MIN_S:
                self._enter(s, "flight", "feet off the ground")
            elif (_trunk_pitch(s) > math.radians(LAUNCH_TILT_DEG) and dt > LAUNCH_TILT_MIN_S
                  and max(s.q[i] for i in self.i_knee + self.i_hip) < math.radians(LEGS_EXTENDED_DEG)):
                self._enter(s, "flight", "legs extended, trunk leans forward")
            elif dt > LAUNCH_SAFEGUARD_S:
                self._enter(s, "flight", "safeguard")
        if self.phase == "flight":
            if _touching(s, ARM_BODIES):
                self.hands_first = not _touching(s, TRUNK_BODIES + HEAD_BODIES)
                self._enter(s, "land", "hands on the ground")
            elif _touching(s, TRUNK_BODIES + HEAD_BODIES + LEG_BODIES):
                self._enter(s, "settle", "body on the ground")
            elif s.t - self.t_phase > FLIGHT_SAFEGUARD_S:
                self._enter(s, "settle", "safeguard")
        if self.phase == "land":
            if _touching(s, ("torso",)) or s.lying:
                self._enter(s, "settle", "trunk on the ground")
            elif s.t - self.t_phase > LAND_SAFEGUARD_S:
                self._enter(s, "settle", "safeguard")

    def _ankles_cop(self, s, t: np.ndarray, rows, cop: float | None) -> None:
        """Ankle targets that realise a centre of pressure ``cop`` (m ahead of the ankles; None: balance's
        ankle strategy, which holds the COM just ahead of the ankles), clamped inside the feet."""
        if cop is None:
            dx = float(s.com[0]) - float(s.ankle_mid[0])
            cop = dx + _BALANCE.cop_kx_m_per_m * (dx - _BALANCE.ref_ahead_m) + _BALANCE.cop_kv_s * float(s.com_vel[0])
        cop = min(self.info.foot_toe_x - LEAN_COP_HEEL_M, max(self.info.foot_heel_x + LEAN_COP_HEEL_M, cop))
        tau = -0.5 * self.info.mass_kg * GRAVITY * cop  # per ankle; a COP ahead of the ankle needs plantarflexion
        kp, kv = self._gains(rows)
        for i in self.i_ankle:
            t[i] = torque_target(s.q[i], s.qd[i], tau, kp[i], kv[i])

    def step(self, s) -> Command:
        self._transitions(s)
        p = self.phase
        if p == "crouch":
            a = min(1.0, (s.t - self.t_phase) / CROUCH_RAMP_S)
            t = self._target
            t[:] = self._q0 + a * (self._pose(DIVE_CROUCH_DEG) - self._q0)
            self._ankles_cop(s, t, DIVE_CROUCH_GAINS, None)
            return self._cmd(t, DIVE_CROUCH_GAINS)
        if p == "lean":  # the ankles tip the body forward: COP just in front of the heels, feet flat
            t = self._target
            t[:] = self._pose(DIVE_CROUCH_DEG)
            self._ankles_cop(s, t, DIVE_LEAN_GAINS, self.info.foot_heel_x + LEAN_COP_HEEL_M)
            return self._cmd(t, DIVE_LEAN_GAINS)
        if p == "launch":
            return self._cmd(self._pose(DIVE_LAUNCH_DEG), DIVE_LAUNCH_GAINS)
        if p in ("flight", "land"):
            t = self._target
            t[:] = self._pose(DIVE_FLIGHT_DEG if p == "flight" else DIVE_LAND_DEG)
            reach = min(math.radians(REACH_MAX_DEG), _trunk_pitch(s) + math.radians(REACH_AHEAD_DEG))
            for i in self.i_shoulder:
                t[i] = reach
            return self._cmd(t, DIVE_FLIGHT_GAINS if p == "flight" else DIVE_LAND_GAINS)
        return self._cmd(self._pose(DIVE_SETTLE_DEG), DIVE_SETTLE_GAINS)
