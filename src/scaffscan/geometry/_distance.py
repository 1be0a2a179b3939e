"""Distances of points from segments."""

from __future__ import annotations

import numpy as np

from scaffscan.typing import ArrayLike, FloatArray

__all__ = ["segment_distance"]


def segment_distance(points: ArrayLike, a: ArrayLike, b: ArrayLike) -> FloatArray:
    """Distances (n,) of points (n, 3) from the segment from ``a`` (3,) to ``b`` (3,), metres.

    A point beyond an end is measured to that end; a segment of zero length is a point.

    Examples
    --------
    >>> segment_distance([[1, 1, 0], [3, 0, 0], [-1, 0, 0]], [0, 0, 0], [2, 0, 0]).tolist()
    [1.0, 1.0, 1.0]
    """
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    s, e = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    d = e - s
    t = np.clip((p - s) @ d / max(float(d @ d), 1e-24), 0.0, 1.0)
    return np.asarray(np.linalg.norm(p - (s + t[:, None] * d), axis=1))
