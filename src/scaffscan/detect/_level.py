"""Levelling and cleaning: the local frame every detector works in, and what to ignore."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from scaffscan._validate import check_positive
from scaffscan.cloud import PointCloud
from scaffscan.detect._features import Features, point_features
from scaffscan.detect._types import Levelled
from scaffscan.errors import InvalidInputError
from scaffscan.geometry import RigidTransform
from scaffscan.typing import FloatArray, RngLike

__all__ = ["level_cloud"]

_COARSE = 0.05
"""Voxel of the sample the frame is estimated from, metres."""
_NEAR_DEG = 10.0
_LONG_RUN = 1.5
"""A vertical run of linear structure at least this long (metres) counts as an upright."""
_CELL = 0.25
"""Plan cell of the scaffold's footprint, metres."""


def level_cloud(cloud: PointCloud, *, voxel: float = 0.01, rng: RngLike = None) -> Levelled:
    """Move a scan into a levelled local frame and mask what is not scaffold.

    Parameters
    ----------
    cloud : PointCloud
        A scan in any frame: site-grid coordinates, any yaw, a tilt of up to about 10°, or a
        frame whose up axis is x or y (the vertical is found from the data).
    voxel : float
        Edge of the voxel grid the cloud is thinned to (one point, the first, per voxel), metres.
    rng : seed or Generator
        Reserved for sampling; the result does not depend on it today.

    Returns
    -------
    Levelled
        ``cloud``: the thinned points in the local frame, with the input's fields and
        ``input_index`` (int64, the row of each point in the input cloud). The local frame has
        +z up (the ground's normal, or the uprights' mean direction where little ground is seen),
        z = 0 on the ground, x along the façade and +y away from the building wall, with the
        wall's face at y = 0 where a wall is seen (detectors downstream assume this
        axis-aligned façade). ``to_input`` maps local coordinates back to the input's frame
        exactly (float64; the yaw, tilt and offset are all in it). ``ground_z`` is the ground
        level at the scaffold in the local frame (0 by construction). ``masks`` holds boolean
        (n,) arrays over ``cloud``: ``ground`` (within a few cm of the ground surface),
        ``wall`` (the building face and everything behind it), ``noise`` (isolated points),
        ``clutter`` (ground-standing objects away from the scaffold's footprint: material stacks,
        people) and ``scaffold`` (the rest: what detectors look at).

    Notes
    -----
    The vertical is chosen among the dominant normals of planar patches near the input's three
    axes (on a 5 cm sample): the one along which long runs of linear structure stand (uprights),
    signed so the large plane at its low end (the ground) is below most points; it is then
    refined by a trimmed plane fit of the ground. The façade direction is the normal of the
    dominant vertical plane (the wall), else the dominant horizontal direction of linear
    structure (ledgers), and y is signed to point away from the wall (without a wall, the sign
    nearest the input's own axes is kept). The masks are conservative: a point is called
    clutter only when its whole connected cluster (5 cm voxels) stands on the ground and lies
    outside the footprint of the largest cluster (the scaffold) widened by 0.5 m.

    Examples
    --------
    >>> from scaffscan.synth._testscene import small_site
    >>> from scaffscan.synth import scan_tls
    >>> lev = level_cloud(scan_tls(small_site(), angular_resolution_deg=0.5, rng=0))
    >>> sorted(lev.masks)
    ['clutter', 'ground', 'noise', 'scaffold', 'wall']
    """
    v = check_positive(voxel, name="voxel")
    if len(cloud) < 10:
        raise InvalidInputError(f"levelling needs at least 10 points; got {len(cloud)}")
    if "input_index" in cloud:
        cloud = cloud.without_fields("input_index")
    del rng
    xyz = cloud.xyz
    origin = np.floor(np.median(xyz, axis=0))
    local = xyz - origin
    keep = _voxel_first(local, v)
    pts = local[keep]

    coarse = pts[_voxel_first(pts, max(_COARSE, v))]
    feats = point_features(coarse, k=16, presorted=True)
    up = _find_vertical(coarse, feats)
    rot = _rotation_to_z(up)
    c_rot = coarse @ rot.T
    p_rot = pts @ rot.T
    # refine the vertical by the ground plane
    g0 = _ground_level(c_rot, feats.normal @ rot.T)
    near = np.abs(p_rot[:, 2] - g0) < 0.15
    normal, g_off, g_rms, n_ground = _trimmed_plane(p_rot[near])
    if n_ground >= 500 and normal[2] > np.cos(np.radians(_NEAR_DEG)):
        rot = _rotation_to_z(rot.T @ normal) if normal[2] < 1 - 1e-15 else rot
        p_rot = pts @ rot.T
        c_rot = coarse @ rot.T
    c_norm = feats.normal @ rot.T
    c_dir = feats.direction @ rot.T
    yaw, wall_y = _facade_yaw(c_rot, c_norm, c_dir, feats)
    rz = _yaw_matrix(yaw)
    rot = rz @ rot
    p_loc = pts @ rot.T
    # ground level on the final rotation
    near = np.abs(p_loc[:, 2] - g0) < 0.15
    _, g_off, g_rms, n_ground = _trimmed_plane(p_loc[near])
    shift = np.array([0.0, 0.0, -g_off if n_ground >= 3 else -g0])
    if wall_y is not None:
        shift[1] = -wall_y
    p_loc = p_loc + shift
    to_local = RigidTransform(rotation=rot, translation=shift - rot @ origin)
    to_input = to_local.inverse()

    fields = {k: cloud[k][keep] for k in cloud.field_names}
    fields["input_index"] = keep.astype(np.int64)
    out = PointCloud._make(p_loc, fields)
    masks = _masks(p_loc, ground_rms=g_rms, has_wall=wall_y is not None)
    return Levelled(cloud=out, to_input=to_input, ground_z=0.0, masks=masks)


