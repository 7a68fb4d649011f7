"""The 3D SIMBICON-style ``walk`` on skeleton3d: walks from balanced standing, stops on command and hands
back to ``balance``; its expected performance reports a fall."""

from __future__ import annotations

import numpy as np
import pytest

import stuntman
from stuntman.scenarios.base import Scenario
from stuntman.scenarios.walk3d import walk_3d
from stuntman.sim.world import CharacterConfig

POOL = ["balance", "walk", "default"]


def _scenario(script, duration):
    return Scenario(name="probe-walk3d", description="probe", characters=[CharacterConfig("skeleton3d", "c0")],
                    duration_s=duration, pools={"c0": list(POOL)}, script=list(script))


@pytest.mark.parametrize("seed", [0, 1])
def test_walks_ten_steps_then_stops_standing(seed):
    r = stuntman.run(_scenario(["1.0 walk", "6.5 stop"], 11.0), seed=seed, write=False)
    c0 = r.summary["characters"]["c0"]
    assert c0["audit"]["clean"]
    assert r.sequence() == ["balance", "walk", "balance"], r.events
    assert not [e for e in r.events if e["event"] == "failure"]
    succ = [e for e in r.events if e["event"] == "success" and e["controller"] == "walk"]
    assert succ and succ[0]["t"] > 6.5  # walk succeeds only after the stop, standing
    f = c0["final"]
    assert f["standing"] and f["feet_on_ground"] and f["trunk_tilt_deg"] < 10.0
    assert f["bodies_in_contact"] and set(f["bodies_in_contact"]) <= {"foot_l", "foot_r"}
    assert f["com"][0] > 4.0  # walked forward (>= 0.8 m/s over ~5.5 s of walking, launch included)
    assert abs(f["com"][1]) < 1.0


def test_walk_counts_steps_and_speed():
    from stuntman.scenarios.runner import Session

    ses = Session(_scenario(["1.0 walk"], 8.0), 0, None, (), None, False, None, None)
    sup = ses.sups[0]
    walk = sup.by_name["walk"]
    while ses.tick():
        pass
    assert sup.active.name == "walk"
    assert walk.steps >= 10
    ts, xs = np.array(walk.strike_times), np.array(walk.strike_x)
    v = (xs[-1] - xs[3]) / (ts[-1] - ts[3])  # steady part: after the first three steps
    assert v >= 0.8
    s = ses.sensors.sensors[0]
    assert s.pelvis_height > 0.8 * s.info.standing_pelvis_height_m


def test_hard_push_mid_gait_is_reported_as_failure():
    r = stuntman.run(_scenario(["1.0 walk", "4.0 push 500 left 0.2"], 7.0), seed=0, write=False)
    fails = [e for e in r.events if e["event"] == "failure" and e["controller"] == "walk"]
    assert fails, r.events
    assert "expected performance failed" in fails[0]["reason"]
    assert r.sequence()[:2] == ["balance", "walk"] and r.sequence()[-1] == "default"


def test_walk_3d_scenario_definition():
    sc = walk_3d()
    assert sc.pools["c0"] == POOL
    assert sc.duration_s >= 23.0
    assert sc.expected_sequence["c0"] == ["balance", "walk", "balance"]


def test_evaluate_episode_from_nominal_start_succeeds():
    from stuntman.learn.episode import run_episode

    for seed in (0, 1):
        ep = run_episode("walk", "skeleton3d", np.random.default_rng(seed))
        assert ep.label == 1, ep.reason
        assert ep.audit_clean and ep.pre_held


def test_large_start_perturbation_can_defeat_it():
    from stuntman.learn.episode import PerturbationBounds, run_episode

    bounds = PerturbationBounds(force_max_n=2000.0, duration_s=0.3, target_offset_rad=0.03)
    labels = [run_episode("walk", "skeleton3d", np.random.default_rng(s), bounds).label for s in range(3)]
    assert -1 in labels
