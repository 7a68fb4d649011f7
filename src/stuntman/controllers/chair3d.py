"""The 3D chair family on skeleton3d: ``sit`` [StandToSit], ``lean-forward`` and ``rise`` [BendToStand]
(paper 6.1.3, Fig. 7; 6.3).

Sitting down on a chair behind the character and rising from it again, as in the paper's sequence
balance -> sit -> rise -> balance. Both are closed-loop pose controllers: the joint targets move along a
path of keyframes (module-level poses below) at a bounded rate, and the progress along the path is gated
by the sensed centre of mass (COM) relative to the feet, so the body only goes on lowering (or rising)
while the COM stays where the feet can hold it. While the feet carry the weight the ankles work as in
``balance``: each tick they realise a centre of pressure (COP) inside the feet that drives the COM toward a
reference point over the feet (sagittal plane), a hip strategy adds trunk lean when the COM falls behind
that reference, and in the frontal plane hip ab/adduction shifts the pelvis over the feet while the
inversion joints place a clamped lateral COP under each foot (``balance``'s frontal-plane strategy). The
feet stay where they stood, about hip width apart.

Geometry is taken in the character's heading frame (``Sensors.heading``): forward d, left l, relative to
the midpoint of the ankle joints. The chair faces the character's heading with its seat behind the heels
(``PropConfig("chair", x=-0.35)`` for a character standing at the origin facing +x: the seat's front edge
4.5 cm behind the heels, seat top 0.45 m). The lean forward before the rise is folded into ``rise`` (its
first phase, ended by the COM's position over the feet, not by time), so "sit" then "rise" is the whole
sequence; as in 2D, ``lean-forward`` can also be commanded on its own while seated: it leans until the COM
is over the feet and holds there, and ``rise`` (weight 12, no command needed when the COM is over the
feet) then takes over from it (weight 10) by itself: balance -> sit -> lean-forward -> rise -> balance.
"""

from __future__ import annotations

import math

import numpy as np

from stuntman.control import conditions as C
from stuntman.control.conditions import Condition
from stuntman.control.controller import Command, GainRow, torque_target
from stuntman.controllers import _chair_common as K
from stuntman.controllers._chair_common import CAPTURE_TOLERANCE_M, CHAIR_GAP_M, CONTROL_DT_S, SEATED_COM_SPEED
from stuntman.controllers._chair_common import SEAT_HEIGHT_RANGE_M, SEATED_PELVIS_ABOVE_SEAT_M, SEATED_X_MARGIN_M
from stuntman.controllers._chair_common import SEATED_TILT_DEG, STAND_REF_AHEAD_M
from stuntman.controllers._chair_common import balance_pre, joints_slow, slow, standing_balanced

CHARACTERS = ("skeleton3d",)

# --- keyframes (degrees; positive = the named anatomical motion; joints not listed are 0) -----------------
_ARMS_FORWARD = {"shoulder_flexion": 80.0, "shoulder_abduction": 8.0, "elbow_flexion": 20.0}
# Crouched over the feet with the thighs at the seat: shanks forward, trunk leaning forward, arms reaching
# forward so the COM stays over the feet while the hips go back and down.
SIT_CROUCH_DEG = {"ankle_dorsiflexion": 20.0, "knee_flexion": 105.0, "hip_flexion": 110.0,
                  "waist_flexion": 25.0, **_ARMS_FORWARD}
# Seated upright, trunk a little forward, hands on the thighs. The thighs rest level on the seat, where the
# feet would hang a centimetre or two above the floor (seat 0.45 m; shank and foot 0.50 m): the shanks
# tuck slightly back and the feet point so that the balls of the feet rest on the floor.
SEATED_DEG = {"ankle_dorsiflexion": -15.0, "knee_flexion": 100.0, "hip_flexion": 92.0, "waist_flexion": 8.0,
              "shoulder_flexion": 30.0, "shoulder_abduction": 10.0, "elbow_flexion": 60.0}
# The rise path: lean the trunk forward over the feet (knees tucked, arms forward), then extend.
RISE_LEAN_DEG = {"ankle_dorsiflexion": 20.0, "knee_flexion": 105.0, "hip_flexion": 125.0,
                 "waist_flexion": 15.0, "shoulder_flexion": 110.0, "shoulder_abduction": 8.0,
                 "elbow_flexion": 10.0}
