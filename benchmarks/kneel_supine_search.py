"""Random local search over the backward-roll numbers of ``kneel-from-back`` (kneel_supine.py).

Each candidate is scored by the controller's own post-condition (kneeling reached, via the full FSM) over
several perturbed supine starts (nominal pose with small and large PD-offsets, and ``default``'s relaxed
pose, the state a retry starts from), plus a shaped term (peak roll rotation). One process, numpy only.
Usage: python benchmarks/kneel_supine_search.py SEED ITERATIONS [SEEDS_PER_START]
"""

from __future__ import annotations

import math
import sys

import mujoco
import numpy as np

import stuntman.controllers.kneel_supine as KS
from stuntman.control.actuation import ActuatorBank
from stuntman.learn.episode import HoldPose
from stuntman.sim.audit import Audit
from stuntman.sim.perturb import Perturbations, Push
from stuntman.sim.sensors import SensorSuite
from stuntman.sim.world import CharacterConfig, World

STARTS = [(KS.SUPINE_LYING_DEG, 0.03), (KS.SUPINE_LYING_DEG, 0.2), ("relaxed", 0.03), ("relaxed", 0.15)]
# (dict or module constant, key, lo, hi)
SPACE = [("SWING_DEG", "waist_flexion", 0, 90), ("SWING_DEG", "shoulder_flexion", 0, 180),
         ("SWING_DEG", "elbow_flexion", 0, 145), ("SWING_DEG", "knee_flexion", 0, 140),
         ("ROLL_DEG", "waist_flexion", 0, 90), ("ROLL_DEG", "shoulder_flexion", 60, 180),
         ("ROLL_DEG", "elbow_flexion", 0, 145), ("ROLL_DEG", "hip_flexion", 30, 125),
         ("ROLL_DEG", "knee_flexion", 0, 140), ("LAND_DEG", "waist_flexion", 0, 90),
         ("LAND_DEG", "hip_flexion", 20, 125), ("LAND_DEG", "knee_flexion", 40, 140),
         (None, "SWING_RATE_RAD_S", 3, 25), (None, "ROLL_RATE_RAD_S", 3, 20), (None, "ROLL_AT_DEG", 120, 175),
         (None, "LAND_AT_DEG", 170, 250), (None, "ROLL_PUSH_FX_N", -400, 600), (None, "ROLL_PUSH_FZ_N", 0, 500),
         (None, "LAND_PUSH_FZ_N", 0, 500)]


def get() -> np.ndarray:
    return np.array([getattr(KS, d)[k] if d else getattr(KS, k) for d, k, _, _ in SPACE], dtype=float)


def put(p) -> None:
    for (d, k, _, _), v in zip(SPACE, p):
        if d:
            getattr(KS, d)[k] = float(v)
        else:
            setattr(KS, k, float(v))
    KS.ROLL_DEG["shoulder_flexion"] = KS.LAND_DEG["shoulder_flexion"] = KS.ROLL_DEG["shoulder_flexion"]
    KS.LAND_DEG["elbow_flexion"] = KS.ROLL_DEG["elbow_flexion"]


def episode(start: int, seed: int, horizon_s: float = 10.0):
    pose, off = STARTS[start]
    rng = np.random.default_rng(seed)
    cfg = CharacterConfig("terminator2d", "c0", pose=pose if isinstance(pose, str) else dict(pose),
                          placement="ground", pitch_deg=-90.0)
    w = World([cfg])
    w.reset(rng)
    ss = SensorSuite(w)
    ch = w.characters[0]
    bank, pert = ActuatorBank(w.model, w.data, ch), Perturbations(w)
    hold = HoldPose(ch.info, cfg.pose, rng.uniform(-off, off, size=ch.nu))
    s = ss.update()[0]
    mag = float(rng.uniform(0, 40.0))
    if mag > 0:
        pert.add_push(Push("c0", 0.0, mag, float(rng.choice([0.0, 180.0])), 0.3), s.heading)
    au = Audit(w)
    c = None
    try:
        for k in range(int(horizon_s / 0.02) + 15):
            if k == 15:
                c = KS.KneelFromBack(ch.info)
                c.on_activate(s)
                t0 = s.t
            src = hold if k < 15 else c
            if c is not None:
                if not c.expected_performance(s, s.t - t0):
                    return False, c.rot_peak
                if c.postconditions(s):
                    return True, c.rot_peak
            pert.apply(float(w.data.time))
            bank.apply(src.step(s))
            au.before_step(pert.expected)
            mujoco.mj_step(w.model, w.data, 10)
            if not au.after_step():
                return False, 0.0
            s = ss.update()[0]
    except FloatingPointError:
        return False, 0.0
    return False, (c.rot_peak if c else 0.0)


def score(p, n: int, seed0: int = 0) -> tuple[float, int]:
    put(p)
    wins, shaped = 0, 0.0
    for st in range(len(STARTS)):
        for k in range(n):
            ok, rot = episode(st, seed0 + 1000 * st + k)
            wins += ok
            shaped += min(math.degrees(rot), 270.0) / 270.0
    return wins + 0.5 * shaped / (len(STARTS) * n), wins


if __name__ == "__main__" and sys.argv[1] == "check":  # check "[p...]" N SEED0: held-out seeds per start
    p = np.array(eval(sys.argv[2])) if sys.argv[2] != "current" else get()
    n, seed0 = int(sys.argv[3]), int(sys.argv[4])
    for st in range(len(STARTS)):
        put(p)
        print(STARTS[st], sum(episode(st, seed0 + 1000 * st + k)[0] for k in range(n)), "/", n, flush=True)
elif __name__ == "__main__":
    rng = np.random.default_rng(int(sys.argv[1]))
    iters = int(sys.argv[2])
    n = int(sys.argv[3]) if len(sys.argv) > 3 else 8
    lo = np.array([s[2] for s in SPACE], float)
    hi = np.array([s[3] for s in SPACE], float)
    best = get()
    best_sc, best_w = score(best, n)
    print("start", round(best_sc, 2), best_w, "/", n * len(STARTS), flush=True)
    for it in range(iters):
        sigma = 0.08 if rng.random() < 0.7 else 0.2
        p = np.clip(best + rng.normal(0, sigma, len(best)) * (hi - lo) * (rng.random(len(best)) < 0.4), lo, hi)
        sc, wins = score(p, n)
        if sc > best_sc:
            best, best_sc, best_w = p, sc, wins
            print(it, round(sc, 2), wins, "/", n * len(STARTS), [round(float(v), 1) for v in p], flush=True)
    put(best)
    print("best", best_w, [(d, k, round(float(v), 1)) for (d, k, _, _), v in zip(SPACE, best)])
