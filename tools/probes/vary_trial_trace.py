"""Trace trial I of ``evaluate CONTROLLER --vary --seed SEED`` (the same body, floor and perturbation draws).

usage: python tools/probes/vary_trial_trace.py CONTROLLER KIND TRIALS SEED I [EVERY_S] [PARAMS_JSON]
Prints the body, then every EVERY_S seconds the phase, trunk_fwd z, pelvis height, COM speed and contacts.
"""

from __future__ import annotations

import json
import math
import sys

import numpy as np

from stuntman.learn.episode import PerturbationBounds, PerturbedStart
from stuntman.learn.variation import BodyFloorDistribution


def main() -> None:
    a = sys.argv[1:]
    name, kind, trials, seed, i = a[0], a[1], int(a[2]), int(a[3]), int(a[4])
    every = float(a[5]) if len(a) > 5 else 0.1
    params = json.loads(a[6]) if len(a) > 6 else None
    ss = np.random.SeedSequence(seed).spawn(trials)[i]
    bf = BodyFloorDistribution().sample_for(ss)
    print(bf, f"bmi={bf.bmi:.1f}")
    st = PerturbedStart(name, kind, np.random.default_rng(ss), PerturbationBounds(), params=params,
                        body=bf.character_kwargs(), floor_friction=bf.friction)
    last = [-1.0]

    def on_tick(ctrl, s):
        if s.t - last[0] < every - 1e-9:
            return
        last[0] = s.t
        ph = getattr(ctrl, "phase", "")
        touch = ",".join(n for n, j in s.character.body_index.items() if s.body_contact[j])
        print(f"t={s.t:6.2f} {ph:<8} fz={s.trunk_fwd[2]:+.2f} up=({s.trunk_up[0]:+.2f},{s.trunk_up[1]:+.2f},"
              f"{s.trunk_up[2]:+.2f}) pel={s.pelvis_height:5.2f} v={s.com_speed:5.2f} "
              f"or={s.orientation:<6} {touch}")

    ep = st.finish(on_tick)
    print(ep.label, ep.reason, f"t_end={ep.t_end:.2f}")


if __name__ == "__main__":
    main()
