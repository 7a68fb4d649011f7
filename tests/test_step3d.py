"""The 3D protective step (skeleton3d): balance -> protective-step -> balance after a pelvis push.

Physics is asserted, not trajectories: who took over, that the step's post-condition (balance's
pre-conditions) was reached, that the character ends standing with a clean audit, and that the expected
performance reports failure when the push is beyond one step.
"""

from __future__ import annotations

import numpy as np
import pytest

import stuntman
from stuntman.scenarios.base import Scenario
from stuntman.sim.world import CharacterConfig

POOL = ["balance", "protective-step", "default"]


def _run(script, seed=0, duration=4.5):
    sc = Scenario(name="step3d-probe", description="3D protective step probe",
                  characters=[CharacterConfig("skeleton3d", "c0")], duration_s=duration,
                  pools={"c0": POOL}, script=list(script))
    return stuntman.run(sc, seed=seed, write=False)


@pytest.mark.parametrize("direction,magnitude", [("forward", 230), ("back", 160), ("left", 200), ("right", 200)])
def test_push_protective_step_then_back_to_balance(direction, magnitude):
    for seed in (0, 1):
        r = _run([f"1.0 push {magnitude} {direction} 0.2"], seed=seed)
        seq = r.sequence()
        assert seq == ["balance", "protective-step", "balance"], (direction, seed, seq)
        ok = {(e["event"], e["controller"]) for e in r.events}
        assert ("success", "protective-step") in ok, r.events
        c0 = r.summary["characters"]["c0"]
        assert c0["audit"]["clean"]
        f = c0["final"]
        assert f["standing"] and f["feet_on_ground"] and f["bodies_in_contact"] == ["foot_l", "foot_r"], f
        step = next(e for e in r.events if e["event"] == "activate" and e["controller"] == "protective-step")
        assert step["t"] > 1.0  # taken over after the push began, not before


FULL_POOL = ["balance", "protective-step", "fall", "rollover", "prone-to-standing", "default"]


@pytest.mark.parametrize("direction_deg,seeds", [(45, (1, 2)), (-45, (1, 2)), (90, (0, 1)), (-90, (0, 1))])
def test_diagonal_and_sideways_150n_pushes_stay_on_feet(direction_deg, seeds):
    """Issue 14: forward-diagonal 150 N pushes toppled the body (the topple over one foot's edge kept the
    capture point inside the support until too late) and sideways 150 N pushes ended in ``fall`` (balance
    failed on its COM test with no step eligible): the step now takes over on the topple, steps with the
    lifted foot, and steps again while the capture point stays outside the two feet."""
    for seed in seeds:
        sc = Scenario(name="step3d-probe", description="3D protective step probe",
                      characters=[CharacterConfig("skeleton3d", "c0")], duration_s=4.5,
                      pools={"c0": FULL_POOL}, script=[f"1.0 push 150 {direction_deg} 0.2"])
        r = stuntman.run(sc, seed=seed, write=False)
        seq = r.sequence()
        c0 = r.summary["characters"]["c0"]
        assert "protective-step" in seq and "fall" not in seq and seq[-1] == "balance", (direction_deg, seed, seq)
        assert c0["final"]["standing"] and c0["final"]["bodies_in_contact"] == ["foot_l", "foot_r"], c0["final"]
        assert c0["audit"]["clean"]


def test_protective_step_reports_failure_beyond_one_step():
    # 650 N: since the faster swing of the shipped params (issue 15) the body stays on its feet 2.5 s after a
    # 450 N push (the former value here); 650 N is still beyond the steps
    r = _run(["1.0 push 650 forward 0.2"], seed=0, duration=3.5)
    fails = [e for e in r.events if e["event"] == "failure" and e["controller"] == "protective-step"]
    assert fails, r.events
    assert "expected performance failed" in fails[0]["reason"]
    assert r.sequence()[-1] == "default"
    f = r.summary["characters"]["c0"]["final"]
    assert not f["standing"]
    assert r.summary["characters"]["c0"]["audit"]["clean"]


def test_nominal_start_just_pushed_back_recovers():
    from stuntman.learn.episode import evaluate, summarize
    r = summarize(evaluate("protective-step", "skeleton3d", trials=4, seed=0))
    assert r["rate"] >= 0.75 and r["audit_clean"], r


LEAN_POOL = ["balance", "protective-step", "fall", "default"]


@pytest.mark.parametrize("pitch_deg,roll_deg,seed", [(-10.0, 0.0, 0), (-10.0, 0.0, 3), (0.0, 4.0, 0), (0.0, 4.0, 2),
                                                    (-12.0, 0.0, 0), (0.0, 6.0, 0), (0.0, 6.0, 1)])
