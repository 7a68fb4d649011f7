"""CMA-ES over the kip's keyframes and triggers (stuntman.controllers.kip3d).

Scores each candidate over a few perturbed nominal starts (``learn.episode.PerturbedStart``) by success plus
shaped terms: how far the FSM got, the pelvis height reached after the kick, the COM over the feet at the
landing and the final standing height. Writes the best parameters to ``--out`` (JSON) for pasting into the
controller's tables. One process, bounded by ``--gens`` x ``--pop`` x ``--seeds`` episodes.
"""
from __future__ import annotations

import argparse
import json
import os
import math
import sys
import time

import numpy as np

import stuntman.controllers.kip3d as K
from stuntman.learn.episode import PerturbationBounds, PerturbedStart, run_until_labelled

# (table, joint, lo, hi) for keyframe angles, or (None, constant, lo, hi) for scalars
SPACE = [
    ("LAND_DEG", "hip_flexion", 0, 125), ("LAND_DEG", "knee_flexion", 40, 140),
    ("LAND_DEG", "waist_flexion", -10, 80), ("LAND_DEG", "shoulder_flexion", 0, 180),
    ("SQUAT_DEG", "hip_flexion", 0, 125), ("SQUAT_DEG", "knee_flexion", 60, 140),
    ("SQUAT_DEG", "waist_flexion", -10, 80), ("SQUAT_DEG", "shoulder_flexion", 0, 180),
    (None, "LAND_FOOT_K", 0, 6), (None, "LAND_DX_REF_M", -0.05, 0.15), (None, "LAND_PHI_DEG", -30, 90),
    (None, "LAND_KP_PER_NM", 0.3, 4.0), (None, "TRUNK_K_HIP", 0, 3), (None, "HIP_KX", 0, 4),
]
PHASE_SCORE = {"ready": 0, "prep": 0, "kick": 1, "land": 2, "squat": 3, "rise": 4, "settle": 5}


def apply(x):
    for (tab, key, lo, hi), u in zip(SPACE, x):
        v = lo + (hi - lo) * float(np.clip(u, 0, 1))
        if tab is None:
            setattr(K, key, v)
        else:
            getattr(K, tab)[key] = round(v, 1)


def decode(x):
    out = {}
    for (tab, key, lo, hi), u in zip(SPACE, x):
        out[f"{tab}.{key}" if tab else key] = round(lo + (hi - lo) * float(np.clip(u, 0, 1)), 1)
    return out


