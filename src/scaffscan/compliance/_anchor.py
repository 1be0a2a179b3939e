"""Anchor the design on the as-built uprights: a plan shift per designed upright, applied to all.

The design's uprights are grouped into façade lines; in each line the designed and as-built
uprights are paired in order along the façade by dynamic programming (a longer bay costs one
change of shift and everything beyond it stays paired). Every designed point then moves by the
shift of its nearest designed upright (see step 1 of :mod:`scaffscan.compliance._check`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from scaffscan.compliance._params import EvidenceParams
from scaffscan.compliance._types import ComplianceTolerances
from scaffscan.model import Board, Component, ComponentKind, ScaffoldModel, Stair, Tube
from scaffscan.typing import BoolArray, FloatArray, IntArray

__all__ = ["anchored", "at_height", "facade", "foot", "upright_shifts"]


def facade(design: ScaffoldModel, p: EvidenceParams) -> tuple[FloatArray, FloatArray]:
    """Plan unit vectors along and across the façade (principal axis of the uprights)."""
    ups = [c.shape for c in design if c.kind is ComponentKind.UPRIGHT]
    feet = np.array([foot(t) for t in ups if isinstance(t, Tube)]).reshape(-1, 3)[:, :2]
    along = np.array([1.0, 0.0])
    if len(feet) >= 2:
        w, v = np.linalg.eigh(np.cov((feet - feet.mean(axis=0)).T))
        if w[1] > p.facade_ratio * max(w[0], 1e-12):
            along = v[:, 1]
    elif design.bays:
        e = design.bays[0].corners[1, :2] - design.bays[0].corners[0, :2]
        if np.linalg.norm(e) > 1e-9:
            along = e / np.linalg.norm(e)
    if abs(along[0]) >= abs(along[1]):
        along = along if along[0] >= 0 else -along
    else:
        along = along if along[1] >= 0 else -along
    return along, np.array([-along[1], along[0]])


def foot(t: Tube) -> FloatArray:
    """The lower end (3,) of a tube."""
    return np.asarray(t.start if t.start[2] <= t.end[2] else t.end)


def at_height(t: Tube, z: float, p: EvidenceParams) -> FloatArray | None:
    """Plan point of the tube's axis line at height ``z`` (None for a near-horizontal tube)."""
    d = t.end - t.start
    if abs(d[2]) < 1e-6:
        return None
    if np.degrees(np.arccos(min(1.0, abs(d[2]) / np.linalg.norm(d)))) > p.upright_tilt_deg:
        return None
    s = (z - t.start[2]) / d[2]
    return np.asarray((t.start + s * d)[:2])


def upright_shifts(
    d_up: Sequence[Component],
    a_up: Sequence[Component],
    along: FloatArray,
    across: FloatArray,
    tol: ComplianceTolerances,
    p: EvidenceParams,
) -> tuple[FloatArray, FloatArray]:
    """Designed upright feet (k, 3) and each one's plan shift to its as-built partner (k, 2)."""
    if not d_up:
        return np.zeros((0, 3)), np.zeros((0, 2))
    feet = np.array([foot(c.shape) for c in d_up if isinstance(c.shape, Tube)])
    shift = np.zeros((len(d_up), 2))
    paired = np.zeros(len(d_up), dtype=bool)
    z0 = float(feet[:, 2].min())
    a_xy = [at_height(c.shape, z0, p) for c in a_up if isinstance(c.shape, Tube)]
    a_pts = np.array([q for q in a_xy if q is not None]).reshape(-1, 2)
    s_d, t_d = feet[:, :2] @ along, feet[:, :2] @ across
    rows = _rows(t_d, p)
    if len(a_pts):
        s_a, t_a = a_pts @ along, a_pts @ across
        row_t = np.array([np.median(t_d[r]) for r in rows])
        nearest = np.argmin(np.abs(t_a[:, None] - row_t[None]), axis=1)
        close = np.abs(t_a - row_t[nearest]) <= p.row_gate
        for k, r in enumerate(rows):
            cand = np.flatnonzero(close & (nearest == k))
            if not len(cand):
                continue
            r_sorted = r[np.argsort(s_d[r])]
            c_sorted = cand[np.argsort(s_a[cand])]
            for i, j in _pair_in_order(s_d[r_sorted], s_a[c_sorted], tol.skip_cost, p):
                di, aj = r_sorted[i], c_sorted[j]
                shift[di] = a_pts[aj] - feet[di, :2]
                paired[di] = True
    _interpolate_unpaired(shift, paired, s_d, rows)
    return feet, shift


