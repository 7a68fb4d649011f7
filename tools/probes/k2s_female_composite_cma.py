"""CMA-ES of the lunge's ``female_adjust`` scored by the composite ``kneel-to-stand`` (issue 14 probe).

usage: python tools/probes/k2s_female_composite_cma.py OUT.json [--generations 8] [--popsize 10] [--episodes 12]
       [--sigma 0.1] [--seed 5] [--workers 2]
``stuntman tune`` scores ``kneel-to-stand-lunge`` alone (its held step stance); after the female correction the
composite still lost female bodies in ``step-to-stand`` taking over that stance. This search starts from the
params file's ``female_adjust`` and the bounds of spec ``kneel-to-stand-female`` and scores each candidate by
the composite's success (``balance``'s pre-conditions after step-to-stand) over perturbed nominal starts on
female bodies (``BodyFloorDistribution(sexes=("female",))``, episode i of generation g from
SeedSequence([seed, g, i]), common to a generation's candidates). Writes the best candidate's ``female_adjust``
and its scores to OUT.json; the params file is not touched.
"""

from __future__ import annotations

import argparse
import json
from concurrent.futures import ProcessPoolExecutor

import numpy as np


def _score(job) -> float:
    adj, seeds = job
    from stuntman.control.params import FrozenMap
    from stuntman.controllers.getup import kneeling as K
    from stuntman.learn.episode import PerturbationBounds, run_stream_episode
    from stuntman.learn.variation import BodyFloorDistribution

    p = K.KneelToStandLunge.default_params()
    p = p.replace(female_adjust=FrozenMap({**dict(p.female_adjust), **adj}))
    orig = K.KneelToStandLunge.__init__

    def init(self, info, params=None):
        orig(self, info, p)
    K.KneelToStandLunge.__init__ = init
    dist = BodyFloorDistribution(sexes=("female",))
    ok = sum(run_stream_episode("kneel-to-stand", "terminator2d", np.random.SeedSequence(s), PerturbationBounds(),
                                None, None, dist).label > 0 for s in seeds)
    K.KneelToStandLunge.__init__ = orig
    return ok / len(seeds)


def main() -> None:
    import cma

    from stuntman.controllers.getup import kneeling as K
    from stuntman.tuning import spec as S

    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("--generations", type=int, default=8)
    ap.add_argument("--popsize", type=int, default=10)
    ap.add_argument("--episodes", type=int, default=12)
    ap.add_argument("--sigma", type=float, default=0.1)
    ap.add_argument("--seed", type=int, default=5)
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args()
    spec = S.load("kneel-to-stand-female")
    keys = [f.path.split(".", 1)[1] for f in spec.fields]
    lo = np.array([f.lo for f in spec.fields])
    hi = np.array([f.hi for f in spec.fields])
    cur = K.KneelToStandLunge.default_params().female_adjust
    x0 = np.clip((np.array([cur[k] for k in keys]) - lo) / (hi - lo), 0.0, 1.0)
    es = cma.CMAEvolutionStrategy(x0.tolist(), a.sigma, {"bounds": [0.0, 1.0], "popsize": a.popsize,
                                                         "seed": a.seed, "verbose": -9})
    best = (-1.0, None, -1)
    log = []
    with ProcessPoolExecutor(a.workers) as ex:
        base_seeds = [[a.seed, 0, i] for i in range(a.episodes)]
        r0 = _score(({}, base_seeds))
        print(f"start: {r0:.2f} on generation 0's episodes", flush=True)
        for g in range(1, a.generations + 1):
            xs = es.ask()
            seeds = [[a.seed, g, i] for i in range(a.episodes)]
            adjs = [{k: float(lo[j] + x[j] * (hi[j] - lo[j])) for j, k in enumerate(keys)} for x in xs]
            rates = list(ex.map(_score, [(adj, seeds) for adj in adjs]))
            es.tell(xs, [-r for r in rates])
            i = int(np.argmax(rates))
            log.append({"generation": g, "best_rate": rates[i], "mean_rate": float(np.mean(rates))})
            if rates[i] >= best[0]:
                best = (rates[i], adjs[i], g)
            print(f"generation {g}: best {rates[i]:.2f} mean {np.mean(rates):.2f}", flush=True)
    json.dump({"female_adjust": best[1], "rate": best[0], "generation": best[2], "start_rate": r0, "log": log,
               "args": vars(a)}, open(a.out, "w"), indent=2)
    print(f"best {best[0]:.2f} (generation {best[2]}) -> {a.out}")


if __name__ == "__main__":
    main()
