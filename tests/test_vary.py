"""Bodies and floors drawn from a distribution (evaluate/learn sample --vary) and feature spec 2."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from stuntman.characters import body as body_mod
from stuntman.learn import variation as var
from stuntman.learn.episode import evaluate
from stuntman.sim.features import BODY_FLOOR_FEATURES, FEATURE_SPEC_VERSION, feature_names, features
from stuntman.sim.sensors import SensorSuite
from stuntman.sim.world import FRICTION_RANGE, CharacterConfig, World

STUNTMAN = [sys.executable, "-m", "stuntman.cli"]


def _run(*args):
    env = dict(os.environ, MUJOCO_GL="egl")
    return subprocess.run(STUNTMAN + list(args), capture_output=True, text=True, env=env, timeout=300)


def _draws(dist, seed, n):
    return [dist.sample_for(ss) for ss in np.random.SeedSequence(seed).spawn(n)]


def test_sampling_is_reproducible_and_within_the_ranges():
    dist = var.BodyFloorDistribution()
    a, b = _draws(dist, 3, 300), _draws(dist, 3, 300)
    assert a == b  # same episode seeds -> same bodies and floors
    assert a != _draws(dist, 4, 300)
    h = np.array([x.height_m for x in a])
    bmi = np.array([x.bmi for x in a])
    mu = np.array([x.friction for x in a])
    assert np.all((1.55 <= h) & (h <= 1.95)) and np.all((18.5 <= bmi) & (bmi <= 30.0 + 1e-9))
    assert np.all((0.6 <= mu) & (mu <= 1.2))
    assert {x.sex for x in a} == {"male", "female"}
    # spread over the ranges, not stuck at a point
    assert h.min() < 1.6 and h.max() > 1.9 and mu.min() < 0.65 and mu.max() > 1.15
    for x in a:  # every drawn body is one the character builder accepts
        body_mod.check_body(x.height_m, x.mass_kg, x.sex)
    narrow = var.BodyFloorDistribution(height_range_m=(1.7, 1.7), sexes=("female",), friction_range=(0.8, 0.9))
    assert all(x.height_m == 1.7 and x.sex == "female" and 0.8 <= x.friction <= 0.9 for x in _draws(narrow, 0, 50))


def test_the_body_stream_leaves_the_episode_draws_alone():
    """With --vary the perturbation of trial i is the one it has without: the body has its own stream."""
    dist = var.BodyFloorDistribution()
    plain = evaluate("balance", "terminator2d", 2, seed=5)
    varied = evaluate("balance", "terminator2d", 2, seed=5, vary=dist)
    assert [e.push_n for e in plain] == [e.push_n for e in varied]
    drawn = _draws(dist, 5, 2)
    assert [(e.height_m, e.mass_kg, e.sex, e.friction) for e in varied] == \
        [(d.height_m, d.mass_kg, d.sex, d.friction) for d in drawn]
    assert all(e.height_m == 1.74 and e.friction == 1.0 for e in plain)


@pytest.mark.parametrize("kw,needle", [
    ({"height_range_m": (1.4, 1.9)}, "valid range 1.5-2"),
    ({"bmi_range": (25.0, 20.0)}, "LO <= HI"),
    ({"friction_range": (0.0, 1.0)}, f"valid range {FRICTION_RANGE[0]:g}"),
    ({"sexes": ("robot",)}, "valid: male, female"),
    ({"sexes": ()}, "no sexes"),
])
def test_bad_distributions_are_refused(kw, needle):
    with pytest.raises(ValueError, match=needle) as e:
        var.BodyFloorDistribution(**kw).validate()
    assert "\n" not in str(e.value)


def test_evaluate_vary_end_to_end_prints_ranges_and_binned_table(tmp_path):
    r = _run("evaluate", "balance", "--character", "terminator2d", "--trials", "2", "--vary",
             "--height-range", "1.60-1.90", "--friction-range", "0.7-1.1")
    assert r.returncode == 0, r.stderr
    out = r.stdout
    assert "height 1.60-1.90 m, BMI 18.5-30, sex male/female, floor friction 0.7-1.1" in out
    assert "bin  height m" in out and "friction" in out and "sex  male" in out
    rows = [ln.split() for ln in out.splitlines() if ln.strip()[:1] in "123" and "/" in ln]
    assert len(rows) == 3  # N_BINS rows for the one controller
    counts = [tuple(int(v) for v in c.split("/")) for row in rows for c in row if "/" in c]
    # per dimension the bins partition the trials
    per_dim = np.array(counts).reshape(3, 4, 2).sum(axis=0)
    assert np.all(per_dim[:, 1] == 2)
    spec = tmp_path / "dist.json"
    spec.write_text(json.dumps({"height_range_m": [1.7, 1.8], "sexes": ["female"]}))
    r = _run("evaluate", "balance", "--character", "terminator2d", "--trials", "1", "--vary", "--vary-spec", str(spec))
    assert r.returncode == 0, r.stderr
    assert "height 1.70-1.80 m" in r.stdout and "sex female," in r.stdout


@pytest.mark.parametrize("args,needle", [
    (["--vary", "--height-range", "1.4-1.9"], "valid range 1.5-2"),
    (["--vary", "--bmi-range", "abc"], "LO-HI"),
    (["--vary", "--friction-range", "1.2-0.6"], "LO <= HI"),
    (["--vary", "--sexes", "male,robot"], "valid: male, female"),
    (["--height-range", "1.6-1.8"], "needs --vary"),
    (["--vary", "--height", "1.8"], "cannot be combined"),
    (["--vary", "--vary-spec", "/nonexistent/d.json"], "cannot read"),
])
def test_evaluate_vary_bad_input_is_one_line_exit_2(args, needle):
    r = _run("evaluate", "balance", "--trials", "1", *args)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:") and needle in lines[0], r.stderr
    assert "success" not in r.stdout  # refused before anything was simulated


def test_learn_sample_vary_bad_range_exit_2(tmp_path):
    r = _run("learn", "sample", "balance", "--n", "2", "--out", str(tmp_path / "ds"), "--vary",
             "--bmi-range", "10-20")
    assert r.returncode == 2 and r.stderr.strip().startswith("error:") and "BMI range" in r.stderr


def test_feature_spec_2_has_the_body_and_floor():
    assert FEATURE_SPEC_VERSION == 2
    cfg = CharacterConfig("terminator2d", height_m=1.62, mass_kg=55.0, sex="female")
    w = World([cfg], floor_friction=0.7)
    w.reset()
    info = w.characters[0].info
    names = feature_names(info)
    x = features(SensorSuite(w).update()[0])
    assert len(x) == len(names) and tuple(names[-4:]) == BODY_FLOOR_FEATURES
    assert dict(zip(names[-4:], x[-4:])) == {"body_height_m": 1.62, "body_mass_kg": 55.0, "body_female": 1.0,
                                             "floor_friction": 0.7}
    w2 = World([CharacterConfig("terminator2d")])
    w2.reset()
    x2 = features(SensorSuite(w2).update()[0])
    assert list(x2[-4:]) == [1.74, 73.0, 0.0, 1.0]


def _spec1_model(tmp_path):
    """A model file as the spec-1 code path wrote it: trained on the features without body and floor."""
    from stuntman.learn.classify import train_svm
    from stuntman.learn.modelfile import save_model

    w = World([CharacterConfig("terminator2d")])
    names1 = [n for n in feature_names(w.characters[0].info) if n not in BODY_FLOOR_FEATURES]
    rng = np.random.default_rng(0)
    X = rng.normal(size=(40, len(names1)))
    y = np.where(X[:, 0] > 0, 1, -1)
    svm = train_svm(X, y, "linear", calibrate=False)
    d = tmp_path / "models"
    d.mkdir()
    path = save_model(d / "balance-terminator2d.skops", svm,
                      {"controller": "balance", "character": "terminator2d", "feature_spec": 1,
                       "feature_names": names1, "classifier": "svm-linear"})
    return path


def test_spec_1_model_is_refused_with_a_retrain_message(tmp_path):
    from stuntman.bundle import BundleError, check_compatible
    from stuntman.learn.modelfile import ModelFileError, load_model

    path = _spec1_model(tmp_path)
    with pytest.raises(ModelFileError) as e:
        load_model(path, controller="balance", character="terminator2d")
    msg = str(e.value)
    assert "feature spec 1" in msg and "re-sample" in msg and "re-train" in msg and "\n" not in msg
    with pytest.raises(BundleError, match="re-train"):
        check_compatible({"controller": "balance", "characters": ["terminator2d"], "feature_spec": 1,
                          "package": "stuntman", "requires": ">=0", "stuntman": ">=0",
                          "class": {"module": "stuntman.controllers.standing.balance", "qualname": "Balance"}})
    r = _run("run", "stand-2d", "--learned", str(path.parent), "--out", str(tmp_path / "run"))
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:") and "re-train" in lines[0]
    assert not (tmp_path / "run").exists()


def test_spec_1_dataset_is_refused_by_train(tmp_path):
    from stuntman.learn.sampling import DatasetError, load, sample

    ds = tmp_path / "ds"
    sample("balance", "terminator2d", 2, ds, workers=1, chunk=2)
    assert load(ds).manifest["feature_spec"] == 2
    man = json.loads((ds / "dataset.json").read_text())
    man["feature_spec"] = 1  # as the spec-1 code wrote it
    (ds / "dataset.json").write_text(json.dumps(man))
    with pytest.raises(DatasetError, match="re-sample"):
        load(ds)
    r = _run("learn", "train", str(ds), "--out", str(tmp_path / "m.skops"))
    assert r.returncode == 2 and "re-sample" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "m.skops").exists()


def test_learn_sample_vary_draws_bodies_into_the_features(tmp_path):
    from stuntman.learn.sampling import DatasetError, load, sample

    dist = var.BodyFloorDistribution(friction_range=(0.7, 0.9))
    sample("balance", "terminator2d", 3, tmp_path / "ds", seed=2, workers=1, chunk=3, vary=dist)
    ds = load(tmp_path / "ds")
    assert ds.manifest["vary"] == dist.as_dict() and ds.manifest["feature_spec"] == 2
    drawn = _draws(dist, 2, 3)
    want = [[d.height_m, d.mass_kg, float(d.sex == "female"), d.friction] for d in drawn]
    assert np.allclose(ds.X[:, -4:], want)
    chunk = np.load(tmp_path / "ds" / "chunk_00000.npz")
    assert list(chunk["sex"]) == [d.sex for d in drawn] and np.allclose(chunk["friction"], [d.friction for d in drawn])
    with pytest.raises(DatasetError, match="vary"):  # same directory, another distribution: refused
        sample("balance", "terminator2d", 3, tmp_path / "ds", seed=2, workers=1, chunk=3,
               vary=var.BodyFloorDistribution())


def test_learn_sample_under_other_limits_records_them_and_refuses_a_mixed_resume(tmp_path):
    """``limits`` reach the sampled episodes (the labels can differ from the kind's defaults), go into the
    manifest, and a dataset made under other limits is not resumed into."""
    from stuntman.learn.sampling import DatasetError, load, sample

    sample("balance", "terminator2d", 2, tmp_path / "ds", seed=1, workers=1, chunk=2,
           limits={"torque_velocity": False, "floor_contact": "stiff"})
    ds = load(tmp_path / "ds")
    assert ds.manifest["limits"] == {"torque_velocity": False, "floor_contact": "stiff"}
    sample("balance", "terminator2d", 2, tmp_path / "plain", seed=1, workers=1, chunk=2)
    plain = load(tmp_path / "plain")
    assert "limits" not in plain.manifest  # the kind's defaults: the manifest as before
    assert not np.allclose(ds.X, plain.X)  # the same draws on another floor and actuation: other states
    with pytest.raises(DatasetError, match="limits"):
        sample("balance", "terminator2d", 2, tmp_path / "ds", seed=1, workers=1, chunk=2)
