"""Circle fits in the plane beyond :func:`fit_circle`: many circles at once (one per group of
points), circles of a known radius (free or pinned near a point), and the arc that angles
cover. Knows nothing of scaffolds."""

from __future__ import annotations

import numpy as np

from scaffscan.geometry._batched import solve_sym3
from scaffscan.geometry._fit import Circle2D, fit_circle
from scaffscan.typing import FloatArray, IntArray

__all__ = ["arc_coverage_deg", "fit_circles", "fixed_radius_circle", "pinned_circle"]


def fit_circles(
    x: FloatArray, y: FloatArray, grp: IntArray, m: int, iters: int = 6
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Batched circle fits: centre (m, 2), radius, rms and point count (m,), per group id.

    ``x``, ``y`` (k,) are the points, ``grp`` (k,) their group ids in ``0 .. m - 1``. An
    algebraic (Kasa) fit, then up to ``iters`` Gauss-Newton steps on the geometric residual;
    the steps stop early once no group of six points or more moves by more than 1e-10 m.

    Examples
    --------
    >>> phi = np.linspace(0.0, np.pi, 8)
    >>> centre, r, rms, cnt = fit_circles(
    ...     1.0 + 0.5 * np.cos(phi), 2.0 + 0.5 * np.sin(phi), np.zeros(8, dtype=np.int64), 1
    ... )
    >>> np.round(centre, 6).tolist(), round(float(r[0]), 6), float(cnt[0])
    ([[1.0, 2.0]], 0.5, 8.0)
    """
    cnt = np.bincount(grp, minlength=m).astype(np.float64)
    c = np.maximum(cnt, 1)
    mx = np.bincount(grp, x, m) / c
    my = np.bincount(grp, y, m) / c
    u = x - mx[grp]
    v = y - my[grp]
    z = u * u + v * v

    def s(w: FloatArray) -> FloatArray:
        return np.asarray(np.bincount(grp, w, m), dtype=np.float64)

    eps = 1e-12
    s0, s1, s2 = solve_sym3(
        s(u * u) + eps, s(u * v), s(u), s(v * v) + eps, s(v), cnt + eps,
        -s(z * u), -s(z * v), -s(z),
    )  # fmt: skip
    cx, cy = -s0 / 2, -s1 / 2
    r = np.sqrt(np.maximum(cx * cx + cy * cy - s2, 1e-12))
    big = cnt >= 6
    for _ in range(iters):
        du = u - cx[grp]
        dv = v - cy[grp]
        dist = np.maximum(np.hypot(du, dv), 1e-12)
        j0, j1 = -du / dist, -dv / dist
        res = dist - r[grp]
        sj0, sj1 = s(j0), s(j1)
        e0, e1, e2 = solve_sym3(
            s(j0 * j0) + eps, s(j0 * j1), -sj0, s(j1 * j1) + eps, -sj1, cnt + eps,
            s(j0 * res), s(j1 * res), -s(res),
        )  # fmt: skip
        cx, cy, r = cx - e0, cy - e1, r - e2
        if not big.any() or np.abs(np.stack([e0[big], e1[big], e2[big]])).max() < 1e-10:
            break
    du = u - cx[grp]
    dv = v - cy[grp]
    res = np.hypot(du, dv) - r[grp]
    rms = np.sqrt(np.bincount(grp, res * res, m) / c)
    centre = np.stack([cx + mx, cy + my], axis=1)
    return centre, r, rms, cnt


def pinned_circle(
    xy: FloatArray,
    pin: FloatArray,
    r: float,
    tol: float,
    *,
    reach: float,
    least: int,
    step: float = 0.0005,
) -> FloatArray | None:
    """Centre (2,) of a circle of radius ``r`` near ``pin`` (2,) through the points ``xy``
    (m, 2): of the centres within ``reach`` of the pin (a grid of ``step``), the one most
    points lie on (within ``tol`` of the circle; the nearest to the pin among equals); None
    with fewer than ``least`` on it. Metres throughout.

    Examples
    --------
    >>> phi = np.linspace(0.0, np.pi, 20)
    >>> xy = np.column_stack([0.001 + 0.02 * np.cos(phi), 0.02 * np.sin(phi)])
    >>> c = pinned_circle(xy, np.zeros(2), 0.02, 0.0002, reach=0.003, least=15)
    >>> np.round(c, 6).tolist()
    [0.001, 0.0]
    """
    g = np.arange(-reach, reach + 1e-9, step)
    off = np.stack(np.meshgrid(g, g, indexing="ij"), axis=-1).reshape(-1, 2)
    off = off[np.linalg.norm(off, axis=1) <= reach + 1e-9]
    d = np.linalg.norm(xy[None, :, :] - (pin + off)[:, None, :], axis=2)
    votes = (np.abs(d - r) < tol).sum(axis=1)
    best = int(np.lexsort((np.linalg.norm(off, axis=1), -votes))[0])
    if votes[best] < least:
        return None
    return np.asarray(pin + off[best])


def fixed_radius_circle(
    xy: FloatArray,
    r: float,
    iters: int = 15,
    *,
    start: FloatArray | None = None,
    huber: float = 0.003,
) -> FloatArray | None:
    """Centre (2,) of a circle of radius ``r`` through the points ``xy`` (m, 2): Gauss-Newton
    with Huber weights (residuals past ``huber`` metres down-weighted) on ``|p - c| - r`` from
    ``start`` or else from :func:`scaffscan.geometry.fit_circle`'s centre (from the points'
    centroid where that fit fails or is off ``r`` by more than ``r``: a line, a corner); None
    with fewer than five points.

    Examples
    --------
    >>> phi = np.linspace(0.0, np.pi, 12)
    >>> c = fixed_radius_circle(np.column_stack([np.cos(phi), 3.0 + np.sin(phi)]), 1.0)
    >>> np.round(c, 6).tolist()
    [0.0, 3.0]
    """
    if len(xy) < 5:
        return None
    if start is not None:
        c = np.asarray(start, dtype=np.float64)
    else:
        free = fit_circle(xy)
        near_r = isinstance(free, Circle2D) and abs(free.radius - r) <= r
        c = free.centre if near_r and isinstance(free, Circle2D) else xy.mean(axis=0)
    for _ in range(iters):
        v = c - xy
        dist = np.maximum(np.linalg.norm(v, axis=1), 1e-9)
        res = dist - r
        w = np.minimum(1.0, huber / np.maximum(np.abs(res), 1e-12))
        J = v / dist[:, None]
        step, *_ = np.linalg.lstsq(J * w[:, None] ** 0.5, -res * w**0.5, rcond=None)
        c = c + step
        if np.linalg.norm(step) < 1e-5:
            break
    return np.asarray(c) if np.all(np.isfinite(c)) else None


def arc_coverage_deg(ang: FloatArray) -> float:
    """Arc (degrees) covered by angles ``ang`` (degrees): 360 less the widest empty gap.

    Examples
    --------
    >>> arc_coverage_deg(np.array([0.0, 45.0, 90.0]))
    90.0
    """
    a = np.sort(np.mod(ang, 360.0))
    gaps = np.diff(np.r_[a, a[0] + 360.0])
    return float(360.0 - gaps.max())
