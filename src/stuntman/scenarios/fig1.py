"""``fig1`` and ``fig1-repush``: the paper's Fig. 1 with the 3D skeleton.

Standing, the figure is pushed backward (a logged push on the pelvis); its arms react protectively
(``fall``); it comes to rest supine (``default``); it rolls over to prone (``rollover``), pushes up on all
fours and rises to its feet (``prone-to-standing``) and balances again. ``fig1-repush`` pushes it again while
it rises (the paper's prone-to-standing -> fall transition) and expects a new recovery.
"""

from __future__ import annotations

from stuntman.scenarios.base import Scenario
from stuntman.sim.world import CharacterConfig

FIG1_POOL = ["balance", "fall", "rollover", "prone-to-standing", "default"]
FIG1_SEQUENCE = ["balance", "fall", "default", "rollover", "prone-to-standing", "balance"]
PUSH_N = 450.0  # backward, 0.2 s: well beyond the ankle strategy (about 90 N)
# fig1-repush: the second push comes while the figure rises from its crouch (prone-to-standing runs from about
# 10-10.6 s to about 26 s) ... Measured, seeds 0-9 | 10-19 exact expected sequence: 19.5 s: 8/10 | 9/10; 19.0 s:
# 9/10 | 10/10; 18.5 s: 2/10 (too early in the rise: the push does not topple it); 20.0 s: 9/10 | 9/10; 20.5 s
# and 21.5 s: 8/10. Seed 8 (its rollover ends earlier, 9.9 s) fails at every time tried: prone-to-standing fails
# about 0.3 s before fall's pre-conditions hold, so ``default`` appears between them. REPUSH_N 250 or 350 N: 8/10.
REPUSH_AT_S = 19.0
REPUSH_N = 300.0
REPUSH_DURATION_S = 50.0  # ... and there is time for a second get-up (60 s measured the same 19/20)
FIG1_DURATION_S = 30.0  # the get-up takes about 14 s; the figure then stands for several seconds


def fig1(push_n: float = PUSH_N) -> Scenario:
    push_n = float(push_n)
    return Scenario(
        name="fig1",
        description="paper Fig. 1: pushed backward, protective fall, roll over, get up, balance",
        characters=[CharacterConfig("skeleton3d", "c0")],
        duration_s=FIG1_DURATION_S,
        pools={"c0": list(FIG1_POOL)},
        script=[f"2.0 push {push_n:g} back 0.2"],
        expected_sequence={"c0": list(FIG1_SEQUENCE)},
    )


def fig1_repush() -> Scenario:
    sc = fig1()
    sc.name = "fig1-repush"
    sc.description = "Fig. 1 with a second push while rising: fall again, recover again"
    sc.duration_s = REPUSH_DURATION_S
    sc.script = sc.script + [f"{REPUSH_AT_S:g} push {REPUSH_N:g} back 0.2"]
    sc.expected_sequence = {"c0": FIG1_SEQUENCE[:-1] + ["fall", "default", "rollover", "prone-to-standing", "balance"]}
    return sc
