"""Rendering of run records: controller timelines (PNG) and replay videos (MP4).

``render`` only reads run records; it never drives the simulation and imports
no other stuntman subpackage.

``MUJOCO_GL`` defaults to ``egl`` (headless) here, before mujoco is imported.
MuJoCo reads the variable only on its first import in the process, so if some
other module imported mujoco earlier this default is too late; the CLI sets it
at start-up for that reason.
"""

import os

os.environ.setdefault("MUJOCO_GL", "egl")

from .timeline import Segment, controller_segments, plot_timeline  # noqa: E402
from .video import gl_available, render_video  # noqa: E402

__all__ = ["Segment", "controller_segments", "gl_available", "plot_timeline", "render_video"]
