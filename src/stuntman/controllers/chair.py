"""The chair family: ``sit`` [StandToSit], ``lean-forward`` and ``rise`` [BendToStand] (paper 6.1.3, 6.3).

Sitting down on a chair behind the character and rising from it again, as in the paper's 2D sequence
balance -> sit -> lean-forward -> rise -> balance (section 6.3). All three are closed-loop pose
controllers: the joint targets move along a path of keyframes (module-level poses below) at a bounded
rate, and the progress along the path is gated by the sensed centre of mass (COM) relative to the feet,
so the body only goes on lowering (or rising) while the COM stays where the feet can hold it. While the
feet carry the weight the ankles work as in ``balance``: each tick they realise a centre of pressure (COP)
inside the feet that drives the COM toward a reference point over the feet, and a hip strategy adds trunk
lean when the COM falls behind that reference.

The planar character faces +x; the chair stands behind it (``PropConfig("chair", x=-0.35)``: the seat's
front edge 4.5 cm behind the heels, seat top 0.45 m). Its seat is just low enough that, seated with the
thighs level, the feet hang a few centimetres above the floor; leaning forward brings them down.
Transitions: ``sit`` is commanded from ``balance``; ``lean-forward`` is commanded while ``sit`` holds;
``rise`` (weight 12) takes over from ``lean-forward`` (weight 10) by itself once its post-condition holds,
and ends in ``balance``'s pre-conditions, so ``balance`` (weight 15) takes over.
"""


from __future__ import annotations

import math

import numpy as np

from stuntman.control import conditions as C
from stuntman.control.conditions import Condition
from stuntman.control.controller import Command, GainRow
from stuntman.controllers import _chair_common as K
from stuntman.controllers._chair_common import CAPTURE_TOLERANCE_M, CHAIR_GAP_M, CONTROL_DT_S, SEATED_COM_SPEED
from stuntman.controllers._chair_common import SEAT_HEIGHT_RANGE_M, SEATED_PELVIS_ABOVE_SEAT_M, SEATED_X_MARGIN_M
from stuntman.controllers._chair_common import SEATED_TILT_DEG, STAND_REF_AHEAD_M
from stuntman.controllers._chair_common import balance_pre, joints_slow, slow, standing_balanced

CHARACTERS = ("terminator2d",)

# --- keyframes (degrees; positive = the named anatomical motion) ------------------------------------------
# Crouched over the feet with the thighs on the seat: shanks 20 deg forward, trunk 55 deg forward, arms
# reaching forward; its COM lies over the heels (about 3 cm inside them).
SIT_CROUCH_DEG = {"ankle_dorsiflexion": 20.0, "knee_flexion": 108.0, "hip_flexion": 112.0,
                  "waist_flexion": 30.0, "neck_flexion": 0.0, "shoulder_flexion": 80.0, "elbow_flexion": 20.0}
# Seated upright, trunk 10-15 deg forward, hands on the lap (knees and ankles stay where they landed).
SEATED_DEG = {"ankle_dorsiflexion": 5.0, "knee_flexion": 95.0, "hip_flexion": 92.0, "waist_flexion": 8.0,
              "shoulder_flexion": 30.0, "elbow_flexion": 60.0}
# Seated and leaning forward over the feet (COM about 3 cm inside the heels).
LEAN_DEG = {"ankle_dorsiflexion": 20.0, "knee_flexion": 105.0, "hip_flexion": 115.0, "waist_flexion": 35.0,
            "shoulder_flexion": 80.0, "elbow_flexion": 20.0}
# The rise path (with feet flat, the COM of each keyframe lies the given distance ahead of the ankles, m):
# the trunk first leans further forward with the knees still (seat-off), then hips and knees extend.
RISE_SEAT_OFF_DEG = {"ankle_dorsiflexion": 20.0, "knee_flexion": 101.0, "hip_flexion": 115.0,
                     "waist_flexion": 35.0, "shoulder_flexion": 90.0, "elbow_flexion": 10.0}
RISE_MID_DEG = {"ankle_dorsiflexion": 17.0, "knee_flexion": 75.0, "hip_flexion": 95.0, "waist_flexion": 35.0,
                "shoulder_flexion": 70.0, "elbow_flexion": 10.0}
