"""The arrays and rotations levelling works with: voxel thinning, plan-cell indices, grid
dilation, rotations to +z and about it, an orthonormal basis across a direction."""

from __future__ import annotations

import numpy as np

from scaffscan.typing import BoolArray, FloatArray, IntArray

__all__ = [
    "_across",
    "_dilate",
    "_grid_index",
    "_rotate",
    "_rotation_to_z",
    "_voxel_first",
    "_yaw_matrix",
]


def _rotate(p: FloatArray, rot: FloatArray, shift: FloatArray | None = None) -> FloatArray:
    """``p @ rot.T (+ shift)``, C-contiguous (n, 3); a BLAS matmul is slow on skinny arrays."""
    out: FloatArray = np.einsum("ij,nj->ni", rot, p)
    if shift is not None:
        out += shift
    return out


def _voxel_first(p: FloatArray, voxel: float) -> IntArray:
    """Index of the first point of every occupied voxel, in voxel-key (spatial) order.

    The voxel key and the row are packed into one int64 and sorted once (several times faster
    than ``np.unique(..., return_index=True)``, which needs a stable argsort).
    """
    n = len(p)
    lo = np.array([p[:, i].min() for i in range(3)])
    g = [((p[:, i] - lo[i]) / voxel).astype(np.int64) for i in range(3)]
    dims = [int(c.max()) + 1 for c in g]
    span = float(np.log2(float(dims[0]) * dims[1] * dims[2]))
    if span > 62.0:  # the key itself would overflow
        _, first = np.unique(np.stack(g, axis=1), axis=0, return_index=True)
        return first.astype(np.int64)
    key = (g[0] * dims[1] + g[1]) * dims[2] + g[2]
    del g
    bits = max(int(n - 1).bit_length(), 1)
    if span + bits > 62.5:
        _, first = np.unique(key, return_index=True)
        return first.astype(np.int64)
    key <<= bits
    key |= np.arange(n, dtype=np.int64)
    key.sort()
    head = key >> bits
    new = np.empty(n, dtype=bool)
    new[0] = True
    np.not_equal(head[1:], head[:-1], out=new[1:])
    out: IntArray = key[new] & ((1 << bits) - 1)
    return out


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


def _grid_index(xy: FloatArray, lo: FloatArray, cell: float, shape: tuple[int, int]) -> IntArray:
    """Flat index (n,) of the plan cell of each point, clipped into the grid."""
    ix = np.clip(((xy[:, 0] - lo[0]) / cell).astype(np.int64), 0, shape[0] - 1)
    iy = np.clip(((xy[:, 1] - lo[1]) / cell).astype(np.int64), 0, shape[1] - 1)
    out: IntArray = ix * shape[1] + iy
    return out


def _dilate(grid: BoolArray, r: int) -> BoolArray:
    """``grid`` (nx, ny) dilated by a (2r+1)-cell square."""
    nx, ny = grid.shape
    a = grid.copy()
    for d in range(1, r + 1):
        a[d:, :] |= grid[: nx - d, :]
        a[: nx - d, :] |= grid[d:, :]
    b = a.copy()
    for d in range(1, r + 1):
        b[:, d:] |= a[:, : ny - d]
        b[:, : ny - d] |= a[:, d:]
    return b


def _across(a: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Two unit vectors (3,) completing the unit ``a`` to an orthonormal basis."""
    b = np.cross(a, [1.0, 0.0, 0.0] if abs(a[0]) < 0.9 else [0.0, 1.0, 0.0])
    b /= np.linalg.norm(b)
    return b, np.cross(a, b)
