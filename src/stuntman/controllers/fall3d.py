"""``fall`` on the 3D skeleton: a protective fall in any direction (paper 6.1.2, Fig. 6).

One controller class, ``Fall3D`` (name ``fall``, character ``skeleton3d``); the planar ``fall`` lives in
``falling.py``. It is a short state-triggered FSM: every phase change is triggered by a sensed contact or
trunk state; time only bounds a phase as a safeguard.

Geometry used by the arm reach (verified against the model): with the torso frame x forward, y left, z up,
the upper arm of side s (+1 left, -1 right) at shoulder flexion a and abduction b points along
``(cos b sin a, s sin b, -cos b cos a)``; flexion is applied first (nearer the trunk). Sign conventions
(``characters.joints``): positive = the named motion; ``neck_flexion`` > 0 tucks the chin;
``neck_lateral`` / ``waist_lateral`` > 0 bend to the left; ``waist_rotation`` > 0 turns the chest to the
left; ``wrist_flexion`` < 0 extends the wrist.
"""

from __future__ import annotations

import math

import numpy as np

from stuntman.control.conditions import Condition
from stuntman.control.controller import Command, Controller, GainRow, StartSpec, gain_vectors
from stuntman.controllers.balance import BalanceParams

# --- body groups (skeleton3d body names) ----------------------------------------------------------------
HAND_BODIES = ("hand_l", "hand_r")
ARM_BODIES = HAND_BODIES + ("forearm_l", "forearm_r", "upper_arm_l", "upper_arm_r")
HEAD_BODIES = ("head",)
TRUNK_BODIES = ("torso", "pelvis")
LEG_BODIES = ("thigh_l", "thigh_r", "shank_l", "shank_r")

# --- conditions' thresholds -----------------------------------------------------------------------------
FALL_MIN_SPEED = 0.15  # m/s: the COM must be moving (paper 3)
FALL_MAX_TILT_DEG = 75.0  # beyond this the body is nearly down: too late for a protective reaction
FALL_MIN_PELVIS_FRAC = 0.3  # of the standing pelvis height: below it the body is already down
FALL_MAX_COM_SPEED = 6.0  # m/s: faster than this (thrown, not fallen) the arms cannot absorb the impact
FALL_TIME_BUDGET_S = 5.0
REST_COM_SPEED = 0.08  # m/s: post-condition "at rest" on the ground
REST_JOINT_SPEED = 0.5  # rad/s, mean |qd|

# --- direction of the fall ------------------------------------------------------------------------------
FALL_DIR_MIN_SPEED = 0.1  # m/s: below this the direction comes from the trunk's lean instead
SIDE_WEIGHT_MIN = 0.25  # |sin(direction)| below this: no sideways component in the posture blend

# --- arm reach (world frame) ----------------------------------------------------------------------------
REACH_AHEAD_DEG = 30.0  # the arms point this far from straight down toward the fall direction
BACK_REACH_AHEAD_DEG = 35.0  # backward: the arms reach down and back behind the hips
REACH_SPREAD_DEG = 15.0  # forward falls: each arm points this far out to its own side (hands apart)
FAR_ARM_FORWARD = 0.8  # sideways falls: the arm away from the fall reaches forward across by this share
ELBOW_BRACE_DEG = 15.0  # elbows slightly bent while reaching
ELBOW_IMPACT_DEG = 35.0  # ... and yield to this after touch-down
PRONATION_DEG = 70.0  # forearms turned so the palms face the ground in forward and sideways falls
WRIST_EXTENSION_DEG = -35.0  # wrists extended (heel of the hand first)
SHOULDER_FLEX_RANGE_DEG = (-60.0, 175.0)
SHOULDER_ABD_RANGE_DEG = (-25.0, 120.0)

