"""Largest crowd (``stuntman run crowd --n N``) that still runs in real time on one core.

Each N is run for ``--duration`` simulated seconds (pushes included); the real-time factor is simulated time /
wall time of the supervised loop (record writing excluded). Doubles N while the factor is >= 1, then bisects.
"""

from __future__ import annotations

import argparse
import os

os.environ.setdefault("OMP_NUM_THREADS", "1")

import stuntman  # noqa: E402


def rtf(n: int, duration: float) -> float:
    r = stuntman.run("crowd", params={"n": n}, write=False, duration=duration)
    return r.summary["speed"]["real_time_factor"]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--duration", type=float, default=4.0)
    a = ap.parse_args()
    n, results = 1, {}
    while True:
        results[n] = rtf(n, a.duration)
        print(f"crowd n={n:4d}: {results[n]:6.2f}x real time")
        if results[n] < 1.0:
            break
        n *= 2
    lo, hi = n // 2, n
    while hi - lo > 1:
        mid = (lo + hi) // 2
        results[mid] = rtf(mid, a.duration)
        print(f"crowd n={mid:4d}: {results[mid]:6.2f}x real time")
        lo, hi = (mid, hi) if results[mid] >= 1.0 else (lo, mid)
    print(f"largest crowd in real time on one core: {lo} characters")


if __name__ == "__main__":
    main()
