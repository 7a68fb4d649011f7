"""Sampling controller outcomes at scale (paper 4.2.2), written to disk in chunks as they are made.

A dataset is a directory:

``dataset.json``          the manifest: controller, character, feature spec version and names, perturbation
                          bounds, seed, n, chunk size, package versions, and ``chunks``: for every complete
                          chunk its size in bytes and SHA-256 (rewritten atomically after each chunk). A run
                          with the same directory and different arguments is refused.
``chunk_NNNNN.npz``       episodes ``[k * chunk_size, (k + 1) * chunk_size)``: ``index`` (int64), ``X``
                          (float64, features at hand-over), ``y`` (+1 success / -1 failure), ``t_handover``,
                          ``duration`` (s of controller time until the label was known), ``push_n``,
                          ``push_dir_deg``, ``audit_clean``, and the body and floor of each episode:
                          ``height_m``, ``mass_kg``, ``sex``, ``friction``; written atomically (temporary
                          file + rename).

With ``vary`` (a ``learn.variation.BodyFloorDistribution``, recorded in the manifest as ``vary``) episode
``i`` draws its body and floor from its own stream too (``variation.body_stream``).

Episode ``i`` draws all its randomness from ``SeedSequence(seed).spawn(n)[i]``, so which worker runs it and
in what order does not matter: a run that is killed and started again with the same arguments skips the
complete chunks, makes the missing ones, and ends with the same dataset an uninterrupted run makes.

A chunk is complete when ``dataset.json`` records it; ``load`` verifies every chunk's size and hash (a truncated
or damaged chunk is a one-line ``DatasetError``, and the same ``sample`` command remakes it). Datasets made
before chunks carried hashes load with a warning saying they cannot be verified; resuming such a dataset
checks its chunks by reading them and records their hashes.

Execution: a local process pool by default (``workers``), whose workers exit by themselves when the
sampling process dies (``_watch_parent``: ``kill -9`` leaves no orphans running); ``ray="auto"`` or an
address runs the same chunks as Ray tasks on a cluster (Ray must be installed; nothing else changes).
"""

from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import hashlib
import json
import os
import platform
import threading
import time
import zipfile
from pathlib import Path

import numpy as np

from stuntman.learn.episode import PerturbationBounds, run_stream_episode
from stuntman.outpaths import pseudo_filesystem
from stuntman.sim.features import FEATURE_SPEC_VERSION, feature_names, spec_mismatch_message

DEFAULT_CHUNK = 50
PARENT_POLL_S = 0.5  # how often a pool worker checks that the sampling process is still alive
CHUNK_ARRAYS = ("index", "X", "y", "t_handover", "duration", "push_n", "push_dir_deg", "audit_clean", "height_m",
                "mass_kg", "sex", "friction")
# The paper's process with bounds wide enough that both success and failure occur for most controllers.
DEFAULT_SAMPLING_BOUNDS = PerturbationBounds(force_max_n=150.0, duration_s=0.3, target_offset_rad=0.08)


class DatasetError(ValueError):
    pass


def _versions() -> dict:
    import mujoco
    import sklearn

    import stuntman

    return {"stuntman": stuntman.__version__, "mujoco": mujoco.__version__, "numpy": np.__version__,
            "scikit-learn": sklearn.__version__, "python": platform.python_version()}


def controller_digest(cls) -> str:
    """SHA-256 of what the sampled controller's behaviour depends on besides its code: its params (the params
    file's values or the defaults; ``control.params``) and, for a learned policy, the policy file's bytes. A
    dataset made with other params or another policy is not resumed into (its episodes would mix two
    controllers)."""
    from stuntman.control.params import load_default

    h = hashlib.sha256()
    if getattr(cls, "params_cls", None) is not None:
        h.update(load_default(cls).to_json().encode())
    path = getattr(cls, "policy_path", None)
    if callable(path) and getattr(cls, "policy_file", None):
        try:
            h.update(Path(path()).read_bytes())
        except OSError:
            h.update(b"missing policy file")
    return h.hexdigest()


def _manifest(controller, kind, n, seed, bounds, chunk, variant=None, body=None, vary=None, limits=None) -> dict:
    from stuntman.controllers import registry as creg
    from stuntman.sim.world import CharacterConfig, World

    cls = creg.get_class(controller, kind)
    info = World([CharacterConfig(kind)]).characters[0].info
    return {"format": "stuntman-dataset/1", "controller": controller, "controller_class": cls.__qualname__,
            "character": kind, "start_variant": variant, "feature_spec": FEATURE_SPEC_VERSION, "feature_names": feature_names(info),
            "n": n, "seed": seed, "chunk_size": chunk, "bounds": dataclasses.asdict(bounds),
            "body": body or None, "vary": vary, **({"limits": limits} if limits else {}),
            "controller_digest": controller_digest(cls), "versions": _versions()}


