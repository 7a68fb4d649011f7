"""Model files from elsewhere cannot run code (issue 12.1).

Each payload is a genuine stuntman model file with one extra node whose construction would create a marker
file: ``builtins.exec``/``eval``/``open`` and ``os.system``/``subprocess.call``/``Popen`` through skops
reduce nodes, and ``builtins.getattr`` reaching ``os.system`` through a dict's key types. The first test
proves the payloads are live (loaded with skops' trust of whatever the file lists, they do create the
marker); the others assert that through every entry point (``load_model``, ``run --learned``,
``bundle export --model``, ``bundle import``) the marker never appears, the refusal is one ``error:`` line
with exit code 2, and ``bundle import`` leaves nothing in the store.
"""

from __future__ import annotations

import hashlib
import json
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest
import skops.io as sio
from typer.testing import CliRunner

from stuntman.bundle import BundleError, export_bundle, import_bundle
from stuntman.cli import app
from stuntman.learn.classify import train_svm
from stuntman.learn.modelfile import ALLOWED_TYPES, ModelFileError, load_model, save_model, schema_types
from stuntman.sim.features import FEATURE_SPEC_VERSION, feature_names
from stuntman.sim.world import CharacterConfig, World

CTRL, KIND = "balance", "terminator2d"
POPEN_GRACE_S = 0.5  # Popen runs its child asynchronously: wait this long before looking for the marker


def _json(v) -> dict:
    return {"__class__": "str", "__module__": "builtins", "__loader__": "JsonNode", "content": json.dumps(v),
            "is_json": True}


def _tuple(*items) -> dict:
    return {"__class__": "tuple", "__module__": "builtins", "__loader__": "TupleNode", "content": list(items)}


def _list(*items) -> dict:
    return {"__class__": "list", "__module__": "builtins", "__loader__": "ListNode", "content": list(items)}


def _type(module: str, name: str) -> dict:
    return {"__class__": name, "__module__": module, "__loader__": "TypeNode"}


def _reduce(module: str, name: str, args: dict) -> dict:
    return {"__class__": name, "__module__": module, "__loader__": "ConstructorFromReduceNode", "content": args}


def _payloads(marker: Path) -> dict[str, tuple[str, dict]]:
    """name -> (dict key, node) or ("key-type", node) for the getattr chain."""
    write = f"open({str(marker)!r}, 'w').write('pwned')"
    touch = f"touch {marker}"
    return {
        "exec": ("x", _reduce("builtins", "exec", _tuple(_json(write)))),
        "eval": ("x", _reduce("builtins", "eval", _tuple(_json(write)))),
        "open-write": ("x", _reduce("builtins", "open", _tuple(_json(str(marker)), _json("w")))),
        # getattr(sklearn.os, "system") as a dict key type: DictNode calls key_type(key) = os.system(touch)
        "getattr": (touch, {"key_type": _reduce("builtins", "getattr", _tuple(_type("sklearn", "os"),
                                                                             _json("system")))}),
        "os.system": ("x", _reduce("os", "system", _tuple(_json(touch)))),
        "subprocess.call": ("x", _reduce("subprocess", "call", _tuple(_list(_json("touch"), _json(str(marker)))))),
        "subprocess.Popen": ("x", _reduce("subprocess", "Popen", _tuple(_list(_json("touch"), _json(str(marker)))))),
    }


PAYLOADS = list(_payloads(Path("/unused")))


@pytest.fixture(scope="module")
def good_model(tmp_path_factory) -> Path:
    info = World([CharacterConfig(KIND)]).characters[0].info
    names = feature_names(info)
    rng = np.random.default_rng(0)
    X = rng.normal(size=(60, len(names)))
    y = np.where(X[:, 0] > 0, 1, -1)
    svm = train_svm(X, y, "linear", calibrate=False)
    path = tmp_path_factory.mktemp("good") / "balance.skops"
    save_model(path, svm, {"controller": CTRL, "character": KIND, "feature_spec": FEATURE_SPEC_VERSION,
                           "feature_names": names, "classifier": svm.kind, "n_train": 60})
    return path


