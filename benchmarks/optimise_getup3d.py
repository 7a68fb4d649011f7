"""CMA-ES over the keyframes of the 3D get-up controllers (``stuntman.controllers.getup3d``).

Usage::

    .venv/bin/python benchmarks/optimise_getup3d.py rollover --gens 25 --pop 12 --seeds 3
    .venv/bin/python benchmarks/optimise_getup3d.py trace rollover --seed 0
    .venv/bin/python benchmarks/optimise_getup3d.py allfours --gens 20 --pop 12 --seeds 3
    MUJOCO_GL=egl .venv/bin/python benchmarks/optimise_getup3d.py snap prone-to-standing --times 2,2.5,3

(The squat route of ``prone-to-standing`` after all fours: ``benchmarks/getup3d_squat_probe.py``; an earlier
half-kneel "lunge" route and its optimiser were removed: it never got past planting the front foot.)

Each candidate is scored by episodes like ``stuntman evaluate`` (the controller's nominal start, 0.3 s of
the paper's perturbation process, then the controller until its post-conditions hold, its expected
performance fails or its horizon passes) over several seeds: +100 per success, minus a shaped distance
to the post-condition otherwise. The printed best keyframes are pasted into the controller module as
named constants. Bounded on purpose (a few hundred episodes): the machine is shared.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import time

import mujoco
import numpy as np

from stuntman.control.actuation import ActuatorBank
from stuntman.controllers import getup3d as G
from stuntman.learn.episode import CONTROL_DT_S, TIMESTEP_STEPS, HoldPose, PerturbationBounds
from stuntman.sim.perturb import Perturbations, Push
from stuntman.sim.sensors import SensorSuite
from stuntman.sim.world import World

_WORLDS: dict = {}


def _world(cls):
    key = cls.name, getattr(cls, "variant", None)
    if key not in _WORLDS:
        v = getattr(cls, "variant", None)
        spec = cls.nominal_start("skeleton3d") if v is None else cls.start_variants("skeleton3d")[v]
        cfg = dataclasses.replace(spec.character, name="c0")
        _WORLDS[key] = (World([cfg], spec.props), spec, cfg)
    return _WORLDS[key]


def episode(cls, seed: int, bounds=PerturbationBounds(), trace=None, horizon=None, score_fn=None):
    """One perturbed episode of controller class ``cls``; returns (success, score, reason, t)."""
    world, spec, cfg = _world(cls)
    rng = np.random.default_rng(seed)
    world.reset(rng)
    m, d = world.model, world.data
    ch = world.characters[0]
    suite = SensorSuite(world)
    bank = ActuatorBank(m, d, ch)
    perturb = Perturbations(world)
    offsets = rng.uniform(-bounds.target_offset_rad, bounds.target_offset_rad, size=ch.nu)
    hold = HoldPose(ch.info, spec.hold_pose or cfg.pose, offsets)
    mag = float(rng.uniform(0.0, bounds.force_max_n))
    direction = float(rng.uniform(-180.0, 180.0))
    s = suite.update()[0]
    if mag > 0:
        perturb.add_push(Push("c0", 0.0, mag, direction, bounds.duration_s), s.heading)

    def tick(src):
        perturb.apply(float(d.time))
        bank.apply(src.step(suite.sensors[0]))
        mujoco.mj_step(m, d, TIMESTEP_STEPS)

    for _ in range(int(round(bounds.duration_s / CONTROL_DT_S))):
        suite.update()
        tick(hold)
    s = suite.update()[0]
    t0 = s.t
    ctrl = cls(ch.info)
    ctrl.goal = spec.goal
    ctrl.on_activate(s)
    horizon = horizon or cls.eval_horizon_s
    best = -1e9
    ok, reason = False, "horizon"
    while True:
        el = s.t - t0
        if score_fn is not None:
            best = max(best, score_fn(s, ctrl))
        if trace is not None and (trace is not show or int(round(el / CONTROL_DT_S)) % 5 == 0):
            trace(s, ctrl, el)
        if not ctrl.expected_performance(s, el):
            reason = ctrl.why_failed(s, el)
            break
        if ctrl.postconditions(s):
            ok, reason = True, "post"
            break
        if el >= horizon:
            break
        tick(ctrl)
        s = suite.update()[0]
        if not np.isfinite(d.qpos).all():
            reason = "unstable"
            break
    return ok, best, reason, s.t - t0


def show(s, ctrl, el):
    bodies = [s.character.body_names[i] for i in np.flatnonzero(s.body_contact)]
    print(f"{el:5.2f} {ctrl.phase:>8} fz={s.trunk_fwd[2]:+.2f} tilt={math.degrees(s.trunk_tilt):5.1f} "
          f"pel={s.pelvis_height:.2f} head={s.head_height:.2f} com={np.round(s.com, 2)} v={s.com_speed:.2f} "
          f"{s.orientation} {','.join(bodies)}")


# --- parameter vectors -------------------------------------------------------------------------------------
def flatten(dicts):
    keys, x = [], []
    for di, dct in enumerate(dicts):
        for k in sorted(dct):
            keys.append((di, k))
            x.append(dct[k])
    return keys, np.array(x, float)


def unflatten(keys, x, dicts):
    for (di, k), v in zip(keys, x):
        dicts[di][k] = float(v)


def cma(f, x0, sigma, gens, pop, seed=0, log=print):
    """A compact (mu/mu_w, lambda) CMA-ES (Hansen's tutorial, rank-one + rank-mu updates), minimising f."""
    rng = np.random.default_rng(seed)
    n = len(x0)
    mu = pop // 2
    w = np.log(mu + 0.5) - np.log(np.arange(1, mu + 1))
    w /= w.sum()
    mueff = 1.0 / np.sum(w ** 2)
    cc = (4 + mueff / n) / (n + 4 + 2 * mueff / n)
    cs = (mueff + 2) / (n + mueff + 5)
    c1 = 2 / ((n + 1.3) ** 2 + mueff)
    cmu = min(1 - c1, 2 * (mueff - 2 + 1 / mueff) / ((n + 2) ** 2 + mueff))
    damps = 1 + 2 * max(0, math.sqrt((mueff - 1) / (n + 1)) - 1) + cs
    chin = math.sqrt(n) * (1 - 1 / (4 * n) + 1 / (21 * n * n))
    m = np.array(x0, float)
    Cm = np.eye(n)
    ps, pc = np.zeros(n), np.zeros(n)
    best_x, best_f = m.copy(), f(m)
    log(f"gen 0 f(x0)={best_f:.2f}")
    for g in range(1, gens + 1):
        vals, evecs = np.linalg.eigh(Cm)
        D = np.sqrt(np.maximum(vals, 1e-20))
        B = evecs
        z = rng.standard_normal((pop, n))
        y = z @ (B * D).T
        X = m + sigma * y
        F = np.array([f(x) for x in X])
        order = np.argsort(F)
        if F[order[0]] < best_f:
            best_f, best_x = float(F[order[0]]), X[order[0]].copy()
        yw = w @ y[order[:mu]]
        m = m + sigma * yw
        Cinvsq = B @ np.diag(1 / D) @ B.T
        ps = (1 - cs) * ps + math.sqrt(cs * (2 - cs) * mueff) * (Cinvsq @ yw)
        hs = np.linalg.norm(ps) / math.sqrt(1 - (1 - cs) ** (2 * g)) < (1.4 + 2 / (n + 1)) * chin
        pc = (1 - cc) * pc + hs * math.sqrt(cc * (2 - cc) * mueff) * yw
        ymu = y[order[:mu]]
        Cm = ((1 - c1 - cmu) * Cm + c1 * (np.outer(pc, pc) + (1 - hs) * cc * (2 - cc) * Cm)
              + cmu * (ymu.T * w) @ ymu)
        sigma *= math.exp((cs / damps) * (np.linalg.norm(ps) / chin - 1))
        log(f"gen {g} best={F[order[0]]:.2f} median={np.median(F):.2f} overall={best_f:.2f} sigma={sigma:.3f}")
    return best_x, best_f


def evaluate_params(cls, seeds, bounds=PerturbationBounds(), score_fn=None):
    tot, n_ok = 0.0, 0
    for sd in seeds:
        ok, best, reason, t = episode(cls, sd, bounds, score_fn=score_fn)
        n_ok += ok
        tot += 100.0 if ok else best
    return tot / len(seeds), n_ok


# --- rollover -----------------------------------------------------------------------------------------------
def rollover_score(s, ctrl):
    # shaped: how far the trunk turned (fz from +1 to -1) and, once prone, how straight and slow
    sc = 20.0 * (1.0 - float(s.trunk_fwd[2]))
    if s.orientation == "prone":
        sc += 10.0 * G._straight(s) + 10.0 * max(0.0, 1.0 - s.com_speed)
    return sc


def opt_rollover(args):
    dicts = [G.ROLL_COIL_DEG, G.ROLL_PREP_DEG, G.ROLL_OVER_DEG]
    keys, x0 = flatten(dicts)
    seeds = list(range(100, 100 + args.seeds))

    def f(x):
        unflatten(keys, x, dicts)
        sc, n_ok = evaluate_params(G.Rollover, seeds, score_fn=rollover_score)
        return -sc

    t = time.time()
    xb, fb = cma(f, x0, args.sigma, args.gens, args.pop)
    unflatten(keys, xb, dicts)
    print(f"best {fb:.2f} in {time.time() - t:.0f} s")
    for name, dct in zip(("ROLL_COIL_DEG", "ROLL_PREP_DEG", "ROLL_OVER_DEG"), dicts):
        print(name, "=", json.dumps({k: round(v, 1) for k, v in dct.items()}))


def snapshot(cls, seed, times, path, bounds=PerturbationBounds()):
    """Render the episode at the given controller times (s) into one PNG strip (for looking at the motion)."""
    import os
    os.environ.setdefault("MUJOCO_GL", "egl")
    import imageio.v3 as iio
    world, spec, cfg = _world(cls)
    frames = []
    r = mujoco.Renderer(world.model, 320, 400)
    cam = mujoco.MjvCamera()
    cam.distance, cam.elevation, cam.azimuth = 3.2, -20.0, 120.0
    pending = sorted(times)

    def tr(s, ctrl, el):
        while pending and el >= pending[0] - 1e-9:
            pending.pop(0)
            cam.lookat[:] = [float(s.com[0]), float(s.com[1]), 0.4]
            r.update_scene(world.data, cam)
            frames.append(r.render().copy())
    out = episode(cls, seed, bounds, trace=tr)
    if frames:
        iio.imwrite(path, np.concatenate(frames, axis=1))
    return out


# --- prone-to-standing, part 1: prone -> hands and knees ---------------------------------------------------
PHASE_RANK = {"hands": 0, "push": 1, "hold": 2, "tuck": 2}


def push_score(s, ctrl):
    sc = 25.0 * PHASE_RANK.get(ctrl.phase, 2) + 20.0 * min(s.pelvis_height, 0.5 if ctrl.phase == "push" else 0.8)
    if G._trunk_down(s):
        sc -= 10.0
    if ctrl.phase == "push":
        sc += 4.0 * (G._body(s, "shank_l") + G._body(s, "shank_r") + s.hand_contact["l"] + s.hand_contact["r"])
    return sc


def opt_push(args):
    """Stage 1 (prone -> all fours): CMA-ES over the hands and push keyframes, scored by
    prone-to-all-fours' post-condition (+150) or the shaped progress ``push_score``."""
    cls = G.ProneToAllFours
    dicts = [G.PTS_HANDS_DEG, G.PTS_PUSH_DEG]
    keys, x0 = flatten(dicts)
    seeds = list(range(args.first_seed, args.first_seed + args.seeds))

    def f(x):
        unflatten(keys, x, dicts)
        tot = 0.0
        for sd in seeds:
            ok, best, reason, t = episode(cls, sd, score_fn=push_score, horizon=6.0)
            tot += 150.0 if ok else best
        return -tot / len(seeds)

    t = time.time()
    xb, fb = cma(f, x0, args.sigma, args.gens, args.pop)
    unflatten(keys, xb, dicts)
    print(f"best {fb:.2f} in {time.time() - t:.0f} s")
    for name, dct in zip(("PTS_HANDS_DEG", "PTS_PUSH_DEG"), dicts):
        print(name, "=", json.dumps({k: round(v, 1) for k, v in dct.items()}))


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("what")
    ap.add_argument("name", nargs="?")
    ap.add_argument("--gens", type=int, default=20)
    ap.add_argument("--pop", type=int, default=12)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--sigma", type=float, default=15.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--first-seed", type=int, default=200)
    ap.add_argument("--times", default="0,0.5,1,1.5,2,3")
    ap.add_argument("--horizon", type=float, default=7.0)
    args = ap.parse_args(argv)
    if args.what == "trace":
        cls = {"rollover": G.Rollover, "prone-to-standing": G.ProneToStanding, }[args.name]
        print(episode(cls, args.seed, trace=show))
    elif args.what == "snap":
        cls = {"rollover": G.Rollover, "prone-to-standing": G.ProneToStanding, }[args.name]
        print(snapshot(cls, args.seed, [float(t) for t in args.times.split(",")], "/tmp/snap.png"))
    elif args.what == "rollover":
        opt_rollover(args)
    elif args.what in ("push", "allfours"):
        opt_push(args)


if __name__ == "__main__":
    main()

