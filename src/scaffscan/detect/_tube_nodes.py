"""The scaffold's nodes: uprights and the pairs a level member may join, node and lift heights,
corridors between uprights, fits joined to the frame, and horizontals split at the uprights
(steps 5 and 10 of :func:`scaffscan.detect.detect_tubes`)."""

from __future__ import annotations

import itertools
from collections.abc import Iterator

import numpy as np

from scaffscan.detect._tube_base import _T, _Fit
from scaffscan.geometry._lines import closest_line_points
from scaffscan.typing import BoolArray, FloatArray, IntArray

__all__ = [
    "_JOIN",
    "_LONG",
    "_NODE_TOL",
    "_SPARSE_SPAN",
    "_between",
    "_between_uprights",
    "_collinear",
    "_corridor",
    "_free_by_x",
    "_joined",
    "_level_member",
    "_lift_heights",
    "_meets",
    "_node_heights",
    "_shared",
    "_split_at_uprights",
    "_upright_pairs",
    "_uprights",
    "_xy_at",
]


_NODE_TOL = 0.03
_SPARSE_SPAN = (0.5, 3.2)
"""Plan distances (metres) between two uprights a level member may join: a transom to a bay."""


def _uprights(fits: list[_Fit]) -> list[_Fit]:
    """The fits within 5 degrees of vertical, 1 m or longer (+z is up)."""
    cos_v = np.cos(np.radians(5.0))
    return [f for f in fits if abs(f.direction[2]) > cos_v and f.length >= 1.0]


def _upright_pairs(
    ups: list[_Fit], fits: list[_Fit]
) -> Iterator[tuple[int, int, FloatArray, FloatArray, float, float, float]]:
    """Pairs of upright fits ``ups`` a level member may join: 0.5 to 3.2 m apart in plan, along
    or square to a level fit of ``fits`` 1 m or longer (within 3 degrees: the scaffold's grid),
    no upright between them, sharing 0.3 m of height at least. Yields ``(i, j, a, u, span, z0,
    z1)``: the indices, the plan point (2,) of the first axis, the unit plan direction (2,) to
    the second, their plan distance and the heights both span (metres)."""
    sin_h = np.sin(np.radians(3.0))
    grid = [f.direction for f in fits if abs(f.direction[2]) < sin_h and f.length >= 1.0]
    if len(ups) < 2 or not grid:
        return
    dirs = np.array(grid)[:, :2]
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    ends_z = np.array([f.point[2] + np.array([f.t0, f.t1]) * f.direction[2] for f in ups])
    lo_z, hi_z = ends_z.min(axis=1), ends_z.max(axis=1)
    for i, j in itertools.combinations(range(len(ups)), 2):
        z0, z1 = max(lo_z[i], lo_z[j]), min(hi_z[i], hi_z[j])
        if z1 - z0 < 0.3:
            continue
        zm = 0.5 * (z0 + z1)
        a, b = _xy_at(ups[i], zm), _xy_at(ups[j], zm)
        span = float(np.linalg.norm(b - a))
        if not _SPARSE_SPAN[0] <= span <= _SPARSE_SPAN[1]:
            continue
        u = (b - a) / span
        along = np.abs(dirs @ u)  # along a long level fit, or square to it
        if along.max() < np.cos(np.radians(3.0)) and along.min() > np.sin(np.radians(3.0)):
            continue
        if any(_between(_xy_at(g, zm), a, u, span, 0.1) for k, g in enumerate(ups)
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
) -> tuple[IntArray, FloatArray, FloatArray, FloatArray]:
    """The free points (:func:`_free_by_x`) within 10 cm in x of the plan segment from ``a``
    (2,) along ``u`` (2,) over ``span`` between two uprights: their indices, positions (m, 3),
    and their distance along it and across it (m,), metres."""
    b = a + span * u
    k0, k1 = np.searchsorted(fx, [min(a[0], b[0]) - 0.1, max(a[0], b[0]) + 0.1])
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
    ups: list[_Fit], fits: list[_Fit], r: float, *, reach: float = 0.15
) -> list[list[float]]:
    """Per upright fit, the heights (metres) of the level fits (1 m or longer, within 3
    degrees of level) whose axis meets its axis (within the radius plus 3 cm in plan, inside
    the fit's extent or up to ``reach`` metres past its end): the scaffold's nodes on it."""
    sin_h = np.sin(np.radians(3.0))
    levels = [f for f in fits if abs(f.direction[2]) < sin_h and f.length >= 1.0]
    out: list[list[float]] = []
    for g in ups:
        zs = []
        for f in levels:
            p = _xy_at(g, float(f.point[2]))
            d2 = f.direction[:2] / np.linalg.norm(f.direction[:2])
            v = p - f.point[:2]
            tt = float(v @ d2)
            off = abs(float(v @ np.array([-d2[1], d2[0]])))
            if off < r + 0.03 and f.t0 - reach < tt < f.t1 + reach:
                zs.append(float(f.point[2] + tt * f.direction[2]))
        out.append(zs)
    return out


def _lift_heights(nodes: list[list[float]], tol: float = 0.01) -> list[float]:
    """Heights (metres) that are nodes of two uprights or more (within ``tol``): the lifts,
    level across the scaffold, where a member may meet uprights none of whose level fits at
    that height was found."""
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


