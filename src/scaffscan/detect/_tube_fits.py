"""Slicing fits (steps 3-4 of :func:`scaffscan.detect.detect_tubes`): the points gathered about
a line, iterative slicing with a circle per slice, a robust line through the slice centres,
and the choice among fits (duplicates, the scan's tube radius)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from scaffscan.detect._tube_base import _Fit, _Line
from scaffscan.detect._tube_params import TubeParams
from scaffscan.geometry import perpendicular_frame
from scaffscan.geometry._batched import concat_ranges, row_dot
from scaffscan.geometry._circle import fit_circles
from scaffscan.typing import BoolArray, FloatArray, IntArray

__all__ = ["_common_radius", "_dedupe", "_fit_all", "_gather", "_group_median", "_scan_radius"]


def _gather(
    pts: FloatArray, lines: list[_Line], radius: float, *, params: TubeParams
) -> tuple[IntArray, IntArray]:
    """(line, point) pairs with the point within ``radius`` of the line's segment (and
    ``params.end_reach`` past its ends).

    Precisely: within ``1.15 radius`` of one of the points spaced ``radius`` along the segment
    (from ``end_reach`` before its start to ``end_reach`` past its end). Both arrays (k,) are
    sorted by line, then point. The points are binned once in cubes of the reach; each
    sample's 27 surrounding cubes are looked up (sorted keys and ``searchsorted``), so no point
    is visited for a far line.
    """
    m = len(lines)
    n = len(pts)
    empty = np.zeros(0, dtype=np.int64)
    if m == 0 or n == 0:
        return empty, empty
    reach = radius * 1.15
    step = radius
    ext = params.end_reach
    t_first = np.array([ln.t0 - ext for ln in lines])
    n_samp = np.array(
        [len(np.arange(ln.t0 - ext, ln.t1 + ext + step, step)) for ln in lines], dtype=np.int64
    )
    c = np.array([ln.point for ln in lines], dtype=np.float64)
    d = np.array([ln.direction for ln in lines], dtype=np.float64)
    owner = np.repeat(np.arange(m), n_samp)
    k = np.arange(len(owner)) - np.repeat(np.cumsum(n_samp) - n_samp, n_samp)
    samp = c[owner] + (t_first[owner] + k * step)[:, None] * d[owner]
    # the cube index of every point, sorted
    lo = pts.min(axis=0)
    g = np.floor((pts - lo) / reach).astype(np.int64)
    dims = g.max(axis=0) + 1
    pkey = (g[:, 0] * dims[1] + g[:, 1]) * dims[2] + g[:, 2]
    order = np.argsort(pkey, kind="stable")
    ukey, ustart, ucount = np.unique(pkey[order], return_index=True, return_counts=True)
    # the cubes around each sample: its box of half-width ``reach`` spans 3 cubes per axis
    sg = np.floor((samp - reach - lo) / reach).astype(np.int64)
    off3 = np.stack(np.meshgrid([0, 1, 2], [0, 1, 2], [0, 1, 2], indexing="ij"), -1).reshape(-1, 3)
    cg = (sg[:, None, :] + off3[None]).reshape(-1, 3)
    inside = ((cg >= 0) & (cg < dims)).all(axis=1)
    ckey = ((cg[:, 0] * dims[1] + cg[:, 1]) * dims[2] + cg[:, 2])[inside]
    cown = np.repeat(owner, 27)[inside]
    n_cells = int(dims.prod())
    pair = np.unique(cown * n_cells + ckey)
    cown, ckey = pair // n_cells, pair % n_cells
    pos = np.minimum(np.searchsorted(ukey, ckey), len(ukey) - 1)
    hit = ukey[pos] == ckey
    cown, pos = cown[hit], pos[hit]
    cnt = ucount[pos]
    total = int(cnt.sum())
    if total == 0:
        return empty, empty
    first = np.repeat(ustart[pos] - (np.cumsum(cnt) - cnt), cnt)
    pidx = order[first + np.arange(total)]
    gidx = np.repeat(cown, cnt)
    # exact test: distance to the nearest sample (the one nearest along the line)
    q = pts[pidx] - c[gidx]
    dg = d[gidx]
    t = q[:, 0] * dg[:, 0] + q[:, 1] * dg[:, 1] + q[:, 2] * dg[:, 2]
    ks = np.clip(np.round((t - t_first[gidx]) / step), 0, n_samp[gidx] - 1)
    ts = t_first[gidx] + ks * step
    r = q - ts[:, None] * dg
    ok = (r * r).sum(axis=1) <= reach * reach
    key = np.sort(gidx[ok] * n + pidx[ok])
    return key // n, key % n


def _fit_all(
    pts: FloatArray,
    lines: list[_Line],
    r_lo: float,
    r_hi: float,
    *,
    gate0: float | None = None,
    up: FloatArray | None = None,
    pad: float | None = None,
    dedupe: bool = True,
    params: TubeParams,
) -> list[_Fit]:
    """Iterative slicing (step 3 of :func:`detect_tubes`) of every line at once.

    A line whose axis turned by less than ``params.converged_deg`` in a round (or could not be
    fitted) keeps its axis and last round's slices from then on; the others go on, for
    ``params.max_rounds`` rounds at most. ``gate0``: the first round's gate about each line
    (default the largest radius ``r_hi`` plus ``gate_wide``); ``up`` (3,): the up direction,
    for level tubes to leave out the deck on them; ``pad``: the gate past each line's radius
    estimate after the first round (default :meth:`TubeParams.gate_pad` of the slices'
    noise); ``dedupe=False`` returns every fit (duplicates included).
    """
    p = params
    gate0 = r_hi + p.gate_wide if gate0 is None else gate0
    gi, pi = _gather(pts, lines, gate0, params=p)
    if len(lines) == 0 or len(gi) == 0:
        return []
    s = _Slicing.start(pts, lines, gi, pi, gate0, r_lo, r_hi, params=p)
    for it in range(p.max_rounds):
        if _slice_round(s, it, r_lo, r_hi, up=up, pad=pad, params=p):
            break
    fits = _final_fits(s, pi, r_lo, r_hi, params=p)
    return _dedupe(fits, params=p) if dedupe else fits


@dataclass
class _Slicing:
    """The state of the iterative slicing of ``m`` lines (:func:`_fit_all`): the gathered
    points, each line's axis, range, gate and radius estimate, and its slices of its last
    round (laid out by the slice counts of round 2, fixed from then on)."""

    rel: FloatArray
    """Gathered points (k, 3), sorted by their line ``gi`` (k,)."""
    gi: IntArray
    g_start: IntArray
    """Each line's first row in ``rel`` (m,); ``g_end`` one past its last."""
    g_end: IntArray
    c: FloatArray
    """Axis points (m, 3) and unit directions ``d`` (m, 3)."""
    d: FloatArray
    t_lo: FloatArray
    """Each line's range along its axis (m,), metres from ``c``."""
    t_hi: FloatArray
    gate: FloatArray
    """Distance from the axis (m,) within which a point is sliced, metres."""
    r_est: FloatArray
    """Radius estimates (m,), metres."""
    slice_len: FloatArray
    """Slice lengths (m,), metres."""
    active: BoolArray
    """The lines still sliced (m,)."""
    noise: float = 0.0
    """The slices' noise (metres), from the first round's circles."""
    n_sl: IntArray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    """Slices per line (m,); ``off`` (m + 1,) their offsets in the slice arrays below."""
    off: IntArray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    cen: FloatArray = field(default_factory=lambda: np.zeros((0, 2)))
    """Per slice of the last round: circle centre (2,) in the axis frame, radius ``rr``, rms,
    point count ``cnt`` and whether it is ``valid``."""
    rr: FloatArray = field(default_factory=lambda: np.zeros(0))
    rms: FloatArray = field(default_factory=lambda: np.zeros(0))
    cnt: FloatArray = field(default_factory=lambda: np.zeros(0))
    valid: BoolArray = field(default_factory=lambda: np.zeros(0, dtype=bool))

    @classmethod
    def start(
        cls,
        pts: FloatArray,
        lines: list[_Line],
        gi: IntArray,
        pi: IntArray,
        gate0: float,
        r_lo: float,
        r_hi: float,
        *,
        params: TubeParams,
    ) -> _Slicing:
        """The state before the first round: the lines' axes and ranges (``end_reach`` past
        their ends), the first gate ``gate0``, the middle of the plausible radii."""
        m = len(lines)
        return cls(
            rel=pts[pi],
            gi=gi,
            g_start=np.searchsorted(gi, np.arange(m), side="left"),  # gi is sorted (_gather)
            g_end=np.searchsorted(gi, np.arange(m), side="right"),
            c=np.array([ln.point for ln in lines]),
            d=np.array([ln.direction for ln in lines]),
            t_lo=np.array([ln.t0 for ln in lines]) - params.end_reach,
            t_hi=np.array([ln.t1 for ln in lines]) + params.end_reach,
            gate=np.full(m, gate0),
            r_est=np.full(m, (r_lo + r_hi) / 2),
            slice_len=np.full(m, params.slice_length),
            active=np.ones(m, dtype=bool),
            n_sl=np.ones(m, dtype=np.int64),
            off=np.zeros(m + 1, dtype=np.int64),
        )


