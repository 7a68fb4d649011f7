"""``supine-to-standing`` on the 3D skeleton (paper 6.1.5-6.1.6, 3.1): the composite of ``rollover`` and
``prone-to-standing``, one controller to the supervisor.

Status (``stuntman evaluate supine-to-standing --trials 20``, pushes U[0, 40] N): 20/20.
"""

from __future__ import annotations

import math

from stuntman.control.composite import CompositeController
from stuntman.control.controller import Goal, StartSpec
from stuntman.controllers.getup.common import CHARACTERS
from stuntman.controllers.getup.prone_to_standing import ProneToStanding
from stuntman.controllers.getup.rollover import Rollover, supine_config


class SupineToStanding(CompositeController):
    """``supine-to-standing``: from lying on the back to standing, one controller to the supervisor.

    Description
        A composite (paper 3.1) of ``rollover`` (supine -> prone, extended and still) and
        ``prone-to-standing`` (prone -> all fours -> squat -> stand). Its arbitration among the two is the
        supervisor's: when ``rollover`` succeeds, ``prone-to-standing``'s pre-conditions hold and it takes
        over; when that succeeds no child applies and the composite has succeeded. Child transitions are
        logged as ``supine-to-standing/<child>``.

    Pre-conditions
        Those of ``rollover``: lying supine and still.

    Post-conditions
        ``prone-to-standing`` has succeeded: ``balance``'s pre-conditions hold, settled on the feet.

    Expected performance (failure test)
        A child fails and the other cannot continue (e.g. a roll stalled by a push, a failed rise).

    Parameters
        Those of the children.

    Source
        Paper section 6.1.5-6.1.6 and Fig. 3 (default -> rollover -> prone-to-standing -> balance), 3.1.
    """

    name = "supine-to-standing"
    characters = CHARACTERS
    sustaining = False
    time_budget_s = math.inf  # the children's budgets and safeguards bound it
    eval_horizon_s = Rollover.eval_horizon_s + ProneToStanding.eval_horizon_s

    def __init__(self, info):
        self.roll = Rollover(info)
        super().__init__(info, "supine-to-standing", [self.roll, ProneToStanding(info)], weight=Rollover.weight)
        self.pre = self.roll.pre

    def preconditions(self, s, goal=None) -> int:
        return self.roll.preconditions(s, goal)

    @classmethod
    def nominal_start(cls, kind: str) -> StartSpec:
        return StartSpec(supine_config(kind), goal=Goal("supine-to-standing"))
