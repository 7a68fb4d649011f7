"""The feature vector of a character's state at hand-over (for learned pre-conditions, paper 4.2).

Independent of the character's horizontal position and heading: positions and velocities of the root
are expressed in the heading frame (x forward, y left) relative to the midpoint of the ankles, so a
state and the same state moved or turned on the floor have the same features.

Spec ``FEATURE_SPEC_VERSION = 2`` (names from ``feature_names``):

* ``q:<hinge>`` and ``qd:<hinge>``: every hinge angle (rad) and rate (rad/s), actuator order;
* ``com_x``, ``com_y`` (3D only), ``com_z``: COM relative to the ankle midpoint, heading frame (m);
* ``com_vx``, ``com_vy`` (3D only), ``com_vz``: COM velocity, heading frame (m/s);
* ``up_x``, ``up_y`` (3D only), ``up_z``: the torso's long axis, heading frame; ``fwd_z``: vertical
  component of its anterior axis (face up or down);
* ``pelvis_z``, ``head_z`` (m);
* ``support_margin``: signed distance of the COM projection to the support boundary, clipped to
  [-1, 1] m (-1 without foot contact);
* ``contact:<body>``: 1 if that body touches the environment;
* (new in spec 2) the body and the floor, so that one model can be sampled over bodies and floors
  (``learn sample --vary``): ``body_height_m``, ``body_mass_kg``, ``body_female`` (1 for de Leva's female
  table, 0 for the male), ``floor_friction`` (the floor's sliding friction coefficient).

Spec 1 (up to the contacts, no body or floor) is not read any more: its models, bundles and datasets are
refused with ``spec_mismatch_message``.
"""

from __future__ import annotations

import math

import numpy as np

FEATURE_SPEC_VERSION = 2
MARGIN_CLIP_M = 1.0
BODY_FLOOR_FEATURES = ("body_height_m", "body_mass_kg", "body_female", "floor_friction")


def feature_names(info) -> list[str]:
    planar = info.planar
    xyz = ("x", "z") if planar else ("x", "y", "z")
    names = [f"q:{h}" for h in info.hinges] + [f"qd:{h}" for h in info.hinges]
    names += [f"com_{a}" for a in xyz] + [f"com_v{a}" for a in xyz] + [f"up_{a}" for a in xyz]
    names += ["fwd_z", "pelvis_z", "head_z", "support_margin"]
    names += [f"contact:{b}" for b in info.bodies]
    names += list(BODY_FLOOR_FEATURES)
    return names


def spec_mismatch_message(what: str, version) -> str:
    """The one-line refusal of a model, bundle or dataset made with another feature spec."""
    return (f"{what} uses feature spec {version!r}, this stuntman uses spec {FEATURE_SPEC_VERSION} (body and "
            f"floor features added); re-sample the dataset (stuntman learn sample) and re-train the model "
            f"(stuntman learn train)")


def features(s) -> np.ndarray:
    """Feature vector of one character's sensors (see the module docstring)."""
    c, sn = math.cos(s.heading), math.sin(s.heading)
    rel = s.com - s.ankle_mid
    v = s.com_vel
    up = s.trunk_up

    def hf(vec):  # heading frame
        return (c * vec[0] + sn * vec[1], -sn * vec[0] + c * vec[1], vec[2])

    parts = [s.q, s.qd]
    for vec in (rel, v, up):
        x, y, z = hf(vec)
        parts.append(np.array([x, z] if s.planar else [x, y, z]))
    margin = s.support_margin
    margin = -MARGIN_CLIP_M if not np.isfinite(margin) else max(-MARGIN_CLIP_M, min(MARGIN_CLIP_M, margin))
    parts.append(np.array([s.trunk_fwd[2], s.pelvis_height, s.head_height, margin]))
    parts.append(s.body_contact.astype(float))
    info = s.info
    parts.append(np.array([info.height_m, info.mass_kg, 1.0 if info.sex == "female" else 0.0, s.floor_friction]))
    return np.concatenate(parts)


# Policies (learn.policyfile) declare the feature spec they observe. Spec 1 is spec 2 without the body and
# floor features (the same values in the same order), so a policy trained before spec 2 keeps working.
OBSERVATION_FEATURE_SPECS = (1, 2)


def observation_names(info, spec: int = FEATURE_SPEC_VERSION) -> list[str]:
    """The feature names a policy observing feature spec ``spec`` sees."""
    if spec not in OBSERVATION_FEATURE_SPECS:
        raise ValueError(f"unknown feature spec {spec!r}; valid: {', '.join(map(str, OBSERVATION_FEATURE_SPECS))}")
    names = feature_names(info)
    return names[:-len(BODY_FLOOR_FEATURES)] if spec == 1 else names


def observation(s, spec: int = FEATURE_SPEC_VERSION) -> np.ndarray:
    """The features of sensors ``s`` as a policy observing feature spec ``spec`` sees them."""
    x = features(s)
    return x[:-len(BODY_FLOOR_FEATURES)] if spec == 1 else x
