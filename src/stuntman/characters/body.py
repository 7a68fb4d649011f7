"""A character's body: height, mass and sex, their valid ranges, and the strength that follows from them.

Ranges (checked by ``check_body`` before anything is built or simulated): height ``HEIGHT_RANGE_M``,
body-mass index ``BMI_RANGE`` (mass / height^2, kg/m^2: 17 is underweight, 32 obese class I, WHO), sex one
of ``anthropometry.SEXES``. The segment table is de Leva's (1996) for that sex, scaled to the height
(lengths) and the mass (masses); see ``characters.anthropometry``.

Strength scaling law. The joint table (``characters.joints``) gives the peak isometric torques of the
reference body (a young adult male of ``REFERENCE_MASS_KG`` and ``REFERENCE_HEIGHT_M``). Another body
gets

    T = T_ref x (m / m_ref) x (h / h_ref) x f_sex(joint group)

i.e. joint moments in proportion to body mass x height: the usual normalisation of joint moments by
body weight x leg length (A. L. Hof, "Scaling gait data to body size", Gait & Posture 4(3):222-223,
1996), under which dimensionless joint moments M / (m g l) of geometrically similar movements are equal.

Servo gains follow the same law, so that the closed-loop dynamics scale as the body's pendulum dynamics
(Hof 1996's time unit sqrt(l / g)): the stiffness kp is proportional to the size-scaled strength m h (not
to the sex factor), the joint inertia to m h^2, so the natural frequency sqrt(kp / I) goes as
sqrt(1 / h), i.e. as sqrt(g / l); keeping the damping ratio kv / (2 sqrt(kp I)) means kv goes as
m h^1.5 = (m h) x sqrt(h / h_ref) (``CharacterInfo.gain_strength`` and ``CharacterInfo.time_scale``,
used by ``control.controller.gain_vectors``). The reference body gets factors of exactly 1.0.

Sex factor ``SEX_STRENGTH_FACTOR``: A. E. J. Miller, J. D. MacDougall, M. A. Tarnopolsky, D. G. Sale,
"Gender differences in strength and muscle fiber characteristics", Eur. J. Appl. Physiol. 66:254-262,
1993, found women's absolute strength about 52 % of men's in the upper body and 66 % in the lower body.
Part of that is body size, which the m h law already scales; the factor here is Miller's ratio divided
by the body-size ratio m h of de Leva's female and male reference subjects (61.99 kg x 1.735 m over
73.0 kg x 1.741 m = 0.846), assuming Miller's groups differed in size as de Leva's do: upper body
0.52 / 0.846 = 0.61, lower body 0.66 / 0.846 = 0.78, the trunk (no figure in that study) their mean,
0.70. An approximation, documented as such.
"""

from __future__ import annotations

import math

import numpy as np

from stuntman.characters import anthropometry as anth

HEIGHT_RANGE_M = (1.50, 2.00)
BMI_RANGE = (17.0, 32.0)

_SIZE_RATIO_F_OVER_M = (anth.FEMALE_REFERENCE_MASS_KG * anth.FEMALE_REFERENCE_HEIGHT_M) / (73.0 * 1.741)
MILLER_1993_RATIO = {"upper": 0.52, "lower": 0.66}  # women's / men's absolute strength
SEX_STRENGTH_FACTOR = {
    "male": {"upper": 1.0, "lower": 1.0, "trunk": 1.0},
    "female": {
        "upper": MILLER_1993_RATIO["upper"] / _SIZE_RATIO_F_OVER_M,
        "lower": MILLER_1993_RATIO["lower"] / _SIZE_RATIO_F_OVER_M,
        "trunk": 0.5 * (MILLER_1993_RATIO["upper"] + MILLER_1993_RATIO["lower"]) / _SIZE_RATIO_F_OVER_M,
    },
}
# joint group of each hinge (by the first word of its name)
JOINT_GROUP = {"neck": "upper", "head": "upper", "shoulder": "upper", "elbow": "upper", "wrist": "upper",
               "hip": "lower", "knee": "lower", "ankle": "lower", "waist": "trunk"}


def bmi(height_m: float, mass_kg: float) -> float:
    return mass_kg / (height_m * height_m)


def check_body(height_m: float, mass_kg: float, sex: str = "male") -> None:
    """Raise ``ValueError`` with a one-line message naming the valid range if the body is out of range."""
    lo, hi = HEIGHT_RANGE_M
    if not (isinstance(height_m, (int, float)) and lo <= height_m <= hi):
        raise ValueError(f"height {height_m} m is outside the valid range {lo:.2f}-{hi:.2f} m")
    b_lo, b_hi = BMI_RANGE
    b = bmi(height_m, mass_kg) if isinstance(mass_kg, (int, float)) else math.nan
    if not b_lo <= b <= b_hi:
        raise ValueError(f"mass {mass_kg} kg at height {height_m:.2f} m is BMI {b:.1f}; valid: BMI "
                         f"{b_lo:g}-{b_hi:g}, i.e. {b_lo * height_m ** 2:.1f}-{b_hi * height_m ** 2:.1f} kg "
                         f"at this height")
    if sex not in anth.SEXES:
        raise ValueError(f"unknown sex {sex!r}; valid: {', '.join(anth.SEXES)}")


def size_scale(height_m: float, mass_kg: float) -> float:
    """m h / (m_ref h_ref), exactly 1.0 for the reference body."""
    return (mass_kg / anth.REFERENCE_MASS_KG) * (height_m / anth.REFERENCE_HEIGHT_M)


def time_scale(height_m: float) -> float:
    """sqrt(h / h_ref): the pendulum time unit of the body relative to the reference body's."""
    return math.sqrt(height_m / anth.REFERENCE_HEIGHT_M)


def sex_factors(hinges: tuple[str, ...] | list[str], sex: str) -> np.ndarray:
    """Per-hinge strength factor of ``sex`` (1.0 for every male joint)."""
    table = SEX_STRENGTH_FACTOR[sex]
    return np.array([table[JOINT_GROUP[h.split("_")[0]]] for h in hinges])


def body_summary(info) -> dict:
    """The body of a built character as it goes into summary.json."""
    return {"height_m": info.height_m, "mass_kg": info.mass_kg, "sex": info.sex,
            "bmi": round(bmi(info.height_m, info.mass_kg), 2),
            "strength_scale": round(size_scale(info.height_m, info.mass_kg), 4),
            "sex_strength_factor": {k: round(v, 3) for k, v in SEX_STRENGTH_FACTOR[info.sex].items()},
            "torque_velocity": bool(info.tv_damping is not None and info.tv_damping.any())}