def _slice_round(
    s: _Slicing,
    it: int,
    r_lo: float,
    r_hi: float,
    *,
    up: FloatArray | None,
    pad: float | None,
    params: TubeParams,
) -> bool:
    """Round ``it`` of slicing the active lines of ``s``: slices, a circle per slice, a robust
    line through the valid centres, the radius and gate for the next round. True once every
    line has settled."""
    p = params
    act = np.flatnonzero(s.active)
    la, u, v, t, x, y, rad, inside = _round_points(s, act, up=up, params=p)
    if it == 0:
        # slices long enough to hold ``slice_points`` points each on sparse scans
        near_axis = inside & (rad < r_hi + p.density_reach)
        dens = np.bincount(la[near_axis], minlength=len(s.d)) / np.maximum(s.t_hi - s.t_lo, 0.05)
        s.slice_len = np.clip(
            p.slice_points / np.maximum(dens, 1e-3), p.slice_length, 4 * p.slice_length
        )
    if it <= 1:
        s.n_sl = np.maximum(np.ceil((s.t_hi - s.t_lo) / s.slice_len).astype(np.int64), 1)
        s.off = np.concatenate([[0], np.cumsum(s.n_sl)])
    n_sa = s.n_sl[act]
    off_a = np.concatenate([[0], np.cumsum(n_sa)])
    sl_len = s.slice_len[act]
    sl = np.clip(np.floor((t - s.t_lo[act][la]) / sl_len[la]).astype(np.int64), 0, n_sa[la] - 1)
    sk = off_a[la] + sl
    n_all = int(off_a[-1])
    cen_a, rr_a, rms_a, cnt_a = _slice_circles(
        x, y, sk, np.flatnonzero(inside), n_all, trim=it >= 1, noise=s.noise, params=p
    )
    if it == 0:
        ok0 = (cnt_a >= p.slice_min_points) & (rr_a > r_lo) & (rr_a < r_hi)
        s.noise = float(np.median(rms_a[ok0])) if ok0.any() else p.slice_noise_fallback
        if s.noise > p.long_slice_noise:
            s.slice_len = np.maximum(s.slice_len, 2 * p.slice_length)
            sl_len = s.slice_len[act]  # (the slice centres of this round use it too)
    rms_max = max(p.slice_rms_noise * s.noise, p.slice_rms_min)
    valid_a = (
        (cnt_a >= p.slice_min_points)
        & (rr_a > r_lo * p.slice_radius_lo)
        & (rr_a < r_hi * p.slice_radius_hi)
        & (rms_a < rms_max)
    )
    owner = np.repeat(np.arange(len(act)), n_sa)
    # 3D centres of the slices
    tmid = s.t_lo[act][owner] + (np.arange(n_all) - off_a[owner] + 0.5) * sl_len[owner]
    c3 = (
        s.c[act][owner]
        + tmid[:, None] * s.d[act][owner]
        + cen_a[:, :1] * u[owner]
        + cen_a[:, 1:] * v[owner]
    )
    ok_line, turn, disp, dr_est = _move_axes(s, act, c3, owner, rr_a, valid_a, pad=pad, params=p)
    if it == 0:
        return False
    if it == 1:
        n_tot = int(s.off[-1])
        s.cen, s.rr, s.rms = np.zeros((n_tot, 2)), np.zeros(n_tot), np.zeros(n_tot)
        s.cnt, s.valid = np.zeros(n_tot), np.zeros(n_tot, dtype=bool)
    dst = np.repeat(s.off[act] - off_a[:-1], n_sa) + np.arange(n_all)
    s.cen[dst], s.rr[dst], s.rms[dst], s.cnt[dst] = cen_a, rr_a, rms_a, cnt_a
    s.valid[dst] = valid_a
    still = (turn < p.converged_deg) & (disp < p.settled)
    settled = (still | ~ok_line) & (dr_est < p.settled)
    s.active[act[settled]] = False
    return not s.active.any()