RISE_MID_DEG = {"ankle_dorsiflexion": 17.0, "knee_flexion": 75.0, "hip_flexion": 105.0, "waist_flexion": 10.0,
                "shoulder_flexion": 110.0, "shoulder_abduction": 8.0, "elbow_flexion": 10.0}
RISE_HIGH_DEG = {"ankle_dorsiflexion": 12.0, "knee_flexion": 45.0, "hip_flexion": 62.0, "waist_flexion": 5.0,
                 "shoulder_flexion": 60.0, "shoulder_abduction": 10.0, "elbow_flexion": 12.0}
SEATED_START_PITCH_DEG = 0.0  # pelvis pitch of the seated nominal start (in the SEATED_DEG posture)

# --- gains (per N m of strength) ---------------------------------------------------------------------------
STIFF_GAINS = (GainRow("*", 4.0, 0.15), GainRow("ankle_dorsiflexion", 2.0, 0.10),
               GainRow("ankle_inversion", 2.0, 0.10))
SEATED_GAINS = (GainRow("*", 4.0, 0.15), GainRow("knee_flexion", 1.0, 0.08), GainRow("ankle_dorsiflexion", 1.0, 0.08),
                GainRow("ankle_inversion", 1.0, 0.08), GainRow("shoulder_flexion", 1.0, 0.08),
                GainRow("elbow_flexion", 1.0, 0.08))

# --- rates and gates ---------------------------------------------------------------------------------------
SIT_DESCEND_RATE_PER_S = 0.6  # keyframe progress per second while lowering (about 1.7 s down)
SIT_SETTLE_RATE_PER_S = 0.5
RISE_LEAN_RATE_PER_S = 0.8  # the lean phase (seated, trunk forward over the feet)
RISE_RATE_PER_S = 1.0  # per keyframe segment of the extension
LEAN_DONE_MARGIN_M = 0.015  # the lean ends once the COM is this far inside the feet's area
LEAN_HOLD_MARGIN_M = 0.025  # lean-forward leans on until the COM is this far inside the feet ...
LEAN_BACK_OFF_MARGIN_M = 0.06  # ... and straightens a little if it runs further than this
SIT_GATE_M = 0.04  # lowering pauses while the COM is further than this behind its reference (m) ...
SIT_LATERAL_GATE_M = 0.04  # ... or the sideways capture point further than this from the feet's middle
RISE_GATE_M = 0.02  # rising pauses unless the COM and the capture point are this far inside the feet

# --- frontal plane (the sagittal ankle COP law and hip strategy: _chair_common) ----------------------------
LATERAL_KY = 3.0  # hip ab/adduction offset per m of lateral COM offset (rad/m), as in balance
LATERAL_KV = 0.8  # per m/s
MAX_HIP_OFFSET_RAD = 0.25
LATERAL_COP_KY = 2.0  # lateral COP beyond the COM per m of lateral COM offset (m/m)
LATERAL_COP_KV = 0.5  # per m/s (s)
LATERAL_COP_MAX_M = 0.03  # lateral COP under each foot within this of the ankle
RISE_PATH = ((RISE_MID_DEG, 0.030), (RISE_HIGH_DEG, 0.036), ("stand", STAND_REF_AHEAD_M))

# --- condition thresholds ----------------------------------------------------------------------------------
# Shared with chair and defined in _chair_common: the ankle COP law (COP_*), the hip strategy (TRUNK_*),
# STAND_REF_AHEAD_M / CROUCH_REF_AHEAD_M, CHAIR_GAP_M, SEAT_HEIGHT_RANGE_M, SEATED_*, SLOW_COM_SPEED,
# FAIL_TILT_DEG, RESIT_HEIGHT_M, FAIL_PELVIS_BELOW_SEAT_M, CAPTURE_TOLERANCE_M, MIN_COM_HEIGHT_M,
# STANDING_* (Appendix A), CHAIR_X_M, SEATED_ROOT_X_M.
CHAIR_LATERAL_M = 0.12  # the chair's centre within this of the ankle midpoint sideways
CHAIR_FACING_TOL_DEG = 30.0  # the chair faces the character's heading within this
SEAT_HALF_M = 0.22  # the chair prop's seat half-size (m)
BACKREST_FRONT_X_M = -0.18  # the backrest's front face lies behind this (chair frame, from its centre; m)
BACKREST_TOL_M = 0.03
FOOT_HALF_WIDTH_M = 0.03  # a foot's sole reaches this far sideways beyond its ankle joint
SIT_BUDGET_S = 6.0
LEAN_BUDGET_S = 4.0
RISE_BUDGET_S = 7.0


