"""Random search of protective-step fields over the lean-and-release set (issue 15 item 4), weight-bearing ankle.

    python tools/probes/lean_search.py --candidates 40 --seed 0 [--seeds 0 1 2] [--workers 1] > out.jsonl

Each candidate: uniform draws in ``RANGES`` (booleans: a coin), scored by benchmarks/lean_release.py's runs
(recovered = standing in balance at 5 s, clean audit) over ``SET`` x seeds; prints one JSON line per candidate
(its overrides, recovered per direction and angle, total). Candidate 0 is the shipped params. (One try,
2026-12-21, 6 candidates with two fields since removed: none came near the shipped params' 20 of 36.)
"""
from __future__ import annotations

import argparse
import json
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))

RANGES = {"swing_time_s": (0.15, 0.30), "step_gain_m_per_m": (1.0, 2.4), "restep_gain_m_per_m": (0.8, 2.0),
          "restep_margin_m": (0.03, 0.12), "restep_min_speed_m_s": (0.03, 0.3), "com_side_edge_m": (0.0, 0.06),
          "touchdown_near_m": (0.03, 0.15), "lift_m": (0.02, 0.08), "swing_knee_deg": (10.0, 50.0),
          "max_step_fwd_m": (0.4, 0.8), "cross_beyond_m": (0.03, 0.15), "stance_drop_m": (0.0, 0.08)}
BOOLS = ("catch_line_lateral",)
SET = {"forward": (8, 10, 12, 15, 18, 20), "backward": (10, 12, 15), "sideways": (4, 6, 8)}


def main() -> None:
    import lean_release as LR
    ap = argparse.ArgumentParser()
    ap.add_argument("--candidates", type=int, default=40)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--seeds", type=int, nargs="*", default=[0, 1, 2])
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--ankle-rom", default="weight-bearing")
    a = ap.parse_args()
    rng = np.random.default_rng(a.seed)
    with ProcessPoolExecutor(a.workers) as ex:
        for c in range(a.candidates):
            ov = {}
            if c:
                ov = {k: float(rng.uniform(*r)) for k, r in RANGES.items()}
                ov.update({k: bool(rng.random() < 0.5) for k in BOOLS})
            jobs = [(d, float(x), sd, a.ankle_rom, ov) for d, xs in SET.items() for x in xs for sd in a.seeds]
            out = list(ex.map(LR._job, jobs))
            res = {}
            for (d, x, sd, _, _), (ok, _) in zip(jobs, out):
                res.setdefault(d, {}).setdefault(str(int(x)), 0)
                res[d][str(int(x))] += int(ok)
            print(json.dumps({"candidate": c, "total": sum(int(ok) for ok, _ in out), "res": res, "overrides": ov}),
                  flush=True)


if __name__ == "__main__":
    main()