# ---------------------------------------------------------------------------- helpers


def _voxel_first(p: FloatArray, voxel: float) -> npt.NDArray[np.int64]:
    """Index of the first point of every occupied voxel, in voxel-key (spatial) order."""
    g = np.floor((p - p.min(axis=0)) / voxel).astype(np.int64)
    dims = g.max(axis=0) + 1
    key = (g[:, 0] * dims[1] + g[:, 1]) * dims[2] + g[:, 2]
    _, first = np.unique(key, return_index=True)
    return first.astype(np.int64)


def _rotation_to_z(u: FloatArray) -> FloatArray:
    """The smallest rotation (3, 3) taking unit vector ``u`` to +z."""
    u = u / np.linalg.norm(u)
    z = np.array([0.0, 0.0, 1.0])
    c = float(u @ z)
    if c > 1 - 1e-15:
        return np.eye(3)
    if c < -1 + 1e-15:
        return np.diag([1.0, -1.0, -1.0])
    axis = np.cross(u, z)
    s = float(np.linalg.norm(axis))
    k = axis / s
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    out: FloatArray = np.eye(3) + s * kx + (1 - c) * (kx @ kx)
    return out


def _yaw_matrix(yaw: float) -> FloatArray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _dominant_axis(vectors: FloatArray, seed: FloatArray, max_deg: float) -> FloatArray | None:
    """Principal direction of the sign-free unit ``vectors`` within ``max_deg`` of ``seed``."""
    a = seed
    for _ in range(3):
        sel = np.abs(vectors @ a) > np.cos(np.radians(max_deg))
        if sel.sum() < 10:
            return None
        _w, vec = np.linalg.eigh(vectors[sel].T @ vectors[sel])
        a = vec[:, 2] * np.sign(vec[:, 2] @ a or 1.0)
        max_deg = min(max_deg, 10.0)
    return np.asarray(a)


