"""CMA-ES of walk's planar gait (terminator2d) toward the human figures of issue 15 item 2.

    python tools/probes/walk2d_human_cma.py --generations 40 --popsize 10 --start FILE.json --out /tmp/w2d.json

Why a script beside ``stuntman tune``: the tuning objective scores labelled episodes (success, time,
speed); the human figures (cadence, step length, double support, trunk pitch, peak foot force) are
measured from a run's record (the loads audit's contact forces, replayed kinematics:
``stuntman.sim.motion_metrics`` through ``benchmarks/motion_quality.walk_figures``), which only
``stuntman.run`` produces. Candidate params reach the controllers by replacing
``stuntman.control.params.load_default`` for ``WalkParams`` in this process only (a probe; nothing in
the package is changed or written). Each candidate runs a walk probe (pool walk, step-to-stand, balance,
default; ``walk`` at 1 s, ``stop`` at ``STOP_T_S``, ``END_S`` long) on the default body and, if that one
walks and stops, on the small body of motion_quality (1.55 m, BMI 18.5, female), and minimises

    f = default body: 25 + 10 * (share of 6 s not walked) if it failed or did not hand over to
        step-to-stand (60 - ... if it never walked), plus sum_k hinge_k(figure_k)
        (each hinge: (distance outside the band / scale)^2, linear beyond 2 scales)
      + small body: 5 + 0.1 * (its score - 25) if it failed, else 0

with the bands of ``BANDS`` (inside issue 15's targets; the foot-force hinges times ``--force-weight``). ``scale_to_body`` is on in every candidate. It
writes the best candidate ({field path: value}, the score and its figures) to ``--out`` (never over an
existing file); the params file is written from it by hand with this command line as its provenance.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "benchmarks"))

STOP_T_S, END_S = 9.0, 14.0
FIELDS = {  # field path: (lo, hi)
    "walk_gait.lift[0]": (0.1, 0.8), "walk_gait.lift[2]": (0.0, 0.6),
    "walk_gait.strike[0]": (-0.2, 0.5), "walk_gait.strike[1]": (0.0, 2.0), "walk_gait.strike[2]": (-0.3, 0.6),
    "walk_gait.lift_knee_deg": (30, 80), "walk_gait.strike_knee_deg": (0, 15), "walk_gait.stance_knee_deg": (0, 25),
    "walk_gait.stance_ankle_deg": (-5, 15), "walk_gait.lean_deg": (-2, 8),
    "transfer_pushoff_cop_frac": (0.0, 1.0), "transfer_trail_knee_deg": (0, 50), "transfer_lead_knee_deg": (0, 20),
    "lead_knee_gain_scale": (0.1, 1.0), "transfer_load_frac": (0.4, 0.95), "transfer_max_s": (0.06, 0.3),
    "strike_pushoff_cop_frac": (0.0, 1.0),
    "torso_kp_nm_per_rad": (400, 1600), "torso_kv_nm_s_per_rad": (30, 160),
    "swing_knee_gains_per_nm[0]": (0.4, 2.0), "swing_knee_gains_per_nm[1]": (0.05, 0.2),
    "swing_ankle_gains_per_nm[0]": (0.5, 3.0), "swing_ankle_gains_per_nm[1]": (0.02, 0.15),
    "strike_swing_ankle_deg": (0.0, 25.0), "land_height_m": (0.0, 0.1),
    "speed_gain": (0.0, 1.0), "speed_lean_deg_per_m_s": (0.0, 12.0), "speed_pushoff_per_m_s": (0.0, 1.0),
    "speed_theta_rad_per_m_s": (-0.3, 0.3),
    "swing_hip_gains_per_nm[0]": (0.6, 2.5), "swing_hip_gains_per_nm[1]": (0.03, 0.2),
    "heel_rise_ankle_deg": (6.0, 19.0), "heel_rise_ramp_deg": (0.5, 12.0), "land_speed_m_s": (0.0, 0.6),
    "speed_u_max_m_s": (0.2, 1.5),
}
# figure: (lo, hi, scale, weight)
BANDS = {"speed": (1.22, 1.38, 0.15, 1.0), "cadence_steps_s": (1.75, 2.05, 0.25, 1.0),
         "step_per_height": (0.36, 0.46, 0.04, 1.0), "double_support": (0.14, 1.0, 0.04, 1.0),
         "trunk_pitch_deg": (-5.0, 5.0, 3.0, 1.0), "step_peak_bw": (0.0, 1.4, 0.5, 1.0),
         "peak_foot_bw": (0.0, 1.5, 1.0, 0.3)}
_OVERRIDE: dict = {}


def _install_loader() -> None:
    """Candidate params for ``WalkParams`` via ``load_default`` (this process only)."""
    import stuntman.control.params as P
    from stuntman.controllers.gait import walk_planar as W
    from stuntman.tuning.spec import set_path

    orig = P.load_default

    def load(cls):
        base = orig(cls)
        if cls.params_cls is W.WalkParams:
            for k, v in _OVERRIDE.items():
                base = set_path(base, k, v)
        return base

    P.load_default = load


def figures(ovr: dict, body: str = "default", script: list[str] | None = None) -> dict:
    """motion_quality's walk figures of one walk probe with the candidate ``ovr``."""
    import motion_quality as MQ

    import stuntman
    from stuntman.scenarios.base import Scenario
    from stuntman.sim.world import CharacterConfig

    _OVERRIDE.clear()
    _OVERRIDE.update(ovr)
    b = MQ.BODIES[body]
    sc = Scenario(name="walk-probe", description="walk probe", characters=[CharacterConfig("terminator2d", "c0")],
                  duration_s=END_S, pools={"c0": ["walk", "step-to-stand", "balance", "default"]},
                  script=script or ["1.0 walk", f"{STOP_T_S} stop"])
    r = stuntman.run(sc, seed=0, write=False, params=dict(b))
    f = MQ.walk_figures(r, float(b.get("height", MQ.DEFAULT_HEIGHT_M)))
    if f.get("step_length_m") is not None:
        f["step_per_height"] = f["step_length_m"] / f["height_m"]
    f["sequence"] = r.sequence()
    f["failures"] = [(e["t"], e["reason"]) for e in r.events if e["event"] == "failure"]
    return f


