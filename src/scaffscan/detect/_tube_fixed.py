"""Fixed-radius axis fits for noisy scans: the scan's tube noise, robust (Huber) Gauss-Newton
fits of ``|distance - r|``, strips fitted as their centre line (step 7 of
:func:`scaffscan.detect.detect_tubes`)."""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

from scaffscan.detect._tube_base import _Fit, _Line
from scaffscan.detect._tube_fits import _dedupe, _gather, _group_median
from scaffscan.detect._tube_params import TubeParams
from scaffscan.geometry import perpendicular_frame
from scaffscan.typing import BoolArray, FloatArray, IntArray

__all__ = ["_fit_fixed", "_tube_noise"]


def _tube_noise(pts: FloatArray, lines: list[_Line], r: float, *, params: TubeParams) -> float:
    """Radial noise of the scan on its tubes, metres, from fixed-radius fits of ``lines``.

    The lines longer than ``params.noise_line_length`` are fitted with a first guess of the
    noise (``noise_guess``), then again with the noise found: the median over lines of 1.4826 x
    the median absolute radial residual of the points near each axis.
    """
    p = params
    long = [ln for ln in lines if ln.t1 - ln.t0 > p.noise_line_length]
    if len(long) < p.noise_min_lines:
        return p.noise_fallback
    noise = p.noise_guess
    for _ in range(2):
        c, d, t_lo, t_hi, gi, pi, flat, _ray = _refine_fixed(
            pts, long, r, noise, up=None, iters=p.noise_iters, params=p
        )
        u, v = perpendicular_frame(d)
        q = pts[pi] - c[gi]
        t = (q * d[gi]).sum(1)
        rho = np.hypot((q * u[gi]).sum(1), (q * v[gi]).sum(1))
        ok = (t >= t_lo[gi]) & (t <= t_hi[gi]) & (rho < r + p.gate_pad(noise))
        res = np.where(flat[gi], rho, np.abs(rho - r))  # strips: the spread about their line
        mad = _group_median(res, gi, ok, len(long), np.full(len(long), np.nan))
        cnt = np.bincount(gi[ok], minlength=len(long))
        good = (cnt >= p.noise_min_points) & np.isfinite(mad)
        if (good & ~flat).sum() >= p.noise_min_lines:
            good &= ~flat
        if good.sum() < p.noise_min_lines:
            return p.noise_fallback
        noise = float(max(1.4826 * np.median(mad[good]), p.noise_min))
    return noise


def _runs(
    t: FloatArray, gap: float, *, params: TubeParams
) -> tuple[float, float, npt.NDArray[np.bool_]]:
    """The main run of sorted-able values ``t``: ends where isolated points past a gap are cut.

    From each end, a group of points separated from the rest by more than ``gap`` is dropped
    while it holds less than ``params.end_group_share`` of the points (and fewer than
    ``end_group_max``; always with fewer than ``end_group_min``). Returns (t0, t1, kept).
    """
    order = np.argsort(t)
    ts = t[order]
    n = len(ts)
    cut = np.flatnonzero(np.diff(ts) > gap) + 1
    lo, hi = 0, n
    small = max(params.end_group_min, min(params.end_group_max, int(params.end_group_share * n)))
    for c in cut:  # from the low end
        if c - lo < small:
            lo = int(c)
        else:
            break
    for c in cut[::-1]:
        if hi - c < small and c > lo:
            hi = int(c)
        else:
            break
    keep = np.zeros(n, dtype=bool)
    keep[order[lo:hi]] = True
    return float(ts[lo]), float(ts[hi - 1]), keep


