"""The chair family (paper 6.1.3, 6.3) on terminator2d: sit, lean-forward, rise, and their chain.

Every assertion is about the physical state (contacts, heights, COM, trunk tilt) and the supervisor's log,
never about a trajectory.
"""

from __future__ import annotations

import math

import pytest

import stuntman
from stuntman.learn.episode import evaluate, summarize
from stuntman.scenarios.base import Scenario
from stuntman.sim.world import CharacterConfig, PropConfig

KIND = "terminator2d"
POOL = ["balance", "sit", "lean-forward", "rise", "default"]
SEAT_TOP_M = 0.45  # the chair prop's seat height


def _scene(script, duration, pool=POOL):
    return Scenario(name="chair-probe", description="chair probe", characters=[CharacterConfig(KIND, "c0")],
                    props=[PropConfig("chair", x=-0.35)], duration_s=duration, pools={"c0": list(pool)},
                    script=list(script))


def _events(r, kind):
    return [e for e in r.events if e["event"] == kind]


def _seated(final):
    bodies = set(final["bodies_in_contact"])
    return bool(bodies & {"pelvis", "thigh_l", "thigh_r"}) and SEAT_TOP_M < final["pelvis_height"] < SEAT_TOP_M + 0.2


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_sit_reaches_and_holds_the_seated_posture(seed):
    r = stuntman.run(_scene(["1.0 sit"], 6.0, ["balance", "sit", "default"]), seed=seed, write=False)
    c0 = r.summary["characters"]["c0"]
    assert c0["audit"]["clean"]
    assert r.sequence() == ["balance", "sit"], r.events
    assert any(e["controller"] == "sit" for e in _events(r, "success"))
    assert not _events(r, "failure")
    f = c0["final"]
    assert _seated(f), f
    assert f["trunk_tilt_deg"] < 30.0 and math.hypot(*f["com_vel"]) < 0.1
    assert not {"head", "torso"} & set(f["bodies_in_contact"])


@pytest.mark.parametrize("seed", [0, 1, 2, 3, 4])
def test_chain_sit_lean_forward_rise_balance(seed):
    r = stuntman.run(_scene(["1.0 sit", "5.0 lean-forward"], 11.0), seed=seed, write=False)
    c0 = r.summary["characters"]["c0"]
    assert c0["audit"]["clean"]
    assert r.sequence() == ["balance", "sit", "lean-forward", "rise", "balance"], r.events
    assert not _events(r, "failure")
    succ = [e["controller"] for e in _events(r, "success")]
    assert {"sit", "lean-forward", "rise"} <= set(succ)
    # rise took over on its own (no command) right after lean-forward succeeded
    act_rise = next(e for e in _events(r, "activate") if e["controller"] == "rise")
    assert "success of lean-forward" in act_rise["reason"]
    f = c0["final"]
    assert f["standing"] and f["feet_on_ground"] and f["com_in_support"], f
    assert set(f["bodies_in_contact"]) <= {"foot_l", "foot_r"}


@pytest.mark.parametrize("name", ["sit", "lean-forward", "rise"])
def test_nominal_start_under_small_perturbations(name):
    r = summarize(evaluate(name, KIND, trials=4, seed=0))
    assert r["rate"] >= 0.75, r
    assert r["audit_clean"]


def test_sit_reports_failure_when_pushed_forward_off_its_feet():
    r = stuntman.run(_scene(["1.0 sit", "1.8 push 300 forward 0.3"], 3.5), seed=0, write=False)
    fail = [e for e in _events(r, "failure") if e["controller"] == "sit"]
    assert fail, r.events
    assert "C_b:" in fail[0]["reason"]  # the capture point ran ahead of the toes
    assert 1.8 < fail[0]["t"] < 2.5  # detected while falling, before hitting the floor
    assert not any(e["controller"] == "sit" for e in _events(r, "success"))


def test_lean_forward_reports_failure_when_pushed_off_the_chair():
    r = stuntman.run(_scene(["1.0 sit", "5.0 lean-forward", "5.3 push 600 forward 0.3"], 7.0), seed=0,
                     write=False)
    fail = [e for e in _events(r, "failure") if e["controller"] == "lean-forward"]
    assert fail, r.events
    assert "rise" not in r.sequence()


@pytest.mark.parametrize("direction", ["forward", "back"])
def test_rise_reports_failure_when_pushed_hard(direction):
    r = stuntman.run(_scene(["1.0 sit", "5.0 lean-forward", f"7.0 push 300 {direction} 0.3"], 8.5), seed=0,
                     write=False)
    fail = [e for e in _events(r, "failure") if e["controller"] == "rise"]
    assert fail, r.events
    assert "C_b:" in fail[0]["reason"]
    assert 7.0 < fail[0]["t"] < 7.8
    assert r.sequence()[-1] != "balance"
    assert not r.summary["characters"]["c0"]["final"]["standing"]


