"""CMA-ES (``cma``) over ``kip``'s ``female_adjust`` (issue 14 probe): the deltas on the female body's kick,
flight and landing, scored over female bodies drawn from ``learn.variation.BodyFloorDistribution``.

Episodes: the female draws of ``SeedSequence(TRAIN_SEED).spawn(...)`` (the first ``--episodes`` of them; the
evaluate check's seeds 0 and 1 are not used), each through the paper's perturbation process as
``evaluate --vary`` runs it. Score per episode (maximised): 10 for success; otherwise shaped terms: the
touchdown pitch near upright (``-|phi_td - 90| / 30``), the COM over the ankles at the touchdown
(``-|dx_td - DX_GOAL| / 0.1``), the time on the feet (s) and the peak pelvis height (m).

    python tools/probes/kip_female_cma.py --generations 15 --popsize 10 --episodes 8 --out /tmp/kip_fadj.json
"""

from __future__ import annotations

import argparse
import json
import math
import time

import cma
import numpy as np

from stuntman.control.params import FrozenMap
from stuntman.controllers.stunts.kip import Kip
from stuntman.learn.episode import PerturbationBounds, PerturbedStart
from stuntman.learn.variation import BodyFloorDistribution

FIELDS = (  # (path, lo, hi) of the delta
    ("kick_phi_deg", -20.0, 20.0), ("kick_hip_deg", -20.0, 30.0), ("land_hands_off_min_s", -0.08, 0.3),
    ("kick_deg.hip_flexion", -20.0, 30.0), ("kick_deg.waist_flexion", -60.0, 30.0),
    ("kick_deg.shoulder_flexion", -60.0, 120.0), ("kick_deg.knee_flexion", -60.0, 0.0),
    ("prep_deg.hip_flexion", -20.0, 60.0), ("prep_deg.waist_flexion", -40.0, 6.0),
    ("tuck_phi_deg", -30.0, 40.0), ("tuck_deg.hip_flexion", -25.0, 55.0), ("tuck_deg.knee_flexion", -50.0, 4.0),
    ("tuck_deg.waist_flexion", -50.0, 30.0), ("tuck_deg.shoulder_flexion", -20.0, 150.0),
    ("flight_dx_ref_m", -0.2, 0.4), ("squat_deg.hip_flexion", -40.0, 0.0), ("squat_deg.waist_flexion", -40.0, 13.0),
)
TRAIN_SEED = 100
DX_GOAL = -0.07


def episodes(n: int, train_seed: int = TRAIN_SEED):
    dist, out = BodyFloorDistribution(), []
    for ss in np.random.SeedSequence(train_seed).spawn(400):
        bf = dist.sample_for(ss)
        if bf.sex == "female":
            out.append((ss, bf))
        if len(out) == n:
            return out
    return out


def adjust(x) -> FrozenMap:
    return FrozenMap({p: float(lo + (hi - lo) * min(1.0, max(0.0, xi))) for (p, lo, hi), xi in zip(FIELDS, x)})


def zero_x() -> list[float]:
    return [(0.0 - lo) / (hi - lo) for _, lo, hi in FIELDS]


def run(params, eps) -> tuple[float, int, list]:
    total, ok, rows = 0.0, 0, []
    for ss, bf in eps:
        st = PerturbedStart("kip", "skeleton3d", np.random.default_rng(ss), PerturbationBounds(), params=params,
                            body=bf.character_kwargs(), floor_friction=bf.friction)
        box = {}
        try:
            ep = st.finish(lambda c, s: box.__setitem__("c", c))
        except Exception as e:  # noqa: BLE001 - a candidate that breaks the simulation scores low
            total -= 10.0
            rows.append(f"error {e}")
            continue
        c = box["c"]
        if ep.label > 0:
            sc = 10.0
            ok += 1
        else:
            lphi = getattr(c, "land_phi", math.nan)
            ldx = getattr(c, "land_dx", math.nan)
            sc = -4.0 if math.isnan(lphi) else -min(3.0, abs(lphi - 90.0) / 30.0) - min(3.0, abs(ldx - DX_GOAL) / 0.1)
            sc += min(3.0, c.t_on_feet) + c.max_pelvis
        total += sc
        rows.append(f"{'OK ' if ep.label > 0 else 'BAD'} lphi={getattr(c, 'land_phi', math.nan):.0f} "
                    f"ldx={getattr(c, 'land_dx', math.nan):+.2f} pel={c.max_pelvis:.2f} onfeet={c.t_on_feet:.1f} {c.phase}")
    return total / len(eps), ok, rows


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--generations", type=int, default=15)
    ap.add_argument("--popsize", type=int, default=10)
    ap.add_argument("--episodes", type=int, default=8)
    ap.add_argument("--sigma", type=float, default=0.15)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", required=True)
    ap.add_argument("--x0", default=None, help="start from the x of a file this script wrote")
    ap.add_argument("--train-seed", type=int, default=TRAIN_SEED)
    a = ap.parse_args()
    base = Kip.default_params()
    eps = episodes(a.episodes, a.train_seed)
    x0 = json.load(open(a.x0))["x"] if a.x0 else zero_x()
    es = cma.CMAEvolutionStrategy(x0, a.sigma, {"bounds": [0, 1], "popsize": a.popsize, "seed": a.seed,
                                                       "verbose": -9})
    f0, ok0, _ = run(base.replace(female_adjust=adjust(x0)), eps)
    best = (f0, ok0, list(x0), -1)
    print(f"start {f0:.3f} {ok0}/{len(eps)}", flush=True)
    t0 = time.time()
    for g in range(a.generations):
        xs = es.ask()
        fs = []
        for x in xs:
            f, ok, _ = run(base.replace(female_adjust=adjust(x)), eps)
            fs.append(-f)
            if f > best[0]:
                best = (f, ok, list(map(float, x)), g)
        es.tell(xs, fs)
        print(f"gen {g} best {best[0]:.3f} ({best[1]}/{len(eps)}, gen {best[3]}) mean {-np.mean(fs):.3f} "
              f"{time.time() - t0:.0f}s", flush=True)
        with open(a.out, "w") as fh:
            json.dump({"objective": best[0], "successes": best[1], "episodes": len(eps), "generation": best[3],
                       "female_adjust": dict(adjust(best[2])), "x": best[2],
                       "mean_female_adjust": dict(adjust(es.mean)), "mean_x": list(map(float, es.mean))}, fh, indent=1)
    f, ok, rows = run(base.replace(female_adjust=adjust(best[2])), eps)
    print("\n".join(rows))


if __name__ == "__main__":
    main()
