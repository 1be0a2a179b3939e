"""What the detectors ignore in a levelled scan: the ground band (but for the feet of structure
standing on it), the wall and what is behind it, isolated specks, and clutter (ground-standing
objects, low and away from the scaffold's footprint), from connected clusters of cubic cells."""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import numpy as np

from scaffscan.detect._level_geometry import _dilate, _grid_index
from scaffscan.detect._level_ground import _ground_height
from scaffscan.detect._level_params import LevelParams
from scaffscan.typing import BoolArray, FloatArray, IntArray

__all__ = ["_masks"]


def _masks(
    p: FloatArray,
    sample: FloatArray,
    *,
    ground_rms: float,
    wall_rms: float | None,
    no_ground: bool = False,
    plane: tuple[FloatArray, float] | None = None,
    faces: Sequence[tuple[FloatArray, float]] = (),
    gen: np.random.Generator,
    prm: LevelParams,
) -> dict[str, BoolArray]:
    """The masks of :func:`level_cloud` over the local points ``p`` (n, 3).

    ``faces`` are the building's other faces (outward plan normal (2,), offset: the building
    where ``n . xy < d``): the wall mask ends at each of them, so that a run standing along a
    side or the far face of the building, behind the wall's plane, stays scaffold.

    With ``no_ground`` the ground mask is empty and heights are ``z`` itself; else heights
    are measured from the ground ``plane`` (normal, offset; default z = 0), plus the ground's
    residual height on a coarse grid.
    """
    n = len(p)
    tol = float(np.clip(prm.ground_sigmas * ground_rms, prm.ground_tol_min, prm.ground_tol_max))
    if no_ground:
        z = p[:, 2].copy()
    else:
        z = p[:, 2] - _plane_z(p, plane)
        rel = np.c_[sample[:, :2], sample[:, 2] - _plane_z(sample, plane)]
        h, h_lo, h_cell = _ground_height(rel, tol, prm)
        z -= h.ravel()[_grid_index(p, h_lo, h_cell, h.shape)]
    if wall_rms is not None:
        wall_tol = float(
            np.clip(
                prm.wall_sigmas * wall_rms + prm.wall_tol_pad, prm.wall_tol_min, prm.wall_tol_max
            )
        )
        wall = _behind_face(p, z, wall_tol, tol)
        for n2, d in faces:
            wall &= p[:, :2] @ n2 < d + wall_tol
    else:
        wall = np.zeros(n, dtype=bool)
    ground = (z < tol) & ~wall & (not no_ground)
    if not no_ground:
        ground &= ~_standing_feet(p, z, ground, wall, tol, prm)
    rest = np.flatnonzero(~(ground | wall))
    noise = np.zeros(n, dtype=bool)
    clutter = np.zeros(n, dtype=bool)
    if len(rest):
        is_noise, is_clutter = _clusters(p[rest], z[rest], gen, prm)
        noise[rest[is_noise]] = True
        clutter[rest[is_clutter]] = True
    scaffold = ~(ground | wall | noise | clutter)
    return {
        "ground": ground,
        "wall": wall,
        "noise": noise,
        "clutter": clutter,
        "scaffold": scaffold,
    }


_FACE_BIN = 0.25
"""Plan bins along the wall (x) in which its face is looked for, metres."""
_FACE_Z_BIN = 0.1
"""Height bins a face bin's points fill, metres."""
_FACE_FILL_SHARE = 0.5
"""A bin shows the face where its points fill this share of the height bins that the fullest
bin fills (a wall is filled over its height, windows and all; the tubes of a run round the
corner cross the face's plane at a few heights only)."""
_FACE_EDGE_SHARE = 0.2
"""A bin next to the face's extent that fills this share is the face's end (a wall seen only
high up at its end); the tubes of a run round the corner fill less."""
_FACE_FILL = 1.0
"""Gaps in the face shorter than this along x (a doorway, a shadow) are the wall's, metres; a
longer gap is too where every bin of it fills ``_FACE_EDGE_SHARE`` (the wall seen above a sheet)."""
_FACE_REACH = 0.1
"""The wall ends this far past its last face bin (its corner: the building's side face stands
there), metres."""


