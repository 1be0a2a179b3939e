"""Per-bay members: a horizontal line split at the grid it crosses, one member where points show it.

A line along the façade is split at the upright columns, one across it at the upright lines: one
member per bay, ending at the upright centrelines. A member is reported only where the points
(or, without a cloud, the tubes' axis extents) show enough of its bay, away from the uprights.
Its geometry is that of the tube nearest the grid line and level among those that show most of
the bay (or a nearer one showing part of it); where that tube turns off the line in plan or is a
noisy fit, the member's ends go on the line.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from scaffscan.detect._role_grid import Grid
from scaffscan.detect._role_levels import GroupKey, HorizontalGroup, Levels
from scaffscan.detect._role_params import RoleParams
from scaffscan.detect._role_types import (
    DraftComponent,
    RoleOptions,
    TubeSet,
    confidence,
    slice_evidence,
)
from scaffscan.model import ComponentKind, Tube
from scaffscan.typing import BoolArray, FloatArray

__all__ = ["bay_name", "member_drafts"]


def bay_name(k: int) -> str:
    """The provisional name of the k-th column interval along the façade (0-based)."""
    return f"B{k + 1}"


@dataclass(frozen=True, eq=False)
class _Line:
    """The tubes ``ti`` (t,) of one horizontal group and their extents along it.

    ``axis`` is 0 (along the façade) or 1 (across); ``grid`` the grid coordinates it is split at
    and ``grid_at`` the coordinate of its own grid line, metres. ``lo_c``, ``hi_c`` (t,) are the
    tubes' extents along the line; ``pts_c`` each tube's points' coordinates along it (empty
    without a cloud).
    """

    orient: str
    where: int
    level: int
    axis: int
    grid: FloatArray
    grid_at: float
    ti: np.ndarray
    lo_c: FloatArray
    hi_c: FloatArray
    pts_c: list[FloatArray]


@dataclass(frozen=True, eq=False)
class _Shown:
    """How tubes of a line show one bay: ``show`` (t,) which do, ``overlap`` (t,) their axis
    overlap with it (metres), the points they have there and the share of it covered."""

    show: BoolArray
    overlap: FloatArray
    n_points: int
    coverage: float


def member_drafts(
    ts: TubeSet,
    grid: Grid,
    levels: Levels,
    xyz: FloatArray | None,
    opts: RoleOptions,
    params: RoleParams,
) -> list[DraftComponent]:
    """The per-bay ledgers, transoms and guardrails of every horizontal group, in key order."""
    outs: list[DraftComponent] = []
    for key, grp in sorted(levels.groups.items()):
        line = _line_of(ts, grid, key, grp, xyz)
        kind = _member_kind(grid, line.orient, line.where, bool(levels.is_ledger[line.level]))
        intervals = [(line.grid[k], line.grid[k + 1], k) for k in range(len(line.grid) - 1)]
        if not intervals:
            intervals = [(float(line.lo_c.min()), float(line.hi_c.max()), -1)]
        for g0, g1, k in intervals:
            if xyz is not None:
                shown = _shown_by_points(line, g0, g1, min_points=opts.min_points, params=params)
            else:
                shown = _shown_by_axes(ts, line, g0, g1, params=params)
            if shown is None or shown.coverage < opts.min_coverage:
                continue
            outs.append(_member(ts, grid, levels, line, kind, shown, g0, g1, k, params))
    return outs


def _line_of(
    ts: TubeSet, grid: Grid, key: GroupKey, grp: HorizontalGroup, xyz: FloatArray | None
) -> _Line:
    """The group ``grp`` at ``key`` as a line to split, with its tubes' extents along it."""
    orient, where, lev = key
    along = orient == "along"
    axis = 0 if along else 1
    ti = np.array(grp.tubes)
    lo_c = np.minimum(grid.plan(ts.lo[ti])[:, axis], grid.plan(ts.hi[ti])[:, axis])
    hi_c = np.maximum(grid.plan(ts.lo[ti])[:, axis], grid.plan(ts.hi[ti])[:, axis])
    pts_c: list[FloatArray] = []
    if xyz is not None:
        pts_c = [grid.plan(xyz[ts.fits[i].point_index])[:, axis] for i in ti]
    return _Line(
        orient,
        where,
        lev,
        axis,
        grid.col_s if along else grid.line_t,
        float((grid.line_t if along else grid.col_s)[where]),
        ti,
        lo_c,
        hi_c,
        pts_c,
    )


def _member_kind(grid: Grid, orient: str, where: int, ledger_level: bool) -> ComponentKind:
    """Ledger or guardrail along the façade (rails on the outer line; on a rail level the inner
    line's are rails too, a free-standing tower's), transom or guardrail across it."""
    if orient == "along":
        if ledger_level or grid.side_of(where) not in ("outer", "inner"):
            return ComponentKind.LEDGER
        return ComponentKind.GUARDRAIL
    return ComponentKind.TRANSOM if ledger_level else ComponentKind.GUARDRAIL