def _hinge(v, lo, hi, sc) -> float:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return 4.0
    q = max(lo - v, v - hi, 0.0) / sc
    return q * q if q <= 2.0 else 4.0 + 2.0 * (q - 2.0)


FORCE_FIGURES = ("step_peak_bw", "peak_foot_bw")


def score_body(f: dict, force_weight: float = 1.0) -> float:
    if "speed" not in f:
        t_fail = f["failures"][0][0] if f["failures"] else 1.0
        return 60.0 - 10.0 * min(1.0, (t_fail - 1.0) / 6.0)
    s = 0.0
    if f["failures"] or "step-to-stand" not in f["sequence"]:
        s += 25.0 + 10.0 * max(0.0, 1.0 - (f["window"][1] - f["window"][0]) / 6.0)
    return s + sum(w * (force_weight if k in FORCE_FIGURES else 1.0) * _hinge(f.get(k), lo, hi, sc)
                   for k, (lo, hi, sc, w) in BANDS.items())


def score(ovr: dict, force_weight: float = 1.0) -> tuple[float, dict, dict]:
    f0 = figures(ovr, "default")
    s0 = score_body(f0, force_weight)
    if s0 >= 25.0:
        return s0 + 30.0, f0, {}
    f1 = figures(ovr, "small")
    s1 = score_body(f1)
    return s0 + (0.0 if s1 < 25.0 else 5.0 + 0.1 * (s1 - 25.0)), f0, f1


SPEED_BANDS = {"slow": (0.7, 0.9), "normal": (1.2, 1.4), "fast": (1.7, 1.9)}  # m/s (issue 15: ~0.8/1.3/1.8)
SPEED_WINDOW_S = (5.0, 11.0)


def command_speeds(ovr: dict) -> dict:
    """Steady COM speed (m/s, over SPEED_WINDOW_S) of ``1.0 walk NAME`` for each name of SPEED_BANDS (default
    body, seed 0), the mean trunk pitch (deg) and the first failure (or None) of each."""
    import stuntman
    from stuntman.scenarios.base import Scenario
    from stuntman.sim.world import CharacterConfig

    _OVERRIDE.clear()
    _OVERRIDE.update(ovr)
    out = {}
    for name in SPEED_BANDS:
        sc = Scenario(name="walk-probe", description="walk probe", characters=[CharacterConfig("terminator2d", "c0")],
                      duration_s=SPEED_WINDOW_S[1], pools={"c0": ["walk", "step-to-stand", "balance", "default"]},
                      script=[f"1.0 walk {name}"])
        r = stuntman.run(sc, seed=0, write=False)
        t = r.trajectory["time"]
        com = r.trajectory["com_c0"]
        i0 = int(np.searchsorted(t, SPEED_WINDOW_S[0]))
        fail = next(((e["t"], e["reason"]) for e in r.events if e["event"] == "failure"), None)
        out[name] = {"speed": float((com[-1, 0] - com[i0, 0]) / (t[-1] - t[i0])), "failure": fail}
    return out


