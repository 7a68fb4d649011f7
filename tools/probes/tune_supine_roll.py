"""CMA-ES over the reach of ``supine-to-standing``'s roll (``SupineToStandingParams.prep_deg`` / ``over_deg``:
entries that replace those of ``rollover``'s "prep" and "over" keyframes once the roll has stalled on the
back), scored over bodies with and without the human torque-velocity limits and the damped floor.

    python tools/probes/tune_supine_roll.py --generations 10 --popsize 10 --out /tmp/roll.json

Why not ``stuntman tune``: its episodes start the controller alone with the kind's torque-velocity default
(off for the skeleton) and score the whole composite over its 16 s horizon; this harness runs ``supine-rise``
for a few seconds only, through the real supervisor, and scores the roll: success = the composite's
``rollover`` child has succeeded (prone, extended, at rest: ``prone-to-standing``'s start) with no failure
(``--episodes up``: for some episodes also ``prone-to-standing``'s push onto hands and feet, see
``EPISODES_UP``); ``f = -success_rate + TIME_WEIGHT * mean(hand-over time / ROLL_S)`` (a failure counts as
ROLL_S). The bodies: default male, female (1.74 m), the small (1.55 m female, BMI 18.5) and large (1.95 m
male, BMI 30) bodies of ``benchmarks/motion_quality.py``, with the limits on, the default body also without.
Writes the best candidate as a params file with provenance (``--out``). Bodies whose roll never stalls never
use the reach, so only the stalling episodes give the search a signal.
"""

from __future__ import annotations

import argparse
import datetime
import json
import subprocess
import sys

import numpy as np

TIME_WEIGHT = 0.2
LIMITS = {"torque_velocity": "1", "floor_contact": "damped"}
SMALL = {"height": 1.55, "mass": round(18.5 * 1.55 ** 2, 1), "sex": "female"}
LARGE = {"height": 1.95, "mass": round(30.0 * 1.95 ** 2, 1)}
ROLL_S, UP_S = 5.0, 7.5  # horizons: the roll alone; the roll and prone-to-standing's push onto hands and feet
# (scenario params, seed, horizon s): at ROLL_S an episode succeeds if the roll did (the composite's rollover
# child succeeded: prone, extended, at rest, with no failure); at UP_S only if also nothing failed and only the
# hands and feet touch at the end (prone-to-standing's squat route under way from the roll's end).
EPISODES_ROLL = (({**LIMITS}, 0, ROLL_S), ({}, 1, ROLL_S), ({**LIMITS, "sex": "female"}, 2, ROLL_S),
                 ({**LIMITS, **SMALL}, 3, ROLL_S), ({**LIMITS, **LARGE}, 4, ROLL_S), ({**LIMITS, "sex": "female"}, 5, ROLL_S))
EPISODES_UP = (({**LIMITS}, 0, UP_S), ({}, 1, UP_S), ({}, 8, UP_S), ({}, 6, UP_S), ({**LIMITS}, 7, UP_S),
               ({**LIMITS, "sex": "female"}, 2, ROLL_S), ({**LIMITS, **SMALL}, 3, ROLL_S), ({**LIMITS, **LARGE}, 4, UP_S))
# the bodies whose roll stalls (the reach's only users), with and without the limits. Tried from the shipped
# reach (--start current --sigma-deg 8 --generations 8 --popsize 8): 1/6 -> 2/6, not adopted; without the
# limits the female bodies' roll fails in its landing (lying on the forearm, rolling back), not in a stall.
EPISODES_REACH = (({**LIMITS, "sex": "female"}, 2, ROLL_S), ({"sex": "female"}, 0, ROLL_S), ({"sex": "female"}, 1, ROLL_S),
                  ({**LIMITS, **SMALL}, 1, ROLL_S), ({**SMALL}, 0, ROLL_S), ({**SMALL}, 2, ROLL_S))
EPISODES = {"roll": EPISODES_ROLL, "up": EPISODES_UP, "reach": EPISODES_REACH}
# (keyframe, joint, lo, hi) in degrees: the roll's reach across (the top leg and arm, the trunk's twist and bend)
FIELDS = (("prep", "hip_flexion_r", 20, 120), ("prep", "hip_abduction_r", -25, 20), ("prep", "knee_flexion_r", 20, 130),
          ("prep", "hip_rotation_r", -30, 40), ("prep", "shoulder_flexion_r", 40, 170),
          ("prep", "shoulder_abduction_r", -30, 40), ("prep", "waist_rotation", -30, 30), ("prep", "waist_lateral", -30, 30),
          ("prep", "neck_rotation", -80, 80),
          ("over", "hip_flexion_r", -20, 90), ("over", "hip_abduction_r", -25, 20), ("over", "knee_flexion_l", 0, 120),
          ("over", "shoulder_abduction_r", -30, 40), ("over", "waist_lateral", -30, 30))


def start_values(start: str):
    """The search's start: rollover's own keyframe values (``rollover``), or the composite's current reach
    (``current``: its params file's entries over rollover's)."""
    from stuntman.controllers.getup.rollover import RolloverParams
    from stuntman.controllers.getup.supine_to_standing import SupineToStanding

    r, p = RolloverParams(), SupineToStanding.default_params()
    prep, over = dict(r.roll_prep_deg), dict(r.roll_over_deg)
    if start == "current":
        prep.update(p.prep_deg)
        over.update(p.over_deg)
    return [float((prep if k == "prep" else over)[j]) for k, j, _, _ in FIELDS]


