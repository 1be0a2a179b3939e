"""Per-voxel features of a cloud: multi-scale covariance, height above ground, density, and the
distance to the nearest vertical line. Vectorised numpy throughout (no loop over points).

The cloud is first reduced to voxels (:func:`voxelize`); each feature is computed once per voxel
and every input point takes its voxel's row. Neighbourhoods are cubes of cells, so that a scale
costs a sort and 27 look-ups whatever the density: at radius ``r`` the cells have edge
``2 r / 3`` and a voxel's neighbourhood is the 3 x 3 x 3 block around its cell.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import numpy.typing as npt
from scipy import ndimage
from scipy.spatial import cKDTree

from scaffscan.segment._params import SegmentParams
from scaffscan.typing import FloatArray, IntArray

__all__ = [
    "Voxels",
    "covariance_features",
    "feature_names",
    "features_near_lines",
    "voxel_features",
    "voxelize",
]

_SCALE_FEATURES = (
    "log_count",
    "linearity",
    "planarity",
    "scattering",
    "verticality",
    "normal_z",
    "line_along",
    "line_across",
    "normal_along",
    "normal_across",
    "sigma1",
    "sigma2",
    "sigma3",
    "offset_normal",
    "offset_z",
)
"""Features of each scale, in column order (see :func:`covariance_features`)."""

_GLOBAL_FEATURES = ("height_above_ground", "log_points", "line_distance")
"""Features that do not depend on a scale, after the scales' columns."""

_LINE_RADIUS = 1
"""Index into ``SegmentParams.radii`` of the scale whose verticality and linearity find
vertical lines and the façade direction (the middle one of three)."""

_VERTICAL = 0.9
"""|e1_z| above which a linear neighbourhood is a vertical line (about 25 degrees from plumb)."""

_LINEAR = 0.6
"""Linearity above which a neighbourhood is a line."""

_HORIZONTAL = 0.2
"""|e1_z| below which a linear neighbourhood is a horizontal line (façade direction)."""

_MAX_GRID_CELLS = 4_000_000
"""A plan grid (ground, vertical lines) is coarsened until it has at most this many cells."""


@dataclass(frozen=True)
class Voxels:
    """A cloud reduced to voxels.

    Attributes
    ----------
    centres : ndarray of shape (m, 3)
        Mean of each voxel's points, metres, relative to ``origin``.
    counts : ndarray of shape (m,)
        Points per voxel.
    inverse : ndarray of shape (n,)
        The voxel of each input point.
    origin : ndarray of shape (3,)
        Subtracted from the points (their minimum), so that site-grid coordinates keep their
        precision.
    """

    centres: FloatArray
    counts: IntArray
    inverse: IntArray
    origin: FloatArray


def voxelize(xyz: FloatArray, voxel: float) -> Voxels:
    """Reduce points of shape (n, 3) to voxels of edge ``voxel`` metres.

    Examples
    --------
    >>> v = voxelize(np.array([[0.0, 0, 0], [0.001, 0, 0], [1.0, 0, 0]]), 0.02)
    >>> len(v.centres), v.counts.tolist(), v.inverse.tolist()
    (2, [2, 1], [0, 0, 1])
    """
    origin = xyz.min(axis=0)
    local = xyz - origin
    ijk = np.floor(local / voxel).astype(np.int64)
    dims = ijk.max(axis=0) + 1
    key = (ijk[:, 0] * dims[1] + ijk[:, 1]) * dims[2] + ijk[:, 2]
    _, inverse, counts = np.unique(key, return_inverse=True, return_counts=True)
    inverse = inverse.ravel()
    m = len(counts)
    centres = np.empty((m, 3))
    for d in range(3):
        centres[:, d] = np.bincount(inverse, weights=local[:, d], minlength=m) / counts
    return Voxels(centres=centres, counts=counts.astype(np.int64), inverse=inverse, origin=origin)