# --- sensing helpers ---------------------------------------------------------------------------------------
def _heading_rel(s, x: float, y: float) -> tuple[float, float]:
    """(forward, left) of a world point relative to the ankle midpoint, in the heading frame."""
    c, sn = math.cos(s.heading), math.sin(s.heading)
    ex, ey = x - float(s.ankle_mid[0]), y - float(s.ankle_mid[1])
    return c * ex + sn * ey, -sn * ex + c * ey


def _com_rel(s) -> tuple[float, float, float, float]:
    """COM (d, l) relative to the ankle midpoint and its velocity (vd, vl), heading frame."""
    c, sn = math.cos(s.heading), math.sin(s.heading)
    d, l = _heading_rel(s, float(s.com[0]), float(s.com[1]))
    vx, vy = float(s.com_vel[0]), float(s.com_vel[1])
    return d, l, c * vx + sn * vy, -sn * vx + c * vy


def _seat_frame(ch, x: float, y: float) -> tuple[float, float]:
    """A world point in the chair's frame (forward = toward the seat's front edge, left)."""
    a = math.radians(ch.yaw_deg)
    c, sn = math.cos(a), math.sin(a)
    ex, ey = x - ch.x, y - ch.y
    return c * ex + sn * ey, -sn * ex + c * ey


def _over_seat(s) -> bool:
    """The hip joint is just above a chair's seat and over it (touching or not)."""
    ch = K.chair_prop(s)
    if ch is None:
        return False
    fx, fy = _seat_frame(ch, float(s.root_pos[0]), float(s.root_pos[1]))
    return (ch.seat_height_m < s.pelvis_height < ch.seat_height_m + SEATED_PELVIS_ABOVE_SEAT_M
            and -SEAT_HALF_M < fx < SEAT_HALF_M + SEATED_X_MARGIN_M and abs(fy) < SEAT_HALF_M)


def _chair_behind(s) -> bool:
    """A chair whose seat's front edge lies just behind the heels, facing the character's way."""
    ch = K.chair_prop(s)
    if ch is None or not (SEAT_HEIGHT_RANGE_M[0] < ch.seat_height_m < SEAT_HEIGHT_RANGE_M[1]):
        return False
    a = math.radians(ch.yaw_deg)
    front_x, front_y = ch.x + SEAT_HALF_M * math.cos(a), ch.y + SEAT_HALF_M * math.sin(a)
    d, l = _heading_rel(s, front_x, front_y)
    gap = s.info.foot_heel_x - d  # how far the front edge is behind the heels
    facing = math.cos(s.heading - a) > math.cos(math.radians(CHAIR_FACING_TOL_DEG))
    return facing and CHAIR_GAP_M[0] < gap < CHAIR_GAP_M[1] and abs(l) < CHAIR_LATERAL_M


def _on_backrest(s, pts) -> bool:
    """Every contact point lies on the chair's backrest (leaning back on it while seated)."""
    ch = K.chair_prop(s)
    if ch is None or not pts:
        return False
    for p in pts:
        fx, fy = _seat_frame(ch, p[0], p[1])
        if not (fx < BACKREST_FRONT_X_M and abs(fy) < SEAT_HALF_M + BACKREST_TOL_M and p[2] > ch.seat_height_m):
            return False
    return True


def _bad_contact(s) -> bool:
    """The head or the torso touches something (the torso leaning on the backrest excepted)."""
    idx = s.character.body_index
    if s.body_contact[idx["head"]]:
        return True
    return bool(s.body_contact[idx["torso"]]) and not _on_backrest(s, s.contact_points.get("torso", ()))


def _capture_d(s) -> float:
    """Forward position of the capture point relative to the ankle midpoint (m)."""
    d, _, vd, _ = _com_rel(s)
    return d + vd / K.omega(s)


def _not_falling_forward(s) -> bool:
    """While the feet alone carry the body: the capture point is not beyond the toes (foot geometry)."""
    if not K.feet_carry(s):
        return True
    return _capture_d(s) < s.info.foot_toe_x + CAPTURE_TOLERANCE_M


