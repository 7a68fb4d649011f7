"""Per-trial flight statistics of ``evaluate kip --vary`` (issue 14 probe): the body and floor drawn, the
roll back, the flight and the touchdown, and how the trial ended.

usage: python tools/probes/kip_vary_probe.py [TRIALS] [SEED] [--sex female|male]
"""

from __future__ import annotations

import math
import sys

import numpy as np

from stuntman.learn.episode import PerturbationBounds, PerturbedStart
from stuntman.learn.variation import BodyFloorDistribution


def trial(ss, dist, params=None):
    bf = dist.sample_for(ss)
    st = PerturbedStart("kip", "skeleton3d", np.random.default_rng(ss), PerturbationBounds(), params=params,
                        body=bf.character_kwargs(), floor_friction=bf.friction)
    rec = {"phases": [], "kick_t": math.nan}

    def on_tick(ctrl, s):
        if not rec["phases"] or rec["phases"][-1][0] != ctrl.phase:
            rec["phases"].append((ctrl.phase, round(s.t, 2)))
        rec["ctrl"] = ctrl

    ep = st.finish(on_tick)
    c = rec["ctrl"]
    return bf, ep, c, rec


def main() -> None:
    a = [x for x in sys.argv[1:] if not x.startswith("--")]
    trials = int(a[0]) if a else 40
    seed = int(a[1]) if len(a) > 1 else 0
    dist = BodyFloorDistribution()
    streams = np.random.SeedSequence(seed).spawn(trials)
    ok = 0
    for i, ss in enumerate(streams):
        bf, ep, c, rec = trial(ss, dist)
        ok += ep.label > 0
        ph = " ".join(f"{p}@{t:.2f}" for p, t in rec["phases"][1:])
        print(f"{i:3d} {'ok  ' if ep.label > 0 else 'FAIL'} {bf.sex[0]} h={bf.height_m:.2f} m={bf.mass_kg:5.1f} "
              f"mu={bf.friction:.2f} minphi={c.min_phi:6.1f} maxpel={c.max_pelvis:.2f} lphi={getattr(c, 'land_phi', math.nan):6.1f} "
              f"ldx={getattr(c, 'land_dx', math.nan):+.2f} end={c.phase} {'' if ep.label > 0 else ep.reason[:60]} | {ph}")
    print(f"{ok}/{trials}")


if __name__ == "__main__":
    main()
