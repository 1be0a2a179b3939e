"""Lines against lines and points: the closest points of two lines, and how many points of a
plane set one straight line holds. Knows nothing of scaffolds."""

from __future__ import annotations

import numpy as np

from scaffscan.typing import FloatArray

__all__ = ["closest_line_points", "collinear_fraction"]


def closest_line_points(
    p1: FloatArray, d1: FloatArray, p2: FloatArray, d2: FloatArray
) -> tuple[float, float, float]:
    """Parameters ``(s, t)`` of the closest points ``p1 + s d1`` and ``p2 + t d2`` of two lines
    (points (3,), unit directions (3,)) and their distance; ``(0, 0, inf)`` for parallel lines.

    Examples
    --------
    >>> closest_line_points(
    ...     np.zeros(3), np.array([1.0, 0, 0]), np.array([2.0, 0, 1]), np.array([0, 1.0, 0])
    ... )
    (2.0, 0.0, 1.0)
    """
    w = p1 - p2
    b = float(d1 @ d2)
    den = 1 - b * b
    if den < 1e-9:
        return 0.0, 0.0, float("inf")
    dd, e = float(d1 @ w), float(d2 @ w)
    s = (b * e - dd) / den
    t = (e - b * dd) / den
    dist = float(np.linalg.norm(w + s * d1 - t * d2))
    return s, t, dist


def collinear_fraction(xy: FloatArray, tol: float, most: int = 40) -> float:
    """The largest fraction of the points ``xy`` (m, 2) within ``tol`` (metres) of one straight
    line through two of them (every pair of up to ``most`` of them, evenly picked); 1 with
    fewer than three points.

    Examples
    --------
    >>> collinear_fraction(np.array([[0.0, 0], [1, 0], [2, 0], [1, 1]]), 0.01)
    0.75
    """
    m = len(xy)
    if m < 3:
        return 1.0
    sub = xy[np.linspace(0, m - 1, min(m, most)).astype(np.int64)]
    i, j = np.triu_indices(len(sub), 1)
    d = sub[j] - sub[i]
    norm = np.linalg.norm(d, axis=1)
    ok = norm > 1e-9
    n = np.column_stack([-d[ok, 1], d[ok, 0]]) / norm[ok, None]
    if not len(n):
        return 1.0
    dist = np.abs(np.einsum("kj,knj->kn", n, xy[None, :, :] - sub[i[ok]][:, None, :]))
    return float((dist < tol).mean(axis=1).max())
