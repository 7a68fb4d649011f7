"""Outcomes of varied-body episodes binned by body and floor (``stuntman evaluate --vary``).

``bin_outcomes(episodes, dist)`` counts successes and trials per bin of each dimension in ``DIMENSIONS``
(height, BMI, mass, floor friction: ``N_BINS`` equal-width bins over the distribution's range; the mass
range is the one the height and BMI ranges span) and per sex. ``table_lines`` formats them compactly,
one row per bin index and one column per dimension, each cell ``LO-HI  successes/trials``.
"""

from __future__ import annotations

import dataclasses

import numpy as np

N_BINS = 3


@dataclasses.dataclass(frozen=True)
class Dimension:
    name: str  # column title
    attr: str  # value of an episode (attribute or property of ``_value``)
    fmt: str  # number format of the bin edges


DIMENSIONS = (Dimension("height m", "height_m", ".2f"), Dimension("BMI", "bmi", ".1f"),
              Dimension("mass kg", "mass_kg", ".0f"), Dimension("friction", "friction", ".2f"))


def _value(e, attr: str) -> float:
    if attr == "bmi":
        return e.mass_kg / (e.height_m * e.height_m)
    return float(getattr(e, attr))


def _range(dist, attr: str) -> tuple[float, float]:
    h, b = dist.height_range_m, dist.bmi_range
    return {"height_m": h, "bmi": b, "mass_kg": (b[0] * h[0] ** 2, b[1] * h[1] ** 2),
            "friction": dist.friction_range}[attr]


def bin_outcomes(episodes, dist, n_bins: int = N_BINS) -> dict:
    """``{dimension name: [(lo, hi, successes, trials), ...]}`` plus ``"sex": [(sex, successes, trials)]``."""
    out: dict = {}
    for dim in DIMENSIONS:
        lo, hi = _range(dist, dim.attr)
        edges = np.linspace(lo, hi, n_bins + 1)
        ok, n = np.zeros(n_bins, dtype=int), np.zeros(n_bins, dtype=int)
        for e in episodes:
            i = 0 if hi <= lo else int(np.clip(np.searchsorted(edges, _value(e, dim.attr), side="right") - 1,
                                               0, n_bins - 1))
            n[i] += 1
            ok[i] += e.label > 0
        out[dim.name] = [(float(edges[i]), float(edges[i + 1]), int(ok[i]), int(n[i])) for i in range(n_bins)]
    out["sex"] = [(s, sum(e.label > 0 for e in episodes if e.sex == s), sum(e.sex == s for e in episodes))
                  for s in dist.sexes]
    return out


def table_lines(binned: dict, indent: str = "    ") -> list[str]:
    """The binned outcomes as text rows (bins as rows, dimensions as columns; a last row per sex)."""
    fmts = {d.name: d.fmt for d in DIMENSIONS}
    cols = [d.name for d in DIMENSIONS]
    cells = {}
    for c in cols:
        spans = [f"{lo:{fmts[c]}}-{hi:{fmts[c]}}" for lo, hi, _, _ in binned[c]]
        w = max(len(x) for x in spans)
        cells[c] = [f"{sp:<{w}} {ok:>3}/{n:<3}" for sp, (_, _, ok, n) in zip(spans, binned[c])]
    width = {c: max(len(c), *(len(x) for x in cells[c])) for c in cols}
    lines = [(indent + "bin  " + "  ".join(f"{c:<{width[c]}}" for c in cols)).rstrip()]
    for i in range(len(binned[cols[0]])):
        lines.append((indent + f"{i + 1:<3}  " + "  ".join(f"{cells[c][i]:<{width[c]}}" for c in cols)).rstrip())
    lines.append(indent + "sex  " + "  ".join(f"{s} {ok}/{n}" for s, ok, n in binned["sex"]))
    return lines
