"""The shared control laws, conditions, phase clock, poses and the sensors' capture point (issue 11 item 4):
physics and invariants, on hand-computed cases and on a simulated character."""

from __future__ import annotations

import math

import pytest

from stuntman.characters import poses
from stuntman.control import conditions as C
from stuntman.control.laws import ankle_cop_torque, clamp, cop_ankle_torque_nm, cop_offset_m
from stuntman.control.phases import PhaseMachine
from stuntman.sim.constants import GRAVITY
from stuntman.sim.sensors import CAPTURE_MIN_COM_HEIGHT_M, SensorSuite
from stuntman.sim.world import CharacterConfig, World

KX, KV, REF = 1.5, 0.35, 0.04  # balance's defaults


@pytest.mark.parametrize("d", [-0.08, -0.02, 0.0, 0.04, 0.06, 0.12])
def test_cop_law_pushes_the_com_back_toward_the_reference(d):
    """A COM ahead of the reference gets a COP further ahead still (the COP beyond the COM pushes the COM
    back), behind it one further behind; at the reference and at rest the COP is under the COM."""
    cop = cop_offset_m(d, 0.0, KX, KV, REF)
    # the horizontal force on the COM of an inverted pendulum is proportional to (COM - COP)
    accel_sign = math.copysign(1.0, d - cop) if d != cop else 0.0
    if d > REF:
        assert accel_sign < 0  # pushed back, toward the reference
    elif d < REF:
        assert accel_sign > 0
    else:
        assert cop == pytest.approx(d)


def test_cop_law_damps_the_velocity_and_is_linear():
    assert cop_offset_m(REF, 0.2, KX, KV, REF) > REF  # moving forward: COP ahead, the COM decelerates
    assert cop_offset_m(REF, -0.2, KX, KV, REF) < REF
    a, b = cop_offset_m(0.03, 0.1, KX, KV, REF), cop_offset_m(0.05, 0.3, KX, KV, REF)
    mid = cop_offset_m(0.04, 0.2, KX, KV, REF)
    assert mid == pytest.approx(0.5 * (a + b))


def test_clamp_and_the_ankle_torque_keep_the_cop_inside_the_foot():
    heel, toe = -0.05, 0.17
    cop, tau = ankle_cop_torque(0.5, 2.0, KX, KV, REF, heel, toe, 700.0)
    assert cop == toe and tau == pytest.approx(-0.5 * 700.0 * toe)
    cop, tau = ankle_cop_torque(-0.5, -2.0, KX, KV, REF, heel, toe, 700.0)
    assert cop == heel and tau > 0  # a COP behind the ankle needs dorsiflexion
    assert clamp(0.01, heel, toe) == 0.01
    # one foot carrying the whole weight needs twice one of two feet's torque for the same COP
    assert cop_ankle_torque_nm(0.03, 700.0, 1.0) == 2 * cop_ankle_torque_nm(0.03, 700.0)


def _standing_sensors(kind: str):
    w = World([CharacterConfig(kind=kind, name="c0")])
    suite = SensorSuite(w)
    return w, suite, suite.update()[0]


@pytest.mark.parametrize("kind", ["terminator2d", "skeleton3d"])
def test_capture_point_equals_com_plus_velocity_over_omega(kind):
    w, suite, s = _standing_sensors(kind)
    import mujoco

    for _ in range(40):  # let it sag and move a little so the velocity is not zero
        mujoco.mj_step(w.model, w.data)
    s = suite.update()[0]
    omega = math.sqrt(GRAVITY / max(float(s.com[2]), CAPTURE_MIN_COM_HEIGHT_M))
    assert s.omega0 == pytest.approx(omega, rel=1e-12)
    cx, cy = s.capture_point
    assert cx == pytest.approx(float(s.com[0]) + float(s.com_vel[0]) / omega, abs=1e-12)
    assert cy == pytest.approx(float(s.com[1]) + float(s.com_vel[1]) / omega, abs=1e-12)
    assert s.capture_point is s.capture_point  # computed once per tick
    mujoco.mj_step(w.model, w.data)
    s2 = suite.update()[0]
    assert s2.capture_point[0] == pytest.approx(float(s2.com[0]) + float(s2.com_vel[0]) / s2.omega0, abs=1e-12)


def test_standing_and_lying_conditions():
    _, _, s = _standing_sensors("skeleton3d")
    assert C.standing().holds(s) == s.standing
    assert C.standing().label == "C_b:standing" and C.lying("prone").label == "C_e:prone_lying"  # the former labels
    assert not C.lying("supine").holds(s) and not C.lying("prone").holds(s)  # upright
    with pytest.raises(ValueError, match="valid: supine, prone, side"):
        C.lying("upside-down")


def test_phase_machine_times_phases_and_their_safeguards():
    class FSM(PhaseMachine):
        phase_limits_s = {"hands": 2.0}

    class S:
        t = 1.0

    m, s = FSM(), S()
    m._go("hands", s)
    s.t = 2.5
    assert m.phase == "hands" and m.phase_time(s) == 1.5 and not m.phase_overran(s)
    s.t = 3.1
    assert m.phase_overran(s)
    m._go("push", s)
    s.t = 1e9
    assert m.phase == "push" and m.phase_limit() == math.inf and not m.phase_overran(s)
    assert FSM().phase is None  # each instance starts without a phase


def test_mirror_is_an_involution_and_swaps_sides():
    _, _, s = _standing_sensors("skeleton3d")
    names = set(s.info.hinges)
    pose = {n: float(i + 1) for i, n in enumerate(sorted(names))}
    m = poses.mirror(pose)
    assert poses.mirror(m) == pose
    unsided = {n for n in names if not n.endswith(("_l", "_r"))}
    # odd: exactly the unsided side bends and rotations (the rule both former copies implemented)
    assert {n for n in unsided if m[n] == -pose[n]} == {n for n in unsided if n.split("_")[-1] in ("lateral", "rotation")}
    assert all(m[n[:-2] + "_r"] == pose[n] for n in names if n.endswith("_l"))


def test_the_stand_pose_is_the_named_one_in_the_controllers_defaults():
    from stuntman.controllers.getup.prone_to_standing import ProneToStandingParams
    from stuntman.controllers.stepping.protective_step import ProtectiveStepParams
    from stuntman.controllers.stunts.kip import KipParams

    for v in (ProneToStandingParams().pts_stand_deg, ProtectiveStepParams().stand_deg, KipParams().stand_deg):
        assert dict(v) == poses.POSES_DEG["stand"]
