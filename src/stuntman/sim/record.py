"""The run record: everything is written from here, as the run goes, with bounded memory.

Files in the run directory:

``events.jsonl``      one JSON object per line, written (and flushed) as it happens: ``t``, ``character``,
                      ``event`` (activate, success, failure, command, push, preempt, wait, gave-up),
                      ``controller``, ``scores`` (every controller's score at that decision, or null) and
                      ``reason``; ``activate`` also has ``state`` and, where the supervisor's memory or a
                      wait for space removed a controller, ``blocked`` (``control.supervisor``, rules 6-8).
``summary.json``      ``scenario``, ``seed``, ``sim_time``, ``wall_time``, ``steps``, ``status`` (``ok``,
                      ``unstable``, ``interrupted``; ``running`` while the run goes), and per character its
                      ``sequence`` (controllers in activation order), ``final`` sensor values (``standing``,
                      ``head_height``, ...), ``gave_up`` (null, or when and why the supervisor gave up)
                      and ``audit``; plus ``speed`` figures.
``trajectory.npz``    ``time`` (N,), ``qpos`` (N, nq), ``qvel`` (N, nv) at 100 Hz, and per character
                      ``active_<name>`` (index into ``controllers_<name>``), ``com_<name>`` (N, 3), and every
                      controller's score sampled at 10 Hz: ``score_time_<name>`` (K,), ``scores_<name>``
                      (K, n_controllers, columns in ``controllers_<name>`` order). Written when the run
                      ends, streamed member by member from the parts (never the whole trajectory in memory).
``trajectory.parts/`` the same record in parts, written as the run goes: ``meta.json`` (format, version,
                      ``characters``, ``controllers``, ``nq``, ``nv``), ``part_NNNNN.npz`` (at most
                      ``PART_SAMPLES`` consecutive samples with the members above, and the score rows
                      sampled since the previous part) and ``index.jsonl``: one line per part, appended
                      only once the part file is complete (``part``, ``file``, ``samples``, ``first``
                      (global index of its first sample), ``t0``, ``t1``, ``score_rows``, ``bytes``,
                      ``sha256``). A run killed at any moment leaves every indexed part readable.
``model.xml``         the compiled world (``MjSpec.to_xml()``), loadable in MuJoCo's viewer (written first).
``timeline.png``      which controller was active when, per character; ``video.mp4`` with ``--video``.

Every JSON file is strict JSON (``dumps``: no NaN or Infinity; a non-finite number is written as null
and the object gets a ``non_finite`` list of the paths that held one).

Readers: ``load_trajectory(run_dir, t_from, t_to, stride)`` reads either format lazily (only the
requested members, samples and parts); ``read_events`` tolerates a truncated last line (a killed run)
with a warning on stderr and refuses other damage with ``RecordError``.
"""

from __future__ import annotations

import collections.abc
import hashlib
import io
import json
import math
import sys
import zipfile
from pathlib import Path
from typing import Callable, Iterable

import numpy as np

PART_SAMPLES = 2000  # samples per trajectory part: 20 s at 100 Hz, about 1.3 MB for one 3D character
PARTS_DIR = "trajectory.parts"
PARTS_INDEX = "index.jsonl"
PARTS_META = "meta.json"
PARTS_FORMAT = "stuntman-trajectory-parts"
PARTS_VERSION = 1
TRAJECTORY_NPZ = "trajectory.npz"
NPZ_READ_ROWS = 4096  # rows per read when streaming a member of trajectory.npz
PER_SAMPLE_PREFIXES = ("active_", "com_")  # per-character members with one row per sample
EVENT_FIELD_TYPES = {"character": (str, type(None)), "controller": (str, type(None)),
                     "reason": (str, type(None)), "scores": (dict, type(None))}


class RecordError(ValueError):
    """A run record that cannot be read (missing, damaged or inconsistent); one-line message."""


# --- strict JSON ----------------------------------------------------------------------------------------
def _json_default(o):
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (Path, tuple, set)):
        return str(o) if isinstance(o, Path) else list(o)
    raise TypeError(f"{type(o).__name__} is not JSON serialisable")