def _round_points(
    s: _Slicing, act: IntArray, *, up: FloatArray | None, params: TubeParams
) -> tuple[IntArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray,
           BoolArray]:  # fmt: skip
    """The gathered points of the active lines ``act``, in each line's frame: their line
    (0 .. len(act) - 1), the frames ``u``, ``v`` (len(act), 3), the position along the axis
    ``t``, across it ``x``, ``y`` and the distance ``rad`` from it, metres, and which are
    ``inside`` the gate and the range (with ``up``: not above a level tube's top, the deck on
    it)."""
    ma = len(act)
    if ma == len(s.d):
        rows = np.arange(len(s.gi))
        la = s.gi
    else:
        rows = concat_ranges(s.g_start[act], s.g_end[act])
        la = np.repeat(np.arange(ma), s.g_end[act] - s.g_start[act])
    ca, da = s.c[act], s.d[act]
    u, v = perpendicular_frame(da)
    q = s.rel[rows] - ca[la]
    t = row_dot(q, da[la])
    x = row_dot(q, u[la])
    y = row_dot(q, v[la])
    rad = np.hypot(x, y)
    inside = (rad < s.gate[act][la]) & (t >= s.t_lo[act][la]) & (t <= s.t_hi[act][la])
    if up is not None:  # level tubes: what is above the tube's top is the deck on it
        w = up[None, :] - (da @ up)[:, None] * da
        wn = np.linalg.norm(w, axis=1)
        level = wn > np.cos(np.radians(params.level_tube_deg))
        w = w / np.maximum(wn, 1e-9)[:, None]
        h = row_dot(q, w[la])
        cap = s.r_est[act] - max(params.deck_cap_min, s.noise)
        inside &= ~(level[la] & (h > cap[la]))
    return la, u, v, t, x, y, rad, inside


