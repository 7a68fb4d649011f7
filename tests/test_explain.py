"""`stuntman explain` on a known run."""

from __future__ import annotations

import re
import subprocess
import sys

import stuntman
from stuntman.explain import explain_text, nearest


def test_explain_the_failure_arbitration_of_stand_2d(tmp_path):
    r = stuntman.run("stand-2d", seed=0, out=tmp_path / "r")
    fail_t = next(e["t"] for e in r.events if e["event"] == "failure")
    e = nearest(r.out_dir, fail_t + 0.05)
    assert e["controller"] == "default" and e["t"] == fail_t
    text = explain_text(e)
    assert "-> default" in text and "balance" in text and "[FAILED] C_b:|com_vel|<0.3m/s" in text
    assert "excluded" in text
    first = explain_text(nearest(r.out_dir, 0.0))
    assert "-> balance" in first and "highest score (15 > 1)" in first
    assert "[FAILED]" not in first.split("default")[0]  # balance's conditions all held at t = 0
    cli = subprocess.run([sys.executable, "-m", "stuntman.cli", "explain", str(r.out_dir), "--t", "0"],
                         capture_output=True, text=True)
    assert cli.returncode == 0 and "-> balance" in cli.stdout


def test_explain_shows_the_or_group_of_a_winning_fall_and_the_check_that_failed(tmp_path):
    """falls: fall wins after balance fails; its pre-condition has an OR group of which only one part held.
    Flattened, that read as a winner beside [FAILED] checks; structured, the group holds."""
    from stuntman.explain import explain

    r = stuntman.run("falls", seed=0, out=tmp_path / "f", duration=3.0)
    t_fall = next(e["t"] for e in r.events if e["event"] == "activate" and e["controller"] == "fall")
    text = explain(r.out_dir, t_fall)
    fall_block = re.split(r"\n {4}(?=\S)", text.split("-> fall", 1)[1], maxsplit=1)[0]  # to the next controller
    lines = fall_block.splitlines()
    i = next(k for k, ln in enumerate(lines) if ln.strip().endswith("any of:"))
    assert lines[i].strip() == "[held] any of:"
    depth = len(lines[i]) - len(lines[i].lstrip())
    parts = []
    for ln in lines[i + 1:]:
        if len(ln) - len(ln.lstrip()) <= depth:
            break
        parts.append(ln.strip())
    assert any(p.startswith("[held]") for p in parts) and any(p.startswith("[FAILED]") for p in parts)
    assert lines[1].strip() == "[held] all of:"  # the whole pre-condition held: fall was eligible
    failure = next(e for e in r.events if e["event"] == "failure" and e["controller"] == "balance")
    assert f"balance failed at t = {failure['t']:.2f} s: {failure['reason']}" in text
    assert "expected performance failed: C_b:" in text


def test_explain_t_outside_the_run_is_an_error(tmp_path):
    r = stuntman.run("stand-2d", seed=0, out=tmp_path / "r", duration=1.0)
    for t in ("60", "-1"):
        cli = subprocess.run([sys.executable, "-m", "stuntman.cli", "explain", str(r.out_dir), "--t", t],
                             capture_output=True, text=True)
        assert cli.returncode == 2, cli
        assert cli.stderr.startswith("error: ") and "outside the run" in cli.stderr and "0 to 1 s" in cli.stderr
        assert len(cli.stderr.strip().splitlines()) == 1
    f = tmp_path / "file.txt"
    f.write_text("x")
    cli = subprocess.run([sys.executable, "-m", "stuntman.cli", "explain", str(f)], capture_output=True, text=True)
    assert cli.returncode == 2 and "is a file, not a run directory" in cli.stderr
