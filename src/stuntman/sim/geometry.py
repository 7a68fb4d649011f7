"""Small 2D geometry for support polygons.

Support polygons have a handful of vertices (at most 8 foot spheres per character), so these functions
work on plain Python floats: at that size they are several times faster than numpy, which matters because
they run every control tick.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

Point = tuple[float, float]


def convex_hull(points: Sequence[Sequence[float]] | np.ndarray) -> list[Point]:
    """Counter-clockwise convex hull (Andrew's monotone chain); collinear and duplicate points dropped.

    Points are (x, y) pairs. Returns a list of (x, y) vertices; 0, 1 or 2 of them for degenerate input
    (empty, point, segment).
    """
    pts = sorted(set(map(tuple, points.tolist() if isinstance(points, np.ndarray) else points)))
    if len(pts) <= 2:
        return pts
    # the cross product (a - o) x (p - o) of _cross, written out: this loop runs every control tick
    lower: list[Point] = []
    for p in pts:
        while len(lower) >= 2:
            o, a = lower[-2], lower[-1]
            if (a[0] - o[0]) * (p[1] - o[1]) - (a[1] - o[1]) * (p[0] - o[0]) <= 0:
                lower.pop()
            else:
                break
        lower.append(p)
    upper: list[Point] = []
    for p in reversed(pts):
        while len(upper) >= 2:
            o, a = upper[-2], upper[-1]
            if (a[0] - o[0]) * (p[1] - o[1]) - (a[1] - o[1]) * (p[0] - o[0]) <= 0:
                upper.pop()
            else:
                break
        upper.append(p)
    return lower[:-1] + upper[:-1]


Edge = tuple[float, float, float, float, float, float]


def hull_edges(hull: Sequence[Point] | np.ndarray) -> list[Edge]:
    """The edges of a polygon (vertex i to vertex i + 1, closing), each as (ax, ay, ex, ey, |e|, |e|^2):
    the start vertex, the edge vector, its length and squared length. ``signed_distance`` takes this
    table so that several queries on one polygon (the COM and the capture point) share it."""
    if isinstance(hull, np.ndarray):
        hull = hull.tolist()
    out = []
    k = len(hull)
    for i in range(k):
        a, b = hull[i], hull[(i + 1) % k]
        ax, ay = a[0], a[1]
        ex, ey = b[0] - ax, b[1] - ay
        out.append((ax, ay, ex, ey, math.hypot(ex, ey), ex * ex + ey * ey))
    return out


def _seg_dist(px: float, py: float, a: Point, b: Point) -> float:
    abx, aby = b[0] - a[0], b[1] - a[1]
    denom = abx * abx + aby * aby
    s = 0.0 if denom == 0.0 else min(1.0, max(0.0, ((px - a[0]) * abx + (py - a[1]) * aby) / denom))
    return math.hypot(px - (a[0] + s * abx), py - (a[1] + s * aby))


def signed_distance(hull: Sequence[Point], p: Sequence[float], edges: list[Edge] | None = None) -> float:
    """Signed distance from p to the boundary of a CCW convex polygon: > 0 inside, < 0 outside.

    A degenerate hull (point or segment) has no interior: the result is minus the distance to it.
    An empty hull gives -inf. ``edges`` is ``hull_edges(hull)`` if the caller has it already.
    """
    k = len(hull)
    px, py = float(p[0]), float(p[1])
    if k == 0:
        return -math.inf
    if k == 1:
        return -math.hypot(px - hull[0][0], py - hull[0][1])
    if k == 2:
        return -_seg_dist(px, py, hull[0], hull[1])
    if edges is None:
        edges = hull_edges(hull)
    inside = math.inf
    for ax, ay, ex, ey, length, _ in edges:
        dist = (ex * (py - ay) - ey * (px - ax)) / length
        if dist < 0.0:  # outside this edge: the answer is minus the distance to the boundary
            best = math.inf
            first = True
            for bx, by, fx, fy, _, denom in edges:  # _seg_dist, written out over the edge table
                s = 0.0 if denom == 0.0 else min(1.0, max(0.0, ((px - bx) * fx + (py - by) * fy) / denom))
                d = math.hypot(px - (bx + s * fx), py - (by + s * fy))
                if first or d < best:
                    best, first = d, False
            return -best
        if dist < inside:
            inside = dist
    return inside


def interval_signed_distance(lo: float, hi: float, x: float) -> float:
    """1-D version for the planar character: > 0 inside [lo, hi], < 0 outside."""
    if lo > hi:
        return -math.inf
    return float(min(x - lo, hi - x))
