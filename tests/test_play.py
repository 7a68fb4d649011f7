"""`stuntman play`: a scripted live session is logged and replays exactly from its log."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np


def test_scripted_play_session_replays_to_the_same_trajectory(tmp_path):
    out, replay = tmp_path / "play", tmp_path / "replay"
    typed = "push 120 back 0.2\nnot-a-command\nc0: push 500 forward 0.2\n"
    p = subprocess.run([sys.executable, "-m", "stuntman.cli", "play", "stand-2d", "--speed", "20", "--duration", "3",
                        "--out", str(out)], input=typed, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    assert "unknown command 'not-a-command'" in p.stderr  # a bad command is reported, the session goes on
    session = (out / "session.txt").read_text().splitlines()
    assert len([ln for ln in session if not ln.startswith("#")]) == 2
    events = [json.loads(x) for x in (out / "events.jsonl").read_text().splitlines()]
    assert sum(e["event"] == "push" for e in events) == 3  # two typed + the scenario's own at ~2 s
    r = subprocess.run([sys.executable, "-m", "stuntman.cli", "run", "stand-2d", "--seed", "0", "--duration", "3",
                        "--commands", str(out / "session.txt"), "--out", str(replay)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    a, b = np.load(out / "trajectory.npz"), np.load(replay / "trajectory.npz")
    assert a["qpos"].shape == b["qpos"].shape and np.array_equal(a["qpos"], b["qpos"])
    assert np.array_equal(a["qvel"], b["qvel"])
