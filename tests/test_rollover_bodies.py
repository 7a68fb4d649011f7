"""``rollover`` on drawn bodies (issue 14): the landing's ways out of a stuck arm or a leg left across.

With the weaker shoulders of the female strength table (0.61 of a male's of the same size) the arm left overhead
by the roll cannot lever the chest up over itself on the direct way down, or drags along the floor and twists the
trunk: the landing never came straight (``evaluate rollover --vary --trials 40 --seed 0``: 25/40, every failure a
female body). "sweep" takes such an arm out sideways along the floor and down; "free" (an arm the body lies on)
now ends when the arm it draws out is out, not when both are.
"""

from __future__ import annotations

import numpy as np

from stuntman.learn.episode import PerturbationBounds, PerturbedStart
from stuntman.learn.variation import BodyFloorDistribution

KIND = "skeleton3d"


def _run(rng, body=None, friction=None):
    st = PerturbedStart("rollover", KIND, rng, PerturbationBounds(), body=body, floor_friction=friction)
    phases: list[str] = []

    def on_tick(ctrl, s):
        if not phases or phases[-1] != ctrl.phase:
            phases.append(ctrl.phase)

    ep = st.finish(on_tick)
    return ep, phases


def test_a_stuck_overhead_arm_is_swept_down_and_the_roll_ends_prone_and_straight():
    # a 1.75 m, 64 kg woman on a 1.1 friction floor: the overhead arm grinds at the shoulder's limit and the
    # body comes to rest with it up (time budget exceeded without the sweep)
    ep, phases = _run(np.random.default_rng(0), {"height_m": 1.75, "mass_kg": 64.3, "sex": "female"}, 1.1)
    assert "sweep" in phases and "sweep_down" in phases, phases
    assert ep.label > 0, (ep.reason, phases)
    assert ep.audit_clean


def test_free_ends_once_the_arm_drawn_out_is_out():
    # trial 20 of `evaluate rollover --vary --seed 0` (a 1.78 m, 65 kg woman): she comes to rest on her left arm,
    # "free" draws it out; it used to wait for the right arm (never drawn out) as well and overran its safeguard
    ss = np.random.SeedSequence(0).spawn(40)[20]
    bf = BodyFloorDistribution().sample_for(ss)
    ep, phases = _run(np.random.default_rng(ss), bf.character_kwargs(), bf.friction)
    assert "free" in phases, phases
    assert "land" in phases[phases.index("free") + 1:], phases
    assert ep.label > 0, (ep.reason, phases)


def test_the_default_body_lands_without_sweeping():
    # the reference body's arm comes down the direct way: the new phases are not entered (its runs are unchanged)
    for seed in (0, 1, 2):
        ep, phases = _run(np.random.default_rng(seed))
        assert ep.label > 0, (seed, ep.reason)
        assert "sweep" not in phases, (seed, phases)


def test_a_leg_left_across_is_spread_and_the_roll_ends_straight():
    # trial 15 of `evaluate rollover --vary --seed 1` (a 1.72 m, 66 kg woman on a 0.71 friction floor): she came to
    # rest with her left hip adducted 16 deg (past the post-condition's -12) and stayed there
    ss = np.random.SeedSequence(1).spawn(40)[15]
    bf = BodyFloorDistribution().sample_for(ss)
    ep, phases = _run(np.random.default_rng(ss), bf.character_kwargs(), bf.friction)
    assert "spread" in phases, phases
    assert ep.label > 0, (ep.reason, phases)