_IDENTITY = ("format", "controller", "character", "start_variant", "feature_spec", "n", "seed", "chunk_size",
             "bounds", "body", "vary", "limits")


def _chunk_path(out: Path, k: int) -> Path:
    return out / f"chunk_{k:05d}.npz"


def run_chunk(controller: str, kind: str, seed: int, n: int, k: int, chunk: int, bounds: dict,
              variant: str | None = None, body: dict | None = None, vary: dict | None = None,
              limits: dict | None = None) -> dict:
    """Episodes of chunk k (a pure function of its arguments; runs in a worker). ``body``:
    ``CharacterConfig`` keywords of the sampled character (default body if None); ``vary``: a
    ``BodyFloorDistribution.as_dict()`` to draw each episode's body and floor from instead; ``limits``:
    ``learn.episode`` keywords of the human limits (``torque_velocity``, ``floor_contact``; None: the kind's)."""
    from stuntman.learn.variation import BodyFloorDistribution

    streams = np.random.SeedSequence(seed).spawn(n)
    b = PerturbationBounds(**bounds)
    dist = BodyFloorDistribution.from_dict(vary) if vary is not None else None
    rows = []
    for i in range(k * chunk, min(n, (k + 1) * chunk)):
        e = run_stream_episode(controller, kind, streams[i], b, variant, body, dist, **(limits or {}))
        rows.append((i, e))
    return {
        "index": np.array([i for i, _ in rows], dtype=np.int64),
        "X": np.array([e.features for _, e in rows]),
        "y": np.array([e.label for _, e in rows], dtype=np.int8),
        "t_handover": np.array([e.t_handover for _, e in rows]),
        "duration": np.array([e.t_end - e.t_handover for _, e in rows]),
        "push_n": np.array([e.push_n for _, e in rows]),
        "push_dir_deg": np.array([e.push_dir_deg for _, e in rows]),
        "audit_clean": np.array([e.audit_clean for _, e in rows]),
        "height_m": np.array([e.height_m for _, e in rows]),
        "mass_kg": np.array([e.mass_kg for _, e in rows]),
        "sex": np.array([e.sex for _, e in rows]),
        "friction": np.array([e.friction for _, e in rows]),
    }


def _digest(path: Path) -> dict:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return {"bytes": path.stat().st_size, "sha256": h.hexdigest()}


def _write_manifest(out: Path, man: dict) -> None:
    tmp = out / ".dataset.json.tmp"
    tmp.write_text(json.dumps(man, indent=2) + "\n")
    os.replace(tmp, out / "dataset.json")


def _save_chunk(out: Path, k: int, arrays: dict, man: dict) -> None:
    """Write chunk k atomically, then record its size and hash in dataset.json (atomically too)."""
    tmp = out / f".chunk_{k:05d}.tmp.npz"
    np.savez(tmp, **arrays)
    os.replace(tmp, _chunk_path(out, k))
    man.setdefault("chunks", {})[str(k)] = _digest(_chunk_path(out, k))
    _write_manifest(out, man)


def _read_chunk(path: Path, lo: int, hi: int, n_features: int) -> dict:
    """The arrays of the chunk file for episodes [lo, hi); DatasetError if it is unreadable or wrong."""
    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in CHUNK_ARRAYS}
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as e:
        msg = (str(e).splitlines() or [type(e).__name__])[0][:120]
        raise DatasetError(f"{path} is damaged or truncated ({msg}); delete it and run the same sample command "
                           "again to remake it") from None
    if not np.array_equal(arrays["index"], np.arange(lo, hi)) or arrays["X"].shape != (hi - lo, n_features) or \
            any(len(arrays[k]) != hi - lo for k in CHUNK_ARRAYS):
        raise DatasetError(f"{path} does not hold episodes {lo}-{hi - 1} with {n_features} features; delete it and "
                           "run the same sample command again to remake it")
    return arrays


