"""The scaffold's nodes: uprights and the pairs a level member may join, node and lift heights,
corridors between uprights, fits joined to the frame, and horizontals split at the uprights
(steps 5 and 10 of :func:`scaffscan.detect.detect_tubes`)."""

from __future__ import annotations

import itertools
from collections.abc import Iterator

import numpy as np

from scaffscan.detect._tube_base import _T, _Fit
from scaffscan.detect._tube_params import TubeParams
from scaffscan.geometry._lines import closest_line_points
from scaffscan.typing import BoolArray, FloatArray, IntArray

__all__ = [
    "_between_uprights",
    "_corridor",
    "_free_by_x",
    "_joined",
    "_level_member",
    "_lift_heights",
    "_node_heights",
    "_shared",
    "_split_at_uprights",
    "_upright_pairs",
    "_uprights",
]


def _uprights(fits: list[_Fit], *, params: TubeParams) -> list[_Fit]:
    """The fits within ``params.vertical_deg`` of vertical, ``params.upright_length`` or longer
    (+z is up)."""
    cos_v = np.cos(np.radians(params.vertical_deg))
    return [f for f in fits if abs(f.direction[2]) > cos_v and f.length >= params.upright_length]


def _level_fits(fits: list[_Fit], *, params: TubeParams) -> list[_Fit]:
    """The fits within ``params.level_deg`` of level, ``params.level_length`` or longer: the
    scaffold's grid and its nodes."""
    sin_h = np.sin(np.radians(params.level_deg))
    return [f for f in fits if abs(f.direction[2]) < sin_h and f.length >= params.level_length]


def _upright_pairs(
    ups: list[_Fit], fits: list[_Fit], *, params: TubeParams
) -> Iterator[tuple[int, int, FloatArray, FloatArray, float, float, float]]:
    """Pairs of upright fits ``ups`` a level member may join: ``params.sparse_span`` apart in
    plan (0.5 to 3.2 m), along or square to a level fit of ``fits`` (:func:`_level_fits`;
    within ``grid_deg``: the scaffold's grid), no upright between them, sharing
    ``pair_overlap`` of height at least. Yields ``(i, j, a, u, span, z0, z1)``: the indices,
    the plan point (2,) of the first axis, the unit plan direction (2,) to the second, their
    plan distance and the heights both span (metres)."""
    p = params
    grid = [f.direction for f in _level_fits(fits, params=p)]
    if len(ups) < 2 or not grid:
        return
    dirs = np.array(grid)[:, :2]
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    ends_z = np.array([f.point[2] + np.array([f.t0, f.t1]) * f.direction[2] for f in ups])
    lo_z, hi_z = ends_z.min(axis=1), ends_z.max(axis=1)
    for i, j in itertools.combinations(range(len(ups)), 2):
        z0, z1 = max(lo_z[i], lo_z[j]), min(hi_z[i], hi_z[j])
        if z1 - z0 < p.pair_overlap:
            continue
        zm = 0.5 * (z0 + z1)
        a, b = _xy_at(ups[i], zm), _xy_at(ups[j], zm)
        span = float(np.linalg.norm(b - a))
        if not p.sparse_span[0] <= span <= p.sparse_span[1]:
            continue
        u = (b - a) / span
        along = np.abs(dirs @ u)  # along a long level fit, or square to it
        if along.max() < np.cos(np.radians(p.grid_deg)) and along.min() > np.sin(
            np.radians(p.grid_deg)
        ):
            continue
        if any(_between(_xy_at(g, zm), a, u, span, p.pair_clear) for k, g in enumerate(ups)
               if k not in (i, j)):  # fmt: skip
            continue
        yield i, j, a, u, span, float(z0), float(z1)


def _free_by_x(pts: FloatArray, owned: BoolArray) -> tuple[IntArray, FloatArray]:
    """The indices of the points no fit owns, sorted by x, and their x (m,), for
    :func:`_corridor`'s range lookups."""
    free = np.flatnonzero(~owned)
    free = free[np.argsort(pts[free, 0], kind="stable")]
    return free, np.asarray(pts[free, 0])