# --- posture keyframes (deg); arms come from the reach above -------------------------------------------
# (the neck and head come from the head protection below)
# forward: knees and hips flex (lowering the body onto the knees)
FWD_BRACE_DEG = {"waist_flexion": 10.0, "hip_flexion": 20.0, "knee_flexion": 30.0, "ankle_dorsiflexion": 0.0}
# sideways, to the left (mirrored for the right): legs stay nearly straight, so the hands land before the
# hip; chest turned a little toward the fall so both hands can reach
SIDE_LEFT_BRACE_DEG = {"waist_flexion": 10.0, "waist_lateral": -15.0, "waist_rotation": 15.0,
                       "hip_flexion": 10.0, "knee_flexion": 15.0, "ankle_dorsiflexion": 5.0}
# backward: sit back (hips and knees flex, lowering the pelvis), trunk curled
BACK_BRACE_DEG = {"waist_flexion": 35.0, "hip_flexion": 80.0, "knee_flexion": 100.0, "ankle_dorsiflexion": 15.0}
# settle on the ground: soft, slightly flexed
SETTLE_DEG = {"waist_flexion": 10.0, "hip_flexion": 20.0, "knee_flexion": 30.0, "shoulder_flexion": 30.0,
              "shoulder_abduction": 30.0, "elbow_flexion": 40.0}
# settle face down: the arms slide out forward and to the sides, so the chest comes down onto the floor
SETTLE_PRONE_DEG = {"waist_flexion": 0.0, "hip_flexion": 0.0, "knee_flexion": 20.0, "shoulder_flexion": 150.0,
                    "shoulder_abduction": 40.0, "elbow_flexion": 30.0, "ankle_dorsiflexion": -20.0}
SETTLE_PRONE_COS = -0.3  # the chest faces down (trunk anterior axis z below this): prone settle
# settle while still sitting up on the ground (pelvis down, trunk upright): lie back
RECLINE_DEG = {"waist_flexion": -20.0, "hip_flexion": 30.0, "knee_flexion": 30.0, "shoulder_flexion": 90.0,
               "shoulder_abduction": 20.0, "elbow_flexion": 30.0}
RECLINE_MAX_TILT_DEG = 45.0  # trunk closer to vertical than this while the pelvis is down: recline

# --- head protection, closed loop on the trunk's orientation (all phases) ---------------------------------
# the face turned up (falling backward / supine): chin tucked; face down (forward / prone): head lifted;
# one side down: head bent toward the upper side. Full effect once the axis is HEAD_FULL_COS from level.
NECK_TUCK_DEG = 45.0
HEAD_TUCK_DEG = 20.0
NECK_LIFT_DEG = -35.0
HEAD_LIFT_DEG = -15.0
NECK_LATERAL_DEG = 40.0
HEAD_FULL_COS = 0.4

BRACE_GAINS = (GainRow("*", 2.0, 0.12), GainRow("shoulder_flexion", 3.0, 0.12),
               GainRow("shoulder_abduction", 3.0, 0.12), GainRow("elbow_flexion", 2.0, 0.12),
               GainRow("neck_flexion", 4.0, 0.15), GainRow("neck_lateral", 4.0, 0.15),
               GainRow("head_flexion", 4.0, 0.15))
# falling backward the legs give way softly (a controlled sit), instead of folding under the body
BACK_BRACE_GAINS = (GainRow("*", 2.0, 0.12), GainRow("shoulder_flexion", 3.0, 0.12),
                    GainRow("shoulder_abduction", 3.0, 0.12), GainRow("elbow_flexion", 2.0, 0.12),
                    GainRow("hip_flexion", 1.0, 0.12), GainRow("knee_flexion", 1.0, 0.12),
                    GainRow("ankle_dorsiflexion", 1.0, 0.12),
                    GainRow("neck_flexion", 4.0, 0.15), GainRow("neck_lateral", 4.0, 0.15),
                    GainRow("head_flexion", 4.0, 0.15))
