"""``run`` [3D]: a SIMBICON-style running gait for the skeleton, entered from the walk.

Description
    A pose-control state machine with balance feedback (after Yin, Loken and van de Panne 2007, whose
    framework also ran), with a flight phase. Each stride has a stance leg and a swing leg and three
    phases: STANCE (the stance knee yields to ``stance_knee_deg`` and carries the body over the foot),
    PUSH (once the COM is ``push_ahead_leg`` leg lengths ahead of the stance ankle: the stance knee
    extends and the ankle plantarflexes, a push-off) and FLIGHT (sensed: neither foot touches). The swing
    foot's strike (sensed contact, after ``t_step_min_s``) swaps the legs. In the heading frame the swing
    foot is placed, relative to the COM, at

        x_f = L (p0 + c_d d_x / L) + (c_v0 v_x + c_v (v_x - v_target)) / omega
        y_f = +-w L + c_d' d_y + c_v' v_y / omega

    (d: the COM's offset from the stance ankle, v: its velocity, L: the leg length, omega = sqrt(g / L)),
    realised as the swing thigh's world angles from the hip-to-ankle geometry of a leg with
    ``touchdown_knee_deg`` of knee bend; first the swing knee folds (``fold_knee_deg``) for
    ``t_fold_s``. The trunk's pitch and roll are held in the world by a virtual torque realised through
    the stance hip, the heading by its rotation (as in the walk: stance hip torque = -trunk torque -
    swing hip torque); in FLIGHT both hips just servo their legs (the ab/adduction relative to the pelvis,
    ``flight_roll_comp``: world-frame targets there rolled the trunk). The placement is written in the
    run's reference heading frame and turned into the pelvis's (whose yaw swings from stride to stride);
    the reference follows the pelvis's heading by ``heading_follow_frac`` a stride, the stance hip's heading
    torque is scaled by ``yaw_push_frac`` in PUSH (the foot on its toes spins easily) and the waist turns the
    trunk with the pelvis's yaw (``waist_yaw_per_rad``; its reaction turns the pelvis back). Speed is
    regulated by the placement (``c_v``: a foot placed short of the velocity-neutral point accelerates the
    body) and by a trunk lean that grows with the target speed. The target rises by
    ``speed_ramp_sqrt_gl`` (in units of sqrt(g L)) a stride from the speed at activation up to
    ``cruise_speed_sqrt_gl``. Every torque goes through the joints' own servos, clamped to the strength
    table; the root is never actuated.

    Yaw laws (opt-in fields, off in the defaults): ``yaw_grip_frac`` clamps the stance hip's rotation torque
    to the stance foot's estimated torsional grip (beyond it the foot spins and the torque is lost);
    ``yaw_free_foot_servo`` servos the stance hip rotation to 0 while the stance foot bounces off the ground
    (the heading torque would only spin the free leg: seen spinning the foot 60 deg before it landed);
    ``strike_from_stance`` lets the swing foot's strike count in STANCE when the stance foot is up;
    ``swing_rot_gain_frac`` and ``waist_yaw_kp_frac`` scale the swing hip's and the waist's rotation gains
    (their reactions are what the stance foot must hold); ``arm_yaw_rad_per_rad_s`` swings the arms against
    the pelvis's yaw rate; ``entry_lean_tau_s`` blends the trunk's pitch target from the walk's.

    A goal ``run N`` (as ``evaluate`` gives it) requests the stop at the N-th strike.

    ``stop`` (``accepts``): the target speed ramps down by ``speed_ramp_sqrt_gl`` a stride to
    ``stop_speed_sqrt_gl``; at the first strike below ``handover_speed_sqrt_gl`` the run hands its legs to
    the 3D walk's own state machine (an embedded ``walk`` instance, activated with a goal of
    ``walk_steps_before_stop`` steps and put into its LIFT state on the current stance leg), which walks
    those steps, then brakes, closes its feet and settles the COM over them with the ``balance`` law, as
    the walk does after its own ``stop``.

Pre-conditions
    ``R(q_t)``: the user commanded ``run``. ``C_b``: the COM moves forward faster than
    ``entry_speed_sqrt_gl`` sqrt(g L) (walking at speed). ``C_e``: only the feet touch the ground, at
    least one of them (with ``entry_airborne_ok``: or neither, a fast walk's tick with both feet up; the run
    then starts in FLIGHT). ``R(q)``: trunk within ``entry_tilt_deg`` of upright, pelvis above
    ``entry_pelvis_frac`` of its standing height.

Post-conditions (checked only after ``stop`` was received)
    ``balance``'s pre-conditions and ``Sensors.standing`` (as the walk's): the run has come down through
    the walk's stop to a balanced stance; ``run`` is a transition controller (``sustaining = False``), so
    ``balance`` takes over. Before ``stop`` it never succeeds: it keeps running.

Expected performance (failure test)
    Fails when the trunk tilts more than ``fail_tilt_deg``, when a body other than the feet touches the
    ground, or when the pelvis drops below ``fail_pelvis_frac`` of its standing height.

Parameters
    ``RunParams`` (params file ``run.json``): gains per N m of strength, the trunk PD in body weight x
    leg length per rad, the stride's keyframes (degrees), the placement law (dimensionless, in leg lengths
    and sqrt(g L)), the speed schedule and the thresholds; all named there with units.

Measured (this machine, ``run.json``; the walk at 1 s, ``speed fast`` at 2 s, ``run`` at 3 s;
``tools/probes/run3d_report.py``)
    It runs, but not fast enough: not the 3 m/s the issue asks, and not 20 strides on every seed. Seeds
    0-9 without a stop: 4.8 / 4.9 / 7.1 / 6.4 / 0.9 / 9.2 / 4.2 / 6.5 / 3.3 / 7.5 s of running before a fall
    (18 / 18 / 23 / 24 / 2 / 32 / 12 / 21 / 10 / 26 strides; 10 / 12 / 9 / 14 / 1 / 20 / 7 / 16 / 5 / 14 of
    them with at least 40 ms of flight, mean sensed flight 0.03-0.10 s a stride), mean COM speed 1.2-2.0
    m/s (peak over 0.5 s: 3.13 m/s on seed 5; the walk before it: about 1.1); every audit clean.
    (Session 5's parameters, without the yaw laws: 22.1 s and 72 strides over the same seeds, vs 54.7 s
    and 186; seed 6 was refused, the walk having both feet up for a tick at the command:
    ``entry_airborne_ok``.) The pelvis's largest yaw from the run's heading: median 24 deg (session 5: 58;
    the reference now follows half the pelvis's heading a stride, was 0.28). ``run-3d`` (``stop`` 2 s after
    ``run``): on 9 of seeds 0-9 the run slows and hands its legs to the walk, but 0 of 10 end standing: the
    walk's first steps after the hand-over (at about 1.3 m/s) fall. The falls are trunk tilt.
    ``stuntman evaluate run`` scores 0/20. Its nominal start (``nominal_start``) is the walk at speed:
    ``walk`` drives the body from standing for ``LEAD_IN_S`` (``speed fast`` after ``LEAD_IN_FAST_S``), the
    perturbation push acting over its last 0.3 s (``StartSpec.lead_in``), and the run's pre-conditions hold
    at the hand-over; the goal is ``run 10`` (then the stop and the walk's stop to balance); 16 of 20
    fall by trunk tilt within 1-3 s (as the runs above).
    Found by CMA-ES (``tools/probes/run3d_cma.py``; six searches in session 5, four in session 6 with the
    yaw laws' fields, the last on seeds 2 6 7 9 1, scored by time run x the fraction of strides with a
    flight, plus flights and speed); no candidate ran the whole 7 s window with flights on every seed.

Source
    Paper section 6.3 (Table 1 lists walking; running is this project's addition); SIMBICON (Yin et al.,
    SIGGRAPH 2007) for the placement law and the virtual trunk torque; Raibert (1986) for the velocity
    term of the foot placement.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from stuntman.control import conditions as C
from stuntman.control.controller import (Command, Controller, GainRow, Goal, LeadIn, StartSpec, gain_vectors,
                                         torque_target)
from stuntman.control.params import FrozenMap, Params
from stuntman.control.phases import PhaseMachine
from stuntman.controllers.gait.common import LEFT, OTHER, RIGHT, leg_lengths
from stuntman.controllers.gait import walk_skeleton as W
from stuntman.controllers.standing import balance as B
from stuntman.sim.constants import CONTROL_DT_S, GRAVITY


@dataclasses.dataclass(frozen=True)
class RunParams(Params):
    """Tunables of ``run`` (skeleton3d). Lengths in leg lengths L (thigh + shank), speeds in sqrt(g L),
    times in s, angles in degrees unless the name says rad, trunk gains in body weight x L per rad."""

    # --- servo gains (per N m of the joint's strength) ---
    gains_base: tuple[GainRow, ...] = W.Walk3DParams.gains_base  # the walk's table (the run starts from it)
    swing_hip_gains_per_nm: tuple[float, float] = (2.0, 0.10)
    swing_knee_gains_per_nm: tuple[float, float] = (1.0, 0.05)
    swing_ankle_gains_per_nm: tuple[float, float] = (1.0, 0.05)
    stance_knee_gains_per_nm: tuple[float, float] = (3.0, 0.12)
    stance_ankle_gains_per_nm: tuple[float, float] = (2.0, 0.10)
    stance_inv_gains_per_nm: tuple[float, float] = (0.5, 0.04)
    stance_hip_gains_per_nm: tuple[float, float] = (4.0, 0.15)
    torso_kp_bwl_per_rad: float = 1.45  # trunk pitch PD through the stance hip (x m g L per rad, per rad/s)
    torso_kv_bwl_s_per_rad: float = 0.145
    roll_kp_bwl_per_rad: float = 1.3
    roll_kv_bwl_s_per_rad: float = 0.13
    yaw_kp_bwl_per_rad: float = 0.45
    yaw_kv_bwl_s_per_rad: float = 0.045
    heading_follow_frac: float = 0.0  # at each strike the reference heading moves this fraction of the way to the
    # pelvis's heading (0: the heading at activation is held; > 0: the run may drift off it rather than fight it)
    yaw_push_frac: float = 1.0  # in PUSH (the foot on its toes, which spin easily) the heading torque is scaled by this
    yaw_grip_frac: float = 0.0  # > 0: the stance hip's rotation torque (heading + the swing hip's reaction) is
    # clamped to this fraction of the stance foot's torsional grip, estimated as m g x the toe spheres' half
    # spacing (``toe_half_spacing_leg`` L): a torque beyond the grip spins the foot and is lost to the heading
    # (0: no clamp, the old law)
    toe_half_spacing_leg: float = 0.05  # half the distance between the toe spheres (x L)
    yaw_free_foot_servo: bool = False  # True: while the stance foot is off the ground (a bounce in STANCE or
    # PUSH) its hip rotation servos to 0 instead of carrying the heading torque (which would only spin the leg)
    strike_from_stance: bool = False  # True: a swing-foot strike counts in STANCE too when the stance foot is up
    swing_rot_gain_frac: float = 1.0  # the swing hip rotation's gains scaled by this (its reaction on the pelvis
    # is what the stance foot must hold)
    arm_yaw_rad_per_rad_s: float = 0.0  # the arms' swing offset (shoulder flexion, left +, right -) per rad/s of
    # the pelvis's yaw rate: arms swung against a yaw give the rest of the body angular momentum the other way
    waist_yaw_kp_frac: float = 1.0  # the waist rotation's gains scaled by this
    # --- upper body (degrees; joints not listed are 0) ---
    pose_upper_deg: FrozenMap = FrozenMap({"shoulder_abduction": 11.0, "elbow_flexion": 80.0})
    arm_swing_rad_per_rad: float = 0.8  # shoulder flexion per rad of the opposite thigh's world angle
    waist_yaw_per_rad: float = 0.0  # waist rotation target per rad of the pelvis's yaw from the reference heading
    # (+: the trunk turns further with the pelvis, its reaction turning the pelvis back; -1: the trunk faces ahead)
    # --- the stride ---
    stance_knee_deg: float = 30.0  # STANCE: the stance knee yields to this
    stance_ankle_deg: float = 0.0
    push_ahead_leg: float = 0.05  # PUSH starts when the COM is this far (x L) ahead of the stance ankle
    push_knee_deg: float = 5.0  # PUSH: the stance knee extends to this ...
    push_ankle_deg: float = -35.0  # ... and the ankle plantarflexes to this
    fold_knee_deg: float = 100.0  # the swing knee folds this far ...
    fold_thigh_rad: float = 0.5  # ... with the swing thigh driven to this world angle (rad, + forward) ...
    t_fold_s: float = 0.15  # ... for this long after the stride began
    touchdown_knee_deg: float = 12.0  # then the swing leg reaches for its placement with this knee bend
    trail_thigh_rad: float = -0.3  # FLIGHT: the leg that pushed off is held at this world angle ...
    trail_knee_deg: float = 60.0  # ... with this knee bend
    swing_toe_up_deg: float = 5.0  # swing sole pitched toe-up by this
    swing_rot_frac: float = 1.0  # the swing hip rotation turns the foot by this fraction of the pelvis's yaw
    # error, toward the reference heading
    flight_roll_comp: float = 0.0  # FLIGHT: the hips ab/adduct against this fraction of the pelvis roll (1: the
    # legs' coronal angles held in the world; 0: held relative to the pelvis, which leaves the trunk's roll alone)
    swing_max_rad: float = 0.9  # swing thigh sagittal target clamp (rad from vertical)
    lateral_min_rad: float = -0.15  # swing thigh coronal target clamp (rad, + outward)
    lateral_max_rad: float = 0.4
    # --- foot placement (relative to the COM, heading frame) ---
    place_p0_leg: float = 0.0  # constant lead (x L)
    place_cd: float = 0.0  # per unit of the COM's lead d_x over the stance ankle
    place_cv0: float = 0.5  # x v / omega: the velocity-neutral lead (Raibert's v T / 2)
    place_cv: float = 0.3  # x (v - v_target) / omega: the speed regulator
    place_pitch_leg_per_rad: float = 0.0  # x L per rad of trunk pitch beyond the lean: a trunk pitching forward
    # puts the foot further ahead
    width_leg: float = 0.08  # lateral placement (x L) to the swing side
    lat_cd: float = 0.3  # per m of lateral COM offset from the stance ankle
    lat_cv: float = 1.0  # x v_y / omega
    # --- trunk lean ---
    lean_deg: float = 5.0
    lean_deg_per_sqrt_gl: float = 6.0  # more lean per unit of target speed
    entry_lean_tau_s: float = 0.0  # > 0: the trunk's pitch target starts at the walk's pitch at activation and
    # moves to the run's lean with this time constant (0: the run's lean at once, the old law; the walk leans
    # ~10-14 deg further forward, and the jump pitched the trunk back in the first flight)
    # --- speed schedule (units of sqrt(g L)) ---
    cruise_speed_sqrt_gl: float = 1.15
    speed_ramp_sqrt_gl: float = 0.08  # the target moves this much a stride
    stop_speed_sqrt_gl: float = 0.4  # after stop the target ramps down to this ...
    handover_speed_sqrt_gl: float = 0.45  # ... and the walk takes the legs at the first strike below this ...
    walk_steps_before_stop: int = 4  # ... and walks this many steps before its own stop
    handover_walk_speed: str = ""  # the walk's speed command at the hand-over ("": none, its nominal speed;
    # "fast": the speed it walked at before the run)
    # --- state machine ---
    t_step_min_s: float = 0.12  # a swing-foot contact counts as a strike only after this long in the stride
    t_step_max_s: float = 0.6  # safeguard: a strike is forced after this long
    t_stance_max_s: float = 0.25  # safeguard: PUSH starts after this long in STANCE
    # --- conditions ---
    entry_speed_sqrt_gl: float = 0.3  # pre: the COM moves forward faster than this
    entry_tilt_deg: float = 25.0
    entry_pelvis_frac: float = 0.8
    entry_airborne_ok: bool = False  # True: C_e is only "nothing but the feet touches" (a fast walk's brief tick
    # with both feet up may start the run, in FLIGHT with the foot behind as the one that pushed off)
    fail_tilt_deg: float = 40.0
    fail_pelvis_frac: float = 0.6
    hip_half_width_leg: float = 0.104  # lateral distance of each hip joint from the pelvis centre (x L)


def _leg(info) -> float:
    a, b = leg_lengths(info)
    return a + b


def conditions(p: RunParams) -> tuple[C.Condition, C.Condition, C.Condition]:
    """(pre, post, perf) of ``run`` for params ``p``."""
    def fast(s, g):
        v = math.cos(s.heading) * float(s.com_vel[0]) + math.sin(s.heading) * float(s.com_vel[1])
        return v > p.entry_speed_sqrt_gl * math.sqrt(GRAVITY * _leg(s.info))

    moving = C.Condition(f"forward_speed>{p.entry_speed_sqrt_gl:g}sqrt(gL)", "C_b", fast)
    on_feet = C.Condition("a_foot_down", "C_e", lambda s, g: s.foot_contact["l"] or s.foot_contact["r"])
    upright = C.trunk_tilt_below(p.entry_tilt_deg)
    tall = C.Condition(f"pelvis>{p.entry_pelvis_frac:g}*standing", "R(q)",
                       lambda s, g: s.pelvis_height > p.entry_pelvis_frac * s.info.standing_pelvis_height_m)
    pre = C.commanded("run") & moving & C.only_feet_touch() & upright & tall
    if not p.entry_airborne_ok:
        pre = C.commanded("run") & moving & on_feet & C.only_feet_touch() & upright & tall
    post = B.Balance.pre & C.standing()
    not_down = C.Condition(f"pelvis>{p.fail_pelvis_frac:g}*standing", "R(q)",
                           lambda s, g: s.pelvis_height > p.fail_pelvis_frac * s.info.standing_pelvis_height_m)
    perf = C.trunk_tilt_below(p.fail_tilt_deg) & C.only_feet_touch() & not_down
    return pre, post, perf


class Run3D(PhaseMachine, Controller):
    __doc__ = __doc__
    name = "run"
    weight = 12
    characters = ("skeleton3d",)
    accepts = ("stop",)
    sustaining = False  # after the stop it hands over to balance, whose pre it meets
    params_cls = RunParams
    eval_horizon_s = 30.0
    eval_strides = 10  # strides the evaluation goal asks for (then the stop, as a ``run N`` goal gives)
    LEAD_IN_S = 2.0  # evaluation's lead-in: the walk from standing ...
    LEAD_IN_FAST_S = 1.0  # ... with "speed fast" this long after it began (as ``run-3d``: walk, fast 1 s later,
    # run 1 s after that)
    SGN = {LEFT: 1.0, RIGHT: -1.0}  # + y side (a sign per side, not a tunable)

    pre, post, perf = conditions(RunParams())

    def __init__(self, info, params=None):
        super().__init__(info, params)
        p = self.params
        if p != RunParams():
            self.adopt_conditions(Run3D, conditions(p))
        ix = {n: i for i, n in enumerate(info.hinges)}
        sides = (LEFT, RIGHT)
        self.i_hip = {s: ix[f"hip_flexion_{s}"] for s in sides}
        self.i_abd = {s: ix[f"hip_abduction_{s}"] for s in sides}
        self.i_rot = {s: ix[f"hip_rotation_{s}"] for s in sides}
        self.i_knee = {s: ix[f"knee_flexion_{s}"] for s in sides}
        self.i_ankle = {s: ix[f"ankle_dorsiflexion_{s}"] for s in sides}
        self.i_inv = {s: ix[f"ankle_inversion_{s}"] for s in sides}
        self.i_shoulder = {s: ix[f"shoulder_flexion_{s}"] for s in sides}
        self.i_wf, self.i_wl, self.i_wr = ix["waist_flexion"], ix["waist_lateral"], ix["waist_rotation"]
        self.lo, self.hi = info.range_rad[:, 0], info.range_rad[:, 1]
        self.t_lo, self.t_hi = info.torque_lo, info.torque_hi
        self.q_upper = info.pose_vector(p.pose_upper_deg)
        self.l_thigh, self.l_shank = leg_lengths(info)
        self.L = self.l_thigh + self.l_shank
        self.omega = math.sqrt(GRAVITY / self.L)
        self.v_unit = math.sqrt(GRAVITY * self.L)
        bwl = info.mass_kg * GRAVITY * self.L
        self.k_pitch = (p.torso_kp_bwl_per_rad * bwl, p.torso_kv_bwl_s_per_rad * bwl)
        self.k_roll = (p.roll_kp_bwl_per_rad * bwl, p.roll_kv_bwl_s_per_rad * bwl)
        self.k_yaw = (p.yaw_kp_bwl_per_rad * bwl, p.yaw_kv_bwl_s_per_rad * bwl)
        self.yaw_grip_nm = p.yaw_grip_frac * info.mass_kg * GRAVITY * p.toe_half_spacing_leg * self.L
        self._build_gains(info)
        self.target = np.zeros(info.nu)
        self.walk = W.Walk3D(info)  # the walk's own state machine for the way down after "stop"
        self._reset()

    def _build_gains(self, info) -> None:
        """``self.gains[(stance side, airborne)]``: read-only (kp, kv) arrays, built once."""
        p = self.params
        strength = np.maximum(info.torque_lo, info.torque_hi)
        self.gains = {}
        for st in (LEFT, RIGHT):
            sw = OTHER[st]
            rows = ((self.i_hip[sw], p.swing_hip_gains_per_nm), (self.i_abd[sw], p.swing_hip_gains_per_nm),
                    (self.i_knee[sw], p.swing_knee_gains_per_nm), (self.i_ankle[sw], p.swing_ankle_gains_per_nm),
                    (self.i_knee[st], p.stance_knee_gains_per_nm), (self.i_ankle[st], p.stance_ankle_gains_per_nm),
                    (self.i_inv[st], p.stance_inv_gains_per_nm),
                    (self.i_hip[st], p.stance_hip_gains_per_nm), (self.i_abd[st], p.stance_hip_gains_per_nm),
                    (self.i_rot[st], p.stance_hip_gains_per_nm))
            kp, kv = gain_vectors(info, p.gains_base)
            kp, kv = kp.copy(), kv.copy()
            for i, (a, b) in rows:
                kp[i], kv[i] = a * strength[i], b * strength[i]
            if p.swing_rot_gain_frac != 1.0:
                kp[self.i_rot[sw]] *= p.swing_rot_gain_frac
                kv[self.i_rot[sw]] *= p.swing_rot_gain_frac
            if p.waist_yaw_kp_frac != 1.0:
                kp[self.i_wr] *= p.waist_yaw_kp_frac
                kv[self.i_wr] *= p.waist_yaw_kp_frac
            kp.setflags(write=False)
            kv.setflags(write=False)
            self.gains[st] = (kp, kv)

    # --- bookkeeping --------------------------------------------------------------------------------
    def _reset(self) -> None:
        self.phase, self.t_phase = "stance", 0.0
        self.stance = LEFT
        self.t_step = 0.0
        self.stop_requested = False
        self.v_target = 0.0
        self.heading_ref = 0.0
        self._prev = None
        self.strides = 0
        self.flight_s = 0.0  # airborne time of the stride so far
        self.flights: list[float] = []  # airborne time (s) of each completed stride
        self.strike_times: list[float] = []
        self.walking = False  # the embedded walk has the legs (after the stop)
        self.trail_abd = 0.0  # FLIGHT: the hip ab/adduction target of the leg that pushed off (rad)
        self.stride_goal = None  # a goal of N strides issues the stop after N strikes
        self.lean_offset = 0.0  # rad: the entry's pitch-target offset (``entry_lean_tau_s``), decaying to 0

    @classmethod
    def nominal_start(cls, kind: str) -> StartSpec:
        """Walking at speed: from standing, the ``walk`` (lead-in) walks ``LEAD_IN_S`` with ``speed fast``
        after ``LEAD_IN_FAST_S``, the push acting over its last part; the goal asks for ``eval_strides``
        strides, then the stop (down through the walk's stop to balance)."""
        from stuntman.sim.world import CharacterConfig

        return StartSpec(CharacterConfig(kind=kind, name="c0"), goal=Goal(cls.name, (str(cls.eval_strides),)),
                         lead_in=LeadIn("walk", cls.LEAD_IN_S, Goal("walk"),
                                        ((cls.LEAD_IN_FAST_S, "speed", ("fast",)),)))

    def on_activate(self, s) -> None:
        self._reset()
        g = self.goal
        if g is not None and g.args:  # "run N": N strides, then the stop
            try:
                self.stride_goal = int(g.args[0])
            except ValueError:
                self.stride_goal = None
        self.heading_ref = s.heading
        v = self._fwd(self.heading_ref, s.com_vel)[0]
        self.v_target = v / self.v_unit
        p = self.params
        if p.entry_lean_tau_s > 0.0:
            self.lean_offset = W.trunk_angles(s)[0] - math.radians(p.lean_deg + p.lean_deg_per_sqrt_gl * self.v_target)
            self.lean_decay = math.exp(-CONTROL_DT_S / p.entry_lean_tau_s)
        # the stance leg: the foot that is down (both: the one ahead, which carries the body next)
        fl, fr = s.foot_contact[LEFT], s.foot_contact[RIGHT]
        ref = self.heading_ref
        xl, xr = self._fwd(ref, s.ankle_pos[LEFT])[0], self._fwd(ref, s.ankle_pos[RIGHT])[0]
        if fl and fr:
            self.stance = LEFT if xl > xr else RIGHT
        elif fl or fr:
            self.stance = LEFT if fl else RIGHT
        else:  # airborne (``entry_airborne_ok``): the foot behind pushed off, the one ahead lands next
            self.stance = LEFT if xl < xr else RIGHT
            self.phase = "flight"
            self.trail_abd = float(s.q[self.i_abd[self.stance]])
        self.t_phase = self.t_step = s.t

    def on_command(self, word: str, args: tuple[str, ...] = ()) -> None:
        if word == "stop":
            self.stop_requested = True

    def postconditions(self, s) -> bool:
        return self.stop_requested and self.walking and self.post.holds(s, None)

    def explain_post(self, s) -> str:
        return "stop received, walked down; " + super().explain_post(s)

    @staticmethod
    def _fwd(heading: float, v) -> tuple[float, float]:
        """``v``'s horizontal components along and to the left of ``heading`` (rad)."""
        c, sn = math.cos(heading), math.sin(heading)
        return c * float(v[0]) + sn * float(v[1]), -sn * float(v[0]) + c * float(v[1])

    _rates = W.Walk3D._rates  # the trunk's pitch / roll / heading rates by differencing (the walk's, one copy)

    # --- the stride ---------------------------------------------------------------------------------
    def _on_strike(self, s) -> None:
        p = self.params
        self.strides += 1
        if self.stride_goal is not None and self.strides >= self.stride_goal:
            self.stop_requested = True
        self.flights.append(self.flight_s)
        self.strike_times.append(s.t)
        self.flight_s = 0.0
        self.stance = OTHER[self.stance]
        self.t_step = s.t
        self._go("stance", s)
        if p.heading_follow_frac:
            self.heading_ref += p.heading_follow_frac * math.remainder(s.heading - self.heading_ref, 2 * math.pi)
        goal = p.stop_speed_sqrt_gl if self.stop_requested else p.cruise_speed_sqrt_gl
        d = goal - self.v_target
        self.v_target += max(-p.speed_ramp_sqrt_gl, min(p.speed_ramp_sqrt_gl, d))
        if self.stop_requested and self._fwd(self.heading_ref, s.com_vel)[0] < p.handover_speed_sqrt_gl * self.v_unit:
            self._hand_to_walk(s)

    def _hand_to_walk(self, s) -> None:
        """The walk's state machine takes the legs, activated as the supervisor would with a goal of
        ``walk_steps_before_stop`` steps (after which the walk stops itself: brakes, closes its feet,
        settles), then put into its LIFT state on the current stance leg (it holds the pelvis's heading of
        that moment)."""
        n = self.params.walk_steps_before_stop
        w = self.walk
        w.goal = Goal("walk", (str(n),)) if n > 0 else Goal("walk")
        w.on_activate(s)
        if self.params.handover_walk_speed:
            w.on_command("speed", (self.params.handover_walk_speed,))
        w.stop_requested = n <= 0
        w.stance = self.stance
        w.phase, w.t_phase, w.t_step = "lift", s.t, s.t
        self.walking = True

    def _placement(self, s, st: str, sw: str):
        """Swing thigh angles (sagittal + forward, coronal + outward; rad, in the pelvis's heading frame)
        for the foot placement law, which is written in the run's reference heading frame (the pelvis's
        yaw swings from stride to stride; the hip angles are turned into its frame)."""
        p = self.params
        L, w = self.L, self.omega
        ref = self.heading_ref
        cx, cy = self._fwd(ref, s.com)
        vx, vy = self._fwd(ref, s.com_vel)
        ax, ay = self._fwd(ref, s.ankle_pos[st])
        hx, hy = self._fwd(ref, s.root_pos)
        psi = math.remainder(s.heading - ref, 2 * math.pi)
        cpsi, spsi = math.cos(psi), math.sin(psi)
        off = self.SGN[sw] * p.hip_half_width_leg * L  # the hip joint beside the pelvis centre, pelvis frame
        hx, hy = hx - spsi * off, hy + cpsi * off
        vt = self.v_target * self.v_unit
        xf = L * p.place_p0_leg + p.place_cd * (cx - ax) + (p.place_cv0 * vx + p.place_cv * (vx - vt)) / w
        if p.place_pitch_leg_per_rad:
            lean = math.radians(p.lean_deg + p.lean_deg_per_sqrt_gl * self.v_target)
            xf += L * p.place_pitch_leg_per_rad * (W.trunk_angles(s)[0] - lean)
        yf = self.SGN[sw] * p.width_leg * L + p.lat_cd * (cy - ay) + p.lat_cv * vy / w
        ex, ey = cx + xf - hx, cy + yf - hy
        ex, ey = cpsi * ex + spsi * ey, -spsi * ex + cpsi * ey  # into the pelvis's heading frame
        k = math.radians(p.touchdown_knee_deg)
        r = math.sqrt(self.l_thigh ** 2 + self.l_shank ** 2 + 2 * self.l_thigh * self.l_shank * math.cos(k))
        # the thigh leads the hip-ankle line by this angle when the knee is bent by k
        a = math.acos(max(-1.0, min(1.0, (self.l_thigh ** 2 + r * r - self.l_shank ** 2) / (2 * self.l_thigh * r))))
        th_sag = math.asin(max(-0.99, min(0.99, ex / r))) + a
        th_out = math.asin(max(-0.99, min(0.99, self.SGN[sw] * ey / r)))
        return th_sag, th_out

    def step(self, s) -> Command:
        if self.walking:
            return self.walk.step(s)
        t = s.t
        p = self.params
        sgn = self.SGN
        pitch, roll = W.trunk_angles(s)
        pitch_rate, roll_rate, yaw_rate = self._rates(s, pitch, roll)
        if self.lean_offset:
            self.lean_offset *= self.lean_decay
        q, qd = s.q, s.qd
        tgt = self.target
        tgt[:] = self.q_upper
        st, sw = self.stance, OTHER[self.stance]
        c_st, c_sw = s.foot_contact[st], s.foot_contact[sw]
        # --- transitions (sensed) ---
        dt_step = t - self.t_step
        late = self.phase != "stance" or (p.strike_from_stance and not c_st)
        if dt_step >= p.t_step_min_s and (c_sw or dt_step >= p.t_step_max_s) and late:
            self._on_strike(s)
            if self.walking:
                return self.walk.step(s)
            st, sw = self.stance, OTHER[self.stance]
            c_st, c_sw = s.foot_contact[st], s.foot_contact[sw]
        dx = self._fwd(self.heading_ref, s.com)[0] - self._fwd(self.heading_ref, s.ankle_pos[st])[0]
        if self.phase == "stance" and (dx > p.push_ahead_leg * self.L or self.phase_time(s) > p.t_stance_max_s):
            self._go("push", s)
        if self.phase == "push" and not c_st and not c_sw:
            self._go("flight", s)
            self.trail_abd = float(s.q[self.i_abd[st]])  # the leg that pushed off keeps its ab/adduction
        elif self.phase == "flight" and c_st:  # the same foot came down again: a hop, carry the body again
            self._go("stance", s)
        if not c_st and not c_sw:  # sensed flight (one control tick of it)
            self.flight_s += CONTROL_DT_S
        p_pelvis = pitch - q[self.i_wf]
        r_pelvis = roll + q[self.i_wl]
        if self.phase == "flight":
            r_pelvis *= p.flight_roll_comp
        kp, kv = self.gains[st]
        # --- swing leg ---
        ih, ia, ik = self.i_hip[sw], self.i_abd[sw], self.i_knee[sw]
        th_sag, th_out = self._placement(s, st, sw)
        if dt_step < p.t_fold_s:
            th_sag, knee = p.fold_thigh_rad, math.radians(p.fold_knee_deg)
        else:
            knee = math.radians(p.touchdown_knee_deg)
        th_sag = max(-p.swing_max_rad, min(p.swing_max_rad, th_sag))
        th_out = max(p.lateral_min_rad, min(p.lateral_max_rad, th_out))
        tgt[ih] = th_sag + p_pelvis
        tgt[ia] = th_out - sgn[sw] * r_pelvis
        tgt[ik] = knee
        # the swing foot turned to the reference heading (hip rotation + is inward on both sides): it lands
        # pointing ahead however the pelvis has yawed, and the stance hip keeps its range to hold the heading
        yaw_err = math.remainder(self.heading_ref - s.heading, 2 * math.pi)
        tgt[self.i_rot[sw]] = -sgn[sw] * p.swing_rot_frac * yaw_err
        shank = (q[ih] - p_pelvis) - q[ik]
        tgt[self.i_ankle[sw]] = -shank + math.radians(p.swing_toe_up_deg)
        tgt[self.i_inv[sw]] = q[ia] + sgn[sw] * r_pelvis
        # --- stance leg ---
        js_h, js_a, js_r = self.i_hip[st], self.i_abd[st], self.i_rot[st]
        hip_targets = None
        if self.phase == "flight":  # the leg that pushed off trails, its knee folding
            tgt[js_h] = p.trail_thigh_rad + p_pelvis
            tgt[self.i_knee[st]] = math.radians(p.trail_knee_deg)
            tgt[js_a] = self.trail_abd
            tgt[js_r] = 0.0
            shank = (q[js_h] - p_pelvis) - q[self.i_knee[st]]
            tgt[self.i_ankle[st]] = -shank
            tgt[self.i_inv[st]] = 0.0
        else:
            push = self.phase == "push"
            tgt[self.i_knee[st]] = math.radians(p.push_knee_deg if push else p.stance_knee_deg)
            tgt[self.i_ankle[st]] = math.radians(p.push_ankle_deg if push else p.stance_ankle_deg)
            tgt[self.i_inv[st]] = 0.0
            lean = math.radians(p.lean_deg + p.lean_deg_per_sqrt_gl * self.v_target) + self.lean_offset
            tau_pitch = self.k_pitch[0] * (lean - pitch) - self.k_pitch[1] * pitch_rate
            tau_roll = -self.k_roll[0] * roll - self.k_roll[1] * roll_rate
            dyaw = math.remainder(self.heading_ref - s.heading, 2 * math.pi)
            tau_yaw = self.k_yaw[0] * dyaw - self.k_yaw[1] * yaw_rate
            if push:
                tau_yaw *= p.yaw_push_frac
            tau_f = self._servo_torque(ih, q, qd, kp, kv)
            tau_a = self._servo_torque(ia, q, qd, kp, kv)
            tau_r = self._servo_torque(self.i_rot[sw], q, qd, kp, kv)
            tgt[js_h] = torque_target(q[js_h], qd[js_h], tau_pitch - tau_f, kp[js_h], kv[js_h])
            tgt[js_a] = torque_target(q[js_a], qd[js_a], -sgn[st] * tau_roll + tau_a, kp[js_a], kv[js_a])
            tau_rot = sgn[st] * tau_yaw + tau_r
            if self.yaw_grip_nm > 0.0:
                tau_rot = max(-self.yaw_grip_nm, min(self.yaw_grip_nm, tau_rot))
            if p.yaw_free_foot_servo and not c_st:
                tgt[js_r] = 0.0
            else:
                tgt[js_r] = torque_target(q[js_r], qd[js_r], tau_rot, kp[js_r], kv[js_r])
            hip_targets = (tgt[js_h], tgt[js_a], tgt[js_r])
        if p.waist_yaw_per_rad:
            tgt[self.i_wr] = p.waist_yaw_per_rad * math.remainder(s.heading - self.heading_ref, 2 * math.pi)
        arm_yaw = p.arm_yaw_rad_per_rad_s * yaw_rate if p.arm_yaw_rad_per_rad_s else 0.0
        for side in (LEFT, RIGHT):  # arms swing opposite to the legs
            tgt[self.i_shoulder[side]] = (p.arm_swing_rad_per_rad * (q[self.i_hip[OTHER[side]]] - p_pelvis)
                                          + sgn[side] * arm_yaw)
        np.clip(tgt, self.lo, self.hi, out=tgt)
        if hip_targets is not None:  # the stance hip's torque targets are not clipped to the joint range
            # (a clip near a limit would cut the torque the trunk and heading need; the servo's torque is
            # still clamped to the strength)
            tgt[js_h], tgt[js_a], tgt[js_r] = hip_targets
        return Command("pd", tgt, kp, kv)

    def _servo_torque(self, i: int, q, qd, kp, kv) -> float:
        """The torque joint ``i``'s servo will produce toward its target, clamped to its strength."""
        tau = kp[i] * (self.target[i] - q[i]) - kv[i] * qd[i]
        return max(-self.t_lo[i], min(self.t_hi[i], tau))