def _fit_fixed(
    pts: FloatArray,
    lines: list[_Line],
    r: float,
    noise: float,
    *,
    up: FloatArray | None = None,
    away: FloatArray | None = None,
    strips_only: bool = False,
    params: TubeParams,
) -> list[_Fit]:
    """Cylinder axes of radius ``r`` for noisy scans: robust (Huber) fits of |distance - r|.

    Every line is refined at once: the four axis parameters (offset and tilt in the plane normal
    to the axis, about the middle of the segment) by iteratively reweighted Gauss-Newton on the
    radial residuals of the points within ``r`` plus :meth:`TubeParams.gate_pad` of the axis;
    the radius is fixed. A fit is kept when its inliers (``|distance - r|`` within
    :meth:`TubeParams.inlier_tol`) are most of the gathered points (``fixed_inlier_share``),
    its shell is mostly empty, and its residual is close to the noise (``fixed_rms_*``; a
    strip's spread, ``strip_*``). Ends from the inliers' extent, isolated points past a gap ignored.
    With ``away`` (unit (3,), the direction away from the scanner: -y in the levelled frame), a
    strip's centre line (the visible surface) is moved back by ``r`` (see :func:`_strip_shift`).
    """
    if not lines:
        return []
    p = params
    gate = r + p.gate_pad(noise)
    m = len(lines)
    c, d, t_lo, t_hi, gi, pi, flat, ray = _refine_fixed(
        pts, lines, r, noise, up=up, iters=p.fixed_iters, params=p
    )
    rel = pts[pi]
    # final pass
    u, v = perpendicular_frame(d)
    q = rel - c[gi]
    t = (q * d[gi]).sum(1)
    x = (q * u[gi]).sum(1)
    y = (q * v[gi]).sum(1)
    rho = np.hypot(x, y)
    inside = (rho < gate) & (t >= t_lo[gi]) & (t <= t_hi[gi])
    if up is not None:
        inside &= ~_above_top(q, d, gi, up, r - noise, params=p)
    if flat.any():
        across = np.cross(d, ray)
        across /= np.maximum(np.linalg.norm(across, axis=1, keepdims=True), 1e-12)
        h = (q * across[gi]).sum(1)
        inside &= ~flat[gi] | (np.abs(h) < r + p.band_pad)
    e = np.where(flat[gi], 0.0, rho - r)
    inl = inside & (np.abs(e) < p.inlier_tol(noise))
    shell_m = (rho >= gate) & (rho < gate + p.shell) & (t >= t_lo[gi]) & (t <= t_hi[gi])
    if up is not None:
        shell_m &= ~_above_top(q, d, gi, up, r - noise, params=p)
    g_start = np.searchsorted(gi, np.arange(m), side="left")
    g_end = np.searchsorted(gi, np.arange(m), side="right")
    fits: list[_Fit] = []
    for k in range(m):
        span = np.arange(g_start[k], g_end[k])
        sel = span[inl[span]]
        if len(sel) < p.min_fit_points:
            continue
        if strips_only and not flat[k]:
            continue
        ins = span[inside[span]]
        if len(sel) < p.fixed_inlier_share * len(ins):
            continue
        # a tube stands free of other surfaces (but at its nodes): a board's edge does not
        shell = span[shell_m[span]]
        strip_shell = p.max_shell if strips_only else p.max_shell_strip
        if len(shell) > (strip_shell if flat[k] else p.max_shell) * len(ins):
            continue
        ck, dk, tk = c[k].copy(), d[k].copy(), t
        if flat[k]:  # the strip's spread about its centre line
            rms_k = float(np.sqrt(np.mean(rho[sel] ** 2)))
            spread = p.strip_rms * max(noise, p.noise_floor) + p.strip_rms_pad
            if rms_k > max(spread, p.strip_width):
                continue
            if away is not None and abs(float(dk[2])) < 0.7:  # level and sloping tubes
                ck = ck + _strip_shift(x[sel], y[sel], u[k], v[k], dk, away, r)
        else:
            rms_k = float(np.sqrt(np.mean(e[sel] ** 2)))
            if rms_k > p.fixed_rms_noise * max(noise, p.noise_floor) + p.fixed_rms_pad:
                continue
        ray_k = ray[k] if flat[k] else None
        fits.append(_ended_fit(ck, dk, r, rms_k, tk[sel], pi[sel], ray_k, params=p))
    return _dedupe(fits, params=p)


def _ended_fit(
    point: FloatArray,
    direction: FloatArray,
    r: float,
    rms: float,
    t: FloatArray,
    index: IntArray,
    ray: FloatArray | None,
    *,
    params: TubeParams,
) -> _Fit:
    """The fixed-radius fit of radius ``r`` along ``direction`` (3,) through ``point`` (3,) of
    the points ``index`` (k,) at ``t`` (k,) along it: its ends where isolated points past a gap
    are cut (:func:`_runs`), its valid slices those of ``params.fixed_slice`` holding a point;
    ``ray`` (3,), a strip's, made normal to the axis."""
    p = params
    dens = len(t) / max(float(t.max() - t.min()), 0.05)
    t0, t1, keep = _runs(t, max(p.run_gap_min, p.run_gap_points / dens), params=p)
    t, index = t[keep], index[keep]
    n_sl = max(1, int(np.ceil((t1 - t0) / p.fixed_slice)))
    occ = np.unique(np.clip(((t - t0) / p.fixed_slice).astype(np.int64), 0, n_sl - 1))
    ray_k = None
    if ray is not None:
        er = ray - (ray @ direction) * direction
        if float(np.linalg.norm(er)) > 0.5:
            ray_k = er / np.linalg.norm(er)
    return _Fit(
        point=point,
        direction=direction,
        radius=r,
        t0=t0,
        t1=t1,
        rms=rms,
        straightness=0.0,
        index=index,
        t_index=t,
        n_slices=n_sl,
        n_valid=len(occ),
        ray=ray_k,
    )


