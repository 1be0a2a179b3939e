"""The noisy (SLAM) path of :func:`scaffscan.detect.detect_tubes` (step 7): fixed-radius fits with a
second look, collinear pieces joined, short fits levelled, strips moved back from the sensor,
and members flush in a deck found between uprights."""

from __future__ import annotations

import dataclasses

import numpy as np

from scaffscan.detect._tube_base import _Fit, _Line
from scaffscan.detect._tube_fits import _dedupe
from scaffscan.detect._tube_fixed import _fit_fixed
from scaffscan.detect._tube_fragments import _components, _flat_surfaces, _fragments, _merge
from scaffscan.detect._tube_nodes import (
    _corridor,
    _free_by_x,
    _level_member,
    _lift_heights,
    _node_heights,
    _shared,
    _upright_pairs,
    _uprights,
)
from scaffscan.detect._tube_params import TubeParams
from scaffscan.model import TUBE_DIAMETER
from scaffscan.typing import BoolArray, FloatArray, IntArray

__all__ = ["_detect_noisy", "_face", "_flush_noisy", "_rejoined_uprights", "_sensor_z"]


def _detect_noisy(
    pts: FloatArray,
    lines: list[_Line],
    r_lo: float,
    r_hi: float,
    noise: float,
    *,
    projection: bool,
    params: TubeParams,
) -> list[_Fit]:
    """Steps 1-2 and the fixed-radius axis fit of noisy scans (SLAM), with a second look."""
    p = params
    up = np.array([0.0, 0.0, 1.0]) if projection else None
    r = float(np.clip(TUBE_DIAMETER / 2, r_lo, r_hi))
    # range noise smears a tube's cross-section along the ray into a ribbon that is planar on
    # the 3 cm sample (on dense scans): linear structure is also looked for on a coarser one
    lines = _merge(lines + _fragments(pts, voxel=p.noisy_voxel, params=p), params=p)
    # moving every strip back by the radius towards a fixed side (``away`` = -y, the levelled
    # frame's scanner side) cut the SLAM axis error but cost F1 on TLS with 15 mm noise (its
    # lift station sees tubes from inside): off; level strips along the facade are moved back
    # at the end instead, away from the sensor place their rays agree on (_behind_strips)
    away: FloatArray | None = None
    fits = _fit_fixed(pts, lines, r, noise, up=up, away=away, params=p)
    rest = np.ones(len(pts), dtype=bool)
    for f in fits:
        rest[f.index] = False
    rest &= ~_flat_surfaces(pts, params=p)[0]
    more = _fragments(pts, subset=np.flatnonzero(rest), params=p)
    if more:
        more_fits = _fit_fixed(pts, _merge(more, params=p), r, noise, up=up, away=away, params=p)
        fits = _dedupe(fits + more_fits, params=p)
    axes = [_Line(f.point, f.direction, f.t0, f.t1, f.index) for f in fits]
    if axes:
        merged = _merge(
            axes, max_deg=p.remerge_deg, max_offset=max(p.remerge_offset, noise), params=p
        )
        fits = _dedupe(
            _fit_fixed(pts, merged, r, noise, up=up, away=away, params=p) + fits, params=p
        )
    join_offset = max(p.join_offset, p.join_offset_noise * noise)
    for _ in range(p.join_rounds):  # again: pieces whose joint now passes near the longer axis
        fits = _join_collinear(pts, fits, max_offset=join_offset, params=p)
    fits = _rejoined_uprights(pts, fits, r, noise, up=up, params=p)
    if up is not None:
        fits = [_levelled(pts, f, up, params=p) for f in fits]
        place = _sensor_place(fits, params=p)
        fits = _behind_strips(fits, r, place, params=p)
        flush, askew = _flush_noisy(pts, fits, r, sensor_z=_sensor_z(place, params=p), params=p)
        fits = [f for f in fits if not any(f is g for g in askew)] + flush
    return fits


