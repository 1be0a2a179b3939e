"""The façade frame and the grid of upright lines and columns that every role is judged against.

:func:`facade_frame` finds the plan directions along and across the façade; :func:`facade_grid`
clusters the upright columns' bases into lines (across) and columns (along) and turns the across
direction to point from the inner line (the wall side) to the outer one. A :class:`Grid` then
answers the questions the other steps ask: a point's place in the frame, the grid line a
coordinate lies on, the face an inclined tube lies in, the side of a line.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from scaffscan.detect._role_params import RoleParams
from scaffscan.detect._role_types import RoleOptions, TubeSet
from scaffscan.model import Tube
from scaffscan.typing import BoolArray, FloatArray

__all__ = [
    "Grid",
    "clusters_1d",
    "facade_frame",
    "facade_grid",
    "horizontal_directions",
    "plan_groups",
]


def facade_frame(
    tubes: Sequence[Tube],
    *,
    max_upright_tilt_deg: float = 10.0,
    max_horizontal_tilt_deg: float = 6.0,
    params: RoleParams | None = None,
) -> tuple[FloatArray, FloatArray]:
    """Unit plan vectors along and across the façade, each of shape (2,).

    A first guess is the principal axis of the uprights' plan positions (tubes within
    ``max_upright_tilt_deg`` of the vertical) where they are clearly longer one way than the
    other; else the length-weighted mean direction, modulo 180°, of the horizontal tubes (within
    ``max_horizontal_tilt_deg`` of the horizontal); else +x. The guess is refined by the
    horizontals running along it or square to it (their mean direction modulo 90°), and turned to
    point towards +x. The across vector is the along vector turned 90° anticlockwise (which side
    is the wall is for the caller to tell). ``params`` (a :class:`RoleParams`, default the tuned
    one) says how many uprights, how elongated, and which horizontals refine.

    Examples
    --------
    >>> c, s = np.cos(np.radians(120)), np.sin(np.radians(120))
    >>> def at(x, y, z):
    ...     return [c * x - s * y, s * x + c * y, z]
    >>> tubes = [Tube(at(x, 0, 2), at(x + 2.07, 0, 2)) for x in (0, 2.07)]
    >>> tubes += [Tube(at(x, y, 0), at(x, y, 4)) for x in (0, 2.07, 4.14) for y in (0, 0.73)]
    >>> a, b = facade_frame(tubes)
    >>> a.round(3).tolist(), b.round(3).tolist()
    ([0.5, -0.866], [0.866, 0.5])
    """
    p = RoleParams() if params is None else params
    d = np.array([t.end - t.start for t in tubes], dtype=np.float64).reshape(-1, 3)
    mids = np.array([t.centre for t in tubes], dtype=np.float64).reshape(-1, 3)
    length = np.linalg.norm(d, axis=1)
    sin_z = np.abs(d[:, 2]) / np.maximum(length, 1e-12)
    flat = sin_z <= np.sin(np.radians(max_horizontal_tilt_deg))
    upright = sin_z >= np.cos(np.radians(max_upright_tilt_deg))
    theta = np.arctan2(d[:, 1], d[:, 0])
    guess: float | None = None
    if np.count_nonzero(upright) >= p.frame_min_uprights:
        xy = mids[upright, :2] - mids[upright, :2].mean(axis=0)
        _, sv, vt = np.linalg.svd(xy, full_matrices=False)
        if sv[0] >= p.frame_elongation * sv[1]:
            guess = float(np.arctan2(vt[0, 1], vt[0, 0]))
    if guess is None and flat.any():
        w = length[flat]
        th = theta[flat]
        guess = 0.5 * float(np.arctan2(np.sum(w * np.sin(2 * th)), np.sum(w * np.cos(2 * th))))
    if guess is None:
        guess = 0.0
    # refine with the horizontals square to the guess (angles modulo 90°)
    dev = np.angle(np.exp(4j * (theta - guess))) / 4
    near = flat & (np.abs(dev) <= np.radians(p.frame_refine_deg))
    if near.any():
        w = length[near]
        guess += 0.25 * float(np.angle(np.sum(w * np.exp(4j * (theta[near] - guess)))))
    a = np.array([np.cos(guess), np.sin(guess)])
    if a[0] < -1e-9 or (abs(a[0]) <= 1e-9 and a[1] < 0):
        a = -a
    return a, np.array([-a[1], a[0]])


def clusters_1d(values: FloatArray, gap: float) -> tuple[np.ndarray, FloatArray]:
    """Labels (n,) of 1-D clusters split where sorted neighbours are more than ``gap`` apart,
    numbered in increasing order, and each cluster's median."""
    if len(values) == 0:
        return np.zeros(0, dtype=np.int64), np.zeros(0)
    order = np.argsort(values)
    breaks = np.concatenate([[0], np.cumsum(np.diff(values[order]) > gap)])
    labels = np.empty(len(values), dtype=np.int64)
    labels[order] = breaks
    centres = np.array([np.median(values[labels == k]) for k in range(int(breaks[-1]) + 1)])
    return labels, centres


