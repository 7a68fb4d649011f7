"""``protective-step`` [StandToStep, 3D]: one protective step toward the capture point, then balance.

Description
    A push too large for the ankle strategy of ``balance`` sends the capture point (COM + velocity /
    omega0) out of the support polygon. This controller takes one step so that the new, wider support
    contains it, stops the body over that support with the ankles and hands it back to ``balance`` in
    the step stance (balance's posture test checks only hip, knee and waist flexion, and it holds a
    staggered or wide stance). A closed-loop, state-triggered FSM in the heading frame (x forward, y
    left); time only shapes the swing path and bounds the whole (``time_budget_s``):

    SWING: the stepping leg is the one on the side to which the capture point lies (a sideways fall
    steps with the leg on that side; a forward or backward fall with the leg on the side it leans to,
    the left one on a tie). Its ankle follows a lift-and-reach path to a
    target re-planned every tick from the current capture point (``step_gain_m_per_m`` x its offset from the
    stance ankle plus ``step_beyond_m`` in the fall direction; at least ``min_step_sagittal_m`` along
    the heading, at least the hip width sideways, clamped to ``max_step_*``), by an analytic leg
    inverse kinematics from the sensed pelvis pose; late in the swing an out-of-reach target is pulled
    in horizontally, so the foot still reaches the floor. The stance leg keeps the pelvis level (its
    targets are the inverse kinematics for an upright pelvis, plus a hip-abductor feed-forward against
    the pelvis drop; a stance foot already tipped off the floor is pressed back onto it, sole level),
    the waist keeps the trunk vertical, and the stance ankle puts the centre of
    pressure (COP) under the COM with feedback, clamped ``swing_cop_margin_m`` inside the foot (no
    push-off). Touch-down is the swing foot's ground contact after lift-off, once the foot is within
    ``touchdown_near_m`` of its target past ``touchdown_min_frac`` of the path (an earlier contact is a
    scuff and the swing goes on).
    CATCH: both feet down: the ``balance`` law itself (stiff ``stand`` servos, COP control of the
    centre of mass over the new support polygon with both ankles, lateral hip strategy) until
    ``balance``'s pre-conditions hold.

Pre-conditions
    ``C_b``: the capture point is outside the support polygon, or will be within ``lookahead_s`` (the
    supervisor's poll interval) at its current rate com_vel + com_acc / omega0, but less than
    ``reach_m`` beyond it. ``R(q)``: trunk within ``pre_tilt_deg`` of vertical. ``C_e``: both feet on
    the ground, or one on it and the other less than ``lifted_tol_m`` above its standing height (a
    sideways push tips the body onto one foot's outer edge, and balance fails on its COM test, before
    the next poll), nothing else touching. (Weight 16, one above balance: the supervisor polls a
    holding balance every 0.1 s and the step must take over before balance declares failure.)

Post-conditions
    Exactly ``balance``'s pre-conditions (Appendix A): |COM acc| < 0.1 m/s^2, |COM vel| < 0.3 m/s, COM
    inside the support polygon, mean |q - q_stand| of hips, knees and waist flexion < 0.1 rad, trunk
    within 20 deg of vertical, both feet on the ground and nothing else touching. ``balance`` then takes
    over (this controller is a transition, ``sustaining = False``).

Expected performance (failure test)
    Fails if anything but the feet touches the ground, the trunk tilts beyond ``fail_tilt_deg``, the
    pelvis drops below ``fail_pelvis_frac`` of its standing height, while a foot is down the capture
    point runs more than ``fail_reach_m`` beyond the support (no step reaches it), after touch-down the
    capture point leaves the two-foot support by more than ``capture_tolerance_m`` (one step was not
    enough), or ``time_budget_s`` passes.

Parameters
    ``ProtectiveStepParams``: foot placement ``step_gain_m_per_m``, ``step_beyond_m``, ``min_step_sagittal_m``,
    ``max_step_fwd_m``,
    ``max_step_back_m``, ``max_step_side_m``; swing ``swing_time_s``, ``lift_m``,
    ``swing_knee_deg``, ``press_m``, ``lower_speed_m_s``, ``touchdown_*``, ``stance_drop_m``, ``lifted_tol_m``,
    ``stance_abd_ff_frac``; stance ankle ``cop_kx_m_per_m``, ``cop_kv_s``, ``cop_lat_*``, ``swing_cop_margin_m``;
    gain tables ``gains`` and ``swing_gains(params)`` (the swinging leg only). The swing and placement values
    were found by random search (then ``benchmarks/step3d_search.py``: 120 candidates scored by the chain
    balance -> protective-step -> balance over 7 pushes x 2 seeds; now the tuning specs ``protective-step``
    and ``protective-step-lean`` of ``stuntman tune``).

Source
    Paper section 6.1 ("shifting its weight, taking a step"), Table 1 (StandToStep), section 6.3 and
    Appendix A (balance's pre-conditions as post-condition); foot placement at the capture point after
    Pratt et al. 2006; the lean-and-release test after Thelen et al. 1997.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from stuntman.characters.poses import STAND_DEG
from stuntman.control import conditions as C
from stuntman.control.conditions import Condition
from stuntman.control.controller import Command, Controller, GainRow, StartSpec, gain_vectors, torque_target
from stuntman.control.kinematics import Legs3D, rz
from stuntman.control.laws import clamp, cop_ankle_torque_nm, cop_offset_m
from stuntman.control.params import FrozenMap, Params
from stuntman.control.phases import PhaseMachine
from stuntman.controllers.standing import balance as B
from stuntman.sim.constants import GRAVITY
from stuntman.sim.geometry import signed_distance

@dataclasses.dataclass(frozen=True)
class ProtectiveStepParams(Params):
    """Tunables of ``protective-step`` (skeleton3d). Defaults: the values it was written and tested with (the
    swing and placement values from a random search, once ``benchmarks/step3d_search.py``, now the tuning specs
    ``protective-step`` and ``protective-step-lean``)."""

    # --- gains (per N m of strength) --------------------------------------------------------------------
    gains: tuple[GainRow, ...] = (GainRow("*", 4.0, 0.15), GainRow("ankle_dorsiflexion", 2.0, 0.10),
                                  GainRow("ankle_inversion", 2.0, 0.10), GainRow("shoulder_flexion", 1.0, 0.08),
                                  GainRow("shoulder_abduction", 1.0, 0.08), GainRow("elbow_flexion", 1.0, 0.08))
    # the swinging leg's rows, appended to ``gains`` for its joints only (``swing_gains``)
    swing_leg_gains: tuple[GainRow, ...] = (GainRow("hip_flexion", 6.0, 0.2), GainRow("hip_abduction", 6.0, 0.2),
                                            GainRow("knee_flexion", 6.0, 0.2))

    # --- poses (degrees) --------------------------------------------------------------------------------
    stand_deg: FrozenMap = FrozenMap(STAND_DEG)  # characters.poses "stand"
    nominal_lean_deg: float = 12.0  # lean start: the whole body leans forward this much over flat feet
    max_lean_deg: float = 15.0  # the ankle's dorsiflexion range (20 deg) minus the stand pose's 5 deg
    nominal_start_velocity_m_s: tuple[float, float] = (-0.25, 0.0)  # nominal start: moving backward (heading frame)

    # --- foot placement -----------------------------------------------------------------------------------
    step_gain_m_per_m: float = 1.65  # step (ankle to ankle) per m of capture point offset from the stance ankle
    step_beyond_m: float = 0.0294  # plus this, in the fall direction (m)
    foot_centre_m: float = 0.06  # the foot's centre of pressure at rest lies this far ahead of the ankle (m)
    max_step_fwd_m: float = 0.60  # ankle-to-ankle limits of the step in the heading frame (m)
    max_step_back_m: float = 0.45
    max_step_side_m: float = 0.55  # lateral ankle distance, at most (m)
    min_step_sagittal_m: float = 0.152  # a forward / back step moves the foot at least this far (m)

    # --- swing --------------------------------------------------------------------------------------------
    swing_time_s: float = 0.203  # lift-off to target (s)
    lift_m: float = 0.0518  # clearance at mid-swing (m)
    swing_knee_deg: float = 32.8  # at least this knee bend at mid-swing (deg)
    press_m: float = 0.0399  # after the path the ankle target sinks this far below the floor until contact (m)
    lower_speed_m_s: float = 1.0  # at this speed (m/s)
    touchdown_min_frac: float = 0.5  # contact counts as touch-down after this fraction of the path, with the foot
    touchdown_near_m: float = 0.15  # within this of its target (else at the end of the path; earlier: a scuff) (m)
    stance_drop_m: float = 0.00563  # the stance knee lowers the pelvis this much during the swing (m)
    reach_frac: float = 0.9995  # inverse kinematics asks for at most this fraction of the full leg length
    stance_abd_ff_frac: float = 0.655  # stance hip abduction feed-forward (fraction of body weight x hip half width)
    trunk_gain_rad_per_rad: float = 1.0  # waist target correction per rad of trunk tilt

    # --- stance ankle during the swing (the law of balance, on one foot) ------------------------------------
    ref_ahead_m: float = 0.04  # COM reference ahead of the stance ankle (m)
    cop_kx_m_per_m: float = 1.5  # COP offset per m of COM offset from the reference
    cop_kv_s: float = 0.35  # per m/s of COM velocity (s)
    swing_cop_margin_m: float = 0.0342  # the stance foot's COP stays this far inside heel and toe (no push-off)
    cop_lat_ky_m_per_m: float = 1.5
    cop_lat_kv_s: float = 0.35
    cop_lat_max_m: float = 0.015  # lateral COP within this of the ankle (the contact spheres sit at 0.028 m)

    # --- conditions ---------------------------------------------------------------------------------------
    lookahead_s: float = 0.1  # predicted capture point: the supervisor's poll interval (s)
    lifted_tol_m: float = 0.05  # pre: a foot lifted less than this counts as down (m)
    reach_m: float = 0.6  # pre: the capture point at most this far beyond the support (m)
    pre_tilt_deg: float = 30.0
    fail_tilt_deg: float = 40.0
    fail_pelvis_frac: float = 0.7
    fail_reach_m: float = 0.8  # (m)
    capture_tolerance_m: float = 0.0849  # after touch-down (m)


def swing_gains(p: ProtectiveStepParams) -> tuple[GainRow, ...]:
    """The swinging leg's gain table: ``gains`` followed by ``swing_leg_gains``."""
    return p.gains + p.swing_leg_gains


