"""Classifiers for learned pre-conditions (paper 4.2): SVMs and the nearest-neighbour baseline.

* ``train_svm(X, y, kernel)``: features standardised, an SVC with a polynomial (the paper's best), RBF or
  linear kernel; hyperparameters chosen by stratified cross-validation on the training set only; Platt
  (sigmoid) calibration on held-out folds gives probabilities beside the sign.
* ``train_nn(X, y)``: the paper's nearest-neighbour classifier on the same standardised features.
* ``FastSVM``: the trained decision function evaluated from the support vectors with numpy, for online use
  by the supervisor (tens of microseconds per query, no sklearn call in the loop).
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np
from sklearn.calibration import CalibratedClassifierCV
from sklearn.model_selection import GridSearchCV, StratifiedKFold
from sklearn.neighbors import KNeighborsClassifier
from sklearn.pipeline import Pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC

KERNELS = ("poly", "rbf", "linear")
GRIDS = {
    "poly": {"svc__C": [0.1, 1.0, 10.0], "svc__degree": [2, 3], "svc__coef0": [1.0]},
    "rbf": {"svc__C": [1.0, 10.0, 100.0], "svc__gamma": ["scale", 0.01]},
    "linear": {"svc__C": [0.1, 1.0, 10.0]},
}
CV_FOLDS = 3


@dataclasses.dataclass
class Trained:
    kind: str  # "svm-poly", "svm-rbf", "svm-linear", "nn"
    model: object  # sklearn estimator (pipeline)
    calibrated: object | None  # CalibratedClassifierCV (SVMs) for probabilities
    params: dict
    train_seconds: float
    cv_accuracy: float | None

    def predict(self, X: np.ndarray) -> np.ndarray:
        return self.model.predict(X)

    def accuracy(self, X: np.ndarray, y: np.ndarray) -> float:
        return float(np.mean(self.predict(X) == y))

    def proba_success(self, X: np.ndarray) -> np.ndarray:
        est = self.calibrated or self.model
        cls = list(est.classes_)
        return est.predict_proba(X)[:, cls.index(1)]


def _check(X, y):
    y = np.asarray(y)
    if len(np.unique(y)) < 2:
        raise ValueError(f"training needs both labels; got only {np.unique(y).tolist()} in {len(y)} samples "
                         "(widen the perturbation bounds)")
    return np.asarray(X, float), y


def train_svm(X, y, kernel: str = "poly", seed: int = 0, calibrate: bool = True) -> Trained:
    if kernel not in KERNELS:
        raise ValueError(f"unknown kernel {kernel!r}; valid: {', '.join(KERNELS)}")
    X, y = _check(X, y)
    t0 = time.perf_counter()
    pipe = Pipeline([("scale", StandardScaler()), ("svc", SVC(kernel=kernel, cache_size=500))])
    folds = min(CV_FOLDS, int(np.min(np.bincount((y > 0).astype(int)))))
    cv = StratifiedKFold(n_splits=max(2, folds), shuffle=True, random_state=seed)
    search = GridSearchCV(pipe, GRIDS[kernel], cv=cv, n_jobs=1)
    search.fit(X, y)
    cal = None
    if calibrate:
        cal = CalibratedClassifierCV(search.best_estimator_, method="sigmoid", cv=cv)
        cal.fit(X, y)
    return Trained(f"svm-{kernel}", search.best_estimator_, cal, dict(search.best_params_),
                   time.perf_counter() - t0, float(search.best_score_))


def train_nn(X, y) -> Trained:
    X, y = _check(X, y)
    t0 = time.perf_counter()
    pipe = Pipeline([("scale", StandardScaler()), ("knn", KNeighborsClassifier(n_neighbors=1))])
    pipe.fit(X, y)
    return Trained("nn", pipe, None, {"n_neighbors": 1}, time.perf_counter() - t0, None)


class FastSVM:
    """``decision(x)`` of a trained scaler + SVC pipeline, computed from its support vectors with numpy.

    Equals ``pipeline.decision_function`` to floating-point accuracy (> 0 predicts success, +1)."""

    def __init__(self, pipeline: Pipeline):
        scaler, svc = pipeline.named_steps["scale"], pipeline.named_steps["svc"]
        self.mean = scaler.mean_.copy()
        self.inv_scale = 1.0 / scaler.scale_
        self.sv = svc.support_vectors_.copy()
        self.coef = svc.dual_coef_[0].copy()
        self.b = float(svc.intercept_[0])
        self.kernel = svc.kernel
        self.gamma = float(svc._gamma)
        self.coef0 = float(svc.coef0)
        self.degree = int(svc.degree)
        # sklearn's decision_function is positive for classes_[1]
        self.sign = 1.0 if list(svc.classes_) == [-1, 1] else -1.0
        self._z = np.empty(self.mean.shape)

    def decision(self, x: np.ndarray) -> float:
        z = self._z
        np.subtract(x, self.mean, out=z)
        z *= self.inv_scale
        if self.kernel == "linear":
            k = self.sv @ z
        elif self.kernel == "poly":
            k = (self.gamma * (self.sv @ z) + self.coef0) ** self.degree
        elif self.kernel == "rbf":
            diff = self.sv - z
            k = np.exp(-self.gamma * np.einsum("ij,ij->i", diff, diff))
        else:
            raise ValueError(f"unsupported kernel {self.kernel!r}")
        return self.sign * (float(self.coef @ k) + self.b)
