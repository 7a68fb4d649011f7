"""Learned pre-condition model files (skops; never an unpickled file from elsewhere).

A model file holds a dict: ``{"format", "metadata", "model", "calibrated"}``. ``metadata`` records the
controller, the character, the feature spec (version and names), the sample counts, the accuracies, the
classifier kind and parameters, whether a calibrated model is included, the training time, and the package
versions.

Loading a file from elsewhere runs nothing from it. ``load_model``

1. reads the zip with bounded memory (``stuntman.safezip``: sizes counted as they decompress, CRCs checked);
2. walks the whole skops schema *before* anything is constructed and refuses the file unless every node
   uses one of the loaders and one of the types in ``ALLOWED_TYPES``: exactly what stuntman's own model
   files contain (a scikit-learn ``Pipeline`` of ``StandardScaler`` and ``SVC``, its
   ``CalibratedClassifierCV``, numpy arrays and scalars, and the plain containers ``dict``, ``list``,
   ``tuple``, ``str``). No function, method, reduce (constructor call), partial or operator node and no type
   from ``builtins`` that can execute code or touch files is accepted;
3. loads the checked bytes with skops, trusting only that allow-list;
4. checks that the estimator is what the metadata says (classifier kind, feature count =
   ``len(feature_names)``, the calibrated model when the metadata says there is one, finite arrays), and
   that the file was made for the requested controller, character and feature spec.

Every refusal is a ``ModelFileError`` with a one-line message saying why.
"""

from __future__ import annotations

import io
import json
import os
from pathlib import Path

import numpy as np
import skops.io as sio

from stuntman.outpaths import nearest_existing, pseudo_filesystem
from stuntman.safezip import ZipLimitError, read_members, rebuild
from stuntman.sim.features import FEATURE_SPEC_VERSION, spec_mismatch_message

FORMAT = "stuntman-precondition/1"
MAX_MODEL_BYTES = 256 * 1024 * 1024  # decompressed, all members together (stuntman's models: a few MB)
MAX_SCHEMA_DEPTH = 200  # nesting of the schema; stuntman's files nest about 15 deep

# skops loader -> the fully qualified types it may build. Taken from the files that `stuntman learn train`
# writes (poly/rbf/linear SVMs, calibrated or not); see tests/test_security_models.py.
ALLOWED_TYPES: dict[str, frozenset[str]] = {
    "DictNode": frozenset({"builtins.dict"}),
    "ListNode": frozenset({"builtins.list"}),
    "TupleNode": frozenset({"builtins.tuple"}),
    # JsonNode content is parsed with json.loads (data only); its __class__ is informational
    "JsonNode": frozenset({"builtins.str", "builtins.int", "builtins.float", "builtins.bool", "builtins.NoneType",
                           "builtins.list", "builtins.dict"}),
    # TypeNode imports a type object: only the primitive key types of dicts
    "TypeNode": frozenset({"builtins.str", "builtins.int", "builtins.float", "builtins.bool"}),
    # NdArrayNode: np.load(allow_pickle=False), then the scalar type called on the array
    "NdArrayNode": frozenset({"numpy.ndarray", "numpy.float64", "numpy.float32", "numpy.int64", "numpy.int32",
                              "numpy.bool_"}),
    # ObjectNode: cls.__new__ and __setstate__ of these scikit-learn classes only
    "ObjectNode": frozenset({
        "sklearn.pipeline.Pipeline",
        "sklearn.preprocessing._data.StandardScaler",
        "sklearn.svm._classes.SVC",
        "sklearn.calibration.CalibratedClassifierCV",
        "sklearn.calibration._CalibratedClassifier",
        "sklearn.calibration._SigmoidCalibration",
        "sklearn.model_selection._split.StratifiedKFold",
    }),
}
_TYPELESS_LOADERS = frozenset({"CachedNode"})  # a reference to a node already checked
TRUSTED = sorted(set().union(*ALLOWED_TYPES.values()))
CLASSIFIERS = ("svm-poly", "svm-rbf", "svm-linear")


class ModelFileError(ValueError):
    pass




def check_model_out(path: str | Path, force: bool = False) -> Path:
    """Check, before any work, that a model file can be written at ``path``: not a directory, not an existing
    file unless ``force``, not under a pseudo filesystem (/proc, /sys, /dev) or under a regular file, and its
    nearest existing folder writable. Missing parent folders are fine (``save_model`` creates them).
    Raises ModelFileError with one line."""
    path = Path(path)
    resolved = Path(os.path.abspath(path))
    if pseudo_filesystem(resolved) is not None:
        raise ModelFileError(f"cannot write a model to {path}: it is under {resolved.parts[0]}{resolved.parts[1]}, "
                             "a system pseudo filesystem")
    if path.is_dir():
        raise ModelFileError(f"--out {path} is a directory; give a file name such as {path / 'model.skops'}")
    if path.exists() and not force:
        raise ModelFileError(f"{path} already exists; use --force to overwrite it or choose another --out")
    parent, problem = nearest_existing(resolved.parent)
    if problem == "file":
        raise ModelFileError(f"cannot write a model to {path}: {parent} is a file, not a folder")
    if problem is not None:
        raise ModelFileError(f"cannot write a model to {path}: {parent} is not writable")
    return path


