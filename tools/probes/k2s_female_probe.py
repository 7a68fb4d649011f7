"""Success of kneel-to-stand-lunge (or kneel-to-stand) over drawn bodies with params overrides (issue 14 probe).

usage: python tools/probes/k2s_female_probe.py CONTROLLER TRIALS SEED SEXES [FIELD=VALUE ...]
Draws bodies as ``evaluate --vary`` does (``learn.variation.BodyFloorDistribution`` with ``sexes``), runs the
nominal start under the perturbation process; FIELD=VALUE (JSON; a path as tuning specs name fields) replace
fields of the lunge's params for this process only (also inside the composite). Prints the failures and the rate.
"""

from __future__ import annotations

import json
import sys

import numpy as np

from stuntman.controllers.getup import kneeling as K
from stuntman.control import params as P
from stuntman.learn.episode import PerturbationBounds, run_stream_episode
from stuntman.learn.variation import BodyFloorDistribution


def main() -> None:
    a = sys.argv[1:]
    name, trials, seed, sexes = a[0], int(a[1]), int(a[2]), tuple(a[3].split(","))
    p = K.KneelToStandLunge.default_params()
    for kv in a[4:]:
        f, v = kv.split("=", 1)
        v = json.loads(v)
        p = P.set_path(p, f, float(v) if isinstance(v, int) else v)
    orig = K.KneelToStandLunge.__init__

    def init(self, info, params=None):
        orig(self, info, p)
    K.KneelToStandLunge.__init__ = init
    dist = BodyFloorDistribution(sexes=sexes)
    eps = [run_stream_episode(name, "terminator2d", ss, PerturbationBounds(), None, None, dist)
           for ss in np.random.SeedSequence(seed).spawn(trials)]
    ok = 0
    for i, e in enumerate(eps):
        ok += e.label > 0
        if e.label < 0:
            print(f"  {i:3d} FAIL h={e.height_m:.3f} m={e.mass_kg:5.1f} {e.sex} mu={e.friction:.2f} {e.reason[-60:]}")
    print(f"{ok}/{len(eps)}")


if __name__ == "__main__":
    main()
