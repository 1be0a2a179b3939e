"""A design's tubes from a sheet's three views: each tube matched across two views (front and
plan share x, front and side z, side and plan y) and validated in the third (a tube seen end on
is a ring there, one seen along its length two edge lines); members split at and ending on the
upright grid's nodes, braces on the outer face, ledgers and transoms told from guardrails by
the levels the frame holds."""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np
import numpy.typing as npt

from scaffscan.drawing._model import cluster_centres
from scaffscan.drawing._params import RasterParams
from scaffscan.drawing._raster_masks import BoolImage
from scaffscan.drawing._raster_views import ImageView
from scaffscan.model import TUBE_DIAMETER, ComponentKind, Tube
from scaffscan.typing import FloatArray

__all__ = [
    "Item",
    "TubeFrame",
    "as_floats",
    "assemble_tubes",
    "overlap",
    "snap",
]

Item = tuple[ComponentKind, Any, dict[str, Any]]
"""A component before its id: its kind, its shape, its attributes."""

_RADIUS = TUBE_DIAMETER / 2


def as_floats(values: Any) -> FloatArray:
    """``values`` as a float64 array (a point, corners)."""
    return np.asarray(values, dtype=np.float64)


def ring_ratio(ink: npt.NDArray[np.float32], centre: FloatArray, r: float) -> float:
    """How much a circle of radius ``r`` about ``centre`` is drawn on its diagonals, relative
    to on its axes (about 1 for a tube seen end on; low for two tubes crossing there, whose
    edges pass the diagonals at 0.29 r)."""
    h, w = ink.shape

    def at(angles_deg: FloatArray) -> float:
        a = np.radians(angles_deg)
        u = centre[0] + r * np.cos(a)
        v = centre[1] + r * np.sin(a)
        if u.min() < 1 or v.min() < 1 or u.max() > w - 2 or v.max() > h - 2:
            return 0.0
        m = cv2.remap(
            ink.astype(np.float32),
            u.astype(np.float32)[None, :],
            v.astype(np.float32)[None, :],
            cv2.INTER_LINEAR,
        )
        return float(np.mean(m))

    diag = at(np.array([45.0 + 90 * k + d for k in range(4) for d in (-4.0, 0.0, 4.0)]))
    axis = at(np.array([90.0 * k + d for k in range(4) for d in (-15.0, 0.0, 15.0)]))
    return diag / axis if axis > 0 else 0.0


_ROUND = np.radians(np.arange(32) * 360.0 / 32)


def ring_closure(
    dark: npt.NDArray[np.float32],
    centre: FloatArray,
    r: float,
    *,
    search: float = 1.5,
    spare: int = 2,
) -> float:
    """How dark a circle of radius ``r`` (pixels) about ``centre`` (u, v) stays all the way
    round (a tube seen end on is a closed ring): over 32 directions, the darkness ``dark``
    (H, W) at its inner flank (the darkest of ``r - 1.5`` to ``r``, where two lines crossing
    there leave the diagonals light whatever the blur: their corner lies at ``r √2``), the
    ``spare``-th lowest (a JPEG block may break a ring), for the centre within ``search``
    pixels (0.5 px steps) that keeps it darkest (the views' alignment is good to a pixel or
    so). A T or a cross of two tubes leaves whole quadrants light; a ring does not."""
    h, w = dark.shape
    offs = np.arange(-search, search + 1e-9, 0.5)
    cu, cv = (x.ravel() for x in np.meshgrid(offs + centre[0], offs + centre[1]))
    rr = r + np.array([-1.5, -1.0, -0.5, 0.0])
    u = cu[:, None, None] + rr * np.cos(_ROUND)[None, :, None]
    v = cv[:, None, None] + rr * np.sin(_ROUND)[None, :, None]
    if u.min() < 1 or v.min() < 1 or u.max() > w - 2 or v.max() > h - 2:
        return 0.0
    at = cv2.remap(
        dark, u.astype(np.float32).reshape(1, -1), v.astype(np.float32).reshape(1, -1),
        cv2.INTER_LINEAR,
    )  # fmt: skip
    ring = np.asarray(at, np.float32).reshape(u.shape).max(axis=2)
    return float(np.sort(ring, axis=1)[:, spare].max())


