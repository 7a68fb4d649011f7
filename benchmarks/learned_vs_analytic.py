"""The supervisor with analytic-only vs learned pre-conditions (paper 6.3): how often the controller it
chose then succeeded, over pushed and randomized starts.

Trains (or loads) SVM models for the standing controllers from Table 1 datasets, then runs the same set of
pushed 2D stances twice (analytic pre-conditions; analytic & learned) and counts, over every activation
after the push, the fraction that ended in success rather than failure.
Usage: python benchmarks/learned_vs_analytic.py --datasets runs/table1 --models runs/models [--trials 60]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import stuntman
from stuntman.learn.classify import train_svm
from stuntman.learn.modelfile import save_model
from stuntman.learn.online import model_path
from stuntman.learn.sampling import load
from stuntman.scenarios.base import Scenario
from stuntman.sim.world import CharacterConfig

CONTROLLERS = ["balance", "stand-to-step", "step-to-stand"]
POOL = ["balance", "stand-to-step", "step-to-stand", "fall", "default"]
KIND = "terminator2d"


def train_models(datasets: Path, models: Path) -> list[str]:
    models.mkdir(parents=True, exist_ok=True)
    done = []
    for c in CONTROLLERS:
        d = datasets / f"{c}-train"
        if not (d / "dataset.json").exists():
            continue
        ds = load(d)
        svm = train_svm(ds.X, ds.y, "poly", calibrate=False)
        meta = {"controller": c, "character": KIND, "feature_spec": ds.manifest["feature_spec"],
                "feature_names": ds.manifest["feature_names"], "classifier": svm.kind, "n_train": ds.n}
        save_model(model_path(models, c, KIND), svm, meta)
        done.append(c)
    return done


def outcomes(learned: Path | None, trials: int, seed: int) -> tuple[int, int, int]:
    rng = np.random.default_rng(seed)
    ok = bad = disagreements = 0
    for i in range(trials):
        mag = rng.uniform(60, 450)
        direction = rng.choice(["forward", "back"])
        sc = Scenario(name="pushed", description="x", characters=[CharacterConfig(KIND, "c0")], duration_s=5.0,
                      pools={"c0": list(POOL)}, script=[f"1.0 push {mag:.0f} {direction} 0.2"])
        r = stuntman.run(sc, seed=i, write=False, learned=learned)
        ev = r.events
        for k, e in enumerate(ev):
            if e["event"] == "activate" and e["t"] >= 1.0 and e["controller"] != "default":
                disagreements += bool(e.get("learned_disagreements"))
                nxt = next((x for x in ev[k + 1:] if x["event"] in ("success", "failure", "preempt")
                            and x["controller"] == e["controller"]), None)
                if nxt is not None and nxt["event"] == "success":
                    ok += 1
                elif nxt is not None and nxt["event"] == "failure":
                    bad += 1
    return ok, bad, disagreements


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--datasets", type=Path, default=Path("runs/table1"))
    ap.add_argument("--models", type=Path, default=Path("runs/models"))
    ap.add_argument("--trials", type=int, default=60)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    print("models:", train_models(a.datasets, a.models))
    for label, learned in (("analytic only", None), ("analytic & learned", a.models)):
        ok, bad, dis = outcomes(learned, a.trials, a.seed)
        n = ok + bad
        print(f"{label:>20}: chosen controllers succeeded {ok}/{n} = {100 * ok / max(1, n):.1f} % "
              f"(arbitrations where the SVM disagreed: {dis})")


if __name__ == "__main__":
    main()
