"""The command line: bad input gives one line naming the valid choices and exit code 2."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys

import pytest

STUNTMAN = [sys.executable, "-m", "stuntman.cli"]


def _run(*args, cwd=None):
    env = dict(os.environ, MUJOCO_GL="egl")
    return subprocess.run(STUNTMAN + list(args), capture_output=True, text=True, cwd=cwd, env=env, timeout=300)


def test_list_json_names_everything():
    r = _run("list", "--json")
    assert r.returncode == 0, r.stderr
    data = json.loads(r.stdout)
    assert set(data["characters"]) == {"skeleton3d", "terminator2d"}
    assert {"balance", "default"} <= {c["name"] for c in data["controllers"]}
    assert {"stand-2d", "stand-3d"} <= {s["name"] for s in data["scenarios"]}
    assert all(c["package"] for c in data["controllers"])


@pytest.mark.parametrize("args,needle", [
    (["run", "no-such-scenario"], "valid: "),
    (["run", "stand-2d", "--command", "1.0 fly"], "valid: balance, default, push"),
    (["run", "stand-2d", "--command", "soon sit"], "not a number"),
    (["run", "stand-2d", "--command", "1.0 push 100 left"], "valid: forward, back"),
    (["run", "stand-3d", "--command", "1.0 push 100 sideways"], "valid: forward"),
    (["run", "stand-3d", "--command", "1.0 c9: balance"], "valid: c0"),
    (["run", "stand-3d", "--commands", "/no/such/file.txt"], "does not exist"),
])
def test_bad_input_is_one_line_exit_2(args, needle, tmp_path):
    r = _run(*args, "--out", str(tmp_path / "o"))
    assert r.returncode == 2, (r.returncode, r.stdout, r.stderr)
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: ") and needle in lines[0], r.stderr
    assert not (tmp_path / "o").exists()  # nothing half-written for bad input


def test_malformed_command_file(tmp_path):
    f = tmp_path / "cmds.txt"
    f.write_text("# a comment\n1.0 balance\nnot-a-command\n")
    r = _run("run", "stand-2d", "--commands", str(f), "--out", str(tmp_path / "o"))
    assert r.returncode == 2 and "cmds.txt:3" in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_run_writes_record_and_refuses_to_overwrite(tmp_path):
    out = tmp_path / "run"
    f = tmp_path / "cmds.txt"
    f.write_text("0.5 push 40 forward 0.1\n")
    r = _run("run", "stand-2d", "--seed", "1", "--out", str(out), "--duration", "1.5", "--commands", str(f))
    assert r.returncode == 0, r.stderr
    assert "audit clean=True" in r.stdout
    summary = json.loads((out / "summary.json").read_text())
    assert summary["seed"] == 1 and "0.5 c0: push 40 forward 0.1" in summary["commands"]
    again = _run("run", "stand-2d", "--out", str(out), "--duration", "0.5")
    assert again.returncode == 2 and "never overwritten" in again.stderr


def test_version_and_flags_shown_as_flags():
    import stuntman

    r = _run("--version")
    assert r.returncode == 0 and r.stdout.strip() == f"stuntman {stuntman.__version__}"
    for cmd in (["run"], ["play"], ["list"], ["describe"], ["learn", "train"], []):
        h = _run(*cmd, "--help")
        assert h.returncode == 0, h.stderr
        assert "<bool>" not in h.stdout, (cmd, h.stdout)  # flags take no value
    h = _run("run", "--help").stdout
    assert re.search(r"--video\s+Render", h) and re.search(r"--pool\s+<", h)


@pytest.mark.parametrize("args,needle", [
    (["run", "stand3d"], "did you mean 'stand-3d'"),
    (["describe", "balanse"], "did you mean 'balance'"),
    (["evaluate", "balanse"], "did you mean 'balance'"),
    (["evaluate", "balance", "--character", "skeleton3"], "did you mean 'skeleton3d'"),
    (["run", "falls", "--param", "direction=upward"],
     "bad value 'upward' for parameter 'direction' of scenario 'falls'; allowed: forward"),
    (["run", "crowd", "--n", "0"], "parameter 'n' of scenario 'crowd'; allowed: an integer from 1 to"),
    (["run", "stand-2d", "--pool", "+balanse"], "did you mean 'balance'"),
    (["run", "stand-2d", "--pool", "-fall"], "'fall' is not in c0's pool; it has: balance, default"),
    (["run", "stand-2d", "--pool", "-default"], "fallback"),
    (["run", "stand-2d", "--pool", "crouch"], "must be +NAME"),
    (["run", "stand-2d", "--pool", "+plunge-and-roll"], "does not support 'terminator2d'"),
    (["play", "stand-2d", "--pool", "+balanse"], "did you mean 'balance'"),
    (["run", "stand-2d", "--command", "1.0 balanse"], "did you mean 'balance'? valid: balance, default"),
    (["run", "stand-3d", "--command", "1.0 walk"], "'walk' is not in c0's pool (add it with --pool +walk)"),
])
def test_misspelled_names_and_bad_values_say_what_is_valid(args, needle, tmp_path):
    r = _run(*args, "--out", str(tmp_path / "o")) if args[0] in ("run", "play") else _run(*args)
    assert r.returncode == 2, (r.returncode, r.stdout, r.stderr)
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: ") and needle in lines[0], r.stderr
    assert not (tmp_path / "o").exists()


def test_pool_adds_and_removes_controllers(tmp_path):
    def first_and_sequence(out):
        events = [json.loads(x) for x in (out / "events.jsonl").read_text().splitlines()]
        first = next(e for e in events if e["event"] == "activate")
        return set(first["scores"]), json.loads((out / "summary.json").read_text())["characters"]["c0"]["sequence"]

    r = _run("run", "stand-2d", "--pool", "+walk", "--command", "0.5 walk", "--duration", "1.5",
             "--out", str(tmp_path / "add"))
    assert r.returncode == 0, r.stderr
    pool, sequence = first_and_sequence(tmp_path / "add")
    assert pool == {"balance", "default", "walk"} and sequence[:2] == ["balance", "walk"]
    r = _run("run", "stand-2d", "--pool=-balance", "--duration", "0.3", "--out", str(tmp_path / "remove"))
    assert r.returncode == 0, r.stderr
    pool, sequence = first_and_sequence(tmp_path / "remove")
    assert pool == {"default"} and sequence == ["default"]


def test_describe_a_scenario_and_a_controller():
    r = _run("describe", "falls", "--json")
    assert r.returncode == 0, r.stderr
    sc = json.loads(r.stdout)["scenario"]
    assert sc["duration_s"] > 0 and sc["script"] and sc["characters"][0]["kind"] == "skeleton3d"
    assert sc["characters"][0]["pool"] == ["balance", "fall", "default"]
    (p,) = sc["parameters"]
    assert p["name"] == "direction" and p["default"] == "forward" and "left" in p["allowed"]
    text = _run("describe", "stand-3d").stdout
    assert "pool: balance, fall, rollover, prone-to-standing, default" in text and "6.0 push 400 back" in text
    r = _run("describe", "fall", "--json")
    impls = {tuple(i["characters"]): i for i in json.loads(r.stdout)["controller"]["implementations"]}
    fall3d = impls[("skeleton3d",)]
    pre = fall3d["preconditions"]
    assert pre["op"] == "all" and any(p.get("op") == "any" for p in pre["parts"])  # the OR group kept
    assert fall3d["postconditions"] and fall3d["expected_performance"]
    assert fall3d["nominal_start"]["character"]["kind"] == "skeleton3d"
    text = _run("describe", "fall").stdout
    assert "any of:" in text and "pre-conditions:" in text and "nominal start:" in text


def test_list_descriptions_are_clean_sentences_and_json_carries_describe():
    r = _run("list")
    assert r.returncode == 0, r.stderr
    body = r.stdout.split("controllers:")[1].split("plugin problems")[0]
    rows = [ln for ln in body.splitlines() if ln.startswith("  ")]
    sentences = []
    for ln in rows:
        text = re.split(r"\] (?:\([^)]*\) )?", ln, maxsplit=1)[1]
        assert "`" not in text and text.endswith((".", "!", "?")), ln
        assert not re.search(r"\b(a|an|the|and|to|of)\.$", text), ln  # not cut mid-sentence
        sentences.append(text)
    controllers = [s for ln, s in zip(rows, sentences) if "[" in ln.split()[1]]
    assert len(set(controllers)) >= len(controllers) - 4  # rise/sit/lean-forward may say the same for 2D and 3D
    data = json.loads(_run("list", "--json").stdout)
    fall = [c for c in data["controllers"] if c["name"] == "fall"]
    assert len(fall) == 2 and all("preconditions" in c and "nominal_start" in c for c in fall)
    falls = next(s for s in data["scenarios"] if s["name"] == "falls")
    assert falls["parameters"][0]["name"] == "direction" and falls["characters"][0]["pool"]
    assert data["plugin_problems"] == [] or all(isinstance(p, str) for p in data["plugin_problems"])


def test_typed_package_ships_py_typed():
    from importlib import resources

    assert resources.files("stuntman").joinpath("py.typed").is_file()
    import tomllib
    from pathlib import Path

    pyproject = tomllib.loads((Path(__file__).resolve().parents[1] / "pyproject.toml").read_text())
    assert "py.typed" in pyproject["tool"]["setuptools"]["package-data"]["stuntman"]
