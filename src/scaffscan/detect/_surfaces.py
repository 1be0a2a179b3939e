"""Large vertical surfaces that are not scaffold: sheeting, hoarding, the sides of cabins.

A scaffold has no vertical surface wider than about a toe-board's height: its tubes are thin and
its boards (toe-boards, deck edges) are strips 0.15–0.2 m tall. Sheeting and debris netting
wrapped around a bay, hoardings and cabin walls are vertical planes a metre or more across, and
where two of them meet the corner reads like a tube. :func:`mask_surfaces` finds them so the
tube and board detectors never see them (the building wall is already gone: ``level_cloud``).

Method: cells of ``cell`` metres; a cell is planar where its points' covariance has one small
and two large spreads and its normal is horizontal; neighbouring planar cells that are coplanar
join into planes (at least ``SurfaceParams.band_cells`` cells spanning ``band_width`` both
ways: the bands of debris netting between the rails seen through it are planes too), planes in
one plane join, and each grows over its plane into connected pieces (two sheets in one plane
with a gap between them are two); a piece is a surface when its cells cover ``min_area``, it
is at least ``min_width`` wide and tall, and solid (a stair stringer or a toe-board is one long
narrow strip, and two crossing stringers are no surface either); every point within a few
noise widths of such a surface, in its cells or the cells next to them (the corners where two
surfaces meet), is masked.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from scaffscan._validate import check_positive
from scaffscan.cloud import PointCloud
from scaffscan.detect._param_check import check_params_type
from scaffscan.detect._surface_params import SurfaceParams
from scaffscan.typing import BoolArray, FloatArray, IntArray

__all__ = ["Surface", "find_surfaces", "mask_surfaces"]


@dataclass(frozen=True)
class Surface:
    """One large vertical surface found in a cloud.

    ``points`` are the indices (m,) of its points in the cloud; ``outline`` its rectangle
    (4, 3) in its plane, bottom edge first then the top edge (corners in order round), from the
    points' extent along the plane's horizontal direction and in height; ``normal`` its unit
    horizontal normal (3,); ``rms`` the points' spread off the plane, metres.
    """

    points: IntArray
    outline: FloatArray
    normal: FloatArray
    rms: float

    @property
    def width(self) -> float:
        """Horizontal extent, metres."""
        return float(np.linalg.norm(self.outline[1] - self.outline[0]))

    @property
    def height(self) -> float:
        """Vertical extent, metres."""
        return float(self.outline[2, 2] - self.outline[1, 2])


def _moments(
    xyz: FloatArray, inverse: IntArray, n: int
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Per cell: point count (n,), mean (n, 3), covariance (n, 3, 3)."""
    count = np.bincount(inverse, minlength=n).astype(np.float64)
    mean = (
        np.stack([np.bincount(inverse, xyz[:, k], n) for k in range(3)], axis=1).astype(np.float64)
        / count[:, None]
    )
    cov = np.empty((n, 3, 3))
    for a in range(3):
        for b in range(a, 3):
            s = np.bincount(inverse, xyz[:, a] * xyz[:, b], n) / count - mean[:, a] * mean[:, b]
            cov[:, a, b] = cov[:, b, a] = s
    return count, mean, cov


@dataclass(frozen=True)
class _Cells:
    """The occupied cubic cells of a cloud: their sorted ``keys`` (k,), the cell of each point
    ``inverse`` (n,), the grid ``dims`` (3,), and per cell its point ``count``, ``mean`` (k, 3)
    and covariance ``cov`` (k, 3, 3)."""

    keys: IntArray
    inverse: IntArray
    dims: IntArray
    count: FloatArray
    mean: FloatArray
    cov: FloatArray

    @classmethod
    def of(cls, xyz: FloatArray, cell: float) -> _Cells:
        ijk = np.floor((xyz - xyz.min(axis=0)) / cell).astype(np.int64)
        dims = ijk.max(axis=0) + 3
        ijk += 1
        keys = (ijk[:, 0] * dims[1] + ijk[:, 1]) * dims[2] + ijk[:, 2]
        cells, inverse = np.unique(keys, return_inverse=True)
        count, mean, cov = _moments(xyz, inverse, len(cells))
        return cls(cells, inverse, dims, count, mean, cov)

    def ijk(self, rows: IntArray) -> IntArray:
        """Grid indices (m, 3) of the cells ``rows``."""
        d = self.dims
        return np.stack(np.unravel_index(self.keys[rows], (d[0], d[1], d[2])), axis=1)

    def key(self, ijk: IntArray) -> IntArray:
        """Keys (m,) of the grid indices ``ijk`` (m, 3)."""
        d = self.dims
        out: IntArray = (ijk[:, 0] * d[1] + ijk[:, 1]) * d[2] + ijk[:, 2]
        return out


