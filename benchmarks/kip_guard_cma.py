"""CMA-ES over the kip's crouch guard and squat balance (``stuntman.controllers.kip3d``, ``GUARD_*``).

Reuses ``kip_cma``'s CMA-ES loop and ``kip_flight_cma``'s shaped episode score, with a search space over the
crouch guard and the squat's balance feedback only (the kick and flight tables stay as committed). Training
starts are disjoint from the ones ``stuntman evaluate`` and the ``kip`` scenario use for measuring: nominal
perturbed starts from ``default_rng(NOMINAL_SEED0 + i)`` and scenario-like starts (``default`` relaxing first)
from ``kip_flight_cma.SCENARIO_SEED0 + SCENARIO_OFFSET + i``; the first ``N_SCENARIO`` of ``--seeds`` are the
scenario-like ones. One process, bounded by ``--gens`` x ``--pop`` x ``--seeds`` episodes and ``--budget-s``.
Usage: ``cd benchmarks && python kip_guard_cma.py --gens 40 --pop 8 --seeds 18 --sigma 0.1 --budget-s 420
--out /tmp/kip_guard.json``; paste ``params`` from ``--out`` into the controller.
"""
from __future__ import annotations

import kip_cma
import kip_flight_cma as KF

SPACE = [
    (None, "GUARD_START_M", 0.0, 0.12), (None, "GUARD_K_SHOULDER", 0.0, 10.0),
    (None, "TRUNK_MAX_RAD", 0.2, 1.0), (None, "TRUNK_K_WAIST", 0.0, 1.5), (None, "TRUNK_K_HIP", 0.0, 2.0),
    (None, "WAIST_KX", -4.0, 4.0), (None, "WAIST_KV", -1.5, 1.5), (None, "HIP_KV", -1.5, 1.5),
    (None, "COP_KX", 0.5, 3.0), (None, "REF_AHEAD_M", 0.0, 0.1), (None, "SQUAT_STILL_SPEED", 0.2, 1.0),
    ("SQUAT_DEG", "waist_flexion", -10, 80), ("SQUAT_DEG", "knee_flexion", 60, 140),
    ("SQUAT_DEG", "shoulder_flexion", 0, 180),
]
NOMINAL_SEED0 = 1000  # nominal training starts: default_rng(1000 + i)
SCENARIO_OFFSET = 50  # scenario-like training starts: KF.SCENARIO_SEED0 + 50 + i
N_SCENARIO = 6


def guard_episode(seed, trace=False):
    if seed < N_SCENARIO:
        return KF.episode(KF.SCENARIO_SEED0 + SCENARIO_OFFSET + seed, trace)
    return KF.episode(NOMINAL_SEED0 + seed, trace)


def decode(x):
    """The decoded parameters over this SPACE (full precision for scalars)."""
    out = {}
    for (tab, key, lo, hi), u in zip(SPACE, x):
        v = lo + (hi - lo) * min(1.0, max(0.0, float(u)))
        out[f"{tab}.{key}" if tab else key] = round(v, 1) if tab else round(v, 3)
    return out


kip_cma.SPACE = SPACE
kip_cma.decode = decode
kip_cma.episode = guard_episode

if __name__ == "__main__":
    kip_cma.main()