def _craft(good: Path, dst: Path, payload: str, marker: Path) -> Path:
    """A copy of ``good`` whose top-level dict carries the payload node."""
    key, node = _payloads(marker)[payload]
    with zipfile.ZipFile(good) as zin:
        members = {n: zin.read(n) for n in zin.namelist()}
    schema = json.loads(members["schema.json"])
    if "key_type" in node:
        schema["content"][key] = _json(0)
        schema["key_types"]["content"].append(node["key_type"])
    else:
        schema["content"][key] = node
        schema["key_types"]["content"].append(_type("builtins", "str"))
    members["schema.json"] = json.dumps(schema).encode()
    with zipfile.ZipFile(dst, "w") as zout:
        for n, data in members.items():
            zout.writestr(n, data)
    return dst


def _marker_appears(marker: Path, payload: str) -> bool:
    if payload == "subprocess.Popen":
        time.sleep(POPEN_GRACE_S)
    return marker.exists()


def _one_error_line(stderr: str) -> None:
    lines = [ln for ln in stderr.strip().splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), stderr
    assert "Traceback" not in stderr


@pytest.mark.parametrize("payload", PAYLOADS)
def test_payloads_are_live_under_trust_of_what_the_file_lists(good_model, tmp_path, payload):
    """Sanity of the test itself: loaded the way a prefix/list trust would (trusting the file's own list),
    each payload really runs and creates its marker, so the tests below can fail."""
    marker = tmp_path / "marker"
    evil = _craft(good_model, tmp_path / "evil.skops", payload, marker)
    try:
        sio.load(evil, trusted=sio.get_untrusted_types(file=evil))
    except Exception:  # noqa: BLE001 - the payload ran; what it returns does not matter
        pass
    assert _marker_appears(marker, payload)


def test_the_allow_list_covers_the_files_stuntman_writes(good_model, tmp_path):
    """Every loader and type in a real model file (here uncalibrated; test_learn trains calibrated ones) is
    in ALLOWED_TYPES, and nothing in the allow-list can execute: no function, reduce or method loaders."""
    with zipfile.ZipFile(good_model) as z:
        found = schema_types(json.loads(z.read("schema.json")))
    for loader, name in found:
        assert loader == "CachedNode" or name in ALLOWED_TYPES[loader]
    assert not {"FunctionNode", "ConstructorFromReduceNode", "MethodNode", "PartialNode",
                "OperatorFuncNode"} & set(ALLOWED_TYPES)
    dangerous = {"exec", "eval", "open", "getattr", "compile", "__import__", "setattr", "input", "breakpoint"}
    assert not any(t.startswith("builtins.") and t.split(".", 1)[1] in dangerous
                   for types in ALLOWED_TYPES.values() for t in types)
    assert not any(t.split(".")[0] in {"os", "subprocess", "functools", "operator", "importlib", "sys", "shutil"}
                   for types in ALLOWED_TYPES.values() for t in types)


@pytest.mark.parametrize("payload", PAYLOADS)
def test_load_model_refuses_without_running_it(good_model, tmp_path, payload):
    marker = tmp_path / "marker"
    evil = _craft(good_model, tmp_path / "evil.skops", payload, marker)
    with pytest.raises(ModelFileError, match="refused") as e:
        load_model(evil, controller=CTRL, character=KIND)
    assert "\n" not in str(e.value)
    assert not _marker_appears(marker, payload)


@pytest.mark.parametrize("payload", PAYLOADS)
def test_run_learned_refuses_without_running_it(good_model, tmp_path, payload):
    marker = tmp_path / "marker"
    models = tmp_path / "models"
    models.mkdir()
    _craft(good_model, models / f"{CTRL}-{KIND}.skops", payload, marker)
    r = CliRunner().invoke(app, ["run", "stand-2d", "--duration", "0.1", "--out", str(tmp_path / "run"),
                                 "--learned", str(models)])
    assert r.exit_code == 2, r.output
    _one_error_line(r.stderr)
    assert not _marker_appears(marker, payload)
    assert not (tmp_path / "run").exists()  # refused before anything was written


@pytest.mark.parametrize("payload", PAYLOADS)
def test_bundle_export_refuses_without_running_it(good_model, tmp_path, payload):
    marker = tmp_path / "marker"
    evil = _craft(good_model, tmp_path / "evil.skops", payload, marker)
    r = CliRunner().invoke(app, ["bundle", "export", CTRL, str(tmp_path / "b.zip"), "--model", str(evil)])
    assert r.exit_code == 2, r.output
    _one_error_line(r.stderr)
    assert not _marker_appears(marker, payload)
    assert not (tmp_path / "b.zip").exists()