def _corridor(
    pts: FloatArray,
    free: IntArray,
    fx: FloatArray,
    a: FloatArray,
    u: FloatArray,
    span: float,
    *,
    params: TubeParams,
) -> tuple[IntArray, FloatArray, FloatArray, FloatArray]:
    """The free points (:func:`_free_by_x`) within ``params.corridor_pad`` in x of the plan
    segment from ``a``
    (2,) along ``u`` (2,) over ``span`` between two uprights: their indices, positions (m, 3),
    and their distance along it and across it (m,), metres."""
    b = a + span * u
    pad = params.corridor_pad
    k0, k1 = np.searchsorted(fx, [min(a[0], b[0]) - pad, max(a[0], b[0]) + pad])
    cand = free[k0:k1]
    q = pts[cand]
    t = (q[:, :2] - a) @ u
    side = (q[:, :2] - a) @ np.array([-u[1], u[0]])
    return cand, q, np.asarray(t), np.asarray(side)


def _level_member(
    point: FloatArray,
    u: FloatArray,
    r: float,
    span: float,
    res: FloatArray,
    index: IntArray,
    t_index: FloatArray,
    cover: float,
) -> _Fit:
    """A level member found between two uprights: its axis from ``point`` (3,) along the plan
    direction ``u`` (2,) over ``span`` metres, radius ``r``, fit residuals ``res`` (m,), the
    indices of its points and their positions along it, covering ``cover`` of the span."""
    return _Fit(
        point=point,
        direction=np.array([u[0], u[1], 0.0]),
        radius=r,
        t0=0.0,
        t1=span,
        rms=float(np.sqrt(np.mean(res**2))),
        straightness=0.0,
        index=index.astype(np.int64),
        t_index=t_index,
        n_slices=10,
        n_valid=max(1, round(cover * 10)),
    )


def _node_heights(
    ups: list[_Fit],
    fits: list[_Fit],
    r: float,
    *,
    params: TubeParams,
    reach: float | None = None,
) -> list[list[float]]:
    """Per upright fit, the heights (metres) of the level fits (:func:`_level_fits`) whose
    axis meets its axis (within the radius plus ``params.node_meet`` in plan, inside the fit's
    extent or up to ``reach`` metres past its end, by default ``params.node_reach``): the
    scaffold's nodes on it."""
    reach = params.node_reach if reach is None else reach
    levels = _level_fits(fits, params=params)
    out: list[list[float]] = []
    for g in ups:
        zs = []
        for f in levels:
            p = _xy_at(g, float(f.point[2]))
            d2 = f.direction[:2] / np.linalg.norm(f.direction[:2])
            v = p - f.point[:2]
            tt = float(v @ d2)
            off = abs(float(v @ np.array([-d2[1], d2[0]])))
            if off < r + params.node_meet and f.t0 - reach < tt < f.t1 + reach:
                zs.append(float(f.point[2] + tt * f.direction[2]))
        out.append(zs)
    return out


def _lift_heights(nodes: list[list[float]], *, params: TubeParams) -> list[float]:
    """Heights (metres) that are nodes of two uprights or more (within
    ``params.node_height_tol``): the lifts, level across the scaffold, where a member may meet
    uprights none of whose level fits at that height was found."""
    tol = params.node_height_tol
    allz = sorted(z for zs in nodes for z in zs)
    out: list[float] = []
    k = 0
    while k < len(allz):
        m = k
        while m + 1 < len(allz) and allz[m + 1] - allz[k] < tol:
            m += 1
        owners = sum(any(abs(z - allz[k]) < tol for z in zs) for zs in nodes)
        if owners >= 2:
            out.append(float(np.mean(allz[k : m + 1])))
        k = m + 1
    return out


def _shared(a: list[float], b: list[float], *, params: TubeParams) -> list[float]:
    """Heights (metres) of ``a`` and ``b`` within ``params.node_height_tol`` of each other
    (each pair's mean), ``params.height_sep`` apart at least."""
    tol, sep = params.node_height_tol, params.height_sep
    out: list[float] = []
    for za in sorted(a):
        for zb in b:
            zc = 0.5 * (za + zb)
            if abs(za - zb) < tol and all(abs(zc - o) >= sep for o in out):
                out.append(zc)
    return out


