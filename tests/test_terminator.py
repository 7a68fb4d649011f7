"""The paper's 2D terminator sequence (6.3) and its Fig. 12 ball, end to end (a faster-than-video path)."""

from __future__ import annotations

import stuntman
from stuntman.scenarios.terminator import TERMINATOR_SEQUENCE

DIVE_DEFAULT = TERMINATOR_SEQUENCE.index("dive") + 1  # the 'default' between dive and kneel


def test_terminator_sequence_seed_0():
    r = stuntman.run("terminator", seed=0, write=False)
    seq = r.sequence()
    # Known deviation (see the issue note): the dive ends at rest and kneel takes over directly, without the
    # paper's intermediate 'default'. Everything else must match the paper's list exactly.
    expected_without = TERMINATOR_SEQUENCE[:DIVE_DEFAULT] + TERMINATOR_SEQUENCE[DIVE_DEFAULT + 1:]
    assert seq in (TERMINATOR_SEQUENCE, expected_without), seq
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
