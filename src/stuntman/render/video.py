"""Offscreen MP4 rendering of recorded trajectories (kinematic replay only).

Frames are produced by setting recorded ``qpos`` samples on a private
``MjData`` and calling ``mj_forward``; dynamics are never stepped.

What a frame shows: the sky and light of the replay page (a gradient skybox in
``colors.SKY_TOP`` / ``colors.SKY_HORIZON``, added to a copy of the world's
``MjSpec``; a headlight with more ambient light and the model's lights dimmed,
for about the page's brightness of floor and bodies), each character's trunk in its colour
(``colors.character_colour``) with its name above its head when there are
several, and a caption (time, then each character's active controller with a
swatch of the controller's colour). Shadows, reflections and multisampling
stay off: they cost most of the render time on a CPU (Mesa llvmpipe).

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
import dataclasses  # noqa: E402
import functools  # noqa: E402
import math  # noqa: E402
import re  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import imageio.v2 as imageio  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402
from PIL import Image, ImageDraw, ImageFont  # noqa: E402
from tqdm import tqdm  # noqa: E402

from .colors import (CHARACTER_TINT_BODIES, SKY_HORIZON, SKY_TOP, character_colour,  # noqa: E402
                     controller_colour, rgb01, rgb255)
from .timeline import Segment  # noqa: E402

GL_UNAVAILABLE_MESSAGE = (
    "cannot create an OpenGL context for offscreen rendering: set MUJOCO_GL=egl before "
    "mujoco is imported and install Mesa EGL (Debian: apt-get install libegl1 libgl1-mesa-dri)"
)

# Camera. Every view follows the tracked bodies; the name sets the direction it looks from
# (MuJoCo free-camera azimuth/elevation; characters start facing +x, a planar one moves in x-z).
CAMERA_SMOOTHING_S = 0.5  # time constant of the exponential follow filter
CAMERA_AZIMUTH_DEG = 135.0
CAMERA_ELEVATION_DEG = -15.0
CAMERA_VIEWS: dict[str, tuple[float, float]] = {
    "follow": (CAMERA_AZIMUTH_DEG, CAMERA_ELEVATION_DEG),  # three-quarter view from front-left, above
    "side": (90.0, -8.0),  # from the character's right (-y): a planar character's plane face-on
    "front": (180.0, -8.0),  # from in front (+x), looking back at the character
    "top": (90.0, -88.0),  # from above, x to the right (exactly -90 has no defined 'up')
}
CAMERAS = tuple(CAMERA_VIEWS)
DEFAULT_CAMERA = "follow"
CAMERA_BASE_DISTANCE_M = 4.0  # frames one standing adult
CAMERA_SPREAD_GAIN = 2.5  # extra distance per metre of tracked-body spread (radius)

# Sky and light (as on the replay page: a light sky, the scene lit from the camera and from above).
SKY_TEXTURE_NAME = "stuntman_sky"
SKY_TEXTURE_PX = 64  # gradient skybox resolution (a gradient needs few texels)
HEADLIGHT_AMBIENT = 0.2
HEADLIGHT_DIFFUSE = 0.35
HEADLIGHT_SPECULAR = 0.1
SCENE_LIGHT_SCALE = 0.8  # the model's own lights, dimmed so that the lit floor is not washed out

# Name labels above the characters' heads (drawn when there are at least LABEL_MIN_CHARACTERS).
LABEL_MIN_CHARACTERS = 2
LABEL_HEAD_BODY = "head"  # <character>/head; the character's root body when it has none
LABEL_ABOVE_M = 0.3  # label anchor this far above the head body's origin
LABEL_BOX_ALPHA = 0.75
LABEL_PADDING_PX = 3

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
CAPTION_NAME_LIGHTEN = 0.4  # character names in the caption: their colour this far towards white (legible on the box)
CAPTION_SWATCH_FRACTION = 0.8  # controller swatch side as a share of the font size
BITMAP_FONT_PX = 11  # height of PIL's built-in bitmap font (used without FreeType)

# Video size limits (--video-size); yuv420p needs even sizes.
MIN_VIDEO_PX = 16
MAX_VIDEO_PX = 4096
_SIZE_RE = re.compile(r"^\s*(\d+)\s*[xX]\s*(\d+)\s*$")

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


def parse_video_size(text: str) -> tuple[int, int]:
    """``'WIDTHxHEIGHT'`` (e.g. ``'1280x720'``) as ``(width, height)``; ValueError (one line) otherwise."""
    match = _SIZE_RE.match(str(text))
    if not match:
        raise ValueError(f"--video-size {text!r} must look like WIDTHxHEIGHT, e.g. 640x480")
    width, height = int(match.group(1)), int(match.group(2))
    _check_size(width, height)
    return width, height


def _check_size(width: int, height: int) -> None:
    for what, value in (("width", width), ("height", height)):
        if not MIN_VIDEO_PX <= value <= MAX_VIDEO_PX or value % 2:
            raise ValueError(f"video {what} {value} must be an even number of pixels from {MIN_VIDEO_PX} "
                             f"to {MAX_VIDEO_PX}")


@dataclasses.dataclass(frozen=True)
class VideoOptions:
    """How ``stuntman.run(..., video=VideoOptions(...))`` renders ``video.mp4`` (``video=True``: defaults).

    ``camera`` is one of ``CAMERAS`` (see ``CAMERA_VIEWS``); ``width`` and ``height`` are even, from
    ``MIN_VIDEO_PX`` to ``MAX_VIDEO_PX``; ``progress`` shows a progress bar on stderr while rendering
    (only on a terminal). Invalid values raise ValueError with a one-line message naming the choices.
    """

    width: int = 640
    height: int = 480
    camera: str = DEFAULT_CAMERA
    fps: int = 30
    progress: bool = False

    def __post_init__(self) -> None:
        if self.camera not in CAMERA_VIEWS:
            raise ValueError(f"unknown camera {self.camera!r}; valid: {', '.join(CAMERAS)}")
        _check_size(int(self.width), int(self.height))
        if int(self.fps) <= 0:
            raise ValueError(f"video fps must be positive, got {self.fps}")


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


RGB = tuple[int, int, int]
CaptionLine = tuple[list[tuple[str, RGB]], "RGB | None"]  # (text, colour) spans, then a swatch colour


def caption_lines(t: float, captions: dict[str, list[Segment]] | None) -> list[str]:
    """Caption text for time ``t``: a time line, then '<character>: <controller>' lines."""
    lines = [f"t = {t:.2f} s"]
    for character, segments in (captions or {}).items():
        name = active_controller(segments, t)
        lines.append(f"{character}: {CAPTION_NO_CONTROLLER if name is None else name}")
    return lines


def caption_rows(t: float, captions: dict[str, list[Segment]] | None,
                 character_rgb: dict[str, RGB] | None = None) -> list[CaptionLine]:
    """:func:`caption_lines` with colours: each character's name in its colour (``character_rgb``,
    white when absent) and a swatch in the active controller's colour (none without a controller)."""
    rows: list[CaptionLine] = [([(f"t = {t:.2f} s", CAPTION_TEXT_RGB)], None)]
    for character, segments in (captions or {}).items():
        name = active_controller(segments, t)
        colour = _lighten((character_rgb or {}).get(character, CAPTION_TEXT_RGB))
        text = CAPTION_NO_CONTROLLER if name is None else name
        swatch = None if name is None else rgb255(controller_colour(name))
        rows.append(([(f"{character}: ", colour), (text, CAPTION_TEXT_RGB)], swatch))
    return rows


