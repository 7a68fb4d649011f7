"""A small CMA-ES (numpy) over the 3D walk's gait parameters, scored by distance walked without falling,
speed error and lateral drift over a few seeds. Prints the best parameters as Python constants."""
from __future__ import annotations

import dataclasses
import sys
import time

import numpy as np

sys.path.insert(0, "benchmarks")
from walk3d_probe import probe  # noqa: E402

import stuntman.controllers.walk3d as W  # noqa: E402

# (name, start, sigma, lo, hi)
PARAMS = [
    ("lift_th0", 0.5, 0.1, 0.0, 1.0), ("lift_cv", 0.2, 0.1, -0.5, 1.0),
    ("strike_th0", -0.1, 0.1, -0.5, 0.5), ("strike_cd", 2.2, 0.4, 0.0, 4.0), ("strike_cv", 0.0, 0.1, -0.5, 1.0),
    ("lat_th0", 0.05, 0.05, -0.2, 0.3), ("lat_cd", 1.0, 0.3, 0.0, 3.0), ("lat_cv", 0.3, 0.15, -0.5, 1.5),
    ("lift_knee", 60.0, 8.0, 20.0, 90.0), ("stance_knee", 5.0, 3.0, 0.0, 25.0),
    ("stance_ankle", 3.0, 3.0, -10.0, 15.0), ("lean", 5.0, 3.0, -5.0, 20.0), ("t_lift", 0.3, 0.05, 0.15, 0.5),
    ("yaw_kp", 300.0, 80.0, 50.0, 800.0), ("roll_kp", 600.0, 150.0, 100.0, 1500.0),
]
TARGET_V = 1.0
SEEDS = (0, 1, 2)
DUR = 14.0


def gait_from(x, base):
    p = dict(zip([n for n, *_ in PARAMS], x))
    g = dataclasses.replace(base, lift=(p["lift_th0"], 0.0, p["lift_cv"]),
                            strike=(p["strike_th0"], p["strike_cd"], p["strike_cv"]),
                            lateral=(p["lat_th0"], p["lat_cd"], p["lat_cv"]), lift_knee_deg=p["lift_knee"],
                            stance_knee_deg=p["stance_knee"], stance_ankle_deg=p["stance_ankle"],
                            lean_deg=p["lean"], t_lift_s=p["t_lift"])
    ov = {"WALK_GAIT": g, "YAW_KP_NM_PER_RAD": p["yaw_kp"], "YAW_KV_NMS_PER_RAD": 0.1 * p["yaw_kp"],
          "ROLL_KP_NM_PER_RAD": p["roll_kp"], "ROLL_KV_NMS_PER_RAD": 0.1 * p["roll_kp"]}
    return ov


def cost(x):
    ov = gait_from(x, W.WALK_GAIT)
    c = 0.0
    for sd in SEEDS:
        r = probe(sd, duration=DUR, overrides=ov)
        t_end = r["fail_t"] if r["fail_t"] is not None else r["t"]
        alive = max(0.0, t_end - 1.0)
        fell = r["fail_t"] is not None
        dist = r["x"]
        v = dist / max(alive, 0.5)
        c += -min(dist, 1.15 * alive) - 0.5 * alive + (5.0 if fell else 0.0) \
            + 6.0 * abs(v - TARGET_V) * alive / (DUR - 1.0) + 2.0 * abs(r["y"])
    return c / len(SEEDS)


def main(gens=30, lam=12, seed=0):
    rng = np.random.default_rng(seed)
    n = len(PARAMS)
    m = np.array([p[1] for p in PARAMS], float)
    sig0 = np.array([p[2] for p in PARAMS], float)
    lo = np.array([p[3] for p in PARAMS]); hi = np.array([p[4] for p in PARAMS])
    mu = lam // 2
    w = np.log(mu + 0.5) - np.log(np.arange(1, mu + 1)); w /= w.sum()
    mueff = 1 / np.sum(w ** 2)
    cs = (mueff + 2) / (n + mueff + 5); ds = 1 + cs + 2 * max(0, np.sqrt((mueff - 1) / (n + 1)) - 1)
    cc = (4 + mueff / n) / (n + 4 + 2 * mueff / n); c1 = 2 / ((n + 1.3) ** 2 + mueff)
    cmu = min(1 - c1, 2 * (mueff - 2 + 1 / mueff) / ((n + 2) ** 2 + mueff))
    chin = np.sqrt(n) * (1 - 1 / (4 * n) + 1 / (21 * n * n))
    ps = np.zeros(n); pc = np.zeros(n); Cm = np.eye(n); sigma = 1.0
    best = (cost(m), m.copy())
    print("start", best[0], flush=True)
    t0 = time.time()
    for gen in range(gens):
        ev, Bm = np.linalg.eigh(Cm); ev = np.maximum(ev, 1e-12); D = np.sqrt(ev)
        z = rng.standard_normal((lam, n))
        y = z @ (Bm * D).T
        xs = np.clip(m + sigma * y * sig0, lo, hi)
        fs = np.array([cost(x) for x in xs])
        order = np.argsort(fs)
        if fs[order[0]] < best[0]:
            best = (fs[order[0]], xs[order[0]].copy())
        yw = ((xs[order[:mu]] - m) / sig0 / sigma)
        ymean = w @ yw
        m = m + sigma * ymean * sig0
        invsq = Bm @ np.diag(1 / D) @ Bm.T
        ps = (1 - cs) * ps + np.sqrt(cs * (2 - cs) * mueff) * invsq @ ymean
        hs = np.linalg.norm(ps) / np.sqrt(1 - (1 - cs) ** (2 * (gen + 1))) < (1.4 + 2 / (n + 1)) * chin
        pc = (1 - cc) * pc + hs * np.sqrt(cc * (2 - cc) * mueff) * ymean
        Cm = (1 - c1 - cmu) * Cm + c1 * np.outer(pc, pc) + cmu * (yw.T * w) @ yw
        sigma *= np.exp((cs / ds) * (np.linalg.norm(ps) / chin - 1))
        print(f"gen {gen} best {best[0]:.3f} genbest {fs[order[0]]:.3f} sigma {sigma:.3f} t {time.time()-t0:.0f}s",
              flush=True)
        print("  ", dict(zip([p[0] for p in PARAMS], np.round(best[1], 4))), flush=True)
    return best


if __name__ == "__main__":
    main(gens=int(sys.argv[1]) if len(sys.argv) > 1 else 30)
