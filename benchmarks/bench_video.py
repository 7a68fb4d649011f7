"""Render speed of ``stuntman.render.render_video`` on a recorded run (not a timed test).

    MUJOCO_GL=egl python benchmarks/bench_video.py RUN_DIR [--seconds 10] [--size 640x480] [--camera follow]

Renders the first ``--seconds`` of RUN_DIR's trajectory (captions from its events) to a temporary MP4
and prints frames, wall time and frames per second (rendering + captions + encoding), and the CPU time
it took (less sensitive to other work on a shared machine). Run it before and after a change to the video
path, on the same machine.
"""

from __future__ import annotations

import argparse
import inspect
import json
import os
import resource
import tempfile
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from stuntman.render import controller_segments, render_video  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("run_dir", type=Path)
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--size", default="640x480")
    ap.add_argument("--camera", default=None, help="camera view (if this version of render_video has one)")
    ap.add_argument("--repeats", type=int, default=2)
    a = ap.parse_args()
    width, height = (int(v) for v in a.size.split("x"))
    model = mujoco.MjModel.from_xml_path(str(a.run_dir / "model.xml"))
    traj = np.load(a.run_dir / "trajectory.npz")
    keep = traj["time"] <= a.seconds + 1e-9
    events = [json.loads(line) for line in (a.run_dir / "events.jsonl").read_text().splitlines() if line.strip()]
    segments = controller_segments(events, float(traj["time"][keep][-1]))
    kwargs = {"captions": segments, "width": width, "height": height}
    params = inspect.signature(render_video).parameters
    if a.camera is not None and "camera" in params:
        kwargs["camera"] = a.camera
    source = model
    if "spec" in params:  # a version that builds its sky from the model's spec
        kwargs["spec"] = mujoco.MjSpec.from_file(str(a.run_dir / "model.xml"))
    best, best_cpu = None, None
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(a.repeats):
            cpu0 = _cpu_s()
            info = render_video(source, traj["time"][keep], traj["qpos"][keep], Path(tmp) / "v.mp4", **kwargs)
            cpu = _cpu_s() - cpu0
            if best is None or info["fps_render"] > best["fps_render"]:
                best = info
            best_cpu = cpu if best_cpu is None else min(best_cpu, cpu)
    print(f"{best['frames']} frames at {width}x{height} in {best['seconds']:.2f} s: "
          f"{best['fps_render']:.1f} fps wall (best of {a.repeats}); CPU {best_cpu:.2f} s "
          f"(this process and ffmpeg) = {best['frames'] / best_cpu:.1f} frames per CPU second")


def _cpu_s() -> float:
    """User + system CPU time of this process (all its threads, e.g. Mesa's) and its waited-for children."""
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


if __name__ == "__main__":
    main()
