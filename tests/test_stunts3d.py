"""plunge-and-roll on the 3D skeleton (paper 6.2.2, Fig. 10) and the stairs-dive scenario."""

from __future__ import annotations

import math

import pytest

import stuntman
from stuntman.controllers.stunts import plunge_and_roll
from stuntman.learn.episode import evaluate
from stuntman.scenarios import registry as sr
from stuntman.scenarios.base import Scenario
from stuntman.sim.world import CharacterConfig

POOL = ["balance", "plunge-and-roll", "fall", "default"]


def _dive(script, seed=0, duration=7.0):
    inst = []
    orig = plunge_and_roll.PlungeAndRoll.on_activate

    def spy(self, s):
        inst.append(self)
        orig(self, s)

    plunge_and_roll.PlungeAndRoll.on_activate = spy
    try:
        sc = Scenario(name="dive", description="test", characters=[CharacterConfig("skeleton3d", "c0")],
                      duration_s=duration, pools={"c0": list(POOL)}, script=list(script))
        r = stuntman.run(sc, seed=seed, write=False)
    finally:
        plunge_and_roll.PlungeAndRoll.on_activate = orig
    return r, inst


def _outcome(r):
    ev = [e for e in r.events if e.get("controller") == "plunge-and-roll" and e["event"] in ("success", "failure")]
    return ev[0] if ev else None


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_plunge_and_roll_succeeds_from_standing(seed):
    r, inst = _dive(["1.0 plunge-and-roll 35"], seed=seed)
    out = _outcome(r)
    assert out is not None and out["event"] == "success", out
    fin = r.summary["characters"]["c0"]["final"]
    assert fin["orientation"] != "prone" and not fin["standing"]  # rolled onto the back / sitting
    assert fin["com"][0] > 0.8  # travelled forward
    assert r.summary["characters"]["c0"]["audit"]["clean"]
    c = inst[0]
    assert c.flight_s > 0.1  # a real flight phase before the hands touch
    assert abs(c.takeoff_measured_deg - 35.0) < 12.0  # the launch follows the commanded angle


def test_takeoff_angle_follows_the_command():
    angles = {}
    for ang in (15, 50):
        r, inst = _dive([f"1.0 plunge-and-roll {ang}"], seed=0)
        assert _outcome(r)["event"] == "success"
        angles[ang] = inst[0].takeoff_measured_deg
    assert angles[50] > angles[15] + 20.0, angles


def test_expected_performance_detects_a_push_back_during_the_takeoff():
    r, _ = _dive(["1.0 plunge-and-roll 30", "1.3 push 500 back 0.2"], seed=0)
    out = _outcome(r)
    assert out is not None and out["event"] == "failure", out
    assert "fall" in r.sequence() or "default" in r.sequence()


def test_refused_when_not_standing_still():
    r, _ = _dive(["1.0 push 120 forward 0.2", "1.1 plunge-and-roll 30"], seed=0, duration=3.0)
    refusals = [e for e in r.events if e["event"] == "command" and "refused" in str(e.get("reason", ""))]
    assert refusals and "plunge-and-roll" not in r.sequence()


def test_evaluate_from_nominal_start():
    eps = evaluate("plunge-and-roll", "skeleton3d", trials=4, seed=0)
    assert sum(e.label > 0 for e in eps) >= 3 and all(e.audit_clean for e in eps)


def test_stairs_dive_scenario():
    r = stuntman.run(sr.get("stairs-dive"), seed=0, write=False)
    assert r.sequence() == ["balance", "plunge-and-roll", "default"]
    fin = r.summary["characters"]["c0"]["final"]
    assert fin["pelvis_height"] < 0.4 and fin["com"][0] > 1.2  # down at the foot of the stairs
    assert r.summary["characters"]["c0"]["audit"]["clean"]


def test_params_reach_the_conditions_and_tackle_shares_the_takeoff():
    from stuntman.controllers import registry as creg
    from stuntman.controllers.stunts.tackle import Tackle, TackleParams
    from stuntman.sim.world import World

    info = World([CharacterConfig("skeleton3d", "c0")]).characters[0].info
    dive = creg.make("plunge-and-roll", info, params={"min_travel_m": 1.5, "posture_tol_rad": 0.2})
    assert "travelled>1.5m" in dive.post.label and "travelled>0.8m" in creg.make("plunge-and-roll", info).post.label
    assert dive.pre.label != plunge_and_roll.PlungeAndRoll.pre.label  # the posture tolerance is in the label
    tackle = creg.make("tackle", info)
    assert isinstance(tackle.params, TackleParams) and tackle.pre is Tackle.pre
    assert tackle.params.takeoff_deg_default == 12.0  # its own flat takeoff ...
    assert tackle.params.crouch_deg == plunge_and_roll.PlungeAndRollParams().crouch_deg  # ... plunge-and-roll's keyframes
    far = creg.make("tackle", info, params={"strike_min_z_m": 0.6, "posture_tol_rad": 0.2})
    assert "struck_above_0.6m" in far.post.label and far.pre.label != Tackle.pre.label
