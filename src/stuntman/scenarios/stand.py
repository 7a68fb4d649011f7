"""``stand-2d`` and ``stand-3d``: balance, a small push it absorbs, a large push that defeats it.

Sequence: ``balance`` holds the stance; a small push on the pelvis is absorbed by the ankle strategy; a
large backward push drives the capture point out of the support polygon and ``balance`` reports failure.

``stand-2d``: ``default`` takes over and relaxes the falling body until it comes to rest on the ground
(balance -> default).

``stand-3d`` (the scenario new users try first) gets back up: ``fall`` breaks the fall with the arms,
``default`` lets the body come to rest, ``rollover`` turns it prone and ``prone-to-standing`` rises to
balance (balance -> fall -> default -> rollover -> prone-to-standing -> balance). Measured, seeds 0-9:
10/10 that exact sequence, ending standing; balance took over again between 26.1 and 32.0 s, so the
duration leaves 4 s of margin.
"""

from __future__ import annotations

from stuntman.scenarios.base import Scenario
from stuntman.sim.world import CharacterConfig

SMALL_PUSH = {"skeleton3d": "2.0 push 80 forward 0.2", "terminator2d": "2.0 push 80 forward 0.2"}
LARGE_PUSH = {"skeleton3d": "6.0 push 400 back 0.2", "terminator2d": "6.0 push 400 back 0.2"}
POOL = {"terminator2d": ["balance", "default"],
        "skeleton3d": ["balance", "fall", "rollover", "prone-to-standing", "default"]}
SEQUENCE = {"terminator2d": ["balance", "default"],
            "skeleton3d": ["balance", "fall", "default", "rollover", "prone-to-standing", "balance"]}
DURATION_S = {"terminator2d": 10.0, "skeleton3d": 36.0}
DESCRIPTION = {
    "terminator2d": "terminator2d balances, absorbs a small push, then falls under a large one and relaxes.",
    "skeleton3d": "skeleton3d balances, absorbs a small push, falls protectively under a large one and gets "
                  "back up.",
}


def _stand(name: str, kind: str) -> Scenario:
    return Scenario(
        name=name,
        description=DESCRIPTION[kind],
        characters=[CharacterConfig(kind=kind, name="c0")],
        duration_s=DURATION_S[kind],
        pools={"c0": list(POOL[kind])},
        script=[SMALL_PUSH[kind], LARGE_PUSH[kind]],
        expected_sequence={"c0": list(SEQUENCE[kind])},
    )


def stand_2d() -> Scenario:
    return _stand("stand-2d", "terminator2d")


def stand_3d() -> Scenario:
    return _stand("stand-3d", "skeleton3d")
