"""CMA-ES (``cma``) over the 3D backward fall's roll-phase arms (the judo slap) and its back_* arm values,
against the forearm and hand loads of ``fig1``'s backward fall (the search behind the third provenance entry
of ``controllers/params/fall-3d.json``).

The forearm peak of fig1's backward fall (2.0-2.1 kN on 9 of seeds 0-9, 3.2 kN on seed 3, tolerance 2 kN,
``sim.loads.TOLERANCES["wrist_force"]``) comes in the roll, when the arms slap the floor beside the trunk as the
back lands, not from the hands' support at the sit. Each candidate runs fig1 up to ``--duration`` s (the push
at ~2 s, the fall, the roll) on ``--seeds``. Cost per run: 10 x (wrist kN - WRIST_FREE_KN)+ + 0.5 x wrist kN
+ 0.2 x (trunk BW - TRUNK_FREE_BW)+ + 5 if the head touched before ``fall`` ended + 10 if ``fall`` did not
reach its post-condition; the candidate's cost is the mean plus 5 x the worst run's (wrist - WRIST_FREE_KN)+.
Params reach ``fall`` by patching ``stuntman.control.params.load_default`` (as tools/probes/fall3d_timeline.py).

    python tools/probes/fall3d_back_cma.py OUT.json --generations 12 --popsize 8 --seeds 0,1,2,3,4,5
    python tools/probes/fall3d_back_cma.py --score OUT.json --seeds 0,1,2,3,4,5,6,7,8,9   # score a result
    python tools/probes/fall3d_back_cma.py OUT2.json --scenario fig1-repush --duration 20.5 --fields support \
        --seeds 1,2,3,5,8,9 --generations 10 --popsize 8 --sigma 0.15     # the second stage (both falls)
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time

import cma
import numpy as np

sys.path.insert(0, __file__.rsplit("/", 1)[0])
import fall3d_cma  # noqa: E402
from fall3d_timeline import _CURRENT, _load_default  # noqa: E402  (patches load_default)

import stuntman  # noqa: E402
from stuntman.control.params import FrozenMap  # noqa: E402
from stuntman.controllers.falling import fall_skeleton as fs  # noqa: E402

WRIST_FREE_KN = 1.6
TRUNK_FREE_BW = 12.0
ARMS = ("hand_l", "hand_r", "forearm_l", "forearm_r")
# (path, lo, hi): "map.key" of a FrozenMap field, "gains:table:joint:kp|kv" of a gain row, or a float field
FIELDS = (
    ("roll_deg.shoulder_flexion", -70.0, 60.0), ("roll_deg.shoulder_abduction", 0.0, 90.0),
    ("roll_deg.elbow_flexion", 0.0, 100.0),
    ("gains:roll_gains:shoulder_flexion:kp", 0.2, 1.5), ("gains:roll_gains:shoulder_flexion:kv", 0.03, 0.15),
    ("gains:roll_gains:shoulder_abduction:kp", 0.2, 1.5), ("gains:roll_gains:elbow_flexion:kp", 0.1, 1.0),
    ("gains:roll_gains:elbow_flexion:kv", 0.02, 0.12),
    ("back_elbow_brace_deg", 30.0, 100.0), ("back_arm_support_bw", 0.1, 1.2),
)
# --fields support: the arms of a backward fall up to the roll (the second stage, on fig1-repush, whose second
# fall starts from the rising crouch: the hands take the load as the buttocks come down)
SUPPORT_FIELDS = (
    ("back_reach_ahead_deg", 20.0, 70.0), ("back_elbow_brace_deg", 30.0, 100.0), ("back_arm_support_bw", 0.1, 1.2),
    ("back_elbow_yield_lag_deg", 5.0, 50.0), ("back_elbow_impact_deg", 80.0, 140.0),
    ("back_wrist_extension_deg", -60.0, 0.0),
)


def _get(p, path) -> float:
    return float(fall3d_cma._get(p, path))  # the same field paths as tools/probes/fall3d_cma.py


def _set(p, path, v):
    if path.startswith("gains:"):
        _, table, joint, which = path.split(":")
        rows = tuple(dataclasses.replace(r, **{"kp_per_nm" if which == "kp" else "kv_per_nm": float(v)})
                     if r.joint == joint else r for r in getattr(p, table))
        return dataclasses.replace(p, **{table: rows})
    if "." in path:
        f, k = path.split(".")
        d = dict(getattr(p, f))
        d[k] = float(v)
        return dataclasses.replace(p, **{f: FrozenMap(d)})
    return dataclasses.replace(p, **{path: float(v)})


def params_for(values: dict):
    p = _load_default(fs.Fall3D)
    for k, v in values.items():
        p = _set(p, k, v)
    return p


def run_one(seed: int, duration: float, scenario: str = "fig1") -> dict:
    r = stuntman.run(scenario, seed=seed, write=False, duration=duration)
    L = r.summary["characters"]["c0"]["audit"]["loads"]
    bw = L["contact_peak_bw"]
    w = L["body_weight_n"]
    ends = [e["t"] for e in r.events if e.get("controller") == "fall" and e["event"] in ("success", "failure")]
    falls = [e["event"] for e in r.events if e.get("controller") == "fall" and e["event"] in ("success", "failure")]
    ok = bool(falls) and all(f == "success" for f in falls)
    t_end = ends[0] if ends else duration
    head_early = any(h["t"] <= t_end for h in L["head_impacts"])
    return {"seed": seed, "ok": ok, "wrist_kn": max(bw[b] for b in ARMS) * w / 1000.0,
            "trunk_bw": max(bw["pelvis"], bw["torso"]), "head_early": head_early}


def cost(rows) -> float:
    c = [10 * max(0.0, r["wrist_kn"] - WRIST_FREE_KN) + 0.5 * r["wrist_kn"]
         + 0.2 * max(0.0, r["trunk_bw"] - TRUNK_FREE_BW) + 5 * r["head_early"] + 10 * (not r["ok"]) for r in rows]
    return float(np.mean(c)) + 5 * max(max(0.0, r["wrist_kn"] - WRIST_FREE_KN) for r in rows)


def evaluate(values: dict, seeds, duration, scenario="fig1") -> tuple[float, list]:
    _CURRENT["p"] = params_for(values)
    rows = [run_one(s, duration, scenario) for s in seeds]
    return cost(rows), rows


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", nargs="?")
    ap.add_argument("--score", help="a result file of this script: score its best values")
    ap.add_argument("--seeds", default="0,1,2,3,4,5")
    ap.add_argument("--duration", type=float, default=3.6)
    ap.add_argument("--generations", type=int, default=12)
    ap.add_argument("--popsize", type=int, default=8)
    ap.add_argument("--sigma", type=float, default=0.2)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--scenario", default="fig1", help="fig1, or fig1-repush (two backward falls; --duration 20.5)")
    ap.add_argument("--fields", choices=("roll", "support"), default="roll")
    a = ap.parse_args()
    fields = FIELDS if a.fields == "roll" else SUPPORT_FIELDS
    seeds = [int(s) for s in a.seeds.split(",")]
    base = _load_default(fs.Fall3D)
    if a.score:
        vals = json.load(open(a.score))["best"]["values"] if a.score != "current" else {}
        c, rows = evaluate(vals, seeds, a.duration, a.scenario)
        for r in rows:
            print({k: (round(v, 3) if isinstance(v, float) else v) for k, v in r.items()})
        print(f"cost {c:.3f}")
        return 0
    lo = np.array([f[1] for f in fields])
    hi = np.array([f[2] for f in fields])
    x0 = np.clip((np.array([_get(base, f[0]) for f in fields]) - lo) / (hi - lo), 0, 1)
    es = cma.CMAEvolutionStrategy(x0, a.sigma, {"bounds": [0, 1], "popsize": a.popsize, "seed": a.seed,
                                                "verbose": -9})
    c0, rows0 = evaluate({}, seeds, a.duration, a.scenario)
    best = {"cost": c0, "values": {}, "rows": rows0}
    print(f"start cost {c0:.3f}", flush=True)
    log = []
    for g in range(a.generations):
        xs = es.ask()
        cs = []
        for x in xs:
            vals = {f[0]: float(lo[i] + x[i] * (hi[i] - lo[i])) for i, f in enumerate(fields)}
            c, rows = evaluate(vals, seeds, a.duration, a.scenario)
            cs.append(c)
            log.append({"gen": g, "cost": c, "values": vals})
            if c < best["cost"]:
                best = {"cost": c, "values": vals, "rows": rows}
        es.tell(xs, cs)
        print(f"{time.strftime('%H:%M:%S')} gen {g}: min {min(cs):.3f} best {best['cost']:.3f}", flush=True)
        if a.out:
            json.dump({"fields": fields, "scenario": a.scenario, "seeds": seeds, "best": best, "log": log, "start_cost": c0},
                      open(a.out, "w"), indent=1)
    print(json.dumps(best, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