RISE_HIGH_DEG = {"ankle_dorsiflexion": 12.0, "knee_flexion": 45.0, "hip_flexion": 55.0, "waist_flexion": 20.0,
                 "shoulder_flexion": 40.0, "elbow_flexion": 12.0}

# Nominal starts for evaluation, as ``sit`` and ``lean-forward`` leave the body (pelvis pitch in degrees):
# seated upright, feet tucked just above the floor; and seated leaning forward, feet flat, COM over the heels.
SEATED_START_DEG = {"ankle_dorsiflexion": 18.0, "knee_flexion": 100.0, "hip_flexion": 93.0, "waist_flexion": 10.0,
                    "shoulder_flexion": 30.0, "elbow_flexion": 60.0}
SEATED_START_PITCH_DEG = 3.0
LEAN_START_DEG = {"ankle_dorsiflexion": 20.0, "knee_flexion": 101.0, "hip_flexion": 107.0, "waist_flexion": 28.0,
                  "shoulder_flexion": 55.0, "elbow_flexion": 40.0}
LEAN_START_PITCH_DEG = 27.0

# --- gains (per N m of strength) ---------------------------------------------------------------------------
STIFF_GAINS = (GainRow("*", 4.0, 0.15), GainRow("ankle_dorsiflexion", 2.0, 0.10))
SEATED_GAINS = (GainRow("*", 4.0, 0.15), GainRow("knee_flexion", 1.0, 0.08), GainRow("ankle_dorsiflexion", 1.0, 0.08),
                GainRow("shoulder_flexion", 1.0, 0.08), GainRow("elbow_flexion", 1.0, 0.08))
SEAT_LEG_JOINTS = ("knee_flexion", "ankle_dorsiflexion")  # settling keeps these where they landed

# --- rates and gates ---------------------------------------------------------------------------------------
SIT_DESCEND_RATE_PER_S = 0.6  # keyframe progress per second while lowering (about 1.7 s down)
SIT_SETTLE_RATE_PER_S = 0.5
LEAN_RATE_PER_S = 0.6
LEAN_TARGET_MARGIN_M = 0.035  # lean-forward leans on until the COM is this far inside the heels ...
LEAN_BACK_OFF_MARGIN_M = 0.07  # ... and straightens a little if it runs further than this
RISE_RATE_PER_S = 1.0  # per keyframe segment of the extension
RISE_LEAN_RATE_PER_S = 1.5  # the seat-off lean (first segment)
SIT_GATE_M = 0.04  # lowering pauses while the COM is further than this behind its reference (m)
RISE_GATE_M = 0.02  # rising pauses unless the COM and capture point are this far inside the feet
RISE_PATH = ((RISE_SEAT_OFF_DEG, 0.010), (RISE_MID_DEG, 0.030), (RISE_HIGH_DEG, 0.036), ("stand", STAND_REF_AHEAD_M))

# --- condition thresholds ----------------------------------------------------------------------------------
# Shared with chair3d and defined in _chair_common: the ankle COP law (COP_*), the hip strategy (TRUNK_*),
# STAND_REF_AHEAD_M / CROUCH_REF_AHEAD_M, CHAIR_GAP_M, SEAT_HEIGHT_RANGE_M, SEATED_*, SLOW_COM_SPEED,
# FAIL_TILT_DEG, RESIT_HEIGHT_M, FAIL_PELVIS_BELOW_SEAT_M, CAPTURE_TOLERANCE_M, CHAIR_X_M, SEATED_ROOT_X_M.
COM_OVER_FEET_MARGIN_M = 0.01  # COM inside the foot interval by this (m)
SIT_BUDGET_S = 6.0
LEAN_BUDGET_S = 4.0
RISE_BUDGET_S = 6.0


# --- sensing helpers (planar: x forward) -------------------------------------------------------------------
def _over_seat(s) -> bool:
    """The hip joint is just above a chair's seat and over it (touching or not)."""
    ch = K.chair_prop(s)
    if ch is None:
        return False
    back = 2.0 * ch.x - ch.seat_front_x
    x = float(s.root_pos[0])
    return (ch.seat_height_m < s.pelvis_height < ch.seat_height_m + SEATED_PELVIS_ABOVE_SEAT_M
            and back < x < ch.seat_front_x + SEATED_X_MARGIN_M)