def _xy_at(f: _Fit, z: float) -> FloatArray:
    """Plan position (2,) of a near-vertical fit's axis at height ``z``."""
    p = f.point + (z - f.point[2]) / f.direction[2] * f.direction
    return np.asarray(p[:2])


def _between(p: FloatArray, a: FloatArray, u: FloatArray, span: float, tol: float) -> bool:
    """Whether plan point ``p`` lies within ``tol`` of the segment from ``a`` along ``u``,
    inside its ends."""
    v = p - a
    t = float(v @ u)
    return tol < t < span - tol and abs(float(v @ np.array([-u[1], u[0]]))) < tol


def _joined(fits: list[_Fit], *, params: TubeParams, pieces: bool = True) -> list[_Fit]:
    """Drop short fits not joined to the frame (no point within ``params.frame_reach`` of a
    long tube's axis).

    A fit of ``frame_length`` (1.5 m) or more stands on its own; a shorter one must meet a
    longer one at a node (a person's leg, a tread's nosing or a loose pole does not), or, if
    vertical, continue another vertical fit (a piece of an upright broken by occlusion: within
    ``piece_deg``, both of its ends within ``piece_offset`` of the other's axis, overlapping it
    by less than ``piece_overlap``). A vertical fit of ``piece_meets_length`` or more may also
    meet a short fit (an end upright whose transom is all it meets). These two vertical rules
    apply with ``pieces`` only (not on noisy scans, whose pieces of uprights are too far off
    the axis to count).
    """
    p = params
    long = [f for f in fits if f.length >= p.frame_length]
    if not long:
        return fits
    cos_v = np.cos(np.radians(p.vertical_deg))
    vert = [f for f in fits if abs(f.direction[2]) > cos_v]
    out = []
    for f in fits:
        if f.length >= p.frame_length:
            out.append(f)
            continue
        upright = pieces and abs(f.direction[2]) > cos_v
        if upright and any(
            g is not f
            and _collinear(
                f,
                g,
                max_deg=p.piece_deg,
                max_offset=p.piece_offset,
                max_overlap=p.piece_overlap,
            )
            for g in vert
        ):
            out.append(f)
            continue
        pool = fits if upright and f.length >= p.piece_meets_length else long
        if _meets(f, [g for g in pool if g is not f], reach=p.frame_reach):
            out.append(f)
    return out


def _between_uprights(
    new: list[_T], fits: list[_Fit], *, params: TubeParams, tol: float | None = None
) -> list[_T]:
    """The ``new`` lines or fits that are level (within ``params.level_tube_deg``) and cross
    the axes of two vertical ``fits`` (within ``params.vertical_deg``).

    A level member found by projection with the tight gate must run from one upright to
    another (a ledger, a transom, a guardrail): its axis passes within ``tol`` (metres; by
    default ``params.node_axis``) of two upright axes between its ends (``params.node_slack``
    slack) and within their height. The edges of a deck's planks next to a transom, and the
    planks themselves, fit such a tube but stop short of the nodes or lie beside them; other
    directions are left to the wide-gate fits.
    """
    tol = params.node_axis if tol is None else tol
    slack = params.node_slack
    cos_v = np.cos(np.radians(params.vertical_deg))
    sin_level = np.sin(np.radians(params.level_tube_deg))
    ups = [g for g in fits if abs(g.direction[2]) > cos_v]
    out = []
    for f in new:
        if abs(f.direction[2]) > sin_level:
            continue
        hits = 0
        for u in ups:
            s, t, dist = closest_line_points(f.point, f.direction, u.point, u.direction)
            on_f = f.t0 - slack <= s <= f.t1 + slack
            if dist < tol and on_f and u.t0 - slack <= t <= u.t1 + slack:
                hits += 1
                if hits >= 2:
                    out.append(f)
                    break
    return out


