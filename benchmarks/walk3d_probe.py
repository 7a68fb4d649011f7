"""Probe the 3D walk: run balance -> walk (-> stop) and print gait statistics (a tuning aid)."""
from __future__ import annotations

import sys
import time

import numpy as np

from stuntman.scenarios.base import Scenario
from stuntman.scenarios.runner import Session
from stuntman.sim.world import CharacterConfig


def probe(seed=0, walk_t=1.0, stop_t=None, duration=12.0, verbose=False, overrides=None):
    import stuntman.controllers.walk3d as W
    saved = {}
    for k, v in (overrides or {}).items():
        saved[k] = getattr(W, k)
        setattr(W, k, v)
    try:
        script = [f"{walk_t} walk"] + ([f"{stop_t} stop"] if stop_t else [])
        sc = Scenario(name="probe", description="probe", characters=[CharacterConfig("skeleton3d", "c0")],
                      duration_s=duration, pools={"c0": ["balance", "walk", "default"]}, script=script,
                      command_jitter_s=0.0)
        ses = Session(sc, seed, None, (), None, False, None, None)
        sup = ses.sups[0]
        walk = sup.by_name["walk"]
        seq, last = [], None
        fail_t = None
        rows = []
        while ses.tick():
            a = sup.active.name if sup.active else None
            if a != last:
                seq.append(a)
                last = a
            s = ses.sensors.sensors[0]
            if verbose and ses._tick % 10 == 0:
                rows.append((round(s.t, 2), a, walk.phase, walk.stance, round(float(s.com[0]), 2),
                             round(float(s.com[1]), 3), round(float(s.com_vel[0]), 2),
                             round(float(s.com_vel[1]), 2), round(s.pelvis_height, 2),
                             round(float(np.degrees(s.trunk_tilt)), 1), round(float(np.degrees(s.heading)), 1)))
            if a == "default" and fail_t is None:
                fail_t = s.t
                if stop_t is None:
                    break
        s = ses.sensors.sensors[0]
        st = walk.strike_times
        xs = walk.strike_x
        out = dict(seq=seq, steps=walk.steps, fail_t=fail_t, x=float(s.com[0]), y=float(s.com[1]),
                   standing=bool(s.standing), t=s.t)
        if len(st) > 6:
            i0 = 4
            out["speed"] = (xs[-1] - xs[i0]) / (st[-1] - st[i0])
            out["step_len"] = float(np.mean(np.diff(xs[i0:])))
            out["step_t"] = float(np.mean(np.diff(st[i0:])))
        if verbose:
            for r in rows:
                print(r)
        return out
    finally:
        for k, v in saved.items():
            setattr(W, k, v)


if __name__ == "__main__":
    seed = int(sys.argv[1]) if len(sys.argv) > 1 else 0
    t0 = time.time()
    print(probe(seed, verbose="-v" in sys.argv, duration=float(sys.argv[2]) if len(sys.argv) > 2 else 12.0))
    print("wall", time.time() - t0)
