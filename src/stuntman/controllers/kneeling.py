"""Getting up via kneeling on the planar ``terminator2d``: ``kneel``.

Implemented: ``kneel`` from prone. Work in progress (class present, not registered: ``builtin =
False``): ``kneel-to-stand`` (KneelToStand), which so far reaches a hands-and-feet crouch from the
kneel. Not yet implemented: ``kneel`` from supine (LyingOnBackToKneel). The controller is a closed-loop finite state machine whose
transitions are triggered by sensed contacts, angles and the COM relative to the current support
(knees, feet, hands); elapsed time is only a safeguard (``time_budget_s``). It uses a small planar
forward-kinematics helper (``_Planar``) that turns the hinge angles, the pelvis position and the trunk
orientation into joint positions (hips, knees, ankles, shoulders, hands): proprioception, read from
``Sensors`` only.

The arms are driven as force sources where they carry weight: the hand force that would hold the
shoulders at a height (and over the hands) is mapped to shoulder and elbow torques through the arm's
Jacobian transpose and realised by the servos (target = q + (tau + kv qd) / kp, as ``balance`` does for
the ankles). Every torque is clamped by the actuators to the strength table.

Source: paper Table 1 (LyingOnBellyToKneel), Fig. 4 and
section 6.1 (getting-up controllers whose post-conditions feed the next controller's pre-conditions).
"""

from __future__ import annotations

import math

from stuntman.characters import anthropometry as anth
from stuntman.control import conditions as C
from stuntman.control.controller import Command, Controller, GainRow, Goal, StartSpec, gain_vectors

CONTROL_DT_S = 0.02  # supervisor tick (finite differences of the shoulder position)

# --- poses (degrees; joints not listed are 0) ---------------------------------------------------------
# Lying face down at rest: arms along the trunk, feet pointed (instep on the floor).
PRONE_LYING_DEG = {"ankle_dorsiflexion": -40.0, "elbow_flexion": 10.0}
# Push-up hand placement: elbows up and back, hands on the floor beside the chest.
HANDS_DEG = dict(PRONE_LYING_DEG, shoulder_flexion=-60.0, elbow_flexion=145.0)
# Leg targets while the arms lift the chest: hips and knees fully folded so the pelvis rises over the
# knees and travels back over the heels ("child's pose" on straight arms).
TUCK_DEG = dict(PRONE_LYING_DEG, hip_flexion=125.0, knee_flexion=140.0, waist_flexion=20.0)
# Upright kneeling (the arms hang relaxed in front): the base targets of the rise and of the hold.
KNEEL_DEG = {"hip_flexion": 6.0, "knee_flexion": 104.0, "ankle_dorsiflexion": -40.0,
             "shoulder_flexion": 20.0, "elbow_flexion": 20.0}

# --- gains (per N m of strength) --------------------------------------------------------------------
STIFF = (GainRow("*", 4.0, 0.15),)
SOFT = (GainRow("*", 1.0, 0.10),)

# --- kneel: push-up and tuck ------------------------------------------------------------------------
HANDS_MIN_S = 0.3  # the arms need this long to fold before the hands can be judged placed
SHOULDER_HEIGHT_M = 0.60  # shoulder height the arms servo to while they carry the chest
ARM_FZ_BIAS_N = 250.0  # vertical hand force (both hands) before feedback
ARM_KZ_N_PER_M = 1500.0  # per m of shoulder height error
ARM_DZ_NS_PER_M = 150.0  # per m/s of shoulder vertical speed
ARM_FZ_MAX_N = 500.0
ARM_KX_N_PER_M = 1500.0  # horizontal: shoulders toward a point HANDS_AHEAD_M behind the hands
ARM_DX_NS_PER_M = 150.0
HANDS_AHEAD_M = 0.15  # the hands stay this far ahead of the shoulders (the arms push the body back)
ARM_FRICTION_USE = 0.6  # |Fx| <= this x Fz (floor friction is 1.0)
TUCK_HIP_BEHIND_KNEE_M = 0.20  # pelvis this far behind the knees: the tuck is done
TUCK_DONE_COM_SPEED = 0.1  # m/s

# --- kneel: rise and hold on the knees ---------------------------------------------------------------
RISE_RATE_RAD_S = 1.0  # the desired trunk pitch goes to upright at this rate
COM_BEHIND_KNEE_M = 0.05  # reference: the COM this far behind the knee joints (inside knee..toes)
KNEE_KX_RAD_PER_M = 2.0  # knee target offset per m of COM error (COM too far back -> extend)
KNEE_KV_RAD_S_PER_M = 0.5  # per m/s of COM velocity
KNEE_MIN_DEG, KNEE_MAX_DEG = 85.0, 140.0
RISE_ARM_KZ_N_PER_M = 1500.0  # the arms only push while the shoulders are below SHOULDER_HEIGHT_M
HANDS_OFF_COM_BEHIND_KNEE_M = 0.02  # release the hands once the COM is this far behind the knees ...
HANDS_OFF_TRUNK_DEG = 40.0  # ... and the trunk is within this of vertical