def _finite_copy(obj, path: str, bad: list[str]):
    if isinstance(obj, float) or isinstance(obj, np.floating):
        if not math.isfinite(float(obj)):
            bad.append(path or "/")
            return None
        return float(obj)
    if isinstance(obj, dict):
        return {k: _finite_copy(v, f"{path}/{k}", bad) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite_copy(v, f"{path}/{i}", bad) for i, v in enumerate(obj)]
    if isinstance(obj, np.ndarray):
        return _finite_copy(obj.tolist(), path, bad)
    return obj


def dumps(obj, **kw) -> str:
    """Strict JSON text of ``obj``: non-finite numbers become null, and a dict gets ``non_finite`` (the
    JSON-pointer-like paths of those numbers). numpy scalars and arrays are converted."""
    try:
        return json.dumps(obj, allow_nan=False, default=_json_default, **kw)
    except ValueError:
        pass
    bad: list[str] = []
    clean = _finite_copy(obj, "", bad)
    if isinstance(clean, dict):
        clean["non_finite"] = bad
    return json.dumps(clean, allow_nan=False, default=_json_default, **kw)


def write_json(path: Path, obj) -> None:
    """Write ``obj`` as strict, indented JSON, atomically (a temporary file renamed over ``path``)."""
    path = Path(path)
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(dumps(obj, indent=2, sort_keys=False) + "\n")
    tmp.replace(path)


def _warn(msg: str) -> None:
    print(f"warning: {msg}", file=sys.stderr)


# --- events ---------------------------------------------------------------------------------------------
class EventLog:
    """Appends each event to events.jsonl immediately (nothing is lost on a crash).

    ``keep``: also hold the events in memory (``events``); a run that writes a record keeps none (its
    readers read the file), so memory does not grow with the run."""

    def __init__(self, path: Path | None, keep: bool = True):
        self.events: list[dict] = []
        self.keep = keep
        self.path = Path(path) if path is not None else None
        self._fh = open(path, "w", buffering=1) if path is not None else None

    def __call__(self, event: dict) -> None:
        if self.keep:
            self.events.append(event)
        if self._fh is not None:
            self._fh.write(dumps(event) + "\n")

    def close(self) -> None:
        if self._fh is not None:
            self._fh.close()
            self._fh = None


def _check_event(e, where: str) -> dict:
    if not isinstance(e, dict):
        raise RecordError(f"{where}: not a JSON object")
    if not isinstance(e.get("event"), str):
        raise RecordError(f"{where}: no 'event' name")
    t = e.get("t")
    if isinstance(t, bool) or not isinstance(t, (int, float)) or not math.isfinite(t):
        raise RecordError(f"{where}: 't' is not a finite number")
    for k, types in EVENT_FIELD_TYPES.items():
        if k in e and not isinstance(e[k], types):
            raise RecordError(f"{where}: {k!r} has the wrong type ({type(e[k]).__name__})")
    scores = e.get("scores")
    if scores and not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in scores.values()):
        raise RecordError(f"{where}: 'scores' holds a value that is not a number")
    return e


def read_events(path: Path, warn: Callable[[str], None] | None = _warn) -> list[dict]:
    """The events of an ``events.jsonl``. A last line that is not complete JSON (the run was killed while
    writing it) is dropped with a warning; any other damage (bad JSON before the end, an object without
    ``event``/``t``, fields of the wrong type) raises ``RecordError``."""
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as e:
        raise RecordError(f"{str(path)!r} cannot be read: {e.strerror or e}") from None
    lines = raw.split(b"\n")
    while lines and not lines[-1].strip():
        lines.pop()
    out = []
    for i, line in enumerate(lines, 1):
        if not line.strip():
            continue
        try:
            e = json.loads(line.decode("utf-8"))
        except (UnicodeDecodeError, ValueError):
            if i == len(lines):
                if warn is not None:
                    warn(f"{path}: last line {i} is truncated (the run was interrupted); ignored")
                break
            raise RecordError(f"{str(path)!r} line {i} is not valid JSON (the file is damaged)") from None
        out.append(_check_event(e, f"{str(path)!r} line {i}"))
    return out


