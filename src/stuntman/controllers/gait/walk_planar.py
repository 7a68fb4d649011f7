"""``walk`` [Table 1 Walk]: a planar SIMBICON-style walking gait for the 2D terminator, with a stop.

Description
    A pose-control finite-state machine with balance feedback (Yin, Loken and van de Panne 2007). Each
    step has a stance leg and a swing leg and two states: LIFT (the swing knee folds and the swing thigh
    is driven forward) and STRIKE (the swing knee extends and the foot reaches for the ground). LIFT ends
    when the swing ankle has passed the stance ankle (state-triggered; a time limit is the safeguard);
    STRIKE ends on sensed swing-foot contact after a minimum time, and the legs swap roles. The swing
    thigh's *world* angle (from vertical, + forward) is servoed to

        theta_d = theta_0 + c_d * d + c_v * v

    where d is the horizontal distance from the stance ankle to the COM and v the COM velocity: a body
    that runs ahead puts its foot further forward, which is what keeps the gait stable. The trunk pitch
    is held in the world frame by the stance hip: its torque is tau_stance = tau_torso - tau_swing (hip
    flexion torques act on the pelvis with a + pitch sign here; this is SIMBICON's -tau_torso - tau_swing
    written for torques on the thigh), realised through the position servo with the target trick
    q + (tau + kv qd) / kp. The stance ankle pushes off late in stance; the arms swing opposite to the
    legs. From standing, a LAUNCH state lets the body tip forward over the feet (COP at the heels) until
    the COM moves fast enough, then the right leg takes the first step.

    Human-gait pieces (issue 15; each off at its field's neutral value, on in the params file):
    * TRANSFER, a real double-support phase after each strike (``transfer_*``): the landed leg leads and
      takes the weight on a yielding knee (``lead_knee_gain_scale``), holding the trunk through its hip;
      the trailing ankle pushes off (COP toward its toes, on its lever-rule share of the weight) and its
      knee bends. It ends by weight transfer (state-triggered): once the COM is ``transfer_load_frac`` of
      the way from the rear ankle to the leading one (by the lever rule, the leading foot then carries that
      fraction of the weight), after at least ``transfer_min_s``; ``transfer_max_s`` is the safeguard.
      Only then does the trailing leg lift.
    * Step timing from the leg's pendulum time T_p = sqrt(leg length / g): the swing thigh's target moves
      from its lift-off angle to the feedback law along a smoothstep over ``swing_ramp_pendulum`` T_p, and
      LIFT may last ``lift_time_pendulum`` T_p, so a longer leg swings more slowly.
    * Soft landing: STRIKE's stance ankle raises the heel (``strike_pushoff_cop_frac``) before the swing
      foot lands; near the floor the swing thigh stops retracting (``land_height_m``, ``land_speed_m_s``).
    * Heel rise (``heel_rise_*``): in STRIKE, past ``heel_rise_ankle_deg`` of dorsiflexion the stance ankle
      resists further dorsiflexion with a torque growing to the one that holds the COP at its toes under the
      whole weight over ``heel_rise_ramp_deg``, so the heel rises before the shank reaches the ankle's 20 deg
      joint stop (whose arrest is an impact under the whole body: a foot-force spike late in stance).
    * ``scale_to_body``: the trunk PD gains scale as the body's m h (kv also by sqrt(h)), the swing law's
      c_d as 1 / leg length and c_v as 1 / sqrt(leg length) (Hof 1996), so other bodies see the reference
      body's dimensionless gait.

    Speed commands: ``walk slow|normal|fast`` (also with a step count, ``walk 20 fast``) or ``speed NAME``
    while walking set the commanded speed (``speeds_m_s``: 0.8, 1.3, 1.8 m/s). A step-to-step regulator
    (``speed_*``) integrates each step's COM speed short of the command into a state u that leans the
    trunk forward, pushes off harder and places the foot closer.

    ``stop`` (``accepts``): the following steps brake (the foot is placed further ahead, the trunk comes
    upright) until the COM is slower than ``stop_speed_m_s`` at a foot strike or ``stop_max_steps`` steps
    have been taken; then both feet stay on the ground (DOUBLE: stiff legs in the current configuration,
    trunk held by both hips, ankles placing the COP to bring the COM to rest between the feet).
    A goal with an integer argument (``Goal("walk", ("20",))``, as ``nominal_start`` uses) means "walk
    that many steps, then stop": the stop is issued by the step counter, which counts sensed swing-foot
    strikes (foot-contact events), not time.

Pre-conditions
    ``R(q_t)``: the user commanded ``walk``. ``C_b``/``C_e``/``R(q)``: balanced standing
    (``Sensors.standing``: both feet down, COM over the support, trunk < 20 deg, pelvis > 85 % of its
    standing height, |COM vel| < 0.3 m/s, only the feet touching).

Post-conditions (checked only after ``stop`` was received; the pre-condition of ``step-to-stand``)
    Both feet on the ground, COM projection inside the support interval, |COM vel| < ``post_speed_m_s``
    (0.3 m/s: inside step-to-stand's 0.5 m/s, so the hand-over is calm), trunk within 25 deg of vertical,
    only the feet touching, ankles more than 0.1 m apart along x (ankle positions from the joint angles,
    trunk pitch and pelvis position). ``walk`` is a transition controller (``sustaining = False``): on
    success it hands over, to ``step-to-stand`` where that is in the pool. Evaluation
    success (``stuntman evaluate walk``): from the nominal start the goal asks for ``eval_steps`` steps;
    success is reaching this stance after those steps (counted from foot-contact events) and the stop.

Expected performance (failure test)
    Fails when the trunk tilts more than ``fail_tilt_deg``, when a body other than the feet touches the
    ground, when the pelvis drops below ``fail_pelvis_frac`` of its standing height, or when the COM is
    beyond recovery: its capture point (COM + v / omega0) more than ``fail_capture_back_m`` behind the
    rearmost ankle, or more than ``fail_capture_ahead_m`` ahead of the foremost ankle (further than a
    step can reach).

Parameters
    ``WalkParams`` (``params_name`` ``walk-2d``): ``walk_gait`` and ``brake_gait`` (``Gait`` tables:
    keyframes and the theta_0, c_d, c_v of each state), ``gains_base`` / ``swing_*_gains_per_nm`` /
    ``stance_ankle_gains_per_nm`` (servo gains per N m of strength), ``torso_*`` (trunk PD in the world
    frame), ``launch_*`` (``GaitParams``), ``stop_*``, ``double_*``, ``t_*`` (state time limits),
    ``arm_swing_rad_per_rad``, ``transfer_*`` / ``lead_knee_gain_scale`` (double support),
    ``swing_ramp_pendulum`` / ``lift_time_pendulum`` (timing), ``strike_pushoff_cop_frac`` / ``land_*``
    (landing), ``heel_rise_*``, ``scale_to_body``, ``speeds_m_s`` / ``speed_*`` (speed commands); all named there with units.

Measured (seeds 0-9 of ``1.0 walk`` / ``16.0 stop``, pool walk, step-to-stand, balance, default)
    1.20 m/s (1.18-1.22), steps 0.48 m every 0.40 s, 36-39 steps before the stop; all ten stop and
    chain walk -> step-to-stand -> balance. ``evaluate`` (20 trials, small perturbations): 20/20.
    Survives 0.2 s pelvis pushes mid-gait of about 100 N forward (4 of 5 seeds) and 400 N back (2 of
    5); 150 N forward or more is reported as a failure. (Those numbers are the dataclass defaults' without
    the torque-velocity limits; under them the defaults fell in 5 of 6 evaluate trials, and the params file
    ``walk-2d.json`` (tuning spec ``walk-2d-gait``, issue 13) walks 10/10, survives 300 N forward at 6 s in
    seed 0 and falls under 450 N.)

    The human gait of issue 15 (params file ``walk-2d.json``: a chain of CMA-ES searches of
    ``tools/probes/walk2d_human_cma.py`` toward the issue's figures, hand changes, and a last search with
    the foot force weighted 3x; 2026-12-21, default body unless stated):
    ``benchmarks/motion_quality.py --sections walk`` (the terminator's walk, from 2 s after it starts to
    step-to-stand, braking steps included): 1.10 m/s, 1.81 steps/s, steps 0.363 x height (0.63 m), 16.9 %
    double support, trunk 2.3 deg forward, peak foot force 2.09 BW mean over stances, 2.55 BW largest
    (the gait before: 1.33 m/s, 2.72 steps/s, 0.284 x height, 10.4 %, 16.6 deg, 2.56 / 5.93 BW); the small
    body (1.55 m, BMI 18.5, female): 1.02 m/s, 1.99 steps/s, 0.337, 16.9 %, 3.0 deg, 2.04 / 2.59 BW.
    Steady walking (``1.0 walk NAME``, seed 0, 5-11 s): slow 0.97, normal 1.23, fast 1.26 m/s (the fast
    command does not reach 1.8 m/s: the push-off and lean the regulator commands saturate). ``evaluate``:
    20/20; ``evaluate --vary`` (bodies 1.55-1.95 m, BMI 18.5-30, both sexes, friction 0.6-1.2): 19/20
    (8/20 before); ``terminator`` seeds 0-9: 10/10. The landing is still hard: the peak foot force is
    about twice the human 1.1-1.3 BW; in the gait before the last search the leading foot met the floor at
    about 0.7 m/s with the COM sinking at 0.45 m/s, and the COM's fall was reversed within about 30 ms of
    the strike.

    Heel rise (params file of 2026-12-21 20:05, a CMA-ES search of the landing and stance fields with the
    heel-rise fields added): the stance ankle no longer rolls freely onto its joint stop, so the load late in
    stance (after each stance's first 0.1 s, seed 0) is 1.40-1.78 BW, mean 1.62 (1.76-2.45, mean 2.03,
    before); ``motion_quality --sections walk``: 1.04 m/s, 1.71 steps/s, steps 0.354 x height, 14.2 % double
    support, trunk 1.8 deg, peak foot force 1.98 BW mean over stances, 2.35 BW largest. The touchdown
    impact (1.9-2.3 BW within 10-20 ms of the strike) is what remains above 1.5 BW. Speed commands: slow
    0.99, normal 1.29, fast 1.29 m/s (the fast command still saturates the regulator). ``evaluate``: 20/20;
    ``--vary``: 20/20; ``terminator`` seeds 0-9: 10/10.

Source
    Paper section 6.3 and Table 1 (Walk); the gait follows SIMBICON (Yin et al., SIGGRAPH 2007).
"""

