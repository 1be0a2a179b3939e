"""Roles of detected tubes: uprights, ledgers, transoms, guardrails, braces and rakers.

The detector hands over straight tubes with no meaning. This stage finds the scaffold's grid in
them and gives every tube its trade role:

1. **Façade frame.** The façade direction is the principal axis of the uprights in plan (or,
   where they do not show one, the length-weighted mean direction of the horizontals modulo
   180°), refined by the horizontals running along or across it; see :func:`facade_frame`. Its
   sign is chosen to point towards +x. The across direction points from the inner upright line (the
   wall side) to the outer one: the line with more horizontals along it is the outer one (it
   carries the guardrails as well as the ledgers).
2. **Uprights.** Tubes within ``max_upright_tilt_deg`` of the vertical, grouped in plan by their
   axes extended to the ground (fragments and stacked standards of one column fall together).
   A group is an upright column when its lowest tube starts within ``max_foot_height`` of the
   ground (where no foot was seen anywhere, when its tubes total ``min_upright_length``); any
   other group only when it stands on an upright line or column of those: at a node of the grid
   (on both) as a fragment of a standard, on a line or a column only as a column whose foot was
   not seen, when its tubes total ``min_upright_length`` (a stair's stringers meeting the next
   flight's at a landing stack up into a short vertical near an upright line; isolated verticals
   off the grid, such as a person standing on a deck, are left out). Collinear pieces of one
   column (within 5°, ends within 5 cm of the longest piece's axis, apart by up to 1 m) are one
   upright, as the standard is one member. A tilted upright stays an upright: its tilt is a
   finding for the rules, not a change of role. Upright lines (across) and columns (along) are
   1-D clusters of the column bases.
3. **Levels.** Horizontal tubes are clustered by height; only tubes on the grid (an upright line
   or column) make a level, and a level within 0.35 m of one with more tube length on the grid
   is its shadow (a deck edge or toe-board fitted as a tube) and left out. A level is a ledger
   level where the inner line carries a horizontal (guardrails run on the outer side only) or
   where a tube crosses between the lines at an inner column (end guardrails only stand at the
   end columns); a level without either is a rail level when it lies a rail height above a
   ledger level, else a ledger level. A ledger level is a deck (lift 1, 2, ... from below) when
   rails stand above it or it is at least ``min_deck_height`` above the ground; lower ledger
   frames without rails are lift 0.
4. **Per-bay members.** A horizontal line is split at the upright columns it crosses (or, across,
   at the upright lines), as system members are: one member per bay, each ending at the upright
   centrelines. A sub-member is reported only where points show it: with ``cloud`` given, the
   tube's points along that bay must cover ``min_coverage`` of its 5 cm bins and number
   ``min_points``; without a cloud, the tubes' axis extents must cover ``min_coverage`` of the bay.
   The 10 cm next to each upright do not count (a member fitted a little past its node shows
   nothing in the next bay), and a tenth is enough by default: a partly seen member is shown.
   A ledger the fit bridged across a bay where none was built therefore leaves that bay empty.
   A member's geometry is that of the tube nearest the grid line and level among those that
   show most of the bay (a deck edge fitted beside a ledger does not replace it), or of a tube
   showing a fifth of the bay that is more than 3.5 cm nearer (a ledger seen in part below a
   toe-board's edge that shows all of it); tubes further than 3.5 cm from that tube's axis are
   not among the member's tubes. Where that tube turns off the grid line in plan by more than
   2°, or is a noisy fit (residual over 6 mm: a mobile scan's strip lies centimetres off the
   axis, towards the scanner), the member's ends are put on the grid line in plan (at the
   tube's height).
5. **Inclined tubes.** A tube whose low end lies outside the footprint in plan is a raker (or a
   fragment of one); one lying in the plane of an upright line or of a column's end frame (on it
   or outside it, at most ``face_inset`` inside) is a brace, and collinear fragments of one brace
   or raker are merged. Inclined tubes inside the footprint and off every face (a stair stringer,
   a handrail) get no tube role and are left out, as are tubes shorter than ``min_length`` and
   horizontals off the grid. So is a short inclined tube (under 1 m, within 20° of the
   horizontal) whose middle lies within 6 cm of a level tube's axis, or of its line up to 1 m
   past its ends: a piece of that member fitted a few degrees off (a noisy scan sees a
   guardrail in pieces), not a brace.

Component ids are sequential per kind (``U``, ``L``, ``T``, ``G``, ``BR``, ``R``); ``bay`` is the
provisional ``"B<k>"`` of the k-th column interval along the façade (:func:`detect_bays` sets it
from the bays it finds). ``attrs`` hold ``side`` ("inner", "outer", "middle", "end"), ``column``
or ``columns`` (1-based along the façade), ``rail`` ("top", "mid") for guardrails and ``tubes``,
the indices of the input tubes that show the component.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from scaffscan._validate import as_points, check_positive, check_range
from scaffscan.cloud import PointCloud
from scaffscan.detect._types import TubeFit
from scaffscan.errors import InvalidInputError
from scaffscan.model import Component, ComponentKind, Tube
from scaffscan.typing import ArrayLike, BoolArray, FloatArray

__all__ = ["assign_roles", "facade_frame"]

_BIN = 0.05
"""Bin width along a member for point coverage, metres."""
_LINE_GAP = 0.3
"""Upright lines and columns closer than this are one, metres."""
_ALONG_COS = float(np.cos(np.radians(20.0)))
_SHADOW = 0.35
"""A level of horizontals closer than this to a stronger one is its shadow, metres."""


def facade_frame(
    tubes: Sequence[Tube],
    *,
    max_upright_tilt_deg: float = 10.0,
    max_horizontal_tilt_deg: float = 6.0,
) -> tuple[FloatArray, FloatArray]:
    """Unit plan vectors along and across the façade, each of shape (2,).

    A first guess is the principal axis of the uprights' plan positions (tubes within
    ``max_upright_tilt_deg`` of the vertical) where they are clearly longer one way than the
    other; else the length-weighted mean direction, modulo 180°, of the horizontal tubes (within
    ``max_horizontal_tilt_deg`` of the horizontal); else +x. The guess is refined by the
    horizontals running along it or square to it (their mean direction modulo 90°), and turned to
    point towards +x. The across vector is the along vector turned 90° anticlockwise (which side
    is the wall is for the caller to tell).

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
    d = np.array([t.end - t.start for t in tubes], dtype=np.float64).reshape(-1, 3)
    mids = np.array([t.centre for t in tubes], dtype=np.float64).reshape(-1, 3)
    length = np.linalg.norm(d, axis=1)
    sin_z = np.abs(d[:, 2]) / np.maximum(length, 1e-12)
    flat = sin_z <= np.sin(np.radians(max_horizontal_tilt_deg))
    upright = sin_z >= np.cos(np.radians(max_upright_tilt_deg))
    theta = np.arctan2(d[:, 1], d[:, 0])
    guess: float | None = None
    if np.count_nonzero(upright) >= 3:
        xy = mids[upright, :2] - mids[upright, :2].mean(axis=0)
        _, sv, vt = np.linalg.svd(xy, full_matrices=False)
        if sv[0] >= 2.0 * sv[1]:
            guess = float(np.arctan2(vt[0, 1], vt[0, 0]))
    if guess is None and flat.any():
        w = length[flat]
        th = theta[flat]
        guess = 0.5 * float(np.arctan2(np.sum(w * np.sin(2 * th)), np.sum(w * np.cos(2 * th))))
    if guess is None:
        guess = 0.0
    # refine with the horizontals square to the guess (angles modulo 90°)
    dev = np.angle(np.exp(4j * (theta - guess))) / 4
    near = flat & (np.abs(dev) <= np.radians(15.0))
    if near.any():
        w = length[near]
        guess += 0.25 * float(np.angle(np.sum(w * np.exp(4j * (theta[near] - guess)))))
    a = np.array([np.cos(guess), np.sin(guess)])
    if a[0] < -1e-9 or (abs(a[0]) <= 1e-9 and a[1] < 0):
        a = -a
    return a, np.array([-a[1], a[0]])


