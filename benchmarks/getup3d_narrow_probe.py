"""Benchmark of ``prone-to-standing``'s stance narrowing (a quality table): runs perturbed episodes (as
``evaluate``, the controller with its params file or defaults) and prints the phase sequence, the ankle distance
at each phase change and at the end, and the outcome; last line: the success count and the mean and maximum
final ankle distance (``stance_max_m`` is the post-condition's bound).

    .venv/bin/python benchmarks/getup3d_narrow_probe.py [n_trials] [seed] [extra_s]
``extra_s`` > 0 keeps running the settle law that long after success (is the final stance held?).
"""
from __future__ import annotations

import math
import sys

import numpy as np

from stuntman.controllers import registry as creg
from stuntman.learn.episode import PerturbationBounds, PerturbedStart


def ankle_dist(s) -> float:
    a, b = s.ankle_pos["l"], s.ankle_pos["r"]
    return math.hypot(a[0] - b[0], a[1] - b[1])


def run(rng, verbose=True, extra_s=0.0):
    ps = PerturbedStart("prone-to-standing", "skeleton3d", rng, PerturbationBounds())
    s = ps.s
    ctrl = creg.make("prone-to-standing", ps.ch.info)
    ctrl.on_activate(s)
    t0 = s.t
    last = None
    log = []
    label, reason = -1, "horizon"
    while True:
        el = s.t - t0
        ctrl.pre_tick(s, el)
        ph = getattr(ctrl, "phase", None) + ("/" + ctrl.nphase if getattr(ctrl, "nphase", "") else "")
        if ph != last:
            log.append(f"{ph}@{el:.2f}:{ankle_dist(s):.2f}")
            last = ph
        if not ctrl.expected_performance(s, el):
            label, reason = -1, ctrl.why_failed(s, el)
            break
        if ctrl.postconditions(s):
            label, reason = 1, "ok"
            break
        if el >= type(ctrl).eval_horizon_s:
            break
        ps._tick(ctrl)
        s = ps.suite.update()[0]
    d_end = ankle_dist(s)
    held = None
    if label > 0 and extra_s > 0:
        t1 = s.t
        while s.t - t1 < extra_s:
            ctrl.settle_law.step(s)
            ps._tick(ctrl.settle_law)
            s = ps.suite.update()[0]
        held = bool(s.standing)
    if verbose:
        print(label, f"{s.t - t0:.1f}s", f"dist={d_end:.3f}", reason, "held=" + str(held), " ".join(log), flush=True)
    return label, d_end, held


if __name__ == "__main__":
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 5
    seed = int(sys.argv[2]) if len(sys.argv) > 2 else 0
    extra = float(sys.argv[3]) if len(sys.argv) > 3 else 0.0
    res = [run(np.random.default_rng(ss), extra_s=extra) for ss in np.random.SeedSequence(seed).spawn(n)]
    ok = [d for l, d, _ in res if l > 0]
    print(f"success {len(ok)}/{n}; ankle distance mean {np.mean(ok) if ok else float('nan'):.3f} "
          f"max {max(ok) if ok else float('nan'):.3f}")
