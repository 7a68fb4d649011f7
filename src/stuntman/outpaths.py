"""Where output may go: the checks that run before any work for run directories (``stuntman run``), model
files (``learn train``) and datasets (``learn sample``). Each caller raises its own one-line error."""

from __future__ import annotations

import os
from pathlib import Path

PSEUDO_FILESYSTEMS = ("/proc", "/sys", "/dev")  # never a place for a record, a model or a dataset


def pseudo_filesystem(resolved: Path) -> str | None:
    """The pseudo filesystem an absolute path lies in (``/proc``, ``/sys``, ``/dev``), or None."""
    for pseudo in PSEUDO_FILESYSTEMS:
        if resolved == Path(pseudo) or Path(pseudo) in resolved.parents:
            return pseudo
    return None


def nearest_existing(resolved: Path) -> tuple[Path, str | None]:
    """The nearest existing ancestor of an absolute path (or the path itself) and what stops writing below
    it: ``"file"`` (a regular file, not a directory), ``"not writable"``, or None."""
    parent = resolved
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        return parent, "file"
    if not os.access(parent, os.W_OK | os.X_OK):
        return parent, "not writable"
    return parent, None
