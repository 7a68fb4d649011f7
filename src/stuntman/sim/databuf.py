"""One flat, read-only float64 view of the MjData arrays a per-tick reader gathers from, so that values
of several arrays (``qpos``, ``qvel``, ``sensordata``, ``xpos``, ...) are copied with one ``take``
instead of one call per array (each numpy call costs about as much as copying a hundred doubles).

MuJoCo allocates these arrays once, in the fixed buffer of ``mjData`` (``mj_makeData``; not the arena,
whose contents, such as ``contact`` and ``efc_*``, move every step), so a view made once stays valid as
long as the ``MjData`` lives: the view keeps a reference to it. The view is read-only: nothing here
writes the state.
"""

from __future__ import annotations

import ctypes

import numpy as np


class DataView:
    """``flat``: a read-only float64 view spanning the named MjData arrays; ``index(field, flat_idx)``
    the positions in ``flat`` of entries of one array (indices into that array's flattened form)."""

    def __init__(self, data, fields: tuple[str, ...]):
        self.data = data  # keeps the buffer alive
        arrays = {f: getattr(data, f) for f in fields}
        spans = {}
        for f, a in arrays.items():
            if a.dtype != np.float64 or not a.flags.c_contiguous:
                raise ValueError(f"MjData.{f} is not a contiguous float64 array")
            p = a.__array_interface__["data"][0]
            spans[f] = (p, p + a.nbytes)
        lo = min(p for p, _ in spans.values())
        hi = max(e for _, e in spans.values())
        if any((p - lo) % 8 for p, _ in spans.values()):
            raise ValueError("MjData arrays are not 8-byte aligned relative to each other")
        raw = (ctypes.c_double * ((hi - lo) // 8)).from_address(lo)
        raw.data = data  # the view's base holds the MjData (and so its buffer) alive
        flat = np.frombuffer(raw, dtype=np.float64)
        flat.flags.writeable = False
        self.flat = flat
        self._offset = {f: (p - lo) // 8 for f, (p, _) in spans.items()}
        for f, a in arrays.items():  # the view sees the very arrays (not a copy of them)
            o = self._offset[f]
            if a.size and flat[o:o + a.size].tobytes() != a.tobytes():
                raise ValueError(f"MjData.{f} is not where the flat view expects it")

    def index(self, field: str, flat_idx) -> list[int]:
        """Positions in ``flat`` of ``MjData.<field>.ravel()[flat_idx]``."""
        o = self._offset[field]
        return [o + int(i) for i in flat_idx]
