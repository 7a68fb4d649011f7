"""Segment inertia parameters of an adult male, from de Leva (1996).

Source: P. de Leva, "Adjustments to Zatsiorsky-Seluyanov's segment inertia parameters",
J. Biomechanics 29(9):1223-1230, 1996, Table 4 (male). Reference subject 73.0 kg, 1.741 m; the lengths
below are scaled to a 1.74 m stature (see ``shared/reference/anthropometry.md``).

Conventions used by the model builders:

* ``cm_frac`` is measured from the *proximal* (cranial) endpoint, as a fraction of the segment length.
  For the foot the proximal endpoint is the heel.
* Radii of gyration are fractions of the segment length. ``r_sag`` is about the sagittal
  (antero-posterior) axis, ``r_trans`` about the transverse (medio-lateral) axis and ``r_long`` about the
  segment's long axis; the principal moment is ``I = m (r L)^2``.
* Masses are fractions of body mass; head + three trunk parts + two of each limb segment sum to 1.
"""

from __future__ import annotations

import dataclasses

REFERENCE_HEIGHT_M = 1.74
REFERENCE_MASS_KG = 73.0


@dataclasses.dataclass(frozen=True)
class Segment:
    name: str
    length_m: float  # at REFERENCE_HEIGHT_M
    mass_frac: float
    cm_frac: float  # from the proximal endpoint
    r_sag: float
    r_trans: float
    r_long: float
    endpoints: str


# name          L (m)   mass    CM      r_sag   r_trans r_long  endpoints
_ROWS = (
    ("head",        0.203, 0.0694, 0.5976, 0.362, 0.376, 0.312, "vertex - mid-gonion"),
    ("upper_trunk", 0.171, 0.1596, 0.2999, 0.716, 0.454, 0.659, "suprasternale - xiphoid"),
    ("mid_trunk",   0.215, 0.1633, 0.4502, 0.482, 0.383, 0.468, "xiphoid - omphalion"),
    ("lower_trunk", 0.146, 0.1117, 0.6115, 0.615, 0.551, 0.587, "omphalion - mid-hip"),
    ("upper_arm",   0.282, 0.0271, 0.5772, 0.285, 0.269, 0.158, "shoulder - elbow"),
    ("forearm",     0.269, 0.0162, 0.4574, 0.276, 0.265, 0.121, "elbow - wrist"),
    ("hand",        0.086, 0.0061, 0.7900, 0.628, 0.513, 0.401, "wrist - 3rd metacarpale"),
    ("thigh",       0.422, 0.1416, 0.4095, 0.329, 0.329, 0.149, "hip - knee"),
    ("shank",       0.434, 0.0433, 0.4459, 0.255, 0.249, 0.103, "knee - lateral malleolus"),
    ("foot",        0.258, 0.0137, 0.4415, 0.257, 0.245, 0.124, "heel - toe tip"),
)

SEGMENTS: dict[str, Segment] = {row[0]: Segment(*row) for row in _ROWS}

#: Segments that appear once; all others appear on the left and on the right.
AXIAL_SEGMENTS = ("head", "upper_trunk", "mid_trunk", "lower_trunk")


def total_mass_fraction() -> float:
    """Sum of all mass fractions, counting paired segments twice (1.0 for de Leva's table)."""
    return sum(s.mass_frac * (1 if s.name in AXIAL_SEGMENTS else 2) for s in SEGMENTS.values())


# Other body dimensions (fractions of stature) that de Leva's table does not give. Values are typical
# adult-male proportions (Drillis & Contini, "Body segment parameters", NYU Tech. Rep. 1166-03, 1966).
ANKLE_HEIGHT_FRAC = 0.039  # floor to lateral malleolus
HIP_HALF_WIDTH_FRAC = 0.052  # midline to hip joint centre
SHOULDER_HALF_WIDTH_FRAC = 0.105  # midline to gleno-humeral joint centre
SHOULDER_DROP_FRAC = 0.02  # suprasternale to gleno-humeral joint centre, downwards
HEEL_BEHIND_ANKLE_FRAC = 0.26  # of foot length: heel to ankle axis
FOOT_WIDTH_FRAC = 0.055  # of stature
TRUNK_DEPTH_FRAC = 0.12  # of stature, antero-posterior
TRUNK_WIDTH_FRAC = 0.17  # of stature, medio-lateral