def _lighten(rgb: RGB, towards_white: float = CAPTION_NAME_LIGHTEN) -> RGB:
    return tuple(round(v + towards_white * (255 - v)) for v in rgb)


@functools.lru_cache(maxsize=8)
def _caption_font(height_px: int) -> ImageFont.ImageFont | ImageFont.FreeTypeFont:
    """PIL default font sized for a frame of the given height (bitmap fallback without FreeType)."""
    size_px = max(CAPTION_MIN_FONT_PX, round(height_px * CAPTION_FONT_HEIGHT_FRACTION))
    try:
        return ImageFont.load_default(size=size_px)
    except (TypeError, ImportError, OSError):
        return ImageFont.load_default()


def _as_row(line: str | CaptionLine) -> CaptionLine:
    return ([(line, CAPTION_TEXT_RGB)], None) if isinstance(line, str) else line


def _blend_box(frame: np.ndarray, top: int, left: int, bottom: int, right: int, alpha: float,
               box_rgb: RGB = CAPTION_BOX_RGB) -> np.ndarray | None:
    """Blend ``frame[top:bottom, left:right]`` in place towards ``box_rgb``; return the region (a view)."""
    height_px, width_px = frame.shape[:2]
    top, left = max(top, 0), max(left, 0)
    bottom, right = min(bottom, height_px), min(right, width_px)
    if bottom <= top or right <= left:
        return None
    region = frame[top:bottom, left:right]
    box = np.asarray(box_rgb, dtype=np.float32)
    region[...] = (region * (1.0 - alpha) + box * alpha).astype(np.uint8)
    return region


