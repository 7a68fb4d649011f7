"""CMA-ES over the kip's flight tuck, foot placement and squat (``stuntman.controllers.kip3d``).

Reuses ``kip_cma``'s CMA-ES loop with a search space over the in-flight tuck (``TUCK_*``, ``FLIGHT_*``), the
squat table and its balance gains. Score per episode: success (standing hand-over), time on the feet after the
touchdown, the touchdown's body pitch (near upright) and COM over the feet, the phase reached. One process,
bounded by ``--gens`` x ``--pop`` x ``--seeds`` episodes and ``--budget-s``.
The last ``N_SCENARIO_SEEDS`` of the ``--seeds`` start as the ``kip`` scenario does (``default`` relaxing the
body first). The committed tables came from runs of ``--pop 12 --seeds 11 --sigma 0.08 --budget-s 360``
(about 5 minutes each), chained from the previous best; paste ``params`` from ``--out`` into the controller.
Usage: ``cd benchmarks && python kip_flight_cma.py --gens 300 --pop 12 --seeds 11 --out /tmp/kip_flight.json``
"""
from __future__ import annotations

import math

import numpy as np

import kip_cma
import stuntman.controllers.kip3d as K
from stuntman.learn.episode import PerturbationBounds, PerturbedStart, run_until_labelled

SPACE = [
    (None, "TUCK_PHI_DEG", -30, 60), ("TUCK_DEG", "hip_flexion", 40, 125), ("TUCK_DEG", "knee_flexion", 80, 140),
    ("TUCK_DEG", "ankle_dorsiflexion", -20, 20), ("TUCK_DEG", "waist_flexion", -10, 80),
    ("TUCK_DEG", "shoulder_flexion", -60, 180), (None, "FLIGHT_FOOT_K", 0, 12), (None, "FLIGHT_DX_REF_M", -0.1, 0.4),
    ("SQUAT_DEG", "hip_flexion", 40, 125), ("SQUAT_DEG", "knee_flexion", 60, 140),
    ("SQUAT_DEG", "ankle_dorsiflexion", -10, 20), ("SQUAT_DEG", "waist_flexion", -10, 80),
    ("SQUAT_DEG", "shoulder_flexion", 0, 180),
    (None, "HIP_KX", -4, 6), (None, "TRUNK_K_HIP", 0, 2), (None, "SQUAT_PHI_REF_DEG", 60, 180),
    (None, "LAND_KP_PER_NM", 1.0, 6.0), (None, "COP_KX", 0.5, 3.0), (None, "REF_AHEAD_M", 0.0, 0.1),
    (None, "LAND_KV_PER_NM", 0.05, 0.4), (None, "HIP_KV", -1.5, 1.5), (None, "WAIST_KX", -4.0, 4.0),
    (None, "WAIST_KV", -1.5, 1.5), (None, "FLIGHT_ROT_K", 0.0, 2.0), (None, "FLIGHT_PHI_TD_DEG", 80, 140),
    (None, "RISE_HIP_KX", -2.0, 4.0), (None, "RISE_RATE", 0.15, 0.6),
]
SCENARIO_SEED0 = 100  # episode seeds from here start as the kip scenario does
N_SCENARIO_SEEDS = 3  # scored per candidate in addition to --seeds nominal ones
PHASE_SCORE = {"ready": 0, "prep": 0, "kick": 1, "land": 2, "squat": 3, "rise": 4, "settle": 5}


class ScenarioStart:
    """The ``kip`` scenario's start: lying supine, ``default`` holding (soft servos) until the command."""

    def __init__(self, seed):
        from stuntman.control.actuation import ActuatorBank
        from stuntman.controllers import registry as creg
        from stuntman.scenarios.kip import COMMAND_JITTER_S, KIP_AT_S, kip
        from stuntman.sim.audit import Audit
        from stuntman.sim.loop import Stepper
        from stuntman.sim.perturb import Perturbations
        from stuntman.sim.sensors import SensorSuite
        from stuntman.sim.world import World

        sc = kip()
        rng = np.random.default_rng(seed)
        self.world = w = World(sc.characters, sc.props)
        w.reset(rng)
        self.suite, self.ch = SensorSuite(w), w.characters[0]
        self.bank = ActuatorBank(w.model, w.data, self.ch)
        self.audit = Audit(w)
        self.stepper = Stepper(w, Perturbations(w), self.audit, [self.bank])  # the one control tick
        d = creg.make("default", self.ch.info)
        s = self.suite.update()[0]
        d.on_activate(s)
        t_cmd = KIP_AT_S + rng.uniform(0.0, COMMAND_JITTER_S)
        while s.t < t_cmd:
            self._tick(d)
            s = self.suite.update()[0]
        self.s = s
        self.spec = type("Spec", (), {"goal": K.Goal("kip")})

    def _tick(self, ctrl):
        if not self.stepper.tick([ctrl.step], self.suite.sensors):
            raise FloatingPointError(self.audit.unstable_reason)


def episode(seed, trace=False):
    """Seeds below ``SCENARIO_SEED0``: the nominal perturbed start; from it on: the scenario's start."""
    if seed >= SCENARIO_SEED0:
        ps = ScenarioStart(seed)
    else:
        ps = PerturbedStart("kip", "skeleton3d", np.random.default_rng(seed), PerturbationBounds())
    s = ps.s
    ctrl = K.Kip(ps.ch.info)
    ctrl.goal = ps.spec.goal
    pre = ctrl.preconditions(s, ctrl.goal) > 0
    ctrl.on_activate(s)
    stats = {"best": 0}

    def on_tick(c, s):
        stats["best"] = max(stats["best"], PHASE_SCORE[c.phase])

    try:
        label, reason = run_until_labelled(ctrl, s, ps._tick, lambda: ps.suite.update()[0], ctrl.eval_horizon_s,
                                           on_tick)
        ok = label > 0
        reason = "success" if ok else f"{reason} [{ctrl.phase}]"
    except FloatingPointError as e:
        ok, reason = False, f"unstable {e}"
    best = stats["best"]
    score = 20.0 * ok + 1.0 * best + 3.0 * min(ctrl.max_pelvis, 0.9)
    if ctrl.landed:
        score += 2.0 * ctrl.landed_clean + 6.0 * min(1.0, ctrl.t_on_feet / 2.5)
        score += 2.0 * math.exp(-abs(ctrl.land_phi - 90.0) / 20.0) + 2.0 * math.exp(-abs(ctrl.land_dx - 0.05) / 0.08)
    return score, ok, reason, pre


def full_params(x):
    """The decoded parameters at full precision (``kip_cma.decode`` rounds scalars to 0.1)."""
    out = {}
    for (tab, key, lo, hi), u in zip(SPACE, x):
        v = lo + (hi - lo) * float(np.clip(u, 0, 1))
        out[f"{tab}.{key}" if tab else key] = round(v, 1) if tab else round(v, 3)
    return out


kip_cma.SPACE = SPACE
kip_cma.decode = full_params
kip_cma.PHASE_SCORE = PHASE_SCORE
def mixed_episode(seed, trace=False):
    """``kip_cma.main`` scores seeds 0..n-1: the last N_SCENARIO_SEEDS of them start as the scenario."""
    return episode(seed + SCENARIO_SEED0 if seed >= ARGS_SEEDS - N_SCENARIO_SEEDS else seed, trace)


import sys as _sys  # noqa: E402

ARGS_SEEDS = int(_sys.argv[_sys.argv.index("--seeds") + 1]) if "--seeds" in _sys.argv else 2
kip_cma.episode = mixed_episode

if __name__ == "__main__":
    kip_cma.main()