def _strip_shift(
    x: FloatArray,
    y: FloatArray,
    u: FloatArray,
    v: FloatArray,
    d: FloatArray,
    away: FloatArray,
    r: float,
) -> FloatArray:
    """Offset (3,) from a strip's centre line to the axis of the tube it lies on, metres.

    A strip (one beam pass) lies on the scanner's side of its tube: the axis is ``r`` behind it.
    ``away`` projected on the cross-section plane (``x``, ``y`` are the strip's points along the
    unit vectors ``u``, ``v`` normal to ``d``) gives the side; the principal axis of the strip's
    cross-section closest to it (the ray) the direction, where it agrees within 45 degrees.
    No offset where the cross-section plane is near normal to ``away``.
    """
    g = away - (away @ d) * d
    gn = float(np.linalg.norm(g))
    if gn < 0.5:
        return np.zeros(3)
    g2 = np.array([g @ u, g @ v]) / gn
    cov = np.cov(np.stack([x, y])) if len(x) > 2 else np.eye(2)
    _, vecs = np.linalg.eigh(cov)
    cos = vecs.T @ g2
    i = int(np.argmax(np.abs(cos)))
    e = vecs[:, i] * np.sign(cos[i]) if abs(cos[i]) > np.cos(np.radians(45)) else g2
    return np.asarray(r * (e[0] * u + e[1] * v), dtype=np.float64)


def _refine_fixed(
    pts: FloatArray,
    lines: list[_Line],
    r: float,
    noise: float,
    *,
    up: FloatArray | None,
    iters: int,
    params: TubeParams,
) -> tuple[
    FloatArray,
    FloatArray,
    FloatArray,
    FloatArray,
    IntArray,
    IntArray,
    npt.NDArray[np.bool_],
    FloatArray,
]:
    """Refined axes (point (m, 3) at the middle, direction (m, 3), t range), the gathered
    (line, point) pairs of the fixed-radius robust fit (see :func:`_fit_fixed`), which lines are
    strips and, per line, the ray (3,) along which a strip's cross-section is smeared (zeros
    for lines that are not strips).

    A strip's cross-section is the tube's visible arc smeared along the ray by the range noise;
    its points are gathered within ``r`` plus a few millimetres of the centre line across the
    ray (the band), so a board lying parallel beside the tube (a toe-board above an outer
    ledger, a deck's edge below it: their own smears run along the same ray) does not pull the
    line off the tube.
    """
    p = params
    gate = r + p.gate_pad(noise)
    gi, pi = _gather(pts, lines, gate + p.shell, params=p)
    m = len(lines)
    c = np.array([ln.point for ln in lines], dtype=np.float64)
    d = np.array([ln.direction for ln in lines], dtype=np.float64)
    t_lo = np.array([ln.t0 for ln in lines]) - p.end_reach
    t_hi = np.array([ln.t1 for ln in lines]) + p.end_reach
    rel = pts[pi]
    scale = max(p.huber_noise * noise, p.huber_min)

    def s(w: FloatArray) -> FloatArray:
        return np.bincount(gi, w, m).astype(np.float64)

    inside = np.zeros(len(gi), dtype=bool)
    flat = np.zeros(m, dtype=bool)
    ray = np.zeros((m, 3))
    for it in range(iters):
        u, v = perpendicular_frame(d)
        tmid = (t_lo + t_hi) / 2
        p0 = c + tmid[:, None] * d
        q = rel - p0[gi]
        t = (q * d[gi]).sum(1)
        x = (q * u[gi]).sum(1)
        y = (q * v[gi]).sum(1)
        rho = np.maximum(np.hypot(x, y), 1e-9)
        half = (t_hi - t_lo) / 2
        inside = (rho < gate) & (np.abs(t) <= half[gi])
        if up is not None:
            inside &= ~_above_top(q, d, gi, up, r - noise, params=p)
        e = rho - r
        a_ = np.abs(e) / scale
        w = np.where(a_ <= 1.0, 1.0, 1.0 / np.maximum(a_, 1e-9)) * inside
        tn = t / np.maximum(half[gi], 0.05)  # tilt in units of the half length
        jx, jy = -x / rho, -y / rho
        j = [jx, jy, jx * tn, jy * tn]
        a = np.empty((m, 4, 4))
        for i1 in range(4):
            for i2 in range(i1, 4):
                a[:, i1, i2] = a[:, i2, i1] = s(w * j[i1] * j[i2])
        g = np.stack([s(w * j[i1] * e) for i1 in range(4)], axis=1)
        a += np.eye(4) * 1e-9
        if it == 0:
            # a cross-section flat as a strip (one beam's line, noise along the ray) holds no
            # radius: those lines are fitted as the strip's centre line instead
            flat, ray = _strip_sections(gi, m, inside, x, y, u, v, params=p)
        if flat.any():
            across = np.cross(d, ray)
            across /= np.maximum(np.linalg.norm(across, axis=1, keepdims=True), 1e-12)
            h = (q * across[gi]).sum(1)
            inside &= ~flat[gi] | (np.abs(h) < r + p.band_pad)
        step = -np.linalg.solve(a, g[:, :, None])[:, :, 0]
        step = np.clip(step, -0.02, 0.02)
        if flat.any():
            step[flat] = _line_step(x, y, tn, inside, gi, flat, m)
        hl = np.maximum(half, 0.05)[:, None]
        p0 = p0 + step[:, :1] * u + step[:, 1:2] * v
        nd = d + (step[:, 2:3] * u + step[:, 3:4] * v) / hl
        nd /= np.linalg.norm(nd, axis=1, keepdims=True)
        c, d = p0, nd
        t_lo, t_hi = -half, half
        if np.abs(step).max() < 1e-5:
            break
    return c, d, t_lo, t_hi, gi, pi, flat, ray