def params_of(x):
    from stuntman.control.params import FrozenMap
    from stuntman.controllers.getup.supine_to_standing import SupineToStandingParams

    prep = {j: round(float(v), 2) for (k, j, _, _), v in zip(FIELDS, x) if k == "prep"}
    over = {j: round(float(v), 2) for (k, j, _, _), v in zip(FIELDS, x) if k == "over"}
    return SupineToStandingParams().replace(prep_deg=FrozenMap(prep), over_deg=FrozenMap(over))


def episode(prm, params: dict, seed: int, horizon_s: float) -> tuple[bool, float]:
    """(succeeded, roll hand-over time s) of one supine-rise run cut at ``horizon_s`` (see ``EPISODES_UP``)."""
    import stuntman
    from stuntman.controllers.getup import supine_to_standing as S

    orig = S.resolve_params
    S.resolve_params = lambda cls, given: prm if given is None else orig(cls, given)  # the candidate, here only
    try:
        r = stuntman.run("supine-rise", seed=seed, write=False, duration=horizon_s, params=dict(params))
    finally:
        S.resolve_params = orig
    ok = next((e["t"] for e in r.events if e["event"] == "success"
               and e["controller"] == "supine-to-standing/rollover"), None)
    failed = any(e["event"] == "failure" for e in r.events if ok is None or e["t"] <= ok or horizon_s > ROLL_S)
    if horizon_s > ROLL_S:
        failed = failed or not set(r.summary["characters"]["c0"]["final"]["bodies_in_contact"]) <= {
            "hand_l", "hand_r", "foot_l", "foot_r"}
    return (ok is not None and not failed), (ok if ok is not None else ROLL_S)


def score(x, episodes) -> tuple[float, float, float]:
    prm = params_of(x)
    res = [episode(prm, p, s, h) for p, s, h in episodes]
    rate = float(np.mean([ok for ok, _ in res]))
    mt = float(np.mean([t if ok else ROLL_S for ok, t in res]))
    return -rate + TIME_WEIGHT * mt / ROLL_S, rate, mt


def main(argv=None) -> int:
    import cma

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--generations", type=int, default=10)
    ap.add_argument("--popsize", type=int, default=10)
    ap.add_argument("--sigma-deg", type=float, default=12.0)
    ap.add_argument("--episodes", choices=list(EPISODES), default="roll")
    ap.add_argument("--start", choices=["rollover", "current"], default="rollover")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", required=True)
    a = ap.parse_args(argv)
    lo = np.array([f[2] for f in FIELDS], float)
    hi = np.array([f[3] for f in FIELDS], float)
    x0 = np.clip(start_values(a.start), lo, hi)
    eps = EPISODES[a.episodes]
    to_x = lambda u: lo + u * (hi - lo)  # noqa: E731
    es = cma.CMAEvolutionStrategy(list((x0 - lo) / (hi - lo)), a.sigma_deg / float(np.mean(hi - lo)),
                                  {"bounds": [0, 1], "popsize": a.popsize, "seed": a.seed, "verbose": -9})
    f0 = score(x0, eps)
    print(f"start: f {f0[0]:.3f} rate {f0[1]:.2f} mean {f0[2]:.2f} s", flush=True)
    best = (f0, x0)
    for g in range(a.generations):
        us = es.ask()
        fs = [score(to_x(np.asarray(u)), eps) for u in us]
        es.tell(us, [f[0] for f in fs])
        i = int(np.argmin([f[0] for f in fs]))
        if fs[i][0] < best[0][0]:
            best = (fs[i], to_x(np.asarray(us[i])))
        print(f"gen {g}: best f {fs[i][0]:.3f} rate {fs[i][1]:.2f} mean {fs[i][2]:.2f} s; overall {best[0][0]:.3f}",
              flush=True)
    from stuntman.control.params import write_params_file

    commit = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True).stdout.strip()
    prov = {"command": "python tools/probes/tune_supine_roll.py " + " ".join(argv if argv is not None else sys.argv[1:]),
            "git_commit": commit,
            "objective": {"minimise": f"-success_rate + {TIME_WEIGHT} * mean(roll hand-over time / {ROLL_S} s; "
                                      f"{ROLL_S} s for a failure)",
                          "success": "episode horizon 5 s: the roll succeeded with no failure; 7.5 s: also no "
                                     "failure at all and only hands and feet touching at the end"},
            "distribution": {"scenario": "supine-rise (no perturbation)",
                             "episodes": [{"params": p, "seed": s, "horizon_s": h} for p, s, h in eps]},
            "seeds": {"cma": a.seed}, "budget": {"generations": a.generations, "popsize": a.popsize,
                                                 "sigma0_deg": a.sigma_deg},
            "score": {"start": {"f": f0[0], "success_rate": f0[1], "mean_time_s": f0[2]},
                      "best": {"f": best[0][0], "success_rate": best[0][1], "mean_time_s": best[0][2]}},
            "date": datetime.date.today().isoformat()}
    write_params_file(a.out, "supine-to-standing", params_of(best[1]), prov, overwrite=True)
    print(json.dumps(prov["score"]), "->", a.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
