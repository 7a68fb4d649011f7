"""Random search for a starting point of the female lunge correction (issue 14 probe; nothing is written).

usage: python tools/probes/k2s_female_random_search.py RNG_SEED CANDIDATES
Each candidate sets the fields of ``R`` (absolute values, uniform in the ranges) on the lunge's params and runs 6
perturbed nominal starts on female bodies drawn by ``BodyFloorDistribution(sexes=("female",))`` from
SeedSequence(7); prints every candidate that succeeds at least once. With the male law every female start fails,
so CMA-ES (``stuntman tune``) had no gradient; seed 3, 150 candidates, gave one 2/6 candidate, from which
``female_adjust`` in params/kneel-to-stand-lunge.json was searched (spec ``kneel-to-stand-female``).
"""

from __future__ import annotations

import sys, json, numpy as np
from stuntman.controllers.getup import kneeling as K
from stuntman.control import params as P
from stuntman.learn.episode import PerturbationBounds, run_stream_episode
from stuntman.learn.variation import BodyFloorDistribution
base = K.KneelToStandLunge.default_params()
R = {"kneel_pitch_deg": (-40, -5), "com_behind_knee_m": (0.04, 0.16), "lean_pitch_deg": (-10, 35),
     "lean_hip_ahead_m": (0.1, 0.7), "hip_speed_m_s": (0.2, 0.9), "drive_com_behind_m": (0.1, 0.45),
     "drive_hip_ahead_m": (-0.1, 0.2), "drive_speed_m_s": (0.4, 1.2), "foot_ahead_m": (0.2, 0.7),
     "plant_ahead_m": (0.0, 0.3), "press_m": (-0.08, 0.03), "swing_thigh_deg": (80, 120), "settle_s": (0.05, 0.6),
     "drive_hip_z_frac": (0.7, 0.98), "arms_back_deg.shoulder_flexion": (-60, 20)}
orig = K.KneelToStandLunge.__init__
cur = [base]
def init(self, info, params=None):
    orig(self, info, cur[0])
K.KneelToStandLunge.__init__ = init
dist = BodyFloorDistribution(sexes=("female",))
rng = np.random.default_rng(int(sys.argv[1]))
streams = np.random.SeedSequence(7).spawn(6)
best = []
for c in range(int(sys.argv[2])):
    p = base
    x = {k: float(rng.uniform(*v)) for k, v in R.items()}
    for k, v in x.items():
        p = P.set_path(p, k, v)
    cur[0] = p
    ok = sum(run_stream_episode("kneel-to-stand-lunge", "terminator2d", ss, PerturbationBounds(), None, None, dist).label > 0
             for ss in streams)
    if ok:
        print(ok, json.dumps({k: round(v, 3) for k, v in x.items()}), flush=True)
print("done")
