"""Active sampling of pre-conditions (beyond the paper): after an initial uniform batch, spend the episode
budget on the starts where the current classifier is least certain.

Candidates come from the paper's perturbation process; for each one only the 0.3 s perturbation is
simulated (cheap: no controller episode) to get its hand-over features, the classifier's |decision| is
computed, and the ``batch`` least certain candidates are run to their label. The budget counts labelled
episodes, the quantity the paper's process spends; candidate screening costs about one perturbation phase
each and is reported separately.

``learning_curves`` compares this with the paper's uniform process at equal budgets on an independent
uniform test set, with the same classifier (an RBF SVM with fixed hyperparameters) for both.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np
from sklearn.pipeline import Pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC

from stuntman.learn.episode import PerturbationBounds, PerturbedStart

SVC_PARAMS = {"kernel": "rbf", "C": 10.0, "gamma": "scale"}
CANDIDATES_PER_PICK = 4


def _fit(X, y) -> Pipeline | None:
    if len(np.unique(y)) < 2:
        return None
    return Pipeline([("scale", StandardScaler()), ("svc", SVC(**SVC_PARAMS))]).fit(X, y)


def _acc(model, X, y) -> float:
    if model is None:  # one class seen so far: predict it
        return float("nan")
    return float(np.mean(model.predict(X) == y))


def _episodes(controller, kind, rngs, bounds, variant=None):
    out = [PerturbedStart(controller, kind, r, bounds, variant).finish() for r in rngs]
    return np.array([e.features for e in out]), np.array([e.label for e in out])


@dataclasses.dataclass
class Curves:
    controller: str
    budgets: list[int]
    uniform: list[float]
    active: list[float]
    test_size: int
    test_success_fraction: float
    screened: int  # perturbation-only candidates simulated by the active arm
    seconds_uniform: float
    seconds_active: float


def learning_curves(controller: str, kind: str, budgets: list[int], test_size: int, seed: int = 0,
                    bounds: PerturbationBounds | None = None, batch: int = 20, variant: str | None = None) -> Curves:
    from stuntman.controllers import registry as creg
    from stuntman.learn.sampling import DEFAULT_SAMPLING_BOUNDS

    bounds = bounds or creg.get_class(controller, kind).sampling_bounds or DEFAULT_SAMPLING_BOUNDS
    ss_test, ss_uni, ss_act = np.random.SeedSequence([seed, 7]).spawn(3)
    Xte, yte = _episodes(controller, kind, [np.random.default_rng(x) for x in ss_test.spawn(test_size)], bounds, variant)
    budgets = sorted(budgets)
    # uniform: one stream of episodes; the first b of them for budget b
    t0 = time.perf_counter()
    Xu, yu = _episodes(controller, kind, [np.random.default_rng(x) for x in ss_uni.spawn(budgets[-1])], bounds, variant)
    uniform = [_acc(_fit(Xu[:b], yu[:b]), Xte, yte) for b in budgets]
    t_uni = time.perf_counter() - t0
    # active: the first budget uniformly (the same episodes as the uniform arm), then least-certain picks
    t0 = time.perf_counter()
    n0 = budgets[0]
    X, y = list(Xu[:n0]), list(yu[:n0])
    cand_streams = iter(ss_act.spawn(CANDIDATES_PER_PICK * budgets[-1] + 1))
    active, screened = [], 0
    model = _fit(np.array(X), np.array(y))
    for b in budgets:
        while len(y) < b:
            k = min(batch, b - len(y))
            cands = [PerturbedStart(controller, kind, np.random.default_rng(next(cand_streams)), bounds, variant)
                     for _ in range(CANDIDATES_PER_PICK * k)]
            screened += len(cands)
            if model is None:
                pick = cands[:k]
            else:
                margins = np.abs(model.decision_function(np.array([c.features for c in cands])))
                pick = [cands[i] for i in np.argsort(margins)[:k]]
            for c in pick:
                e = c.finish()
                X.append(e.features)
                y.append(e.label)
            model = _fit(np.array(X), np.array(y))
        active.append(_acc(model, Xte, yte))
    return Curves(controller, budgets, uniform, active, test_size, float((yte > 0).mean()), screened, t_uni,
                  time.perf_counter() - t0)
