"""CMA-ES of walk's 3D gait (skeleton3d) toward the human figures of issue 15 item 2, scored by motion_quality.

    python tools/probes/walk3d_human_cma.py --generations 12 --popsize 8 --workers 2 --out /tmp/walk3d-human.json

Why a script beside ``stuntman tune``: the tuning objective scores labelled episodes (success, time,
speed, drift); the human figures (cadence, step width, double support, trunk pitch, foot force) are
measured from a run's record (contact sensors, replayed kinematics: ``stuntman.sim.motion_metrics``), which
only ``stuntman.run`` produces. This script runs a short walk-3d (``walk`` at 1 s, ``stop`` at
``STOP_T_S``, standing to ``END_S``) with the torque-velocity limits and the damped floor on and off, measures
the steady gait with ``motion_quality.walk_figures`` and minimises

    f = mean over EPISODES of: 30 * (not balance -> walk -> balance) - (fraction of the walk window walked,
        failures only) + sum_k w_k * hinge_k(figure_k)   (each hinge: distance outside the target band / scale)

(each candidate's episodes: ``EPISODES``) over the fields in ``FIELDS`` (bounds as the walk-3d-gait spec where they overlap). It writes the best
candidate's params (the fields that differ from the file it started from) and its figures as JSON to
``--out`` (never over an existing file); the controller's params file is written from it by hand with
this command line as its provenance.

What it found (2026-12-21, default body, 5-18 generations of 8, on the shared 2-core machine): the walk-3d
gait sits in a narrow basin. Scored on one seed with the flags on, the best candidates trade speed for
an upright trunk (cadence 2.40, trunk 8 deg, 0.62 m/s, width 0.19 m) and then fall in the longer
walk-3d or with the flags off; scored on two episodes (flags on and off, the full 20 s walk) no candidate
in 5 generations beat the start (almost every sample fell in one of the two). A narrower step (swing
thigh coronal theta_0 -0.04 rad: width 0.15 m, double support 14.5 %) holds on seeds 0 and 1 with the
flags on but falls within 10 steps with them off. A toe-off target offset on the stance ankle in
STRIKE did not move the sensed ankle (the loaded ankle does not track its target), so it was dropped.
By hand (walk-3d, flags on, seeds 0 and 1 alike): lean_deg 6, brake_lean_deg 8, strike theta_0 -0.2 rad,
torso_kp/kv 1500/150 and lateral theta_0 -0.04 rad walk and stop into balance with the trunk at 7.8 deg
and steps 0.14 m wide, but slower (0.67 m/s), quicker (2.93 steps/s), with 9.4 % double support and
2.97 BW; without the torque-velocity limits (either floor) the same gait falls within 10 steps, so it
is not the default. Cadence (the steps stay 0.25-0.35 m at 2.4-2.9 steps/s) did not move toward
1.7-2.1 steps/s in any gait that held: the pose-control state machine strikes as soon as the swing
foot touches (about 0.1 s after LIFT), and a longer LIFT falls.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))  # motion_quality

STOP_T_S = 20.0  # as walk-3d: a gait must last the whole walk and stop
END_S = 26.0
# each candidate runs these (seed, scenario overrides) and scores their mean: the flags on (the coming
# default) and off (the gait must still walk without them)
EPISODES = ((0, {"torque_velocity": 1, "floor_contact": "damped"}), (1, {}))
FAIL_PENALTY = 30.0  # above any walking candidate's hinge sum: a gait that stops into balance comes first
FLAGS = {"torque_velocity": 1, "floor_contact": "damped"}
FIELDS = {  # path: (lo, hi)
    "walk_gait.lift[0]": (0.0, 1.0), "walk_gait.lift[2]": (-0.5, 1.0),
    "walk_gait.strike[0]": (-0.5, 0.5), "walk_gait.strike[1]": (0.0, 4.0), "walk_gait.strike[2]": (-0.5, 1.0),
    "walk_gait.lateral[0]": (-0.2, 0.3), "walk_gait.lateral[1]": (0.0, 3.0), "walk_gait.lateral[2]": (-0.5, 1.5),
    "walk_gait.lift_knee_deg": (20.0, 90.0), "walk_gait.stance_knee_deg": (0.0, 25.0),
    "walk_gait.stance_ankle_deg": (-10.0, 15.0), "walk_gait.lean_deg": (-5.0, 20.0),
    "walk_gait.t_lift_s": (0.15, 0.5), "t_step_min_s": (0.15, 0.5), "brake_lean_deg": (-5.0, 20.0),
    "torso_kp_nm_per_rad": (400.0, 2000.0), "torso_kv_nm_s_per_rad": (40.0, 200.0),
}
# (figure, lo, hi, scale, weight): the targets at the normal command
TERMS = (("speed", 1.2, 1.4, 0.2, 1.0), ("cadence_steps_s", 1.7, 2.1, 0.3, 1.0),
         ("step_width_m", None, 0.15, 0.05, 1.0), ("double_support", 0.12, None, 0.05, 1.0),
         ("trunk_pitch_deg", -6.0, 6.0, 4.0, 1.0), ("step_peak_bw", None, 1.5, 0.5, 0.5),
         ("step_length_m", 0.41 * 1.74 * 0.85, 0.41 * 1.74 * 1.15, 0.1, 0.5))


def _scenario():
    from stuntman.scenarios.base import Scenario
    from stuntman.sim.world import CharacterConfig

    return Scenario(name="walk3d-human-cma", description="walk-3d, shortened",
                    characters=[CharacterConfig(kind="skeleton3d", name="c0")], duration_s=END_S,
                    pools={"c0": ["balance", "walk", "default"]}, script=["1.0 walk", f"{STOP_T_S} stop"])


def evaluate(values: dict, seed: int = 0, flags: dict | None = None) -> tuple[float, dict]:
    import motion_quality as M
    import stuntman
    from stuntman.control.params import load_default
    from stuntman.controllers.gait import walk_skeleton as W
    from stuntman.tuning.spec import set_path

    p = load_default(W.Walk3D)
    for k, v in values.items():
        p = set_path(p, k, v)
    orig = W.Walk3D.__init__

    def init(self, info, params=None):
        orig(self, info, p if params is None else params)

    W.Walk3D.__init__ = init
    try:
        r = stuntman.run(_scenario(), seed=seed, write=False, params=dict(FLAGS if flags is None else flags))
    finally:
        W.Walk3D.__init__ = orig
    ok = r.sequence() == ["balance", "walk", "balance"]
    f = M.walk_figures(r, 1.74)
    score = 0.0 if ok else FAIL_PENALTY
    if not f or f.get("speed") is None:
        return score + FAIL_PENALTY, {"ok": ok}
    if not ok:
        w0, w1, _ = f["window"]
        score -= min(1.0, (w1 - w0) / (STOP_T_S - 1.0 - M.WALK_SKIP_S))
    for k, lo, hi, sc, w in TERMS:
        v = f.get(k)
        if v is None:
            score += 5 * w
            continue
        d = (lo - v if lo is not None and v < lo else 0.0) + (v - hi if hi is not None and v > hi else 0.0)
        score += w * d / sc
    keep = {k: (round(v, 4) if isinstance(v, float) else v) for k, v in f.items() if k != "window"}
    return score, {"ok": ok, **keep}


def _task(args):
    x, seed = args
    vals = {k: lo + float(np.clip(xi, 0, 1)) * (hi - lo) for (k, (lo, hi)), xi in zip(FIELDS.items(), x)}
    res = [evaluate(vals, sd, fl) for sd, fl in EPISODES]
    return float(np.mean([r[0] for r in res])), [r[1] for r in res], vals


def write_params(result: Path, path: Path) -> int:
    """The controller params file (``control.params`` format, with provenance) from a search result."""
    import datetime

    from stuntman.control.params import load_default, write_params_file
    from stuntman.controllers.gait import walk_skeleton as W
    from stuntman.tuning.search import git_commit
    from stuntman.tuning.spec import set_path

    res = json.loads(result.read_text())
    p = load_default(W.Walk3D)
    for k, v in res["params"].items():
        p = set_path(p, k, v)
    prov = {"command": res["command"], "git_commit": git_commit(),
            "objective": {"f": "30 * (not balance -> walk -> balance) + sum w * (distance outside target) / scale",
                          "terms (figure, lo, hi, scale, weight)": res["objective"]["terms"],
                          "measured by": "benchmarks/motion_quality.walk_figures (steady gait, 2 s after walk)"},
            "distribution": {"scenario": f"walk-3d shortened (walk 1 s, stop {res['objective']['stop_t_s']} s, "
                                         f"end {END_S} s)", "episodes (seed, overrides)": res["objective"].get("episodes", [[0, res["objective"]["flags"]]]),
                             "body": "default (1.74 m, 73 kg, male)"},
            "seeds": {"cma": res["seed"], "run": [e[0] for e in res["objective"].get("episodes", [[0]])]},
            "budget": {"generations": res["generations"], "popsize": res["popsize"]},
            "score": {"f": res["score"], "figures": res["figures"]},
            "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")}
    write_params_file(path, "walk", p, prov)
    print(f"wrote {path}")
    return 0


def main(argv=None) -> int:
    import cma

    from stuntman.control.params import load_default
    from stuntman.controllers.gait import walk_skeleton as W
    from stuntman.tuning.spec import get_path

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--generations", type=int, default=12)
    ap.add_argument("--popsize", type=int, default=8)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--sigma0", type=float, default=0.08)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument("--write-params", nargs=2, type=Path, metavar=("RESULT", "PARAMS_FILE"), default=None,
                    help="write the controller params file PARAMS_FILE from an earlier --out RESULT (no search)")
    ap.add_argument("--start", type=Path, default=None, help="start from the params of an earlier --out file")
    a = ap.parse_args(argv)
    if a.write_params is not None:
        return write_params(*a.write_params)
    if a.out is None:
        print("error: give --out (where the search result goes) or --write-params", file=sys.stderr)
        return 2
    if a.out.exists():
        print(f"error: {a.out} exists; not overwriting", file=sys.stderr)
        return 2
    p0 = load_default(W.Walk3D)
    start = json.loads(a.start.read_text())["params"] if a.start else {}
    x0 = [(start.get(k, get_path(p0, k)) - lo) / (hi - lo) for k, (lo, hi) in FIELDS.items()]
    es = cma.CMAEvolutionStrategy(x0, a.sigma0, {"popsize": a.popsize, "seed": a.seed, "bounds": [0, 1],
                                                 "verbose": -9})
    best = (float("inf"), None, None)
    t0 = time.time()
    with ProcessPoolExecutor(a.workers) as ex:
        s0, f0, v0 = _task((x0, 0))
        best = (s0, f0, v0)
        print(f"start f={s0:.3f} {f0}", flush=True)
        for g in range(a.generations):
            xs = es.ask()
            res = list(ex.map(_task, [(x, 0) for x in xs]))
            es.tell(xs, [r[0] for r in res])
            gb = min(res, key=lambda r: r[0])
            if gb[0] < best[0]:
                best = gb
            print(f"gen {g} best {gb[0]:.3f} overall {best[0]:.3f} ({time.time() - t0:.0f} s) {gb[1]}", flush=True)
    a.out.write_text(json.dumps({"command": " ".join(["python", "tools/probes/walk3d_human_cma.py", *sys.argv[1:]]),
                                 "score": best[0], "figures": best[1], "params": best[2],
                                 "objective": {"terms": TERMS, "flags": FLAGS, "episodes": EPISODES, "stop_t_s": STOP_T_S},
                                 "generations": a.generations, "popsize": a.popsize, "seed": a.seed}, indent=1))
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