def _chair_behind(s) -> bool:
    ch = K.chair_prop(s)
    if ch is None or ch.seat_height_m is None:
        return False
    heel = float(s.ankle_mid[0]) + s.info.foot_heel_x
    gap = heel - ch.seat_front_x
    return (CHAIR_GAP_M[0] <= gap <= CHAIR_GAP_M[1]
            and SEAT_HEIGHT_RANGE_M[0] <= ch.seat_height_m <= SEAT_HEIGHT_RANGE_M[1])


def _bad_contact(s) -> bool:
    idx = s.character.body_index
    return bool(s.body_contact[idx["head"]] or s.body_contact[idx["torso"]])


def _capture_x(s) -> float:
    return float(s.com[0]) + float(s.com_vel[0]) / K.omega(s)


def _not_falling_forward(s) -> bool:
    """While the feet alone carry the body: the capture point is not beyond the toes (foot geometry, so a
    heel or toe rocking off the floor does not count)."""
    if not K.feet_carry(s):
        return True
    return _capture_x(s) < float(s.ankle_mid[0]) + s.info.foot_toe_x + CAPTURE_TOLERANCE_M


def _not_falling_back(s) -> bool:
    """While the feet alone carry the body and the pelvis is well above the seat: the capture point is not
    behind the heels (lower down, dropping back means sitting down again, from where rise goes on)."""
    if not K.feet_carry(s) or K.low_over_seat(s):
        return True
    return _capture_x(s) > float(s.ankle_mid[0]) + s.info.foot_heel_x - CAPTURE_TOLERANCE_M


def _feet_margin(s) -> float:
    """Signed distance (m) of the COM's projection inside the feet's [heel, toe] interval (from the ankle
    positions and the foot geometry, so a heel rocking off the floor does not move it); -inf unless both
    feet touch the ground."""
    if not s.feet_on_ground:
        return -math.inf
    dx = float(s.com[0]) - float(s.ankle_mid[0])
    return min(dx - s.info.foot_heel_x, s.info.foot_toe_x - dx)


(seated, on_chair, chair_behind, no_head_torso_contact, not_falling_forward, not_falling_back,
 common_perf) = K.chair_conditions(_over_seat, _chair_behind, _bad_contact, _not_falling_forward, _not_falling_back)
com_over_feet = Condition(f"com_over_feet(heel..toe,margin>{COM_OVER_FEET_MARGIN_M:g}m)", "C_b",
                          lambda s, g: _feet_margin(s) > COM_OVER_FEET_MARGIN_M)


# --- the controllers ---------------------------------------------------------------------------------------
class _ChairController(K._ChairBase):
    """Shared machinery (_chair_common) in the plane: the COM relative to the ankles along x."""

    builtin = False
    characters = CHARACTERS
    stiff_gains = STIFF_GAINS
    seated_gains = SEATED_GAINS

    def __init__(self, info):
        super().__init__(info)
        self.i_waist = [self.idx["waist_flexion"]]

    def _com_sagittal(self, s) -> tuple[float, float]:
        return float(s.com[0]) - float(s.ankle_mid[0]), float(s.com_vel[0])

    def _feet_margin(self, s) -> float:
        return _feet_margin(s)


