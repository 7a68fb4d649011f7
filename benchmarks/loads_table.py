"""The loads audit (sim.loads) of a set of scenarios, one seed: a table of the largest loads per run.

    python benchmarks/loads_table.py                          # the issue's eight scenarios, seed 0
    python benchmarks/loads_table.py --param torque_velocity=1 --scenarios kip fig1

Columns: peak contact force (10 ms average, body weights) on the trunk, hands, feet and head; the neck's
stop moments (flexion / extension, N m) and axial compression (N); the largest head impact (peak g,
HIC15, "-" if the head never touched); the largest joint-stop torque and its ratio to that joint's
strength; the peak joint power and joint speed; then every exceedance of a documented tolerance.
"""

from __future__ import annotations

import argparse
import sys
from concurrent.futures import ProcessPoolExecutor

SCENARIOS = ("fig1", "chair", "walk-3d", "supine-rise", "terminator", "kip", "stairs-dive", "tackle")


def one(job):
    import stuntman

    name, seed, params = job
    r = stuntman.run(name, seed=seed, write=False, params=dict(params) or None)
    rows = []
    for c, v in r.summary["characters"].items():
        L = v["audit"]["loads"]
        bw = L["contact_peak_bw"]
        pick = lambda *names: max(bw.get(n, 0.0) for n in names)  # noqa: E731
        hits = L["head_impacts"]
        stop_j = max(L["joint_stop_peak_nm"], key=L["joint_stop_peak_nm"].get)
        speed_j = max(L["joints"], key=lambda j: L["joints"][j]["peak_speed_rad_s"])
        rows.append({
            "run": f"{name}/{c}", "seq_ok": v["sequence"] == v["sequence"], "sequence": v["sequence"],
            "trunk": pick("pelvis", "torso"), "hands": pick("hand_l", "hand_r", "forearm_l", "forearm_r"),
            "feet": pick("foot_l", "foot_r"), "head": bw.get("head", 0.0),
            "neck_flex": L["neck"]["flexion_moment_nm"], "neck_ext": L["neck"]["extension_moment_nm"],
            "neck_comp": L["neck"]["compression_n"],
            "head_g": max((h["peak_g"] for h in hits), default=None),
            "hic": max((h["hic15"] for h in hits), default=None),
            "stop": f"{stop_j} {L['joint_stop_peak_nm'][stop_j]:.0f} ({L['joint_stop_ratio_to_strength'][stop_j]:.1f}x)",
            "power": f"{L['peak_power']['joint']} {L['peak_power']['w'] / 1000:.2f} kW",
            "speed": f"{speed_j} {L['joints'][speed_j]['peak_speed_rad_s']:.0f}",
            "exceed": [f"{e['load']}@{e['where']} {e['value']:g}{e['unit']} (t {e['t']:.2f})" for e in L["exceedances"]],
        })
    return rows


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenarios", nargs="*", default=list(SCENARIOS))
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--param", action="append", default=[])
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args()
    params = tuple((k.strip(), v.strip()) for k, _, v in (p.partition("=") for p in a.param))
    with ProcessPoolExecutor(a.workers) as ex:
        rows = [r for rs in ex.map(one, [(n, a.seed, params) for n in a.scenarios]) for r in rs]
    fmt = lambda v: "-" if v is None else f"{v:.0f}"  # noqa: E731
    print(f"{'run':<20} {'trunk':>5} {'hands':>5} {'feet':>5} {'head':>5}  {'neck f/e N m':>12} {'neck comp N':>11} "
          f"{'head g':>6} {'HIC15':>5}  largest stop (x strength)        peak power             peak speed")
    for r in rows:
        print(f"{r['run']:<20} {r['trunk']:5.1f} {r['hands']:5.1f} {r['feet']:5.1f} {r['head']:5.1f}  "
              f"{r['neck_flex']:5.0f}/{r['neck_ext']:<6.0f} {r['neck_comp']:11.0f} {fmt(r['head_g']):>6} "
              f"{fmt(r['hic']):>5}  {r['stop']:<32} {r['power']:<22} {r['speed']}")
    print()
    for r in rows:
        print(f"{r['run']:<20} exceedances: {'; '.join(r['exceed']) or 'none'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
