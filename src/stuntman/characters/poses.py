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
