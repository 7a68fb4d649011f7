"""Largest 0.2 s pelvis push that ``balance`` absorbs, per direction (bisection over magnitude).

A push counts as absorbed when balance is still the active controller 3 s after the push and never
reported failure. Usage: python benchmarks/balance_limits.py [--kind skeleton3d|terminator2d]
"""

from __future__ import annotations

import argparse

import stuntman
from stuntman.scenarios.base import Scenario
from stuntman.sim.world import CharacterConfig

PUSH_T_S = 1.0
SETTLE_S = 3.0


def absorbed(kind: str, magnitude: float, direction: str, seed: int = 0) -> bool:
    sc = Scenario(name="push-probe", description="probe", characters=[CharacterConfig(kind, "c0")],
                  duration_s=PUSH_T_S + SETTLE_S, pools={"c0": ["balance", "default"]},
                  script=[f"{PUSH_T_S} push {magnitude:.1f} {direction} 0.2"])
    r = stuntman.run(sc, seed=seed, write=False)
    return r.sequence() == ["balance"] and r.summary["characters"]["c0"]["final"]["standing"]


def limit(kind: str, direction: str, lo: float = 0.0, hi: float = 800.0, tol: float = 10.0) -> float:
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if absorbed(kind, mid, direction) else (lo, mid)
    return lo


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--kind", default="skeleton3d")
    a = ap.parse_args()
    dirs = ["forward", "back"] + (["left", "right"] if a.kind == "skeleton3d" else [])
    for d in dirs:
        print(f"{a.kind} {d:8s} largest absorbed 0.2 s push: {limit(a.kind, d):.0f} N")


if __name__ == "__main__":
    main()
