"""CMA-ES over the squat route's tuck/back keyframes of ``prone-to-standing`` with a stance-width penalty.

The first keyframes (``getup3d_squat_probe.py``) reach the crouch, but the knees-out tuck lets the feet slide
apart (ankles about 0.7 m apart at the end of the rise), a wide, un-human stance on which ``balance`` is
fragile. This run scores each candidate by episodes of the real controller: success (+100) minus a penalty
on the final ankle separation beyond ``WIDTH_OK_M``; otherwise the shaped progress (phase reached, COM margin
inside the feet) minus the same penalty on the current separation.

Usage::

    .venv/bin/python benchmarks/getup3d_squat_opt.py --gens 12 --pop 10 --seeds 2

Measured: no improvement in 9 generations (90 candidates x 2 seeds, about 3 min): the best candidates keep
the ankles about 0.71 m apart; every candidate that narrows the stance fails the route (so do hand changes of
the hip rotation or abduction of either keyframe). The keyframes in the controller are unchanged by it.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
import optimise_getup3d as O  # noqa: E402

from stuntman.controllers import getup3d as G  # noqa: E402

WIDTH_OK_M = 0.35
WIDTH_PENALTY = 100.0  # per m beyond WIDTH_OK_M
RANK = {"hands": 0, "push": 1, "tuck": 2, "back": 3, "crouch": 4, "rise": 5, "settle": 6}


def width(s, ctrl) -> float:
    fx, fy = ctrl._fwd(s)
    d = np.asarray(s.ankle_pos["l"]) - np.asarray(s.ankle_pos["r"])
    return abs(-fy * d[0] + fx * d[1])


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--gens", type=int, default=12)
    ap.add_argument("--pop", type=int, default=10)
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--sigma", type=float, default=8.0)
    args = ap.parse_args(argv)
    dicts = [G.SQUAT_TUCK_DEG, G.SQUAT_BACK_DEG]
    keys, x0 = O.flatten(dicts)
    seeds = list(range(400, 400 + args.seeds))
    G.ProneToStanding.retreat_on_failure = False  # score the route itself: stop at its first failed test

    def f(x):
        O.unflatten(keys, x, dicts)
        tot = 0.0
        for sd in seeds:
            last = {}

            def sc(s, c):
                last["w"] = width(s, c)
                m = s.support_margin if math.isfinite(s.support_margin) else -1.0
                return 20.0 * RANK.get(c.phase, 0) + 50.0 * max(-0.5, min(0.05, m))

            ok, best, _, _ = O.episode(G.ProneToStanding, sd, score_fn=sc)
            pen = WIDTH_PENALTY * max(0.0, last.get("w", 1.0) - WIDTH_OK_M)
            tot += (300.0 if ok else best) - pen
        return -tot / len(seeds)

    t = time.time()
    xb, fb = O.cma(f, x0, args.sigma, args.gens, args.pop, log=lambda m: print(m, flush=True))
    O.unflatten(keys, xb, dicts)
    print(f"best {fb:.2f} in {time.time() - t:.0f} s")
    for name, dct in zip(("SQUAT_TUCK_DEG", "SQUAT_BACK_DEG"), dicts):
        print(name, "=", json.dumps({k: round(v, 1) for k, v in dct.items()}))


if __name__ == "__main__":
    main()