def plan_groups(xy: FloatArray, eps: float) -> np.ndarray:
    """Single-linkage groups of plan points closer than ``eps`` (labels of shape (n,))."""
    n = len(xy)
    parent = np.arange(n)

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = int(parent[i])
        return i

    if n:
        dist = np.linalg.norm(xy[:, None, :] - xy[None, :, :], axis=2)
        for i, j in zip(*np.nonzero(np.triu(dist < eps, k=1)), strict=True):
            ri, rj = find(int(i)), find(int(j))
            if ri != rj:
                parent[max(ri, rj)] = min(ri, rj)
    roots = np.array([find(i) for i in range(n)], dtype=np.int64)
    _, labels = np.unique(roots, return_inverse=True)
    return np.asarray(labels, dtype=np.int64)


@dataclass(frozen=True, eq=False)
class Grid:
    """The façade frame and its grid.

    ``along`` and ``across`` are unit plan vectors (2,), ``across`` pointing from the inner
    upright line to the outer one; ``line_t`` holds the upright lines' across coordinates and
    ``col_s`` the columns' along coordinates, both increasing, metres. ``tolerance`` is the plan
    distance within which something is on a line or column and ``face_inset`` how far inside the
    footprint an inclined tube may lie and still be in a face, metres.
    """

    along: FloatArray
    across: FloatArray
    line_t: FloatArray
    col_s: FloatArray
    tolerance: float
    face_inset: float

    @property
    def n_lines(self) -> int:
        return len(self.line_t)

    @property
    def n_cols(self) -> int:
        return len(self.col_s)

    def plan(self, p: FloatArray) -> FloatArray:
        """Points (..., 3) or (..., 2) as (along, across) coordinates (..., 2), metres."""
        return np.stack([p[..., :2] @ self.along, p[..., :2] @ self.across], axis=-1)

    def side_of(self, line: int) -> str:
        """``"inner"``, ``"outer"`` or ``"middle"``: the side of upright line ``line``."""
        n_lines = self.n_lines
        if n_lines and line == n_lines - 1 and n_lines > 1:
            return "outer"
        return "inner" if line == 0 else "middle"

    def nearest(self, values: FloatArray, x: float) -> int | None:
        """The index of the grid coordinate in ``values`` within ``tolerance`` of ``x``."""
        if len(values) == 0:
            return None
        k = int(np.argmin(np.abs(values - x)))
        return k if abs(values[k] - x) <= self.tolerance else None

    def face(self, values: FloatArray, x0: float, x1: float) -> int | None:
        """The grid plane (index into ``values``) both ends ``x0``, ``x1`` lie on; inside the
        footprint only within ``face_inset`` (braces sit on or outside the uprights; stair
        stringers run further in)."""
        k0, k1 = self.nearest(values, x0), self.nearest(values, x1)
        if k0 is None or k0 != k1:
            return None
        inward = 1.0 if k0 == 0 else -1.0
        inset = max((x0 - values[k0]) * inward, (x1 - values[k0]) * inward)
        if 0 < k0 < len(values) - 1:
            inset = max(abs(x0 - values[k0]), abs(x1 - values[k0]))
        return k0 if inset <= self.face_inset else None


def horizontal_directions(
    ts: TubeSet, along: FloatArray, across: FloatArray, params: RoleParams
) -> tuple[BoolArray, BoolArray]:
    """Masks (n,) of the long enough horizontals running along and across the façade."""
    along_cos = float(np.cos(np.radians(params.along_deg)))
    vec = ts.vec
    d_plan = vec[:, :2] / np.maximum(np.linalg.norm(vec[:, :2], axis=1), 1e-12)[:, None]
    flat = ts.horizontal & ts.long_enough
    return flat & (np.abs(d_plan @ along) >= along_cos), flat & (
        np.abs(d_plan @ across) >= along_cos
    )


def facade_grid(
    st_base: FloatArray,
    kept: np.ndarray,
    ts: TubeSet,
    runs_along: BoolArray,
    along: FloatArray,
    across: FloatArray,
    opts: RoleOptions,
    params: RoleParams,
) -> Grid:
    """The grid from the kept column bases, the across direction turned to point outwards.

    ``st_base`` (g, 2) holds the column bases in the (``along``, ``across``) frame, ``kept`` the
    groups that are upright columns, ``runs_along`` the horizontals along the façade (n,). The
    outer line is the one with more along-horizontals and inclined tubes on it (it carries the
    guardrails as well as the ledgers, and the face braces).
    """
    tolerance = opts.grid_tolerance
    has_kept = len(kept) > 0
    line_t = clusters_1d(st_base[kept, 1], params.line_gap)[1] if has_kept else np.zeros(0)
    col_s = clusters_1d(st_base[kept, 0], params.line_gap)[1] if has_kept else np.zeros(0)
    grid = Grid(along, across, line_t, col_s, tolerance, opts.face_inset)
    if len(line_t) >= 2:
        mid_st = grid.plan(ts.mid)
        near = np.abs(mid_st[:, 1, None] - line_t[None, :]) <= tolerance
        counts = (near & runs_along[:, None]).sum(axis=0)
        w_first = counts[0] + np.count_nonzero(ts.inclined & near[:, 0])
        w_last = counts[-1] + np.count_nonzero(ts.inclined & near[:, -1])
        if w_first > w_last:
            grid = Grid(along, -across, np.sort(-line_t), col_s, tolerance, opts.face_inset)
    return grid
