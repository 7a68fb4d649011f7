"""Protective falls of the 3D skeleton in 8 directions: ``fall`` against a passive relaxed body.

For each direction (deg from the heading, 90 = left) and seed, the ``falls`` scenario (a 500 N, 0.2 s
pelvis push) is run with ``fall`` in the pool and with only ``balance`` and ``default`` (passive). Printed
per run: the controller sequence, the body parts that touched the ground first, the head's downward speed
at impact and its peak deceleration, and whether the hands or arms landed before the head and trunk; then
the issue's two aims (hands/arms first in >= 90 % of forward and sideways falls; head impact speed >= 30 %
lower than passive).

    .venv/bin/python benchmarks/falls_report.py            # seeds 0 1 2
    .venv/bin/python benchmarks/falls_report.py 0 1 2 3 4  # other seeds
"""

from __future__ import annotations

import sys
import time

from stuntman.scenarios.falls import falls_report, summarize_report


def main(argv=()) -> None:
    seeds = tuple(int(a) for a in argv) or (0, 1, 2)
    t0 = time.perf_counter()
    rows = falls_report(seeds=seeds)
    print(f"{'dir':>4} {'seed':>4} {'mode':8} {'fall ok':7} {'first to touch':34} {'v_head':>6} "
          f"{'decel':>7} {'head':>4} {'arms 1st':>8}  sequence")
    for r in rows:
        first = ",".join(f"{g}@{t:.2f}" for g, t in list(r["first_group"].items())[:3])
        print(f"{r['direction_deg']:>4} {r['seed']:>4} {r['mode']:8} {str(r['fall_success']):7} {first:34} "
              f"{r['head_impact_speed']:6.2f} {r['head_peak_decel']:7.1f} {'yes' if r['head_touched'] else 'no':>4} "
              f"{'yes' if r['arms_first'] else 'no':>8}  {'>'.join(r['sequence'])}"
              + ("" if r["audit_clean"] else "  AUDIT NOT CLEAN"))
    s = summarize_report(rows)
    print()
    for mode in ("fall", "passive"):
        m = s[mode]
        print(f"{mode:8}: hands/arms first in {100 * m['arms_first_fwd_side']:.0f} % of forward and sideways falls; "
              f"head touched the ground in {100 * m['head_touched']:.0f} % of runs; mean head impact speed "
              f"{m['mean_head_impact_speed']:.2f} m/s, mean peak head deceleration "
              f"{m['mean_head_peak_decel']:.0f} m/s^2")
    print(f"head impact speed {100 * s['head_speed_reduction']:.0f} % lower with fall than passive "
          f"(aim >= 30 %); fall reached its post-condition in {100 * s['fall_success']:.0f} % of runs")
    print(f"({len(rows)} runs in {time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main(sys.argv[1:])
