"""Rendering of run records: controller timelines and plots (PNG), replay videos (MP4), the replay page
(HTML) and transition graphs, all with one colour per controller and per character (``colors``).

``render`` only reads run records; it never drives the simulation. It imports
no other stuntman subpackage, except that the replay page reads its record with
``stuntman.sim.record`` and embeds the text of ``stuntman.explain``.

``MUJOCO_GL`` defaults to ``egl`` (headless) here, before mujoco is imported.
MuJoCo reads the variable only on its first import in the process, so if some
other module imported mujoco earlier this default is too late; the CLI sets it
at start-up for that reason.
"""

import os

os.environ.setdefault("MUJOCO_GL", "egl")

from .timeline import Segment, controller_segments, plot_timeline  # noqa: E402
from .colors import character_colour, controller_colour  # noqa: E402
from .video import CAMERAS, VideoOptions, gl_available, parse_video_size, render_video  # noqa: E402

__all__ = ["CAMERAS", "Segment", "VideoOptions", "character_colour", "controller_colour", "controller_segments",
           "gl_available", "parse_video_size", "plot_timeline", "render_video"]
