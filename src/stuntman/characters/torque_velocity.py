"""Torque-velocity limits of the joints: the available torque falls with the joint's speed.

Relation: linear, T(w) = T0 (1 - w / w_max) for shortening (concentric) speeds w in the direction of the
torque, with T0 the isometric strength (``characters.joints`` scaled by ``characters.body``) and w_max
the joint's maximum unloaded speed; peak power T0 w_max / 4 at w = w_max / 2. It is applied by
``control.actuation`` as a joint damping c = T0 / w_max taken out of every servo's derivative gain
(kv_servo = kv - c), which leaves the unsaturated closed loop unchanged and makes a servo saturated at T0
deliver T0 - c w: exactly the line above, every physics step, in MuJoCo (no Python per step). For
lengthening (eccentric) speeds the same damping adds: T0 + c |w|, above the isometric limit as in the data
(not capped: above about |w| = 0.4 w_max it exceeds the 1.1-1.4 T0 eccentric plateau that torque-
generator fits report).

How fair the line is, against the same table's curve parameters (its columns "tvAtHalfMaxConcentricVelocity"
and "tvAtMaxEccentricVelocity"): at w = w_max / 2 the cited curves give 0.11-0.41 T0 (hip 0.16 / 0.25,
knee 0.12 / 0.20, ankle 0.41 / 0.11, shoulder 0.21-0.29, elbow 0.19, wrist 0.12-0.25, lumbar 0.15), the
line 0.50 T0; so the line is generous at mid speeds (a Hill hyperbola through those points peaks at about
0.1 T0 w_max of power, the line at 0.25 T0 w_max, the ``power_limit_w`` the loads audit reports) and exact
at rest and at w_max. Eccentric: the cited curves level off at 1.10-1.39 T0; the line reaches that at
0.1-0.4 w_max and keeps rising. A damping cannot bend (the curvature needs a speed-dependent force clamp that
MuJoCo's affine actuators do not have), so the line is kept as a first, honest bound: no joint exceeds
T0 when shortening or the line's power, and the audit's ``joints`` table shows each joint's peak speed,
torque and power against ``w_max``, strength and ``power_limit_w``.

w_max per joint (rad/s), both directions averaged: the "maximum angular velocity" column of the
whole-body torque-generator data set of an elite gymnast ("GymnastWholeBody") in the muscle addon of RBDL
(M. Millard, ``Millard2016TorqueMuscle``; the torque-generator model of M. Millard, A. L. Emonds,
M. Harant, K. Mombaur, "A reduced muscle model and planar musculoskeletal model fit for the simulation of
whole-body movements", J. Biomechanics 89:11-20, 2019; the gymnast's fits go back to M. I. Jackson's
Loughborough PhD thesis, 2010 - the values were read from that table, not checked against the thesis).
Hip: extension 9.0, flexion 9.2; knee: extension 19.2, flexion 16.6; ankle: plantarflexion
11.8, dorsiflexion 17.3; shoulder: extension 16.2, flexion 19.1, abduction / adduction / rotation about
18-19.5; elbow: extension 18.5, flexion 18.1; forearm pronation 35.5, supination 27.9; wrist: flexion /
extension 36.4-36.5, ulnar / radial deviation 18.0 / 21.8; lumbar: extension 8.0, flexion 19.2. The
gymnast's hip and lumbar values are low against sprinting and jumping (peak hip speeds of 10-20 rad/s;
shared/reference/human-motion.md), so the limits are conservative there. No data for the neck and head:
the shoulder's value is used (marked). The hip's abduction and rotation, the ankle's inversion and the
waist's lateral flexion and rotation take the value of their joint's sagittal motion (marked).
"""

from __future__ import annotations

# base hinge name -> (w_max rad/s, how it was obtained)
W_MAX_RAD_S: dict[str, tuple[float, str]] = {
    "hip_flexion": (9.1, "gymnast table: mean of extension 9.0 and flexion 9.2"),
    "hip_abduction": (9.1, "no data: the hip's sagittal value"),
    "hip_rotation": (9.1, "no data: the hip's sagittal value"),
    "knee_flexion": (17.9, "gymnast table: mean of extension 19.2 and flexion 16.6"),
    "ankle_dorsiflexion": (14.5, "gymnast table: mean of plantarflexion 11.8 and dorsiflexion 17.3"),
    "ankle_inversion": (14.5, "no data: the ankle's sagittal value"),
    "shoulder_flexion": (17.6, "gymnast table: mean of extension 16.2 and flexion 19.1"),
    "shoulder_abduction": (18.0, "gymnast table: horizontal abduction / adduction 18.0 / 18.05"),
    "elbow_flexion": (18.3, "gymnast table: mean of extension 18.45 and flexion 18.1"),
    "elbow_pronation": (31.7, "gymnast table: mean of pronation 35.5 and supination 27.9"),
    "wrist_flexion": (36.5, "gymnast table: flexion 36.4, extension 36.5"),
    "wrist_deviation": (19.9, "gymnast table: mean of ulnar 18.0 and radial 21.8 deviation"),
    "waist_flexion": (13.6, "gymnast table: mean of lumbar extension 8.0 and flexion 19.2"),
    "waist_lateral": (13.6, "no data: the waist's sagittal value"),
    "waist_rotation": (13.6, "no data: the waist's sagittal value"),
    "neck_flexion": (17.6, "no data: the shoulder's value"),
    "neck_lateral": (17.6, "no data: the shoulder's value"),
    "neck_rotation": (17.6, "no data: the shoulder's value"),
    "head_flexion": (17.6, "no data: the shoulder's value"),
}


def w_max(hinge: str) -> float:
    """w_max (rad/s) of a hinge (sided names ``..._l`` / ``..._r`` take their base row)."""
    base = hinge[:-2] if hinge[-2:] in ("_l", "_r") else hinge
    return W_MAX_RAD_S[base][0]


# On by default, per character kind. The terminator's controllers are re-tuned under the limits and the damped
# floor (every 2D scenario keeps its outcomes: terminator 10/10 seeds 0-9); the skeleton's are only partly (with
# both on, seeds 0-9: fig1 10/10 since rollover's bent landing and the inward-turned rise, but supine-rise 4/10 and
# kip 0/10), so for the skeleton they stay opt-in (scenario parameters torque_velocity=1, floor_contact=damped;
# evaluate/tune/learn sample --torque-velocity --floor-contact damped) until supine-to-standing and kip hold too.
DEFAULT_BY_KIND = {"terminator2d": True, "skeleton3d": False}


def default_for(kind: str) -> bool:
    """Whether a character of ``kind`` gets the torque-velocity limits when nothing says otherwise."""
    return DEFAULT_BY_KIND.get(kind, False)
