"""The stepping family on terminator2d (paper Table 1 StandToStep / StepToStand, Fig. 12, section 6.3).

Physics is asserted, not trajectories: who took over, that the character ends standing with a clean
audit, and that the expected performance reports failure when the push is beyond one step.
"""

from __future__ import annotations

import pytest

import stuntman
from stuntman.scenarios.base import Scenario
from stuntman.sim.world import CharacterConfig, PropConfig

POOL = ["balance", "stand-to-step", "step-to-stand", "step-forward", "step-back", "default"]


def _run(script, seed=0, duration=5.5, props=()):
    sc = Scenario(name="stepping-probe", description="stepping probe",
                  characters=[CharacterConfig("terminator2d", "c0")], duration_s=duration,
                  props=list(props), pools={"c0": POOL}, script=list(script))
    return stuntman.run(sc, seed=seed, write=False)


def _ends_standing(r):
    c0 = r.summary["characters"]["c0"]
    assert c0["audit"]["clean"]
    assert c0["final"]["standing"], c0["final"]
    assert r.sequence()[-1] == "balance"


@pytest.mark.parametrize("direction,seed", [("back", 0), ("forward", 1)])
def test_push_protective_step_then_back_to_balance(direction, seed):
    r = _run([f"2.0 push 220 {direction} 0.2"], seed=seed)
    assert r.sequence() == ["balance", "stand-to-step", "step-to-stand", "balance"], r.sequence()
    ok = {(e["event"], e["controller"]) for e in r.events}
    assert ("success", "stand-to-step") in ok and ("success", "step-to-stand") in ok
    _ends_standing(r)


@pytest.mark.parametrize("name,seed", [("step-back", 0), ("step-forward", 0), ("step-forward", 3)])
def test_voluntary_step_on_command_chains_to_balance(name, seed):
    r = _run([f"2.0 {name}"], seed=seed, duration=6.5)
    assert r.sequence() == ["balance", name, "step-to-stand", "balance"], r.sequence()
    _ends_standing(r)


def test_thrown_ball_protective_step_then_back_to_balance():
    """Paper Fig. 12: a 5 kg ball at the head (5 m/s) -> a protective step -> feet together -> balance."""
    r = _run(["2.0 throw 5"], seed=0, duration=7.0, props=[PropConfig("ball", x=4, y=1.0)])
    assert r.sequence() == ["balance", "stand-to-step", "step-to-stand", "balance"], r.sequence()
    _ends_standing(r)


def test_stand_to_step_reports_failure_beyond_one_step():
    r = _run(["2.0 push 450 back 0.2"], seed=0, duration=4.0)
    fails = [e for e in r.events if e["event"] == "failure" and e["controller"] == "stand-to-step"]
    assert fails, r.events
    assert r.sequence()[-1] == "default"
    assert not r.summary["characters"]["c0"]["final"]["standing"]


def _episodes(name, seeds, bounds=None):
    import numpy as np

    from stuntman.learn.episode import PerturbationBounds, run_episode
    b = bounds or PerturbationBounds()
    return [run_episode(name, "terminator2d", np.random.default_rng(s), b) for s in seeds]


@pytest.mark.parametrize("name", ["step-forward", "step-back"])
def test_voluntary_step_reaches_a_step_stance_from_its_nominal_start(name):
    for e in _episodes(name, (0, 1, 2)):
        assert e.label == 1, e.reason
        assert e.audit_clean


def test_step_to_stand_reaches_feet_together_from_its_nominal_start():
    for e in _episodes("step-to-stand", (0, 1, 2)):
        assert e.label == 1, e.reason
        assert e.audit_clean


def test_step_to_stand_reports_failure_when_pushed_hard():
    from stuntman.learn.episode import PerturbationBounds
    eps = _episodes("step-to-stand", (0, 1), PerturbationBounds(force_max_n=600.0, duration_s=0.3))
    assert any(e.label == -1 and "expected performance failed" in e.reason for e in eps), [e.reason for e in eps]


def _staggered_pose(hip_offset_deg):
    """The stand pose with the feet staggered by a few millimetres (one hip flexed, the other extended by
    ``hip_offset_deg``: 0.1 deg is about 3 mm between the ankles), as after kneel-to-stand in the
    terminator sequence."""
    return {"ankle_dorsiflexion": 5.0, "knee_flexion": 5.0, "hip_flexion": 0.0, "elbow_flexion": 12.0,
            "hip_flexion_l": hip_offset_deg, "hip_flexion_r": -hip_offset_deg}


@pytest.mark.parametrize("hip_offset_deg,seed", [(0.1, 0), (-0.1, 2), (0.2, 0), (0.3, 1)])
def test_step_forward_chain_from_a_staggered_stance(hip_offset_deg, seed):
    """Regression (terminator seeds 3, 4, 6): a stagger of a few mm must not decide the step-to-stand."""
    sc = Scenario(name="stepping-staggered", description="step-forward from a slightly staggered stance",
                  characters=[CharacterConfig("terminator2d", "c0", pose=_staggered_pose(hip_offset_deg))],
                  duration_s=6.5, pools={"c0": POOL}, script=["2.0 step-forward"])
    r = stuntman.run(sc, seed=seed, write=False)
    assert r.sequence() == ["balance", "step-forward", "step-to-stand", "balance"], r.sequence()
    ok = {(e["event"], e["controller"]) for e in r.events}
    assert ("success", "step-forward") in ok and ("success", "step-to-stand") in ok
    assert not any(e["event"] == "failure" for e in r.events), r.events
    _ends_standing(r)
