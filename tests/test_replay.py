"""The browser replay page: its embedded scene and poses, its size, and the page itself in headless Chromium.

The browser test needs Debian's ``chromium`` and ``chromium-driver`` and the ``selenium`` package; it is
skipped with a message naming what is missing (``.ci/run`` installs them so CI runs it).
"""

from __future__ import annotations

import io
import json
import os
import re
import shutil
import time

import mujoco
import numpy as np
import pytest
from PIL import Image

import stuntman
from stuntman import explain
from stuntman.render.colors import character_colour, controller_colour
from stuntman.render.replay import MAX_FPS, decode_array, write_replay
from stuntman.render.timeline import controller_segments
from stuntman.sim.record import read_events

MAX_PAGE_BYTES = 2_500_000  # a 10 s stand-3d run gives about 1.1 MB (three.js is 0.77 MB of it)
CHROMIUM_CANDIDATES = ("chromium", "chromium-browser", "/usr/bin/chromium")
CHROMEDRIVER_CANDIDATES = ("chromedriver", "/usr/bin/chromedriver", "/usr/lib/chromium/chromedriver")
CHROMIUM_FLAGS = (
    "--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
    "--disable-background-networking", "--disable-extensions", "--no-first-run", "--mute-audio",
    "--use-angle=swiftshader", "--enable-unsafe-swiftshader",  # WebGL on the CPU
    "--host-resolver-rules=MAP * ~NOTFOUND",  # no network: the page must work from the file alone
    "--window-size=900,640",
)
READY_TIMEOUT_S = 30.0
BLUE_MIN_PIXELS = 300  # the torso/pelvis (rgba 0.25 0.4 0.7) must cover at least this many pixels
RED_MIN_PIXELS = 100  # the right arm and leg (rgba 0.6 0.25 0.25)
MIN_DISTINCT_COLOURS = 200  # a blank or flat canvas has a handful
MIN_CHANGED_FRACTION = 0.01
PLAY_WAIT_S = 0.5  # standing vs lying on the floor changes at least this share of the pixels


@pytest.fixture(scope="module")
def run2d(tmp_path_factory):
    out = tmp_path_factory.mktemp("replay") / "r2d"
    stuntman.run("stand-2d", seed=0, out=out, duration=8.0)
    return out


@pytest.fixture(scope="module")
def run_two(tmp_path_factory):
    out = tmp_path_factory.mktemp("replay") / "tackle"
    stuntman.run("tackle", seed=0, out=out, duration=4.0)  # two characters, the tackle under way
    return out


@pytest.fixture(scope="module")
def run3d(tmp_path_factory):
    out = tmp_path_factory.mktemp("replay") / "r3d"
    stuntman.run("stand-3d", seed=0, out=out, duration=10.0)  # pushed down at 6 s, on the floor at 10 s
    return out


def _page_data(html: str) -> dict:
    match = re.search(r'<script type="application/json" id="stuntman-data">(.*?)</script>', html, re.S)
    assert match, "the page embeds its data"
    return json.loads(match.group(1))


def test_page_is_one_offline_file_of_reasonable_size(run3d):
    path = write_replay(run3d)
    assert path == run3d / "replay.html"
    html = path.read_text()
    size = path.stat().st_size
    assert size < MAX_PAGE_BYTES, f"replay.html of a 10 s run is {size} bytes"
    # nothing is loaded from elsewhere: no external scripts, stylesheets, images or module URLs
    assert not re.search(r"<(script|img|iframe)[^>]*\ssrc=", html, re.I)
    assert not re.search(r"<link\b", html, re.I)
    assert not re.search(r"""(import\s*\(?\s*["']https?:|from\s*["']https?:)""", html)
    assert "Three.js Authors" in html and "SPDX-License-Identifier: MIT" in html  # the inlined library
    for element in ('id="scene"', 'id="play"', 'id="speed"', 'id="timeline"', 'id="time"'):
        assert element in html
    assert [o for o in re.findall(r'<option value="([\d.]+)"', html)] == ["0.25", "0.5", "1", "2", "4"]


