"""One station scan made ready for registration: thinned, with normals, a heading and a
kd-tree; and the point-to-plane ICP steps the registration shares."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pykdtree.kdtree import KDTree

from scaffscan.geometry import RigidTransform, rotation_matrix
from scaffscan.register._station_params import StationParams
from scaffscan.typing import FloatArray, IntArray

__all__ = [
    "Station",
    "icp_pair",
    "match",
    "prepare_station",
    "see_through",
    "small_motion",
    "voxel_first",
]


@dataclass(frozen=True, eq=False)
class Station:
    """A station scan ready for registration, in its own frame.

    ``xyz`` (m, 3) the thinned points spatially sorted, ``normal`` (m, 3) unit normals facing
    the scanner (zero where none), ``heading_deg`` the scan's rotation of the scaffold's axes
    (modulo 90°), ``sample`` indices of the points within ``coarse_radius`` in plan that have
    a normal, shuffled by the seed; ``distinct``
    indices of the points off large planes (tubes, edges, clutter: what fixes a pose where
    walls and the ground let it slide), shuffled; ``ranges`` the nearest return in each cell of
    a grid of azimuth and elevation (``range_cell_deg``; inf where none), flattened: what the
    scanner saw through.
    """

    xyz: FloatArray
    normal: FloatArray
    tree: KDTree
    heading_deg: float
    sample: IntArray
    distinct: IntArray
    ranges: np.ndarray


def voxel_first(xyz: FloatArray, voxel: float) -> IntArray:
    """Index of the first point in every occupied voxel of edge ``voxel``, in voxel-key
    order (so nearby points are near in the result)."""
    lo = xyz.min(axis=0)
    keys = np.floor((xyz - lo) / voxel).astype(np.int64)
    span = keys.max(axis=0) + 1
    flat = (keys[:, 0] * span[1] + keys[:, 1]) * span[2] + keys[:, 2]
    _, first = np.unique(flat, return_index=True)
    return np.asarray(first, dtype=np.int64)


def prepare_station(xyz: FloatArray, params: StationParams, seed: int) -> Station:
    """Thin ``xyz`` (n, 3, the scanner at the origin), estimate normals and the heading."""
    pts = np.ascontiguousarray(xyz[voxel_first(xyz, params.fine_voxel)])
    tree = KDTree(pts)
    k = min(params.normal_neighbours, len(pts))
    _, nb = tree.query(pts, k=k)
    nb = np.asarray(nb, dtype=np.int64).reshape(len(pts), k)
    normal = np.zeros_like(pts)
    ok = np.zeros(len(pts), dtype=bool)
    for s in range(0, len(pts), 200_000):
        q = pts[nb[s : s + 200_000]]
        d = q - q.mean(axis=1, keepdims=True)
        cov = np.einsum("nki,nkj->nij", d, d)
        w, v = np.linalg.eigh(cov)
        n = v[:, :, 0]
        curv = w[:, 0] / np.maximum(w.sum(axis=1), 1e-18)
        flip = np.einsum("ni,ni->n", n, pts[s : s + 200_000]) > 0  # face the scanner (origin)
        n[flip] *= -1
        normal[s : s + 200_000] = n
        ok[s : s + 200_000] = curv < params.max_curvature
    normal[~ok] = 0.0
    gen = np.random.default_rng(seed)
    off = _off_planes(pts, params)
    near = np.hypot(pts[:, 0], pts[:, 1]) < params.coarse_radius
    # the matched sample: points with a normal within the coarse radius (far ground would
    # otherwise fill it and let a fit slide)
    sample = np.flatnonzero(ok & near)
    sample = sample[gen.permutation(len(sample))]
    distinct = np.flatnonzero(off)
    distinct = distinct[gen.permutation(len(distinct))]
    ranges = np.full(_range_cells(params), np.inf, dtype=np.float32)
    cell, r = _range_cell(pts, params)
    np.minimum.at(ranges, cell, r.astype(np.float32))
    return Station(pts, normal, tree, _heading(normal, params), sample, distinct, ranges)


def _range_cells(params: StationParams) -> int:
    n_az = round(360.0 / params.range_cell_deg)
    return n_az * (n_az // 2 + 1)


def _range_cell(p: FloatArray, params: StationParams) -> tuple[IntArray, FloatArray]:
    """The range-grid cell of each point (m, 3) in the scanner's frame, and its range."""
    step = np.radians(params.range_cell_deg)
    n_az = round(360.0 / params.range_cell_deg)
    n_el = n_az // 2 + 1
    r = np.linalg.norm(p, axis=1)
    az = np.arctan2(p[:, 1], p[:, 0])
    el = np.arcsin(np.clip(p[:, 2] / np.maximum(r, 1e-12), -1.0, 1.0))
    ia = ((az + np.pi) / step).astype(np.int64) % n_az
    ie = np.clip(((el + np.pi / 2) / step).astype(np.int64), 0, n_el - 1)
    return ia * n_el + ie, r


