"""``stand-2d`` and ``stand-3d``: balance, a small push it absorbs, a large push that defeats it.

Sequence: ``balance`` holds the stance; a small push on the pelvis is absorbed by the ankle strategy; a
large backward push drives the capture point out of the support polygon, ``balance`` reports failure and
``default`` takes over and relaxes the falling body until it comes to rest on the ground.
"""

from __future__ import annotations

from stuntman.scenarios.base import Scenario
from stuntman.sim.world import CharacterConfig

SMALL_PUSH = {"skeleton3d": "2.0 push 80 forward 0.2", "terminator2d": "2.0 push 80 forward 0.2"}
LARGE_PUSH = {"skeleton3d": "6.0 push 400 back 0.2", "terminator2d": "6.0 push 400 back 0.2"}
DURATION_S = 10.0


def _stand(name: str, kind: str) -> Scenario:
    return Scenario(
        name=name,
        description=f"{kind} balances, absorbs a small push, then fails under a large one and relaxes",
        characters=[CharacterConfig(kind=kind, name="c0")],
        duration_s=DURATION_S,
        pools={"c0": ["balance", "default"]},
        script=[SMALL_PUSH[kind], LARGE_PUSH[kind]],
        expected_sequence={"c0": ["balance", "default"]},
    )


def stand_2d() -> Scenario:
    return _stand("stand-2d", "terminator2d")


def stand_3d() -> Scenario:
    return _stand("stand-3d", "skeleton3d")