def mask_surfaces(
    cloud: PointCloud,
    *,
    cell: float = 0.2,
    min_area: float = 1.0,
    min_width: float = 0.4,
    params: SurfaceParams | None = None,
) -> BoolArray:
    """Points on large vertical surfaces (sheeting, hoarding, cabin walls): see the module notes.

    Parameters
    ----------
    cloud : PointCloud
        Points in a levelled frame (z up), metres; usually the scaffold part of ``level_cloud``.
    cell : float
        Cell edge, metres.
    min_area : float
        Smallest surface, square metres.
    min_width : float
        Smallest extent of a surface in its plane, both ways, metres (from the 2nd to the
        98th percentile of its points; a narrow sheet, the part of an end sheet seen past the
        front one).
    params : SurfaceParams, optional
        The inner thresholds (planar cells, coplanar neighbours, solidity, the band masked);
        ``SurfaceParams()`` where ``None``.

    Returns
    -------
    ndarray of bool, shape (n,)
        True for points on such a surface.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> sheet = np.column_stack([rng.uniform(0, 2, 20000), np.full(20000, 1.2),
    ...                          rng.uniform(0, 2, 20000)])
    >>> tube = np.column_stack([np.full(5000, 0.5), 1.0 + 0.024 * np.cos(np.linspace(0, 3, 5000)),
    ...                         rng.uniform(0, 2, 5000)])
    >>> m = mask_surfaces(PointCloud(np.vstack([sheet, tube])))
    >>> bool(m[:20000].mean() > 0.95), int(m[20000:].sum())
    (True, 0)
    """
    out = np.zeros(len(cloud), dtype=bool)
    for surface in find_surfaces(
        cloud, cell=cell, min_area=min_area, min_width=min_width, params=params
    ):
        out[surface.points] = True
    return out


def find_surfaces(
    cloud: PointCloud,
    *,
    cell: float = 0.2,
    min_area: float = 1.0,
    min_width: float = 0.4,
    params: SurfaceParams | None = None,
) -> list[Surface]:
    """The large vertical surfaces of :func:`mask_surfaces`, one :class:`Surface` each, with
    the same parameters; their points are what ``mask_surfaces`` masks.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> sheet = np.column_stack([rng.uniform(0, 2, 20000), np.full(20000, 1.2),
    ...                          rng.uniform(0, 2, 20000)])
    >>> [s] = find_surfaces(PointCloud(sheet))
    >>> round(s.width, 1), round(s.height, 1)
    (2.0, 2.0)
    """
    check_positive(cell, name="cell")
    check_positive(min_area, name="min_area")
    check_positive(min_width, name="min_width")
    prm = check_params_type(params, SurfaceParams)
    xyz = cloud.xyz
    found: list[Surface] = []
    if len(xyz) < prm.min_cell_points:
        return found
    cs = _Cells.of(xyz, cell)
    idx, normal = _planar_cells(cs, prm)
    if len(idx) < prm.band_cells:
        return found
    label, n_comp = _join_coplanar(cs, idx, normal, cell, prm)
    sizes = np.bincount(label, minlength=n_comp)
    planes: list[tuple[IntArray, FloatArray, float, float]] = []
    for g in np.nonzero(sizes >= prm.band_cells)[0]:
        members = idx[label == g]
        got = _surface_points(cs, members, xyz, cell=cell, min_width=prm.band_width, prm=prm)
        if got is not None:
            planes.append(got)
    for hit, n, rms, tol in _coplanar_groups(xyz, planes):
        found += _pieces(xyz, hit, n, rms, tol, cell, min_area, min_width, prm)
    return _distinct(found, len(xyz))