def _sensor_place(
    fits: list[_Fit], *, params: TubeParams
) -> tuple[FloatArray, list[int], FloatArray, FloatArray] | None:
    """The mobile sensor's place across the façade (y, z), where the rays of the level strips
    along the façade (x) meet (see :func:`_behind_strips`): the place (2,), the strips' indices
    in ``fits``, their middles (m, 2) and their rays' distances from the place (m,), metres;
    None with fewer than ``sensor_min_strips`` such strips (``sensor_level``,
    ``sensor_along``), rays nearly parallel or most of them (``sensor_agree``) more than
    ``sensor_near`` from it."""
    p = params
    idx: list[int] = []
    rays: list[FloatArray] = []
    for k, f in enumerate(fits):
        level = abs(f.direction[2]) < p.sensor_level
        if f.ray is not None and level and abs(f.direction[0]) > p.sensor_along:
            idx.append(k)
            rays.append(f.ray[1:])
    if len(idx) < p.sensor_min_strips:
        return None
    c = np.array([(fits[k].point + 0.5 * (fits[k].t0 + fits[k].t1) * fits[k].direction)[1:]
                  for k in idx])  # fmt: skip
    e = np.array(rays)
    e /= np.maximum(np.linalg.norm(e, axis=1, keepdims=True), 1e-12)
    n = np.stack([-e[:, 1], e[:, 0]], axis=1)  # normals of the rays in (y, z)
    w = np.array([fits[k].length for k in idx])
    sensor = c.mean(axis=0)
    for _ in range(5):
        a = (w[:, None, None] * n[:, :, None] * n[:, None, :]).sum(0)
        ev = np.linalg.eigvalsh(a)
        if ev[0] < 1e-3 * ev[1]:
            return None
        b = (w[:, None] * n * (n * c).sum(1, keepdims=True)).sum(0)
        sensor = np.linalg.solve(a, b)
        res = np.abs(((sensor - c) * n).sum(1))
        w = np.array([fits[k].length for k in idx]) / (1.0 + (res / p.sensor_near) ** 2)
    res = np.abs(((sensor - c) * n).sum(1))
    if (res <= p.sensor_near).mean() < p.sensor_agree:
        return None
    return np.asarray(sensor), idx, c, res


def _behind_strips(
    fits: list[_Fit],
    r: float,
    place: tuple[FloatArray, list[int], FloatArray, FloatArray] | None,
    *,
    params: TubeParams,
) -> list[_Fit]:
    """Level strips along the façade (x) moved back by ``r`` along their ray, away from the
    sensor: a strip is the tube's visible side, the axis lies a radius behind it.

    The sensor's place across the façade (y, z) is where the strips' rays meet
    (``place``, from :func:`_sensor_place`): a mobile scanner walks along the façade, so in the
    (y, z) plane every ray of a level tube along x points to its path. It is the robust
    least-squares meeting point of those rays (at least ``sensor_min_strips``, not all
    parallel, most passing within ``sensor_near`` of it); a strip is moved only where its ray
    passes within ``sensor_near`` of it too (strips a second scanner saw from elsewhere, such as
    a terrestrial station on a lift, keep their line), and it lies ``behind_min_dist`` from it
    at least.
    """
    if place is None:
        return fits
    sensor, idx, c, res = place
    out = list(fits)
    for j, k in enumerate(idx):
        to_sensor = sensor - c[j]
        dist = float(np.linalg.norm(to_sensor))
        if res[j] > params.sensor_near or dist < params.behind_min_dist:
            continue
        f = fits[k]
        assert f.ray is not None
        sign = 1.0 if float(f.ray[1:] @ to_sensor) > 0 else -1.0
        out[k] = dataclasses.replace(f, point=f.point - sign * r * f.ray)
    return out


def _sensor_z(
    place: tuple[FloatArray, list[int], FloatArray, FloatArray] | None, *, params: TubeParams
) -> float | None:
    """The height (metres) of the sensor's path from :func:`_sensor_place`, or None where there is
    no place or it lies among the strips that define it (within ``params.sensor_clear`` of
    one)."""
    if place is None:
        return None
    sensor, _, c, res = place
    near = res <= params.sensor_near
    if np.linalg.norm(c[near] - sensor, axis=1).min() < params.sensor_clear:
        return None
    return float(sensor[1])


