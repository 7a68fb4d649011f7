"""Named poses (joint angles in degrees; joints not listed are 0).

A pose is data: controllers look poses up by name and convert them to target vectors with
``Character.pose_vector``. Angles use the sign conventions of ``joints.HINGES`` (positive = the named
anatomical motion). Sided entries without a suffix apply to both sides.
"""

from __future__ import annotations

POSES_DEG: dict[str, dict[str, float]] = {
    # Quiet upright stance: shank inclined 5 deg forward, thigh and trunk vertical, arms at the sides.
    "stand": {
        "ankle_dorsiflexion": 5.0, "knee_flexion": 5.0, "hip_flexion": 0.0,
        "shoulder_abduction": 11.0, "elbow_flexion": 12.0,
    },
    # Protective relaxed posture of the `default` controller: flexed, arms forward, chin tucked.
    "relaxed": {
        "ankle_dorsiflexion": 10.0, "knee_flexion": 50.0, "hip_flexion": 40.0, "waist_flexion": 25.0,
        "neck_flexion": 30.0, "shoulder_flexion": 45.0, "shoulder_abduction": 20.0, "elbow_flexion": 50.0,
    },
    # Lying straight (used for initial states on the ground).
    "straight": {},
}
STAND_DEG = POSES_DEG["stand"]  # the quiet stance, for params defaults that start from it (copy it: FrozenMap)

# Unsided joints that are odd under the left <-> right mirror (a turn or side bend to the left mirrors to
# one to the right); every other unsided joint is even, and sided joints swap sides with their value.
MIRROR_NEGATE = ("waist_rotation", "waist_lateral", "neck_rotation", "neck_lateral")


def mirror(pose_deg) -> dict[str, float]:
    """The left-right mirror image of a pose ({joint: deg}): ``*_l`` and ``*_r`` entries swap, the trunk's
    and neck's rotations and side bends (``MIRROR_NEGATE``) change sign, the rest is kept."""
    out = {}
    for k, v in pose_deg.items():
        if k.endswith("_l"):
            out[k[:-2] + "_r"] = v
        elif k.endswith("_r"):
            out[k[:-2] + "_l"] = v
        else:
            out[k] = -v if k in MIRROR_NEGATE else v
    return out