def test_sit_is_refused_without_a_chair_behind():
    sc = Scenario(name="no-chair", description="x", characters=[CharacterConfig(KIND, "c0")], duration_s=2.0,
                  pools={"c0": ["balance", "sit", "default"]}, script=["1.0 sit"])
    r = stuntman.run(sc, seed=0, write=False)
    cmd = [e for e in _events(r, "command") if e["controller"] == "sit"]
    assert cmd and "refused" in cmd[-1]["reason"] and "chair_behind" in cmd[-1]["reason"]
    assert r.sequence() == ["balance"]


@pytest.mark.parametrize("upright", [True, False])
def test_sit_on_a_seat_high_for_a_short_body_ends_upright(upright):
    """Issue 14: a 1.58 m woman on the 0.45 m seat settled with the trunk 33 deg forward (thighs sloping down
    to the feet), outside sit's post-condition; the settled hips extend until the trunk is upright."""
    import dataclasses

    import numpy as np

    from stuntman.controllers import registry as creg
    from stuntman.learn.episode import PerturbationBounds, run_episode

    base = creg.get_class("sit", "terminator2d").default_params()
    p = base if upright else dataclasses.replace(base, sit_upright_rate_per_s=0.0)
    ep = run_episode("sit", "terminator2d", np.random.default_rng(0), PerturbationBounds(0.0, 0.3, 0.0), params=p,
                     body={"height_m": 1.585, "mass_kg": 75.0, "sex": "female"})
    assert (ep.label > 0) == upright, ep.reason


@pytest.mark.parametrize("further", [True, False])
def test_lean_forward_of_a_tall_body_goes_on_beyond_its_keyframe(further):
    """Issue 14: a 1.92 m woman's feet stand further ahead of the seat; the lean keyframe left her COM short
    of them until the time budget ran out; the lean goes on beyond the keyframe (lean_progress_max)."""
    import dataclasses

    import numpy as np

    from stuntman.controllers import registry as creg
    from stuntman.learn.episode import PerturbationBounds, run_episode

    base = creg.get_class("lean-forward", "terminator2d").default_params()
    p = base if further else dataclasses.replace(base, lean_progress_max=1.0)
    ep = run_episode("lean-forward", "terminator2d", np.random.default_rng(0), PerturbationBounds(0.0, 0.3, 0.0),
                     params=p, body={"height_m": 1.92, "mass_kg": 80.0, "sex": "female"})
    assert (ep.label > 0) == further, ep.reason


@pytest.mark.parametrize("pre_speed", [0.2, 0.1])
def test_lean_forward_accepts_a_body_settling_back_into_the_seat(pre_speed):
    """Issue 14: once sit's trunk is upright the unloaded feet lift and the body settles back into the seat
    (COM up to about 0.1-0.16 m/s); on a 1.69 m man a lean-forward command arriving then was refused with the
    old 0.1 m/s (the terminator scenario, drawn body of seed 2). Seated and settling, lean-forward's
    pre-condition (lean_pre_com_speed_m_s 0.2) holds on every tick of the second after sit succeeded."""
    import dataclasses

    import numpy as np

    from stuntman.control.controller import Goal
    from stuntman.controllers import registry as creg
    from stuntman.learn.episode import PerturbationBounds, PerturbedStart

    st = PerturbedStart("sit", KIND, np.random.default_rng(0), PerturbationBounds(0.0, 0.3, 0.0),
                        body={"height_m": 1.6872, "mass_kg": 57.788, "sex": "male"}, floor_friction=0.9968)
    info = st.ch.info
    sit = creg.make("sit", info)
    lp = dataclasses.replace(creg.get_class("lean-forward", KIND).default_params(), lean_pre_com_speed_m_s=pre_speed)
    lean = creg.make("lean-forward", info, params=lp)
    goal = Goal("lean-forward")
    s = st.s
    sit.on_activate(s)
    t_post, refused, vmax = None, 0, 0.0
    while s.t < 6.0 and (t_post is None or s.t < t_post + 1.0):
        sit.pre_tick(s, s.t)
        if t_post is None and sit.postconditions(s):
            t_post = s.t
        if t_post is not None:
            vmax = max(vmax, s.com_speed)
            refused += lean.preconditions(s, goal) == 0
        st._tick(sit)
        s = st.suite.update()[0]
    assert t_post is not None
    assert vmax > 0.1  # the body does settle back faster than the old threshold
    assert (refused == 0) == (pre_speed == 0.2), (refused, vmax)