class Sit(_ChairController, K._SitBase):
    """``sit`` [StandToSit]: sit down on a chair behind the character.

    Description
        ``descend``: the targets blend from the current posture to ``SIT_CROUCH_DEG`` (hips and knees flex,
        trunk leans forward, arms reach forward) at ``SIT_DESCEND_RATE_PER_S``; the ankles keep the COM at
        a reference that moves from ahead of the ankles (standing) to over them (crouched), the hip strategy
        adds lean if it falls behind, and lowering pauses while the COM is more than ``SIT_GATE_M`` behind the
        reference. On contact of the pelvis or a thigh with the seat it ``settle``s: the trunk comes up to
        the seated pose (``SEATED_DEG``) while the knees and ankles stay where they landed, with softer
        legs and arms. It keeps holding the seated posture (sustaining) until a command.

    Pre-conditions
        ``R(q_t)``: commanded ("sit"). ``C_b``/``C_e``/``R(q)``: balanced standing (both feet on the ground
        and nothing else touching, COM inside the support, |COM vel| < 0.3 m/s, trunk within 20 deg).
        ``C_e``: a chair behind: its seat's front edge ``CHAIR_GAP_M`` behind the heels, seat top within
        ``SEAT_HEIGHT_RANGE_M``.

    Post-conditions
        Seated (pelvis or a thigh touching, the hip joint over the seat and less than
        ``SEATED_PELVIS_ABOVE_SEAT_M`` above it), |COM vel| < ``SEATED_COM_SPEED``, mean joint speed below
        ``SEATED_JOINT_SPEED``, trunk within ``SEATED_TILT_DEG`` of vertical.

    Expected performance (failure test)
        Fails when, with the feet alone carrying the body, the capture point runs more than
        ``CAPTURE_TOLERANCE_M`` ahead of the toes (falling forward; dropping back is the goal), when the
        head or torso touches anything, the trunk tilts beyond ``FAIL_TILT_DEG``, the pelvis drops below the
        seat (missed the chair), or after ``SIT_BUDGET_S``.

    Parameters
        ``SIT_CROUCH_DEG``, ``SEATED_DEG``, ``SIT_DESCEND_RATE_PER_S``, ``SIT_SETTLE_RATE_PER_S``,
        ``SIT_GATE_M``, ``STIFF_GAINS``, ``SEATED_GAINS``, ``COP_*``, ``TRUNK_*``, thresholds above.

    Source
        Paper section 6.1.3 (sitting, Fig. 7) and 6.3.
    """

    builtin = True
    time_budget_s = SIT_BUDGET_S
    eval_horizon_s = SIT_BUDGET_S

    pre = C.commanded("sit") & standing_balanced & chair_behind
    post = seated & C.com_speed_below(SEATED_COM_SPEED) & joints_slow & C.trunk_tilt_below(SEATED_TILT_DEG)
    perf = common_perf & not_falling_forward
    crouch_pose, seated_pose = SIT_CROUCH_DEG, SEATED_DEG
    descend_rate, settle_rate, gate_m = SIT_DESCEND_RATE_PER_S, SIT_SETTLE_RATE_PER_S, SIT_GATE_M

    def __init__(self, info):
        super().__init__(info)
        self.i_legs = [i for i, n in enumerate(info.hinges) if n[:-2] in SEAT_LEG_JOINTS]

    def _seated_target(self, s):
        """The seated pose with the knees and ankles where they landed."""
        q_end = self.q_seated.copy()
        q_end[self.i_legs] = s.q[self.i_legs]
        return q_end


class LeanForward(_ChairController, K._LeanForwardBase):
    """``lean-forward``: seated, lean the trunk forward until the COM is over the feet.

    Description
        The targets blend from the seated posture toward ``LEAN_DEG`` (hips and waist flex, arms forward,
        knees tucked so the feet come down under the seat's front edge). The progress is closed-loop on the
        COM's margin inside the feet's [heel, toe] interval: it advances while the margin is below
        ``LEAN_TARGET_MARGIN_M``, stops there and backs off beyond ``LEAN_BACK_OFF_MARGIN_M``, so it holds
        the lean (sustaining) until ``rise`` takes over.

    Pre-conditions
        ``R(q_t)``: commanded ("lean-forward"). ``C_e``: seated. ``C_b``: |COM vel| < ``SLOW_COM_SPEED``.

    Post-conditions
        Seated, both feet on the ground, the COM's projection inside the feet's [heel, toe] interval by
        ``COM_OVER_FEET_MARGIN_M``, |COM vel| < ``SLOW_COM_SPEED`` (exactly ``rise``'s pre-condition).

    Expected performance (failure test)
        Fails when the pelvis leaves the chair (no longer over the seat and just above it), when the
        capture point runs ahead of the toes while the feet alone carry the body, when the head or torso
        touches anything, the trunk tilts beyond ``FAIL_TILT_DEG``, or after ``LEAN_BUDGET_S``.

    Parameters
        ``LEAN_DEG``, ``LEAN_RATE_PER_S``, ``LEAN_TARGET_MARGIN_M``, ``LEAN_BACK_OFF_MARGIN_M``,
        ``STIFF_GAINS``.

    Source
        Paper section 6.3 (the 2D sequence's lean-forward).
    """

    builtin = True
    time_budget_s = LEAN_BUDGET_S
    eval_horizon_s = LEAN_BUDGET_S

    pre = C.commanded("lean-forward") & seated & slow
    post = seated & C.feet_on_ground() & com_over_feet & slow
    perf = common_perf & on_chair & not_falling_forward
    start_pose, start_pitch_deg = SEATED_START_DEG, SEATED_START_PITCH_DEG
    lean_pose, lean_rate = LEAN_DEG, LEAN_RATE_PER_S
    hold_margin, back_off_margin = LEAN_TARGET_MARGIN_M, LEAN_BACK_OFF_MARGIN_M


