"""Linear fragments: coarse voxel samples, flat surfaces, direction-aware growing, merging collinear
fragments (steps 1-2 of :func:`scaffscan.detect.detect_tubes`)."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from scaffscan.detect._features import point_features
from scaffscan.detect._tube_base import _Line
from scaffscan.detect._tube_params import TubeParams
from scaffscan.geometry._batched import row_dot
from scaffscan.typing import FloatArray, IntArray

__all__ = ["_components", "_flat_surfaces", "_fragments", "_merge"]


def _line_of(p: FloatArray, members: IntArray) -> _Line:
    """The principal line through the points ``p[members]`` and their extent along it."""
    q = p[members]
    c = q.mean(axis=0)
    _, _, vt = np.linalg.svd(q - c, full_matrices=False)
    d = vt[0]
    t = (q - c) @ d
    return _Line(c, d, float(t.min()), float(t.max()), members)


def _coarse(pts: FloatArray, voxel: float) -> IntArray:
    """Indices of one point (the first) in each occupied ``voxel`` (metres) of ``pts``."""
    g = np.floor((pts - pts.min(axis=0)) / voxel).astype(np.int64)
    dims = g.max(axis=0) + 1
    key = (g[:, 0] * dims[1] + g[:, 1]) * dims[2] + g[:, 2]
    _, first = np.unique(key, return_index=True)
    return first.astype(np.int64)


def _flat_surfaces(
    pts: FloatArray, *, params: TubeParams
) -> tuple[npt.NDArray[np.bool_], npt.NDArray[np.bool_]]:
    """Points (n,) on flat level surfaces (decks, treads: planar with a vertical normal) and on
    flat upright ones (toe-boards, plank ends: planar with a level normal).

    Judged on the 3 cm sample and spread to every point of the same 3 cm voxel.
    """
    g = np.floor((pts - pts.min(axis=0)) / params.coarse_voxel).astype(np.int64)
    dims = g.max(axis=0) + 1
    key = (g[:, 0] * dims[1] + g[:, 1]) * dims[2] + g[:, 2]
    _ukey, first, inv = np.unique(key, return_index=True, return_inverse=True)
    f = point_features(pts[first], k=params.neighbours, presorted=True)
    flat = f.planarity > params.flat_planarity
    level = flat & (f.verticality < params.flat_level)
    upright = flat & (f.verticality > params.flat_upright)
    return np.asarray(level[inv.ravel()]), np.asarray(upright[inv.ravel()])


def _fragments(
    pts: FloatArray,
    subset: IntArray | None = None,
    *,
    params: TubeParams,
    voxel: float | None = None,
) -> list[_Line]:
    """Linear fragments of ``pts`` (or of its ``subset``) judged on a ``voxel`` sample (metres;
    by default ``params.coarse_voxel``); offsets in the growing rule scale with the voxel."""
    from pykdtree.kdtree import KDTree
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    voxel = params.coarse_voxel if voxel is None else voxel
    scale = voxel / params.coarse_voxel
    least = params.neighbours
    if subset is None:
        first = _coarse(pts, voxel)
    else:
        if len(subset) < least:
            return []
        first = subset[_coarse(pts[subset], voxel)]
    cp = pts[first]
    if len(cp) < least:
        return []
    f = point_features(cp, k=params.neighbours, presorted=True)
    cand = np.flatnonzero(f.linearity >= params.min_linearity)
    if len(cand) < params.fragment_min_points:
        return []
    p = cp[cand]
    d = f.direction[cand]
    k = min(params.graph_neighbours, len(p))
    _dist, idx = KDTree(p.astype(np.float32)).query(
        p.astype(np.float32), k=k, distance_upper_bound=params.graph_reach * scale
    )
    idx = np.asarray(idx, dtype=np.int64)
    i = np.repeat(np.arange(len(p)), k)
    j = idx.ravel()
    ok = (j < len(p)) & (j != i)
    i, j = i[ok], j[ok]
    cos = np.abs((d[i] * d[j]).sum(axis=1))
    r = p[j] - p[i]
    off_i = np.linalg.norm(r - (r * d[i]).sum(1, keepdims=True) * d[i], axis=1)
    off_j = np.linalg.norm(r - (r * d[j]).sum(1, keepdims=True) * d[j], axis=1)
    grow = params.grow_offset * scale
    keep = (cos > np.cos(np.radians(params.grow_deg))) & (off_i < grow) & (off_j < grow)
    graph = coo_matrix((np.ones(int(keep.sum())), (i[keep], j[keep])), shape=(len(p), len(p)))
    _, lab = connected_components(graph, directed=False)
    counts = np.bincount(lab)
    order = np.argsort(lab, kind="stable")
    bounds = np.concatenate([[0], np.cumsum(counts)])
    lines = []
    for c in np.flatnonzero(counts >= params.fragment_min_points):
        members = order[bounds[c] : bounds[c + 1]]
        ln = _line_of(p, members)
        if ln.t1 - ln.t0 >= params.fragment_min_length * scale:
            ln.members = first[cand[members]]  # indices into pts
            lines.append(ln)
    return lines


def _components(m: int, i: IntArray, j: IntArray) -> list[list[int]]:
    """Connected components of ``m`` nodes joined by edges ``(i, j)``: members ascending, the
    components in the order of their first member."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    graph = coo_matrix((np.ones(len(i)), (i, j)), shape=(m, m))
    _, lab = connected_components(graph, directed=False)
    order = np.argsort(lab, kind="stable")
    bounds = np.flatnonzero(np.diff(lab[order])) + 1
    parts = np.split(order, bounds)
    parts.sort(key=lambda q: int(q[0]))
    return [q.tolist() for q in parts]


