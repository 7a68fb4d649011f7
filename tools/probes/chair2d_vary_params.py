"""``evaluate NAME --character terminator2d --vary`` trial by trial with params overrides (issue 14 probe).

usage: python tools/probes/chair2d_vary_params.py CONTROLLER SEED TRIALS '{"field": value}' [TRIAL ...]
Runs the same episodes as ``stuntman evaluate CONTROLLER --character terminator2d --vary --trials TRIALS
--seed SEED`` (the same body, floor and perturbation draws per trial), with the controller's params file
values overridden by the JSON object (empty: the params file as it is), and prints each trial's body, label,
reason and the largest reach / clearance the controller used.
"""

from __future__ import annotations

import json
import sys

import numpy as np

from stuntman.controllers import registry as creg
from stuntman.learn.episode import PerturbationBounds, PerturbedStart
from stuntman.learn.variation import BodyFloorDistribution


def main() -> None:
    a = sys.argv[1:]
    name, seed, trials = a[0], int(a[1]), int(a[2])
    over = json.loads(a[3]) if len(a) > 3 and a[3] else {}
    pick = [int(x) for x in a[4:]]
    cls = creg.get_class(name, "terminator2d")
    params = cls.default_params().replace(**over) if over else None
    dist = BodyFloorDistribution()
    ok = n = 0
    for i, ss in enumerate(np.random.SeedSequence(seed).spawn(trials)):
        if pick and i not in pick:
            continue
        bf = dist.sample_for(ss)
        body = bf.character_kwargs()
        st = PerturbedStart(name, "terminator2d", np.random.default_rng(ss), PerturbationBounds(), params=params,
                            body=body, floor_friction=bf.friction)
        seen = {"reach": 0.0, "clear": 0.0}

        def on_tick(ctrl, s):
            for k in seen:
                seen[k] = max(seen[k], getattr(ctrl, k, 0.0))

        ep = st.finish(on_tick)
        n += 1
        ok += ep.label > 0
        print(f"{i:3d} {'ok  ' if ep.label > 0 else 'FAIL'} h={body['height_m']:.3f} m={body['mass_kg']:5.1f} "
              f"{body['sex']:<6} mu={bf.friction:.2f} t={ep.t_end - ep.t_handover:5.2f}s reach={seen['reach']:.3f} "
              f"clear={seen['clear']:.3f} {'' if ep.label > 0 else ep.reason}", flush=True)
    print(f"{ok}/{n}")


if __name__ == "__main__":
    main()
