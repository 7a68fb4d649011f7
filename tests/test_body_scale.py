"""Body-relative tunables (``control.body_scale``, issue 14): exact on the reference body, by dimension on
others, and ``kneel`` working on a heavy body with its law rescaled (it fell forward out of the tuck with
the reference body's hand forces)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from stuntman.characters import build_character
from stuntman.control import body_scale
from stuntman.controllers.getup.kneeling import KneelParams, Kneel
from stuntman.learn.episode import PerturbationBounds, run_episode


def _info(h=1.74, m=73.0, sex="male"):
    return build_character("terminator2d", height_m=h, mass_kg=m, sex=sex)[1]


def test_reference_body_factors_are_exactly_one_and_params_unchanged():
    info = _info()
    assert all(v == 1.0 for v in body_scale.factors(info).values())
    p = KneelParams()
    assert body_scale.scaled(p, info, {"arm_fz_bias_n": "force", "shoulder_height_m": "length"}) is p


def test_factors_follow_weight_stature_and_leg_length():
    info = _info(1.95, 100.0, "female")
    f = body_scale.factors(info)
    assert f["force"] == pytest.approx(100.0 / 73.0)
    assert f["length"] == pytest.approx(1.95 / 1.74)
    assert f["leg"] < f["length"]  # a woman's leg is shorter for her stature (de Leva)
    assert f["speed"] == pytest.approx(math.sqrt(f["leg"])) and f["stiffness"] == pytest.approx(f["force"] / f["length"])
    q = body_scale.scaled(KneelParams(), info, {"arm_fz_bias_n": "force", "hands_ahead_m": "length"})
    assert q.arm_fz_bias_n == pytest.approx(KneelParams().arm_fz_bias_n * f["force"])
    assert q.hands_ahead_m == pytest.approx(KneelParams().hands_ahead_m * f["length"])
    with pytest.raises(ValueError, match="unknown dimension"):
        body_scale.scaled(KneelParams(), info, {"arm_fz_bias_n": "mass"})


@pytest.mark.parametrize("scale", [True, False])
def test_kneel_on_a_heavy_body_needs_the_rescaled_law(scale):
    body = {"height_m": 1.74, "mass_kg": 95.0, "sex": "male"}
    ep = run_episode("kneel", "terminator2d", np.random.default_rng(0), PerturbationBounds(0.0, 0.3, 0.0),
                     params=KneelParams(scale_to_body=scale, rise_back_push=False), body=body)
    assert (ep.label > 0) == scale, ep.reason


@pytest.mark.parametrize("push", [True, False])
def test_kneel_on_a_female_body_needs_the_hands_to_push_it_back(push):
    """A woman's shorter thighs leave the COM over the knees after the tuck; without the hands pushing the
    body back during the rise it tips forward over the knees."""
    body = {"height_m": 1.74, "mass_kg": 73.0, "sex": "female"}
    ep = run_episode("kneel", "terminator2d", np.random.default_rng(0), PerturbationBounds(0.0, 0.3, 0.0),
                     params=KneelParams(rise_back_push=push), body=body)
    assert (ep.label > 0) == push, ep.reason


def test_lunge_law_follows_the_leg_and_the_reference_keeps_its_params():
    from stuntman.controllers.getup.kneeling import KneelToStandLunge

    ref = KneelToStandLunge(_info())
    assert ref.law is ref.params
    # a small male body: the pure scaling law (a female body adds the lunge's female_adjust on top, which
    # tests/test_kneeling.py checks)
    small = KneelToStandLunge(_info(1.60, 55.0, "male"))
    f = body_scale.factors(_info(1.60, 55.0, "male"))
    p = small.params
    assert small.law.foot_ahead_m == pytest.approx(p.foot_ahead_m * f["leg"])
    assert small.law.drive_speed_m_s == pytest.approx(p.drive_speed_m_s * math.sqrt(f["leg"]))
    assert small.law.swing_rate_rad_s == pytest.approx(p.swing_rate_rad_s / math.sqrt(f["leg"]))
    assert small.law.fail_tilt_deg == p.fail_tilt_deg  # conditions are not rescaled