def _slice_circles(
    x: FloatArray,
    y: FloatArray,
    sk: IntArray,
    sel: IntArray,
    n_all: int,
    *,
    trim: bool,
    noise: float,
    params: TubeParams,
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """A circle per slice (:func:`fit_circles`) of the points ``sel`` at ``x``, ``y`` in slices
    ``sk`` (``n_all`` of them): centres (n_all, 2), radii, rms and counts (n_all,). With
    ``trim`` the points off their slice's circle (``trim_*``) are left out and the circles
    fitted again: a deck or a coupler touching the tube is not the tube."""
    p = params
    cen_a, rr_a, rms_a, cnt_a = fit_circles(x[sel], y[sel], sk[sel], n_all)
    if trim:
        ks = sk[sel]
        dr = np.hypot(x[sel] - cen_a[ks, 0], y[sel] - cen_a[ks, 1]) - rr_a[ks]
        keep = np.abs(dr) < np.maximum(
            p.trim_rms * rms_a[ks], max(p.trim_min, p.trim_noise * noise)
        )
        sel = sel[keep]
        cen_a, rr_a, rms_a, cnt_a = fit_circles(x[sel], y[sel], sk[sel], n_all)
    return cen_a, rr_a, rms_a, cnt_a


def _move_axes(
    s: _Slicing,
    act: IntArray,
    c3: FloatArray,
    owner: IntArray,
    rr_a: FloatArray,
    valid_a: BoolArray,
    *,
    pad: float | None,
    params: TubeParams,
) -> tuple[BoolArray, FloatArray, FloatArray, FloatArray]:
    """The active lines ``act`` of ``s`` moved to the robust line through their valid slice
    centres ``c3`` (slices of line ``owner``), with the radius estimate (the median of the
    valid slices' radii ``rr_a``) and the gate for the next round. Returns, per active line,
    whether its line could be fitted, how far it turned (degrees) and moved across (metres),
    and how much its radius estimate changed (metres)."""
    ma = len(act)
    ca, da = s.c[act], s.d[act]
    nc, nd, ok_line = _robust_lines(c3, owner, valid_a, ma, da)
    turn = np.degrees(np.arccos(np.clip(np.abs((nd * da).sum(1)), -1, 1)))
    # radius estimate and gate for the next round
    r_new = _group_median(rr_a, owner, valid_a, ma, s.r_est[act])
    dr_est = np.abs(r_new - s.r_est[act])
    s.r_est[act] = r_new
    pad_k = params.gate_pad(s.noise) if pad is None else pad
    s.gate[act] = np.where(ok_line, r_new + pad_k, s.gate[act])
    nd = nd * np.where((nd * da).sum(1, keepdims=True) < 0, -1.0, 1.0)
    # re-centre the axis parameters so t keeps meaning
    shift = ((nc - ca) * nd).sum(1)
    disp = np.linalg.norm(nc - ca - shift[:, None] * nd, axis=1)
    moved = act[ok_line]
    s.t_lo[moved] -= shift[ok_line]
    s.t_hi[moved] -= shift[ok_line]
    s.c[moved] = nc[ok_line]
    s.d[moved] = nd[ok_line]
    return ok_line, turn, disp, dr_est


def _final_fits(
    s: _Slicing, pi: IntArray, r_lo: float, r_hi: float, *, params: TubeParams
) -> list[_Fit]:
    """The final pass of :func:`_fit_all`: per line, its inliers (``pi`` are the gathered
    points' indices), ends, residual and straightness from its consistent slices; lines with
    too few consistent slices or inliers, too small an arc, too large a residual or a radius
    out of ``[r_lo, r_hi]`` give no fit."""
    p = params
    m = len(s.d)
    c, d, gi, off, n_sl = s.c, s.d, s.gi, s.off, s.n_sl
    u, v = perpendicular_frame(d)
    q = s.rel - c[gi]
    t = row_dot(q, d[gi])
    xq = row_dot(q, u[gi])
    yq = row_dot(q, v[gi])
    rad = np.hypot(xq, yq)
    owner = np.repeat(np.arange(m), n_sl)
    tol = p.inlier_tol(s.noise)
    inl = (np.abs(rad - s.r_est[gi]) < tol) & (t >= s.t_lo[gi]) & (t <= s.t_hi[gi])
    sl = np.clip(np.floor((t - s.t_lo[gi]) / s.slice_len[gi]).astype(np.int64), 0, n_sl[gi] - 1)
    sk = off[gi] + sl
    fits: list[_Fit] = []
    consistent = s.valid & (
        np.abs(s.rr - s.r_est[owner]) < max(p.consistent_min, p.consistent_noise * s.noise)
    )
    ang = np.arctan2(yq, xq)
    abin = np.clip(((ang + np.pi) / (2 * np.pi) * 12).astype(np.int64), 0, 11)
    n_cons = np.bincount(owner[consistent], minlength=m)
    for g in np.flatnonzero(n_cons >= p.min_slices):
        rows_g = slice(off[g], off[g + 1])
        vs = np.flatnonzero(consistent[rows_g])
        a, b = vs[0], vs[-1]
        span = np.arange(s.g_start[g], s.g_end[g])
        sel = span[inl[span] & (sk[span] >= off[g] + a) & (sk[span] <= off[g] + b)]
        if len(sel) < p.min_fit_points:
            continue
        # the inliers cover an arc of at least 90 degrees (a tube, not a board's edge)
        arc = np.bincount(abin[sel], minlength=12)
        filled = arc >= max(p.arc_bin_points, p.arc_bin_share * len(sel))
        if int(filled.sum()) < p.arc_bins:
            continue
        tt = t[sel]
        t0, t1 = float(tt.min()), float(tt.max())
        nonempty = int((s.cnt[rows_g][a : b + 1] >= p.slice_nonempty).sum())
        n_valid = int(consistent[rows_g][a : b + 1].sum())
        res = rad[sel] - s.r_est[g]
        rms_g = float(np.sqrt(np.mean(res**2)))
        if n_valid < p.valid_share * max(nonempty, 1):
            continue
        if rms_g > max(p.fit_rms_noise * s.noise, p.fit_rms_min):
            continue
        if not (r_lo <= s.r_est[g] <= r_hi):
            continue
        # straightness: centres of the consistent slices from the axis
        ci = off[g] + vs
        tm = s.t_lo[g] + (vs + 0.5) * s.slice_len[g]
        cc = c[g] + tm[:, None] * d[g] + s.cen[ci, :1] * u[g] + s.cen[ci, 1:] * v[g]
        rel_c = cc - c[g]
        dev = np.linalg.norm(rel_c - np.outer(rel_c @ d[g], d[g]), axis=1)
        fits.append(
            _Fit(
                point=c[g].copy(),
                direction=d[g].copy(),
                radius=float(s.r_est[g]),
                t0=t0,
                t1=t1,
                rms=rms_g,
                straightness=float(dev.max()),
                index=pi[sel],
                t_index=tt,
                n_slices=int(b - a + 1),
                n_valid=n_valid,
            )
        )
    return fits


def _group_median(
    val: FloatArray, owner: IntArray, valid: npt.NDArray[np.bool_], m: int, default: FloatArray
) -> FloatArray:
    """Per group ``0 .. m - 1``, the median (m,) of the ``valid`` values ``val`` (k,) of group
    ``owner`` (k,); ``default`` (m,) for a group with none."""
    out = default.copy()
    idx = np.flatnonzero(valid)
    if len(idx) == 0:
        return out
    o = owner[idx]
    order = np.lexsort((val[idx], o))
    o_s, v_s = o[order], val[idx][order]
    starts = np.searchsorted(o_s, np.arange(m), side="left")
    ends = np.searchsorted(o_s, np.arange(m), side="right")
    has = ends > starts
    mid_lo = (starts + (ends - starts - 1) // 2)[has]
    mid_hi = (starts + (ends - starts) // 2)[has]
    out[has] = (v_s[mid_lo] + v_s[mid_hi]) / 2
    return out


def _robust_lines(
    c3: FloatArray, owner: IntArray, valid: npt.NDArray[np.bool_], m: int, d_prev: FloatArray
) -> tuple[FloatArray, FloatArray, npt.NDArray[np.bool_]]:
    """Per group: a line through the valid slice centres, refitted without outliers."""
    w = valid.astype(np.float64)
    c = np.zeros((m, 3))
    d = d_prev.copy()
    for _ in range(3):
        sw = np.bincount(owner, w, m)
        ok = sw >= 3
        sws = np.maximum(sw, 1)
        c = np.stack([np.bincount(owner, w * c3[:, k], m) / sws for k in range(3)], axis=1)
        q = c3 - c[owner]
        cov = np.empty((m, 3, 3))
        for a in range(3):
            for b in range(a, 3):
                cov[:, a, b] = cov[:, b, a] = np.bincount(owner, w * q[:, a] * q[:, b], m)
        cov[~ok] = np.eye(3)
        _, vec = np.linalg.eigh(cov)
        d = np.where(ok[:, None], vec[:, :, 2], d_prev)
        r = q - (q * d[owner]).sum(1, keepdims=True) * d[owner]
        dist = np.linalg.norm(r, axis=1)
        med = _group_median(dist, owner, valid, m, np.zeros(m))
        w = (valid & (dist <= np.maximum(3.0 * 1.4826 * med, 0.004)[owner])).astype(np.float64)
    sw = np.bincount(owner, w, m)
    return c, d, sw >= 3


def _dedupe(
    fits: list[_Fit], *, params: TubeParams, radius: tuple[float, float] | None = None
) -> list[_Fit]:
    """Drop a fit whose points are mostly another's (more than ``params.dedupe_share``: the
    same tube found twice).

    The fit with more points wins; with ``radius`` (the scan's tube radius and its tolerance,
    metres, from :func:`_scan_radius`), a fit of that radius wins over one off it first (a wide
    fit that took in a toe-board's foot above a ledger is dropped at the end for its radius, and
    must not hide a good fit of the same tube).
    """
    if radius is None:
        fits = sorted(fits, key=lambda f: -len(f.index))
    else:
        r_scan, tol = radius
        fits = sorted(fits, key=lambda f: (abs(f.radius - r_scan) > tol, -len(f.index)))
    if not fits:
        return fits
    owned = np.zeros(int(max(f.index.max() for f in fits)) + 1, dtype=bool)
    kept: list[_Fit] = []
    for f in fits:
        if owned[f.index].mean() > params.dedupe_share:
            continue
        kept.append(f)
        owned[f.index] = True
    return kept


def _common_radius(fits: list[_Fit], *, params: TubeParams) -> list[_Fit]:
    """Drop fits whose radius is off the scan's tube radius (a scaffold uses one tube size;
    :func:`_scan_radius`); all are kept under ``params.radius_min_fits``."""
    if len(fits) < params.radius_min_fits:
        return fits
    r_scan, tol = _scan_radius(fits, params=params)
    return [f for f in fits if abs(f.radius - r_scan) <= tol]


def _scan_radius(fits: list[_Fit], *, params: TubeParams) -> tuple[float, float]:
    """The scan's tube radius (length-weighted median over ``fits``) and the tolerance about
    it (``radius_tol``, or ``radius_tol_noise`` x the median residual where more), metres; no
    tolerance (inf) under ``radius_min_fits`` fits."""
    if len(fits) < params.radius_min_fits:
        return 0.0, float("inf")
    r = np.array([f.radius for f in fits])
    w = np.array([f.length for f in fits])
    o = np.argsort(r)
    cw = np.cumsum(w[o])
    r_scan = float(r[o][np.searchsorted(cw, cw[-1] / 2)])
    noise = float(np.median([f.rms for f in fits]))
    return r_scan, max(params.radius_tol, params.radius_tol_noise * noise)
