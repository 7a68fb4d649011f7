"""Small, allocation-light 2D geometry for support polygons (a handful of points per tick)."""

from __future__ import annotations

import numpy as np


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Counter-clockwise convex hull of (n, 2) points (Andrew's monotone chain); collinear points dropped.

    Returns (k, 2); k is 0, 1 or 2 for degenerate input (empty, a point, a segment).
    """
    if len(points) == 0:
        return np.zeros((0, 2))
    pts = sorted(set(map(tuple, np.round(points, 9))))
    if len(pts) <= 2:
        return np.array(pts, dtype=float)

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    upper: list = []
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    hull = lower[:-1] + upper[:-1]
    return np.array(hull, dtype=float)


def _point_segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    ab = b - a
    denom = float(ab @ ab)
    s = 0.0 if denom == 0.0 else min(1.0, max(0.0, float((p - a) @ ab) / denom))
    return float(np.linalg.norm(p - (a + s * ab)))


def signed_distance(hull: np.ndarray, p: np.ndarray) -> float:
    """Signed distance from point p to the boundary of a CCW convex polygon: > 0 inside, < 0 outside.

    A degenerate hull (point or segment) has no interior: the result is minus the distance to it.
    An empty hull gives -inf.
    """
    k = len(hull)
    if k == 0:
        return -np.inf
    if k == 1:
        return -float(np.linalg.norm(p - hull[0]))
    if k == 2:
        return -_point_segment_distance(p, hull[0], hull[1])
    edges = np.roll(hull, -1, axis=0) - hull
    rel = p - hull
    cross = edges[:, 0] * rel[:, 1] - edges[:, 1] * rel[:, 0]
    lengths = np.hypot(edges[:, 0], edges[:, 1])
    inside_dist = cross / lengths  # distance to each edge's line, positive on the inner side
    if np.all(inside_dist >= 0):
        return float(inside_dist.min())
    return -min(_point_segment_distance(p, hull[i], hull[(i + 1) % k]) for i in range(k))


def interval_signed_distance(lo: float, hi: float, x: float) -> float:
    """1-D version for the planar character: > 0 inside [lo, hi], < 0 outside."""
    if lo > hi:
        return -np.inf
    return float(min(x - lo, hi - x))