def save_model(path: str | Path, trained, metadata: dict) -> Path:
    """Write the model file atomically (temporary file + rename), creating missing parent folders."""
    path = Path(path)
    meta = dict(metadata)
    meta.setdefault("calibrated", trained.calibrated is not None)
    obj = {"format": FORMAT, "metadata": meta, "model": trained.model, "calibrated": trained.calibrated}
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        sio.dump(obj, tmp)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def schema_types(schema) -> set[tuple[str, str]]:
    """Every (loader, module.class) in a skops schema; raises ModelFileError on a malformed node."""
    found: set[tuple[str, str]] = set()
    stack = [(schema, 0)]
    while stack:
        node, depth = stack.pop()
        if depth > MAX_SCHEMA_DEPTH:
            raise ModelFileError(f"its schema nests deeper than {MAX_SCHEMA_DEPTH} levels")
        if isinstance(node, list):
            stack.extend((x, depth + 1) for x in node)
        elif isinstance(node, dict):
            if any(k in node for k in ("__loader__", "__class__", "__module__")):
                loader, mod, cls = node.get("__loader__"), node.get("__module__"), node.get("__class__")
                if not isinstance(loader, str):
                    raise ModelFileError(f"its schema has a node without a loader ({str(mod)[:40]}.{str(cls)[:40]})")
                if loader in _TYPELESS_LOADERS:
                    found.add((loader, ""))
                else:
                    if not isinstance(mod, str) or not isinstance(cls, str):
                        raise ModelFileError(f"its schema has a {loader[:40]} node without a type")
                    found.add((loader, f"{mod}.{cls}"))
            stack.extend((v, depth + 1) for v in node.values())
    return found


def refused_types(found: set[tuple[str, str]]) -> list[str]:
    """The entries of ``found`` outside the allow-list, as 'type (loader)'."""
    bad = []
    for loader, name in sorted(found):
        if loader in _TYPELESS_LOADERS:
            continue
        if name not in ALLOWED_TYPES.get(loader, ()):
            bad.append(f"{name[:80]} ({loader[:40]})")
    return bad


def _read_checked(source: Path | io.BytesIO, path: str) -> bytes:
    """The model file's members, size-bounded and CRC-checked, type-checked, as a clean zip for skops."""
    try:
        members = read_members(source, MAX_MODEL_BYTES, MAX_MODEL_BYTES, path)
    except ZipLimitError as e:
        raise ModelFileError(f"{path} is not a skops model file: {e}") from None
    if "schema.json" not in members:
        raise ModelFileError(f"{path} is not a skops model file (no schema.json)")
    try:
        schema = json.loads(members["schema.json"])
    except (json.JSONDecodeError, UnicodeDecodeError, RecursionError) as e:
        raise ModelFileError(f"{path} is not a skops model file (schema.json: {type(e).__name__})") from None
    try:
        bad = refused_types(schema_types(schema))
    except ModelFileError as e:
        raise ModelFileError(f"{path}: {e}; refused") from None
    if bad:
        shown = ", ".join(bad[:6]) + (f" and {len(bad) - 6} more" if len(bad) > 6 else "")
        raise ModelFileError(f"{path} contains types a stuntman model file never holds: {shown}; refused "
                             "(nothing from it was run)")
    return rebuild(members)


