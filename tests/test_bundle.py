"""Controller bundles: round trip, and refusal of tampered, foreign or incompatible bundles."""

from __future__ import annotations

import json
import zipfile

import numpy as np
import pytest

from stuntman.bundle import BundleError, export_bundle, import_bundle, read_bundle
from stuntman.learn.classify import train_svm
from stuntman.learn.modelfile import load_model, save_model
from stuntman.sim.features import FEATURE_SPEC_VERSION, feature_names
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


def _one_line(e) -> str:
    msg = str(e.value)
    assert "\n" not in msg
    return msg


@pytest.mark.parametrize("field,value", [
    ("characters", "terminator2d"), ("characters", [1]), ("characters", []), ("characters", {"a": 1}),
    ("class", "stuntman.controllers.standing.balance.Balance"), ("class", {"module": 1, "qualname": "x"}),
    ("files", ["model.skops"]), ("files", {"model.skops": 5}), ("files", {"../evil": "0" * 64}),
    ("metadata", {"author": 5}), ("metadata", "Ada"), ("parameters", [1, 2]),
    ("feature_names", "q:waist"), ("feature_names", [1.5]), ("feature_spec", "1"), ("feature_spec", True),
    ("controller", 5), ("controller", "../../outside"), ("controller", None), ("package", ["stuntman"]),
    ("requires", 1.0), ("stuntman", {"v": 1}), ("model_metadata", 3), ("package", ""), ("package", "../x"),
    ("class", {"module": "", "qualname": ""}),
])
def test_manifest_fields_of_the_wrong_type_are_one_line_errors(model, tmp_path, field, value):
    b = export_bundle("balance", tmp_path / "b.zip", model=model[0])
    bad = _rewrite(b, tmp_path / "bad.zip", edit_manifest=lambda m: m.__setitem__(field, value))
    with pytest.raises(BundleError, match=field) as e:
        import_bundle(bad, store=tmp_path / "store")
    _one_line(e)
    assert not (tmp_path / "store").exists()
    assert not (tmp_path.parent / "outside").exists()


def test_a_missing_required_field_is_named(model, tmp_path):
    b = export_bundle("balance", tmp_path / "b.zip", model=model[0])
    bad = _rewrite(b, tmp_path / "bad.zip", edit_manifest=lambda m: m.pop("files"))
    with pytest.raises(BundleError, match="lacks the field 'files'"):
        read_bundle(bad)


def _understate(src, dst, member: str, stated: int):
    """Copy a zip, patching the local and central headers of ``member`` to claim ``stated`` bytes."""
    import struct

    data = bytearray(src.read_bytes())
    with zipfile.ZipFile(src) as z:
        info = z.getinfo(member)
    name = member.encode()
    lh = info.header_offset
    assert data[lh:lh + 4] == b"PK\x03\x04"
    struct.pack_into("<I", data, lh + 22, stated)  # local header: uncompressed size
    cd = data.rfind(b"PK\x01\x02")  # the central directory entries, searched from the end for the member's
    while cd >= 0 and data[cd + 46:cd + 46 + len(name)] != name:
        cd = data.rfind(b"PK\x01\x02", 0, cd)
    assert cd >= 0
    struct.pack_into("<I", data, cd + 24, stated)  # central directory: uncompressed size
    dst.write_bytes(bytes(data))
    return dst


def test_a_member_whose_header_understates_its_size_stops_at_the_limit(tmp_path):
    """A 64 MiB member claiming 10 bytes: refused with one line, without allocating its real size."""
    import hashlib
    import tracemalloc

    bomb = b"\0" * (64 * 1024 * 1024)
    manifest = json.loads(json.dumps({"format": "stuntman-bundle/1"}))
    src = tmp_path / "src.zip"
    with zipfile.ZipFile(src, "w", compression=zipfile.ZIP_DEFLATED) as z:
        z.writestr("bundle.json", json.dumps(manifest))
        z.writestr("model.skops", bomb)
    digest = hashlib.sha256(bomb).hexdigest()
    del bomb
    bad = _understate(src, tmp_path / "bad.zip", "model.skops", 10)
    tracemalloc.start()
    try:
        with pytest.raises(BundleError) as e:
            import_bundle(bad, store=tmp_path / "store")
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert "damaged" in _one_line(e) or "limit" in str(e.value)
    assert peak < 16 * 1024 * 1024, f"peak {peak / 2**20:.0f} MiB while reading a zip with a lying header"
    assert not (tmp_path / "store").exists()
    assert digest  # the real content was never needed


def test_a_crc_error_is_a_bundle_error(model, tmp_path):
    b = export_bundle("balance", tmp_path / "b.zip", model=model[0])
    stored = tmp_path / "stored.zip"
    with zipfile.ZipFile(b) as zin, zipfile.ZipFile(stored, "w", compression=zipfile.ZIP_STORED) as zout:
        for n in zin.namelist():
            zout.writestr(n, zin.read(n))
    data = bytearray(stored.read_bytes())
    with zipfile.ZipFile(stored) as z:
        info = z.getinfo("model.skops")
    start = info.header_offset + 30 + len(info.filename) + len(info.extra)
    data[start + info.compress_size // 2] ^= 0xFF  # one byte of the member's data
    stored.write_bytes(bytes(data))
    with pytest.raises(BundleError, match="damaged") as e:
        import_bundle(stored, store=tmp_path / "store")
    _one_line(e)
    assert not (tmp_path / "store").exists()


def test_export_refuses_a_model_for_another_character(model, tmp_path):
    from typer.testing import CliRunner

    from stuntman.cli import app

    with pytest.raises(BundleError, match="not 'skeleton3d'"):
        export_bundle("balance", tmp_path / "b.zip", model=model[0], character="skeleton3d")
    r = CliRunner().invoke(app, ["bundle", "export", "balance", str(tmp_path / "b.zip"), "--model", str(model[0]),
                                 "--character", "skeleton3d"])
    assert r.exit_code == 2 and r.stderr.startswith("error: ") and len(r.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "b.zip").exists()
    b = export_bundle("balance", tmp_path / "b.zip", model=model[0], character="terminator2d")
    assert read_bundle(b)[0]["characters"] == ["terminator2d"]


def test_reimport_replaces_atomically_and_a_store_that_is_a_file_is_refused(model, tmp_path):
    b = export_bundle("balance", tmp_path / "b.zip", model=model[0])
    dest, _, w1 = import_bundle(b, store=tmp_path / "store")
    dest2, _, w2 = import_bundle(b, store=tmp_path / "store")
    assert dest == dest2 and w1 == [] and any("replaced" in w for w in w2)
    assert sorted(p.name for p in (tmp_path / "store").iterdir()) == ["balance"]  # no temporaries left
    (tmp_path / "file").write_text("mine")
    with pytest.raises(BundleError, match="cannot write") as e:
        import_bundle(b, store=tmp_path / "file" / "store")
    _one_line(e)
    assert (tmp_path / "file").read_text() == "mine"
