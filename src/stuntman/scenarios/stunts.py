"""``stairs-dive``: the plunge-and-roll down a flight of stairs (paper 6.2.2, Fig. 10).

One skeleton3d stands balanced on the top landing of the stairs (0.85 m up, its toes a few centimetres from
the edge). On the command ``plunge-and-roll ANGLE`` it crouches, tips forward, launches forward and upward at
the takeoff angle the user gives, lands on its hands on the steps or the floor below, and rolls forward;
``default`` relaxes the body once it is at rest. Expected sequence: balance -> plunge-and-roll -> default.
The seed varies the initial posture and shifts the command time by up to ``COMMAND_JITTER_S``.
"""

from __future__ import annotations

from stuntman.scenarios.base import Scenario
from stuntman.sim.world import CharacterConfig, PropConfig

STAIRS_X_M = 0.25  # the landing's front edge (the stairs go down in +x from here)
LANDING_Z_M = 0.85  # the top landing's height (sim.world's stairs: 5 rises of 0.17 m)
POOL = ["balance", "plunge-and-roll", "fall", "default"]
SEQUENCE = ["balance", "plunge-and-roll", "default"]
TAKEOFF_DEG = 30.0
DIVE_AT_S = 1.0
DURATION_S = 8.0
COMMAND_JITTER_S = 0.2


def stairs_dive(angle: float = TAKEOFF_DEG) -> Scenario:
    angle = float(angle)
    return Scenario(
        name="stairs-dive",
        description=f"skeleton3d plunges down the stairs at a {angle:g} deg takeoff and rolls (paper Fig. 10)",
        characters=[CharacterConfig("skeleton3d", "c0", z=LANDING_Z_M)],
        props=[PropConfig("stairs", x=STAIRS_X_M)],
        duration_s=DURATION_S,
        pools={"c0": list(POOL)},
        script=[f"{DIVE_AT_S:g} plunge-and-roll {angle:g}"],
        command_jitter_s=COMMAND_JITTER_S,
        expected_sequence={"c0": list(SEQUENCE)},
    )