class LazyEvents(collections.abc.Sequence):
    """The events of a written run, read from its ``events.jsonl`` on first use (then cached)."""

    def __init__(self, path: Path):
        self.path = Path(path)
        self._events: list[dict] | None = None

    def _load(self) -> list[dict]:
        if self._events is None:
            self._events = read_events(self.path)
        return self._events

    def __getitem__(self, i):
        return self._load()[i]

    def __len__(self) -> int:
        return len(self._load())

    def __eq__(self, other) -> bool:
        return list(self._load()) == list(other)

    def __repr__(self) -> str:
        return repr(self._load())


# --- trajectory: writing --------------------------------------------------------------------------------
def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


class Trajectory:
    """The state record at the control rate, in a fixed buffer of ``part_samples`` samples that is
    handed on whenever it is full: to ``trajectory.parts/`` when ``parts_dir`` is given (memory stays
    bounded however long the run), else to a list in memory (``arrays()`` joins it; for runs without a
    record).

    ``append`` returns the buffer row of the new sample; the caller fills ``active[c][row]`` and
    ``com[c][row]``. ``sample(t, flat, idx)`` does the same with one ``take``: ``flat[idx]`` must be the
    sample's qpos, qvel and each character's COM in that order (``qpos``, ``qvel`` and ``com[c]`` are column
    views of one row buffer, so a row is contiguous). ``score_sources`` maps a character to the (times, rows) lists its supervisor appends
    its 10 Hz scores to: at each flush the new rows are moved into the part and the lists are cut to
    their last row (which the live status display reads)."""

    def __init__(self, nq: int, nv: int, characters: list[str], controller_names: dict[str, list[str]],
                 parts_dir: Path | None = None, part_samples: int = PART_SAMPLES,
                 score_sources: dict[str, tuple[list, list]] | None = None):
        p = part_samples
        self.nq, self.nv = nq, nv
        self.time = np.zeros(p)
        # one row per sample: qpos | qvel | the COM of each character (``sample`` fills a row with one take)
        self.rows = np.zeros((p, nq + nv + 3 * len(characters)))
        self.qpos = self.rows[:, :nq]
        self.qvel = self.rows[:, nq:nq + nv]
        self.characters = characters
        self.controller_names = controller_names
        self.active = {c: np.full(p, -1, dtype=np.int16) for c in characters}
        self.com = {c: self.rows[:, nq + nv + 3 * k:nq + nv + 3 * k + 3] for k, c in enumerate(characters)}
        self.score_sources = score_sources or {}
        self._score_done = {c: 0 for c in characters}  # rows at the head of a source already taken
        self.part_samples = p
        self.k = 0  # samples in the buffer
        self.n = 0  # samples recorded in all
        self.n_parts = 0
        self.parts_dir = Path(parts_dir) if parts_dir is not None else None
        self._memory: list[dict[str, np.ndarray]] = []
        if self.parts_dir is not None:
            self.parts_dir.mkdir()
            write_json(self.parts_dir / PARTS_META, {
                "format": PARTS_FORMAT, "version": PARTS_VERSION, "characters": characters,
                "controllers": controller_names, "nq": nq, "nv": nv, "part_samples": p})
            self._index = open(self.parts_dir / PARTS_INDEX, "ab", buffering=0)

    def append(self, t: float, qpos: np.ndarray, qvel: np.ndarray) -> int:
        i = self.k
        if i >= self.part_samples:
            self.flush()
            i = 0
        self.time[i] = t
        self.qpos[i] = qpos
        self.qvel[i] = qvel
        self.k = i + 1
        self.n += 1
        return i

    def sample(self, t: float, flat: np.ndarray, idx: np.ndarray) -> int:
        """Append a sample whose qpos, qvel and COMs are ``flat[idx]`` (one ``take`` into the row); returns
        its buffer row (the caller fills ``active[c][row]``)."""
        i = self.k
        if i >= self.part_samples:
            self.flush()
            i = 0
        self.time[i] = t
        flat.take(idx, out=self.rows[i], mode="clip")  # (clip: the indices are valid; no temporary)
        self.k = i + 1
        self.n += 1
        return i

    def _take_scores(self, c: str) -> tuple[np.ndarray, np.ndarray]:
        times, rows = self.score_sources.get(c, ([], []))
        done = self._score_done[c]
        st = np.array(times[done:], dtype=float)
        sc = np.array(rows[done:], dtype=np.int16).reshape(len(st), len(self.controller_names[c]))
        if len(times) > 1:
            del times[:-1]
            del rows[:-1]
        self._score_done[c] = len(times)
        return st, sc

    def _part(self) -> dict[str, np.ndarray]:
        k = self.k
        out = {"time": self.time[:k].copy(), "qpos": self.qpos[:k].copy(), "qvel": self.qvel[:k].copy()}
        for c in self.characters:
            out[f"active_{c}"] = self.active[c][:k].copy()
            out[f"com_{c}"] = self.com[c][:k].copy()
            out[f"score_time_{c}"], out[f"scores_{c}"] = self._take_scores(c)
        return out

    def flush(self) -> None:
        """Hand the buffered samples (and new score rows) on as one part; no-op when there are none."""
        if self.k == 0 and not any(len(t) > self._score_done[c] for c, (t, _) in self.score_sources.items()):
            return
        part = self._part()
        first = self.n - self.k
        t0 = float(part["time"][0]) if self.k else None
        t1 = float(part["time"][-1]) if self.k else None
        self.active_reset()
        k, self.k = self.k, 0
        if self.parts_dir is None:
            self._memory.append(part)
            return
        name = f"part_{self.n_parts:05d}.npz"
        tmp = self.parts_dir / f".{name}.tmp"
        with open(tmp, "wb") as f:
            np.savez(f, **part)
        tmp.replace(self.parts_dir / name)
        entry = {"part": self.n_parts, "file": name, "samples": k, "first": first, "t0": t0, "t1": t1,
                 "score_rows": {c: int(len(part[f"score_time_{c}"])) for c in self.characters},
                 "bytes": (self.parts_dir / name).stat().st_size, "sha256": _sha256(self.parts_dir / name)}
        self._index.write((dumps(entry) + "\n").encode())  # one unbuffered write: the line is whole or absent
        self.n_parts += 1

    def active_reset(self) -> None:
        for c in self.characters:
            self.active[c][:] = -1

    def close(self) -> None:
        """Flush the last part and close the index."""
        self.flush()
        if self.parts_dir is not None and not self._index.closed:
            self._index.close()

    def arrays(self) -> dict[str, np.ndarray]:
        """The whole trajectory (in-memory mode: the parts joined; the same arrays as ``trajectory.npz``)."""
        self.flush()
        parts = self._memory

        def cat(key, empty):
            arrs = [p[key] for p in parts]
            return np.concatenate(arrs) if arrs else empty

        out = {"time": cat("time", np.zeros(0)), "qpos": cat("qpos", np.zeros((0, self.nq))),
               "qvel": cat("qvel", np.zeros((0, self.nv))), "characters": np.array(self.characters)}
        for c in self.characters:
            out[f"active_{c}"] = cat(f"active_{c}", np.zeros(0, np.int16))
            out[f"controllers_{c}"] = np.array(self.controller_names[c])
            out[f"com_{c}"] = cat(f"com_{c}", np.zeros((0, 3)))
            out[f"score_time_{c}"] = cat(f"score_time_{c}", np.zeros(0))
            sc = cat(f"scores_{c}", np.zeros((0, len(self.controller_names[c])), np.int16))
            out[f"scores_{c}"] = sc if len(sc) else np.array([], dtype=np.int16)
        return out

    def save(self, path: Path) -> None:
        """Write ``trajectory.npz`` (from the parts on disk, streamed, or from memory)."""
        if self.parts_dir is None:
            np.savez_compressed(path, **self.arrays())
        else:
            self.close()
            write_npz_from_parts(self.parts_dir, path)


