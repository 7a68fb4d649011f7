"""`crowd`: several characters, each with its own supervisor, each recovering on its own."""

from __future__ import annotations

import stuntman


def test_crowd_characters_recover_on_their_own():
    r = stuntman.run("crowd", params={"n": 4}, seed=0, write=False)
    chars = r.summary["characters"]
    assert len(chars) == 4
    pushes = [e for e in r.events if e["event"] == "push"]
    assert {e["character"] for e in pushes} == set(chars)  # every character was pushed
    for name, c in chars.items():
        assert c["sequence"] == ["balance"], (name, c["sequence"])
        assert c["final"]["standing"] and c["audit"]["clean"]
    # each supervisor logs only its own character's decisions
    for e in r.events:
        if e["event"] == "activate":
            assert e["character"] in chars
