"""CMA-ES (``cma``) over ``kip``'s ``long_leg_adjust`` and ``low_friction_adjust`` (issue 14 probe): the deltas
per unit of feature (leg / leg_ref - 1, 1 - mu) on the male body's flight and crouch, scored over male bodies
drawn from ``learn.variation.BodyFloorDistribution`` that have a long leg or a slippery floor.

Bounds are of the delta at the largest feature of the distribution (``FEATURE_MAX``). Episodes: the male draws
of ``SeedSequence(TRAIN_SEED).spawn(...)`` with leg / leg_ref - 1 > 0.03 or 1 - mu > 0.1 (the first
``--episodes`` of them; the evaluate check's seeds 0 and 1 are not used), each through the paper's
perturbation process as
``evaluate --vary`` runs it. Score per episode (maximised): 10 for success; otherwise shaped terms: the
touchdown pitch near upright (``-|phi_td - 90| / 30``), the COM over the ankles at the touchdown
(``-|dx_td - DX_GOAL| / 0.1``), the time on the feet (s) and the peak pelvis height (m).

    python tools/probes/kip_male_cma.py --generations 15 --popsize 10 --episodes 12 --out /tmp/kip_madj.json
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

FIELDS = (  # (correction map, path, lo, hi) of the delta at FEATURE_MAX
    ("long_leg_adjust", "tuck_phi_deg", -25.0, 25.0), ("long_leg_adjust", "flight_rot_k_rad_per_rad", 0.0, 1.5),
    ("long_leg_adjust", "tuck_deg.waist_flexion", -25.0, 25.0), ("long_leg_adjust", "tuck_deg.knee_flexion", -30.0, 4.0),
    ("long_leg_adjust", "land_hands_off_min_s", -0.05, 0.05), ("long_leg_adjust", "kick_phi_deg", -10.0, 10.0),
    ("long_leg_adjust", "kick_deg.shoulder_flexion", -40.0, 40.0), ("long_leg_adjust", "flight_dx_ref_m", -0.15, 0.15),
    ("low_friction_adjust", "ref_ahead_m", -0.05, 0.05), ("low_friction_adjust", "cop_kx_m_per_m", -1.0, 1.0),
    ("low_friction_adjust", "hip_kx_rad_per_m", -2.0, 2.0), ("low_friction_adjust", "squat_still_speed_m_s", -0.3, 0.3),
    ("low_friction_adjust", "land_kp_per_nm", -2.0, 2.0), ("low_friction_adjust", "squat_deg.hip_flexion", -30.0, 0.0),
    ("low_friction_adjust", "squat_deg.waist_flexion", -20.0, 13.0), ("low_friction_adjust", "flight_dx_ref_m", -0.1, 0.1),
)
FEATURE_MAX = {"long_leg_adjust": 0.12, "low_friction_adjust": 0.4}
TRAIN_SEED = 100
DX_GOAL = -0.07


def episodes(n: int):
    dist, out = BodyFloorDistribution(), []
    for ss in np.random.SeedSequence(TRAIN_SEED).spawn(400):
        bf = dist.sample_for(ss)
        leg = bf.height_m / 1.741  # the male table: leg length in proportion to the height
        if bf.sex == "male" and (leg - 1.0 > 0.03 or 1.0 - bf.friction > 0.1):
            out.append((ss, bf))
        if len(out) == n:
            return out
    return out


def adjust(x) -> dict:
    maps: dict = {m: {} for m in FEATURE_MAX}
    for (m, p, lo, hi), xi in zip(FIELDS, x):
        maps[m][p] = float(lo + (hi - lo) * min(1.0, max(0.0, xi))) / FEATURE_MAX[m]
    return {m: FrozenMap(v) for m, v in maps.items()}


def zero_x() -> list[float]:
    return [(0.0 - lo) / (hi - lo) for _, _, lo, hi in FIELDS]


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
    a = ap.parse_args()
    base = Kip.default_params()
    eps = episodes(a.episodes)
    es = cma.CMAEvolutionStrategy(zero_x(), a.sigma, {"bounds": [0, 1], "popsize": a.popsize, "seed": a.seed,
                                                       "verbose": -9})
    f0, ok0, _ = run(base, eps)
    best = (f0, ok0, zero_x(), 0)
    print(f"start {f0:.3f} {ok0}/{len(eps)}", flush=True)
    t0 = time.time()
    for g in range(a.generations):
        xs = es.ask()
        fs = []
        for x in xs:
            f, ok, _ = run(base.replace(**adjust(x)), eps)
            fs.append(-f)
            if f > best[0]:
                best = (f, ok, list(map(float, x)), g)
        es.tell(xs, fs)
        print(f"gen {g} best {best[0]:.3f} ({best[1]}/{len(eps)}, gen {best[3]}) mean {-np.mean(fs):.3f} "
              f"{time.time() - t0:.0f}s", flush=True)
        with open(a.out, "w") as fh:
            json.dump({"objective": best[0], "successes": best[1], "episodes": len(eps), "generation": best[3],
                       **{m: dict(v) for m, v in adjust(best[2]).items()}, "x": best[2]}, fh, indent=1)
    f, ok, rows = run(base.replace(**adjust(best[2])), eps)
    print("\n".join(rows))


if __name__ == "__main__":
    main()
