"""Torque-velocity limits (characters.torque_velocity, applied by control.actuation): a saturated joint
driven fast delivers T0 (1 - w / w_max), the unsaturated servo loop is unchanged, and it is on by default
(``torque_velocity=0`` opts out)."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from stuntman.control.actuation import ActuatorBank
from stuntman.control.controller import Command
from stuntman.sim.world import CharacterConfig, World

JOINT = "elbow_flexion_l"


def _world(tv: bool) -> World:
    w = World([CharacterConfig("skeleton3d", z=3.0, torque_velocity=tv, pose="stand")])
    w.reset()
    return w


def _drive_fast(tv: bool, steps: int = 60):
    """Torque mode, the left elbow commanded far beyond its strength (saturated) from rest, in the air."""
    w = _world(tv)
    m, d = w.model, w.data
    ch = w.characters[0]
    j = ch.info.hinges.index(JOINT)
    bank = ActuatorBank(m, d, ch)
    tau = np.zeros(ch.nu)
    tau[j] = 10.0 * ch.info.torque_hi[j]
    bank.apply(Command("torque", torque=tau))
    t0, c, wmax = ch.info.torque_hi[j], ch.info.tv_damping[j], ch.info.w_max_rad_s[j]
    rows = []
    for _ in range(steps):
        mujoco.mj_step(m, d)
        mujoco.mj_forward(m, d)  # forces of the new state
        w_j = float(d.qvel[ch.hinge_dadr[j]])
        muscle = float(d.actuator_force[ch.act_slice][j]) - c * w_j  # actuator + torque-velocity damping
        rows.append((w_j, muscle))
        if d.qpos[ch.hinge_qadr[j]] > ch.info.range_rad[j, 1] - 0.3:
            break
    return np.array(rows), t0, wmax


def test_a_joint_driven_fast_meets_the_torque_velocity_limit():
    rows, t0, wmax = _drive_fast(True)
    w, muscle = rows[:, 0], rows[:, 1]
    assert w.max() > 0.25 * wmax  # fast enough for the limit to matter
    np.testing.assert_allclose(muscle, t0 * (1.0 - w / wmax), rtol=1e-9, atol=1e-9)
    peak_power = (muscle * w).max()
    assert peak_power <= t0 * wmax / 4.0 + 1e-9


def test_without_the_limit_the_torque_does_not_fall_with_speed():
    rows, t0, wmax = _drive_fast(False)
    assert rows[:, 0].max() > 0.25 * wmax
    np.testing.assert_allclose(rows[:, 1], t0)  # the failure the limit fixes: full strength at any speed


def test_unsaturated_servo_loop_is_unchanged():
    """Same PD command, small errors (no saturation): the same motion with or without the limit."""
    out = []
    for tv in (False, True):
        w = _world(tv)
        m, d = w.model, w.data
        ch = w.characters[0]
        bank = ActuatorBank(m, d, ch)
        kp = np.full(ch.nu, 200.0)
        kv = np.full(ch.nu, 20.0)
        kp.setflags(write=False)
        kv.setflags(write=False)
        target = ch.info.pose_vector("stand") + 0.02
        bank.apply(Command("pd", target, kp, kv))
        mujoco.mj_step(m, d, 25)
        assert np.all(np.abs(d.actuator_force[ch.act_slice]) < ch.info.torque_hi)
        out.append(d.qpos[ch.hinge_qadr].copy())
    np.testing.assert_allclose(out[0], out[1], atol=1e-6)


def test_default_per_kind_and_switchable_by_scenario_parameter():
    """On by default for the terminator, opt-in for the skeleton (characters.torque_velocity.DEFAULT_BY_KIND);
    the scenario parameter switches either way."""
    import stuntman

    w = World([CharacterConfig("terminator2d")])
    info = w.characters[0].info
    assert info.tv_damping.all()
    np.testing.assert_allclose(w.model.dof_damping[w.characters[0].hinge_dadr], 0.5 + info.tv_damping)
    assert not World([CharacterConfig("skeleton3d")]).characters[0].info.tv_damping.any()
    r = stuntman.run("stand-2d", duration=0.1, write=False, params={"torque_velocity": "0"})
    info = r.world.characters[0].info
    assert not info.tv_damping.any()
    np.testing.assert_allclose(r.world.model.dof_damping[r.world.characters[0].hinge_dadr], 0.5)
    r = stuntman.run("stand-3d", duration=0.1, write=False, params={"torque_velocity": "1"})
    assert r.world.characters[0].info.tv_damping.all() and r.summary["characters"]
    with pytest.raises(ValueError, match="valid"):
        stuntman.run("stand-3d", duration=0.1, write=False, params={"torque_velocity": "maybe"})
