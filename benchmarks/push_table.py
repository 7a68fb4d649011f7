"""The push table of issue 14 on the standing 3D skeleton: does it stay on its feet, is it standing again soon,
does any get-up loop?

    PYTHONPATH=src .venv/bin/python benchmarks/push_table.py [--mags 150 200 250 300 350 400] [--seeds 0 1 2]
        [--dirs 0 45 90 135 180 225 270 315] [--pool balance protective-step ...] [--workers 2] [--json out.json]

Each run: ``skeleton3d`` (default body) standing with ``--pool`` (default: the issue's pool balance,
protective-step, fall, rollover, prone-to-standing, default), one 0.2 s pelvis push of M N at ``PUSH_AT_S``
in direction D (degrees from the heading, 90 = to its left), simulated ``--after`` s past the push
(default 40).

Per magnitude it prints:

* ``feet``: on its feet: no controller but balance and protective-step ever took over, standing at the end;
* ``up15``: standing again within 15 s of the push: on its feet, or ``balance`` took over again at most 15 s
  after the push, and standing at the end;
* ``down``: not standing at the end of the run;
* ``max/fall``: the most activations of one controller during one fall (a fall: from the first activation
  of a controller other than balance and protective-step to the next activation of ``balance``; the
  fallback ``default`` is not counted, it runs between attempts), and ``>3`` how many runs exceed 3;
* ``gave-up``: runs whose supervisor logged ``gave-up`` (no untried get-up route was left);
* ``median up``: the median time from the push to ``balance`` again, over the runs that fell and rose.
"""

from __future__ import annotations

import argparse
import json
import statistics
from collections import Counter
from concurrent.futures import ProcessPoolExecutor

POOL = ["balance", "protective-step", "fall", "rollover", "prone-to-standing", "default"]
PUSH_AT_S = 1.0
PUSH_DURATION_S = 0.2
UP_WITHIN_S = 15.0
LOOP_LIMIT = 3  # the check: no controller activated more than this many times for one fall
STANDING_CONTROLLERS = ("balance", "protective-step")


def one(job: tuple) -> dict:
    import stuntman
    from stuntman.scenarios.base import Scenario
    from stuntman.sim.world import CharacterConfig

    mag, direction, seed, pool, after_s = job
    sc = Scenario(name="push-table", description="one push on the standing skeleton",
                  characters=[CharacterConfig("skeleton3d", "c0")], duration_s=PUSH_AT_S + after_s,
                  pools={"c0": list(pool)}, script=[f"{PUSH_AT_S:g} push {mag:g} {direction:g} {PUSH_DURATION_S:g}"])
    r = stuntman.run(sc, seed=seed, write=False)
    acts = [(e["t"], e["controller"]) for e in r.events
            if e.get("character") == "c0" and e["event"] == "activate"]
    gave_up = any(e["event"] == "gave-up" for e in r.events if e.get("character") == "c0")
    fell = any(t >= PUSH_AT_S and c not in STANDING_CONTROLLERS for t, c in acts)
    standing = bool(r.summary["characters"]["c0"]["final"]["standing"])
    # falls: from the first non-standing controller to the next balance activation
    falls: list[Counter] = []
    t_up = None
    current = None
    for t, c in acts:
        if t < PUSH_AT_S:
            continue
        if c == "balance":
            if current is not None:
                falls.append(current)
                current = None
                if t_up is None:
                    t_up = t - PUSH_AT_S
            continue
        if c in STANDING_CONTROLLERS:
            continue
        if current is None:
            current = Counter()
        if c != "default":
            current[c] += 1
    if current is not None:
        falls.append(current)
    max_per_fall = max((max(f.values(), default=0) for f in falls), default=0)
    return {"mag": mag, "dir": direction, "seed": seed, "status": r.status, "fell": fell, "standing": standing,
            "on_feet": standing and not fell,
            "up15": standing and (not fell or (t_up is not None and t_up <= UP_WITHIN_S)),
            "t_up_s": t_up, "max_per_fall": max_per_fall, "gave_up": gave_up,
            "sequence": r.sequence("c0")}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mags", type=float, nargs="+", default=[150, 200, 250, 300, 350, 400])
    ap.add_argument("--dirs", type=float, nargs="+", default=[0, 45, 90, 135, 180, 225, 270, 315])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--pool", nargs="+", default=POOL)
    ap.add_argument("--after", type=float, default=40.0, help="seconds simulated after the push")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--json", default=None, help="write every run's row to this file")
    a = ap.parse_args()
    jobs = [(m, d, s, tuple(a.pool), a.after) for m in a.mags for d in a.dirs for s in a.seeds]
    with ProcessPoolExecutor(a.workers) as ex:
        rows = list(ex.map(one, jobs))
    print(f"pool: {' '.join(a.pool)}; 0.2 s pushes at {PUSH_AT_S:g} s, {len(a.dirs)} directions, "
          f"seeds {' '.join(map(str, a.seeds))}, {a.after:g} s after the push")
    print(f"{'N':>5} {'runs':>5} {'feet':>5} {'up15':>5} {'down':>5} {'max/fall':>8} {'>3':>3} {'gave-up':>7} "
          f"{'median up':>9}")

    def line(label, rs):
        ups = [x["t_up_s"] for x in rs if x["fell"] and x["t_up_s"] is not None and x["standing"]]
        med = f"{statistics.median(ups):.1f} s" if ups else "-"
        print(f"{label:>5} {len(rs):>5} {sum(x['on_feet'] for x in rs):>5} {sum(x['up15'] for x in rs):>5} "
              f"{sum(not x['standing'] for x in rs):>5} {max(x['max_per_fall'] for x in rs):>8} "
              f"{sum(x['max_per_fall'] > LOOP_LIMIT for x in rs):>3} {sum(x['gave_up'] for x in rs):>7} {med:>9}")

    for m in a.mags:
        line(f"{m:g}", [x for x in rows if x["mag"] == m])
    line("all", rows)
    n = len(rows)
    print(f"on its feet {100 * sum(x['on_feet'] for x in rows) / n:.1f} %, standing again within "
          f"{UP_WITHIN_S:g} s {100 * sum(x['up15'] for x in rows) / n:.1f} %, runs looping (>{LOOP_LIMIT} "
          f"activations of one controller in one fall) {sum(x['max_per_fall'] > LOOP_LIMIT for x in rows)}, "
          f"gave up {sum(x['gave_up'] for x in rows)}")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(rows, f, indent=1)


if __name__ == "__main__":
    main()
