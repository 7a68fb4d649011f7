"""Soak test of a long run (issue 12; not collected by pytest): memory stays flat and the record stays readable.

    python benchmarks/soak.py                          # 6 h simulated (the issue's check), stand-3d
    python benchmarks/soak.py --sim-hours 0.17         # ~10 simulated minutes, a quick look
    python benchmarks/soak.py --kill-after-s 60        # also: SIGKILL a `stuntman run` after 60 s wall and
                                                       # check that the prefix it left is readable

A random script is generated (seeded): a push every ``--push-every-s`` seconds on average (magnitude
50-600 N, any horizontal direction, 0.1-0.4 s) and a command naming one of the character's controllers
every ``--command-every-s`` seconds on average. The run writes its record (streaming: events and
trajectory parts as it goes). Every simulated minute the resident set size (VmRSS) is printed; a thread
samples it every 0.2 s wall, so the peak while the record is completed (trajectory.npz, plots) is seen
too. At the end the record is checked: summary status, trajectory.npz and trajectory.parts/ agree on the
sample count, time ranges and decimated reads load, events.jsonl reads. Verdict: RSS while simulating
flat within ``FLAT_TOLERANCE`` (20 %) after the first simulated minute; the extra memory taken while the
record is completed (matplotlib figures of at most ``render.plots.MAX_PLOT_SAMPLES`` samples) is printed.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

FLAT_TOLERANCE = 0.20
WARMUP_S = 60.0  # simulated seconds before memory is expected to be flat
RSS_SAMPLE_S = 0.2  # wall seconds between RSS samples of the watcher thread


def rss_mb() -> float:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    return float("nan")


class Watcher(threading.Thread):
    """Samples this process's RSS every RSS_SAMPLE_S wall seconds; ``peak(since)`` is the largest since."""

    def __init__(self):
        super().__init__(daemon=True)
        self.samples: list[tuple[float, float]] = []
        self.stop = threading.Event()

    def run(self) -> None:
        while not self.stop.is_set():
            self.samples.append((time.perf_counter(), rss_mb()))
            self.stop.wait(RSS_SAMPLE_S)

    def peak(self, since: float) -> float:
        return max((r for t, r in self.samples if t >= since), default=float("nan"))


def make_script(words: list[str], duration_s: float, push_every_s: float, command_every_s: float,
                seed: int) -> list[str]:
    rng = np.random.default_rng(seed)
    lines = []
    t = 1.0
    while True:
        t += float(rng.exponential(push_every_s))
        if t >= duration_s:
            break
        lines.append(f"{t:.3f} push {rng.uniform(50, 600):.1f} {rng.uniform(-180, 180):.1f} {rng.uniform(0.1, 0.4):.3f}")
    t = 1.0
    while True:
        t += float(rng.exponential(command_every_s))
        if t >= duration_s:
            break
        lines.append(f"{t:.3f} {words[int(rng.integers(len(words)))]}")
    return sorted(lines, key=lambda s: float(s.split()[0]))


def check_record(out: Path, complete: bool) -> dict:
    from stuntman.sim.record import PARTS_DIR, load_trajectory, read_events

    info = {}
    tr = load_trajectory(out, keys=("time",))
    n = len(tr["time"])
    info["samples"] = n
    assert n > 0 and np.all(np.diff(tr["time"]) > 0), "trajectory times are not increasing"
    t_end = float(tr["time"][-1])
    for a, b in ((0.0, min(5.0, t_end)), (t_end / 2, t_end / 2 + 5.0), (max(0.0, t_end - 3.0), None)):
        part = load_trajectory(out, a, b, keys=("time", "qpos"))
        assert len(part["time"]) == len(part["qpos"]) > 0 and np.isfinite(part["qpos"]).all()
    dec = load_trajectory(out, max_samples=1000, keys=("time",))
    info["decimated_samples"] = len(dec["time"])
    events = read_events(out / "events.jsonl")
    info["events"] = len(events)
    info["parts"] = len((out / PARTS_DIR / "index.jsonl").read_text().splitlines())
    if complete:
        import zipfile

        with zipfile.ZipFile(out / "trajectory.npz") as zf:
            info["npz_bytes"] = sum(i.compress_size for i in zf.infolist())
        z = np.load(out / "trajectory.npz")
        assert len(z["time"]) == n, "trajectory.npz and the parts disagree"
        summary = json.loads((out / "summary.json").read_text())
        info["status"] = summary["status"]
        info["sim_time"] = summary["sim_time"]
    return info