def _flush_noisy(
    pts: FloatArray, fits: list[_Fit], r: float, *, sensor_z: float | None, params: TubeParams
) -> tuple[list[_Fit], list[_Fit]]:
    """Level members flush in a deck between two uprights on a noisy (SLAM) scan, and the
    ``fits`` they replace.

    A transom under a deck lies in the gap between the ends of the planks of the two bays it
    carries (its top at their top), so its points are inside the deck's smear: no linear
    fragment, and the shell of any fit is full. Its place, though, is known up to its height:
    between two uprights (pairs as in :func:`_sparse_members`), in the plane through their
    axes, at a node height both share or a lift's (:func:`_node_heights`,
    :func:`_lift_heights`), where no level fit runs along the corridor already (within
    10 cm and ``held_deg``; a fit that turns from the corridor by more than ``flush_askew_deg``
    holds it only in doubt: its points count as free there and a member found replaces it: a
    fit of a transom's bottom pulled askew by the planks' underside beside it). The free
    points (no fit holds them) of the column within half a radius of that plane, 8 cm off
    each node, are the evidence: where the member was removed the column over
    the gap is empty (measured: at most 7 points, a tenth or two of the span, on three SLAM
    sites' lifts scanned without their transoms), with it the tube's bottom (seen from
    below) or crown fills it. The densest 2 cm of the column within 7 cm of the node height
    is the band; it is a member when the band holds at least 15 points over six tenths of the
    span or more, 60 % of the column's points (within 8 cm), a fifth at least on either side
    of the plane, and the axis a radius over the band (its bottom) or under it (its crown) lies
    within 4.5 cm of the node. Which face the band is, is read from its curvature across the
    column (:func:`_face`: a bottom rises away from the plane, a crown falls); where that is
    not clear, from the sensor's path at ``sensor_z`` (a band above it is a bottom seen from
    below), and the two must not disagree; with neither, it is the face that puts the axis
    within 1.5 cm of a member of the same lift whose face was clear (a lift's members are
    level), where the other face does not, else the band is not taken. It runs from one
    upright's axis to the other. The nodes here come from level fits that stop up to 0.5 m
    short of an upright in their line (``flush_end``): a noisy ledger's fit often does.

    The thresholds above are the defaults of the ``TubeParams`` fields ``flush_*``,
    ``held_deg``, ``face_reach``, ``sparse_min``, ``sparse_cover``, ``sparse_end``.
    """
    p = params
    ups = _uprights(fits, params=p)
    owned = np.zeros(len(pts), dtype=bool)
    for f in fits:
        owned[f.index] = True
    free, fx = _free_by_x(pts, owned)
    nodes = _node_heights(ups, fits, r, reach=p.flush_end, params=p)
    lifts = _lift_heights(nodes, params=p)
    level = [f for f in fits if abs(f.direction[2]) < p.flush_level]
    out: list[_Fit] = []
    unclear: list[tuple[float, float, _Fit]] = []  # (node, band) heights and the bottom's fit
    out_holders: list[list[_Fit]] = []  # the askew fits each member replaces
    unclear_holders: list[list[_Fit]] = []
    for i, j, a, u, span, z0, z1 in _upright_pairs(ups, fits, params=p):
        col_pair = _column(pts, free, fx, a, u, span, r, params=p)
        done: list[float] = []
        for zc in _shared(nodes[i], nodes[j], params=p) + [z_ for z_ in lifts if z0 < z_ < z1]:
            if any(abs(zc - o) < p.height_sep for o in done):
                continue
            done.append(zc)  # each height once
            mid = np.array([*(a + 0.5 * span * u), zc])
            holders = [f for f in level if _held(f, mid, u, span, params=p)]
            if any(not _askew(f, u, params=p) for f in holders):
                continue
            if holders:  # askew fits only: searched with their points free
                mine = np.zeros(len(pts), dtype=bool)
                for f in fits:
                    if not any(f is h for h in holders):
                        mine[f.index] = True
                col = _column(pts, *_free_by_x(pts, mine), a, u, span, r, params=p)
            else:
                col = col_pair
            cand, t, side, z, w_side, w_z = col
            found = _flush_band(z, t, side, zc, span, params=p)
            if found is None:
                continue
            zb, band, cover = found
            face = _face(w_side, w_z - zb, r, params=p)
            if sensor_z is not None and abs(zb - sensor_z) >= p.flush_sensor:
                seen = 1 if zb > sensor_z else -1  # its bottom seen from below the band
                if face == -seen:
                    continue  # the shape and the sensor disagree
                face = seen
            point = np.array([a[0], a[1], zb + (face or 1) * r])
            hit = _level_member(point, u, r, span, z[band] - zb, cand[band], t[band], cover)
            if face == 0:
                unclear.append((zc, zb, hit))
                unclear_holders.append(holders)
            elif abs(zb + face * r - zc) <= p.flush_node:
                out.append(hit)
                out_holders.append(holders)
    for k, f in _lift_faces(out, unclear, r, params=p):
        out.append(f)
        out_holders.append(unclear_holders[k])
    members = _dedupe(out, params=p)
    replaced = [h for f, hs in zip(out, out_holders, strict=True) for h in hs
                if any(f is m for m in members)]  # fmt: skip
    return members, replaced


