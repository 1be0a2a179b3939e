"""Tubes seen by a few scan lines on scans that are not noisy (steps 8-9 of
:func:`scaffscan.detect.detect_tubes`): strips from leftover fragments, level members between two
uprights from circles of the scan's radius, and the bend test that tells a tube's arc from a
board's face."""

from __future__ import annotations

import dataclasses

import numpy as np
import numpy.typing as npt

from scaffscan.detect._tube_base import _Fit, _Line
from scaffscan.detect._tube_fits import _common_radius, _dedupe, _scan_radius
from scaffscan.detect._tube_fixed import _ended_fit, _fit_fixed
from scaffscan.detect._tube_nodes import (
    _between_uprights,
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
from scaffscan.geometry import perpendicular_frame
from scaffscan.geometry._circle import (
    arc_coverage_deg,
    fixed_radius_circle,
    pinned_circle,
)
from scaffscan.geometry._lines import collinear_fraction
from scaffscan.typing import FloatArray, IntArray

__all__ = ["_sparse_members", "_sparse_uprights", "_straight_section", "_strips"]


def _strips(
    pts: FloatArray,
    lines: list[_Line],
    fits: list[_Fit],
    r: float,
    noise: float,
    level: npt.NDArray[np.bool_],
    *,
    up: FloatArray,
    params: TubeParams,
) -> list[_Fit]:
    """Tubes seen as a strip (one scan line or two along the tube, no arc to fit a circle to) on
    a scan that is not noisy: fixed-radius strip fits (see :func:`_fit_fixed`) of the linear
    ``lines`` whose points no fit holds (``strip_held``), at least ``strip_long`` long, holding
    little of any fit's points (``strip_owned``) and few points of flat level surfaces
    (``strip_level`` of ``level`` (n,): a plank seen at a grazing angle is a strip too); only
    level members running from one upright to another (the strip's line passes within the
    radius plus ``strip_node`` of two upright axes: it lies on the tube's surface).

    A mobile scanner with little range noise sees an inner ledger over the outer one's top as
    a line of points; the circle fits of the slices find nothing there. A board's edge is a strip
    too, but its shell (the board) is full, and such fits are dropped.
    """
    if not lines:
        return []
    owned = np.zeros(len(pts), dtype=bool)
    for f in fits:
        owned[f.index] = True
    p = params
    left = [
        ln
        for ln in lines
        if owned[ln.members].mean() < p.strip_held and ln.t1 - ln.t0 >= p.strip_long
    ]
    if not left:
        return []
    new = _fit_fixed(pts, left, r, max(noise, p.noise_floor), up=up, strips_only=True, params=p)
    r_scan, _ = _scan_radius(fits, params=p)
    out = []
    for f in _between_uprights(new, fits, tol=r + p.strip_node, params=p):
        held, flat = owned[f.index].mean(), level[f.index].mean()
        if f.length < p.strip_long or held > p.strip_owned or flat > p.strip_level:
            continue
        out.append(dataclasses.replace(f, radius=r_scan) if r_scan > 0 else f)
    return out


def _sparse_uprights(
    pts: FloatArray,
    lines: list[_Line],
    fits: list[_Fit],
    r: float,
    noise: float,
    level: npt.NDArray[np.bool_],
    heads: FloatArray,
    *,
    params: TubeParams,
) -> list[_Fit]:
    """``fits`` with the uprights seen by a few scan lines on a scan that is not noisy (+z up).

    A standard seen from afar at a coarse angular step holds one or two points per 5 cm of its
    height, from one or two stations: a linear fragment up the column, too few points in a
    slice for its circle, and only the narrow arc facing the scanners (a strip, no radius of
    its own). The vertical ``lines`` (within ``vertical_deg`` of +z, at least
    ``upright_length`` long) whose points no fit holds (``strip_held``) are fitted from the
    scanners' side
    (:func:`_station_side_fit`: the axis behind the visible arc, away from the scanner of
    each point, ``heads`` (n, 3), NaN where unknown; a narrow arc fits a circle on either side
    almost as well); a fit is kept where it is vertical and ``upright_length`` long, holds
    little of any fit's points (``strip_owned``) and few points of flat level surfaces
    (``strip_level``: a deck's edge).
    """
    p = params
    cos_v = np.cos(np.radians(p.vertical_deg))
    owners = np.zeros(len(pts), dtype=np.int64)
    for f in _common_radius(fits, params=p):  # a fit off the scan's radius is dropped at the end
        owners[f.index] += 1
    left = [
        ln
        for ln in lines
        if abs(ln.direction[2]) > cos_v
        and ln.t1 - ln.t0 >= p.upright_length
        and (owners[ln.members] > 0).mean() < p.strip_held
    ]
    if not left:
        return fits
    noise = max(noise, p.noise_floor)
    refits = [_station_side_fit(pts, ln, r, noise, heads, params=p) for ln in left]
    out = [
        f
        for f in refits
        if f is not None
        and abs(f.direction[2]) > cos_v
        and f.length >= p.upright_length
        and (owners[f.index] > 0).mean() <= p.strip_owned
        and level[f.index].mean() <= p.strip_level
    ]
    return fits + _dedupe(out, params=p)


def _station_side_fit(
    pts: FloatArray, line: _Line, r: float, noise: float, heads: FloatArray, *, params: TubeParams
) -> _Fit | None:
    """The upright of radius ``r`` whose visible side the vertical ``line`` runs along, or
    None: the points within the gate (``r`` plus :meth:`TubeParams.gate_pad`) of a circle of
    radius ``r`` behind the line (away from each point's scanner, ``heads`` (n, 3)), fitted
    by robust (Huber) Gauss-Newton of ``|distance - r|`` over the axis' plan offset and tilt;
    kept where the inliers are ``fixed_inlier_share`` of the points in the gate, the shell
    past it mostly empty (``max_shell``), the rms within ``fixed_rms_noise`` noise plus
    ``fixed_rms_pad`` and the inliers mostly (``fixed_inlier_share``) nearer their scanner
    than the axis. Ends as :func:`_fit_fixed`'s."""
    p = params
    d = line.direction if line.direction[2] > 0 else -line.direction
    a0 = line.point + line.t0 * line.direction
    a1 = line.point + line.t1 * line.direction
    z_lo, z_hi = min(a0[2], a1[2]) - p.end_reach, max(a0[2], a1[2]) + p.end_reach
    zm = 0.5 * (z_lo + z_hi)
    base = line.point + (zm - line.point[2]) / d[2] * d  # the line at mid-height
    slope = d[:2] / d[2]
    gate = r + p.gate_pad(noise)
    reach = 2 * r + gate + p.shell
    near = np.flatnonzero((pts[:, 2] >= z_lo) & (pts[:, 2] <= z_hi))
    dz = pts[near, 2] - zm
    xy = pts[near, :2] - base[:2] - dz[:, None] * slope
    near = near[np.hypot(xy[:, 0], xy[:, 1]) < reach]
    h = heads[near]
    seen = np.isfinite(h).all(axis=1)
    near, h = near[seen], h[seen]
    if len(near) < p.min_fit_points:
        return None
    dz = pts[near, 2] - zm
    xy = pts[near, :2] - base[:2] - dz[:, None] * slope
    close = np.hypot(xy[:, 0], xy[:, 1]) < gate  # the line is on the tube's visible side
    if close.sum() < p.min_fit_points:
        return None
    away = pts[near, :2] - h[:, :2]
    away /= np.maximum(np.linalg.norm(away, axis=1, keepdims=True), 1e-12)
    c = (xy[close] + r * away[close]).mean(axis=0)
    tilt = np.zeros(2)
    scale = max(p.huber_noise * noise, p.huber_min)
    for _ in range(p.fixed_iters):
        v = xy - c - dz[:, None] * tilt
        rho = np.maximum(np.hypot(v[:, 0], v[:, 1]), 1e-9)
        e = rho - r
        inside = rho < gate
        w = np.where(np.abs(e) <= scale, 1.0, scale / np.maximum(np.abs(e), 1e-12)) * inside
        jc = -v / rho[:, None]
        jac = np.column_stack([jc, jc * dz[:, None]])
        a = (jac * w[:, None]).T @ jac + np.eye(4) * 1e-9
        step = -np.linalg.solve(a, (jac * w[:, None]).T @ e)
        step = np.clip(step, -0.02, 0.02)
        c, tilt = c + step[:2], tilt + step[2:]
        if np.abs(step).max() < 1e-5:
            break
    v = xy - c - dz[:, None] * tilt
    rho = np.hypot(v[:, 0], v[:, 1])
    inside = rho < gate
    inl = inside & (np.abs(rho - r) < p.inlier_tol(noise))
    shell = (rho >= gate) & (rho < gate + p.shell)
    if inl.sum() < max(p.min_fit_points, p.fixed_inlier_share * inside.sum()):
        return None
    if shell.sum() > p.max_shell * inside.sum():
        return None
    rms = float(np.sqrt(np.mean((rho[inl] - r) ** 2)))
    behind = float(np.mean(np.sum(-v[inl] * away[inl], axis=1) > 0.0))
    if rms > p.fixed_rms_noise * noise + p.fixed_rms_pad or behind < p.fixed_inlier_share:
        return None
    axis = np.array([*(slope + tilt), 1.0])
    axis /= np.linalg.norm(axis)
    point = np.array([*(base[:2] + c), zm])
    t = (pts[near[inl]] - point) @ axis
    return _ended_fit(point, axis, r, rms, t, near[inl], None, params=p)


def _sparse_members(
    pts: FloatArray,
    fits: list[_Fit],
    r: float,
    noise: float,
    *,
    sheer: npt.NDArray[np.bool_],
    params: TubeParams,
) -> list[_Fit]:
    """Level members seen by a few scan lines, between two uprights, on a scan that is not noisy.

    A transom under a deck seen from afar holds 20 to 80 points on its 0.73 m: one or two scan
    lines winding round it, a couple of points per 5 cm slice, too few for the slices' circles
    or for a linear neighbourhood, and no line of points for a strip. Its axis, though, is
    known up to two numbers: it runs level between two uprights (+z is up). For every pair of
    upright fits (vertical within 5 degrees, 1 m or longer) 0.5 to 3.2 m apart in plan, along
    or square to a level fit of 1 m or more (within 3 degrees: the scaffold's grid) and with no
    upright between them, the points no fit holds are taken in the corridor between the two
    axes (8 cm off each node, within the radius plus 5 cm of the plane through both axes,
    within both uprights' heights) and projected along the corridor. Points past the tube's
    surface (the radius plus 1.5 cm plus the inlier band from the plane) or on a flat upright
    surface (``sheer`` (n,): toe-boards, plank ends) mark a surface at their height: the points
    within 4 to 8 mm of those heights are left out (a deck's top or bottom, a board beside).
    Every height the rest's histogram (2 cm bins) peaks at gets a circle of the scan's radius
    ``r`` fitted to the points within 4 cm (robust Gauss-Newton from an algebraic start), its
    centre within 1.5 cm of the plane. The fit is a member when at least 15 points lie on its
    surface (within ``max(3 mm, 2.5 noise)``), covering an arc of 75 degrees or more and six
    tenths of the span, with few points inside it (a solid), its points bending as the
    circle does (:func:`_bends`: a plank's end face beside a removed member runs straight), and
    no straight line holds 60 % of them within 1.5 mm (a board's face tangent to the circle,
    an edge seen end-on: on a tube's arc such a line holds 40 degrees). It runs from one
    upright's axis to the other.

    A member flush in a deck (its crown at the planks' top, seen from a station on the lift)
    lies at a surface's height and is left out above; its axis, though, is pinned: at a node
    height both uprights share (a level fit meets each of them within 1 cm of it, or it is a
    lift: a node of two uprights or more, :func:`_lift_heights`), in the plane through their
    axes. There the circle's centre is the one within 3 mm of the node that most of the
    corridor's points (surface points past the tube left out) lie on, and it is a member on
    the tests above with an arc of 45 degrees (its crown, or its bottom between the planks'
    ends), the straight-line test replaced by the bend test (a crown seen from above is
    nearly straight; the plank's top beside it is straight).

    What this leaves: a tube flush in a deck's planks (a steel deck's hooks), whose only
    visible part is its bottom a few millimetres below the planks' bottom, is not reported.

    The thresholds above are the defaults of the ``TubeParams`` fields ``sparse_*``,
    ``surface_tol_*``, ``pinned_*``, ``flush_pin``, ``flush_arc_deg``, ``line_tol``.
    """
    p = params
    ups = _uprights(fits, params=p)
    owned = np.zeros(len(pts), dtype=bool)
    for f in _common_radius(fits, params=p):  # a fit off the scan's radius is dropped at the end
        owned[f.index] = True
    free, fx = _free_by_x(pts, owned)
    tol_in = p.surface_tol(noise)
    nodes = _node_heights(ups, fits, r, params=p)
    lifts = _lift_heights(nodes, params=p)
    out: list[_Fit] = []
    for i, j, a, u, span, z0, z1 in _upright_pairs(ups, fits, params=p):
        cand, q, t, side = _corridor(pts, free, fx, a, u, span, params=p)
        m = ((t > p.sparse_end) & (t < span - p.sparse_end) & (np.abs(side) < r + p.sparse_wide)
             & (q[:, 2] > z0) & (q[:, 2] < z1))  # fmt: skip
        if m.sum() < p.sparse_min:
            continue
        cand, t, side, z = cand[m], t[m], side[m], q[m, 2]
        # heights where points reach past the tube's surface (beside the plane through the
        # axes), or lie on an upright flat surface, are a surface's (a deck's top or bottom, a
        # plank's end, a toe-board): not the member's evidence
        wide = (np.abs(side) > r + p.sparse_axis + tol_in) | sheer[cand]
        zb = np.floor((z - z.min()) / p.sparse_bin).astype(np.int64)
        busy = np.zeros(int(zb.max()) + 3, dtype=bool)
        busy[zb[wide] + 1] = True
        busy = busy[2:] | busy[1:-1] | busy[:-2]
        use = ~wide & ~busy[zb]
        found: list[float] = []
        if use.sum() >= p.sparse_min:
            cu, tu, su, zu = cand[use], t[use], side[use], z[use]
            for zc in _peaks(zu, bin_=p.sparse_peak_bin, least=p.sparse_min, sep=p.peak_sep):
                near = np.abs(zu - zc) < p.sparse_fit_reach
                c = fixed_radius_circle(np.column_stack([su[near], zu[near]]), r)
                if c is None or abs(c[0]) > p.sparse_axis:
                    continue
                hit = _arc_member(cu, tu, su, zu, c, a, u, span, r, tol_in, noise, params=p)
                if hit is not None:
                    out.append(hit)
                    found.append(float(c[1]))
        # a member flush in a deck (planks on both sides up to its top or its bottom): its
        # surface is at the deck's height, but its axis is pinned to a node height both
        # uprights share, or a lift's; its crown or bottom must show between the planks
        for zc in _shared(nodes[i], nodes[j], params=p) + [z_ for z_ in lifts if z0 < z_ < z1]:
            if any(abs(zc - o) < p.height_sep for o in found):
                continue
            found.append(zc)  # each height once
            near = ~wide & (np.abs(z - zc) < r + p.pinned_reach)
            if near.sum() < p.sparse_min:
                continue
            c = pinned_circle(np.column_stack([side[near], z[near]]), np.array([0.0, zc]), r,
                              max(p.pinned_tol_min, p.pinned_tol_noise * noise),
                              reach=p.flush_pin, least=p.sparse_min)  # fmt: skip
            if c is None:
                continue
            hit = _arc_member(
                cand[near], t[near], side[near], z[near], c, a, u, span, r, tol_in, noise,
                crown=True, params=p,
            )  # fmt: skip
            if hit is not None:
                out.append(hit)
    return _dedupe(out, params=p)


def _arc_member(
    cand: IntArray,
    t: FloatArray,
    side: FloatArray,
    z: FloatArray,
    c: FloatArray,
    a: FloatArray,
    u: FloatArray,
    span: float,
    r: float,
    tol_in: float,
    noise: float,
    *,
    crown: bool = False,
    params: TubeParams,
) -> _Fit | None:
    """The level member of radius ``r`` whose cross-section centre is ``c`` (side, z) in the
    corridor from plan point ``a`` along ``u`` (``span`` metres), if its points show it: see
    :func:`_sparse_members` (with ``crown``, the bend test without the straight-line one)."""
    p = params
    d = np.hypot(side - c[0], z - c[1])
    on = (d < r + tol_in) & (d > r - tol_in)
    if on.sum() < p.sparse_min:
        return None
    inside = d < r - tol_in
    ang = np.degrees(np.arctan2(z[on] - c[1], side[on] - c[0]))
    cover = np.unique(np.floor(t[on] / span * 10)).size / 10
    least = p.flush_arc_deg if crown else p.sparse_arc_deg
    if (arc_coverage_deg(ang) < least or cover < p.sparse_cover
            or inside.sum() > p.sparse_inside * on.sum()):  # fmt: skip
        return None
    # an arc, not a straight line: a board's face or a plank's end tangent to the circle, an
    # edge seen end-on as one spot
    if not _bends(np.column_stack([side[on] - c[0], z[on] - c[1]]), r, params=p):
        return None
    xy = np.column_stack([side[on], z[on]])
    if not crown and collinear_fraction(xy, max(p.line_tol, noise)) > p.sparse_line:
        return None
    n3 = np.array([-u[1], u[0], 0.0])
    point = np.array([a[0], a[1], c[1]]) + c[0] * n3
    return _level_member(point, u, r, span, d[on] - r, cand[on], t[on], cover)


def _sector(xy: FloatArray, *, width: float) -> float:
    """Middle (radians) of the sector (every 5 degrees) within ``width`` radii of its middle
    (74 degrees for 0.6) holding most of the points ``xy`` (m, 2; from a circle's centre):
    5-degree bins of their angles summed over the window about each middle."""
    deg = np.degrees(np.arctan2(xy[:, 1], xy[:, 0]))
    # bin k holds the angles nearest 5 k degrees; the window: middles within 36.87 degrees
    hist = np.bincount(np.round(np.mod(deg, 360.0) / 5.0).astype(np.int64) % 72, minlength=72)
    half = int(np.degrees(np.arcsin(width)) // 5.0)
    count = sum(np.roll(hist, k) for k in range(-half, half + 1))
    return float(np.radians(5.0 * int(np.argmax(count))))


def _bends(xy: FloatArray, r: float, *, params: TubeParams) -> bool:
    """Whether the points ``xy`` (m, 2; metres from a circle's centre) bend as a tube of radius
    ``r`` does: those in the 74-degree sector most of them are in (:func:`_sector`; within
    ``params.bend_width`` r of its middle), turned so that it points up, fit
    ``h = a + b s + k s^2`` with ``k`` towards the centre nearer the circle's ``1 / (2 r)``
    than straight (0), and known well enough to tell the two apart (standard error under a
    third of ``1 / (2 r)``); ``params.sparse_min`` points at least. A board's face or a plank's
    end tangent to the circle runs straight."""
    if len(xy) < params.sparse_min:
        return False
    best = _sector(xy, width=params.bend_width)
    c, s_ = np.cos(best), np.sin(best)
    h = xy @ np.array([c, s_])  # along the sector's middle (out from the centre)
    x = xy @ np.array([-s_, c])  # across it
    sel = (np.abs(x) < params.bend_width * r) & (h > 0)
    m = int(sel.sum())
    if m < params.sparse_min:
        return False
    A = np.column_stack([np.ones(m), x[sel], x[sel] ** 2])
    coef, *_ = np.linalg.lstsq(A, h[sel], rcond=None)
    res = h[sel] - A @ coef
    cov = np.linalg.pinv(A.T @ A) * float(res @ res) / max(1, m - 3)
    k, se = -float(coef[2]), float(np.sqrt(max(cov[2, 2], 1e-18)))
    kc = 1.0 / (2.0 * r)
    return k >= 0.5 * kc and se <= kc / 3.0


def _peaks(z: FloatArray, *, bin_: float, least: int, sep: float) -> list[float]:
    """Heights (metres) where a histogram of ``z`` peaks with at least ``least`` points in the
    bin and its two neighbours, from the highest count down, ``sep`` (metres) apart at least."""
    lo = float(z.min())
    h = np.bincount(np.floor((z - lo) / bin_).astype(np.int64))
    s = np.convolve(h, np.ones(3), mode="same")
    out: list[float] = []
    for k in np.argsort(-s, kind="stable"):
        if s[k] < least:
            break
        zc = lo + (k + 0.5) * bin_
        if all(abs(zc - o) >= sep for o in out):
            out.append(zc)
    return out


def _straight_section(pts: FloatArray, f: _Fit, noise: float, *, params: TubeParams) -> bool:
    """Whether a level fit's points on its surface (within :meth:`TubeParams.surface_tol`),
    across its axis, are mostly on one side of it (the sector most of them are in,
    :func:`_sector`, within ``params.section_side_deg`` of level) and do not bend there as a
    tube does (:func:`_bends`): a plank's end face beside the node (or two facing ends), not a
    tube. A tube under or over a deck shows its bottom or its crown."""
    p = params
    e1, e2 = perpendicular_frame(f.direction[None, :])
    q = pts[f.index] - f.point
    xy = np.column_stack([q @ e1[0], q @ e2[0]])
    xy = xy[np.abs(np.linalg.norm(xy, axis=1) - f.radius) < p.surface_tol(noise)]
    if len(xy) < p.sparse_min:
        return False
    mid = _sector(xy, width=p.bend_width)
    rise = abs(np.cos(mid) * e1[0, 2] + np.sin(mid) * e2[0, 2])  # the middle's vertical part
    return bool(rise < np.sin(np.radians(p.section_side_deg))) and not _bends(
        xy, f.radius, params=p
    )
