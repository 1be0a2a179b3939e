"""A deck's outline in its plane: the main run of its points along each axis, the minimum-area
rectangle around them, the rectangle's corners, and the share of a rectangle the points cover."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from scaffscan.typing import BoolArray, FloatArray

__all__ = ["_DeckAxes", "_grid_cells", "_grid_coverage", "_main_run", "_min_rect"]


def _main_run(
    values: FloatArray, *, bin_size: float, max_hole: float, split_hole: float, min_share: float
) -> BoolArray:
    """Mask of the values in the most populated run of occupied bins (holes up to ``max_hole``).

    With ``max_hole`` infinite, every run (holes over ``split_hole`` part them) holding at least
    ``min_share`` of the values is kept (and what lies between them): isolated strays are
    dropped, shadows inside a deck are not.
    """
    if len(values) == 0:
        return np.zeros(0, dtype=bool)
    lo = float(values.min())
    k = np.floor((values - lo) / bin_size).astype(np.int64)
    counts = np.bincount(k)
    occ = np.flatnonzero(counts)
    if np.isinf(max_hole):
        gaps = np.diff(occ) * bin_size > split_hole + bin_size
        run_id = np.concatenate([[0], np.cumsum(gaps)])
        per_run = np.bincount(run_id, weights=counts[occ])
        big = np.flatnonzero(per_run >= min_share * len(values))
        sel = np.isin(run_id, big)
        first, last = occ[sel][[0, -1]]
    else:
        gaps = np.diff(occ) * bin_size > max_hole + bin_size
        run_id = np.concatenate([[0], np.cumsum(gaps)])
        per_run = np.bincount(run_id, weights=counts[occ])
        best = int(np.argmax(per_run))
        first, last = occ[run_id == best][[0, -1]]
    out: BoolArray = (k >= first) & (k <= last)
    return out


def _grid_coverage(
    a: FloatArray,
    b: FloatArray,
    extent: tuple[float, float, float, float],
    *,
    cell: float,
    grow: bool = True,
) -> float:
    """Fraction of the rectangle ``extent`` = (a0, a1, b0, b1) covered by points ``(a, b)``.

    On a grid of ``cell`` cells, a cell counts as covered where it or one of its eight
    neighbours holds a point: a sparse but complete scan (scan lines crossing a deck's underside
    a few decimetres apart) covers it, a strip (a tube's top) or a patch (a stair tread) does not.
    """
    return float(_grid_cells(a, b, extent, cell=cell, grow=grow).mean())


def _grid_cells(
    a: FloatArray,
    b: FloatArray,
    extent: tuple[float, float, float, float],
    *,
    cell: float,
    grow: bool = True,
) -> BoolArray:
    """The covered cells (na, nb) of :func:`_grid_coverage`'s grid, cell ``i, j`` from
    ``(a0 + i * cell, b0 + j * cell)``."""
    a0, a1, b0, b1 = extent
    na = max(1, int(np.ceil((a1 - a0) / cell)))
    nb = max(1, int(np.ceil((b1 - b0) / cell)))
    i = np.floor((a - a0) / cell).astype(np.int64)
    j = np.floor((b - b0) / cell).astype(np.int64)
    ok = (i >= 0) & (i < na) & (j >= 0) & (j < nb)
    occ = np.zeros((na + 2, nb + 2), dtype=bool)
    occ[i[ok] + 1, j[ok] + 1] = True
    grown = occ.copy()
    for di in (-1, 0, 1) if grow else ():
        for dj in (-1, 0, 1):
            grown[1:-1, 1:-1] |= occ[1 + di : na + 1 + di, 1 + dj : nb + 1 + dj]
    out: BoolArray = grown[1:-1, 1:-1]
    return out


def _min_rect(uv: FloatArray) -> FloatArray:
    """Unit direction (2,) of the longer side of the minimum-area rectangle around points (m, 2)."""
    try:
        hull = uv[ConvexHull(uv).vertices]
    except (QhullError, ValueError):
        d = uv - uv.mean(axis=0)
        _, _, vt = np.linalg.svd(d, full_matrices=False)
        return np.asarray(vt[0])
    e = np.roll(hull, -1, axis=0) - hull
    ang = np.arctan2(e[:, 1], e[:, 0]) % (np.pi / 2)
    dirs = np.stack([np.cos(ang), np.sin(ang)], axis=1)
    perp = np.stack([-dirs[:, 1], dirs[:, 0]], axis=1)
    a, b = hull @ dirs.T, hull @ perp.T
    wa, wb = np.ptp(a, axis=0), np.ptp(b, axis=0)
    i = int(np.argmin(wa * wb))
    return np.asarray(dirs[i] if wa[i] >= wb[i] else perp[i])


@dataclass(frozen=True)
class _DeckAxes:
    """A deck's plane axes: unit normal ``n``, ``u`` along the rectangle's first side, ``v``."""

    n: FloatArray
    u: FloatArray
    v: FloatArray

    def rect(self, t_off: float, lo_a: float, hi_a: float, lo_b: float, hi_b: float) -> FloatArray:
        """Corners (4, 3) of the rectangle ``[lo_a, hi_a] x [lo_b, hi_b]`` at offset ``t_off``."""
        n, u, v = self.n, self.u, self.v
        o = n * t_off
        return np.stack(
            [
                o + lo_a * u + lo_b * v,
                o + hi_a * u + lo_b * v,
                o + hi_a * u + hi_b * v,
                o + lo_a * u + hi_b * v,
            ]
        )