def _read_manifest(mpath: Path) -> dict:
    """dataset.json, parsed and checked; DatasetError (one line) if truncated or malformed."""
    try:
        man = json.loads(mpath.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise DatasetError(f"{mpath} is not valid JSON (truncated or damaged: {e})") from None
    if not isinstance(man, dict) or man.get("format") != "stuntman-dataset/1":
        raise DatasetError(f"{mpath} is not a stuntman dataset manifest")
    for key in ("n", "chunk_size", "seed"):
        if not isinstance(man.get(key), int) or isinstance(man.get(key), bool) or (key != "seed" and man[key] <= 0):
            raise DatasetError(f"{mpath}: field {key!r} must be a positive integer")
    names = man.get("feature_names")
    if not isinstance(names, list) or not names or not all(isinstance(x, str) for x in names):
        raise DatasetError(f"{mpath}: field 'feature_names' must be a list of names")
    for key in ("controller", "character"):
        if not isinstance(man.get(key), str):
            raise DatasetError(f"{mpath}: field {key!r} must be a string")
    chunks = man.get("chunks")
    if chunks is not None and not (isinstance(chunks, dict) and all(
            isinstance(v, dict) and isinstance(v.get("bytes"), int) and isinstance(v.get("sha256"), str)
            for v in chunks.values())):
        raise DatasetError(f"{mpath}: field 'chunks' must map chunk numbers to their bytes and sha256")
    return man


def _chunk_problem(out: Path, k: int, man: dict) -> str | None:
    """Why chunk k is not complete and intact (None when it is)."""
    path = _chunk_path(out, k)
    if not path.is_file():
        return "missing"
    rec = (man.get("chunks") or {}).get(str(k))
    if rec is None:
        return "unrecorded"
    if _digest(path) != {"bytes": rec["bytes"], "sha256": rec["sha256"]}:
        return "damaged"
    return None


def _watch_parent(parent_pid: int) -> None:
    """Pool-worker initializer: exit when the sampling process dies (its pid is no longer our parent),
    so a ``kill -9`` of ``learn sample`` leaves no worker running on."""
    def watch():
        while True:
            if os.getppid() != parent_pid:
                os._exit(1)
            time.sleep(PARENT_POLL_S)

    threading.Thread(target=watch, name="stuntman-parent-watch", daemon=True).start()


@dataclasses.dataclass
class SampleReport:
    out: Path
    n: int
    made: int  # episodes made by this call (the rest were resumed from disk)
    seconds: float
    workers: int

    @property
    def episodes_per_s(self) -> float:
        return self.made / self.seconds if self.seconds > 0 else float("nan")


def sample(controller: str, kind: str, n: int, out: str | Path, seed: int = 0,
           bounds: PerturbationBounds | None = None, workers: int | None = None, chunk: int = DEFAULT_CHUNK,
           ray: str | None = None, progress: bool = False, variant: str | None = None,
           body: dict | None = None, vary=None, limits: dict | None = None) -> SampleReport:
    """Make (or complete) a dataset of ``n`` labelled episodes in ``out``; ``vary``: a
    ``BodyFloorDistribution`` to draw each episode's body and floor from (not with ``body``); ``limits``: the
    human limits every episode runs under (``learn.episode`` keywords; recorded in the manifest)."""
    from stuntman.controllers import registry as creg

    try:
        cls = creg.get_class(controller, kind)
    except KeyError as e:
        raise DatasetError(e.args[0]) from None
    if n <= 0 or chunk <= 0:
        raise DatasetError("n and chunk must be positive")
    if vary is not None and body:
        raise DatasetError("--vary draws the body; it cannot be combined with --height, --mass or --sex")
    vary = vary.validate().as_dict() if vary is not None else None
    bounds = bounds or cls.sampling_bounds or DEFAULT_SAMPLING_BOUNDS
    out = Path(out)
    resolved = Path(os.path.abspath(out))
    if pseudo_filesystem(resolved) is not None:
        raise DatasetError(f"cannot write a dataset under {out}: a system pseudo filesystem")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise DatasetError(f"cannot create the dataset directory {out}: {e.strerror or e}") from None
    limits = dict(limits) if limits else None
    man = _manifest(controller, kind, n, seed, bounds, chunk, variant, body, vary, limits)
    mpath = out / "dataset.json"
    n_chunks = (n + chunk - 1) // chunk
    if mpath.exists():
        old = _read_manifest(mpath)
        diff = [k for k in _IDENTITY if old.get(k) != man.get(k)]
        if "controller_digest" in old and old["controller_digest"] != man["controller_digest"]:
            diff.append("controller_digest: the controller's params or policy file changed")  # (older datasets lack it)
        if diff:
            raise DatasetError(f"{out} holds a dataset made with other arguments ({', '.join(diff)} differ); "
                               "use another directory or the same arguments to resume")
        man = dict(old, chunks=dict(old.get("chunks") or {}))
        if old.get("chunks") is None:  # made before chunks carried hashes: verify by reading, then record
            for k in range(n_chunks):
                p = _chunk_path(out, k)
                if p.is_file():
                    try:
                        _read_chunk(p, k * chunk, min(n, (k + 1) * chunk), len(man["feature_names"]))
                        man["chunks"][str(k)] = _digest(p)
                    except DatasetError:
                        pass
            _write_manifest(out, man)
    else:
        man["chunks"] = {}
        _write_manifest(out, man)
    todo = [k for k in range(n_chunks) if _chunk_problem(out, k, man) is not None]
    made = sum(min(n, (k + 1) * chunk) - k * chunk for k in todo)
    workers = max(1, workers or (os.cpu_count() or 1))
    args = (controller, kind, seed, n)
    cb = man["bounds"]
    t0 = time.perf_counter()
    bar = _progress(progress, made)
    if ray is not None:
        _run_ray(ray, out, todo, args, chunk, cb, variant, bar, man, body, vary, limits)
    elif workers == 1 or len(todo) <= 1:
        for k in todo:
            res = run_chunk(*args, k, chunk, cb, variant, body, vary, limits)
            _save_chunk(out, k, res, man)
            _advance(bar, len(res["y"]))
    else:
        with cf.ProcessPoolExecutor(max_workers=workers, initializer=_watch_parent, initargs=(os.getpid(),)) as pool:
            futs = {pool.submit(run_chunk, *args, k, chunk, cb, variant, body, vary, limits): k for k in todo}
            for f in cf.as_completed(futs):
                res = f.result()
                _save_chunk(out, futs[f], res, man)
                _advance(bar, len(res["y"]))
    if bar is not None:
        bar.close()
    return SampleReport(out, n, made, time.perf_counter() - t0, workers)


def _run_ray(address: str, out: Path, todo: list[int], args: tuple, chunk: int, bounds: dict, variant, bar,
             man: dict, body=None, vary=None, limits=None) -> None:
    try:
        import ray
    except ImportError:
        raise DatasetError("--ray needs the 'ray' package (pip install 'ray[default]')") from None
    ray.init(address=None if address == "local" else address, ignore_reinit_error=True, log_to_driver=False)
    remote = ray.remote(run_chunk)
    refs = {remote.remote(*args, k, chunk, bounds, variant, body, vary, limits): k for k in todo}
    pending = list(refs)
    while pending:
        done, pending = ray.wait(pending, num_returns=1)
        for r in done:
            res = ray.get(r)
            _save_chunk(out, refs[r], res, man)
            _advance(bar, len(res["y"]))


def _progress(enabled: bool, total: int):
    if not enabled or total == 0:
        return None
    from tqdm import tqdm

    return tqdm(total=total, unit="episode", smoothing=0.1)


def _advance(bar, k: int) -> None:
    if bar is not None:
        bar.update(k)


@dataclasses.dataclass
class Dataset:
    manifest: dict
    X: np.ndarray
    y: np.ndarray
    index: np.ndarray
    duration: np.ndarray
    warnings: list[str] = dataclasses.field(default_factory=list)  # e.g. an old dataset without chunk hashes

    @property
    def n(self) -> int:
        return len(self.y)


def load(out: str | Path) -> Dataset:
    """All chunks of a dataset, in episode order, each verified against the size and SHA-256 recorded in
    dataset.json. Raises DatasetError (one line) if it is incomplete, truncated or malformed."""
    out = Path(out)
    mpath = out / "dataset.json"
    if not mpath.is_file():
        raise DatasetError(f"{out} is not a dataset directory (no dataset.json)")
    man = _read_manifest(mpath)
    if man.get("feature_spec") != FEATURE_SPEC_VERSION:
        raise DatasetError(spec_mismatch_message(f"dataset {out}", man.get("feature_spec")))
    n, size = man["n"], man["chunk_size"]
    n_chunks = (n + size - 1) // size
    warnings = []
    missing = [k for k in range(n_chunks) if not _chunk_path(out, k).is_file()]
    if man.get("chunks") is None:
        warnings.append(f"{out} was made by an older stuntman without chunk hashes: its chunks cannot be verified "
                        "(run the same `stuntman learn sample` command to check them and record their hashes)")
    else:
        problems = {k: _chunk_problem(out, k, man) for k in range(n_chunks) if k not in missing}
        damaged = [k for k, p in problems.items() if p == "damaged"]
        if damaged:
            raise DatasetError(f"{_chunk_path(out, damaged[0])} is truncated or damaged (its size or SHA-256 differs "
                               f"from dataset.json; {len(damaged)} chunk(s) in all); run the same sample command "
                               "again to remake it")
        missing += [k for k, p in problems.items() if p == "unrecorded"]
    if missing:
        raise DatasetError(f"{out} is incomplete: {len(missing)} of {n_chunks} chunks missing; run the same "
                           "sample command again to resume")
    nf = len(man["feature_names"])
    parts = [_read_chunk(_chunk_path(out, k), k * size, min(n, (k + 1) * size), nf) for k in range(n_chunks)]
    return Dataset(man, np.concatenate([p["X"] for p in parts]), np.concatenate([p["y"] for p in parts]),
                   np.concatenate([p["index"] for p in parts]), np.concatenate([p["duration"] for p in parts]),
                   warnings)