def _coplanar_groups(
    xyz: FloatArray, planes: list[tuple[IntArray, FloatArray, float, float]]
) -> list[tuple[IntArray, FloatArray, float, float]]:
    """The surfaces found, those in one plane (the bands of one sheet) joined: normals within
    about 8 degrees, each one's centre within twice the other's band of its plane."""
    groups: list[list[tuple[IntArray, FloatArray, float, float]]] = []
    centres: list[FloatArray] = []
    for pl in sorted(planes, key=lambda x: -len(x[0])):
        c = xyz[pl[0]].mean(axis=0)
        for grp, c0 in zip(groups, centres, strict=True):
            n0, tol0 = grp[0][1], grp[0][3]
            if abs(float(pl[1] @ n0)) > 0.99 and abs(float((c - c0) @ n0)) <= 2 * tol0:
                grp.append(pl)
                break
        else:
            groups.append([pl])
            centres.append(c)
    out = []
    for grp in groups:
        if len(grp) == 1:
            out.append(grp[0])
            continue
        on = np.zeros(len(xyz), dtype=bool)
        for g in grp:
            on[g[0]] = True
        out.append((np.flatnonzero(on), grp[0][1], grp[0][2], grp[0][3]))
    return out


def _pieces(
    xyz: FloatArray,
    hit: IntArray,
    n: FloatArray,
    rms: float,
    tol: float,
    cell: float,
    min_area: float,
    min_width: float,
    prm: SurfaceParams,
) -> list[Surface]:
    """The surface of points ``hit`` grown over its plane, one :class:`Surface` per connected
    piece: every point within ``tol`` of the plane in a cell (``cell`` square, in the plane)
    connected to the surface's own cells through cells holding such points. A toe-board or
    rail standing just inside a sheet (or seen through netting) spoils the planar cells along
    its row, which would cut the sheet into bands; two sheets in one plane with a gap between
    them are two pieces. A piece counts where its cells cover ``min_area``, it spans
    ``min_width`` both ways and is solid (``SurfaceParams.fill``); the points of a piece
    that is not, two cells or less beside one that is, go with it (masked, outside its
    outline)."""
    centre = xyz[hit].mean(axis=0)
    near = np.flatnonzero(np.abs((xyz - centre) @ n) <= tol)
    u = np.array([-n[1], n[0], 0.0])
    u /= max(float(np.linalg.norm(u)), 1e-12)
    p = xyz[near]
    ij = np.floor(np.column_stack([p @ u, p[:, 2]]) / cell).astype(np.int64)
    ij -= ij.min(axis=0)
    w = int(ij[:, 1].max()) + 3
    keys = (ij[:, 0] + 1) * w + ij[:, 1] + 1
    cells, inverse, count = np.unique(keys, return_inverse=True, return_counts=True)
    occupied = count >= _GROW_MIN_POINTS
    on = np.zeros(len(xyz), dtype=bool)
    on[hit] = True
    seed = np.zeros(len(cells), dtype=bool)
    seed[inverse[on[near]]] = True
    rows, cols = [], []
    for dk in (1, w - 1, w, w + 1):
        j = np.searchsorted(cells, cells + dk)
        j = np.minimum(j, len(cells) - 1)
        ok = (cells[j] == cells + dk) & occupied & occupied[j]
        rows.append(np.flatnonzero(ok))
        cols.append(j[ok])
    r, c = np.concatenate(rows), np.concatenate(cols)
    graph = coo_matrix((np.ones(len(r)), (r, c)), shape=(len(cells), len(cells)))
    _, label = connected_components(graph, directed=False)
    keep_cell = occupied | seed
    kept: list[IntArray] = []
    is_near = np.zeros(len(xyz), dtype=bool)
    is_near[near] = True
    rest: list[IntArray] = [hit[~is_near[hit]]]
    for lab in np.unique(label[seed & occupied]):
        mine = keep_cell & (label == lab)
        pts = near[mine[inverse]]
        if _solid_piece(xyz[pts], u, int(mine.sum()), cell, min_area, min_width, prm.fill):
            kept.append(pts)
        else:
            rest.append(pts)
    if not kept:
        return []
    lo = np.array([float((xyz[k] @ u).min()) for k in kept])
    hi = np.array([float((xyz[k] @ u).max()) for k in kept])
    parts = list(kept)
    for pts in rest:  # a scrap of the plane beside a piece goes with it
        if len(pts) == 0:
            continue
        s = float(np.median(xyz[pts] @ u))
        gap = np.maximum(np.maximum(lo - s, s - hi), 0.0)
        j = int(np.argmin(gap))
        if gap[j] <= 2 * cell:
            parts[j] = np.concatenate([parts[j], pts])
    out = []
    for k, pp in zip(kept, parts, strict=True):
        mask = np.zeros(len(xyz), dtype=bool)
        mask[pp] = True
        out.append(Surface(np.flatnonzero(mask), _outline(xyz[k], n), n, rms))
    return out