def _estimator_problem(obj: dict) -> str | None:
    """What is wrong with the loaded estimator given its metadata, or None."""
    from sklearn.calibration import CalibratedClassifierCV
    from sklearn.pipeline import Pipeline
    from sklearn.preprocessing import StandardScaler
    from sklearn.svm import SVC

    meta = obj["metadata"]
    names = meta.get("feature_names")
    if not isinstance(names, list) or not all(isinstance(n, str) for n in names) or not names:
        return "metadata feature_names is not a list of names"
    kind = meta.get("classifier")
    if kind not in CLASSIFIERS:
        return f"metadata classifier {str(kind)[:40]!r} is not one of {', '.join(CLASSIFIERS)}"
    model = obj.get("model")
    if not isinstance(model, Pipeline):
        return f"the model is a {type(model).__name__}, not a scikit-learn Pipeline"
    try:
        steps = dict(model.steps)
    except (TypeError, ValueError):
        return "the pipeline's steps are malformed"
    scaler, svc = steps.get("scale"), steps.get("svc")
    if not isinstance(scaler, StandardScaler) or not isinstance(svc, SVC) or len(steps) != 2:
        return "the pipeline is not StandardScaler + SVC"
    if svc.kernel != kind.removeprefix("svm-"):
        return f"the SVC's kernel is {str(svc.kernel)[:20]!r}, the metadata says {kind}"
    n = len(names)
    try:
        arrays = {"scaler mean": scaler.mean_, "scaler scale": scaler.scale_, "support vectors": svc.support_vectors_,
                  "dual coefficients": svc.dual_coef_, "intercept": svc.intercept_}
        arrays = {k: np.asarray(v) for k, v in arrays.items()}
        classes = [int(c) for c in svc.classes_]
        float(svc._gamma), float(svc.coef0), int(svc.degree)
    except (AttributeError, TypeError, ValueError):
        return "the estimator is not fitted (attributes missing)"
    if arrays["scaler mean"].shape != (n,) or arrays["scaler scale"].shape != (n,):
        return f"the scaler has {arrays['scaler mean'].shape} features, the metadata names {n}"
    if getattr(scaler, "n_features_in_", n) != n or getattr(svc, "n_features_in_", n) != n:
        return f"the estimator takes {getattr(svc, 'n_features_in_', '?')} features, the metadata names {n}"
    sv = arrays["support vectors"]
    if sv.ndim != 2 or sv.shape[1] != n or sv.shape[0] == 0:
        return f"the support vectors have shape {sv.shape}, not (k, {n})"
    if arrays["dual coefficients"].shape != (1, sv.shape[0]) or arrays["intercept"].shape != (1,):
        return "the SVC's coefficients do not match its support vectors (not a binary SVC)"
    if sorted(classes) != [-1, 1]:
        return f"the classes are {classes[:4]}, not -1/+1"
    if not all(np.all(np.isfinite(a.astype(float))) for a in arrays.values()) or np.any(arrays["scaler scale"] == 0):
        return "the estimator holds non-finite numbers"
    cal = obj.get("calibrated")
    want_cal = meta.get("calibrated")
    if want_cal is not None and not isinstance(want_cal, bool):
        return "metadata calibrated is not true/false"
    if want_cal and cal is None:
        return "the metadata says a calibrated model is included, the file has none"
    if want_cal is False and cal is not None:
        return "the file holds a calibrated model the metadata does not mention"
    if cal is not None:
        if not isinstance(cal, CalibratedClassifierCV) or not getattr(cal, "calibrated_classifiers_", None):
            return "the calibrated model is not a fitted CalibratedClassifierCV"
        if getattr(cal, "n_features_in_", n) != n:
            return f"the calibrated model takes {cal.n_features_in_} features, the metadata names {n}"
    return None


def load_model(path: str | Path, controller: str | None = None, character: str | None = None,
               feature_names: list[str] | None = None) -> dict:
    """Load and check a model file (see the module docstring); raises ModelFileError with one line."""
    path = Path(path)
    if not path.is_file():
        raise ModelFileError(f"model file {str(path)!r} " + ("is not a regular file" if path.exists() else "does not exist"))
    return _load(path, str(path), controller, character, feature_names)


def load_model_bytes(data: bytes, label: str = "model", controller: str | None = None, character: str | None = None,
                     feature_names: list[str] | None = None) -> dict:
    """``load_model`` for bytes held in memory (a bundle's member): written nowhere, checked the same way."""
    return _load(io.BytesIO(data), label, controller, character, feature_names)


def _load(source, path: str, controller, character, feature_names) -> dict:
    data = _read_checked(source, path)
    try:
        obj = sio.loads(data, trusted=TRUSTED)
    except Exception as e:  # noqa: BLE001 - whatever skops or sklearn raise on a checked but malformed file
        msg = (str(e).splitlines() or [""])[0][:200]
        raise ModelFileError(f"{path} could not be loaded as a stuntman model ({type(e).__name__}: {msg})") from None
    if not isinstance(obj, dict) or obj.get("format") != FORMAT or not isinstance(obj.get("metadata"), dict):
        raise ModelFileError(f"{path} is not a stuntman pre-condition model (format {FORMAT} expected)")
    meta = obj["metadata"]
    checks = [("controller", controller), ("character", character)]
    for key, want in checks:
        if want is not None and meta.get(key) != want:
            raise ModelFileError(f"{path} was trained for {key} {meta.get(key)!r}, not {want!r}")
    if meta.get("feature_spec") != FEATURE_SPEC_VERSION:
        raise ModelFileError(spec_mismatch_message(f"model file {path}", meta.get("feature_spec")))
    problem = _estimator_problem(obj)
    if problem is not None:
        raise ModelFileError(f"{path}: the estimator does not match its metadata ({problem}); refused")
    if feature_names is not None and meta.get("feature_names") != list(feature_names):
        raise ModelFileError(f"{path} was trained on other features ({len(meta.get('feature_names', []))} names) "
                             f"than this character has ({len(feature_names)})")
    return obj
