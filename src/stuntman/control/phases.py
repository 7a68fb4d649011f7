"""Phase bookkeeping for the controllers' finite state machines.

A state-triggered state machine (the paper's controllers: each phase ends on a *sensed* event, elapsed time
is only a safeguard) needs the same things in every controller: the current phase, when it began, the time
spent in it and per-phase time safeguards. ``PhaseMachine`` is a mixin that holds them as plain attributes
(read directly in ``step``: no per-tick indirection); the exits themselves stay in the controller (they are
its skill), written as ``if <sensed condition>: self._go("next", s)``.

    class Kneel(PhaseMachine, Controller):
        phase_limits_s = {"hands": 2.0, "push": 3.0}
        def on_activate(self, s): self._go("hands", s)
        def step(self, s):
            if self.phase_overran(s): ...                  # the safeguard of the current phase
            if both_hands_down(s): self._go("push", s)     # a state-triggered exit
"""

from __future__ import annotations

import math
from collections.abc import Mapping


class PhaseMachine:
    """Mixin: ``phase`` (the current phase, None before the first), ``t_phase`` (s, when it began),
    ``phase_limits_s`` ({phase: the longest it may last, s}; a phase not listed has no limit)."""

    phase: str | None = None
    t_phase: float | None = 0.0
    phase_limits_s: Mapping[str, float] = {}

    def _go(self, phase: str, s) -> None:
        """Enter ``phase`` now (``s.t``; re-entering the current phase restarts its time)."""
        self.phase, self.t_phase = phase, s.t

    def phase_time(self, s) -> float:
        """Seconds spent in the current phase at ``s.t``."""
        return s.t - self.t_phase

    def phase_limit(self, phase: str | None = None) -> float:
        """The safeguard (s) of ``phase`` (default: the current one); ``inf`` where none is set."""
        return self.phase_limits_s.get(self.phase if phase is None else phase, math.inf)

    def phase_overran(self, s) -> bool:
        """The current phase has lasted longer than its safeguard."""
        return self.phase_time(s) > self.phase_limit()
