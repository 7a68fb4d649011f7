"""The transition graph: edges from consecutive activations, labelled by what ended the previous
controller, counted over one run or many; drawn to SVG and PNG; the ``stuntman graph`` command."""

from __future__ import annotations

import json

import numpy as np
import pytest
from PIL import Image

import stuntman
from stuntman.render.graph import CAUSE_COLOURS, draw_graph, transition_graph, transitions
from stuntman.render.replay import RunDirError

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    base = tmp_path_factory.mktemp("graph")
    stuntman.run("stand-2d", seed=0, out=base / "r2d", duration=8.0)
    # stand-3d's pool without its get-up controllers: balance fails, default relaxes the body
    stuntman.run("stand-3d", seed=0, out=base / "r3d", duration=8.0, pool=["-fall", "-rollover", "-prone-to-standing"])
    # a command run: 'default' preempts balance, succeeds at once (at rest), balance takes over again
    stuntman.run("stand-2d", seed=1, out=base / "cmd", duration=8.0, commands=["1.0 default"])
    return base


def _edges(graph: dict) -> dict[tuple[str, str, str], int]:
    return {(e["source"], e["target"], e["cause"]): e["count"] for e in graph["edges"]}


def test_one_run_failure_edge(runs):
    g = transition_graph(runs / "r2d")
    assert [n["name"] for n in g["nodes"]] == ["balance", "default"]
    assert _edges(g) == {("balance", "default", "failure"): 1}
    assert g["transitions"] == 1
    balance = g["nodes"][0]
    assert balance["initial"] == 1 and balance["activations"] == 1


def test_aggregated_over_runs(runs):
    g = transition_graph([runs / "r2d", runs / "r3d", runs / "cmd"])
    assert g["runs"] == [str(runs / n) for n in ("r2d", "r3d", "cmd")]
    seq = json.loads((runs / "cmd" / "summary.json").read_text())["characters"]["c0"]["sequence"]
    assert seq == ["balance", "default", "balance", "default"]
    assert _edges(g) == {("balance", "default", "failure"): 3, ("balance", "default", "command"): 1,
                         ("default", "balance", "success"): 1}
    assert {n["name"]: n["initial"] for n in g["nodes"]} == {"balance": 3, "default": 0}
    assert g["transitions"] == 5


def test_cause_rules_on_an_event_log():
    ev = [
        ("activate", "balance", "no active controller"),
        ("success", "balance", "post-conditions hold"),  # holds: no transition yet
        ("command", "sit", "received 'sit'"),
        ("command", "sit", "refused: pre-conditions failed: x"),  # refused: ends nothing
        ("activate", "crouch", "poll while balance holds its post-condition"),  # caused by the success
        ("command", "sit", "accepted"),
        ("preempt", "crouch", "command sit"),
        ("activate", "sit", "command sit"),
        ("activate", "combo/a", "composite activated"),  # a composite's child: not a top-level node
        ("failure", "sit", "expected performance failed"),
        ("activate", "default", "after failure of sit"),
        ("activate", "balance", "after success of default"),  # no event logged: the reason decides
    ]
    events = [{"t": 0.1 * i, "character": "c0", "event": k, "controller": c, "reason": r}
              for i, (k, c, r) in enumerate(ev)]
    events.append({"t": 0.0, "character": "c1", "event": "activate", "controller": "default", "reason": ""})
    found, initial = transitions(events)
    assert [(t["source"], t["target"], t["cause"]) for t in found] == [
        ("balance", "crouch", "success"), ("crouch", "sit", "command"), ("sit", "default", "failure"),
        ("default", "balance", "success")]
    assert initial == {"balance": 1, "default": 1}
    assert all(t["character"] == "c0" for t in found)
    with_children, _ = transitions(events + [
        {"t": 1.5, "character": "c0", "event": "failure", "controller": "combo/a", "reason": ""},
        {"t": 1.5, "character": "c0", "event": "activate", "controller": "combo/b", "reason": ""}],
        include_children=True)
    assert ("combo/a", "combo/b", "failure") in [(t["source"], t["target"], t["cause"]) for t in with_children]