def lean_pose_deg(lean_deg: float, p: ProtectiveStepParams) -> dict[str, float]:
    """The stand pose with the ankles dorsiflexed by ``lean_deg``: with ``pitch_deg=lean_deg`` and the
    "stand" placement the body leans forward by that angle over flat feet (up to ``max_lean_deg``)."""
    if not 0.0 <= lean_deg <= p.max_lean_deg:
        raise ValueError(f"lean {lean_deg} deg outside [0, {p.max_lean_deg}] (the ankle's range)")
    out = dict(p.stand_deg)
    out["ankle_dorsiflexion"] = p.stand_deg["ankle_dorsiflexion"] + lean_deg
    return out


def _predicted_capture_margin(s, lookahead_s: float) -> float:
    """Signed distance to the support of the capture point ``lookahead_s`` ahead (rate com_vel + com_acc /
    omega0)."""
    w = s.omega0
    cx, cy = s.capture_point
    cx += lookahead_s * (float(s.com_vel[0]) + float(s.com_acc[0]) / w)
    cy += lookahead_s * (float(s.com_vel[1]) + float(s.com_acc[1]) / w)
    return signed_distance(s.support, (cx, cy)) if s.support else -math.inf


def _needs_step(s, lookahead_s: float) -> bool:
    return min(s.capture_margin, _predicted_capture_margin(s, lookahead_s)) < 0.0


