"""``supine-to-standing`` (``stuntman.controllers.getup.supine_to_standing``): the roll hands
``prone-to-standing`` a body it can push up from, also under the human torque-velocity limits."""

from __future__ import annotations

import dataclasses

import pytest

import stuntman
from stuntman.controllers.getup.rollover import Rollover
from stuntman.controllers.getup.supine_to_standing import SupineToStandingParams, roll_params

LIMITS = {"torque_velocity": "1", "floor_contact": "damped"}  # the human limits and the damped floor
UP_AT_S = 8.0  # supine-rise under LIMITS: the roll ends at ~3.0 s and the body is on hands and feet by ~7 s
PELVIS_UP_M = 0.45  # on hands and feet the pelvis is ~0.58 m up; lying, ~0.12 m


def test_roll_params_change_only_the_landing():
    p = SupineToStandingParams()
    r, own = roll_params(p), Rollover.default_params()
    assert r.roll_land_deg == p.land_deg and r.straight_knee_max_deg == p.land_knee_max_deg
    same = {f.name for f in dataclasses.fields(own)} - {"roll_land_deg", "straight_knee_max_deg", "straight_hip_flex_deg"}
    assert all(getattr(r, n) == getattr(own, n) for n in same)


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