def _solid_piece(
    pts: FloatArray,
    u: FloatArray,
    n_cells: int,
    cell: float,
    min_area: float,
    min_width: float,
    fill: float,
) -> bool:
    """Whether a piece of a plane (its points ``pts``, horizontal direction ``u``, ``n_cells``
    occupied cells) is a surface: ``min_area`` of cells, ``min_width`` wide and tall (the
    2nd to 98th percentiles of its points) and solid: its points fill ``fill`` of its
    rectangle in half cells (a sheet or netting fills it all; the face of a frame, its rails,
    toe-boards and uprights crossing one plane, fills a third)."""
    if n_cells * cell**2 < min_area:
        return False
    s = pts @ u
    width = float(np.percentile(s, 98) - np.percentile(s, 2))
    height = float(np.percentile(pts[:, 2], 98) - np.percentile(pts[:, 2], 2))
    if min(width, height) < min_width:
        return False
    half = cell / 2
    i = np.floor((s - s.min()) / half).astype(np.int64)
    j = np.floor((pts[:, 2] - pts[:, 2].min()) / half).astype(np.int64)
    grid = np.zeros((int(i.max()) + 1, int(j.max()) + 1), dtype=bool)
    grid[i, j] = True
    return int(grid.sum()) * half**2 >= fill * (width + half) * (height + half)


_GROW_MIN_POINTS = 3
"""A plane cell joins a growing surface where it holds at least this many points on it."""


def _distinct(found: list[Surface], n: int) -> list[Surface]:
    """The surfaces, largest first, less any whose points (indices below ``n``) are mostly
    another's (the bands of one sheet each grew into all of it)."""
    out: list[Surface] = []
    taken = np.zeros(n, dtype=bool)
    for sf in sorted(found, key=lambda x: -len(x.points)):
        if len(sf.points) and taken[sf.points].mean() > 0.5:
            continue
        out.append(sf)
        taken[sf.points] = True
    return out


def _outline(pts: FloatArray, normal: FloatArray) -> FloatArray:
    """The rectangle (4, 3) in the plane of ``pts`` (normal ``normal``, horizontal) spanning
    their extent: bottom-start, bottom-end, top-end, top-start."""
    n = np.array([normal[0], normal[1], 0.0])
    n /= max(float(np.linalg.norm(n)), 1e-12)
    u = np.array([-n[1], n[0], 0.0])
    if u[0] < -1e-9 or (abs(u[0]) <= 1e-9 and u[1] < 0):
        u = -u
    s = pts @ u
    off = float(np.median(pts @ n))
    s0, s1 = float(s.min()), float(s.max())
    z0, z1 = float(pts[:, 2].min()), float(pts[:, 2].max())
    a, b = s0 * u + off * n, s1 * u + off * n
    return np.array([[a[0], a[1], z0], [b[0], b[1], z0], [b[0], b[1], z1], [a[0], a[1], z1]])


def _planar_cells(cs: _Cells, prm: SurfaceParams) -> tuple[IntArray, FloatArray]:
    """The planar cells with a horizontal normal (rows into ``cs``), and every cell's normal."""
    w, v = np.linalg.eigh(cs.cov)
    sd = np.sqrt(np.clip(w, 0.0, None))
    normal = v[:, :, 0]
    planar = (
        (cs.count >= prm.min_cell_points)
        & (sd[:, 1] >= prm.spread)
        & (sd[:, 0] <= prm.flat * sd[:, 1])
        & (np.abs(normal[:, 2]) <= prm.max_nz)
    )
    return np.nonzero(planar)[0], normal


