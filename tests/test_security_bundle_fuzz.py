"""Fuzzing bundle import (issue 12): random JSON values for each manifest field, random extra members with
random names and sizes, random hashes. Whatever the bundle holds, ``import_bundle`` either imports it or
raises ``BundleError`` with one line: never another exception, and never a file written outside the store."""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
import zipfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from stuntman.bundle import MANIFEST_SCHEMA, BundleError, export_bundle, import_bundle, read_bundle
from stuntman.learn.classify import train_svm
from stuntman.learn.modelfile import save_model
from stuntman.sim.features import FEATURE_SPEC_VERSION, feature_names
from stuntman.sim.world import CharacterConfig, World

FUZZ_EXAMPLES = 60

json_values = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats(allow_nan=True, allow_infinity=True) | st.text(max_size=20),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=10), inner, max_size=4),
    max_leaves=12)
tricky = st.sampled_from(["", " ", "..", "/etc", "balance", "terminator2d", "skeleton3d", ["terminator2d"],
                          ["skeleton3d"], {"module": "", "qualname": ""}, ">=0", "==", "\x00", {}, [], 0, -1, 2**70])
member_names = st.one_of(
    st.sampled_from(["model.skops", "bundle.json", "../evil", "/abs", "a/b", ".hidden", "x.py", "..", "ok.bin",
                     "C:\\evil", "model.skops/"]),
    st.text(alphabet="abc./\\-_:", min_size=1, max_size=12))


@pytest.fixture(scope="module")
def base(tmp_path_factory):
    """A valid bundle's manifest and members (with a real model), as the fuzzer's starting point."""
    d = tmp_path_factory.mktemp("fuzzbase")
    names = feature_names(World([CharacterConfig("terminator2d")]).characters[0].info)
    rng = np.random.default_rng(0)
    X = rng.normal(size=(40, len(names)))
    y = np.where(X[:, 0] > 0, 1, -1)
    svm = train_svm(X, y, "linear", calibrate=False)
    model = save_model(d / "m.skops", svm, {"controller": "balance", "character": "terminator2d",
                                             "feature_spec": FEATURE_SPEC_VERSION, "feature_names": names,
                                             "classifier": svm.kind, "n_train": 40})
    manifest, members = read_bundle(export_bundle("balance", d / "b.zip", model=model))
    return manifest, members


def _tree(root: Path) -> set[str]:
    return {str(p.relative_to(root)) for p in root.rglob("*")}


@settings(max_examples=FUZZ_EXAMPLES, deadline=None, database=None, suppress_health_check=[HealthCheck.function_scoped_fixture,
                                                                           HealthCheck.too_slow])
@given(edits=st.dictionaries(st.sampled_from(sorted(MANIFEST_SCHEMA) + ["extra"]),
                             st.one_of(st.just("<delete>"), json_values, tricky), max_size=4),
       extra=st.lists(st.tuples(member_names, st.integers(0, 5000), st.booleans()), max_size=3),
       whole=st.one_of(st.none(), json_values),
       fix_hashes=st.booleans())
def test_fuzzed_bundles_import_or_give_one_bundle_error(base, edits, extra, whole, fix_hashes):
    manifest0, members0 = base
    with tempfile.TemporaryDirectory(prefix="stuntman-fuzz-") as td:
        root = Path(td)
        manifest = json.loads(json.dumps(manifest0))
        for field, value in edits.items():
            if value == "<delete>":
                manifest.pop(field, None)
            else:
                manifest[field] = value
        if whole is not None:  # sometimes the manifest is not even an object
            manifest = whole
        members = dict(members0)
        for name, size, listed in extra:
            data = os.urandom(size)
            members[name] = data
            if listed and fix_hashes and isinstance(manifest, dict) and isinstance(manifest.get("files"), dict):
                manifest["files"][name] = hashlib.sha256(data).hexdigest()
        path = root / "fuzz.zip"
        with zipfile.ZipFile(path, "w") as z:
            z.writestr("bundle.json", json.dumps(manifest))
            for name, data in members.items():
                if name != "bundle.json":
                    z.writestr(name, data)
        store = root / "home" / "bundles"
        before = _tree(root)
        try:
            import_bundle(path, store=store)
        except BundleError as e:
            assert "\n" not in str(e) and str(e)
            assert not store.exists() or not any(store.iterdir()), _tree(store)
        written = _tree(root) - before
        assert all(w.startswith(os.path.join("home", "bundles")) or w == "home" for w in written), written
        assert not (root.parent / "evil").exists()
