"""Learned pre-conditions: sampling (chunked, parallel, resumable), classifiers, model files, online use."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from stuntman.learn.classify import FastSVM, train_nn, train_svm
from stuntman.learn.modelfile import ModelFileError, load_model, save_model
from stuntman.learn.online import LearnedCondition, margin_score, use_learned
from stuntman.learn.sampling import DatasetError, load, sample

CTRL, KIND = "balance", "terminator2d"


@pytest.fixture(scope="module")
def datasets(tmp_path_factory):
    root = tmp_path_factory.mktemp("ds")
    sample(CTRL, KIND, 160, root / "train", seed=1, workers=2, chunk=40)
    sample(CTRL, KIND, 120, root / "test", seed=2, workers=2, chunk=40)
    return root


def test_small_end_to_end_sample_train_test(datasets, tmp_path):
    tr, te = load(datasets / "train"), load(datasets / "test")
    assert tr.n == 160 and te.n == 120 and tr.X.shape[1] == len(tr.manifest["feature_names"])
    assert 0.05 < (tr.y > 0).mean() < 0.95  # both outcomes occur under the sampling bounds
    assert not np.array_equal(tr.X[:10], te.X[:10])  # independent sets
    svm = train_svm(tr.X, tr.y, "poly")
    majority = max((te.y > 0).mean(), (te.y < 0).mean())
    assert svm.accuracy(te.X, te.y) > majority  # learns something beyond the base rate
    p = svm.proba_success(te.X)
    assert np.all((0 <= p) & (p <= 1))
    fast = FastSVM(svm.model)
    ref = svm.model.decision_function(te.X)
    assert np.allclose([fast.decision(x) for x in te.X], ref, atol=1e-9)


def test_svm_beats_nearest_neighbour_on_a_known_boundary():
    rng = np.random.default_rng(0)
    X = rng.uniform(-1, 1, size=(900, 8))
    y = np.where(np.sum(X[:, :3] ** 2, axis=1) < 0.8, 1, -1)  # a ball in 3 of 8 dimensions
    Xtr, ytr, Xte, yte = X[:600], y[:600], X[600:], y[600:]
    svm = train_svm(Xtr, ytr, "poly", calibrate=False)
    nn = train_nn(Xtr, ytr)
    assert svm.accuracy(Xte, yte) > nn.accuracy(Xte, yte) + 0.05
    assert svm.accuracy(Xte, yte) > 0.9


def test_resume_after_losing_chunks_gives_the_same_dataset(tmp_path, datasets):
    out = tmp_path / "resumed"
    sample(CTRL, KIND, 160, out, seed=1, workers=1, chunk=40)
    (out / "chunk_00001.npz").unlink()
    (out / "chunk_00003.npz").unlink()
    with pytest.raises(DatasetError, match="incomplete"):
        load(out)
    r = sample(CTRL, KIND, 160, out, seed=1, workers=2, chunk=40)
    assert r.made == 80
    a, b = load(out), load(datasets / "train")
    assert np.array_equal(a.X, b.X) and np.array_equal(a.y, b.y) and np.array_equal(a.index, np.arange(160))


def test_killed_sampling_run_resumes_to_the_same_dataset(tmp_path, datasets):
    out = tmp_path / "killed"
    cmd = [sys.executable, "-m", "stuntman.cli", "learn", "sample", CTRL, "--n", "160", "--out", str(out),
           "--seed", "1", "--workers", "1", "--chunk", "40"]
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    while not (out / "chunk_00000.npz").exists() and time.time() < deadline:
        time.sleep(0.05)
    p.send_signal(signal.SIGKILL)
    p.wait()
    done = sorted(x.name for x in out.glob("chunk_*.npz"))
    assert 1 <= len(done) < 4
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    a, b = load(out), load(datasets / "train")
    assert np.array_equal(a.X, b.X) and np.array_equal(a.y, b.y)


def test_other_arguments_in_the_same_directory_are_refused(tmp_path):
    sample(CTRL, KIND, 20, tmp_path / "d", seed=0, workers=1, chunk=20)
    with pytest.raises(DatasetError, match="other arguments"):
        sample(CTRL, KIND, 20, tmp_path / "d", seed=5, workers=1, chunk=20)


def test_a_changed_controller_is_not_resumed_into_an_old_dataset(tmp_path, monkeypatch):
    """The manifest records a digest of the controller's params (and a policy's file): resuming a dataset
    after they changed would mix episodes of two controllers, so it is refused with one line."""
    import stuntman.control.params as params_mod
    from stuntman.controllers import registry as creg

    sample(CTRL, KIND, 20, tmp_path / "d", seed=0, workers=1, chunk=20)
    cls = creg.get_class(CTRL, KIND)
    changed = params_mod.load_default(cls).replace(**{cls.params_cls.field_names()[0]: 0.123})
    real = params_mod.load_default
    monkeypatch.setattr(params_mod, "load_default", lambda c: changed if c is cls else real(c))
    with pytest.raises(DatasetError, match="controller_digest"):
        sample(CTRL, KIND, 20, tmp_path / "d", seed=0, workers=1, chunk=20)


def _model(datasets, tmp_path):
    tr = load(datasets / "train")
    svm = train_svm(tr.X, tr.y, "linear", calibrate=False)
    meta = {"controller": CTRL, "character": KIND, "feature_spec": tr.manifest["feature_spec"],
            "feature_names": tr.manifest["feature_names"], "classifier": svm.kind, "n_train": tr.n}
    return save_model(tmp_path / "m.skops", svm, meta), svm


def test_model_file_round_trip_and_refusals(datasets, tmp_path):
    path, svm = _model(datasets, tmp_path)
    obj = load_model(path, controller=CTRL, character=KIND)
    X = load(datasets / "test").X
    assert np.array_equal(obj["model"].predict(X), svm.model.predict(X))
    with pytest.raises(ModelFileError, match="controller 'balance', not 'sit'"):
        load_model(path, controller="sit")
    with pytest.raises(ModelFileError, match="character"):
        load_model(path, character="skeleton3d")
    junk = tmp_path / "junk.skops"
    junk.write_bytes(b"not a model at all")
    with pytest.raises(ModelFileError, match="not a skops"):
        load_model(junk)


def test_learned_condition_in_a_controller(datasets, tmp_path):
    from stuntman.controllers import make
    from stuntman.sim.sensors import SensorSuite
    from stuntman.sim.world import CharacterConfig, World

    path, _ = _model(datasets, tmp_path)
    w = World([CharacterConfig(KIND)])
    w.reset()
    s = SensorSuite(w).update()[0]
    ctrl = make(CTRL, w.characters[0].info)
    cond = LearnedCondition.from_file(path, CTRL, w.characters[0].info)
    log = []
    use_learned(ctrl, cond, log)
    score = ctrl.preconditions(s, None)
    assert score == (margin_score(ctrl.weight, cond.last_margin) if cond.last_margin > 0 else 0)
    assert "R(q):svm" in "".join(ctrl.pre.report(s, None))
    assert margin_score(15, -0.2) == 0 and margin_score(15, 0.01) == 1 and margin_score(15, 3.0) == 15


@pytest.mark.skipif(shutil.which("ray") is None and not __import__("importlib").util.find_spec("ray"),
                    reason="Ray is not installed (pip install ray) - the Ray path is optional")
def test_ray_path_on_a_local_instance(tmp_path, datasets):
    os.environ.setdefault("RAY_ACCEL_ENV_VAR_OVERRIDE_ON_ZERO", "0")
    sample(CTRL, KIND, 160, tmp_path / "ray", seed=1, chunk=40, ray="local")
    a, b = load(tmp_path / "ray"), load(datasets / "train")
    assert np.array_equal(a.X, b.X) and np.array_equal(a.y, b.y)


def test_active_sampling_runs_and_shares_the_initial_batch():
    from stuntman.learn.active import learning_curves

    c = learning_curves(CTRL, KIND, [20, 40], test_size=40, seed=3, batch=10)
    assert c.budgets == [20, 40] and c.uniform[0] == c.active[0]  # the same first uniform batch
    assert all(0.0 <= v <= 1.0 for v in c.uniform + c.active if v == v)
    assert c.screened == 4 * 20  # candidates screened for the 20 actively chosen episodes


def test_learned_condition_says_no_outside_the_sampled_domain(datasets, tmp_path):
    """A standing controller's model must not 'predict success' for a body lying on the floor: outside the
    box of its training starts the learned answer is no, with a negative margin."""
    from stuntman.sim.sensors import SensorSuite
    from stuntman.sim.world import CharacterConfig, World

    path, _ = _model(datasets, tmp_path)
    lying = World([CharacterConfig(KIND, placement="ground", pitch_deg=90.0)])
    lying.reset()
    s = SensorSuite(lying).update()[0]
    cond = LearnedCondition.from_file(path, CTRL, lying.characters[0].info)
    assert not cond.holds(s, None) and cond.last_margin < 0 and not cond.in_domain
    standing = World([CharacterConfig(KIND)])
    standing.reset()
    s = SensorSuite(standing).update()[0]
    cond.holds(s, None)
    assert cond.in_domain  # the nominal start itself is inside the sampled domain
    cond.outside = "abstain"  # combined with analytic pre-conditions (use_learned) it abstains out there
    assert cond.holds(SensorSuite(lying).update()[0], None)