def _block_sums(p: FloatArray, cell: float) -> tuple[FloatArray, IntArray]:
    """Sums (count, x, y, z, xx, xy, xz, yy, yz, zz) over each cell's 3 x 3 x 3 block of cells of
    edge ``cell``, and the cell of each point: shapes (c, 10) and (m,)."""
    ijk = np.floor(p / cell).astype(np.int64) + 1
    dims = ijk.max(axis=0) + 2
    key = (ijk[:, 0] * dims[1] + ijk[:, 1]) * dims[2] + ijk[:, 2]
    cells, inv_raw = np.unique(key, return_inverse=True)
    inv: IntArray = inv_raw.ravel().astype(np.int64)
    c = len(cells)
    terms = [np.ones(len(p)), p[:, 0], p[:, 1], p[:, 2]]
    terms += [p[:, a] * p[:, b] for a, b in ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))]
    own = np.asarray(
        np.stack([np.bincount(inv, weights=t, minlength=c) for t in terms], axis=1),
        dtype=np.float64,
    )
    block: FloatArray = np.zeros_like(own)
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            for dk in (-1, 0, 1):
                want = cells + (di * dims[1] + dj) * dims[2] + dk
                pos = np.minimum(np.searchsorted(cells, want), c - 1)
                hit = cells[pos] == want
                block[hit] += own[pos[hit]]
    return block, inv


@dataclass(frozen=True)
class _Scale:
    """Eigen-decomposition of every cell's block at one radius (internal)."""

    radius: float
    inv: IntArray
    n: FloatArray
    mean: FloatArray
    vals: FloatArray
    vecs: FloatArray


def _scale(p: FloatArray, radius: float, rows: IntArray | None = None) -> _Scale:
    """Eigen-decomposition of the blocks at ``radius``; with ``rows``, only of the cells those
    points lie in (``inv`` then indexes them for ``p[rows]``)."""
    block, inv = _block_sums(p, 2.0 * radius / 3.0)
    if rows is not None:
        cells, local = np.unique(inv[rows], return_inverse=True)
        block, inv = block[cells], local.ravel().astype(np.int64)
    n = block[:, 0]
    mean = block[:, 1:4] / n[:, None]
    s = block[:, 4:10] / n[:, None]
    cov = np.empty((len(n), 3, 3))
    for col, (a, b) in enumerate(((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))):
        cov[:, a, b] = cov[:, b, a] = s[:, col] - mean[:, a] * mean[:, b]
    vals, vecs = np.linalg.eigh(cov)
    return _Scale(radius, inv, n, mean, np.maximum(vals, 0.0), vecs)


def _linearity(sc: _Scale) -> FloatArray:
    l1 = sc.vals[:, 2]
    return np.where(l1 > 0, (l1 - sc.vals[:, 1]) / np.where(l1 > 0, l1, 1.0), 0.0)


def covariance_features(
    p: FloatArray, radius: float, facade: FloatArray
) -> npt.NDArray[np.float32]:
    """Covariance features of each point's neighbourhood at ``radius``: shape (m, 15).

    Columns: log of the neighbours' count; linearity ``(l1 - l2) / l1``, planarity
    ``(l2 - l3) / l1``, scattering ``l3 / l1`` of the eigenvalues ``l1 >= l2 >= l3``;
    verticality ``|e1_z|`` of the principal direction and ``|e3_z|`` of the normal; the plan
    components of ``e1`` and ``e3`` along and across ``facade`` (a unit plan direction);
    ``sqrt(l1..l3)`` in metres; the point's offset from the neighbourhood's mean along the
    normal and in z, divided by ``radius``.

    Examples
    --------
    >>> t = np.linspace(0, 2, 200)
    >>> line = np.column_stack([t, 0 * t, 0 * t])
    >>> f = covariance_features(line, 0.15, np.array([1.0, 0.0]))
    >>> bool(f[100, 1] > 0.99), bool(f[100, 4] < 0.01), bool(f[100, 6] > 0.99)
    (True, True, True)
    """
    return _scale_features(p, _scale(p, radius), facade)


