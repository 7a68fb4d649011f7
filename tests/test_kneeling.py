"""Getting up via kneeling on terminator2d: ``kneel`` from prone, its chain from ``default`` and its
failure test on the knees; the first half of the work-in-progress ``kneel-to-stand`` (kneeling to a
hands-and-feet crouch). (Supine ``kneel`` and the rest of ``kneel-to-stand`` are not implemented yet.)"""

from __future__ import annotations

import math

import numpy as np
import pytest

import mujoco

import stuntman
from stuntman.control.actuation import ActuatorBank
from stuntman.controllers.kneeling import PRONE_LYING_DEG, KneelToStand, _on_hands_and_feet
from stuntman.learn.episode import HoldPose
from stuntman.sim.audit import Audit
from stuntman.sim.perturb import Perturbations, Push
from stuntman.sim.sensors import SensorSuite
from stuntman.learn.episode import run_episode
from stuntman.scenarios.base import Scenario
from stuntman.sim.world import CharacterConfig, World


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


def _run_unregistered(cls, seed, duration_s, push_n=None, until=None):
    """Nominal start, 0.3 s of the evaluation's perturbation process, then ``cls`` for ``duration_s``
    (stopping early when ``until(sensors)`` holds). Returns (sensors, controller, audit clean)."""
    rng = np.random.default_rng(seed)
    spec = cls.nominal_start("terminator2d")
    world = World([spec.character], spec.props)
    world.reset(rng)
    m, d = world.model, world.data
    ch = world.characters[0]
    suite, bank, perturb = SensorSuite(world), ActuatorBank(m, d, ch), Perturbations(world)
    hold = HoldPose(ch.info, spec.character.pose, rng.uniform(-0.03, 0.03, size=ch.nu))
    s = suite.update()[0]
    perturb.add_push(Push("c0", 0.0, float(rng.uniform(0, 40)) if push_n is None else push_n,
                          float(rng.choice([0.0, 180.0])), 0.3), s.heading)
    audit = Audit(world)
    ctrl = cls(ch.info)
    for k in range(int(round((0.3 + duration_s) / 0.02))):
        s = suite.update()[0]
        if k == 15:
            ctrl.on_activate(s)
        if k >= 15 and until is not None and until(s):
            break
        perturb.apply(float(d.time))
        bank.apply((ctrl if k >= 15 else hold).step(s))
        audit.before_step(perturb.expected)
        mujoco.mj_step(m, d, 10)
        assert audit.after_step()
    return suite.update()[0], ctrl, bool(audit.report()["clean"])


@pytest.mark.parametrize("seed", [0, 1])
def test_kneel_to_stand_wip_reaches_hands_and_feet(seed):
    """Work in progress: from the kneel, all fours, then both feet brought forward under the body."""
    s, ctrl, clean = _run_unregistered(KneelToStand, seed, 4.0, until=lambda s: _on_hands_and_feet(s))
    assert clean
    assert _on_hands_and_feet(s), sorted(s.contact_points)
    assert s.feet_on_ground and not ({"shank_l", "shank_r", "head", "torso"} & set(s.contact_points))
    assert ctrl.expected_performance(s, 1.0)
