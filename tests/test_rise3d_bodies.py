"""3D ``rise`` on bodies the fixed 0.45 m chair does not fit (issue 14).

Short bodies (about 1.6 m and below) sit with their feet hanging a centimetre or two above the floor: the lean
used to tip them forward off the seat with nothing under them, and once the feet reach down, their calves meet
the seat's front edge as the knees straighten (only the feet may touch at the end). Tall bodies' feet stand
further ahead of the seat: the full lean left the COM short of the feet. Each episode is compared with the same
one where the one mechanism is switched off through its params field.
"""

from __future__ import annotations

import math

import numpy as np

from stuntman.learn.episode import PerturbationBounds, PerturbedStart

KIND = "skeleton3d"
SHORT = {"height_m": 1.57, "mass_kg": 60.0, "sex": "female"}
TALL = {"height_m": 1.95, "mass_kg": 76.0, "sex": "female"}


def _run(body, params=None, seed=0, friction=0.8):
    st = PerturbedStart("rise", KIND, np.random.default_rng(seed), PerturbationBounds(), params=params, body=body,
                        floor_friction=friction)
    seen = {"reach": 0.0, "clear": 0.0, "lean": 0.0}

    def on_tick(ctrl, s):
        seen["reach"] = max(seen["reach"], ctrl.reach)
        seen["clear"] = max(seen["clear"], ctrl.clear)
        if ctrl.phase == "lean":
            seen["lean"] = max(seen["lean"], ctrl.lam)

    return st.finish(on_tick), seen


def test_a_short_body_reaches_its_feet_down_and_rises_clear_of_the_seat_edge():
    ep, seen = _run(SHORT)
    assert ep.label > 0, ep.reason
    assert ep.audit_clean
    assert seen["reach"] > math.radians(5.0), seen  # the hanging feet were pointed down to the floor
    assert seen["clear"] > 0.0, seen  # a calf met the seat's edge and the knees stayed bent


def test_without_the_reach_the_short_body_topples_off_the_seat():
    ep, _ = _run(SHORT, {"rise_reach_max_deg": 0.0})
    assert ep.label < 0


def test_without_the_clearance_the_short_body_ends_with_a_calf_on_the_seat():
    ep, _ = _run(SHORT, {"rise_clear_max_deg": 0.0})
    assert ep.label < 0


def test_a_tall_body_leans_beyond_the_keyframe_until_over_its_feet():
    ep, seen = _run(TALL)
    assert ep.label > 0, ep.reason
    assert seen["lean"] > 1.0, seen
    ep_capped, _ = _run(TALL, {"lean_progress_max": 1.0})
    assert ep_capped.label < 0


def test_lean_forward_on_a_short_body_reaches_its_feet_down_before_leaning():
    def run(params=None):
        st = PerturbedStart("lean-forward", KIND, np.random.default_rng(0), PerturbationBounds(), params=params,
                            body=SHORT, floor_friction=0.8)
        reach = [0.0]

        def on_tick(ctrl, s):
            reach[0] = max(reach[0], ctrl.reach)

        return st.finish(on_tick), reach[0]

    ep, reach = run()
    assert ep.label > 0, ep.reason
    assert reach > math.radians(5.0)
    ep_off, _ = run({"rise_reach_max_deg": 0.0})
    assert ep_off.label < 0  # with nothing under the feet the lean tips the body off the seat


def test_lean_forward_on_a_tall_body_bends_the_trunk_on_beyond_the_keyframe():
    def run(params=None):
        return PerturbedStart("lean-forward", KIND, np.random.default_rng(0), PerturbationBounds(), params=params,
                              body=TALL, floor_friction=0.8).finish()

    assert run().label > 0
    assert run({"lean_forward_beyond_deg": {}}).label < 0  # the extrapolated lean alone leaves the COM short


def test_feet_that_reached_down_one_at_a_time_end_the_lean_once_the_com_is_over_them():
    # trial 21 of `evaluate rise --vary --seed 1` (a 1.56 m, 60 kg woman): one foot touched, the lean went on
    # waiting for the second until the COM was far ahead, and the rise fell forward over the toes
    from stuntman.learn.variation import BodyFloorDistribution

    ss = np.random.SeedSequence(1).spawn(40)[21]
    bf = BodyFloorDistribution().sample_for(ss)
    ep = PerturbedStart("rise", KIND, np.random.default_rng(ss), PerturbationBounds(), body=bf.character_kwargs(),
                        floor_friction=bf.friction).finish()
    assert ep.label > 0, ep.reason


def test_lean_forward_holds_once_the_com_is_over_feet_still_reaching_down():
    # trial 39 of `evaluate lean-forward --vary --seed 1` (a 1.61 m, 68 kg woman): her feet touched on and off,
    # so the margin inside them was never known and the lean went on until she toppled forward off the seat
    from stuntman.learn.variation import BodyFloorDistribution

    ss = np.random.SeedSequence(1).spawn(40)[39]
    bf = BodyFloorDistribution().sample_for(ss)
    ep = PerturbedStart("lean-forward", KIND, np.random.default_rng(ss), PerturbationBounds(),
                        body=bf.character_kwargs(), floor_friction=bf.friction).finish()
    assert ep.label > 0, ep.reason