def test_backward_and_sideways_lean_and_release_step_then_stand(pitch_deg, roll_deg, seed):
    """Issue 15 item 4 (partial): released from a whole-body lean over flat feet (the setup of
    benchmarks/motion_quality.py's lean section and benchmarks/lean_release.py), 10 or 12 deg backward or 4 or 6
    deg to the right, the body steps and stands again in balance (with the shipped params, tuning spec
    protective-step-lean3, the first four fell with the former defaults; the last three fell without the side-edge
    take-over ``com_side_edge_m``: the limp default ran for a poll while the body sagged over the foot's edge)."""
    cfg = CharacterConfig("skeleton3d", "c0", pitch_deg=pitch_deg, roll_deg=roll_deg)
    sc = Scenario(name="ps-lean", description="lean and release", characters=[cfg], duration_s=5.0,
                  pools={"c0": LEAN_POOL}, script=[])
    r = stuntman.run(sc, seed=seed, write=False)
    seq = r.sequence()
    assert seq[0] == "protective-step" and seq[-1] == "balance" and "fall" not in seq, seq
    assert ("success", "protective-step") in {(e["event"], e["controller"]) for e in r.events}
    c0 = r.summary["characters"]["c0"]
    assert c0["final"]["standing"] and c0["final"]["bodies_in_contact"] == ["foot_l", "foot_r"], c0["final"]
    assert c0["audit"]["clean"]


@pytest.mark.xfail(reason="known gap: from the lean-and-release start (12 deg, held 0.3 s) the COM is "
                          "beyond the toes, the stance foot pivots on its toe contacts, the body yaws "
                          "during the swing and the catch (0/20; see benchmarks/step3d_table.py lean; still "
                          "0/10 seeds with com_side_edge_m and the opt-ins stance_heel_down and "
                          "catch_line_lateral; released with no hold, benchmarks/lean_release.py, 12 deg "
                          "forward stands in 3/6 seeds, 5/6 with stance_heel_down)",
                   strict=True)
def test_lean_and_release_recovers():
    from stuntman.learn.episode import run_episode
    e = run_episode("protective-step", "skeleton3d", np.random.default_rng(0), variant="lean")
    assert e.label == 1, e.reason


def _pushed_200n(height_m: float, mass_kg: float, direction_deg: float):
    """A standing male skeleton of that body, the full pool, a 0.2 s 200 N push at 1 s; seed 0, 4.5 s: its
    controller sequence and final summary."""
    sc = Scenario(name="step3d-probe", description="3D protective step probe, one body",
                  characters=[CharacterConfig("skeleton3d", "c0", height_m=height_m, mass_kg=mass_kg, sex="male")],
                  duration_s=4.5, pools={"c0": FULL_POOL}, script=[f"1.0 push 200 {direction_deg} 0.2"])
    r = stuntman.run(sc, seed=0, write=False)
    return r.sequence(), r.summary["characters"]["c0"]


@pytest.mark.parametrize("direction_deg", [90, -90])
def test_small_body_sideways_200n_push_stays_on_feet(direction_deg):
    """Issue 14, the push table on the small extreme body (1.55 m, 44.4 kg: a 200 N, 0.2 s push gives it
    ~0.9 m/s): sideways 200 N pushes ended in ``fall`` in every seed, the swinging hip abduction lagging its
    target by ~0.25 rad 0.1 s into the side step so the foot landed short. With the stiffer swing hip
    abduction (``swing_leg_gains``) the side step lands and the body ends standing on its two feet."""
    seq, c0 = _pushed_200n(1.55, 44.4, direction_deg)
    assert "protective-step" in seq and "fall" not in seq and seq[-1] == "balance", (direction_deg, seq)
    assert c0["final"]["standing"] and c0["final"]["bodies_in_contact"] == ["foot_l", "foot_r"], c0["final"]
    assert c0["audit"]["clean"]


@pytest.mark.parametrize("direction_deg", [45, -45])
def test_large_body_diagonal_200n_push_stays_on_feet(direction_deg):
    """Issue 14, the push table on the large extreme body (1.95 m, 114.1 kg): a 200 N diagonal-forward push
    rolls its trunk ~7 deg over one foot's edge well after the push; with the topple test at 6 deg
    (``tip_tilt_deg``) the step took over with the capture point inside, narrowed the stance and the body
    walked backward into ``fall`` in every seed. At 7 deg balance holds it on its two feet."""
    seq, c0 = _pushed_200n(1.95, 114.1, direction_deg)
    assert "fall" not in seq and seq[-1] == "balance", (direction_deg, seq)
    assert c0["final"]["standing"] and c0["final"]["bodies_in_contact"] == ["foot_l", "foot_r"], c0["final"]
    assert c0["audit"]["clean"]


