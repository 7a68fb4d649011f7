"""Joint table: axes, human range of motion and strength limits for every hinge of the characters.

Every hinge is named for the anatomical motion its *positive* direction produces (``knee_flexion`` > 0
bends the knee). Axes are given for the left side in the segment frame (x forward, y left, z up, standing
with arms at the sides, palms forward); the right side uses the mirror image of the axis (a rotation axis is
a pseudo-vector: mirroring y -> -y maps (ax, ay, az) to (-ax, ay, -az)).

Range of motion: typical adult values (American Academy of Orthopaedic Surgeons, *Joint Motion: Method of
Measuring and Recording*, 1965; as summarised in ``shared/reference/anthropometry.md``).

Strength: peak isometric joint torque of a young adult male, one limit per direction (N m). The figures are
rounded values inside the ranges reported by
  * D. E. Anderson, M. L. Madigan, M. A. Nussbaum, "Maximum voluntary joint torque as a function of joint
    angle and angular velocity: model development and application to the lower limb", J. Biomechanics
    40(14):3105-3113, 2007 (hip, knee, ankle);
  * J. Askew, K. An, B. Morrey, E. Chao, "Isometric elbow strength in normal individuals", Clinical
    Orthopaedics and Related Research 222:261-266, 1987 (elbow flexion/extension, forearm rotation);
  * D. B. Chaffin, G. B. J. Andersson, B. J. Martin, *Occupational Biomechanics*, 4th ed., Wiley, 2006
    (trunk, neck, shoulder, wrist strength tables).
The torque limits are enforced by the actuators (``forcerange``); no controller can exceed them.
"""

from __future__ import annotations

import dataclasses


@dataclasses.dataclass(frozen=True)
class Hinge:
    name: str  # anatomical motion of the positive direction; sided joints get "_l"/"_r"
    body: str  # segment (body) the joint moves, without side suffix
    axis: tuple[float, float, float]  # left-side axis in the body frame
    range_deg: tuple[float, float]
    torque_nm: tuple[float, float]  # (limit in the negative direction, limit in the positive direction)
    sided: bool
    planar: bool  # part of the 2D terminator (sagittal-plane joints only)
    armature: float  # kg m^2, reflected rotor-like inertia for numerical stiffness


# name                body          axis (left)      range (deg)    torque -/+ (N m)  sided  2D    armature
HINGES: tuple[Hinge, ...] = tuple(Hinge(*row) for row in (
    ("waist_flexion",      "torso",     (0, 1, 0),   (-30, 90),   (250, 200),  False, True,  0.05),
    ("waist_lateral",      "torso",     (-1, 0, 0),  (-30, 30),   (150, 150),  False, False, 0.05),
    ("waist_rotation",     "torso",     (0, 0, 1),   (-30, 30),   (80, 80),    False, False, 0.05),
    ("neck_flexion",       "head",      (0, 1, 0),   (-45, 45),   (50, 50),    False, True,  0.02),
    ("neck_lateral",       "head",      (-1, 0, 0),  (-45, 45),   (50, 50),    False, False, 0.02),
    ("neck_rotation",      "head",      (0, 0, 1),   (-80, 80),   (30, 30),    False, False, 0.02),
    ("head_flexion",       "head",      (0, 1, 0),   (-25, 25),   (30, 30),    False, True,  0.02),
    ("shoulder_flexion",   "upper_arm", (0, -1, 0),  (-60, 180),  (100, 100),  True,  True,  0.03),
    ("shoulder_abduction", "upper_arm", (1, 0, 0),   (-30, 180),  (100, 100),  True,  False, 0.03),
    ("elbow_flexion",      "forearm",   (0, -1, 0),  (0, 145),    (50, 70),    True,  True,  0.02),
    ("elbow_pronation",    "forearm",   (0, 0, -1),  (-80, 80),   (10, 10),    True,  False, 0.01),
    ("wrist_flexion",      "hand",      (0, -1, 0),  (-70, 80),   (20, 20),    True,  False, 0.01),
    ("wrist_deviation",    "hand",      (-1, 0, 0),  (-20, 45),   (20, 20),    True,  False, 0.01),
    ("hip_flexion",        "thigh",     (0, -1, 0),  (-30, 125),  (250, 180),  True,  True,  0.05),
    ("hip_abduction",      "thigh",     (1, 0, 0),   (-25, 45),   (120, 130),  True,  False, 0.05),
    ("hip_rotation",       "thigh",     (0, 0, -1),  (-60, 40),   (60, 60),    True,  False, 0.05),
    ("knee_flexion",       "shank",     (0, 1, 0),   (0, 140),    (250, 130),  True,  True,  0.05),
    # ankle dorsiflexion: 20 deg is the non-weight-bearing (goniometer) value; weight-bearing lunge values are
    # larger (Rabin et al. 2015, J Athl Train 50(1):30-35; Bennell et al. 1998, Aust J Physiother 44:175-180),
    # but with 35 deg here fig1 (seeds 0-9) and supine-rise (seeds 0-4) never stood again (walk-3d 3/3; with
    # 20 both stand, seeds 0-1 re-run): the get-ups lean on the stop. Kept at 20 (issue 15 item 4; a forward
    # lean can be set up to 15 deg).
    ("ankle_dorsiflexion", "foot",      (0, -1, 0),  (-45, 20),   (150, 50),   True,  True,  0.05),
    ("ankle_inversion",    "foot",      (-1, 0, 0),  (-20, 35),   (40, 40),    True,  False, 0.03),
))