def _long_runs(p: FloatArray, direction: FloatArray, a: FloatArray) -> float:
    """Total length (m) of runs of linear points along ``a`` longer than ``_LONG_RUN``."""
    sel = np.abs(direction @ a) > np.cos(np.radians(_NEAR_DEG))
    if sel.sum() < 5:
        return 0.0
    q = p[sel]
    b = np.cross(a, [1.0, 0.0, 0.0] if abs(a[0]) < 0.9 else [0.0, 1.0, 0.0])
    b /= np.linalg.norm(b)
    c = np.cross(a, b)
    t = q @ a
    cell = np.floor(np.c_[q @ b, q @ c] / 0.1).astype(np.int64)
    _, inv = np.unique(cell, axis=0, return_inverse=True)
    inv = inv.ravel()
    m = inv.max() + 1
    lo = np.full(m, np.inf)
    hi = np.full(m, -np.inf)
    np.minimum.at(lo, inv, t)
    np.maximum.at(hi, inv, t)
    cnt = np.bincount(inv, minlength=m)
    ext = hi - lo
    ok = (ext >= _LONG_RUN) & (cnt >= ext / 0.25)
    return float(ext[ok].sum())


def _find_vertical(p: FloatArray, f: Features) -> FloatArray:
    """The up direction (3,) of a cloud in any orientation (see :func:`level_cloud`)."""
    planar = f.planarity > 0.5
    linear = f.linearity > 0.7
    normals = f.normal[planar]
    cands = []
    for axis in np.eye(3):
        a = _dominant_axis(normals, axis, 25.0)
        if a is None:
            continue
        support = int((np.abs(normals @ a) > np.cos(np.radians(_NEAR_DEG))).sum())
        runs = _long_runs(p[linear], f.direction[linear], a)
        cands.append((a, support, runs))
    if not cands:  # no planes at all: the dominant linear direction
        a0 = _dominant_axis(f.direction[linear], np.array([0.0, 0.0, 1.0]), 45.0)
        if a0 is None:
            raise InvalidInputError("no planar or linear structure to find the vertical from")
        cands.append((a0, 0, 0.0))
    best_support = max(c[1] for c in cands)
    good = [c for c in cands if c[1] >= 0.25 * best_support]
    a, _, _ = max(good, key=lambda c: (c[2], c[1]))
    # sign: the dominant plane perpendicular to a is at the bottom
    t = p @ a
    sel = planar & (np.abs(f.normal @ a) > np.cos(np.radians(_NEAR_DEG)))
    tp = t[sel] if sel.sum() >= 10 else t
    hist, edges = np.histogram(tp, bins=max(int(np.ptp(tp) / 0.05), 1))
    peak = (edges[np.argmax(hist)] + edges[np.argmax(hist) + 1]) / 2
    if (t > peak + 0.15).sum() < (t < peak - 0.15).sum():
        a = -a
    return np.asarray(a / np.linalg.norm(a))


def _ground_level(p: FloatArray, normal: FloatArray) -> float:
    """z of the large horizontal plane at the bottom of a levelled sample."""
    horiz = np.abs(normal[:, 2]) > np.cos(np.radians(_NEAR_DEG))
    z = p[horiz, 2] if horiz.sum() >= 10 else p[:, 2]
    lo, hi = np.percentile(z, [0.5, 99.5])
    bins = max(int((hi - lo) / 0.05), 1)
    hist, edges = np.histogram(z, bins=bins, range=(lo, hi))
    top = hist.max()
    # the lowest bin holding at least half the largest peak
    i = int(np.flatnonzero(hist >= 0.5 * top)[0])
    return float((edges[i] + edges[i + 1]) / 2)


