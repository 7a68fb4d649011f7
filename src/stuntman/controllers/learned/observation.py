"""The observation a learned policy sees: the learned-feature vector in body-relative units.

Observation spec ``stuntman-relative-features`` version ``OBSERVATION_SPEC_VERSION`` (1): the values of
``stuntman.sim.features`` (feature spec ``FEATURE_SPEC``, heading frame, same order), each divided by the
unit of its dimension for the body being driven, so that a body of another size or weight in a similar
state sees the same numbers (Hof 1996: dimensionless quantities of similar movements are equal):

==========================================  ==================  ====================================
features                                    unit                name in the spec
==========================================  ==================  ====================================
``q:<hinge>`` (rad), ``up_*``, ``fwd_z``,   (dimensionless)     unchanged
``contact:<body>``, ``body_female``,
``floor_friction``
``qd:<hinge>`` (rad/s)                      omega0 = sqrt(g/l)  ``qd:<hinge>/omega0``
``com_x``, ``com_y``, ``com_z``,            l                   ``<name>/leg``
``pelvis_z``, ``head_z``, ``support_margin``
``com_vx``, ``com_vy``, ``com_vz`` (m/s)    sqrt(g l)           ``<name>/sqrt(g leg)``
``body_height_m``                           -                   ``body_leg/ref``: l / l_ref
``body_mass_kg``                            -                   ``body_bmi/ref``: BMI / BMI_ref
==========================================  ==================  ====================================

with l the body's leg length (thigh + shank of its own segment table, ``control.body_scale.leg_length_m``)
and the reference body's l_ref and BMI_ref (``characters.anthropometry``). The vector observes no torques;
a torque feature added in a later version would be divided by body weight x leg length (m g l).

The scale vector is computed once per body (``RelativeObservation(info)``); each tick costs the feature
vector and one multiplication. A policy file records the spec (``observation_spec``); a file made with
another spec (the absolute-unit ``stuntman-features`` of earlier policy files) is refused when loaded.
"""

from __future__ import annotations

import math

import numpy as np

from stuntman.characters import anthropometry as anth
from stuntman.characters import body as body_mod
from stuntman.control.body_scale import REFERENCE_LEG_M, leg_length_m
from stuntman.sim.constants import GRAVITY
from stuntman.sim.features import FEATURE_SPEC_VERSION, feature_names, features

OBSERVATION_SPEC = "stuntman-relative-features"
OBSERVATION_SPEC_VERSION = 1
FEATURE_SPEC = FEATURE_SPEC_VERSION  # the sim.features spec whose values are rescaled (2)
REFERENCE_BMI = body_mod.bmi(anth.REFERENCE_HEIGHT_M, anth.REFERENCE_MASS_KG)  # kg/m^2 of the reference body

_LENGTHS = ("com_x", "com_y", "com_z", "pelvis_z", "head_z", "support_margin")
_SPEEDS = ("com_vx", "com_vy", "com_vz")


def _scales(info) -> tuple[list[str], np.ndarray]:
    """(names, per-feature multipliers) of the body ``info``."""
    leg = leg_length_m(info)
    omega0 = math.sqrt(GRAVITY / leg)
    v0 = math.sqrt(GRAVITY * leg)
    names, scale = [], []
    for n in feature_names(info):
        if n.startswith("qd:"):
            names.append(f"{n}/omega0"), scale.append(1.0 / omega0)
        elif n in _LENGTHS:
            names.append(f"{n}/leg"), scale.append(1.0 / leg)
        elif n in _SPEEDS:
            names.append(f"{n}/sqrt(g leg)"), scale.append(1.0 / v0)
        elif n == "body_height_m":  # height_m x this = l / l_ref
            names.append("body_leg/ref"), scale.append(leg / REFERENCE_LEG_M / info.height_m)
        elif n == "body_mass_kg":  # mass_kg x this = BMI / BMI_ref
            names.append("body_bmi/ref"), scale.append(body_mod.bmi(info.height_m, 1.0) / REFERENCE_BMI)
        else:
            names.append(n), scale.append(1.0)
    return names, np.array(scale)


def observation_names(info) -> list[str]:
    """The names of the observation vector for character ``info`` (the same for every body of a kind)."""
    return _scales(info)[0]


def observation_spec(info) -> dict:
    """The ``observation`` block of a policy file's metadata for character ``info``."""
    return {"spec": OBSERVATION_SPEC, "version": OBSERVATION_SPEC_VERSION, "feature_spec": FEATURE_SPEC,
            "names": observation_names(info)}


class RelativeObservation:
    """``obs(s)``: the body-relative observation of sensors ``s`` of the body ``info`` (float64; a new
    array per call, since the feature vector is one)."""

    def __init__(self, info):
        self.names, self.scale = _scales(info)
        self.scale.setflags(write=False)

    def __call__(self, s) -> np.ndarray:
        x = features(s)
        x *= self.scale
        return x