def see_through(
    p: FloatArray, pn: FloatArray, station: Station, params: StationParams
) -> tuple[int, int]:
    """Of the points ``p`` (m, 3, in ``station``'s frame, normals ``pn``), how many lie where
    the scanner saw through, and how many lie in a direction it has a return in, within
    ``free_space_range`` and seen at least ``free_space_incidence`` (cosine) from their
    surface's plane. Saw through: its nearest return in their direction lies farther by more
    than ``free_space_margin`` plus ``free_space_slope`` of the range plus the range a cell of
    the grid spans along the surface at that incidence."""
    cell, r = _range_cell(p, params)
    seen = station.ranges[cell]
    facing = np.abs(np.einsum("ni,ni->n", pn, p)) / np.maximum(r, 1e-12)
    known = np.isfinite(seen) & (facing >= params.free_space_incidence)
    known &= r < params.free_space_range
    span = r * np.radians(params.range_cell_deg) / np.maximum(facing, 1e-3)
    margin = params.free_space_margin + params.free_space_slope * r + span
    through = r < seen - margin
    return int(np.count_nonzero(through & known)), int(np.count_nonzero(known))


def _off_planes(pts: FloatArray, params: StationParams) -> np.ndarray:
    """Whether each point (m, 3) lies off a large plane: the points thinned to
    ``coarse_cell``, each coarse point's ``plane_neighbours`` neighbours not flat (smallest
    eigenvalue at least ``plane_flatness`` of the sum) or a line (middle one below
    ``line_spread``); every fine point takes its coarse point's answer."""
    cell = params.coarse_cell
    keys = np.floor((pts - pts.min(axis=0)) / cell).astype(np.int64)
    span = keys.max(axis=0) + 1
    flat = (keys[:, 0] * span[1] + keys[:, 1]) * span[2] + keys[:, 2]
    _, first, inverse = np.unique(flat, return_index=True, return_inverse=True)
    coarse = np.ascontiguousarray(pts[first])
    k = min(params.plane_neighbours, len(coarse))
    _, nb = KDTree(coarse).query(coarse, k=k)
    q = coarse[np.asarray(nb, dtype=np.int64).reshape(len(coarse), k)]
    d = q - q.mean(axis=1, keepdims=True)
    w = np.linalg.eigvalsh(np.einsum("nki,nkj->nij", d, d))
    total = np.maximum(w.sum(axis=1), 1e-18)
    off = (w[:, 0] / total >= params.plane_flatness) | (w[:, 1] / total < params.line_spread)
    return np.asarray(off[inverse.reshape(-1)], dtype=bool)


