"""Offscreen MP4 rendering of recorded trajectories (kinematic replay only).

Frames are produced by setting recorded ``qpos`` samples on a private
``MjData`` and calling ``mj_forward``; dynamics are never stepped.

Headless GL: MuJoCo picks its OpenGL backend from ``MUJOCO_GL`` when
``mujoco`` is *first* imported anywhere in the process. This module (and
``stuntman.render``) default it to ``egl`` before importing mujoco, but if
another module imported mujoco earlier the setting has no effect -- which is
why the CLI also sets ``MUJOCO_GL`` at start-up, before any other import.
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import copy  # noqa: E402
import functools  # noqa: E402
import math  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import imageio.v2 as imageio  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402
from PIL import Image, ImageDraw, ImageFont  # noqa: E402

from .timeline import Segment  # noqa: E402

GL_UNAVAILABLE_MESSAGE = (
    "cannot create an OpenGL context for offscreen rendering: set MUJOCO_GL=egl before "
    "mujoco is imported and install Mesa EGL (Debian: apt-get install libegl1 libgl1-mesa-dri)"
)

# Camera.
CAMERA_SMOOTHING_S = 0.5  # time constant of the exponential follow filter
CAMERA_AZIMUTH_DEG = 135.0
CAMERA_ELEVATION_DEG = -15.0
CAMERA_BASE_DISTANCE_M = 4.0  # frames one standing adult
CAMERA_SPREAD_GAIN = 2.5  # extra distance per metre of tracked-body spread (radius)

# Caption.
CAPTION_FONT_HEIGHT_FRACTION = 1.0 / 26.0  # font size relative to the frame height
CAPTION_MIN_FONT_PX = 10
CAPTION_MARGIN_PX = 8  # gap between the frame corner and the caption box
CAPTION_PADDING_PX = 6  # gap between the box edge and the text
CAPTION_LINE_SPACING = 1.25  # line pitch as a multiple of the font size
CAPTION_BOX_RGB = (0, 0, 0)
CAPTION_BOX_ALPHA = 0.65  # 0 transparent .. 1 opaque
CAPTION_TEXT_RGB = (255, 255, 255)
CAPTION_NO_CONTROLLER = "-"
BITMAP_FONT_PX = 11  # height of PIL's built-in bitmap font (used without FreeType)

# Video encoding.
VIDEO_CODEC = "libx264"
VIDEO_PIXEL_FORMAT = "yuv420p"
VIDEO_QUALITY = 7  # imageio-ffmpeg scale 0 (worst) .. 10 (best)
VIDEO_MACRO_BLOCK_PX = 2  # yuv420p needs even sizes; larger values would rescale frames
VIDEO_PRESET = "veryfast"

FRAME_COUNT_EPS = 1e-9  # in frames: keeps a frame that lands exactly on times[-1] despite rounding
GL_PROBE_SIZE_PX = 16
_PROBE_XML = "<mujoco><worldbody><geom type='sphere' size='0.1'/></worldbody></mujoco>"
_FREE_OR_SLIDE = (int(mujoco.mjtJoint.mjJNT_FREE), int(mujoco.mjtJoint.mjJNT_SLIDE))


@functools.lru_cache(maxsize=1)
def gl_available() -> bool:
    """True if a ``mujoco.Renderer`` can be created here (probed once, then cached)."""
    try:
        model = mujoco.MjModel.from_xml_string(_PROBE_XML)
        with mujoco.Renderer(model, GL_PROBE_SIZE_PX, GL_PROBE_SIZE_PX) as renderer:
            renderer.update_scene(mujoco.MjData(model))
            renderer.render()
    except Exception:  # any backend failure (ImportError, FatalError, EGL errors) means "no"
        return False
    return True


def default_track_bodies(model: mujoco.MjModel) -> list[int]:
    """Children of the world body whose root joint can translate (free or slide joints).

    These are the roots of characters and loose props; welded/static bodies and
    bodies only hinged to the world are excluded.
    """
    bodies = []
    for body in range(1, model.nbody):
        if model.body_parentid[body] != 0:
            continue
        first = model.body_jntadr[body]
        joint_types = model.jnt_type[first:first + model.body_jntnum[body]]
        if any(int(kind) in _FREE_OR_SLIDE for kind in joint_types):
            bodies.append(body)
    return bodies


def frame_sample_indices(times: np.ndarray, fps: int) -> tuple[np.ndarray, np.ndarray]:
    """Video frame times k/fps (k = 0.. while <= times[-1]) and the nearest recorded sample of each."""
    frame_count = int(math.floor(float(times[-1]) * fps + FRAME_COUNT_EPS)) + 1
    frame_times = np.arange(max(frame_count, 1)) / float(fps)
    right = np.clip(np.searchsorted(times, frame_times), 0, len(times) - 1)
    left = np.clip(right - 1, 0, len(times) - 1)
    use_left = np.abs(frame_times - times[left]) <= np.abs(times[right] - frame_times)
    return frame_times, np.where(use_left, left, right)


def active_controller(segments: list[Segment], t: float) -> str | None:
    """Name of the controller whose segment covers time ``t`` (end inclusive), or None."""
    covering = None
    for t_start, t_end, name in segments:
        if t_start <= t <= t_end and (covering is None or t_start >= covering[0]):
            covering = (t_start, name)
    return None if covering is None else covering[1]


def caption_lines(t: float, captions: dict[str, list[Segment]] | None) -> list[str]:
    """Caption text for time ``t``: a time line, then '<character>: <controller>' lines."""
    lines = [f"t = {t:.2f} s"]
    for character, segments in (captions or {}).items():
        name = active_controller(segments, t)
        lines.append(f"{character}: {CAPTION_NO_CONTROLLER if name is None else name}")
    return lines


@functools.lru_cache(maxsize=8)
def _caption_font(height_px: int) -> ImageFont.ImageFont | ImageFont.FreeTypeFont:
    """PIL default font sized for a frame of the given height (bitmap fallback without FreeType)."""
    size_px = max(CAPTION_MIN_FONT_PX, round(height_px * CAPTION_FONT_HEIGHT_FRACTION))
    try:
        return ImageFont.load_default(size=size_px)
    except (TypeError, ImportError, OSError):
        return ImageFont.load_default()


def draw_caption(frame: np.ndarray, lines: list[str]) -> None:
    """Draw ``lines`` in place in the top-left corner of an RGB frame: white text on a dark box."""
    height_px, width_px = frame.shape[:2]
    font = _caption_font(height_px)
    font_px = getattr(font, "size", BITMAP_FONT_PX)
    line_pitch_px = round(font_px * CAPTION_LINE_SPACING)
    text_width_px = max(int(math.ceil(font.getlength(line))) for line in lines)
    box_right = min(width_px, CAPTION_MARGIN_PX + 2 * CAPTION_PADDING_PX + text_width_px)
    box_bottom = min(height_px, CAPTION_MARGIN_PX + 2 * CAPTION_PADDING_PX + line_pitch_px * len(lines))
    if box_right <= CAPTION_MARGIN_PX or box_bottom <= CAPTION_MARGIN_PX:
        return
    region = frame[CAPTION_MARGIN_PX:box_bottom, CAPTION_MARGIN_PX:box_right]
    box = np.asarray(CAPTION_BOX_RGB, dtype=np.float32)
    region[...] = (region * (1.0 - CAPTION_BOX_ALPHA) + box * CAPTION_BOX_ALPHA).astype(np.uint8)
    image = Image.fromarray(region)
    draw = ImageDraw.Draw(image)
    for index, line in enumerate(lines):
        draw.text((CAPTION_PADDING_PX, CAPTION_PADDING_PX + index * line_pitch_px), line,
                  fill=CAPTION_TEXT_RGB, font=font)
    region[...] = np.asarray(image)


def _camera_target(data: mujoco.MjData, bodies: list[int], fallback: np.ndarray) -> tuple[np.ndarray, float]:
    """Look-at point (mean body position) and framing distance for the tracked bodies."""
    if not bodies:
        return fallback.copy(), CAMERA_BASE_DISTANCE_M
    positions = data.xpos[bodies]
    centre = positions.mean(axis=0)
    spread_m = float(np.max(np.linalg.norm(positions - centre, axis=1)))
    return centre, CAMERA_BASE_DISTANCE_M + CAMERA_SPREAD_GAIN * spread_m


def _check_inputs(model: mujoco.MjModel, times: np.ndarray, qpos: np.ndarray, fps: int,
                  width: int, height: int) -> None:
    """Raise ValueError for inconsistent trajectory arrays or video settings."""
    if times.ndim != 1 or times.size == 0:
        raise ValueError(f"times must be a non-empty 1-D array, got shape {times.shape}")
    if qpos.shape != (times.size, model.nq):
        raise ValueError(f"qpos must have shape ({times.size}, {model.nq}), got {qpos.shape}")
    if np.any(np.diff(times) < 0):
        raise ValueError("times must be non-decreasing")
    if fps <= 0 or width <= 0 or height <= 0:
        raise ValueError(f"fps, width and height must be positive, got {fps}, {width}, {height}")


def _open_renderer(model: mujoco.MjModel, width: int, height: int) -> mujoco.Renderer:
    """Create a Renderer with fast settings, or raise RuntimeError if GL is unavailable.

    The cached :func:`gl_available` probe runs first: after one failed context
    creation some backends (e.g. GLFW without a display) abort the process on
    a second attempt, so a known-bad backend is never tried again.
    """
    if not gl_available():
        raise RuntimeError(GL_UNAVAILABLE_MESSAGE)
    try:
        renderer = mujoco.Renderer(model, height, width)
    except Exception as error:
        raise RuntimeError(GL_UNAVAILABLE_MESSAGE) from error
    for flag in (mujoco.mjtRndFlag.mjRND_SHADOW, mujoco.mjtRndFlag.mjRND_REFLECTION,
                 mujoco.mjtRndFlag.mjRND_SKYBOX):
        renderer.scene.flags[flag] = 0
    return renderer


def _render_model(model: mujoco.MjModel, width: int, height: int) -> mujoco.MjModel:
    """Copy of ``model`` with an offscreen buffer of at least width x height and no multisampling.

    The caller's model is left untouched: only the copy's visual settings change.
    """
    render_model = copy.deepcopy(model)
    render_model.vis.global_.offwidth = max(int(render_model.vis.global_.offwidth), width)
    render_model.vis.global_.offheight = max(int(render_model.vis.global_.offheight), height)
    render_model.vis.quality.offsamples = 0
    return render_model


def render_video(model: mujoco.MjModel, times: np.ndarray, qpos: np.ndarray, out_path,
                 captions: dict[str, list[Segment]] | None = None,
                 track_bodies: list[int] | None = None,
                 fps: int = 30, width: int = 640, height: int = 480) -> dict:
    """Render an MP4 of a recorded trajectory by kinematic replay.

    Each video frame at time k/fps (k = 0.. while <= ``times[-1]``) shows the
    recorded sample nearest in time, set on a private ``MjData`` followed by
    ``mj_forward`` (dynamics are never stepped). A free camera at fixed
    azimuth/elevation follows the mean position of ``track_bodies`` (default:
    :func:`default_track_bodies`; model centre when empty) with exponential
    smoothing (``CAMERA_SMOOTHING_S``), backing off as the bodies spread apart.
    Each frame carries a caption: the time, then '<character>: <controller>'
    for every character in ``captions``.

    Rendering uses a deep copy of ``model`` whose offscreen buffer is enlarged
    to ``width`` x ``height`` if needed and whose multisampling is disabled;
    the model passed in is not modified. Odd frame sizes are rescaled to even
    ones by the encoder (yuv420p).

    Returns ``{'frames', 'seconds', 'fps_render', 'path'}`` where ``seconds``
    is the wall time of rendering plus encoding.

    Raises:
        ValueError: inconsistent ``times``/``qpos`` shapes or settings.
        RuntimeError: no OpenGL context can be created (see ``MUJOCO_GL``).
    """
    times = np.asarray(times, dtype=float)
    qpos = np.asarray(qpos, dtype=float)
    _check_inputs(model, times, qpos, fps, width, height)
    out_path = Path(out_path)
    out_path.parent.mkdir(parents=True, exist_ok=True)

    render_model = _render_model(model, width, height)
    data = mujoco.MjData(render_model)
    bodies = default_track_bodies(render_model) if track_bodies is None else list(track_bodies)
    fallback_centre = np.array(render_model.stat.center, dtype=float)
    frame_times, sample_indices = frame_sample_indices(times, fps)
    smoothing = 1.0 - math.exp(-1.0 / (fps * CAMERA_SMOOTHING_S))

    camera = mujoco.MjvCamera()
    camera.type = mujoco.mjtCamera.mjCAMERA_FREE
    camera.azimuth = CAMERA_AZIMUTH_DEG
    camera.elevation = CAMERA_ELEVATION_DEG

    start_s = time.perf_counter()
    with _open_renderer(render_model, width, height) as renderer:
        frame = np.empty((height, width, 3), dtype=np.uint8)
        writer = imageio.get_writer(
            out_path, format="FFMPEG", mode="I", fps=fps, codec=VIDEO_CODEC,
            pixelformat=VIDEO_PIXEL_FORMAT, quality=VIDEO_QUALITY,
            macro_block_size=VIDEO_MACRO_BLOCK_PX, ffmpeg_log_level="error",
            output_params=["-preset", VIDEO_PRESET],
        )
        try:
            lookat, distance = None, CAMERA_BASE_DISTANCE_M
            for frame_time, sample in zip(frame_times, sample_indices):
                data.qpos[:] = qpos[sample]
                data.time = times[sample]
                mujoco.mj_forward(render_model, data)
                target, target_distance = _camera_target(data, bodies, fallback_centre)
                if lookat is None:
                    lookat, distance = target, target_distance
                else:
                    lookat = lookat + smoothing * (target - lookat)
                    distance = distance + smoothing * (target_distance - distance)
                camera.lookat[:] = lookat
                camera.distance = distance
                renderer.update_scene(data, camera)
                renderer.render(out=frame)
                draw_caption(frame, caption_lines(float(frame_time), captions))
                writer.append_data(frame)
        finally:
            writer.close()
    wall_s = time.perf_counter() - start_s
    frames = len(frame_times)
    return {"frames": frames, "seconds": wall_s, "fps_render": frames / max(wall_s, 1e-9),
            "path": str(out_path)}