def test_scene_and_poses_follow_the_model(run3d, tmp_path):
    out = write_replay(run3d, tmp_path / "sub" / "page.html")
    assert out == tmp_path / "sub" / "page.html" and out.is_file()
    data = _page_data(out.read_text())
    m = mujoco.MjModel.from_xml_path(str(run3d / "model.xml"))
    traj = np.load(run3d / "trajectory.npz")

    names = {g["name"] for g in data["geoms"]}
    visible = {m.geom(g).name for g in range(m.ngeom) if m.geom_rgba[g][3] > 0}
    assert names == visible
    floor = next(g for g in data["geoms"] if g["name"] == "floor")
    assert floor["type"] == "plane" and "checker" in floor
    head = next(g for g in data["geoms"] if g["name"] == "c0/head_geom")
    assert head["type"] == "sphere" and head["size"][0] == pytest.approx(m.geom_size[m.geom("c0/head_geom").id][0])
    assert {g["type"] for g in data["geoms"]} >= {"plane", "capsule", "sphere", "box"}

    frame_times = decode_array(data["frame_times"])
    poses = decode_array(data["poses"])
    moving = data["bodies"]["moving"]
    assert poses.shape == (len(frame_times), len(moving), 7)
    assert np.all(np.diff(frame_times) <= 1.0 / 50 + 1e-6) and np.all(np.diff(frame_times) > 0)
    assert len(frame_times) <= MAX_FPS * float(traj["time"][-1]) + 2
    assert frame_times[0] == 0.0 and frame_times[-1] == pytest.approx(float(traj["time"][-1]), abs=1e-5)
    assert m.body("c0/pelvis").id in moving and m.body("c0/foot_r").id in moving

    d = mujoco.MjData(m)
    for k in (0, len(frame_times) // 2, len(frame_times) - 1):
        i = int(np.argmin(np.abs(traj["time"] - frame_times[k])))
        d.qpos[:] = traj["qpos"][i]
        mujoco.mj_kinematics(m, d)
        np.testing.assert_allclose(poses[k, :, :3], d.xpos[moving], atol=1e-5)
        np.testing.assert_allclose(np.abs(np.sum(poses[k, :, 3:] * d.xquat[moving], axis=1)), 1.0, atol=1e-5)
    # the pelvis falls: standing at the start, near the floor at the end
    pelvis = moving.index(m.body("c0/pelvis").id)
    assert poses[0, pelvis, 2] > 0.8 and poses[-1, pelvis, 2] < 0.35


def test_page_carries_segments_and_events(run2d):
    data = _page_data(write_replay(run2d).read_text())
    events = read_events(run2d / "events.jsonl")
    summary = json.loads((run2d / "summary.json").read_text())
    expected = controller_segments(events, summary["sim_time"])
    assert data["characters"] == ["c0"]
    assert [tuple(s) for s in data["segments"]["c0"]] == [tuple(s) for s in expected["c0"]]
    assert [s[2] for s in data["segments"]["c0"]] == ["balance", "default"]
    kinds = [e["event"] for e in data["events"]]
    assert kinds.count("push") == 2 and "failure" in kinds and "success" in kinds
    assert "activate" not in kinds
    assert set(data["colors"]) == {"balance", "default"}


def test_page_carries_curves_explanations_and_colours(run2d):
    data = _page_data(write_replay(run2d).read_text())
    traj = np.load(run2d / "trajectory.npz")
    # the score curves are the record's, for the whole pool; the COM curve is the record's at the pose frames
    curves = data["curves"]["c0"]
    assert curves["controllers"] == [str(n) for n in traj["controllers_c0"]]
    np.testing.assert_allclose(decode_array(curves["score_time"]), traj["score_time_c0"], atol=1e-6)
    np.testing.assert_allclose(decode_array(curves["scores"]), traj["scores_c0"], atol=1e-6)
    com_t, com = decode_array(curves["com_time"]), decode_array(curves["com"])
    np.testing.assert_allclose(com_t, decode_array(data["frame_times"]))
    rows = np.argmin(np.abs(traj["time"][None, :] - com_t[:, None]), axis=1)  # (the page's times are float32)
    np.testing.assert_allclose(com, traj["com_c0"][rows], atol=1e-5)
    # one decision mark per arbitration, carrying exactly what `stuntman explain` prints for it
    activations = [e for e in read_events(run2d / "events.jsonl") if e["event"] == "activate" and e.get("scores")]
    assert [d["t"] for d in data["decisions"]] == [e["t"] for e in activations]
    for d in data["decisions"]:
        assert d["explain"] == explain.explain(run2d, d["t"], d["character"])
    assert "activated 'default'" in data["decisions"][-1]["explain"]
    # colours: one per controller name (the whole pool), one per character
    assert data["colors"] == {n: controller_colour(n) for n in data["colors"]}
    assert set(data["colors"]) >= set(curves["controllers"])
    assert data["character_colors"] == {"c0": character_colour(0)}
    assert data["labels"] == {}  # one character: no name label over it


def test_two_characters_differ_on_the_page(run_two):
    data = _page_data(write_replay(run_two).read_text())
    assert data["characters"] == ["tackler", "target"]
    colours = data["character_colors"]
    assert colours == {"tackler": character_colour(0), "target": character_colour(1)}
    trunk = {c: {g["color"] for g in data["geoms"] if g["name"] in (f"{c}/pelvis_geom", f"{c}/chest_geom")}
             for c in data["characters"]}
    assert trunk == {c: {colours[c]} for c in data["characters"]}
    m = mujoco.MjModel.from_xml_path(str(run_two / "model.xml"))
    moving = data["bodies"]["moving"]
    assert {c: moving[j] for c, j in data["labels"].items()} == {c: m.body(f"{c}/head").id for c in data["characters"]}


def test_missing_files_are_named(tmp_path, run2d):
    from stuntman.render.replay import RunDirError

    with pytest.raises(RunDirError, match="no such directory"):
        write_replay(tmp_path / "nothing")
    partial = tmp_path / "partial"
    partial.mkdir()
    (partial / "events.jsonl").write_text((run2d / "events.jsonl").read_text())
    with pytest.raises(RunDirError, match="missing trajectory.npz, model.xml"):
        write_replay(partial)


def test_cli_view_writes_page_and_rejects_bad_dirs(run2d, tmp_path):
    from typer.testing import CliRunner

    from stuntman.cli import app

    target = tmp_path / "v.html"
    r = CliRunner().invoke(app, ["view", str(run2d), "--out", str(target)])
    assert r.exit_code == 0, r.output
    assert r.stdout.strip() == str(target) and target.stat().st_size > 100_000
    bad = CliRunner().invoke(app, ["view", str(tmp_path / "nope")])
    assert bad.exit_code == 2
    assert bad.stderr.startswith("error: ") and len(bad.stderr.strip().splitlines()) == 1
    assert "nope" in bad.stderr


# ---------------------------------------------------------------------------------------- browser
def _find(candidates) -> str | None:
    for c in candidates:
        found = shutil.which(c) or (c if os.path.isabs(c) and os.access(c, os.X_OK) else None)
        if found:
            return found
    return None


def _browser():
    chromium = _find(CHROMIUM_CANDIDATES)
    if chromium is None:
        pytest.skip("no Chromium installed (Debian: apt-get install chromium chromium-driver); "
                    "the browser replay test is skipped")
    driver_path = _find(CHROMEDRIVER_CANDIDATES)
    if driver_path is None:
        pytest.skip("no chromedriver installed (Debian: apt-get install chromium-driver); "
                    "the browser replay test is skipped")
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
    except ImportError:
        pytest.skip("the selenium package is not installed (pip install selenium); "
                    "the browser replay test is skipped")
    options = webdriver.ChromeOptions()
    options.binary_location = chromium
    for flag in CHROMIUM_FLAGS:
        options.add_argument(flag)
    return webdriver.Chrome(service=Service(driver_path), options=options)


def _canvas_rgb(driver) -> np.ndarray:
    png = driver.find_element("id", "scene").screenshot_as_png
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)


