"""A sheet's views: found (the connected drawing regions), named (their captions, else the
third-angle layout), each read into tube segments, stringers, board and tread fills in view
metres, and aligned with the others on the centrelines they share."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import cv2
import numpy as np

from scaffscan.drawing._params import RasterParams
from scaffscan.drawing._raster_lines import (
    Seg,
    centrelines,
    line_weight,
    merge_segs,
    orientation,
)
from scaffscan.drawing._raster_masks import BoolImage, Masks, label_components
from scaffscan.drawing._raster_styles import _as_outlines, _closed, _fill_outlines, tube_drawing
from scaffscan.drawing._raster_text import Text
from scaffscan.drawing._three_view import view_in_caption
from scaffscan.model import TUBE_DIAMETER
from scaffscan.typing import FloatArray

__all__ = [
    "FILE_ORDER",
    "ImageView",
    "align_views",
    "fill_rects",
    "find_view_boxes",
    "finish_view",
    "layout_names",
    "name_views",
    "read_view",
    "third_angle_names",
]

_RADIUS = TUBE_DIAMETER / 2
_CAPTION_ORDER = ("plan", "side", "front")
"""A caption naming two views is taken for the first of these (the last of front, side, plan,
the order the reader has always tried them in)."""


@dataclass
class ImageView:
    """One view of a sheet: its name, its box on the sheet (pixels), its masks cropped to the
    box, its scale ``s`` (metres per pixel) and reference pixel (view coordinates (a, b) =
    (0, 0), b up), and what is read from it: tube and stringer segments (view metres), board
    and tread fills (pixel rectangles), the pixel centrelines they came from."""

    name: str
    box: tuple[int, int, int, int]
    masks: Masks  # cropped to box
    s: float  # metres per pixel
    u_ref: float = 0.0  # pixel of view coordinate a = 0 (in the crop)
    v_ref: float = 0.0
    tubes: list[Seg] = field(default_factory=list)
    stringers: list[Seg] = field(default_factory=list)
    fills: dict[str, list[tuple[float, float, float, float]]] = field(default_factory=dict)
    treads: list[tuple[float, float, float, float]] = field(default_factory=list)
    px: list[tuple[FloatArray, FloatArray]] = field(default_factory=list)
    stair_px: list[tuple[FloatArray, FloatArray]] = field(default_factory=list)
    image: int = 0
    weight: float = 1.0  # line weight of the tube outlines, pixels
    drawn: str = "outline"  # how its tubes are drawn (:func:`tube_drawing`)
    fills_px: BoolImage | None = None  # colour: the boards' and treads' fills (crop pixels)

    def ab(self, uv: FloatArray) -> FloatArray:
        """A crop pixel (u, v) (2,) in view metres (a, b)."""
        return np.array([(uv[0] - self.u_ref) * self.s, (self.v_ref - uv[1]) * self.s])

    def uv(self, ab: FloatArray) -> FloatArray:
        """View metres (a, b) (2,) as a crop pixel (u, v)."""
        return np.array([self.u_ref + ab[0] / self.s, self.v_ref - ab[1] / self.s])

    def rect(self, r: tuple[float, float, float, float]) -> tuple[float, float, float, float]:
        """Pixel-edge rectangle (u0, v0, u1, v1) to view metres (a0, b0, a1, b1)."""
        a0, b1 = self.ab(np.array([r[0], r[1]]))
        a1, b0 = self.ab(np.array([r[2], r[3]]))
        return float(a0), float(b0), float(a1), float(b1)


def _fill_extent(comp: BoolImage, u_off: int, v_off: int) -> tuple[float, float, float, float]:
    """Edge-to-edge rectangle (u0, v0, u1, v1) of a filled rectangle's pixels: the first and
    last pixel centres (a fill covers the pixels whose centres lie in it), as medians over the
    rows and columns at least half as long as the longest (robust to what is drawn over it)."""
    h, w = comp.shape
    cr = comp.sum(axis=1)
    cc = comp.sum(axis=0)
    rows = cr >= 0.5 * cr.max()
    cols = cc >= 0.5 * cc.max()
    left = np.argmax(comp[rows], axis=1)
    right = w - 1 - np.argmax(comp[rows, ::-1], axis=1)
    top = np.argmax(comp[:, cols], axis=0)
    bot = h - 1 - np.argmax(comp[::-1, cols], axis=0)
    return (
        u_off + float(np.median(left)),
        v_off + float(np.median(top)),
        u_off + float(np.median(right)),
        v_off + float(np.median(bot)),
    )


def fill_rects(
    fill: BoolImage,
    lines: BoolImage,
    *,
    min_area: int = 20,
    kernel: tuple[int, int] | None = None,
    solid: float = 0.0,
    layers: int = 1,
) -> list[tuple[float, float, float, float]]:
    """The rectangles (u0, v0, u1, v1, pixel edge to edge) of a fill mask's pieces (H, W),
    closed over small gaps (5 px, then opened by ``kernel`` where given), at least
    ``min_area`` pixels, at least ``solid`` of their box filled, each grown ``layers`` pixels
    into the ``lines`` (H, W) drawn over its border."""
    m = cv2.morphologyEx(fill.astype(np.uint8), cv2.MORPH_CLOSE, np.ones((5, 5), np.uint8))
    if kernel is not None:
        m = cv2.morphologyEx(m, cv2.MORPH_OPEN, np.ones(kernel, np.uint8))
    n, lab, stats = label_components(m, connectivity=4)
    cross = np.array([[0, 1, 0], [1, 1, 1], [0, 1, 0]], np.uint8)
    out = []
    for i in range(1, n):
        bu, bv, bw, bh, area = (int(x) for x in stats[i])
        if area < min_area:
            continue
        v0, v1 = max(bv - 1 - layers, 0), bv + bh + 1 + layers
        u0, u1 = max(bu - 1 - layers, 0), bu + bw + 1 + layers
        sub = lab[v0:v1, u0:u1] == i
        for _ in range(layers):  # the lines drawn over the fill's border, to its middle
            grown = cv2.dilate(sub.astype(np.uint8), cross).astype(bool)
            sub = sub | (grown & lines[v0:v1, u0:u1])
        rect = _fill_extent(sub, u0, v0)
        box_area = (rect[2] - rect[0] + 1) * (rect[3] - rect[1] + 1)
        if rect[2] - rect[0] >= 2 and rect[3] - rect[1] >= 2 and sub.sum() >= solid * box_area:
            out.append(rect)
    return out


def _classify_mono_fills(v: ImageView, params: RasterParams) -> None:
    """A monochrome view's solid fills by what they can be in it: in plan the toe-boards (on
    edge), in the front and side views a platform's edge (long), a toe-board on edge (tall), a base
    plate (at the foot) or a tread; the plan's stairs are its dashes (its base plates, mere
    outlines, come from the other views: :func:`_mono_plan_bases`)."""
    m = v.masks
    solid = m.solid if m.solid is not None else np.zeros_like(m.black)
    if v.name == "plan":
        m.toe = solid.copy()
        m.stair = (
            cv2.morphologyEx(m.stair.astype(np.uint8), cv2.MORPH_CLOSE, np.ones((13, 13), np.uint8))
            > 0
        )
        return
    n, lab, stats = label_components(solid.astype(np.uint8), connectivity=8)
    vv = np.flatnonzero(m.black.any(axis=1))
    bottom = int(vv.max()) if len(vv) else 0
    plat = np.zeros(n, bool)
    base = np.zeros(n, bool)
    tread = np.zeros(n, bool)
    toe = np.zeros(n, bool)
    for i in range(1, n):
        bu, bv, bw, bh, area = (int(x) for x in stats[i])
        if area < 12:
            continue
        # treads come stacked: solids of the same width over one another
        alike = (np.abs(stats[1:, 0] - bu) <= 2) & (np.abs(stats[1:, 2] - bw) <= 2)
        if bw * v.s >= params.mono_platform_length and int(alike.sum()) < 3:
            plat[i] = True
        elif bh > 1.5 * bw:
            toe[i] = True  # a toe-board seen on edge
        elif bv + bh - 1 >= bottom - 3:
            base[i] = True
        else:
            tread[i] = True
    m.platform = m.platform | plat[lab]
    m.toe = m.toe | toe[lab]
    m.base = base[lab]
    m.stair = tread[lab]
    # treads and base plates are no tube edges, but a tube line through one (on to both
    # sides of it) is
    drop = cv2.dilate((m.base | m.stair).astype(np.uint8), np.ones((3, 3), np.uint8)) > 0
    h, w = drop.shape
    keep = np.zeros_like(drop)
    for j in np.flatnonzero(base | tread):
        bu, bv, bw, bh = (int(x) for x in stats[j, :4])
        ua, ub = bu - 3, bu + bw + 2
        if ua < 0 or ub >= w:
            continue
        for r in range(max(bv - 1, 0), min(bv + bh + 1, h)):
            if m.tube[r, ua] and m.tube[r, ub]:
                keep[r, bu - 2 : bu + bw + 2] = True
    m.tube = (m.tube & ~drop) | (keep & m.black)


def read_view(v: ImageView, params: RasterParams) -> None:
    """Read a view (its scale ``v.s`` set): its line weight, its tubes' pixel centrelines, its
    board, base plate and tread fills, its stringers, and its reference pixel (the minimum
    centreline end or board corner: the view's origin). Tubes drawn as filled bars or as
    centre lines (:func:`tube_drawing`) are read as their outlines."""
    m = v.masks
    kind = "outline"
    if not m.colour:
        _classify_mono_fills(v, params)
    else:
        _fill_outlines(m, v.s, v.name == "plan", params)
        kind = tube_drawing(m.tube, TUBE_DIAMETER / v.s, params)
        v.drawn = kind
        if kind != "outline":
            _as_outlines(m, kind, TUBE_DIAMETER / v.s)
    # the line weight: of the lines' cores where known (a blurred line's mask is wider)
    v.weight = line_weight(m.tube if m.core is None or not m.core.any() else m.core)
    wpx = TUBE_DIAMETER / v.s
    borders = None
    if m.colour:
        # the fills' borders (boards and treads) with no outline within two pixels of them
        k5 = np.ones((5, 5), np.uint8)
        tread_fill = cv2.morphologyEx(m.stair.astype(np.uint8), cv2.MORPH_OPEN, k5) > 0
        fill = (m.platform | m.toe | tread_fill).astype(np.uint8)
        v.fills_px = fill > 0
        edge = (fill > 0) & ~(cv2.erode(fill, np.ones((3, 3), np.uint8)) > 0)
        lined = cv2.dilate(m.tube.astype(np.uint8), np.ones((5, 5), np.uint8)) > 0
        borders = edge & ~lined
    elif m.darkness is not None and v.name != "plan":
        # blurred monochrome: a tube's line along a board's hatch or a tread fades into it
        v.fills_px = m.platform | m.toe | m.stair
    # in plan the boards lie on their faces, edge to edge with the tubes beside them (in the
    # front and side views most fill borders are a board's end or top, at no tube's edge)
    # (bars and centre lines are drawn whole over the fills: their borders add nothing)
    plan_borders = borders if v.name == "plan" and kind == "outline" else None
    px = centrelines(m.tube, wpx, v.weight, params, borders=plan_borders)
    # filled bars across a base plate: bridged as wide as they are
    v.fills = _board_fills(m, v.weight, wpx if kind == "filled" else v.weight)
    v.treads = _tread_fills(m, v.weight, params.stringer_width / v.s if kind == "filled" else 0)
    stair_px = centrelines(m.stair, params.stringer_width / v.s, 1.0, params)
    # the view's frame: origin at its minimum centreline end / board corner
    feats = [np.array(p) for seg in px for p in seg]
    for key in ("platform", "base", "toe"):
        for r in v.fills[key]:
            feats += [np.array([r[0], r[3]]), np.array([r[2], r[1]])]
    if not feats:
        return
    fa = np.array(feats)
    v.u_ref = float(fa[:, 0].min())
    v.v_ref = float(fa[:, 1].max())
    v.px = px
    v.stair_px = stair_px


def _board_fills(
    m: Masks, weight: float, across: float
) -> dict[str, list[tuple[float, float, float, float]]]:
    """A view's board fills (pixel rectangles), by kind: ``platform``, ``base``, ``toe`` and
    the toe-boards along the rows (``toe_h``) and the columns (``toe_v``); a colour sheet's
    fills out to the middle of the lines drawn over their borders (``weight`` pixels)."""
    lines = m.lines()
    k_base = int(2 * across) + 5  # bridge the tube lines (``across`` px) over a base plate
    nl = max(1, round((weight + 1) / 2)) if m.colour else 0
    return {
        "platform": fill_rects(m.platform, lines | m.black, layers=nl),
        "base": fill_rects(
            _closed(m.base, k_base),
            lines,
            min_area=40,
            solid=0.5,
        ),
        "toe": fill_rects(m.toe, lines, layers=nl),
        "toe_h": fill_rects(m.toe, lines, kernel=(1, 25), layers=nl),
        "toe_v": fill_rects(m.toe, lines, kernel=(25, 1), layers=nl),
    }


def _tread_fills(
    m: Masks, weight: float, stringer_px: float
) -> list[tuple[float, float, float, float]]:
    """A view's stair treads (pixel rectangles): a tread crossed by a rail's outline (lines
    ``weight`` pixels thick) is still one tread, the lines across it bridged; stringers drawn
    as filled bars ``stringer_px`` wide (0: as lines) dropped first (the treads are the
    stair's runs along the rows three stringer widths long or more)."""
    stair = m.stair.astype(np.uint8)
    if stringer_px > 0:
        run = max(9, round(3 * stringer_px))
        stair = np.asarray(
            cv2.morphologyEx(stair, cv2.MORPH_OPEN, np.ones((1, run), np.uint8)), np.uint8
        )
    k = int(2 * weight) + 3
    treads = cv2.morphologyEx(stair, cv2.MORPH_CLOSE, np.ones((k, 1), np.uint8))
    tread_m = cv2.morphologyEx(treads, cv2.MORPH_OPEN, np.ones((5, 5), np.uint8))
    return fill_rects(tread_m.astype(bool), np.zeros_like(m.stair), min_area=30)


def finish_view(v: ImageView, params: RasterParams) -> None:
    """The view's segments in view metres (after its reference pixel is set)."""
    px, stair_px = v.px, v.stair_px
    tol = params.view_tol_px * v.s
    deg = params.axis_deg
    segs = [Seg(v.ab(p), v.ab(q), orientation(v.ab(p), v.ab(q), deg)) for p, q in px]
    merged = merge_segs(segs, tol, gap=params.merge_gap, min_gap=params.min_tube_gap)
    v.tubes = _bridge_fills(v, merged, tol, params)
    v.stringers = [Seg(v.ab(p), v.ab(q), orientation(v.ab(p), v.ab(q), deg)) for p, q in stair_px]


def _bridge_fills(v: ImageView, segs: list[Seg], tol: float, params: RasterParams) -> list[Seg]:
    """Collinear axis-parallel segments one tube where the gap between them lies over a fill
    (a board or a tread: ``v.fills_px``): along the gap, the centreline or one of the tube's
    edges is over the fill for at least :attr:`RasterParams.fill_cover` of its length (an
    outline drawn over a fill's border, or across a thin fill, can fade into it under blur and
    JPEG).

    On a blurred monochrome sheet (``v.masks.darkness`` set) a horizontal tube's end short of
    the nearest upright line across it (within half a metre) reaches that line the same way:
    where a deck's hatched edge and a stair head blur into a tube's line, its start fades too,
    and a member ends at a node, never over a board."""
    if v.fills_px is None:
        return segs
    fill = v.fills_px
    h, w = fill.shape
    cover, reach = params.fill_cover, params.bridge_reach

    def over(lo: float, hi: float, ax: int, at: float) -> bool:
        if hi <= lo:
            return False
        t = np.linspace(lo, hi, max(5, int((hi - lo) / v.s)))
        for off in (0.0, _RADIUS, -_RADIUS):
            ab = np.zeros((len(t), 2))
            ab[:, ax] = t
            ab[:, 1 - ax] = at + off
            uu = np.clip(np.rint(v.u_ref + ab[:, 0] / v.s).astype(int), 0, w - 1)
            vv = np.clip(np.rint(v.v_ref - ab[:, 1] / v.s).astype(int), 0, h - 1)
            if float(fill[vv, uu].mean()) >= cover:
                return True
        return False

    out = [s for s in segs if s.orient == "i"]
    for orient, ax in (("h", 0), ("v", 1)):
        lanes: list[list[Seg]] = []
        for sg in sorted((s for s in segs if s.orient == orient), key=lambda s: s.p[1 - ax]):
            if lanes and abs(lanes[-1][0].p[1 - ax] - sg.p[1 - ax]) < tol:
                lanes[-1].append(sg)
            else:
                lanes.append([sg])
        for lane in lanes:
            lane.sort(key=lambda s: min(s.p[ax], s.q[ax]))
            cur = lane[0]
            for nxt in lane[1:]:
                lo = max(cur.p[ax], cur.q[ax])
                hi = min(nxt.p[ax], nxt.q[ax])
                if over(lo, hi, ax, float(cur.p[1 - ax])):
                    p = cur.p.copy()
                    q = cur.q.copy()
                    p[ax] = min(cur.p[ax], cur.q[ax])
                    q[ax] = max(nxt.p[ax], nxt.q[ax])
                    cur = Seg(p, q, orient)
                else:
                    out.append(cur)
                    cur = nxt
            out.append(cur)
    if v.masks.darkness is None:
        return out
    cross = [s for s in out if s.orient == "v"]
    for k, sg in enumerate(out):
        if sg.orient != "h":
            continue
        z = float(sg.p[1])
        lo, hi = sorted((float(sg.p[0]), float(sg.q[0])))
        ups = [
            float(c.p[0])
            for c in cross
            if min(c.p[1], c.q[1]) - tol <= z <= max(c.p[1], c.q[1]) + tol
        ]
        left = [x for x in ups if lo - reach <= x < lo - tol - _RADIUS]
        right = [x for x in ups if hi + tol + _RADIUS < x <= hi + reach]
        if any(abs(x - lo) <= tol + _RADIUS for x in ups):
            left = []
        if any(abs(x - hi) <= tol + _RADIUS for x in ups):
            right = []
        # the gap from the upright's outline (its line's pixels are no fill)
        if left and over(max(left) + _RADIUS, lo, 0, z):
            lo = max(left)
        if right and over(hi, min(right) - _RADIUS, 0, z):
            hi = min(right)
        out[k] = Seg(np.array([lo, z]), np.array([hi, z]), "h")
    return out


def _offsets(view: ImageView, orient: str) -> list[float]:
    """The offsets (b of the horizontal tubes, a of the vertical ones) of a view's tubes of
    one orientation, view metres."""
    ax = 1 if orient == "h" else 0
    return [float(s.p[ax]) for s in view.tubes if s.orient == orient]


def _median_shift(ref: list[float], other: list[float], tol: float, reach: float = 0.0) -> float:
    """Median of (other - nearest ref) over the values of ``other`` within ``tol`` of one,
    after the coarse shift (within ``reach``) that brings the most of them within ``tol``
    (none where ``reach`` is 0; the smaller of equals)."""
    if not ref or not other:
        return 0.0
    r = np.asarray(ref)
    o_arr = np.asarray(other)
    coarse = 0.0
    if reach > 0:
        cands = (o_arr[:, None] - r[None, :]).ravel()
        cands = np.concatenate([[0.0], cands[np.abs(cands) <= reach]])

        def hits(c: float) -> int:
            return int((np.abs(o_arr[:, None] - c - r[None, :]).min(axis=1) <= tol).sum())

        best = max(hits(float(c)) for c in cands)
        # the shift the most values agree with; of those, the nearest to none
        coarse = min((float(c) for c in cands if hits(float(c)) == best), key=abs)
        if hits(0.0) == best:
            coarse = 0.0
    d = [o - coarse - float(r[np.argmin(np.abs(r - o + coarse))]) for o in other]
    near = [x for x in d if abs(x) <= tol]
    return coarse + (float(np.median(near)) if near else 0.0)


def align_views(views: dict[str, ImageView], params: RasterParams) -> None:
    """Align the views on the centrelines they share (sub-pixel): the plan's x on the front
    view's uprights, the side view's z on the front view's levels, its y on the plan's lines."""
    fr, pl, sd = views.get("front"), views.get("plan"), views.get("side")
    if fr is None:
        return
    tol = params.align_tol
    # a colour plan without base plate fills (drawn as outlines or hatched) has its origin
    # off the front view's: the coarse shift most centrelines agree with first
    reach = (
        params.align_reach
        if pl is not None and pl.masks.colour and not pl.fills.get("base")
        else 0.0
    )
    if pl is not None:
        d = _median_shift(_offsets(fr, "v"), _offsets(pl, "v"), tol, reach)
        pl.u_ref += d / pl.s
        finish_view(pl, params)
    if sd is not None:
        d = _median_shift(_offsets(fr, "h"), _offsets(sd, "h"), tol)
        sd.v_ref -= d / sd.s
        if pl is not None and not pl.masks.colour:
            # a monochrome plan draws its base plates as mere outlines (no fill gives its
            # frame's minimum y): the plan's y on the side view's uprights instead
            long_h = [
                float(t.p[1]) for t in pl.tubes if t.orient == "h" and abs(t.q[0] - t.p[0]) > 0.5
            ]
            # on the side view's uprights: its long verticals (a stringer's outline, read as
            # a tube's where its dashes run together, is a flight's height at most)
            side_v = [t for t in sd.tubes if t.orient == "v"]
            tallest = max((abs(t.q[1] - t.p[1]) for t in side_v), default=0.0)
            uprights = [float(t.p[0]) for t in side_v if abs(t.q[1] - t.p[1]) >= 0.5 * tallest]
            d = _median_shift(uprights, long_h, 2 * tol)
            pl.v_ref -= d / pl.s
            finish_view(pl, params)
        elif pl is not None:
            d = _median_shift(_offsets(pl, "h"), _offsets(sd, "v"), tol, reach)
            sd.u_ref += d / sd.s
        finish_view(sd, params)


def _bands(profile: FloatArray, k: int, width: int = 5) -> float:
    """The ink in the ``k`` fullest non-overlapping bands ``width`` pixels wide of a
    profile (n,) (ink per row or column)."""
    sums = np.convolve(np.asarray(profile, np.float64), np.ones(width), mode="valid")
    total = 0.0
    for _ in range(k):
        if not len(sums) or sums.max() <= 0:
            break
        i = int(np.argmax(sums))
        total += float(sums[i])
        sums[max(i - width + 1, 0) : i + width] = 0.0
    return total


def _is_frame(piece: BoolImage, params: RasterParams) -> bool:
    """Whether a connected piece of ink (its box's crop (h, w)) is a frame, a border or a
    title block's outline: nearly all of it (:attr:`RasterParams.frame_fraction`) within
    :attr:`RasterParams.frame_band` pixels of its box's edges."""
    b = params.frame_band
    inner = piece[b:-b, b:-b] if min(piece.shape) > 2 * b else piece[:0, :0]
    total = int(np.count_nonzero(piece))
    return total > 0 and int(np.count_nonzero(inner)) <= (1 - params.frame_fraction) * total


def find_view_boxes(m: Masks, params: RasterParams) -> list[tuple[int, int, int, int]]:
    """The boxes (u0, v0, u1, v1) of a sheet's views, largest first, three at most: its
    drawing (in colour, the scaffold's inks and fills; in monochrome, the large black pieces)
    joined into regions (:attr:`RasterParams.view_join_px`), large enough and no
    dimension."""
    geo = m.tube | m.platform | m.toe | m.stair | m.base
    if not m.colour:
        geo = m.black.copy()
        n, lab, stats = label_components(geo.astype(np.uint8), connectivity=8)
        keep = np.zeros(n, bool)
        for i in range(1, n):
            u, v, w, h = (int(x) for x in stats[i, :4])
            keep[i] = min(w, h) >= params.mono_view_min_px and not _is_frame(
                lab[v : v + h, u : u + w] == i, params
            )
        geo = keep[lab]
    join = params.view_join_px
    d = cv2.dilate(geo.astype(np.uint8), np.ones((join, join), np.uint8))
    n, lab, stats = label_components(d, connectivity=8)
    boxes = []
    for i in range(1, n):
        u, v, w, h, _ = (int(x) for x in stats[i])
        if w < params.view_min_px or h < params.view_min_px:
            continue
        sub = geo[v : v + h, u : u + w]
        total = int(np.count_nonzero(sub))
        if total < params.view_min_ink:
            continue
        # a dimension (a long line between its extension lines: blurred, their ink joins
        # into one piece as wide as a view) has most of its ink in a band of a few pixels
        band = max(_bands(sub.sum(axis=ax), 1) for ax in (0, 1))
        if band >= params.dimension_band * total:
            continue
        # a chain of dimensions over an overall one (their lines and extension lines one
        # piece, as tall as a view): nearly all its ink in a few bands
        if max(_bands(sub.sum(axis=ax), 3) for ax in (0, 1)) >= params.chain_band * total:
            continue
        boxes.append((u, v, u + w, v + h))
    boxes.sort(key=lambda b: -(b[2] - b[0]) * (b[3] - b[1]))
    return boxes[:3]


def _overlap(a: tuple[int, int], b: tuple[int, int]) -> float:
    """The overlap of two pixel ranges over the shorter one's length (0 to 1)."""
    lo, hi = max(a[0], b[0]), min(a[1], b[1])
    return max(0.0, hi - lo) / max(1, min(a[1] - a[0], b[1] - b[0]))


def layout_names(boxes: list[tuple[int, int, int, int]]) -> tuple[list[str], str]:
    """The views of three boxes (u0, v0, u1, v1) from their layout, and which projection:
    the front view shares its columns with the plan (x) and its rows with the side view (z);
    the plan above it is third angle (side view right of it), below it first angle (side
    view left)."""
    best = (-1.0, 0, 1, 2)
    for f in range(3):
        j, k = (i for i in range(3) if i != f)
        for plan, side in ((j, k), (k, j)):
            fb, pb, sb = boxes[f], boxes[plan], boxes[side]
            score = _overlap((fb[0], fb[2]), (pb[0], pb[2])) + _overlap(
                (fb[1], fb[3]), (sb[1], sb[3])
            )
            score -= _overlap((fb[1], fb[3]), (pb[1], pb[3])) + _overlap(
                (fb[0], fb[2]), (sb[0], sb[2])
            )
            if score > best[0]:
                best = (score, f, plan, side)
    _, f, plan, side = best
    out = [""] * 3
    out[f], out[plan], out[side] = "front", "plan", "side"
    above = (boxes[plan][1] + boxes[plan][3]) < (boxes[f][1] + boxes[f][3])
    return out, "third-angle" if above else "first-angle"


def third_angle_names(boxes: list[tuple[int, int, int, int]]) -> list[str]:
    """Third-angle layout: plan above the front view, side right of it."""
    cy = [(b[1] + b[3]) / 2 for b in boxes]
    cx = [(b[0] + b[2]) / 2 for b in boxes]
    plan = int(np.argmin(cy))
    rest = [i for i in range(3) if i != plan]
    side = max(rest, key=lambda i: cx[i])
    front = next(i for i in rest if i != side)
    out = [""] * 3
    out[plan], out[side], out[front] = "plan", "side", "front"
    return out


FILE_ORDER = ("front", "side", "plan")
"""The views of images without captions, one view each, in the order they are given."""


def name_views(
    name: str,
    boxes: list[tuple[int, int, int, int]],
    texts: list[Text],
    problem: Callable[[str], None],
    params: RasterParams,
    *,
    index: int = 0,
    n_images: int = 1,
) -> tuple[list[str | None], dict[str, str]]:
    """Which view each box (u0, v0, u1, v1) of the image ``name`` is, and how each was told:
    its caption (``FRONT VIEW`` anywhere near it: under, above, beside; :func:`_captions`);
    else, on a sheet of three views, their layout (third or first angle,
    :func:`layout_names`); else, one view to an image among several, the order the images are
    given in (:data:`FILE_ORDER`, the ``index``-th of ``n_images``). A view none of these
    names is a ``problem`` (``None``)."""
    names = _captions(boxes, texts, params)
    how = {n: "caption" for n in names if n is not None}
    unknown = [i for i, n in enumerate(names) if n is None]
    if not unknown:
        return names, how
    if len(boxes) == 3:
        lay, angle = layout_names(boxes)
        taken = {n for n in names if n is not None}
        for i in unknown:
            if lay[i] not in taken:
                names[i] = lay[i]
                how[lay[i]] = f"{angle} layout"
    elif len(boxes) == 1 and n_images > 1 and index < len(FILE_ORDER):
        names[0] = FILE_ORDER[index]
        how[FILE_ORDER[index]] = "file order (front, side, plan)"
    left = [i for i, n in enumerate(names) if n is None]
    if left:
        problem(
            f"{name}: {len(left)} view(s) without a readable caption and no layout to tell "
            "them apart; caption them FRONT VIEW, SIDE VIEW, PLAN VIEW, or give one image per "
            "view in the order front, side, plan"
        )
    return names, how


def _box_distance(uv: tuple[float, float], box: tuple[int, int, int, int]) -> float:
    """Pixels from a point (u, v) to a box (0 inside it)."""
    du = max(box[0] - uv[0], 0.0, uv[0] - box[2])
    dv = max(box[1] - uv[1], 0.0, uv[1] - box[3])
    return float(np.hypot(du, dv))


def _captions(
    boxes: list[tuple[int, int, int, int]], texts: list[Text], params: RasterParams
) -> list[str | None]:
    """The view each box's caption names: captions (texts naming a view) and boxes paired
    nearest first (a caption's distance from its box's edge or centre to the view's box, at
    most :attr:`RasterParams.caption_distance`; a caption under a box nearer by
    :attr:`RasterParams.caption_under_bonus`), each caption and each box paired once."""
    pairs = []
    for t in texts:
        view = view_in_caption(t.text.upper().replace(" ", ""), _CAPTION_ORDER)
        if view is None:
            continue
        corners = [(float(t.box[0]), float(t.box[1])), (float(t.box[2]), float(t.box[3]))]
        uc, vc = t.centre
        for i, b in enumerate(boxes):
            d = min(_box_distance(c, b) for c in [*corners, t.centre])
            if b[0] <= uc <= b[2] and vc >= b[3]:
                d -= params.caption_under_bonus
            if d <= params.caption_distance:
                pairs.append((d, i, id(t), view))
    names: list[str | None] = [None] * len(boxes)
    used: set[int] = set()
    for _, i, tid, view in sorted(pairs, key=lambda p: (p[0], p[1])):
        if names[i] is None and tid not in used and view not in names:
            names[i] = view
            used.add(tid)
    return names
