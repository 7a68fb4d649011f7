"""Probe the 3D walk with given params: its nominal evaluation start (stand, walk the goal's 20 steps, stop,
hand over to balance) and the gait statistics a tuner looks at (a tuning aid, not a benchmark).

    PYTHONPATH=src python tools/probes/walk3d_probe.py [--seed N] [--set PATH=VALUE ...] [--force-max-n F]

``--set`` replaces one value of ``Walk3DParams`` by its path, as a tuning spec names it
(``stop_speed_m_s=0.4``, ``walk_gait.lift_knee_deg=65``, ``walk_gait.strike[1]=2.4``); the rest are the
controller's params (its params file or the defaults). Prints the label, the steps counted, the steady
speed, step length and step time (from the sensed foot strikes, after the first four), and the COM's
travel from hand-over (forward, left) in the heading frame at hand-over.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np

from stuntman.control.params import ParamsError
from stuntman.controllers import registry as creg
from stuntman.learn.episode import PerturbationBounds, PerturbedStart
from stuntman.tuning.spec import SpecError, get_path, set_path


def probe(params=None, seed: int = 0, force_max_n: float = 0.0) -> dict:
    """One nominal-start episode of ``walk`` on skeleton3d with ``params`` (a ``Walk3DParams``; None: its
    params file or defaults) and its gait statistics."""
    seen = {}
    start = PerturbedStart("walk", "skeleton3d", np.random.default_rng(seed),
                           PerturbationBounds(force_max_n, 0.3, 0.0), params=params)
    e = start.finish(on_tick=lambda ctrl, s: seen.setdefault("walk", ctrl))
    out = {"label": e.label, "reason": e.reason, "duration_s": round(e.t_end - e.t_handover, 2),
           "travel_m": [round(v, 3) for v in e.travel_m]}
    walk = seen.get("walk")
    if walk is not None:
        st, xs = walk.strike_times, walk.strike_x
        out["steps"] = walk.steps
        if len(st) > 6:
            i0 = 4
            out["speed_m_s"] = round((xs[-1] - xs[i0]) / (st[-1] - st[i0]), 3)
            out["step_len_m"] = round(float(np.mean(np.diff(xs[i0:]))), 3)
            out["step_time_s"] = round(float(np.mean(np.diff(st[i0:]))), 3)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--set", action="append", default=[], metavar="PATH=VALUE",
                    help="replace a Walk3DParams value (repeatable)")
    ap.add_argument("--force-max-n", type=float, default=0.0, help="push bound of the perturbation process (N)")
    a = ap.parse_args()
    p = creg.get_class("walk", "skeleton3d").default_params()
    for item in a.set:
        path, _, value = item.partition("=")
        try:
            get_path(p, path, "--set")  # names a real value (the error names the valid ones)
            p = set_path(p, path, json.loads(value))
        except (SpecError, ParamsError, ValueError) as e:
            print(f"error: {e}", file=sys.stderr)
            sys.exit(2)
    t0 = time.perf_counter()
    print(probe(p, a.seed, a.force_max_n))
    print(f"wall {time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    main()