def _character_pixels(rgb: np.ndarray) -> tuple[int, int]:
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    blue = (b - r > 60) & (b > 110)
    red = (r - b > 50) & (r - g > 50)
    return int(blue.sum()), int(red.sum())


def _text(driver, element_id: str) -> str:
    return driver.find_element("id", element_id).text.strip()


def test_page_in_headless_chromium(run2d):
    page = write_replay(run2d)
    driver = _browser()
    try:
        driver.get(page.resolve().as_uri())
        deadline = time.monotonic() + READY_TIMEOUT_S
        state = None
        while time.monotonic() < deadline:
            state = driver.execute_script("return window.stuntmanReplay ? window.stuntmanReplay.state() : null")
            if state and state["ready"]:
                break
            time.sleep(0.05)
        assert state and state["ready"], "the page never became ready"
        assert state["webgl"], "WebGL unavailable: " + _text(driver, "message")
        assert state["duration"] == pytest.approx(8.0)

        # standing, inside the 'balance' band
        state = driver.execute_script("return window.stuntmanReplay.seek(3.0)")
        assert state["controllers"] == {"c0": "balance"}
        assert _text(driver, "controller-c0") == "balance" and _text(driver, "time") == "3.00"
        standing = _canvas_rgb(driver)
        packed = (standing[..., 0] << 16) | (standing[..., 1] << 8) | standing[..., 2]
        colours = len(np.unique(packed))
        assert colours > MIN_DISTINCT_COLOURS, f"the canvas looks blank ({colours} colours)"
        blue, red = _character_pixels(standing)
        assert blue > BLUE_MIN_PIXELS and red > RED_MIN_PIXELS, f"character not visible (blue {blue}, red {red})"

        # scrub the timeline like a user: click at 90% of the range input (t ~ 7.2 s, the 'default' band)
        from selenium.webdriver.common.action_chains import ActionChains

        slider = driver.find_element("id", "timeline")
        width = slider.size["width"]
        ActionChains(driver).move_to_element_with_offset(slider, int(0.4 * width), 0).click().perform()
        shown = float(_text(driver, "time"))
        assert 6.7 < shown < 7.7, f"clicking at 90% of the timeline showed t = {shown}"
        assert _text(driver, "controller-c0") == "default"
        lying = _canvas_rgb(driver)
        changed = np.mean(np.any(np.abs(lying - standing) > 30, axis=-1))
        assert changed > MIN_CHANGED_FRACTION, "the pose on screen did not change between 3 s and 7.2 s"
        blue, red = _character_pixels(lying)
        assert blue > BLUE_MIN_PIXELS // 3, "the fallen character is not in view (the camera must follow)"

        # the bands: one per controller, coloured, in order; the events are marked
        segments = driver.find_elements("css selector", "#band-c0 .segment")
        assert [s.get_attribute("data-controller") for s in segments] == ["balance", "default"]
        marks = [m.get_attribute("data-event") for m in driver.find_elements("css selector", "#band-c0 .mark")]
        assert marks.count("push") == 2 and "failure" in marks and "success" in marks

        # back into the 'balance' band through the API, then play at 0.25x (30 s of wall time to the end)
        driver.execute_script("window.stuntmanReplay.seek(1.0)")
        assert _text(driver, "controller-c0") == "balance"
        from selenium.webdriver.support.ui import Select

        Select(driver.find_element("id", "speed")).select_by_value("0.25")
        driver.find_element("id", "play").click()
        time.sleep(PLAY_WAIT_S)
        state = driver.execute_script("return window.stuntmanReplay.state()")
        assert state["playing"] and state["speed"] == 0.25 and 1.0 < state["t"] < 8.0, state
        # (a scripted click: WebDriver's synthetic input waits behind the frames software WebGL is drawing)
        driver.execute_script("document.getElementById('play').click()")
        paused = driver.execute_script("return window.stuntmanReplay.state()")
        assert not paused["playing"] and _text(driver, "play") == "Play"
    finally:
        driver.quit()