def _npz_keys(meta: dict) -> list[str]:
    keys = ["time", "qpos", "qvel", "characters"]
    for c in meta["characters"]:
        keys += [f"active_{c}", f"controllers_{c}", f"com_{c}", f"score_time_{c}", f"scores_{c}"]
    return keys


def _member_layout(key: str, meta: dict) -> tuple[np.dtype, tuple]:
    """dtype and row shape of a per-sample or score member."""
    if key.startswith("scores_"):
        return np.dtype(np.int16), (len(meta["controllers"][key[len("scores_"):]]),)
    if key.startswith("active_"):
        return np.dtype(np.int16), ()
    if key == "qpos":
        return np.dtype(np.float64), (meta["nq"],)
    if key == "qvel":
        return np.dtype(np.float64), (meta["nv"],)
    if key.startswith("com_"):
        return np.dtype(np.float64), (3,)
    return np.dtype(np.float64), ()  # time, score_time_*


def _empty(key: str, meta: dict) -> np.ndarray:
    if key.startswith("scores_"):
        return np.array([], dtype=np.int16)  # as np.array([]) of an empty score history
    dtype, tail = _member_layout(key, meta)
    return np.zeros((0, *tail), dtype=dtype)


def write_npz_from_parts(parts_dir: Path, path: Path) -> None:
    """Write ``trajectory.npz`` (compressed, the members of ``Trajectory.arrays()``) from a parts
    directory, one member at a time and one part at a time (memory: one part's member). Every part is
    verified against the index first."""
    parts_dir = Path(parts_dir)
    meta, index = _read_parts(parts_dir)
    files = [_verified(parts_dir, e) for e in index]
    tmp = Path(path).with_name(Path(path).name + ".tmp")
    with zipfile.ZipFile(tmp, "w", compression=zipfile.ZIP_DEFLATED, allowZip64=True) as zf:
        for key in _npz_keys(meta):
            if key == "characters":
                _zip_array(zf, key, np.array(meta["characters"]))
                continue
            if key.startswith("controllers_"):
                _zip_array(zf, key, np.array(meta["controllers"][key[len("controllers_"):]]))
                continue
            if key.startswith("score"):
                c = key[len("score_time_"):] if key.startswith("score_time_") else key[len("scores_"):]
                rows = sum(int(e.get("score_rows", {}).get(c, 0)) for e in index)
            else:
                rows = sum(e["samples"] for e in index)
            if rows == 0:
                _zip_array(zf, key, _empty(key, meta))
                continue
            dtype, tail = _member_layout(key, meta)
            with zf.open(f"{key}.npy", "w", force_zip64=True) as f:
                np.lib.format.write_array_header_1_0(f, {"descr": np.lib.format.dtype_to_descr(dtype),
                                                          "fortran_order": False, "shape": (rows, *tail)})
                for p in files:
                    a = _read_member(p, key)
                    if a.dtype != dtype or a.shape[1:] != tail:
                        raise RecordError(f"{str(p)!r}: member {key!r} has shape {a.shape}, dtype {a.dtype}")
                    f.write(np.ascontiguousarray(a).tobytes())
    tmp.replace(path)


