"""Controller bundles: what a colleague needs to use a controller (paper: "exchange controllers").

A bundle is a zip file with

``bundle.json``   ``format`` (``stuntman-bundle/1``), ``controller``, ``characters``, ``class`` (module and
                  qualified name), ``package`` and ``requires`` (the distribution that provides the class and a
                  version specifier), ``stuntman`` (version specifier), ``parameters`` (the controller's
                  class settings and its module's named constants: gains, limits, poses), ``feature_spec`` and
                  ``feature_names`` when a learned pre-condition is included, ``metadata`` (author, version,
                  created, description), and ``files``: the SHA-256 of every other member.
``model.skops``   optional learned pre-condition (see ``stuntman.learn.modelfile``).

Importing never executes code from the file: the manifest is JSON, the model is loaded with skops' safe
loader (numpy, scipy, scikit-learn types only), and the controller's code must already be installed (the
bundle names the package to install). A bundle whose members do not match their recorded hashes
(tampered or corrupted), made for a character or feature spec this installation does not have, or requiring a
package version that is not installed, is refused with the reason.
"""

from __future__ import annotations

import datetime
import hashlib
import inspect
import io
import json
import os
import sys
import zipfile
from importlib import metadata
from pathlib import Path

import numpy as np
from packaging.specifiers import InvalidSpecifier, SpecifierSet
from packaging.version import Version

FORMAT = "stuntman-bundle/1"
MAX_MEMBER_BYTES = 200 * 1024 * 1024


class BundleError(ValueError):
    pass


def store_dir() -> Path:
    """Where imported bundles live: $STUNTMAN_HOME/bundles (default ~/.stuntman/bundles)."""
    return Path(os.environ.get("STUNTMAN_HOME", Path.home() / ".stuntman")) / "bundles"


def _jsonable(v):
    if isinstance(v, (bool, int, float, str)) or v is None:
        return v
    if isinstance(v, (tuple, list)):
        out = [_jsonable(x) for x in v]
        return None if any(x is _SKIP for x in out) else out
    if isinstance(v, dict):
        out = {str(k): _jsonable(x) for k, x in v.items()}
        return None if any(x is _SKIP for x in out.values()) else out
    if isinstance(v, np.ndarray):
        return v.tolist()
    if hasattr(v, "__dataclass_fields__"):
        return {f: _jsonable(getattr(v, f)) for f in v.__dataclass_fields__}
    return _SKIP


_SKIP = object()


def parameters(cls) -> dict:
    """The controller's tunable data: class settings and the UPPER_CASE constants of its module."""
    mod = sys.modules[cls.__module__]
    consts = {}
    for k, v in vars(mod).items():
        if k.isupper() and not k.startswith("_"):
            j = _jsonable(v)
            if j is not _SKIP and j is not None:
                consts[k] = j
    settings = {k: _jsonable(getattr(cls, k)) for k in ("weight", "time_budget_s", "eval_horizon_s", "characters")}
    return {"class": settings, "module_constants": consts}


def _distribution_of(cls) -> tuple[str, str]:
    top = cls.__module__.split(".")[0]
    for dist in metadata.packages_distributions().get(top, []):
        return dist, metadata.version(dist)
    import stuntman

    return "stuntman", stuntman.__version__


def _compatible(version: str) -> str:
    v = Version(version)
    return f">={v.base_version},<{v.major}.{v.minor + 1}" if v.major == 0 else f">={v.base_version},<{v.major + 1}"


def export_bundle(controller: str, path: str | Path, model: str | Path | None = None, author: str = "",
                  version: str = "1.0", description: str | None = None, character: str | None = None) -> Path:
    from stuntman.controllers import registry as creg
    from stuntman.learn.modelfile import load_model

    import stuntman

    try:
        cls, _ = creg.lookup(controller, character)
    except KeyError as e:
        raise BundleError(e.args[0]) from None
    dist, dist_version = _distribution_of(cls)
    manifest = {
        "format": FORMAT, "controller": controller, "characters": list(cls.characters),
        "class": {"module": cls.__module__, "qualname": cls.__qualname__},
        "package": dist, "requires": _compatible(dist_version), "stuntman": _compatible(stuntman.__version__),
        "parameters": parameters(cls),
        "metadata": {"author": author, "version": version,
                     "created": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
                     "description": description or (inspect.getdoc(cls) or "").split("\n")[0]},
        "files": {},
    }
    members: dict[str, bytes] = {}
    if model is not None:
        obj = load_model(model, controller=controller)
        meta = obj["metadata"]
        if meta.get("character") not in cls.characters:
            raise BundleError(f"model {model} is for character {meta.get('character')!r}, which {controller!r} "
                              "does not support")
        manifest["characters"] = [meta["character"]]
        manifest["feature_spec"] = meta["feature_spec"]
        manifest["feature_names"] = meta["feature_names"]
        manifest["model_metadata"] = {k: meta.get(k) for k in ("classifier", "n_train", "accuracy", "train_seconds")}
        members["model.skops"] = Path(model).read_bytes()
    manifest["files"] = {name: hashlib.sha256(data).hexdigest() for name, data in members.items()}
    path = Path(path)
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED) as z:
        z.writestr("bundle.json", json.dumps(manifest, indent=2))
        for name, data in members.items():
            z.writestr(name, data)
    return path