def episode(seed, trace=False):
    ps = PerturbedStart("kip", "skeleton3d", np.random.default_rng(seed), PerturbationBounds())
    s = ps.s
    ctrl = K.Kip(ps.ch.info)
    ctrl.goal = ps.spec.goal
    pre = ctrl.preconditions(s, ctrl.goal) > 0
    ctrl.on_activate(s)
    stats = {"best_phase": 0, "pel_end": 0.0}

    def on_tick(c, s):
        stats["best_phase"] = max(stats["best_phase"], PHASE_SCORE[c.phase])
        stats["pel_end"] = float(s.pelvis_height)
        if trace and int(round(s.t / 0.02)) % int(os.environ.get("EVERY", 5)) == 0:
            print(f"t={s.t:.2f} {c.phase:6s} phi={c.phi_deg(s):6.1f} pel={s.pelvis_height:.2f} "
                  f"com={s.com[0]:.2f},{s.com[2]:.2f} v={s.com_vel[0]:.2f},{s.com_vel[2]:.2f} "
                  f"dx={c._com_fwd(s)[0]:.2f} m={s.support_margin:.2f} "
                  f"c={[s.character.body_names[i] for i in np.flatnonzero(s.body_contact)]}")

    try:
        label, reason = run_until_labelled(ctrl, s, ps._tick, lambda: ps.suite.update()[0], ctrl.eval_horizon_s,
                                           on_tick)
        ok = label > 0
        reason = "success" if ok else f"{reason} [{ctrl.phase}]"
    except FloatingPointError as e:
        ok, reason = False, f"unstable {e}"
    best_phase, pel_end = stats["best_phase"], stats["pel_end"]
    lm = ctrl.land_margin
    if ctrl.landed_clean:
        best_phase += (4.0 * min(1.0, ctrl.t_on_feet / 2.0) + 2.0 * math.exp(-ctrl.land_speed / 0.4)
                       + 3.0 * math.exp(-max(0.0, -ctrl.land_capture) / 0.05))
    score = ((10.0 if ok else 0.0) + 0.5 * min(best_phase, 2) + 3.0 * min(1.0, max(0.0, -ctrl.min_phi / 60.0))
             + (best_phase - 2 if ctrl.landed_clean else 0.0)) + 4.0 * min(ctrl.max_pelvis, 1.0) + 2.0 * pel_end
    if math.isfinite(lm) and ctrl.landed_clean:
        score += 2.0 * math.exp(-max(0.0, -lm) / 0.1)
    return score, ok, reason, pre


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--gens", type=int, default=20)
    ap.add_argument("--pop", type=int, default=10)
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--sigma", type=float, default=0.2)
    ap.add_argument("--out", default="/tmp/kip_best.json")
    ap.add_argument("--init", default=None)
    ap.add_argument("--budget-s", type=float, default=600)
    a = ap.parse_args()
    n = len(SPACE)
    if a.init:
        d0 = json.load(open(a.init))["params"]
        x0 = []
        for tab, key, lo, hi in SPACE:
            k = f"{tab}.{key}" if tab else key
            v = d0[k] if k in d0 else (getattr(K, key) if tab is None else getattr(K, tab).get(key, 0.0))
            x0.append((v - lo) / (hi - lo))
        x0 = np.clip(np.array(x0), 0.02, 0.98)
    else:  # the controller's current tables
        x0 = []
        for tab, key, lo, hi in SPACE:
            v = getattr(K, key) if tab is None else getattr(K, tab).get(key, 0.0)
            x0.append((v - lo) / (hi - lo))
        x0 = np.clip(np.array(x0), 0, 1)
    base = {tab: dict(getattr(K, tab)) for tab in ("PREP_DEG", "KICK_DEG", "LAND_DEG", "RISE_MID_DEG", "SQUAT_DEG")}
    rng = np.random.default_rng(0)
    lam, mu = a.pop, a.pop // 2
    w = np.log(mu + 0.5) - np.log(np.arange(1, mu + 1)); w /= w.sum()
    mueff = 1 / np.sum(w ** 2)
    cc, cs = 4 / (n + 4), (mueff + 2) / (n + mueff + 5)
    c1 = 2 / ((n + 1.3) ** 2 + mueff); cmu = min(1 - c1, 2 * (mueff - 2 + 1 / mueff) / ((n + 2) ** 2 + mueff))
    ds = 1 + 2 * max(0, math.sqrt((mueff - 1) / (n + 1)) - 1) + cs
    chin = math.sqrt(n) * (1 - 1 / (4 * n) + 1 / (21 * n * n))
    m, sig, Cm = x0.copy(), a.sigma, np.eye(n)
    pc, psig = np.zeros(n), np.zeros(n)
    best = (-1e9, None)
    t_start = time.time()
    for g in range(a.gens):
        if time.time() - t_start > a.budget_s:
            break
        Dm, B = np.linalg.eigh(Cm); Dm = np.sqrt(np.maximum(Dm, 1e-12))
        zs = rng.standard_normal((lam, n))
        ys = zs @ np.diag(Dm) @ B.T
        xs = m + sig * ys
        fit = []
        for x in xs:
            apply(x)
            res = [episode(sd) for sd in range(a.seeds)]
            f = float(np.mean([r[0] for r in res]))
            fit.append(f)
            if f > best[0]:
                best = (f, x.copy(), [r[2] for r in res])
                json.dump({"score": f, "x": x.tolist(), "params": decode(x), "reasons": best[2]},
                          open(a.out, "w"), indent=1)
        for tab, d in base.items():
            getattr(K, tab).clear(); getattr(K, tab).update(d)
        order = np.argsort(fit)[::-1]
        print(f"gen {g} best {fit[order[0]]:.2f} mean {np.mean(fit):.2f} overall {best[0]:.2f} sig {sig:.3f} "
              f"{best[2]} t={time.time()-t_start:.0f}s", flush=True)
        yw = ys[order[:mu]].T @ w
        m = m + sig * yw
        Cih = B @ np.diag(1 / Dm) @ B.T
        psig = (1 - cs) * psig + math.sqrt(cs * (2 - cs) * mueff) * Cih @ yw
        hs = np.linalg.norm(psig) / math.sqrt(1 - (1 - cs) ** (2 * (g + 1))) / chin < 1.4 + 2 / (n + 1)
        pc = (1 - cc) * pc + hs * math.sqrt(cc * (2 - cc) * mueff) * yw
        Y = ys[order[:mu]]
        Cm = (1 - c1 - cmu) * Cm + c1 * np.outer(pc, pc) + cmu * (Y.T * w) @ Y
        sig *= math.exp((cs / ds) * (np.linalg.norm(psig) / chin - 1))
    print(json.dumps({"score": best[0], "params": decode(best[1])}, indent=1))


if __name__ == "__main__":
    if len(sys.argv) > 1 and sys.argv[1] == "trace":
        if len(sys.argv) > 2:
            for k, v in json.load(open(sys.argv[2]))["params"].items():
                if "." in k:
                    tab, key = k.split(".")
                    getattr(K, tab)[key] = v
                else:
                    setattr(K, k, v)
        print(episode(int(os.environ.get("SEED", 0)), trace=True))
    else:
        main()