# heel braking and the further steps' gain (opt-in; tools/probes/step3d_push_bodies_search.py, candidate 1 of
# seed 0): the small body's backward pushes recovered, the default body's 150 N table one seed worse, so the
# shipped params keep them off
HEEL_BRAKE_OVERRIDES = {"swing_cop_heel_frac": 0.5548, "heel_brake_froude": 0.054, "restep_margin_m": 0.0525,
                        "restep_delay_s": 0.0517, "restep_gain_m_per_m": 1.8693}


def _with_protective_step_overrides(monkeypatch, overrides: dict) -> None:
    """Every protective-step built from now on in this test runs the shipped params with ``overrides``."""
    import stuntman.control.params as CP
    from stuntman.controllers.stepping.protective_step import ProtectiveStep, ProtectiveStepParams
    old = CP.load_default
    p = ProtectiveStepParams.from_dict(overrides, base=old(ProtectiveStep))
    monkeypatch.setattr(CP, "load_default", lambda c: p if c is ProtectiveStep else old(c))


def test_heel_braking_lets_the_stance_cop_behind_the_small_bodys_ankle():
    """With the shipped swing COP margin the small body's stance COP cannot go behind its ankle at all (its
    heel contact lies 0.042 m behind it): nothing brakes a backward fall during the swing. Heel braking moves
    that bound behind the ankle, in proportion to the heel, only for a fast backward COM (Froude number)."""
    from stuntman.characters.build import build_character
    from stuntman.control.params import load_default
    from stuntman.controllers.stepping.protective_step import ProtectiveStep, ProtectiveStepParams
    _, info = build_character("skeleton3d", 1.55, 44.4)
    shipped = ProtectiveStep(info)
    assert shipped.cop_heel_m >= 0.0  # at or ahead of the ankle
    p = ProtectiveStepParams.from_dict(HEEL_BRAKE_OVERRIDES, base=load_default(ProtectiveStep))
    braked = ProtectiveStep(info, p)
    assert braked.cop_heel_m == pytest.approx(p.swing_cop_heel_frac * info.foot_heel_x)
    assert info.foot_heel_x < braked.cop_heel_m < -0.015
    leg = braked.legs.lt + braked.legs.ls
    assert braked.heel_brake_speed_m_s == pytest.approx(p.heel_brake_froude * (9.81 * leg) ** 0.5, rel=1e-3)


@pytest.mark.parametrize("seed", [0, 1])
def test_small_body_backward_150n_push_recovered_with_heel_braking(monkeypatch, seed):
    """Issue 14, the small extreme body (1.55 m, 44.4 kg): a 150 N backward push (0.68 m/s) ended in ``fall``
    in every seed with the shipped params (each backward step short, nothing braking the fall during the
    swing); with heel braking (``HEEL_BRAKE_OVERRIDES``) it steps and stands again in balance."""
    _with_protective_step_overrides(monkeypatch, HEEL_BRAKE_OVERRIDES)
    sc = Scenario(name="step3d-probe", description="3D protective step probe, small body",
                  characters=[CharacterConfig("skeleton3d", "c0", height_m=1.55, mass_kg=44.4, sex="male")],
                  duration_s=4.5, pools={"c0": FULL_POOL}, script=["1.0 push 150 180 0.2"])
    r = stuntman.run(sc, seed=seed, write=False)
    seq = r.sequence()
    c0 = r.summary["characters"]["c0"]
    assert "protective-step" in seq and "fall" not in seq and seq[-1] == "balance", (seed, seq)
    assert c0["final"]["standing"] and c0["final"]["bodies_in_contact"] == ["foot_l", "foot_r"], c0["final"]
    assert c0["audit"]["clean"]


