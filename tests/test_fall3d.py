"""fall on skeleton3d (controllers/falling/fall_skeleton.py) and the falls scenario: chains, physical outcomes, failure tests."""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest

import stuntman
from stuntman.learn.episode import PerturbationBounds, run_episode
from stuntman.scenarios.falls import falls, falls_report, impact_measures, summarize_report

STANDING_PELVIS_M = 0.92


@functools.lru_cache(maxsize=None)
def _run(direction: str, seed: int = 0, passive: bool = False, script: tuple[str, ...] | None = None):
    sc = falls(direction)
    if passive:
        sc.pools = {"c0": ["balance", "default"]}
    if script is not None:
        sc.script = list(script)
    return stuntman.run(sc, seed=seed, write=False)


def _events(r):
    return [(e["event"], e["controller"]) for e in r.events if e["event"] in ("activate", "success", "failure")]


@pytest.mark.parametrize("direction", ["forward", "left", "back"])
@pytest.mark.parametrize("seed", [0, 1])
def test_push_balance_fall_default_ends_lying_at_rest(direction, seed):
    r = _run(direction, seed)
    c0 = r.summary["characters"]["c0"]
    assert r.ok and c0["audit"]["clean"], c0["audit"]
    # fall wins the arbitration right after balance's failure and hands over to default on success
    assert r.sequence() == ["balance", "fall", "default"], r.events
    ev = _events(r)
    assert ev.index(("failure", "balance")) + 1 == ev.index(("activate", "fall"))
    assert ("success", "fall") in ev and ("failure", "fall") not in ev
    succ = next(e for e in r.events if e["event"] == "success" and e["controller"] == "fall")
    assert "C_e:lying" in succ["reason"] and succ["t"] < 2.0 + 5.0
    f = c0["final"]  # default holds the body on the ground afterwards (it may prop itself on the forearms)
    assert f["at_rest"] and not f["standing"]
    assert f["pelvis_height"] < 0.35 * STANDING_PELVIS_M and max(abs(v) for v in f["com_vel"]) < 0.08
    expected = {"forward": ("prone",), "back": ("supine",), "left": ("side", "supine", "prone")}[direction]
    assert f["orientation"] in expected, f["orientation"]


@pytest.mark.parametrize("direction", ["forward", "left", "right", "45", "-45"])
def test_hands_land_before_head_and_trunk_in_forward_and_sideways_falls(direction):
    m = impact_measures(_run(direction))
    g = m["first_group"]
    assert m["arms_first"], g
    assert g["hands"] < g.get("head", math.inf) and g["hands"] < g.get("trunk", math.inf), g
    assert set(m["first_bodies"]) <= {"hand_l", "hand_r"}, m["first_bodies"]
    assert not m["head_touched"] or g["head"] > g["trunk"], g  # the head never strikes first


def _head_hits(r) -> list[dict]:
    """The head's own impacts as the loads audit measures them (only while the head touches, physics rate)."""
    return r.summary["characters"]["c0"]["audit"]["loads"]["head_impacts"]


@pytest.mark.parametrize("direction", ["forward", "left", "back"])
def test_head_spared_compared_with_a_passive_body(direction):
    """The relaxed body strikes its head; with ``fall`` the head does not touch, or touches slower and with
    a lower peak acceleration. Forward and backward the head also comes down slower as the trunk lands (the
    proxy ``impact_measures`` reports; sideways the bent, yielding arms that keep the wrists within their
    tolerance let the trunk land about as fast as a passive one, the head held off the floor)."""
    hits_p, hits_a = _head_hits(_run(direction, passive=True)), _head_hits(_run(direction))
    assert hits_p  # the relaxed body strikes its head
    if hits_a:
        assert max(h["speed_mps"] for h in hits_a) < 0.7 * max(h["speed_mps"] for h in hits_p), (hits_a, hits_p)
        assert max(h["peak_g"] for h in hits_a) < max(h["peak_g"] for h in hits_p), (hits_a, hits_p)
    if direction != "left":
        active = impact_measures(_run(direction))
        passive = impact_measures(_run(direction, passive=True))
        assert active["head_impact_speed"] < 0.7 * passive["head_impact_speed"], (active, passive)
        assert active["head_peak_decel"] < passive["head_peak_decel"], (active, passive)


