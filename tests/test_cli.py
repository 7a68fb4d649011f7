"""The command line: bad input gives one line naming the valid choices and exit code 2."""

from __future__ import annotations

import json
import os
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
