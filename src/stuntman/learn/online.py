"""Learned pre-conditions in the supervisor's loop (paper 4.2 and 6.3).

``LearnedCondition`` is a ``Condition`` (kind ``R(q)``) whose answer is the sign of a trained SVM's
decision function on the current features, evaluated with ``FastSVM`` (numpy, no sklearn call). It plugs
into any controller's pre-conditions alone or after the analytic ones, which prune (paper 6.3: "the
analytical pre-conditions prune large parts of the state space and the svm-classifier provides a more
accurate success/failure prediction within the remaining region")::

    ctrl.pre = ctrl.pre & LearnedCondition.from_file("models/balance.skops", ctrl.name, info)

``use_learned(controller, condition)`` does exactly that and also maps the SVM's margin onto the score
(``margin_score``), and records every query in which the learned answer differed from the analytic one.
"""

from __future__ import annotations

import math

from stuntman.control.conditions import Condition
from stuntman.learn.classify import FastSVM
from stuntman.learn.features import feature_names, features
from stuntman.learn.modelfile import load_model


class LearnedCondition(Condition):
    def __init__(self, fast: FastSVM, name: str):
        super().__init__(name, "R(q)", self._holds)
        self.fast = fast
        self.last_margin = 0.0

    @classmethod
    def from_file(cls, path, controller: str, info) -> "LearnedCondition":
        obj = load_model(path, controller=controller, character=info.kind, feature_names=feature_names(info))
        return cls(FastSVM(obj["model"]), f"svm({obj['metadata'].get('classifier', 'svm')})")

    def margin(self, s) -> float:
        self.last_margin = self.fast.decision(features(s))
        return self.last_margin

    def _holds(self, s, goal) -> bool:
        return self.margin(s) > 0.0


def margin_score(weight: int, margin: float) -> int:
    """Map an SVM margin onto the paper's score: 0 when predicting failure; otherwise between 1 and the
    controller's weight, growing with confidence (margin 1 = the SVM's margin boundary -> full weight)."""
    if margin <= 0:
        return 0
    return max(1, min(weight, int(math.ceil(weight * min(1.0, margin)))))


def model_path(directory, controller: str, kind: str):
    """Where ``--learned DIR`` looks for a controller's model: DIR/<controller>-<kind>.skops."""
    from pathlib import Path

    return Path(directory) / f"{controller}-{kind}.skops"


def attach_learned(pool: list, info, directory) -> list[str]:
    """Give every controller in ``pool`` that has a model in ``directory`` its learned pre-condition;
    returns the names that got one."""
    done = []
    for c in pool:
        path = model_path(directory, c.name, info.kind)
        if path.is_file():
            use_learned(c, LearnedCondition.from_file(path, c.name, info))
            done.append(c.name)
    return done


def use_learned(controller, condition: LearnedCondition, disagreements: list | None = None) -> None:
    """Make ``controller`` score with analytic pre-conditions AND the learned condition; the learned margin
    sets the score. Queries where the two answers differ are appended to ``disagreements`` as
    (t, analytic, learned, margin)."""
    analytic = controller.pre
    weight = controller.weight

    def preconditions(s, goal=None):
        a = analytic.holds(s, goal)
        m = condition.margin(s)
        controller.last_query = (s.t, a, m > 0, m)  # the supervisor logs disagreements at its decisions
        if disagreements is not None and a != (m > 0):
            disagreements.append((round(s.t, 3), a, m > 0, round(m, 3)))
        return margin_score(weight, m) if a else 0

    controller.pre = analytic & condition
    controller.preconditions = preconditions