from __future__ import annotations

import dataclasses
import math

from stuntman.characters import anthropometry as anth
from stuntman.control import conditions as C
from stuntman.control.controller import Command, GainRow, torque_target
from stuntman.control.laws import cop_ankle_torque_nm
from stuntman.control.params import FrozenMap
from stuntman.controllers.gait import common as G
from stuntman.controllers.gait.common import LEFT, OTHER, RIGHT, leg_lengths
from stuntman.sim.constants import GRAVITY

@dataclasses.dataclass(frozen=True)
class Gait(G.GaitKeyframes):
    """One gait's keyframes and feedback gains (angles in degrees unless the name says rad): the shared
    fields (``lift``, ``strike``: swing-thigh theta_0 (rad), c_d (rad/m), c_v (rad s/m); knee, ankle and
    lean keyframes) and these."""

    pushoff_nm: float  # plantarflexion torque added to the stance ankle in STRIKE
    t_lift_max_s: float  # LIFT safeguard duration
    lift_pass_m: float  # LIFT ends when the swing ankle is this far ahead of the stance ankle


@dataclasses.dataclass(frozen=True)
class WalkParams(G.GaitParams):
    """Tunables of ``walk`` on terminator2d (with the launch fields of ``GaitParams``). Defaults: the values
    it was written and tested with."""

    # --- servo gains (per N m of the joint's strength) ---
    gains_base: tuple[GainRow, ...] = (
        GainRow("*", 4.0, 0.15),
        GainRow("shoulder_flexion", 1.0, 0.08),
        GainRow("elbow_flexion", 1.0, 0.06),
        GainRow("neck_flexion", 2.0, 0.10),
        GainRow("head_flexion", 2.0, 0.10),
        GainRow("ankle_dorsiflexion", 2.0, 0.10),
    )
    swing_hip_gains_per_nm: tuple[float, float] = (1.6, 0.10)  # swing hip kp, kv per N m
    swing_knee_gains_per_nm: tuple[float, float] = (1.0, 0.06)
    swing_ankle_gains_per_nm: tuple[float, float] = (1.0, 0.05)
    stance_ankle_gains_per_nm: tuple[float, float] = (2.0, 0.10)
    torso_kp_nm_per_rad: float = 900.0  # trunk pitch PD realised by the stance hip (N m / rad, N m s / rad)
    torso_kv_nm_s_per_rad: float = 90.0
    # --- upper body (degrees; joints not listed are 0) ---
    pose_upper_deg: FrozenMap = FrozenMap({"waist_flexion": 0.0, "neck_flexion": 0.0, "head_flexion": 0.0,
                                           "shoulder_flexion": 0.0, "elbow_flexion": 15.0})
    arm_swing_rad_per_rad: float = 0.8  # shoulder flexion per rad of the opposite thigh's world angle
    # --- gaits ---
    # Found by random search (a throwaway numpy script) over seeds, scored by speed, step length and
    # step time from foot-contact events; then by surviving pushes mid-gait.
    walk_gait: Gait = Gait(lift=(0.331, 0.0, 0.274), strike=(-0.022, 0.943, 0.153), lift_knee_deg=61.5,
                           strike_knee_deg=0.0, stance_knee_deg=9.6, stance_ankle_deg=7.8, lean_deg=10.1,
                           pushoff_nm=0.0, t_lift_max_s=0.283, lift_pass_m=0.091)
    # Braking steps after "stop": the foot lands further ahead of the COM and the trunk comes upright.
    brake_gait: Gait = Gait(lift=(0.498, 0.0, 0.123), strike=(0.168, 0.31, 0.023), lift_knee_deg=63.2,
                            strike_knee_deg=0.0, stance_knee_deg=16.2, stance_ankle_deg=4.7, lean_deg=-5.0,
                            pushoff_nm=0.0, t_lift_max_s=0.283, lift_pass_m=0.091)
    lift_swing_ankle_deg: float = 15.0  # swing sole pitched toe-up by this in LIFT ...
    strike_swing_ankle_deg: float = 5.0  # ... and in STRIKE
    swing_max_rad: float = 1.0  # swing thigh target clamp (rad from vertical)
    # --- state machine ---
    t_lift_min_s: float = 0.10  # LIFT lasts at least this long
    t_step_min_s: float = 0.20  # a swing-foot contact counts as a strike only after this long in the step
    # --- step timing from the leg's pendulum time T_p = sqrt(leg length / g) (0 turns each one off) ---
    swing_ramp_pendulum: float = 0.0  # the swing thigh's target moves from where it was at lift-off to the
    # feedback law along a smoothstep over this many T_p (0: the target is the law at once)
    lift_time_pendulum: float = 0.0  # LIFT lasts this many T_p (0: it ends when the swing ankle has passed)
    # --- double support after each strike (TRANSFER; transfer_max_s 0: the legs swap at the strike) ---
    transfer_max_s: float = 0.0  # safeguard duration
    transfer_min_s: float = 0.03
    transfer_load_frac: float = 0.7  # ends once the COM is this fraction of the way from the rear ankle to
    # the front one (by the lever rule, the front foot then carries this fraction of the weight)
    transfer_pushoff_cop_frac: float = 0.0  # trailing ankle: COP at this fraction of its toe distance, on its
    # lever-rule share of the weight (push-off)
    transfer_pushoff_share_min: float = 0.0  # ... on at least this share of the weight (the torque that tips
    # the unloading foot onto its toes: the push-off of a human's trailing leg)
    transfer_trail_knee_deg: float = 0.0  # trailing knee target (pre-swing flexion)
    transfer_lead_knee_deg: float = 0.0  # leading knee target added to the stance knee keyframe (loading)
    lead_knee_gain_scale: float = 1.0  # the leading knee's servo gains in TRANSFER, times its stance gains
    land_height_m: float = 0.0  # STRIKE: while the swing ankle is less than this above the stance ankle and
    # falls faster than land_speed_m_s, the swing thigh is not retracted further (its target is at least
    # its angle now), so the foot meets the floor at about the body's own sink speed (0: off)
    land_speed_m_s: float = 0.2
    scale_to_body: bool = False  # the trunk PD gains go as the body's m h (kv also by sqrt(h)), the swing law's
    # c_d as 1 / leg length and c_v as 1 / sqrt(leg length) (Hof 1996, as characters.body scales the servos);
    # the reference body's factors are exactly 1
    # --- speed commands ("walk [N] [slow|normal|fast]" or "speed NAME" while walking) ---
    speeds_m_s: FrozenMap = FrozenMap({"slow": 0.8, "normal": 1.3, "fast": 1.8})  # the commanded COM speeds
    speed_default: str = "normal"  # the speed a plain "walk" asks for
    # A step-to-step speed regulator: at each strike its state u (m/s) moves by speed_gain times the last
    # step's COM speed short of the command, clamped to +-speed_u_max_m_s; u leans the trunk forward, pushes
    # off harder and places the swing foot closer (each gain per m/s of u; all 0: no regulation).
    speed_gain: float = 0.0
    speed_u_max_m_s: float = 0.6
    speed_lean_deg_per_m_s: float = 0.0
    speed_pushoff_per_m_s: float = 0.0  # added to the push-off COP fractions (clamped to [0, 1])
    speed_theta_rad_per_m_s: float = 0.0  # taken from the swing thigh's targets
    speed_share_per_m_s: float = 0.0  # added to transfer_pushoff_share_min (clamped to [0, 1])
    strike_pushoff_cop_frac: float = 0.0  # STRIKE: the stance ankle puts the COP at this fraction of its toe
    # distance (heel rise before the swing foot lands; 0: the stance ankle keyframe servo)
    heel_rise_ankle_deg: float = 12.0  # STRIKE: past this dorsiflexion the stance ankle resists further ...
    heel_rise_ramp_deg: float = 0.0  # ... with the torque that puts the COP at its toes (full weight) reached
    # this many degrees further, so the heel rises before the shank reaches its joint limit (whose stop is an
    # impact under the whole body: a foot-force spike late in stance); 0: off
    # --- stop ---
    stop_speed_m_s: float = 0.44  # a strike below this COM speed (after "stop") ends the walk in DOUBLE stance
    stop_max_steps: int = 4  # at most this many braking steps
    double_torso_deg: float = -3.5  # trunk pitch target in DOUBLE
    double_cop_kx_m_per_m: float = 1.0  # DOUBLE: COP offset beyond the COM per m of COM offset from the feet's midpoint
    double_cop_kv_s: float = 0.5  # per m/s (s)
    double_cop_frac: float = 0.8  # each foot's COP stays within this fraction of its heel/toe distance
    cop_margin_m: float = 0.015
    # --- conditions ---
    post_speed_m_s: float = 0.3  # stricter than step-to-stand's 0.5 m/s: a calmer hand-over
    post_tilt_deg: float = 25.0
    post_feet_apart_m: float = 0.1
    fail_tilt_deg: float = 35.0
    fail_pelvis_frac: float = 0.75
    fail_capture_back_m: float = 0.12
    fail_capture_ahead_m: float = 1.0


