"""CMA-ES over the 3D walk's stop (braking gait, stop speed, closing step), scored by reaching balance's
pre-conditions (walk success -> balance) after "stop" over a few seeds."""
from __future__ import annotations

import dataclasses
import sys
import time

import numpy as np

sys.path.insert(0, "benchmarks")
import walk3d_cma as M  # noqa: E402

import stuntman.controllers.walk3d as W  # noqa: E402
from stuntman.scenarios.base import Scenario  # noqa: E402
from stuntman.scenarios.runner import Session  # noqa: E402
from stuntman.sim.world import CharacterConfig  # noqa: E402

# second run: started from the first run's best (stop at 4.5 s, seeds 0-2), now with stops at several
# times into the walk
PARAMS = [
    ("extra", 0.2263, 0.04, -0.1, 0.5), ("cd", 3.0998, 0.3, 0.5, 4.0), ("cv", -0.1909, 0.08, -0.4, 1.0),
    ("lean", 11.06, 2.0, -5.0, 15.0), ("st_ankle", -8.67, 2.0, -12.0, 12.0), ("lift_th0", 0.3509, 0.05, 0.0, 0.9),
    ("stop_v", 0.415, 0.06, 0.1, 0.8), ("cap_gain", 0.715, 0.15, 0.3, 1.5), ("cap_off", -0.004, 0.02, -0.05, 0.15),
    ("width", 0.217, 0.02, 0.12, 0.3), ("max_steps", 8.0, 1.0, 1.0, 10.0),
]
SEEDS = (0, 1, 2, 3)
STOP_TIMES = {0: 6.1, 1: 8.3, 2: 11.2, 3: 13.7}
STOP_T = 4.5
DUR = 10.0


def overrides(x):
    p = dict(zip([n for n, *_ in PARAMS], x))
    g = W.WALK_GAIT
    b = dataclasses.replace(g, strike=(g.strike[0] + p["extra"], p["cd"], p["cv"]), lean_deg=p["lean"],
                            stance_ankle_deg=p["st_ankle"], lift=(p["lift_th0"],) + g.lift[1:])
    return {"BRAKE_GAIT": b, "STOP_SPEED_MPS": p["stop_v"], "CLOSE_CAPTURE_GAIN": p["cap_gain"],
            "CLOSE_CAPTURE_OFFSET_M": p["cap_off"], "CLOSE_WIDTH_M": p["width"],
            "STOP_MAX_STEPS": int(round(p["max_steps"]))}


def episode(seed, ov, dur=DUR, stop_t=STOP_T):
    saved = {k: getattr(W, k) for k in ov}
    for k, v in ov.items():
        setattr(W, k, v)
    try:
        sc = Scenario(name="p", description="p", characters=[CharacterConfig("skeleton3d", "c0")], duration_s=dur,
                      pools={"c0": ["balance", "walk", "default"]}, script=["1.0 walk", f"{stop_t} stop"],
                      command_jitter_s=0.0)
        ses = Session(sc, seed, None, (), None, False, None, None)
        sup = ses.sups[0]
        t_ok = t_fail = None
        while ses.tick():
            a = sup.active.name
            s = ses.sensors.sensors[0]
            if a == "balance" and s.t > stop_t and t_ok is None:
                t_ok = s.t
            if a == "default":
                t_fail = s.t
                break
        s = ses.sensors.sensors[0]
        return t_ok, t_fail, s
    finally:
        for k, v in saved.items():
            setattr(W, k, v)


def cost(x):
    ov = overrides(x)
    c = 0.0
    for sd in SEEDS:
        st = STOP_TIMES.get(sd, STOP_T)
        t_ok, t_fail, s = episode(sd, ov, dur=st + 6.0, stop_t=st)
        if t_ok is not None and t_fail is None:
            c += -10.0 + 0.3 * (t_ok - st)
        elif t_fail is not None:
            c += -(t_fail - st)
        else:
            c += -5.0 + float(s.com_speed)
    return c / len(SEEDS)


if __name__ == "__main__":
    M.PARAMS[:] = PARAMS
    M.cost = cost
    M.main(gens=int(sys.argv[1]) if len(sys.argv) > 1 else 25)