def _meets(f: _Fit, others: list[_Fit], *, reach: float) -> bool:
    """Whether a point of ``f``'s axis (every 5 cm) comes within ``reach`` (metres, plus its
    radius) of one of the ``others``' axis segments."""
    if not others:
        return False
    a = np.array([g.point + g.t0 * g.direction for g in others])
    b = np.array([g.point + g.t1 * g.direction for g in others])
    ab = b - a
    ll = np.maximum((ab * ab).sum(1), 1e-12)
    t = np.linspace(f.t0, f.t1, max(2, int(np.ceil(f.length / 0.05)) + 1))
    p = f.point + t[:, None] * f.direction  # (k, 3)
    w = p[:, None, :] - a[None]
    s = np.clip((w * ab[None]).sum(2) / ll[None], 0.0, 1.0)
    dist = np.linalg.norm(w - s[..., None] * ab[None], axis=2)
    return bool(float(dist.min()) <= reach + f.radius)


def _collinear(f: _Fit, g: _Fit, *, max_deg: float, max_offset: float, max_overlap: float) -> bool:
    """Whether ``f`` lies on ``g``'s axis: directions within ``max_deg``, ``f``'s ends within
    ``max_offset`` (metres) of ``g``'s line, overlapping ``g`` by less than ``max_overlap``
    (metres)."""
    if abs(float(f.direction @ g.direction)) < np.cos(np.radians(max_deg)):
        return False
    ends = f.point + np.array([f.t0, f.t1])[:, None] * f.direction - g.point
    along = ends @ g.direction
    perp = ends - along[:, None] * g.direction
    if np.linalg.norm(perp, axis=1).max() > max_offset:
        return False
    # pieces of one tube follow each other; a second fit over the same stretch is no support
    overlap = min(along.max(), g.t1) - max(along.min(), g.t0)
    return bool(overlap < max_overlap)


def _split_at_uprights(
    pts: FloatArray, fits: list[_Fit], min_length: float, *, params: TubeParams
) -> list[_Fit]:
    """Horizontal and sloping fits split where an upright (within ``params.vertical_deg`` of
    vertical) crosses them within the two radii plus ``params.node_tol``, and their ends
    carried to an upright's axis as close; pieces shorter than ``min_length`` (metres) or with
    fewer than ``params.min_fit_points`` points are dropped. Uprights are kept as they are."""
    p = params
    cos_v = np.cos(np.radians(p.vertical_deg))
    ups = [f for f in fits if abs(f.direction[2]) > cos_v]
    out = [f for f in fits if abs(f.direction[2]) > cos_v]
    for f in fits:
        if abs(f.direction[2]) > cos_v:
            continue
        cuts: list[float] = []
        t0, t1 = f.t0, f.t1
        for u in ups:
            s, t, dist = closest_line_points(f.point, f.direction, u.point, u.direction)
            on_u = u.t0 - p.split_slack <= t <= u.t1 + p.split_slack
            if dist > f.radius + u.radius + p.node_tol or not on_u:
                continue
            reach = f.radius + u.radius + p.node_tol
            if abs(s - f.t0) < reach:
                t0 = s
            elif abs(s - f.t1) < reach:
                t1 = s
            elif f.t0 < s < f.t1:
                cuts.append(s)
        bounds = [t0, *sorted(cuts), t1]
        for a, b in itertools.pairwise(bounds):
            sel = (f.t_index >= a - 0.01) & (f.t_index <= b + 0.01)
            if b - a < min_length or sel.sum() < min(p.min_fit_points, len(f.index)):
                continue
            out.append(
                _Fit(
                    point=f.point,
                    direction=f.direction,
                    radius=f.radius,
                    t0=float(a),
                    t1=float(b),
                    rms=f.rms,
                    straightness=f.straightness,
                    index=f.index[sel],
                    t_index=f.t_index[sel],
                    n_slices=max(1, round(f.n_slices * (b - a) / max(f.length, 1e-9))),
                    n_valid=max(1, round(f.n_valid * (b - a) / max(f.length, 1e-9))),
                )
            )
    return out