def read_bundle(path: str | Path) -> tuple[dict, dict[str, bytes]]:
    """Read and verify a bundle without executing anything from it."""
    path = Path(path)
    if not path.is_file():
        raise BundleError(f"bundle {str(path)!r} does not exist")
    try:
        z = zipfile.ZipFile(path)
    except zipfile.BadZipFile:
        raise BundleError(f"{path} is not a stuntman bundle (not a zip file)") from None
    with z:
        names = z.namelist()
        if "bundle.json" not in names:
            raise BundleError(f"{path} is not a stuntman bundle (no bundle.json)")
        for info in z.infolist():
            if info.file_size > MAX_MEMBER_BYTES or "/" in info.filename or info.filename.startswith("."):
                raise BundleError(f"{path} has an unexpected member {info.filename!r}; refused")
        try:
            manifest = json.loads(z.read("bundle.json"))
        except (json.JSONDecodeError, UnicodeDecodeError) as e:
            raise BundleError(f"{path}: bundle.json is not valid JSON ({e})") from None
        if not isinstance(manifest, dict) or manifest.get("format") != FORMAT:
            raise BundleError(f"{path}: unknown bundle format {manifest.get('format') if isinstance(manifest, dict) else None!r}; "
                              f"this stuntman reads {FORMAT}")
        files = manifest.get("files", {})
        extra = sorted(set(names) - {"bundle.json"} - set(files))
        if extra:
            raise BundleError(f"{path} has members not listed in its manifest: {', '.join(extra)}; refused")
        members = {}
        for name, digest in files.items():
            if name not in names:
                raise BundleError(f"{path} is missing {name!r} listed in its manifest")
            data = z.read(name)
            if hashlib.sha256(data).hexdigest() != digest:
                raise BundleError(f"{path}: {name} does not match its recorded SHA-256 (tampered or corrupted); refused")
            members[name] = data
    return manifest, members


def check_compatible(manifest: dict) -> list[str]:
    """Raise BundleError if this installation cannot use the bundle; return warnings otherwise."""
    from stuntman.characters import KINDS
    from stuntman.controllers import registry as creg
    from stuntman.learn.features import FEATURE_SPEC_VERSION, spec_mismatch_message

    import stuntman

    ctrl = manifest.get("controller")
    unknown = [k for k in manifest.get("characters", []) if k not in KINDS]
    if unknown:
        raise BundleError(f"bundle is for character(s) {', '.join(unknown)}; this stuntman has: {', '.join(KINDS)}")
    try:
        if Version(stuntman.__version__) not in SpecifierSet(manifest.get("stuntman", "")):
            raise BundleError(f"bundle needs stuntman{manifest['stuntman']}; installed is {stuntman.__version__}")
        pkg, req = manifest["package"], SpecifierSet(manifest["requires"])
    except (KeyError, InvalidSpecifier) as e:
        raise BundleError(f"bundle manifest has a bad version requirement: {e}") from None
    try:
        have = metadata.version(pkg)
    except metadata.PackageNotFoundError:
        raise BundleError(f"bundle needs the package {pkg}{req} (pip install '{pkg}{req}'); it is not installed") from None
    if Version(have) not in req:
        raise BundleError(f"bundle needs {pkg}{req}; installed is {pkg} {have}")
    reg = creg.registry()
    if ctrl not in reg:
        raise BundleError(f"controller {ctrl!r} is not available (installed: {', '.join(sorted(reg))})")
    chars = manifest.get("characters") or [None]
    try:
        cls = creg.get_class(ctrl, chars[0])
    except KeyError as e:
        raise BundleError(e.args[0]) from None
    want = manifest.get("class", {})
    if (cls.__module__, cls.__qualname__) != (want.get("module"), want.get("qualname")):
        raise BundleError(f"controller {ctrl!r} is provided here by {cls.__module__}.{cls.__qualname__}, the bundle "
                          f"was made with {want.get('module')}.{want.get('qualname')}")
    if "feature_spec" in manifest and manifest["feature_spec"] != FEATURE_SPEC_VERSION:
        raise BundleError(spec_mismatch_message("bundle's learned pre-condition", manifest["feature_spec"]))
    warnings = []
    mine = parameters(cls)
    theirs = manifest.get("parameters", {})
    for group in ("class", "module_constants"):
        diff = sorted(k for k in set(mine.get(group, {})) | set(theirs.get(group, {}))
                      if mine.get(group, {}).get(k) != theirs.get(group, {}).get(k))
        if diff:
            warnings.append(f"installed {ctrl} differs from the bundle's parameters: {', '.join(diff)}")
    return warnings


def import_bundle(path: str | Path, store: str | Path | None = None) -> tuple[Path, dict, list[str]]:
    from stuntman.learn.modelfile import ModelFileError, load_model

    manifest, members = read_bundle(path)
    warnings = check_compatible(manifest)
    if "model.skops" in members:
        tmp = io.BytesIO(members["model.skops"])  # skops needs a file: write it to the store first
        dest_dir = Path(store or store_dir()) / manifest["controller"]
        dest_dir.mkdir(parents=True, exist_ok=True)
        model_path = dest_dir / "model.skops"
        model_path.write_bytes(tmp.getvalue())
        try:
            load_model(model_path, controller=manifest["controller"], character=manifest["characters"][0])
        except ModelFileError as e:
            model_path.unlink()
            raise BundleError(f"bundle's model is refused: {e}") from None
    dest = Path(store or store_dir()) / manifest["controller"]
    dest.mkdir(parents=True, exist_ok=True)
    (dest / "bundle.json").write_text(json.dumps(manifest, indent=2))
    return dest, manifest, warnings
