"""The paper's 2D terminator sequence (6.3) and its Fig. 12 ball, end to end (a faster-than-video path)."""

from __future__ import annotations

import stuntman
import pytest

from stuntman.scenarios.terminator import TERMINATOR_SEQUENCE


@pytest.mark.parametrize("seed", [0, 1])
def test_terminator_sequence_exact(seed):
    """The paper's list exactly, including the 'default' between dive (landed on the hands, body down) and
    kneel (prone at rest), with no failure before the final push (balance's failure there starts the fall)."""
    r = stuntman.run("terminator", seed=seed, write=False)
    assert r.sequence() == TERMINATOR_SEQUENCE, r.sequence()
    t_push = next(e["t"] for e in r.events if e["event"] == "push")
    early = [(e["t"], e["controller"], e["reason"]) for e in r.events if e["event"] == "failure" and e["t"] < t_push]
    assert not early, early
    dive_ok = [e for e in r.events if e["event"] == "success" and e["controller"] == "dive"]
    assert dive_ok and "hands_took_the_impact" in dive_ok[0]["reason"]
    c0 = r.summary["characters"]["c0"]
    assert c0["audit"]["clean"], c0["audit"]
    assert c0["final"]["lying"] and not c0["final"]["standing"]  # the final push knocked it down
    commands = [e["controller"] for e in r.events if e["event"] == "command" and e["reason"] == "accepted"]
    assert commands == ["sit", "lean-forward", "walk", "dive", "step-forward", "step-back"]


def test_terminator_ball_fig12():
    r = stuntman.run("terminator-ball", seed=0, write=False)
    assert r.sequence() == ["balance", "stand-to-step", "step-to-stand", "balance"]
    assert any(e["event"] == "throw" for e in r.events)
    c0 = r.summary["characters"]["c0"]
    assert c0["final"]["standing"] and c0["audit"]["clean"] and c0["audit"]["declared_prop_launches"] == 1
