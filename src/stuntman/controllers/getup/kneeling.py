"""Getting up via kneeling on the planar ``terminator2d``: ``kneel``.

Implemented: ``kneel`` from prone and ``kneel-to-stand`` (KneelToStand, a dynamic lunge through the
half-kneel into a step stance for ``step-to-stand``). From supine (LyingOnBackToKneel) a separate controller,
``kneel-from-back`` (``kneel_from_back.py``), rolls backward onto the belly and then runs this ``kneel``: here the
forward route (tucked sit -> over the feet) cannot work (with 20 deg of ankle dorsiflexion the COM stays about
0.33 m behind the ankles), so ``kneel``'s pre-conditions do not accept a supine body. The controller is a closed-loop finite state machine whose
transitions are triggered by sensed contacts, angles and the COM relative to the current support
(knees, feet, hands); elapsed time is only a safeguard (``time_budget_s``). It uses a small planar
forward-kinematics helper (``control.kinematics.Planar2D``) that turns the hinge angles, the pelvis position and the trunk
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

import dataclasses
import math

from stuntman.control import body_scale
from stuntman.control import conditions as C
from stuntman.control.composite import CompositeController
from stuntman.control.controller import Command, Controller, GainRow, Goal, StartSpec, gain_vectors, torque_target
from stuntman.control.kinematics import Planar2D
from stuntman.control.laws import clamp, cop_ankle_torque_nm, cop_offset_m
from stuntman.control.params import FrozenMap, Params
from stuntman.control.phases import PhaseMachine
from stuntman.controllers.getup.common import body_touches
from stuntman.sim.constants import CONTROL_DT_S, GRAVITY
from stuntman.sim.perturb import PerturbationBounds

K2S_FRONT, K2S_REAR = "l", "r"  # kneel-to-stand: the left leg swings forward, the right knee stays down


@dataclasses.dataclass(frozen=True)
class KneelParams(Params):
    """Tunables of ``kneel``. Defaults: the values it was written and tested with."""

    # --- poses (degrees; joints not listed are 0) -----------------------------------------------------
    # Lying face down at rest: arms along the trunk, feet pointed (instep on the floor).
    prone_lying_deg: FrozenMap = FrozenMap({"ankle_dorsiflexion": -40.0, "elbow_flexion": 10.0})
    # Push-up hand placement (``hands_deg``): prone_lying_deg with the elbows up and back, hands on the
    # floor beside the chest.
    hands_shoulder_flexion_deg: float = -60.0
    hands_elbow_flexion_deg: float = 145.0
    # Leg targets while the arms lift the chest (``tuck_deg``: prone_lying_deg with these): hips and knees
    # fully folded so the pelvis rises over the knees and travels back over the heels ("child's pose" on
    # straight arms).
    tuck_hip_flexion_deg: float = 125.0
    tuck_knee_flexion_deg: float = 140.0
    tuck_waist_flexion_deg: float = 20.0
    # Upright kneeling (the arms hang relaxed in front): the base targets of the rise and of the hold.
    kneel_deg: FrozenMap = FrozenMap({"hip_flexion": 6.0, "knee_flexion": 104.0, "ankle_dorsiflexion": -40.0,
                                      "shoulder_flexion": 20.0, "elbow_flexion": 20.0})

    # --- gains (per N m of strength) ------------------------------------------------------------------
    stiff_gains: tuple[GainRow, ...] = (GainRow("*", 4.0, 0.15),)
    soft_gains: tuple[GainRow, ...] = (GainRow("*", 1.0, 0.10),)

    # --- push-up and tuck -----------------------------------------------------------------------------
    hands_min_s: float = 0.3  # the arms need this long to fold before the hands can be judged placed
    shoulder_height_m: float = 0.60  # shoulder height the arms servo to while they carry the chest
    arm_fz_bias_n: float = 250.0  # vertical hand force (both hands) before feedback
    arm_kz_n_per_m: float = 1500.0  # per m of shoulder height error
    arm_dz_ns_per_m: float = 150.0  # per m/s of shoulder vertical speed
    arm_fz_max_n: float = 500.0
    arm_kx_n_per_m: float = 1500.0  # horizontal: shoulders toward a point hands_ahead_m behind the hands
    arm_dx_ns_per_m: float = 150.0
    hands_ahead_m: float = 0.15  # the hands stay this far ahead of the shoulders (the arms push the body back)
    arm_friction_use_frac: float = 0.6  # |Fx| <= this x Fz (floor friction is 1.0)
    tuck_hip_behind_knee_m: float = 0.20  # pelvis this far behind the knees: the tuck is done
    tuck_done_com_speed_m_s: float = 0.1
    tuck_rate_rad_s: float = 3.0  # hip and knee targets move from the sensed angles toward tuck_deg at this rate (the
    # knees slide in under the pelvis instead of throwing it up over the hands)

    # --- rise and hold on the knees -------------------------------------------------------------------
    rise_rate_rad_s: float = 1.0  # the desired trunk pitch goes to upright at this rate
    com_behind_knee_m: float = 0.05  # reference: the COM this far behind the knee joints (inside knee..toes)
    knee_kx_rad_per_m: float = 2.0  # knee target offset per m of COM error (COM too far back -> extend)
    knee_kv_rad_s_per_m: float = 0.5  # per m/s of COM velocity
    knee_min_deg: float = 85.0
    knee_max_deg: float = 140.0
    rise_arm_kz_n_per_m: float = 1500.0  # the arms only push while the shoulders are below shoulder_height_m
    hands_off_com_behind_knee_m: float = 0.02  # release the hands once the COM is this far behind the knees ...
    hands_off_trunk_deg: float = 40.0  # ... and the trunk is within this of vertical
    # rise: while the COM is further than this ahead of its reference behind the knees (a body whose folded
    # knees cannot carry the pelvis far enough back, e.g. a woman's shorter thighs: the COM ends the tuck at
    # the knees and the trunk's rise tips the body forward over them), the hands stay loaded (at least
    # arm_fz_bias_n) and push the body back (arm_kx_n_per_m per m beyond it, within arm_friction_use_frac)
    rise_back_deadband_m: float = 0.01
    rise_back_push: bool = True

    # --- conditions -----------------------------------------------------------------------------------
    clear_radius_m: float = 1.5  # no prop within this of the pelvis (the getting-up motions sweep about 1 m around it)
    lying_pelvis_max_m: float = 0.35  # pelvis below this (with the head or trunk down) counts as lying
    propped_com_speed_m_s: float = 0.1  # propped on the limbs, the body counts as at rest below this COM speed
    kneel_tilt_deg: float = 20.0
    kneel_com_speed_m_s: float = 0.05  # settled: kneel-to-stand starts from a calm kneel
    fail_tilt_deg: float = 75.0  # on the knees (after the hands left), the trunk falls beyond this: failure
    # the get-up is a controlled motion (its own COM peaks at about 0.9 m/s in the tuck): a body sliding or
    # thrown faster than this is out of the controller's competence (e.g. shoved along the floor)
    fail_com_speed_m_s: float = 1.3
    # pre-condition sampling (paper 4.2.2): shoves along the floor big enough that some starts slide or
    # bounce beyond fail_com_speed_m_s, and posture offsets that put arms and legs in varied places, so that the
    # sampled starts give both outcomes (the default bounds never make kneel fail)
    sampling_force_max_n: float = 1500.0
    sampling_duration_s: float = 0.3
    sampling_target_offset_rad: float = 0.3
    # the control law's absolute numbers (``KNEEL_BODY_DIMS``) are the reference body's and are rescaled to
    # the body (``control.body_scale``: forces by body weight, distances by stature or leg length, speeds
    # by the pendulum's); the conditions' thresholds are not rescaled
    scale_to_body: bool = True


def hands_deg(p: KneelParams) -> dict[str, float]:
    """The push-up hand placement: ``prone_lying_deg`` with the ``hands_*`` shoulder and elbow angles."""
    return dict(p.prone_lying_deg, shoulder_flexion=p.hands_shoulder_flexion_deg,
                elbow_flexion=p.hands_elbow_flexion_deg)


def tuck_deg(p: KneelParams) -> dict[str, float]:
    """The leg targets of the tuck: ``prone_lying_deg`` with the ``tuck_*`` hip, knee and waist angles."""
    return dict(p.prone_lying_deg, hip_flexion=p.tuck_hip_flexion_deg, knee_flexion=p.tuck_knee_flexion_deg,
                waist_flexion=p.tuck_waist_flexion_deg)


# {field: dimension} of kneel's law rescaled to the body (``control.body_scale.scaled``)
KNEEL_BODY_DIMS = FrozenMap({
    "arm_fz_bias_n": "force", "arm_fz_max_n": "force", "arm_kz_n_per_m": "stiffness",
    "arm_dz_ns_per_m": "damping", "arm_kx_n_per_m": "stiffness", "arm_dx_ns_per_m": "damping",
    "rise_arm_kz_n_per_m": "stiffness", "shoulder_height_m": "length", "hands_ahead_m": "length",
    "tuck_hip_behind_knee_m": "leg", "com_behind_knee_m": "leg", "hands_off_com_behind_knee_m": "leg",
    "rise_back_deadband_m": "leg",
    "knee_kx_rad_per_m": "per_length", "knee_kv_rad_s_per_m": "per_speed", "tuck_done_com_speed_m_s": "speed"})

PROP_BODIES = ("forearm_l", "forearm_r", "thigh_l", "thigh_r", "shank_l", "shank_r")  # non-foot supports


def _knees_down(s) -> bool:
    return body_touches(s, "shank_l") and body_touches(s, "shank_r")


def _hands_down(s) -> bool:
    return body_touches(s, "forearm_l") or body_touches(s, "forearm_r")


def _head_or_trunk_down(s) -> bool:
    return body_touches(s, "head") or body_touches(s, "torso")


def _nothing_in_the_way(s, radius_m: float) -> bool:
    """No prop within ``radius_m`` of the pelvis (the getting-up motions sweep about 1 m around it)."""
    x = float(s.root_pos[0])
    return all(abs(p.x - x) > radius_m for p in s.props)


def _lying_down(s, pelvis_max_m: float) -> bool:
    """Prone on the ground: ``Sensors.lying``, or (e.g. curled up in ``default``'s relaxed posture)
    trunk beyond 45 deg from vertical with the pelvis low (below ``pelvis_max_m``) and the head or trunk on
    the ground. (Supine does not qualify: ``kneel-from-back`` handles it.)"""
    if s.orientation != "prone":
        return False
    low = s.pelvis_height < pelvis_max_m
    return s.lying or (low and (_head_or_trunk_down(s) or body_touches(s, "pelvis")))


def _prone_propped(s, pelvis_max_m: float) -> bool:
    """Prone and low (pelvis below ``pelvis_max_m``), propped on forearms, thighs or knees (as ``default``'s
    relaxed posture leaves the body after ``dive``): head, torso and pelvis may be off the ground; the feet
    alone do not count."""
    if s.orientation != "prone" or s.pelvis_height >= pelvis_max_m:
        return False
    return any(body_touches(s, b) for b in PROP_BODIES)


def nothing_in_the_way(radius_m: float) -> C.Condition:
    """``C_e``: no prop within ``radius_m`` of the pelvis (shared with ``kneel-from-back``)."""
    return C.Condition(f"no_prop_within_{radius_m:g}m", "C_e", lambda s, g: _nothing_in_the_way(s, radius_m))


KNEES_DOWN = C.Condition("both_knees_on_ground", "C_e", lambda s, g: _knees_down(s))
HANDS_OFF = C.Condition("hands_off_ground", "C_e", lambda s, g: not _hands_down(s))
HEAD_TRUNK_OFF = C.Condition("head_and_torso_off_ground", "C_e", lambda s, g: not _head_or_trunk_down(s))
HANDS_HEAD_TRUNK_OFF = HANDS_OFF & HEAD_TRUNK_OFF


def kneel_conditions(p: KneelParams) -> tuple[C.Condition, C.Condition, C.Condition, C.Condition]:
    """(pre, post, perf_kneeling, perf_controlled) of ``kneel`` for params ``p`` (an instance combines the
    two performance tests with its phase)."""
    lying_down = C.Condition("lying_prone", "C_e", lambda s, g: _lying_down(s, p.lying_pelvis_max_m))
    prone_propped = C.Condition(f"prone_propped_on_limbs(pelvis<{p.lying_pelvis_max_m:g}m)", "C_e",
                                lambda s, g: _prone_propped(s, p.lying_pelvis_max_m))
    pre = nothing_in_the_way(p.clear_radius_m) & ((lying_down & C.at_rest())
                                                  | (prone_propped & C.com_speed_below(p.propped_com_speed_m_s)))
    post = (KNEES_DOWN & HANDS_OFF & HEAD_TRUNK_OFF & C.trunk_tilt_below(p.kneel_tilt_deg)
            & C.com_speed_below(p.kneel_com_speed_m_s))
    perf_kneeling = KNEES_DOWN & HEAD_TRUNK_OFF & C.trunk_tilt_below(p.fail_tilt_deg)
    perf_controlled = C.Condition(f"|com_vel|<{p.fail_com_speed_m_s:g}m/s", "C_b",
                                  lambda s, g: s.com_speed < p.fail_com_speed_m_s)
    return pre, post, perf_kneeling, perf_controlled


class Kneel(PhaseMachine, Controller):
    """``kneel`` [LyingOnBellyToKneel]: from lying prone at rest to kneeling (from supine: ``kneel-from-back``).

    Description
        From prone: the arms fold into a push-up (elbows up, hands beside the chest); then the arms lift
        the chest (hand forces through the Jacobian transpose hold the shoulders at
        ``shoulder_height_m``, ``hands_ahead_m`` behind the hands) while the hips and knees fold fully:
        the pelvis rises over the knees and travels back over the heels (on straight arms); the hip and
        knee targets move from the sensed angles toward ``tuck_deg(params)`` at ``tuck_rate_rad_s`` so the knees
        slide in under the pelvis instead of throwing it up over the hands (which, from the curled states
        ``default`` leaves after ``dive``, could leave the body crouched on its toes). Once the
        pelvis is ``tuck_hip_behind_knee_m`` behind the knees and the body is slow, the rise starts:
        the desired trunk pitch goes to upright at ``rise_rate_rad_s`` (hip servos), the knees keep
        the COM ``com_behind_knee_m`` behind the knee joints (inside the knee-to-toe support), and the
        arms push only while the shoulders are low; once the COM is behind the knees and the trunk is
        within ``hands_off_trunk_deg`` of vertical the hands leave the floor and the same balance law
        holds the kneel.

    Pre-conditions
        ``C_e``: nothing within ``clear_radius_m`` (1.5 m), and either lying prone (``Sensors.lying``, or curled with
        the
        pelvis below ``lying_pelvis_max_m`` and the head or trunk on the ground) at rest (``R(q)``), or
        prone and propped on the limbs: pelvis below ``lying_pelvis_max_m`` with forearms, thighs or
        shanks (``PROP_BODIES``) on the ground, head, torso and pelvis possibly off it (the state
        ``dive`` and ``default``'s relaxed posture leave), with |COM vel| < ``propped_com_speed_m_s``
        (``C_b``).

    Post-conditions
        ``C_e``: both knees on the ground (shank contacts), hands off the ground, head and torso off.
        ``R(q)``: trunk within ``kneel_tilt_deg`` of vertical. ``C_b``: |COM velocity| <
        ``kneel_com_speed_m_s`` (a settled kneel: ``kneel-to-stand`` starts from a calm state; handing over
        at 0.1 m/s, still rising, made the lunge fail in one of ten terminator seeds).

    Expected performance (failure test)
        Fails once the hands have left the floor (phase "up", a physical event) when the trunk tilts
        beyond ``fail_tilt_deg`` or the head or torso touches the ground, or when the knees leave the
        ground; and when ``time_budget_s`` passes before the hands have left the floor (holding the
        kneel afterwards has no time limit). Throughout: the COM moves faster than ``fail_com_speed_m_s``
        (the get-up itself peaks near 0.9 m/s; faster, the body is sliding or thrown, not getting up).
        ``sampling_bounds`` (``sampling_*``: shoves along the floor, posture offsets) give sampled starts
        of both outcomes for pre-condition learning (about 60-70 % successes).

    Parameters
        ``KneelParams``: poses ``hands_deg(params)``, ``tuck_deg(params)``, ``kneel_deg``; gains
        ``stiff_gains``/``soft_gains``; arm force law
        ``arm_*``; tuck ramp ``tuck_rate_rad_s``; rise law ``rise_rate_rad_s``, ``com_behind_knee_m``,
        ``knee_k*``; failure speed ``fail_com_speed_m_s``; sampling bounds ``sampling_*``.

    Source
        Paper Table 1 (LyingOnBellyToKneel), Fig. 4.
    """

    name = "kneel"
    weight = 12
    characters = ("terminator2d",)
    time_budget_s = 8.0
    eval_horizon_s = 8.0

    params_cls = KneelParams
    # class-level conditions are those of the default params; an instance rebuilds them from its own
    pre, post, perf_kneeling, perf_controlled = kneel_conditions(KneelParams())
    sampling_bounds = PerturbationBounds(KneelParams.sampling_force_max_n, KneelParams.sampling_duration_s,
                                         KneelParams.sampling_target_offset_rad)

    @classmethod
    def nominal_start(cls, kind: str) -> StartSpec:
        from stuntman.sim.world import CharacterConfig

        return StartSpec(CharacterConfig(kind=kind, name="c0", pose=dict(cls.default_params().prone_lying_deg),
                                         placement="ground", pitch_deg=90.0), goal=Goal("kneel"))

    def __init__(self, info, params=None):
        super().__init__(info, params)
        p = self.params
        if p != KneelParams():  # the class level already holds the defaults'
            pre, post, self.perf_kneeling, self.perf_controlled = kneel_conditions(p)
            self.adopt_conditions(Kneel, (pre, post, Kneel.perf))
        # the law's numbers for this body (the reference body: p itself)
        self.law = body_scale.scaled(p, info, KNEEL_BODY_DIMS) if p.scale_to_body else p
        self.kin = Planar2D(info)
        self.kp, self.kv = gain_vectors(info, p.stiff_gains)
        self.kp_soft, self.kv_soft = gain_vectors(info, p.soft_gains)
        self.q_hands = info.pose_vector(hands_deg(p))
        self.q_tuck = info.pose_vector(tuck_deg(p))
        self.q_kneel = info.pose_vector(p.kneel_deg)
        idx = self.kin.idx
        self.i_hip = [idx["hip_flexion_l"], idx["hip_flexion_r"]]
        self.i_knee = [idx["knee_flexion_l"], idx["knee_flexion_r"]]
        self.knee_lo, self.knee_hi = math.radians(p.knee_min_deg), math.radians(p.knee_max_deg)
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

    def _arms(self, s, P, target, fx, fz) -> None:
        for i, tau in self.kin.arm_torques(s, fx, fz):
            target[i] = torque_target(s.q[i], s.qd[i], tau, self.kp[i], self.kv[i])

    def _balance_knees(self, s, P, target) -> None:
        """Hips: trunk pitch toward ``pitch_des``; knees: COM toward ``com_behind_knee_m`` behind the knees."""
        p = self.law
        pt = P["trunk_pitch"]
        for i in self.i_hip:
            target[i] = s.q[i] + (self.pitch_des - pt)
        err = float(s.com[0]) - (P["knee_x"] - p.com_behind_knee_m)
        for i in self.i_knee:
            target[i] = min(self.knee_hi, max(self.knee_lo, s.q[i] + p.knee_kx_rad_per_m * err
                                              + p.knee_kv_rad_s_per_m * float(s.com_vel[0])))

    def step(self, s) -> Command:
        p = self.law
        if self.t_phase is None:
            self.t_phase = s.t
        P = self.kin.points(s)
        sx, sz = P["shoulder"]
        vx, vz = (0.0, 0.0) if self.prev_sh is None else ((sx - self.prev_sh[0]) / CONTROL_DT_S,
                                                          (sz - self.prev_sh[1]) / CONTROL_DT_S)
        self.prev_sh = (sx, sz)
        t = s.t - self.t_phase
        if self.phase == "hands":
            if t > p.hands_min_s and body_touches(s, "forearm_l") and body_touches(s, "forearm_r") and s.at_rest:
                self._go("tuck", s)
                self.leg_target = {i: float(s.q[i]) for i in self.i_hip + self.i_knee}
            else:
                return Command("pd", self.q_hands, self.kp_soft, self.kv_soft)
        hand_x = 0.5 * (P["hand_l"][0] + P["hand_r"][0])
        if self.phase == "tuck":
            if (P["hip"][0] < P["knee_x"] - p.tuck_hip_behind_knee_m and s.com_speed < p.tuck_done_com_speed_m_s
                    and _knees_down(s)):
                self._go("rise", s)
                self.pitch_des = P["trunk_pitch"]
            else:
                target = self.q_tuck.copy()
                step = p.tuck_rate_rad_s * CONTROL_DT_S
                for i, v in self.leg_target.items():
                    v += max(-step, min(step, float(self.q_tuck[i]) - v))
                    self.leg_target[i] = target[i] = v
                fz = min(p.arm_fz_max_n, max(0.0, p.arm_fz_bias_n + p.arm_kz_n_per_m * (p.shoulder_height_m - sz)
                                             - p.arm_dz_ns_per_m * vz))
                fx = p.arm_kx_n_per_m * (hand_x - p.hands_ahead_m - sx) - p.arm_dx_ns_per_m * vx
                fx = max(-p.arm_friction_use_frac * fz, min(p.arm_friction_use_frac * fz, fx))
                self._arms(s, P, target, fx, fz)
                return Command("pd", target, self.kp, self.kv)
        target = self.q_kneel.copy()
        ahead = float(s.com[0]) - (P["knee_x"] - p.com_behind_knee_m) - p.rise_back_deadband_m
        self.pitch_des = max(0.0, self.pitch_des - p.rise_rate_rad_s * CONTROL_DT_S)
        self._balance_knees(s, P, target)
        if self.phase == "rise":
            if (float(s.com[0]) < P["knee_x"] - p.hands_off_com_behind_knee_m
                    and P["trunk_pitch"] < math.radians(p.hands_off_trunk_deg)):
                self._go("up", s)
            else:
                fz = min(p.arm_fz_max_n, max(0.0, p.rise_arm_kz_n_per_m * (p.shoulder_height_m - sz)))
                fx = 0.0
                if p.rise_back_push and ahead > 0.0:
                    fz = max(fz, p.arm_fz_bias_n)
                    fx = max(-p.arm_friction_use_frac * fz, -p.arm_kx_n_per_m * ahead)
                self._arms(s, P, target, fx, fz)
        return Command("pd", target, self.kp, self.kv)


# ======================================================================================================
# kneel-to-stand [KneelToStand]: the dynamic lunge (half-kneel, lean, drive up)
# ======================================================================================================
@dataclasses.dataclass(frozen=True)
class KneelToStandParams(Params):
    """Tunables of ``kneel-to-stand-lunge`` (the first child of ``kneel-to-stand``). Defaults: the values it
    was written and tested with."""

    start_hip_deg: float = 24.0  # nominal start (deg; ``start_deg``: kneel_deg with these)
    start_knee_deg: float = 116.0
    start_pitch_deg: float = 8.0
    # --- poses (degrees) -------------------------------------------------------------------
    # arms a little back throughout (COM back; arms forward in the lean was tried and lowered the success rate)
    arms_back_deg: FrozenMap = FrozenMap({"shoulder_flexion": -20.0, "elbow_flexion": 10.0})
    # The tall kneel as ``kneel`` left it when it handed over at 0.1 m/s (measured at its success over seeds):
    # pelvis pitched a little forward, thighs forward of vertical, so the COM is behind the knees. (Since kneel
    # hands over settled, at its kneel_com_speed_m_s, it ends nearer hip 12 / knee 108 / pitch 2 deg; a placed start at
    # those angles gave the lunge 13/20 against 20/20 here, while the chain from kneel's real end states
    # succeeded in 20/20 dive chains and 10/10 terminator seeds, so the nominal start was kept.)
    # --- swinging the front leg into the half-kneel ----------------------------------------
    fold_knee_deg: float = 140.0  # the front knee folds (shank off the floor) ...
    fold_rate_rad_s: float = 4.0
    fold_min_s: float = 0.16  # the fold lasts at least this long (the foot is pointed before the swing)
    folded_knee_deg: float = 136.0  # ... folded this far with no shank or foot contact: swing
    swing_ankle_deg: float = -32.9  # the swinging foot pointed (toes back): it clears the floor
    swing_thigh_deg: float = 110.0  # "swing": the folded front thigh swings up to this (deg forward of down) ...
    swing_rate_rad_s: float = 13.7  # ... at this rate (fast: the pointed foot skims past the floor)
    swing_tol_deg: float = 15.0  # the swing ends once the thigh is within this of swing_thigh_deg
    dorsi_thigh_deg: float = 90.0  # the foot stays pointed until the thigh passes this, then dorsiflexes
    ankle_up_deg: float = 20.0  # (its range limit)
    foot_ahead_m: float = 0.609  # "plant": then to this far ahead of the rear knee ...
    press_m: float = 0.02  # ... this far below its standing height (presses the foot down) ...
    plant_speed_m_s: float = 0.8  # ... at this speed, the sole level once the ankle is ahead of the hip
    plant_rate_rad_s: float = 2.0
    plant_ahead_m: float = 0.25  # the front foot counts as planted only this far ahead of the rear knee
    kneel_pitch_deg: float = -3.189  # trunk pitch held while on one knee (slightly back: the swing leg goes forward)
    com_behind_knee_m: float = 0.069  # the rear knee servo keeps the COM this far behind the rear knee
    shift_rate_m_s: float = 0.1  # "shift": kneel's knee law moves the COM reference back at this rate ...
    shift_tol_m: float = 0.015  # ... until the COM is within this of it ...
    shift_speed_m_s: float = 0.08  # ... and slower than this (m/s)
    shift_max_s: float = 2.0  # safeguard
    # --- lean and drive ---------------------------------------------------------------------
    settle_s: float = 0.124  # the planted foot settles this long (safeguard) before the lean
    lean_pitch_deg: float = 18.8  # trunk pitch of the lean over the front thigh
    lean_rate_rad_s: float = 3.121
    lean_hip_ahead_m: float = 0.572  # the hip goal moves to this far ahead of the rear knee in the lean
    hip_speed_m_s: float = 0.5  # speed of the hip goal in the lean (m/s)
    drive_com_behind_m: float = 0.302  # the drive starts when the COM is within this of the front ankle
    drive_hip_ahead_m: float = 0.104  # drive: hip goal this far ahead of the front ankle ...
    drive_hip_z_frac: float = 0.929  # ... at this fraction of the standing hip height above the ankle
    drive_speed_m_s: float = 0.889  # speed of the hip goal in the drive
    drive_pitch_rate_rad_s: float = 1.723  # the trunk comes upright at this rate
    gather_pelvis_frac: float = 0.834  # "gather": once the pelvis is this high (fraction of standing) ...
    gather_margin_m: float = 0.068  # ... and the COM this far inside the front foot, the rear foot swings ...
    gather_behind_m: float = 0.288  # ... to this far behind the front ankle ...
    gather_lift_m: float = 0.071  # ... lifting this high (ankle above its standing height) ...
    gather_speed_m_s: float = 0.3  # ... at this speed
    gather_hip_ahead_m: float = 0.062  # the hip goal over the front foot meanwhile (ahead of its ankle)
    pt_tol_m: float = 0.02  # the lifted rear ankle target counts as reached within this (m)
    rear_ankle_deg: float = 18.7  # drive: rear ankle target (dorsiflexed: the toes tuck under and push off)
    # front ankle COP law (as balance): COP offset beyond the COM projection per m of COM offset from the
    # reference and per m/s of COM velocity; the random search drove both to 0 (COP under the COM, clamped
    # inside the foot: the ankle holds the body still rather than pushing it back)
    front_cop_kx_m_per_m: float = 0.0  # (m/m)
    front_cop_kv_s: float = 0.0  # (s)
    front_ref_ahead_m: float = 0.04  # COM reference ahead of the front ankle (m)
    cop_margin_m: float = 0.02  # the COP stays this far inside heel and toe (m)
    ankle_gains: tuple[GainRow, ...] = (GainRow("*", 4.0, 0.15), GainRow("ankle_dorsiflexion", 2.0, 0.10))
    # --- conditions -----------------------------------------------------------------------
    pre_com_speed_m_s: float = 0.2  # m/s: kneel-to-stand also starts from a slightly moving kneel
    feet_apart_m: float = 0.1  # step stance: ankles at least this far apart along x ...
    feet_apart_max_m: float = 0.45  # ... and at most this (a stance step-to-stand can close)
    post_speed_m_s: float = 0.3  # m/s (step-to-stand allows 0.5)
    # a calm hand-over, not a pass through a step stance on the way up:
    post_margin_m: float = 0.03  # COM and capture point this far inside the support (m)
    post_acc_m_s2: float = 1.0  # |COM acc| below this (m/s^2)
    post_qd_rad_s: float = 0.5  # mean |qd| of the hinges and |pelvis pitch rate| below this (rad/s)
    post_hold_s: float = 0.3  # all of the step stance holds this long without a break (s)
    post_tilt_deg: float = 25.0  # trunk within this of vertical (step-to-stand's pre)
    post_pelvis_frac: float = 0.75  # pelvis above this fraction of the standing height: really up
    fail_tilt_deg: float = 70.0  # expected performance: trunk beyond this from vertical is a fall
    # --- kneel's values the lunge shares (the kneel pose, its knee balance law and its kneeling tilt) -----
    kneel_deg: FrozenMap = KneelParams.kneel_deg
    kneel_tilt_deg: float = KneelParams.kneel_tilt_deg
    knee_kx_rad_per_m: float = KneelParams.knee_kx_rad_per_m
    knee_kv_rad_s_per_m: float = KneelParams.knee_kv_rad_s_per_m
    knee_min_deg: float = KneelParams.knee_min_deg
    knee_max_deg: float = KneelParams.knee_max_deg
    # the law's distances, speeds and rates (``LUNGE_BODY_DIMS``) are the reference body's and are rescaled
    # to the body's leg length and pendulum time (``control.body_scale``); the conditions are not rescaled
    scale_to_body: bool = True
    # per-body correction (``lunge_body_adjusted``): {field: value added on a female body}, applied before the
    # rescaling; the male body runs the law unchanged. The female segment table's thigh is 12 % shorter
    # relative to the shank, so on the rear knee her hips sit about 5 cm lower and (with the 140 deg knee
    # limit) the folded front leg's pointed foot catches the floor under them, where the man's catches about
    # 4 cm further forward of his COM: he rises from a squat over it, she pitched forward over it with the male
    # law (0/28 female in ``evaluate --vary``), which stature and leg-length rescaling cannot express. All zero
    # here; the params file holds the searched values (spec ``kneel-to-stand-female``).
    female_adjust: FrozenMap = FrozenMap({k: 0.0 for k in (
        "kneel_pitch_deg", "com_behind_knee_m", "swing_thigh_deg", "foot_ahead_m", "plant_ahead_m", "press_m",
        "settle_s", "lean_pitch_deg", "lean_hip_ahead_m", "hip_speed_m_s", "drive_com_behind_m", "drive_hip_ahead_m",
        "drive_speed_m_s", "drive_hip_z_frac", "drive_pitch_rate_rad_s", "gather_pelvis_frac")})


# {field: dimension} of the lunge's law rescaled to the body (``control.body_scale.scaled``)
LUNGE_BODY_DIMS = FrozenMap({
    **{f: "leg" for f in ("foot_ahead_m", "press_m", "plant_ahead_m", "com_behind_knee_m", "shift_tol_m",
                          "lean_hip_ahead_m", "drive_com_behind_m", "drive_hip_ahead_m", "gather_margin_m",
                          "gather_behind_m", "gather_lift_m", "gather_hip_ahead_m", "pt_tol_m", "front_ref_ahead_m")},
    **{f: "speed" for f in ("plant_speed_m_s", "shift_rate_m_s", "shift_speed_m_s", "hip_speed_m_s",
                            "drive_speed_m_s", "gather_speed_m_s")},
    **{f: "rate" for f in ("fold_rate_rad_s", "swing_rate_rad_s", "plant_rate_rad_s", "lean_rate_rad_s",
                           "drive_pitch_rate_rad_s")},
    **{f: "time" for f in ("fold_min_s", "settle_s")},
    "knee_kx_rad_per_m": "per_length", "knee_kv_rad_s_per_m": "per_speed"})


def lunge_body_adjusted(p: KneelToStandParams, info) -> KneelToStandParams:
    """``p`` with its ``female_adjust`` added to the named fields on a female body; ``p`` itself on a male
    body or where every correction is 0. A key that is not a number field of ``p`` raises ``ValueError``."""
    bad = sorted(k for k in p.female_adjust
                 if not isinstance(getattr(p, k, None), (int, float)) or isinstance(getattr(p, k), bool))
    if bad:
        raise ValueError(f"female_adjust: {bad[0]!r} is not a number field of KneelToStandParams")
    if info.sex != "female":
        return p
    d = {k: getattr(p, k) + v for k, v in p.female_adjust.items() if v != 0.0}
    return p.replace(**d) if d else p


def start_deg(p: KneelToStandParams) -> dict[str, float]:
    """The nominal start of the lunge: ``kneel_deg`` with ``start_hip_deg`` and ``start_knee_deg``."""
    return dict(p.kneel_deg, hip_flexion=p.start_hip_deg, knee_flexion=p.start_knee_deg)


def _feet_apart_x(s) -> float:
    return abs(float(s.ankle_pos["l"][0]) - float(s.ankle_pos["r"][0]))


def step_stance(p: KneelToStandParams) -> C.Condition:
    """The lunge's post-condition without the hold time: a calm step stance inside step-to-stand's pre."""
    return (C.feet_on_ground() & C.com_in_support(p.post_margin_m)
            & C.capture_point_in_support(p.post_margin_m) & C.com_speed_below(p.post_speed_m_s)
            & C.com_acc_below(p.post_acc_m_s2) & C.Condition(f"mean|qd|<{p.post_qd_rad_s:g}rad/s", "R(q)",
                                                             lambda s, g: float(abs(s.qd).mean()) < p.post_qd_rad_s)
            & C.Condition(f"|pelvis_pitch_rate|<{p.post_qd_rad_s:g}rad/s", "R(q)",
                          lambda s, g: abs(s.root_pitch_rate) < p.post_qd_rad_s)
            & C.trunk_tilt_below(p.post_tilt_deg) & C.only_feet_touch()
            & C.Condition(f"ankles_apart>{p.feet_apart_m:g}m", "R(q)",
                          lambda s, g: _feet_apart_x(s) > p.feet_apart_m)
            & C.Condition(f"ankles_apart<{p.feet_apart_max_m:g}m", "R(q)",
                          lambda s, g: _feet_apart_x(s) < p.feet_apart_max_m)
            & C.Condition(f"pelvis>{p.post_pelvis_frac:g}*standing", "R(q)",
                          lambda s, g: s.pelvis_height > p.post_pelvis_frac
                          * s.info.standing_pelvis_height_m))


def lunge_conditions(p: KneelToStandParams) -> tuple[C.Condition, C.Condition, C.Condition]:
    """(pre, post_stance, perf) of ``kneel-to-stand-lunge`` for params ``p`` (an instance adds the hold
    time to its post-condition)."""
    pre = (KNEES_DOWN & HANDS_OFF & HEAD_TRUNK_OFF & C.trunk_tilt_below(p.kneel_tilt_deg)
           & C.com_speed_below(p.pre_com_speed_m_s))
    perf = HANDS_HEAD_TRUNK_OFF & C.trunk_tilt_below(p.fail_tilt_deg)
    return pre, step_stance(p), perf


class KneelToStandLunge(PhaseMachine, Controller):
    """``kneel-to-stand-lunge``: from kneeling upright to a step stance by a dynamic lunge (the first child of the composite ``kneel-to-stand``).

    Description
        A closed-loop FSM (transitions on sensed contacts, COM and joint angles; time only as a
        safeguard). "shift": ``kneel``'s knee balance law moves the COM back to
        ``com_behind_knee_m`` behind the knees (reference moving at ``shift_rate_m_s``) so the
        rear (right) shank alone can carry the body. "fold": the front (left) knee folds fully with the
        foot pointed until the shank is off the floor. "swing": the folded thigh swings up in front
        fast (``swing_rate_rad_s``: the pointed foot skims past the floor, dorsiflexing once the
        thigh passes ``dorsi_thigh_deg``); the rear hip holds the trunk upright meanwhile. "plant":
        leg inverse kinematics moves the front ankle to ``foot_ahead_m`` ahead of the rear knee, the
        sole level, until the front foot touches there: the half-kneel. "lean": the trunk pitches to
        ``lean_pitch_deg`` over the front thigh and the hip goal moves forward
        (``lean_hip_ahead_m``); "drive" (once the COM is within ``drive_com_behind_m`` of the
        front ankle): the hip goal rises over the front foot (both legs by inverse kinematics, the rear
        one extending and pushing off its tucked toes), the trunk comes upright and the front ankle
        places the centre of pressure by ``balance``'s COP law (the search set its gains to 0: COP under the
        COM, clamped inside the foot), arresting the forward motion.
        "gather" (pelvis above ``gather_pelvis_frac`` of standing, COM inside the front foot):
        the rear foot swings up and forward to ``gather_behind_m`` behind the front ankle. (In
        practice the drive alone already ends in the step stance: the rear leg, held at full reach
        toward its own ankle while the hip goal moves forward, lifts the rear foot and carries it
        forward; "gather" did not trigger in the 20 evaluation trials and is kept as a fallback.) The
        result is a narrow step stance that ``step-to-stand`` closes (then ``balance``). The drive and
        gather numbers come from a random search over seeds (benchmarks kept in /tmp).

    Pre-conditions
        ``kneel``'s post-condition with the speed relaxed: both knees down, hands, head and torso off
        the ground, trunk within 20 deg of vertical, |COM vel| < ``pre_com_speed_m_s``.

    Post-conditions
        A step stance within ``step-to-stand``'s pre-condition: both feet down, COM inside the
        support, |COM vel| < ``post_speed_m_s``, trunk within ``post_tilt_deg``, only the feet
        touch, ankles between ``feet_apart_m`` and ``feet_apart_max_m`` apart; and the pelvis
        above ``post_pelvis_frac`` of its standing height; calm: COM and capture point
        ``post_margin_m`` inside the support, |COM acc| < ``post_acc_m_s2``, mean |qd| and the pelvis
        pitch rate below ``post_qd_rad_s``; all of it held without a break for ``post_hold_s``
        (so that ``step-to-stand`` takes over a settled stance, not a pass through one on the way up).

    Expected performance (failure test)
        Fails when the hands, head or torso touch the ground, when the trunk tilts beyond
        ``fail_tilt_deg``, or after ``time_budget_s``.

    Parameters
        ``KneelToStandParams``: ``start_deg(params)`` (nominal kneel), the rest (shift, swing and plant targets and
        rates, lean,
        drive goal and speeds, COP law, gather step), gains ``ankle_gains``; ``female_adjust`` (added on a female
        body, ``lunge_body_adjusted``).

    Source
        Paper Table 1 (KneelToStand), section 6.1; the human half-kneel rise.
    """

    name = "kneel-to-stand-lunge"
    weight = 13
    sustaining = False
    characters = ("terminator2d",)
    time_budget_s = 6.0
    eval_horizon_s = 6.0

    params_cls = KneelToStandParams
    # class-level conditions are those of the default params; an instance rebuilds them from its own
    pre, post_stance, perf = lunge_conditions(KneelToStandParams())
    post = post_stance  # each instance adds "held for post_hold_s" (see __init__)

    @classmethod
    def nominal_start(cls, kind: str) -> StartSpec:
        """Kneeling upright, as ``kneel`` leaves the body."""
        from stuntman.sim.world import CharacterConfig

        p = cls.default_params()
        return StartSpec(CharacterConfig(kind=kind, name="c0", pose=start_deg(p),
                                         placement="ground", pitch_deg=p.start_pitch_deg),
                         goal=Goal("kneel-to-stand"))

    def __init__(self, info, params=None):
        super().__init__(info, params)
        p = self.params
        if p != KneelToStandParams():  # the class level already holds the defaults'
            pre, self.post_stance, perf = lunge_conditions(p)
            self.adopt_conditions(KneelToStandLunge, (pre, KneelToStandLunge.post, perf))
        # the law's numbers for this body (the reference body: p itself)
        adj = lunge_body_adjusted(p, info)
        self.law = body_scale.scaled(adj, info, LUNGE_BODY_DIMS) if p.scale_to_body else adj
        self.kin = Planar2D(info)
        self.kp, self.kv = gain_vectors(info, p.ankle_gains)
        self.q_base = info.pose_vector(dict(p.kneel_deg, **p.arms_back_deg))
        self.ix = self.kin.idx
        self.lo, self.hi = info.range_rad[:, 0].tolist(), info.range_rad[:, 1].tolist()
        self.weight_n = info.mass_kg * GRAVITY
        self.ankle_h = info.standing_pelvis_height_m - (self.kin.thigh + self.kin.shank)
        # the step stance must hold without a break for post_hold_s (sensed each tick in ``step``)
        self.post = self.post_stance & C.Condition(f"step_stance_held>{p.post_hold_s:g}s", "R(q_t)",
                                                   lambda s, g: self._stance_time(s) >= p.post_hold_s)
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
        p = self.law
        i = self._j("ankle_dorsiflexion", K2S_FRONT)
        ax = float(s.ankle_pos[K2S_FRONT][0])
        dx = float(s.com[0]) - ax
        cop = clamp(cop_offset_m(dx, float(s.com_vel[0]), p.front_cop_kx_m_per_m, p.front_cop_kv_s,
                                 p.front_ref_ahead_m),
                    self.info.foot_heel_x + p.cop_margin_m, self.info.foot_toe_x - p.cop_margin_m)
        tau = cop_ankle_torque_nm(cop, self.weight_n, 1.0)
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
        p = self.law
        if self.t_phase is None:
            self.on_activate(s)
        self._stance_time(s)
        P = self.kin.points(s)
        T = self.target
        F, R = K2S_FRONT, K2S_REAR
        if self.phase in ("shift", "fold", "swing", "plant"):
            # weight on the rear knee: the rear hip holds the trunk, the rear knee the COM
            self.pitch_des = math.radians(0.0 if self.phase == "shift" else p.kneel_pitch_deg)
            self._trunk_by_hip(s, T, P, R)
            self._set(T, self._j("knee_flexion", R), self.rear_knee_q)
            if self.phase == "shift":
                # kneel's balance law on both knees, with the COM reference moving back gradually
                self.com_ref_behind = min(p.com_behind_knee_m, self.com_ref_behind + p.shift_rate_m_s * CONTROL_DT_S)
                self._trunk_by_hip(s, T, P, R)
                self._trunk_by_hip(s, T, P, F)
                err = float(s.com[0]) - (P["knee_x"] - self.com_ref_behind)
                for side in "lr":
                    ik = self._j("knee_flexion", side)
                    self._set(T, ik, min(math.radians(p.knee_max_deg), max(math.radians(p.knee_min_deg), s.q[ik]
                              + p.knee_kx_rad_per_m * err + p.knee_kv_rad_s_per_m * float(s.com_vel[0]))))
                if ((abs(err) < p.shift_tol_m and self.com_ref_behind >= p.com_behind_knee_m
                        and s.com_speed < p.shift_speed_m_s) or s.t - self.t_phase > p.shift_max_s):
                    self._go("fold", s)
                    self.rear_knee_q = float(s.q[self._j("knee_flexion", R)])
                return Command("pd", T, self.kp, self.kv)
            ihf, ikf, iaf = self._j("hip_flexion", F), self._j("knee_flexion", F), self._j("ankle_dorsiflexion", F)
            if self.phase == "fold":
                self._ramp(T, ikf, math.radians(p.fold_knee_deg), p.fold_rate_rad_s)
                self._ramp(T, iaf, math.radians(p.swing_ankle_deg), p.fold_rate_rad_s)
                if (not (body_touches(s, f"shank_{F}") or body_touches(s, f"foot_{F}"))
                        and s.q[ikf] > math.radians(p.folded_knee_deg)
                        and s.t - self.t_phase >= p.fold_min_s):
                    self._go("swing", s)
                    self.swing_pt = (float(s.ankle_pos[F][0]), float(s.ankle_pos[F][2]))
            elif self.phase == "swing":
                # knee folded, the thigh swings up in front (the knee rises above the hip)
                self._ramp(T, ikf, math.radians(p.fold_knee_deg), p.fold_rate_rad_s)
                goal = s.root_pitch + math.radians(p.swing_thigh_deg)
                thigh = self._thigh_fwd(P, F)
                self._set(T, iaf, math.radians(p.swing_ankle_deg if thigh < math.radians(p.dorsi_thigh_deg)
                                               else p.ankle_up_deg))
                if (self._ramp(T, ihf, goal, p.swing_rate_rad_s)
                        and thigh > math.radians(p.swing_thigh_deg - p.swing_tol_deg)):
                    self._go("plant", s)
                    self.swing_pt = (float(s.ankle_pos[F][0]), float(s.ankle_pos[F][2]))
            else:
                # the foot reaches forward and down to the half-kneel point, the sole levelling
                goal = (self.rear_knee_x + p.foot_ahead_m, self.ankle_h - p.press_m)
                self._move_pt(goal, p.plant_speed_m_s)
                self._leg_ik(s, T, F, P["hip"], self.swing_pt)
                if s.foot_contact[F] and float(s.ankle_pos[F][0]) > P[f"knee_{R}"][0] + p.plant_ahead_m:
                    self._go("lean", s)
                    self.hip_des = P["hip"]
                    self.front_ankle = (float(s.ankle_pos[F][0]), float(s.ankle_pos[F][2]))
            return Command("pd", T, self.kp, self.kv)
        ax = self.front_ankle[0]
        if self.phase == "lean":
            self._ramp_pitch(math.radians(p.lean_pitch_deg), p.lean_rate_rad_s)
            self._move_hip((self.rear_knee_x + p.lean_hip_ahead_m, self.hip_des[1]), p.hip_speed_m_s)
            if (s.t - self.t_phase > p.settle_s
                    and float(s.com[0]) > ax - p.drive_com_behind_m):
                self._go("drive", s)
        if self.phase in ("drive", "gather"):
            self._ramp_pitch(0.0, p.drive_pitch_rate_rad_s)
            z = self.front_ankle[1] + p.drive_hip_z_frac * (self.kin.thigh + self.kin.shank)
            ahead = p.drive_hip_ahead_m if self.phase == "drive" else p.gather_hip_ahead_m
            self._move_hip((ax + ahead, z), p.drive_speed_m_s)
        if self.phase == "drive":
            heel, toe = ax + self.info.foot_heel_x, ax + self.info.foot_toe_x
            if (s.pelvis_height > p.gather_pelvis_frac * self.info.standing_pelvis_height_m
                    and heel + p.gather_margin_m < float(s.com[0]) < toe - p.gather_margin_m):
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
            self._ramp(T, self._j("ankle_dorsiflexion", R), math.radians(p.rear_ankle_deg), p.plant_rate_rad_s)
        elif self.phase == "gather":
            # the rear foot swings up and forward to gather_behind_m behind the front ankle
            self._front_cop(s, T)
            gx = ax - p.gather_behind_m
            if not self.gather_lifted:
                if self._move_pt((gx, self.ankle_h + p.gather_lift_m), p.gather_speed_m_s) < p.pt_tol_m:
                    self.gather_lifted = True
            else:
                self._move_pt((gx, self.ankle_h - p.press_m), p.gather_speed_m_s)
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
        from stuntman.controllers.stepping.planar import StepToStand

        self.lunge = KneelToStandLunge(info)
        super().__init__(info, "kneel-to-stand", [self.lunge, StepToStand(info)], weight=KneelToStandLunge.weight)
        self.pre = self.lunge.pre

    def preconditions(self, s, goal=None) -> int:
        return self.lunge.preconditions(s, goal)

    @classmethod
    def nominal_start(cls, kind: str):
        return KneelToStandLunge.nominal_start(kind)
