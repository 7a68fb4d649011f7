"""Calibrated success probabilities of controllers for the current state (arbitration by predicted success).

A learned pre-condition model file (``stuntman.learn.modelfile``) holds, beside the SVM, its Platt
calibration (``CalibratedClassifierCV(method="sigmoid")``, ``stuntman.learn.classify.train_svm``): one SVM
and one sigmoid per cross-validation fold, and P(success | x) = mean over folds of
1 / (1 + exp(a_k f_k(x) + b_k)). ``SuccessModel`` evaluates exactly that with numpy (``FastSVM`` per fold, no
sklearn call in the loop) - it equals ``Trained.proba_success`` to floating-point accuracy.

The model only has evidence inside the region its training starts came from: outside the sampled domain of
its SVM (``LearnedCondition.in_domain``) ``probability`` returns ``None`` (unknown), and the supervisor then
falls back to the paper's integer scores for that decision.

``attach_success(characters, pools, spec)`` gives each controller with a model in ``spec`` (the same
argument as ``--learned``: a directory of ``<controller>-<kind>.skops``, a model file or a bundle) a
``success_probability(s)`` method, which the supervisor's ``arbitration="success"`` reads.
"""

from __future__ import annotations

import math

from stuntman.learn.classify import FastSVM
from stuntman.learn.modelfile import ModelFileError, load_model
from stuntman.learn.online import LearnedCondition, resolve_learned
from stuntman.sim.features import feature_names, features


class SuccessModel:
    def __init__(self, folds: list[tuple[FastSVM, float, float]], domain: LearnedCondition):
        if not folds:
            raise ModelFileError("a success model needs at least one calibrated fold")
        self.folds = folds
        self.domain = domain
        self.last: float | None = None

    @classmethod
    def from_model(cls, obj: dict) -> "SuccessModel":
        cal = obj.get("calibrated")
        if cal is None or not hasattr(cal, "calibrated_classifiers_"):
            raise ModelFileError("the model file has no Platt calibration (train with calibration)")
        folds = []
        for cc in cal.calibrated_classifiers_:
            (sig,) = cc.calibrators  # binary: one sigmoid, for classes_[1]
            if list(cc.classes) != [-1, 1]:
                raise ModelFileError(f"calibrated classes {list(cc.classes)} are not [-1, 1]")
            folds.append((FastSVM(cc.estimator), float(sig.a_), float(sig.b_)))
        return cls(folds, LearnedCondition(FastSVM(obj["model"]), "svm"))

    @classmethod
    def from_file(cls, path, controller: str, info) -> "SuccessModel":
        return cls.from_model(load_model(path, controller=controller, character=info.kind,
                                         feature_names=feature_names(info)))

    def probability_of(self, x) -> float:
        """P(success) for a feature vector (no domain check)."""
        p = 0.0
        for svm, a, b in self.folds:
            raw = svm.sign * svm.decision(x)  # sklearn's decision_function, which the sigmoid was fitted on
            p += 1.0 / (1.0 + math.exp(min(700.0, a * raw + b)))
        return p / len(self.folds)

    def probability(self, s) -> float | None:
        """P(success) of the controller started now, or None outside the model's sampled domain."""
        self.domain.margin(s)
        self.last = self.probability_of(features(s)) if self.domain.in_domain else None
        return self.last


def attach_success(characters, pools: dict, spec) -> dict[str, list[str]]:
    """Give the controllers in ``pools`` (character name -> pool) a ``success_probability(s)`` from the
    learned models ``spec`` names (the same ``--learned`` argument: ``learn.online.resolve_learned``); returns
    the controller names per character that got one."""
    loaded = resolve_learned(spec)
    done: dict[str, list[str]] = {}
    for ch in characters:
        done[ch.name] = []
        for c in pools[ch.name]:
            for obj, _src in loaded:
                meta = obj["metadata"]
                if (meta["controller"], meta["character"]) == (c.name, ch.info.kind):
                    c.success_probability = SuccessModel.from_model(obj).probability
                    done[ch.name].append(c.name)
    return done