def _merge(
    lines: list[_Line],
    *,
    params: TubeParams,
    max_deg: float | None = None,
    max_offset: float | None = None,
) -> list[_Line]:
    """Union collinear fragments with small gaps (vectorised pairwise test): within
    ``max_deg`` degrees, the shorter one's ends within ``max_offset`` (metres) of the longer
    one's line (by default ``params.merge_deg``, ``params.merge_offset``), the gap between them
    at most ``params.merge_gap``."""
    max_deg = params.merge_deg if max_deg is None else max_deg
    max_offset = params.merge_offset if max_offset is None else max_offset
    m = len(lines)
    c = np.array([ln.point for ln in lines])
    d = np.array([ln.direction for ln in lines])
    e0 = c + d * np.array([ln.t0 for ln in lines])[:, None]
    e1 = c + d * np.array([ln.t1 for ln in lines])[:, None]
    length = np.array([ln.t1 - ln.t0 for ln in lines])
    cos = np.abs(d @ d.T)
    ia, ib = np.nonzero(np.triu(cos > np.cos(np.radians(max_deg)), 1))
    # the longer of each pair is the reference line; the other's ends must lie near it
    swap = length[ia] < length[ib]
    la, lb = np.where(swap, ib, ia), np.where(swap, ia, ib)
    cl, dl = c[la], d[la]

    def along(x: FloatArray) -> FloatArray:
        return row_dot(x - cl, dl)

    def off(x: FloatArray) -> FloatArray:
        r = x - cl
        return np.asarray(np.linalg.norm(r - row_dot(r, dl)[:, None] * dl, axis=1))

    near = np.maximum(off(e0[lb]), off(e1[lb])) <= max_offset
    a0, a1 = along(e0[la]), along(e1[la])
    b0, b1 = along(e0[lb]), along(e1[lb])
    ta0, ta1 = np.minimum(a0, a1), np.maximum(a0, a1)
    tb0, tb1 = np.minimum(b0, b1), np.maximum(b0, b1)
    gap = np.maximum(tb0 - ta1, ta0 - tb1)
    join = near & (gap <= params.merge_gap)
    groups = _components(m, ia[join], ib[join])
    out = []
    for members in groups:
        if len(members) == 1:
            out.append(lines[members[0]])
            continue
        big = max(members, key=lambda i: length[i])
        pts_idx = np.concatenate([lines[i].members for i in members])
        ln = lines[big]
        # keep the longest fragment's direction; extent over all members
        ends = np.concatenate([[e0[i], e1[i]] for i in members])
        t = (ends - ln.point) @ ln.direction
        out.append(_Line(ln.point, ln.direction, float(t.min()), float(t.max()), pts_idx))
    return out
