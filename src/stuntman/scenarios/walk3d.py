"""``walk-3d``: the 3D skeleton stands, walks forward on command and stops on command.

Sequence: ``balance`` holds the stance; at 1 s the command ``walk`` hands control to the SIMBICON-style
``walk`` (skeleton3d), which launches from standing and walks forward on flat ground; at about 20 s the
command ``stop`` makes it brake, close its feet side by side and settle the COM over them, and on
reaching ``balance``'s pre-conditions it hands back to ``balance``, which holds the stance to the end.
"""

from __future__ import annotations

from stuntman.scenarios.base import Scenario
from stuntman.sim.world import CharacterConfig

WALK_T_S = 1.0  # command "walk" (s)
STOP_T_S = 20.0  # command "stop" (s)
SETTLE_S = 7.0  # after the stop: braking steps, the closing step (~3 s) and ~3 s of standing (s)


def walk_3d() -> Scenario:
    return Scenario(
        name="walk-3d",
        description="skeleton3d walks forward on command (SIMBICON-style 3D gait) and stops standing",
        characters=[CharacterConfig(kind="skeleton3d", name="c0")],
        duration_s=STOP_T_S + SETTLE_S,
        pools={"c0": ["balance", "walk", "default"]},
        script=[f"{WALK_T_S} walk", f"{STOP_T_S} stop"],
        expected_sequence={"c0": ["balance", "walk", "balance"]},
    )
