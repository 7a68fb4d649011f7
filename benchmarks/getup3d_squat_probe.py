"""Probe (not used by the controller yet): can the 3D skeleton get from all fours into a crouch with its COM
over its feet? A two-keyframe route after ``prone-to-all-fours`` ("tuck": hips and knees folded, knees out,
toes tucked, arms straight overhead relative to the trunk; then "back": the hips pushed back over the feet),
scored by the best signed margin of the COM inside the *feet's* support polygon reached while no knee,
thigh or trunk touches the floor. Bounded CMA-ES (``optimise_getup3d.cma``) over both keyframes.

Usage::

    .venv/bin/python benchmarks/getup3d_squat_probe.py --gens 22 --pop 10 --seeds 2

Measured (2-core machine, 88 s, 230 episodes): from the hand-set start (knees in, arms bent under load:
the elbows collapse to 90-145 deg and the head touches) CMA-ES found the keyframes below, which on seeds
300 and 301 reach a deep crouch on the *feet alone* (pelvis about 0.56 m, hands lifted, COM inside the
feet's support polygon by >= 5 cm at its best; knees out: hip abduction pressed to its 45 deg limit, toes
tucked, elbows straight, waist flexed ~70 deg). Several targets lie beyond the joint ranges: the servos
then press those joints on their limits (torques still clamped to the strength table). With this open-loop
timing the COM passes *backward* through the feet at 0.5-0.7 m/s and the crouch tips back into sitting
(the 50 N m dorsiflexors cannot stop it); ``prone-to-standing`` (``SQUAT_TUCK_DEG`` / ``SQUAT_BACK_DEG``)
therefore servos the COM's backward speed with the elbows and shoulders during "back" and only then stands
on the feet.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
import optimise_getup3d as O  # noqa: E402

from stuntman.control.controller import Command  # noqa: E402
from stuntman.controllers import getup3d as G  # noqa: E402

TUCK_DEG = {"shoulder_flexion": 140.3, "shoulder_abduction": 5.0, "elbow_flexion": -26.0, "wrist_flexion": -25.9,
            "hip_flexion": 128.6, "knee_flexion": 96.9, "ankle_dorsiflexion": 63.4, "waist_flexion": 81.5,
            "hip_abduction": 73.4, "hip_rotation": -38.5, "neck_flexion": -1.4}  # (CMA-ES, from a hand-set start)
BACK_DEG = {"shoulder_flexion": 152.6, "shoulder_abduction": 0.8, "elbow_flexion": -42.6, "wrist_flexion": 5.4,
            "hip_flexion": 118.9, "knee_flexion": 105.4, "ankle_dorsiflexion": 28.3, "waist_flexion": 77.6,
            "hip_abduction": 44.7, "hip_rotation": 8.2, "neck_flexion": -22.4}  # (CMA-ES)
RATE_RAD_S = 1.5
TUCK_S = 1.5  # probe only: tuck for this long, then "back"
BAD_BODIES = ("pelvis", "torso", "head", "thigh_l", "thigh_r", "shank_l", "shank_r")


class SquatProbe(G.ProneToStanding):
    def __init__(self, info):
        super().__init__(info)
        self.q_tuck = G._deg_vec(info, TUCK_DEG)
        self.q_back = G._deg_vec(info, BACK_DEG)

    def _stalled(self, s):
        return False if self.phase in ("tuck", "back") else super()._stalled(s)

    def _route_failed(self, s):
        return ""

    def step(self, s):
        if self.phase == "lean":
            self._go("tuck", s)
        if self.phase == "tuck" and self.phase_time(s) > TUCK_S:
            self._go("back", s)
        if self.phase in ("tuck", "back"):
            q = self.q_tuck if self.phase == "tuck" else self.q_back
            st = RATE_RAD_S * G.CONTROL_DT_S
            self.cur += np.clip(q - self.cur, -st, st)
            return Command("pd", self.cur, self.kp, self.kv)
        return super().step(s)


def score(s, ctrl):
    if ctrl.phase not in ("tuck", "back"):
        return -100.0
    if G._any_body(s, BAD_BODIES):
        return -60.0
    if not s.feet_on_ground:
        return -50.0
    return 100.0 * max(-0.5, min(0.05, s.support_margin))


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--gens", type=int, default=20)
    ap.add_argument("--pop", type=int, default=10)
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--sigma", type=float, default=12.0)
    ap.add_argument("--horizon", type=float, default=6.5)
    args = ap.parse_args(argv)
    dicts = [TUCK_DEG, BACK_DEG]
    keys, x0 = O.flatten(dicts)
    seeds = list(range(300, 300 + args.seeds))

    def f(x):
        O.unflatten(keys, x, dicts)
        tot = 0.0
        for sd in seeds:
            _, best, _, _ = O.episode(SquatProbe, sd, score_fn=score, horizon=args.horizon)
            tot += best
        return -tot / len(seeds)

    t = time.time()
    xb, fb = O.cma(f, x0, args.sigma, args.gens, args.pop, log=lambda m: print(m, flush=True))
    O.unflatten(keys, xb, dicts)
    print(f"best {fb:.2f} in {time.time() - t:.0f} s")
    for name, dct in zip(("TUCK_DEG", "BACK_DEG"), dicts):
        print(name, "=", json.dumps({k: round(v, 1) for k, v in dct.items()}))


if __name__ == "__main__":
    main()