BACK_COS = -0.5  # cos(fall direction) below this: a backward fall (back brace gains)
IMPACT_GAINS = (GainRow("*", 1.0, 0.10), GainRow("shoulder_flexion", 1.0, 0.10),
                GainRow("shoulder_abduction", 1.0, 0.10), GainRow("elbow_flexion", 0.6, 0.10),
                GainRow("wrist_flexion", 0.5, 0.05), GainRow("wrist_deviation", 0.5, 0.05),
                GainRow("neck_flexion", 4.0, 0.15), GainRow("neck_lateral", 4.0, 0.15),
                GainRow("head_flexion", 4.0, 0.15))
SETTLE_GAINS = (GainRow("*", 0.5, 0.10), GainRow("neck_flexion", 2.0, 0.12), GainRow("neck_lateral", 2.0, 0.12),
                GainRow("head_flexion", 2.0, 0.12))

IMPACT_SAFEGUARD_S = 0.8  # s after the first protective contact the settle phase starts at the latest
BRACE_SAFEGUARD_S = 1.5  # s without any contact: settle anyway

# evaluate's nominal start: standing, tipped forward past the toes (feet flat); variants tip other ways
FALL_NOMINAL_TIP_DEG = 15.0
FALL_NOMINAL_POSE_DEG = {"ankle_dorsiflexion": 5.0, "knee_flexion": 5.0, "shoulder_abduction": 11.0,
                         "elbow_flexion": 12.0}


# --- sensing helpers --------------------------------------------------------------------------------------
def _touching(s, bodies: tuple[str, ...]) -> bool:
    idx = s.character.body_index
    bc = s.body_contact
    return any(bc[idx[b]] for b in bodies)


def _mean_joint_speed(s) -> float:
    return float(np.mean(np.abs(s.qd)))


def _head_only_impact(s) -> bool:
    """The head touches the ground while no arm, trunk or pelvis does (a head-first impact)."""
    return _touching(s, HEAD_BODIES) and not _touching(s, ARM_BODIES) and not _touching(s, TRUNK_BODIES)


def fall_direction(s) -> float:
    """Direction of the fall (rad) in the heading frame: 0 forward, +pi/2 to the left. From the
    horizontal COM velocity, or, when the COM is nearly still, from the trunk's lean."""
    vx, vy = float(s.com_vel[0]), float(s.com_vel[1])
    if math.hypot(vx, vy) < FALL_DIR_MIN_SPEED:
        up = s.trunk_up
        vx, vy = float(up[0]), float(up[1])
    return _wrap(math.atan2(vy, vx) - s.heading)


def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


# --- named conditions -------------------------------------------------------------------------------------
_BALANCE = BalanceParams()  # balance's values this module shares (its defaults; move into this controller's params when converting it)
balance_lost = (Condition(f"capture_point_outside_support(margin<-{_BALANCE.capture_tolerance_m:g}m)", "C_b",
                          lambda s, g: s.capture_margin < -_BALANCE.capture_tolerance_m)
                | Condition(f"com_outside_support(margin<-{_BALANCE.com_tolerance_m:g}m)", "C_b",
                            lambda s, g: s.support_margin < -_BALANCE.com_tolerance_m)
                | Condition(f"trunk_tilt>{_BALANCE.fail_tilt_deg:g}deg", "R(q)",
                            lambda s, g: s.trunk_tilt > math.radians(_BALANCE.fail_tilt_deg)))
com_moving = Condition(f"|com_vel|>{FALL_MIN_SPEED:g}m/s", "C_b", lambda s, g: s.com_speed > FALL_MIN_SPEED)
not_down = (Condition(f"trunk_tilt<{FALL_MAX_TILT_DEG:g}deg", "R(q)",
                      lambda s, g: s.trunk_tilt < math.radians(FALL_MAX_TILT_DEG))
            & Condition("not_lying", "C_e", lambda s, g: not s.lying)
            & Condition(f"pelvis>{FALL_MIN_PELVIS_FRAC:g}xstanding", "R(q)",
                        lambda s, g: s.pelvis_height > FALL_MIN_PELVIS_FRAC * s.info.standing_pelvis_height_m))
