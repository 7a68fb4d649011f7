"""Arbitration by predicted success: calibrated probabilities (learn.success) and the supervisor option."""

from __future__ import annotations

import numpy as np
import pytest

from stuntman.control.supervisor import Supervisor, rank_by_success, score_pool
from stuntman.controllers import registry as creg
from stuntman.explain import explain_text
from stuntman.learn.classify import train_svm
from stuntman.learn.success import SuccessModel
from stuntman.sim.features import features
from stuntman.sim.sensors import SensorSuite
from stuntman.sim.world import CharacterConfig, World


def _standing():
    world = World([CharacterConfig("terminator2d", "c0")])
    world.reset(np.random.default_rng(0))
    suite = SensorSuite(world)
    suite.update()
    return world, suite.update()[0]


def _model(x0: np.ndarray, threshold_std: float, seed: int, n: int = 80) -> SuccessModel:
    """An SVM trained on states around x0 whose success depends on one feature: success iff that feature
    exceeds x0's by more than ``threshold_std`` noise standard deviations (so P(success | x0) is high for a
    negative threshold, low for a positive one)."""
    rng = np.random.default_rng(seed)
    noise = rng.normal(0.0, 0.02, size=(n, x0.size))
    X = x0 + noise
    y = np.where(noise[:, 0] > threshold_std * 0.02, 1, -1)
    t = train_svm(X, y, "linear", seed=seed)
    return SuccessModel.from_model({"model": t.model, "calibrated": t.calibrated}), t, X


def test_success_model_equals_the_calibrated_classifier():
    _, s = _standing()
    model, trained, X = _model(features(s), 0.0, 0)
    want = trained.proba_success(X[:10])
    got = [model.probability_of(x) for x in X[:10]]
    np.testing.assert_allclose(got, want, atol=1e-9)


def test_supervisor_ranks_same_goal_controllers_by_predicted_success():
    world, s = _standing()
    info = world.characters[0].info
    x0 = features(s)
    pool = [creg.make(n, info) for n in ("balance", "policy-balance", "default")]
    scores = score_pool(pool, s, None)
    assert scores["balance"] > 0 and scores["balance"] == scores["policy-balance"]  # a tie the pool order breaks
    likely, _, _ = _model(x0, -1.5, 1)
    unlikely, _, _ = _model(x0, 1.5, 2)
    pool[0].success_probability = unlikely.probability
    pool[1].success_probability = likely.probability

    events = []
    sup = Supervisor("c0", pool, "default", events.append, arbitration="success")
    sup.tick(s)
    act = [e for e in events if e["event"] == "activate"][-1]
    assert sup.active.name == "policy-balance"
    probs = act["success_probabilities"]
    assert act["arbitration"] == "success" and probs["policy-balance"] > 0.5 > probs["balance"]
    text = explain_text(act)
    assert "predicted success" in text and "highest predicted success" in text

    events.clear()
    paper = Supervisor("c0", [creg.make(n, info) for n in ("balance", "policy-balance", "default")], "default",
                       events.append)  # the default: the paper's integer scores
    paper.tick(s)
    assert paper.active.name == "balance" and "success_probabilities" not in events[-1]


def test_unknown_probability_leaves_the_integer_rule():
    world, s = _standing()
    info = world.characters[0].info
    pool = [creg.make(n, info) for n in ("balance", "policy-balance", "default")]
    likely, _, _ = _model(features(s), -1.5, 1)
    pool[1].success_probability = likely.probability  # balance has no model
    scores = score_pool(pool, s, None)
    winner, probs = rank_by_success(pool, scores, pool[0], s)
    assert winner is pool[0] and probs["balance"] is None and probs["policy-balance"] > 0.5
    far = SuccessModel(likely.folds, likely.domain)
    x = features(s)
    far.domain.lo = far.domain.hi = (x - far.domain.fast.mean) * far.domain.fast.inv_scale + 10.0
    assert far.probability(s) is None  # outside the sampled domain: unknown, not extrapolated


def test_unknown_arbitration_is_refused():
    world, _ = _standing()
    pool = [creg.make("default", world.characters[0].info)]
    with pytest.raises(ValueError, match="valid: score, success"):
        Supervisor("c0", pool, "default", arbitration="best")


def test_run_refuses_bad_arbitration_before_simulating(tmp_path):
    import stuntman

    with pytest.raises(KeyError, match="valid: score, success"):
        stuntman.run("stand-2d", out=tmp_path / "a", arbitration="best")
    with pytest.raises(KeyError, match="--learned"):
        stuntman.run("stand-2d", out=tmp_path / "b", arbitration="success")
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()


def test_run_with_success_arbitration_logs_and_explains_the_choice(tmp_path):
    """stuntman.run(..., learned=DIR, arbitration="success"): the models in DIR (real SVM files, trained on
    states around the standing start) give the policy the higher success probability, so the supervisor
    activates it over balance, which the paper's rule would pick (pool order)."""
    import json

    import stuntman
    from stuntman.explain import explain
    from stuntman.sim.features import FEATURE_SPEC_VERSION, feature_names
    from stuntman.learn.modelfile import save_model

    world, s = _standing()
    info = world.characters[0].info
    for name, threshold in (("balance", -1.2), ("policy-balance", -2.0)):  # both likely, the policy more so
        _, trained, _ = _model(features(s), threshold, 3, n=300)
        save_model(tmp_path / "models" / f"{name}-terminator2d.skops", trained,
                   {"controller": name, "character": "terminator2d", "feature_spec": FEATURE_SPEC_VERSION,
                    "feature_names": feature_names(info), "classifier": trained.kind, "n_train": 80})
    r = stuntman.run("stand-2d", seed=0, out=tmp_path / "run", duration=0.2, pool=["+policy-balance"],
                     learned=tmp_path / "models", arbitration="success")
    assert r.sequence() == ["policy-balance"] and r.summary["arbitration"] == "success"
    first = [e for e in r.events if e["event"] == "activate"][0]
    assert first["scores"]["balance"] == first["scores"]["policy-balance"] > 0  # a tie for the paper's rule
    assert first["success_probabilities"]["policy-balance"] > first["success_probabilities"]["balance"]
    plain = stuntman.run("stand-2d", seed=0, write=False, duration=0.2, pool=["+policy-balance"],
                         learned=tmp_path / "models")
    assert plain.sequence() == ["balance"]
    events = [json.loads(x) for x in (tmp_path / "run" / "events.jsonl").read_text().splitlines()]
    assert any(e.get("success_probabilities") for e in events)
    text = explain(tmp_path / "run", t=0.0)
    assert "predicted success" in text and "policy-balance has the highest predicted success" in text