def _zip_array(zf: zipfile.ZipFile, key: str, a: np.ndarray) -> None:
    with zf.open(f"{key}.npy", "w", force_zip64=True) as f:
        np.lib.format.write_array(f, np.asanyarray(a), allow_pickle=False)


# --- trajectory: reading --------------------------------------------------------------------------------
def _read_parts(parts_dir: Path) -> tuple[dict, list[dict]]:
    """meta.json and the complete entries of index.jsonl (a truncated last line is ignored)."""
    try:
        meta = json.loads((parts_dir / PARTS_META).read_text())
        raw = (parts_dir / PARTS_INDEX).read_bytes()
    except (OSError, ValueError, UnicodeDecodeError) as e:
        raise RecordError(f"{str(parts_dir)!r}: cannot read the trajectory parts ({e})") from None
    if not (isinstance(meta, dict) and meta.get("format") == PARTS_FORMAT
            and meta.get("version") == PARTS_VERSION and isinstance(meta.get("characters"), list)
            and isinstance(meta.get("controllers"), dict) and isinstance(meta.get("nq"), int)
            and isinstance(meta.get("nv"), int)
            and all(isinstance(c, str) and isinstance(meta["controllers"].get(c), list)
                    for c in meta["characters"])):
        raise RecordError(f"{str(parts_dir)!r}: {PARTS_META} is not a {PARTS_FORMAT} v{PARTS_VERSION} header")
    index = []
    lines = raw.split(b"\n")
    for i, line in enumerate(lines):
        if not line.strip():
            continue
        try:
            e = json.loads(line.decode("utf-8"))
            ok = (isinstance(e, dict) and isinstance(e.get("file"), str) and isinstance(e.get("samples"), int)
                  and isinstance(e.get("first"), int) and isinstance(e.get("bytes"), int)
                  and isinstance(e.get("sha256"), str) and e["file"] == f"part_{len(index):05d}.npz"
                  and e["first"] == sum(x["samples"] for x in index))
        except (UnicodeDecodeError, ValueError):
            e, ok = None, False
        if not ok:
            if i >= len(lines) - 2 and not line.endswith(b"}"):  # a line cut short by a kill: ignore it
                break
            raise RecordError(f"{str(parts_dir)!r}: {PARTS_INDEX} line {i + 1} is damaged")
        index.append(e)
    return meta, index