def _trimmed_plane(p: FloatArray) -> tuple[FloatArray, float, float, int]:
    """A plane ``n·p = d`` through the bulk of ``p``: normal (up), offset, rms, inliers."""
    if len(p) < 3:
        return np.array([0.0, 0.0, 1.0]), 0.0, 0.0, len(p)
    sel = np.ones(len(p), dtype=bool)
    n = np.array([0.0, 0.0, 1.0])
    d = float(np.median(p[:, 2]))
    rms = 0.05
    for tol in (0.05, None, None):
        r = p @ n - d
        sel = np.abs(r) < (tol if tol is not None else max(3.0 * rms, 0.005))
        if sel.sum() < 3:
            break
        q = p[sel]
        c = q.mean(axis=0)
        _, s, vt = np.linalg.svd(q - c, full_matrices=False)
        n = vt[2] * np.sign(vt[2, 2] or 1.0)
        d = float(n @ c)
        rms = float(s[2] / np.sqrt(len(q)))
    return n, d, rms, int(sel.sum())


def _facade_yaw(
    p: FloatArray, normal: FloatArray, direction: FloatArray, f: Features
) -> tuple[float, float | None]:
    """Yaw (radians) that turns the façade onto +x, and the wall's y after it (None: no wall)."""
    vert = (f.planarity > 0.5) & (np.abs(normal[:, 2]) < np.sin(np.radians(_NEAR_DEG)))
    wall_y: float | None = None
    theta: float | None = None
    if vert.sum() >= 50:
        ang = np.mod(np.arctan2(normal[vert, 1], normal[vert, 0]), np.pi)
        hist, edges = np.histogram(ang, bins=180, range=(0, np.pi))
        sm = hist + np.roll(hist, 1) + np.roll(hist, -1)
        peak = (edges[np.argmax(sm)] + 0.5 * (edges[1] - edges[0])) % np.pi
        d = np.angle(np.exp(2j * (ang - peak))) / 2
        close = np.abs(d) < np.radians(5)
        nrm = peak + float(np.median(d[close]))
        n2 = np.array([np.cos(nrm), np.sin(nrm)])
        # the wall: a large plane (many points at one offset along the normal)
        t = p[vert, :2] @ n2
        tc = t[close]
        hist2, e2 = np.histogram(tc, bins=max(int(np.ptp(tc) / 0.05), 1))
        j = int(np.argmax(hist2))
        w = (e2[j] + e2[j + 1]) / 2
        on = np.abs(tc - w) < 0.1
        if on.sum() >= max(200, 0.05 * len(t)):
            tt = p[:, :2] @ n2
            if np.median(tt - w) < 0:
                n2, w = -n2, -w
            theta = float(np.arctan2(n2[1], n2[0]))
            wall_y = 0.0
    if theta is None:
        lin = (f.linearity > 0.7) & (np.abs(direction[:, 2]) < np.sin(np.radians(_NEAR_DEG)))
        if lin.sum() >= 10:
            ang = np.mod(np.arctan2(direction[lin, 1], direction[lin, 0]), np.pi)
            hist, edges = np.histogram(ang, bins=180, range=(0, np.pi))
            sm = hist + np.roll(hist, 1) + np.roll(hist, -1)
            along = edges[np.argmax(sm)] + 0.5 * (edges[1] - edges[0])
        else:
            along = 0.0
        # the normal nearest the input's +y
        cands = [along + np.pi / 2, along - np.pi / 2]
        theta = min(cands, key=lambda a: abs(np.angle(np.exp(1j * (a - np.pi / 2)))))
    # rotate so that the wall normal theta lands on +y
    yaw = np.pi / 2 - theta
    if wall_y is not None:
        r = _yaw_matrix(yaw)
        wall_y = float(_wall_offset(p @ r.T, (normal @ r.T), vert))
    return yaw, wall_y


def _wall_offset(p: FloatArray, normal: FloatArray, vert: npt.NDArray[np.bool_]) -> float:
    """y of the wall's face once the wall normal is +y: the largest y-facing plane."""
    sel = vert & (np.abs(normal[:, 1]) > np.cos(np.radians(5)))
    y = p[sel, 1]
    hist, e = np.histogram(y, bins=max(int(np.ptp(y) / 0.02), 1))
    j = int(np.argmax(hist))
    w = (e[j] + e[j + 1]) / 2
    return float(np.median(y[np.abs(y - w) < 0.05]))


