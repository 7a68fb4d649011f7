"""Sampling speed (paper 4.2.2): episodes per second on one worker and on all cores, and the speed-up.

Samples the same dataset (same controller, size and seed) into fresh directories with 1 worker and with
``--workers`` workers (default: every core), in one run, and prints episodes/s, episodes/s per core and the
speed-up. The two datasets are identical (the per-episode SeedSequence makes the result independent of the
worker count); the script checks that too.

    .venv/bin/python benchmarks/bench_sampling.py [--controller balance] [--kind terminator2d] [--n 400]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from stuntman.learn.sampling import load, sample


def timed(controller: str, kind: str, n: int, workers: int, out: Path) -> float:
    t0 = time.perf_counter()
    sample(controller, kind, n, out, seed=0, workers=workers, chunk=max(10, n // (4 * workers)))
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--controller", default="balance")
    ap.add_argument("--kind", default="terminator2d")
    ap.add_argument("--n", type=int, default=400)
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 2)
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        t1 = timed(a.controller, a.kind, a.n, 1, Path(tmp) / "w1")
        tw = timed(a.controller, a.kind, a.n, a.workers, Path(tmp) / f"w{a.workers}")
        d1, dw = load(Path(tmp) / "w1"), load(Path(tmp) / f"w{a.workers}")
        same = bool(np.array_equal(d1.X, dw.X) and np.array_equal(d1.y, dw.y))
    print(f"{a.controller} ({a.kind}), {a.n} episodes, {os.cpu_count()} cores")
    print(f"  1 worker : {a.n / t1:7.1f} episodes/s")
    print(f"  {a.workers} workers: {a.n / tw:7.1f} episodes/s ({a.n / tw / a.workers:.1f} per core); "
          f"speed-up {t1 / tw:.2f}x; identical datasets: {same}")


if __name__ == "__main__":
    main()
