"""Getting up via kneeling on terminator2d: ``kneel`` from prone, its chain from ``dive`` / ``default`` and its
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


def _dive_scenario(pool, duration):
    cfg = CharacterConfig("terminator2d", "c0")
    return Scenario(name="probe-dive-kneel", description="dive, then get up via kneeling", characters=[cfg],
                    duration_s=duration, pools={"c0": list(pool)}, script=["2.0 dive"])


def test_kneel_pre_holds_where_default_leaves_the_body_after_dive():
    """After ``dive`` and ``default``'s relaxed posture the body rests prone, propped on forearms and
    thighs with head, torso and pelvis off the floor: ``kneel``'s pre-condition must hold there."""
    from stuntman.controllers.kneeling import Kneel

    r = stuntman.run(_dive_scenario(("balance", "dive", "default"), 7.0), seed=0, write=False)
    assert r.sequence()[-1] == "default" and "dive" in r.sequence()
    f = r.summary["characters"]["c0"]["final"]
    assert f["orientation"] == "prone" and f["pelvis_height"] < 0.35
    assert not {"head", "torso", "pelvis"} & set(f["bodies_in_contact"])  # the case Sensors.lying misses
    # rebuild the final state in a fresh world (a test-side probe only) and evaluate the predicate
    world = World([CharacterConfig("terminator2d", "c0")])
    world.data.qpos[:] = r.trajectory["qpos"][-1]
    world.data.qvel[:] = r.trajectory["qvel"][-1]
    mujoco.mj_forward(world.model, world.data)
    s = SensorSuite(world).update()[0]
    ctrl = Kneel(world.characters[0].info)
    assert ctrl.preconditions(s) > 0, ctrl.pre.failed(s)


@pytest.mark.parametrize("seed", [0, 1])
def test_dive_then_kneel_chain(seed):
    """balance -> dive -> (default) -> kneel: kneel takes over from the prone rest that dive leaves."""
    r = stuntman.run(_dive_scenario(("balance", "dive", "kneel", "default"), 10.0), seed=seed, write=False)
    seq = r.sequence()
    assert r.summary["characters"]["c0"]["audit"]["clean"]
    assert seq[:2] == ["balance", "dive"] and "kneel" in seq and seq.index("kneel") > 1, seq
    assert set(seq[2:seq.index("kneel")]) <= {"default"}, seq
    assert ("success", "kneel") in [(e["event"], e["controller"]) for e in r.events]
    f = r.summary["characters"]["c0"]["final"]
    assert {"shank_l", "shank_r"} <= set(f["bodies_in_contact"]) and f["trunk_tilt_deg"] < 20.0
    assert not {"forearm_l", "forearm_r", "head", "torso"} & set(f["bodies_in_contact"])
