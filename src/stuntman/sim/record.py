"""The run record: everything is written from here, incrementally where it matters.

Files in the run directory:

``events.jsonl``   one JSON object per line, written (and flushed) as it happens: ``t``, ``character``,
                   ``event`` (activate, success, failure, command, push, preempt), ``controller``,
                   ``scores`` (every controller's score at that decision, or null) and ``reason``.
``summary.json``   ``scenario``, ``seed``, ``sim_time``, ``wall_time``, ``steps``, ``status``, and per
                   character its ``sequence`` (controllers in activation order), ``final`` sensor values
                   (``standing``, ``head_height``, ...) and ``audit``; plus ``speed`` figures.
``trajectory.npz`` ``time`` (N,), ``qpos`` (N, nq), ``qvel`` (N, nv) at 100 Hz, and per character
                   ``active_<name>`` (index into ``controllers_<name>``), ``com_<name>`` (N, 3), and every
                   controller's score sampled at 10 Hz: ``score_time_<name>`` (K,), ``scores_<name>``
                   (K, n_controllers, columns in ``controllers_<name>`` order).
``model.xml``      the compiled world (``MjSpec.to_xml()``), loadable in MuJoCo's viewer.
``timeline.png``   which controller was active when, per character; ``video.mp4`` with ``--video``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np


class EventLog:
    """Collects events and appends each one to events.jsonl immediately (nothing is lost on a crash)."""

    def __init__(self, path: Path | None):
        self.events: list[dict] = []
        self._fh = open(path, "w", buffering=1) if path is not None else None

    def __call__(self, event: dict) -> None:
        self.events.append(event)
        if self._fh is not None:
            self._fh.write(json.dumps(event) + "\n")

    def close(self) -> None:
        if self._fh is not None:
            self._fh.close()
            self._fh = None


class Trajectory:
    """Preallocated state record at the control rate."""

    def __init__(self, nq: int, nv: int, n_max: int, characters: list[str], controller_names: dict[str, list[str]]):
        self.time = np.zeros(n_max)
        self.qpos = np.zeros((n_max, nq))
        self.qvel = np.zeros((n_max, nv))
        self.characters = characters
        self.controller_names = controller_names
        self.active = {c: np.full(n_max, -1, dtype=np.int16) for c in characters}
        self.com = {c: np.zeros((n_max, 3)) for c in characters}
        self.scores: dict[str, tuple[np.ndarray, np.ndarray]] = {}  # name -> (times, (k, n_controllers))
        self.n = 0

    def append(self, t: float, qpos: np.ndarray, qvel: np.ndarray) -> int:
        i = self.n
        if i >= len(self.time):
            return -1
        self.time[i] = t
        self.qpos[i] = qpos
        self.qvel[i] = qvel
        self.n = i + 1
        return i

    def arrays(self) -> dict[str, np.ndarray]:
        n = self.n
        out = {"time": self.time[:n], "qpos": self.qpos[:n], "qvel": self.qvel[:n],
               "characters": np.array(self.characters)}
        for c in self.characters:
            out[f"active_{c}"] = self.active[c][:n]
            out[f"controllers_{c}"] = np.array(self.controller_names[c])
            out[f"com_{c}"] = self.com[c][:n]
            if c in self.scores:
                out[f"score_time_{c}"], out[f"scores_{c}"] = self.scores[c]
        return out

    def save(self, path: Path) -> None:
        np.savez_compressed(path, **self.arrays())


def write_json(path: Path, obj) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(obj, indent=2, sort_keys=False) + "\n")
    tmp.replace(path)


def read_events(path: Path) -> list[dict]:
    return [json.loads(line) for line in Path(path).read_text().splitlines() if line.strip()]
