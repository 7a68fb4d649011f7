"""The physical-honesty audit of a run.

Checked on every control tick, reported in ``summary.json``:

* ``peak_torque_ratio``: max over the run of |actuator force| / the strength limit in that direction,
  per character (<= 1 means every torque stayed within the strength table);
* ``external_force_outside_perturbations``: largest |xfrc_applied - declared perturbation force| and
  |qfrc_applied| seen (must be 0);
* ``state_writes``: number of ticks at which a character's qpos/qvel differed from what the last
  ``mj_step`` left (must be 0; the scenario's initial state is set before the audit starts);
* ``model_changes``: physical model parameters (gravity, time step, masses, inertias, friction, strength
  limits, joint limits, armature, damping, gear, equality constraints, mocap) that differ from the start;
* ``equality_constraints`` and ``mocap_bodies`` in the model (must be 0: nothing holds the body);
* ``warnings``: MuJoCo warning counters; ``unstable``: NaN/Inf state or a bad-acceleration warning;
* ``clean``: all of the above are zero / false.
"""

from __future__ import annotations

import mujoco
import numpy as np

_PHYSICAL = ("opt.gravity", "opt.timestep", "opt.wind", "opt.density", "opt.viscosity", "body_mass",
             "body_inertia", "body_ipos", "geom_friction", "geom_solref", "geom_solimp", "geom_size",
             "actuator_forcerange", "actuator_gear", "actuator_forcelimited", "jnt_range", "dof_armature",
             "dof_damping", "dof_frictionloss", "eq_active0", "body_mocapid")


_INSTABILITY_WARNINGS = (mujoco.mjtWarning.mjWARN_BADQACC, mujoco.mjtWarning.mjWARN_BADQPOS,
                         mujoco.mjtWarning.mjWARN_BADQVEL, mujoco.mjtWarning.mjWARN_BADCTRL)


def _get(m, path):
    obj = m
    for part in path.split("."):
        obj = getattr(obj, part)
    return np.array(obj, dtype=float, copy=True)


class Audit:
    def __init__(self, world):
        self.world = world
        m, d = world.model, world.data
        self.m, self.d = m, d
        self._invariants = {k: _get(m, k) for k in _PHYSICAL}
        chars = world.characters
        self._qadr = np.concatenate([c.qadr for c in chars])
        self._dadr = np.concatenate([c.dadr for c in chars])
        self._q_after = d.qpos[self._qadr].copy()
        self._v_after = d.qvel[self._dadr].copy()
        self.state_writes = 0
        self.max_external = 0.0
        self.peak_ratio = {c.name: 0.0 for c in chars}
        self._limits = [(c.name, c.act_slice, c.torque_limit_lo, c.torque_limit_hi) for c in chars]
        self.unstable = False
        self.unstable_reason = ""

    def before_step(self, expected_xfrc: np.ndarray) -> None:
        d = self.d
        if not (np.array_equal(d.qpos[self._qadr], self._q_after)
                and np.array_equal(d.qvel[self._dadr], self._v_after)):
            self.state_writes += 1
        ext = float(np.max(np.abs(d.xfrc_applied - expected_xfrc), initial=0.0))
        ext = max(ext, float(np.max(np.abs(d.qfrc_applied), initial=0.0)))
        if ext > self.max_external:
            self.max_external = ext

    def after_step(self) -> bool:
        """Record the post-step state; return False if the simulation went unstable."""
        d = self.d
        self._q_after = d.qpos[self._qadr]
        self._v_after = d.qvel[self._dadr]
        f = d.actuator_force
        for name, sl, lo, hi in self._limits:
            fc = f[sl]
            r = float(np.max(np.where(fc >= 0, fc / hi, -fc / lo)))
            if r > self.peak_ratio[name]:
                self.peak_ratio[name] = r
        if not (np.all(np.isfinite(self._q_after)) and np.all(np.isfinite(self._v_after))):
            self.unstable, self.unstable_reason = True, "NaN or Inf in the state"
        else:
            for w in _INSTABILITY_WARNINGS:
                if d.warning[w].number > 0:
                    self.unstable, self.unstable_reason = True, f"MuJoCo warning {w.name}"
                    break
        return not self.unstable

    def warnings(self) -> dict[str, int]:
        out = {}
        for name, w in mujoco.mjtWarning.__members__.items():
            if name == "mjNWARNING":
                continue
            n = int(self.d.warning[int(w)].number)
            if n:
                out[name] = n
        return out

    def model_changes(self) -> list[str]:
        return [k for k, v in self._invariants.items() if not np.array_equal(_get(self.m, k), v)]

    def report(self) -> dict:
        changes = self.model_changes()
        warnings = self.warnings()
        n_eq = int(np.sum(self.m.eq_active0)) if self.m.neq else 0
        n_mocap = int(self.m.nmocap)
        clean = (self.max_external == 0.0 and self.state_writes == 0 and not changes and not warnings
                 and not self.unstable and n_eq == 0 and n_mocap == 0
                 and all(r <= 1.0 + 1e-9 for r in self.peak_ratio.values()))
        return {
            "clean": bool(clean),
            "peak_torque_ratio": {k: round(v, 4) for k, v in self.peak_ratio.items()},
            "external_force_outside_perturbations": self.max_external,
            "state_writes": self.state_writes,
            "model_changes": changes,
            "equality_constraints": n_eq,
            "mocap_bodies": n_mocap,
            "warnings": warnings,
            "unstable": self.unstable,
            "unstable_reason": self.unstable_reason,
        }
