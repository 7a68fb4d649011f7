"""Controller bundles: what a colleague needs to use a controller (paper: "exchange controllers").

A bundle is a zip file with

``bundle.json``   ``format`` (``stuntman-bundle/1``), ``controller``, ``characters``, ``class`` (module and
                  qualified name), ``package`` and ``requires`` (the distribution that provides the class and a
                  version specifier), ``stuntman`` (version specifier), ``parameters`` (the controller's
                  class settings and its module's named constants: gains, limits, poses), ``feature_spec`` and
                  ``feature_names`` when a learned pre-condition is included, ``metadata`` (author, version,
                  created, description), and ``files``: the SHA-256 of every other member.
``model.skops``   optional learned pre-condition (see ``stuntman.learn.modelfile``).
``policy.onnx``   the policy file of a learned-policy controller
                  (``stuntman.controllers.learned.policy_balance``), with the manifest field ``policy``
                  (character, skill, observation and action specs, provenance). On import it is loaded from
                  memory and checked (``stuntman.controllers.learned.policy_file``: ONNX, metadata for the
                  bundle's character) before anything is written; stored as
                  ``<store>/<controller>/policy.onnx``, it runs with ``policy_controller_class(path)``.

Importing never executes code from the file: the manifest is JSON, checked against ``MANIFEST_SCHEMA``
(field types) before anything else reads it; members are read with bounded memory (``stuntman.safezip``:
decompressed bytes counted as they stream, CRC errors refused); the model is checked against the model-file
allow-list and loaded from memory (``stuntman.learn.modelfile``); and the controller's code must already be
installed (the bundle names the package to install). A bundle whose members do not match their recorded
hashes (tampered or corrupted), made for a character or feature spec this installation does not have, or
requiring a package version that is not installed, is refused with the reason, as a ``BundleError`` with one
line.

``import_bundle`` writes into a temporary directory inside the store and renames it into place only after
everything is checked; on any failure nothing it wrote remains.
"""

from __future__ import annotations

import datetime
import hashlib
import inspect
import json
import os
import re
import shutil
import sys
import tempfile
import zipfile
from importlib import metadata
from pathlib import Path

import numpy as np
from packaging.specifiers import InvalidSpecifier, SpecifierSet
from packaging.version import Version

FORMAT = "stuntman-bundle/1"
MAX_MEMBER_BYTES = 200 * 1024 * 1024
MAX_BUNDLE_BYTES = 256 * 1024 * 1024  # decompressed, all members together
MAX_MANIFEST_BYTES = 16 * 1024 * 1024
MODEL_MEMBER = "model.skops"
POLICY_MEMBER = "policy.onnx"
_NAME_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.+-]{0,127}$")  # controller names, member names
_SHA256_RE = re.compile(r"^[0-9a-f]{64}$")
_DIST_RE = re.compile(r"^[A-Za-z0-9]([A-Za-z0-9._-]{0,126}[A-Za-z0-9])?$")  # PEP 508 distribution names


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
    """The controller's tunable data: its class settings and, for a controller that declares a params
    dataclass (``stuntman.control.params``), that class's name, the values it runs with here (its params
    file, else the defaults) and the params file's provenance (None: the defaults). A controller not yet
    converted to a params dataclass ships the UPPER_CASE constants of its module instead."""
    settings = {k: _jsonable(getattr(cls, k)) for k in ("weight", "time_budget_s", "eval_horizon_s", "characters")}
    if getattr(cls, "params_cls", None) is not None:
        from stuntman.control.params import params_path, read_params_file

        path = params_path(cls)
        prov = read_params_file(path, cls.params_cls)[1] if path.exists() else None
        return {"class": settings, "params_class": cls.params_cls.__name__,
                "params": cls.default_params().to_dict(), "provenance": prov}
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

    obj = None
    if model is not None:
        obj = load_model(model, controller=controller)
        model_char = obj["metadata"].get("character")
        if character is not None and model_char != character:
            raise BundleError(f"model {model} is for character {model_char!r}, not {character!r} (--character); "
                              "refused")
        character = model_char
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
    if obj is not None:
        meta = obj["metadata"]
        if meta.get("character") not in cls.characters:
            raise BundleError(f"model {model} is for character {meta.get('character')!r}, which {controller!r} "
                              "does not support")
        manifest["characters"] = [meta["character"]]
        manifest["feature_spec"] = meta["feature_spec"]
        manifest["feature_names"] = meta["feature_names"]
        manifest["model_metadata"] = {k: meta.get(k) for k in ("classifier", "n_train", "accuracy", "train_seconds")}
        members[MODEL_MEMBER] = Path(model).read_bytes()
    policy_path = getattr(cls, "policy_path", None)
    if policy_path is not None:  # a learned-policy controller: its policy file travels with it
        from stuntman.controllers.learned.policy_file import PolicyFileError, read_metadata

        try:
            pmeta = read_metadata(policy_path())
        except PolicyFileError as e:
            raise BundleError(f"{controller}'s policy file is refused: {e}") from None
        manifest["characters"] = [pmeta["character"]]
        manifest["policy"] = {"character": pmeta["character"], "skill": pmeta["skill"],
                              "observation": {k: pmeta["observation"].get(k) for k in ("spec", "feature_spec")},
                              "action": {k: pmeta["action"].get(k) for k in ("spec", "version")},
                              "provenance": pmeta["provenance"]}
        members[POLICY_MEMBER] = policy_path().read_bytes()
    manifest["files"] = {name: hashlib.sha256(data).hexdigest() for name, data in members.items()}
    path = Path(path)
    if path.is_dir():
        raise BundleError(f"{path} is a directory; give a bundle file name (e.g. {controller}.zip)")
    if not path.parent.is_dir():
        raise BundleError(f"cannot write {path}: {path.parent} is not a directory")
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        with zipfile.ZipFile(tmp, "w", compression=zipfile.ZIP_DEFLATED) as z:
            z.writestr("bundle.json", json.dumps(manifest, indent=2))
            for name, data in members.items():
                z.writestr(name, data)
        os.replace(tmp, path)
    except OSError as e:
        raise BundleError(f"cannot write {path}: {e.strerror or e}") from None
    finally:
        tmp.unlink(missing_ok=True)
    return path


