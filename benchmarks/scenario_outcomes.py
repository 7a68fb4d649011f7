"""Outcome rates of the scenarios the body work must keep: how many seeds give the expected result.

    python benchmarks/scenario_outcomes.py                        # fig1, terminator, chair, walk-3d, supine-rise
    python benchmarks/scenario_outcomes.py --seeds 0 1 2 --scenarios fig1 --param friction=0.8
    python benchmarks/scenario_outcomes.py --param height=1.6 --param mass=55 --json out.json

A seed succeeds when the run is stable, its audit is clean, every character's controller sequence is the
scenario's ``expected_sequence`` exactly, and the first character ends standing (for ``terminator``:
lying, as the paper's final push leaves it). This is how tests/test_scenarios3d.py, test_terminator.py,
test_chair3d.py and test_walk3d.py judge these scenarios. ``--param`` passes scenario parameters, among
them the body and floor overrides (height, mass, sex, friction). The loads audit's exceedances are listed
for information (they do not make a seed fail).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor

DEFAULT_SCENARIOS = ("fig1", "terminator", "chair", "walk-3d", "supine-rise")
ENDS_LYING = {"terminator"}


def outcome(job: tuple[str, int, dict]) -> dict:
    import stuntman
    from stuntman.scenarios import overrides, registry

    name, seed, params = job
    t0 = time.perf_counter()
    r = stuntman.run(name, seed=seed, write=False, params=dict(params) or None)
    over, own = overrides.split(dict(params))
    expected = registry.get(name, **own).expected_sequence
    chars = r.summary["characters"]
    first = next(iter(chars))
    seq_ok = all(chars[c]["sequence"] == expected.get(c, chars[c]["sequence"]) for c in chars)
    final = chars[first]["final"]
    end_ok = final["lying"] if name in ENDS_LYING else final["standing"]
    clean = all(chars[c]["audit"]["clean"] for c in chars)
    loads = [f"{c}:{e['load']}@{e['where']}={e['value']}{e['unit']}" for c in chars
             for e in chars[c]["audit"]["loads"]["exceedances"]]
    return {"scenario": name, "seed": seed, "ok": bool(r.ok and seq_ok and end_ok and clean),
            "status": r.status, "sequence": chars[first]["sequence"], "clean": clean, "end_ok": bool(end_ok),
            "exceedances": loads, "wall_s": round(time.perf_counter() - t0, 1)}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenarios", nargs="*", default=list(DEFAULT_SCENARIOS))
    ap.add_argument("--seeds", type=int, nargs="+", default=list(range(10)))
    ap.add_argument("--param", action="append", default=[], help="NAME=VALUE scenario parameter (repeatable)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--json", default=None, help="write every seed's outcome to this file")
    a = ap.parse_args()
    params = {}
    for p in a.param:
        k, _, v = p.partition("=")
        params[k.strip()] = v.strip()
    jobs = [(n, s, params) for n in a.scenarios for s in a.seeds]
    with ProcessPoolExecutor(a.workers) as ex:
        rows = list(ex.map(outcome, jobs))
    print(f"params: {params or 'defaults'}")
    for n in a.scenarios:
        mine = [r for r in rows if r["scenario"] == n]
        ok = [r["seed"] for r in mine if r["ok"]]
        bad = [r for r in mine if not r["ok"]]
        print(f"{n:<14} {len(ok):>2}/{len(mine):<2}" + ("" if not bad else "  failed: " + "; ".join(
            f"seed {r['seed']} ({r['status']}, {' > '.join(r['sequence'])}{'' if r['clean'] else ', audit not clean'})"
            for r in bad)))
        ex_ = sorted({e.split("=")[0] for r in mine for e in r["exceedances"]})
        if ex_:
            print(f"{'':<14} load exceedances seen: {', '.join(ex_)}")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(rows, f, indent=1)
    return 0 if all(r["ok"] for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
