"""``crowd``: N standing characters receiving random pushes, each recovering on its own supervisor.

The characters stand on a square grid ``SPACING_M`` apart. Each gets ``PUSHES_EACH`` pelvis pushes at random
times, magnitudes in ``PUSH_RANGE_N`` (0.2 s) and random directions: small enough for its ankle strategy,
so every character should end standing; a character that does fall is handled by its own ``default``.
The push schedule is a fixed function of N (the run's seed still varies postures and shifts the times).
"""

from __future__ import annotations

import math

import numpy as np

from stuntman.scenarios.base import Scenario
from stuntman.sim.world import CharacterConfig

SPACING_M = 2.0
PUSHES_EACH = 2
PUSH_RANGE_N = (30.0, 90.0)
DURATION_S = 10.0
KIND = "skeleton3d"
MAX_N = 400


def crowd(n: int = 4) -> Scenario:
    if not 1 <= int(n) <= MAX_N:
        raise ValueError(f"crowd size must be in 1..{MAX_N}, got {n}")
    n = int(n)
    side = math.ceil(math.sqrt(n))
    rng = np.random.default_rng(n)
    chars, script, pools = [], [], {}
    for i in range(n):
        name = f"c{i}"
        chars.append(CharacterConfig(KIND, name, x=SPACING_M * (i % side), y=SPACING_M * (i // side),
                                     yaw_deg=float(rng.uniform(-180, 180))))
        pools[name] = ["balance", "default"]
        for t in np.sort(rng.uniform(1.0, DURATION_S - 3.0, size=PUSHES_EACH)):
            mag = rng.uniform(*PUSH_RANGE_N)
            direction = rng.uniform(-180, 180)
            script.append(f"{t:.2f} {name}: push {mag:.0f} {direction:.0f} 0.2")
    return Scenario(name="crowd", description=f"{n} standing characters, random pushes, each its own supervisor",
                    characters=chars, duration_s=DURATION_S, pools=pools, script=script,
                    expected_sequence={c.name: ["balance"] for c in chars})
