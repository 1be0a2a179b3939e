"""Members by projection along the scan's dominant axes (step 6 of
:func:`scaffscan.detect.detect_tubes`): a ring kernel over the projected counts, its peaks cut into
runs along the axis."""

from __future__ import annotations

import numpy as np

from scaffscan.detect._tube_base import _Fit, _Line
from scaffscan.detect._tube_params import TubeParams
from scaffscan.geometry._batched import concat_ranges
from scaffscan.typing import FloatArray

__all__ = ["_projection_lines"]


def _dominant_axes(fits: list[_Fit], *, params: TubeParams) -> list[FloatArray]:
    """Up to three perpendicular directions along which most tube length lies (at least
    ``params.axis_min_length`` metres of fits within ``params.axis_deg`` of each)."""
    sin_perp = np.sin(np.radians(params.axis_perp_deg))
    cos_near = np.cos(np.radians(params.axis_deg))
    d = np.array([f.direction for f in fits])
    w = np.array([f.length for f in fits])
    axes: list[FloatArray] = []
    for _ in range(3):
        ok = np.ones(len(d), dtype=bool)
        for a in axes:
            ok &= np.abs(d @ a) < sin_perp
        if not ok.any():
            break
        if len(axes) == 2:
            c = np.cross(axes[0], axes[1])
            cand = c / np.linalg.norm(c)
        else:
            cos = np.abs(d[ok] @ d[ok].T) > cos_near
            score = cos @ w[ok]
            cand = d[ok][int(np.argmax(score))]
        near = ok & (np.abs(d @ cand) > cos_near)
        if w[near].sum() < params.axis_min_length:
            break
        s = np.sign(d[near] @ cand)[:, None]
        m = (d[near] * s * w[near, None]).sum(axis=0)
        a = m / np.linalg.norm(m)
        if axes:  # orthogonalise
            for b in axes:
                a = a - (a @ b) * b
            a /= np.linalg.norm(a)
        axes.append(a)
    return axes


def _ring_kernel(r: float, s: float, cell: float) -> FloatArray:
    """A ring of radius ``r`` blurred by ``s`` minus an equal-weight disc inside it."""
    h = int(np.ceil((r + 3 * s) / cell))
    g = np.arange(-h, h + 1) * cell
    rad = np.hypot(g[:, None], g[None, :])
    ring = np.exp(-0.5 * ((rad - r) / s) ** 2)
    inner = rad < r - 2.5 * s
    k = ring.copy()
    if inner.sum() >= 4:
        k[inner] -= ring.sum() / inner.sum()
    return np.asarray(k, dtype=np.float64)


def _convolve_same(img: FloatArray, kernel: FloatArray) -> FloatArray:
    """``img`` (h, w) convolved with ``kernel`` by FFT, cropped to the shape of ``img``.

    What ``scipy.signal.fftconvolve(img, kernel, mode="same")`` computes, without importing
    ``scipy.signal`` (a second on a cold start).
    """
    from scipy import fft

    s1 = np.array(img.shape)
    full = s1 + np.array(kernel.shape) - 1
    fshape = [fft.next_fast_len(int(k), True) for k in full]
    spec = fft.rfft2(img, fshape) * fft.rfft2(kernel, fshape)
    ret = fft.irfft2(spec, fshape)
    st = (full - s1) // 2
    return np.asarray(ret[st[0] : st[0] + s1[0], st[1] : st[1] + s1[1]], dtype=np.float64)