def _feet_down_or_just_lifted(s, lifted_tol_m: float) -> bool:
    """Both feet on the ground, or one of them and the other less than ``lifted_tol_m`` above its standing
    height (a sideways push tips the body onto one foot's edge before the supervisor's next poll)."""
    if s.feet_on_ground:
        return True
    fc = s.foot_contact
    if not (fc["l"] or fc["r"]):
        return False
    up = "r" if fc["l"] else "l"
    return float(s.ankle_pos[up][2]) - float(s.info.foot_sole_z) < lifted_tol_m


def pre_condition(p: ProtectiveStepParams) -> Condition:
    """The pre-condition of ``protective-step`` for params ``p`` (its post-condition is balance's pre; an
    instance builds its performance test)."""
    feet_down_or_just_lifted = Condition(f"both_feet_down(or_one_lifted<{p.lifted_tol_m:g}m)", "C_e",
                                         lambda s, g: _feet_down_or_just_lifted(s, p.lifted_tol_m))
    needs_step = Condition(f"capture_point_leaving_support(now or within {p.lookahead_s:g}s)", "C_b",
                           lambda s, g: _needs_step(s, p.lookahead_s))
    within_reach = C.capture_point_in_support(-p.reach_m)
    return (needs_step & within_reach & C.trunk_tilt_below(p.pre_tilt_deg) & feet_down_or_just_lifted
            & C.only_feet_touch())