def _evil_bundle(good_model: Path, tmp_path: Path, payload: str, marker: Path) -> Path:
    """A bundle made by export, its model swapped for the payload and its hash updated to match."""
    good = export_bundle(CTRL, tmp_path / "good.zip", model=good_model)
    evil_model = _craft(good_model, tmp_path / "evil.skops", payload, marker).read_bytes()
    with zipfile.ZipFile(good) as zin:
        manifest = json.loads(zin.read("bundle.json"))
    manifest["files"]["model.skops"] = hashlib.sha256(evil_model).hexdigest()
    dst = tmp_path / "evil.zip"
    with zipfile.ZipFile(dst, "w") as zout:
        zout.writestr("bundle.json", json.dumps(manifest))
        zout.writestr("model.skops", evil_model)
    return dst


@pytest.mark.parametrize("payload", PAYLOADS)
def test_bundle_import_refuses_and_leaves_nothing_in_the_store(good_model, tmp_path, payload):
    marker = tmp_path / "marker"
    evil = _evil_bundle(good_model, tmp_path, payload, marker)
    home = tmp_path / "home"
    r = CliRunner().invoke(app, ["bundle", "import", str(evil)], env={"STUNTMAN_HOME": str(home)})
    assert r.exit_code == 2, r.output
    _one_error_line(r.stderr)
    assert "refused" in r.stderr
    assert not _marker_appears(marker, payload)
    assert not home.exists() or not any(home.rglob("*")), sorted(home.rglob("*"))
    with pytest.raises(BundleError):  # the library entry point, with an existing store
        (home / "bundles").mkdir(parents=True)
        import_bundle(evil, store=home / "bundles")
    assert not _marker_appears(marker, payload)
    assert not any((home / "bundles").iterdir())


@pytest.mark.parametrize("kernel", ["poly", "rbf", "linear"])
def test_calibrated_models_of_every_kernel_load(tmp_path, kernel):
    """What `stuntman learn train` writes (a calibrated SVM of any kernel) passes the allow-list."""
    names = feature_names(World([CharacterConfig(KIND)]).characters[0].info)
    rng = np.random.default_rng(2)
    X = rng.normal(size=(60, len(names)))
    y = np.where(X[:, 0] + 0.3 * X[:, 1] > 0, 1, -1)
    svm = train_svm(X, y, kernel, calibrate=True)
    path = save_model(tmp_path / "m.skops", svm, {"controller": CTRL, "character": KIND,
                                                  "feature_spec": FEATURE_SPEC_VERSION, "feature_names": names,
                                                  "classifier": svm.kind, "n_train": 60})
    obj = load_model(path, controller=CTRL, character=KIND, feature_names=names)
    assert obj["metadata"]["calibrated"] is True
    assert np.array_equal(obj["calibrated"].predict(X), svm.calibrated.predict(X))


def _with_meta(good: Path, dst: Path, edit) -> Path:
    """A copy of ``good`` whose metadata (only) is edited and re-saved through skops."""
    obj = load_model(good)
    meta = dict(obj["metadata"])
    edit(meta)
    sio.dump({**obj, "metadata": meta}, dst)
    return dst


@pytest.mark.parametrize("edit,needle", [
    (lambda m: m.__setitem__("feature_names", m["feature_names"] + ["q:extra"]), "features"),
    (lambda m: m.__setitem__("feature_names", m["feature_names"][:-1]), "features"),
    (lambda m: m.__setitem__("classifier", "svm-poly"), "kernel"),
    (lambda m: m.__setitem__("classifier", "nn"), "classifier"),
    (lambda m: m.__setitem__("calibrated", True), "calibrated"),
    (lambda m: m.__setitem__("feature_names", "q:all"), "feature_names"),
])
def test_metadata_that_does_not_match_the_estimator_is_refused(good_model, tmp_path, edit, needle):
    bad = _with_meta(good_model, tmp_path / "bad.skops", edit)
    with pytest.raises(ModelFileError, match="does not match its metadata") as e:
        load_model(bad, controller=CTRL, character=KIND)
    assert needle in str(e.value) and "\n" not in str(e.value)
    r = CliRunner().invoke(app, ["bundle", "export", CTRL, str(tmp_path / "b.zip"), "--model", str(bad)])
    assert r.exit_code == 2 and "does not match its metadata" in r.stderr