def _not_falling_back(s) -> bool:
    """While the feet alone carry the body and the pelvis is well above the seat: the capture point is not
    behind the heels (lower down, dropping back means sitting down again, from where rise goes on)."""
    if not K.feet_carry(s) or K.low_over_seat(s):
        return True
    return _capture_d(s) > s.info.foot_heel_x - CAPTURE_TOLERANCE_M


def _not_falling_sideways(s) -> bool:
    """While the feet alone carry the body: the capture point stays within the feet's outer edges (the
    ankles plus ``FOOT_HALF_WIDTH_M``) by ``CAPTURE_TOLERANCE_M``."""
    if not K.feet_carry(s):
        return True
    _, l, _, vl = _com_rel(s)
    return abs(l + vl / K.omega(s)) < 0.5 * _stance_width(s) + FOOT_HALF_WIDTH_M + CAPTURE_TOLERANCE_M


def _stance_width(s) -> float:
    al, ar = s.ankle_pos["l"], s.ankle_pos["r"]
    return math.hypot(al[0] - ar[0], al[1] - ar[1])


def _feet_margin(s) -> float:
    """Signed distance (m) of the COM's projection inside the feet's area: along the heading between the
    heels and the toes, sideways between the ankles (from the ankle positions and the foot geometry, so
    heels not yet pressed down onto the floor, which leave only the toes' contacts in the support polygon,
    do not move it); -inf unless both feet touch the ground."""
    if not s.feet_on_ground:
        return -math.inf
    d, l, _, _ = _com_rel(s)
    return min(d - s.info.foot_heel_x, s.info.foot_toe_x - d, 0.5 * _stance_width(s) - abs(l))


def _capture_margin_feet(s) -> float:
    """The same for the capture point (COM + velocity / omega0)."""
    if not s.feet_on_ground:
        return -math.inf
    d, l, vd, vl = _com_rel(s)
    omega = K.omega(s)
    d, l = d + vd / omega, l + vl / omega
    return min(d - s.info.foot_heel_x, s.info.foot_toe_x - d, 0.5 * _stance_width(s) - abs(l))


_chair_conds = K.chair_conditions(_over_seat, _chair_behind, _bad_contact, _not_falling_forward, _not_falling_back)
seated, on_chair, chair_behind, no_head_torso_contact, not_falling_forward, not_falling_back = _chair_conds[:6]
com_over_feet = Condition(f"com_over_feet(margin>{LEAN_DONE_MARGIN_M:g}m)", "C_b",
                          lambda s, g: _feet_margin(s) > LEAN_DONE_MARGIN_M)
not_falling_sideways = Condition("capture_point_not_beside_feet", "C_b", lambda s, g: _not_falling_sideways(s))
common_perf = _chair_conds.common_perf & not_falling_forward & not_falling_sideways