# Upper stop of ankle dorsiflexion (deg) by how the range is measured: the character builder's ``ankle_rom``.
#   "active": the table row above (20 deg; non-weight-bearing goniometry, AAOS 1965): the default.
#   "weight-bearing": the knee-bent weight-bearing lunge test (the tibia's angle from vertical with the heel
#     down, by inclinometer), whose healthy-adult means lie at about 35-45 deg, well above the non-weight-
#     bearing value and only moderately correlated with it (K. L. Bennell et al., "Intra-rater and inter-rater
#     reliability of a weight-bearing lunge measure of ankle dorsiflexion", Aust. J. Physiother. 44(3):175-180,
#     1998; E. M. Konor et al., "Reliability of three measures of ankle dorsiflexion range of motion", Int. J.
#     Sports Phys. Ther. 7(3):279-287, 2012; A. Rabin et al., "Weight-bearing ankle dorsiflexion range of
#     motion - can side-to-side symmetry be assumed?", J. Athl. Train. 50(1):30-35, 2015). 35 deg, the low
#     end, is taken: the body's weight on the forefoot-loaded ankle of a whole-body lean is the weight-bearing
#     case (a 32.5 deg lean, Thelen et al. 1997, needs about 37 deg with the stand pose's 5), and the low end
#     leaves the knee-straight gastrocnemius limit some room. Opt-in: with it as the default fig1 and
#     supine-rise did not stand again (seeds 0-4: 0/5 each, 10/10 with the active stop; the get-ups lean on the
#     20 deg stop), nor with the stop at 35 deg and the servo targets still clipped at 20 (0/5 each).
ANKLE_DORSIFLEXION_STOP_DEG = {"active": 20.0, "weight-bearing": 35.0}
ANKLE_ROMS = tuple(ANKLE_DORSIFLEXION_STOP_DEG)
DEFAULT_ANKLE_ROM = "active"


def check_ankle_rom(ankle_rom: str) -> str:
    if ankle_rom not in ANKLE_DORSIFLEXION_STOP_DEG:
        raise ValueError(f"unknown ankle range of motion {ankle_rom!r}; valid: {', '.join(ANKLE_ROMS)}")
    return ankle_rom


def range_deg(row: Hinge, ankle_rom: str = DEFAULT_ANKLE_ROM) -> tuple[float, float]:
    """The range of motion (deg) of ``row`` for the ankle range ``ankle_rom`` (one of ``ANKLE_ROMS``): the
    table's, except the ankle dorsiflexion stop."""
    if row.name != "ankle_dorsiflexion":
        return row.range_deg
    return (row.range_deg[0], ANKLE_DORSIFLEXION_STOP_DEG[check_ankle_rom(ankle_rom)])

SIDES = ("l", "r")


def mirror_axis(axis: tuple[float, float, float]) -> tuple[float, float, float]:
    """Axis of the right-side joint given the left-side one (reflection y -> -y of a pseudo-vector)."""
    ax, ay, az = axis
    return (-ax, ay, -az)


def expand(planar: bool) -> list[tuple[Hinge, str, str, tuple[float, float, float]]]:
    """All concrete hinges of a character in kinematic order, as (row, joint name, body name, axis)."""
    out = []
    for row in HINGES:
        if planar and not row.planar:
            continue
        if row.sided:
            for side in SIDES:
                axis = row.axis if side == "l" else mirror_axis(row.axis)
                out.append((row, f"{row.name}_{side}", f"{row.body}_{side}", axis))
        else:
            out.append((row, row.name, row.body, row.axis))
    return out
