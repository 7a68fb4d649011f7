"""CMA-ES of the 3D ``run`` (skeleton3d): distance run at speed, with flight phases, before a fall.

    python tools/probes/run3d_cma.py --generations 30 --popsize 14 --sigma 0.2 --out /tmp/run3d-cma.json

Each episode: ``balance`` stands, ``walk`` at 1 s, ``speed fast`` at 2 s, ``run`` at ``RUN_T_S`` (the
walk's speed is then above the run's entry speed), until ``END_S`` (or ``STOP_T_S`` for ``stop``, when
``--stop`` is given). The objective (minimised, mean over ``--seeds``):

    f = -SURVIVAL_WEIGHT * (T / T_window) * (n_flight / n) - FLIGHT_BONUS * n_flight
        - SPEED_WEIGHT * min(V_GOAL, v_run)  [+ STOP terms]

where T is how long ``run`` was active before a fall (of the window from ``run`` to the end), n the strides,
n_flight those with at least ``FLIGHT_MIN_S`` of sensed flight (no foot contact) and v_run the mean speed over the
last half of the run window (m/s). (A first version scored the distance run: it found gaits that fell
forward fast.) ``--stop`` adds a stop at ``STOP_T_S`` and scores the hand-over to balance.
The best candidate's params go to ``--out`` as JSON (never over an existing file; ``.partial.json``
beside it after every generation); ``--write-params RESULT controllers/params/run.json MEASURED`` writes
the params file from it with its provenance.

What it found (2026-12-21, default body, shared 2-core machine, 8-40 generations of 12-14 per search,
seeds 0-1): the run never lasted the 6 s window on both seeds. Scored by distance, it found gaits that
fell forward fast; scored by survival time, a flightless shuffle at 0.7 m/s that lasts; scored by
survival x the fraction of strides with a flight (this version), a jog with 40-120 ms flights at
0.9-1.9 m/s (seed 0: 2.6 m/s at the end) that falls after 5-17 strides (``run.json``, seeds 0-2).
The falls start with the pelvis's yaw (the stance foot spins on its toe spheres under the hip
rotation's torque).
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np

RUN_T_S = 3.0
END_S = 9.0
STOP_T_S = 7.0
STOP_END_S = 15.0
FLIGHT_MIN_S = 0.04
FLIGHT_BONUS = 0.3
V_GOAL = 3.2
SURVIVAL_WEIGHT = 10.0
SPEED_WEIGHT = 1.0
FIELDS = {  # field: (lo, hi)
    "stance_knee_deg": (10.0, 45.0), "stance_ankle_deg": (-15.0, 15.0), "push_ahead_leg": (-0.05, 0.2),
    "push_knee_deg": (0.0, 20.0), "push_ankle_deg": (-45.0, -10.0), "fold_knee_deg": (60.0, 130.0),
    "fold_thigh_rad": (0.0, 0.9), "t_fold_s": (0.05, 0.3), "touchdown_knee_deg": (0.0, 30.0),
    "trail_thigh_rad": (-0.6, 0.2), "trail_knee_deg": (20.0, 100.0), "place_p0_leg": (-0.2, 0.2),
    "place_cd": (-0.5, 0.5), "place_cv0": (0.0, 1.2), "place_cv": (0.0, 1.0), "width_leg": (0.0, 0.2),
    "lat_cd": (0.0, 1.5), "lat_cv": (0.0, 1.0), "lean_deg": (-5.0, 15.0), "lean_deg_per_sqrt_gl": (0.0, 10.0),
    "speed_ramp_sqrt_gl": (0.02, 0.2), "torso_kp_bwl_per_rad": (0.5, 3.0), "t_stance_max_s": (0.1, 0.4),
    "yaw_kp_bwl_per_rad": (0.0, 1.0), "waist_yaw_per_rad": (-1.0, 2.0), "swing_rot_frac": (0.0, 1.5),
    "arm_swing_rad_per_rad": (0.0, 2.5), "roll_kp_bwl_per_rad": (0.5, 3.0), "t_step_min_s": (0.08, 0.25),
    "place_pitch_leg_per_rad": (0.0, 1.5), "heading_follow_frac": (0.0, 0.6), "yaw_push_frac": (0.0, 1.0),
    # the yaw laws (session 6): grip clamp, swing-rotation and waist gains, arm counter-swing, heading damping
    "yaw_grip_frac": (0.0, 3.0), "swing_rot_gain_frac": (0.2, 1.5), "arm_yaw_rad_per_rad_s": (-0.3, 0.3),
    "waist_yaw_kp_frac": (0.3, 2.0), "yaw_kv_bwl_s_per_rad": (0.0, 0.2),
}


def _scenario(stop: bool):
    from stuntman.scenarios.base import Scenario
    from stuntman.sim.world import CharacterConfig

    script = ["1.0 walk", "2.0 speed fast", f"{RUN_T_S} run"] + ([f"{STOP_T_S} stop"] if stop else [])
    return Scenario(name="run3d-cma", description="walk, run on command",
                    characters=[CharacterConfig(kind="skeleton3d", name="c0")],
                    duration_s=STOP_END_S if stop else END_S,
                    pools={"c0": ["balance", "walk", "run", "default"]}, script=script)


def episode(params, seed: int = 0, stop: bool = False) -> dict:
    """One run with ``params`` (a RunParams): what the run reached."""
    from stuntman.controllers.gait import run_skeleton as R
    from stuntman.scenarios.runner import Session

    orig = R.Run3D.__init__

    def init(self, info, p=None):
        orig(self, info, params if p is None else p)

    R.Run3D.__init__ = init
    try:
        ses = Session(_scenario(stop), seed, None, (), None, False, None, None)
    finally:
        R.Run3D.__init__ = orig
    sup = ses.sups[0]
    run = sup.by_name["run"]
    s = ses.sensors.sensors[0]
    t0 = x0 = t_end = x_end = None
    samples = []
    while ses.tick():
        if sup.active is run:
            if t0 is None:
                t0, x0 = s.t, float(s.com[0])
            samples.append((s.t, float(s.com[0])))
        elif t0 is not None and t_end is None:
            t_end, x_end = s.t, float(s.com[0])
    seq = ses.finish().sequence()
    if t0 is None:
        return {"ran": False, "seq": seq}
    if t_end is None:
        t_end, x_end = samples[-1]
    failed = any(e["event"] == "failure" and e["controller"] == "run" for e in ses.log.events)
    tm = t0 + 0.5 * (t_end - t0)
    late = [(t, x) for t, x in samples if t >= tm]
    v_late = (late[-1][1] - late[0][1]) / max(1e-6, late[-1][0] - late[0][0]) if len(late) > 2 else 0.0
    fl = [f for f in run.flights]
    return {"ran": True, "seq": seq, "failed": failed, "t_run": round(t0, 3), "t_end": round(t_end, 3),
            "distance_m": round(x_end - x0, 3), "v_late_m_s": round(v_late, 3), "strides": run.strides,
            "flight_strides": sum(f >= FLIGHT_MIN_S for f in fl),
            "mean_flight_s": round(float(np.mean(fl)) if fl else 0.0, 3),
            "standing_end": bool(s.standing)}


def score(r: dict, stop: bool) -> float:
    if not r["ran"]:
        return 50.0
    window = (STOP_T_S if stop else END_S) - RUN_T_S
    flying = r["flight_strides"] / max(1, r["strides"])  # a shuffle without flights is no run
    f = -SURVIVAL_WEIGHT * min(1.0, (r["t_end"] - r["t_run"]) / window) * flying - FLIGHT_BONUS * r["flight_strides"]
    f -= SPEED_WEIGHT * min(V_GOAL, r["v_late_m_s"])
    if stop:
        ok = r["seq"][-3:] == ["walk", "run", "balance"][-3:] and r["seq"][-1] == "balance" and r["standing_end"]
        f += 0.0 if ok else 10.0
    return f


def make_params(values: dict, base=None):
    from stuntman.controllers.gait.run_skeleton import RunParams

    return (base or RunParams()).replace(**values)


def _decode(x) -> dict:
    return {k: lo + float(np.clip(xi, 0.0, 1.0)) * (hi - lo) for (k, (lo, hi)), xi in zip(FIELDS.items(), x)}


def _encode(p) -> list[float]:
    return [float(np.clip((getattr(p, k) - lo) / (hi - lo), 0.0, 1.0)) for k, (lo, hi) in FIELDS.items()]


def write_params(result: Path, path: Path, measured: str) -> int:
    """The controller params file (``control.params`` format, with provenance) from a search result."""
    import datetime

    from stuntman.control.params import write_params_file
    from stuntman.tuning.search import git_commit

    import re

    res = json.loads(result.read_text())
    p = make_params(res["params"])
    m = re.search(r"--end ([0-9.]+)", res["command"])
    end_s = float(m.group(1)) if m else END_S
    prov = {"command": res["command"], "git_commit": git_commit(),
            "objective": {"minimise": "mean over the episodes of -10 (T / T_window) (n_flight / n) - 0.3 n_flight "
                                      "- min(3.2, v_late) (tools/probes/run3d_cma.py: score)",
                          "episode": f"skeleton3d: 1.0 walk, 2.0 speed fast, {RUN_T_S} run, end {end_s:g} s"},
            "distribution": {"character": "skeleton3d", "body": "default (1.74 m, 73 kg, male)",
                             "start": "standing, then the walk", "perturbations": "none"},
            "seeds": {"cma": res["cma_seed"], "episodes": res["seeds"]},
            "budget": {"generations": res["generations"], "popsize": res["popsize"], "sigma0": res["sigma0"],
                       "optimiser": "cma.CMAEvolutionStrategy", "wall_s": res["wall_s"],
                       "history": res.get("history", "")},
            "score": {"objective": res["score"], "episodes": res["episodes"], "measured": measured},
            "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")}
    write_params_file(path, "run", p, prov)
    print(f"wrote {path}")
    return 0


def main() -> int:
    global END_S
    import cma

    from stuntman.control.params import load_default
    from stuntman.controllers.gait.run_skeleton import Run3D

    ap = argparse.ArgumentParser()
    ap.add_argument("--generations", type=int, default=20)
    ap.add_argument("--popsize", type=int, default=12)
    ap.add_argument("--sigma", type=float, default=0.15)
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1])
    ap.add_argument("--cma-seed", type=int, default=1)
    ap.add_argument("--stop", action="store_true")
    ap.add_argument("--out", default=None)
    ap.add_argument("--start", default=None, help="start from the params of an earlier --out (or .partial) file")
    ap.add_argument("--set", nargs="*", default=[], metavar="FIELD=JSON",
                    help="fix fields of the base params (e.g. yaw_free_foot_servo=true), not searched")
    ap.add_argument("--end", type=float, default=END_S, help="episode end without --stop (s)")
    ap.add_argument("--write-params", nargs=3, metavar=("RESULT", "PARAMS_FILE", "MEASURED"), default=None,
                    help="write the params file from an earlier --out RESULT, with a line of what it measured")
    a = ap.parse_args()
    if a.write_params:
        return write_params(Path(a.write_params[0]), Path(a.write_params[1]), a.write_params[2])
    if a.out is None:
        raise SystemExit("error: give --out (where the search result goes) or --write-params")
    out = Path(a.out)
    if out.exists():
        raise SystemExit(f"error: {out} exists; choose another --out")
    base = load_default(Run3D)
    if a.start:
        base = base.replace(**json.loads(Path(a.start).read_text())["params"])
    if a.set:
        base = base.replace(**{k: json.loads(v) for k, v in (kv.split("=", 1) for kv in a.set)})
    END_S = a.end
    es = cma.CMAEvolutionStrategy(_encode(base), a.sigma, {"popsize": a.popsize, "seed": a.cma_seed,
                                                            "bounds": [0.0, 1.0], "verbose": -9})
    best = (math.inf, None, None)
    t0 = time.time()
    for g in range(a.generations):
        xs = es.ask()
        fs = []
        for x in xs:
            p = make_params(_decode(x), base)
            rs = [episode(p, sd, a.stop) for sd in a.seeds]
            f = float(np.mean([score(r, a.stop) for r in rs]))
            fs.append(f)
            if f < best[0]:
                best = (f, _decode(x), rs)
        es.tell(xs, fs)
        print(f"gen {g} best {best[0]:.2f} gen-min {min(fs):.2f} median {np.median(fs):.2f} "
              f"{time.time() - t0:.0f}s | {best[2]}", flush=True)
        out.with_suffix(".partial.json").write_text(json.dumps(
            {"score": best[0], "params": {**{k: json.loads(v) for k, v in (kv.split("=", 1) for kv in a.set)}, **best[1]},
             "episodes": best[2], "generation": g}, indent=1))
    out.write_text(json.dumps({"command": "python tools/probes/run3d_cma.py " + " ".join(
        f"--{k.replace('_', '-')} {v}" for k, v in vars(a).items() if k != "stop" and v is not None)
        + (" --stop" if a.stop else ""),
        "score": best[0], "params": {**{k: json.loads(v) for k, v in (kv.split("=", 1) for kv in a.set)}, **best[1]},
        "episodes": best[2], "generations": a.generations,
        "popsize": a.popsize, "sigma0": a.sigma, "seeds": a.seeds, "cma_seed": a.cma_seed,
        "wall_s": round(time.time() - t0)}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
