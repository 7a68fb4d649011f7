"""The kip's neck and trunk loads: a per-seed table, and the CMA-ES that tuned its roll-back and kick against them.

``report`` runs the ``kip`` scenario (the whole 10 s, as ``stuntman run kip``) for each seed, without and with
the human limits (scenario parameters ``torque_velocity=1 floor_contact=damped``), and prints per run whether
it ended in ``balance``, the neck-flexion stop moment (``audit.loads.joint_stop_peak_nm``; tolerance
``sim.loads.TOLERANCES["neck_flexion_moment"]``), the peak contact loads of the torso, pelvis and head and the
hands (body weights, 10 ms averages) and every exceedance the loads audit names.

``search`` is the CMA-ES (``cma``) over the roll-back and the kick (``FIELDS``: the prep keyframe with the
neck and head held by their own servos, the kick trigger, the prep speed, the kick's arms and neck, the
kick's length) that wrote ``controllers/params/kip.json``: each candidate runs the ``kip`` scenario
(stopped once ``kip`` has handed over to ``balance`` or failed) for ``EPISODES`` (seed, limits, weight);
score per run: 10 for standing in ``balance``, else shaped terms (pelvis height reached, landed, time on the
feet, touchdown pitch); minus penalties for the neck-flexion stop moment over 280 N m, the head-flexion stop
over 150 N m, the head's contact load over 4 BW and the torso's over 15 BW. Candidates' params reach the
scenario's controllers through ``stuntman.control.params.load_default`` (patched here: a benchmark, the
scenario runner has no controller-params argument).

    .venv/bin/python tools/probes/kip_loads_cma.py report 0 1 2 3 4 5 6 7 8 9
    .venv/bin/python tools/probes/kip_loads_cma.py search OUT.json --generations 25 --sigma 0.08 --seed 3
"""

from __future__ import annotations

import argparse
import datetime
import json
import math
import subprocess
import sys
import time

import numpy as np

import stuntman.control.params as params_mod
from stuntman.controllers.stunts import kip as kip_mod
from stuntman.scenarios import runner
from stuntman.sim.loads import TOLERANCES

LIMITS = {"torque_velocity": 1, "floor_contact": "damped"}
FIELDS = (  # (params path, lo, hi): prep keyframe, neck and head held, kick trigger and arms, kick length
    ("prep_deg.hip_flexion", 20, 125), ("prep_deg.knee_flexion", 60, 140), ("prep_deg.waist_flexion", 40, 90),
    ("prep_deg.shoulder_flexion", -60, 60), ("prep_deg.shoulder_abduction", 0, 60),
    ("prep_deg.neck_flexion", 20, 45), ("prep_deg.head_flexion", 0, 25), ("kick_phi_deg", -60, -25),
    ("kick_hip_deg", 20, 60), ("prep_rate_rad_s", 1.5, 6.0), ("kick_deg.shoulder_flexion", -60, 180),
    ("kick_deg.neck_flexion", -30, 45), ("land_hands_off_min_s", 0.02, 0.3),
)
EPISODES = ((0, False, 1.0), (3, False, 1.0), (7, False, 1.0), (0, True, 1.0))  # (scenario seed, limits, weight)
NECK_PENALTY_FROM_NM = 280.0
HEAD_STOP_PENALTY_FROM_NM = 150.0
HEAD_PENALTY_FROM_BW = 4.0
TORSO_PENALTY_FROM_BW = 15.0

_CURRENT: dict = {}
_INSTANCE: dict = {}
_load_default = params_mod.load_default


def _patched_load_default(cls):
    return _CURRENT["p"] if cls is kip_mod.Kip and "p" in _CURRENT else _load_default(cls)


def _install() -> None:
    params_mod.load_default = _patched_load_default
    activate = kip_mod.Kip.on_activate

    def on_activate(self, s):
        _INSTANCE["k"] = self
        activate(self, s)

    kip_mod.Kip.on_activate = on_activate