def _open(driver, page, fragment: str = ""):
    driver.get(page.resolve().as_uri() + fragment)
    deadline = time.monotonic() + READY_TIMEOUT_S
    state = None
    while time.monotonic() < deadline:
        state = driver.execute_script("return window.stuntmanReplay ? window.stuntmanReplay.state() : null")
        if state and state["ready"]:
            return state
        time.sleep(0.05)
    raise AssertionError("the page never became ready")


def _cursor_fraction(driver, element_id: str) -> float:
    """Where the plot's cursor line sits along its time axis (0 = start, 1 = end), from the layout."""
    return driver.execute_script("""
        const plot = document.getElementById(arguments[0]);
        const cursor = plot.querySelector('.plot-cursor');
        const r = plot.getBoundingClientRect(), c = cursor.getBoundingClientRect();
        const pad = 7;  // PLOT_PAD.left/right in replay.js (half the slider thumb)
        return (c.left - r.left - pad) / (r.width - 2 * pad);""", element_id)


def test_curves_explain_and_fragment_in_headless_chromium(run2d):
    page = write_replay(run2d)
    data = _page_data(page.read_text())
    driver = _browser()
    try:
        # #t=SECONDS opens the page at that time (and #time= too)
        state = _open(driver, page, "#t=3.5")
        assert state["t"] == pytest.approx(3.5) and _text(driver, "time") == "3.50"
        assert state["controllers"] == {"c0": "balance"}
        driver.execute_script("window.location.hash = '#time=7.25'")
        time.sleep(0.3)
        assert _text(driver, "time") == "7.25" and _text(driver, "controller-c0") == "default"

        # the curves under the view follow playback and scrubbing: their cursors sit at the time shown,
        # lined up with the slider, and their readouts are the record's values at that time
        for t in (2.0, 6.0):
            state = driver.execute_script(f"return window.stuntmanReplay.seek({t})")
            for plot in ("plot-scores-c0", "plot-com-c0"):
                assert _cursor_fraction(driver, plot) == pytest.approx(t / state["duration"], abs=0.01), plot
        traj = np.load(run2d / "trajectory.npz")
        k = int(np.searchsorted(traj["score_time_c0"], 6.0, side="right")) - 1
        names = [str(n) for n in traj["controllers_c0"]]
        best = names[int(np.argmax(traj["scores_c0"][k]))]
        assert state["curves"]["c0"]["scores"].startswith(f"{best} {int(traj['scores_c0'][k].max())}")
        assert state["curves"]["c0"]["com"].startswith("COM x ")
        slider = driver.find_element("id", "timeline").rect
        cursor = driver.find_element("css selector", "#plot-scores-c0 .plot-cursor").rect
        thumb_x = slider["x"] + 7 + (slider["width"] - 14) * 6.0 / state["duration"]
        assert abs(cursor["x"] - thumb_x) < 3, "the plot cursor is not under the slider's thumb"
        from selenium.webdriver.common.action_chains import ActionChains

        plot = driver.find_element("id", "plot-com-c0")
        ActionChains(driver).move_to_element_with_offset(plot, int(-0.25 * plot.size["width"]), 0).click().perform()
        shown = float(_text(driver, "time"))
        assert abs(shown - 0.25 * state["duration"]) < 0.3, f"clicking a plot at 25% showed t = {shown}"
        assert driver.execute_script("return window.location.hash") == f"#t={shown:.2f}"  # shareable address

        # a click on a decision mark shows what `stuntman explain` says for that arbitration
        marks = driver.find_elements("css selector", "#band-c0 .mark-decision")
        assert len(marks) == len(data["decisions"]) >= 2
        driver.execute_script("arguments[0].click()", marks[-1])
        assert driver.find_element("id", "explain").is_displayed()
        shown_text = driver.find_element("id", "explain-text").get_attribute("textContent")
        last = data["decisions"][-1]
        assert shown_text == explain.explain(run2d, last["t"], "c0") and "why:" in shown_text
        assert float(_text(driver, "time")) == pytest.approx(last["t"], abs=0.01)
        driver.find_element("id", "explain-close").click()
        assert not driver.find_element("id", "explain").is_displayed()
    finally:
        driver.quit()


