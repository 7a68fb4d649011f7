"""Per-seed report of the 3D ``run`` (skeleton3d): running time before a fall, strides, flights, mean and
peak speed, the pelvis's largest yaw from the run's reference heading and its largest heading change since activation, and (``--stop``) the stop's outcome.

    python tools/probes/run3d_report.py --seeds 0 1 2 3 4 [--stop] [--end 13] [--params FILE.json]

Each episode: ``balance`` stands, ``walk`` at 1 s, ``speed fast`` at 2 s, ``run`` at ``--run-t`` (3 s),
``stop`` at ``--stop-t`` when ``--stop`` is given, until ``--end``. ``--params`` takes a JSON file with a
``params`` map (a search result) applied over ``run.json``.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np


def episode(seed: int, params=None, run_t: float = 3.0, stop_t: float | None = None, end_s: float = 13.0) -> dict:
    from stuntman.controllers.gait import run_skeleton as R
    from stuntman.scenarios.base import Scenario
    from stuntman.scenarios.runner import Session
    from stuntman.sim.world import CharacterConfig

    script = ["1.0 walk", "2.0 speed fast", f"{run_t} run"] + ([f"{stop_t} stop"] if stop_t else [])
    sc = Scenario(name="run3d-report", description="walk, run on command",
                  characters=[CharacterConfig(kind="skeleton3d", name="c0")], duration_s=end_s,
                  pools={"c0": ["balance", "walk", "run", "default"]}, script=script)
    orig = R.Run3D.__init__
    if params is not None:
        def init(self, info, p=None):
            orig(self, info, params if p is None else p)
        R.Run3D.__init__ = init
    try:
        ses = Session(sc, seed, None, (), None, False, None, None)
    finally:
        R.Run3D.__init__ = orig
    sup, s = ses.sups[0], ses.sensors.sensors[0]
    run = sup.by_name["run"]
    rows = []  # (t, com x, com y, pelvis yaw from the run's reference (deg), running (not walking), heading
    # change since activation (deg))
    h0 = None
    while ses.tick():
        if sup.active is run:
            h0 = s.heading if h0 is None else h0
            yaw = math.degrees(math.remainder(s.heading - run.heading_ref, 2 * math.pi))
            drift = math.degrees(math.remainder(s.heading - h0, 2 * math.pi))
            rows.append((s.t, float(s.com[0]), float(s.com[1]), yaw, 0.0 if run.walking else 1.0, drift))
    rec = ses.finish()
    seq = rec.sequence()
    if not rows:
        return {"seed": seed, "ran": False, "seq": seq}
    a = np.array(rows)
    runa = a[a[:, 4] > 0]
    failed = any(e["event"] == "failure" and e["controller"] == "run" for e in rec.events)
    t_run = float(runa[-1, 0] - runa[0, 0])
    d = math.hypot(runa[-1, 1] - runa[0, 1], runa[-1, 2] - runa[0, 2])
    # peak speed: the largest 0.5 s mean (one stride or two)
    n = max(1, int(round(0.5 / (a[1, 0] - a[0, 0])))) if len(a) > 1 else 1
    pk = 0.0
    for i in range(0, len(runa) - n, 5):
        pk = max(pk, math.hypot(runa[i + n, 1] - runa[i, 1], runa[i + n, 2] - runa[i, 2]) / (runa[i + n, 0] - runa[i, 0]))
    fl = list(run.flights)
    return {"seed": seed, "ran": True, "seq": seq, "failed": failed, "t_running_s": round(t_run, 2),
            "strides": run.strides, "flights_40ms": sum(f >= 0.04 for f in fl),
            "mean_flight_s": round(float(np.mean(fl)) if fl else 0.0, 3),
            "mean_speed_m_s": round(d / max(t_run, 1e-6), 2), "peak_speed_m_s": round(pk, 2),
            "max_abs_yaw_deg": round(float(np.max(np.abs(runa[:, 3]))), 1),
            "max_abs_heading_change_deg": round(float(np.max(np.abs(runa[:, 5]))), 1),
            "walked_after_stop": bool(run.walking), "standing_end": bool(s.standing), "end_active": seq[-1]}


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    ap.add_argument("--stop", action="store_true")
    ap.add_argument("--run-t", type=float, default=3.0)
    ap.add_argument("--stop-t", type=float, default=None)
    ap.add_argument("--end", type=float, default=None)
    ap.add_argument("--params", default=None)
    a = ap.parse_args()
    params = None
    if a.params:
        from stuntman.control.params import load_default
        from stuntman.controllers.gait.run_skeleton import Run3D
        params = load_default(Run3D).replace(**json.loads(Path(a.params).read_text())["params"])
    stop_t = (a.stop_t or a.run_t + 6.0) if a.stop else None
    end = a.end or ((stop_t + 8.0) if stop_t else a.run_t + 10.0)
    for sd in a.seeds:
        print(json.dumps(episode(sd, params, a.run_t, stop_t, end)), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