def draw_caption(frame: np.ndarray, lines: list[str | CaptionLine]) -> None:
    """Draw ``lines`` in place in the top-left corner of an RGB frame on a dark box.

    A line is a string (white) or a :data:`CaptionLine` from :func:`caption_rows`: coloured text spans
    after an optional square swatch.
    """
    rows = [_as_row(line) for line in lines]
    height_px = frame.shape[0]
    font = _caption_font(height_px)
    font_px = getattr(font, "size", BITMAP_FONT_PX)
    line_pitch_px = round(font_px * CAPTION_LINE_SPACING)
    swatch_px = max(4, round(font_px * CAPTION_SWATCH_FRACTION))
    swatch_gap_px = swatch_px + CAPTION_PADDING_PX
    has_swatch = any(swatch is not None for _, swatch in rows)
    text_left_px = CAPTION_PADDING_PX + (swatch_gap_px if has_swatch else 0)
    text_width_px = max(int(math.ceil(sum(font.getlength(text) for text, _ in spans))) for spans, _ in rows)
    region = _blend_box(frame, CAPTION_MARGIN_PX, CAPTION_MARGIN_PX,
                        CAPTION_MARGIN_PX + 2 * CAPTION_PADDING_PX + line_pitch_px * len(rows),
                        CAPTION_MARGIN_PX + CAPTION_PADDING_PX + text_left_px + text_width_px, CAPTION_BOX_ALPHA)
    if region is None:
        return
    image = Image.fromarray(region)
    draw = ImageDraw.Draw(image)
    for index, (spans, swatch) in enumerate(rows):
        y = CAPTION_PADDING_PX + index * line_pitch_px
        if swatch is not None:
            top = y + (font_px - swatch_px) // 2 + 1
            draw.rectangle((CAPTION_PADDING_PX, top, CAPTION_PADDING_PX + swatch_px - 1, top + swatch_px - 1),
                           fill=tuple(swatch))
        x = float(text_left_px)
        for text, colour in spans:
            draw.text((x, y), text, fill=tuple(colour), font=font)
            x += font.getlength(text)
    region[...] = np.asarray(image)


def character_prefixes(model: mujoco.MjModel) -> list[str]:
    """Names of the model's characters, in scene order: the '<name>' of world children named '<name>/...'."""
    names: list[str] = []
    for body in range(1, model.nbody):
        name = model.body(body).name
        if int(model.body_parentid[body]) == 0 and "/" in name:
            prefix = name.split("/", 1)[0]
            if prefix not in names:
                names.append(prefix)
    return names


def character_tint_geoms(model: mujoco.MjModel, character: str) -> list[int]:
    """Geoms drawn in the character's colour: those of its bodies named in CHARACTER_TINT_BODIES."""
    bodies = {mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"{character}/{b}") for b in CHARACTER_TINT_BODIES}
    bodies.discard(-1)
    return [g for g in range(model.ngeom) if int(model.geom_bodyid[g]) in bodies]


def _label_bodies(model: mujoco.MjModel, characters: list[str]) -> dict[str, int]:
    """Per character, the body its name label floats above (its head, else its root)."""
    out = {}
    for c in characters:
        body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"{c}/{LABEL_HEAD_BODY}")
        if body < 0:
            roots = [b for b in range(1, model.nbody)
                     if int(model.body_parentid[b]) == 0 and model.body(b).name.startswith(f"{c}/")]
            body = roots[0] if roots else -1
        if body >= 0:
            out[c] = int(body)
    return out


def project_to_pixels(scene: mujoco.MjvScene, point: np.ndarray, width: int, height: int) -> tuple[float, float] | None:
    """Pixel (column, row from the top) of a world point in the last frame rendered from ``scene``,
    or None when it is behind the camera (perspective cameras, as mjr_render sets them up)."""
    cam = scene.camera[0]  # frustum and orientation are the same for both eyes
    # a mono render looks from between the two eye cameras (mjv_averageCamera)
    pos = 0.5 * (np.asarray(scene.camera[0].pos) + np.asarray(scene.camera[1].pos))
    forward, up = np.asarray(cam.forward), np.asarray(cam.up)
    rel = np.asarray(point, dtype=float) - pos
    depth = float(rel @ forward)
    near = float(cam.frustum_near)
    if depth <= near:
        return None
    right = np.cross(forward, up)
    x_near = near * float(rel @ right) / depth
    y_near = near * float(rel @ up) / depth
    top, bottom = float(cam.frustum_top), float(cam.frustum_bottom)
    half_width = float(cam.frustum_width) or 0.5 * (width / height) * (top - bottom)
    left = float(cam.frustum_center) - half_width
    return (x_near - left) / (2.0 * half_width) * width, (top - y_near) / (top - bottom) * height


