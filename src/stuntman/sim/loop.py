"""The control tick (Fig. 2 of the paper), one implementation for every layer that advances a world:
scenarios (``scenarios.runner.Session``), evaluation, sampling and tuning (``learn.episode``) and the
Gymnasium environments (``envs.base.SkillEnv``, through ``learn.episode.PerturbedStart``).

    world --(SensorSuite.update, by the caller)--> sensors --(command source: Supervisor.tick, or one
          controller's step)--> Command --(ActuatorBank.apply)--> actuators
          --(Audit.before_step; mj_step in chunks, Audit.diverged after each; Audit.after_step)--> world

``Stepper.act`` applies the declared perturbations at the current time and each character's command;
``Stepper.advance`` integrates one control tick of physics under the audit. What differs between the
layers is a parameter: the command sources (a supervisor per character, or a controller under test plus
bystanders), the chunking of the tick's steps (a scenario records a trajectory sample between chunks:
``between``), and when the sensors are read (the caller passes them). The sensors are not updated here:
a scenario reads them at the start of its tick, an episode after its tick (to test the post-conditions
before the next one); each reads them once per tick.

Physics is only ever advanced through here; nothing here writes the state or the model.
"""

from __future__ import annotations

import time
from typing import Callable, Sequence

import mujoco

from stuntman.sim.constants import PHYSICS_STEPS_PER_TICK


class Stepper:
    """Advances one world tick by tick. ``banks``: one ``ActuatorBank`` per character that is driven, in
    the order of the command sources given to ``act``; ``chunks_per_tick`` x ``steps_per_chunk`` physics
    steps make one tick. ``step_time`` is the wall time spent inside ``mj_step`` so far (s); with ``loads``
    (the loads audit of a scenario) the physics is stepped by ``loads.step``, which measures it
    (``loads.mj_step_s``: timed once, not again around the call)."""

    __slots__ = ("m", "d", "perturb", "audit", "banks", "chunks_per_tick", "steps_per_chunk", "_step_time", "loads")

    def __init__(self, world, perturb, audit, banks: Sequence, chunks_per_tick: int = 1,
                 steps_per_chunk: int = PHYSICS_STEPS_PER_TICK, loads=None):
        self.m, self.d = world.model, world.data
        self.loads = loads  # a sim.loads.Loads steps the physics itself (single steps around impacts)
        self.perturb, self.audit = perturb, audit
        self.banks = list(banks)
        self.chunks_per_tick, self.steps_per_chunk = int(chunks_per_tick), int(steps_per_chunk)
        self._step_time = 0.0  # without loads

    @property
    def step_time(self) -> float:
        """Wall time spent inside ``mj_step`` so far (s)."""
        return self.loads.mj_step_s if self.loads is not None else self._step_time

    def act(self, sources: Sequence[Callable], sensors: Sequence, t: float | None = None) -> None:
        """Apply the declared perturbations active now (``t``: the simulation time, if the caller has it),
        then ``bank.apply(source(s))`` for each character (``sources[i]`` maps that character's sensors to a
        ``Command``)."""
        self.perturb.apply(float(self.d.time) if t is None else t)
        for bank, source, s in zip(self.banks, sources, sensors):
            bank.apply(source(s))

    def advance(self, between: Callable[[], None] | None = None) -> bool:
        """One control tick of physics under the audit; ``between()``, if given, is called after each chunk
        but the last (a scenario's trajectory samples). Stops early when the audit sees divergence after a
        chunk (before the engine integrates a state it cannot). False if the run went unstable."""
        audit, n = self.audit, self.steps_per_chunk
        audit.before_step(self.perturb.expected)
        diverged = audit.diverged
        last = self.chunks_per_tick - 1
        if self.loads is not None:
            physics = self.loads.step  # mj_step(m, d, n), or n single steps while a load is being refined (timed there)
            for k in range(self.chunks_per_tick):
                physics(n)
                if diverged():
                    break
                if k < last and between is not None:
                    between()
        else:
            m, d, clock = self.m, self.d, time.perf_counter
            for k in range(self.chunks_per_tick):
                t0 = clock()
                mujoco.mj_step(m, d, n)
                self._step_time += clock() - t0
                if diverged():
                    break
                if k < last and between is not None:
                    between()
        return audit.after_step(warnings_checked=True)  # diverged() has checked the state the steps left

    def tick(self, sources: Sequence[Callable], sensors: Sequence) -> bool:
        """``act`` then ``advance``: one whole control tick with no samples between chunks."""
        self.act(sources, sensors)
        return self.advance()
