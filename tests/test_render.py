"""Tests for stuntman.render: controller timelines, colours and trajectory videos.

Models are small inline MJCF strings (characters are bodies named '<name>/...'); the command-line
tests run ``stuntman run`` itself.
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import imageio.v2 as imageio  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from PIL import Image  # noqa: E402

from stuntman.render import controller_segments, gl_available, plot_timeline, render_video  # noqa: E402
from stuntman.render.colors import (CONTROLLER_COLOURS, SKY_HORIZON, SKY_TOP, character_colour,  # noqa: E402
                                    controller_colour, rgb255)
from stuntman.render.timeline import _controller_colours  # noqa: E402
from stuntman.render.video import (CAMERA_VIEWS, CAMERAS, VideoOptions, default_track_bodies,  # noqa: E402
                                   frame_sample_indices, parse_video_size, project_to_pixels)

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
FPS = 30
WIDTH_PX, HEIGHT_PX = 640, 480
DURATION_S = 2.0
SAMPLE_DT_S = 0.01
SIDEWAYS_M = 3.0
SIDEWAYS_DIRECTION = np.array([1.0, 1.0]) / np.sqrt(2.0)  # perpendicular to the 135 deg view azimuth
SIDEWAYS_MOVE_S = 0.5  # the body slides 3 m during this time, then stays put
CAPTION_REGION_PX = (slice(0, 90), slice(0, 260))  # rows, cols of the caption box
CENTRE_TOLERANCE_FRACTION = 0.12  # tracked body centroid within 12% of the frame width of centre
RED_MIN, OTHER_MAX = 150, 90  # thresholds that pick the red body out of a grey scene

FALLING_XML = """
<mujoco>
  <worldbody>
    <light pos="0 0 5" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="20 20 0.1" rgba="0.5 0.5 0.5 1"/>
    <body name="dummy" pos="0 0 1.5">
      <freejoint/>
      <geom type="capsule" fromto="0 0 -0.4 0 0 0.4" size="0.12" rgba="1 0 0 1"/>
      <geom type="capsule" fromto="0 -0.3 0.3 0 0.3 0.3" size="0.06" rgba="1 0 0 1"/>
      <geom type="capsule" fromto="0 -0.1 -0.4 0 -0.1 -0.9" size="0.07" rgba="1 0 0 1"/>
    </body>
  </worldbody>
</mujoco>
"""

TWO_BODY_XML = """
<mujoco>
  <worldbody>
    <geom type="plane" size="5 5 0.1"/>
    <geom name="post" type="box" pos="2 0 0.5" size="0.1 0.1 0.5"/>
    <body name="a" pos="0 0 1"><freejoint/><geom type="capsule" size="0.1 0.3"/>
      <body name="a_arm"><joint type="hinge"/><geom type="capsule" size="0.05 0.2"/></body>
    </body>
    <body name="b" pos="1 0 1"><joint type="slide" axis="1 0 0"/><joint type="slide" axis="0 0 1"/>
      <joint type="hinge" axis="0 1 0"/><geom type="capsule" size="0.1 0.3"/></body>
    <body name="door" pos="3 0 1"><joint type="hinge"/><geom type="box" size="0.3 0.05 0.5"/></body>
  </worldbody>