class Rise(_ChairController, K._RiseBase):
    """``rise`` [BendToStand]: from the seated forward lean, rise to a balanced stance.

    Description
        The targets follow ``RISE_PATH``: first the trunk leans further forward with the knees still
        (``RISE_SEAT_OFF_DEG``, at ``RISE_LEAN_RATE_PER_S``), then hips and knees extend through
        ``RISE_MID_DEG`` and ``RISE_HIGH_DEG`` to ``stand`` (``RISE_RATE_PER_S`` per segment). Extension
        only progresses while both feet are down and the COM and the capture point are ``RISE_GATE_M``
        inside the feet; the ankles drive the COM toward each keyframe's reference over the feet and the hip
        strategy adds trunk lean when it falls behind. Standing, the ankles balance it until ``balance``'s
        pre-conditions hold; it then hands over (a transition controller).

    Pre-conditions
        Seated, both feet on the ground, the COM inside the feet's [heel, toe] interval by
        ``COM_OVER_FEET_MARGIN_M``, |COM vel| < ``SLOW_COM_SPEED`` (``lean-forward``'s post-condition; no
        command needed: its weight 12 beats ``lean-forward``'s 10).

    Post-conditions
        ``balance``'s pre-conditions (Appendix A): |COM acc| < 0.1 m/s^2, |COM vel| < 0.3 m/s, COM inside the
        support, mean |q - q_stand| of hips, knees, waist < 0.1 rad, trunk within 20 deg of vertical, both
        feet on the ground and nothing else touching.

    Expected performance (failure test)
        Fails when, with the feet alone carrying the body, the capture point runs more than
        ``CAPTURE_TOLERANCE_M`` ahead of the toes, or behind the heels while the hips are more than
        ``RESIT_HEIGHT_M`` above the seat (lower down, dropping back onto the seat is harmless and rise goes
        on), when the head or torso touches anything, the trunk tilts beyond ``FAIL_TILT_DEG``, or after
        ``RISE_BUDGET_S``.

    Parameters
        ``RISE_PATH`` (keyframes and COM references), ``RISE_LEAN_RATE_PER_S``, ``RISE_RATE_PER_S``,
        ``RISE_GATE_M``, ``STIFF_GAINS``, ``COP_*``, ``TRUNK_*``.

    Source
        Paper section 6.3 (the 2D sequence's rise) and Appendix A.
    """

    builtin = True
    time_budget_s = RISE_BUDGET_S
    eval_horizon_s = RISE_BUDGET_S

    pre = seated & C.feet_on_ground() & com_over_feet & slow
    post = balance_pre
    perf = common_perf & not_falling_forward & not_falling_back

    start_pose, start_pitch_deg = LEAN_START_DEG, LEAN_START_PITCH_DEG
    rise_path = RISE_PATH

    def __init__(self, info):
        super().__init__(info)
        self.lam, self.start = 0.0, (self.q_stand.copy(), STAND_REF_AHEAD_M)

    def _feet_ok(self, s) -> bool:
        """Extension may go on: the COM and the capture point are over the feet with a margin."""
        if not s.feet_on_ground:
            return False
        heel = float(s.ankle_mid[0]) + s.info.foot_heel_x
        toe = float(s.ankle_mid[0]) + s.info.foot_toe_x
        cx = _capture_x(s)
        return (_feet_margin(s) > RISE_GATE_M and heel + RISE_GATE_M < cx < toe - RISE_GATE_M)

    def on_activate(self, s) -> None:
        self.lam = 0.0  # progress along the path: segment index + fraction
        dx = float(s.com[0]) - float(s.ankle_mid[0])
        self.start = (np.array(s.q), dx)

    def step(self, s) -> Command:
        dt = CONTROL_DT_S
        n = len(self.path)
        seg = min(int(self.lam), n - 1)
        if seg == 0:  # lean further forward over the feet, knees still
            self.lam = min(float(n), self.lam + RISE_LEAN_RATE_PER_S * dt)
        elif self._feet_ok(s):  # extend only while the COM is safely over the feet
            self.lam = min(float(n), self.lam + RISE_RATE_PER_S * dt)
        return self._follow_path(s)