def _behind_face(p: FloatArray, z: FloatArray, wall_tol: float, tol: float) -> BoolArray:
    """The wall mask: points on or behind the wall's face (y < ``wall_tol``) where, along x, the
    face is seen; past the building's end (another run round its corner) nothing is the wall.

    The face's extent along x is the set of ``_FACE_BIN`` bins whose points within ``wall_tol``
    of y = 0, above the ground band, fill ``_FACE_FILL_SHARE`` of the height bins the fullest
    bin fills; gaps up to ``_FACE_FILL``, or filling ``_FACE_EDGE_SHARE`` all along, filled, a
    bin next to it filling ``_FACE_EDGE_SHARE`` added, reaching ``_FACE_REACH`` past its ends.
    """
    behind = p[:, 1] < wall_tol
    face = behind & (p[:, 1] > -wall_tol) & (z > tol)
    if not face.any():
        return behind
    x0 = float(p[:, 0].min())
    nb = int((float(p[:, 0].max()) - x0) / _FACE_BIN) + 1
    idx = np.minimum(((p[:, 0] - x0) / _FACE_BIN).astype(np.int64), nb - 1)
    zi = np.floor((z[face] - tol) / _FACE_Z_BIN).astype(np.int64)
    pairs = np.unique(idx[face] * (int(zi.max()) + 1) + zi)
    filled = np.bincount(pairs // (int(zi.max()) + 1), minlength=nb)
    seen = filled >= _FACE_FILL_SHARE * filled.max()
    if seen.all() or not seen.any():
        return behind
    on = np.flatnonzero(seen)
    fill = seen.copy()
    edge = filled >= _FACE_EDGE_SHARE * filled.max()
    for a, b in itertools.pairwise(on):
        # a short gap, or one where the face shows in part all along (sheeting in front of
        # the wall hides its lower part): between two stretches of face, the wall goes on
        if (b - a - 1) * _FACE_BIN <= _FACE_FILL or edge[a + 1 : b].all():
            fill[a:b] = True
    # a partly seen bin at either end of the extent is the wall's end
    grown = fill.copy()
    grown[1:] |= fill[:-1] & edge[1:]
    grown[:-1] |= fill[1:] & edge[:-1]
    fill = grown
    # the extent's ends, in metres, reach a little past the outermost face point of a bin
    starts = np.flatnonzero(fill & ~np.r_[False, fill[:-1]])
    ends = np.flatnonzero(fill & ~np.r_[fill[1:], False])
    keep = np.zeros(len(p), dtype=bool)
    fx = p[face, 0]
    fi = idx[face]
    for a, b in zip(starts, ends, strict=True):
        sel = (fi >= a) & (fi <= b)
        lo, hi = float(fx[sel].min()) - _FACE_REACH, float(fx[sel].max()) + _FACE_REACH
        keep |= (p[:, 0] >= lo) & (p[:, 0] <= hi)
    out: BoolArray = behind & keep
    return out


def _plane_z(p: FloatArray, plane: tuple[FloatArray, float] | None) -> FloatArray | float:
    """Height (n,) of the ground ``plane`` (normal, offset) under the points ``p`` (n, 3)."""
    if plane is None:
        return 0.0
    nv, d = plane
    out: FloatArray = (d - p[:, 0] * nv[0] - p[:, 1] * nv[1]) / nv[2]
    return out


def _standing_feet(
    p: FloatArray, z: FloatArray, ground: BoolArray, wall: BoolArray, tol: float, prm: LevelParams
) -> BoolArray:
    """Points of the ground band under structure that rises from it (base plates, upright feet).

    A plan cell (``prm.feet_cell``, 5 cm) holding at least ``prm.feet_min_points`` points between
    ``tol + prm.feet_clearance`` and ``prm.feet_top`` above the ground, and its eight
    neighbours, are taken out of the ground band.
    """
    out = np.zeros(len(p), dtype=bool)
    above = (~wall) & (z > tol + prm.feet_clearance) & (z < prm.feet_top)
    if above.sum() < 2:
        return out
    cell = prm.feet_cell
    q = p[above, :2]
    lo = q.min(axis=0) - 2 * cell
    shape = (int((q[:, 0].max() - lo[0]) / cell) + 3, int((q[:, 1].max() - lo[1]) / cell) + 3)
    if shape[0] * shape[1] > 50_000_000:
        return out
    counts = np.bincount(_grid_index(q, lo, cell, shape), minlength=shape[0] * shape[1])
    occ2 = (counts >= prm.feet_min_points).reshape(shape)
    grown = occ2.copy()
    grown[1:, :] |= occ2[:-1, :]
    grown[:-1, :] |= occ2[1:, :]
    g2 = grown.copy()
    g2[:, 1:] |= grown[:, :-1]
    g2[:, :-1] |= grown[:, 1:]
    gi = np.flatnonzero(ground)
    gp = p[gi, :2]
    inside = (
        (gp[:, 0] >= lo[0])
        & (gp[:, 1] >= lo[1])
        & (gp[:, 0] < lo[0] + shape[0] * cell)
        & (gp[:, 1] < lo[1] + shape[1] * cell)
    )
    gi, gp = gi[inside], gp[inside]
    out[gi[g2.ravel()[_grid_index(gp, lo, cell, shape)]]] = True
    return out


def _clusters(
    p: FloatArray, z: FloatArray, gen: np.random.Generator, prm: LevelParams
) -> tuple[BoolArray, BoolArray]:
    """Noise and clutter flags (m,) of the points ``p`` left after the ground and the wall.

    ``z`` is each point's height above the ground. Clusters are the connected sets of occupied
    cubic cells (26-neighbourhood) whose edge is the linking distance.
    """
    m = len(p)
    if m < prm.min_points:
        return np.zeros(m, dtype=bool), np.zeros(m, dtype=bool)
    lab, k = _components(p, _link_distance(p, gen, prm))
    size = np.bincount(lab, minlength=k)
    zmin = np.full(k, np.inf)
    zmax = np.full(k, -np.inf)
    np.minimum.at(zmin, lab, z)
    np.maximum.at(zmax, lab, z)
    is_noise = size < prm.min_cluster_points
    tall = zmax >= prm.tall
    main = tall.copy()
    if not tall.any():
        main[int(np.argmax(size))] = True
    # the footprint of the main clusters, widened by two cells
    cells = np.floor(p[:, :2] / prm.footprint_cell).astype(np.int64)
    cells -= cells.min(axis=0) - 2
    shape = (int(cells[:, 0].max()) + 3, int(cells[:, 1].max()) + 3)
    flat = cells[:, 0] * shape[1] + cells[:, 1]
    fp = np.zeros(shape[0] * shape[1], dtype=bool)
    fp[flat[main[lab]]] = True
    fp2 = _dilate(fp.reshape(shape), prm.footprint_grow)
    frac = np.bincount(lab, weights=fp2.ravel()[flat], minlength=k) / np.maximum(size, 1)
    low = zmin < prm.clutter_foot
    is_clutter = low & ~tall & ~main & (frac < prm.clutter_inside_share) & ~is_noise
    return is_noise[lab], is_clutter[lab]


def _components(p: FloatArray, cell: float) -> tuple[IntArray, int]:
    """Connected-component label (n,) of each point over occupied ``cell`` cubes, and count."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    g = np.floor(p / cell).astype(np.int64)
    g -= g.min(axis=0) - 1
    dims = g.max(axis=0) + 2
    key = (g[:, 0] * dims[1] + g[:, 1]) * dims[2] + g[:, 2]
    ukey, inv = np.unique(key, return_inverse=True)
    inv = inv.ravel()
    u = len(ukey)
    rows, cols = [np.arange(u)], [np.arange(u)]
    for dx, dy, dz in _HALF_NEIGHBOURS:
        nk = ukey + (dx * dims[1] + dy) * dims[2] + dz
        pos = np.minimum(np.searchsorted(ukey, nk), u - 1)
        hit = ukey[pos] == nk
        rows.append(np.flatnonzero(hit))
        cols.append(pos[hit])
    r, c = np.concatenate(rows), np.concatenate(cols)
    graph = coo_matrix((np.ones(len(r), dtype=np.int8), (r, c)), shape=(u, u)).tocsr()
    k, lab = connected_components(graph, directed=False)
    out: IntArray = np.asarray(lab, dtype=np.int64)[inv]
    return out, int(k)


_HALF_NEIGHBOURS = [
    (dx, dy, dz)
    for dx in (-1, 0, 1)
    for dy in (-1, 0, 1)
    for dz in (-1, 0, 1)
    if (dx, dy, dz) > (0, 0, 0)
]
"""The 13 cell offsets that, with their negatives, make the 26-neighbourhood."""


def _link_distance(p: FloatArray, gen: np.random.Generator, prm: LevelParams) -> float:
    """Linking distance of the clusters: ``prm.link_factor`` (3) times the
    ``prm.link_percentile`` (90th) percentile nearest-neighbour spacing, clipped."""
    from pykdtree.kdtree import KDTree

    q = np.ascontiguousarray(p - p.mean(axis=0), dtype=np.float32)
    sel = gen.choice(len(q), min(len(q), prm.link_sample), replace=False)
    d, _ = KDTree(q, leafsize=16).query(q[sel], k=2)
    s90 = float(np.percentile(d[:, 1], prm.link_percentile))
    return float(np.clip(prm.link_factor * s90, prm.link_min, prm.link_max))
