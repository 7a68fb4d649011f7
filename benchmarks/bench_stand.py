"""Speed of the supervised loop, measured in one run (not a timed test).

Prints, for ``stand-3d`` (and ``stand-2d``):
  * the real-time factor of the supervised run (simulated s per wall s, one core);
  * the ratio of its wall time to the time spent inside ``mj_step`` (framework overhead; 1.0 = none);
  * the real-time factor of the engine alone on the same steps (simulated time / time inside mj_step);
  * the Python time per control tick (wall time outside mj_step / control ticks).
Of ``--repeats`` runs the fastest is shown. On a shared machine compare trees interleaved, not one after the
other, and consider ``--cpu``: every figure on the thread CPU clock (``time.thread_time``: the time the process
waits for a core is not counted; each reading costs about 1 us, so the Python figure reads a few us high)
instead of the wall clock (``benchmarks/tick_breakdown.py`` splits the tick into its parts).
Aims (issue 2): 3D at 2 ms steps >= 20x real time on one core; overhead ratio <= 1.25.
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

from stuntman.scenarios.runner import Session  # noqa: E402

# The workload the speed figures have always been measured on: balance, a small push absorbed, a large one
# knocks the body down and default holds it (stand-3d's pool before it learned to get up).
WORKLOAD_POOL = {"stand-3d": ("-fall", "-rollover", "-prone-to-standing")}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--duration", type=float, default=30.0, help="simulated seconds per scenario")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--cpu", action="store_true", help="time on the thread CPU clock instead of the wall clock")
    a = ap.parse_args()
    clock = time.thread_time if a.cpu else time.perf_counter
    for name in ("stand-3d", "stand-2d"):
        best = None
        for _ in range(a.repeats):
            s = Session(name, seed=0, write=False, duration=a.duration, pool=WORKLOAD_POOL.get(name, ()), clock=clock)
            while s.tick():  # (what stuntman.run does, with the clock chosen)
                pass
            r = s.finish()
            sp = r.summary["speed"]
            if best is None or sp["real_time_factor"] > best[0]["real_time_factor"]:
                best = (sp, r)
        sp, r = best
        steps = r.summary["steps"]
        engine = r.summary["wall_time"] / sp["wall_over_mj_step"]  # seconds inside mj_step
        print(f"{name}: {a.duration:g} s simulated, {steps} steps of {sp['timestep_s'] * 1e3:g} ms, "
              f"control every {sp['control_dt_s'] * 1e3:g} ms" + (" (thread CPU clock)" if a.cpu else ""))
        print(f"  supervised run      : {sp['real_time_factor']:.1f}x real time")
        print(f"  wall / time in mj_step: {sp['wall_over_mj_step']:.3f}")
        print(f"  mj_step alone       : {r.summary['sim_time'] / engine:.1f}x real time "
              f"({engine / steps * 1e6:.1f} us/step)")
        ticks = r.summary["sim_time"] / sp["control_dt_s"]
        print(f"  Python per tick     : {(r.summary['wall_time'] - engine) / ticks * 1e6:.1f} us "
              f"(wall time outside mj_step per {sp['control_dt_s'] * 1e3:g} ms control tick)")


if __name__ == "__main__":
    main()
