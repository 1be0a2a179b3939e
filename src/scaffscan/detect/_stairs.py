"""Stair flights: treads at regularly spaced heights inside a bay, one flight per lift.

Between two levels of a bay (the ground and the lifts' decks) the points in the middle of the bay
across (clear of the stringers at the sides, whose noisy fragments would pass for treads) are
fitted with a comb of ``n`` equal risers over the climb: for each ``n`` the points' phase on the
period ``climb / n`` says how sharply they gather on it, and a position holds a tread where
enough points span most of the band across. The ``n`` with the best sharpness times share of
positions held wins (multiples of the count leave every other position empty; neighbours scatter
the points off the comb), so a tread hidden from the scanner does not change the count
(``attrs["n_treads_seen"]`` says how many were seen). The treads must advance one going per
position, on a line started from a least-squares fit and from the pair of treads most others
agree with (a rail or a transom crossing a tread's window moves its midpoint far off the
flight), whichever keeps more treads. The going comes from the treads' front and
back edges (a scanner sees a tread's vertical faces best, often one only), fitted as two parallel
lines; the footprint across from the stringers, which run the whole flight. No normals are
needed: on a 15 mm-noise SLAM scan they scatter.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from scaffscan.cloud import PointCloud
from scaffscan.detect._bay_frame import _Frame
from scaffscan.detect._inputs import _check_bays, _check_cloud, _check_normals
from scaffscan.detect._param_check import check_params_type
from scaffscan.detect._stair_params import StairParams
from scaffscan.errors import InvalidInputError
from scaffscan.model import Bay, Board, Component, ComponentKind, Stair
from scaffscan.typing import BoolArray, FloatArray, IntArray

__all__ = ["detect_stairs", "fill_stairs", "stair_doubts"]


def detect_stairs(
    cloud: PointCloud,
    *,
    bays: Sequence[Bay],
    platforms: Sequence[Component] = (),
    uprights: Sequence[Component] | None = None,
    normals: Any = None,
    ground_z: float = 0.0,
    min_treads: int = 3,
    params: StairParams | None = None,
) -> list[Component]:
    """Stair flights in the bays, one per lift that has one.

    Parameters
    ----------
    cloud : PointCloud
        In the local levelled frame, metres.
    bays : sequence of Bay
        With their lifts (deck levels); a flight of lift ``i`` climbs from the level below
        (the ground for lift 1) to lift ``i``'s deck.
    platforms : sequence of Component
        Platforms found; their decks are left out of the search in their bay.
    uprights : sequence of Component, optional
        Accepted for the pipeline; the bay corners already bound the search.
    normals : array_like of shape (n, 3), optional
        Unit normals of ``cloud``; checked, not needed (the comb fit uses positions only).
    ground_z : float
        Ground level, metres.
    min_treads : int
        Fewest treads seen for a flight.
    params : StairParams, optional
        The inner thresholds (search band, comb, the flight's line, the stringers);
        ``StairParams()`` where ``None``.

    Returns
    -------
    list of Component
        Kind ``stair``, ids ``S1``, ... by bay then lift; ``Stair`` with footprint corners (foot
        ``[0, 1]``, head ``[3, 2]``), ``n_steps`` (treads), ``rise`` and ``going``; ``bay``,
        ``lift``; attrs ``n_treads_seen``, ``missing_treads`` (1-based positions on the rise
        with no tread seen), ``tread_points`` (points in each tread's window, position 1
        first), ``empty_treads`` (the missing ones whose window holds no more than a couple of
        points: nothing there), ``tread_size`` [width, depth], ``direction`` (+1 climbing along the
        bay's first side, -1 against).
    """
    xyz = _check_cloud(cloud)
    if normals is not None:
        _check_normals(normals, len(xyz))
    bays_t = _check_bays(bays)
    for p in platforms:
        if not isinstance(p, Component):
            raise InvalidInputError(f"platforms must be Components; got {type(p).__name__}")
    if int(min_treads) < 2:
        raise InvalidInputError(f"min_treads must be >= 2; got {min_treads}")
    prm = check_params_type(params, StairParams)
    found, _ = _flights(xyz, bays_t, platforms, ground_z, int(min_treads), prm)
    return [
        Component(
            f"S{i + 1}",
            ComponentKind.STAIR,
            s,
            n_points=n,
            confidence=float(
                np.clip(attrs["n_treads_seen"] / max(1, s.n_steps), prm.min_confidence, 1.0)
            ),
            bay=bay,
            lift=lift,
            attrs=attrs,
        )
        for i, (s, bay, lift, attrs, n) in enumerate(found)
    ]


def stair_doubts(
    cloud: PointCloud,
    *,
    bays: Sequence[Bay],
    platforms: Sequence[Component] = (),
    ground_z: float = 0.0,
    min_treads: int = 3,
    params: StairParams | None = None,
) -> list[dict[str, Any]]:
    """The places where points fall on a stair's comb but too few to report a flight.

    A flight with fewer than ``params.min_flight_points`` points or fewer than
    ``params.min_treads_share`` of its treads made out is no component (nothing is invented
    from a handful of points); its place is a doubt to note as ``not_observed``. Arguments
    as :func:`detect_stairs`.

    Returns
    -------
    list of dict
        ``{"bay", "lift", "n_points", "n_treads_seen", "n_steps"}`` per place, by bay then
        lift.
    """
    xyz = _check_cloud(cloud)
    bays_t = _check_bays(bays)
    for p in platforms:
        if not isinstance(p, Component):
            raise InvalidInputError(f"platforms must be Components; got {type(p).__name__}")
    prm = check_params_type(params, StairParams)
    _, weak = _flights(xyz, bays_t, platforms, ground_z, max(2, int(min_treads)), prm)
    return [
        {
            "bay": bay,
            "lift": lift,
            "n_points": n,
            "n_treads_seen": int(attrs["n_treads_seen"]),
            "n_steps": int(s.n_steps),
        }
        for s, bay, lift, attrs, n in weak
    ]


_Flight = tuple[Stair, str, int, dict[str, Any], int]
"""A flight found: its shape, bay, lift, attrs and points."""


def _flights(
    xyz: FloatArray,
    bays: tuple[Bay, ...],
    platforms: Sequence[Component],
    ground_z: float,
    min_treads: int,
    prm: StairParams,
) -> tuple[list[_Flight], list[_Flight]]:
    """The flights of every bay: those with the evidence to report, and those without."""
    decks: dict[str, list[float]] = {}
    for p in platforms:
        if p.kind is ComponentKind.PLATFORM and p.bay is not None and isinstance(p.shape, Board):
            c = p.shape.corners
            decks.setdefault(p.bay, []).extend([float(c[:, 2].min()), float(c[:, 2].max())])
    strong: list[_Flight] = []
    weak: list[_Flight] = []
    for bay in bays:
        if not bay.lifts:
            continue
        for f in _bay_flights(xyz, bay, decks.get(bay.id, []), ground_z, min_treads, prm):
            stair, attrs, n = f[0], f[3], f[4]
            need = max(min_treads, int(np.ceil(prm.min_treads_share * stair.n_steps)))
            enough = n >= prm.min_flight_points and attrs["n_treads_seen"] >= need
            (strong if enough else weak).append(f)
    return strong, weak


def _bay_flights(
    xyz: FloatArray,
    bay: Bay,
    deck_z: list[float],
    ground_z: float,
    min_treads: int,
    prm: StairParams,
) -> list[tuple[Stair, str, int, dict[str, Any], int]]:
    """The flights of one bay, one per lift that has one: shape, bay, lift, attrs, points."""
    fr = _Frame.of(bay)
    levels = [float(ground_z)] + [lf.z for lf in bay.lifts]
    gap = prm.level_gap
    inside = fr.inside(xyz, (prm.inset, prm.inset))
    inside &= (xyz[:, 2] > levels[0] + gap) & (xyz[:, 2] < levels[-1] - gap)
    for zd in deck_z:
        inside &= np.abs(xyz[:, 2] - zd) > prm.deck_clearance
    if inside.sum() < prm.min_points:
        return []
    p = xyz[inside]
    a, b = fr.local(p)
    z = p[:, 2]
    order = np.argsort(z, kind="stable")
    a, b, z = a[order], b[order], z[order]
    # the central band across the bay: the treads, never the stringers at the sides
    b_lo, b_hi = prm.band
    band = (b > b_lo * fr.width) & (b < b_hi * fr.width)
    out = []
    for k in range(1, len(levels)):
        lo, hi = levels[k - 1], levels[k]
        i0, i1 = np.searchsorted(z, [lo + gap, hi - gap])
        sel = np.flatnonzero(band[i0:i1]) + i0
        if len(sel) < prm.min_points:
            continue
        band_width = (b_hi - b_lo) * fr.width
        comb = _comb(a[sel], b[sel], z[sel], lo, hi, band_width=band_width, prm=prm)
        if comb is None:
            continue
        flight = _flight(comb, lo, hi, min_treads, prm)
        if flight is None:
            continue
        stair_t, attrs, n = flight
        foot_a, head_a = attrs.pop("_foot_a"), attrs.pop("_head_a")
        windows = attrs.pop("_windows")
        b0, b1 = _across(
            a[i0:i1],
            b[i0:i1],
            z[i0:i1],
            (foot_a, head_a, lo, hi),
            fr.width,
            fallback=_tread_ends(a[sel], b[sel], z[sel], windows, prm),
            prm=prm,
        )

        def pt(aa: float, bb: float, zz: float) -> FloatArray:
            return np.asarray(fr.origin + aa * fr.u + bb * fr.v + np.array([0.0, 0.0, zz]))

        corners = np.stack(
            [pt(foot_a, b0, lo), pt(foot_a, b1, lo), pt(head_a, b1, hi), pt(head_a, b0, hi)]
        )
        stair = Stair(corners, n_steps=stair_t.n_steps, rise=stair_t.rise, going=stair_t.going)
        attrs["tread_size"][0] = round(b1 - b0, 4)
        out.append((stair, bay.id, bay.lifts[k - 1].lift, attrs, n))
    return out


@dataclass(frozen=True)
class _Comb:
    """The best comb of tread heights between two levels: ``n_risers``, the heights ``zc`` (the
    centre of each tread's points, positions ``1 .. n_risers - 1``), the half window ``hw``, and
    per position: ``count``, ``seen`` (a tread there), ``a_mid``, ``a_span``, ``b_span``."""

    n_risers: int
    zc: FloatArray
    hw: float
    count: IntArray
    seen: BoolArray
    a_mid: FloatArray
    a_span: FloatArray
    b_span: FloatArray
    score: float


def _comb(
    a: FloatArray,
    b: FloatArray,
    z: FloatArray,
    lo: float,
    hi: float,
    *,
    band_width: float,
    prm: StairParams,
) -> _Comb | None:
    """Fit the treads as a comb in height: ``n`` equal risers between the two levels.

    ``z`` is sorted. For each ``n`` the points' phase on the period ``(hi - lo) / n`` gives the
    comb's offset and how sharply the points gather on it; a position holds a tread when enough
    points are there and they span most of the band across (a stringer fragment is narrow). The
    score is the sharpness times the share of positions that hold a tread, so the multiples of the
    true count (every other position empty) and its neighbours (points off the comb) lose.
    """
    climb = hi - lo
    best: _Comb | None = None
    n_lo = max(2, int(np.ceil(climb / prm.max_rise)))
    n_hi = max(n_lo, int(np.floor(climb / prm.min_rise)))
    for n in range(n_lo, n_hi + 1):
        r = climb / n
        ph = np.exp(2j * np.pi * (z - lo) / r)
        m = complex(ph.mean())
        sharp = abs(m)
        delta = float(np.angle(m)) / (2 * np.pi) * r  # offset of the treads' centres
        if delta > prm.centre_share * r:
            delta -= r  # the centre lies below the tread's top (at a multiple of r)
        hw = min(prm.window_share * r, prm.max_window)
        zc = np.asarray(lo + np.arange(1, n) * r + delta, dtype=np.float64)
        s0 = np.searchsorted(z, zc - hw)
        s1 = np.searchsorted(z, zc + hw)
        count = (s1 - s0).astype(np.int64)
        a_mid = np.full(n - 1, np.nan)
        a_span = np.zeros(n - 1)
        b_span = np.zeros(n - 1)
        for j in range(n - 1):
            if count[j] >= prm.min_tread_points:
                qa = np.percentile(a[s0[j] : s1[j]], [1, 99])
                qb = np.percentile(b[s0[j] : s1[j]], [2, 98])
                a_mid[j] = (qa[0] + qa[1]) / 2
                a_span[j] = qa[1] - qa[0]
                b_span[j] = qb[1] - qb[0]
        ref = float(np.percentile(count, prm.ref_percentile)) if len(count) else 0.0
        enough = count >= max(prm.min_tread_points, prm.min_share * ref)
        seen = enough & (b_span >= prm.min_span * band_width)
        score = sharp * float(seen.mean())
        if best is None or score > best.score:
            best = _Comb(
                n_risers=n,
                zc=zc,
                hw=hw,
                count=count,
                seen=seen,
                a_mid=a_mid,
                a_span=a_span,
                b_span=b_span,
                score=score,
            )
    return best


def _flight(
    comb: _Comb, lo: float, hi: float, min_treads: int, prm: StairParams
) -> tuple[Stair, dict[str, Any], int] | None:
    """The flight on a comb: its treads must advance by one going per position."""
    seen = comb.seen
    if int(seen.sum()) < min_treads:
        return None
    k = np.arange(1, comb.n_risers, dtype=np.float64)
    ks, am = k[seen], comb.a_mid[seen]
    # from a least-squares start and from the pair of treads most others agree with (a member
    # crossing a tread's window throws the least-squares start off); more treads win, the first
    # on a tie
    starts = (np.polyfit(ks, am, 1), _pitch_line(ks, am, prm))
    fits = [_refit(ks, am, s, max(2, min_treads), prm) for s in starts if s is not None]
    kept = [f for f in fits if f is not None]
    if not kept:
        return None
    line, ok = max(kept, key=lambda f: int(f[1].sum()))
    going_signed, foot, depth = _edges(
        ks[ok], comb.a_mid[seen][ok], comb.a_span[seen][ok], line, prm
    )
    # a tread spans most of a going along the flight; a person or a post does not advance
    spans = comb.a_span[seen][ok]
    if float(np.median(spans)) < prm.min_tread_span * abs(going_signed):
        return None
    n_risers = comb.n_risers
    n_steps = n_risers - 1
    head = foot + n_risers * going_signed
    positions = [int(v) for v in ks[ok]]
    attrs: dict[str, Any] = {
        "n_treads_seen": len(positions),
        "missing_treads": [i for i in range(1, n_steps + 1) if i not in positions],
        "tread_points": [int(v) for v in comb.count[:n_steps]],
        "empty_treads": [
            i
            for i in range(1, n_steps + 1)
            if i not in positions and int(comb.count[i - 1]) <= prm.empty
        ],
        "tread_size": [0.0, round(depth, 4)],
        "direction": 1 if going_signed > 0 else -1,
        "_foot_a": foot,
        "_head_a": head,
        "_windows": [
            (
                float(comb.zc[i - 1] - comb.hw),
                float(comb.zc[i - 1] + comb.hw),
                float(comb.a_mid[i - 1]),
            )
            for i in positions
        ],
    }
    dummy = np.array([[0, 0, 0], [0, 1, 0], [1, 1, 1], [1, 0, 1]], dtype=np.float64)
    stair = Stair(dummy, n_steps=n_steps, rise=(hi - lo) / n_risers, going=abs(going_signed))
    n_pts = int(comb.count[seen][ok].sum())
    return stair, attrs, n_pts


def _refit(
    k: FloatArray, mid: FloatArray, line: FloatArray, need: int, prm: StairParams
) -> tuple[FloatArray, BoolArray] | None:
    """Refit the treads' line from ``line`` on the treads near it: the line and those treads,
    ``None`` where fewer than ``need`` stay or the line climbs less than a going."""
    for _ in range(3):  # a tread half seen (its nosing alone) is off its centre: refit without
        resid = np.abs(mid - np.polyval(line, k))
        ok = resid < max(prm.line_tol, prm.line_tol_share * abs(float(line[0])))
        if ok.sum() < need:
            return None
        line = np.polyfit(k[ok], mid[ok], 1)
    if abs(float(line[0])) < prm.min_going:
        return None
    return line, ok


def _pitch_line(k: FloatArray, mid: FloatArray, prm: StairParams) -> FloatArray | None:
    """The treads' line ``mid = going * k + foot`` through the pair of treads most others agree
    with (within 3 cm or 30 % of a going), ``None`` where no pair climbs a going.

    A member crossing the bay at a tread's height (an end guardrail, a transom) widens that
    tread's window along the bay and moves its midpoint far off the flight; a least-squares
    start would follow those windows and lose the treads that are right.
    """
    i, j = np.triu_indices(len(k), 1)
    g = (mid[j] - mid[i]) / (k[j] - k[i])
    c = mid[i] - g * k[i]
    climbs = np.abs(g) >= prm.min_going
    if not climbs.any():
        return None
    g, c = g[climbs], c[climbs]
    resid = np.abs(mid[None, :] - g[:, None] * k[None, :] - c[:, None])  # (n_pairs, n_treads)
    ok = resid < np.maximum(prm.line_tol, prm.line_tol_share * np.abs(g))[:, None]
    n_ok = ok.sum(axis=1)
    cost = np.where(ok, resid, 0.0).sum(axis=1)
    best = int(np.lexsort((cost, -n_ok))[0])
    return np.array([g[best], c[best]])


def _edges(
    k: FloatArray, mid: FloatArray, span: FloatArray, line: FloatArray, prm: StairParams
) -> tuple[float, float, float]:
    """The going (signed), the foot and the tread depth from the treads' front and back edges.

    Both edges advance one going per tread; a scanner sees a tread's vertical faces best, and
    often one only, so the midpoints mislead. For each going on a fine grid the edges, less the
    going times their position, gather at two offsets (the front and the back); the going that
    gathers most of them into two 3 cm bins wins, and a least-squares fit of two parallel
    lines to the edges near those offsets refines it.
    """
    e = np.concatenate([mid - span / 2, mid + span / 2])
    kk = np.concatenate([k, k])
    g0 = float(line[0])
    g_lo, g_hi = prm.going_search
    gs = np.sign(g0) * np.arange(g_lo * abs(g0), g_hi * abs(g0), prm.going_step)
    win, half = prm.edge_bin, prm.edge_bin / 2
    u = e[None, :] - gs[:, None] * kk[None, :]  # (n_g, n_e)
    best = (-1, g0, 0.0, 0.0)
    for gi, uu in zip(gs, u, strict=True):
        # two-peak score: the densest 3 cm window, then the densest one at least 40 % of a
        # going away from it
        srt = np.sort(uu)
        cnt = np.searchsorted(srt, srt + win, side="right") - np.arange(len(srt))
        p1 = int(np.argmax(cnt))
        far = np.abs(srt - srt[p1] - half) > prm.edge_separation * abs(gi)
        p2 = int(np.argmax(np.where(far, cnt, -1)))
        score = int(cnt[p1] + (cnt[p2] if far[p2] else 0))
        if score > best[0]:
            lo_c, hi_c = sorted((float(srt[p1]) + half, float(srt[p2]) + half))
            best = (score, float(gi), lo_c, hi_c)
    _, g, c0, c1 = best
    c = np.array([c0, c1])
    for _ in range(2):
        r = e[:, None] - g * kk[:, None] - c[None, :]
        side = np.argmin(np.abs(r), axis=1)
        keep = np.abs(r[np.arange(len(e)), side]) < max(prm.edge_tol, prm.edge_tol_share * abs(g))
        if (keep & (side == 0)).sum() < 1 or (keep & (side == 1)).sum() < 1 or keep.sum() < 3:
            break
        x = np.stack([kk, side == 0, side == 1], axis=1).astype(np.float64)[keep]
        sol = np.linalg.lstsq(x, e[keep], rcond=None)[0]
        g, c = float(sol[0]), np.asarray(sol[1:])
    if abs(c[1] - c[0]) > abs(g):  # one edge seen only: the treads' points centre the flight
        return float(line[0]), float(line[1]), float(np.median(span))
    return g, float(c.mean()), float(abs(c[1] - c[0]))


def _tread_ends(
    a: FloatArray,
    b: FloatArray,
    z: FloatArray,
    windows: list[tuple[float, float, float]],
    prm: StairParams,
) -> tuple[float, float]:
    """The treads' ends across the bay (points in their windows, ``z`` sorted)."""
    parts = []
    for z0, z1, am in windows:
        s0, s1 = np.searchsorted(z, [z0, z1])
        parts.append(b[s0:s1][np.abs(a[s0:s1] - am) < prm.tread_reach])
    bb = np.concatenate(parts)
    q0, q1 = np.percentile(bb, [1, 99]) if len(bb) else (0.0, 0.0)
    return float(q0), float(q1)


def _across(
    a: FloatArray,
    b: FloatArray,
    z: FloatArray,
    span: tuple[float, float, float, float],
    width: float,
    fallback: tuple[float, float],
    prm: StairParams,
) -> tuple[float, float]:
    """The flight's extent across the bay, ``(b0, b1)``: the stringers' outer faces.

    Points in a slab along the flight's pitch line (``span`` = foot and head along the bay, foot
    and head heights), away from the levels, are binned across the bay in 1 cm columns. A stringer
    runs the whole flight: in each half of the bay the column seen along most of the flight is
    one, and its outer edge is where the count falls below half the stringer's peak (a rail or
    a ledger on the bay's edge crosses the slab over a short stretch only). ``fallback`` where a
    stringer is not seen.
    """
    foot, head, z_foot, z_head = span
    t = (a - foot) / (head - foot)
    zl = z_foot + t * (z_head - z_foot)
    t_lo, t_hi = prm.slab_span
    col = prm.column
    m = (t > t_lo) & (t < t_hi) & (np.abs(z - zl) < prm.slab_half_height) & (b > 0.0) & (b < width)
    n_b = max(2, int(np.ceil(width / col)))
    n_t = prm.n_slab_steps
    jb = np.clip((b[m] / col).astype(np.int64), 0, n_b - 1)
    jt = np.clip(((t[m] - t_lo) / prm.slab_step).astype(np.int64), 0, n_t - 1)
    count = np.bincount(jb, minlength=n_b)
    cells = np.zeros((n_b, n_t), dtype=bool)
    cells[jb, jt] = True
    cover = cells.mean(axis=1)
    out = list(fallback)
    half = n_b // 2
    for side, (s0, s1) in enumerate(((0, half), (half, n_b))):
        cov = cover[s0:s1]
        if len(cov) == 0 or cov.max() < prm.min_stringer_cover:
            continue
        strong = np.flatnonzero(cov >= prm.strong_share * cov.max()) + s0
        peak = int(strong[np.argmax(count[strong])])
        thr = prm.edge_drop * count[peak]
        j = peak
        if side == 0:
            while j > 0 and count[j - 1] >= thr:
                j -= 1
            out[0] = j * col
        else:
            while j < n_b - 1 and count[j + 1] >= thr:
                j += 1
            out[1] = (j + 1) * col
    return out[0], out[1]


def fill_stairs(bays: Sequence[Bay], stairs: Sequence[Component]) -> tuple[Bay, ...]:
    """Bays whose ``stair`` names the first flight (lowest lift) found in them (else ``None``)."""
    first: dict[str, tuple[int, str]] = {}
    for s in stairs:
        if s.kind is ComponentKind.STAIR and s.bay is not None:
            key = (s.lift if s.lift is not None else 0, s.id)
            if s.bay not in first or key < first[s.bay]:
                first[s.bay] = key
    return tuple(
        replace(b, stair=first[b.id][1] if b.id in first else None) for b in _check_bays(bays)
    )