trunk_free = Condition("trunk_and_pelvis_free", "C_e", lambda s, g: not _touching(s, TRUNK_BODIES))

lying_at_rest = (Condition("lying", "C_e", lambda s, g: s.lying)
                 & Condition(f"|com_vel|<{REST_COM_SPEED:g}m/s", "C_b", lambda s, g: s.com_speed < REST_COM_SPEED)
                 & Condition(f"mean|qd|<{REST_JOINT_SPEED:g}rad/s", "R(q)",
                             lambda s, g: _mean_joint_speed(s) < REST_JOINT_SPEED))

no_head_first_impact = Condition("no_head_first_impact", "C_e", lambda s, g: not _head_only_impact(s))
not_inverted = Condition("not_inverted", "R(q)", lambda s, g: s.orientation != "inverted")
speed_ok = Condition(f"|com_vel|<{FALL_MAX_COM_SPEED:g}m/s", "C_b", lambda s, g: s.com_speed < FALL_MAX_COM_SPEED)


def _mirror(deg: dict[str, float]) -> dict[str, float]:
    """Left-right mirror of a posture: lateral and rotation joints change sign, sided entries swap."""
    out = {}
    for k, v in deg.items():
        if k.endswith("_l"):
            out[k[:-2] + "_r"] = v
        elif k.endswith("_r"):
            out[k[:-2] + "_l"] = v
        elif k.split("_")[-1] in ("lateral", "rotation"):
            out[k] = -v
        else:
            out[k] = v
    return out


