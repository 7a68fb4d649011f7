"""Getting up via kneeling on the planar ``terminator2d``: ``kneel``.

Implemented: ``kneel`` from prone and ``kneel-to-stand`` (KneelToStand, a dynamic lunge through the
half-kneel into a step stance for ``step-to-stand``). From supine (LyingOnBackToKneel) a separate controller,
``kneel-from-back`` (``kneel_supine.py``), rolls backward onto the belly and then runs this ``kneel``: here the
forward route (tucked sit -> over the feet) cannot work (with 20 deg of ankle dorsiflexion the COM stays about
0.33 m behind the ankles), so ``kneel``'s pre-conditions do not accept a supine body. The controller is a closed-loop finite state machine whose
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
from stuntman.control.composite import CompositeController
from stuntman.control.controller import Command, Controller, GainRow, Goal, StartSpec, gain_vectors, torque_target
from stuntman.learn.episode import PerturbationBounds
from stuntman.sim.constants import CONTROL_DT_S, GRAVITY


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
TUCK_RATE_RAD_S = 3.0  # hip and knee targets move from the sensed angles toward TUCK_DEG at this rate (the
# knees slide in under the pelvis instead of throwing it up over the hands)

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
KNEEL_COM_SPEED = 0.05  # m/s (settled: kneel-to-stand starts from a calm kneel)
FAIL_TILT_DEG = 75.0  # on the knees (after the hands left), the trunk falls beyond this: failure
# the get-up is a controlled motion (its own COM peaks at about 0.9 m/s in the tuck): a body sliding or
# thrown faster than this is out of the controller's competence (e.g. shoved along the floor)
FAIL_COM_SPEED = 1.3  # m/s
# pre-condition sampling (paper 4.2.2): shoves along the floor big enough that some starts slide or
# bounce beyond FAIL_COM_SPEED, and posture offsets that put arms and legs in varied places, so that the
# sampled starts give both outcomes (the default bounds never make kneel fail)
SAMPLING_FORCE_MAX_N = 1500.0
SAMPLING_DURATION_S = 0.3
SAMPLING_TARGET_OFFSET_RAD = 0.3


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


def _lying_down(s) -> bool:
    """Prone on the ground: ``Sensors.lying``, or (e.g. curled up in ``default``'s relaxed posture)
    trunk beyond 45 deg from vertical with the pelvis low and the head or trunk on the ground. (Supine does
    not qualify: ``kneel-from-back`` handles it.)"""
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
    """``kneel`` [LyingOnBellyToKneel]: from lying prone at rest to kneeling (from supine: ``kneel-from-back``).

    Description
        From prone: the arms fold into a push-up (elbows up, hands beside the chest); then the arms lift
        the chest (hand forces through the Jacobian transpose hold the shoulders at
        ``SHOULDER_HEIGHT_M``, HANDS_AHEAD_M behind the hands) while the hips and knees fold fully:
        the pelvis rises over the knees and travels back over the heels (on straight arms); the hip and
        knee targets move from the sensed angles toward ``TUCK_DEG`` at ``TUCK_RATE_RAD_S`` so the knees
        slide in under the pelvis instead of throwing it up over the hands (which, from the curled states
        ``default`` leaves after ``dive``, could leave the body crouched on its toes). Once the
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
        ``KNEEL_COM_SPEED`` (a settled kneel: ``kneel-to-stand`` starts from a calm state; handing over
        at 0.1 m/s, still rising, made the lunge fail in one of ten terminator seeds).

    Expected performance (failure test)
        Fails once the hands have left the floor (phase "up", a physical event) when the trunk tilts
        beyond ``FAIL_TILT_DEG`` or the head or torso touches the ground, or when the knees leave the
        ground; and when ``time_budget_s`` passes before the hands have left the floor (holding the
        kneel afterwards has no time limit). Throughout: the COM moves faster than ``FAIL_COM_SPEED``
        (the get-up itself peaks near 0.9 m/s; faster, the body is sliding or thrown, not getting up).
        ``sampling_bounds`` (``SAMPLING_*``: shoves along the floor, posture offsets) give sampled starts
        of both outcomes for pre-condition learning (about 60-70 % successes).

    Parameters
        Poses ``HANDS_DEG``, ``TUCK_DEG``, ``KNEEL_DEG``; gains ``STIFF``/``SOFT``; arm force law
        ``ARM_*``; tuck ramp ``TUCK_RATE_RAD_S``; rise law ``RISE_RATE_RAD_S``, ``COM_BEHIND_KNEE_M``,
        ``KNEE_K*``; failure speed ``FAIL_COM_SPEED``; sampling bounds ``SAMPLING_*``.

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
    perf_controlled = C.Condition(f"|com_vel|<{FAIL_COM_SPEED:g}m/s", "C_b", lambda s, g: s.com_speed < FAIL_COM_SPEED)
    sampling_bounds = PerturbationBounds(SAMPLING_FORCE_MAX_N, SAMPLING_DURATION_S, SAMPLING_TARGET_OFFSET_RAD)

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
        self.perf = self.perf_controlled & (~on_knees | self.perf_kneeling)
        self._reset()

    def _reset(self) -> None:
        self.phase = "hands"
        self.t_phase = None
        self.prev_sh = None
        self.pitch_des = 0.0
        self.leg_target = {}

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
            target[i] = torque_target(s.q[i], s.qd[i], tau, self.kp[i], self.kv[i])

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
                self.leg_target = {i: float(s.q[i]) for i in self.i_hip + self.i_knee}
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
                step = TUCK_RATE_RAD_S * CONTROL_DT_S
                for i, v in self.leg_target.items():
                    v += max(-step, min(step, float(self.q_tuck[i]) - v))
                    self.leg_target[i] = target[i] = v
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
# kneel-to-stand [KneelToStand]: the dynamic lunge (half-kneel, lean, drive up)
# ======================================================================================================
K2S_FRONT, K2S_REAR = "l", "r"  # the left leg swings forward, the right knee stays down
K2S_START_HIP_DEG, K2S_START_KNEE_DEG, K2S_START_PITCH_DEG = 24.0, 116.0, 8.0  # nominal start (deg)
# --- kneel-to-stand: poses (degrees) -------------------------------------------------------------------
K2S_ARMS_BACK_DEG = {"shoulder_flexion": -20.0, "elbow_flexion": 10.0}  # arms a little back throughout (COM back;
# arms forward in the lean was tried and lowered the success rate)
# The tall kneel as ``kneel`` left it when it handed over at 0.1 m/s (measured at its success over seeds):
# pelvis pitched a little forward, thighs forward of vertical, so the COM is behind the knees. (Since kneel
# hands over settled, at KNEEL_COM_SPEED, it ends nearer hip 12 / knee 108 / pitch 2 deg; a placed start at
# those angles gave the lunge 13/20 against 20/20 here, while the chain from kneel's real end states
# succeeded in 20/20 dive chains and 10/10 terminator seeds, so the nominal start was kept.)
K2S_START_DEG = dict(KNEEL_DEG, hip_flexion=K2S_START_HIP_DEG, knee_flexion=K2S_START_KNEE_DEG)
# --- kneel-to-stand: swinging the front leg into the half-kneel ----------------------------------------
K2S_FOLD_KNEE_DEG = 140.0  # the front knee folds (shank off the floor) ...
K2S_FOLD_RATE_RAD_S = 4.0
K2S_FOLD_MIN_S = 0.16  # the fold lasts at least this long (the foot is pointed before the swing)
K2S_FOLDED_KNEE_DEG = 136.0  # ... folded this far with no shank or foot contact: swing
K2S_SWING_ANKLE_DEG = -32.9  # the swinging foot pointed (toes back): it clears the floor
K2S_SWING_THIGH_DEG = 110.0  # "swing": the folded front thigh swings up to this (deg forward of down) ...
K2S_SWING_RATE_RAD_S = 13.7  # ... at this rate (fast: the pointed foot skims past the floor)
K2S_SWING_TOL_DEG = 15.0  # the swing ends once the thigh is within this of K2S_SWING_THIGH_DEG
K2S_DORSI_THIGH_DEG = 90.0  # the foot stays pointed until the thigh passes this, then dorsiflexes
K2S_ANKLE_UP_DEG = 20.0  # (its range limit)
K2S_FOOT_AHEAD_M = 0.609  # "plant": then to this far ahead of the rear knee ...
K2S_PRESS_M = 0.02  # ... this far below its standing height (presses the foot down) ...
K2S_PLANT_SPEED_M_S = 0.8  # ... at this speed, the sole level once the ankle is ahead of the hip
K2S_PLANT_RATE_RAD_S = 2.0
K2S_PLANT_AHEAD_M = 0.25  # the front foot counts as planted only this far ahead of the rear knee
K2S_KNEEL_PITCH_DEG = -3.189  # trunk pitch held while on one knee (slightly back: the swing leg goes forward)
K2S_COM_BEHIND_KNEE_M = 0.069  # the rear knee servo keeps the COM this far behind the rear knee
K2S_SHIFT_RATE_M_S = 0.1  # "shift": kneel's knee law moves the COM reference back at this rate ...
K2S_SHIFT_TOL_M = 0.015  # ... until the COM is within this of it ...
K2S_SHIFT_SPEED = 0.08  # ... and slower than this (m/s)
K2S_SHIFT_MAX_S = 2.0  # safeguard
# --- kneel-to-stand: lean and drive ---------------------------------------------------------------------
K2S_SETTLE_S = 0.124  # the planted foot settles this long (safeguard) before the lean
K2S_LEAN_PITCH_DEG = 18.8  # trunk pitch of the lean over the front thigh
K2S_LEAN_RATE_RAD_S = 3.121
K2S_LEAN_HIP_AHEAD_M = 0.572  # the hip goal moves to this far ahead of the rear knee in the lean
K2S_HIP_SPEED_M_S = 0.5  # speed of the hip goal in the lean (m/s)
K2S_DRIVE_COM_BEHIND_M = 0.302  # the drive starts when the COM is within this of the front ankle
K2S_DRIVE_HIP_AHEAD_M = 0.104  # drive: hip goal this far ahead of the front ankle ...
K2S_DRIVE_HIP_Z_FRAC = 0.929  # ... at this fraction of the standing hip height above the ankle
K2S_DRIVE_SPEED_M_S = 0.889  # speed of the hip goal in the drive
K2S_DRIVE_PITCH_RATE_RAD_S = 1.723  # the trunk comes upright at this rate
K2S_GATHER_PELVIS_FRAC = 0.834  # "gather": once the pelvis is this high (fraction of standing) ...
K2S_GATHER_MARGIN_M = 0.068  # ... and the COM this far inside the front foot, the rear foot swings ...
K2S_GATHER_BEHIND_M = 0.288  # ... to this far behind the front ankle ...
K2S_GATHER_LIFT_M = 0.071  # ... lifting this high (ankle above its standing height) ...
K2S_GATHER_SPEED_M_S = 0.3  # ... at this speed
K2S_GATHER_HIP_AHEAD_M = 0.062  # the hip goal over the front foot meanwhile (ahead of its ankle)
K2S_PT_TOL_M = 0.02  # the lifted rear ankle target counts as reached within this (m)
K2S_REAR_ANKLE_DEG = 18.7  # drive: rear ankle target (dorsiflexed: the toes tuck under and push off)
# front ankle COP law (as balance): COP offset beyond the COM projection per m of COM offset from the
# reference and per m/s of COM velocity; the random search drove both to 0 (COP under the COM, clamped
# inside the foot: the ankle holds the body still rather than pushing it back)
K2S_FRONT_COP_KX = 0.0  # (m/m)
K2S_FRONT_COP_KV = 0.0  # (s)
K2S_FRONT_REF_AHEAD_M = 0.04  # COM reference ahead of the front ankle (m)
K2S_COP_MARGIN_M = 0.02  # the COP stays this far inside heel and toe (m)
K2S_ANKLE_GAINS = (GainRow("*", 4.0, 0.15), GainRow("ankle_dorsiflexion", 2.0, 0.10))
# --- kneel-to-stand: conditions -----------------------------------------------------------------------
K2S_PRE_COM_SPEED = 0.2  # m/s: kneel-to-stand also starts from a slightly moving kneel
K2S_FEET_APART_M = 0.1  # step stance: ankles at least this far apart along x ...
K2S_FEET_APART_MAX_M = 0.45  # ... and at most this (a stance step-to-stand can close)
K2S_POST_SPEED = 0.3  # m/s (step-to-stand allows 0.5)
# a calm hand-over, not a pass through a step stance on the way up:
K2S_POST_MARGIN_M = 0.03  # COM and capture point this far inside the support (m)
K2S_POST_ACC = 1.0  # |COM acc| below this (m/s^2)
K2S_POST_QD_RAD_S = 0.5  # mean |qd| of the hinges and |pelvis pitch rate| below this (rad/s)
K2S_POST_HOLD_S = 0.3  # all of the step stance holds this long without a break (s)
K2S_POST_TILT_DEG = 25.0  # trunk within this of vertical (step-to-stand's pre)
K2S_POST_PELVIS_FRAC = 0.75  # pelvis above this fraction of the standing height: really up
K2S_FAIL_TILT_DEG = 70.0  # expected performance: trunk beyond this from vertical is a fall


def _feet_apart_x(s) -> float:
    return abs(float(s.ankle_pos["l"][0]) - float(s.ankle_pos["r"][0]))


K2S_STEP_STANCE = (C.feet_on_ground() & C.com_in_support(K2S_POST_MARGIN_M)
                   & C.capture_point_in_support(K2S_POST_MARGIN_M) & C.com_speed_below(K2S_POST_SPEED)
                   & C.com_acc_below(K2S_POST_ACC) & C.Condition(f"mean|qd|<{K2S_POST_QD_RAD_S:g}rad/s", "R(q)",
                                                                  lambda s, g: float(abs(s.qd).mean()) < K2S_POST_QD_RAD_S)
                   & C.Condition(f"|pelvis_pitch_rate|<{K2S_POST_QD_RAD_S:g}rad/s", "R(q)",
                                 lambda s, g: abs(s.root_pitch_rate) < K2S_POST_QD_RAD_S)
                   & C.trunk_tilt_below(K2S_POST_TILT_DEG) & C.only_feet_touch()
                   & C.Condition(f"ankles_apart>{K2S_FEET_APART_M:g}m", "R(q)",
                                 lambda s, g: _feet_apart_x(s) > K2S_FEET_APART_M)
                   & C.Condition(f"ankles_apart<{K2S_FEET_APART_MAX_M:g}m", "R(q)",
                                 lambda s, g: _feet_apart_x(s) < K2S_FEET_APART_MAX_M)
                   & C.Condition(f"pelvis>{K2S_POST_PELVIS_FRAC:g}*standing", "R(q)",
                                 lambda s, g: s.pelvis_height > K2S_POST_PELVIS_FRAC
                                 * s.info.standing_pelvis_height_m))
HANDS_HEAD_TRUNK_OFF = HANDS_OFF & HEAD_TRUNK_OFF


class KneelToStandLunge(Controller):
    """``kneel-to-stand-lunge``: from kneeling upright to a step stance by a dynamic lunge (the first child of the composite ``kneel-to-stand``).

    Description
        A closed-loop FSM (transitions on sensed contacts, COM and joint angles; time only as a
        safeguard). "shift": ``kneel``'s knee balance law moves the COM back to
        ``K2S_COM_BEHIND_KNEE_M`` behind the knees (reference moving at ``K2S_SHIFT_RATE_M_S``) so the
        rear (right) shank alone can carry the body. "fold": the front (left) knee folds fully with the
        foot pointed until the shank is off the floor. "swing": the folded thigh swings up in front
        fast (``K2S_SWING_RATE_RAD_S``: the pointed foot skims past the floor, dorsiflexing once the
        thigh passes ``K2S_DORSI_THIGH_DEG``); the rear hip holds the trunk upright meanwhile. "plant":
        leg inverse kinematics moves the front ankle to ``K2S_FOOT_AHEAD_M`` ahead of the rear knee, the
        sole level, until the front foot touches there: the half-kneel. "lean": the trunk pitches to
        ``K2S_LEAN_PITCH_DEG`` over the front thigh and the hip goal moves forward
        (``K2S_LEAN_HIP_AHEAD_M``); "drive" (once the COM is within ``K2S_DRIVE_COM_BEHIND_M`` of the
        front ankle): the hip goal rises over the front foot (both legs by inverse kinematics, the rear
        one extending and pushing off its tucked toes), the trunk comes upright and the front ankle
        places the centre of pressure by ``balance``'s COP law (the search set its gains to 0: COP under the
        COM, clamped inside the foot), arresting the forward motion.
        "gather" (pelvis above ``K2S_GATHER_PELVIS_FRAC`` of standing, COM inside the front foot):
        the rear foot swings up and forward to ``K2S_GATHER_BEHIND_M`` behind the front ankle. (In
        practice the drive alone already ends in the step stance: the rear leg, held at full reach
        toward its own ankle while the hip goal moves forward, lifts the rear foot and carries it
        forward; "gather" did not trigger in the 20 evaluation trials and is kept as a fallback.) The
        result is a narrow step stance that ``step-to-stand`` closes (then ``balance``). The drive and
        gather numbers come from a random search over seeds (benchmarks kept in /tmp).

    Pre-conditions
        ``kneel``'s post-condition with the speed relaxed: both knees down, hands, head and torso off
        the ground, trunk within 20 deg of vertical, |COM vel| < ``K2S_PRE_COM_SPEED``.

    Post-conditions
        A step stance within ``step-to-stand``'s pre-condition: both feet down, COM inside the
        support, |COM vel| < ``K2S_POST_SPEED``, trunk within ``K2S_POST_TILT_DEG``, only the feet
        touch, ankles between ``K2S_FEET_APART_M`` and ``K2S_FEET_APART_MAX_M`` apart; and the pelvis
        above ``K2S_POST_PELVIS_FRAC`` of its standing height; calm: COM and capture point
        ``K2S_POST_MARGIN_M`` inside the support, |COM acc| < ``K2S_POST_ACC``, mean |qd| and the pelvis
        pitch rate below ``K2S_POST_QD_RAD_S``; all of it held without a break for ``K2S_POST_HOLD_S``
        (so that ``step-to-stand`` takes over a settled stance, not a pass through one on the way up).

    Expected performance (failure test)
        Fails when the hands, head or torso touch the ground, when the trunk tilts beyond
        ``K2S_FAIL_TILT_DEG``, or after ``time_budget_s``.

    Parameters
        ``K2S_START_DEG`` (nominal kneel), ``K2S_*`` (shift, swing and plant targets and rates, lean,
        drive goal and speeds, COP law, gather step), gains ``K2S_ANKLE_GAINS``.

    Source
        Paper Table 1 (KneelToStand), section 6.1; the human half-kneel rise.
    """

    name = "kneel-to-stand-lunge"
    weight = 13
    sustaining = False
    characters = ("terminator2d",)
    time_budget_s = 6.0
    eval_horizon_s = 6.0

    pre = (KNEES_DOWN & HANDS_OFF & HEAD_TRUNK_OFF & C.trunk_tilt_below(KNEEL_TILT_DEG)
           & C.com_speed_below(K2S_PRE_COM_SPEED))
    post_stance = K2S_STEP_STANCE
    post = K2S_STEP_STANCE  # each instance adds "held for K2S_POST_HOLD_S" (see __init__)
    perf = HANDS_HEAD_TRUNK_OFF & C.trunk_tilt_below(K2S_FAIL_TILT_DEG)

    @classmethod
    def nominal_start(cls, kind: str) -> StartSpec:
        """Kneeling upright, as ``kneel`` leaves the body."""
        from stuntman.sim.world import CharacterConfig

        return StartSpec(CharacterConfig(kind=kind, name="c0", pose=dict(K2S_START_DEG),
                                         placement="ground", pitch_deg=K2S_START_PITCH_DEG),
                         goal=Goal("kneel-to-stand"))

    def __init__(self, info):
        super().__init__(info)
        self.kin = _Planar(info)
        self.kp, self.kv = gain_vectors(info, K2S_ANKLE_GAINS)
        self.q_base = info.pose_vector(dict(KNEEL_DEG, **K2S_ARMS_BACK_DEG))
        self.ix = self.kin.idx
        self.lo, self.hi = info.range_rad[:, 0].tolist(), info.range_rad[:, 1].tolist()
        self.weight_n = info.mass_kg * GRAVITY
        self.ankle_h = info.standing_pelvis_height_m - (self.kin.thigh + self.kin.shank)
        # the step stance must hold without a break for K2S_POST_HOLD_S (sensed each tick in ``step``)
        self.post = self.post_stance & C.Condition(f"step_stance_held>{K2S_POST_HOLD_S:g}s", "R(q_t)",
                                                   lambda s, g: self._stance_time(s) >= K2S_POST_HOLD_S)
        self._reset()

    def _reset(self) -> None:
        self.phase = "shift"
        self.t_phase = None
        self.pitch_des = 0.0
        self.target = None
        self.hip_des = (0.0, 0.0)
        self.rear_knee_x = 0.0
        self.rear_knee_q = 0.0
        self.swing_pt = (0.0, 0.0)
        self.gather_lifted = False
        self.stance_since = None
        self.stance_t = None
        self.com_ref_behind = 0.0
        self.front_ankle = (0.0, 0.0)

    def on_activate(self, s) -> None:
        self._reset()
        self.t_phase = s.t
        self.pitch_des = self.kin.trunk_pitch(s)
        self.target = self.q_base.copy()
        self.rear_knee_x = self.kin.points(s)[f"knee_{K2S_REAR}"][0]
        self.rear_knee_q = float(s.q[self._j("knee_flexion", K2S_REAR)])
        self.com_ref_behind = self.rear_knee_x - float(s.com[0])

    def _go(self, phase: str, s) -> None:
        self.phase = phase
        self.t_phase = s.t

    def _stance_time(self, s) -> float:
        """How long (s) the step stance has held without a break, up to this tick."""
        if s.t != self.stance_t:
            self.stance_t = s.t
            if self.post_stance.holds(s):
                if self.stance_since is None:
                    self.stance_since = s.t
            else:
                self.stance_since = None
        return 0.0 if self.stance_since is None else s.t - self.stance_since

    def _j(self, name, side=None) -> int:
        return self.ix[name if side is None else f"{name}_{side}"]

    def _ramp(self, T, i, goal_rad, rate) -> bool:
        step = rate * CONTROL_DT_S
        T[i] = T[i] + max(-step, min(step, goal_rad - T[i]))
        return abs(T[i] - goal_rad) < 1e-6

    def _thigh_fwd(self, P, side) -> float:
        """Thigh angle forward of vertical (rad, + knee ahead of the hip)."""
        hx, hz = P["hip"]
        kx, kz = P[f"knee_{side}"]
        return math.atan2(kx - hx, hz - kz)

    def _leg_ik(self, s, T, side, hip, ankle, flat=True) -> None:
        """Hip and knee targets that put the ankle joint at ``ankle`` from the hip at ``hip`` (knee
        forward); with ``flat`` the ankle keeps the sole level (within its range)."""
        l1, l2 = self.kin.thigh, self.kin.shank
        dx, dz = ankle[0] - hip[0], ankle[1] - hip[1]
        d = min(l1 + l2 - 1e-3, max(abs(l1 - l2) + 1e-3, math.hypot(dx, dz)))
        phi = math.atan2(-dx, -dz)
        gam = math.acos(max(-1.0, min(1.0, (l1 * l1 + l2 * l2 - d * d) / (2 * l1 * l2))))
        alp = math.acos(max(-1.0, min(1.0, (l1 * l1 + d * d - l2 * l2) / (2 * l1 * d))))
        a = phi - alp
        knee = math.pi - gam
        self._set(T, self._j("hip_flexion", side), s.root_pitch - a)
        self._set(T, self._j("knee_flexion", side), knee)
        if flat:
            self._set(T, self._j("ankle_dorsiflexion", side), a + knee)

    def _set(self, T, i, v) -> None:
        T[i] = min(self.hi[i], max(self.lo[i], v))

    def _trunk_by_hip(self, s, T, P, side) -> None:
        i = self._j("hip_flexion", side)
        self._set(T, i, s.q[i] + (self.pitch_des - P["trunk_pitch"]))

    def _front_cop(self, s, T) -> None:
        """Front ankle: centre of pressure by ``balance``'s law, about the front ankle, inside the foot."""
        i = self._j("ankle_dorsiflexion", K2S_FRONT)
        ax = float(s.ankle_pos[K2S_FRONT][0])
        dx = float(s.com[0]) - ax
        cop = dx + K2S_FRONT_COP_KX * (dx - K2S_FRONT_REF_AHEAD_M) + K2S_FRONT_COP_KV * float(s.com_vel[0])
        cop = max(self.info.foot_heel_x + K2S_COP_MARGIN_M, min(self.info.foot_toe_x - K2S_COP_MARGIN_M, cop))
        tau = -self.weight_n * cop
        self._set(T, i, torque_target(s.q[i], s.qd[i], tau, self.kp[i], self.kv[i]))

    def _move_pt(self, goal, speed) -> float:
        """Moves the swing ankle target toward ``goal`` at ``speed``; returns the remaining distance."""
        x, z = self.swing_pt
        dx, dz = goal[0] - x, goal[1] - z
        dist = math.hypot(dx, dz)
        stp = min(dist, speed * CONTROL_DT_S)
        if dist > 1e-9:
            self.swing_pt = (x + dx * stp / dist, z + dz * stp / dist)
        return dist - stp

    def _move_hip(self, goal, speed) -> None:
        hx, hz = self.hip_des
        dx, dz = goal[0] - hx, goal[1] - hz
        dist = math.hypot(dx, dz)
        stp = min(dist, speed * CONTROL_DT_S)
        if dist > 1e-9:
            self.hip_des = (hx + dx * stp / dist, hz + dz * stp / dist)

    def step(self, s) -> Command:
        if self.t_phase is None:
            self.on_activate(s)
        self._stance_time(s)
        P = self.kin.points(s)
        T = self.target
        F, R = K2S_FRONT, K2S_REAR
        if self.phase in ("shift", "fold", "swing", "plant"):
            # weight on the rear knee: the rear hip holds the trunk, the rear knee the COM
            self.pitch_des = math.radians(0.0 if self.phase == "shift" else K2S_KNEEL_PITCH_DEG)
            self._trunk_by_hip(s, T, P, R)
            self._set(T, self._j("knee_flexion", R), self.rear_knee_q)
            if self.phase == "shift":
                # kneel's balance law on both knees, with the COM reference moving back gradually
                self.com_ref_behind = min(K2S_COM_BEHIND_KNEE_M, self.com_ref_behind + K2S_SHIFT_RATE_M_S * CONTROL_DT_S)
                self._trunk_by_hip(s, T, P, R)
                self._trunk_by_hip(s, T, P, F)
                err = float(s.com[0]) - (P["knee_x"] - self.com_ref_behind)
                for side in "lr":
                    ik = self._j("knee_flexion", side)
                    self._set(T, ik, min(math.radians(KNEE_MAX_DEG), max(math.radians(KNEE_MIN_DEG), s.q[ik]
                              + KNEE_KX_RAD_PER_M * err + KNEE_KV_RAD_S_PER_M * float(s.com_vel[0]))))
                if ((abs(err) < K2S_SHIFT_TOL_M and self.com_ref_behind >= K2S_COM_BEHIND_KNEE_M
                        and s.com_speed < K2S_SHIFT_SPEED) or s.t - self.t_phase > K2S_SHIFT_MAX_S):
                    self._go("fold", s)
                    self.rear_knee_q = float(s.q[self._j("knee_flexion", R)])
                return Command("pd", T, self.kp, self.kv)
            ihf, ikf, iaf = self._j("hip_flexion", F), self._j("knee_flexion", F), self._j("ankle_dorsiflexion", F)
            if self.phase == "fold":
                self._ramp(T, ikf, math.radians(K2S_FOLD_KNEE_DEG), K2S_FOLD_RATE_RAD_S)
                self._ramp(T, iaf, math.radians(K2S_SWING_ANKLE_DEG), K2S_FOLD_RATE_RAD_S)
                if (not (_body(s, f"shank_{F}") or _body(s, f"foot_{F}"))
                        and s.q[ikf] > math.radians(K2S_FOLDED_KNEE_DEG)
                        and s.t - self.t_phase >= K2S_FOLD_MIN_S):
                    self._go("swing", s)
                    self.swing_pt = (float(s.ankle_pos[F][0]), float(s.ankle_pos[F][2]))
            elif self.phase == "swing":
                # knee folded, the thigh swings up in front (the knee rises above the hip)
                self._ramp(T, ikf, math.radians(K2S_FOLD_KNEE_DEG), K2S_FOLD_RATE_RAD_S)
                goal = s.root_pitch + math.radians(K2S_SWING_THIGH_DEG)
                thigh = self._thigh_fwd(P, F)
                self._set(T, iaf, math.radians(K2S_SWING_ANKLE_DEG if thigh < math.radians(K2S_DORSI_THIGH_DEG)
                                               else K2S_ANKLE_UP_DEG))
                if self._ramp(T, ihf, goal, K2S_SWING_RATE_RAD_S) and thigh > math.radians(K2S_SWING_THIGH_DEG - K2S_SWING_TOL_DEG):
                    self._go("plant", s)
                    self.swing_pt = (float(s.ankle_pos[F][0]), float(s.ankle_pos[F][2]))
            else:
                # the foot reaches forward and down to the half-kneel point, the sole levelling
                goal = (self.rear_knee_x + K2S_FOOT_AHEAD_M, self.ankle_h - K2S_PRESS_M)
                self._move_pt(goal, K2S_PLANT_SPEED_M_S)
                self._leg_ik(s, T, F, P["hip"], self.swing_pt)
                if s.foot_contact[F] and float(s.ankle_pos[F][0]) > P[f"knee_{R}"][0] + K2S_PLANT_AHEAD_M:
                    self._go("lean", s)
                    self.hip_des = P["hip"]
                    self.front_ankle = (float(s.ankle_pos[F][0]), float(s.ankle_pos[F][2]))
            return Command("pd", T, self.kp, self.kv)
        ax = self.front_ankle[0]
        if self.phase == "lean":
            self._ramp_pitch(math.radians(K2S_LEAN_PITCH_DEG), K2S_LEAN_RATE_RAD_S)
            self._move_hip((self.rear_knee_x + K2S_LEAN_HIP_AHEAD_M, self.hip_des[1]), K2S_HIP_SPEED_M_S)
            if (s.t - self.t_phase > K2S_SETTLE_S
                    and float(s.com[0]) > ax - K2S_DRIVE_COM_BEHIND_M):
                self._go("drive", s)
        if self.phase in ("drive", "gather"):
            self._ramp_pitch(0.0, K2S_DRIVE_PITCH_RATE_RAD_S)
            z = self.front_ankle[1] + K2S_DRIVE_HIP_Z_FRAC * (self.kin.thigh + self.kin.shank)
            ahead = K2S_DRIVE_HIP_AHEAD_M if self.phase == "drive" else K2S_GATHER_HIP_AHEAD_M
            self._move_hip((ax + ahead, z), K2S_DRIVE_SPEED_M_S)
        if self.phase == "drive":
            heel, toe = ax + self.info.foot_heel_x, ax + self.info.foot_toe_x
            if (s.pelvis_height > K2S_GATHER_PELVIS_FRAC * self.info.standing_pelvis_height_m
                    and heel + K2S_GATHER_MARGIN_M < float(s.com[0]) < toe - K2S_GATHER_MARGIN_M):
                self._go("gather", s)
                ra = s.ankle_pos[R]
                self.swing_pt = (float(ra[0]), float(ra[2]))
                self.gather_lifted = False
        # waist: trunk pitch relative to the pelvis (the hips carry the pelvis by leg IK)
        iw = self._j("waist_flexion")
        self._set(T, iw, s.q[iw] + (self.pitch_des - P["trunk_pitch"]))
        self._leg_ik(s, T, F, self.hip_des, self.front_ankle)
        if self.phase == "drive":
            self._front_cop(s, T)
            ra = s.ankle_pos[R]
            self._leg_ik(s, T, R, self.hip_des, (float(ra[0]), float(ra[2])), flat=False)
            self._ramp(T, self._j("ankle_dorsiflexion", R), math.radians(K2S_REAR_ANKLE_DEG), K2S_PLANT_RATE_RAD_S)
        elif self.phase == "gather":
            # the rear foot swings up and forward to K2S_GATHER_BEHIND_M behind the front ankle
            self._front_cop(s, T)
            gx = ax - K2S_GATHER_BEHIND_M
            if not self.gather_lifted:
                if self._move_pt((gx, self.ankle_h + K2S_GATHER_LIFT_M), K2S_GATHER_SPEED_M_S) < K2S_PT_TOL_M:
                    self.gather_lifted = True
            else:
                self._move_pt((gx, self.ankle_h - K2S_PRESS_M), K2S_GATHER_SPEED_M_S)
            self._leg_ik(s, T, R, P["hip"], self.swing_pt)
        else:
            rk = P[f"knee_{R}"]
            ih = self._j("hip_flexion", R)
            thigh_back = math.atan2(self.hip_des[0] - rk[0], self.hip_des[1] - rk[1])
            self._set(T, ih, s.root_pitch - thigh_back)
        return Command("pd", T, self.kp, self.kv)

    def _ramp_pitch(self, goal, rate) -> None:
        step = rate * CONTROL_DT_S
        self.pitch_des += max(-step, min(step, goal - self.pitch_des))


class KneelToStand(CompositeController):
    """``kneel-to-stand`` [KneelToStand]: from kneeling to a balanced stance, one controller to the supervisor.

    Description
        A composite (paper 3.1) of ``kneel-to-stand-lunge`` (kneel -> half-kneel -> dynamic rise into a narrow
        step stance) and ``step-to-stand`` (feet together, balanced). Child transitions are logged as
        ``kneel-to-stand/<child>``.
    Pre-conditions
        Those of the lunge (kneeling: both knees down, hands, head and trunk off the ground, trunk upright,
        slow); the composite does not bid for a plain step stance, which belongs to ``step-to-stand``.
    Post-conditions
        ``step-to-stand`` has succeeded: balance's pre-conditions hold, so ``balance`` takes over.
    Expected performance (failure test)
        A child fails and no other child can continue.
    Parameters
        Those of the children.
    Source
        Paper 6.3 (the terminator sequence: kneel -> kneel to stand -> balance), 3.1 (composites).
    """

    name = "kneel-to-stand"
    characters = ("terminator2d",)
    sustaining = False
    eval_horizon_s = KneelToStandLunge.eval_horizon_s + 5.0
    time_budget_s = float("inf")

    def __init__(self, info):
        from stuntman.controllers.stepping import StepToStand

        self.lunge = KneelToStandLunge(info)
        super().__init__(info, "kneel-to-stand", [self.lunge, StepToStand(info)], weight=KneelToStandLunge.weight)
        self.pre = self.lunge.pre

    def preconditions(self, s, goal=None) -> int:
        return self.lunge.preconditions(s, goal)

    @classmethod
    def nominal_start(cls, kind: str):
        return KneelToStandLunge.nominal_start(kind)