def test_draw_svg_and_png(runs, tmp_path):
    g = transition_graph([runs / "r2d", runs / "cmd"])
    svg, png = draw_graph(g, tmp_path / "out" / "tg")
    assert (svg, png) == (tmp_path / "out" / "tg.svg", tmp_path / "out" / "tg.png")
    text = svg.read_text()
    assert text.lstrip().startswith("<?xml") and "<svg" in text
    for label in ("failure x2", "command x1", "success x1", "balance", "default"):
        assert label in text, label
    assert png.read_bytes()[:8] == PNG_MAGIC
    rgb = np.asarray(Image.open(png).convert("RGB")).astype(int)
    for cause in ("failure", "command", "success"):
        colour = np.array([int(CAUSE_COLOURS[cause][i:i + 2], 16) for i in (1, 3, 5)])
        near = np.all(np.abs(rgb - colour) < 25, axis=-1).sum()
        assert near > 100, f"no {cause} edge drawn in its colour ({near} px)"


def test_self_loop_and_many_nodes(tmp_path):
    run = tmp_path / "syn"
    run.mkdir()
    seq = [("activate", "a", ""), ("failure", "a", ""), ("activate", "a", ""), ("success", "a", ""),
           ("activate", "b", ""), ("failure", "b", ""), ("activate", "c", ""), ("success", "c", ""),
           ("activate", "d", "")]
    run.joinpath("events.jsonl").write_text("".join(
        json.dumps({"t": 0.5 * i, "character": "c0", "event": k, "controller": c, "reason": r}) + "\n"
        for i, (k, c, r) in enumerate(seq)))
    g = transition_graph(run)
    assert _edges(g) == {("a", "a", "failure"): 1, ("a", "b", "success"): 1, ("b", "c", "failure"): 1,
                         ("c", "d", "success"): 1}
    svg, png = draw_graph(g, tmp_path / "syn_graph")
    assert svg.stat().st_size > 0 and png.stat().st_size > 0


def test_bad_input(tmp_path):
    with pytest.raises(RunDirError, match="no such directory"):
        transition_graph(tmp_path / "missing")
    (tmp_path / "empty").mkdir()
    with pytest.raises(RunDirError, match="missing events.jsonl"):
        transition_graph([tmp_path / "empty"])
    with pytest.raises(ValueError):
        transition_graph([])


def test_cli_graph(runs, tmp_path):
    from typer.testing import CliRunner

    from stuntman.cli import app

    r = CliRunner().invoke(app, ["graph", str(runs / "r2d"), str(runs / "r3d")])
    assert r.exit_code == 0, r.output
    assert r.stdout.split() == [str(runs / "r2d" / "transition_graph.svg"), str(runs / "r2d" / "transition_graph.png")]
    assert "failure x2" in (runs / "r2d" / "transition_graph.svg").read_text()
    stem = tmp_path / "g" / "mine"
    r = CliRunner().invoke(app, ["graph", str(runs / "cmd"), "--out", str(stem)])
    assert r.exit_code == 0 and r.stdout.split() == [f"{stem}.svg", f"{stem}.png"]
    bad = CliRunner().invoke(app, ["graph", str(runs / "r2d"), str(tmp_path / "nope")])
    assert bad.exit_code == 2
    assert bad.stderr.startswith("error: ") and len(bad.stderr.strip().splitlines()) == 1
    assert "nope" in bad.stderr and bad.stdout == ""


def test_nodes_are_filled_with_their_controllers_colour(runs, tmp_path):
    from stuntman.render.colors import controller_colour, rgb255

    _, png = draw_graph(transition_graph(runs / "r2d"), tmp_path / "colours")
    rgb = np.asarray(Image.open(png).convert("RGB")).astype(int)
    for name in ("balance", "default"):
        near = np.all(np.abs(rgb - np.array(rgb255(controller_colour(name)))) <= 2, axis=-1).sum()
        assert near > 1000, f"node {name} is not filled with {controller_colour(name)} ({near} px)"
