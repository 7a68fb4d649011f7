"""Getting up from lying face down (``stuntman/ProneToStanding3D-v0``).

Description
    From lying prone, get up onto both feet and stand still, upright, feet at hip width: the skill of the
    hand-written ``prone-to-standing`` controller of the 3D skeleton, with the same nominal start and the
    same post-condition.

Starting state
    ``prone-to-standing``'s nominal start (lying face down, extended) after the paper's perturbation
    process (``bounds``; default the controller's sampling bounds or 150 N, 0.3 s, 0.08 rad).

Observation
    The learned-feature vector (``stuntman.sim.features``, spec 1; 117 values), float32, unbounded.

Action
    ``Box(-1, 1, (nu,))``: PD target offsets of up to ``action_scale_rad`` = 1.5 rad around the ``stand``
    pose (clipped to the joint ranges), servo gains of ``balance``, torques clamped to the strength table.

Reward (per 20 ms tick)
    ``W_HEAD`` * (head height / standing head height) + ``W_UPRIGHT`` * cos(trunk tilt)
    - ``W_ACTION`` * mean(a^2), and ``SUCCESS_BONUS`` once on success.

Termination
    Success: ``prone-to-standing``'s post-condition holds (``info["success"]``); or the simulation went
    unstable (``info["unstable"]``). There is no failure termination: a body on the floor can always try
    again.

Truncation
    After ``episode_s`` (default 20 s, the controller's evaluation horizon) of control.
"""

from __future__ import annotations

import math

import numpy as np

from stuntman.controllers.getup.prone_to_standing import ProneToStanding
from stuntman.envs.base import SkillEnv

W_HEAD = 1.0
W_UPRIGHT = 0.5
W_ACTION = 0.05
SUCCESS_BONUS = 100.0


class ProneToStanding3DEnv(SkillEnv):
    __doc__ = __doc__
    reference = "prone-to-standing"
    kind = "skeleton3d"
    action_scale_rad = 1.5
    episode_s = ProneToStanding.eval_horizon_s
    terminal_success = True

    def __init__(self, bounds=None, episode_s: float | None = None):
        super().__init__(bounds, None, episode_s)
        head0 = self.info.standing_pelvis_height_m  # scale: the standing pelvis height (about half the body)
        self._head_scale = 1.0 / (1.9 * head0)

    def _reward(self, s, action: np.ndarray) -> float:
        r = (W_HEAD * min(1.0, s.head_height * self._head_scale) + W_UPRIGHT * math.cos(s.trunk_tilt)
             - W_ACTION * min(1.0, float(action @ action) / len(action)))
        return r + (SUCCESS_BONUS if self._succeeded(s) else 0.0)

    def _fallen(self, s) -> bool:
        return False

    def _succeeded(self, s) -> bool:
        return ProneToStanding.post.holds(s)