# --- kneel: conditions -------------------------------------------------------------------------------
LYING_PELVIS_MAX_M = 0.35  # pelvis below this (with the head or trunk down) counts as lying
PROP_BODIES = ("forearm_l", "forearm_r", "thigh_l", "thigh_r", "shank_l", "shank_r")  # non-foot supports
PROPPED_COM_SPEED = 0.1  # m/s: propped on the limbs, the body counts as at rest below this COM speed
KNEEL_TILT_DEG = 20.0
KNEEL_COM_SPEED = 0.1  # m/s
FAIL_TILT_DEG = 75.0  # on the knees (after the hands left), the trunk falls beyond this: failure


class _Planar:
    """Planar forward kinematics of ``terminator2d`` from the sensors (segment lengths from the
    anthropometric table scaled to the character's height). ``points(s)`` returns x, z of the hips,
    knees, ankles, shoulder, elbows and hands and the trunk pitch (rad, + forward)."""

    def __init__(self, info):
        sh = info.height_m / anth.REFERENCE_HEIGHT_M
        seg = anth.SEGMENTS
        self.thigh = seg["thigh"].length_m * sh
        self.shank = seg["shank"].length_m * sh
        self.upper_arm = seg["upper_arm"].length_m * sh
        self.forearm = (seg["forearm"].length_m + 0.9 * seg["hand"].length_m) * sh  # to the palm
        self.omph = seg["lower_trunk"].length_m * sh
        self.shoulder = (seg["mid_trunk"].length_m + seg["upper_trunk"].length_m) * sh \
            - anth.SHOULDER_DROP_FRAC * info.height_m
        self.idx = {n: i for i, n in enumerate(info.hinges)}

    def trunk_pitch(self, s) -> float:
        up = s.trunk_up
        return math.atan2(float(up[0]), float(up[2]))

    def points(self, s) -> dict:
        q, i = s.q, self.idx
        pt = self.trunk_pitch(s)
        p = pt - float(q[i["waist_flexion"]])
        hx, hz = float(s.root_pos[0]), float(s.root_pos[2])
        out = {"hip": (hx, hz), "trunk_pitch": pt}
        ox, oz = hx + self.omph * math.sin(p), hz + self.omph * math.cos(p)
        sx, sz = ox + self.shoulder * math.sin(pt), oz + self.shoulder * math.cos(pt)
        out["shoulder"] = (sx, sz)
        for side in "lr":
            a = p - float(q[i[f"hip_flexion_{side}"]])
            kx, kz = hx - self.thigh * math.sin(a), hz - self.thigh * math.cos(a)
            b = a + float(q[i[f"knee_flexion_{side}"]])
            out[f"knee_{side}"] = (kx, kz)
            out[f"ankle_{side}"] = (kx - self.shank * math.sin(b), kz - self.shank * math.cos(b))
            u = pt - float(q[i[f"shoulder_flexion_{side}"]])
            ex, ez = sx - self.upper_arm * math.sin(u), sz - self.upper_arm * math.cos(u)
            f = u - float(q[i[f"elbow_flexion_{side}"]])
            out[f"hand_{side}"] = (ex - self.forearm * math.sin(f), ez - self.forearm * math.cos(f))
        out["knee_x"] = 0.5 * (out["knee_l"][0] + out["knee_r"][0])
        return out

    def arm_torques(self, s, fx: float, fz: float) -> list[tuple[int, float]]:
        """Shoulder and elbow torques that make the two hands push the body with (fx, fz) in total
        (N, world frame, acting on the body): tau = J^T f_hand with f_hand = -(fx, fz) / 2 per hand."""
        pt = self.trunk_pitch(s)
        out = []
        hx, hz = -0.5 * fx, -0.5 * fz
        for side in "lr":
            ish, iel = self.idx[f"shoulder_flexion_{side}"], self.idx[f"elbow_flexion_{side}"]
            u = pt - float(s.q[ish])
            f = u - float(s.q[iel])
            j_el = (self.forearm * math.cos(f), -self.forearm * math.sin(f))
            j_sh = (self.upper_arm * math.cos(u) + j_el[0], -self.upper_arm * math.sin(u) + j_el[1])
            out.append((ish, j_sh[0] * hx + j_sh[1] * hz))
            out.append((iel, j_el[0] * hx + j_el[1] * hz))
        return out


def _body(s, name: str) -> bool:
    return bool(s.body_contact[s.character.body_index[name]])


def _knees_down(s) -> bool:
    return _body(s, "shank_l") and _body(s, "shank_r")


def _hands_down(s) -> bool:
    return _body(s, "forearm_l") or _body(s, "forearm_r")