def _shared(a: list[float], b: list[float], tol: float = 0.01) -> list[float]:
    """Heights (metres) of ``a`` and ``b`` within ``tol`` of each other (each pair's mean),
    4 cm apart at least."""
    out: list[float] = []
    for za in sorted(a):
        for zb in b:
            zc = 0.5 * (za + zb)
            if abs(za - zb) < tol and all(abs(zc - o) >= 0.04 for o in out):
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


_LONG = 1.5
_JOIN = 0.10


def _joined(fits: list[_Fit], *, pieces: bool = True) -> list[_Fit]:
    """Drop short fits not joined to the frame (no point within 10 cm of a long tube's axis).

    A fit of 1.5 m or more stands on its own; a shorter one must meet a longer one at a node
    (a person's leg, a tread's nosing or a loose pole does not), or, if vertical, continue
    another vertical fit (a piece of an upright broken by occlusion: within 3 degrees, both of
    its ends within 3 cm of the other's axis, overlapping it by less than 10 cm). A vertical fit
    of 1 m or more may also meet a short fit (an end upright whose transom is all it meets).
    These two vertical rules apply with ``pieces`` only (not on noisy scans, whose pieces of
    uprights are too far off the axis to count).
    """
    long = [f for f in fits if f.length >= _LONG]
    if not long:
        return fits
    cos_v = np.cos(np.radians(5))
    vert = [f for f in fits if abs(f.direction[2]) > cos_v]
    out = []
    for f in fits:
        if f.length >= _LONG:
            out.append(f)
            continue
        upright = pieces and abs(f.direction[2]) > cos_v
        if upright and any(
            g is not f and _collinear(f, g, max_deg=3.0, max_offset=0.03) for g in vert
        ):
            out.append(f)
            continue
        pool = fits if upright and f.length >= 1.0 else long
        if _meets(f, [g for g in pool if g is not f]):
            out.append(f)
    return out


def _between_uprights(new: list[_T], fits: list[_Fit], *, tol: float = 0.02) -> list[_T]:
    """The ``new`` lines or fits that are level (within 10 degrees) and cross the axes of two
    vertical ``fits``.

    A level member found by projection with the tight gate must run from one upright to
    another (a ledger, a transom, a guardrail): its axis passes within ``tol`` (metres) of two
    upright axes between its ends (10 cm slack) and within their height. The edges of a deck's
    planks next to a transom, and the planks themselves, fit such a tube but stop short of the
    nodes or lie beside them; other directions are left to the wide-gate fits.
    """
    cos_v = np.cos(np.radians(5))
    ups = [g for g in fits if abs(g.direction[2]) > cos_v]
    out = []
    for f in new:
        if abs(f.direction[2]) > np.sin(np.radians(10)):
            continue
        hits = 0
        for u in ups:
            s, t, dist = closest_line_points(f.point, f.direction, u.point, u.direction)
            if dist < tol and f.t0 - 0.1 <= s <= f.t1 + 0.1 and u.t0 - 0.1 <= t <= u.t1 + 0.1:
                hits += 1
                if hits >= 2:
                    out.append(f)
                    break
    return out


def _meets(f: _Fit, others: list[_Fit]) -> bool:
    """Whether a point of ``f``'s axis (every 5 cm) comes within 10 cm (plus its radius) of one
    of the ``others``' axis segments."""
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
    return bool(float(dist.min()) <= _JOIN + f.radius)


def _collinear(f: _Fit, g: _Fit, *, max_deg: float, max_offset: float) -> bool:
    """Whether ``f`` lies on ``g``'s axis: directions within ``max_deg``, ``f``'s ends within
    ``max_offset`` (metres) of ``g``'s line."""
    if abs(float(f.direction @ g.direction)) < np.cos(np.radians(max_deg)):
        return False
    ends = f.point + np.array([f.t0, f.t1])[:, None] * f.direction - g.point
    along = ends @ g.direction
    perp = ends - along[:, None] * g.direction
    if np.linalg.norm(perp, axis=1).max() > max_offset:
        return False
    # pieces of one tube follow each other; a second fit over the same stretch is no support
    overlap = min(along.max(), g.t1) - max(along.min(), g.t0)
    return bool(overlap < 0.1)


def _split_at_uprights(pts: FloatArray, fits: list[_Fit], min_length: float) -> list[_Fit]:
    ups = [f for f in fits if abs(f.direction[2]) > np.cos(np.radians(5))]
    out = [f for f in fits if abs(f.direction[2]) > np.cos(np.radians(5))]
    for f in fits:
        if abs(f.direction[2]) > np.cos(np.radians(5)):
            continue
        cuts: list[float] = []
        t0, t1 = f.t0, f.t1
        for u in ups:
            s, t, dist = closest_line_points(f.point, f.direction, u.point, u.direction)
            if dist > f.radius + u.radius + _NODE_TOL or not (u.t0 - 0.05 <= t <= u.t1 + 0.05):
                continue
            reach = f.radius + u.radius + _NODE_TOL
            if abs(s - f.t0) < reach:
                t0 = s
            elif abs(s - f.t1) < reach:
                t1 = s
            elif f.t0 < s < f.t1:
                cuts.append(s)
        bounds = [t0, *sorted(cuts), t1]
        for a, b in itertools.pairwise(bounds):
            sel = (f.t_index >= a - 0.01) & (f.t_index <= b + 0.01)
            if b - a < min_length or sel.sum() < min(20, len(f.index)):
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