# --- the controllers ---------------------------------------------------------------------------------------
class _Chair3DController(K._ChairBase):
    """Shared machinery (_chair_common) in the heading frame, plus frontal-plane balance and a time budget
    that a holding posture may lift."""

    builtin = False
    characters = CHARACTERS
    # while this physical condition holds the time budget no longer applies (a sustaining controller
    # holding its posture); None: the budget always applies
    budget_lifted_by: Condition | None = None
    stiff_gains = STIFF_GAINS
    seated_gains = SEATED_GAINS
    start_pose, start_pitch_deg = SEATED_DEG, SEATED_START_PITCH_DEG  # seated upright, as sit leaves the body

    def _budget_ok(self, s, t: float) -> bool:
        return t <= self.time_budget_s or (self.budget_lifted_by is not None and self.budget_lifted_by.holds(s))

    def expected_performance(self, s, t: float) -> bool:
        return self._budget_ok(s, t) and self.perf.holds(s, None)

    def why_failed(self, s, t: float) -> str:
        if not self._budget_ok(s, t):
            return f"time budget {self.time_budget_s:g}s exceeded"
        failed = self.perf.failed(s, None)
        return "expected performance failed: " + (", ".join(failed) if failed else "unspecified")

    def __init__(self, info):
        super().__init__(info)
        self.i_abd = [self.idx["hip_abduction_l"], self.idx["hip_abduction_r"]]
        self.i_inv = [self.idx["ankle_inversion_l"], self.idx["ankle_inversion_r"]]

    def _com_sagittal(self, s) -> tuple[float, float]:
        d, _, vd, _ = _com_rel(s)
        return d, vd

    def _feet_margin(self, s) -> float:
        return _feet_margin(s)

    def _feet_balance(self, s, ref: float) -> None:
        self._ankle_cop(s, ref)
        self._frontal(s)

    def _frontal(self, s) -> None:
        """balance's frontal-plane strategy: hip ab/adduction shifts the pelvis over the feet, the
        inversion joints place a clamped lateral COP under each foot."""
        _, l, _, vl = _com_rel(s)
        w = max(-MAX_HIP_OFFSET_RAD, min(MAX_HIP_OFFSET_RAD, LATERAL_KY * l + LATERAL_KV * vl))
        for sign, i in ((1.0, self.i_abd[0]), (-1.0, self.i_abd[1])):
            self.target[i] = self._clip(i, self.target[i] + sign * w)
        cop_y = l + LATERAL_COP_KY * l + LATERAL_COP_KV * vl
        cop_y = max(-LATERAL_COP_MAX_M, min(LATERAL_COP_MAX_M, cop_y))
        tau = 0.5 * self.weight_n * cop_y
        kp, kv = self.stiff
        for sign, i in ((1.0, self.i_inv[0]), (-1.0, self.i_inv[1])):
            self.target[i] = self._clip(i, torque_target(s.q[i], s.qd[i], sign * tau, kp[i], kv[i]))


class Sit3D(_Chair3DController, K._SitBase):
    """``sit`` [StandToSit] on skeleton3d: sit down on a chair behind the character.

    Description
        ``descend``: the targets blend from the current posture to ``SIT_CROUCH_DEG`` (hips, knees and
        ankles flex, the trunk leans forward, arms reach forward) at ``SIT_DESCEND_RATE_PER_S``; the ankles
        keep the COM at a reference that moves from ahead of the ankles (standing) to over them
        (crouched), the hip strategy adds lean if it falls behind, the frontal-plane strategy keeps the COM
        between the feet, and lowering pauses while the COM is more than ``SIT_GATE_M`` behind the
        reference, or while the sideways capture point is more than ``SIT_LATERAL_GATE_M`` off the feet's
        middle. On contact of the pelvis or a thigh with the seat it ``settle``s: the targets blend to the
        seated pose (``SEATED_DEG``: trunk up, hands on the thighs, the balls of the feet on the floor) with
        softer legs and arms. It keeps holding the seated posture (sustaining) until a command.

    Pre-conditions
        ``R(q_t)``: commanded ("sit"). ``C_b``/``C_e``/``R(q)``: balanced standing (both feet on the ground
        and nothing else touching, COM inside the support, |COM vel| < 0.3 m/s, trunk within 20 deg).
        ``C_e``: a chair behind, facing the same way: its seat's front edge ``CHAIR_GAP_M`` behind the
        heels, its centre within ``CHAIR_LATERAL_M`` sideways, seat top within ``SEAT_HEIGHT_RANGE_M``.

    Post-conditions
        Seated (pelvis or a thigh touching, the hip joint over the seat and less than
        ``SEATED_PELVIS_ABOVE_SEAT_M`` above it), both feet on the floor, |COM vel| < ``SEATED_COM_SPEED``,
        mean joint speed below ``SEATED_JOINT_SPEED``, trunk within ``SEATED_TILT_DEG`` of vertical.

    Expected performance (failure test)
        Fails when, with the feet alone carrying the body, the capture point runs more than
        ``CAPTURE_TOLERANCE_M`` ahead of the toes or beside the feet (dropping back is the goal), when
        the head or torso touches anything (but the chair's backrest), the trunk tilts beyond
        ``FAIL_TILT_DEG``, the pelvis drops below the seat (missed the chair), or after ``SIT_BUDGET_S``
        without being seated (once seated, sit holds the posture for as long as it is left in control).

    Parameters
        ``SIT_CROUCH_DEG``, ``SEATED_DEG``, ``SIT_DESCEND_RATE_PER_S``, ``SIT_SETTLE_RATE_PER_S``,
        ``SIT_GATE_M``, ``SIT_LATERAL_GATE_M``, ``STIFF_GAINS``, ``SEATED_GAINS``, ``COP_*``, ``TRUNK_*``,
        ``LATERAL_*``.

    Source
        Paper section 6.1.3 (sitting, Fig. 7) and 6.3.
    """

    builtin = True
    time_budget_s = SIT_BUDGET_S
    eval_horizon_s = SIT_BUDGET_S

    pre = C.commanded("sit") & standing_balanced & chair_behind
    budget_lifted_by = seated  # the budget bounds the way down only; seated, it holds until a command
    post = (seated & C.feet_on_ground() & C.com_speed_below(SEATED_COM_SPEED) & joints_slow
            & C.trunk_tilt_below(SEATED_TILT_DEG))
    perf = common_perf
    crouch_pose, seated_pose = SIT_CROUCH_DEG, SEATED_DEG
    descend_rate, settle_rate, gate_m = SIT_DESCEND_RATE_PER_S, SIT_SETTLE_RATE_PER_S, SIT_GATE_M

    def _may_lower(self, s, ref: float) -> bool:
        """As in 2D, and only while the sideways capture point is near the feet's middle."""
        d, l, _, vl = _com_rel(s)
        steady = abs(l + vl / K.omega(s)) < SIT_LATERAL_GATE_M  # sideways capture point near the middle
        return d - ref > -SIT_GATE_M and steady  # ahead of the reference is fine: lowering moves it back