def draw_label(frame: np.ndarray, text: str, centre_px: tuple[float, float], colour: RGB) -> None:
    """Draw ``text`` in place, centred at ``centre_px`` (column, row): white on a box in ``colour``."""
    font = _caption_font(frame.shape[0])
    font_px = getattr(font, "size", BITMAP_FONT_PX)
    width_px = int(math.ceil(font.getlength(text))) + 2 * LABEL_PADDING_PX
    height_px = round(font_px * CAPTION_LINE_SPACING) + LABEL_PADDING_PX
    left = int(round(centre_px[0] - width_px / 2))
    top = int(round(centre_px[1] - height_px / 2))
    if left < 0 or top < 0 or left + width_px > frame.shape[1] or top + height_px > frame.shape[0]:
        return  # only whole labels (a label cut by the frame edge reads as a different name)
    region = _blend_box(frame, top, left, top + height_px, left + width_px, LABEL_BOX_ALPHA, colour)
    image = Image.fromarray(region)
    ImageDraw.Draw(image).text((LABEL_PADDING_PX, LABEL_PADDING_PX // 2), text, fill=CAPTION_TEXT_RGB, font=font)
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
    """Create a Renderer with fast settings (no shadows or reflections; the skybox on), or raise
    RuntimeError if GL is unavailable.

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
    for flag in (mujoco.mjtRndFlag.mjRND_SHADOW, mujoco.mjtRndFlag.mjRND_REFLECTION):
        renderer.scene.flags[flag] = 0
    renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SKYBOX] = 1
    return renderer


def sky_spec(spec: mujoco.MjSpec) -> mujoco.MjSpec:
    """A copy of ``spec`` with the replay page's sky (a gradient skybox, SKY_TOP at the zenith to
    SKY_HORIZON at the horizon) unless it has a skybox already; ``spec`` itself is not changed."""
    out = spec.copy()
    if any(t.type == mujoco.mjtTexture.mjTEXTURE_SKYBOX for t in out.textures):
        return out
    top, horizon = np.array(rgb01(SKY_TOP)), np.array(rgb01(SKY_HORIZON))
    # MuJoCo's gradient runs from rgb1 (zenith) to rgb2 (nadir), linear in the direction's height, so it
    # is halfway at the horizon (the replay page draws the same function on a sky dome)
    nadir = np.clip(2.0 * horizon - top, 0.0, 1.0)
    out.add_texture(name=SKY_TEXTURE_NAME, type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
                    builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT, width=SKY_TEXTURE_PX, height=SKY_TEXTURE_PX,
                    rgb1=list(top), rgb2=list(nadir))
    return out


def _render_model(model: mujoco.MjModel | mujoco.MjSpec, width: int, height: int) -> mujoco.MjModel:
    """The model frames are drawn from: a compiled copy of the spec with the sky (:func:`sky_spec`), or a
    copy of the model; in both, an offscreen buffer of at least width x height, no multisampling, the
    lighting of the replay page (HEADLIGHT_*, SCENE_LIGHT_SCALE) and each character's trunk in its colour.

    What the caller passed in is left untouched: only the copy's visual settings and colours change.
    """
    if isinstance(model, mujoco.MjSpec):
        render_model = sky_spec(model).compile()
    else:
        render_model = copy.deepcopy(model)
    render_model.vis.global_.offwidth = max(int(render_model.vis.global_.offwidth), width)
    render_model.vis.global_.offheight = max(int(render_model.vis.global_.offheight), height)
    render_model.vis.quality.offsamples = 0
    render_model.vis.headlight.ambient[:] = HEADLIGHT_AMBIENT
    render_model.vis.headlight.diffuse[:] = HEADLIGHT_DIFFUSE
    render_model.vis.headlight.specular[:] = HEADLIGHT_SPECULAR
    render_model.light_diffuse[:] *= SCENE_LIGHT_SCALE
    for index, character in enumerate(character_prefixes(render_model)):
        rgb = rgb01(character_colour(index))
        for g in character_tint_geoms(render_model, character):
            render_model.geom_rgba[g, :3] = rgb
            render_model.geom_matid[g] = -1
    return render_model


def render_video(model: mujoco.MjModel | mujoco.MjSpec, times: np.ndarray, qpos: np.ndarray, out_path,
                 captions: dict[str, list[Segment]] | None = None,
                 track_bodies: list[int] | None = None,
                 fps: int = 30, width: int = 640, height: int = 480,
                 camera: str = DEFAULT_CAMERA, progress: bool = False) -> dict:
    """Render an MP4 of a recorded trajectory by kinematic replay.

    ``model`` is the world's ``MjSpec`` (the video gets the replay page's sky, see :func:`sky_spec`)
    or its compiled ``MjModel`` (drawn with the model's own sky: black unless it has a skybox).

    Each video frame at time k/fps (k = 0.. while <= ``times[-1]``) shows the
    recorded sample nearest in time, set on a private ``MjData`` followed by
    ``mj_forward`` (dynamics are never stepped). A free camera looking from the
    direction ``CAMERA_VIEWS[camera]`` follows the mean position of
    ``track_bodies`` (default: :func:`default_track_bodies`; model centre when
    empty) with exponential smoothing (``CAMERA_SMOOTHING_S``), backing off as
    the bodies spread apart. Each frame carries a caption: the time, then
    '<character>: <controller>' for every character in ``captions`` (the name in
    the character's colour, a swatch in the controller's); with two or more
    characters each has its name above its head. ``progress`` shows a tqdm bar
    on stderr (only when stderr is a terminal).

    Rendering uses a copy of the model whose offscreen buffer is enlarged
    to ``width`` x ``height`` if needed and whose multisampling is disabled;
    the model passed in is not modified. Odd frame sizes are rescaled to even
    ones by the encoder (yuv420p).

    Returns ``{'frames', 'seconds', 'fps_render', 'path', 'width', 'height', 'camera'}`` where
    ``seconds`` is the wall time of rendering plus encoding.

    Raises:
        ValueError: inconsistent ``times``/``qpos`` shapes or settings, an unknown ``camera``.
        RuntimeError: no OpenGL context can be created (see ``MUJOCO_GL``).
    """
    if camera not in CAMERA_VIEWS:
        raise ValueError(f"unknown camera {camera!r}; valid: {', '.join(CAMERAS)}")
    times = np.asarray(times, dtype=float)
    qpos = np.asarray(qpos, dtype=float)
    render_model = _render_model(model, width, height)
    _check_inputs(render_model, times, qpos, fps, width, height)
    out_path = Path(out_path)
    out_path.parent.mkdir(parents=True, exist_ok=True)

    data = mujoco.MjData(render_model)
    bodies = default_track_bodies(render_model) if track_bodies is None else list(track_bodies)
    fallback_centre = np.array(render_model.stat.center, dtype=float)
    frame_times, sample_indices = frame_sample_indices(times, fps)
    smoothing = 1.0 - math.exp(-1.0 / (fps * CAMERA_SMOOTHING_S))
    characters = character_prefixes(render_model)
    character_rgb = {c: rgb255(character_colour(i)) for i, c in enumerate(characters)}
    labels = _label_bodies(render_model, characters) if len(characters) >= LABEL_MIN_CHARACTERS else {}
    label_lift = np.array([0.0, 0.0, LABEL_ABOVE_M])

    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.azimuth, cam.elevation = CAMERA_VIEWS[camera]

    start_s = time.perf_counter()
    with _open_renderer(render_model, width, height) as renderer:
        frame = np.empty((height, width, 3), dtype=np.uint8)
        writer = imageio.get_writer(
            out_path, format="FFMPEG", mode="I", fps=fps, codec=VIDEO_CODEC,
            pixelformat=VIDEO_PIXEL_FORMAT, quality=VIDEO_QUALITY,
            macro_block_size=VIDEO_MACRO_BLOCK_PX, ffmpeg_log_level="error",
            output_params=["-preset", VIDEO_PRESET],
        )
        bar = tqdm(total=len(frame_times), desc=out_path.name, unit="frame", leave=False,
                   disable=None if progress else True)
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
                cam.lookat[:] = lookat
                cam.distance = distance
                renderer.update_scene(data, cam)
                renderer.render(out=frame)
                for character, body in labels.items():
                    at = project_to_pixels(renderer.scene, data.xpos[body] + label_lift, width, height)
                    if at is not None:
                        draw_label(frame, character, at, character_rgb[character])
                draw_caption(frame, caption_rows(float(frame_time), captions, character_rgb))
                writer.append_data(frame)
                bar.update(1)
        finally:
            bar.close()
            writer.close()
    wall_s = time.perf_counter() - start_s
    frames = len(frame_times)
    return {"frames": frames, "seconds": wall_s, "fps_render": frames / max(wall_s, 1e-9),
            "path": str(out_path), "width": width, "height": height, "camera": camera}