def _scale_features(p: FloatArray, sc: _Scale, facade: FloatArray) -> npt.NDArray[np.float32]:
    vals, vecs = sc.vals, sc.vecs
    l3, l2, l1 = vals[:, 0], vals[:, 1], vals[:, 2]
    e1, e3 = vecs[:, :, 2], vecs[:, :, 0]
    safe = np.where(l1 > 0, l1, 1.0)
    fx, fy = float(facade[0]), float(facade[1])
    cell_cols = [
        np.log1p(sc.n),
        _linearity(sc),
        np.where(l1 > 0, (l2 - l3) / safe, 0.0),
        np.where(l1 > 0, l3 / safe, 1.0),
        np.abs(e1[:, 2]),
        np.abs(e3[:, 2]),
        np.abs(e1[:, 0] * fx + e1[:, 1] * fy),
        np.abs(-e1[:, 0] * fy + e1[:, 1] * fx),
        np.abs(e3[:, 0] * fx + e3[:, 1] * fy),
        np.abs(-e3[:, 0] * fy + e3[:, 1] * fx),
        np.sqrt(l1),
        np.sqrt(l2),
        np.sqrt(l3),
    ]
    per_cell = np.stack(cell_cols, axis=1).astype(np.float32)
    d = p - sc.mean[sc.inv]
    off_n = np.abs(np.einsum("ij,ij->i", d, e3[sc.inv])) / sc.radius
    off_z = d[:, 2] / sc.radius
    out = np.empty((len(p), per_cell.shape[1] + 2), dtype=np.float32)
    out[:, :-2] = per_cell[sc.inv]
    out[:, -2] = off_n
    out[:, -1] = off_z
    return out


def _plan_grid(xy: FloatArray, cell: float) -> tuple[IntArray, tuple[int, int], float]:
    """Plan cells (i, j) of points (m, 2) relative to their minimum, the grid's shape and its
    cell (coarsened until the grid has at most ``_MAX_GRID_CELLS`` cells)."""
    lo = xy.min(axis=0)
    ext = xy.max(axis=0) - lo
    while (ext[0] / cell + 1) * (ext[1] / cell + 1) > _MAX_GRID_CELLS:
        cell *= 2.0
    ij = np.floor((xy - lo) / cell).astype(np.int64)
    shape = (int(ij[:, 0].max()) + 1, int(ij[:, 1].max()) + 1)
    return ij, shape, cell


def height_above_ground(p: FloatArray, cell: float) -> FloatArray:
    """Height of each point (m, 3) above the ground: the lowest point of its plan cell of edge
    ``cell``, median-filtered over the 3 x 3 cells around (empty cells take the nearest
    filled cell's value first)."""
    ij, shape, _ = _plan_grid(p[:, :2], cell)
    low = np.full(shape, np.inf)
    np.minimum.at(low, (ij[:, 0], ij[:, 1]), p[:, 2])
    empty = ~np.isfinite(low)
    if empty.any():
        _, (ii, jj) = ndimage.distance_transform_edt(empty, return_indices=True)
        low = low[ii, jj]
    ground = ndimage.median_filter(low, size=3, mode="nearest")
    out: FloatArray = p[:, 2] - ground[ij[:, 0], ij[:, 1]]
    return out


def _facade_direction(sc: _Scale) -> FloatArray:
    """The plan direction (2,) most horizontal lines run along: the peak of their direction
    histogram (1 degree bins, modulo 180 degrees); x where there is no horizontal line."""
    e1 = sc.vecs[:, :, 2]
    ok = (_linearity(sc) > _LINEAR) & (np.abs(e1[:, 2]) < _HORIZONTAL)
    counts = np.bincount(sc.inv, minlength=len(sc.n))[ok]
    if counts.sum() == 0:
        return np.array([1.0, 0.0])
    ang = np.mod(np.arctan2(e1[ok, 1], e1[ok, 0]), np.pi)
    hist = np.bincount((ang / np.pi * 180).astype(np.int64) % 180, weights=counts, minlength=180)
    smooth = ndimage.uniform_filter1d(hist, 5, mode="wrap")
    theta = (np.argmax(smooth) + 0.5) * np.pi / 180
    return np.array([np.cos(theta), np.sin(theta)])