def soak(args) -> int:
    from stuntman.scenarios.runner import Session

    duration = args.sim_hours * 3600.0
    probe = Session(args.scenario, duration=0.1, write=False)
    words = [c.name for c in probe.pools[probe.world.characters[0].name]]
    script = make_script(words, duration, args.push_every_s, args.command_every_s, args.seed)
    n_push = sum(" push " in s for s in script)
    print(f"{args.scenario}: {duration:g} s simulated, {n_push} pushes, {len(script) - n_push} commands "
          f"({', '.join(words)})", flush=True)
    out = Path(args.out) if args.out else Path(tempfile.mkdtemp(prefix="soak-")) / "run"
    import stuntman.render.plots  # noqa: F401 - the libraries that complete the record, imported first, so
    import stuntman.render.timeline  # noqa: F401 - that the figures compare data held, not modules loaded
    watcher = Watcher()
    watcher.start()
    t0 = time.perf_counter()
    session = Session(args.scenario, seed=args.seed, out=out, commands=script, duration=duration)
    rows = []
    next_report = 0.0
    while session.tick():
        if session.t >= next_report:
            rows.append((session.t, rss_mb()))
            print(f"  t={session.t:9.1f} s  RSS {rows[-1][1]:7.1f} MB  wall {time.perf_counter() - t0:7.1f} s  "
                  f"status {session.status}", flush=True)
            next_report += args.report_every_s
    sim_wall = time.perf_counter() - t0
    w0 = time.perf_counter()
    result = session.finish()
    write_wall = time.perf_counter() - w0
    watcher.stop.set()
    watcher.join()
    write_peak = watcher.peak(w0)
    after = [r for t, r in rows if t >= WARMUP_S]
    base = after[0] if after else float("nan")
    top = max(after) if after else float("nan")
    sim_peak = watcher.peak(t0)
    print(f"simulated {session.t:.1f} s in {sim_wall:.1f} s wall ({session.t / sim_wall:.1f}x real time), status "
          f"{result.status}; record completed in {write_wall:.1f} s")
    print(f"RSS: {rows[0][1]:.1f} MB at start, {base:.1f} MB at {WARMUP_S:g} s, max {top:.1f} MB after it "
          f"({100 * (top / base - 1):+.1f} %), peak {sim_peak:.1f} MB in all, {write_peak:.1f} MB while writing")
    info = check_record(out, complete=True)
    print(f"record {out}: {json.dumps(info)}")
    flat = bool(after) and top <= base * (1 + FLAT_TOLERANCE)
    print(f"run memory flat within {100 * FLAT_TOLERANCE:.0f} % after the first minute: {'yes' if flat else 'NO'}; "
          f"completing the record took {write_peak - top:+.1f} MB more (bounded whatever the run's length: "
          f"trajectory.npz is streamed from the parts, the plots read at most "
          f"{stuntman.render.plots.MAX_PLOT_SAMPLES} samples)")
    if args.kill_after_s:
        killed_ok = kill_check(args, script)
        flat = flat and killed_ok
    return 0 if flat else 1


def kill_check(args, script: list[str]) -> bool:
    """Run `stuntman run` in a subprocess, SIGKILL it after --kill-after-s wall seconds, check the prefix."""
    tmp = Path(tempfile.mkdtemp(prefix="soak-kill-"))
    (tmp / "script.txt").write_text("\n".join(script) + "\n")
    out = tmp / "run"
    proc = subprocess.Popen([sys.executable, "-m", "stuntman.cli", "run", args.scenario, "--seed", str(args.seed),
                             "--duration", f"{args.sim_hours * 3600.0:g}", "--commands", str(tmp / "script.txt"),
                             "--out", str(out)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    time.sleep(args.kill_after_s)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    try:
        info = check_record(out, complete=False)
    except Exception as e:  # noqa: BLE001 - reported, it is the measurement
        print(f"killed after {args.kill_after_s:g} s: record NOT readable: {type(e).__name__}: {e}")
        return False
    print(f"killed after {args.kill_after_s:g} s: readable prefix {json.dumps(info)}")
    return True


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="stand-3d")
    ap.add_argument("--sim-hours", type=float, default=6.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--push-every-s", type=float, default=5.0)
    ap.add_argument("--command-every-s", type=float, default=30.0)
    ap.add_argument("--report-every-s", type=float, default=60.0, help="simulated seconds between RSS lines")
    ap.add_argument("--out", default=None, help="run directory (default: a new temporary one)")
    ap.add_argument("--kill-after-s", type=float, default=0.0, help="also SIGKILL a CLI run after this many wall s")
    args = ap.parse_args()
    if not (0 < args.sim_hours and math.isfinite(args.sim_hours)):
        ap.error("--sim-hours must be positive")
    return soak(args)


if __name__ == "__main__":
    sys.exit(main())
