"""Uprights: vertical tubes grouped into plan columns, the columns kept, one upright per standard.

Vertical tubes are grouped in plan by their axes extended to the ground. A group is an upright
column when its lowest tube starts near the ground (or, where no foot was seen anywhere, when
its tubes are long enough); any other group only where it stands on the grid of those. Collinear
pieces of one column are one upright, as the standard is one member.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from scaffscan.detect._role_grid import Grid, clusters_1d, plan_groups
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

__all__ = ["UprightColumns", "collinear_pieces", "upright_columns", "upright_drafts"]


@dataclass(frozen=True, eq=False)
class UprightColumns:
    """Vertical tubes in plan groups, and the groups that are upright columns.

    ``vertical`` (v,) indexes the vertical tubes, ``group`` (v,) is each one's plan group;
    ``base`` (g, 2) is each group's base in plan and ``st_base`` (g, 2) the same in the
    (along, across) frame of the first guess; ``kept`` indexes the groups that are uprights.
    """

    vertical: np.ndarray
    group: np.ndarray
    base: FloatArray
    st_base: FloatArray
    kept: np.ndarray


def upright_columns(
    ts: TubeSet,
    along: FloatArray,
    across: FloatArray,
    opts: RoleOptions,
    params: RoleParams,
) -> UprightColumns:
    """The vertical tubes' plan groups, their bases, and which groups are upright columns."""
    ground_z, tolerance = opts.ground_z, opts.grid_tolerance
    lo, vec = ts.lo, ts.vec
    vi = np.nonzero(ts.vertical)[0]
    foot = lo[vi, :2] + vec[vi, :2] * ((ground_z - lo[vi, 2]) / vec[vi, 2])[:, None]
    groups = plan_groups(foot, tolerance)
    n_groups = int(groups.max()) + 1 if len(vi) else 0
    base = np.zeros((n_groups, 2))
    grounded = np.zeros(n_groups, dtype=bool)
    total = np.zeros(n_groups)
    for g in range(n_groups):
        members = vi[groups == g]
        first = members[np.argmin(lo[members, 2])]
        grounded[g] = lo[first, 2] - ground_z <= opts.max_foot_height
        total[g] = ts.length[members].sum()
        k = int(np.nonzero(vi == first)[0][0])
        base[g] = lo[first, :2] if lo[first, 2] - ground_z <= params.foot_on_ground else foot[k]
    st_base = np.stack([base @ along, base @ across], axis=1) if n_groups else np.zeros((0, 2))
    keep_group = _kept_groups(
        st_base,
        grounded,
        total,
        tolerance=tolerance,
        min_length=opts.min_length,
        min_upright_length=opts.min_upright_length,
        line_gap=params.line_gap,
    )
    return UprightColumns(vi, groups, base, st_base, np.nonzero(keep_group)[0])


def _kept_groups(
    st_base: FloatArray,
    grounded: BoolArray,
    total: FloatArray,
    *,
    tolerance: float,
    min_length: float,
    min_upright_length: float,
    line_gap: float,
) -> BoolArray:
    """Which plan groups (g,) are upright columns.

    First the columns that stand on the ground (or, where no foot was seen at all, the long
    ones); then the rest only where they stand on their grid: a fragment of a standard, or a
    column whose foot is hidden. A long vertical off the grid (a person on a deck) is no upright.
    """
    keep_group = grounded.copy() if grounded.any() else total >= min_upright_length
    if keep_group.any():
        _, grid_t = clusters_1d(st_base[keep_group, 1], line_gap)
        _, grid_s = clusters_1d(st_base[keep_group, 0], line_gap)
        for g in np.nonzero(~keep_group)[0].tolist():
            on_line = np.min(np.abs(grid_t - st_base[g, 1])) <= tolerance
            on_col = np.min(np.abs(grid_s - st_base[g, 0])) <= tolerance
            need = min_length if on_line and on_col else min_upright_length
            keep_group[g] = bool(total[g] >= need and (on_line or on_col))
    return np.asarray(keep_group)


def upright_drafts(
    ts: TubeSet, cols: UprightColumns, grid: Grid, params: RoleParams
) -> list[DraftComponent]:
    """Upright components, one per input tube, but collinear pieces of one column as one."""
    base = cols.base
    n_groups = len(base)
    st_base = (
        np.stack([base @ grid.along, base @ grid.across], axis=1) if n_groups else cols.st_base
    )
    outs: list[DraftComponent] = []
    for g in cols.kept.tolist():
        line = grid.nearest(grid.line_t, float(st_base[g, 1]))
        col = grid.nearest(grid.col_s, float(st_base[g, 0]))
        members = cols.vertical[cols.group == g]
        for part in collinear_pieces(ts.lo, ts.hi, members, params):
            outs.append(_upright_draft(ts, part, line, col, grid, params))
    return outs


def _upright_draft(
    ts: TubeSet, part: list[int], line: int | None, col: int | None, grid: Grid, p: RoleParams
) -> DraftComponent:
    """The upright of collinear pieces ``part`` (longest first) on grid ``line`` and ``col``."""
    lo, hi, fits = ts.lo, ts.hi, ts.fits
    i = part[0]  # the longest: its axis
    d = ts.vec[i] / ts.length[i]
    u = np.concatenate([(lo[part] - lo[i]) @ d, (hi[part] - lo[i]) @ d])
    a0, a1 = lo[i] + u.min() * d, lo[i] + u.max() * d
    n_pts = int(sum(fits[k].n_points for k in part))
    conf = max(confidence(fits[k].n_points, *slice_evidence(fits[int(k)]), 1.0, p) for k in part)
    return DraftComponent(
        ComponentKind.UPRIGHT,
        Tube(a0, a1, fits[i].tube.diameter, fits[i].tube.straightness),
        n_pts,
        conf,
        None,
        None,
        {
            "side": grid.side_of(line) if line is not None else "middle",
            "column": None if col is None else col + 1,
            "tubes": sorted(int(k) for k in part),
        },
        (col if col is not None else -1, line if line is not None else -1, a0[2]),
    )


def collinear_pieces(
    lo: FloatArray, hi: FloatArray, members: np.ndarray, params: RoleParams
) -> list[list[int]]:
    """The vertical tubes ``members`` (indices into ``lo``, ``hi`` (n, 3), their low and high
    ends) of one upright column, in groups that are one standard seen in pieces: each piece
    within ``params.upright_piece_deg`` of the longest piece of its group, both its ends within
    ``upright_piece_offset`` of that one's axis, overlapping it or apart by up to
    ``upright_piece_gap``. Longest first; a group's first member is its longest.
    """
    order = sorted((int(k) for k in members), key=lambda k: -float(np.linalg.norm(hi[k] - lo[k])))
    parts: list[list[int]] = []
    for k in order:
        for part in parts:
            i = part[0]
            d = (hi[i] - lo[i]) / np.linalg.norm(hi[i] - lo[i])
            dk = (hi[k] - lo[k]) / np.linalg.norm(hi[k] - lo[k])
            if abs(float(d @ dk)) < np.cos(np.radians(params.upright_piece_deg)):
                continue
            rel = np.stack([lo[k], hi[k]]) - lo[i]
            t = rel @ d
            off = np.linalg.norm(rel - t[:, None] * d[None, :], axis=1)
            span = [float((lo[j] - lo[i]) @ d) for j in part] + [
                float((hi[j] - lo[i]) @ d) for j in part
            ]
            gap = max(t.min() - max(span), min(span) - t.max())
            if off.max() <= params.upright_piece_offset and gap <= params.upright_piece_gap:
                part.append(k)
                break
        else:
            parts.append([k])
    return parts