def line_distance(
    p: FloatArray, vertical: npt.NDArray[np.bool_], params: SegmentParams
) -> FloatArray:
    """Plan distance of each point (m, 3) to the nearest vertical line, clipped at
    ``params.max_line_distance``: plan cells of edge ``params.upright_cell`` whose ``vertical``
    points cover at least ``params.upright_min_height`` of distinct heights (voxel layers)."""
    far = float(params.max_line_distance)
    if not vertical.any():
        return np.full(len(p), far)
    q = p[vertical]
    ij, shape, cell = _plan_grid(q[:, :2], params.upright_cell)
    lo = q[:, :2].min(axis=0)
    layer = np.floor(q[:, 2] / params.voxel).astype(np.int64)
    flat = ij[:, 0] * shape[1] + ij[:, 1]
    pairs = np.unique(flat * (int(layer.max()) + 1) + layer)
    per_cell = np.bincount(pairs // (int(layer.max()) + 1), minlength=shape[0] * shape[1])
    lines = np.flatnonzero(per_cell * params.voxel >= params.upright_min_height)
    if len(lines) == 0:
        return np.full(len(p), far)
    centres = lo + (np.column_stack([lines // shape[1], lines % shape[1]]) + 0.5) * cell
    dist, _ = cKDTree(centres).query(p[:, :2], k=1, distance_upper_bound=far)
    out: FloatArray = np.minimum(dist, far)
    return out


def feature_names(params: SegmentParams) -> tuple[str, ...]:
    """Column names of :func:`voxel_features`: ``linearity@0.15`` ..., then the global ones."""
    per_scale = [f"{name}@{r:g}" for r in params.radii for name in _SCALE_FEATURES]
    return (*per_scale, *_GLOBAL_FEATURES)


def voxel_features(
    vox: Voxels, params: SegmentParams, rows: IntArray | None = None
) -> npt.NDArray[np.float32]:
    """The feature matrix of the voxels (of ``rows`` of them only, where given, as training
    does): shape (m, len(feature_names(params))), float32."""
    return features_near_lines(vox, params, rows=rows, near_only=False)[0]


def features_near_lines(
    vox: Voxels, params: SegmentParams, *, rows: IntArray | None = None, near_only: bool = True
) -> tuple[npt.NDArray[np.float32], IntArray]:
    """Features of ``rows`` (default all voxels) and those rows; with ``near_only``, only of the
    voxels closer than ``params.max_line_distance`` to a vertical line in plan (no scaffold
    member lies farther from its uprights)."""
    p = vox.centres
    k_mid = min(_LINE_RADIUS, len(params.radii) - 1)
    mid = _scale(p, params.radii[k_mid])
    facade = _facade_direction(mid)
    vertical = ((np.abs(mid.vecs[:, 2, 2]) > _VERTICAL) & (_linearity(mid) > _LINEAR))[mid.inv]
    dist = line_distance(p, vertical, params)
    take = np.arange(len(p)) if rows is None else np.asarray(rows, dtype=np.int64)
    if near_only:
        take = take[dist[take] < params.max_line_distance]
    glob = np.column_stack(
        [
            height_above_ground(p, params.ground_cell)[take],
            np.log(vox.counts[take].astype(np.float64)),
            dist[take],
        ]
    ).astype(np.float32)
    if rows is None and not near_only:
        scales = [mid if k == k_mid else _scale(p, r) for k, r in enumerate(params.radii)]
        cols = [_scale_features(p, sc, facade) for sc in scales]
        return np.concatenate([*cols, glob], axis=1), take
    mid = replace(mid, inv=mid.inv[take])
    scales = [mid if k == k_mid else _scale(p, r, take) for k, r in enumerate(params.radii)]
    cols = [_scale_features(p[take], sc, facade) for sc in scales]
    return np.concatenate([*cols, glob], axis=1), take