# --- kinematics from the sensors (planar character) ---------------------------------------------------
def trunk_pitch(s) -> float:
    """World pitch of the torso (rad, + forward), from its long axis."""
    up = s.trunk_up
    return math.atan2(float(up[0]), float(up[2]))


def ankle_x(s) -> dict[str, float]:
    """World x of both ankle joints, from the pelvis position, trunk pitch and leg joint angles."""
    idx = {n: i for i, n in enumerate(s.info.hinges)}
    lt, ls = leg_lengths(s.info)
    p = trunk_pitch(s) - s.q[idx["waist_flexion"]]
    x0 = float(s.root_pos[0])
    out = {}
    for side in (LEFT, RIGHT):
        a = s.q[idx[f"hip_flexion_{side}"]] - p
        out[side] = x0 + lt * math.sin(a) + ls * math.sin(a - s.q[idx[f"knee_flexion_{side}"]])
    return out


def _capture_x(s) -> float:
    return s.capture_point[0]


def _feet_apart(s) -> float:
    a = ankle_x(s)
    return abs(a[LEFT] - a[RIGHT])


STANDING = C.standing()


def conditions(p: WalkParams) -> tuple[C.Condition, C.Condition, C.Condition]:
    """(pre, post, perf) of ``walk`` (terminator2d) for params ``p``."""
    stopped_stance = (C.feet_on_ground() & C.com_in_support() & C.com_speed_below(p.post_speed_m_s)
                      & C.trunk_tilt_below(p.post_tilt_deg) & C.only_feet_touch()
                      & C.Condition(f"feet_apart_x>{p.post_feet_apart_m:g}m", "R(q)",
                                    lambda s, g: _feet_apart(s) > p.post_feet_apart_m))
    not_falling_back = C.Condition(f"capture_point_behind_rear_ankle<{p.fail_capture_back_m:g}m", "C_b",
                                   lambda s, g: _capture_x(s) > min(ankle_x(s).values()) - p.fail_capture_back_m)
    not_falling_ahead = C.Condition(f"capture_point_ahead_of_front_ankle<{p.fail_capture_ahead_m:g}m", "C_b",
                                    lambda s, g: _capture_x(s) < max(ankle_x(s).values()) + p.fail_capture_ahead_m)
    pelvis_up = C.Condition(f"pelvis>{p.fail_pelvis_frac:g}*standing", "R(q)",
                            lambda s, g: s.pelvis_height > p.fail_pelvis_frac * s.info.standing_pelvis_height_m)
    pre = C.commanded("walk") & STANDING
    perf = (C.trunk_tilt_below(p.fail_tilt_deg) & C.only_feet_touch() & pelvis_up
            & not_falling_back & not_falling_ahead)
    return pre, stopped_stance, perf