def test_falls_to_the_side_turns_toward_the_fall():
    """The left push topples it to its left: the left hand lands first, the body ends on its side or back."""
    m = impact_measures(_run("left"))
    assert m["first_bodies"] == ["hand_l"], m
    com = _run("left").summary["characters"]["c0"]["final"]["com"]
    assert com[1] > 0.3  # it fell toward +y (its left at yaw 0)


def test_absurd_push_fails_expected_performance():
    r = _run("forward", script=("2.0 push 4000 forward 0.2",))
    fails = [e for e in r.events if e["event"] == "failure" and e["controller"] == "fall"]
    assert fails, r.events
    assert "|com_vel|<" in fails[0]["reason"]
    assert ("success", "fall") not in _events(r)
    assert r.sequence()[:2] == ["balance", "fall"] and r.sequence()[-1] == "default"


def test_not_applicable_while_balanced_or_already_down():
    r = _run("forward")
    first = next(e for e in r.events if e["event"] == "activate")
    assert first["controller"] == "balance" and first["scores"]["fall"] == 0
    # on the ground at the end (default active, the body at rest): fall does not score (pool order: balance,
    # fall, default)
    assert r.trajectory["scores_c0"][-1][1] == 0


@pytest.mark.parametrize("variant", [None, "back", "left"])
def test_evaluate_nominal_start_and_variants(variant):
    for seed in (0, 1):
        ep = run_episode("fall", "skeleton3d", np.random.default_rng(seed), variant=variant)
        assert ep.label == 1, (variant, seed, ep.reason)
        assert ep.pre_held and ep.audit_clean


def test_large_perturbation_episode_reports_failure():
    ep = run_episode("fall", "skeleton3d", np.random.default_rng(0),
                     PerturbationBounds(force_max_n=5000.0, duration_s=0.3))
    assert ep.push_n > 1500.0  # seed 0 draws a 1.9 kN push for 0.3 s
    assert ep.label == -1 and "|com_vel|<" in ep.reason and ep.audit_clean


def test_falls_report_rows_and_summary():
    rows = falls_report(seeds=(0,), directions=(90,))
    assert {r["mode"] for r in rows} == {"fall", "passive"}
    s = summarize_report(rows)
    assert s["fall"]["arms_first_fwd_side"] == 1.0
    assert s["passive"]["head_touched"] == 1.0 and s["fall"]["head_touched"] == 0.0, s


def _wrist_peak_bw(loads) -> float:
    """The larger of the hand and forearm peaks (10 ms average, body weights): the bodies the loads audit checks
    against the wrist tolerance (``sim.loads.WRIST_BODIES``)."""
    return max(loads["contact_peak_bw"][b] for b in ("hand_l", "hand_r", "forearm_l", "forearm_r"))


@pytest.mark.parametrize("direction, wrist_max_bw", [("forward", 5.0), ("left", 6.8), ("45", 5.0)])
def test_forward_and_sideways_falls_lower_the_wrist_peaks(direction, wrist_max_bw):
    """The arms land bent and yield, the elbows' support braking the sink harder the faster the body sinks
    (``lower_sink_m_s``): the larger of the hand and forearm peaks (each checked against the wrist tolerance)
    fell from 9.8 (forward), 9.9 (left) and 11.3 (45 deg) BW, the forearms striking the floor, to about 4.1,
    5.8 and 4.1 BW; the hands did take the load. Still above the tolerance (2.79 BW at 73 kg): the strict
    xfail below."""
    from stuntman.sim.loads import TOLERANCES

    r = _run(direction)
    loads = r.summary["characters"]["c0"]["audit"]["loads"]
    weight_n = r.world.characters[0].info.mass_kg * 9.81
    assert _wrist_peak_bw(loads) < wrist_max_bw, loads["contact_peak_bw"]
    hands_n = max(loads["contact_peak_bw"][h] for h in ("hand_l", "hand_r")) * weight_n
    assert hands_n > 0.3 * TOLERANCES["wrist_force"].limit, hands_n