def _column(
    pts: FloatArray,
    free: IntArray,
    fx: FloatArray,
    a: FloatArray,
    u: FloatArray,
    span: float,
    r: float,
    *,
    params: TubeParams,
) -> tuple[IntArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    """The free points of a flush member's column between two uprights (see
    :func:`_flush_noisy`; ``free``, ``fx`` from :func:`_free_by_x`, the corridor from ``a``
    (2,) along ``u`` (2,) over ``span`` metres, radius ``r``): the column's indices, their
    positions along and across the corridor and heights, and the across offsets and heights of
    the wider band whose curvature tells the face (:func:`_face`)."""
    p = params
    cand, q, t, side = _corridor(pts, free, fx, a, u, span, params=p)
    wide = (t > p.sparse_end) & (t < span - p.sparse_end) & (np.abs(side) < p.flush_sag * r)
    col = wide & (np.abs(side) < p.flush_column * r)
    return cand[col], t[col], side[col], q[col, 2], side[wide], q[wide, 2]


def _askew(f: _Fit, u: FloatArray, *, params: TubeParams) -> bool:
    """Whether the level fit ``f`` turns from the plan direction ``u`` (2,) by more than
    ``params.flush_askew_deg``."""
    d2 = f.direction[:2]
    cos = abs(float(d2 @ u)) / max(float(np.linalg.norm(d2)), 1e-12)
    return bool(cos < np.cos(np.radians(params.flush_askew_deg)))


def _flush_band(
    z: FloatArray, t: FloatArray, side: FloatArray, zc: float, span: float, *, params: TubeParams
) -> tuple[float, BoolArray, float] | None:
    """The band of a flush member's column at node height ``zc`` (see :func:`_flush_noisy`;
    the column's points at heights ``z``, ``t`` along the corridor of ``span`` metres and
    ``side`` across it, (m,)): its height (metres), which points are in it (m,) and the
    fraction of tenths of the span it covers; None where the column holds no such band."""
    p = params
    near = np.abs(z - zc) < p.flush_column_reach
    m = (np.abs(z - zc) < p.flush_reach) & near
    if m.sum() < p.sparse_min:
        return None
    # the densest 2 cm of the column (5 mm steps), then the median height there
    lo = zc - p.flush_reach
    h = np.bincount(((z[m] - lo) / 0.005).astype(np.int64),
                    minlength=int(2 * p.flush_reach / 0.005) + 1)  # fmt: skip
    w = np.convolve(h, np.ones(4), mode="valid")
    zb = lo + 0.005 * int(np.argmax(w)) + p.flush_band
    zb = float(np.median(z[m][np.abs(z[m] - zb) < p.flush_band]))
    band = np.abs(z - zb) < p.flush_band
    n_band = int(band.sum())
    cover = np.unique(np.floor(t[band] / span * 10)).size / 10
    halves = min(int((side[band] < 0).sum()), int((side[band] >= 0).sum()))
    if n_band < max(p.sparse_min, p.flush_conc * near.sum()) or cover < p.sparse_cover:
        return None
    if halves < p.flush_half * n_band:
        return None
    return zb, band, cover


def _lift_faces(
    clear: list[_Fit], unclear: list[tuple[float, float, _Fit]], r: float, *, params: TubeParams
) -> list[tuple[int, _Fit]]:
    """The flush members whose band's face was unclear (``(node height, band height, fit)``),
    each with the face that sets its axis within ``params.flush_lift`` of a ``clear`` member's
    (a lift's members are level), where the other face does not, as ``(index into unclear,
    member)``; the others are dropped."""
    heights = [float(f.point[2]) for f in clear]
    out: list[tuple[int, _Fit]] = []
    for k, (zc, zb, hit) in enumerate(unclear):
        faces = [
            fc for fc in (1, -1)
            if abs(zb + fc * r - zc) <= params.flush_node
            and any(abs(zb + fc * r - o) < params.flush_lift for o in heights)
        ]  # fmt: skip
        if len(faces) == 1:
            out.append(
                (k, dataclasses.replace(hit, point=np.array([*hit.point[:2], zb + faces[0] * r])))
            )
    return out


def _face(side: FloatArray, dz: FloatArray, r: float, *, params: TubeParams) -> int:
    """Which face of a level tube a band of points across its column shows: +1 its bottom (the
    points rise away from the axis's plane), -1 its crown (they fall), 0 where the curvature is
    not clear (``params.flush_sag_t``) or fewer than twice ``params.sparse_min`` points are read.
    ``side`` (m,) are the points' offsets from the plane through the axis, ``dz`` (m,) their
    heights over the band's, ``r`` the radius (metres); the points within ``params.face_reach``
    of the band are read, as ``dz = c0 + c1 * (r - sqrt(r**2 - side**2)) / r`` (the tube's
    bottom: ``c1 = r``)."""
    m = np.abs(dz) < params.face_reach
    if m.sum() < 2 * params.sparse_min:
        return 0
    x = (r - np.sqrt(np.clip(r**2 - side[m] ** 2, 0.0, None))) / r
    xc = x - x.mean()
    sxx = float(xc @ xc)
    if sxx <= 0.0:
        return 0
    c1 = float(xc @ dz[m]) / sxx
    res = dz[m] - dz[m].mean() - c1 * xc
    se = float(np.sqrt(res.var() / sxx))
    if se <= 0.0 or abs(c1) < params.flush_sag_t * se:
        return 0
    return 1 if c1 > 0 else -1


def _held(f: _Fit, p: FloatArray, u: FloatArray, span: float, *, params: TubeParams) -> bool:
    """Whether the level fit ``f`` runs along plan direction ``u`` (within ``params.held_deg``)
    with its axis within ``params.flush_held`` of point ``p`` (3,), overlapping the ``span``
    about it."""
    d2 = f.direction[:2]
    if abs(float(d2 @ u)) < np.cos(np.radians(params.held_deg)) * float(np.linalg.norm(d2)):
        return False
    w = p - f.point
    tt = float(w @ f.direction)
    off = float(np.linalg.norm(w - tt * f.direction))
    half = 0.5 * span * abs(float(d2 @ u))
    return off < params.flush_held and max(f.t0, tt - half) < min(f.t1, tt + half)


def _levelled(pts: FloatArray, f: _Fit, up: FloatArray, *, params: TubeParams) -> _Fit:
    """A short noisy fit (under ``params.levelled_short``) within ``params.levelled_deg`` of
    level, made level about its middle.

    A transom or a piece of a ledger seen by a few beam passes holds too few points to set its
    slope (measured up to 12 degrees off on 0.3 to 0.7 m pieces); scaffold horizontals are
    level in the levelled frame, braces climb at 30 degrees or more.
    """
    if f.length >= params.levelled_short:
        return f
    dz = float(f.direction @ up)
    if abs(dz) > np.sin(np.radians(params.levelled_deg)) or abs(dz) < 1e-9:
        return f
    d = f.direction - dz * up
    d /= np.linalg.norm(d)
    mid = f.point + 0.5 * (f.t0 + f.t1) * f.direction
    t = (pts[f.index] - mid) @ d
    ray = None
    if f.ray is not None:
        e = f.ray - (f.ray @ d) * d
        ray = e / np.linalg.norm(e) if float(np.linalg.norm(e)) > 0.5 else None
    return _Fit(
        point=mid,
        direction=d,
        radius=f.radius,
        t0=float(t.min()),
        t1=float(t.max()),
        rms=f.rms,
        straightness=f.straightness,
        index=f.index,
        t_index=t,
        n_slices=f.n_slices,
        n_valid=f.n_valid,
        ray=ray,
    )


def _join_collinear(
    pts: FloatArray, fits: list[_Fit], *, max_offset: float, params: TubeParams
) -> list[_Fit]:
    """Join noisy fits that are pieces of one tube: collinear within ``params.join_deg``
    (``join_deg_short`` for pieces under ``join_short``), each one's ends (a short piece's
    middle) within ``max_offset`` (metres) of the other's axis, overlapping or apart by up to
    ``join_gap``.

    A joined fit's axis is the length-weighted mean of its pieces', its points their union,
    its ends the pieces' outermost ends on the new axis.
    """
    m = len(fits)
    if m < 2:
        return fits
    c = np.array([f.point for f in fits])
    d = np.array([f.direction for f in fits])
    a = c + np.array([f.t0 for f in fits])[:, None] * d
    b = c + np.array([f.t1 for f in fits])[:, None] * d
    ln_all = np.array([f.length for f in fits])
    i, j = np.triu_indices(m, 1)
    # i the longer of each pair: the shorter piece's ends are measured from its axis (a short
    # piece's own direction is poor on a noisy scan)
    sw = ln_all[j] > ln_all[i]
    i, j = np.where(sw, j, i), np.where(sw, i, j)
    par = np.abs((d[i] * d[j]).sum(1)) >= np.cos(np.radians(params.join_deg_short))

    def off(p: FloatArray, k: IntArray) -> FloatArray:
        w = p - c[k]
        return np.asarray(np.linalg.norm(w - (w * d[k]).sum(1)[:, None] * d[k], axis=1))

    short = ln_all[j] < params.join_short
    near = np.where(short, off(0.5 * (a[j] + b[j]), i), np.maximum(off(a[j], i), off(b[j], i)))
    tilt = np.degrees(np.arccos(np.clip(np.abs((d[i] * d[j]).sum(1)), 0.0, 1.0)))
    par &= (tilt <= params.join_deg) | short
    ta = np.sort(np.stack([((a[j] - c[i]) * d[i]).sum(1), ((b[j] - c[i]) * d[i]).sum(1)]), 0)
    t0i = np.array([f.t0 for f in fits])[i]
    t1i = np.array([f.t1 for f in fits])[i]
    gap = np.maximum(ta[0] - t1i, t0i - ta[1])
    ok = par & (near <= max_offset) & (gap <= params.join_gap)
    if not ok.any():
        return fits
    out: list[_Fit] = []
    for part in _components(m, i[ok], j[ok]):
        if len(part) == 1:
            out.append(fits[part[0]])
            continue
        ends = np.concatenate([a[part], b[part]])
        out.append(_joined_pieces(pts, [fits[k] for k in part], ends, params=params))
    return out


def _rejoined_uprights(
    pts: FloatArray,
    fits: list[_Fit],
    r: float,
    noise: float,
    *,
    up: FloatArray | None,
    params: TubeParams,
) -> list[_Fit]:
    """Vertical pieces of one upright that the join missed, fitted again as one.

    A joined piece's direction is the mean of its parts' and is poor on a noisy scan (measured
    on slam-basic: 1.0 and 1.3 degrees off, opposite ways, over the two 1.8 m pieces of an
    outer upright either side of a deck), so the next piece's ends fall centimetres off its axis
    and :func:`_join_collinear` keeps them apart. Vertical fits (within
    ``params.vertical_deg``) following each other up one column (within
    ``params.rejoin_deg`` of each other, the axes within ``params.rejoin_offset`` of each other
    at the gap, apart by at most ``params.join_gap``: a deck's thickness, not an unseen stretch)
    are fitted as one fixed-radius tube over their points; the fit replaces them where it runs
    from the lowest piece's foot to the highest one's head (within ``params.rejoin_end``) and
    holds ``params.rejoin_hold`` of each piece's points as inliers. Pieces farther apart stay
    apart: no length is claimed whose ends were not seen.
    """
    p = params
    cos_v = np.cos(np.radians(p.vertical_deg))
    vert = [k for k, f in enumerate(fits) if abs(f.direction[2]) > cos_v]
    if len(vert) < 2:
        return fits
    lo = {k: _end(fits[k], low=True) for k in vert}
    vert.sort(key=lambda k: float(lo[k][2]))
    done: set[int] = set()
    new: list[_Fit] = []
    for k in vert:
        if k in done:
            continue
        chain, g = [k], fits[k]
        for j in vert:
            if j in done or j in chain or lo[j][2] < lo[chain[0]][2]:
                continue
            if not _follows(g, fits[j], params=p):
                continue
            h = _refit_pieces(pts, [fits[c] for c in chain] + [fits[j]], r, noise, up, params=p)
            if h is not None:
                chain.append(j)
                g = h
        if len(chain) > 1:
            done.update(chain)
            new.append(g)
    if not new:
        return fits
    return [f for k, f in enumerate(fits) if k not in done] + new


def _end(f: _Fit, *, low: bool) -> FloatArray:
    """The lower (``low``) or the upper end (3,) of a vertical fit."""
    a, b = f.point + f.t0 * f.direction, f.point + f.t1 * f.direction
    return a if (a[2] < b[2]) == low else b


def _follows(f: _Fit, g: _Fit, *, params: TubeParams) -> bool:
    """Whether the vertical fit ``g`` continues ``f`` up its column: within
    ``params.rejoin_deg``, the two axes within ``params.rejoin_offset`` of each other at the
    middle of the gap, ``g``'s foot at most ``params.join_gap`` above ``f``'s head and not
    below ``f``'s foot."""
    if abs(float(f.direction @ g.direction)) < np.cos(np.radians(params.rejoin_deg)):
        return False
    f_lo, f_hi, g_lo = _end(f, low=True), _end(f, low=False), _end(g, low=True)
    if not (f_lo[2] < g_lo[2] <= f_hi[2] + params.join_gap):
        return False
    z = 0.5 * (min(f_hi[2], g_lo[2]) + max(f_hi[2], g_lo[2]))
    return bool(np.linalg.norm(_xy_on(f, z) - _xy_on(g, z)) <= params.rejoin_offset)


def _xy_on(f: _Fit, z: float) -> FloatArray:
    """Where the axis of the vertical fit ``f`` crosses height ``z``, in plan (2,)."""
    t = (z - f.point[2]) / f.direction[2]
    return np.asarray(f.point[:2] + t * f.direction[:2])


def _refit_pieces(
    pts: FloatArray,
    ps: list[_Fit],
    r: float,
    noise: float,
    up: FloatArray | None,
    *,
    params: TubeParams,
) -> _Fit | None:
    """The fixed-radius fit of the pieces ``ps`` of one upright as one tube (see
    :func:`_rejoined_uprights`), or None where it does not reach both ends or leaves out
    more than ``1 - params.rejoin_hold`` of a piece's points."""
    p = params
    idx = np.unique(np.concatenate([f.index for f in ps]))
    q = pts[idx]
    c = q.mean(axis=0)
    _, _, vt = np.linalg.svd(q - c, full_matrices=False)
    d = vt[0] * np.sign(vt[0][2])
    t = (q - c) @ d
    line = _Line(c, d, float(t.min()), float(t.max()), idx)
    out = _fit_fixed(pts, [line], r, noise, up=up, params=p)
    if not out:
        return None
    h = max(out, key=lambda f: len(f.index))
    cos_v = np.cos(np.radians(p.vertical_deg))
    if abs(h.direction[2]) <= cos_v:
        return None
    foot = min(float(_end(f, low=True)[2]) for f in ps)
    head = max(float(_end(f, low=False)[2]) for f in ps)
    if _end(h, low=True)[2] > foot + p.rejoin_end or _end(h, low=False)[2] < head - p.rejoin_end:
        return None
    if min(float(np.isin(f.index, h.index).mean()) for f in ps) < p.rejoin_hold:
        return None
    return h


def _joined_pieces(
    pts: FloatArray, ps: list[_Fit], ends: FloatArray, *, params: TubeParams
) -> _Fit:
    """The fit joining the pieces ``ps`` of one tube (see :func:`_join_collinear`; ``ends``
    (2 len(ps), 3) are their start and end points): the length-weighted mean direction (a
    short piece's barely counts), or the line through the pieces' middles where they spread
    along it, through their length-weighted middle; the outermost ends; the union of their
    points."""
    ref = ps[int(np.argmax([f.length for f in ps]))].direction
    ln = np.array([f.length for f in ps])
    dirs = np.array([f.direction * np.sign(f.direction @ ref) for f in ps])
    wd = np.where(ln >= params.join_short, ln, 1e-3 * ln)  # a short piece's direction is poor
    dk = (dirs * wd[:, None]).sum(0)
    dk /= np.linalg.norm(dk)
    mids = np.array([f.point + 0.5 * (f.t0 + f.t1) * f.direction for f in ps])
    ck = (mids * ln[:, None]).sum(0) / ln.sum()
    # the direction through the pieces' middles (each about its own length) where they
    # spread along the axis: steadier than any one piece's
    tm = (mids - ck) @ dk
    if float(np.sqrt((ln * tm**2).sum() / ln.sum())) > params.join_spread:
        _, _, vt = np.linalg.svd((mids - ck) * np.sqrt(ln)[:, None], full_matrices=False)
        if abs(float(vt[0] @ dk)) > np.cos(np.radians(params.join_deg)):
            dk = vt[0] * np.sign(float(vt[0] @ dk))
    ends = ends - ck
    te = ends @ dk
    t0, t1 = float(te.min()), float(te.max())
    idx = np.unique(np.concatenate([f.index for f in ps]))
    ti = (pts[idx] - ck) @ dk
    n_sl = max(1, int(np.ceil((t1 - t0) / params.fixed_slice)))
    occ = np.unique(np.clip(((ti - t0) / params.fixed_slice).astype(np.int64), 0, n_sl - 1))
    ray_j = ps[int(np.argmax(ln))].ray  # the longest piece's, made normal to the axis
    if ray_j is not None:
        e = ray_j - (ray_j @ dk) * dk
        ray_j = e / np.linalg.norm(e) if float(np.linalg.norm(e)) > 0.5 else None
    return _Fit(
        ray=ray_j,
        point=ck,
        direction=dk,
        radius=ps[0].radius,
        t0=t0,
        t1=t1,
        rms=float(np.sqrt((ln * np.array([f.rms for f in ps]) ** 2).sum() / ln.sum())),
        straightness=0.0,
        index=idx,
        t_index=ti,
        n_slices=n_sl,
        n_valid=len(occ),
    )
