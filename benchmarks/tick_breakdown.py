"""Where the Python time of a control tick goes, per part of the loop (a measurement, not a timed test).

    python benchmarks/tick_breakdown.py                       # stand-3d and stand-2d, 20 s, 3 repeats
    python benchmarks/tick_breakdown.py walk-3d --repeats 5 --duration 10
    python benchmarks/tick_breakdown.py --cpu                 # process CPU time: steadier on a busy machine
    python benchmarks/tick_breakdown.py --json                # one JSON object per scenario (for A/B scripts)
    python benchmarks/tick_breakdown.py --floor               # what each audit part costs at most (see below)

The workload is ``bench_stand.py``'s (its pools: ``WORKLOAD_POOL``). Each part of ``Session.tick`` (sensor update, supervisor tick, audit before/after the steps, trajectory
recording, actuator writes), ``mujoco.mj_step``, ``Loads.step`` (the loads audit, which steps the physics:
"loads audit" is its time less the ``mj_step`` inside it) and ``Session.tick`` itself are timed by
wrapping them for the run; "rest of Session.tick" is the tick's time not spent in ``mj_step`` or a timed
part. Prints
the median over the repeats, in microseconds per control tick. The wrappers cost about 0.1-0.2 us per
call with the wall clock (``time.perf_counter``) and about 0.5 us with ``--cpu`` (``time.process_time``,
which does not count the time the process waits for a core), so the parts read slightly high; compare
numbers from the same machine, clock and run.

``--floor`` answers a different question: how far could the loop get if a part cost nothing? It runs each
scenario as it is and then with the loads audit's sampling (``Loads.step`` reduced to ``mj_step``), the
physical-honesty audit (``Audit.before_step``, ``diverged``, ``after_step``) or the trajectory samples
(``Session._record``) removed, and with all three removed ("bare": sensors, supervisor, controllers,
actuators and the loop itself), and prints the Python time per tick and wall / mj_step of each on the
thread CPU clock (best of the repeats). The removed runs keep no valid record: a measurement only.
"""

from __future__ import annotations

import argparse
import collections
import contextlib
import json
import os
import statistics
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import mujoco  # noqa: E402

from stuntman.control import actuation, supervisor  # noqa: E402
from stuntman.scenarios import runner  # noqa: E402
from stuntman.sim import audit, loads, sensors  # noqa: E402

from bench_stand import WORKLOAD_POOL  # noqa: E402  (the workload bench_stand measures: same pools)

# (owner, attribute, label): the parts of the tick that are timed separately
PARTS = ((sensors.SensorSuite, "update", "SensorSuite.update"),
         (supervisor.Supervisor, "tick", "Supervisor.tick"),
         (audit.Audit, "before_step", "Audit.before_step"),
         (audit.Audit, "after_step", "Audit.after_step"),
         (runner.Session, "_record", "Session._record"),
         (actuation.ActuatorBank, "apply", "ActuatorBank.apply"))
WHOLE = ((runner.Session, "tick", "Session.tick"), (mujoco, "mj_step", "mj_step"),
         (loads.Loads, "step", "Loads.step"))  # a scenario's physics: every mj_step is inside Loads.step


@contextlib.contextmanager
def timed(acc: collections.Counter, targets, clock=time.perf_counter):
    """Wrap every (owner, attribute, label) in ``targets`` so that its time on ``clock`` accumulates in
    ``acc[label]``; restores the originals on exit."""
    saved = []
    try:
        for owner, attr, label in targets:
            f = getattr(owner, attr)
            saved.append((owner, attr, f))

            def g(*a, _f=f, _label=label, **k):
                t0 = clock()
                try:
                    return _f(*a, **k)
                finally:
                    acc[_label] += clock() - t0

            setattr(owner, attr, g)
        yield acc
    finally:
        for owner, attr, f in reversed(saved):
            setattr(owner, attr, f)