def test_forward_fall_lets_the_chest_down_gently():
    """Controlled lowering (``lower_sink_m_s`` > 0): the elbows' support grows with the COM's sink speed and
    the impact phase lasts until the trunk touches, so the arms let the chest down instead of the settle
    servos dropping it: the trunk's peak stays near zero (5.0 BW with the law off, the head then brushing the
    floor) and the forearms' below 1.5 BW (2.4 with it off)."""
    r = _run("forward")
    peak = r.summary["characters"]["c0"]["audit"]["loads"]["contact_peak_bw"]
    assert ("success", "fall") in _events(r)
    assert max(peak["pelvis"], peak["torso"]) < 1.5, peak
    assert max(peak["forearm_l"], peak["forearm_r"]) < 1.5, peak
    assert peak["head"] == 0.0, peak


@pytest.mark.xfail(strict=True, reason="the hands (forward) and forearms (sideways) still take 2.9-4.2 kN")
@pytest.mark.parametrize("direction", ["forward", "left", "45"])
def test_forward_and_sideways_falls_keep_hands_and_forearms_within_the_wrist_tolerance(direction):
    """A strike on the distal forearm loads the same radius as one on the hand: the loads audit checks both
    against ``wrist_force`` (``sim.loads.WRIST_BODIES``), and neither may exceed it."""
    loads = _run(direction).summary["characters"]["c0"]["audit"]["loads"]
    assert not [e for e in loads["exceedances"] if e["load"] == "wrist_force"], loads["exceedances"]


def test_hard_backward_push_rolls_back_without_a_head_first_impact():
    """A 700 N backward push (fig1's at 450 N): the body sits and rolls back on its rounded back, chin
    tucked; ``fall`` does not fail its own head-first check and reaches its post-condition."""
    r = _run("back", script=("2.0 push 700 back 0.2",))
    fails = [e["reason"] for e in r.events if e["event"] == "failure" and e["controller"] == "fall"]
    assert not fails, fails
    assert ("success", "fall") in _events(r)


@pytest.mark.parametrize("direction, trunk_max_bw, wrist_max_bw", [("left", 9.0, 6.8), ("45", 8.0, 5.0),
                                                                   ("back", 13.5, 3.6)])
def test_squatting_falls_lower_the_trunk_and_wrist_loads(direction, trunk_max_bw, wrist_max_bw):
    """Falling sideways the knees flex deeply and falling back the body squats deeper and reaches further back
    with the hands (params file fall-3d.json), and the impact phase (yielding elbows; sideways their support
    scaled by the sink speed) lasts until the sink is absorbed or the trunk lands: the pelvis/torso peak (10 ms
    average, body weights) is about 7.5 (left), 6.5 (45 deg) and 12.1 (back; 10, 7 and 12.1 before this
    params file's second search), the larger hand or forearm peak about 5.8, 4.1 and 3.1 (from 9.9, 11.3 and
    3.1), the head never touching. Still far above a human hip's and wrist's tolerance."""
    r = _run(direction)
    loads = r.summary["characters"]["c0"]["audit"]["loads"]
    peak = loads["contact_peak_bw"]
    assert ("success", "fall") in _events(r)
    assert max(peak["pelvis"], peak["torso"]) < trunk_max_bw, peak
    assert _wrist_peak_bw(loads) < wrist_max_bw, peak
    assert peak["head"] == 0.0 and not loads["head_impacts"], peak


@pytest.mark.parametrize("seed", [2, 3])
def test_fig1_backward_fall_keeps_the_wrist_bodies_within_tolerance(seed):
    """fig1's backward fall (450 N): the arms go out bent (``roll_deg`` elbows 54 deg, abducted 76 deg) and
    land softly beside the trunk as the back rolls down, instead of slapping the floor. Before that tune the
    forearms took 2.09 kN (seed 2) and 3.19 kN (seed 3, where ``fall`` also failed its own head-first
    check); now 1.56-1.59 kN over seeds 0-19, under the 2 kN wrist tolerance (``sim.loads.WRIST_BODIES``)."""
    from stuntman.sim.loads import TOLERANCES

    r = stuntman.run("fig1", seed=seed, write=False, duration=3.6)
    loads = r.summary["characters"]["c0"]["audit"]["loads"]
    wrist_n = _wrist_peak_bw(loads) * loads["body_weight_n"]
    assert wrist_n < TOLERANCES["wrist_force"].limit, loads["contact_peak_bw"]
    assert ("success", "fall") in _events(r)
    assert not [e for e in r.events if e["event"] == "failure" and e["controller"] == "fall"]