def test_ankle_rom_weight_bearing_is_opt_in_and_lets_a_20_deg_forward_lean_be_set_up():
    """Issue 15 item 4: the ankle dorsiflexion stop is a body parameter (``CharacterConfig.ankle_rom``,
    characters.joints.ANKLE_DORSIFLEXION_STOP_DEG): "active" (20 deg, the default: the get-ups lean on that
    stop) or "weight-bearing" (35 deg, the lunge-test data). With the active stop a 20 deg whole-body lean cannot
    be set up; with the weight-bearing one it can, the soles flat on the floor and the ankles inside their range."""
    import math

    from stuntman.characters.build import build_character
    from stuntman.characters.joints import ANKLE_DORSIFLEXION_STOP_DEG, HINGES
    from stuntman.controllers.stepping.protective_step import ProtectiveStep, lean_pose_deg, max_lean_deg
    from stuntman.sim.world import World

    row = next(h for h in HINGES if h.name == "ankle_dorsiflexion")
    assert ANKLE_DORSIFLEXION_STOP_DEG["active"] == row.range_deg[1]
    assert CharacterConfig("skeleton3d").ankle_rom == "active"
    for rom in ("active", "weight-bearing"):
        _, info = build_character("skeleton3d", ankle_rom=rom)
        i = info.hinges.index("ankle_dorsiflexion_l")
        assert math.degrees(info.range_rad[i, 1]) == pytest.approx(ANKLE_DORSIFLEXION_STOP_DEG[rom])
        j = info.hinges.index("knee_flexion_l")
        assert math.degrees(info.range_rad[j, 1]) == pytest.approx(140.0)  # nothing else changes
    with pytest.raises(ValueError, match="valid: active, weight-bearing"):
        build_character("skeleton3d", ankle_rom="lunge")
    p = ProtectiveStep.default_params()
    assert max_lean_deg(p) == pytest.approx(15.0) and max_lean_deg(p, "weight-bearing") == pytest.approx(30.0)
    with pytest.raises(ValueError):
        lean_pose_deg(20.0, p)
    cfg = CharacterConfig("skeleton3d", "c0", pose=lean_pose_deg(20.0, p, "weight-bearing"), pitch_deg=20.0,
                          ankle_rom="weight-bearing")
    w = World([cfg])
    w.reset(np.random.default_rng(0))
    ch = w.characters[0]
    q = w.data.qpos[ch.hinge_qadr]
    lo, hi = ch.info.range_rad[:, 0], ch.info.range_rad[:, 1]
    assert np.all(q >= lo - 1e-9) and np.all(q <= hi + 1e-9)
    k = ch.info.hinges.index("ankle_dorsiflexion_l")
    assert math.degrees(q[k]) == pytest.approx(25.0, abs=1.0)  # 20 deg lean over the stand pose's 5


@pytest.mark.parametrize("seed", [0, 3])
def test_weight_bearing_10_deg_forward_lean_recovered_with_the_catch_lateral_to_the_ankle_line(monkeypatch, seed):
    """Issue 15 item 4: a 10 deg forward lean released over flat feet (weight-bearing ankle range) ends in a long,
    staggered step stance whose support is a narrow diagonal; balance's frontal law, which measures the COM from
    the ankles' midpoint, let the COM drift off that diagonal (0 of 6 seeds stood, benchmarks/lean_release.py).
    With ``catch_line_lateral`` (opt-in) the catch measures it from the line through the ankles and the body
    stands again in balance."""
    from stuntman.controllers.stepping.protective_step import ProtectiveStep, lean_pose_deg
    _with_protective_step_overrides(monkeypatch, {"catch_line_lateral": True})
    cfg = CharacterConfig("skeleton3d", "c0", ankle_rom="weight-bearing", pitch_deg=10.0,
                          pose=lean_pose_deg(10.0, ProtectiveStep.default_params(), "weight-bearing"))
    _assert_released_lean_recovered(cfg, seed)


@pytest.mark.parametrize("lean_deg,seed", [(10.0, 1), (10.0, 3), (12.0, 2)])
def test_forward_lean_recovered_with_the_stance_heel_reaching_down(monkeypatch, lean_deg, seed):
    """Issue 15 item 4, the default body: released from a 10-12 deg forward lean, the rear stance foot rolls onto
    its toes at the 20 deg dorsiflexion stop during the first swing; the stance leg's target followed the raised
    ankle, so its knee bent with it (to ~65 deg) and the stance leg buckled (10 deg: 0 of 6 seeds stood,
    benchmarks/lean_release.py). With ``stance_heel_down`` (opt-in: it costs one 250 N diagonal push of the push
    table) the stance leg reaches its ankle to the floor and the body steps and stands again."""
    from stuntman.controllers.stepping.protective_step import ProtectiveStep, lean_pose_deg
    _with_protective_step_overrides(monkeypatch, {"stance_heel_down": True})
    cfg = CharacterConfig("skeleton3d", "c0", pitch_deg=lean_deg,
                          pose=lean_pose_deg(lean_deg, ProtectiveStep.default_params()))
    _assert_released_lean_recovered(cfg, seed)


def _assert_released_lean_recovered(cfg, seed: int) -> None:
    """Release ``cfg``'s lean with the protective-step pool: protective-step first, balance last, no fall,
    standing on both feet only, audit clean."""
    sc = Scenario(name="ps-lean", description="lean and release", characters=[cfg], duration_s=5.0,
                  pools={"c0": LEAN_POOL}, script=[])
    r = stuntman.run(sc, seed=seed, write=False)
    seq = r.sequence()
    assert seq[0] == "protective-step" and seq[-1] == "balance" and "fall" not in seq, seq
    c0 = r.summary["characters"]["c0"]
    assert c0["final"]["standing"] and c0["final"]["bodies_in_contact"] == ["foot_l", "foot_r"], c0["final"]
    assert c0["audit"]["clean"]