def measure(name: str, duration_s: float, seed: int = 0, clock=time.perf_counter) -> dict[str, float]:
    """One run; microseconds per control tick of each part, of mj_step, of the tick and its overhead."""
    acc: collections.Counter = collections.Counter()
    with timed(acc, WHOLE + PARTS, clock):
        s = runner.Session(name, seed=seed, write=False, duration=duration_s,  # (it binds some methods once)
                           pool=WORKLOAD_POOL.get(name, ()))
        acc.clear()  # what setting it up took
        while s.tick():
            pass
    n = max(1, s._tick)
    out = {label: 1e6 * acc[label] / n for _, _, label in PARTS}
    out["mj_step"] = 1e6 * acc["mj_step"] / n
    out["tick"] = 1e6 * acc["Session.tick"] / n
    out["overhead"] = out["tick"] - out["mj_step"]
    out["loads audit"] = 1e6 * (acc["Loads.step"] - acc["mj_step"]) / n  # Loads.step less its mj_step calls
    out["rest of Session.tick"] = out["overhead"] - out["loads audit"] - sum(out[label] for _, _, label in PARTS)
    out["tick / mj_step"] = acc["Session.tick"] / acc["mj_step"] if acc["mj_step"] > 0 else float("nan")
    return out


def _without(parts: set[str]) -> contextlib.ExitStack:
    """Replace the named parts ("loads", "audit", "record") by no-ops (for --floor) until the stack closes."""
    stack = contextlib.ExitStack()

    def patch(owner, attr, f):
        old = getattr(owner, attr)
        setattr(owner, attr, f)
        stack.callback(setattr, owner, attr, old)

    if "loads" in parts:
        def step(self, n):  # mj_step alone, timed as Loads.step times it
            t0 = self._clock()
            mujoco.mj_step(self.m, self.d, n)
            self.mj_step_s += self._clock() - t0
            self.i += 1
            self.now = float(self.d.time)
        patch(loads.Loads, "step", step)
    if "audit" in parts:
        patch(audit.Audit, "before_step", lambda self, expected: None)
        patch(audit.Audit, "diverged", lambda self: False)
        patch(audit.Audit, "after_step", lambda self, warnings_checked=False: True)
    if "record" in parts:
        patch(runner.Session, "_record", lambda self, t, active: None)
    return stack


def floor(name: str, duration_s: float, repeats: int) -> None:
    """Print Python us per tick and wall / mj_step with parts removed (thread CPU clock, best of repeats)."""
    variants = (("as it is", set()), ("no loads sampling", {"loads"}), ("no audit", {"audit"}),
                ("no trajectory samples", {"record"}), ("bare", {"loads", "audit", "record"}))
    print(f"{name}: {duration_s:g} s, best of {repeats}, thread CPU clock; Python us per tick, wall / mj_step")
    for label, parts in variants:
        best = None
        with _without(parts):
            for _ in range(repeats):
                s = runner.Session(name, seed=0, write=False, duration=duration_s, pool=WORKLOAD_POOL.get(name, ()),
                                   clock=time.thread_time)
                while s.tick():
                    pass
                py = (s.wall - s.step_time) / max(1, s._tick) * 1e6
                if best is None or py < best[0]:
                    best = (py, s.wall / s.step_time)
        print(f"   {label:<22} {best[0]:7.1f}   {best[1]:6.3f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenarios", nargs="*", default=["stand-3d", "stand-2d"])
    ap.add_argument("--duration", type=float, default=20.0, help="simulated seconds per run")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--cpu", action="store_true", help="time with the process CPU clock instead of the wall clock")
    ap.add_argument("--json", action="store_true", help="print one JSON object per scenario")
    ap.add_argument("--floor", action="store_true", help="Python per tick with audit parts removed (see above)")
    a = ap.parse_args()
    clock = time.process_time if a.cpu else time.perf_counter
    for name in a.scenarios:
        if a.floor:
            floor(name, a.duration, a.repeats)
            continue
        runs = [measure(name, a.duration, clock=clock) for _ in range(a.repeats)]
        med = {k: statistics.median(r[k] for r in runs) for k in runs[0]}
        if a.json:
            print(json.dumps({"scenario": name, **{k: round(v, 3) for k, v in med.items()}}))
            continue
        print(f"{name}: median of {a.repeats} runs of {a.duration:g} s, us per control tick "
              f"({'process CPU' if a.cpu else 'wall'} clock)")
        for k in ("mj_step", "tick", "overhead", "loads audit", *[label for _, _, label in PARTS],
                  "rest of Session.tick"):
            print(f"   {k:<22} {med[k]:7.1f}")
        print(f"   {'tick / mj_step':<22} {med['tick / mj_step']:7.3f}   (with the timing wrappers)")


if __name__ == "__main__":
    main()
