"""Phase bookkeeping for the controllers' finite state machines.

A state-triggered state machine (the paper's controllers: each phase ends on a *sensed* event, elapsed time
is only a safeguard) needs the same three things in every controller: the current phase, when it began,
and per-phase time safeguards. ``PhaseClock`` holds them; the exits themselves stay in the controller (they
are its skill), written as ``if <sensed condition>: clock.go("next", s.t)``.

    clock = PhaseClock("hands", limits_s={"hands": 2.0, "push": 3.0})
    clock.reset("hands", s.t)                       # on_activate
    if clock.overran(s.t): return failure           # the safeguard of the current phase
    if both_hands_down(s): clock.go("push", s.t)    # a state-triggered exit
"""

from __future__ import annotations

import math
from collections.abc import Mapping


class PhaseClock:
    """The current ``phase``, the time ``t_start`` (s) it began, and ``limits_s`` ({phase: the longest it
    may last, s}; a phase not listed has no limit)."""

    __slots__ = ("phase", "t_start", "limits_s")

    def __init__(self, phase: str | None = None, t_s: float = 0.0, limits_s: Mapping[str, float] | None = None):
        self.phase = phase
        self.t_start = t_s
        self.limits_s = dict(limits_s or {})

    def go(self, phase: str, t_s: float) -> None:
        """Enter ``phase`` at time ``t_s`` (re-entering the current phase restarts its clock)."""
        self.phase = phase
        self.t_start = t_s

    reset = go  # (the name an on_activate reads better with)

    def elapsed(self, t_s: float) -> float:
        """Seconds spent in the current phase at time ``t_s``."""
        return t_s - self.t_start

    def limit(self, phase: str | None = None) -> float:
        """The safeguard (s) of ``phase`` (default: the current one); ``inf`` where none is set."""
        return self.limits_s.get(self.phase if phase is None else phase, math.inf)

    def overran(self, t_s: float) -> bool:
        """The current phase has lasted longer than its safeguard."""
        return self.elapsed(t_s) > self.limit()
