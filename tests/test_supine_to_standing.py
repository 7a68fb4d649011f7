"""``supine-to-standing`` (``stuntman.controllers.getup.supine_to_standing``): the roll hands
``prone-to-standing`` a body it can push up from, also under the human torque-velocity limits."""

from __future__ import annotations

import dataclasses

import pytest

import stuntman
from stuntman.control.params import FrozenMap
from stuntman.controllers.getup.rollover import Rollover
from stuntman.controllers.getup.supine_to_standing import SupineToStanding, SupineToStandingParams, roll_params

LIMITS = {"torque_velocity": "1", "floor_contact": "damped"}  # the human limits and the damped floor
UP_AT_S = 8.0  # supine-rise under LIMITS: the roll ends at ~3.0 s and the body is on hands and feet by ~7 s
PELVIS_UP_M = 0.45  # on hands and feet the pelvis is ~0.58 m up; lying, ~0.12 m
ROLL_S = 5.0  # the female body's reaching roll hands over at ~3.6 s under LIMITS


def test_roll_params_change_only_the_landing():
    p = SupineToStandingParams()
    r, own = roll_params(p), Rollover.default_params()
    assert r.roll_land_deg == p.land_deg and r.straight_knee_max_deg == p.land_knee_max_deg
    same = {f.name for f in dataclasses.fields(own)} - {"roll_land_deg", "straight_knee_max_deg", "straight_hip_flex_deg"}
    assert all(getattr(r, n) == getattr(own, n) for n in same)


def _female_roll(prm=None):
    """supine-rise, 1.74 m female body, under LIMITS, cut at ROLL_S: the events (with ``prm``: those params)."""
    from stuntman.controllers.getup import supine_to_standing as S

    orig = S.resolve_params
    if prm is not None:
        S.resolve_params = lambda cls, given: prm if given is None else orig(cls, given)
    try:
        r = stuntman.run("supine-rise", seed=0, write=False, duration=ROLL_S, params={**LIMITS, "sex": "female"})
    finally:
        S.resolve_params = orig
    return [(e["event"], e["controller"]) for e in r.events]


def test_a_stalled_roll_reaches_further_and_turns_over():
    # The female body's roll stalls on its back in rollover's "prep" pose (trunk_fwd z 0.74, then rolling
    # back) and rollover fails on its safeguard; with the reach (the shipped params) it turns face down.
    events = _female_roll()
    assert ("success", "supine-to-standing/rollover") in events, events
    assert not [e for e in events if e[0] == "failure"], events
    plain = _female_roll(SupineToStanding.default_params().replace(prep_deg=FrozenMap({}), over_deg=FrozenMap({})))
    assert ("failure", "supine-to-standing/rollover") in plain, plain


@pytest.mark.parametrize("seed", [1, 2])
def test_under_limits_the_roll_leads_onto_hands_and_feet(seed):
    # With rollover's straight-legged landing, prone-to-standing's tuck collapsed onto the torso under the
    # limits (seeds 1, 2, 4, 6, 7: a failure event at ~7 s, the body lowered back to lying).
    r = stuntman.run("supine-rise", seed=seed, write=False, duration=UP_AT_S, params=dict(LIMITS))
    events = [(e["event"], e["controller"]) for e in r.events]
    assert ("success", "supine-to-standing/rollover") in events, events
    assert not [e for e in events if e[0] == "failure"], events
    c0 = r.summary["characters"]["c0"]
    f = c0["final"]
    assert set(f["bodies_in_contact"]) == {"hand_l", "hand_r", "foot_l", "foot_r"}, f["bodies_in_contact"]
    assert f["pelvis_height"] > PELVIS_UP_M
    assert c0["audit"]["clean"]
