"""The 3D skill scenarios: supine-rise and tackle (two characters, each with its own supervisor)."""

from __future__ import annotations

import stuntman
from stuntman.scenarios import registry as sr


def test_supine_rise_ends_balanced():
    sc = sr.get("supine-rise")
    r = stuntman.run(sc, seed=0, write=False)
    assert r.sequence() == sc.expected_sequence["c0"]
    c0 = r.summary["characters"]["c0"]
    assert c0["final"]["standing"] and c0["audit"]["clean"]
    # the composite's children are logged under it
    kids = {e["controller"] for e in r.events if "/" in str(e.get("controller"))}
    assert {"supine-to-standing/rollover", "supine-to-standing/prone-to-standing"} <= kids


def test_tackle_two_supervisors_and_the_target_gets_up():
    sc = sr.get("tackle")
    r = stuntman.run(sc, seed=1, write=False)
    ch = r.summary["characters"]
    assert set(ch) == {"tackler", "target"}
    assert ch["tackler"]["sequence"] == ["balance", "walk", "tackle", "default"]  # tackles from the walk
    t = ch["target"]["sequence"]
    assert t[0] == "balance" and t[1] in ("default", "protective-step", "fall"), t  # knocked off balance
    # The tackler lies against the target; the get-ups do not wait for space by default (their
    # space_clearance_m is None: with 0.3 m the target stood again in 3/5 seeds instead of 5/5) and no route
    # loops (the attempt memory, supervisor rule 6).
    assert max(t.count(c) for c in set(t) - {"default", "balance"}) <= 3, t
    assert t[-2:] == ["prone-to-standing", "balance"], t  # ... and back up
    assert ch["target"]["final"]["standing"]
    assert all(ch[k]["audit"]["clean"] for k in ch)
    # each character's events are kept apart
    by = {e.get("character") for e in r.events}
    assert {"tackler", "target"} <= by
    struck = [e for e in r.events if e.get("character") == "tackler" and e["event"] == "success"
              and e["controller"] == "tackle"]
    assert struck and "struck" in struck[0]["reason"]
    # the target's balance failed because of the contact, not by itself
    first_fail = next(e for e in r.events if e.get("character") == "target" and e["event"] == "failure")
    t_tackle = next(e["t"] for e in r.events if e.get("character") == "tackler" and e["controller"] == "tackle")
    assert first_fail["controller"] == "balance" and first_fail["t"] > t_tackle


def test_tackle_misses_when_nobody_is_there():
    from stuntman.scenarios.base import Scenario
    from stuntman.sim.world import CharacterConfig

    sc = Scenario(name="miss", description="test", characters=[CharacterConfig("skeleton3d", "c0")], duration_s=6.0,
                  pools={"c0": ["balance", "tackle", "fall", "default"]}, script=["1.0 tackle 12"])
    r = stuntman.run(sc, seed=0, write=False)
    fails = [e for e in r.events if e["event"] == "failure" and e["controller"] == "tackle"]
    assert fails and "no_miss" in fails[0]["reason"]


def test_evaluate_tackle_with_a_bystander_target():
    from stuntman.learn.episode import evaluate

    eps = evaluate("tackle", "skeleton3d", trials=3, seed=0)
    assert sum(e.label > 0 for e in eps) >= 2 and all(e.audit_clean for e in eps)


def test_tackle_from_the_walk_misses_when_nobody_is_there():
    from stuntman.scenarios.base import Scenario
    from stuntman.sim.world import CharacterConfig

    sc = Scenario(name="miss-walk", description="test", characters=[CharacterConfig("skeleton3d", "c0")],
                  duration_s=6.0, pools={"c0": ["balance", "walk", "tackle", "fall", "default"]},
                  script=["1.0 walk", "3.5 tackle 12"])
    r = stuntman.run(sc, seed=0, write=False)
    assert r.sequence()[:3] == ["balance", "walk", "tackle"]
    fails = [e for e in r.events if e["event"] == "failure" and e["controller"] == "tackle"]
    assert fails and ("no_miss" in fails[0]["reason"] or "safeguard" in fails[0]["reason"]), fails
