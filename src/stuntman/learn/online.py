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
from stuntman.learn.modelfile import load_model
from stuntman.sim.features import feature_names, features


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
    """The conventional name of a controller's model in a directory: DIR/<controller>-<kind>.skops."""
    from pathlib import Path

    return Path(directory) / f"{controller}-{kind}.skops"


class LearnedError(ValueError):
    """``--learned`` names nothing usable (one-line message)."""


def resolve_learned(spec) -> list[tuple[dict, str]]:
    """The checked models ``spec`` names, as (loaded model, where it came from).

    ``spec`` is a bundle file (a zip made by ``stuntman bundle export``), a model file (.skops), a directory
    of model files (every ``*.skops`` in it, e.g. ``<controller>-<kind>.skops`` from ``learn train``; an
    imported bundle's directory holds ``model.skops``), or the name of a bundle in the store
    (``stuntman bundle import``). Every model is loaded through ``load_model``'s checks. Raises
    ``LearnedError`` (or ``ModelFileError`` / ``BundleError``) with one line when nothing matches."""
    import zipfile
    from pathlib import Path

    from stuntman.bundle import MODEL_MEMBER, check_compatible, read_bundle, store_dir
    from stuntman.learn.modelfile import load_model_bytes

    p = Path(spec)
    if p.is_file():
        if p.suffix == ".skops":
            return [(load_model(p), str(p))]
        if not zipfile.is_zipfile(p):
            raise LearnedError(f"--learned {str(p)!r} is a file but neither a bundle (.zip) nor a model (.skops)")
        manifest, members = read_bundle(p)
        if MODEL_MEMBER not in members:
            raise LearnedError(f"--learned {str(p)!r}: the bundle for {manifest['controller']} holds no learned model")
        check_compatible(manifest)
        label = f"{p}:{MODEL_MEMBER}"
        return [(load_model_bytes(members[MODEL_MEMBER], label, controller=manifest["controller"],
                                  character=manifest["characters"][0]), f"bundle {p}")]
    if p.is_dir():
        files = sorted(x for x in p.glob("*.skops") if x.is_file())
        if not files:
            raise LearnedError(f"--learned {str(p)!r} holds no model files (*.skops)")
        return [(load_model(f), str(f)) for f in files]
    store = store_dir()
    entry = store / str(spec)
    if str(spec) and "/" not in str(spec) and not str(spec).startswith(".") and (entry / "bundle.json").is_file():
        model = entry / MODEL_MEMBER
        if not model.is_file():
            raise LearnedError(f"--learned {spec!r}: the imported bundle in {entry} holds no learned model")
        return [(load_model(model), f"imported bundle {spec} ({entry})")]
    have = sorted(d.name for d in store.iterdir() if (d / "bundle.json").is_file()) if store.is_dir() else []
    raise LearnedError(f"--learned {str(spec)!r} matches nothing: not a bundle file, a model file, a directory of "
                       f"model files, or an imported bundle (imported: {', '.join(have) or 'none'})")


def attach_learned(characters, pools: dict, spec) -> tuple[dict[str, list[str]], list[dict]]:
    """Give the controllers in ``pools`` (character name -> pool) the learned pre-conditions ``spec`` names
    (see ``resolve_learned``). Returns the controller names per character that got one, and one record per
    attached model (controller, character, kind, classifier, source) for the run summary. A model for a
    controller/character none of the pools has makes it an error: a ``--learned`` must be used."""
    loaded = resolve_learned(spec)
    seen: dict[tuple[str, str], str] = {}
    for obj, src in loaded:
        key = (obj["metadata"]["controller"], obj["metadata"]["character"])
        if key in seen:
            raise LearnedError(f"--learned {str(spec)!r} holds two models for {key[0]} ({key[1]}): {seen[key]} and {src}")
        seen[key] = src
    done: dict[str, list[str]] = {}
    records: list[dict] = []
    for ch in characters:
        done[ch.name] = []
        for c in pools[ch.name]:
            for obj, src in loaded:
                meta = obj["metadata"]
                if (meta["controller"], meta["character"]) != (c.name, ch.info.kind):
                    continue
                names = feature_names(ch.info)
                if meta["feature_names"] != names:
                    raise LearnedError(f"{src} was trained on other features ({len(meta['feature_names'])} names) than "
                                       f"{ch.info.kind} has ({len(names)})")
                use_learned(c, LearnedCondition(FastSVM(obj["model"]), f"svm({meta.get('classifier', 'svm')})"))
                done[ch.name].append(c.name)
                records.append({"controller": c.name, "character": ch.name, "kind": ch.info.kind,
                                "classifier": meta.get("classifier"), "source": src})
    if not records:
        models = ", ".join(f"{c} ({k})" for c, k in seen)
        pooled = sorted({f"{c.name} ({ch.info.kind})" for ch in characters for c in pools[ch.name]})
        raise LearnedError(f"--learned {str(spec)!r} has models for {models}, but no pool of this scenario has that "
                           f"controller for that character (pools: {', '.join(pooled)})")
    return done, records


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