# Manifest schema: field -> (required, check). Checks return None when the value is fine, else a short
# description of what was expected. Unknown fields are kept (a later format may add some).
def _is_str(v) -> bool:
    return isinstance(v, str)


def _str_list(v, nonempty=True) -> bool:
    return isinstance(v, list) and (bool(v) or not nonempty) and all(isinstance(x, str) for x in v)


def _str_dict(v, keys=()) -> bool:
    return isinstance(v, dict) and all(isinstance(v.get(k), str) for k in keys)


MANIFEST_SCHEMA: dict[str, tuple[bool, str, object]] = {
    "format": (True, "a string", _is_str),
    "controller": (True, "a controller name (letters, digits, _ . + -)", lambda v: _is_str(v) and bool(_NAME_RE.match(v))),
    "characters": (True, "a non-empty list of strings", _str_list),
    "class": (True, "an object with non-empty strings 'module' and 'qualname'",
              lambda v: _str_dict(v, ("module", "qualname")) and bool(v["module"]) and bool(v["qualname"])),
    "package": (True, "a distribution name", lambda v: _is_str(v) and bool(_DIST_RE.match(v))),
    "requires": (True, "a string (version specifier)", _is_str),
    "stuntman": (True, "a string (version specifier)", _is_str),
    "parameters": (True, "an object", lambda v: isinstance(v, dict)),
    "metadata": (True, "an object whose values author, version, created, description are strings",
                 lambda v: isinstance(v, dict) and all(isinstance(v.get(k, ""), str)
                                                       for k in ("author", "version", "created", "description"))),
    "files": (True, "an object mapping member names to SHA-256 hex digests",
              lambda v: isinstance(v, dict) and all(isinstance(k, str) and _NAME_RE.match(k) and k != "bundle.json"
                                                    and isinstance(d, str) and _SHA256_RE.match(d)
                                                    for k, d in v.items())),
    "feature_spec": (False, "an integer", lambda v: isinstance(v, int) and not isinstance(v, bool)),
    "feature_names": (False, "a non-empty list of strings", _str_list),
    "model_metadata": (False, "an object", lambda v: isinstance(v, dict)),
    "policy": (False, "an object with strings 'character' and 'skill'", lambda v: _str_dict(v, ("character", "skill"))),
}


def validate_manifest(manifest, where: str = "bundle") -> dict:
    """Check ``manifest`` against ``MANIFEST_SCHEMA``; raise BundleError naming the first bad field."""
    if not isinstance(manifest, dict):
        raise BundleError(f"{where}: bundle.json is not a JSON object")
    if manifest.get("format") != FORMAT:
        fmt = manifest.get("format")
        shown = repr(fmt)[:60] if isinstance(fmt, (str, int, float, type(None))) else type(fmt).__name__
        raise BundleError(f"{where}: unknown bundle format {shown}; this stuntman reads {FORMAT}")
    for field, (required, expected, ok) in MANIFEST_SCHEMA.items():
        if field not in manifest:
            if required:
                raise BundleError(f"{where}: bundle.json lacks the field {field!r}")
            continue
        if not ok(manifest[field]):
            raise BundleError(f"{where}: bundle.json field {field!r} must be {expected}; "
                              f"got {type(manifest[field]).__name__}")
    has_model = MODEL_MEMBER in manifest["files"]
    if has_model != ("feature_spec" in manifest and "feature_names" in manifest):
        raise BundleError(f"{where}: bundle.json must give feature_spec and feature_names exactly when it "
                          f"includes {MODEL_MEMBER}")
    if (POLICY_MEMBER in manifest["files"]) != ("policy" in manifest):
        raise BundleError(f"{where}: bundle.json must give 'policy' exactly when it includes {POLICY_MEMBER}")
    return manifest


