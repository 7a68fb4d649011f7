"""Controller bundles: round trip, and refusal of tampered, foreign or incompatible bundles."""

from __future__ import annotations

import json
import zipfile

import numpy as np
import pytest

from stuntman.bundle import BundleError, export_bundle, import_bundle, read_bundle
from stuntman.learn.classify import train_svm
from stuntman.learn.features import FEATURE_SPEC_VERSION, feature_names
from stuntman.learn.modelfile import load_model, save_model
from stuntman.sim.world import CharacterConfig, World


@pytest.fixture(scope="module")
def model(tmp_path_factory):
    info = World([CharacterConfig("terminator2d")]).characters[0].info
    names = feature_names(info)
    rng = np.random.default_rng(0)
    X = rng.normal(size=(80, len(names)))
    y = np.where(X[:, 0] > 0, 1, -1)
    svm = train_svm(X, y, "linear", calibrate=False)
    path = tmp_path_factory.mktemp("m") / "balance.skops"
    save_model(path, svm, {"controller": "balance", "character": "terminator2d", "feature_spec": FEATURE_SPEC_VERSION,
                           "feature_names": names, "classifier": svm.kind, "n_train": 80})
    return path, X


def _rewrite(src, dst, edit_manifest=None, edit_member=None):
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for n in zin.namelist():
            data = zin.read(n)
            if n == "bundle.json" and edit_manifest:
                m = json.loads(data)
                edit_manifest(m)
                data = json.dumps(m).encode()
            elif edit_member and n in edit_member:
                data = edit_member[n](data)
            zout.writestr(n, data)
    return dst


def test_round_trip(model, tmp_path):
    path, X = model
    b = export_bundle("balance", tmp_path / "b.zip", model=path, author="Ada", version="2.1")
    manifest, members = read_bundle(b)
    assert manifest["controller"] == "balance" and manifest["characters"] == ["terminator2d"]
    assert manifest["metadata"]["author"] == "Ada" and manifest["package"] == "stuntman"
    assert manifest["parameters"]["params_class"] == "BalanceParams"
    assert manifest["parameters"]["params"]["cop_kx_m_per_m"] == 1.5
    assert "module_constants" not in manifest["parameters"]  # its own params, not its module's globals
    assert manifest["feature_names"] == feature_names(World([CharacterConfig("terminator2d")]).characters[0].info)
    dest, m2, warnings = import_bundle(b, store=tmp_path / "store")
    assert warnings == []
    obj = load_model(dest / "model.skops", controller="balance", character="terminator2d")
    assert np.array_equal(obj["model"].predict(X), load_model(path)["model"].predict(X))


def test_tampered_member_is_refused(model, tmp_path):
    b = export_bundle("balance", tmp_path / "b.zip", model=model[0])
    bad = _rewrite(b, tmp_path / "bad.zip", edit_member={"model.skops": lambda d: d[:-4] + b"XXXX"})
    with pytest.raises(BundleError, match="SHA-256"):
        import_bundle(bad, store=tmp_path / "store")


@pytest.mark.parametrize("edit,needle", [
    (lambda m: m.__setitem__("characters", ["robot7"]), "character"),
    (lambda m: m.__setitem__("requires", ">=9.0"), "installed is stuntman"),
    (lambda m: m.__setitem__("package", "no-such-package"), "not installed"),
    (lambda m: m.__setitem__("format", "other/9"), "unknown bundle format"),
    (lambda m: m.__setitem__("feature_spec", 999), "feature spec"),
    (lambda m: m["class"].__setitem__("qualname", "Impostor"), "provided here by"),
    (lambda m: m["parameters"]["params"].__setitem__("cop_kx", 2.0), "unknown field.*cop_kx.*valid: gains"),
    (lambda m: m["parameters"]["params"].__setitem__("cop_kv_s", "fast"), "expected a number"),
    (lambda m: m["parameters"].__setitem__("params_class", "OtherParams"), "installed balance takes BalanceParams"),
])
def test_incompatible_bundles_are_refused_with_a_reason(model, tmp_path, edit, needle):
    b = export_bundle("balance", tmp_path / "b.zip", model=model[0])
    bad = _rewrite(b, tmp_path / "bad.zip", edit_manifest=edit)
    with pytest.raises(BundleError, match=needle):
        import_bundle(bad, store=tmp_path / "store")


def test_bundle_with_other_param_values_imports_with_a_warning(model, tmp_path):
    b = export_bundle("balance", tmp_path / "b.zip", model=model[0])
    other = _rewrite(b, tmp_path / "other.zip",
                     edit_manifest=lambda m: m["parameters"]["params"].__setitem__("cop_kv_s", 0.5))
    _, _, warnings = import_bundle(other, store=tmp_path / "store")
    assert warnings == ["installed balance differs from the bundle's parameters: cop_kv_s"]


def test_not_a_bundle(tmp_path):
    junk = tmp_path / "x.zip"
    junk.write_text("hello")
    with pytest.raises(BundleError, match="not a zip"):
        read_bundle(junk)
    with zipfile.ZipFile(tmp_path / "y.zip", "w") as z:
        z.writestr("evil.py", "import os")
    with pytest.raises(BundleError, match="no bundle.json"):
        read_bundle(tmp_path / "y.zip")
