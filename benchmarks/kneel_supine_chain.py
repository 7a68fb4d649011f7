"""The chain kneel-from-back -> kneel-to-stand -> balance from the supine start, over seeds.

Usage: python benchmarks/kneel_supine_chain.py [--wrap-root-pitch] [N_SEEDS]
``--wrap-root-pitch`` applies the requested framework change in this process only (``Sensors.root_pitch``
wrapped to (-pi, pi] after every ``SensorSuite.update``), to show the chain with it; without it the raw,
unwrapped root hinge angle (about -360 deg after the backward roll) stalls ``kneel-to-stand-lunge``.
"""

from __future__ import annotations

import math
import sys

import stuntman
from stuntman.controllers.getup.kneel_from_back import KneelFromBack
from stuntman.scenarios.base import Scenario
from stuntman.sim import sensors
from stuntman.sim.world import CharacterConfig

POOL = ["balance", "kneel-from-back", "kneel-to-stand", "step-to-stand", "default"]


def wrap_root_pitch() -> None:
    orig = sensors.SensorSuite.update

    def update(self):
        out = orig(self)
        for s in out:
            if s.planar:
                s.root_pitch = math.remainder(s.root_pitch, 2 * math.pi)
        return out

    sensors.SensorSuite.update = update


def scenario(duration_s: float = 14.0) -> Scenario:
    cfg = CharacterConfig("terminator2d", "c0", pose=dict(KneelFromBack.default_params().supine_lying_deg),
                          placement="ground", pitch_deg=-90.0)
    return Scenario(name="kneel-from-back-chain", description="supine -> kneel -> stand -> balance",
                    characters=[cfg], duration_s=duration_s, pools={"c0": POOL}, script=[])


if __name__ == "__main__":
    args = sys.argv[1:]
    if "--wrap-root-pitch" in args:
        wrap_root_pitch()
        args.remove("--wrap-root-pitch")
    n = int(args[0]) if args else 10
    ok = 0
    for seed in range(n):
        r = stuntman.run(scenario(), seed=seed, write=False)
        c0 = r.summary["characters"]["c0"]
        good = r.sequence()[-1] == "balance" and c0["final"]["standing"] and c0["audit"]["clean"]
        ok += good
        print(seed, r.sequence(), "standing" if c0["final"]["standing"] else "not standing",
              "audit clean" if c0["audit"]["clean"] else "AUDIT", flush=True)
    print(f"chain reached balance in {ok}/{n}")
