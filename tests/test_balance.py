"""The balance controller (paper 6.1.1, Appendix A) and the default fallback, on both characters."""

from __future__ import annotations

import pytest

import stuntman
from stuntman.scenarios.base import Scenario
from stuntman.sim.world import CharacterConfig

KINDS = ["skeleton3d", "terminator2d"]


def _scenario(kind, script=(), duration=4.0):
    return Scenario(name=f"probe-{kind}", description="probe", characters=[CharacterConfig(kind, "c0")],
                    duration_s=duration, pools={"c0": ["balance", "default"]}, script=list(script))


@pytest.mark.parametrize("kind", KINDS)
def test_stands_unperturbed_for_60_s(kind):
    r = stuntman.run(_scenario(kind, duration=60.0), seed=1, write=False)
    c0 = r.summary["characters"]["c0"]
    assert c0["sequence"] == ["balance"]
    assert not [e for e in r.events if e["event"] == "failure"]
    f = c0["final"]
    assert f["standing"] and f["com_in_support"] and f["trunk_tilt_deg"] < 5.0
    assert abs(f["com_vel"][0]) < 0.05
    assert c0["audit"]["clean"]
    # balance reached its Appendix A post-condition (at rest, in posture) and kept control
    assert any(e["event"] == "success" and e["controller"] == "balance" for e in r.events)


# (direction, magnitude in N of a 0.2 s pelvis push) that the ankle strategy must absorb
SMALL = {"skeleton3d": [("forward", 120), ("back", 70), ("left", 100), ("right", 100), ("45", 90)],
         "terminator2d": [("forward", 120), ("back", 70)]}


@pytest.mark.parametrize("kind", KINDS)
def test_absorbs_small_pushes(kind):
    for direction, mag in SMALL[kind]:
        for seed in (0, 1):
            r = stuntman.run(_scenario(kind, [f"1.0 push {mag} {direction} 0.2"]), seed=seed, write=False)
            c0 = r.summary["characters"]["c0"]
            assert c0["sequence"] == ["balance"], (direction, mag, seed, r.events)
            assert c0["final"]["standing"], (direction, mag, seed)


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("direction", ["forward", "back"])
def test_reports_failure_beyond_its_reach_and_default_takes_over(kind, direction):
    r = stuntman.run(_scenario(kind, [f"1.0 push 450 {direction} 0.2"], duration=5.0), seed=0, write=False)
    kinds = [(e["event"], e["controller"]) for e in r.events]
    assert ("failure", "balance") in kinds
    fail = next(e for e in r.events if e["event"] == "failure")
    assert "C_b:" in fail["reason"]  # a balance condition (capture point / COM vs support) failed
    assert 1.0 < fail["t"] < 1.6  # detected early, while falling, not after landing
    assert r.sequence() == ["balance", "default"]
    f = r.summary["characters"]["c0"]["final"]
    assert not f["standing"] and f["pelvis_height"] < 0.5  # it really fell