class Fall3D(Controller):
    """``fall`` (skeleton3d): a protective fall in any direction that takes the impact on the hands.

    Description
        Reads the direction of the fall from the horizontal COM velocity in the heading frame (the trunk's
        lean when nearly still) and keeps tracking it until the first touch-down. The posture is a blend of
        three keyframes weighted by the direction's forward, backward and sideways components: forward, the
        knees and hips flex and the head is lifted; sideways, the legs stay nearly straight (so the hands
        land before the hip), the chest turns toward the fall and the head bends away from it; backward,
        the character sits back (hips and knees flex, lowering the pelvis), curls the trunk and tucks the
        chin. The arms are placed in closed loop: each tick the shoulder angles that point each arm
        ``REACH_AHEAD_DEG`` from straight down toward the fall direction (in the world frame) are solved
        from the torso's orientation, so the hands meet the ground whatever the trunk's tilt; elbows
        slightly bent, forearms pronated, wrists extended; the arm away from a sideways fall reaches
        forward across. The head is protected in closed loop: while falling, chin tucked (neck flexion)
        in proportion to the backward component of the fall, lifted for the forward one, bent away from a
        sideways fall; on the ground, from the trunk's orientation (tucked face up, lifted face down, bent
        toward the upper side). Falling backward the legs give way softly (``BACK_BRACE_GAINS``).
        FSM: ``brace`` -> (hands, arms, legs or, falling backward, the pelvis touch)
        ``impact``: compliant arms that yield to absorb the shock -> (torso on the ground, lying, or a
        safeguard time) ``settle``: soft servos toward a lying pose until at rest (face down the arms slide
        out so the chest comes down, ``SETTLE_PRONE_DEG``; still sitting up, it lies back, ``RECLINE_DEG``).

    Pre-conditions
        ``C_b``: balance is lost in the sense of balance's failure test (paper 6.1.2): the capture point is
        more than ``balance``'s ``capture_tolerance_m`` outside the support, or the COM's projection more than
        ``com_tolerance_m``, or the trunk tilts more than ``fail_tilt_deg``; and the COM
        moves faster than ``FALL_MIN_SPEED``. ``R(q)``: not down yet (trunk within ``FALL_MAX_TILT_DEG`` of
        vertical, not lying, pelvis above ``FALL_MIN_PELVIS_FRAC`` of its standing height).
        ``C_e``: neither trunk nor pelvis touches anything. Weight 8: it wins the arbitration after
        balance's failure (no 3D stepping controller exists); a protective step (~12) would outrank it
        where a step can still help.

    Post-conditions
        Lying (trunk near horizontal, trunk or pelvis on the ground) and at rest: |COM velocity| <
        ``REST_COM_SPEED``, mean joint speed < ``REST_JOINT_SPEED``. It is a transition controller: then
        ``default`` takes over.

    Expected performance (failure test)
        Fails on a head-first impact (the head touches the ground while no hand, arm, trunk or pelvis
        does), if the body turns upside down, if the COM moves faster than ``FALL_MAX_COM_SPEED`` (thrown
        rather than fallen), or after ``FALL_TIME_BUDGET_S``.

    Parameters
        Keyframes ``FWD_BRACE_DEG``, ``SIDE_LEFT_BRACE_DEG`` (mirrored for the right), ``BACK_BRACE_DEG``,
        ``SETTLE_DEG``, ``SETTLE_PRONE_DEG``, ``RECLINE_DEG``; head ``NECK_*_DEG``, ``HEAD_*_DEG``; arm
        reach ``REACH_AHEAD_DEG``, ``BACK_REACH_AHEAD_DEG``, ``REACH_SPREAD_DEG``, ``FAR_ARM_FORWARD``,
        ``ELBOW_*_DEG``, ``PRONATION_DEG``, ``WRIST_EXTENSION_DEG``; gain tables
        ``BRACE_GAINS`` / ``BACK_BRACE_GAINS`` / ``IMPACT_GAINS`` / ``SETTLE_GAINS``; safeguards
        ``BRACE_SAFEGUARD_S``, ``IMPACT_SAFEGUARD_S``. ``evaluate fall`` starts standing, tipped
        ``FALL_NOMINAL_TIP_DEG`` forward (variants ``back``, ``left``, ``right``).

    Source
        Paper section 6.1.2 (falling; Fig. 6, falls in different directions) and Fig. 3 (balance -> fall
        -> default).
    """

    name = "fall"
    weight = 8
    characters = ("skeleton3d",)
    sustaining = False
    time_budget_s = FALL_TIME_BUDGET_S
    eval_horizon_s = FALL_TIME_BUDGET_S
    pre = balance_lost & com_moving & not_down & trunk_free
    post = lying_at_rest
    perf = no_head_first_impact & not_inverted & speed_ok

    @classmethod
    def _tipped(cls, kind: str, pitch: float = 0.0, roll: float = 0.0) -> StartSpec:
        from stuntman.sim.world import CharacterConfig

        return StartSpec(CharacterConfig(kind=kind, name="c0", pose=FALL_NOMINAL_POSE_DEG, pitch_deg=pitch,
                                         roll_deg=roll))

    @classmethod
    def nominal_start(cls, kind: str) -> StartSpec:
        return cls._tipped(kind, pitch=FALL_NOMINAL_TIP_DEG)

    @classmethod
    def start_variants(cls, kind: str) -> dict[str, StartSpec]:
        tip = FALL_NOMINAL_TIP_DEG
        return {"forward": cls._tipped(kind, pitch=tip), "back": cls._tipped(kind, pitch=-tip),
                "left": cls._tipped(kind, roll=-tip), "right": cls._tipped(kind, roll=tip)}

    def __init__(self, info):
        super().__init__(info)
        self.idx = {n: i for i, n in enumerate(info.hinges)}
        self.lo, self.hi = info.range_rad[:, 0], info.range_rad[:, 1]
        self.q_fwd = info.pose_vector(FWD_BRACE_DEG)
        self.q_back = info.pose_vector(BACK_BRACE_DEG)
        self.q_side = {1.0: info.pose_vector(SIDE_LEFT_BRACE_DEG), -1.0: info.pose_vector(_mirror(SIDE_LEFT_BRACE_DEG))}
        self.q_settle = info.pose_vector(SETTLE_DEG)
        self.q_recline = info.pose_vector(RECLINE_DEG)
        self.q_settle_prone = info.pose_vector(SETTLE_PRONE_DEG)
        self.gains = {"brace": gain_vectors(info, BRACE_GAINS), "back-brace": gain_vectors(info, BACK_BRACE_GAINS),
                      "impact": gain_vectors(info, IMPACT_GAINS),
                      "settle": gain_vectors(info, SETTLE_GAINS)}
        self.arm = {side: {j: self.idx[f"{j}_{side}"] for j in
                           ("shoulder_flexion", "shoulder_abduction", "elbow_flexion", "elbow_pronation",
                            "wrist_flexion")} for side in ("l", "r")}
        self.i_neck, self.i_neck_lat, self.i_headf = (self.idx[j] for j in ("neck_flexion", "neck_lateral",
                                                                            "head_flexion"))
        self.target = np.zeros(info.nu)
        self.direction = 0.0
        self.phase = ""
        self.t_phase = 0.0
        self.history: list[tuple[float, str, str]] = []

    # --- FSM ----------------------------------------------------------------------------------------------
    def _enter(self, s, phase: str, why: str) -> None:
        self.phase, self.t_phase = phase, s.t
        self.history.append((round(s.t, 3), phase, why))  # for inspection; the event log has fixed kinds

    def on_activate(self, s) -> None:
        self.history = []
        self.direction = fall_direction(s)
        self._enter(s, "brace", f"falling toward {math.degrees(self.direction):.0f} deg from the heading")

    def _transitions(self, s) -> None:
        if self.phase == "brace":
            backward = math.cos(self.direction) < 0.0
            protective = ARM_BODIES + LEG_BODIES + (("pelvis",) if backward else ())
            if _touching(s, protective):
                self._enter(s, "impact", "protective contact with the ground")
            elif _touching(s, TRUNK_BODIES + HEAD_BODIES):
                self._enter(s, "settle", "trunk or head on the ground")
            elif s.t - self.t_phase > BRACE_SAFEGUARD_S:
                self._enter(s, "settle", "safeguard: no contact")
        if self.phase == "impact":
            if _touching(s, TRUNK_BODIES) or s.lying:
                self._enter(s, "settle", "trunk on the ground")
            elif s.t - self.t_phase > IMPACT_SAFEGUARD_S:
                self._enter(s, "settle", "safeguard after impact")

    # --- targets ------------------------------------------------------------------------------------------
    def _posture(self) -> np.ndarray:
        c, sn = math.cos(self.direction), math.sin(self.direction)
        w_f, w_b = max(c, 0.0), max(-c, 0.0)
        w_s = abs(sn) if abs(sn) > SIDE_WEIGHT_MIN else 0.0
        side = 1.0 if sn >= 0 else -1.0
        total = w_f + w_b + w_s
        return (w_f * self.q_fwd + w_b * self.q_back + w_s * self.q_side[side]) / total

    def _reach(self, s, t: np.ndarray, elbow_deg: float) -> None:
        """Shoulder angles that point each arm toward the ground in the fall direction (world frame)."""
        c, sn = math.cos(self.direction), math.sin(self.direction)
        hc, hs = math.cos(s.heading), math.sin(s.heading)
        backward = c < 0.0
        ahead = math.radians(BACK_REACH_AHEAD_DEG if backward else REACH_AHEAD_DEG)
        x = np.asarray(s.trunk_fwd)
        z = np.asarray(s.trunk_up)
        y = np.cross(z, x)
        for side, sgn in (("l", 1.0), ("r", -1.0)):
            # this arm's reach direction in the heading frame: the fall direction, spread outward; the arm
            # away from a sideways fall reaches forward across instead of pointing into the body
            fx, fy = c, sn
            if sgn * fy < 0.0:
                fx, fy = c + FAR_ARM_FORWARD * abs(sn), fy * (1.0 - FAR_ARM_FORWARD)
            fy += sgn * math.tan(math.radians(REACH_SPREAD_DEG)) * max(c, 0.0)
            norm = math.hypot(fx, fy) or 1.0
            fx, fy = fx / norm, fy / norm
            wx, wy = hc * fx - hs * fy, hs * fx + hc * fy  # world horizontal
            u = np.array([wx * math.sin(ahead), wy * math.sin(ahead), -math.cos(ahead)])
            ux, uy, uz = float(u @ x), float(u @ y), float(u @ z)
            b = math.asin(max(-1.0, min(1.0, sgn * uy)))
            a = math.atan2(ux, -uz)
            a = min(max(a, math.radians(SHOULDER_FLEX_RANGE_DEG[0])), math.radians(SHOULDER_FLEX_RANGE_DEG[1]))
            b = min(max(b, math.radians(SHOULDER_ABD_RANGE_DEG[0])), math.radians(SHOULDER_ABD_RANGE_DEG[1]))
            j = self.arm[side]
            t[j["shoulder_flexion"]] = a
            t[j["shoulder_abduction"]] = b
            t[j["elbow_flexion"]] = math.radians(elbow_deg)
            t[j["elbow_pronation"]] = 0.0 if backward else math.radians(PRONATION_DEG)
            t[j["wrist_flexion"]] = math.radians(WRIST_EXTENSION_DEG)

    def _protect_head(self, s, t: np.ndarray) -> None:
        """While falling, from the fall direction: chin tucked falling backward, head lifted falling forward,
        bent away from a sideways fall. On the ground (settle), from the trunk's orientation: tucked when the
        chest faces up, lifted when it faces down, bent toward the upper side when lying on a side."""
        if self.phase == "settle":
            fwd_z = float(s.trunk_fwd[2])  # > 0: the chest faces up
            up, fwd = s.trunk_up, s.trunk_fwd
            left_z = float(up[0] * fwd[1] - up[1] * fwd[0])  # z of the torso's left axis (up x fwd)
            k = max(-1.0, min(1.0, fwd_z / HEAD_FULL_COS))
            lat = max(-1.0, min(1.0, left_z / HEAD_FULL_COS))
        else:
            k, lat = -math.cos(self.direction), -math.sin(self.direction)
        if k >= 0.0:
            t[self.i_neck], t[self.i_headf] = math.radians(NECK_TUCK_DEG) * k, math.radians(HEAD_TUCK_DEG) * k
        else:
            t[self.i_neck], t[self.i_headf] = -math.radians(NECK_LIFT_DEG) * k, -math.radians(HEAD_LIFT_DEG) * k
        t[self.i_neck_lat] = math.radians(NECK_LATERAL_DEG) * lat

    def step(self, s) -> Command:
        if self.phase == "brace":
            self.direction = fall_direction(s)  # respond to the current fall until the first touch-down
        self._transitions(s)
        t = self.target
        if self.phase == "settle":
            seated = s.trunk_tilt < math.radians(RECLINE_MAX_TILT_DEG)  # down on the ground, trunk upright
            if seated:
                t[:] = self.q_recline
            elif float(s.trunk_fwd[2]) < SETTLE_PRONE_COS:
                t[:] = self.q_settle_prone
            else:
                t[:] = self.q_settle
        else:
            t[:] = self._posture()
            self._reach(s, t, ELBOW_BRACE_DEG if self.phase == "brace" else ELBOW_IMPACT_DEG)
        self._protect_head(s, t)
        np.clip(t, self.lo, self.hi, out=t)
        key = self.phase
        if key == "brace" and math.cos(self.direction) < BACK_COS:
            key = "back-brace"
        kp, kv = self.gains[key]
        return Command("pd", t, kp, kv)