def _verified(parts_dir: Path, entry: dict) -> Path:
    p = parts_dir / entry["file"]
    try:
        size = p.stat().st_size
    except OSError:
        raise RecordError(f"{str(p)!r} is missing (listed in {PARTS_INDEX})") from None
    if size != entry["bytes"] or _sha256(p) != entry["sha256"]:
        raise RecordError(f"{str(p)!r} is damaged (size or SHA-256 differs from {PARTS_INDEX})")
    return p


def _read_member(p: Path, key: str) -> np.ndarray:
    try:
        with np.load(p, allow_pickle=False) as z:
            return z[key]
    except (OSError, ValueError, KeyError, zipfile.BadZipFile, EOFError) as e:
        raise RecordError(f"{str(p)!r} cannot be read ({type(e).__name__}: {e})") from None


def trajectory_keys(run_dir: str | Path) -> list[str]:
    """The member names of a run's trajectory (either format)."""
    run_dir = Path(run_dir)
    parts = run_dir / PARTS_DIR
    if (parts / PARTS_INDEX).is_file():
        meta, _ = _read_parts(parts)
        return _npz_keys(meta)
    try:
        with zipfile.ZipFile(run_dir / TRAJECTORY_NPZ) as zf:
            return [n[:-4] for n in zf.namelist() if n.endswith(".npy")]
    except (OSError, zipfile.BadZipFile) as e:
        raise RecordError(f"{str(run_dir)!r} has no readable trajectory ({e})") from None


def _is_per_sample(key: str) -> bool:
    return key in ("time", "qpos", "qvel") or key.startswith(PER_SAMPLE_PREFIXES)


def _select(times: np.ndarray, t_from, t_to, stride: int) -> np.ndarray:
    """Indices of the samples in [t_from, t_to], every ``stride``-th from the first."""
    lo = 0 if t_from is None else int(np.searchsorted(times, t_from - 1e-9, side="left"))
    hi = len(times) if t_to is None else int(np.searchsorted(times, t_to + 1e-9, side="right"))
    return np.arange(lo, max(lo, hi), stride)


def _check_range(t_from, t_to, stride) -> int:
    for name, v in (("t_from", t_from), ("t_to", t_to)):
        if v is not None and not (isinstance(v, (int, float)) and math.isfinite(v)):
            raise ValueError(f"{name} must be a finite number of seconds, not {v!r}")
    if t_from is not None and t_to is not None and t_to < t_from:
        raise ValueError(f"the time range is empty: to ({t_to:g} s) is before from ({t_from:g} s)")
    stride = int(stride)
    if stride < 1:
        raise ValueError(f"stride must be >= 1, not {stride}")
    return stride


