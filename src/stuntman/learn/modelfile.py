"""Learned pre-condition model files (skops; never an unpickled file from elsewhere).

A model file holds a dict: ``{"format", "metadata", "model", "calibrated"}``. ``metadata`` records the
controller, the character, the feature spec (version and names), the sample counts, the accuracies, the
classifier kind and parameters, the training time, and the package versions. ``load_model`` only accepts
types from numpy, scipy and scikit-learn (skops' safe loading), and refuses a file made for another
controller, character or feature spec with a message that says which.
"""

from __future__ import annotations

from pathlib import Path

import skops.io as sio

from stuntman.learn.features import FEATURE_SPEC_VERSION, spec_mismatch_message

FORMAT = "stuntman-precondition/1"
_SAFE_PREFIXES = ("sklearn.", "numpy.", "scipy.", "builtins.")


class ModelFileError(ValueError):
    pass


def save_model(path: str | Path, trained, metadata: dict) -> Path:
    path = Path(path)
    obj = {"format": FORMAT, "metadata": dict(metadata), "model": trained.model, "calibrated": trained.calibrated}
    sio.dump(obj, path)
    return path


def load_model(path: str | Path, controller: str | None = None, character: str | None = None,
               feature_names: list[str] | None = None) -> dict:
    path = Path(path)
    if not path.is_file():
        raise ModelFileError(f"model file {str(path)!r} does not exist")
    try:
        untrusted = sio.get_untrusted_types(file=path)
    except Exception as e:  # noqa: BLE001 - any parse failure means: not a skops file
        raise ModelFileError(f"{path} is not a skops model file ({type(e).__name__}: {e})") from None
    unsafe = [t for t in untrusted if not t.startswith(_SAFE_PREFIXES)]
    if unsafe:
        raise ModelFileError(f"{path} contains types outside numpy/scipy/scikit-learn: {', '.join(unsafe)}; refused")
    obj = sio.load(path, trusted=untrusted)
    if not isinstance(obj, dict) or obj.get("format") != FORMAT:
        raise ModelFileError(f"{path} is not a stuntman pre-condition model (format {FORMAT} expected)")
    meta = obj["metadata"]
    checks = [("controller", controller), ("character", character)]
    for key, want in checks:
        if want is not None and meta.get(key) != want:
            raise ModelFileError(f"{path} was trained for {key} {meta.get(key)!r}, not {want!r}")
    if meta.get("feature_spec") != FEATURE_SPEC_VERSION:
        raise ModelFileError(spec_mismatch_message(f"model file {path}", meta.get("feature_spec")))
    if feature_names is not None and meta.get("feature_names") != list(feature_names):
        raise ModelFileError(f"{path} was trained on other features ({len(meta.get('feature_names', []))} names) "
                             f"than this character has ({len(feature_names)})")
    return obj
