"""``supine-to-standing`` on the 3D skeleton (paper 6.1.5-6.1.6, 3.1): the composite of ``rollover`` and
``prone-to-standing``, one controller to the supervisor.

Its roll ends in the prone posture ``prone-to-standing`` starts well from (``SupineToStandingParams``): hips
and knees a little bent, arms a little out, as a prone body lies once ``default`` has relaxed it.
``rollover`` alone (``fig1``) ended with straight legs until its params file gave it the same bent landing
(``params/rollover.json``); from the straight end, under the human torque-velocity limits
with the damped floor (``supine-rise --param torque_velocity=1 --param floor_contact=damped``, seeds 0-9),
``prone-to-standing``'s tuck collapsed onto the torso at ~7 s in 5 of 10 seeds; from the bent-leg end it
reaches its squat route in 10 of 10, as from its own nominal start (what still fails under the limits is
``prone-to-standing``'s stance on the feet at ~16 s, as it does from its nominal start).

A roll that stalls on the back reaches further (``_ReachingRoll``, the reach tuned by
``tools/probes/tune_supine_roll.py``, params file ``supine-to-standing.json``): the 1.74 m female body's roll
stalled in every seed tried (0-2, with and without the limits) and now turns face down (under the limits in
3.5-3.8 s); the default male body never stalls, so its runs are those of ``rollover``'s own keyframes.

Status (``stuntman evaluate supine-to-standing --trials 20``, pushes U[0, 40] N): 20/20.
"""

from __future__ import annotations

import dataclasses
import math

from stuntman.control.composite import CompositeController
from stuntman.characters.poses import mirror
from stuntman.control.controller import Command, Goal, StartSpec
from stuntman.control.params import FrozenMap, Params
from stuntman.control.params import resolve as resolve_params
from stuntman.controllers.getup.common import CHARACTERS, deg_vec
from stuntman.controllers.getup.prone_to_standing import ProneToStanding
from stuntman.controllers.getup.rollover import Rollover, supine_config


@dataclasses.dataclass(frozen=True)
class SupineToStandingParams(Params):
    """Tunables of ``supine-to-standing`` (its own; the children keep theirs, ``RolloverParams`` and
    ``ProneToStandingParams``, from their params files). Defaults: the values it was written and tested with.

    The roll's end, where ``prone-to-standing`` takes over: ``rollover``'s keyframes unchanged, its landing
    pose replaced by ``land_deg`` and its straightness test (``rollover``'s post-condition) widened to
    ``land_knee_max_deg`` / ``land_hip_flex_deg`` so that the bent legs count as lying extended. The reach
    of a stalled roll: ``prep_deg``, ``over_deg`` (tuned: ``tools/probes/tune_supine_roll.py``) and its trigger
    ``reach_*``."""

    # Prone, hips 25 and knees 40 deg flexed, shoulders 14 deg abducted, elbows 24 deg: the posture
    # prone-to-standing's nominal start is in when it activates (measured, seed 1: hips 27, knees 41,
    # shoulders 14, elbows 24), feet pointed (instep down) as in rollover's own landing pose.
    land_deg: FrozenMap = FrozenMap({"ankle_dorsiflexion": -40.0, "shoulder_abduction": 14.0, "elbow_flexion": 24.0,
                                     "hip_flexion": 25.0, "knee_flexion": 40.0})
    land_knee_max_deg: float = 50.0  # rollover's post: knees flexed less than this (its own test: 35)
    land_hip_flex_deg: tuple[float, float] = (-20.0, 40.0)  # ... and hips flexed within this (its own: -20 to 30)
    # The reach: when the roll stalls on the back in "prep" (the trunk's anterior axis rises again by
    # ``reach_rollback`` above the lowest trunk_fwd z reached, or sets no new low by ``reach_progress`` for
    # ``reach_stall_s``), its "prep" and "over" targets take the entries below (deg; joints not named keep
    # rollover's value; sided names, as in rollover's keyframes) for the rest of the activation: the top leg
    # crosses further and the chest bends toward the side it rolls onto. Bodies the keyframes already roll
    # never stall (measured: the default male body's trunk_fwd z falls 1.00 -> -0.83 in 1.6 s with one 0.2 s
    # pause of 0.01); a 1.74 m female body stalls at 0.74 and rolls back (seeds 0-2, with and without the
    # limits), and rollover then fails on its prep safeguard.
    prep_deg: FrozenMap = FrozenMap({})
    over_deg: FrozenMap = FrozenMap({})
    reach_rollback: float = 0.05  # trunk_fwd z above its lowest in prep by this: rolling back -> reach
    reach_progress: float = 0.02  # a new low must be this much lower ...
    reach_stall_s: float = 0.6  # ... and come within this (s), else the roll has stalled -> reach


