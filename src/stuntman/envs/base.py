"""``SkillEnv``: a Gymnasium environment around one skill of one character, built from the project's parts.

Every episode is an episode of the paper's evaluation (``stuntman.learn.episode``): ``reset`` builds the
reference controller's nominal start and runs the perturbation process (``PerturbedStart``: a declared push
on the pelvis and random PD target offsets, then hand-over), and ``step`` advances one control tick of
``CONTROL_DT_S`` through the same tick as scenarios, evaluation and sampling (``PerturbedStart._tick``, the
one control tick of ``stuntman.sim.loop.Stepper``: declared perturbations, the ``ActuatorBank`` with the
strength limits, ``mj_step``, the ``Audit``). The agent's action
becomes a servo ``Command`` through ``PDOffsetAction`` (``stuntman.controllers.learned.policy_file``), so a learned policy
acts through exactly the path a hand-written controller does. Nothing writes to the state after reset.

Observations are what a policy file observes (``stuntman.controllers.learned.observation``: the learned-feature
vector of ``stuntman.sim.features`` - joint angles and rates, COM and its velocity relative to the ankles in
the heading frame, trunk axes, heights, support margin, contacts, body and floor - in body-relative units)
as float32; its names are ``env.unwrapped.observation_names``.

Bodies and floors: ``vary`` (a ``learn.variation.BodyFloorDistribution``, its dict form, or True for the
default distribution of ``evaluate --vary``) draws each episode's body and floor friction from the episode's
generator at reset, before the perturbation draws; ``env.unwrapped.info`` is then the drawn body's. Without
it every episode has the default body and floor.

Subclasses name the skill (``reference``: the hand-written controller whose nominal start, post-conditions
and failure test define the task) and implement ``_reward``, ``_fallen`` and ``_succeeded``.
"""

from __future__ import annotations

import dataclasses
import math

import gymnasium as gym
import numpy as np

from stuntman.controllers import registry as creg
from stuntman.controllers.learned.observation import RelativeObservation
from stuntman.controllers.learned.policy_file import PDOffsetAction, action_spec
from stuntman.learn.episode import PerturbationBounds, PerturbedStart
from stuntman.sim.constants import CONTROL_DT_S
from stuntman.sim.perturb import Push

PUSH_DURATION_S = 0.2  # pushes during an episode (the reset's push lasts bounds.duration_s)


@dataclasses.dataclass(frozen=True)
class PushProcess:
    """Pushes during an episode: a Poisson process of ``rate_hz`` (0: none), magnitude U[0, ``force_max_n``],
    direction forward/back (planar) or uniform, ``duration_s`` long, on the pelvis; each is a declared
    perturbation (``Perturbations.add_push``) that the audit accounts for."""

    rate_hz: float = 0.0
    force_max_n: float = 150.0
    duration_s: float = PUSH_DURATION_S
    earliest_s: float = 0.5  # no push in the first this-many seconds after hand-over


def _distribution(vary):
    """``vary`` as a ``BodyFloorDistribution`` (None: no variation; True: the default distribution; a dict:
    its ``as_dict`` form); ``ValueError`` with a one-line message on a bad one."""
    if vary is None or vary is False:
        return None
    from stuntman.learn.variation import BodyFloorDistribution

    if vary is True:
        return BodyFloorDistribution()
    if isinstance(vary, dict):
        return BodyFloorDistribution.from_dict(vary).validate()
    if isinstance(vary, BodyFloorDistribution):
        return vary.validate()
    raise ValueError(f"vary must be a BodyFloorDistribution, its dict form, True or None, not {type(vary).__name__}")


class _Cmd:
    """Adapter: the tick asks its command source for ``step(sensors)``."""

    __slots__ = ("cmd",)

    def __init__(self):
        self.cmd = None

    def step(self, s):
        return self.cmd


