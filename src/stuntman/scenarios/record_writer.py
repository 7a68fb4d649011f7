"""Completes a run's record after the run: ``trajectory.npz`` and the final ``summary.json`` (data), then
what is rendered from them: ``timeline.png``, the run plots, ``loads.npz``/``loads.png`` and, if asked,
``video.mp4``.

The layer above the control loop: ``scenarios.runner.Session.finish`` calls ``write_record`` once, after
the last tick; nothing here runs during the simulation, and the loop modules (``sim.loop``,
``scenarios.runner``) import nothing from ``stuntman.render``. See ``stuntman.sim.record`` for the files.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from stuntman.sim.record import Trajectory, load_trajectory, write_json

if TYPE_CHECKING:
    from stuntman.scenarios.runner import Run
    from stuntman.sim.world import World


def write_record(result: "Run", traj: Trajectory, world: "World", video) -> None:
    """Write the record of a finished run into ``result.out_dir``; ``video``: False, True (the default
    ``VideoOptions``) or a ``render.VideoOptions``."""
    from stuntman.render import controller_segments, plot_timeline

    out = result.out_dir
    traj.save(out / "trajectory.npz")
    write_json(out / "summary.json", result.summary)
    sim_time = result.summary["sim_time"]
    segs = controller_segments(result.events, sim_time)
    plot_timeline(segs, result.events, sim_time, out / "timeline.png")
    from stuntman.render.plots import write_run_plots

    write_run_plots(out)
    if result.loads is not None:  # the loads audit's time series (sim.loads)
        import numpy as np

        from stuntman.render.loads_plot import plot_loads

        np.savez_compressed(out / "loads.npz", **result.loads)
        plot_loads(result.loads, result.summary, out / "loads.png")
    if video:
        from stuntman.render import VideoOptions, render_video

        opts = video if isinstance(video, VideoOptions) else VideoOptions()  # video=True: the defaults
        track = [ch.root_body for ch in world.characters]
        tr = load_trajectory(out, keys=("time", "qpos"))
        info = render_video(world.spec, tr["time"], tr["qpos"], out / "video.mp4", captions=segs,
                            track_bodies=track, fps=opts.fps, width=opts.width, height=opts.height,
                            camera=opts.camera, progress=opts.progress)
        result.summary["video"] = {"frames": info["frames"], "fps_render": round(info["fps_render"], 1),
                                   "seconds": round(info["seconds"], 2), "size": f"{opts.width}x{opts.height}",
                                   "camera": opts.camera}
        write_json(out / "summary.json", result.summary)
