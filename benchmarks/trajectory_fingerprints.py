"""Fingerprints of every scenario's trajectory, to show a refactoring preserved behaviour bit for bit.

    python benchmarks/trajectory_fingerprints.py --out before.json          # record
    python benchmarks/trajectory_fingerprints.py --compare before.json      # check against a record

For each scenario in ``stuntman list`` and each seed (default 0-2) the run is simulated without writing a
record and the SHA-256 of its 100 Hz ``qpos`` and ``qvel`` arrays is taken, with the controller sequence
of every character. ``--compare`` prints every scenario/seed whose fingerprint differs (and its
sequences before and after) and exits 1 if any does.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor


def fingerprint(job: tuple[str, int]) -> tuple[str, dict]:
    import stuntman

    name, seed = job
    t0 = time.perf_counter()
    r = stuntman.run(name, seed=seed, write=False)
    h = hashlib.sha256()
    for key in ("time", "qpos", "qvel"):
        h.update(r.trajectory[key].tobytes())
    return f"{name}/{seed}", {"sha256": h.hexdigest(), "status": r.status,
                              "sequences": {c: v["sequence"] for c, v in r.summary["characters"].items()},
                              "wall_s": round(time.perf_counter() - t0, 2)}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--scenarios", nargs="*", default=None,
                    help="default: those in the --compare file, else every scenario in `stuntman list`")
    ap.add_argument("--out", default=None, help="write the fingerprints to this JSON file")
    ap.add_argument("--compare", default=None, help="compare with a JSON file written by --out")
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args()
    from stuntman.scenarios import registry

    ref = json.load(open(a.compare)) if a.compare else None
    if a.scenarios:
        names = a.scenarios
    elif ref is not None:  # the scenarios the reference has (new ones have nothing to compare with)
        names = sorted({k.rsplit("/", 1)[0] for k in ref})
    else:
        names = registry.names()
    jobs = [(n, s) for n in names for s in a.seeds]
    with ProcessPoolExecutor(a.workers) as ex:
        got = dict(ex.map(fingerprint, jobs))
    for k, v in got.items():
        print(f"{k:<24} {v['sha256'][:16]} {v['status']:<9} {v['wall_s']:>6.1f} s")
    if a.out:
        with open(a.out, "w") as f:
            json.dump(got, f, indent=1, sort_keys=True)
    if ref is not None:
        diff = [k for k in got if k in ref and ref[k]["sha256"] != got[k]["sha256"]]
        for k in diff:
            print(f"DIFFERS {k}: before {ref[k]['sequences']} after {got[k]['sequences']}")
        print(f"{len(got) - len(diff)}/{len(got)} identical")
        return 1 if diff else 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