class Walk(G._GaitController):
    __doc__ = __doc__
    name = "walk"
    builtin = True
    weight = 12
    characters = ("terminator2d",)
    accepts = ("stop", "speed")
    sustaining = False  # a transition: on success it hands over (to step-to-stand, whose pre it meets)
    eval_horizon_s = 20.0
    eval_steps = 20  # steps the evaluation goal asks for
    params_cls = WalkParams
    params_name = "walk-2d"  # walk_skeleton.py's Walk3D is also "walk"

    pre, post, perf = conditions(WalkParams())

    def __init__(self, info, params=None):
        super().__init__(info, params)
        p = self.params
        if p != WalkParams():  # the class-level conditions are those of the defaults
            self.adopt_conditions(Walk, conditions(p))
        self.i_waist = self.idx["waist_flexion"]
        self.leg_m = leg_lengths(info)
        leg_m = sum(self.leg_m)
        if p.scale_to_body:
            size = info.mass_kg * info.height_m / (anth.REFERENCE_MASS_KG * anth.REFERENCE_HEIGHT_M)
            leg_ref_m = anth.SEGMENTS["thigh"].length_m + anth.SEGMENTS["shank"].length_m
            self.torso_kp, self.torso_kv = p.torso_kp_nm_per_rad * size, p.torso_kv_nm_s_per_rad * size * info.time_scale
            self.law_scale = (leg_ref_m / leg_m, math.sqrt(leg_ref_m / leg_m))  # (c_d, c_v) factors
        else:
            self.torso_kp, self.torso_kv = p.torso_kp_nm_per_rad, p.torso_kv_nm_s_per_rad
            self.law_scale = (1.0, 1.0)
        self._build_stance_gains(info, p.gains_base)
        self.gains_transfer = {}  # TRANSFER, by leading side: its knee's gains scaled (built once)
        for lead, (kp, kv) in self.gains.items():
            kp, kv = kp.copy(), kv.copy()
            for a in (kp, kv):
                a[self.i_knee[lead]] *= p.lead_knee_gain_scale
                a.setflags(write=False)
            self.gains_transfer[lead] = (kp, kv)
        self.t_pendulum_s = math.sqrt(leg_m / GRAVITY)
        self.heel_rise_rad = math.radians(p.heel_rise_ankle_deg)
        self.heel_rise_ramp_rad = math.radians(max(p.heel_rise_ramp_deg, 1e-6))
        self._reset()

    def _stance_gain_rows(self, st: str, sw: str):
        """Stance hip = the trunk PD gains; swing leg and stance ankle per N m."""
        p = self.params
        absolute = ((self.i_hip[st], (self.torso_kp, self.torso_kv)),)
        per_nm = ((self.i_hip[sw], p.swing_hip_gains_per_nm), (self.i_knee[sw], p.swing_knee_gains_per_nm),
                  (self.i_ankle[sw], p.swing_ankle_gains_per_nm), (self.i_ankle[st], p.stance_ankle_gains_per_nm))
        return absolute, per_nm

    # --- bookkeeping --------------------------------------------------------------------------------
    def _reset(self) -> None:
        super()._reset()
        self.gait = self.params.walk_gait
        self._prev_pitch = None
        self._prev_t = None
        self.double_target = None
        self._ramp_t = None  # t_step of the step whose swing ramp starts at _ramp_theta (rad, world)
        self._ramp_theta = 0.0
        self.trail_theta = 0.0  # TRANSFER: the trailing thigh's world angle at the strike (held)
        self.speed_cmd_m_s = self.params.speeds_m_s[self.params.speed_default]
        self.speed_u_m_s = 0.0  # the speed regulator's state
        self._strike_com = None  # (t, COM x) at the last strike
        self.step_speeds: list[float] = []  # COM speed over each step (m/s), strike to strike

    # --- control ------------------------------------------------------------------------------------
    def step(self, s) -> Command:
        t = s.t
        p = self.params
        pitch = trunk_pitch(s)
        if self._prev_pitch is None or t <= self._prev_t:
            pitch_rate = 0.0
        else:
            pitch_rate = (pitch - self._prev_pitch) / (t - self._prev_t)
        self._prev_pitch, self._prev_t = pitch, t
        ax = ankle_x(s)
        com_x, v = float(s.com[0]), float(s.com_vel[0])
        q, qd = s.q, s.qd
        tgt = self.target
        tgt[:] = self.q_upper

        if self.phase == "launch":
            return self._launch(s, ax, com_x, v, pitch, pitch_rate)
        if self.phase == "double":
            return self._double(s, ax, com_x, v, pitch, pitch_rate)
        if self.phase == "transfer" and self._transfer_done(s, ax, com_x):
            self._start_step(s)
        if self.phase == "transfer":
            return self._transfer(s, ax, pitch, pitch_rate)

        st, sw = self.stance, OTHER[self.stance]
        g = self.gait
        # --- transitions ---
        if self.phase == "lift":
            if p.lift_time_pendulum > 0:
                done = t - self.t_phase >= p.lift_time_pendulum * self.t_pendulum_s
            else:
                done = t - self.t_phase >= p.t_lift_min_s and ax[sw] - ax[st] > g.lift_pass_m
            if done or t - self.t_phase >= g.t_lift_max_s:
                self.phase, self.t_phase = "strike", t
        elif self.phase == "strike":
            dt_step = t - self.t_step
            if s.foot_contact[sw] and dt_step >= p.t_step_min_s and ax[sw] > ax[st]:
                self._on_strike(s, ax, v)
                if self.phase == "double":
                    return self._double(s, ax, com_x, v, pitch, pitch_rate)
                if self.phase == "transfer":
                    return self._transfer(s, ax, pitch, pitch_rate)
                st, sw = self.stance, OTHER[self.stance]
                g = self.gait

        # --- swing leg ---
        d = com_x - ax[st]
        th0, cd, cv = g.lift if self.phase == "lift" else g.strike
        theta = th0 + cd * self.law_scale[0] * d + cv * self.law_scale[1] * v
        walking = self.gait is p.walk_gait  # braking steps after "stop" are not regulated
        u = self.speed_u_m_s if walking else 0.0
        theta -= p.speed_theta_rad_per_m_s * u
        theta = max(-p.swing_max_rad, min(p.swing_max_rad, theta))
        p_pelvis = pitch - q[self.i_waist]
        ih, ik = self.i_hip[sw], self.i_knee[sw]
        if p.swing_ramp_pendulum > 0:  # from the lift-off angle to the law along a smoothstep in time
            if self._ramp_t != self.t_step:
                self._ramp_t, self._ramp_theta = self.t_step, float(q[ih]) - p_pelvis
            r = min(1.0, (t - self.t_step) / (p.swing_ramp_pendulum * self.t_pendulum_s))
            theta = self._ramp_theta + (theta - self._ramp_theta) * r * r * (3.0 - 2.0 * r)
        if p.land_height_m > 0 and self.phase == "strike":
            a_sw = float(q[ih]) - p_pelvis
            h, hd = self._swing_height(q, qd, sw, st, p_pelvis, pitch_rate - float(qd[self.i_waist]))
            if h < p.land_height_m and hd < -p.land_speed_m_s:
                theta = max(theta, a_sw)
        tgt[ih] = theta + p_pelvis
        lift = self.phase == "lift"
        tgt[ik] = math.radians(g.lift_knee_deg if lift else g.strike_knee_deg)
        # swing ankle: sole level with the ground plus a toe-up angle
        self._level_swing_foot(q, sw, p_pelvis, p.lift_swing_ankle_deg if lift else p.strike_swing_ankle_deg)
        # --- stance leg ---
        kp, kv = self.gains[st]
        tgt[self.i_knee[st]] = math.radians(g.stance_knee_deg)
        ja = self.i_ankle[st]
        tgt[ja] = math.radians(g.stance_ankle_deg)
        if not lift and p.strike_pushoff_cop_frac > 0:  # heel rise: the COP moves toward the toes
            frac = max(0.0, min(1.0, p.strike_pushoff_cop_frac + p.speed_pushoff_per_m_s * u))
            tau = cop_ankle_torque_nm(frac * self.cop_hi, self.weight_n, 1.0)
            tgt[ja] = torque_target(q[ja], qd[ja], tau, kp[ja], kv[ja])
        elif not lift and g.pushoff_nm > 0:
            tau = kp[ja] * (tgt[ja] - q[ja]) - kv[ja] * qd[ja] - g.pushoff_nm
            tgt[ja] = torque_target(q[ja], qd[ja], tau, kp[ja], kv[ja])
        if not lift and p.heel_rise_ramp_deg > 0 and q[ja] > self.heel_rise_rad:
            tau_rise = (-self.weight_n * self.cop_hi * (q[ja] - self.heel_rise_rad) / self.heel_rise_ramp_rad
                        - kv[ja] * qd[ja])
            tau = kp[ja] * (tgt[ja] - q[ja]) - kv[ja] * qd[ja]
            if tau_rise < tau:
                tgt[ja] = torque_target(q[ja], qd[ja], tau_rise, kp[ja], kv[ja])
        # trunk: stance hip torque = tau_torso - tau_swing
        lean = math.radians(g.lean_deg + p.speed_lean_deg_per_m_s * u)
        tau_torso = self.torso_kp * (lean - pitch) - self.torso_kv * pitch_rate
        tau_sw = self._servo_torque(ih, q, qd, kp, kv)
        js = self.i_hip[st]
        tau_st = tau_torso - tau_sw
        tgt[js] = torque_target(q[js], qd[js], tau_st, kp[js], kv[js])
        self._swing_arms(q, p_pelvis, p.arm_swing_rad_per_rad)  # arms swing opposite to the legs
        return self._clipped(kp, kv)

    def on_activate(self, s) -> None:
        """As ``_GaitController``; a speed name among the goal's arguments (``walk fast``, ``walk 20 slow``)
        sets the commanded speed."""
        super().on_activate(s)
        g = self.goal
        for a in (g.args if g is not None else ()):
            if a.lower() in self.params.speeds_m_s:
                self.speed_cmd_m_s = self.params.speeds_m_s[a.lower()]

    def on_command(self, word: str, args: tuple[str, ...] = ()) -> None:
        """``stop``; ``speed NAME`` (a name of ``speeds_m_s``) changes the commanded speed; an unknown name
        changes nothing (``control.commands`` checks the names where it knows the gait verbs)."""
        if word == "speed":
            if len(args) == 1 and args[0].lower() in self.params.speeds_m_s:
                self.speed_cmd_m_s = self.params.speeds_m_s[args[0].lower()]
            return
        super().on_command(word, args)

    def _regulate_speed(self, s) -> None:
        """At a strike: the last step's COM speed against the command moves the swing targets' shift."""
        p = self.params
        cx = float(s.com[0])
        if self._strike_com is not None and s.t > self._strike_com[0]:
            v_step = (cx - self._strike_com[1]) / (s.t - self._strike_com[0])
            self.step_speeds.append(v_step)
            if p.speed_gain > 0:
                u = self.speed_u_m_s + p.speed_gain * (self.speed_cmd_m_s - v_step)
                self.speed_u_m_s = max(-p.speed_u_max_m_s, min(p.speed_u_max_m_s, u))
        self._strike_com = (s.t, cx)

    def _on_strike(self, s, ax, v) -> None:
        self._count_strike(s, ax[OTHER[self.stance]])
        self._check_step_goal()
        self._regulate_speed(s)
        p = self.params
        if self.stop_requested:
            if abs(v) < p.stop_speed_m_s or self.braking_steps >= p.stop_max_steps:
                self.phase, self.t_phase = "double", s.t
                self.double_target = s.q.copy()
                p_pelvis = trunk_pitch(s) - s.q[self.i_waist]
                self.double_thigh = {sd: float(s.q[self.i_hip[sd]]) - p_pelvis for sd in (LEFT, RIGHT)}
                return
            self.braking_steps += 1
            self.gait = p.brake_gait
        if p.transfer_max_s > 0:  # double support: the landed foot leads, the other one pushes off
            p_pelvis = trunk_pitch(s) - s.q[self.i_waist]
            self.trail_theta = float(s.q[self.i_hip[self.stance]]) - p_pelvis
            self.stance = OTHER[self.stance]
            self.phase, self.t_phase = "transfer", s.t
            return
        self.stance = OTHER[self.stance]
        self.phase, self.t_phase, self.t_step = "lift", s.t, s.t

    def _start_step(self, s) -> None:
        """TRANSFER is over: the trailing leg lifts (the leading one already stands)."""
        self.phase, self.t_phase, self.t_step = "lift", s.t, s.t

    def _lead_share(self, ax, com_x: float) -> float:
        """The leading foot's lever-rule share of the weight (COM between the ankles: 0 at the rear, 1 at
        the leading one)."""
        lead, trail = ax[self.stance], ax[OTHER[self.stance]]
        return max(0.0, min(1.0, (com_x - trail) / max(lead - trail, 1e-3)))

    def _transfer_done(self, s, ax, com_x: float) -> bool:
        """TRANSFER ends once the leading foot carries ``transfer_load_frac`` of the weight (lever rule)
        after ``transfer_min_s``, or after ``transfer_max_s``."""
        p = self.params
        dt = s.t - self.t_phase
        if dt >= p.transfer_max_s:
            return True
        return dt >= p.transfer_min_s and self._lead_share(ax, com_x) >= p.transfer_load_frac

    def _transfer(self, s, ax, pitch: float, pitch_rate: float) -> Command:
        """Double support: the leading leg takes the weight on a yielding knee (its stance keyframes plus
        ``transfer_lead_knee_deg``, gains scaled by ``lead_knee_gain_scale``) and holds the trunk through its
        hip; the trailing leg pushes off (COP toward its toes) and bends its knee, its thigh held at the
        world angle it had at the strike."""
        p, g = self.params, self.gait
        q, qd, tgt = s.q, s.qd, self.target
        ld, tr = self.stance, OTHER[self.stance]
        kp, kv = self.gains_transfer[ld]
        p_pelvis = pitch - q[self.i_waist]
        tgt[self.i_knee[ld]] = math.radians(g.stance_knee_deg + p.transfer_lead_knee_deg)
        tgt[self.i_ankle[ld]] = math.radians(g.stance_ankle_deg)
        it = self.i_hip[tr]
        tgt[it] = self.trail_theta + p_pelvis
        tgt[self.i_knee[tr]] = math.radians(p.transfer_trail_knee_deg)
        ja = self.i_ankle[tr]
        u = self.speed_u_m_s if self.gait is p.walk_gait else 0.0
        share_min = max(0.0, min(1.0, p.transfer_pushoff_share_min + p.speed_share_per_m_s * u))
        share = max(share_min, 1.0 - self._lead_share(ax, float(s.com[0])))
        frac = max(0.0, min(1.0, p.transfer_pushoff_cop_frac + p.speed_pushoff_per_m_s * u))
        tau = cop_ankle_torque_nm(frac * self.cop_hi, self.weight_n, share)
        tgt[ja] = torque_target(q[ja], qd[ja], tau, kp[ja], kv[ja])
        lean = math.radians(g.lean_deg + p.speed_lean_deg_per_m_s * u)
        tau_torso = self.torso_kp * (lean - pitch) - self.torso_kv * pitch_rate
        tau_tr = self._servo_torque(it, q, qd, kp, kv)
        jl = self.i_hip[ld]
        tgt[jl] = torque_target(q[jl], qd[jl], tau_torso - tau_tr, kp[jl], kv[jl])
        self._swing_arms(q, p_pelvis, p.arm_swing_rad_per_rad)
        return self._clipped(kp, kv)

    def _swing_height(self, q, qd, sw: str, st: str, p_pelvis: float, p_pelvis_rate: float) -> tuple[float, float]:
        """Height of the swing ankle above the stance ankle (m) and its rate (m/s), from the legs' joint
        angles and rates and the pelvis pitch (both hips at one point in the plane)."""
        lt, ls = self.leg_m
        z = {}
        zd = {}
        for side in (sw, st):
            a = float(q[self.i_hip[side]]) - p_pelvis
            ad = float(qd[self.i_hip[side]]) - p_pelvis_rate
            sh = a - float(q[self.i_knee[side]])
            shd = ad - float(qd[self.i_knee[side]])
            z[side] = -(lt * math.cos(a) + ls * math.cos(sh))
            zd[side] = lt * math.sin(a) * ad + ls * math.sin(sh) * shd
        return z[sw] - z[st], zd[sw] - zd[st]

    def _sole_pitch(self, q, side: str, p_pelvis: float) -> float:
        """Pitch of a foot's sole from level (rad, + toes up), from the leg's joint angles."""
        shank = q[self.i_hip[side]] - p_pelvis - q[self.i_knee[side]]
        return shank + q[self.i_ankle[side]]

    def _launch(self, s, ax, com_x, v, pitch, pitch_rate) -> Command:
        tgt = self.target
        mid = 0.5 * (ax[LEFT] + ax[RIGHT])
        stand = self.q_stand
        for side in (LEFT, RIGHT):
            for i in (self.i_hip[side], self.i_knee[side]):
                tgt[i] = stand[i]
        kp, kv = self.gains_double
        self._launch_ankles(s, kp, kv)
        return self._launch_finish(s, v, com_x - mid, kp, kv)

    def _double(self, s, ax, com_x, v, pitch, pitch_rate) -> Command:
        tgt = self.target
        q, qd = s.q, s.qd
        kp, kv = self.gains_double
        p = self.params
        for side in (LEFT, RIGHT):
            tgt[self.i_knee[side]] = self.double_target[self.i_knee[side]]
        # legs rigid: each thigh keeps its world angle from the final strike, the pelvis (and with it the
        # trunk) is brought upright; both hips realise this directly through their stiff servos
        p_pelvis = pitch - q[self.i_waist]
        p_goal = math.radians(p.double_torso_deg) - tgt[self.i_waist]
        for side in (LEFT, RIGHT):
            j = self.i_hip[side]
            tgt[j] = self.double_thigh[side] + p_goal
        # ankles: share the total ankle torque that puts the COP at com + offset by the lever-rule loads
        mid = 0.5 * (ax[LEFT] + ax[RIGHT])
        span = max(abs(ax[LEFT] - ax[RIGHT]), 1e-3)
        front = LEFT if ax[LEFT] > ax[RIGHT] else RIGHT
        lam_front = max(0.0, min(1.0, (com_x - min(ax.values())) / span))
        offset = p.double_cop_kx_m_per_m * (com_x - mid) + p.double_cop_kv_s * v
        for side in (LEFT, RIGHT):
            ja = self.i_ankle[side]
            lam = lam_front if side == front else 1.0 - lam_front
            if not s.foot_contact[side]:  # an unloaded foot: keep its sole level, ready to land
                tgt[ja] = q[ja] - self._sole_pitch(q, side, p_pelvis)
                continue
            c = max(p.double_cop_frac * self.cop_lo, min(p.double_cop_frac * self.cop_hi, offset))
            tau = -lam * self.weight_n * c
            tgt[ja] = torque_target(q[ja], qd[ja], tau, kp[ja], kv[ja])
        return self._clipped(kp, kv)