def _projection_lines(
    pts: FloatArray,
    fits: list[_Fit],
    r_lo: float,
    r_hi: float,
    noise: float,
    min_length: float,
    *,
    params: TubeParams,
) -> list[_Line]:
    """Candidate lines along the dominant axes from ring-shaped peaks of projected counts.

    The points are projected on the plane normal to each axis; a tube along it is a ring of its
    radius there, however sparse or noisy each cross-section is. Peaks of the counts filtered by
    a ring kernel (minus its interior, so surfaces score low) become lines, cut into runs along
    the axis where the ring has points (gaps longer than ``params.proj_gap`` split).
    """
    p = params
    from scipy.ndimage import maximum_filter

    r = float(np.median([f.radius for f in fits]))
    r = float(np.clip(r, r_lo, r_hi))
    s = max(p.ring_blur_min, p.ring_blur_noise * noise)
    band = max(p.ring_band_min, p.ring_band_noise * noise)
    cell = p.proj_cell
    dens = float(np.median([len(f.index) / max(f.length, 1e-3) for f in fits]))
    min_score = max(p.peak_min_score, p.peak_density * dens * min_length)
    lines: list[_Line] = []
    for a in _dominant_axes(fits, params=p):
        ref = np.array([0.0, 0.0, 1.0]) if abs(a[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
        u = np.cross(a, ref)
        u /= np.linalg.norm(u)
        v = np.cross(a, u)
        pu, pv, pt = pts @ u, pts @ v, pts @ a
        u0, v0 = pu.min() - 0.1, pv.min() - 0.1
        iu = ((pu - u0) / cell).astype(np.int64)
        iv = ((pv - v0) / cell).astype(np.int64)
        nu, nv = int(iu.max()) + 10, int(iv.max()) + 10
        if nu * nv > 4e7:
            continue
        img = np.bincount(iu * nv + iv, minlength=nu * nv).reshape(nu, nv).astype(np.float64)
        resp = _convolve_same(img, _ring_kernel(r, s, cell))
        win = max(3, round(2 * r / cell))
        peak = (resp == maximum_filter(resp, size=win)) & (resp >= min_score)
        pi_, pj = np.nonzero(peak)
        if len(pi_) == 0:
            continue
        order = np.argsort(-resp[pi_, pj])[: p.proj_max_peaks]
        cu = u0 + (pi_[order] + 0.5) * cell
        cv = v0 + (pj[order] + 0.5) * cell
        # points in each candidate's ring band: a 2D grid lookup
        lines += _runs_along(pts, pu, pv, pt, cu, cv, a, u, v, r, band, min_length, params=p)
    return lines


def _runs_along(
    pts: FloatArray,
    pu: FloatArray,
    pv: FloatArray,
    pt: FloatArray,
    cu: FloatArray,
    cv: FloatArray,
    a: FloatArray,
    u: FloatArray,
    v: FloatArray,
    r: float,
    band: float,
    min_length: float,
    *,
    params: TubeParams,
) -> list[_Line]:
    """Lines along the axis ``a`` (3,) through the candidate centres ``(cu, cv)`` (k,) on the
    plane of ``u``, ``v`` (3,): the points (positions ``pu``, ``pv`` on it and ``pt`` along
    ``a``, (n,)) within ``band`` of each candidate's ring of radius ``r``, cut where they leave
    a gap over ``params.proj_gap``; runs of fewer than ``params.run_min_points`` points or
    shorter than ``min_length`` (metres) are dropped."""
    reach = r + band
    # candidates against the points binned in squares of the reach (sorted keys, ranges)
    u0, v0 = float(pu.min()), float(pv.min())
    iu = np.floor((pu - u0) / reach).astype(np.int64)
    iv = np.floor((pv - v0) / reach).astype(np.int64)
    nv = int(iv.max()) + 1
    nu = int(iu.max()) + 1
    pkey = iu * nv + iv
    porder = np.argsort(pkey, kind="stable")
    ukey, ustart, ucount = np.unique(pkey[porder], return_index=True, return_counts=True)
    gu = np.floor((cu - reach - u0) / reach).astype(np.int64)[:, None] + np.repeat([0, 1, 2], 3)
    gv = np.floor((cv - reach - v0) / reach).astype(np.int64)[:, None] + np.tile([0, 1, 2], 3)
    ok = (gu >= 0) & (gu < nu) & (gv >= 0) & (gv < nv)
    ckey = (gu * nv + gv)[ok]
    cown = np.repeat(np.arange(len(cu)), 9)[ok.ravel()]
    pos = np.minimum(np.searchsorted(ukey, ckey), len(ukey) - 1)
    hit = ukey[pos] == ckey
    cown, pos = cown[hit], pos[hit]
    cnt = ucount[pos]
    if cnt.sum() == 0:
        return []
    pidx = porder[concat_ranges(ustart[pos], ustart[pos] + cnt)]
    cand = np.repeat(cown, cnt)
    rad = np.hypot(pu[pidx] - cu[cand], pv[pidx] - cv[cand])
    inb = np.abs(rad - r) < band
    cand, pidx = cand[inb], pidx[inb]
    out: list[_Line] = []
    order = np.lexsort((pidx, pt[pidx], cand))
    cand, pidx = cand[order], pidx[order]
    bounds = np.flatnonzero(np.diff(cand)) + 1
    starts = np.r_[0, bounds]
    ends = np.r_[bounds, len(cand)]
    for s0, e0 in zip(starts, ends, strict=True):
        if e0 - s0 < params.run_min_points:
            continue
        t = pt[pidx[s0:e0]]
        cut = np.flatnonzero(np.diff(t) > params.proj_gap) + 1
        for ra, rb in zip(np.r_[0, cut], np.r_[cut, len(t)], strict=True):
            if rb - ra < params.run_min_points or t[rb - 1] - t[ra] < min_length:
                continue
            c = int(cand[s0])
            t0, t1 = float(t[ra]), float(t[rb - 1])
            p0 = cu[c] * u + cv[c] * v
            out.append(_Line(p0, a.copy(), t0, t1, pidx[s0 + ra : s0 + rb]))
    return out
