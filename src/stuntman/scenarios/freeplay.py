"""``play-2d`` and ``play-3d``: free play, for ``stuntman play``.

One character (the 2D terminator or the 3D skeleton) stands balanced with the character's full pool:
every registered controller that supports its kind (``walk``, ``dive``, ``kneel``, the get-ups, ...). A
ball lies off to the side for ``throw``. There is no scripted command or push: what happens is what you
type (``push 450 back``, ``walk``, ...). Standing untouched, ``balance`` holds for the whole session;
knocked down, the character falls protectively and gets back up (measured: a 450 N backward push, seeds
0 and 1, both characters end standing). There is no chair: one behind the character would catch a
backward fall, and the body did not get up (measured); ``sit`` has its own scenarios (``chair``,
``terminator``).
"""

from __future__ import annotations

from stuntman.scenarios.base import Scenario
from stuntman.sim.world import CharacterConfig, PropConfig

DURATION_S = 600.0  # a long session; ``play --duration`` or ``run --duration`` shortens it
BALL_X_M, BALL_Y_M = 4.0, 1.0  # the ball lies ahead and to the side, out of the way of a walk


def _play(name: str, kind: str) -> Scenario:
    return Scenario(
        name=name,
        description=f"Free play: {kind} stands with every controller in its pool and a ball to throw; "
                    "no scripted pushes, you type the commands.",
        characters=[CharacterConfig(kind=kind, name="c0")],
        props=[PropConfig("ball", x=BALL_X_M, y=BALL_Y_M)],
        duration_s=DURATION_S,
        pools={},  # every registered controller for the kind
        script=[],
        expected_sequence={"c0": ["balance"]},
    )


def play_2d() -> Scenario:
    return _play("play-2d", "terminator2d")


def play_3d() -> Scenario:
    return _play("play-3d", "skeleton3d")
