# stuntman_crouch/crouch.py
"""``crouch``: lower into a squat on command and hold it, balancing with the ankle strategy."""

from __future__ import annotations

from stuntman.control import conditions as C
from stuntman.controllers.standing.balance import Balance, BalanceParams
from stuntman.sim.constants import CONTROL_DT_S  # the control tick: the supervisor calls step() at 50 Hz

# joint angles (deg) of the crouch; joints not listed are 0
CROUCH_POSE = {"ankle_dorsiflexion": 20.0, "knee_flexion": 55.0, "hip_flexion": 45.0, "waist_flexion": 15.0,
               "shoulder_flexion": 30.0, "shoulder_abduction": 11.0, "elbow_flexion": 30.0}
POSTURE_TOL_RAD = 0.15
LOWERING_S = 1.5  # the stance reference moves from the upright stance to the crouch over this time
POSTURE_JOINTS = BalanceParams().posture_joints  # balance's posture joints: hips, knees, waist


def _crouch_posture(s) -> float:
    """Mean deviation (rad) of the posture joints from the crouch."""
    idx = s.joint_indices(POSTURE_JOINTS)
    target = s.info.pose_vector(CROUCH_POSE)
    return float(abs(s.q[idx] - target[idx]).mean())


class Crouch(Balance):
    """``crouch``: lower into a squat on command and hold it with the ankle strategy.

    Description
        Balance's COP-clamped ankle strategy around a stance reference that moves smoothly from the upright
        stance to ``CROUCH_POSE`` over ``LOWERING_S``.
    Pre-conditions
        ``R(q_t)``: the command ``crouch``; balanced standing (``C_b`` COM speed < 0.3 m/s and inside the
        support; ``C_e`` both feet down, nothing else touching).
    Post-conditions
        Hips, knees and waist within 0.15 rad of the crouch pose; COM speed < 0.05 m/s and inside the support.
    Expected performance (failure test)
        Balance's: the capture point or the COM leaves the support, another body touches, trunk tilts > 30 deg.
    Parameters
        ``CROUCH_POSE``, ``POSTURE_TOL_RAD``, ``LOWERING_S``; balance's gain and COP tables.
    Source
        An example for docs/writing-a-controller.md (not in the paper).
    """

    name = "crouch"
    weight = 12
    pre = C.commanded("crouch") & C.com_speed_below(0.3) & C.com_in_support() & C.feet_on_ground() & C.only_feet_touch()
    post = (C.Condition("posture(crouch)<0.15rad", "R(q)", lambda s, g: _crouch_posture(s) < POSTURE_TOL_RAD)
            & C.com_speed_below(0.05) & C.com_in_support())

    def __init__(self, info):
        super().__init__(info)
        self.q_upright = info.pose_vector("stand")
        self.q_crouch = info.pose_vector(CROUCH_POSE)
        self._alpha = 0.0

    def on_activate(self, s) -> None:
        self._alpha = 0.0

    def step(self, s):
        # a smooth reference from the upright stance to the crouch (minimum-jerk in alpha)
        self._alpha = min(1.0, self._alpha + CONTROL_DT_S / LOWERING_S)
        a = self._alpha
        blend = a * a * a * (10 - 15 * a + 6 * a * a)
        self.q_stand = self.q_upright + blend * (self.q_crouch - self.q_upright)
        return super().step(s)
