"""``run --learned`` (issue 16): a bundle file, an imported bundle's name or a directory of model files;
it says what it loaded; a ``--learned`` that matches nothing is an error (exit 2, nothing written)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from stuntman.bundle import export_bundle
from stuntman.cli import app
from stuntman.learn.classify import train_svm
from stuntman.learn.modelfile import save_model
from stuntman.sim.features import FEATURE_SPEC_VERSION, feature_names
from stuntman.sim.world import CharacterConfig, World

KIND = "terminator2d"


def _model(path, controller="balance"):
    names = feature_names(World([CharacterConfig(KIND)]).characters[0].info)
    rng = np.random.default_rng(1)
    X = rng.normal(size=(60, len(names)))
    y = np.where(X[:, 1] > 0, 1, -1)
    svm = train_svm(X, y, "linear", calibrate=False)
    return save_model(path, svm, {"controller": controller, "character": KIND, "feature_spec": FEATURE_SPEC_VERSION,
                                  "feature_names": names, "classifier": svm.kind, "n_train": 60})


@pytest.fixture(scope="module")
def model(tmp_path_factory):
    d = tmp_path_factory.mktemp("models")
    return _model(d / f"balance-{KIND}.skops")


def _run(tmp_path, learned, env=None):
    out = tmp_path / "run"
    r = CliRunner().invoke(app, ["run", "stand-2d", "--duration", "0.2", "--out", str(out), "--learned", str(learned)],
                           env=env)
    return r, out


def _loaded(r, out, source_part):
    assert r.exit_code == 0, r.output
    line = [ln for ln in r.stdout.splitlines() if ln.startswith("learned pre-condition:")]
    assert line and "balance for c0 (terminator2d, svm-linear)" in line[0] and source_part in line[0], r.stdout
    summary = json.loads((out / "summary.json").read_text())
    assert summary["learned_preconditions"] == {"c0": ["balance"]}
    (m,) = summary["learned_models"]
    assert (m["controller"], m["character"], m["kind"], m["classifier"]) == ("balance", "c0", KIND, "svm-linear")
    assert source_part in m["source"]


def test_a_directory_of_model_files(model, tmp_path):
    r, out = _run(tmp_path, model.parent)
    _loaded(r, out, str(model))


def test_a_bundle_file(model, tmp_path):
    b = export_bundle("balance", tmp_path / "balance.zip", model=model)
    r, out = _run(tmp_path, b)
    _loaded(r, out, f"bundle {b}")


def test_an_imported_bundle_by_name_and_by_directory(model, tmp_path):
    b = export_bundle("balance", tmp_path / "balance.zip", model=model)
    env = {"STUNTMAN_HOME": str(tmp_path / "home")}
    imp = CliRunner().invoke(app, ["bundle", "import", str(b)], env=env)
    assert imp.exit_code == 0, imp.output
    r, out = _run(tmp_path, "balance", env)
    _loaded(r, out, "imported bundle balance")
    store_dir = tmp_path / "home" / "bundles" / "balance"
    r2 = CliRunner().invoke(app, ["run", "stand-2d", "--duration", "0.2", "--out", str(tmp_path / "run2"),
                                  "--learned", str(store_dir)], env=env)
    _loaded(r2, tmp_path / "run2", str(store_dir / "model.skops"))


@pytest.mark.parametrize("case", ["no-such-name", "empty-dir", "other-controller", "bundle-without-model",
                                  "text-file"])
def test_a_learned_that_matches_nothing_is_an_error(model, tmp_path, case):
    env = {"STUNTMAN_HOME": str(tmp_path / "home")}
    if case == "no-such-name":
        spec, needle = "balanse", "matches nothing"
    elif case == "empty-dir":
        (tmp_path / "empty").mkdir()
        spec, needle = tmp_path / "empty", "no model files"
    elif case == "other-controller":
        (tmp_path / "m").mkdir()
        spec, needle = _model(tmp_path / "m" / f"sit-{KIND}.skops", "sit").parent, "no pool"
    elif case == "bundle-without-model":
        spec, needle = export_bundle("balance", tmp_path / "b.zip"), "holds no learned model"
    else:
        spec, needle = tmp_path / "notes.txt", "neither a bundle"
        spec.write_text("hello")
    r, out = _run(tmp_path, spec, env)
    assert r.exit_code == 2, r.output
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and needle in lines[0], r.stderr
    assert not out.exists()