def edges_cover(mask: BoolImage, p: FloatArray, q: FloatArray, r: float) -> float:
    """The fraction of the segment ``p`` to ``q`` (pixels, (2,) each) along which a mask
    (H, W) shows both of a tube's edges, ``r`` pixels either side (its middle 90 %)."""
    d = q - p
    n_ = float(np.linalg.norm(d))
    if n_ < 1:
        return 0.0
    e = np.array([-d[1], d[0]]) / n_ * r
    t = np.linspace(0.05, 0.95, max(8, int(n_ / 6)))[:, None]
    h, w = mask.shape
    hits = []
    for side in (e, -e):
        s = p + t * d + side
        u = np.clip(np.round(s[:, 0]).astype(int), 0, w - 1)
        v = np.clip(np.round(s[:, 1]).astype(int), 0, h - 1)
        hits.append(mask[v, u])
    return float((hits[0] & hits[1]).mean())


def overlap(a: tuple[float, float], b: tuple[float, float]) -> tuple[float, float]:
    """The intersection (lo, hi) of two intervals given as unordered pairs (empty: hi < lo)."""
    return max(min(a), min(b)), min(max(a), max(b))


def snap(x: float, grid: Sequence[float], tol: float) -> float:
    """``x`` moved onto the nearest of ``grid`` where within ``tol``."""
    if not grid:
        return x
    g = min(grid, key=lambda y: abs(y - x))
    return float(g) if abs(g - x) <= tol else x


def _pieces_between(
    lo: float, hi: float, grid: Sequence[float], tol: float
) -> list[tuple[float, float]]:
    """The pieces of [lo, hi] between consecutive grid lines it spans: members end at nodes
    (a stub past the end line, the outline of a crossing tube, is no member). An end within
    the upright's outline (a tube radius of its line) reaches it: under blur the last of a
    tube's edges can merge into the upright's they end inside."""
    if not grid:
        return [(lo, hi)] if hi - lo > 2 * tol else []
    inside = [g for g in sorted(grid) if lo - tol - _RADIUS <= g <= hi + tol + _RADIUS]
    return [(a, b) for a, b in itertools.pairwise(inside) if b - a > 2 * tol]


def _span_nodes(
    p: FloatArray, q: FloatArray, xs: Sequence[float], zs: Sequence[float], tol: float
) -> tuple[tuple[float, float], tuple[float, float]] | None:
    """The two consecutive grid nodes on the line through ``p`` and ``q`` (within ``tol`` of it)
    between which the segment's middle lies: a brace runs node to node, and a fragment of its
    outline still names its nodes."""
    if not xs or not zs:
        return None
    d = q - p
    length = float(np.linalg.norm(d))
    if length < 1e-9:
        return None
    d = d / length
    n = np.array([-d[1], d[0]])
    grid = np.array([[x, z] for x in xs for z in zs])
    on = np.abs((grid - p) @ n) <= tol
    if on.sum() < 2:
        return None
    nodes = grid[on]
    tt = (nodes - p) @ d
    order = np.argsort(tt)
    nodes, tt = nodes[order], tt[order]
    mid = length / 2
    k = int(np.searchsorted(tt, mid))
    if k == 0 or k == len(tt):
        return None
    a, b = nodes[k - 1], nodes[k]
    return (float(a[0]), float(a[1])), (float(b[0]), float(b[1]))


def _close(a: FloatArray, b: FloatArray, tol: float) -> bool:
    """Whether two points are closer than ``tol``."""
    return bool(np.linalg.norm(a - b) < tol)


