"""Balance under pushes (``stuntman/Balance2D-v0``, ``stuntman/Balance3D-v0``).

Description
    Keep standing on both feet, still and upright in the ``stand`` posture, while the pelvis is pushed.
    The skill of the hand-written ``balance`` controller (paper 6.1.1), with the same nominal start.

Starting state
    ``balance``'s nominal start (standing in the ``stand`` pose) after the paper's perturbation process
    (``stuntman.learn.episode``): a push on the pelvis of U[0, ``bounds.force_max_n``] N for
    ``bounds.duration_s`` s (forward/back on the planar character, any horizontal direction in 3D) while the
    servos hold the pose plus random target offsets of up to ``bounds.target_offset_rad``. Default bounds:
    the sampling bounds of pre-condition learning (150 N, 0.3 s, 0.08 rad).

Pushes during the episode
    ``PushProcess``: Poisson, ``rate_hz`` (default 0.25 Hz), U[0, 150] N, 0.2 s; all declared perturbations.

Observation
    The body-relative learned features (``stuntman.controllers.learned.observation``, spec
    ``stuntman-relative-features`` version 1: ``stuntman.sim.features`` spec 2 in units of leg length and
    pendulum frequency; 53 values for ``terminator2d``), float32, unbounded.

Bodies and floors
    ``vary`` (``gymnasium.make(id, vary=True)`` or a ``BodyFloorDistribution``): each episode's body and
    floor friction drawn at reset from ``evaluate --vary``'s distribution (``SkillEnv``); default: the
    default body and floor.

Action
    ``Box(-1, 1, (nu,))``: PD target offsets of up to ``action_scale_rad`` = 0.5 rad around the ``stand``
    pose, servo gains of ``balance`` (``PDOffsetAction``), torques clamped to the strength table.

Reward (per 20 ms tick)
    ``ALIVE`` - ``W_POSTURE`` * mean |q - q_stand| over hips, knees and waist (rad)
    - ``W_COM_SPEED`` * |COM velocity| (m/s) - ``W_COM_OFFSET`` * |horizontal COM offset from a point
    balance's ``ref_ahead_m`` ahead of the ankles| (m) - ``W_ACTION`` * mean(a^2). Each term stays in [0, 1] (clipped),
    so a tick's reward lies in [``ALIVE`` - sum of weights, ``ALIVE``].

Termination
    Fallen: a body other than the feet touches the ground, or the trunk tilts more than ``FALL_TILT_DEG``;
    or the simulation went unstable (``info["unstable"]``). ``info["success"]`` is ``balance``'s
    post-condition (still, COM over the support, posture) at that tick; success does not end an episode
    (balance is a sustaining skill).

Truncation
    After ``episode_s`` (default 6 s) of control.
"""

from __future__ import annotations

import math

import numpy as np

from stuntman.control import conditions as C
from stuntman.controllers.standing.balance import Balance, BalanceParams
from stuntman.envs.base import PushProcess, SkillEnv

_BALANCE = BalanceParams()  # balance's defaults: the reward's reference point and posture joints

ALIVE = 1.0
W_POSTURE = 1.0
W_COM_SPEED = 0.5
W_COM_OFFSET = 2.0
W_ACTION = 0.05
FALL_TILT_DEG = 45.0
DEFAULT_PUSHES = PushProcess(rate_hz=0.25, force_max_n=150.0)

FALLEN = ~(C.only_feet_touch() & C.trunk_tilt_below(FALL_TILT_DEG))


class BalanceEnv(SkillEnv):
    __doc__ = __doc__
    reference = "balance"

    def __init__(self, bounds=None, pushes: PushProcess | None = None, episode_s: float | None = None, vary=None):
        super().__init__(bounds, pushes if pushes is not None else DEFAULT_PUSHES, episode_s, vary)

    def _reward(self, s, action: np.ndarray) -> float:
        c, sn = math.cos(s.heading), math.sin(s.heading)
        ex, ey = float(s.com[0] - s.ankle_mid[0]), float(s.com[1] - s.ankle_mid[1])
        dx, dy = c * ex + sn * ey - _BALANCE.ref_ahead_m, -sn * ex + c * ey
        offset = math.hypot(dx, 0.0 if s.planar else dy)
        posture = s.posture_deviation("stand", _BALANCE.posture_joints)
        return (ALIVE - W_POSTURE * min(1.0, posture) - W_COM_SPEED * min(1.0, s.com_speed)
                - W_COM_OFFSET * min(0.5, offset) - W_ACTION * min(1.0, float(action @ action) / len(action)))

    def _fallen(self, s) -> bool:
        return FALLEN.holds(s)

    def _succeeded(self, s) -> bool:
        return Balance.post.holds(s)


class Balance2DEnv(BalanceEnv):
    __doc__ = __doc__
    kind = "terminator2d"


class Balance3DEnv(BalanceEnv):
    __doc__ = __doc__
    kind = "skeleton3d"