def _loads(summary: dict) -> dict:
    lo = summary["characters"]["c0"]["audit"]["loads"]
    cp, js = lo["contact_peak_bw"], lo["joint_stop_peak_nm"]
    return {"neck_nm": js["neck_flexion"], "head_stop_nm": js["head_flexion"], "torso_bw": cp["torso"],
            "pelvis_bw": cp["pelvis"], "head_bw": cp["head"], "hands_bw": max(cp["hand_l"], cp["hand_r"]),
            "exceedances": [f"{e['load']}@{e['where']} {e['value']:g} {e['unit']}" for e in lo["exceedances"]]}


def run_full(seed: int, limits: bool) -> dict:
    """The whole scenario with the params in force (file or defaults), as ``stuntman run kip``."""
    r = runner.run("kip", seed, write=False, params=LIMITS if limits else None)
    seq = r.summary["characters"]["c0"]["sequence"]
    return {"ok": seq[-1] == "balance", "sequence": ">".join(seq), **_loads(r.summary)}


def run_until_outcome(prm, seed: int, limits: bool, duration_s: float = 9.0) -> dict:
    """The scenario with ``prm``, stopped once ``kip`` handed over to ``balance`` or failed."""
    _CURRENT["p"] = prm
    _INSTANCE.clear()
    ses = runner.Session("kip", seed, None, (), duration_s, False, LIMITS if limits else None, None, (), "score")
    ok = False
    while ses.tick():
        if "k" in _INSTANCE and ses.sups[0].active is not None and ses.sups[0].active.name in ("balance", "default"):
            ok = ses.sups[0].active.name == "balance"
            break
    r = ses.finish(False)
    k = _INSTANCE.get("k")
    return {"ok": ok, "max_pelvis_m": k.max_pelvis if k else 0.0, "landed": bool(k and k.landed),
            "clean": bool(k and k.landed_clean), "on_feet_s": k.t_on_feet if k else 0.0,
            "land_phi_deg": k.land_phi if k else math.nan, "min_phi_deg": k.min_phi if k else 0.0,
            **_loads(r.summary)}


def score(e: dict) -> float:
    s = 10.0 if e["ok"] else 0.0
    if not e["ok"]:
        s += 4 * min(e["max_pelvis_m"], 1.1) + (3 if e["landed"] else 0) + (1 if e["clean"] else 0)
        s += min(e["on_feet_s"], 2.0)
        s -= abs(e["land_phi_deg"] - 105) / 30 if e["landed"] else 2.0
        if e["max_pelvis_m"] == 0:  # never kicked: how far it rolled back
            s += -2 + 2 * min(1.0, -e["min_phi_deg"] / 45.0)
    s -= 4 * max(0.0, e["neck_nm"] - NECK_PENALTY_FROM_NM) / 300
    s -= 2 * max(0.0, e["head_stop_nm"] - HEAD_STOP_PENALTY_FROM_NM) / 300
    s -= max(0.0, e["head_bw"] - HEAD_PENALTY_FROM_BW) / 4
    s -= max(0.0, e["torso_bw"] - TORSO_PENALTY_FROM_BW) / 20
    return s


def _get(p, path: str) -> float:
    if "." in path:
        a, b = path.split(".")
        return float(getattr(p, a).get(b, 0.0))
    return float(getattr(p, path))


def candidate(base, x) -> tuple[dict, object]:
    over: dict = {}
    for (path, lo, hi), xi in zip(FIELDS, x):
        v = lo + (hi - lo) * min(1.0, max(0.0, float(xi)))
        if "." in path:
            a, b = path.split(".")
            over.setdefault(a, dict(getattr(base, a)))[b] = v
        else:
            over[path] = v
    return over, kip_mod.KipParams.from_dict(over, base=base, where="candidate")


