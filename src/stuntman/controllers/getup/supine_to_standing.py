"""``supine-to-standing`` on the 3D skeleton (paper 6.1.5-6.1.6, 3.1): the composite of ``rollover`` and
``prone-to-standing``, one controller to the supervisor.

Its roll ends in the prone posture ``prone-to-standing`` starts well from (``SupineToStandingParams``): hips
and knees a little bent, arms a little out, as a prone body lies once ``default`` has relaxed it.
``rollover`` alone (``fig1``) ends with straight legs; from that end, under the human torque-velocity limits
with the damped floor (``supine-rise --param torque_velocity=1 --param floor_contact=damped``, seeds 0-9),
``prone-to-standing``'s tuck collapsed onto the torso at ~7 s in 5 of 10 seeds; from the bent-leg end it
reaches its squat route in 10 of 10, as from its own nominal start (what still fails under the limits is
``prone-to-standing``'s stance on the feet at ~16 s, as it does from its nominal start).

Status (``stuntman evaluate supine-to-standing --trials 20``, pushes U[0, 40] N): 20/20.
"""

from __future__ import annotations

import dataclasses
import math

from stuntman.control.composite import CompositeController
from stuntman.control.controller import Goal, StartSpec
from stuntman.control.params import FrozenMap, Params
from stuntman.control.params import resolve as resolve_params
from stuntman.controllers.getup.common import CHARACTERS
from stuntman.controllers.getup.prone_to_standing import ProneToStanding
from stuntman.controllers.getup.rollover import Rollover, supine_config


@dataclasses.dataclass(frozen=True)
class SupineToStandingParams(Params):
    """Tunables of ``supine-to-standing`` (its own; the children keep theirs, ``RolloverParams`` and
    ``ProneToStandingParams``, from their params files). Defaults: the values it was written and tested with.

    The roll's end, where ``prone-to-standing`` takes over: ``rollover``'s keyframes unchanged, its landing
    pose replaced by ``land_deg`` and its straightness test (``rollover``'s post-condition) widened to
    ``land_knee_max_deg`` / ``land_hip_flex_deg`` so that the bent legs count as lying extended."""

    # Prone, hips 25 and knees 40 deg flexed, shoulders 14 deg abducted, elbows 24 deg: the posture
    # prone-to-standing's nominal start is in when it activates (measured, seed 1: hips 27, knees 41,
    # shoulders 14, elbows 24), feet pointed (instep down) as in rollover's own landing pose.
    land_deg: FrozenMap = FrozenMap({"ankle_dorsiflexion": -40.0, "shoulder_abduction": 14.0, "elbow_flexion": 24.0,
                                     "hip_flexion": 25.0, "knee_flexion": 40.0})
    land_knee_max_deg: float = 50.0  # rollover's post: knees flexed less than this (its own test: 35)
    land_hip_flex_deg: tuple[float, float] = (-20.0, 40.0)  # ... and hips flexed within this (its own: -20 to 30)


def roll_params(p: SupineToStandingParams):
    """``rollover``'s params inside the composite: its own (params file or defaults) with the landing of ``p``."""
    return dataclasses.replace(Rollover.default_params(), roll_land_deg=p.land_deg,
                               straight_knee_max_deg=p.land_knee_max_deg, straight_hip_flex_deg=p.land_hip_flex_deg)


class SupineToStanding(CompositeController):
    """``supine-to-standing``: from lying on the back to standing, one controller to the supervisor.

    Description
        A composite (paper 3.1) of ``rollover`` (supine -> prone, still) and ``prone-to-standing``
        (prone -> all fours -> squat -> stand). Its arbitration among the two is the supervisor's: when
        ``rollover`` succeeds, ``prone-to-standing``'s pre-conditions hold and it takes over; when that
        succeeds no child applies and the composite has succeeded. Child transitions are logged as
        ``supine-to-standing/<child>``. The roll lands in ``land_deg`` (hips and knees a little bent), the
        posture ``prone-to-standing`` starts from in its own nominal start.

    Pre-conditions
        Those of ``rollover``: lying supine and still.

    Post-conditions
        ``prone-to-standing`` has succeeded: ``balance``'s pre-conditions hold, settled on the feet.

    Expected performance (failure test)
        A child fails and the other cannot continue (e.g. a roll stalled by a push, a failed rise).

    Parameters
        ``SupineToStandingParams`` (the roll's landing: ``land_deg``, ``land_knee_max_deg``,
        ``land_hip_flex_deg``), and those of the children.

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
        self.roll = Rollover(info, params=roll_params(prm))
        super().__init__(info, "supine-to-standing", [self.roll, ProneToStanding(info)], weight=Rollover.weight)
        self.params = prm
        self.pre = self.roll.pre

    def preconditions(self, s, goal=None) -> int:
        return self.roll.preconditions(s, goal)

    @classmethod
    def nominal_start(cls, kind: str) -> StartSpec:
        return StartSpec(supine_config(kind), goal=Goal("supine-to-standing"))
