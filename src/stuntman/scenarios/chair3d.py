"""``chair``: the 3D skeleton sits down on a chair and stands up again (paper 6.1.3, Fig. 7).

One skeleton3d stands balanced with a chair behind it (the seat's front edge 4.5 cm behind its heels).
On the command "sit" it lowers itself onto the seat and sits upright with its feet on the floor; on "rise"
it leans forward until its centre of mass is over its feet, stands up and hands over to ``balance``.
Expected sequence: balance -> sit -> rise -> balance, ending standing with a clean audit. The seed varies
the initial posture and shifts the command times by up to ``COMMAND_JITTER_S``.
"""

from __future__ import annotations

from stuntman.scenarios.base import Scenario
from stuntman.sim.world import CharacterConfig, PropConfig

CHAIR_X_M = -0.35  # the chair's centre: its seat's front edge 4.5 cm behind the standing heels
POOL = ["balance", "sit", "lean-forward", "rise", "default"]
SEQUENCE = ["balance", "sit", "rise", "balance"]
SIT_AT_S = 2.0
RISE_AT_S = 9.0
DURATION_S = 16.0
COMMAND_JITTER_S = 0.2


def chair() -> Scenario:
    return Scenario(
        name="chair",
        description="skeleton3d sits down on the chair behind it, then rises and balances (paper Fig. 7)",
        characters=[CharacterConfig("skeleton3d", "c0")],
        props=[PropConfig("chair", x=CHAIR_X_M)],
        duration_s=DURATION_S,
        pools={"c0": list(POOL)},
        script=[f"{SIT_AT_S:g} sit", f"{RISE_AT_S:g} rise"],
        command_jitter_s=COMMAND_JITTER_S,
        expected_sequence={"c0": list(SEQUENCE)},
    )