def _clusters_1d(values: FloatArray, gap: float) -> tuple[np.ndarray, FloatArray]:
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


def _plan_groups(xy: FloatArray, eps: float) -> np.ndarray:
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


def _confidence(n_points: float, rms: float, valid: float, coverage: float) -> float:
    """Evidence in [0, 1]: enough points, a tight fit, plausible slices, the span covered."""
    pts = 1.0 - np.exp(-n_points / 30.0)
    fit = 1.0 / (1.0 + (rms / 0.01) ** 2)
    return float(np.clip(pts * fit * valid * min(1.0, coverage / 0.8), 0.0, 1.0))


@dataclass
class _Group:
    """Horizontal tubes on one grid line at one level."""

    orient: str  # "along" (split at columns) or "across" (split at lines)
    where: int  # line index (along) or column index (across)
    level: int
    tubes: list[int] = field(default_factory=list)


@dataclass
class _Out:
    kind: ComponentKind
    shape: Tube
    n_points: int
    confidence: float
    bay: str | None
    lift: int | None
    attrs: dict[str, Any]
    key: tuple[Any, ...]


def assign_roles(
    tubes: Sequence[TubeFit],
    *,
    ground_z: float = 0.0,
    cloud: PointCloud | ArrayLike | None = None,
    max_upright_tilt_deg: float = 10.0,
    max_horizontal_tilt_deg: float = 6.0,
    min_length: float = 0.25,
    min_upright_length: float = 1.0,
    max_foot_height: float = 1.0,
    grid_tolerance: float = 0.15,
    face_inset: float = 0.06,
    level_gap: float = 0.1,
    min_deck_height: float = 1.0,
    mid_rail: tuple[float, float] = (0.3, 0.75),
    top_rail: tuple[float, float] = (0.75, 1.4),
    min_coverage: float = 0.1,
    min_points: int = 10,
) -> list[Component]:
    """Give detected tubes their roles and split horizontal lines into per-bay members.

    Parameters
    ----------
    tubes : sequence of TubeFit
        Tubes in the levelled frame (+z up); the yaw may be anything.
    ground_z : float
        Ground level, metres.
    cloud : PointCloud or array_like of shape (n, 3), optional
        The cloud the tubes' ``point_index`` refers to; with it, a split member needs points
        along its own bay (a bridged gap is not reported) and gets its own point count.
        Without it, members are judged by axis extent and points are shared out by length.
    max_upright_tilt_deg, max_horizontal_tilt_deg : float
        Angles from the vertical (uprights) and from the horizontal (ledgers, transoms, rails)
        within which a tube has those roles, degrees; tubes between are braces or rakers.
    min_length : float
        Shorter tubes are left out (uprights' fragments in a column excepted), metres.
    min_upright_length : float
        Total length a vertical group needs to count as an upright when its foot is not seen and
        it does not stand at a node of the grid of the others (on an upright line and a column),
        metres.
    max_foot_height : float
        An upright column's lowest tube starts at most this far above the ground, metres.
    grid_tolerance : float
        Plan distance within which a tube is on an upright line or column, metres.
    face_inset : float
        How far inside the footprint an inclined tube may lie and still be a brace in the face of
        an upright line or end frame, metres (outwards ``grid_tolerance`` applies).
    level_gap : float
        Horizontal tubes whose heights differ by more than this are on different levels, metres.
    min_deck_height : float
        A ledger level without rails above it is a deck only from this height up, metres.
    mid_rail, top_rail : (float, float)
        Height ranges above a deck of the mid and top guardrails, metres.
    min_coverage : float
        Fraction of a bay's span (less 10 cm at each upright, where neighbouring members
        overshoot) a split member must show, in (0, 1].
    min_points : int
        Points a split member needs along its bay when ``cloud`` is given.

    Returns
    -------
    list of Component
        Tube components with ``n_points``, ``confidence``, ``lift`` and provisional ``bay``; see
        the module notes for ``attrs``.

    Raises
    ------
    InvalidInputError
        For tubes that are not TubeFit or a ``point_index`` outside ``cloud``.

    Examples
    --------
    >>> import numpy as np
    >>> from scaffscan.model import Tube
    >>> def fit(a, b):
    ...     return TubeFit(Tube(a, b), np.arange(200), 0.002, 10, 10)
    >>> tubes = [fit([x, y, 0.15], [x, y, 4.0]) for x in (0, 2.07) for y in (0.3, 1.03)]
    >>> tubes += [fit([0, y, 1.976], [2.07, y, 1.976]) for y in (0.3, 1.03)]
    >>> tubes += [fit([x, 0.3, 1.976], [x, 1.03, 1.976]) for x in (0, 2.07)]
    >>> tubes += [fit([0, 1.03, 1.976 + dz], [2.07, 1.03, 1.976 + dz]) for dz in (0.5, 1.0)]
    >>> [c.id + ":" + c.kind.value for c in assign_roles(tubes)][4:]
    ['L1:ledger', 'L2:ledger', 'T1:transom', 'T2:transom', 'G1:guardrail', 'G2:guardrail']
    """
    tubes = list(tubes)
    for i, t in enumerate(tubes):
        if not isinstance(t, TubeFit):
            raise InvalidInputError(f"tubes[{i}] must be a TubeFit; got {type(t).__name__}")
    ground_z = float(check_range(ground_z, name="ground_z", low=-1e7, high=1e7))
    max_up = check_range(max_upright_tilt_deg, name="max_upright_tilt_deg", low=0.0, high=45.0)
    max_hor = check_range(
        max_horizontal_tilt_deg, name="max_horizontal_tilt_deg", low=0.0, high=45.0
    )
    tol = check_positive(grid_tolerance, name="grid_tolerance")
    min_coverage = check_range(min_coverage, name="min_coverage", low=1e-6, high=1.0)
    xyz: FloatArray | None = None
    if cloud is not None:
        xyz = cloud.xyz if isinstance(cloud, PointCloud) else as_points(cloud, name="cloud")
        for i, t in enumerate(tubes):
            idx = t.point_index
            if len(idx) and (idx.min() < 0 or idx.max() >= len(xyz)):
                raise InvalidInputError(
                    f"tubes[{i}].point_index reaches outside the cloud of {len(xyz)} points; "
                    "pass the cloud the tubes were detected in"
                )
    if not tubes:
        return []

    start = np.array([t.tube.start for t in tubes])
    end = np.array([t.tube.end for t in tubes])
    low_first = start[:, 2] <= end[:, 2]
    lo = np.where(low_first[:, None], start, end)
    hi = np.where(low_first[:, None], end, start)
    vec = hi - lo
    length = np.linalg.norm(vec, axis=1)
    tilt = np.degrees(np.arccos(np.clip(vec[:, 2] / length, -1.0, 1.0)))
    vertical = tilt <= max_up
    horizontal = tilt >= 90.0 - max_hor
    inclined = ~vertical & ~horizontal
    long_enough = length >= min_length

    a, b = facade_frame(
        [t.tube for t in tubes],
        max_upright_tilt_deg=max_up,
        max_horizontal_tilt_deg=max_hor,
    )

    # --- uprights: plan groups of vertical tubes, extended to the ground
    vi = np.nonzero(vertical)[0]
    foot = lo[vi, :2] + vec[vi, :2] * ((ground_z - lo[vi, 2]) / vec[vi, 2])[:, None]
    groups = _plan_groups(foot, tol)
    n_groups = int(groups.max()) + 1 if len(vi) else 0
    base = np.zeros((n_groups, 2))
    grounded = np.zeros(n_groups, dtype=bool)
    total = np.zeros(n_groups)
    for g in range(n_groups):
        members = vi[groups == g]
        first = members[np.argmin(lo[members, 2])]
        grounded[g] = lo[first, 2] - ground_z <= max_foot_height
        total[g] = length[members].sum()
        k = int(np.nonzero(vi == first)[0][0])
        base[g] = lo[first, :2] if lo[first, 2] - ground_z <= 0.5 else foot[k]
    st_base = np.stack([base @ a, base @ b], axis=1) if n_groups else np.zeros((0, 2))
    # first the columns that stand on the ground (or, where no foot was seen at all, the long
    # ones); then the rest only where they stand on their grid: a fragment of a standard, or a
    # column whose foot is hidden. A long vertical off the grid (a person on a deck) is no upright.
    keep_group = grounded.copy() if grounded.any() else total >= min_upright_length
    if keep_group.any():
        _, grid_t = _clusters_1d(st_base[keep_group, 1], _LINE_GAP)
        _, grid_s = _clusters_1d(st_base[keep_group, 0], _LINE_GAP)
        for g in np.nonzero(~keep_group)[0].tolist():
            on_line = np.min(np.abs(grid_t - st_base[g, 1])) <= tol
            on_col = np.min(np.abs(grid_s - st_base[g, 0])) <= tol
            need = min_length if on_line and on_col else min_upright_length
            keep_group[g] = bool(total[g] >= need and (on_line or on_col))

    def stt(p: FloatArray) -> FloatArray:
        return np.stack([p[..., :2] @ a, p[..., :2] @ b], axis=-1)

    # upright lines (across) and columns (along) from the kept column bases
    kept = np.nonzero(keep_group)[0]
    line_t = _clusters_1d(st_base[kept, 1], _LINE_GAP)[1] if len(kept) else np.zeros(0)
    col_s = _clusters_1d(st_base[kept, 0], _LINE_GAP)[1] if len(kept) else np.zeros(0)

    # orientation of the horizontals, and which line is outer
    mid = (lo + hi) / 2
    mid_st = stt(mid)
    d_plan = vec[:, :2] / np.maximum(np.linalg.norm(vec[:, :2], axis=1), 1e-12)[:, None]
    along = horizontal & long_enough & (np.abs(d_plan @ a) >= _ALONG_COS)
    across = horizontal & long_enough & (np.abs(d_plan @ b) >= _ALONG_COS)
    if len(line_t) >= 2:
        near = np.abs(mid_st[:, 1, None] - line_t[None, :]) <= tol
        counts = (near & along[:, None]).sum(axis=0)
        w_first = counts[0] + np.count_nonzero(inclined & near[:, 0])
        w_last = counts[-1] + np.count_nonzero(inclined & near[:, -1])
        if w_first > w_last:
            b = -b
            mid_st = stt(mid)
            st_base = np.stack([base @ a, base @ b], axis=1) if n_groups else st_base
            line_t = np.sort(-line_t)
    n_lines, n_cols = len(line_t), len(col_s)

    def side_of(line: int) -> str:
        if n_lines and line == n_lines - 1 and n_lines > 1:
            return "outer"
        return "inner" if line == 0 else "middle"

    def nearest(values: FloatArray, x: float) -> int | None:
        if len(values) == 0:
            return None
        k = int(np.argmin(np.abs(values - x)))
        return k if abs(values[k] - x) <= tol else None

    def face(values: FloatArray, x0: float, x1: float) -> int | None:
        # the grid plane both ends lie on; inside the footprint only within ``face_inset``
        # (braces sit on or outside the uprights; stair stringers run further in)
        k0, k1 = nearest(values, x0), nearest(values, x1)
        if k0 is None or k0 != k1:
            return None
        inward = 1.0 if k0 == 0 else -1.0
        inset = max((x0 - values[k0]) * inward, (x1 - values[k0]) * inward)
        if 0 < k0 < len(values) - 1:
            inset = max(abs(x0 - values[k0]), abs(x1 - values[k0]))
        return k0 if inset <= face_inset else None

    outs: list[_Out] = []

    def evidence(i: int) -> tuple[float, float]:
        t = tubes[i]
        valid = t.n_valid_slices / t.n_slices if t.n_slices > 0 else 1.0
        return float(t.rms), float(valid)

    # upright components, one per input tube, but collinear pieces of one column as one
    for g in kept.tolist():
        line = nearest(line_t, float(st_base[g, 1]))
        col = nearest(col_s, float(st_base[g, 0]))
        for part in _collinear_pieces(lo, hi, vi[groups == g]):
            i = part[0]  # the longest: its axis
            d = vec[i] / length[i]
            u = np.concatenate([(lo[part] - lo[i]) @ d, (hi[part] - lo[i]) @ d])
            a0, a1 = lo[i] + u.min() * d, lo[i] + u.max() * d
            n_pts = int(sum(tubes[k].n_points for k in part))
            conf = max(_confidence(tubes[k].n_points, *evidence(int(k)), 1.0) for k in part)
            outs.append(
                _Out(
                    ComponentKind.UPRIGHT,
                    Tube(a0, a1, tubes[i].tube.diameter, tubes[i].tube.straightness),
                    n_pts,
                    conf,
                    None,
                    None,
                    {
                        "side": side_of(line) if line is not None else "middle",
                        "column": None if col is None else col + 1,
                        "tubes": sorted(int(k) for k in part),
                    },
                    (col if col is not None else -1, line if line is not None else -1, a0[2]),
                )
            )

    # --- horizontal levels
    hz_idx = np.nonzero(along | across)[0]
    zs = mid[hz_idx, 2]
    level_of = np.full(len(tubes), -1, dtype=np.int64)
    lv_labels, level_z = _clusters_1d(zs, level_gap)
    level_of[hz_idx] = lv_labels
    groups_h: dict[tuple[str, int, int], _Group] = {}
    for i in hz_idx.tolist():
        if along[i]:
            line = nearest(line_t, float(mid_st[i, 1]))
            if line is None:
                continue
            key = ("along", line, int(level_of[i]))
        else:
            col = nearest(col_s, float(mid_st[i, 0]))
            if col is None:
                continue
            key = ("across", col, int(level_of[i]))
        groups_h.setdefault(key, _Group(*key)).tubes.append(int(i))
    n_levels = len(level_z)
    # a level counts only where tubes lie on the grid; one just above a stronger level (a deck's
    # edge or a toe-board fitted as a tube) is a shadow of it, not a lift of its own
    strength = np.zeros(n_levels)
    for (_o, _w, lev), grp in groups_h.items():
        strength[lev] += float(length[grp.tubes].sum())
    shadow = np.zeros(n_levels, dtype=bool)
    for k in np.nonzero(strength > 0)[0].tolist():
        near_lv = (np.abs(level_z - level_z[k]) < _SHADOW) & (strength > strength[k])
        shadow[k] = bool(near_lv.any())
    groups_h = {key: g for key, g in groups_h.items() if not shadow[key[2]]}
    on_grid = np.zeros(n_levels, dtype=bool)
    for _o, _w, lev in groups_h:
        on_grid[lev] = True
    inner_along = np.zeros(n_levels, dtype=bool)
    inner_col_across = np.zeros(n_levels, dtype=bool)
    for (orient, where, lev), _g in groups_h.items():
        if orient == "along" and where == 0 and n_lines > 1:
            inner_along[lev] = True
        if orient == "across" and 0 < where < n_cols - 1:
            inner_col_across[lev] = True
    is_ledger = inner_along | inner_col_across
    for k in np.nonzero(~is_ledger & on_grid)[0].tolist():
        below = level_z[is_ledger & (level_z < level_z[k])]
        off = level_z[k] - below.max() if len(below) else np.inf
        is_ledger[k] = not (mid_rail[0] <= off <= top_rail[1])
    rails_above = np.zeros(n_levels, dtype=bool)
    for k in np.nonzero(~is_ledger & on_grid)[0].tolist():
        below = np.nonzero(is_ledger & (level_z < level_z[k]))[0]
        if len(below):
            rails_above[below[np.argmax(level_z[below])]] = True
    deck = is_ledger & (rails_above | (level_z - ground_z >= min_deck_height))
    lift_of_level = np.zeros(n_levels, dtype=np.int64)
    lift_of_level[deck] = np.arange(1, int(deck.sum()) + 1)
    for k in np.nonzero(~is_ledger)[0].tolist():
        below = np.nonzero(deck & (level_z < level_z[k]))[0]
        lift_of_level[k] = lift_of_level[below[np.argmax(level_z[below])]] if len(below) else 0
    deck_levels = level_z[deck]

    def rail_of(lev: int) -> str:
        below = level_z[deck & (level_z < level_z[lev])]
        off = level_z[lev] - below.max() if len(below) else level_z[lev] - ground_z
        return "mid" if off < mid_rail[1] else "top"

    def bay_name(k: int) -> str:
        return f"B{k + 1}"

    for (orient, where, lev), grp in sorted(groups_h.items()):
        grid = col_s if orient == "along" else line_t
        axis = 0 if orient == "along" else 1
        ledger_level = bool(is_ledger[lev])
        grid_at = float((line_t if orient == "along" else col_s)[where])
        if orient == "along":
            kind = (
                ComponentKind.LEDGER
                if ledger_level or side_of(where) != "outer"
                else ComponentKind.GUARDRAIL
            )
        else:
            kind = ComponentKind.TRANSOM if ledger_level else ComponentKind.GUARDRAIL
        lift = int(lift_of_level[lev])
        ti = np.array(grp.tubes)
        lo_c = np.minimum(stt(lo[ti])[:, axis], stt(hi[ti])[:, axis])
        hi_c = np.maximum(stt(lo[ti])[:, axis], stt(hi[ti])[:, axis])
        intervals = [(grid[k], grid[k + 1], k) for k in range(len(grid) - 1)]
        if not intervals:
            intervals = [(float(lo_c.min()), float(hi_c.max()), -1)]
        pts_c: list[FloatArray] = []
        if xyz is not None:
            pts_c = [stt(xyz[tubes[i].point_index])[:, axis] for i in ti]
        for g0, g1, k in intervals:
            span = g1 - g0
            overlap = np.clip(np.minimum(hi_c, g1) - np.maximum(lo_c, g0), 0.0, None)
            if not np.any(overlap > 0):
                continue
            margin = min(0.1, 0.2 * span)
            if xyz is not None:
                core = [c[(c > g0 + margin) & (c < g1 - margin)] for c in pts_c]
                show = np.array([len(c) >= max(1, min_points // 2) for c in core])
                if not show.any():
                    continue
                n_pts = sum(
                    int(np.count_nonzero((c >= g0) & (c < g1)))
                    for c, ok in zip(pts_c, show, strict=True)
                    if ok
                )
                n_bins = max(1, int(np.ceil((span - 2 * margin) / _BIN)))
                seen = np.concatenate([c for c, ok in zip(core, show, strict=True) if ok])
                b_idx = np.clip(((seen - g0 - margin) / _BIN).astype(np.int64), 0, n_bins - 1)
                coverage = len(np.unique(b_idx)) / n_bins
                if n_pts < min_points:
                    continue
            else:
                c_lo = np.maximum(lo_c, g0 + margin)
                c_hi = np.minimum(hi_c, g1 - margin)
                show = c_hi > c_lo
                if not show.any():
                    continue
                covered, reach = 0.0, g0
                for s0, s1 in sorted(zip(c_lo[show], c_hi[show], strict=True)):
                    if s1 > reach:
                        covered += s1 - max(s0, reach)
                        reach = s1
                coverage = covered / max(span - 2 * margin, 1e-9)
                n_pts = round(
                    float(
                        sum(
                            tubes[i].n_points * overlap[j] / length[i]
                            for j, i in enumerate(ti)
                            if show[j]
                        )
                    )
                )
            if coverage < min_coverage:
                continue
            contributing = [int(i) for i, ok in zip(ti, show, strict=True) if ok]
            # the geometry of the tube on the grid line (not a deck edge fitted beside it)
            ov = np.where(show, overlap, -1.0)
            off_line = np.hypot(stt(mid[ti])[:, 1 - axis] - grid_at, mid[ti, 2] - level_z[lev])
            good = show & (ov >= 0.5 * ov.max())
            ref_j = int(np.argmin(np.where(good, off_line, np.inf)))
            # a shorter piece much nearer the line and level (a ledger seen in part, where a
            # toe-board's edge above it shows the whole bay) is the member's tube
            part = show & (ov >= _PART * span)
            near_j = int(np.argmin(np.where(part, off_line, np.inf)))
            if part.any() and off_line[ref_j] - off_line[near_j] > _BESIDE:
                ref_j = near_j
            ref = int(ti[ref_j])
            c0, c1 = stt(lo[ref])[axis], stt(hi[ref])[axis]
            if k >= 0 and abs(c1 - c0) > 1e-9:
                p0 = lo[ref] + (g0 - c0) / (c1 - c0) * vec[ref]
                p1 = lo[ref] + (g1 - c0) / (c1 - c0) * vec[ref]
            else:
                p0, p1 = lo[ref], hi[ref]
            # a member runs along its grid line: where the reference tube turns off it in plan
            # (a short fit of a noisy scan, a few points of a transom), its ends go on the line
            plan = vec[ref, :2] / max(float(np.linalg.norm(vec[ref, :2])), 1e-12)
            skew = abs(float(plan @ (a if axis == 0 else b))) < np.cos(np.radians(_SKEW_DEG))
            # so does a member whose tube is a noisy fit (a mobile scan's strip lies up to a
            # few cm off the axis, towards the scanner): the uprights' line is steadier
            if skew or tubes[ref].rms > _NOISY_RMS:
                normal = b if axis == 0 else a
                p0, p1 = p0.copy(), p1.copy()
                for q in (p0, p1):
                    q[:2] += (grid_at - float(q[:2] @ normal)) * normal
            # a tube parallel to the reference but centimetres off it (a toe-board's lower edge
            # fitted above an outer ledger) showed the bay, but is not this member's tube
            beside = [i for i in contributing if _apart(lo, hi, ref, i) > _BESIDE]
            contributing = [i for i in contributing if i not in beside]
            rms = float(np.mean([tubes[i].rms for i in contributing]))
            valid = float(np.mean([evidence(i)[1] for i in contributing]))
            attrs: dict[str, Any] = {}
            bay: str | None = None
            if orient == "along":
                attrs["side"] = side_of(where)
                if k >= 0:
                    attrs["columns"] = [k + 1, k + 2]
                    bay = bay_name(k)
            else:
                attrs["column"] = where + 1
                if kind is ComponentKind.GUARDRAIL:
                    attrs["side"] = "end"
                    if n_cols >= 2 and where in (0, n_cols - 1):
                        bay = bay_name(0 if where == 0 else n_cols - 2)
                if k >= 0 and n_lines > 2:
                    attrs["lines"] = [k + 1, k + 2]
            if kind is ComponentKind.GUARDRAIL:
                attrs["rail"] = rail_of(lev)
            attrs["tubes"] = contributing
            outs.append(
                _Out(
                    kind,
                    Tube(p0, p1, float(np.mean([tubes[i].tube.diameter for i in contributing]))),
                    n_pts,
                    _confidence(n_pts, rms, valid, coverage),
                    bay,
                    lift,
                    attrs,
                    (lift, str(attrs.get("rail", "")), orient, where, k),
                )
            )

    # --- inclined tubes: rakers and braces
    if n_lines and n_cols:
        s_lim = (col_s.min() - tol, col_s.max() + tol)
        t_lim = (line_t.min() - tol, line_t.max() + tol)
    piece = _pieces_of_level(lo, hi, inclined & long_enough, horizontal & long_enough)
    for i in np.nonzero(inclined & long_enough & ~piece)[0].tolist():
        st_lo, st_hi = stt(lo[i]), stt(hi[i])
        rms, valid = evidence(int(i))
        conf = _confidence(tubes[i].n_points, rms, valid, 1.0)
        shape = Tube(lo[i], hi[i], tubes[i].tube.diameter, tubes[i].tube.straightness)
        if not (n_lines and n_cols):
            continue
        outside = not (s_lim[0] <= st_lo[0] <= s_lim[1] and t_lim[0] <= st_lo[1] <= t_lim[1])
        line0 = face(line_t, float(st_lo[1]), float(st_hi[1]))
        col0 = face(col_s, float(st_lo[0]), float(st_hi[0]))
        head_col = nearest(col_s, float(st_hi[0]))
        if outside:  # a raker, or a fragment of one, reaching out of the footprint
            lift_r = (
                int(np.argmin(np.abs(deck_levels - hi[i, 2]))) + 1 if len(deck_levels) else None
            )
            attrs = {"column": None if head_col is None else head_col + 1, "tubes": [int(i)]}
            outs.append(
                _Out(
                    ComponentKind.RAKER,
                    shape,
                    tubes[i].n_points,
                    conf,
                    None,
                    lift_r,
                    attrs,
                    (attrs["column"] or 0, lo[i, 2]),
                )
            )
            continue
        mid_z = float(mid[i, 2])
        above = np.nonzero(deck_levels >= mid_z - 0.05)[0]
        lift_b = int(above[0]) + 1 if len(above) else None
        if line0 is not None:
            k = int(np.searchsorted(col_s, mid_st[i, 0])) - 1
            bay = bay_name(k) if 0 <= k < n_cols - 1 else None
            attrs = {"side": side_of(line0), "tubes": [int(i)]}
        elif col0 is not None:
            bay = None
            if n_cols >= 2 and col0 in (0, n_cols - 1):
                bay = bay_name(0 if col0 == 0 else n_cols - 2)
            attrs = {
                "side": "end" if col0 in (0, n_cols - 1) else "frame",
                "column": col0 + 1,
                "tubes": [int(i)],
            }
        else:
            continue
        outs.append(
            _Out(
                ComponentKind.BRACE,
                shape,
                tubes[i].n_points,
                conf,
                bay,
                lift_b,
                attrs,
                (bay or "", lift_b or 0, mid_z),
            )
        )

    outs = _merge_collinear(outs)
    prefix = {
        ComponentKind.UPRIGHT: "U",
        ComponentKind.LEDGER: "L",
        ComponentKind.TRANSOM: "T",
        ComponentKind.GUARDRAIL: "G",
        ComponentKind.BRACE: "BR",
        ComponentKind.RAKER: "R",
    }
    result: list[Component] = []
    for kind, p in prefix.items():
        mine = sorted((o for o in outs if o.kind is kind), key=lambda o: _sort_key(o.key))
        for n, o in enumerate(mine, start=1):
            result.append(
                Component(
                    f"{p}{n}", kind, o.shape, o.n_points, o.confidence, o.bay, o.lift, o.attrs
                )
            )
    return result


_NOISY_RMS = 0.006
"""A tube with a residual above this (metres) is a noisy fit: its member goes on the grid line."""
_SKEW_DEG = 2.0
"""A member's reference tube turning off its grid line by more than this in plan (degrees) has
its ends put on the line."""
_PART = 0.2
"""A tube showing this fraction of a bay may be a member's reference when it is much nearer the
grid line and level than the tubes showing most of it."""
_BESIDE = 0.035
"""A level tube whose axis runs further than this (metres) from a member's reference tube, at
the middle of the two's common stretch, is beside the member, not part of it."""


def _apart(lo: FloatArray, hi: FloatArray, ref: int, i: int) -> float:
    """Distance (metres) from the middle of tube ``i`` (ends ``lo``, ``hi`` (n, 3)) to the axis
    line of tube ``ref``; 0 for ``ref`` itself."""
    if i == ref:
        return 0.0
    d = hi[ref] - lo[ref]
    d = d / max(float(np.linalg.norm(d)), 1e-12)
    w = 0.5 * (lo[i] + hi[i]) - lo[ref]
    return float(np.linalg.norm(w - (w @ d) * d))


_UPRIGHT_PIECE_DEG = 5.0
_UPRIGHT_PIECE_OFFSET = 0.05
_UPRIGHT_PIECE_GAP = 1.0


def _collinear_pieces(lo: FloatArray, hi: FloatArray, members: np.ndarray) -> list[list[int]]:
    """The vertical tubes ``members`` (indices into ``lo``, ``hi`` (n, 3), their low and high
    ends) of one upright column, in groups that are one standard seen in pieces: each piece
    within 5° of the longest piece of its group, both its ends within 5 cm of that one's axis,
    overlapping it or apart by up to 1 m. Longest first; a group's first member is its longest.
    """
    order = sorted((int(k) for k in members), key=lambda k: -float(np.linalg.norm(hi[k] - lo[k])))
    parts: list[list[int]] = []
    for k in order:
        for part in parts:
            i = part[0]
            d = (hi[i] - lo[i]) / np.linalg.norm(hi[i] - lo[i])
            dk = (hi[k] - lo[k]) / np.linalg.norm(hi[k] - lo[k])
            if abs(float(d @ dk)) < np.cos(np.radians(_UPRIGHT_PIECE_DEG)):
                continue
            rel = np.stack([lo[k], hi[k]]) - lo[i]
            t = rel @ d
            off = np.linalg.norm(rel - t[:, None] * d[None, :], axis=1)
            span = [float((lo[j] - lo[i]) @ d) for j in part] + [
                float((hi[j] - lo[i]) @ d) for j in part
            ]
            gap = max(t.min() - max(span), min(span) - t.max())
            if off.max() <= _UPRIGHT_PIECE_OFFSET and gap <= _UPRIGHT_PIECE_GAP:
                part.append(k)
                break
        else:
            parts.append([k])
    return parts


_PIECE_LENGTH = 1.0
_PIECE_DEG = 20.0
_PIECE_OFFSET = 0.06


def _pieces_of_level(
    lo: FloatArray, hi: FloatArray, inclined: BoolArray, level: BoolArray
) -> BoolArray:
    """Which inclined tubes (n,) are pieces of a level one: shorter than 1 m, within 20° of
    the horizontal, their middle within 6 cm of a level tube's axis (``lo``, ``hi`` (n, 3) the
    tubes' ends), between its ends or up to 1 m past one (the rest of a member of which a
    level fit shows part).

    On a noisy (SLAM) scan a guardrail or ledger seen in pieces gives short fits a few degrees
    to 15 degrees off its axis; a brace climbs at 30 to 60 degrees, and its pieces do too.
    """
    vec = hi - lo
    length = np.linalg.norm(vec, axis=1)
    slope = np.degrees(np.arcsin(np.clip(np.abs(vec[:, 2]) / np.maximum(length, 1e-12), 0, 1)))
    cand = np.flatnonzero(inclined & (length < _PIECE_LENGTH) & (slope <= _PIECE_DEG))
    out = np.zeros(len(lo), dtype=bool)
    lv = np.flatnonzero(level)
    if len(cand) == 0 or len(lv) == 0:
        return out
    mid = 0.5 * (lo[cand] + hi[cand])  # (c, 3)
    a, ab = lo[lv], vec[lv]  # (l, 3)
    w = mid[:, None, :] - a[None]
    ll = np.maximum(np.linalg.norm(ab, axis=1), 1e-12)
    reach = (_PIECE_LENGTH / ll)[None]  # the line runs on past its ends into a bay it misses
    t = np.clip((w * ab[None]).sum(2) / (ll * ll)[None], -reach, 1.0 + reach)
    dist = np.linalg.norm(w - t[..., None] * ab[None], axis=2)
    out[cand] = dist.min(axis=1) <= _PIECE_OFFSET
    return out


def _sort_key(key: tuple[Any, ...]) -> tuple[tuple[int, Any], ...]:
    return tuple(
        (0, float(v)) if isinstance(v, int | float | np.number) else (1, str(v)) for v in key
    )


def _merge_collinear(outs: list[_Out]) -> list[_Out]:
    """Fragments of one brace or raker (same kind, bay, lift, side; collinear) as one."""
    keep = [o for o in outs if o.kind not in (ComponentKind.BRACE, ComponentKind.RAKER)]
    rest = [o for o in outs if o.kind in (ComponentKind.BRACE, ComponentKind.RAKER)]
    rest.sort(key=lambda o: -o.shape.length)
    merged: list[_Out] = []
    for o in rest:
        for m in merged:
            same = (m.kind, m.bay, m.lift, m.attrs.get("side")) == (
                o.kind,
                o.bay,
                o.lift,
                o.attrs.get("side"),
            )
            d = m.shape.direction
            if not same or abs(float(d @ o.shape.direction)) < np.cos(np.radians(5.0)):
                continue
            rel = o.shape.axis - m.shape.start
            off = rel - (rel @ d)[:, None] * d[None, :]
            if np.max(np.linalg.norm(off, axis=1)) > 0.05:
                continue
            u = np.concatenate([[0.0, m.shape.length], rel @ d])
            start, end = m.shape.start + u.min() * d, m.shape.start + u.max() * d
            n = m.n_points + o.n_points
            m.shape = Tube(start, end, m.shape.diameter, m.shape.straightness)
            m.confidence = max(m.confidence, o.confidence)
            m.n_points = n
            m.attrs["tubes"] = sorted([*m.attrs["tubes"], *o.attrs["tubes"]])
            break
        else:
            merged.append(o)
    return keep + merged
