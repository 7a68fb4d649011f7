"""Teacher data for imitation: the hand-written ``balance`` acting (or labelling) in ``stuntman/Balance2D-v0``.

Needs only the core install (no torch): ``train.py`` (PPO, stable-baselines3) and ``clone.py`` (behaviour
cloning with scikit-learn) both collect their data here.
"""

from __future__ import annotations

import numpy as np

import stuntman.envs  # noqa: F401 - registers the environments

ENV_ID = "stuntman/Balance2D-v0"


def imitation_data(steps: int, seed: int, student=None, vary: bool = True
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(observations, teacher actions, rewards, episode ends) of ``steps`` ticks in the environment; the
    teacher is the hand-written ``balance`` (its servo targets expressed in the environment's action spec:
    offsets / scale, clipped to [-1, 1]). ``student(obs) -> action``, if given, acts instead of the teacher
    (DAgger: the teacher labels the states the student visits). ``vary``: each episode on a body and floor
    drawn from ``evaluate --vary``'s distribution (the environment's ``vary`` option), the teacher made for
    that body. Episode ``k`` is reset with seed ``seed * 100003 + k``."""
    import gymnasium

    from stuntman.controllers import registry as creg

    env = gymnasium.make(ENV_ID, vary=vary).unwrapped
    obs, acts, rews, ends = [], [], [], []
    ep = 0
    while len(obs) < steps:
        o, _ = env.reset(seed=seed * 100_003 + ep)
        ep += 1
        ctrl = creg.make("balance", env.info)  # this episode's body
        q0, scale = env._act.q0, env._act.scale
        ctrl.on_activate(env._start.s)
        done = False
        while not done and len(obs) < steps:
            a = np.clip((ctrl.step(env._start.s).target - q0) / scale, -1.0, 1.0).astype(np.float32)
            obs.append(o)
            acts.append(a)
            o, r, term, trunc, _ = env.step(a if student is None else student(o))
            done = term or trunc
            rews.append(r)
            ends.append(done or len(obs) == steps)
    return np.array(obs), np.array(acts), np.array(rews), np.array(ends)