def _strip_sections(
    gi: IntArray,
    m: int,
    inside: BoolArray,
    x: FloatArray,
    y: FloatArray,
    u: FloatArray,
    v: FloatArray,
    *,
    params: TubeParams,
) -> tuple[BoolArray, FloatArray]:
    """Which of the ``m`` lines have a cross-section flat as a strip: the smaller spread of
    their ``inside`` points (at ``x``, ``y`` along the frames ``u``, ``v`` (m, 3); ``gi`` their
    line) under ``params.flat_ratio`` of the larger; and per line the direction of the larger
    spread, the ray (m, 3; zeros for lines that are not strips)."""

    def s(w: npt.NDArray[Any]) -> FloatArray:
        return np.bincount(gi, w, m).astype(np.float64)

    sw = np.maximum(s(inside * 1.0), 1.0)
    mx, my = s(inside * x) / sw, s(inside * y) / sw
    cxx = s(inside * x * x) / sw - mx * mx
    cyy = s(inside * y * y) / sw - my * my
    cxy = s(inside * x * y) / sw - mx * my
    tr, det = cxx + cyy, cxx * cyy - cxy * cxy
    disc = np.sqrt(np.maximum(tr * tr / 4 - det, 0.0))
    flat = (tr / 2 - disc) < params.flat_ratio * (tr / 2 + disc)
    theta = 0.5 * np.arctan2(2 * cxy, cxx - cyy)
    ray = np.cos(theta)[:, None] * u + np.sin(theta)[:, None] * v
    ray[~flat] = 0.0
    return flat, ray


def _line_step(
    x: FloatArray,
    y: FloatArray,
    tn: FloatArray,
    inside: npt.NDArray[np.bool_],
    gi: IntArray,
    flat: npt.NDArray[np.bool_],
    m: int,
) -> FloatArray:
    """Steps (n_flat, 4) moving flat lines to the least-squares line of their inside points.

    Offsets and tilts solve ``x = a + alpha tn`` and ``y = b + beta tn`` per line.
    """
    w = inside & flat[gi]

    def s(v: FloatArray) -> FloatArray:
        return np.bincount(gi, v * w, m).astype(np.float64)

    n0, n1, n2 = s(np.ones_like(x)), s(tn), s(tn * tn)
    den = np.where(np.abs(n0 * n2 - n1 * n1) > 1e-12, n0 * n2 - n1 * n1, 1.0)
    out = np.zeros((m, 4))
    for k, val in enumerate((x, y)):
        s0, s1 = s(val), s(val * tn)
        out[:, k] = (n2 * s0 - n1 * s1) / den
        out[:, k + 2] = (n0 * s1 - n1 * s0) / den
    return np.clip(out[flat], -0.05, 0.05)


def _above_top(
    q: FloatArray, d: FloatArray, gi: IntArray, up: FloatArray, cap: float, *, params: TubeParams
) -> npt.NDArray[np.bool_]:
    """Points above the top of level tubes (within ``params.level_tube_deg``; a deck resting
    on them), per gathered point: higher over the axis than ``cap`` (metres)."""
    w = up[None, :] - (d @ up)[:, None] * d
    wn = np.linalg.norm(w, axis=1)
    level = wn > np.cos(np.radians(params.level_tube_deg))
    w = w / np.maximum(wn, 1e-9)[:, None]
    h = (q * w[gi]).sum(1)
    return np.asarray(level[gi] & (h > cap))