def _head_or_trunk_down(s) -> bool:
    return _body(s, "head") or _body(s, "torso")


def _nothing_in_the_way(s) -> bool:
    """No prop within reach of the body (the getting-up motions sweep about 1 m around the pelvis)."""
    x = float(s.root_pos[0])
    return all(abs(p.x - x) > 1.5 for p in s.props)


def _on_hands_and_feet(s) -> bool:
    """Both feet and at least one hand on the ground, knees, head and trunk off it."""
    return (s.feet_on_ground and _hands_down(s) and not _body(s, "shank_l") and not _body(s, "shank_r")
            and not _head_or_trunk_down(s))


def _lying_down(s) -> bool:
    """Prone on the ground: ``Sensors.lying``, or (e.g. curled up in ``default``'s relaxed posture)
    trunk beyond 45 deg from vertical with the pelvis low and the head or trunk on the ground. (The
    supine branch, LyingOnBackToKneel, is not implemented yet, so supine does not qualify.)"""
    if s.orientation != "prone":
        return False
    low = s.pelvis_height < LYING_PELVIS_MAX_M
    return s.lying or (low and (_head_or_trunk_down(s) or _body(s, "pelvis")))


def _prone_propped(s) -> bool:
    """Prone and low, propped on forearms, thighs or knees (as ``default``'s relaxed posture leaves the
    body after ``dive``): head, torso and pelvis may be off the ground; the feet alone do not count."""
    if s.orientation != "prone" or s.pelvis_height >= LYING_PELVIS_MAX_M:
        return False
    return any(_body(s, b) for b in PROP_BODIES)


LYING_DOWN = C.Condition("lying_prone", "C_e", lambda s, g: _lying_down(s))
PRONE_PROPPED = C.Condition(f"prone_propped_on_limbs(pelvis<{LYING_PELVIS_MAX_M:g}m)", "C_e",
                            lambda s, g: _prone_propped(s))
NOTHING_IN_THE_WAY = C.Condition("no_prop_within_1.5m", "C_e", lambda s, g: _nothing_in_the_way(s))
KNEES_DOWN = C.Condition("both_knees_on_ground", "C_e", lambda s, g: _knees_down(s))
HANDS_OFF = C.Condition("hands_off_ground", "C_e", lambda s, g: not _hands_down(s))
HEAD_TRUNK_OFF = C.Condition("head_and_torso_off_ground", "C_e", lambda s, g: not _head_or_trunk_down(s))


