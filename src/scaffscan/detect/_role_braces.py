"""Inclined tubes: rakers reaching out of the footprint, braces in a face, fragments merged.

A tube whose low end lies outside the footprint in plan is a raker (or a fragment of one); one
lying in the plane of an upright line or of a column's end frame is a brace. Inclined tubes
inside the footprint and off every face (a stair stringer, a handrail) get no role, nor does a
short shallow piece of a level member. Collinear fragments of one brace or raker are one.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from scaffscan.detect._role_grid import Grid
from scaffscan.detect._role_levels import Levels
from scaffscan.detect._role_members import bay_name
from scaffscan.detect._role_params import RoleParams
from scaffscan.detect._role_types import DraftComponent, TubeSet, confidence, slice_evidence
from scaffscan.model import ComponentKind, Tube
from scaffscan.typing import BoolArray, FloatArray

__all__ = ["inclined_drafts", "merge_collinear", "pieces_of_level"]


def inclined_drafts(
    ts: TubeSet, grid: Grid, levels: Levels, params: RoleParams
) -> list[DraftComponent]:
    """Rakers and braces among the long enough inclined tubes that are no piece of a level one."""
    lo, hi, fits = ts.lo, ts.hi, ts.fits
    has_grid = bool(grid.n_lines and grid.n_cols)
    piece = pieces_of_level(
        lo, hi, ts.inclined & ts.long_enough, ts.horizontal & ts.long_enough, params
    )
    mid_st = grid.plan(ts.mid)
    outs: list[DraftComponent] = []
    for i in np.nonzero(ts.inclined & ts.long_enough & ~piece)[0].tolist():
        rms, valid = slice_evidence(fits[int(i)])
        conf = confidence(fits[i].n_points, rms, valid, 1.0, params)
        shape = Tube(lo[i], hi[i], fits[i].tube.diameter, fits[i].tube.straightness)
        if not has_grid:
            continue
        if _outside_footprint(grid, lo[i]):
            outs.append(_raker(ts, grid, levels, i, shape, conf))
            continue
        brace = _brace(ts, grid, levels, mid_st, i, shape, conf, params)
        if brace is not None:
            outs.append(brace)
    return outs


def _outside_footprint(grid: Grid, low_end: FloatArray) -> bool:
    """Whether a low end (3,) lies outside the grid's footprint (widened by its tolerance)."""
    tol, col_s, line_t = grid.tolerance, grid.col_s, grid.line_t
    s_lim = (col_s.min() - tol, col_s.max() + tol)
    t_lim = (line_t.min() - tol, line_t.max() + tol)
    st_lo = grid.plan(low_end)
    return not (s_lim[0] <= st_lo[0] <= s_lim[1] and t_lim[0] <= st_lo[1] <= t_lim[1])


def _raker(
    ts: TubeSet, grid: Grid, levels: Levels, i: int, shape: Tube, conf: float
) -> DraftComponent:
    """Tube ``i`` as a raker (or a fragment of one) reaching out of the footprint."""
    hi = ts.hi
    head_col = grid.nearest(grid.col_s, float(grid.plan(hi[i])[0]))
    deck_levels = levels.deck_z
    lift_r = int(np.argmin(np.abs(deck_levels - hi[i, 2]))) + 1 if len(deck_levels) else None
    attrs: dict[str, Any] = {
        "column": None if head_col is None else head_col + 1,
        "tubes": [int(i)],
    }
    return DraftComponent(
        ComponentKind.RAKER,
        shape,
        ts.fits[i].n_points,
        conf,
        None,
        lift_r,
        attrs,
        (attrs["column"] or 0, ts.lo[i, 2]),
    )