def test_two_characters_have_colours_and_labels_in_headless_chromium(run_two):
    page = write_replay(run_two)
    driver = _browser()
    try:
        state = _open(driver, page, "#t=1.0")
        assert state["webgl"], "WebGL unavailable: " + _text(driver, "message")
        assert set(state["labels"]) == {"tackler", "target"} and all(v["shown"] for v in state["labels"].values())
        for c, i in (("tackler", 0), ("target", 1)):
            label = driver.find_element("id", f"label-{c}")
            assert label.text == c
            rgb = label.value_of_css_property("background-color")
            expected = tuple(int(character_colour(i)[k:k + 2], 16) for k in (1, 3, 5))
            assert tuple(int(v) for v in re.findall(r"\d+", rgb)[:3]) == expected
        left = sorted(v["left"] for v in state["labels"].values())
        assert left[1] - left[0] > 20, "the two labels sit on top of each other"
        rgb = _canvas_rgb(driver)
        blue = (rgb[..., 2] - rgb[..., 0] > 60) & (rgb[..., 2] > 110) & (rgb[..., 1] < 150)
        orange = (rgb[..., 0] - rgb[..., 2] > 90) & (rgb[..., 1] > 70) & (rgb[..., 0] > 150)
        assert blue.sum() > 150 and orange.sum() > 150, f"trunks in their colours: blue {blue.sum()}, orange {orange.sum()}"
    finally:
        driver.quit()
