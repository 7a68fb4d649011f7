"""3D getting up (``stuntman.controllers.getup3d``): ``rollover`` (supine -> prone) and the first stage of
``prone-to-standing`` (``prone-to-all-fours``: prone -> hands and knees/toes, then held), their failure
tests, the chain default/rollover -> prone-to-all-fours from lying supine, and the paper's Fig. 1 chain.
(``prone-to-standing`` does not reach standing yet: its tests check that it fails honestly, by its expected
performance after lowering the body back down, never by a false success, and that the pool does not loop
from all fours.)
"""

from __future__ import annotations

import numpy as np
import pytest

import stuntman
from stuntman.controllers.getup3d import PRONE_LYING_DEG, SUPINE_LYING_DEG
from stuntman.learn.episode import run_episode
from stuntman.scenarios.base import Scenario
from stuntman.sim.world import CharacterConfig

KIND = "skeleton3d"
POOL = ["balance", "rollover", "prone-to-standing", "prone-to-all-fours", "default"]


def _lying(pitch_deg, script=(), duration=6.0, pool=POOL):
    pose = SUPINE_LYING_DEG if pitch_deg < 0 else PRONE_LYING_DEG
    cfg = CharacterConfig(KIND, "c0", pose=dict(pose), placement="ground", pitch_deg=pitch_deg)
    return Scenario(name="probe-getup3d", description="probe", characters=[cfg], duration_s=duration,
                    pools={"c0": list(pool)}, script=list(script))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_rollover_nominal_start(seed):
    ep = run_episode("rollover", KIND, np.random.default_rng(seed))
    assert ep.pre_held
    assert ep.label == 1, ep.reason
    assert ep.audit_clean


def test_rollover_ends_prone_straight_and_at_rest():
    r = stuntman.run(_lying(-90.0, duration=4.0, pool=["rollover", "default"]), seed=0, write=False)
    c0 = r.summary["characters"]["c0"]
    assert r.sequence()[0] == "rollover"
    assert ("success", "rollover") in [(e["event"], e["controller"]) for e in r.events]
    f = c0["final"]
    assert f["orientation"] == "prone" and f["lying"]
    assert f["pelvis_height"] < 0.3
    assert c0["audit"]["clean"]


def test_rollover_reports_failure_when_held_down():
    # a long push against the roll (the character rolls to its left, +y) stalls it: a phase safeguard fails
    r = stuntman.run(_lying(-90.0, ["0.3 push 500 right 2.5"], duration=4.0, pool=["rollover", "default"]),
                     seed=0, write=False)
    kinds = [(e["event"], e["controller"]) for e in r.events]
    assert ("failure", "rollover") in kinds, kinds
    assert ("success", "rollover") not in kinds
    assert r.summary["characters"]["c0"]["audit"]["clean"]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_prone_to_all_fours_nominal_start(seed):
    ep = run_episode("prone-to-all-fours", KIND, np.random.default_rng(seed))
    assert ep.pre_held
    assert ep.label == 1, ep.reason
    assert ep.audit_clean


def test_prone_to_all_fours_reports_failure_when_pushed_hard():
    # a 300 N sideways push while the arms lift the chest knocks it off its route: a safeguard fails
    r = stuntman.run(_lying(90.0, ["1.0 push 300 left 0.4"], duration=6.0, pool=["prone-to-all-fours", "default"]),
                     seed=0, write=False)
    kinds = [(e["event"], e["controller"]) for e in r.events]
    assert ("failure", "prone-to-all-fours") in kinds, kinds
    assert ("success", "prone-to-all-fours") not in kinds
    assert r.summary["characters"]["c0"]["audit"]["clean"]


def test_chain_supine_rollover_then_all_fours():
    r = stuntman.run(_lying(-90.0, duration=7.0, pool=["balance", "rollover", "prone-to-all-fours", "default"]),
                     seed=0, write=False)
    seq = r.sequence()
    assert seq[:2] == ["rollover", "prone-to-all-fours"], seq
    succ = [e["controller"] for e in r.events if e["event"] == "success"]
    assert "rollover" in succ and "prone-to-all-fours" in succ
    c0 = r.summary["characters"]["c0"]
    assert c0["audit"]["clean"]
    # (the success events above already required hands and knees down, trunk off the floor, pelvis > 0.38 m)


def test_prone_to_standing_fails_honestly():
    # the rise from all fours is not solved yet: the controller must report failure, never claim success
    ep = run_episode("prone-to-standing", KIND, np.random.default_rng(0))
    assert ep.pre_held
    assert ep.label == -1 and "expected performance failed" in ep.reason
    assert ep.audit_clean


def test_prone_to_standing_fails_after_lowering_the_body():
    # on a failed lunge route it lowers the body toward prone and reports failure only once lying still
    r = stuntman.run(_lying(90.0, duration=9.0, pool=["prone-to-standing", "default"]), seed=1, write=False)
    fails = [e for e in r.events if e["event"] == "failure" and e["controller"] == "prone-to-standing"]
    assert fails, r.events
    assert ("success", "prone-to-standing") not in [(e["event"], e["controller"]) for e in r.events]
    assert r.summary["characters"]["c0"]["audit"]["clean"]
    i = int(np.searchsorted(r.trajectory["time"], fails[0]["t"]))
    assert r.trajectory["qpos"][i, 2] < 0.35  # the pelvis is back down at the failure


def test_all_fours_is_held_and_the_pool_does_not_loop():
    # prone-to-all-fours is sustaining: once on all fours it holds, nothing re-starts from the floor
    r = stuntman.run(_lying(90.0, duration=9.0, pool=["balance", "prone-to-all-fours", "default"]), seed=0,
                     write=False)
    assert r.sequence() == ["prone-to-all-fours"], r.sequence()
    kinds = [(e["event"], e["controller"]) for e in r.events]
    assert ("success", "prone-to-all-fours") in kinds and ("failure", "prone-to-all-fours") not in kinds
    f = r.summary["characters"]["c0"]["final"]
    assert f["pelvis_height"] > 0.38 and not f["lying"]
    assert r.summary["characters"]["c0"]["audit"]["clean"]


def test_fig1_chain_push_fall_rollover_getup_attempt():
    # paper Fig. 1: a hard push back -> fall -> (rollover) -> prone-to-standing attempt; no false success
    pool = ["balance", "fall", "rollover", "prone-to-all-fours", "prone-to-standing", "default"]
    sc = Scenario(name="fig1-3d", description="fig1", characters=[CharacterConfig(KIND, "c0")], duration_s=12.0,
                  pools={"c0": pool}, script=["2.0 push 450 back 0.2"])
    r = stuntman.run(sc, seed=0, write=False)
    seq = r.sequence()
    assert seq[:2] == ["balance", "fall"], seq
    assert "prone-to-standing" in seq, seq
    kinds = [(e["event"], e["controller"]) for e in r.events]
    assert ("success", "prone-to-standing") not in kinds
    assert r.summary["characters"]["c0"]["audit"]["clean"]
