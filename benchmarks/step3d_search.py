"""Random search over the 3D protective step's parameters (stuntman.controllers.step3d).

Each candidate is scored by the chain balance -> protective-step -> balance over a small set of 0.2 s
pelvis pushes (forward, back, sideways; two seeds each): a success is a run that ends standing, with
balance active and a clean audit. With ``--lean`` the lean-and-release starts (the body tilted forward
by LEAN_CASES degrees over flat feet, released at t = 0) are scored too, and the step's reach limits join
the search space. Prints the best candidates as JSON (copy them into step3d.py).

    .venv/bin/python benchmarks/step3d_search.py --trials 150 --seed 0 [--lean]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

import stuntman
import stuntman.controllers.step3d as S
from stuntman.scenarios.base import Scenario
from stuntman.sim.world import CharacterConfig

SPACE = {
    "SWING_TIME_S": (0.15, 0.35), "LIFT_M": (0.02, 0.08), "SWING_KNEE_DEG": (10.0, 50.0),
    "STEP_GAIN": (0.9, 1.8), "STEP_BEYOND_M": (0.0, 0.1), "STANCE_DROP_M": (0.0, 0.1),
    "SWING_COP_MARGIN_M": (0.02, 0.08), "STANCE_ABD_FF": (0.0, 1.2), "CAPTURE_TOLERANCE_M": (0.05, 0.12), "PRESS_M": (0.02, 0.08), "MIN_STEP_SAGITTAL_M": (0.1, 0.25),
    "TOUCHDOWN_NEAR_M": (0.03, 0.15),
}
CHOICES: dict = {}  # discrete options (none at present)
CASES = [("forward", 180), ("forward", 250), ("forward", 300), ("back", 120), ("back", 160),
         ("left", 180), ("right", 180)]
LEAN_CASES = (8.0, 10.0, 12.0, 15.0)
LEAN_SPACE = {"MAX_STEP_FWD_M": (0.5, 0.9), "REACH_M": (0.5, 0.9), "FAIL_REACH_M": (0.7, 1.1)}


def run_lean(lean_deg: float, seed: int) -> bool:
    sc = Scenario(name="ps-lean", description="lean and release",
                  characters=[CharacterConfig("skeleton3d", "c0", pose=S.lean_pose_deg(lean_deg), pitch_deg=lean_deg)],
                  duration_s=4.0, pools={"c0": ["balance", "protective-step", "default"]}, script=[])
    r = stuntman.run(sc, seed=seed, write=False)
    c0 = r.summary["characters"]["c0"]
    return bool(c0["final"]["standing"] and r.sequence()[-1] == "balance" and c0["audit"]["clean"])


def run_chain(direction: str, mag: float, seed: int) -> bool:
    sc = Scenario(name="ps-search", description="protective step search",
                  characters=[CharacterConfig("skeleton3d", "c0")], duration_s=4.0,
                  pools={"c0": ["balance", "protective-step", "default"]},
                  script=[f"1.0 push {mag} {direction} 0.2"])
    r = stuntman.run(sc, seed=seed, write=False)
    c0 = r.summary["characters"]["c0"]
    return bool(c0["final"]["standing"] and r.sequence()[-1] == "balance" and c0["audit"]["clean"])


def score(params: dict, seeds=(0, 1), lean: bool = False) -> int:
    for k, v in params.items():
        setattr(S, k, v)
    n = sum(run_chain(d, m, sd) for d, m in CASES for sd in seeds)
    if lean:
        n += sum(run_lean(x, sd) for x in LEAN_CASES for sd in seeds)
    return n


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--trials", type=int, default=100)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--lean", action="store_true", help="score the lean-and-release starts too")
    a = ap.parse_args()
    if a.lean:
        SPACE.update(LEAN_SPACE)
    rng = np.random.default_rng(a.seed)
    base = {k: getattr(S, k) for k in list(SPACE) + list(CHOICES)}
    best = [(score(base, lean=a.lean), base)]
    print(json.dumps({"score": best[0][0], "params": base}), flush=True)
    t0 = time.time()
    for i in range(a.trials):
        if i % 2 == 0 or len(best) < 3:  # explore
            p = {k: float(rng.uniform(*r)) for k, r in SPACE.items()}
            p.update({k: bool(rng.choice(c)) for k, c in CHOICES.items()})
        else:  # perturb one of the best
            _, b = best[int(rng.integers(0, min(3, len(best))))]
            p = dict(b)
            for k, (lo, hi) in SPACE.items():
                if rng.random() < 0.4:
                    p[k] = float(np.clip(p[k] + rng.normal(0, 0.15 * (hi - lo)), lo, hi))
        sc = score(p, lean=a.lean)
        best.append((sc, p))
        best.sort(key=lambda x: -x[0])
        best = best[:10]
        print(json.dumps({"i": i, "score": sc, "best": best[0][0], "t": round(time.time() - t0)}), flush=True)
    for sc, p in best[:3]:
        print(json.dumps({"score": sc, "params": p}))


if __name__ == "__main__":
    main()