class Kneel(Controller):
    """``kneel`` [LyingOnBellyToKneel; LyingOnBackToKneel not yet]: from lying prone at rest to kneeling.

    Description
        From prone: the arms fold into a push-up (elbows up, hands beside the chest); then the arms lift
        the chest (hand forces through the Jacobian transpose hold the shoulders at
        ``SHOULDER_HEIGHT_M``, HANDS_AHEAD_M behind the hands) while the hips and knees fold fully:
        the pelvis rises over the knees and travels back over the heels (on straight arms). Once the
        pelvis is ``TUCK_HIP_BEHIND_KNEE_M`` behind the knees and the body is slow, the rise starts:
        the desired trunk pitch goes to upright at ``RISE_RATE_RAD_S`` (hip servos), the knees keep
        the COM ``COM_BEHIND_KNEE_M`` behind the knee joints (inside the knee-to-toe support), and the
        arms push only while the shoulders are low; once the COM is behind the knees and the trunk is
        within ``HANDS_OFF_TRUNK_DEG`` of vertical the hands leave the floor and the same balance law
        holds the kneel.

    Pre-conditions
        ``C_e``: nothing within 1.5 m, and either lying prone (``Sensors.lying``, or curled with the
        pelvis below ``LYING_PELVIS_MAX_M`` and the head or trunk on the ground) at rest (``R(q)``), or
        prone and propped on the limbs: pelvis below ``LYING_PELVIS_MAX_M`` with forearms, thighs or
        shanks (``PROP_BODIES``) on the ground, head, torso and pelvis possibly off it (the state
        ``dive`` and ``default``'s relaxed posture leave), with |COM vel| < ``PROPPED_COM_SPEED``
        (``C_b``).

    Post-conditions
        ``C_e``: both knees on the ground (shank contacts), hands off the ground, head and torso off.
        ``R(q)``: trunk within ``KNEEL_TILT_DEG`` of vertical. ``C_b``: |COM velocity| <
        ``KNEEL_COM_SPEED``.

    Expected performance (failure test)
        Fails once the hands have left the floor (phase "up", a physical event) when the trunk tilts
        beyond ``FAIL_TILT_DEG`` or the head or torso touches the ground, or when the knees leave the
        ground; and when ``time_budget_s`` passes before the hands have left the floor (holding the
        kneel afterwards has no time limit).

    Parameters
        Poses ``HANDS_DEG``, ``TUCK_DEG``, ``KNEEL_DEG``; gains ``STIFF``/``SOFT``; arm force law
        ``ARM_*``; rise law ``RISE_RATE_RAD_S``, ``COM_BEHIND_KNEE_M``, ``KNEE_K*``.

    Source
        Paper Table 1 (LyingOnBellyToKneel), Fig. 4.
    """

    name = "kneel"
    weight = 12
    characters = ("terminator2d",)
    time_budget_s = 8.0
    eval_horizon_s = 8.0

    pre = NOTHING_IN_THE_WAY & ((LYING_DOWN & C.at_rest())
                                | (PRONE_PROPPED & C.com_speed_below(PROPPED_COM_SPEED)))
    post = (KNEES_DOWN & HANDS_OFF & HEAD_TRUNK_OFF & C.trunk_tilt_below(KNEEL_TILT_DEG)
            & C.com_speed_below(KNEEL_COM_SPEED))
    perf_kneeling = KNEES_DOWN & HEAD_TRUNK_OFF & C.trunk_tilt_below(FAIL_TILT_DEG)

    @classmethod
    def nominal_start(cls, kind: str) -> StartSpec:
        from stuntman.sim.world import CharacterConfig

        return StartSpec(CharacterConfig(kind=kind, name="c0", pose=dict(PRONE_LYING_DEG), placement="ground",
                                         pitch_deg=90.0), goal=Goal("kneel"))

    def __init__(self, info):
        super().__init__(info)
        self.kin = _Planar(info)
        self.kp, self.kv = gain_vectors(info, STIFF)
        self.kp_soft, self.kv_soft = gain_vectors(info, SOFT)
        self.q_hands = info.pose_vector(HANDS_DEG)
        self.q_tuck = info.pose_vector(TUCK_DEG)
        self.q_kneel = info.pose_vector(KNEEL_DEG)
        idx = self.kin.idx
        self.i_hip = [idx["hip_flexion_l"], idx["hip_flexion_r"]]
        self.i_knee = [idx["knee_flexion_l"], idx["knee_flexion_r"]]
        self.knee_lo, self.knee_hi = math.radians(KNEE_MIN_DEG), math.radians(KNEE_MAX_DEG)
        self.phase = "hands"
        # once on the knees (phase "up") the physical failure tests apply
        on_knees = C.Condition("hands_left_floor(phase=up)", "R(q)", lambda s, g: self.phase == "up")
        self.perf = ~on_knees | self.perf_kneeling
        self._reset()

    def _reset(self) -> None:
        self.phase = "hands"
        self.t_phase = None
        self.prev_sh = None
        self.pitch_des = 0.0

    def on_activate(self, s) -> None:
        self._reset()
        self.t_phase = s.t

    def expected_performance(self, s, t: float) -> bool:
        # the time budget bounds the getting-up; once on the knees (hands off: a physical event) the
        # controller may hold the kneel indefinitely while the physical tests keep passing
        return (t <= self.time_budget_s or self.phase == "up") and self.perf.holds(s, None)

    def why_failed(self, s, t: float) -> str:
        if t > self.time_budget_s and self.phase != "up":
            return f"time budget {self.time_budget_s:g}s exceeded before kneeling"
        failed = self.perf.failed(s, None)
        return "expected performance failed: " + (", ".join(failed) if failed else "unspecified")

    def _go(self, phase: str, s) -> None:
        self.phase = phase
        self.t_phase = s.t

    def _arms(self, s, P, target, fx, fz) -> None:
        for i, tau in self.kin.arm_torques(s, fx, fz):
            target[i] = s.q[i] + (tau + self.kv[i] * s.qd[i]) / self.kp[i]

    def _balance_knees(self, s, P, target) -> None:
        """Hips: trunk pitch toward ``pitch_des``; knees: COM toward COM_BEHIND_KNEE_M behind the knees."""
        pt = P["trunk_pitch"]
        for i in self.i_hip:
            target[i] = s.q[i] + (self.pitch_des - pt)
        err = float(s.com[0]) - (P["knee_x"] - COM_BEHIND_KNEE_M)
        for i in self.i_knee:
            target[i] = min(self.knee_hi, max(self.knee_lo, s.q[i] + KNEE_KX_RAD_PER_M * err
                                              + KNEE_KV_RAD_S_PER_M * float(s.com_vel[0])))

    def step(self, s) -> Command:
        if self.t_phase is None:
            self.t_phase = s.t
        P = self.kin.points(s)
        sx, sz = P["shoulder"]
        vx, vz = (0.0, 0.0) if self.prev_sh is None else ((sx - self.prev_sh[0]) / CONTROL_DT_S,
                                                          (sz - self.prev_sh[1]) / CONTROL_DT_S)
        self.prev_sh = (sx, sz)
        t = s.t - self.t_phase
        if self.phase == "hands":
            if t > HANDS_MIN_S and _body(s, "forearm_l") and _body(s, "forearm_r") and s.at_rest:
                self._go("tuck", s)
            else:
                return Command("pd", self.q_hands, self.kp_soft, self.kv_soft)
        hand_x = 0.5 * (P["hand_l"][0] + P["hand_r"][0])
        if self.phase == "tuck":
            if (P["hip"][0] < P["knee_x"] - TUCK_HIP_BEHIND_KNEE_M and s.com_speed < TUCK_DONE_COM_SPEED
                    and _knees_down(s)):
                self._go("rise", s)
                self.pitch_des = P["trunk_pitch"]
            else:
                target = self.q_tuck.copy()
                fz = min(ARM_FZ_MAX_N, max(0.0, ARM_FZ_BIAS_N + ARM_KZ_N_PER_M * (SHOULDER_HEIGHT_M - sz)
                                           - ARM_DZ_NS_PER_M * vz))
                fx = ARM_KX_N_PER_M * (hand_x - HANDS_AHEAD_M - sx) - ARM_DX_NS_PER_M * vx
                fx = max(-ARM_FRICTION_USE * fz, min(ARM_FRICTION_USE * fz, fx))
                self._arms(s, P, target, fx, fz)
                return Command("pd", target, self.kp, self.kv)
        target = self.q_kneel.copy()
        self.pitch_des = max(0.0, self.pitch_des - RISE_RATE_RAD_S * CONTROL_DT_S)
        self._balance_knees(s, P, target)
        if self.phase == "rise":
            if (float(s.com[0]) < P["knee_x"] - HANDS_OFF_COM_BEHIND_KNEE_M
                    and P["trunk_pitch"] < math.radians(HANDS_OFF_TRUNK_DEG)):
                self._go("up", s)
            else:
                fz = min(ARM_FZ_MAX_N, max(0.0, RISE_ARM_KZ_N_PER_M * (SHOULDER_HEIGHT_M - sz)))
                self._arms(s, P, target, 0.0, fz)
        return Command("pd", target, self.kp, self.kv)