def _masks(p: FloatArray, *, ground_rms: float, has_wall: bool) -> dict[str, npt.NDArray[np.bool_]]:
    from dbscan import DBSCAN
    from pykdtree.kdtree import KDTree

    n = len(p)
    tol = float(np.clip(3.5 * ground_rms, 0.02, 0.06))
    ground = _ground_mask(p, tol)
    wall = (p[:, 1] < 0.06) if has_wall else np.zeros(n, dtype=bool)
    wall &= ~ground
    rest = ~(ground | wall)
    noise = np.zeros(n, dtype=bool)
    ri = np.flatnonzero(rest)
    if len(ri) >= 5:
        q = p[ri].astype(np.float32)
        d, _ = KDTree(q).query(q, k=4)
        noise[ri[d[:, 3] > 0.15]] = True
    clutter = np.zeros(n, dtype=bool)
    ri = np.flatnonzero(rest & ~noise)
    if len(ri) >= 10:
        g = np.floor(p[ri] / _COARSE).astype(np.int64)
        ukey, inv = np.unique(g, axis=0, return_inverse=True)
        inv = inv.ravel()
        centres = (ukey + 0.5) * _COARSE
        lab, _ = DBSCAN(centres, eps=_COARSE * 2.05, min_samples=1)
        lab = np.asarray(lab, dtype=np.int64)
        m = int(lab.max()) + 1
        size = np.bincount(lab[inv], minlength=m)
        zmin = np.full(m, np.inf)
        np.minimum.at(zmin, lab, centres[:, 2])
        main = int(np.argmax(size))
        fp_cells = np.floor(centres[lab == main, :2] / _CELL).astype(np.int64)
        fp = set(map(tuple, np.unique(fp_cells, axis=0).tolist()))
        grow = set()
        for cx, cy in fp:
            for dx in (-2, -1, 0, 1, 2):
                for dy in (-2, -1, 0, 1, 2):
                    grow.add((cx + dx, cy + dy))
        cells = np.floor(centres[:, :2] / _CELL).astype(np.int64)
        infp = np.fromiter(
            ((int(a), int(b)) in grow for a, b in cells), dtype=bool, count=len(cells)
        )
        frac = np.bincount(lab, weights=infp, minlength=m) / np.maximum(
            np.bincount(lab, minlength=m), 1
        )
        is_clutter = (zmin < 0.3) & (frac < 0.5)
        is_clutter[main] = False
        clutter[ri[is_clutter[lab[inv]]]] = True
    scaffold = ~(ground | wall | noise | clutter)
    return {
        "ground": ground,
        "wall": wall,
        "noise": noise,
        "clutter": clutter,
        "scaffold": scaffold,
    }


def _ground_mask(p: FloatArray, tol: float) -> npt.NDArray[np.bool_]:
    """Points within about ``tol`` of the ground: a 1 m grid of minimums (uneven ground).

    The ground height of a cell is the lowest point within 0.3 m of z = 0 there, clipped to
    [-0.3, 0.05] m; cells with none use z = 0. Below the ground counts as ground.
    """
    low = np.abs(p[:, 2]) < 0.3
    cell = np.floor(p[:, :2]).astype(np.int64)
    key = (cell[:, 0] << 32) + cell[:, 1]
    ukey, inv = np.unique(key[low], return_inverse=True)
    h = np.full(len(ukey), np.inf)
    np.minimum.at(h, inv.ravel(), p[low, 2])
    level = np.zeros(len(p))
    if len(ukey):
        pos = np.clip(np.searchsorted(ukey, key), 0, len(ukey) - 1)
        found = ukey[pos] == key
        level[found] = np.clip(h[pos[found]], -0.3, 0.05)
    level = np.where(level < 0, level + tol, level)
    return np.asarray(p[:, 2] < level + tol)