class SkillEnv(gym.Env):
    metadata = {"render_modes": []}
    reference = "balance"  # the hand-written controller for this skill
    kind = "terminator2d"
    variant: str | None = None  # a start variant of the reference controller
    action_scale_rad = 0.5
    episode_s = 6.0

    def __init__(self, bounds: PerturbationBounds | None = None, pushes: PushProcess | None = None,
                 episode_s: float | None = None, vary=None):
        super().__init__()
        cls = creg.get_class(self.reference, self.kind)
        from stuntman.learn.sampling import DEFAULT_SAMPLING_BOUNDS

        self.bounds = bounds or cls.sampling_bounds or DEFAULT_SAMPLING_BOUNDS
        self.pushes = pushes or PushProcess()
        self.episode_s = float(episode_s if episode_s is not None else self.episode_s)
        self.max_ticks = int(round(self.episode_s / CONTROL_DT_S))
        from stuntman.sim.world import CharacterConfig, World

        self.info = World([CharacterConfig(self.kind)]).characters[0].info
        self.vary = _distribution(vary)
        self._observe = RelativeObservation(self.info)
        self.observation_names = list(self._observe.names)  # the same for every body of the kind
        n = len(self.observation_names)
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, shape=(n,), dtype=np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(self.info.nu,), dtype=np.float32)
        self.action_spec = action_spec(self.info, self.action_scale_rad)
        self._act = PDOffsetAction(self.info, self.action_spec)
        self._src = _Cmd()
        self._start: PerturbedStart | None = None

    # --- the skill --------------------------------------------------------------------------------
    def _reward(self, s, action: np.ndarray) -> float:
        raise NotImplementedError

    def _fallen(self, s) -> bool:
        raise NotImplementedError

    def _succeeded(self, s) -> bool:
        raise NotImplementedError

    # --- Gymnasium API ----------------------------------------------------------------------------
    def _obs(self, s) -> np.ndarray:
        return self._observe(s).astype(np.float32)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        rng = self.np_random
        body = friction = None
        if self.vary is not None:
            bf = self.vary.sample(rng)
            body, friction = bf.character_kwargs(), bf.friction
        st = self._start = PerturbedStart(self.reference, self.kind, rng, self.bounds, self.variant, body=body,
                                          floor_friction=friction)
        if self.vary is not None:  # the drawn body's pose, ranges, gains and units
            self.info = st.ch.info
            self._act = PDOffsetAction(self.info, self.action_spec)
            self._observe = RelativeObservation(self.info)
        self._ticks = 0
        self.pushes_made = 0  # pushes during this episode (after the reset's perturbation process)
        self._next_push = self._draw_push_time(st.s.t)
        self._unstable = st.unstable
        s = st.s
        return self._obs(s), self._info(s)

    def _draw_push_time(self, now: float) -> float:
        p = self.pushes
        if p.rate_hz <= 0:
            return math.inf
        return now + p.earliest_s + float(self.np_random.exponential(1.0 / p.rate_hz))

    def _maybe_push(self, s) -> None:
        if s.t < self._next_push:
            return
        p, rng = self.pushes, self.np_random
        mag = float(rng.uniform(0.0, p.force_max_n))
        direction = float(rng.choice([0.0, 180.0])) if self.info.planar else float(rng.uniform(-180.0, 180.0))
        if mag > 0:
            self._start.perturb.add_push(Push("c0", s.t, mag, direction, p.duration_s), s.heading)
            self.pushes_made += 1
        self._next_push = s.t + p.duration_s + float(rng.exponential(1.0 / p.rate_hz))

    def step(self, action):
        st = self._start
        if st is None:
            raise RuntimeError("call reset() before step()")
        s = st.s
        if self._unstable:  # the start itself went unstable: nothing to control
            return self._obs(s), 0.0, True, False, self._info(s)
        self._maybe_push(s)
        self._src.cmd = self._act.command(action)
        try:
            st._tick(self._src)
        except FloatingPointError as e:
            self._unstable = str(e)
            return self._obs(s), 0.0, True, False, self._info(s)
        s = st.s = st.suite.update()[0]
        self._ticks += 1
        reward = float(self._reward(s, np.asarray(action, dtype=float)))
        fallen, success = self._fallen(s), self._succeeded(s)
        terminated = bool(fallen or (success and self.terminal_success))
        truncated = bool(not terminated and self._ticks >= self.max_ticks)
        return self._obs(s), reward, terminated, truncated, self._info(s, fallen, success)

    terminal_success = False  # True: success ends the episode (transition skills such as getting up)

    def _info(self, s, fallen: bool | None = None, success: bool | None = None) -> dict:
        """``t`` (s), ``success`` (the skill's post-condition holds), ``fallen``, ``unstable`` (reason or "")."""
        return {"t": float(s.t), "success": bool(self._succeeded(s) if success is None else success),
                "fallen": bool(self._fallen(s) if fallen is None else fallen), "unstable": self._unstable}

    def audit_report(self) -> dict:
        """The physical-honesty audit of the current episode (``stuntman.sim.audit``)."""
        if self._start is None:
            raise RuntimeError("call reset() first")
        return self._start.audit.report()