def load_trajectory(run_dir: str | Path, t_from: float | None = None, t_to: float | None = None,
                    stride: int = 1, keys: Iterable[str] | None = None,
                    max_samples: int | None = None) -> dict[str, np.ndarray]:
    """A run's trajectory, from ``trajectory.parts/`` (preferred: only the parts overlapping the time
    range are read, each verified against its size and SHA-256) or ``trajectory.npz`` (members streamed,
    only the selected rows kept). Returns the ``trajectory.npz`` members (or only ``keys``): per-sample
    members restricted to samples with ``t_from <= time <= t_to``, every ``stride``-th; score members to
    ``t_from <= score_time <= t_to``; ``keys`` that the record lacks are left out. ``max_samples``: the
    stride is raised so that at most about that many samples are returned (decimation of long runs).
    RecordError if neither format is readable, ValueError for a bad range."""
    stride = _check_range(t_from, t_to, stride)
    run_dir = Path(run_dir)
    parts = run_dir / PARTS_DIR
    if (parts / PARTS_INDEX).is_file():
        try:
            return _load_parts(parts, t_from, t_to, stride, keys, max_samples)
        except RecordError:
            if not (run_dir / TRAJECTORY_NPZ).is_file():
                raise
    if not (run_dir / TRAJECTORY_NPZ).is_file():
        raise RecordError(f"{str(run_dir)!r} has no trajectory ({TRAJECTORY_NPZ} or {PARTS_DIR}/)")
    return _load_npz(run_dir / TRAJECTORY_NPZ, t_from, t_to, stride, keys, max_samples)


def _decimated(stride: int, n_selected: int, max_samples: int | None) -> int:
    if max_samples is not None and max_samples > 0 and n_selected > max_samples:
        return max(stride, int(math.ceil(n_selected / max_samples)))
    return stride


def _load_parts(parts_dir: Path, t_from, t_to, stride, keys, max_samples=None) -> dict[str, np.ndarray]:
    meta, index = _read_parts(parts_dir)
    all_keys = _npz_keys(meta)
    want = [k for k in (all_keys if keys is None else keys) if k in all_keys]
    if max_samples is not None:  # an upper bound of the samples in range: those of the overlapping parts
        n_in = sum(e["samples"] for e in index if e["samples"] > 0
                   and not ((t_to is not None and e.get("t0") is not None and e["t0"] > t_to + 1e-9)
                            or (t_from is not None and e.get("t1") is not None and e["t1"] < t_from - 1e-9)))
        stride = _decimated(stride, n_in, max_samples)
    out: dict[str, list] = {k: [] for k in want}
    start = None  # global index of the first selected sample
    for e in index:
        t0, t1 = e.get("t0"), e.get("t1")
        has_scores = any(e.get("score_rows", {}).values()) if isinstance(e.get("score_rows"), dict) else True
        in_range = e["samples"] > 0 and not ((t_to is not None and t0 is not None and t0 > t_to + 1e-9)
                                              or (t_from is not None and t1 is not None and t1 < t_from - 1e-9))
        if not in_range and not (has_scores and any(k.startswith("score") for k in want)):
            continue
        p = _verified(parts_dir, e)
        try:
            with np.load(p, allow_pickle=False) as z:
                time = z["time"]
                sel = np.zeros(0, int)
                if in_range:
                    sel = _select(time, t_from, t_to, 1)
                    if start is None and len(sel):
                        start = e["first"] + int(sel[0])
                    if len(sel):
                        sel = sel[(e["first"] + sel - start) % stride == 0]
                for k in want:
                    if k in ("characters",) or k.startswith("controllers_"):
                        continue
                    if _is_per_sample(k):
                        if len(sel):
                            out[k].append(z[k][sel])
                    else:
                        st = z[k if k.startswith("score_time_") else "score_time_" + k[len("scores_"):]]
                        keep = _select(st, t_from, t_to, 1)
                        if len(keep):
                            out[k].append(z[k][keep])
        except (OSError, ValueError, KeyError, zipfile.BadZipFile, EOFError) as ex:
            raise RecordError(f"{str(p)!r} cannot be read ({type(ex).__name__}: {ex})") from None
    result = {}
    for k in want:
        if k == "characters":
            result[k] = np.array(meta["characters"])
        elif k.startswith("controllers_"):
            result[k] = np.array(meta["controllers"][k[len("controllers_"):]])
        elif out[k]:
            result[k] = np.concatenate(out[k])
        else:
            result[k] = _empty(k, meta)
    return result


