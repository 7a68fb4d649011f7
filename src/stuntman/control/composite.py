"""Composite controllers: a group of controllers presented as one (paper section 3.1).

The composite scores as its best child. While active it runs the same arbitration as the supervisor
among its children: a child that fails hands over to the best other child (the composite fails only
when no child can take over); a child that succeeds hands over to the best child, and if that is the
same child the composite itself has succeeded. Child transitions are logged as
``<composite>/<child>``.
"""

from __future__ import annotations

from stuntman.control.conditions import Condition
from stuntman.control.controller import Command, Controller, Goal
from stuntman.control.supervisor import pick, score_pool


class CompositeController(Controller):
    name = "composite"

    def __init__(self, info, name: str, children: list[Controller], weight: int | None = None):
        super().__init__(info)
        if not children:
            raise ValueError("a composite controller needs at least one child")
        self.name = name  # instance attribute shadows the ClassVar
        self.children = list(children)
        self.weight = weight if weight is not None else max(c.weight for c in children)
        self.pre = Condition(f"any child of {name} applies", "R(q)",
                             lambda s, g: any(c.preconditions(s, g) > 0 for c in self.children))
        self.active: Controller | None = None
        self._since = 0.0
        self._failed = False
        self._failure = ""
        self._succeeded = False
        self._child_done = False

    def preconditions(self, s, goal: Goal | None = None) -> int:
        scores = score_pool(self.children, s, goal)
        best = max(scores.values())
        return min(best, self.weight) if best > 0 else 0

    def _say(self, t, event, child, reason, scores=None):
        if self.log is not None:
            self.log(t, event, f"{self.name}/{child}", reason, scores)

    def _choose(self, s, exclude=frozenset(), reason=""):
        scores = score_pool(self.children, s, None, exclude)
        winner = pick(self.children, scores)
        return winner, scores

    def on_activate(self, s) -> None:
        self._failed = self._succeeded = False
        winner, scores = self._choose(s)
        self.active = winner or self.children[0]
        self._since = s.t
        self._child_done = False
        self.active.on_activate(s)
        self._say(s.t, "activate", self.active.name, "composite activated", scores)

    def on_deactivate(self, s) -> None:
        if self.active is not None:
            self.active.on_deactivate(s)

    def pre_tick(self, s, t: float) -> None:
        a = self.active
        elapsed = s.t - self._since
        a.pre_tick(s, elapsed)
        if not a.expected_performance(s, elapsed):
            why = a.why_failed(s, elapsed)
            self._say(s.t, "failure", a.name, why)
            winner, scores = self._choose(s, exclude={a.name})
            if winner is None:
                self._failed = True
                self._failure = f"{a.name}: {why}"
                return
            self._switch(s, winner, scores, f"after failure of {a.name}")
        elif not self._child_done and a.postconditions(s):
            self._child_done = True
            self._say(s.t, "success", a.name, "post-conditions hold")
            winner, scores = self._choose(s)
            if winner is None or winner is a:
                self._succeeded = True
            else:
                self._switch(s, winner, scores, f"after success of {a.name}")

    def _switch(self, s, winner, scores, reason):
        self.active.on_deactivate(s)
        self.active = winner
        self._since = s.t
        self._child_done = False
        winner.on_activate(s)
        self._say(s.t, "activate", winner.name, reason, scores)

    def postconditions(self, s) -> bool:
        return self._succeeded

    def explain_post(self, s) -> str:
        return f"{self.name}/{self.active.name} succeeded and no other child scores higher"

    def expected_performance(self, s, t: float) -> bool:
        return not self._failed

    def why_failed(self, s, t: float) -> str:
        return f"no child of {self.name} can continue after {self._failure}"

    def step(self, s) -> Command:
        return self.active.step(s)
