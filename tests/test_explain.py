"""`stuntman explain` on a known run."""

from __future__ import annotations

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
