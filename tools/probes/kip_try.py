"""Try ``kip`` params overrides over the drawn bodies of ``evaluate kip --vary`` (issue 14 probe).

usage: python tools/probes/kip_try.py TRIALS SEED [--sex S] [--hmin H] [--hmax H] [--default-body] [-v] [PATH=VALUE ...]
PATH as a tuning spec names a field (``tuck_deg.hip_flexion``, ``land_hands_off``). Prints the success per
sex and the mean touchdown pitch, COM-behind-the-ankles and peak pelvis height.
"""

from __future__ import annotations

import math
import sys

import numpy as np

from stuntman.control.params import set_path
from stuntman.controllers.stunts.kip import Kip
from stuntman.learn.episode import PerturbationBounds, PerturbedStart
from stuntman.learn.variation import BodyFloorDistribution


def parse(argv):
    pos, opts, over = [], {}, []
    it = iter(argv)
    for a in it:
        if a == "--sex":
            opts["sex"] = next(it)
        elif a == "--default-body":
            opts["default"] = True
        elif a == "--hmin":
            opts["hmin"] = float(next(it))
        elif a == "--hmax":
            opts["hmax"] = float(next(it))
        elif a == "-v":
            opts["v"] = True
        elif "=" in a:
            k, v = a.split("=", 1)
            over.append((k, v))
        else:
            pos.append(a)
    return pos, opts, over


def value(v: str):
    if v in ("true", "false"):
        return v == "true"
    return float(v)


def main() -> None:
    pos, opts, over = parse(sys.argv[1:])
    trials, seed = int(pos[0]), int(pos[1])
    p = Kip.default_params()
    for k, v in over:
        p = set_path(p, k, value(v))
    dist = BodyFloorDistribution()
    res = {}
    for i, ss in enumerate(np.random.SeedSequence(seed).spawn(trials)):
        bf = dist.sample_for(ss)
        if "sex" in opts and bf.sex != opts["sex"]:
            continue
        if not opts.get("hmin", 0.0) <= bf.height_m <= opts.get("hmax", 9.0):
            continue
        body = None if opts.get("default") else bf.character_kwargs()
        mu = None if opts.get("default") else bf.friction
        st = PerturbedStart("kip", "skeleton3d", np.random.default_rng(ss), PerturbationBounds(), params=p,
                            body=body, floor_friction=mu)
        box = {}
        ep = st.finish(lambda c, s: box.__setitem__("c", c))
        c = box["c"]
        sex = "default" if opts.get("default") else bf.sex
        r = res.setdefault(sex, [])
        r.append((ep.label > 0, c.land_phi if hasattr(c, "land_phi") else math.nan, c.land_dx if hasattr(c, "land_dx") else math.nan, c.max_pelvis))
        if opts.get("v"):
            print(f"{i:3d} {'ok  ' if ep.label > 0 else 'FAIL'} {bf.sex[0]} h={bf.height_m:.2f} m={bf.mass_kg:5.1f} "
                  f"mu={bf.friction:.2f} maxpel={c.max_pelvis:.2f} lphi={r[-1][1]:6.1f} ldx={r[-1][2]:+.2f} "
                  f"end={c.phase} {'' if ep.label > 0 else ep.reason[-40:]}")
    tot = 0
    for sex, r in res.items():
        a = np.array(r, dtype=float)
        tot += int(a[:, 0].sum())
        print(f"{sex:<8} {int(a[:, 0].sum())}/{len(a)}  lphi {np.nanmean(a[:, 1]):6.1f}  ldx {np.nanmean(a[:, 2]):+.3f}  "
              f"maxpel {np.nanmean(a[:, 3]):.3f}")
    print(f"total {tot}/{sum(len(r) for r in res.values())}  {' '.join(f'{k}={v}' for k, v in over)}")


if __name__ == "__main__":
    main()