</mujoco>
"""

EVENTS = [
    {"t": 0.0, "character": "alice", "event": "activate", "controller": "stand"},
    {"t": 0.0, "character": "bob", "event": "activate", "controller": "walk"},
    {"t": 0.5, "character": "alice", "event": "command", "controller": "stand"},
    {"t": 1.0, "character": "bob", "event": "push", "controller": "walk"},
    {"t": 1.2, "character": "bob", "event": "failure", "controller": "walk"},
    {"t": 1.2, "character": "bob", "event": "activate", "controller": "fall"},
    {"t": 1.5, "character": "alice", "event": "preempt", "controller": "stand"},
    {"t": 1.5, "character": "alice", "event": "activate", "controller": "walk"},
    {"t": 2.5, "character": "bob", "event": "success", "controller": "fall"},
    {"t": 2.5, "character": "bob", "event": "activate", "controller": "getup"},
]
SIM_TIME_S = 4.0
EXPECTED_SEGMENTS = {
    "alice": [(0.0, 1.5, "stand"), (1.5, 4.0, "walk")],
    "bob": [(0.0, 1.2, "walk"), (1.2, 2.5, "fall"), (2.5, 4.0, "getup")],
}

needs_gl = pytest.mark.skipif(not gl_available(), reason="no OpenGL context (set MUJOCO_GL=egl, install Mesa EGL)")


def test_controller_segments_two_characters() -> None:
    segments = controller_segments(EVENTS, SIM_TIME_S)
    assert segments == EXPECTED_SEGMENTS
    assert list(segments) == ["alice", "bob"]


def test_controller_segments_ignores_non_activate_and_empty() -> None:
    events = [{"t": 0.3, "character": "carol", "event": "push", "controller": "stand"}]
    assert controller_segments(events, 1.0) == {"carol": []}
    assert controller_segments([], 1.0) == {}


def test_plot_timeline_writes_png(tmp_path) -> None:
    out = tmp_path / "timeline.png"
    plot_timeline(controller_segments(EVENTS, SIM_TIME_S), EVENTS, SIM_TIME_S, out)
    assert out.read_bytes()[: len(PNG_MAGIC)] == PNG_MAGIC
    with Image.open(out) as image:
        pixels = np.asarray(image.convert("RGB"))
    assert len(np.unique(pixels.reshape(-1, 3), axis=0)) > 2
    import matplotlib.pyplot as plt

    assert plt.get_fignums() == []  # nothing left open in pyplot's registry


def test_default_track_bodies_are_mobile_roots() -> None:
    model = mujoco.MjModel.from_xml_string(TWO_BODY_XML)
    expected = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name) for name in ("a", "b")]
    assert default_track_bodies(model) == expected


def test_frame_sample_indices_nearest() -> None:
    times = np.array([0.0, 0.04, 0.1])
    frame_times, indices = frame_sample_indices(times, 20)
    np.testing.assert_allclose(frame_times, [0.0, 0.05, 0.1])
    assert indices.tolist() == [0, 1, 2]


def _falling_trajectory(model: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray]:
    """Kinematic 2 s trajectory: the body falls while sliding 3 m sideways (across the view)."""
    times = np.arange(0.0, DURATION_S + 0.5 * SAMPLE_DT_S, SAMPLE_DT_S)
    qpos = np.tile(model.qpos0, (times.size, 1))
    fall_m = np.minimum(0.5 * 9.81 * times**2, 0.5)
    slide_m = SIDEWAYS_M * np.clip(times / SIDEWAYS_MOVE_S, 0.0, 1.0)
    qpos[:, 0:2] = np.outer(slide_m, SIDEWAYS_DIRECTION)
    qpos[:, 2] = model.qpos0[2] - fall_m
    return times, qpos


def _read_frames(path) -> np.ndarray:
    """All frames of a video (iterated: the ffmpeg reader's len() is not a frame count)."""
    reader = imageio.get_reader(path)
    try:
        return np.stack([frame for frame in reader])
    finally:
        reader.close()


def _red_centroid_x(frame: np.ndarray) -> float:
    """Mean column of strongly red pixels."""
    red = (frame[..., 0] > RED_MIN) & (frame[..., 1] < OTHER_MAX) & (frame[..., 2] < OTHER_MAX)
    assert red.sum() > 50, "tracked body not visible"
    return float(np.nonzero(red)[1].mean())


@needs_gl
def test_render_video_frames_captions_and_tracking(tmp_path) -> None:
    model = mujoco.MjModel.from_xml_string(FALLING_XML)
    times, qpos = _falling_trajectory(model)
    captions = {"dummy": [(0.0, 1.0, "balance"), (1.0, DURATION_S, "fall")]}

    out = tmp_path / "captioned.mp4"
    info = render_video(model, times, qpos, out, captions=captions, fps=FPS, width=WIDTH_PX, height=HEIGHT_PX)
    assert info["path"] == str(out) and info["fps_render"] > 0
    assert abs(info["frames"] - FPS * DURATION_S) <= 1
    frames = _read_frames(out)
    assert abs(len(frames) - FPS * DURATION_S) <= 1 and len(frames) == info["frames"]
    assert frames.shape[1:] == (HEIGHT_PX, WIDTH_PX, 3)
    assert frames[0].std() > 5.0

    plain_out = tmp_path / "plain.mp4"
    render_video(model, times, qpos, plain_out, captions=None, fps=FPS, width=WIDTH_PX, height=HEIGHT_PX)
    plain = _read_frames(plain_out)
    caption_diff = np.abs(frames[-1][CAPTION_REGION_PX].astype(int) - plain[-1][CAPTION_REGION_PX]).mean()
    rest_diff = np.abs(frames[-1][HEIGHT_PX // 2:].astype(int) - plain[-1][HEIGHT_PX // 2:]).mean()
    assert caption_diff > 5.0 * max(rest_diff, 0.5)

    centre_tolerance_px = CENTRE_TOLERANCE_FRACTION * WIDTH_PX
    assert abs(_red_centroid_x(frames[0]) - WIDTH_PX / 2) < centre_tolerance_px
    assert abs(_red_centroid_x(frames[-1]) - WIDTH_PX / 2) < centre_tolerance_px

    # A camera that does not follow (tracking nothing -> model centre) loses the body.
    fixed_out = tmp_path / "fixed.mp4"
    render_video(model, times, qpos, fixed_out, track_bodies=[], fps=FPS, width=WIDTH_PX, height=HEIGHT_PX)
    fixed_last = _read_frames(fixed_out)[-1]
    red = (fixed_last[..., 0] > RED_MIN) & (fixed_last[..., 1] < OTHER_MAX)
    assert red.sum() == 0 or abs(np.nonzero(red)[1].mean() - WIDTH_PX / 2) > 2 * centre_tolerance_px


@needs_gl
def test_render_video_raises_offscreen_buffer_on_copy(tmp_path) -> None:
    model = mujoco.MjModel.from_xml_string(FALLING_XML)
    model.vis.global_.offwidth, model.vis.global_.offheight = 64, 48
    times, qpos = _falling_trajectory(model)
    info = render_video(model, times[:20], qpos[:20], tmp_path / "small.mp4", fps=10, width=160, height=120)
    assert info["frames"] == 2
    assert (model.vis.global_.offwidth, model.vis.global_.offheight) == (64, 48)


def test_render_video_rejects_bad_shapes(tmp_path) -> None:
    model = mujoco.MjModel.from_xml_string(FALLING_XML)
    with pytest.raises(ValueError):
        render_video(model, np.zeros(3), np.zeros((3, model.nq + 1)), tmp_path / "bad.mp4")


# ------------------------------------------------------------------------------------------- colours
def test_controller_colours_depend_on_the_name_only() -> None:
    first = _controller_colours({"c0": [(0.0, 1.0, "balance"), (1.0, 2.0, "default")]})
    alone = _controller_colours({"c0": [(0.0, 1.0, "default")], "c1": [(0.0, 1.0, "my-skill")]})
    assert first["default"] == alone["default"] == CONTROLLER_COLOURS["default"]
    assert alone["my-skill"] == controller_colour("my-skill") and alone["my-skill"].startswith("#")
    assert len(set(CONTROLLER_COLOURS.values())) == len(CONTROLLER_COLOURS)  # built-ins all differ
    assert controller_colour("supine-to-standing/rollover") == CONTROLLER_COLOURS["rollover"]
    assert character_colour(0) != character_colour(1)


def test_hashed_controller_colours_are_the_same_in_every_process() -> None:
    import subprocess
    import sys

    code = "from stuntman.render.colors import controller_colour as c; print(c('my-skill'), c('other/x'))"
    seen = {subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                           env={**os.environ, "PYTHONHASHSEED": seed}).stdout for seed in ("1", "2")}
    assert seen == {f"{controller_colour('my-skill')} {controller_colour('other/x')}\n"}


def test_timeline_bars_use_the_controller_colours(tmp_path) -> None:
    out = tmp_path / "timeline.png"
    plot_timeline(controller_segments(EVENTS, SIM_TIME_S), EVENTS, SIM_TIME_S, out)
    rgb = np.asarray(Image.open(out).convert("RGB")).astype(int)
    for name in ("stand", "walk", "fall"):
        near = np.all(np.abs(rgb - np.array(rgb255(controller_colour(name)))) <= 2, axis=-1).sum()
        assert near > 200, f"no {name} bar in {controller_colour(name)} ({near} px)"


# ------------------------------------------------------------------------------------ video options
def test_video_size_and_camera_are_validated() -> None:
    assert parse_video_size("1280x720") == (1280, 720) and parse_video_size(" 320X240 ") == (320, 240)
    for bad, message in (("big", "WIDTHxHEIGHT"), ("641x480", "even"), ("8x8", "from 16"), ("640x", "WIDTHxHEIGHT")):
        with pytest.raises(ValueError, match=message):
            parse_video_size(bad)
    with pytest.raises(ValueError, match="unknown camera 'left'; valid: follow, side, front, top"):
        VideoOptions(camera="left")
    assert set(CAMERAS) == {"follow", "side", "front", "top"}


def test_cli_rejects_bad_video_options_before_simulating(tmp_path) -> None:
    from typer.testing import CliRunner

    from stuntman.cli import app

    cases = (["--video", "--camera", "left"], ["--video", "--video-size", "640x481"],
             ["--video", "--video-size", "wide"], ["--camera", "top"])
    for args in cases:
        out = tmp_path / "never"
        r = CliRunner().invoke(app, ["run", "stand-2d", "--out", str(out), *args])
        assert r.exit_code == 2, (args, r.output)
        assert r.stderr.startswith("error: ") and len(r.stderr.strip().splitlines()) == 1, r.stderr
        assert not out.exists()
    assert "valid: follow, side, front, top" in CliRunner().invoke(
        app, ["run", "stand-2d", "--video", "--camera", "left"]).stderr


# ------------------------------------------------------------------------------ sky, colours, labels
TWO_CHARACTERS_XML = """
<mujoco>
  <worldbody>
    <light pos="0 0 5" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="0 0 0.1" rgba="0.55 0.55 0.55 1"/>
    <body name="a/pelvis" pos="0 -0.7 1"><freejoint/>
      <geom type="capsule" fromto="0 0 -0.3 0 0 0.3" size="0.16" rgba="0.5 0.5 0.5 1"/>
      <body name="a/head" pos="0 0 0.6"><geom type="sphere" size="0.12" rgba="0.85 0.7 0.58 1"/></body>
    </body>
    <body name="b/pelvis" pos="0 0.7 1"><freejoint/>
      <geom type="capsule" fromto="0 0 -0.3 0 0 0.3" size="0.16" rgba="0.5 0.5 0.5 1"/>
      <body name="b/head" pos="0 0 0.6"><geom type="sphere" size="0.12" rgba="0.85 0.7 0.58 1"/></body>
    </body>
  </worldbody>
</mujoco>
"""


def _first_frame(path) -> np.ndarray:
    reader = imageio.get_reader(path)
    try:
        return next(iter(reader)).astype(int)
    finally:
        reader.close()


def _hue_mask(frame: np.ndarray, colour: str) -> np.ndarray:
    """Pixels whose colour is a shade of ``colour`` (same dominant channel order, saturated)."""
    target = np.array(rgb255(colour), dtype=float)
    target_dir = (target - target.mean()) / np.linalg.norm(target - target.mean())
    centred = frame - frame.mean(axis=-1, keepdims=True)
    norm = np.linalg.norm(centred, axis=-1)
    return (norm > 40) & ((centred @ target_dir) > 0.95 * norm)


@needs_gl
def test_video_has_the_page_sky_character_colours_and_labels(tmp_path) -> None:
    spec = mujoco.MjSpec.from_string(TWO_CHARACTERS_XML)
    model = spec.compile()
    times = np.array([0.0, 0.1])
    qpos = np.tile(model.qpos0, (2, 1))
    captions = {"a": [(0.0, 0.1, "balance")], "b": [(0.0, 0.1, "fall")]}
    info = render_video(spec, times, qpos, tmp_path / "sky.mp4", captions=captions, fps=10, width=320, height=240)
    assert info["frames"] == 2 and info["camera"] == "follow"
    frame = _first_frame(tmp_path / "sky.mp4")
    sky = frame[:12, 200:].reshape(-1, 3).mean(axis=0)  # top right: above the horizon, no caption
    top, horizon = np.array(rgb255(SKY_TOP)), np.array(rgb255(SKY_HORIZON))
    assert np.all(sky >= np.minimum(top, horizon) - 12) and np.all(sky <= np.maximum(top, horizon) + 12), \
        f"sky is {sky}, not between {SKY_TOP} and {SKY_HORIZON}"
    # the same model without its spec has no sky: black (why the runner passes the spec)
    render_video(model, times, qpos, tmp_path / "black.mp4", fps=10, width=320, height=240)
    assert _first_frame(tmp_path / "black.mp4")[:12, 200:].mean() < 30
    # each character in its colour, with its name on a box in that colour above its head
    blue, orange = _hue_mask(frame, character_colour(0)), _hue_mask(frame, character_colour(1))
    assert blue.sum() > 300 and orange.sum() > 300, (blue.sum(), orange.sum())
    assert abs(np.nonzero(blue)[1].mean() - np.nonzero(orange)[1].mean()) > 40  # two bodies, apart
    for mask in (blue, orange):
        rows = np.nonzero(mask[60:])[0] + 60
        assert rows.min() < np.percentile(rows, 50) - 20  # a label above the trunk (a separate blob)
    assert _hue_mask(frame[:60, :120], CONTROLLER_COLOURS["balance"]).sum() > 10  # caption swatch


@needs_gl
def test_camera_views_and_label_projection() -> None:
    model = mujoco.MjModel.from_xml_string(
        "<mujoco><asset><material name='glow' emission='1' specular='0' rgba='1 0 0 1'/></asset>"
        "<worldbody><light pos='0 0 5' dir='0 0 -1' directional='true'/>"
        "<geom type='plane' size='5 5 0.1' rgba='0.5 0.5 0.5 1'/>"
        "<body name='ball' pos='0.5 -0.3 1.15'><freejoint/><geom type='sphere' size='0.06' material='glow'/></body>"
        "</worldbody></mujoco>")
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    width, height = 320, 240
    centroids = {}
    with mujoco.Renderer(model, height, width) as renderer:
        for name, (azimuth, elevation) in CAMERA_VIEWS.items():
            cam = mujoco.MjvCamera()
            cam.type = mujoco.mjtCamera.mjCAMERA_FREE
            cam.azimuth, cam.elevation, cam.distance = azimuth, elevation, 3.0
            cam.lookat[:] = [0.0, 0.0, 1.0]
            renderer.update_scene(data, cam)
            frame = renderer.render().astype(int)
            red = (frame[..., 0] > 150) & (frame[..., 1] < 80) & (frame[..., 2] < 80)
            assert red.sum() > 20, name
            centroid = np.array([np.nonzero(red)[1].mean(), np.nonzero(red)[0].mean()])
            projected = project_to_pixels(renderer.scene, data.xpos[1], width, height)
            assert projected is not None and np.allclose(projected, centroid, atol=1.5), (name, projected, centroid)
            centroids[name] = centroid
    # the views differ: the ball lands somewhere else in each
    names = list(centroids)
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            assert np.linalg.norm(centroids[a] - centroids[b]) > 10, (a, b)


def test_progress_bar_on_a_terminal(tmp_path) -> None:
    """`stuntman run --video` on a terminal shows a progress bar while rendering, then a closing line
    with the total time that lists every file written."""
    import fcntl
    import pty
    import struct
    import subprocess
    import sys
    import termios

    if not gl_available():
        pytest.skip("no OpenGL context")
    leader, follower = pty.openpty()
    fcntl.ioctl(follower, termios.TIOCSWINSZ, struct.pack("HHHH", 40, 120, 0, 0))
    out = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-m", "stuntman.cli", "run", "stand-2d", "--duration", "1.0", "--video",
                             "--video-size", "160x120", "--out", str(out)], stdout=follower, stderr=follower,
                            env={**os.environ, "MUJOCO_GL": "egl"})
    os.close(follower)
    chunks = []
    while True:
        try:
            chunk = os.read(leader, 4096)
        except OSError:
            break
        if not chunk:
            break
        chunks.append(chunk)
    assert proc.wait(timeout=120) == 0
    os.close(leader)
    text = b"".join(chunks).decode("utf-8", "replace")
    assert "video.mp4:" in text and "%|" in text and "frame/s" in text, text  # the tqdm bar
    closing = [line for line in text.replace("\r", "\n").splitlines() if line.startswith("done in ")]
    assert closing, text
    written = sorted(p.name + ("/" if p.is_dir() else "") for p in out.iterdir())
    assert closing[-1].endswith(", ".join(written)) and "video.mp4" in written