class _ThirdView:
    """The checks a tube matched in two views must pass in the view that sees it across: a
    tube seen end on is a ring there (:meth:`ring`), one seen along its length its two edge
    lines (:meth:`cover`).

    ``tol`` is the views' tolerance (metres), ``r_px`` a tube's radius in pixels.
    """

    def __init__(
        self, views: dict[str, ImageView], tol: float, r_px: float, params: RasterParams
    ) -> None:
        self.tol = tol
        self.r_px = r_px
        self.params = params
        self.lines = {
            k: cv2.dilate(v.masks.tube.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0
            for k, v in views.items()
        }

    def own(self, view: ImageView, ab: FloatArray) -> FloatArray:
        """Where ``view`` itself draws a tube seen end on at ``ab`` (from the other two
        views): at its own lines across it within ``tol`` (its uprights' a, its members' b).
        The views align to a pixel or so, and a crossing's ring ratio climbs steeply off its
        centre: at an upright's top, where the top guardrail crosses it under its cap, a
        pixel left of the upright's line the circle's left diagonals lie on its outline
        (0.64 for 0.32, read as a ring on a JPEG sheet: an end guardrail where there is
        none); a ring's stays high a pixel or two off."""
        tol = self.tol
        out = ab.copy()
        for orient, ax in (("v", 0), ("h", 1)):
            at = [
                float(t.p[ax])
                for t in view.tubes
                if t.orient == orient
                and abs(float(t.p[ax]) - ab[ax]) <= tol
                and min(t.p[1 - ax], t.q[1 - ax]) - tol <= ab[1 - ax]
                and ab[1 - ax] <= max(t.p[1 - ax], t.q[1 - ax]) + tol
            ]
            if at:
                out[ax] = min(at, key=lambda a: abs(a - ab[ax]))
        return out

    def ring(self, view: ImageView, ab: FloatArray) -> bool:
        """Whether ``view`` draws a tube seen end on at ``ab`` (view metres): a ring
        (:func:`ring_ratio` at least :attr:`RasterParams.ring_min`) and, on a blurred sheet,
        a closed one (:func:`ring_closure`, :attr:`RasterParams.ring_closed`)."""
        r_px = self.r_px
        # sample the ring's inner edge: a crossing's edges pass the diagonals at (r - t/2) √2
        rs = max(r_px - view.weight / 2 + 0.5, 2.0)
        ab = self.own(view, ab)
        if ring_ratio(view.masks.ink, view.uv(ab), rs) < self.params.ring_min:
            return False
        m = view.masks
        if m.darkness is None:
            return True
        # blurred ink: the ratio alone takes a T of two tubes' lines for a ring
        closed = ring_closure(m.darkness, view.uv(ab), r_px)
        return closed >= self.params.ring_closed * m.line_dark

    def hidden(self, view: ImageView, ab: FloatArray) -> bool:
        """Whether ``view`` draws its tubes as filled bars and one covers ``ab`` (view
        metres): a tube seen end on there, a disc of the bar's width, would not show."""
        if view.drawn != "filled":
            return False
        u, v = (round(float(c)) for c in view.uv(ab))
        ink = view.masks.ink[max(v - 1, 0) : v + 2, max(u - 1, 0) : u + 2]
        return bool(ink.size and float(ink.mean()) > 0.9)

    def cover(self, view: ImageView, p: FloatArray, q: FloatArray) -> bool:
        """Whether ``view`` draws a tube's two edges along ``p`` to ``q`` (view metres)."""
        share = edges_cover(self.lines[view.name], view.uv(p), view.uv(q), self.r_px)
        return share >= self.params.edge_cover


@dataclass
class TubeFrame:
    """A design's tubes and the grid they make: the upright grid lines ``xs``, ``ys`` and the
    deck levels ``decks`` (the frame levels' tops), metres."""

    items: list[Item]
    uprights: list[tuple[float, float, float, float]]  # x, y, z0, z1
    xs: list[float]
    ys: list[float]
    decks: list[float]


def assemble_tubes(
    fr: ImageView, sd: ImageView, pl: ImageView, tol: float, params: RasterParams
) -> TubeFrame:
    """The tubes of the front, side and plan views: uprights, ledgers, transoms, guardrails,
    braces and rakers, without repeats (``tol``: the views' tolerance, metres)."""
    check = _ThirdView({"front": fr, "side": sd, "plan": pl}, tol, _RADIUS / fr.s, params)
    ups = _upright_candidates(fr, sd, pl, check)
    xs = cluster_centres([u[0] for u in ups], tol)
    ys = cluster_centres([u[1] for u in ups], tol)
    ups = _merge_uprights(ups, tol)
    items: list[Item] = []
    for x, y, z0, z1 in ups:
        items.append(
            (ComponentKind.UPRIGHT, Tube(as_floats([x, y, z0]), as_floats([x, y, z1])), {})
        )
    along_x, along_y, unseen = _horizontals(fr, sd, pl, check, xs, ys)
    levels = cluster_centres([z for *_, z in along_x] + [z for *_, z in along_y], tol)
    frame_z = [
        lv
        for lv in levels
        if len(cluster_centres([y for *_, y, z in along_x if abs(z - lv) <= tol], tol)) >= 2
    ]
    if unseen:
        frame_z = _frame_levels(levels, fr, tol, params)
        along_x, along_y = _rails_outside(along_x, along_y, frame_z, xs, ys, tol)
    decks = sorted(z + _RADIUS for z in frame_z)
    items += _horizontal_items(along_x, along_y, frame_z, decks, tol, params.top_rail_height)
    zs = sorted(set(levels))
    items += _braces(fr, sd, pl, check, xs, zs)
    items += _rakers(fr, sd, pl, check, xs, ys, zs)
    return TubeFrame(_without_repeats(items, tol), ups, xs, ys, decks)


def _upright_candidates(
    fr: ImageView, sd: ImageView, pl: ImageView, check: _ThirdView
) -> list[tuple[float, float, float, float]]:
    """Uprights (x, y, z0, z1): a front vertical x a side vertical sharing at least 0.3 m of
    height (:attr:`RasterParams.upright_overlap`), a ring in plan."""
    ups = []
    for f in (t for t in fr.tubes if t.orient == "v"):
        for g in (t for t in sd.tubes if t.orient == "v"):
            z0, z1 = overlap((f.p[1], f.q[1]), (g.p[1], g.q[1]))
            if z1 - z0 < check.params.upright_overlap:
                continue
            x, y = float(f.p[0]), float(g.p[0])
            if check.ring(pl, np.array([x, y])):
                ups.append((x, y, z0, z1))
    return ups


def _merge_uprights(
    ups: list[tuple[float, float, float, float]], tol: float
) -> list[tuple[float, float, float, float]]:
    """One upright stands at a node of the plan grid: pieces of its outline there (within
    ``tol``) are one tube, from the lowest piece's foot to the highest's top."""
    merged: list[tuple[float, float, float, float]] = []
    for x, y, z0, z1 in sorted(ups, key=lambda u: u[2]):
        for i, (mx, my, m0, m1) in enumerate(merged):
            if abs(mx - x) <= tol and abs(my - y) <= tol:
                merged[i] = (mx, my, min(m0, z0), max(m1, z1))
                break
        else:
            merged.append((x, y, z0, z1))
    return merged


def _horizontals(
    fr: ImageView,
    sd: ImageView,
    pl: ImageView,
    check: _ThirdView,
    xs: Sequence[float],
    ys: Sequence[float],
) -> tuple[list[tuple[Any, Any, float, float]], list[tuple[float, Any, Any, float]], bool]:
    """The horizontal members, split at the upright grid's nodes: along x (x0, x1, y, z), a
    front horizontal x a plan horizontal with a ring in the side view; along y (x, y0, y1, z),
    a side horizontal x a plan vertical with a ring in the front view; and whether a view
    could not show a ring for one (:meth:`_ThirdView.hidden`)."""
    tol = check.tol
    along_x = []
    unseen = False
    for f in (t for t in fr.tubes if t.orient == "h"):
        for g in (t for t in pl.tubes if t.orient == "h"):
            x0, x1 = overlap((f.p[0], f.q[0]), (g.p[0], g.q[0]))
            if x1 - x0 < check.params.member_overlap:
                continue
            y, z = float(g.p[1]), float(f.p[1])
            unseen |= check.hidden(sd, np.array([y, z]))
            if check.ring(sd, np.array([y, z])):
                along_x += [(a, b, y, z) for a, b in _pieces_between(x0, x1, xs, tol)]
    along_y = []
    for f in (t for t in sd.tubes if t.orient == "h"):
        for g in (t for t in pl.tubes if t.orient == "v"):
            y0, y1 = overlap((f.p[0], f.q[0]), (g.p[1], g.q[1]))
            if y1 - y0 < check.params.member_overlap:
                continue
            x, z = float(g.p[0]), float(f.p[1])
            unseen |= check.hidden(fr, np.array([x, z]))
            if check.ring(fr, np.array([x, z])):
                along_y += [(x, a, b, z) for a, b in _pieces_between(y0, y1, ys, tol)]
    return along_x, along_y, unseen


def _frame_levels(
    levels: Sequence[float], fr: ImageView, tol: float, params: RasterParams
) -> list[float]:
    """The frame's levels where the views cannot show which face a member lies on (tubes
    drawn as filled bars hide the discs of those seen end on): the lowest level, each level
    with a toe-board standing on it in the front view, and each at least
    :attr:`RasterParams.lift_rise` above the frame level below (the guardrails lie between)."""
    zs = sorted(levels)
    toes = [fr.rect(r) for r in fr.fills.get("toe", [])]
    out: list[float] = []
    for z in zs:
        boarded = any(abs(t[1] - (z + _RADIUS)) <= 2 * tol for t in toes)
        if not out or boarded or z - out[-1] >= params.lift_rise:
            out.append(z)
    return out


def _rails_outside(
    along_x: list[tuple[Any, Any, float, float]],
    along_y: list[tuple[float, Any, Any, float]],
    frame_z: list[float],
    xs: Sequence[float],
    ys: Sequence[float],
    tol: float,
) -> tuple[list[tuple[Any, Any, float, float]], list[tuple[float, Any, Any, float]]]:
    """Where the views cannot show which face a member lies on: the members between the
    frame levels ``frame_z`` (the guardrails) on the outer face (the largest y, away from
    the building) and at the ends (the smallest and largest x) only."""

    def rail(z: float) -> bool:
        return not any(abs(z - fz) <= tol for fz in frame_z)

    if not xs or not ys:
        return along_x, along_y
    y_out, x_ends = max(ys), (min(xs), max(xs))
    ax = [m for m in along_x if not rail(m[3]) or abs(m[2] - y_out) <= tol]
    ay = [m for m in along_y if not rail(m[3]) or min(abs(m[0] - x) for x in x_ends) <= tol]
    return ax, ay


def _horizontal_items(
    along_x: list[tuple[Any, Any, float, float]],
    along_y: list[tuple[float, Any, Any, float]],
    frame_z: list[float],
    decks: list[float],
    tol: float,
    top_rail: float,
) -> list[Item]:
    """Ledgers (along x) and transoms (along y) at the frame's levels ``frame_z``, guardrails
    elsewhere (``rail`` top more than ``top_rail`` metres above the deck below, else mid)."""

    def is_frame(z: float) -> bool:
        return any(abs(z - fz) <= tol for fz in frame_z)

    def rail(z: float) -> dict[str, Any]:
        below = [d for d in decks if d < z]
        if not below:
            return {}
        return {"rail": "top" if z - below[-1] > top_rail else "mid"}

    items: list[Item] = []
    for x0, x1, y, z in along_x:
        kind = ComponentKind.LEDGER if is_frame(z) else ComponentKind.GUARDRAIL
        tube = Tube(as_floats([x0, y, z]), as_floats([x1, y, z]))
        items.append((kind, tube, {} if is_frame(z) else rail(z)))
    for x, y0, y1, z in along_y:
        kind = ComponentKind.TRANSOM if is_frame(z) else ComponentKind.GUARDRAIL
        tube = Tube(as_floats([x, y0, z]), as_floats([x, y1, z]))
        items.append((kind, tube, {} if is_frame(z) else rail(z)))
    return items


def _leans(run: float, rise: float, min_deg: float) -> bool:
    """Whether a segment with this run and rise leans (at least ``min_deg`` off both axes): a
    brace or raker leans across its bay; a blurred piece of an upright's outline a degree off
    vertical, paired with its other edge, is none."""
    return not min(run, rise) < np.tan(np.radians(min_deg)) * max(run, rise)


def _braces(
    fr: ImageView,
    sd: ImageView,
    pl: ImageView,
    check: _ThirdView,
    xs: Sequence[float],
    zs: Sequence[float],
) -> list[Item]:
    """Braces: inclined in the front view, on the outer face (the largest y of the plan's
    lines along x whose edges the side view shows), ending at two nodes of the grid."""
    tol = check.tol
    items: list[Item] = []
    for f in (t for t in fr.tubes if t.orient == "i"):
        xa, xb = sorted((f.p[0], f.q[0]))
        run, rise = xb - xa, abs(float(f.q[1] - f.p[1]))
        if not _leans(run, rise, check.params.min_lean_deg):
            # a blurred piece of an upright's outline a degree off vertical, paired with its
            # other edge (5x3 seed 15 JPEG: one by the stair bay's upright, its ends on one
            # node column)
            continue
        ok_y = []
        for g in (t for t in pl.tubes if t.orient == "h"):
            gx = sorted((g.p[0], g.q[0]))
            if gx[0] <= xa + tol and gx[1] >= xb - tol:
                y = float(g.p[1])
                if check.cover(sd, np.array([y, f.p[1]]), np.array([y, f.q[1]])):
                    ok_y.append(y)
        if ok_y:
            # a brace ends at two nodes of the grid (a fragment of one ends at none)
            y = max(ok_y)
            ends = _span_nodes(f.p, f.q, xs, zs, check.params.node_tol)
            if ends is not None:
                p = [ends[0][0], y, ends[0][1]]
                q = [ends[1][0], y, ends[1][1]]
                items.append((ComponentKind.BRACE, Tube(as_floats(p), as_floats(q)), {}))
    return items


def _rakers(
    fr: ImageView,
    sd: ImageView,
    pl: ImageView,
    check: _ThirdView,
    xs: Sequence[float],
    ys: Sequence[float],
    zs: Sequence[float],
) -> list[Item]:
    """Rakers: inclined in the side view, on a plan line along y whose edges the front view
    shows, their ends snapped to the grid."""
    tol = check.tol
    items: list[Item] = []
    for g in (t for t in sd.tubes if t.orient == "i"):
        ya, yb = sorted((g.p[0], g.q[0]))
        run, rise = yb - ya, abs(float(g.q[1] - g.p[1]))
        if not _leans(run, rise, check.params.min_lean_deg):
            continue
        for h in (t for t in pl.tubes if t.orient == "v"):
            hy = sorted((h.p[1], h.q[1]))
            if hy[0] <= ya + tol and hy[1] >= yb - tol:
                x = snap(float(h.p[0]), xs, tol)
                if check.cover(fr, np.array([x, g.p[1]]), np.array([x, g.q[1]])):
                    p = [x, snap(float(g.p[0]), ys, tol), snap(float(g.p[1]), zs, tol)]
                    q = [x, snap(float(g.q[0]), ys, tol), snap(float(g.q[1]), zs, tol)]
                    items.append((ComponentKind.RAKER, Tube(as_floats(p), as_floats(q)), {}))
    return items


def _without_repeats(items: list[Item], tol: float) -> list[Item]:
    """``items`` without a tube whose ends lie within ``tol`` of an earlier tube's (in either
    order)."""
    kept: list[Item] = []
    for c in items:
        t = c[1]
        dup = any(
            isinstance(k[1], Tube)
            and (
                (_close(k[1].start, t.start, tol) and _close(k[1].end, t.end, tol))
                or (_close(k[1].start, t.end, tol) and _close(k[1].end, t.start, tol))
            )
            for k in kept
        )  # fmt: skip
        if not dup:
            kept.append(c)
    return kept
