"""Perturbed episodes (paper 4.2.2), `evaluate`, and the heading-invariant feature vector."""

from __future__ import annotations

import numpy as np
import pytest

from stuntman.learn.episode import PerturbationBounds, evaluate, run_episode, summarize
from stuntman.sim.features import feature_names, features
from stuntman.sim.sensors import SensorSuite
from stuntman.sim.world import CharacterConfig, World


@pytest.mark.parametrize("kind", ["terminator2d", "skeleton3d"])
def test_balance_succeeds_under_small_perturbations(kind):
    r = summarize(evaluate("balance", kind, trials=10, seed=3))
    assert r["rate"] >= 0.9, r
    assert r["audit_clean"]


def test_large_perturbation_is_labelled_failure_by_the_controller():
    eps = evaluate("balance", "terminator2d", trials=6, seed=1, bounds=PerturbationBounds(600.0, 0.3, 0.03))
    failures = [e for e in eps if e.label < 0]
    assert len(failures) >= 4
    assert all("C_b:" in e.reason for e in failures)  # judged by its balance conditions, not a timer


def test_episodes_are_reproducible_per_seed():
    a = run_episode("balance", "skeleton3d", np.random.default_rng(7))
    b = run_episode("balance", "skeleton3d", np.random.default_rng(7))
    assert a.label == b.label and np.array_equal(a.features, b.features) and a.t_end == b.t_end


def _features_at(kind, x=0.0, y=0.0, yaw=0.0):
    w = World([CharacterConfig(kind, "c0", x=x, y=y, yaw_deg=yaw)])
    w.reset()
    w.data.qvel[:2 if kind == "terminator2d" else 3] = 0.0
    return features(SensorSuite(w).update()[0]), w.characters[0].info


@pytest.mark.parametrize("kind", ["skeleton3d", "terminator2d"])
def test_features_ignore_horizontal_position_and_heading(kind):
    f0, info = _features_at(kind)
    assert len(f0) == len(feature_names(info))
    moved, _ = _features_at(kind, x=3.0, y=-2.0 if kind == "skeleton3d" else 0.0,
                            yaw=70.0 if kind == "skeleton3d" else 0.0)
    assert np.allclose(f0, moved, atol=1e-6)


def test_episodes_run_under_the_human_limits_asked_for():
    """``torque_velocity``/``floor_contact`` reach the world an episode runs in (every character), and None
    keeps each kind's default (on and damped for the terminator, off and stiff for the skeleton)."""
    from stuntman.learn.episode import PerturbedStart

    def start(kind, **kw):
        return PerturbedStart("balance", kind, np.random.default_rng(0), PerturbationBounds(0.0, 0.02, 0.0), **kw)

    for kind, default_on, default_floor in (("skeleton3d", False, "stiff"), ("terminator2d", True, "damped")):
        st = start(kind)
        assert bool(np.any(st.ch.info.tv_damping > 0)) is default_on and st.world.floor_contact == default_floor
        st = start(kind, torque_velocity=not default_on, floor_contact="stiff" if default_on else "damped")
        assert bool(np.any(st.ch.info.tv_damping > 0)) is (not default_on)
        assert st.world.floor_contact == ("stiff" if default_on else "damped")
    with pytest.raises(ValueError, match="valid: "):
        start("terminator2d", floor_contact="bouncy")