def _brace(
    ts: TubeSet,
    grid: Grid,
    levels: Levels,
    mid_st: FloatArray,
    i: int,
    shape: Tube,
    conf: float,
    params: RoleParams,
) -> DraftComponent | None:
    """Tube ``i`` as a brace in the face of an upright line or a column's frame; None off
    every face (a stair stringer, a handrail)."""
    st_lo, st_hi = grid.plan(ts.lo[i]), grid.plan(ts.hi[i])
    n_cols = grid.n_cols
    line0 = grid.face(grid.line_t, float(st_lo[1]), float(st_hi[1]))
    col0 = grid.face(grid.col_s, float(st_lo[0]), float(st_hi[0]))
    mid_z = float(ts.mid[i, 2])
    above = np.nonzero(levels.deck_z >= mid_z - params.brace_deck_drop)[0]
    lift_b = int(above[0]) + 1 if len(above) else None
    attrs: dict[str, Any]
    if line0 is not None:
        k = int(np.searchsorted(grid.col_s, mid_st[i, 0])) - 1
        bay = bay_name(k) if 0 <= k < n_cols - 1 else None
        attrs = {"side": grid.side_of(line0), "tubes": [int(i)]}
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
        return None
    return DraftComponent(
        ComponentKind.BRACE,
        shape,
        ts.fits[i].n_points,
        conf,
        bay,
        lift_b,
        attrs,
        (bay or "", lift_b or 0, mid_z),
    )


def pieces_of_level(
    lo: FloatArray, hi: FloatArray, inclined: BoolArray, level: BoolArray, params: RoleParams
) -> BoolArray:
    """Which inclined tubes (n,) are pieces of a level one: shorter than
    ``params.level_piece_length``, within ``level_piece_deg`` of the horizontal, their middle
    within ``level_piece_offset`` of a level tube's axis (``lo``, ``hi`` (n, 3) the tubes'
    ends), between its ends or up to ``level_piece_length`` past one (the rest of a member of
    which a level fit shows part).

    On a noisy (SLAM) scan a guardrail or ledger seen in pieces gives short fits a few degrees
    to 15 degrees off its axis; a brace climbs at 30 to 60 degrees, and its pieces do too.
    """
    vec = hi - lo
    length = np.linalg.norm(vec, axis=1)
    slope = np.degrees(np.arcsin(np.clip(np.abs(vec[:, 2]) / np.maximum(length, 1e-12), 0, 1)))
    short = length < params.level_piece_length
    cand = np.flatnonzero(inclined & short & (slope <= params.level_piece_deg))
    out = np.zeros(len(lo), dtype=bool)
    lv = np.flatnonzero(level)
    if len(cand) == 0 or len(lv) == 0:
        return out
    mid = 0.5 * (lo[cand] + hi[cand])  # (c, 3)
    a, ab = lo[lv], vec[lv]  # (l, 3)
    w = mid[:, None, :] - a[None]
    ll = np.maximum(np.linalg.norm(ab, axis=1), 1e-12)
    # the line runs on past its ends into a bay it misses
    reach = (params.level_piece_length / ll)[None]
    t = np.clip((w * ab[None]).sum(2) / (ll * ll)[None], -reach, 1.0 + reach)
    dist = np.linalg.norm(w - t[..., None] * ab[None], axis=2)
    out[cand] = dist.min(axis=1) <= params.level_piece_offset
    return out


def merge_collinear(outs: list[DraftComponent], params: RoleParams) -> list[DraftComponent]:
    """Fragments of one brace or raker (same kind, bay, lift, side; collinear) as one."""
    keep = [o for o in outs if o.kind not in (ComponentKind.BRACE, ComponentKind.RAKER)]
    rest = [o for o in outs if o.kind in (ComponentKind.BRACE, ComponentKind.RAKER)]
    rest.sort(key=lambda o: -o.shape.length)
    merged: list[DraftComponent] = []
    for o in rest:
        for m in merged:
            same = (m.kind, m.bay, m.lift, m.attrs.get("side")) == (
                o.kind,
                o.bay,
                o.lift,
                o.attrs.get("side"),
            )
            d = m.shape.direction
            if not same or abs(float(d @ o.shape.direction)) < np.cos(np.radians(params.merge_deg)):
                continue
            rel = o.shape.axis - m.shape.start
            off = rel - (rel @ d)[:, None] * d[None, :]
            if np.max(np.linalg.norm(off, axis=1)) > params.merge_offset:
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