# ======================================================================================================
# kneel-to-stand [KneelToStand]
# ======================================================================================================
# --- kneel-to-stand: poses (degrees) ----------------------------------------------------------------
# Reaching down from the kneel: arms forward and down, elbows almost straight.
REACH_DEG = {"shoulder_flexion": 60.0, "elbow_flexion": 10.0}
# --- kneel-to-stand: all fours ------------------------------------------------------------------------
K2S_LEAN_PITCH_DEG = 65.0  # trunk pitch the hips lean to (and hold on all fours)
K2S_LEAN_RATE_RAD_S = 1.2  # rate of the desired trunk pitch
K2S_FOURS_SHOULDER_M = 0.62  # shoulder height the arms hold on all fours
K2S_HANDS_AHEAD_M = 0.10  # hands this far ahead of the shoulders (the arms push the body back)
K2S_FOURS_MIN_S = 0.3  # settle on all fours at least this long ...
K2S_FOURS_REST_SPEED = 0.15  # ... and until the COM is slower than this (m/s)
# --- kneel-to-stand: bringing each foot forward (left, then right) -------------------------------------
K2S_FOLD_KNEE_DEG = 135.0  # the knee folds to lift the shank off the floor
K2S_FOLD_RATE_RAD_S = 3.0
K2S_FOLDED_KNEE_DEG = 115.0  # folded enough (with no shank or foot contact) to swing
K2S_SWING_HIP_DEG = 118.0  # the hip swings the folded leg forward to this
K2S_SWING_RATE_RAD_S = 2.0
K2S_ANKLE_TOES_DEG = 20.0  # ankle dorsiflexed (its limit): the foot lands on its ball
K2S_PLANT_KNEE_DEG = 70.0  # the knee opens toward this until the foot touches
K2S_PLANT_RATE_RAD_S = 1.5
# --- kneel-to-stand: pike (work in progress) ------------------------------------------------------------
K2S_PIKE_HIP_BEHIND_M = 0.12  # hip goal: this far behind the ankles ...
K2S_PIKE_HIP_Z_M = 0.80  # ... at this height
K2S_PIKE_SPEED_M_S = 0.3  # speed of the hip goal
K2S_PIKE_WAIST_DEG = 45.0  # waist flexion in the pike (room for the hip flexion limit)
K2S_PIKE_RATE_RAD_S = 1.0
K2S_PIKE_KNEE_DEG = 15.0  # the pike counts as reached below this + 10 deg of knee flexion
K2S_SHOULDER_DAMP_FRAC = 0.5  # straight arms: the shoulder servo only damps (fraction of kv)
K2S_GATE_M = 0.03  # the hands may leave once the COM is this far inside the feet
K2S_PRE_COM_SPEED = 0.2  # m/s: kneel-to-stand also starts from a slightly moving kneel