def _npz_rows(zf: zipfile.ZipFile, name: str, sel: np.ndarray | None) -> np.ndarray:
    """Rows ``sel`` (all when None) of the .npy member ``name``, read in blocks (memory: the result plus
    one block)."""
    with zf.open(name) as f:
        version = np.lib.format.read_magic(f)
        if version == (1, 0):
            shape, fortran, dtype = np.lib.format.read_array_header_1_0(f)
        else:
            shape, fortran, dtype = np.lib.format.read_array_header_2_0(f)
        if dtype.hasobject or fortran:
            raise ValueError(f"{name}: unsupported array layout")
        if not shape:
            return np.frombuffer(f.read(dtype.itemsize), dtype=dtype).reshape(())
        n, tail = shape[0], shape[1:]
        row = dtype.itemsize * int(np.prod(tail, dtype=np.int64))
        want = np.arange(n) if sel is None else sel
        out = np.empty((len(want), *tail), dtype=dtype)
        j = 0
        for b0 in range(0, n, NPZ_READ_ROWS):
            b1 = min(n, b0 + NPZ_READ_ROWS)
            if j >= len(want):
                break
            buf = f.read((b1 - b0) * row)
            if len(buf) != (b1 - b0) * row:
                raise ValueError(f"{name} is truncated")
            if want[j] >= b1:
                continue
            block = np.frombuffer(buf, dtype=dtype).reshape((b1 - b0, *tail))
            k = j + int(np.searchsorted(want[j:], b1, side="left"))
            out[j:k] = block[want[j:k] - b0]
            j = k
        if j != len(want):
            raise ValueError(f"{name} is truncated")
        return out


def _load_npz(path: Path, t_from, t_to, stride, keys, max_samples=None) -> dict[str, np.ndarray]:
    try:
        with zipfile.ZipFile(path) as zf:
            names = [n[:-4] for n in zf.namelist() if n.endswith(".npy")]
            want = [k for k in (names if keys is None else keys) if k in names]
            sel = None
            if "time" in names and (max_samples is not None or t_from is not None or t_to is not None
                                    or stride != 1):
                time = _npz_rows(zf, "time.npy", None)
                stride = _decimated(stride, len(_select(time, t_from, t_to, 1)), max_samples)
                sel = _select(time, t_from, t_to, stride)
            full = t_from is None and t_to is None and stride == 1
            out = {}
            for k in want:
                if _is_per_sample(k):
                    out[k] = _npz_rows(zf, f"{k}.npy", sel)
                elif k.startswith("score") and not full:
                    tk = k if k.startswith("score_time_") else "score_time_" + k[len("scores_"):]
                    st = _npz_rows(zf, f"{tk}.npy", None)
                    a = _npz_rows(zf, f"{k}.npy", None)
                    keep = _select(st, t_from, t_to, 1)
                    out[k] = a[keep] if len(a) else a
                else:
                    out[k] = np.load(io.BytesIO(zf.read(f"{k}.npy")), allow_pickle=False)
            return out
    except RecordError:
        raise
    except (OSError, ValueError, EOFError, zipfile.BadZipFile, KeyError, RuntimeError) as e:
        raise RecordError(f"{str(path)!r} cannot be read ({type(e).__name__}: {e})") from None


class LazyTrajectory(collections.abc.Mapping):
    """The trajectory of a written run as a read-only mapping: a member is read from the record when
    first asked for (``load_trajectory``), then cached."""

    def __init__(self, run_dir: Path):
        self.run_dir = Path(run_dir)
        self._cache: dict[str, np.ndarray] = {}
        self._keys: list[str] | None = None

    def __getitem__(self, key: str) -> np.ndarray:
        if key not in self._cache:
            if key not in self:
                raise KeyError(key)
            self._cache[key] = load_trajectory(self.run_dir, keys=[key])[key]
        return self._cache[key]

    def __iter__(self):
        if self._keys is None:
            self._keys = trajectory_keys(self.run_dir)
        return iter(self._keys)

    def __len__(self) -> int:
        return len(list(iter(self)))

    def __contains__(self, key) -> bool:
        return key in list(iter(self))

    @property
    def files(self) -> list[str]:
        """The member names (as ``np.load(...).files``)."""
        return list(iter(self))
