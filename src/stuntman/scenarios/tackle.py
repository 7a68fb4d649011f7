"""``tackle``: two 3D characters, each with its own supervisor; one tackles the other (paper Fig. 11).

The tackler stands 1.5 m to the side of the target (who faces across the tackler's path) and, on a scripted
command (the paper: "the timing of the tackle is scripted"), dives into it with ``tackle``: a low lunge with
the arms reaching for the chest, closing around what they strike. Nothing passes between the characters but
the simulation's contact forces. The target's ``balance`` fails on the impact; it falls protectively
(``fall``), comes to rest, and gets up (``rollover`` if supine, ``prone-to-standing``) back to ``balance``.
The tackler stays down (``default``): its own get-up would collide with the target lying beside it.
Each character's events are logged apart (``character`` field; ``summary.json`` per character).
"""

from __future__ import annotations

from stuntman.scenarios.base import Scenario
from stuntman.sim.world import CharacterConfig

DISTANCE_M = 1.5  # pelvis to pelvis at the start
TARGET_YAW_DEG = 90.0  # the target faces across the tackler's path: struck from its right side
TACKLE_AT_S = 1.0
TAKEOFF_DEG = 12.0
DURATION_S = 40.0
TACKLER_POOL = ["balance", "tackle", "fall", "default"]
TARGET_POOL = ["balance", "protective-step", "fall", "rollover", "prone-to-standing", "default"]
TACKLER_SEQUENCE = ["balance", "tackle", "default"]
# the target: balance, (default while the tackler is on it,) fall, default, rollover, prone-to-standing, balance
TARGET_ENDS_WITH = ["rollover", "prone-to-standing", "balance"]


def tackle() -> Scenario:
    return Scenario(
        name="tackle",
        description="two skeletons with their own supervisors: a diving tackle, a protective fall, a get-up",
        characters=[CharacterConfig("skeleton3d", "tackler"),
                    CharacterConfig("skeleton3d", "target", x=DISTANCE_M, yaw_deg=TARGET_YAW_DEG)],
        duration_s=DURATION_S,
        pools={"tackler": list(TACKLER_POOL), "target": list(TARGET_POOL)},
        script=[f"{TACKLE_AT_S:g} tackler: tackle {TAKEOFF_DEG:g}"],
        expected_sequence={"tackler": list(TACKLER_SEQUENCE),
                           "target": ["balance", "fall", "default"] + TARGET_ENDS_WITH},
    )