def _heading(normal: FloatArray, params: StationParams) -> float:
    """The scaffold's axes in this scan, degrees in [0, 90): the peak of the horizontal normal
    directions modulo 90°, weighted by their horizontal length."""
    h = np.hypot(normal[:, 0], normal[:, 1])
    use = (np.abs(normal[:, 2]) < params.max_vertical_normal) & (h > 0)
    if not use.any():
        return 0.0
    ang = np.degrees(np.arctan2(normal[use, 1], normal[use, 0])) % 90.0
    n_bins = max(4, round(90.0 / params.yaw_bin_deg))
    hist, _ = np.histogram(ang, bins=n_bins, range=(0.0, 90.0), weights=h[use])
    smooth = hist + np.roll(hist, 1) + np.roll(hist, -1)
    peak = (int(np.argmax(smooth)) + 0.5) * 90.0 / n_bins
    # circular mean (period 90°) of the directions near the peak
    near = np.abs((ang - peak + 45.0) % 90.0 - 45.0) < 2 * 90.0 / n_bins
    phase = np.radians(ang[near] * 4.0)
    ww = h[use][near]
    mean = np.degrees(np.arctan2((ww * np.sin(phase)).sum(), (ww * np.cos(phase)).sum())) / 4.0
    return float(mean % 90.0)


def small_motion(xi: FloatArray) -> RigidTransform:
    """The rigid motion of a Gauss-Newton step ``xi`` (6,): rotation vector (radians), then
    translation (metres)."""
    w = xi[:3]
    angle = float(np.linalg.norm(w))
    rot = np.eye(3) if angle < 1e-15 else rotation_matrix(w / angle, np.degrees(angle))
    return RigidTransform(rotation=rot, translation=xi[3:])


def match(
    p: FloatArray, pn: FloatArray | None, dst: Station, gate: float, params: StationParams
) -> tuple[IntArray, IntArray]:
    """Points of ``p`` (m, 3, in ``dst``'s frame; normals ``pn`` there, or None) whose nearest
    ``dst`` point, within ``gate`` or ``match_reach`` whichever is more, has a normal, lies
    within ``gate`` of their tangent plane and (with ``pn``) agrees in normal to
    ``min_normal_dot``: their rows in ``p`` and in ``dst``."""
    reach = max(gate, params.match_reach)
    dist, idx = dst.tree.query(p, k=1, distance_upper_bound=reach)
    ok = np.flatnonzero(dist < reach)
    j = np.asarray(idx[ok], dtype=np.int64)
    nn = dst.normal[j]
    keep = np.abs(nn).sum(axis=1) > 0
    keep &= np.abs(np.einsum("ni,ni->n", nn, p[ok] - dst.xyz[j])) < gate
    if pn is not None:
        keep &= np.einsum("ni,ni->n", nn, pn[ok]) > params.min_normal_dot
    return ok[keep], j[keep]


def icp_pair(
    src: Station,
    dst: Station,
    T: RigidTransform,
    *,
    n_points: int,
    gates: tuple[float, ...],
    params: StationParams,
    use_normals: bool,
) -> tuple[RigidTransform, float, float]:
    """Point-to-plane ICP in 6 DOF moving ``src`` onto ``dst`` from ``T`` (src -> dst frame).

    Returns the transform, the fraction of the sampled ``src`` points matched at the last gate
    and their RMS point-to-plane residual, metres (inf where too few matched).
    """
    rows = src.sample[:n_points]
    p0, n0 = src.xyz[rows], src.normal[rows]
    frac, rms = 0.0, float("inf")
    for gate in gates:
        p = p0 @ T.rotation.T + T.translation
        pn = n0 @ T.rotation.T if use_normals else None
        a, b = match(p, pn, dst, gate, params)
        if len(a) < params.min_matches:
            return T, len(a) / max(len(rows), 1), float("inf")
        q, n = dst.xyz[b], dst.normal[b]
        pa = p[a]
        e = np.einsum("ni,ni->n", n, pa - q)
        c = q.mean(axis=0)
        J = np.hstack([np.cross(pa - c, n), n])
        A = J.T @ J + np.eye(6) * 1e-9 * len(a)
        xi = -np.linalg.solve(A, J.T @ e)
        # the step's rotation is about c: move there, rotate, move back
        step = small_motion(xi)
        step = RigidTransform(
            rotation=step.rotation, translation=step.translation + c - step.rotation @ c
        )
        T = step @ T
        frac, rms = len(a) / len(rows), float(np.sqrt(np.mean(e**2)))
        if float(np.abs(xi).max()) < params.converged:
            break
    return T, frac, rms