def score_speeds(ovr: dict) -> tuple[float, dict]:
    """Hinge (scale 0.1 m/s) of each command's steady speed outside its SPEED_BANDS band; 25 per failure."""
    f = command_speeds(ovr)
    s = 0.0
    for name, (lo, hi) in SPEED_BANDS.items():
        s += 25.0 if f[name]["failure"] else _hinge(f[name]["speed"], lo, hi, 0.1)
    return s, f


def _brief(f: dict) -> str:
    if "speed" not in f:
        return f"no steady walk {f.get('failures', [])[:1]}"
    return (f"{f['speed']:.2f} m/s, {f['cadence_steps_s']:.2f} steps/s, step/h {f.get('step_per_height', float('nan')):.3f}, "
            f"ds {100 * (f['double_support'] or 0):.1f} %, pitch {f['trunk_pitch_deg']:.1f} deg, "
            f"{f['step_peak_bw']:.2f} / {f['peak_foot_bw']:.2f} BW, {' > '.join(f['sequence'])}")


def main(argv=None) -> int:
    import cma

    from stuntman.controllers.gait import walk_planar as W
    from stuntman.control.params import load_default
    from stuntman.tuning.spec import get_path

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--generations", type=int, default=40)
    ap.add_argument("--popsize", type=int, default=10)
    ap.add_argument("--sigma0", type=float, default=0.15)
    ap.add_argument("--seed", type=int, default=3)
    ap.add_argument("--force-weight", type=float, default=1.0, help="weight of the foot-force hinges (times BANDS')")
    ap.add_argument("--start", help="JSON with {'params': {field path: value}} to start from (else the params file)")
    ap.add_argument("--only", help="comma-separated field paths of FIELDS to search (the others stay at the start)")
    ap.add_argument("--speed-commands", action="store_true",
                    help="score the steady speeds of 'walk slow|normal|fast' against SPEED_BANDS instead")
    ap.add_argument("--out", required=True)
    a = ap.parse_args(argv)
    out = Path(a.out)
    if out.exists():
        print(f"error: {out} exists; give another --out", file=sys.stderr)
        return 2
    base = load_default(W.Walk)
    x = {k: float(get_path(base, k)) for k in FIELDS}
    if a.start:
        x.update({k: v for k, v in json.loads(Path(a.start).read_text())["params"].items() if k in FIELDS})
    _install_loader()
    fields = dict(FIELDS)
    if a.only:
        keep = a.only.split(",")
        bad = [k for k in keep if k not in FIELDS]
        if bad:
            print(f"error: unknown --only field(s) {', '.join(bad)}; choose from {', '.join(FIELDS)}", file=sys.stderr)
            return 2
        fields = {k: FIELDS[k] for k in keep}
    fixed = {k: v for k, v in x.items() if k not in fields}
    lo = np.array([fields[k][0] for k in fields])
    hi = np.array([fields[k][1] for k in fields])
    x0 = np.clip([(x[k] - fields[k][0]) / (fields[k][1] - fields[k][0]) for k in fields], 0.0, 1.0)
    es = cma.CMAEvolutionStrategy(list(x0), a.sigma0, {"bounds": [0, 1], "popsize": a.popsize, "seed": a.seed,
                                                       "verbose": -9})
    best = None
    for g in range(a.generations):
        xs = es.ask()
        fs = []
        for xi in xs:
            ovr = dict(fixed)
            ovr.update({k: float(lo[i] + xi[i] * (hi[i] - lo[i])) for i, k in enumerate(fields)})
            ovr["scale_to_body"] = True
            if a.speed_commands:
                s, f0 = score_speeds(ovr)
                f1 = {}
            else:
                s, f0, f1 = score(ovr, a.force_weight)
            fs.append(s)
            if best is None or s < best["score"]:
                best = {"score": s, "generation": g, "params": ovr,
                        "figures": {b: {k: v for k, v in f.items() if k not in ("window",)} for b, f in
                                    (("default", f0), ("small", f1))}}
                print(f"gen {g}: best {s:.3f}\n  default: {f0 if a.speed_commands else _brief(f0)}\n"
                      f"  small: {_brief(f1) if f1 else '-'}", flush=True)
        es.tell(xs, fs)
        print(f"gen {g}: min {min(fs):.3f} median {np.median(fs):.3f} ({time.strftime('%H:%M:%S')})", flush=True)
    best["command"] = " ".join(["python tools/probes/walk2d_human_cma.py"] + (argv or sys.argv[1:]))
    out.write_text(json.dumps(best, indent=1, default=str))
    return 0


if __name__ == "__main__":
    sys.exit(main())
