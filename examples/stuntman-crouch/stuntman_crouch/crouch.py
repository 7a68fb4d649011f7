# stuntman_crouch/crouch.py
"""``crouch``: lower into a squat on command and hold it, balancing with the ankle strategy."""

from __future__ import annotations

import dataclasses

from stuntman.control import conditions as C
from stuntman.control.params import FrozenMap
from stuntman.controllers.standing.balance import Balance, BalanceParams
from stuntman.sim.constants import CONTROL_DT_S  # the control tick: the supervisor calls step() at 50 Hz


@dataclasses.dataclass(frozen=True)
class CrouchParams(BalanceParams):
    """Tunables of ``crouch``: balance's gains and centre-of-pressure law, plus the crouch itself.
    Defaults: the values it was written and measured with (``stuntman tune crouch`` searches from them)."""

    # joint angles (deg) of the crouch; joints not listed are 0
    crouch_pose_deg: FrozenMap = FrozenMap({
        "ankle_dorsiflexion": 20.0, "knee_flexion": 55.0, "hip_flexion": 45.0, "waist_flexion": 15.0,
        "shoulder_flexion": 30.0, "shoulder_abduction": 11.0, "elbow_flexion": 30.0})
    crouch_tol_rad: float = 0.15  # post-condition: mean |q - crouch| over balance's posture joints
    lowering_s: float = 1.5  # the stance reference moves from the upright stance to the crouch over this time


def _crouch_posture(s, p: CrouchParams) -> float:
    """Mean deviation (rad) of the posture joints (hips, knees, waist) from the crouch."""
    idx = s.joint_indices(p.posture_joints)
    target = s.info.pose_vector(p.crouch_pose_deg)
    return float(abs(s.q[idx] - target[idx]).mean())


def conditions(p: CrouchParams) -> tuple[C.Condition, C.Condition]:
    """(pre, post) of ``crouch`` for params ``p``."""
    pre = (C.commanded("crouch") & C.com_speed_below(p.pre_com_speed_max_m_s) & C.com_in_support()
           & C.feet_on_ground() & C.only_feet_touch())
    crouched = C.Condition(f"posture(crouch)<{p.crouch_tol_rad:g}rad", "R(q)",
                           lambda s, g: _crouch_posture(s, p) < p.crouch_tol_rad)
    return pre, crouched & C.com_speed_below(p.post_com_speed_max_m_s) & C.com_in_support()


class Crouch(Balance):
    """``crouch``: lower into a squat on command and hold it with the ankle strategy.

    Description
        Balance's COP-clamped ankle strategy around a stance reference that moves smoothly from the upright
        stance to ``crouch_pose_deg`` over ``lowering_s``.
    Pre-conditions
        ``R(q_t)``: the command ``crouch``; balanced standing (``C_b`` COM speed < 0.3 m/s and inside the
        support; ``C_e`` both feet down, nothing else touching).
    Post-conditions
        Hips, knees and waist within 0.15 rad of the crouch pose; COM speed < 0.05 m/s and inside the support.
    Expected performance (failure test)
        Balance's: the capture point or the COM leaves the support, another body touches, trunk tilts > 30 deg.
    Parameters
        ``CrouchParams``: ``crouch_pose_deg``, ``crouch_tol_rad``, ``lowering_s``; balance's gain and COP tables.
    Source
        An example for docs/writing-a-controller.md (not in the paper).
    """

    name = "crouch"
    weight = 12
    params_cls = CrouchParams
    pre, post = conditions(CrouchParams())  # the defaults'; an instance rebuilds them from its own params

    def __init__(self, info, params=None):
        super().__init__(info, params)
        p = self.params
        if p != CrouchParams():
            self.adopt_conditions(Crouch, conditions(p))
        self.q_upright = info.pose_vector("stand")
        self.q_crouch = info.pose_vector(p.crouch_pose_deg)
        self._alpha = 0.0

    def on_activate(self, s) -> None:
        self._alpha = 0.0

    def step(self, s):
        # a smooth reference from the upright stance to the crouch (minimum-jerk in alpha)
        self._alpha = min(1.0, self._alpha + CONTROL_DT_S / self.params.lowering_s)
        a = self._alpha
        blend = a * a * a * (10 - 15 * a + 6 * a * a)
        self.q_stand = self.q_upright + blend * (self.q_crouch - self.q_upright)
        return super().step(s)
