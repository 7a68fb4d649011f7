"""The physical-honesty audit of a run.

Checked on every control tick, reported in ``summary.json``:

* ``peak_torque_ratio``: max over the run of |actuator force| / the strength limit in that direction,
  per character (<= 1 means every torque stayed within the strength table);
* ``external_force_outside_perturbations``: largest |xfrc_applied - declared perturbation force| and
  |qfrc_applied| seen (must be 0);
* ``state_writes``: number of ticks at which qpos/qvel differed from what the last ``mj_step`` left
  (must be 0; the scenario's initial state is set before the audit starts);
* ``model_changes``: physical model parameters (gravity, time step, masses, inertias, friction, strength
  limits, joint limits, armature, damping, gear, equality constraints, mocap) that differ from the start;
* ``equality_constraints`` and ``mocap_bodies`` in the model (must be 0: nothing holds the body);
* ``warnings``: MuJoCo warning counters; ``unstable``: NaN/Inf state or a bad-acceleration warning;
* ``max_total_perturbation_force_n``: the largest total declared push force (N) that acted on the
  character at any instant (from ``sim.perturb.Perturbations.peak_force_n``);
* ``clean``: all of the above are zero / false.

Divergence: ``diverged()`` is called after every physics chunk (``mj_step`` of a few steps). It stops a
run before the engine is asked to integrate a state it cannot (which can crash the process: MuJoCo's
inertia-singular path segfaults a few steps after its "unstable" warnings): the run is unstable when
MuJoCo has counted an instability warning (bad qpos/qvel/qacc/ctrl, inertia singular) or when
the norm of qvel exceeds ``MAX_QVEL`` (also true for NaN). The check is two C calls on small arrays (about 1 % of
a chunk's ``mj_step``).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

_PHYSICAL = ("opt.gravity", "opt.timestep", "opt.wind", "opt.density", "opt.viscosity", "body_mass",
             "body_inertia", "body_ipos", "geom_friction", "geom_solref", "geom_solimp", "geom_size",
             "actuator_forcerange", "actuator_gear", "actuator_forcelimited", "jnt_range", "dof_armature",
             "dof_damping", "dof_frictionloss", "eq_active0", "body_mocapid")


_INSTABILITY_WARNINGS = (mujoco.mjtWarning.mjWARN_BADQACC, mujoco.mjtWarning.mjWARN_BADQPOS,
                         mujoco.mjtWarning.mjWARN_BADQVEL, mujoco.mjtWarning.mjWARN_BADCTRL,
                         mujoco.mjtWarning.mjWARN_INERTIA)
_INSTABILITY_IDX = np.array([int(w) for w in _INSTABILITY_WARNINGS])
# no joint of a human body, nor a thrown ball, moves this fast (m/s or rad/s): beyond it the state is a
# numerical explosion (10 kN on the pelvis for seconds reaches a few hundred m/s, then MuJoCo diverges)
MAX_QVEL = 1000.0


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
        self._q_bytes = d.qpos.tobytes()  # the state as the last mj_step left it
        self._v_bytes = d.qvel.tobytes()
        self.state_writes = 0
        self.declared_writes = 0  # thrown-ball launches (declared perturbations)
        self.max_external = 0.0
        # 1 / limit per actuator and direction, for the peak |torque| / limit ratio
        self._slices = {c.name: c.act_slice for c in chars}
        self._inv_hi = np.zeros(m.nu)
        self._neg_inv_lo = np.zeros(m.nu)
        for c in chars:
            self._inv_hi[c.act_slice] = 1.0 / c.torque_limit_hi
            self._neg_inv_lo[c.act_slice] = -1.0 / c.torque_limit_lo
        # the largest and the smallest actuator force seen (N m; start 0): the peak ratio is formed from them
        # when read (multiplying by a fixed limit is monotonic, so max(f * 1/hi, f * -1/lo) over the run
        # equals max(max f * 1/hi, min f * -1/lo) exactly), two ufuncs per tick instead of four
        self._f_max = np.zeros(m.nu)
        self._f_min = np.zeros(m.nu)
        self._qfrc_zero = bytes(d.qfrc_applied.nbytes)
        self.unstable = False
        self.unstable_reason = ""
        self._qvel = d.qvel  # live views, read after every chunk by diverged()
        self._qpos, self._xfrc, self._qfrc, self._afrc = d.qpos, d.xfrc_applied, d.qfrc_applied, d.actuator_force
        self._wnum = d.warning.number
        self._w_zero = bytes(self._wnum.nbytes)
        self._qvel_bound2 = MAX_QVEL * MAX_QVEL

    def accept_declared_write(self, qadr: np.ndarray, dadr: np.ndarray) -> None:
        """A declared perturbation (a thrown ball) has just written these state entries: accept them, but
        count a state write if anything else changed since the last step."""
        d = self.d
        q_prev = np.frombuffer(self._q_bytes)
        v_prev = np.frombuffer(self._v_bytes)
        q_mask = np.ones(len(q_prev), bool)
        q_mask[qadr] = False
        v_mask = np.ones(len(v_prev), bool)
        v_mask[dadr] = False
        if not (np.array_equal(d.qpos[q_mask], q_prev[q_mask]) and np.array_equal(d.qvel[v_mask], v_prev[v_mask])):
            self.state_writes += 1
        self._q_bytes = d.qpos.tobytes()
        self._v_bytes = d.qvel.tobytes()
        self.declared_writes += 1

    def before_step(self, expected_xfrc: np.ndarray) -> None:
        """Check that nothing wrote the state or applied an undeclared force since the last step."""
        # (the live views made once: each MjData attribute access makes a new array)
        if self._qpos.tobytes() != self._q_bytes or self._qvel.tobytes() != self._v_bytes:
            self.state_writes += 1
        # byte comparisons first (a C memcmp each): equal bytes mean equal arrays, so only a difference
        # (or a -0.0) goes on to the exact test
        xfrc, qfrc = self._xfrc, self._qfrc
        if (xfrc.tobytes() != expected_xfrc.tobytes() or qfrc.tobytes() != self._qfrc_zero) and (
                not np.array_equal(xfrc, expected_xfrc) or qfrc.any()):
            ext = max(float(np.abs(xfrc - expected_xfrc).max()), float(np.abs(qfrc).max()))
            self.max_external = max(self.max_external, ext)

    def after_step(self, warnings_checked: bool = False) -> bool:
        """Record the post-step state; return False if the simulation went unstable. ``warnings_checked``:
        ``diverged()`` has just been called on this very state (it checks the same warning counters)."""
        self._q_bytes = self._qpos.tobytes()
        self._v_bytes = self._qvel.tobytes()
        f = self._afrc
        np.maximum(self._f_max, f, out=self._f_max)
        np.minimum(self._f_min, f, out=self._f_min)
        # MuJoCo checks qpos/qvel/qacc for NaN, Inf and huge values on every step and counts warnings
        if not warnings_checked and self._wnum.tobytes() != self._w_zero:
            self._check_warnings()
        return not self.unstable

    def _check_warnings(self) -> None:
        counts = self._wnum
        if counts[_INSTABILITY_IDX].any():
            w = next(w for w in _INSTABILITY_WARNINGS if counts[int(w)] > 0)
            self.unstable, self.unstable_reason = True, f"MuJoCo warning {w.name}"

    def diverged(self) -> bool:
        """True (and ``unstable`` set, with its reason) if the state after the last physics chunk is
        not to be integrated further: an instability warning, or |qvel| beyond ``MAX_QVEL`` or not finite."""
        if self._wnum.tobytes() != self._w_zero:
            self._check_warnings()
            if self.unstable:
                return True
        v2 = self._qvel.dot(self._qvel)
        if v2 < self._qvel_bound2:
            return False
        if not self.unstable:
            i = int(np.argmax(np.where(np.isfinite(self._qvel), np.abs(self._qvel), np.inf)))
            self.unstable = True
            self.unstable_reason = (f"divergence: |qvel| = {math.sqrt(v2):.3g} beyond {MAX_QVEL:g} (largest at dof "
                                    f"{i}: {float(self._qvel[i]):.3g})" if math.isfinite(v2)
                                    else f"divergence: qvel at dof {i} is not finite")
        return True

    @property
    def peak_ratio(self) -> dict[str, float]:
        """Per character: the largest |actuator force| / strength limit in its direction seen so far."""
        ratio = np.fmax(self._f_max * self._inv_hi, self._f_min * self._neg_inv_lo)
        peak = np.maximum(np.zeros(len(ratio)), ratio)
        return {n: float(peak[sl].max()) if sl.stop > sl.start else 0.0 for n, sl in self._slices.items()}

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

    def report(self, peak_perturbation_force_n: dict[str, float] | None = None) -> dict:
        """The audit as a JSON-able dict; ``peak_perturbation_force_n`` (per character, from
        ``Perturbations.peak_force_n``) becomes ``max_total_perturbation_force_n``."""
        changes = self.model_changes()
        warnings = self.warnings()
        n_eq = int(np.sum(self.m.eq_active0)) if self.m.neq else 0
        n_mocap = int(self.m.nmocap)
        peak = self.peak_ratio
        clean = (self.max_external == 0.0 and self.state_writes == 0 and not changes and not warnings
                 and not self.unstable and n_eq == 0 and n_mocap == 0
                 and all(r <= 1.0 + 1e-9 for r in peak.values()))
        return {
            "clean": bool(clean),
            "peak_torque_ratio": {k: round(v, 4) for k, v in peak.items()},
            "external_force_outside_perturbations": self.max_external,
            "state_writes": self.state_writes,
            "declared_prop_launches": self.declared_writes,
            "model_changes": changes,
            "equality_constraints": n_eq,
            "mocap_bodies": n_mocap,
            "warnings": warnings,
            "unstable": self.unstable,
            "unstable_reason": self.unstable_reason,
            "max_total_perturbation_force_n": {k: round(float(v), 3)
                                               for k, v in (peak_perturbation_force_n or {}).items()},
        }
