"""Gymnasium environments (stuntman.envs): the env checker, the physics path and the episode contract."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import stuntman  # noqa: F401 - importing the package registers the environments
from stuntman.envs import ENVS
from stuntman.envs.base import PushProcess
from stuntman.learn.episode import PerturbationBounds


@pytest.mark.parametrize("env_id", sorted(ENVS))
def test_check_env(env_id):
    env = gymnasium.make(env_id)
    check_env(env.unwrapped, skip_render_check=True)
    assert env.observation_space.shape == (len(env.unwrapped.observation_names),)
    assert env.action_space.shape == (env.unwrapped.info.nu,)


def test_reset_is_seeded_and_steps_are_audited():
    env = gymnasium.make("stuntman/Balance2D-v0").unwrapped
    o1, _ = env.reset(seed=3)
    o2, _ = env.reset(seed=3)
    o3, _ = env.reset(seed=4)
    assert np.array_equal(o1, o2) and not np.array_equal(o1, o3)
    rng = np.random.default_rng(0)
    for _ in range(50):
        o, r, term, trunc, info = env.step(rng.uniform(-1, 1, env.action_space.shape).astype(np.float32))
        assert env.observation_space.contains(o) and np.isfinite(r)
        if term or trunc:
            break
    rep = env.audit_report()
    assert rep["clean"], rep  # only clamped joint torques and the declared pushes acted
    assert rep["peak_torque_ratio"]["c0"] <= 1.0 + 1e-9


def test_falling_terminates_and_standing_truncates():
    # no reset push, no pushes: the stiff stand pose (action 0) falls within the episode (it has no ankle
    # strategy), which terminates the episode; a 0.1 s episode ends by truncation
    quiet = PerturbationBounds(force_max_n=0.0, duration_s=0.3, target_offset_rad=0.0)
    env = gymnasium.make("stuntman/Balance2D-v0", bounds=quiet, pushes=PushProcess(rate_hz=0.0),
                         episode_s=10.0).unwrapped
    env.reset(seed=0)
    zero = np.zeros(env.action_space.shape, np.float32)
    for _ in range(500):
        _, _, term, trunc, info = env.step(zero)
        if term or trunc:
            break
    assert term and not trunc and info["fallen"]
    short = gymnasium.make("stuntman/Balance2D-v0", bounds=quiet, pushes=PushProcess(rate_hz=0.0),
                           episode_s=0.1).unwrapped
    short.reset(seed=0)
    for _ in range(5):
        _, _, term, trunc, _ = short.step(zero)
    assert trunc and not term


def test_pushes_during_the_episode_are_declared():
    env = gymnasium.make("stuntman/Balance2D-v0", bounds=PerturbationBounds(0.0, 0.3, 0.0),
                         pushes=PushProcess(rate_hz=50.0, force_max_n=60.0, earliest_s=0.0)).unwrapped
    env.reset(seed=1)
    zero = np.zeros(env.action_space.shape, np.float32)
    for _ in range(10):
        env.step(zero)
    assert env.pushes_made > 0, "the push process made no push"
    assert env.audit_report()["external_force_outside_perturbations"] == 0.0


def test_vary_draws_a_body_and_floor_per_episode():
    """``vary=True``: each reset draws a body and floor from evaluate --vary's distribution (reproducibly per
    seed); the action servos and the observation units follow the drawn body; the audit stays clean."""
    from stuntman.learn.variation import BodyFloorDistribution

    dist = BodyFloorDistribution()
    env = gymnasium.make("stuntman/Balance2D-v0", vary=True).unwrapped
    plain = gymnasium.make("stuntman/Balance2D-v0").unwrapped
    drawn = []
    for seed in range(6):
        o, _ = env.reset(seed=seed)
        info, mu = env.info, env._start.world.floor_friction
        assert dist.height_range_m[0] <= info.height_m <= dist.height_range_m[1]
        assert dist.friction_range[0] <= mu <= dist.friction_range[1]
        assert env._act.q0 is not None and np.array_equal(env._act.q0, info.pose_vector("stand"))
        assert o.shape == env.observation_space.shape
        assert o[env.observation_names.index("floor_friction")] == np.float32(mu)
        drawn.append((info.height_m, info.mass_kg, info.sex, mu))
    assert len(set(drawn)) == len(drawn)  # a new body every episode
    env.reset(seed=2)
    assert (env.info.height_m, env.info.mass_kg, env.info.sex, env._start.world.floor_friction) == drawn[2]
    for _ in range(20):
        env.step(np.zeros(env.action_space.shape, np.float32))
    assert env.audit_report()["clean"]
    plain.reset(seed=0)
    assert plain.info.height_m == 1.74 and plain._start.world.floor_friction != drawn[0][3]  # no vary: default body
    with pytest.raises(ValueError, match="height range"):
        gymnasium.make("stuntman/Balance2D-v0", vary={"height_range_m": [1.0, 1.2]})