class LeanForward3D(_Chair3DController, K._LeanForwardBase):
    """``lean-forward`` on skeleton3d: seated, lean the trunk forward until the COM is over the feet.

    Description
        The targets blend from the seated posture toward ``RISE_LEAN_DEG`` (hips flex, arms forward, knees
        tucked so the feet come down under the knees). The progress is closed-loop on the COM's margin
        inside the feet's area (heels to toes, between the ankles): it advances while the margin is below
        ``LEAN_HOLD_MARGIN_M``, stops there and backs off beyond ``LEAN_BACK_OFF_MARGIN_M``, so it holds
        the lean (sustaining) until ``rise`` takes over.

    Pre-conditions
        ``R(q_t)``: commanded ("lean-forward"). ``C_e``: seated. ``C_b``: |COM vel| < ``SLOW_COM_SPEED``.

    Post-conditions
        Seated, both feet on the ground, the COM ``LEAN_DONE_MARGIN_M`` inside the feet's area, |COM vel| <
        ``SLOW_COM_SPEED`` (``rise``'s pre-condition without a command).

    Expected performance (failure test)
        Fails when the pelvis leaves the chair (no longer over the seat and just above it), when the
        capture point runs ahead of the toes or beside the feet while the feet alone carry the body, when
        the head or torso touches anything (but the backrest), the trunk tilts beyond ``FAIL_TILT_DEG``,
        or after ``LEAN_BUDGET_S`` without reaching the lean (once there it holds it).

    Parameters
        ``RISE_LEAN_DEG``, ``RISE_LEAN_RATE_PER_S``, ``LEAN_HOLD_MARGIN_M``, ``LEAN_BACK_OFF_MARGIN_M``,
        ``STIFF_GAINS``.

    Source
        Paper section 6.3 (the 2D sequence's lean-forward).
    """

    builtin = True
    time_budget_s = LEAN_BUDGET_S
    eval_horizon_s = LEAN_BUDGET_S

    pre = C.commanded("lean-forward") & seated & slow
    post = seated & C.feet_on_ground() & com_over_feet & slow
    budget_lifted_by = post  # the budget bounds the way into the lean only; leaned over the feet it holds
    perf = common_perf & on_chair
    lean_pose, lean_rate = RISE_LEAN_DEG, RISE_LEAN_RATE_PER_S
    hold_margin, back_off_margin = LEAN_HOLD_MARGIN_M, LEAN_BACK_OFF_MARGIN_M


