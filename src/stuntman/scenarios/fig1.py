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
REPUSH_AT_S = 19.5  # fig1-repush: the second push comes while the figure rises from its crouch ...
REPUSH_N = 300.0
REPUSH_DURATION_S = 50.0  # ... and there is time for a second get-up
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
