"""Getting up via kneeling on terminator2d: ``kneel`` from prone, its chain from ``default`` and its
failure test on the knees. (Supine and ``kneel-to-stand`` are not implemented yet.)"""

from __future__ import annotations

import math

import numpy as np
import pytest

import stuntman
from stuntman.controllers.kneeling import PRONE_LYING_DEG
from stuntman.learn.episode import run_episode
from stuntman.scenarios.base import Scenario
from stuntman.sim.world import CharacterConfig


def _lying(pitch_deg, script=(), duration=6.0, pool=("balance", "kneel", "default")):
    cfg = CharacterConfig("terminator2d", "c0", pose=dict(PRONE_LYING_DEG), placement="ground",
                          pitch_deg=pitch_deg)
    return Scenario(name="probe-kneel", description="probe", characters=[cfg], duration_s=duration,
                    pools={"c0": list(pool)}, script=list(script))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_kneel_from_prone_nominal_start(seed):
    ep = run_episode("kneel", "terminator2d", np.random.default_rng(seed))
    assert ep.pre_held
    assert ep.label == 1, ep.reason
    assert ep.audit_clean


def test_kneel_from_prone_in_a_scenario_holds_kneeling():
    r = stuntman.run(_lying(90.0, duration=6.0), seed=0, write=False)
    c0 = r.summary["characters"]["c0"]
    assert c0["audit"]["clean"]
    assert r.sequence()[0] in ("kneel", "default") and "kneel" in r.sequence()
    assert ("success", "kneel") in [(e["event"], e["controller"]) for e in r.events]
    f = c0["final"]
    assert {"shank_l", "shank_r"} <= set(f["bodies_in_contact"])
    assert not {"forearm_l", "forearm_r", "head", "torso"} & set(f["bodies_in_contact"])
    assert f["trunk_tilt_deg"] < 20.0 and math.hypot(f["com_vel"][0], f["com_vel"][2]) < 0.1
    assert f["pelvis_height"] > 0.35  # really up on the knees, not sitting on the heels


def test_kneel_reports_failure_when_pushed_hard_on_its_knees():
    r = stuntman.run(_lying(90.0, ["4.5 push 400 forward 0.3"], duration=7.0), seed=0, write=False)
    kinds = [(e["event"], e["controller"]) for e in r.events]
    assert ("success", "kneel") in kinds
    fail = [e for e in r.events if e["event"] == "failure" and e["controller"] == "kneel"]
    assert fail and fail[0]["t"] > 4.5, kinds
    assert "expected performance failed" in fail[0]["reason"]  # a physical test, not the time budget
    f = r.summary["characters"]["c0"]["final"]
    assert f["trunk_tilt_deg"] > 20.0 or "forearm_l" in f["bodies_in_contact"]  # it really went down