def _member_name_ok(name: str) -> bool:
    return name == "bundle.json" or bool(_NAME_RE.match(name))


def read_bundle(path: str | Path) -> tuple[dict, dict[str, bytes]]:
    """Read and verify a bundle without executing anything from it; raises BundleError with one line."""
    from stuntman.safezip import ZipLimitError, read_members

    path = Path(path)
    if not path.is_file():
        raise BundleError(f"bundle {str(path)!r} does not exist" if not path.exists() else
                          f"bundle {str(path)!r} is not a file")
    try:
        with zipfile.ZipFile(path) as z:
            infos = z.infolist()
    except (zipfile.BadZipFile, zipfile.LargeZipFile, OSError, EOFError, ValueError):
        raise BundleError(f"{path} is not a stuntman bundle (not a zip file)") from None
    names = [i.filename for i in infos]
    if "bundle.json" not in names:
        raise BundleError(f"{path} is not a stuntman bundle (no bundle.json)")
    for info in infos:
        if not _member_name_ok(info.filename) or info.file_size > MAX_MEMBER_BYTES or \
                (info.filename == "bundle.json" and info.file_size > MAX_MANIFEST_BYTES):
            raise BundleError(f"{path} has an unexpected member {info.filename[:80]!r}; refused")
    try:
        data = read_members(path, MAX_MEMBER_BYTES, MAX_BUNDLE_BYTES, str(path))
    except ZipLimitError as e:
        raise BundleError(str(e)) from None
    if len(data["bundle.json"]) > MAX_MANIFEST_BYTES:
        raise BundleError(f"{path}: bundle.json is larger than {MAX_MANIFEST_BYTES} bytes; refused")
    try:
        manifest = json.loads(data["bundle.json"])
    except (ValueError, UnicodeDecodeError, RecursionError) as e:
        msg = (str(e).splitlines() or [type(e).__name__])[0][:120]
        raise BundleError(f"{path}: bundle.json is not valid JSON ({msg})") from None
    validate_manifest(manifest, str(path))
    files = manifest["files"]
    extra = sorted(set(names) - {"bundle.json"} - set(files))
    if extra:
        raise BundleError(f"{path} has members not listed in its manifest: {', '.join(extra)[:200]}; refused")
    members = {}
    for name, digest in files.items():
        if name not in data:
            raise BundleError(f"{path} is missing {name!r} listed in its manifest")
        if hashlib.sha256(data[name]).hexdigest() != digest:
            raise BundleError(f"{path}: {name} does not match its recorded SHA-256 (tampered or corrupted); refused")
        members[name] = data[name]
    return manifest, members


def check_compatible(manifest: dict) -> list[str]:
    """Raise BundleError if this installation cannot use the bundle; return warnings otherwise."""
    from stuntman.characters import KINDS
    from stuntman.controllers import registry as creg
    from stuntman.sim.features import FEATURE_SPEC_VERSION, spec_mismatch_message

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
    except (metadata.PackageNotFoundError, ValueError):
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
    # (a bundle made before the skill-family layout names the class by its module's former name)
    if (cls.__module__, cls.__qualname__) != creg.current_class_path(want.get("module"), want.get("qualname")):
        raise BundleError(f"controller {ctrl!r} is provided here by {cls.__module__}.{cls.__qualname__}, the bundle "
                          f"was made with {want.get('module')}.{want.get('qualname')}")
    if "feature_spec" in manifest and manifest["feature_spec"] != FEATURE_SPEC_VERSION:
        raise BundleError(spec_mismatch_message("bundle's learned pre-condition", manifest["feature_spec"]))
    warnings = []
    mine = parameters(cls)
    theirs = manifest.get("parameters", {})
    if "params_class" in mine or "params_class" in theirs:
        from stuntman.control.params import ParamsError

        if theirs.get("params_class") != mine.get("params_class"):
            if "params_class" in theirs:
                raise BundleError(f"bundle's parameters are a {theirs['params_class']}; installed {ctrl} takes "
                                  f"{mine.get('params_class') or 'no params dataclass'}")
            warnings.append(f"bundle predates {ctrl}'s {mine['params_class']}; its module constants are not compared")
        else:
            try:  # validated: only real fields, each of its declared type
                their_params = cls.params_cls.from_dict(theirs.get("params", {}), where="bundle parameters")
            except ParamsError as e:
                raise BundleError(str(e)) from None
            diff = sorted(their_params.diff(cls.default_params()))
            if diff:
                warnings.append(f"installed {ctrl} differs from the bundle's parameters: {', '.join(diff)}")
    for group in ("class", "module_constants"):
        diff = sorted(k for k in set(mine.get(group, {})) | set(theirs.get(group, {}))
                      if mine.get(group, {}).get(k) != theirs.get(group, {}).get(k))
        if diff:
            warnings.append(f"installed {ctrl} differs from the bundle's parameters: {', '.join(diff)}")
    return warnings