def _overlap(line: _Line, g0: float, g1: float) -> FloatArray | None:
    """The tubes' axis overlap (t,) with the bay from ``g0`` to ``g1``; None where none."""
    overlap: FloatArray = np.clip(np.minimum(line.hi_c, g1) - np.maximum(line.lo_c, g0), 0.0, None)
    if not np.any(overlap > 0):
        return None
    return overlap


def _margin(span: float, params: RoleParams) -> float:
    """What next to each upright does not count as showing a bay of ``span`` metres."""
    return min(params.node_margin, params.node_margin_share * span)


def _shown_by_points(
    line: _Line, g0: float, g1: float, *, min_points: int, params: RoleParams
) -> _Shown | None:
    """How the tubes' points show the bay from ``g0`` to ``g1``: a tube shows it with half of
    ``min_points`` in its core (the bay less the margins), and the member needs
    ``min_points``; the coverage counts the core's bins that hold points."""
    overlap = _overlap(line, g0, g1)
    if overlap is None:
        return None
    span = g1 - g0
    margin = _margin(span, params)
    pts_c = line.pts_c
    core = [c[(c > g0 + margin) & (c < g1 - margin)] for c in pts_c]
    show = np.array([len(c) >= max(1, min_points // 2) for c in core])
    if not show.any():
        return None
    n_pts = sum(
        int(np.count_nonzero((c >= g0) & (c < g1))) for c, ok in zip(pts_c, show, strict=True) if ok
    )
    n_bins = max(1, int(np.ceil((span - 2 * margin) / params.coverage_bin)))
    seen = np.concatenate([c for c, ok in zip(core, show, strict=True) if ok])
    b_idx = np.clip(((seen - g0 - margin) / params.coverage_bin).astype(np.int64), 0, n_bins - 1)
    coverage = len(np.unique(b_idx)) / n_bins
    if n_pts < min_points:
        return None
    return _Shown(show, overlap, n_pts, coverage)


def _shown_by_axes(
    ts: TubeSet, line: _Line, g0: float, g1: float, *, params: RoleParams
) -> _Shown | None:
    """How the tubes' axis extents show the bay from ``g0`` to ``g1`` (no cloud): the share of
    its core they cover, and their points shared out by the length they have in it."""
    overlap = _overlap(line, g0, g1)
    if overlap is None:
        return None
    span = g1 - g0
    margin = _margin(span, params)
    c_lo = np.maximum(line.lo_c, g0 + margin)
    c_hi = np.minimum(line.hi_c, g1 - margin)
    show = c_hi > c_lo
    if not show.any():
        return None
    covered, reach = 0.0, g0
    for s0, s1 in sorted(zip(c_lo[show], c_hi[show], strict=True)):
        if s1 > reach:
            covered += s1 - max(s0, reach)
            reach = s1
    coverage = covered / max(span - 2 * margin, 1e-9)
    n_pts = round(
        float(
            sum(
                ts.fits[i].n_points * overlap[j] / ts.length[i]
                for j, i in enumerate(line.ti)
                if show[j]
            )
        )
    )
    return _Shown(show, overlap, n_pts, coverage)


def _member(
    ts: TubeSet,
    grid: Grid,
    levels: Levels,
    line: _Line,
    kind: ComponentKind,
    shown: _Shown,
    g0: float,
    g1: float,
    k: int,
    params: RoleParams,
) -> DraftComponent:
    """The member of ``line`` in bay ``k`` (from ``g0`` to ``g1``; -1: the line is not split)."""
    fits = ts.fits
    contributing = [int(i) for i, ok in zip(line.ti, shown.show, strict=True) if ok]
    ref = _reference_tube(ts, grid, levels, line, shown, g1 - g0, params)
    p0, p1 = _member_ends(ts, grid, line, ref, g0, g1, k, params)
    # a tube parallel to the reference but centimetres off it (a toe-board's lower edge
    # fitted above an outer ledger) showed the bay, but is not this member's tube
    beside = [i for i in contributing if _apart(ts.lo, ts.hi, ref, i) > params.beside]
    contributing = [i for i in contributing if i not in beside]
    rms = float(np.mean([fits[i].rms for i in contributing]))
    valid = float(np.mean([slice_evidence(fits[i])[1] for i in contributing]))
    attrs, bay = _member_place(grid, levels, line, kind, k)
    attrs["tubes"] = contributing
    lift = int(levels.lift[line.level])
    return DraftComponent(
        kind,
        Tube(p0, p1, float(np.mean([fits[i].tube.diameter for i in contributing]))),
        shown.n_points,
        confidence(shown.n_points, rms, valid, shown.coverage, params),
        bay,
        lift,
        attrs,
        (lift, str(attrs.get("rail", "")), line.orient, line.where, k),
    )


def _reference_tube(
    ts: TubeSet,
    grid: Grid,
    levels: Levels,
    line: _Line,
    shown: _Shown,
    span: float,
    params: RoleParams,
) -> int:
    """The tube (index into the input) whose geometry the member takes: the one on the grid
    line (not a deck edge fitted beside it) among those showing most of the bay."""
    ti, show = line.ti, shown.show
    ov = np.where(show, shown.overlap, -1.0)
    off_line = np.hypot(
        grid.plan(ts.mid[ti])[:, 1 - line.axis] - line.grid_at,
        ts.mid[ti, 2] - levels.z[line.level],
    )
    good = show & (ov >= params.reference_share * ov.max())
    ref_j = int(np.argmin(np.where(good, off_line, np.inf)))
    # a shorter piece much nearer the line and level (a ledger seen in part, where a
    # toe-board's edge above it shows the whole bay) is the member's tube
    part = show & (ov >= params.part_share * span)
    near_j = int(np.argmin(np.where(part, off_line, np.inf)))
    if part.any() and off_line[ref_j] - off_line[near_j] > params.beside:
        ref_j = near_j
    return int(ti[ref_j])


def _member_ends(
    ts: TubeSet,
    grid: Grid,
    line: _Line,
    ref: int,
    g0: float,
    g1: float,
    k: int,
    params: RoleParams,
) -> tuple[FloatArray, FloatArray]:
    """The member's ends (3,) each: the reference tube's axis cut at the bay's grid lines."""
    lo, hi, vec = ts.lo, ts.hi, ts.vec
    axis = line.axis
    c0, c1 = grid.plan(lo[ref])[axis], grid.plan(hi[ref])[axis]
    if k >= 0 and abs(c1 - c0) > 1e-9:
        p0 = lo[ref] + (g0 - c0) / (c1 - c0) * vec[ref]
        p1 = lo[ref] + (g1 - c0) / (c1 - c0) * vec[ref]
    else:
        p0, p1 = lo[ref], hi[ref]
    # a member runs along its grid line: where the reference tube turns off it in plan
    # (a short fit of a noisy scan, a few points of a transom), its ends go on the line
    plan = vec[ref, :2] / max(float(np.linalg.norm(vec[ref, :2])), 1e-12)
    direction = grid.along if axis == 0 else grid.across
    skew = abs(float(plan @ direction)) < np.cos(np.radians(params.skew_deg))
    # so does a member whose tube is a noisy fit (a mobile scan's strip lies up to a
    # few cm off the axis, towards the scanner): the uprights' line is steadier
    if skew or ts.fits[ref].rms > params.noisy_rms:
        normal = grid.across if axis == 0 else grid.along
        p0, p1 = p0.copy(), p1.copy()
        for q in (p0, p1):
            q[:2] += (line.grid_at - float(q[:2] @ normal)) * normal
    return p0, p1


def _member_place(
    grid: Grid, levels: Levels, line: _Line, kind: ComponentKind, k: int
) -> tuple[dict[str, Any], str | None]:
    """The member's ``attrs`` (side, columns or column and lines, rail) and provisional bay."""
    n_cols, where = grid.n_cols, line.where
    attrs: dict[str, Any] = {}
    bay: str | None = None
    if line.orient == "along":
        attrs["side"] = grid.side_of(where)
        if k >= 0:
            attrs["columns"] = [k + 1, k + 2]
            bay = bay_name(k)
    else:
        attrs["column"] = where + 1
        if kind is ComponentKind.GUARDRAIL:
            attrs["side"] = "end"
            if n_cols >= 2 and where in (0, n_cols - 1):
                bay = bay_name(0 if where == 0 else n_cols - 2)
        if k >= 0 and grid.n_lines > 2:
            attrs["lines"] = [k + 1, k + 2]
    if kind is ComponentKind.GUARDRAIL:
        attrs["rail"] = levels.rail_of(line.level)
    return attrs, bay


def _apart(lo: FloatArray, hi: FloatArray, ref: int, i: int) -> float:
    """Distance (metres) from the middle of tube ``i`` (ends ``lo``, ``hi`` (n, 3)) to the axis
    line of tube ``ref``; 0 for ``ref`` itself."""
    if i == ref:
        return 0.0
    d = hi[ref] - lo[ref]
    d = d / max(float(np.linalg.norm(d)), 1e-12)
    w = 0.5 * (lo[i] + hi[i]) - lo[ref]
    return float(np.linalg.norm(w - (w @ d) * d))
