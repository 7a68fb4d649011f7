"""Writes a controller's ``Command`` to the character's actuators (and nothing else).

Each hinge has one MuJoCo actuator of the affine "general" type: force = g * ctrl + b1 * q + b2 * qd,
clamped to the strength table by ``forcerange``. PD mode sets g = kp, b1 = -kp, b2 = -kv and ctrl = the
target angle (the servo runs at the physics rate inside MuJoCo); torque mode sets g = 1, b1 = b2 = 0 and
ctrl = the torque. Gains are the controller's; they are written only when they change: read-only gain
arrays (as ``gain_vectors`` returns) are compared by identity, writable ones are rewritten every tick. The audit checks
that the strength limits (``actuator_forcerange``) and everything physical stay untouched.
"""

from __future__ import annotations

import numpy as np

from stuntman.control.controller import Command


class ActuatorBank:
    def __init__(self, model, data, character):
        self.m, self.d = model, data
        self.sl = character.act_slice
        self.nu = character.nu
        self._ctrl = data.ctrl[self.sl]  # a view of this character's controls (MjData's buffer does not move)
        # torque-velocity damping in the joints (characters.torque_velocity; zeros unless enabled): the servos'
        # derivative gains give it up (kv - c), torque mode cancels it (+c qd) inside the force clamp
        tvd = getattr(character.info, "tv_damping", None)
        self._c = np.zeros(self.nu) if tvd is None else np.asarray(tvd, float)
        self._kp = np.full(self.nu, np.nan)
        self._kv = np.full(self.nu, np.nan)
        self._mode = None
        self._kp_src = self._kv_src = None

    def _set_gains(self, kp: np.ndarray, kv: np.ndarray) -> None:
        if self._mode == "pd" and kp is self._kp_src and kv is self._kv_src and not kp.flags.writeable \
                and not kv.flags.writeable:
            return  # the same read-only gain arrays as last tick: nothing to write
        m, sl = self.m, self.sl
        m.actuator_gainprm[sl, 0] = kp
        m.actuator_biasprm[sl, 0] = 0.0
        m.actuator_biasprm[sl, 1] = -kp
        m.actuator_biasprm[sl, 2] = -(kv - self._c)
        self._kp[:] = kp
        self._kv[:] = kv
        self._kp_src, self._kv_src = kp, kv
        self._mode = "pd"

    def _set_torque_mode(self) -> None:
        if self._mode == "torque":
            return
        m, sl = self.m, self.sl
        m.actuator_gainprm[sl, 0] = 1.0
        m.actuator_biasprm[sl, :2] = 0.0
        m.actuator_biasprm[sl, 2] = self._c
        self._mode = "torque"
        self._kp_src = self._kv_src = None

    def apply(self, cmd: Command) -> None:
        if cmd.mode == "pd":
            self._set_gains(cmd.kp, cmd.kv)
            self._ctrl[:] = cmd.target
        elif cmd.mode == "torque":
            self._set_torque_mode()
            self._ctrl[:] = cmd.torque
        else:
            raise ValueError(f"unknown command mode {cmd.mode!r}; valid: pd, torque")
