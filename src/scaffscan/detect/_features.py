"""Neighbourhood features from the PCA of each point's neighbours: normals, directions, shape."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from scaffscan._validate import as_points, check_positive
from scaffscan.errors import InvalidInputError
from scaffscan.typing import ArrayLike, FloatArray

__all__ = ["Features", "point_features", "spatial_order"]

_CHUNK = 262144


@dataclass(frozen=True, eq=False)
class Features:
    """Per-point shape of the neighbourhood, from the eigen-decomposition of its covariance.

    With eigenvalues ``l1 >= l2 >= l3 >= 0`` of the neighbours' covariance:

    - ``normal`` (n, 3): unit eigenvector of ``l3`` (the surface normal on planar patches),
      oriented with non-negative z;
    - ``direction`` (n, 3): unit eigenvector of ``l1`` (the axis on linear structure: a tube
      seen at a scale larger than its diameter), oriented with non-negative z;
    - ``linearity`` ``(l1 - l2) / l1``, ``planarity`` ``(l2 - l3) / l1``, ``scattering``
      ``l3 / l1`` (n,), each in [0, 1], summing to 1;
    - ``verticality`` (n,): ``1 - |normal_z|``, 0 on a floor, 1 on a wall or a tube's side;
    - ``eigenvalues`` (n, 3): ``l1, l2, l3`` in m²;
    - ``n_neighbours`` (n,): neighbours used (the point included).

    Points with fewer than 3 neighbours get zero eigenvalues, ``scattering = 1`` and
    ``normal = direction = (0, 0, 1)``.
    """

    normal: FloatArray
    direction: FloatArray
    eigenvalues: FloatArray
    linearity: FloatArray
    planarity: FloatArray
    scattering: FloatArray
    verticality: FloatArray
    n_neighbours: npt.NDArray[np.int64]

    def __len__(self) -> int:
        return len(self.normal)


def spatial_order(xyz: FloatArray, *, cell: float) -> npt.NDArray[np.int64]:
    """A permutation (n,) that sorts points by a Morton (Z-order) key of ``cell``-metre cells.

    Neighbour searches over spatially sorted points are 2-3x faster (better cache use).
    """
    if len(xyz) == 0:
        return np.zeros(0, dtype=np.int64)
    g = np.floor((xyz - xyz.min(axis=0)) / cell).astype(np.int64)
    g = np.clip(g, 0, (1 << 21) - 1).astype(np.uint64)
    key = np.zeros(len(xyz), dtype=np.uint64)
    for axis in range(3):
        v = g[:, axis]
        v = (v | (v << np.uint64(32))) & np.uint64(0x1F00000000FFFF)
        v = (v | (v << np.uint64(16))) & np.uint64(0x1F0000FF0000FF)
        v = (v | (v << np.uint64(8))) & np.uint64(0x100F00F00F00F00F)
        v = (v | (v << np.uint64(4))) & np.uint64(0x10C30C30C30C30C3)
        v = (v | (v << np.uint64(2))) & np.uint64(0x1249249249249249)
        key |= v << np.uint64(axis)
    return np.argsort(key, kind="stable").astype(np.int64)


def point_features(
    xyz: ArrayLike, *, k: int = 16, radius: float | None = None, presorted: bool = False
) -> Features:
    """Eigen-features of every point's ``k`` nearest neighbours.

    Parameters
    ----------
    xyz : array_like of shape (n, 3)
        Points in metres. Site-grid coordinates are fine (the centroid is removed first).
    k : int
        Neighbours per point, the point itself included; 3 to 64.
    radius : float, optional
        Ignore neighbours farther than this (metres); default: all ``k``.
    presorted : bool
        The points are already spatially sorted (skip the Morton sort).

    Returns
    -------
    Features
        In the order of ``xyz``.

    Notes
    -----
    The k-nearest-neighbour query runs on float32 coordinates relative to the centroid (pykdtree)
    after a Morton sort; covariances and their eigen-decompositions are closed-form and
    vectorised (no per-point Python). About 1.5 µs a point on two cores for k = 16.

    Examples
    --------
    >>> t = np.linspace(0, 1, 50)
    >>> f = point_features(np.c_[t, 0 * t, 0 * t], k=8)
    >>> bool(f.linearity.min() > 0.99), np.abs(f.direction[25]).round(3).tolist()
    (True, [1.0, 0.0, 0.0])
    """
    from pykdtree.kdtree import KDTree

    p = as_points(xyz, name="xyz")
    if int(k) != k or not 3 <= k <= 64:
        raise InvalidInputError(f"k must be an integer in [3, 64]; got {k!r}")
    k = int(k)
    if radius is not None:
        radius = check_positive(radius, name="radius")
    n = len(p)
    if n == 0:
        z = np.zeros((0, 3))
        e = np.zeros(0)
        return Features(z, z, z, e, e, e, e, np.zeros(0, dtype=np.int64))
    local = p - p.mean(axis=0)
    order = (
        np.arange(n, dtype=np.int64)
        if presorted
        else spatial_order(local, cell=max(float(np.ptp(local, axis=0).max()) / 4096, 1e-6))
    )
    sp = np.ascontiguousarray(local[order], dtype=np.float32)
    kk = min(k, n)
    tree = KDTree(sp, leafsize=16)
    bound = None if radius is None else float(radius)
    out = np.empty((n, 3, 3))
    evals = np.empty((n, 3))
    counts = np.empty(n, dtype=np.int64)
    for lo in range(0, n, _CHUNK):
        hi = min(n, lo + _CHUNK)
        if bound is None:
            _, idx = tree.query(sp[lo:hi], k=kk)
        else:
            _, idx = tree.query(sp[lo:hi], k=kk, distance_upper_bound=bound)
        idx = np.asarray(idx, dtype=np.int64).reshape(hi - lo, kk)
        q = sp[np.minimum(idx, n - 1)] - sp[lo:hi, None, :]  # offsets from the query point
        if bound is None:
            cnt = np.full(hi - lo, float(kk))
        else:
            valid = idx < n
            q *= valid[:, :, None]
            cnt = valid.sum(axis=1).astype(np.float64)
        c = np.maximum(cnt, 1.0)
        s1 = q.sum(axis=1, dtype=np.float64) / c[:, None]
        s2 = np.matmul(np.ascontiguousarray(q.transpose(0, 2, 1)), q).astype(np.float64)
        cov = s2 / c[:, None, None] - s1[:, :, None] * s1[:, None, :]
        ev, vec = _eigh3(cov)
        few = cnt < 3
        ev[few] = 0.0
        vec[few] = np.array([[0.0, 0.0, 1.0]] * 3).T
        evals[lo:hi] = ev
        out[lo:hi] = vec
        counts[lo:hi] = cnt
    inv = np.empty(n, dtype=np.int64)
    inv[order] = np.arange(n)
    evals = evals[inv]
    vecs = out[inv]
    direction = _up(vecs[:, :, 0])
    normal = _up(vecs[:, :, 2])
    l1 = evals[:, 0]
    safe = np.where(l1 > 0, l1, 1.0)
    lin = np.where(l1 > 0, (evals[:, 0] - evals[:, 1]) / safe, 0.0)
    pla = np.where(l1 > 0, (evals[:, 1] - evals[:, 2]) / safe, 0.0)
    sca = np.where(l1 > 0, evals[:, 2] / safe, 1.0)
    return Features(
        normal=normal,
        direction=direction,
        eigenvalues=evals,
        linearity=lin,
        planarity=pla,
        scattering=sca,
        verticality=1.0 - np.abs(normal[:, 2]),
        n_neighbours=counts[inv],
    )


def _up(v: FloatArray) -> FloatArray:
    """Flip vectors (n, 3) to non-negative z (ties: non-negative y, then x); unit length."""
    s = np.where(
        v[:, 2] != 0, np.sign(v[:, 2]), np.where(v[:, 1] != 0, np.sign(v[:, 1]), np.sign(v[:, 0]))
    )
    s[s == 0] = 1.0
    v = v * s[:, None]
    norm = np.linalg.norm(v, axis=1, keepdims=True)
    return np.asarray(v / np.where(norm > 0, norm, 1.0))


def _eigh3(a: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Eigenvalues (n, 3), descending, and unit eigenvectors (n, 3, 3) as columns.

    Closed form for symmetric 3x3 matrices (trigonometric eigenvalues, eigenvectors from cross
    products of the rows of ``A - l I``), then the middle vector as the cross product of the
    others so the frame is orthonormal. Scaled to unit trace for conditioning.
    """
    n = len(a)
    tr = np.trace(a, axis1=1, axis2=2)
    scale = np.where(tr > 0, tr, 1.0)
    m = a / scale[:, None, None]
    q = np.trace(m, axis1=1, axis2=2) / 3.0
    p1 = m[:, 0, 1] ** 2 + m[:, 0, 2] ** 2 + m[:, 1, 2] ** 2
    d0, d1, d2 = m[:, 0, 0] - q, m[:, 1, 1] - q, m[:, 2, 2] - q
    p2 = d0 * d0 + d1 * d1 + d2 * d2 + 2.0 * p1
    p = np.sqrt(np.maximum(p2, 0.0) / 6.0)
    ps = np.where(p > 1e-15, p, 1.0)
    b = (m - q[:, None, None] * np.eye(3)) / ps[:, None, None]
    r = np.linalg.det(b) / 2.0
    phi = np.arccos(np.clip(r, -1.0, 1.0)) / 3.0
    e1 = q + 2.0 * p * np.cos(phi)
    e3 = q + 2.0 * p * np.cos(phi + 2.0 * np.pi / 3.0)
    e2 = 3.0 * q - e1 - e3
    ev = np.stack([e1, e2, e3], axis=1)
    v1 = _null_vector(m, e1)
    v3 = _null_vector(m, e3)
    # Make v3 orthogonal to v1 (matters when l2 ~ l3 or l1 ~ l2).
    v3 = v3 - (v3 * v1).sum(1, keepdims=True) * v1
    nv3 = np.linalg.norm(v3, axis=1, keepdims=True)
    bad = nv3[:, 0] < 1e-6
    if bad.any():
        alt = np.where(np.abs(v1[bad, 0:1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
        v3b = np.cross(v1[bad], alt)
        v3[bad] = v3b
        nv3[bad] = np.linalg.norm(v3b, axis=1, keepdims=True)
    v3 = v3 / nv3
    v2 = np.cross(v3, v1)
    vec = np.empty((n, 3, 3))
    vec[:, :, 0], vec[:, :, 1], vec[:, :, 2] = v1, v2, v3
    flat = p <= 1e-15
    if flat.any():  # isotropic: any frame
        vec[flat] = np.eye(3)
        ev[flat] = q[flat, None]
    return ev * scale[:, None], vec


def _null_vector(m: FloatArray, lam: FloatArray) -> FloatArray:
    """Unit vectors (n, 3) spanning the null space of ``m - lam I`` (the best-conditioned one)."""
    s = m - lam[:, None, None] * np.eye(3)
    r0, r1, r2 = s[:, 0], s[:, 1], s[:, 2]
    c = np.stack([np.cross(r0, r1), np.cross(r0, r2), np.cross(r1, r2)], axis=1)
    norms = np.linalg.norm(c, axis=2)
    best = norms.argmax(axis=1)
    v = c[np.arange(len(m)), best]
    nv = norms[np.arange(len(m)), best]
    ok = nv > 1e-30
    v = np.where(ok[:, None], v / np.where(ok, nv, 1.0)[:, None], [[1.0, 0.0, 0.0]])
    return np.asarray(v)