def roll_params(p: SupineToStandingParams):
    """``rollover``'s params inside the composite: its own (params file or defaults) with the landing of ``p``."""
    return dataclasses.replace(Rollover.default_params(), roll_land_deg=p.land_deg,
                               straight_knee_max_deg=p.land_knee_max_deg, straight_hip_flex_deg=p.land_hip_flex_deg)


class _ReachingRoll(Rollover):
    """``rollover`` (the same name, conditions and phases) whose "prep" and "over" targets change to the reach
    of ``SupineToStandingParams`` (``prep_deg``, ``over_deg``) once the roll has stalled on the back (sensed
    from the trunk's anterior axis, see the params); until then it is ``rollover`` itself. Private: not a
    controller of the pool, only ``supine-to-standing``'s child."""

    def __init__(self, info, params, sp: SupineToStandingParams):
        super().__init__(info, params)
        self.sp = sp
        own = self.params
        self.q_prep0, self.q_over_l0, self.q_over_r0 = self.q_prep, self.q_over_l, self.q_over_r
        over = {**own.roll_over_deg, **sp.over_deg}
        self.q_prep_reach = deg_vec(info, {**own.roll_prep_deg, **sp.prep_deg})
        self.q_over_reach_l, self.q_over_reach_r = deg_vec(info, over), deg_vec(info, mirror(FrozenMap(over)))
        self.reaching = False
        self.fz_low, self.t_low = math.inf, 0.0

    def on_activate(self, s) -> None:
        self.reaching = False
        self.q_prep, self.q_over_l, self.q_over_r = self.q_prep0, self.q_over_l0, self.q_over_r0
        super().on_activate(s)
        self.fz_low, self.t_low = math.inf, s.t

    def _reach(self) -> None:
        self.reaching = True
        self.q_over = self.q_over_reach_l if self.q_over is self.q_over_l else self.q_over_reach_r
        self.q_prep, self.q_over_l, self.q_over_r = self.q_prep_reach, self.q_over_reach_l, self.q_over_reach_r

    def step(self, s) -> Command:
        if self.phase == "prep" and not self.reaching and (self.sp.prep_deg or self.sp.over_deg):
            fz, sp = float(s.trunk_fwd[2]), self.sp
            if fz < self.fz_low - sp.reach_progress or self.fz_low == math.inf:
                self.fz_low, self.t_low = fz, s.t
            elif fz > self.fz_low + sp.reach_rollback or s.t - self.t_low > sp.reach_stall_s:
                self._reach()
        return super().step(s)


class SupineToStanding(CompositeController):
    """``supine-to-standing``: from lying on the back to standing, one controller to the supervisor.

    Description
        A composite (paper 3.1) of ``rollover`` (supine -> prone, still) and ``prone-to-standing``
        (prone -> all fours -> squat -> stand). Its arbitration among the two is the supervisor's: when
        ``rollover`` succeeds, ``prone-to-standing``'s pre-conditions hold and it takes over; when that
        succeeds no child applies and the composite has succeeded. Child transitions are logged as
        ``supine-to-standing/<child>``. The roll lands in ``land_deg`` (hips and knees a little bent), the
        posture ``prone-to-standing`` starts from in its own nominal start; a roll that stalls on the back
        (sensed from the trunk's anterior axis) reaches further with the top leg and arm (``prep_deg``,
        ``over_deg``).

    Pre-conditions
        Those of ``rollover``: lying supine and still.

    Post-conditions
        ``prone-to-standing`` has succeeded: ``balance``'s pre-conditions hold, settled on the feet.

    Expected performance (failure test)
        A child fails and the other cannot continue (e.g. a roll stalled by a push, a failed rise).

    Parameters
        ``SupineToStandingParams`` (the roll's landing: ``land_deg``, ``land_knee_max_deg``,
        ``land_hip_flex_deg``; its reach: ``prep_deg``, ``over_deg``, ``reach_*``), and those of the children.

    Source
        Paper section 6.1.5-6.1.6 and Fig. 3 (default -> rollover -> prone-to-standing -> balance), 3.1.
    """

    name = "supine-to-standing"
    characters = CHARACTERS
    sustaining = False
    time_budget_s = math.inf  # the children's budgets and safeguards bound it
    eval_horizon_s = Rollover.eval_horizon_s + ProneToStanding.eval_horizon_s
    params_cls = SupineToStandingParams

    def __init__(self, info, params=None):
        prm = resolve_params(SupineToStanding, params)
        self.roll = _ReachingRoll(info, roll_params(prm), prm)
        super().__init__(info, "supine-to-standing", [self.roll, ProneToStanding(info)], weight=Rollover.weight)
        self.params = prm
        self.pre = self.roll.pre

    def preconditions(self, s, goal=None) -> int:
        return self.roll.preconditions(s, goal)

    @classmethod
    def nominal_start(cls, kind: str) -> StartSpec:
        return StartSpec(supine_config(kind), goal=Goal("supine-to-standing"))
