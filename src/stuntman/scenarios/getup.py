"""``supine-rise``: the 3D skeleton gets up from lying on its back (paper 6.1.4, Fig. 8).

One skeleton3d starts lying supine at rest. ``supine-to-standing`` (a composite of ``rollover`` and
``prone-to-standing``: it turns face down, pushes up on all fours, tucks the feet under the hips and rises)
takes it to standing and hands over to ``balance``. No command is needed: the pool is arbitrated from the
lying state. Expected sequence: supine-to-standing -> balance (the composite's children are logged as
``supine-to-standing/rollover`` and ``supine-to-standing/prone-to-standing`` events).
"""

from __future__ import annotations

from stuntman.controllers.getup.rollover import supine_config
from stuntman.scenarios.base import Scenario

POOL = ["balance", "supine-to-standing", "default"]
SEQUENCE = ["supine-to-standing", "balance"]
DURATION_S = 24.0


def supine_rise() -> Scenario:
    return Scenario(
        name="supine-rise",
        description="skeleton3d lying on its back rolls over, pushes up and rises to balance (paper Fig. 8)",
        characters=[supine_config("skeleton3d")],
        duration_s=DURATION_S,
        pools={"c0": list(POOL)},
        expected_sequence={"c0": list(SEQUENCE)},
    )