class ProtectiveStep(PhaseMachine, Controller):
    __doc__ = __doc__
    name = "protective-step"
    # one above balance (15): the supervisor polls a holding balance every 0.1 s, and the step must take
    # over while the capture point is leaving the support, before balance declares failure (a failed
    # balance is not eligible again until its pre-conditions lapse at a poll: the chain would end in
    # default)
    weight = 16
    characters = ("skeleton3d",)
    sustaining = False
    time_budget_s = 5.0
    eval_horizon_s = 5.0

    params_cls = ProtectiveStepParams
    pre = pre_condition(ProtectiveStepParams())  # the defaults'; an instance rebuilds it from its own params
    post = B.Balance.pre

    @classmethod
    def nominal_start(cls, kind: str) -> StartSpec:
        """Standing, just pushed: the whole body moving at ``nominal_start_velocity_m_s`` (heading frame), so the
        capture point is outside the support and a step is needed. (The lean-and-release start,
        ``lean_start``, is the harder test reported separately.)"""
        from stuntman.sim.world import CharacterConfig
        v = cls.default_params().nominal_start_velocity_m_s
        return StartSpec(CharacterConfig(kind=kind, name="c0", velocity=v))

    @classmethod
    def lean_start(cls, kind: str) -> StartSpec:
        """Lean-and-release: standing tilted forward by ``nominal_lean_deg`` over flat feet, held there by
        the PD servos during the perturbation process, then released to this controller."""
        from stuntman.sim.world import CharacterConfig
        p = cls.default_params()
        return StartSpec(CharacterConfig(kind=kind, name="c0", pose=lean_pose_deg(p.nominal_lean_deg, p),
                                         pitch_deg=p.nominal_lean_deg))

    @classmethod
    def start_variants(cls, kind: str) -> dict:
        return {"lean": cls.lean_start(kind)}

    def __init__(self, info, params=None):
        super().__init__(info, params)
        p = self.params
        if p != ProtectiveStepParams():  # the class level already holds the defaults'
            self.adopt_conditions(ProtectiveStep, (pre_condition(p), ProtectiveStep.post, ProtectiveStep.perf))
        self.legs = Legs3D(info, p.reach_frac)
        self.kp, self.kv = gain_vectors(info, p.gains)
        self.q_stand = info.pose_vector(p.stand_deg)
        self.target = self.q_stand.copy()
        # swing-leg gain vectors: swing_gains(p) on the joints of the swinging leg only
        kps, kvs = gain_vectors(info, swing_gains(p))
        self._swing_cmd = {}
        for k in "lr":
            kp, kv = self.kp.copy(), self.kv.copy()
            for i, n in enumerate(info.hinges):
                if n.endswith("_" + k) and n.split("_")[0] in ("hip", "knee", "ankle"):
                    kp[i], kv[i] = kps[i], kvs[i]
            kp.setflags(write=False)
            kv.setflags(write=False)
            self._swing_cmd[k] = Command("pd", self.target, kp, kv)
        self.weight_n = info.mass_kg * GRAVITY
        self.width = 2.0 * self.legs.hip_w
        self.abd_ff_nm = p.stance_abd_ff_frac * self.weight_n * self.legs.hip_w
        self.balance = B.Balance(info)  # the catch runs balance's own law over the new support
        self.phase = "swing"
        self.landed = False
        self.swing, self.stance = "l", "r"
        pelvis_up = Condition(f"pelvis>{p.fail_pelvis_frac:g}*standing", "R(q)",
                              lambda s, g: s.pelvis_height > p.fail_pelvis_frac * info.standing_pelvis_height_m)
        self.perf = (C.only_feet_touch() & C.trunk_tilt_below(p.fail_tilt_deg) & pelvis_up
                     & Condition(f"capture_point_within_reach(margin>-{p.fail_reach_m:g}m;foot_down)", "C_b",
                                 lambda s, g: not s.support or s.capture_margin > -p.fail_reach_m)
                     & Condition(f"after_touchdown:capture_point_in_support(margin>-{p.capture_tolerance_m:g}m)",
                                 "C_b", lambda s, g: not (self.landed and s.feet_on_ground)
                                 or s.capture_margin > -p.capture_tolerance_m))

    # --- heading frame ----------------------------------------------------------------------------------
    @staticmethod
    def _to_h(s, x, y):
        c, sn = math.cos(s.heading), math.sin(s.heading)
        return c * x + sn * y, -sn * x + c * y

    @staticmethod
    def _from_h(s, x, y):
        c, sn = math.cos(s.heading), math.sin(s.heading)
        return c * x - sn * y, sn * x + c * y

    def on_activate(self, s) -> None:
        cx, cy = s.capture_point
        am = s.ankle_mid
        _, uy = self._to_h(s, cx - float(am[0]), cy - float(am[1]))
        self.swing = "l" if uy >= 0 else "r"  # the leg on the side to which the capture point lies
        self.stance = "r" if self.swing == "l" else "l"
        self._go("swing", s)
        self.lifted = False
        self.landed = False
        self.start = np.array(s.ankle_pos[self.swing], float)
        self.hip_z0 = float(s.root_pos[2])

    def explain_post(self, s) -> str:
        return "touched down and balanced over the new support; " + super().explain_post(s)

    # --- pieces -------------------------------------------------------------------------------------------
    def _step_target(self, s) -> np.ndarray:
        """World ankle target of the swing foot from the current capture point."""
        p = self.params
        st = np.array(s.ankle_pos[self.stance], float)
        cx, cy = s.capture_point
        rx, ry = self._to_h(s, cx - st[0], cy - st[1])
        rx -= p.foot_centre_m
        sg = 1.0 if self.swing == "l" else -1.0
        dx = p.step_gain_m_per_m * rx + p.step_beyond_m * (1.0 if rx >= 0 else -1.0)
        dy = p.step_gain_m_per_m * ry
        if abs(dx) < p.min_step_sagittal_m and abs(sg * dy) < 1.5 * self.width:
            dx = p.min_step_sagittal_m * (1.0 if rx >= 0 else -1.0)
        dx = max(-p.max_step_back_m, min(p.max_step_fwd_m, dx))
        dy = sg * max(self.width, min(p.max_step_side_m, sg * dy))
        wx, wy = self._from_h(s, dx, dy)
        return np.array([st[0] + wx, st[1] + wy, self.legs.ankle_h])

    def _stance_ankle(self, s, side) -> None:
        """The ankle law of balance on the one stance foot (full body weight): COP under the COM plus
        feedback, clamped ``swing_cop_margin_m`` inside the foot, in both planes."""
        p = self.params
        L = self.legs
        a = s.ankle_pos[side]
        dx, dy = self._to_h(s, float(s.com[0]) - float(a[0]), float(s.com[1]) - float(a[1]))
        vx, vy = self._to_h(s, float(s.com_vel[0]), float(s.com_vel[1]))
        cop = clamp(cop_offset_m(dx, vx, p.cop_kx_m_per_m, p.cop_kv_s, p.ref_ahead_m),
                    L.heel + p.swing_cop_margin_m, L.toe - p.swing_cop_margin_m)
        t = self.target
        j = L.j[side]
        i = j["ankle_dorsiflexion"]
        t[i] = torque_target(s.q[i], s.qd[i], cop_ankle_torque_nm(cop, self.weight_n, 1.0), self.kp[i], self.kv[i])
        cy = clamp(cop_offset_m(dy, vy, p.cop_lat_ky_m_per_m, p.cop_lat_kv_s), -p.cop_lat_max_m, p.cop_lat_max_m)
        i = j["ankle_inversion"]
        tau = self.weight_n * cy * (1.0 if side == "l" else -1.0)
        t[i] = torque_target(s.q[i], s.qd[i], tau, self.kp[i], self.kv[i])

    def _stance_hip_ff(self, side) -> None:
        """Single support: the stance hip abductors carry the pelvis and trunk on the other side (a
        feed-forward torque, so the servo does not let the pelvis sag toward the swing leg)."""
        i = self.legs.j[side]["hip_abduction"]
        self.target[i] += self.abd_ff_nm / self.kp[i]

    def _trunk_upright(self, s) -> None:
        """Waist targets that put the torso's long axis vertical (whatever the pelvis does)."""
        up = s.trunk_up
        ux, uy = self._to_h(s, float(up[0]), float(up[1]))
        uz = float(up[2])
        w = self.legs.waist
        gain = self.params.trunk_gain_rad_per_rad
        self.target[w[0]] = float(s.q[w[0]]) - gain * math.atan2(ux, uz)
        self.target[w[1]] = float(s.q[w[1]]) - gain * math.atan2(uy, uz)

    # --- the FSM --------------------------------------------------------------------------------------------
    def step(self, s) -> Command:
        if self.phase == "catch":
            return self.balance.step(s)
        p = self.params
        L = self.legs
        t = self.target
        t[:] = self.q_stand
        R = L.pelvis_R(s)
        Rl = rz(s.heading)  # an upright pelvis with the current heading
        root = np.asarray(s.root_pos, float)
        el = s.t - self.t_phase
        sw, st = self.swing, self.stance
        if not s.foot_contact[sw]:
            self.lifted = True
        u = min(1.0, el / p.swing_time_s)
        goal = self._step_target(s)
        blend = 0.5 - 0.5 * math.cos(math.pi * u)
        a = self.start + (goal - self.start) * blend
        if u < 1.0:
            a[2] = self.start[2] + (L.ankle_h - self.start[2]) * blend + p.lift_m * math.sin(math.pi * u)
        else:
            a[2] = L.ankle_h - min(p.press_m, p.lower_speed_m_s * (el - p.swing_time_s))
        knee_min = math.radians(p.swing_knee_deg) * math.sin(math.pi * u) if u < 1.0 else 0.0
        L.set_leg(t, sw, R, L.hip(root, R, sw), a, knee_min=knee_min, keep_height=u >= 0.5)
        # stance leg: level the pelvis (targets for an upright pelvis), lowered a little for reach
        drop = p.stance_drop_m * u
        hip_st = np.array([root[0], root[1], min(float(root[2]), self.hip_z0 - drop)])
        a_st = np.array(s.ankle_pos[st], float)
        if not s.foot_contact[st]:  # a stance foot tipped off the floor is pressed back onto it
            a_st[2] = L.ankle_h - p.press_m
        L.set_leg(t, st, Rl, L.hip(hip_st, Rl, st), a_st, level=not s.foot_contact[st])
        self._stance_hip_ff(st)
        self._stance_ankle(s, st)
        self._trunk_upright(s)
        np.clip(t, L.lo, L.hi, out=t)
        fa = s.ankle_pos[sw]
        near = math.hypot(float(fa[0]) - goal[0], float(fa[1]) - goal[1]) < p.touchdown_near_m
        if self.lifted and s.foot_contact[sw] and (u >= 1.0 or (u >= p.touchdown_min_frac and near)):
            self.landed = True  # touch-down: balance's law over the two-foot support from now on
            self._go("catch", s)
            self.balance.on_activate(s)
            return self.balance.step(s)
        return self._swing_cmd[sw]
