"""The ground of a levelled scan: its level, its extent, a trimmed plane fit, and its height on
a coarse plan grid."""

from __future__ import annotations

import numpy as np

from scaffscan.detect._level_geometry import _grid_index
from scaffscan.detect._level_params import LevelParams
from scaffscan.detect._level_vertical import _plane_area
from scaffscan.typing import FloatArray

__all__ = ["_ground_area", "_ground_height", "_ground_level", "_trimmed_plane"]


def _ground_area(
    p: FloatArray, normal: FloatArray, z: float, voxel: float, prm: LevelParams
) -> float:
    """Area (m^2) of the plane (see ``_plane_area``) of the upward-facing points at ``z``."""
    up = np.abs(normal[:, 2]) > np.cos(np.radians(prm.near_deg))
    sel = up & (np.abs(p[:, 2] - z) < prm.layer_band)
    cell = max(prm.plane_cell, prm.plane_cell_voxels * voxel)
    return _plane_area(p[sel], np.array([0.0, 0.0, 1.0]), voxel, prm) * cell**2


def _ground_level(p: FloatArray, normal: FloatArray, prm: LevelParams) -> float:
    """z of the large horizontal plane at the bottom of a levelled sample."""
    horiz = np.abs(normal[:, 2]) > np.cos(np.radians(prm.near_deg))
    z = p[horiz, 2] if horiz.sum() >= prm.min_points else p[:, 2]
    lo, hi = np.percentile(z, [0.5, 99.5])
    bins = max(int((hi - lo) / prm.level_bin), 1)
    hist, edges = np.histogram(z, bins=bins, range=(lo, hi))
    top = hist.max()
    # the lowest bin holding at least half the largest peak
    i = int(np.flatnonzero(hist >= prm.ground_peak_share * top)[0])
    return float((edges[i] + edges[i + 1]) / 2)


def _trimmed_plane(
    p: FloatArray, prm: LevelParams, *, start: tuple[FloatArray, float] | None = None
) -> tuple[FloatArray, float, float, int]:
    """A plane ``n·p = d`` through the bulk of ``p``: normal (up), offset, rms, inliers.

    ``start`` (normal, offset) is the plane the first round measures from (default the
    horizontal plane at the median height).

    Fitted to at most 300k of the points (every k-th), on contiguous columns: indexing and
    reducing (n, 3) arrays row-wise is several times slower. The first round keeps the points
    within ``prm.trim_first`` of the median height, the next two those within
    ``prm.trim_sigmas`` rms (at least ``prm.trim_min``) of the plane.
    """
    if len(p) < 3:
        return np.array([0.0, 0.0, 1.0]), 0.0, 0.0, len(p)
    cols = np.ascontiguousarray(p[:: max(1, len(p) // 300_000)].T)
    if start is None:
        n = np.array([0.0, 0.0, 1.0])
        d = float(np.median(cols[2]))
    else:
        n, d = np.asarray(start[0], dtype=np.float64), float(start[1])
    rms = 0.05
    count = 0
    for tol in (prm.trim_first, None, None):
        r = n[0] * cols[0] + n[1] * cols[1] + n[2] * cols[2] - d
        sel = np.abs(r) < (tol if tol is not None else max(prm.trim_sigmas * rms, prm.trim_min))
        count = int(sel.sum())
        if count < 3:
            break
        q = [c[sel] for c in cols]
        c = np.array([v.mean() for v in q])
        qc = [v - m for v, m in zip(q, c, strict=True)]
        cov = np.array([[a @ b for b in qc] for a in qc]) / count
        w, vec = np.linalg.eigh(cov)
        n = vec[:, 0] * np.sign(vec[2, 0] or 1.0)
        d = float(n @ c)
        rms = float(np.sqrt(max(w[0], 0.0)))
    return n, d, rms, count


def _ground_height(
    sample: FloatArray, tol: float, prm: LevelParams
) -> tuple[FloatArray, FloatArray, float]:
    """Ground height on a plan grid (the fitted plane is z = 0): grid (nx, ny), origin, cell.

    The cell is ``prm.ground_cell`` (1 m). A cell's height is the mean of the lowest layer
    (within ``ground_layer_tols`` times ``tol`` of the lowest point) of the sample points within
    ``prm.ground_reach`` of z = 0 there; cells with fewer than ``min_ground_cell_points`` such
    points use 0.
    """
    cell = prm.ground_cell
    low = sample[np.abs(sample[:, 2]) < prm.ground_reach]
    if len(low) == 0:
        return np.zeros((1, 1)), np.zeros(2), cell
    lo = low[:, :2].min(axis=0)
    span = low[:, :2].max(axis=0) - lo
    shape = (int(span[0] / cell) + 1, int(span[1] / cell) + 1)
    if shape[0] * shape[1] > 4_000_000:  # a huge site: the plane alone
        return np.zeros((1, 1)), lo, cell
    idx = _grid_index(low, lo, cell, shape)
    zmin = np.full(shape[0] * shape[1], np.inf)
    np.minimum.at(zmin, idx, low[:, 2])
    layer = low[:, 2] < zmin[idx] + prm.ground_layer_tols * tol
    cnt = np.bincount(idx[layer], minlength=len(zmin))
    tot = np.bincount(idx[layer], weights=low[layer, 2], minlength=len(zmin))
    h = np.where(cnt >= prm.min_ground_cell_points, tot / np.maximum(cnt, 1), 0.0)
    return h.reshape(shape), lo, cell
