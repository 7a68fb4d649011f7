"""Plots in each run directory: COM against the support, head height and scores; and the support and
head height reconstructed from the record agree with what the live sensors measured."""

from __future__ import annotations

import json

import numpy as np
import pytest
from PIL import Image

import stuntman
from stuntman.render.plots import PLOT_FILES, reconstruct, signed_margin, write_run_plots
from stuntman.render.replay import RunDirError

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
MARGIN_TOLERANCE_M = 1e-3
HEAD_TOLERANCE_M = 5e-3  # the sensors read positions from the start of the last physics step (2 ms)


@pytest.fixture(scope="module")
def run3d(tmp_path_factory):
    out = tmp_path_factory.mktemp("plots") / "r3d"
    # 10 s of stand-3d without its get-up controllers: balance fails, default relaxes the body to the floor
    stuntman.run("stand-3d", seed=0, out=out, duration=10.0, pool=["-fall", "-rollover", "-prone-to-standing"])
    return out


@pytest.fixture(scope="module")
def run2d(tmp_path_factory):
    out = tmp_path_factory.mktemp("plots") / "r2d"
    stuntman.run("stand-2d", seed=0, out=out, duration=8.0)
    return out


def test_writes_three_plots(run3d):
    paths = write_run_plots(run3d)
    assert [p.name for p in paths] == list(PLOT_FILES) == ["com.png", "head_height.png", "scores.png"]
    for p in paths:
        assert p.parent == run3d and p.read_bytes()[:8] == PNG_MAGIC
        rgb = np.asarray(Image.open(p).convert("RGB"))
        assert len(np.unique(rgb.reshape(-1, 3), axis=0)) > 50, f"{p.name} looks empty"
    import matplotlib.pyplot as plt

    assert plt.get_fignums() == []  # nothing left open


def test_com_plot_has_rows_per_dimension(run2d, run3d):
    h3 = Image.open(write_run_plots(run3d)[0]).size[1]
    h2 = Image.open(write_run_plots(run2d)[0]).size[1]
    assert h3 > 1.5 * h2  # 3-D: x, y, velocity and a top view; planar: x and velocity


@pytest.mark.parametrize("scenario,duration", [("stand-3d", 1.0), ("stand-2d", 1.0), ("stand-3d", 2.3)])
def test_reconstruction_matches_the_sensors(scenario, duration, tmp_path):
    r = stuntman.run(scenario, seed=0, out=tmp_path / "r", duration=duration)
    final = r.summary["characters"]["c0"]["final"]
    rec = reconstruct(tmp_path / "r")["characters"]["c0"]
    assert rec["planar"] == (scenario == "stand-2d")
    assert final["com_in_support"] and not rec["outside"][-1]
    assert rec["margin"][-1] == pytest.approx(final["support_margin"], abs=MARGIN_TOLERANCE_M)
    assert rec["head_z"][-1] == pytest.approx(final["head_height"], abs=HEAD_TOLERANCE_M)


def test_support_and_head_over_a_fall(run3d):
    recon = reconstruct(run3d)
    rec = recon["characters"]["c0"]
    st = rec["support_time"]
    assert np.all(np.diff(st) > 0) and np.median(np.diff(st)) <= 0.02 + 1e-9
    standing = st < 2.0
    assert not rec["outside"][standing].any()  # quiet stance: the COM is over the feet
    width = rec["support_hi"][standing] - rec["support_lo"][standing]
    assert np.all((width[:, 0] > 0.15) & (width[:, 0] < 0.4))  # about one foot length in x
    assert np.all((width[:, 1] > 0.15) & (width[:, 1] < 0.5))  # both feet apart in y
    assert rec["outside"][st > 8.0].all()  # lying on the floor
    summary = json.loads((run3d / "summary.json").read_text())
    failure_t = next(e["t"] for e in map(json.loads, (run3d / "events.jsonl").read_text().splitlines())
                     if e["event"] == "failure")
    first_out = st[np.argmax(rec["outside"])]
    assert abs(first_out - failure_t) < 0.5  # leaves the support around the failure
    head = rec["head_z"]
    assert head[0] > 1.5 and head[-1] == pytest.approx(summary["characters"]["c0"]["final"]["head_height"],
                                                      abs=HEAD_TOLERANCE_M)


def test_signed_margin():
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    assert signed_margin(square, np.array([0.5, 0.25])) == pytest.approx(0.25)
    assert signed_margin(square, np.array([2.0, 0.5])) == pytest.approx(-1.0)
    assert signed_margin(square, np.array([2.0, 2.0])) == pytest.approx(-np.sqrt(2.0))
    assert signed_margin(square[:2], np.array([0.5, 0.5])) == pytest.approx(-0.5)
    assert signed_margin(np.zeros((0, 2)), np.array([0.0, 0.0])) == -np.inf


def test_missing_model_is_named(tmp_path, run2d):
    d = tmp_path / "part"
    d.mkdir()
    (d / "trajectory.npz").write_bytes((run2d / "trajectory.npz").read_bytes())
    with pytest.raises(RunDirError, match="missing model.xml"):
        write_run_plots(d)


def test_score_lines_use_each_controllers_colour(run2d):
    """scores.png draws every controller in its colour from render.colors (by name, not by order)."""
    from stuntman.render.colors import controller_colour
    from stuntman.render.plots import _darken

    rgb = np.asarray(Image.open(write_run_plots(run2d)[2]).convert("RGB")).astype(int)
    for name in ("balance", "default"):
        line = np.array([round(255 * v) for v in _darken(controller_colour(name))])
        near = np.all(np.abs(rgb - line) <= 12, axis=-1).sum()  # (anti-aliased lines over their band)
        assert near > 150, f"no {name} score line in {controller_colour(name)} darkened ({near} px)"
