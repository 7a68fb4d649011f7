"""Measurement tables of the 3D protective step (stuntman.controllers.stepping.protective_step).

    .venv/bin/python benchmarks/step3d_table.py lean [--leans 4 6 8 10 12 15] [--seeds 0 1 2]
    .venv/bin/python benchmarks/step3d_table.py push [--seeds 0 1 2]

``lean``: the lean-and-release test: standing tilted forward by L degrees over flat feet
(CharacterConfig(pose=lean_pose_deg(L, params), pitch_deg=L), with protective-step's params), released at t = 0 with the pool
balance, protective-step, fall, default for 5 s; success = standing at the end with balance active and a
clean audit. ``push``: the chain balance -> protective-step -> balance after a 0.2 s pelvis push at
t = 1 s, forward / back / left / right at several magnitudes (stood: ends standing in balance with a
clean audit; stepped: protective-step took over).
"""

from __future__ import annotations

import argparse
import json

import stuntman
from stuntman.controllers.stepping.protective_step import ProtectiveStep, lean_pose_deg
from stuntman.scenarios.base import Scenario
from stuntman.sim.world import CharacterConfig

POOL = ["balance", "protective-step", "fall", "default"]
PUSHES = {"forward": (200, 230, 260, 290), "back": (100, 130, 160, 190, 220), "left": (140, 160, 180, 200, 220),
          "right": (140, 160, 180, 200, 220)}


def _ok(r) -> bool:
    c0 = r.summary["characters"]["c0"]
    return bool(c0["final"]["standing"] and r.sequence()[-1] == "balance" and c0["audit"]["clean"])


def tilt_scenario(pitch_deg: float = 0.0, roll_deg: float = 0.0, pose: dict | str = "stand",
                  duration: float = 5.0) -> Scenario:
    """The lean-and-release scenario: standing tilted about the ankles by ``pitch_deg`` (+ forward) and
    ``roll_deg`` over flat feet (the world levels the soles), released at t = 0 with ``POOL``."""
    cfg = CharacterConfig("skeleton3d", "c0", pose=pose, pitch_deg=pitch_deg, roll_deg=roll_deg)
    return Scenario(name="ps-lean", description="lean and release", characters=[cfg],
                    duration_s=duration, pools={"c0": POOL}, script=[])


def lean_run(lean_deg: float, seed: int, duration: float = 5.0):
    sc = tilt_scenario(pitch_deg=lean_deg, pose=lean_pose_deg(lean_deg, ProtectiveStep.default_params()),
                       duration=duration)
    return stuntman.run(sc, seed=seed, write=False)


def push_run(direction: str, mag: float, seed: int, duration: float = 4.5):
    sc = Scenario(name="ps-push", description="push chain",
                  characters=[CharacterConfig("skeleton3d", "c0")], duration_s=duration,
                  pools={"c0": POOL}, script=[f"1.0 push {mag} {direction} 0.2"])
    return stuntman.run(sc, seed=seed, write=False)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("what", choices=("lean", "push"))
    ap.add_argument("--leans", type=float, nargs="*", default=[4, 6, 8, 10, 12, 15])
    ap.add_argument("--seeds", type=int, nargs="*", default=[0, 1, 2])
    ap.add_argument("--dirs", nargs="*", default=list(PUSHES))
    a = ap.parse_args()
    if a.what == "lean":
        for L in a.leans:
            res = [_ok(lean_run(L, sd)) for sd in a.seeds]
            print(json.dumps({"lean_deg": L, "ok": sum(res), "n": len(res)}), flush=True)
    else:
        for d in a.dirs:
            for m in PUSHES[d]:
                stood, stepped = [], []
                for sd in a.seeds:
                    r = push_run(d, m, sd)
                    stood.append(_ok(r))
                    stepped.append("protective-step" in r.sequence())
                ok = sum(x and y for x, y in zip(stood, stepped))
                print(json.dumps({"dir": d, "N": m, "stepped_and_stood": ok, "stood": sum(stood),
                                  "stepped": sum(stepped), "n": len(stood)}), flush=True)


if __name__ == "__main__":
    main()
