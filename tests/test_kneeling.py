"""Getting up via kneeling on terminator2d: ``kneel`` from prone, its chain from ``dive`` / ``default`` and its
failure test on the knees; ``kneel-to-stand`` (the dynamic lunge: half-kneel, lean, drive up, gather the rear
foot) from its nominal start, its chain kneel-to-stand -> step-to-stand -> balance and its failure test.
(Supine ``kneel`` is not implemented: its pre-conditions must reject a supine body.)"""

from __future__ import annotations

import math

import numpy as np
import pytest

import mujoco

import stuntman
from stuntman.control.actuation import ActuatorBank
from stuntman.controllers.getup.kneeling import KneelParams, KneelToStand
from stuntman.learn.episode import HoldPose
from stuntman.learn.episode import run_episode
from stuntman.scenarios.base import Scenario
from stuntman.sim.audit import Audit
from stuntman.sim.perturb import Perturbations, Push
from stuntman.sim.sensors import SensorSuite
from stuntman.sim.world import CharacterConfig, World


def _lying(pitch_deg, script=(), duration=6.0, pool=("balance", "kneel", "default")):
    cfg = CharacterConfig("terminator2d", "c0", pose=dict(KneelParams().prone_lying_deg), placement="ground",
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


def _dive_scenario(pool, duration):
    cfg = CharacterConfig("terminator2d", "c0")
    return Scenario(name="probe-dive-kneel", description="dive, then get up via kneeling", characters=[cfg],
                    duration_s=duration, pools={"c0": list(pool)}, script=["2.0 dive"])


def test_kneel_pre_holds_where_default_leaves_the_body_after_dive():
    """After ``dive`` and ``default``'s relaxed posture the body rests prone, propped on forearms and
    thighs with head, torso and pelvis off the floor: ``kneel``'s pre-condition must hold there."""
    from stuntman.controllers.getup.kneeling import Kneel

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
    """balance -> dive -> default -> kneel: the dive succeeds once landed (not yet at rest), default relaxes
    the body while it comes to rest, and kneel takes over from that prone rest at its first attempt."""
    r = stuntman.run(_dive_scenario(("balance", "dive", "kneel", "default"), 10.0), seed=seed, write=False)
    seq = r.sequence()
    assert r.summary["characters"]["c0"]["audit"]["clean"]
    assert seq == ["balance", "dive", "default", "kneel"], seq
    assert not [e for e in r.events if e["event"] == "failure"]
    assert ("success", "kneel") in [(e["event"], e["controller"]) for e in r.events]
    f = r.summary["characters"]["c0"]["final"]
    assert {"shank_l", "shank_r"} <= set(f["bodies_in_contact"]) and f["trunk_tilt_deg"] < 20.0
    assert not {"forearm_l", "forearm_r", "head", "torso"} & set(f["bodies_in_contact"])


DIVE_CHAIN = ["balance", "dive", "default", "kneel", "kneel-to-stand", "balance"]


@pytest.mark.parametrize("seed", [3, 7])
def test_dive_default_kneel_kneel_to_stand_balance_chain(seed):
    """The terminator's get-up, end to end from standing: dive -> default -> kneel -> kneel-to-stand ->
    balance, exactly, with no failure and a clean audit; the body ends standing."""
    pool = ("balance", "step-to-stand", "stand-to-step", "dive", "fall", "kneel", "kneel-to-stand", "default")
    r = stuntman.run(_dive_scenario(pool, 16.0), seed=seed, write=False)
    c0 = r.summary["characters"]["c0"]
    assert r.sequence() == DIVE_CHAIN, r.sequence()
    assert not [e for e in r.events if e["event"] == "failure"]
    assert c0["audit"]["clean"] and c0["final"]["standing"]


# resting prone states as ``default`` leaves them: the body is placed prone in a pose, default (the only
# other controller that applies) relaxes it until kneel's pre-conditions hold; kneel must succeed at once
RESTING_PRONE_POSES = {
    "relaxed": "relaxed",
    "straight": {},
    "arms_forward": {"shoulder_flexion": 150.0, "elbow_flexion": 30.0, "ankle_dorsiflexion": -30.0},
    "curled": {"hip_flexion": 40.0, "knee_flexion": 60.0, "shoulder_flexion": 90.0, "elbow_flexion": 60.0},
}


@pytest.mark.parametrize("pose", sorted(RESTING_PRONE_POSES))
def test_kneel_from_resting_prone_states_that_default_leaves(pose):
    cfg = CharacterConfig("terminator2d", "c0", pose=RESTING_PRONE_POSES[pose], placement="ground", pitch_deg=90.0)
    sc = Scenario(name="probe-kneel-rest", description="probe", characters=[cfg], duration_s=9.0,
                  pools={"c0": ["balance", "kneel", "default"]}, script=[], joint_noise_rad=0.05)
    r = stuntman.run(sc, seed=1, write=False)
    ends = [(e["event"], e["controller"]) for e in r.events if e["controller"] == "kneel"
            and e["event"] in ("success", "failure")]
    assert ends and ends[0] == ("success", "kneel"), (r.sequence(), ends)
    assert r.summary["characters"]["c0"]["audit"]["clean"]


def test_kneel_pre_rejects_supine_and_sampling_gives_both_outcomes():
    """No supine branch: a supine body at rest does not satisfy kneel's pre-conditions. The sampling bounds
    (hard shoves along the floor) make some starts fail kneel's physical test (|COM velocity|), others succeed."""
    from stuntman.controllers.getup.kneeling import Kneel
    from stuntman.learn.episode import evaluate

    r = stuntman.run(_lying(-90.0, duration=3.0), seed=0, write=False)
    assert "kneel" not in r.sequence(), r.sequence()
    eps = evaluate("kneel", "terminator2d", trials=8, seed=5, bounds=Kneel.sampling_bounds)
    labels = [e.label for e in eps]
    assert 1 in labels and -1 in labels, [(e.label, e.reason) for e in eps]
    assert all("com_vel" in e.reason for e in eps if e.label < 0)


# --- kneel-to-stand ---------------------------------------------------------------------------------------
K2S_GOOD_SEEDS = [0, 1, 3]  # seeds where the evaluation start satisfies the pre-condition and the lunge succeeds
K2S_CHAIN_SEEDS = [0, 2]
K2S_POOL = ("balance", "kneel-to-stand", "step-to-stand", "kneel", "default")


def _kneeling_scenario(script=(), duration=7.0, pool=K2S_POOL):
    spec = KneelToStand.nominal_start("terminator2d")
    return Scenario(name="probe-kneel-to-stand", description="probe", characters=[spec.character],
                    duration_s=duration, pools={"c0": list(pool)}, script=list(script))


@pytest.mark.parametrize("seed", K2S_GOOD_SEEDS)
def test_kneel_to_stand_nominal_start(seed):
    """From the tall kneel (after the evaluation's perturbation process) to a step stance: both feet down,
    the pelvis up, the COM inside the support and slow, only the feet touching."""
    ep = run_episode("kneel-to-stand", "terminator2d", np.random.default_rng(seed))
    assert ep.pre_held
    assert ep.label == 1, ep.reason
    assert ep.audit_clean


@pytest.mark.parametrize("seed", K2S_CHAIN_SEEDS)
def test_prone_kneel_kneel_to_stand_step_to_stand_balance_chain(seed):
    """The paper's get-up chain from lying prone: kneel -> kneel-to-stand -> balance, each taking over at its
    predecessor's success (``default`` may bridge the first settle); kneel-to-stand is a composite whose
    children (the lunge, then step-to-stand) are logged as kneel-to-stand/<child>."""
    r = stuntman.run(_lying(90.0, duration=12.0, pool=K2S_POOL), seed=seed, write=False)
    c0 = r.summary["characters"]["c0"]
    assert c0["audit"]["clean"]
    seq = [c for c in r.sequence() if c != "default"]
    assert seq[:3] == ["kneel", "kneel-to-stand", "balance"], r.sequence()
    ok = [e["controller"] for e in r.events if e["event"] == "success"]
    assert {"kneel", "kneel-to-stand", "kneel-to-stand/kneel-to-stand-lunge", "kneel-to-stand/step-to-stand"} <= set(ok), ok
    assert not [e for e in r.events if e["event"] == "failure"], r.events
    f = c0["final"]
    assert f["standing"] and set(f["bodies_in_contact"]) <= {"foot_l", "foot_r"}
    assert f["pelvis_height"] > 0.85 * 0.92


@pytest.mark.parametrize("push", ["1.5 push 400 forward 0.3", "1.5 push 300 back 0.3"])
def test_kneel_to_stand_reports_failure_when_pushed_hard(push):
    """A hard shove during the lunge throws the body over (forward) or back onto the hands: the expected
    performance (a physical test, not the time budget) reports failure and there is no success."""
    r = stuntman.run(_kneeling_scenario([push], duration=4.5, pool=("kneel-to-stand", "default")), seed=0,
                     write=False)
    kinds = [(e["event"], e["controller"]) for e in r.events]
    assert kinds[0] == ("activate", "kneel-to-stand"), kinds
    fail = [e for e in r.events if e["event"] == "failure" and e["controller"] == "kneel-to-stand"]
    assert fail and fail[0]["t"] > 1.5, kinds
    assert "expected performance failed" in fail[0]["reason"]
    assert ("success", "kneel-to-stand") not in kinds
    f = r.summary["characters"]["c0"]["final"]
    assert not f["standing"]


@pytest.mark.parametrize("corrected", [True, False])
def test_kneel_to_stand_lunge_on_a_female_body_uses_its_female_correction(corrected):
    """Issue 14: the female segment table's shorter thigh puts her hips lower on the rear knee, so the folded
    front leg's pointed foot catches the floor under the hips (as the man's does, further forward); with the
    male law she then pitched forward over it (evaluate --vary: female 0/28). The searched ``female_adjust``
    (lean back on the rear knee, a lower and slower drive) gets her to the held step stance."""
    from stuntman.control.params import FrozenMap
    from stuntman.controllers import registry as creg
    from stuntman.learn.episode import PerturbationBounds

    base = creg.get_class("kneel-to-stand-lunge", "terminator2d").default_params()
    p = base if corrected else base.replace(female_adjust=FrozenMap({k: 0.0 for k in base.female_adjust}))
    ep = run_episode("kneel-to-stand-lunge", "terminator2d", np.random.default_rng(0), PerturbationBounds(),
                     params=p, body={"height_m": 1.74, "mass_kg": 68.0, "sex": "female"})
    assert (ep.label > 0) == corrected, ep.reason
    assert ep.audit_clean


def test_kneel_to_stand_lunge_female_correction_leaves_the_male_law_alone():
    """``lunge_body_adjusted``: the male body runs the law as tuned (bit-identical default-body runs); a
    female body gets every correction added; a key that is not a number field is refused."""
    from types import SimpleNamespace

    from stuntman.control.params import FrozenMap
    from stuntman.controllers.getup.kneeling import KneelToStandParams, lunge_body_adjusted

    p = KneelToStandParams().replace(female_adjust=FrozenMap({"kneel_pitch_deg": -20.0, "press_m": 0.0}))
    male, female = SimpleNamespace(sex="male"), SimpleNamespace(sex="female")  # only the sex is read
    assert lunge_body_adjusted(p, male) is p
    q = lunge_body_adjusted(p, female)
    assert q.kneel_pitch_deg == pytest.approx(p.kneel_pitch_deg - 20.0) and q.press_m == p.press_m
    with pytest.raises(ValueError, match="kneel_deg"):
        lunge_body_adjusted(p.replace(female_adjust=FrozenMap({"kneel_deg": 1.0})), male)