class Rise3D(_Chair3DController, K._RiseBase):
    """``rise`` [BendToStand] on skeleton3d: from sitting on a chair, lean forward and rise to standing.

    Description
        ``lean``: seated, the targets blend toward ``RISE_LEAN_DEG`` (hips and waist flex, arms forward,
        knees tucked so the feet come down flat under the knees) at ``RISE_LEAN_RATE_PER_S``; the phase
        ends when both feet are on the ground and the COM's projection lies ``LEAN_DONE_MARGIN_M`` inside
        their support polygon (a sensed state; the lean blend only stops it at full lean as a limit).
        ``extend``: hips and knees extend through ``RISE_MID_DEG`` and ``RISE_HIGH_DEG`` to ``stand``
        (``RISE_RATE_PER_S`` per segment), progressing only while both feet are down and the COM and the
        capture point are ``RISE_GATE_M`` inside the feet; the ankles drive the COM toward each keyframe's
        reference over the feet, the hip strategy adds trunk lean when it falls behind, and the frontal-plane
        strategy keeps the COM between the feet. Standing, the ankles balance it until ``balance``'s
        pre-conditions hold; it then hands over (a transition controller).

    Pre-conditions
        ``C_e``: seated (pelvis or a thigh on the seat, hip joint over it). ``C_b``: |COM vel| <
        ``SLOW_COM_SPEED``. And either ``R(q_t)``: commanded ("rise"), or ``C_e``/``C_b``: both feet on
        the ground with the COM ``LEAN_DONE_MARGIN_M`` inside them (``lean-forward``'s post-condition; its
        weight 12 then beats ``lean-forward``'s 10 without a command).

    Post-conditions
        ``balance``'s pre-conditions (Appendix A): |COM acc| < 0.1 m/s^2, |COM vel| < 0.3 m/s, COM inside the
        support, mean |q - q_stand| of hips, knees, waist < 0.1 rad, trunk within 20 deg of vertical, both
        feet on the ground and nothing else touching.

    Expected performance (failure test)
        Fails when, with the feet alone carrying the body, the capture point runs more than
        ``CAPTURE_TOLERANCE_M`` ahead of the toes or beside the feet, or behind the heels while the hips
        are more than ``RESIT_HEIGHT_M`` above the seat (lower down, dropping back onto the seat is
        harmless and rise goes on), when the head or torso touches anything (but the chair's backrest),
        the trunk tilts beyond ``FAIL_TILT_DEG``, the pelvis drops below the seat, or after
        ``RISE_BUDGET_S``.

    Parameters
        ``RISE_LEAN_DEG``, ``RISE_PATH`` (keyframes and COM references), ``RISE_LEAN_RATE_PER_S``,
        ``RISE_RATE_PER_S``, ``LEAN_DONE_MARGIN_M``, ``RISE_GATE_M``, ``STIFF_GAINS``, ``COP_*``,
        ``TRUNK_*``, ``LATERAL_*``.

    Source
        Paper section 6.1.3 (Fig. 7), 6.3 (lean-forward and rise) and Appendix A.
    """

    builtin = True
    time_budget_s = RISE_BUDGET_S
    eval_horizon_s = RISE_BUDGET_S

    pre = seated & slow & (C.commanded("rise") | (C.feet_on_ground() & com_over_feet))
    post = balance_pre
    perf = common_perf & not_falling_back

    rise_path = RISE_PATH

    def __init__(self, info):
        super().__init__(info)
        self.q_lean = info.pose_vector(RISE_LEAN_DEG)
        self.phase, self.lam = "lean", 0.0
        self.q0 = self.q_stand.copy()
        self.start = (self.q_stand.copy(), STAND_REF_AHEAD_M)

    def _feet_ok(self, s) -> bool:
        """Extension may go on: the COM and the capture point are over the feet with a margin."""
        if not s.feet_on_ground:
            return False
        return _feet_margin(s) > RISE_GATE_M and _capture_margin_feet(s) > RISE_GATE_M

    def on_activate(self, s) -> None:
        self.phase, self.lam = "lean", 0.0
        self.q0 = np.array(s.q)

    def step(self, s) -> Command:
        dt = CONTROL_DT_S
        if self.phase == "lean":
            if _feet_margin(s) > LEAN_DONE_MARGIN_M:
                self.phase, self.lam = "extend", 0.0
                self.start = (np.array(s.q), _com_rel(s)[0])
            else:
                self.lam = min(1.0, self.lam + RISE_LEAN_RATE_PER_S * dt)
                self._blend(self.q0, self.q_lean, self.lam)
                return Command("pd", self.target, *self.stiff)
        n = len(self.path)
        if self._feet_ok(s):  # extend only while the COM is safely over the feet
            self.lam = min(float(n), self.lam + RISE_RATE_PER_S * dt)
        return self._follow_path(s)
