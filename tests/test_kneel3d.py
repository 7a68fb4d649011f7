"""The 3D ``kneel`` (``controllers/getup/kneel_skeleton.py``): from prone to upright kneeling on a female body
(whose arms stall ``prone-to-standing``'s squat route), held; its pre-conditions (prone, not supine or standing),
its failure test, and its params in body-relative units."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

import stuntman
from stuntman.control import body_scale
from stuntman.controllers import registry as creg
from stuntman.controllers.getup.common import contact_hull_margin
from stuntman.controllers.getup.kneel_skeleton import KNEEL_SUPPORT, Kneel3D, Kneel3DParams
from stuntman.controllers.getup.kneeling import Kneel as Kneel2D
from stuntman.controllers.getup.prone_to_standing import ProneToStandingParams
from stuntman.controllers.getup.rollover import RolloverParams
from stuntman.learn.episode import run_episode
from stuntman.scenarios.base import Scenario
from stuntman.sim.sensors import SensorSuite
from stuntman.sim.world import CharacterConfig, World

KIND = "skeleton3d"
FEMALE = {"height_m": 1.6, "mass_kg": 55.0, "sex": "female"}


def _prone_scenario(script=(), duration=9.0, body=None):
    cfg = Kneel3D.nominal_start(KIND).character
    return Scenario(name="probe-kneel3d", description="probe", characters=[cfg], duration_s=duration,
                    pools={"c0": ["kneel", "default"]}, script=list(script))


def test_kneel_is_the_skeletons_own_controller_beside_the_terminators():
    assert creg.get_class("kneel", KIND) is Kneel3D
    assert creg.get_class("kneel", "terminator2d") is Kneel2D
    assert Kneel3D.params_name == "kneel-3d"


@pytest.mark.parametrize("body", [FEMALE, {}], ids=["female-1.60m-55kg", "default-male"])
def test_kneel_reaches_upright_kneeling_from_prone(body):
    ep = run_episode("kneel", KIND, np.random.default_rng(0), body=body or None)
    assert ep.pre_held
    assert ep.label == 1, ep.reason
    assert ep.audit_clean


def test_kneel_holds_the_kneel_on_a_female_body():
    # the post-condition is reached and then held (a sustaining controller): at the end of the run the body still
    # kneels upright (shins down, only shins and feet touching, trunk near vertical, COM over the knees and feet)
    r = stuntman.run(_prone_scenario(duration=9.0), seed=0, write=False,
                     params={"sex": "female", "height": "1.6", "mass": "55"})
    kinds = [(e["event"], e["controller"]) for e in r.events]
    assert ("success", "kneel") in kinds, kinds
    assert ("failure", "kneel") not in kinds, kinds
    assert r.sequence() == ["kneel"]
    s = SensorSuite(r.world).update()[0]
    assert s.body_contact[s.character.body_index["shank_l"]] and s.body_contact[s.character.body_index["shank_r"]]
    assert math.degrees(s.trunk_tilt) < Kneel3DParams().hold_tilt_max_deg
    assert contact_hull_margin(s, KNEEL_SUPPORT, s.com) > 0.0
    assert s.pelvis_height > 0.25  # kneeling up, not sitting on the floor
    assert r.summary["characters"]["c0"]["audit"]["clean"]


def _sensors(cfg):
    w = World([cfg])
    w.reset()
    for _ in range(200):  # let the limp body settle onto the floor (no torques)
        mujoco.mj_step(w.model, w.data)
    return SensorSuite(w).update()[0]


def test_kneel_pre_conditions_prone_but_not_supine_or_standing():
    c = Kneel3D(World([CharacterConfig(KIND, "c0")]).characters[0].info)
    prone = CharacterConfig(KIND, "c0", pose=dict(ProneToStandingParams().prone_lying_deg), placement="ground",
                            pitch_deg=90.0)
    supine = CharacterConfig(KIND, "c0", pose=dict(RolloverParams().supine_lying_deg), placement="ground",
                             pitch_deg=-90.0)
    assert c.preconditions(_sensors(prone)) == Kneel3D.weight
    assert c.preconditions(_sensors(supine)) == 0
    assert c.preconditions(_sensors(CharacterConfig(KIND, "c0"))) == 0
    # below prone-to-standing and prone-to-all-fours: where those apply they are chosen, so pools that have them
    # behave as before on the default body
    assert Kneel3D.weight < creg.get_class("prone-to-all-fours", KIND).weight
    assert Kneel3D.weight < creg.get_class("prone-to-standing", KIND).weight


def test_kneel_reports_failure_when_pushed_over_while_rising():
    # a 300 N sideways push while the pelvis rises over the knees (default body: "lift" from ~3.5 s) knocks it off
    # its kneel before it is reached: the failure test fires and there is no success
    r = stuntman.run(_prone_scenario(["4.0 push 300 left 0.4"], duration=6.0), seed=0, write=False)
    kinds = [(e["event"], e["controller"]) for e in r.events]
    assert ("failure", "kneel") in kinds, kinds
    assert ("success", "kneel") not in kinds, kinds
    assert r.summary["characters"]["c0"]["audit"]["clean"]


def test_kneel_reports_failure_when_the_held_kneel_is_pushed_over():
    # kneeling is reached (~4.5 s) and held; a 300 N forward push then tips it over: the hold fails
    r = stuntman.run(_prone_scenario(["6.5 push 300 forward 0.4"], duration=8.0), seed=0, write=False)
    ev = [(e["event"], e["controller"]) for e in r.events if e["controller"] == "kneel"]
    assert ev[:2] == [("activate", "kneel"), ("success", "kneel")], ev
    assert ("failure", "kneel") in ev, ev


def test_kneel_params_are_body_relative():
    ref = World([CharacterConfig(KIND, "c0")]).characters[0].info
    small = World([CharacterConfig(KIND, "c0", height_m=1.55, mass_kg=50.0, sex="female")]).characters[0].info
    p = Kneel3DParams()
    assert p.for_body(ref) == p  # identity on the reference body
    q = p.for_body(small)
    f = body_scale.factors(small)
    assert q.hold_margin_m == pytest.approx(p.hold_margin_m * f["leg"])
    assert q.still_speed_m_s == pytest.approx(p.still_speed_m_s * f["speed"])
    assert q.lift_rate_per_s == pytest.approx(p.lift_rate_per_s * f["rate"])
    assert q.sit_max_s == pytest.approx(p.sit_max_s * f["time"])
