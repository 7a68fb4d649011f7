"""The planar chair family (terminator2d) on bodies the fixed 0.45 m chair does not fit (issue 14).

A short body (about 1.7 m and below) sits with its feet hanging above the floor: lean-forward's lean used to
tip it forward off the seat with nothing under it. With the reach its lean waits and the ankles point the feet
down until they touch. Each episode is compared with the same one where the law is switched off through its
params field; the reference body's lower leg is long enough for the seat, so the law is not armed for it.
"""

from __future__ import annotations

import math

import numpy as np

from stuntman.learn.episode import PerturbationBounds, PerturbedStart

KIND = "terminator2d"
SHORT = {"height_m": 1.57, "mass_kg": 60.0, "sex": "female"}


def _lean(body, params=None, seed=0):
    st = PerturbedStart("lean-forward", KIND, np.random.default_rng(seed), PerturbationBounds(), params=params,
                        body=body, floor_friction=0.8)
    seen = {"reach": 0.0, "armed": False}

    def on_tick(ctrl, s):
        seen["reach"] = max(seen["reach"], ctrl.reach)
        seen["armed"] = seen["armed"] or ctrl.reach_armed

    return st.finish(on_tick), seen


def test_lean_forward_on_a_short_body_reaches_its_feet_down_before_leaning():
    ep, seen = _lean(SHORT)
    assert ep.label > 0, ep.reason
    assert ep.audit_clean
    assert seen["armed"]
    assert seen["reach"] > math.radians(5.0), seen  # the hanging feet were pointed down to the floor


def test_without_the_reach_the_short_body_topples_off_the_seat():
    ep, seen = _lean(SHORT, {"reach_seat_clearance_m": -1.0})
    assert not seen["armed"] and seen["reach"] == 0.0
    assert ep.label < 0


def test_the_reach_is_not_armed_for_the_reference_body():
    ep, seen = _lean(None)
    assert ep.label > 0, ep.reason
    assert not seen["armed"] and seen["reach"] == 0.0


def _vary_trial(controller, seed, trial, params=None):
    """Trial ``trial`` of ``evaluate CONTROLLER --character terminator2d --vary --seed SEED`` (40 trials)."""
    from stuntman.learn.variation import BodyFloorDistribution

    ss = np.random.SeedSequence(seed).spawn(40)[trial]
    bf = BodyFloorDistribution().sample_for(ss)
    st = PerturbedStart(controller, KIND, np.random.default_rng(ss), PerturbationBounds(), params=params,
                        body=bf.character_kwargs(), floor_friction=bf.friction)
    seen = {"clear": 0.0}

    def on_tick(ctrl, s):
        seen["clear"] = max(seen["clear"], ctrl.clear)

    return st.finish(on_tick), seen


def test_rise_on_a_high_seat_ends_the_seat_off_lean_once_the_com_is_over_the_toes():
    # trial 22 of `evaluate rise --vary --seed 0` (a 1.66 m, 74 kg man): he starts on his toes with the COM over
    # them; leaning on through the seat-off keyframe toppled him forward
    ep, _ = _vary_trial("rise", 0, 22)
    assert ep.label > 0, ep.reason
    assert ep.audit_clean
    ep_off, _ = _vary_trial("rise", 0, 22, {"rise_over_stance_margin_m": 1.0})
    assert ep_off.label < 0


def test_rise_keeps_the_knees_bent_while_a_calf_touches_the_seat_edge():
    # trial 24 (a 1.73 m, 79 kg woman): standing up from her toes, her calves stay against the seat's front edge
    # (only the feet may touch at the end) unless the knees stay a little bent
    ep, seen = _vary_trial("rise", 0, 24)
    assert ep.label > 0, ep.reason
    assert seen["clear"] > 0.0
    ep_off, _ = _vary_trial("rise", 0, 24, {"rise_clear_max_deg": 0.0})
    assert ep_off.label < 0