def _interpolate_unpaired(
    shift: FloatArray, paired: BoolArray, s_d: FloatArray, rows: list[IntArray]
) -> None:
    """Give the unpaired uprights (in place in ``shift``) a shift interpolated along their
    line, else along all lines, else none."""
    for r in rows:
        for group in (r, np.arange(len(shift))):
            ok = group[paired[group]]
            if len(ok):
                order = ok[np.argsort(s_d[ok])]
                todo = r[~paired[r]]
                for dim in range(2):
                    shift[todo, dim] = np.interp(s_d[todo], s_d[order], shift[order, dim])
                break


def _rows(t: FloatArray, p: EvidenceParams) -> list[IntArray]:
    """The uprights grouped into façade lines by their cross-façade positions ``t`` (k,)."""
    order = np.argsort(t)
    cuts = np.flatnonzero(np.diff(t[order]) > p.row_gap) + 1
    return [np.asarray(g, dtype=np.int64) for g in np.split(order, cuts)]


def _pair_in_order(
    sd: FloatArray, sa: FloatArray, skip: float, p: EvidenceParams
) -> list[tuple[int, int]]:
    """Monotone pairing of two sorted position lists minimising shift changes plus skips."""
    nd, na = len(sd), len(sa)
    weight, max_step = p.shift_weight, p.max_step
    sh = sa[None, :] - sd[:, None]
    cost = np.full((nd, na), np.inf)
    back: dict[tuple[int, int], tuple[int, int] | None] = {}
    for i in range(nd):
        for j in range(na):
            best = skip * (i + j) + weight * abs(sh[i, j])
            arg: tuple[int, int] | None = None
            for pi in range(max(0, i - max_step), i):
                for pj in range(max(0, j - max_step), j):
                    c = (
                        cost[pi, pj]
                        + abs(sh[i, j] - sh[pi, pj])
                        + weight * abs(sh[i, j])
                        + skip * (i - pi - 1 + j - pj - 1)
                    )
                    if c < best:
                        best, arg = c, (pi, pj)
            cost[i, j] = best
            back[(i, j)] = arg
    if nd == 0 or na == 0:
        return []
    total = cost + skip * ((nd - 1 - np.arange(nd))[:, None] + (na - 1 - np.arange(na))[None])
    flat = int(np.argmin(total))
    i, j = flat // na, flat % na
    if total[i, j] >= skip * (nd + na):
        return []
    out: list[tuple[int, int]] = []
    node: tuple[int, int] | None = (int(i), int(j))
    while node is not None:
        out.append(node)
        node = back[node]
    return out[::-1]


def _point_shift(pts: FloatArray, feet: FloatArray, shift: FloatArray) -> FloatArray:
    """(n, 3) offsets: each point moves by the shift of the nearest designed upright (plan)."""
    out = np.zeros((len(pts), 3))
    if len(feet):
        d = np.linalg.norm(pts[:, None, :2] - feet[None, :, :2], axis=2)
        out[:, :2] = shift[np.argmin(d, axis=1)]
    return out


def anchored(
    design: ScaffoldModel, d_up: Sequence[Component], feet: FloatArray, shift: FloatArray
) -> ScaffoldModel:
    """The design with every point moved by its anchor's shift: uprights by their own, tube
    ends by their nearest upright's, boards and flights whole by the median of their corners'
    (one moved upright does not move or skew the deck beside it; a bay built longer upstream
    moves it)."""
    own = {c.id: k for k, c in enumerate(d_up)}
    comps = []
    for c in design:
        s = c.shape
        if isinstance(s, Tube):
            if c.id in own:
                off = np.zeros(3)
                off[:2] = shift[own[c.id]]
                new: Tube | Board | Stair = replace(s, start=s.start + off, end=s.end + off)
            else:
                o = _point_shift(s.axis, feet, shift)
                new = replace(s, start=s.start + o[0], end=s.end + o[1])
        else:  # a board or flight moves whole, as the median of its corners' uprights
            off = np.median(_point_shift(s.corners, feet, shift), axis=0)
            if isinstance(s, Board):
                new = replace(s, corners=s.corners + off, planks=())
            else:
                new = replace(s, corners=s.corners + off)
        comps.append(replace(c, shape=new))
    return replace(design, components=tuple(comps))