class KneelToStand(Controller):
    """``kneel-to-stand`` [KneelToStand], WORK IN PROGRESS (``builtin = False``: not registered).

    Description
        Route through all fours and a hands-and-feet crouch. Implemented and working (9/10 seeds from
        the kneeling nominal start reach the crouch): "lean": the hips pitch the trunk toward
        ``K2S_LEAN_PITCH_DEG`` with the arms reaching down (``REACH_DEG``) until a hand touches;
        "fours": the arms carry the chest (hand force through the arm Jacobian transpose, shoulders
        held at ``K2S_FOURS_SHOULDER_M``, ``K2S_HANDS_AHEAD_M`` behind the hands) while the hips
        point both thighs vertical; "fold"/"swing"/"plant": the left knee folds until the shank is
        off the floor, the left hip swings to ``K2S_SWING_HIP_DEG`` and the knee opens until the left
        foot touches (on its ball, ankle ``K2S_ANKLE_TOES_DEG``); "fold_r"/"swing_r"/"plant_r": the
        same for the right leg; state: both feet and the hands down, knees, head and trunk off the
        floor. Not working yet: "pike": leg inverse kinematics drive the hips up and back toward
        ``K2S_PIKE_HIP_BEHIND_M`` behind the ankles with straight arms as struts; the hip flexion
        limit (125 deg) and the hands landing about 0.8 m ahead of the feet keep the COM about 0.3 m
        ahead of the toes, so the hands never unload; "rollup" (hands off, trunk up with the ankle
        COP law, then ``balance``'s pre-conditions) is not written. Further findings (second attempt,
        not kept): straightening the legs about the toes drives the hips forward over the hands (a
        dive onto the head); leg IK toward a hip goal behind the ankles saturates hip flexion (125
        deg) because the planted feet are on their balls and the knees stay bent forward; the trunk
        collides with the thighs once hip + waist flexion exceeds about 165 deg, so rounding the back
        does not free the hips and bear-stepping the feet forward under the hips is blocked; with the
        hands about 0.85 m ahead of the ankles the hip-to-hand distance needed for a fold over the
        flat feet (about 1.26 m) exceeds the reach (pelvis-to-shoulder 0.50 m + arm 0.63 m), so the
        hands must walk back first, and walking them back from the low crouch (hips at 0.46 m, one
        straight arm as a strut with a free shoulder) collapses. Next: raise the hips to about 0.75 m
        over the balls of the feet first (leg IK; reached 0.74 m on seed 0), then walk the hands back with
        the carrying arm held by the Jacobian-transpose force law rather than a free strut.

    Pre-conditions
        ``kneel``'s post-condition with the speed relaxed: both knees down, hands, head and torso off
        the ground, trunk within 20 deg of vertical, |COM vel| < ``K2S_PRE_COM_SPEED``.

    Post-conditions
        ``balance``'s pre-conditions (Appendix A), so that ``balance`` takes over.

    Expected performance (failure test)
        Fails when the head or torso touches the ground or after ``time_budget_s``.

    Parameters
        ``REACH_DEG``, ``K2S_*`` (phase targets, rates, heights), arm force law ``ARM_*`` shared with
        ``kneel``; gains ``STIFF``.

    Source
        Paper Table 1 (KneelToStand), section 6.1.
    """

    name = "kneel-to-stand"
    builtin = False  # not registered until it reaches standing (see the description)
    weight = 13
    sustaining = False
    characters = ("terminator2d",)
    time_budget_s = 12.0
    eval_horizon_s = 12.0

    pre = (KNEES_DOWN & HANDS_OFF & HEAD_TRUNK_OFF & C.trunk_tilt_below(KNEEL_TILT_DEG)
           & C.com_speed_below(K2S_PRE_COM_SPEED))
    post = (C.com_acc_below(0.1) & C.com_speed_below(0.3) & C.com_in_support()
            & C.posture_near("stand", ("hip_flexion", "knee_flexion", "waist_flexion"), 0.1)
            & C.trunk_tilt_below(20.0) & C.feet_on_ground() & C.only_feet_touch())
    perf = HEAD_TRUNK_OFF

    @classmethod
    def nominal_start(cls, kind: str) -> StartSpec:
        """Kneeling upright, as ``kneel`` leaves the body."""
        from stuntman.sim.world import CharacterConfig

        return StartSpec(CharacterConfig(kind=kind, name="c0", pose=dict(KNEEL_DEG, hip_flexion=0.0),
                                         placement="ground", pitch_deg=0.0), goal=Goal("kneel-to-stand"))

    def __init__(self, info):
        super().__init__(info)
        self.kin = _Planar(info)
        self.kp, self.kv = gain_vectors(info, STIFF)
        self.q_kneel = info.pose_vector(KNEEL_DEG)
        self.q_reach = info.pose_vector(dict(KNEEL_DEG, **REACH_DEG))
        idx = self.kin.idx
        self.ix = idx
        self.phase = "lean"
        self._reset()

    def _reset(self) -> None:
        self.phase = "lean"
        self.t_phase = None
        self.prev_sh = None
        self.pitch_des = 0.0
        self.target = None
        self.hip_des = (0.0, 0.0)

    def on_activate(self, s) -> None:
        self._reset()
        self.t_phase = s.t
        self.pitch_des = self.kin.trunk_pitch(s)
        self.target = self.q_kneel.copy()

    def _go(self, phase: str, s) -> None:
        self.phase = phase
        self.t_phase = s.t

    def _arms(self, s, target, fx, fz) -> None:
        for i, tau in self.kin.arm_torques(s, fx, fz):
            target[i] = s.q[i] + (tau + self.kv[i] * s.qd[i]) / self.kp[i]

    def _hip_pitch(self, s, target, P, sides="lr") -> None:
        for side in sides:
            i = self.ix[f"hip_flexion_{side}"]
            target[i] = s.q[i] + (self.pitch_des - P["trunk_pitch"])

    def _thigh_abs(self, s, target, side, thigh_deg) -> None:
        """Hip target that points the thigh ``thigh_deg`` from vertical (+: knee behind the hip)."""
        target[self.ix[f"hip_flexion_{side}"]] = s.root_pitch - math.radians(thigh_deg)

    def _arm_support(self, s, P, target, vx, vz) -> None:
        sx, sz = P["shoulder"]
        hand_x = 0.5 * (P["hand_l"][0] + P["hand_r"][0])
        fz = min(ARM_FZ_MAX_N, max(0.0, ARM_FZ_BIAS_N + ARM_KZ_N_PER_M * (K2S_FOURS_SHOULDER_M - sz)
                                   - ARM_DZ_NS_PER_M * vz))
        fx = ARM_KX_N_PER_M * (hand_x - K2S_HANDS_AHEAD_M - sx) - ARM_DX_NS_PER_M * vx
        fx = max(-ARM_FRICTION_USE * fz, min(ARM_FRICTION_USE * fz, fx))
        self._arms(s, target, fx, fz)

    def _ramp(self, target, name, goal_deg, rate, s):
        i = self.ix[name]
        g = math.radians(goal_deg)
        cur = target[i]
        step = rate * CONTROL_DT_S
        target[i] = cur + max(-step, min(step, g - cur))
        return abs(target[i] - g) < 1e-6

    def step(self, s) -> Command:
        if self.t_phase is None:
            self.on_activate(s)
        P = self.kin.points(s)
        sx, sz = P["shoulder"]
        vx, vz = (0.0, 0.0) if self.prev_sh is None else ((sx - self.prev_sh[0]) / CONTROL_DT_S,
                                                          (sz - self.prev_sh[1]) / CONTROL_DT_S)
        self.prev_sh = (sx, sz)
        T = self.target
        ix = self.ix
        if self.phase == "lean":
            self.pitch_des = min(math.radians(K2S_LEAN_PITCH_DEG), self.pitch_des + K2S_LEAN_RATE_RAD_S * CONTROL_DT_S)
            T[:] = self.q_reach
            self._hip_pitch(s, T, P)
            if s.hand_contact["l"] or s.hand_contact["r"]:
                self._go("fours", s)
            return Command("pd", T, self.kp, self.kv)
        # on the hands from here on
        T[ix["shoulder_flexion_l"]] = T[ix["shoulder_flexion_r"]] = 0.0
        if self.phase == "fours":
            self.pitch_des = min(math.radians(K2S_LEAN_PITCH_DEG), self.pitch_des + K2S_LEAN_RATE_RAD_S * CONTROL_DT_S)
            for side in "lr":
                self._thigh_abs(s, T, side, 0.0)
            self._arm_support(s, P, T, vx, vz)
            if s.t - self.t_phase > K2S_FOURS_MIN_S and s.com_speed < K2S_FOURS_REST_SPEED:
                self._go("fold", s)
            return Command("pd", T, self.kp, self.kv)
        if self.phase not in ("pike", "rollup"):
            self._arm_support(s, P, T, vx, vz)
        if self.phase in ("fold", "swing", "plant"):
            self._thigh_abs(s, T, "r", 0.0)
        if self.phase == "fold":
            self._ramp(T, "knee_flexion_l", K2S_FOLD_KNEE_DEG, K2S_FOLD_RATE_RAD_S, s)
            self._ramp(T, "ankle_dorsiflexion_l", K2S_ANKLE_TOES_DEG, K2S_FOLD_RATE_RAD_S, s)
            if (not (_body(s, "shank_l") or _body(s, "foot_l"))
                    and s.q[ix["knee_flexion_l"]] > math.radians(K2S_FOLDED_KNEE_DEG)):
                self._go("swing", s)
        elif self.phase == "swing":
            if self._ramp(T, "hip_flexion_l", K2S_SWING_HIP_DEG, K2S_SWING_RATE_RAD_S, s):
                self._go("plant", s)
        elif self.phase == "plant":
            self._ramp(T, "knee_flexion_l", K2S_PLANT_KNEE_DEG, K2S_PLANT_RATE_RAD_S, s)
            if s.foot_contact["l"]:
                self._go("fold_r", s)
        elif self.phase == "fold_r":
            self._ramp(T, "knee_flexion_r", K2S_FOLD_KNEE_DEG, K2S_FOLD_RATE_RAD_S, s)
            self._ramp(T, "ankle_dorsiflexion_r", K2S_ANKLE_TOES_DEG, K2S_FOLD_RATE_RAD_S, s)
            if (not (_body(s, "shank_r") or _body(s, "foot_r"))
                    and s.q[ix["knee_flexion_r"]] > math.radians(K2S_FOLDED_KNEE_DEG)):
                self._go("swing_r", s)
        elif self.phase == "swing_r":
            if self._ramp(T, "hip_flexion_r", K2S_SWING_HIP_DEG, K2S_SWING_RATE_RAD_S, s):
                self._go("plant_r", s)
        elif self.phase == "plant_r":
            self._ramp(T, "knee_flexion_r", K2S_PLANT_KNEE_DEG, K2S_PLANT_RATE_RAD_S, s)
            if s.foot_contact["r"]:
                self._go("crouch", s)
        elif self.phase in ("crouch", "pike"):
            if self.phase == "crouch":
                self.phase = "pike"
                self.hip_des = P["hip"]
            ax = float(s.ankle_mid[0])
            goal = (ax - K2S_PIKE_HIP_BEHIND_M, K2S_PIKE_HIP_Z_M)
            hx, hz = self.hip_des
            dx, dz = goal[0] - hx, goal[1] - hz
            dist = math.hypot(dx, dz)
            stp = min(dist, K2S_PIKE_SPEED_M_S * CONTROL_DT_S)
            if dist > 1e-9:
                self.hip_des = (hx + dx * stp / dist, hz + dz * stp / dist)
            self._ramp(T, "waist_flexion", K2S_PIKE_WAIST_DEG, K2S_PIKE_RATE_RAD_S, s)
            for side in "lr":  # straight arms, free shoulders: the arms are struts from the hands
                T[ix[f"elbow_flexion_{side}"]] = 0.0
                i = ix[f"shoulder_flexion_{side}"]
                T[i] = s.q[i] + self.kv[i] * s.qd[i] / self.kp[i] * K2S_SHOULDER_DAMP_FRAC
            for side in "lr":
                self._leg_ik(s, T, side, self.hip_des, s.ankle_pos[side])
            heel = float(s.ankle_mid[0]) + self.info.foot_heel_x
            toe = float(s.ankle_mid[0]) + self.info.foot_toe_x
            if (s.q[ix["knee_flexion_l"]] < math.radians(K2S_PIKE_KNEE_DEG + 10) and s.feet_on_ground
                    and heel + K2S_GATE_M < float(s.com[0]) < toe - K2S_GATE_M):
                self._go("rollup", s)
                self.pitch_des = P["trunk_pitch"]
        return Command("pd", T, self.kp, self.kv)

    def _leg_ik(self, s, target, side, hip, ankle) -> None:
        """Hip and knee targets that put the ankle joint at ``ankle`` (x, z) from the hip at ``hip``,
        knee forward; the ankle keeps the sole flat (within its range)."""
        l1, l2 = self.kin.thigh, self.kin.shank
        dx, dz = float(ankle[0]) - hip[0], float(ankle[-1]) - hip[1]
        d = min(l1 + l2 - 1e-3, max(abs(l1 - l2) + 1e-3, math.hypot(dx, dz)))
        phi = math.atan2(-dx, -dz)
        gam = math.acos(max(-1.0, min(1.0, (l1 * l1 + l2 * l2 - d * d) / (2 * l1 * l2))))
        alp = math.acos(max(-1.0, min(1.0, (l1 * l1 + d * d - l2 * l2) / (2 * l1 * d))))
        a = phi - alp
        knee = math.pi - gam
        ix = self.ix
        target[ix[f"hip_flexion_{side}"]] = s.root_pitch - a
        target[ix[f"knee_flexion_{side}"]] = knee
        target[ix[f"ankle_dorsiflexion_{side}"]] = min(math.radians(K2S_ANKLE_TOES_DEG), a + knee)

    def _shank_angle(self, P, side) -> float:
        kx, kz = P[f"knee_{side}"]
        ax, az = P[f"ankle_{side}"]
        return math.atan2(kx - ax, kz - az)
