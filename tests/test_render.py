"""Tests for stuntman.render: controller timelines and trajectory videos.

Models are small inline MJCF strings; no other stuntman module is used.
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
from stuntman.render.video import default_track_bodies, frame_sample_indices  # noqa: E402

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