def _check_policy_member(path, manifest: dict, data: bytes) -> list[str]:
    """Load the bundle's policy file from memory for the bundle's character and skill (refused otherwise);
    warn if it differs from the installed controller's own policy file."""
    from stuntman.controllers import registry as creg
    from stuntman.controllers.learned.policy_file import PolicyFileError, load_policy_bytes
    from stuntman.sim.world import CharacterConfig, World

    pol = manifest["policy"]
    if manifest["characters"] != [pol["character"]]:
        raise BundleError(f"{path}: the manifest's characters {manifest['characters']} do not match its policy's "
                          f"{pol['character']!r}; refused")
    info = World([CharacterConfig(pol["character"])]).characters[0].info
    try:
        load_policy_bytes(data, f"{path}:{POLICY_MEMBER}", info, skill=pol["skill"])
    except PolicyFileError as e:
        raise BundleError(f"bundle's policy is refused: {e}") from None
    cls = creg.get_class(manifest["controller"], pol["character"])
    mine = getattr(cls, "policy_path", None)
    if mine is not None and mine().is_file() and hashlib.sha256(mine().read_bytes()).digest() != hashlib.sha256(data).digest():
        return [f"the bundle's policy file differs from the installed {manifest['controller']}'s; it is stored beside "
                "the manifest (run it with stuntman.controllers.learned.policy_balance.policy_controller_class)"]
    return []


def import_bundle(path: str | Path, store: str | Path | None = None) -> tuple[Path, dict, list[str]]:
    """Check a bundle and add it to the store as ``<store>/<controller>/`` (``bundle.json``, ``model.skops``).

    Everything is checked in memory first (manifest, hashes, compatibility, the model against the model-file
    allow-list and its metadata against the manifest); then the files are written into a temporary directory
    inside the store and renamed into place. On any failure nothing written remains. A bundle imported
    earlier for the same controller is replaced (said in the returned warnings)."""
    from stuntman.learn.modelfile import ModelFileError, load_model_bytes

    manifest, members = read_bundle(path)
    warnings = check_compatible(manifest)
    ctrl = manifest["controller"]
    if MODEL_MEMBER in members:
        try:
            obj = load_model_bytes(members[MODEL_MEMBER], f"{path}:{MODEL_MEMBER}", controller=ctrl,
                                   character=manifest["characters"][0], feature_names=manifest["feature_names"])
        except ModelFileError as e:
            raise BundleError(f"bundle's model is refused: {e}") from None
        if manifest["characters"] != [obj["metadata"]["character"]]:
            raise BundleError(f"{path}: the manifest's characters {manifest['characters']} do not match the model's "
                              f"{obj['metadata']['character']!r}; refused")
    if POLICY_MEMBER in members:
        warnings += _check_policy_member(path, manifest, members[POLICY_MEMBER])
    root = Path(store) if store is not None else store_dir()
    dest = root / ctrl
    created_root = not root.exists()
    tmp = None
    try:
        root.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".import-{ctrl}-", dir=root))
        (tmp / "bundle.json").write_text(json.dumps(manifest, indent=2))
        for name, data in members.items():
            (tmp / name).write_bytes(data)
        if dest.exists() or dest.is_symlink():
            if not dest.is_dir() or dest.is_symlink() or not (dest / "bundle.json").is_file():
                raise BundleError(f"{dest} exists and is not an imported bundle; move it away first")
            old = Path(tempfile.mkdtemp(prefix=f".replaced-{ctrl}-", dir=root))
            os.replace(dest, old / ctrl)
            os.replace(tmp, dest)
            shutil.rmtree(old, ignore_errors=True)
            warnings.append(f"replaced the bundle imported earlier into {dest}")
        else:
            os.replace(tmp, dest)
        tmp = None
    except OSError as e:
        raise BundleError(f"cannot write to the bundle store {root}: {e.strerror or e}") from None
    finally:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
            if created_root:
                try:
                    root.rmdir()
                except OSError:
                    pass
    return dest, manifest, warnings
