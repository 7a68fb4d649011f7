"""Learned pre-conditions in the supervisor's loop (paper 4.2 and 6.3).

``LearnedCondition`` is a ``Condition`` (kind ``R(q)``) whose answer is the sign of a trained SVM's
decision function on the current features, evaluated with ``FastSVM`` (numpy, no sklearn call). It plugs
into any controller's pre-conditions alone or after the analytic ones, which prune (paper 6.3: "the
analytical pre-conditions prune large parts of the state space and the svm-classifier provides a more
accurate success/failure prediction within the remaining region")::

    ctrl.pre = ctrl.pre & LearnedCondition.from_file("models/balance.skops", ctrl.name, info)

The SVM only knows the region its training starts were sampled from (paper 4.2.2: perturbations of the
controller's nominal start). Far outside it a polynomial decision function extrapolates to huge, meaningless
margins (a standing controller's model "predicting success" with margin 1e5 for a body lying on the floor).
So ``LearnedCondition`` knows its sampled domain: the box spanned by the support vectors in scaled feature
units, widened by ``DOMAIN_TOL_STD`` standard deviations (``in_domain``). Outside it the margin is minus the
distance outside the box; used alone the condition then answers *no* (``outside="no"``, the default); combined
with the analytic pre-conditions (``use_learned``) it abstains there and the analytic answer stands
(``outside="abstain"``): the analytic conditions prune, the SVM refines where it has evidence.

``use_learned(controller, condition)`` does exactly that and also maps the SVM's margin onto the score
(``margin_score``), and records every query in which the learned answer differed from the analytic one.
"""

from __future__ import annotations

import math

import numpy as np

from stuntman.control.conditions import Condition
from stuntman.learn.classify import FastSVM
from stuntman.learn.features import feature_names, features
from stuntman.learn.modelfile import load_model


DOMAIN_TOL_STD = 1.0  # the sampled domain: support-vector box widened by this many training standard deviations


class LearnedCondition(Condition):
    def __init__(self, fast: FastSVM, name: str, domain_tol_std: float = DOMAIN_TOL_STD, outside: str = "no"):
        super().__init__(name, "R(q)", self._holds)
        if outside not in ("no", "abstain"):
            raise ValueError(f"outside must be 'no' or 'abstain', not {outside!r}")
        self.outside = outside
        self.fast = fast
        self.last_margin = 0.0
        self.lo = fast.sv.min(axis=0) - domain_tol_std  # scaled units: 1 = one training standard deviation
        self.hi = fast.sv.max(axis=0) + domain_tol_std
        self.in_domain = True

    @classmethod
    def from_file(cls, path, controller: str, info) -> "LearnedCondition":
        obj = load_model(path, controller=controller, character=info.kind, feature_names=feature_names(info))
        return cls(FastSVM(obj["model"]), f"svm({obj['metadata'].get('classifier', 'svm')})")

    def margin(self, s) -> float:
        """The SVM's signed margin at the current state; outside the sampled domain, minus the (scaled)
        distance outside it (the learned answer is then *no*)."""
        x = features(s)
        z = (x - self.fast.mean) * self.fast.inv_scale
        out = float(np.sum(np.maximum(self.lo - z, 0.0) + np.maximum(z - self.hi, 0.0)))
        self.in_domain = out == 0.0
        self.last_margin = self.fast.decision(x) if self.in_domain else -out
        return self.last_margin

    def _holds(self, s, goal) -> bool:
        m = self.margin(s)
        return m > 0.0 if self.in_domain else self.outside == "abstain"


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
    sets the score inside the learned model's sampled domain (outside it the learned condition abstains). Queries where the two answers differ are appended to ``disagreements`` as
    (t, analytic, learned, margin)."""
    analytic = controller.pre
    weight = controller.weight
    condition.outside = "abstain"

    def preconditions(s, goal=None):
        a = analytic.holds(s, goal)
        m = condition.margin(s)
        if not condition.in_domain:  # no evidence here: the analytic answer stands
            controller.last_query = None
            return weight if a else 0
        controller.last_query = (s.t, a, m > 0, m)  # the supervisor logs disagreements at its decisions
        if disagreements is not None and a != (m > 0):
            disagreements.append((round(s.t, 3), a, m > 0, round(m, 3)))
        return margin_score(weight, m) if a else 0

    controller.pre = analytic & condition
    controller.preconditions = preconditions