def _join_coplanar(
    cs: _Cells, idx: IntArray, normal: FloatArray, cell: float, prm: SurfaceParams
) -> tuple[IntArray, int]:
    """Surface label (m,) of each planar cell ``idx`` and the count: coplanar neighbours among
    the 26 around each planar cell join."""
    pkeys = cs.keys[idx]  # sorted, as np.unique returns them
    ci = cs.ijk(idx)
    rows, cols = [], []
    for dx in (-1, 0, 1):
        for dy in (-1, 0, 1):
            for dz in (-1, 0, 1):
                if (dx, dy, dz) <= (0, 0, 0):
                    continue
                nk = cs.key(ci + np.array([dx, dy, dz]))
                j = np.minimum(np.searchsorted(pkeys, nk), len(pkeys) - 1)
                j[pkeys[j] != nk] = -1
                has = np.nonzero(j >= 0)[0]
                if len(has) == 0:
                    continue
                a, b = idx[has], idx[j[has]]
                same = np.abs(np.einsum("ij,ij->i", normal[a], normal[b])) > prm.coplanar_cos
                gap = np.abs(np.einsum("ij,ij->i", cs.mean[b] - cs.mean[a], normal[a]))
                keep = same & (gap < prm.coplanar_offset * cell)
                rows.append(has[keep])
                cols.append(j[has][keep])
    m = len(idx)
    if rows:
        r, c = np.concatenate(rows), np.concatenate(cols)
    else:
        r = c = np.zeros(0, dtype=np.int64)
    graph = coo_matrix((np.ones(len(r)), (r, c)), shape=(m, m))
    n_comp, label = connected_components(graph, directed=False)
    return np.asarray(label), int(n_comp)


def _surface_points(
    cs: _Cells,
    members: IntArray,
    xyz: FloatArray,
    *,
    cell: float,
    min_width: float,
    prm: SurfaceParams,
) -> tuple[IntArray, FloatArray, float, float] | None:
    """The points on the surface of the cells ``members``, in its cells or the cells next to
    them (the corners where surfaces meet), its unit normal (3,), its rms off the plane and the
    distance from it within which a point is on it; ``None`` where it is no vertical, wide,
    solid surface."""
    # the surface's plane from its cells' points (count-weighted moments)
    wgt = cs.count[members]
    centre = (cs.mean[members] * wgt[:, None]).sum(axis=0) / wgt.sum()
    d = cs.mean[members] - centre
    scatter = (cs.cov[members] * wgt[:, None, None]).sum(axis=0) + (
        d[:, :, None] * d[:, None, :] * wgt[:, None, None]
    ).sum(axis=0)
    ew, ev = np.linalg.eigh(scatter / wgt.sum())
    n = ev[:, 0]
    if abs(n[2]) > prm.max_nz:
        return None
    # extent in the plane: the cells' centres along the plane's two directions
    spread = np.sqrt(np.clip(ew[1:], 0.0, None)) * np.sqrt(12.0)
    if spread.min() < min_width or len(members) * cell**2 < prm.fill * spread.prod():
        return None
    rms = float(np.sqrt(max(ew[0], 0.0)))
    tol = max(prm.min_tol, prm.tol_sigmas * rms)
    # the surface's cells and their neighbours (corners where surfaces meet)
    mc = cs.ijk(members)
    near_keys = np.unique(
        np.concatenate(
            [
                cs.key(mc + o)
                for o in np.stack(
                    np.meshgrid([-1, 0, 1], [-1, 0, 1], [-1, 0, 1], indexing="ij"), -1
                ).reshape(-1, 3)
            ]
        )
    )
    cand = np.isin(cs.keys[cs.inverse], near_keys)
    dist = np.abs((xyz[cand] - centre) @ n)
    hit: IntArray = np.nonzero(cand)[0][dist <= tol]
    return hit, np.asarray(n, dtype=np.float64), rms, tol
