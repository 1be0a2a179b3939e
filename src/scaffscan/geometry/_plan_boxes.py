"""The points near a few plan places, found in one pass over a large cloud."""

from __future__ import annotations

import numpy as np

from scaffscan.typing import FloatArray, IntArray

__all__ = ["near_plan_boxes"]


def near_plan_boxes(xy: FloatArray, centres: FloatArray, half: float) -> IntArray:
    """Indices (ascending) of a superset of the plan points within ``half`` of any centre.

    One pass over ``xy`` (n, 2) instead of one per centre: the plane is cut into square cells
    of side ``2 * half`` (metres); a point is kept where its cell, or a cell next to it, holds a
    centre (m, 2), so every point of the box ``|p - c| <= half`` (per axis) around a centre is
    kept, and some near it. A caller filters the kept points with its own exact test per centre:
    ``sub = xy[idx]`` then ``sub[test(sub)]`` is the ``xy[test(xy)]`` of a full scan, in the
    same order.

    Examples
    --------
    >>> xy = np.random.default_rng(0).uniform(0, 10, (1000, 2))
    >>> c = np.array([[2.0, 3.0], [7.5, 7.5]])
    >>> idx = near_plan_boxes(xy, c, 0.3)
    >>> full = np.flatnonzero((np.abs(xy - c[0]) <= 0.3).all(axis=1))
    >>> bool(np.isin(full, idx).all()), len(idx) < len(xy) // 10
    (True, True)
    """
    p = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    c = np.asarray(centres, dtype=np.float64).reshape(-1, 2)
    if len(p) == 0 or len(c) == 0:
        return np.zeros(0, np.int64)
    cell = 2.0 * float(half)
    if not cell > 0:
        raise ValueError(f"half must be positive; got {half!r}")
    lo = c.min(axis=0) - 2.0 * cell
    cij = np.floor((c - lo) / cell).astype(np.int64)
    shape = cij.max(axis=0) + 3
    marked = np.zeros(tuple(int(s) for s in shape), dtype=bool)
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            marked[cij[:, 0] + di, cij[:, 1] + dj] = True
    ij = np.floor((p - lo) / cell)
    inside = (ij[:, 0] >= 0) & (ij[:, 1] >= 0) & (ij[:, 0] < shape[0]) & (ij[:, 1] < shape[1])
    idx = np.flatnonzero(inside)
    keep = marked[ij[idx, 0].astype(np.int64), ij[idx, 1].astype(np.int64)]
    out: IntArray = idx[keep]
    return out