def search(out: str, generations: int, popsize: int, sigma: float, seed: int) -> None:
    import cma

    base = kip_mod.KipParams()
    x0 = [min(0.98, max(0.02, (_get(base, p) - lo) / (hi - lo))) for p, lo, hi in FIELDS]
    es = cma.CMAEvolutionStrategy(x0, sigma, {"bounds": [0, 1], "popsize": popsize, "seed": seed, "verbose": -9})
    best, t0 = (-math.inf, None, None, 0, 0), time.time()
    for g in range(generations):
        xs, fs = es.ask(), []
        for i, x in enumerate(xs):
            over, prm = candidate(base, x)
            runs = [run_until_outcome(prm, sd, lim) for sd, lim, _ in EPISODES]
            f = sum(w * score(e) for (_, _, w), e in zip(EPISODES, runs))
            fs.append(-f)
            if f > best[0]:
                best = (f, over, runs, g, i)
                print(f"g{g} c{i} best {f:.2f}: " + "; ".join(
                    f"{'ok' if e['ok'] else 'fail'} neck {e['neck_nm']:.0f}" for e in runs), flush=True)
        es.tell(xs, fs)
        print(f"generation {g}: best {-min(fs):.2f}, median {-float(np.median(fs)):.2f}, {time.time() - t0:.0f} s",
              flush=True)
    f, over, runs, g, i = best
    try:
        commit = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        commit = "unknown"
    prov = {
        "command": "python tools/probes/kip_loads_cma.py search " + " ".join(sys.argv[2:]),
        "git_commit": commit,
        "objective": {"maximise": "sum over EPISODES of weight * score (tools/probes/kip_loads_cma.py: 10 for "
                                  "standing in balance, shaped terms otherwise, minus load penalties)",
                      "penalties_from": {"neck_flexion_stop_nm": NECK_PENALTY_FROM_NM,
                                         "head_flexion_stop_nm": HEAD_STOP_PENALTY_FROM_NM,
                                         "head_contact_bw": HEAD_PENALTY_FROM_BW,
                                         "torso_contact_bw": TORSO_PENALTY_FROM_BW},
                      "neck_tolerance_nm": TOLERANCES["neck_flexion_moment"].limit},
        "distribution": {"scenario": "kip", "episodes": [{"seed": s, "limits": LIMITS if lim else None,
                                                          "weight": w} for s, lim, w in EPISODES]},
        "seeds": {"cma": seed, "scenario_seeds": sorted({s for s, _, _ in EPISODES})},
        "budget": {"generations": generations, "popsize": popsize, "sigma0": sigma, "optimiser": "cma.CMAEvolutionStrategy",
                   "fields": {p: [lo, hi] for p, lo, hi in FIELDS}},
        "score": {"objective": f, "generation": g, "candidate": i,
                  "runs": [{k: v for k, v in e.items() if k != "exceedances"} for e in runs]},
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
    }
    with open(out, "w") as fh:
        json.dump({"controller": "kip", "params_class": "KipParams", "params": over, "provenance": prov}, fh, indent=2)
    print(f"wrote {out}")


def report(seeds: list[int]) -> None:
    lim = TOLERANCES["neck_flexion_moment"].limit
    print(f"kip scenario, params: {params_mod.params_path(kip_mod.Kip)} "
          f"({'file' if params_mod.params_path(kip_mod.Kip).exists() else 'defaults'}); neck tolerance {lim:g} N m")
    for limits in (False, True):
        n = 0
        for sd in seeds:
            e = run_full(sd, limits)
            n += e["ok"]
            print(f"{'limits' if limits else 'plain '} seed {sd}: {'balance' if e['ok'] else 'FAIL   '} "
                  f"neck {e['neck_nm']:6.1f} N m, head stop {e['head_stop_nm']:6.1f} N m, torso {e['torso_bw']:5.1f} BW, "
                  f"pelvis {e['pelvis_bw']:4.1f} BW, head {e['head_bw']:4.1f} BW, hands {e['hands_bw']:4.1f} BW; "
                  f"{', '.join(e['exceedances']) or 'no exceedance'}", flush=True)
        print(f"{'with' if limits else 'without'} limits: {n}/{len(seeds)} end in balance")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("report")
    r.add_argument("seeds", nargs="*", type=int, default=list(range(10)))
    s = sub.add_parser("search")
    s.add_argument("out")
    s.add_argument("--generations", type=int, default=25)
    s.add_argument("--popsize", type=int, default=10)
    s.add_argument("--sigma", type=float, default=0.08)
    s.add_argument("--seed", type=int, default=3)
    a = ap.parse_args()
    if a.cmd == "report":
        report(a.seeds)
    else:
        _install()
        search(a.out, a.generations, a.popsize, a.sigma, a.seed)


if __name__ == "__main__":
    main()
