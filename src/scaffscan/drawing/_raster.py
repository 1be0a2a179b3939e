"""Raster design sheets to a 3D design (docs/drawings.md): views, lines, dimensions, 3D tubes.

The method of the design-compliance study, without its hand step and its board bias:

1. Deskew: the dominant angle of the long lines (probabilistic Hough), rotated back.
2. Views: the connected drawing regions (colour, or in monochrome the large black components);
   which is which from their captions (read by OCR), else from the third-angle layout.
3. Dimensions: each number (OCR) matched to the dimension line under (or right of) it and to its
   two extension lines; the scale is the annotated length over the pixel length (over all
   dimensions; the title block's scale a check).
4. Per view: segmentation by colour (tube, platform, toe-board, stair, base plate), Canny +
   probabilistic Hough, each line refined by least squares on its pixels (along the view's axes
   where within a degree of them), the two edges of a tube paired into one centreline
   (parallel, a tube width apart where they run together), endpoints from the pixel runs;
   boards as the rectangles of their fills, edge to edge (the tube line over a fill's border is
   counted in, so no edge-versus-centreline bias).
5. 3D: endpoints matched across two views (front and plan share x, front and side z, side and
   plan y) and validated in the third (a tube seen end-on is a ring there, one seen along its
   length two edge lines); redundant candidates removed by structural priors: members are split
   at and end on the upright grid's nodes, guardrails and braces lie on the outer face, decks on
   the transoms' tops.
"""

from __future__ import annotations

import itertools
import logging
import os
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import cv2
import numpy as np
import numpy.typing as npt

from scaffscan._sheet_colours import BLACK, SHEET_PALETTE, STAIR_BGR, TUBE_BGR
from scaffscan.drawing._model import DesignResult, assemble_design, checked_file, design_origin
from scaffscan.errors import InvalidInputError
from scaffscan.geometry import RigidTransform
from scaffscan.model import (
    TUBE_DIAMETER,
    Board,
    Component,
    ComponentKind,
    ScaffoldModel,
    Stair,
    Tube,
)
from scaffscan.typing import FloatArray

__all__ = ["read_raster_design"]

U8 = npt.NDArray[np.uint8]
BoolA = npt.NDArray[np.bool_]
_R = TUBE_DIAMETER / 2
STRINGER_WIDTH = 0.04
RING_MIN = 0.55
"""Diagonal-to-axis ink ratio above which a tube is seen end on (see :func:`_ring`)."""
RING_CLOSED = 0.65
"""On a blurred monochrome sheet, the darkness a ring keeps all the way round, as a fraction
of its tube lines' (see :func:`_ring_closed`)."""
_OCR: Any = None


def _label(
    mask: npt.NDArray[Any], *, connectivity: int
) -> tuple[int, npt.NDArray[np.int32], npt.NDArray[np.int32]]:
    """Connected components of a mask (H, W): their number, the label image and the stats
    (``cv2.connectedComponentsWithStats``), as plain numpy arrays."""
    n, lab, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=connectivity)
    return int(n), np.asarray(lab, dtype=np.int32), np.asarray(stats, dtype=np.int32)


def _a(values: Any) -> FloatArray:
    return np.asarray(values, dtype=np.float64)


def _f32(values: Any) -> npt.NDArray[np.float32]:
    return np.asarray(values, dtype=np.float32)


def _ocr() -> Any:
    global _OCR
    if _OCR is None:
        logging.getLogger("RapidOCR").setLevel(logging.WARNING)
        from rapidocr import RapidOCR

        _OCR = RapidOCR()
        logging.getLogger("RapidOCR").setLevel(logging.WARNING)
    return _OCR


def _read_text(crop: U8) -> tuple[str, float]:
    """Recognise one line of text in a crop (BGR); (text, score)."""
    pad = cv2.copyMakeBorder(crop, 8, 8, 8, 8, cv2.BORDER_CONSTANT, value=(255, 255, 255))
    out = _ocr()(pad, use_det=False, use_cls=False)
    txts = getattr(out, "txts", None) or ()
    scores = getattr(out, "scores", None) or ()
    if not txts:
        return "", 0.0
    return str(txts[0]).strip(), float(scores[0]) if scores else 0.0


# --- masks --------------------------------------------------------------------------------------


@dataclass
class _Masks:
    tube: BoolA
    platform: BoolA
    toe: BoolA
    stair: BoolA
    base: BoolA
    black: BoolA
    colour: bool
    ink: npt.NDArray[np.float32]
    solid: BoolA | None = None  # monochrome: solid fills (classified per view)
    core: BoolA | None = None  # colour: the tube lines within their half-darkness width
    # blurred monochrome: the darkness (H, W) over the sheet's paper-to-ink contrast, and
    # its typical value on the tube lines' middles (for :func:`_ring_closed`)
    darkness: npt.NDArray[np.float32] | None = None
    line_dark: float = 0.0

    def lines(self) -> BoolA:
        return self.tube | self.black | self.stair


def _masks(img: U8) -> _Masks:
    b, g, r = cv2.split(img)
    mx = cv2.max(cv2.max(b, g), r)
    mn = cv2.min(cv2.min(b, g), r)
    sat = cv2.subtract(mx, mn)
    colourful = int(cv2.countNonZero((sat > 80).astype(np.uint8)))
    inked = int(cv2.countNonZero((mn < 200).astype(np.uint8)))
    if colourful > 0.02 * max(1, inked):
        # lines: a quarter of the ink's contrast (thin lines fade under blur and JPEG);
        # fills: half of it (their borders where they are)
        blue = cv2.subtract(b, cv2.max(g, r))
        strong = blue[blue > 25]
        # half the lines' peak contrast: blurred lines stay about as thin as drawn
        thr = max(25.0, 0.5 * float(np.percentile(strong, 90))) if strong.size else 25.0
        platform = (cv2.subtract(r, b) > 120) & (cv2.subtract(g, b) > 90)
        toe = cv2.subtract(g, cv2.max(b, r)) > 70
        tube = (blue > thr) & (b > 60)
        pure = tube.copy()
        stair = (cv2.subtract(r, g) > 90) & (cv2.subtract(r, b) > 90)
        # the thin lines of a blurred or JPEG-compressed sheet, faded out of those colour
        # tests: by the hue of what they do to their background, or (a tube line between
        # two fills) by being bluer than both; never a pixel drawn in another colour
        # (a sheet drawn in its palette alone, every ink pixel a pure colour, has none)
        line = np.zeros(tube.shape, bool)
        if not _sharp(img, np.asarray(mn, np.uint8)):
            by_ink, line = _ink_lines(img, (TUBE_BGR, STAIR_BGR, BLACK))
            # bluer by two measures: blue less the larger of green and red (over a deck or
            # a toe-board), and blue in excess of green (none below zero), which is zero on
            # paper, on the red and black inks, on their blurred blends with paper and on
            # every fill: a tube line inside a thin red fill (a stair tread seen on edge in
            # the side view, a guardrail's edge over it) is no bluer by the first than the
            # pink fringe 3 px away where the tread fades into the paper, and by its
            # luminance no line (the tread is dark), so under JPEG the edge, and the
            # guardrail with it, was lost
            bluer = (
                _bluer_lines(_f32(cv2.subtract(b, cv2.max(g, r), dtype=cv2.CV_32F)))
                | _bluer_lines(_f32(cv2.subtract(b, g)))
            ) & (mn < 160)
            more = (by_ink[0] | bluer) & ~tube
            tube |= more & ~_in_palette(img, more, [c for c in SHEET_PALETTE if c != TUBE_BGR])
            more = by_ink[1] & ~stair
            stair |= more & ~_in_palette(img, more, [c for c in SHEET_PALETTE if c != STAIR_BGR])
        grey = (sat < 30) & (mx < 190) & (mn > 70)
        # a base plate is a fill, not the thin greyish seam blur leaves along a line
        grey = (
            cv2.morphologyEx(grey.astype(np.uint8), cv2.MORPH_OPEN, np.ones((3, 3), np.uint8)) > 0
        )
        base = grey & ~tube
        black = (mx < 150) & (sat < 60)
        # the tubes' ink for their end-on rings (:func:`_ring`): their darkness, within the
        # lines' half-darkness width (a blurred line's flanks, JPEG's ringing around it,
        # would fill a crossing's diagonals); or the tube colour where it is pure
        dark = 255.0 - cv2.cvtColor(img, cv2.COLOR_BGR2GRAY).astype(np.float32)
        core = tube & (line | pure)
        ink = np.where(core, dark / 255.0, 0.0).astype(np.float32)
        return _Masks(tube, platform, toe, stair, base, black, True, ink, core=core)
    return _mono_masks(img)


SHARP = 0.95
"""Fraction of a colour sheet's ink pixels in a pure palette colour above which its lines are
taken as drawn (no blur, no JPEG, no rotation blending them): no faded lines sought."""


def _sharp(img: U8, mn: U8) -> bool:
    """Whether a sheet (H, W, 3) is drawn as it was drawn: at least :data:`SHARP` of its ink
    pixels (a sample of those whose darkest channel ``mn`` (H, W) is below 200) show a pure
    palette colour (black on a monochrome sheet)."""
    sample = img[::4, ::4][mn[::4, ::4] < 200]
    if not len(sample):
        return True
    hit = _in_palette(sample[None], np.ones((1, len(sample)), bool), SHEET_PALETTE)
    return bool(hit.mean() >= SHARP)


def _in_palette(
    img: U8, where: BoolA, colours: Sequence[tuple[int, ...]], *, tol: int = 24
) -> BoolA:
    """Of the pixels ``where`` (H, W), those an image (H, W, 3) shows in one of ``colours``
    (BGR) to within ``tol`` in every channel (H, W): a pixel drawn in that colour, no mixture
    of it with a line."""
    out = np.zeros(img.shape[:2], bool)
    vv, uu = np.nonzero(where)
    px = img[vv, uu].astype(np.int16)
    hit = np.zeros(len(vv), bool)
    for c in colours:
        hit |= np.abs(px - np.asarray(c, np.int16)).max(axis=1) <= tol
    out[vv[hit], uu[hit]] = True
    return out


_LUMA = np.array([0.114, 0.587, 0.299], np.float32)  # BGR weights of the luminance


def _ink_lines(
    img: U8,
    inks: Sequence[tuple[int, int, int]],
    *,
    min_contrast: float = 20.0,
    chroma_sigma: float = 2.0,
    dilution: tuple[float, float] = (0.25, 1.25),
    max_residual: float = 0.4,
) -> tuple[list[BoolA], BoolA]:
    """Thin lines of an image (H, W, 3) BGR told apart by their ink: for each of ``inks``
    a mask (H, W), and the mask of all the lines (H, W).

    A line is where the luminance lies at least ``min_contrast`` (grey levels) and at least
    half its local peak below its closing (7 px: lines up to about 5 px wide; a fill is no
    line); JPEG keeps the luminance sharp where it smears the colour. Its ink is the one that
    best explains the change of colour the line makes to its background (a 9 px median):
    the change (smoothed by ``chroma_sigma`` pixels, over JPEG's colour blocks) has the
    luminance of ``alpha`` times the ink's change and a chroma along the ink's, shrunk by a
    factor in ``dilution`` (blur and JPEG spread a thin line's colour thinner than its
    darkness); the residual of the chroma, over the line's luminance change, decides (none
    within ``max_residual``: a line of another colour, a board seen on edge, is in none). A
    line in one ink keeps its hue over any fill (a blue line over a yellow deck is bluer
    than the deck, a red one redder), so no fixed colour threshold is needed.
    """
    gray = cv2.cvtColor(img, cv2.COLOR_BGR2GRAY)
    k7 = np.ones((7, 7), np.uint8)
    drop = cv2.morphologyEx(gray, cv2.MORPH_CLOSE, k7).astype(np.float32) - gray
    peak = cv2.dilate(drop, np.ones((3, 3), np.uint8))
    line = (drop >= min_contrast) & (drop >= 0.5 * peak)
    vv, uu = np.nonzero(line)
    out = [np.zeros(line.shape, bool) for _ in inks]
    if not len(vv):
        return out, line
    bg_img = cv2.medianBlur(img, 9).astype(np.float32)
    change = cv2.GaussianBlur(img.astype(np.float32) - bg_img, (0, 0), chroma_sigma)
    d = change[vv, uu]
    bg = bg_img[vv, uu]

    def split(x: FloatArray) -> tuple[FloatArray, FloatArray]:
        y = x @ _LUMA
        return y, np.stack([x[:, 0] - y, x[:, 2] - y], axis=1)  # (B - Y, R - Y)

    dy, dc = split(d.astype(np.float64))
    res = []
    for ink in inks:
        ey, ec = split(np.asarray(ink, np.float64)[None, :] - bg)
        alpha = dy / np.where(np.abs(ey) > 1.0, ey, -1.0)
        ee = np.maximum((ec * ec).sum(axis=1), 1e-6)
        gamma = (dc * ec).sum(axis=1) / ee / np.where(np.abs(alpha) > 1e-6, alpha, 1e-6)
        gamma = np.clip(gamma, *dilution)
        fit = dc - (alpha * gamma)[:, None] * ec
        r = np.linalg.norm(fit, axis=1) / np.maximum(np.abs(dy), 1.0)
        res.append(np.where((alpha > 0) & (ey < -1.0), r, np.inf))
    rs = np.stack(res, axis=1)
    best = np.where(rs.min(axis=1) <= max_residual, np.argmin(rs, axis=1), -1)
    for k, m in enumerate(out):
        sel = best == k
        m[vv[sel], uu[sel]] = True
    return out, line


def _middle(x: npt.NDArray[np.float32]) -> BoolA:
    """Where a line strength ``x`` (H, W) peaks across its line: a maximum (ties kept) along
    the row or the column, whichever it bends more along."""
    pad = np.pad(x, 1, mode="edge")
    c = pad[1:-1, 1:-1]
    lf, rt, up, dn = pad[1:-1, :-2], pad[1:-1, 2:], pad[:-2, 1:-1], pad[2:, 1:-1]
    across_row = (2 * c - lf - rt) >= (2 * c - up - dn)
    return np.asarray(np.where(across_row, (c >= lf) & (c >= rt), (c >= up) & (c >= dn)))


def _bluer_lines(blueness: npt.NDArray[np.float32], *, min_rise: float = 12.0) -> BoolA:
    """Thin lines bluer than what is on both sides of them (H, W): where a blueness (H, W)
    (blue less the larger of green and red, or blue in excess of green: see :func:`_masks`),
    smoothed over JPEG's colour blocks (1 px), rises at least ``min_rise`` over both its
    values 3 px away (up and down, or left and right: a line across a thin fill is bluer than
    the fill next to it, if not than the paper past the fill), at its middle
    (:func:`_middle`: the smoothing widens no line). Only the tube ink is bluer than every
    fill, so this finds a tube line where it runs between two fills (a deck seen on edge
    under a toe-board) or inside one, and shows no darker than them (the caller keeps the
    coloured pixels: white between two red lines is bluer than they are)."""
    sm = cv2.GaussianBlur(blueness, (0, 0), 1.0)
    d = 3
    pad = np.pad(sm, d, mode="edge")
    c = pad[d:-d, d:-d]
    across_v = c - np.maximum(pad[: -2 * d, d:-d], pad[2 * d :, d:-d])
    across_h = c - np.maximum(pad[d:-d, : -2 * d], pad[d:-d, 2 * d :])
    rise = np.maximum(across_v, across_h)
    return (rise >= min_rise) & _middle(rise)


def _mono_masks(img: U8) -> _Masks:
    """Monochrome: classes by texture. A 45° hatch (thin anti-diagonal lines a hatch pitch apart
    along a row) is a platform seen on its face, a cross-hatch a toe-board; solid fills (at
    least 3 px thick) are boards seen on edge, treads and base plates (told apart per view, see
    :func:`_mono_view`); short isolated dashes are stringers; the rest of the black lines are
    tube outlines."""
    gray = np.asarray(cv2.cvtColor(img, cv2.COLOR_BGR2GRAY), np.uint8)
    ink_ = _mono_ink(gray, sharp=_sharp(img, gray))
    blk, tone = ink_.black, ink_.tone
    k3 = np.ones((3, 3), np.uint8)
    solid = cv2.morphologyEx(ink_.fill.astype(np.uint8), cv2.MORPH_OPEN, k3) > 0
    near_solid = cv2.dilate(solid.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0
    kd = np.eye(7, dtype=np.uint8)  # along (1, 1): u - v constant
    ka = np.ascontiguousarray(np.fliplr(kd))  # along (1, -1): u + v constant
    w8 = ink_.wide.astype(np.uint8)
    dm = (cv2.morphologyEx(w8, cv2.MORPH_OPEN, kd) > 0) & ~near_solid
    da = (cv2.morphologyEx(w8, cv2.MORPH_OPEN, ka) > 0) & ~near_solid

    def shifted(m: BoolA, du: int) -> BoolA:
        out = np.zeros_like(m)
        if du > 0:
            out[:, du:] = m[:, :-du]
        else:
            out[:, :du] = m[:, -du:]
        return out

    # a hatch: parallel diagonals a pitch apart (a brace's two edges are farther apart); a
    # cross-hatch: diagonals crossed by diagonals a few pixels away
    per_a = da & (shifted(da, 8) | shifted(da, -8))
    per_m = dm & (shifted(dm, 8) | shifted(dm, -8))
    dmd = cv2.dilate(per_m.astype(np.uint8), k3) > 0
    dad = cv2.dilate(per_a.astype(np.uint8), k3) > 0
    # the outlines and tube lines through a hatch stay whole; the hatch's regions end at the
    # long horizontal lines and at the uprights' (transoms') edge pairs, a tube width apart
    # (the most common spacing of long vertical lines), not at a stringer's narrower pair
    long_h = cv2.morphologyEx(w8, cv2.MORPH_OPEN, np.ones((1, 15), np.uint8)) > 0
    long_v = cv2.morphologyEx(w8, cv2.MORPH_OPEN, np.ones((15, 1), np.uint8)) > 0
    long_hv = long_h | long_v
    vv, uu = np.nonzero(long_v)
    gaps = np.diff(uu)[np.diff(vv) == 0]
    gaps = gaps[(gaps >= 6) & (gaps <= 40)]
    cuts = long_h.copy()
    if len(gaps):
        tw = int(np.bincount(gaps).argmax())
        for g in (tw - 1, tw, tw + 1):
            cuts |= long_v & (shifted(long_v, g) | shifted(long_v, -g))
    # crossings everywhere (a brace's edge over a hatch crosses it along one line only)
    xpx = (per_a & dmd) | (per_m & dad)
    dense = cv2.blur(xpx.astype(np.float32), (9, 9)) > 0.25
    through = long_v & ~cuts
    cross = _hatch_rects(xpx & dense, blk, cuts, through)
    if tone.any():  # a fused cross-hatch is solid grey: no pitch to close, no paper gap over
        cross |= _hatch_rects(tone, blk, cuts, through, close=1)
    hatch = _hatch_rects(((per_a & ~dmd) | (per_m & ~dad)) & ~cross, blk, cuts, through)
    grown = cv2.dilate((hatch | cross).astype(np.uint8), np.ones((3, 3), np.uint8)) > 0
    hatch_px = (da | dm) & grown & ~long_hv
    interior = cv2.erode(solid.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0
    lines = blk & ~hatch_px & ~interior
    # dashes: small pieces of line on their own
    _, lab, stats = _label(lines.astype(np.uint8), connectivity=8)
    small = (np.maximum(stats[:, 2], stats[:, 3]) <= 12) & (stats[:, 4] <= 30)
    small[0] = False
    dash = small[lab]
    tube = lines & ~dash
    if not ink_.sharp:
        # the tubes' ink for their end-on rings (:func:`_ring`): their darkness over their
        # lines' full width (a line's middle alone misses a ring drawn between two pixels)
        near = cv2.dilate(tube.astype(np.uint8), k3) > 0
        ink = np.where(near & ink_.wide, 255 - gray, 0).astype(np.float32)
    else:
        ink = np.where(tube, 255 - gray, 0).astype(np.float32)
    z = np.zeros_like(blk)
    m = _Masks(tube, hatch, cross, dash, z.copy(), blk, False, ink)
    m.solid = solid
    if ink_.darkness is not None and tube.any():
        m.darkness = ink_.darkness
        m.line_dark = float(np.median(ink_.darkness[tube]))
    return m


@dataclass
class _MonoInk:
    """What a monochrome sheet (H, W) shows in black, each (H, W): ``black`` its lines and
    fills as drawn (lines about a pixel wide); ``fill`` the pixels its solid fills are found
    in; ``wide`` its lines at their full width (where hatch lines are sought); ``tone`` its
    even grey fills (a hatch too fine for the sheet's blur, fused)."""

    black: BoolA
    fill: BoolA
    wide: BoolA
    tone: BoolA
    sharp: bool
    darkness: npt.NDArray[np.float32] | None = None  # blurred: (paper - grey) / contrast


def _mono_ink(gray: U8, *, sharp: bool) -> _MonoInk:
    """The black ink of a monochrome sheet's grey image (H, W) (see :class:`_MonoInk`).

    A sharp sheet's ink is its dark pixels (below 170), all of it, and it has no tone. On a
    blurred or JPEG-compressed one (not ``sharp``, see :func:`_sharp`) a thin line is grey and
    spread over its flanks, so the ink is read against the sheet's own levels, the paper (the
    median grey: a drawing is mostly paper) and the ink (the 2nd percentile of the darker
    pixels): a line is where the grey lies at least 15 % of that contrast below its closing
    (7 px, as :func:`_ink_lines`), drawn at its middle (:func:`_middle`: one pixel wide, as
    drawn) and, at full width, wherever it lies at least half its local peak below; a fill is
    darker than the midpoint of the two levels (blur moves no edge of a wide fill off its
    half-way grey); a tone is grey at least 20 % of the contrast below the paper, not as dark
    as a fill and on no line, over at least 5 x 5 px (no blurred line is that wide).
    """
    if sharp:
        blk = gray < 170
        return _MonoInk(blk, blk, blk, np.zeros(gray.shape, bool), True)
    paper = float(np.median(gray))
    darker = gray[gray < paper - 40]
    ink = float(np.percentile(darker, 2)) if darker.size else 0.0
    contrast = max(paper - ink, 1.0)
    drop = cv2.morphologyEx(gray, cv2.MORPH_CLOSE, np.ones((7, 7), np.uint8)).astype(np.float32)
    drop -= gray
    lined = drop >= 0.15 * contrast
    line = lined & _middle(np.asarray(cv2.GaussianBlur(drop, (0, 0), 1.0), np.float32))
    peak = cv2.dilate(drop, np.ones((3, 3), np.uint8))
    w8 = (lined & (drop >= 0.5 * peak)).astype(np.uint8)
    # a line's pixel short of half the peak where another line joins it is still on it
    wide = np.asarray(cv2.morphologyEx(w8, cv2.MORPH_CLOSE, np.ones((1, 3), np.uint8)) > 0) | (
        np.asarray(cv2.morphologyEx(w8, cv2.MORPH_CLOSE, np.ones((3, 1), np.uint8)) > 0)
    )
    # a fill is solid ink at its core (where blurred lines cross they darken, never to ink)
    half = gray < (paper + ink) / 2
    n, lab, _ = _label(half.astype(np.uint8), connectivity=8)
    core = np.zeros(n, bool)
    core[lab[gray < ink + 0.15 * contrast]] = True
    core[0] = False
    fill = core[lab]
    grey = (gray < paper - 0.2 * contrast) & ~half & ~line
    k5 = np.ones((5, 5), np.uint8)
    tone = cv2.morphologyEx(grey.astype(np.uint8), cv2.MORPH_OPEN, k5) > 0
    darkness = np.clip((paper - gray.astype(np.float32)) / contrast, 0.0, 1.0)
    return _MonoInk(line | half, fill, wide | half, tone, False, darkness.astype(np.float32))


def _hatch_rects(px: BoolA, blk: BoolA, cuts: BoolA, through: BoolA, *, close: int = 11) -> BoolA:
    """The rectangles a hatch's pixels fill: regions of hatch lines (closed across their
    pitch, ``close`` pixels, bounded by the long lines ``cuts``), each as the extent of its own
    hatch pixels (a hatch is drawn to its border), out to its outline (past the long lines
    ``through`` it)."""
    reg = cv2.morphologyEx(px.astype(np.uint8), cv2.MORPH_CLOSE, np.ones((close, close), np.uint8))
    reg[cuts] = 0
    reg = cv2.morphologyEx(reg, cv2.MORPH_OPEN, np.ones((5, 5), np.uint8))
    n, lab, stats = _label(reg, connectivity=8)
    out = np.zeros(px.shape, bool)
    for i in range(1, n):
        u, v, w, h, area = (int(x) for x in stats[i])
        if area < 100 or min(w, h) < 6 or max(w, h) < 30:
            continue
        vv, uu = np.nonzero(px[v : v + h, u : u + w] & (lab[v : v + h, u : u + w] == i))
        if len(vv) < 10:
            continue
        r = [u + int(uu.min()), v + int(vv.min()), u + int(uu.max()), v + int(vv.max())]
        # the outline: the first line along each side, from just inside it outwards (the
        # hatch lines next to it may be hidden under what crosses it)
        for idx, sgn in ((0, -1), (1, -1), (2, 1), (3, 1)):
            column = idx in (0, 2)
            lo, hi = (r[1], r[3]) if column else (r[0], r[2])
            if hi < lo:  # a sliver, its sides met
                break
            size = blk.shape[1] if column else blk.shape[0]
            start = r[idx]
            for step in range(-2, 17):
                c = start + sgn * step
                if not 0 <= c < size:
                    break
                line = blk[lo : hi + 1, c] if column else blk[c, lo : hi + 1]
                if column and through[lo : hi + 1, c].mean() >= 0.8:
                    # a line drawn through the hatch (a stringer) with hatch on past it
                    c2 = sorted((c + sgn, c + 4 * sgn))
                    past = px[lo : hi + 1, max(c2[0], 0) : max(c2[1] + 1, 0)]
                    if past.sum() >= 1:
                        continue
                if line.mean() >= 0.8:
                    r[idx] = c
                    break
                if step >= 9:
                    break
        out[r[1] : r[3] + 1, r[0] : r[2] + 1] = True
    return out


def _skew(gray: U8) -> float:
    """Dominant angle of the long straight lines off the image axes, degrees (image coordinates,
    v down): Hough segments, each refined by least squares on its dark pixels."""
    edges = cv2.Canny(gray, 50, 150)
    lines = cv2.HoughLinesP(edges, 1, np.pi / 360, 150, minLineLength=300, maxLineGap=4)
    if lines is None:
        return 0.0
    seg = np.asarray(lines).reshape(-1, 4).astype(np.float64)
    d = seg[:, 2:] - seg[:, :2]
    ang = np.degrees(np.arctan2(d[:, 1], d[:, 0]))
    ang = (ang + 45.0) % 90.0 - 45.0
    length = np.hypot(d[:, 0], d[:, 1])
    keep = np.flatnonzero(np.abs(ang) < 3.0)
    if len(keep) == 0:
        return 0.0
    keep = keep[np.argsort(-length[keep])][:60]
    dark = gray < 200
    h, w = gray.shape
    est, wts = [], []
    for i in keep:
        x0, y0, x1, y1 = seg[i]
        u0, u1 = int(max(min(x0, x1) - 3, 0)), int(min(max(x0, x1) + 4, w))
        v0, v1 = int(max(min(y0, y1) - 3, 0)), int(min(max(y0, y1) + 4, h))
        vv, uu = np.nonzero(dark[v0:v1, u0:u1])
        p = np.stack([uu + u0, vv + v0], axis=1).astype(np.float64)
        dd = np.array([x1 - x0, y1 - y0]) / length[i]
        nn = np.array([-dd[1], dd[0]])
        near = np.abs((p - seg[i, :2]) @ nn) <= 2.5
        if near.sum() < 50:
            continue
        q = p[near] - p[near].mean(axis=0)
        _, _, vt = np.linalg.svd(q, full_matrices=False)
        a = float(np.degrees(np.arctan2(vt[0, 1], vt[0, 0])))
        est.append((a + 45.0) % 90.0 - 45.0)
        wts.append(length[i])
    if not est:
        return 0.0
    a_, w_ = np.asarray(est), np.asarray(wts)

    def median(a: FloatArray, w: FloatArray) -> float:
        order = np.argsort(a)
        cw = np.cumsum(w[order])
        return float(a[order][np.searchsorted(cw, cw[-1] / 2)])

    # the lines share one angle, the densest 0.5° window of the estimates: a fused
    # cross-hatch gives many segments at whatever angles its texture allows, over degrees,
    # and can pull the median off it
    near = np.abs(a_[:, None] - a_[None, :]) <= 0.25
    inwin = near[int(np.argmax(near.astype(np.float64) @ w_))]
    med = median(a_, w_)
    if a_[inwin].min() <= med <= a_[inwin].max():
        return med
    return median(a_[inwin], w_[inwin])


def _deskew(img: U8) -> tuple[U8, float]:
    total = 0.0
    out: U8 = img
    for _ in range(2):
        skew = _skew(np.asarray(cv2.cvtColor(out, cv2.COLOR_BGR2GRAY), dtype=np.uint8))
        if abs(skew) < 0.01:
            break
        total += skew
        h, wd = img.shape[:2]
        rot = cv2.getRotationMatrix2D((wd / 2, h / 2), total, 1.0)
        out = np.asarray(
            cv2.warpAffine(img, rot, (wd, h), flags=cv2.INTER_LINEAR, borderValue=(255, 255, 255)),
            dtype=np.uint8,
        )
    return out, total


# --- text ---------------------------------------------------------------------------------------


@dataclass
class _Text:
    text: str
    score: float
    box: tuple[int, int, int, int]  # u0, v0, u1, v1
    vertical: bool

    @property
    def centre(self) -> tuple[float, float]:
        return (self.box[0] + self.box[2]) / 2, (self.box[1] + self.box[3]) / 2


def _texts(img: U8, black: BoolA, exclude: BoolA) -> list[_Text]:
    m = (black & ~exclude).astype(np.uint8)
    long_h = cv2.morphologyEx(m, cv2.MORPH_OPEN, np.ones((1, 41), np.uint8))
    long_v = cv2.morphologyEx(m, cv2.MORPH_OPEN, np.ones((41, 1), np.uint8))
    rest = m & ~(np.asarray(long_h) | np.asarray(long_v))
    out: list[_Text] = []
    for vertical in (False, True):
        k = np.ones((5, 15), np.uint8) if not vertical else np.ones((15, 5), np.uint8)
        blob = cv2.dilate(rest, k)
        n, _, stats = _label(blob, connectivity=8)
        for i in range(1, n):
            u, v, w, h, _area = (int(x) for x in stats[i])
            long_side, short_side = (w, h) if not vertical else (h, w)
            if not (16 <= short_side <= 70 and long_side >= 1.4 * short_side):
                continue
            if long_side > 900:
                continue
            crop = img[v : v + h, u : u + w]
            if vertical:
                crop = np.ascontiguousarray(np.rot90(crop, k=-1))
            txt, score = _read_text(crop)
            if txt:
                out.append(_Text(txt, score, (u, v, u + w, v + h), vertical))
    return out


_NUM = re.compile(r"^\d{2,6}$")


def _parse_number(txt: str) -> int | None:
    t = txt.replace(" ", "").replace("O", "0").replace("o", "0")
    return int(t) if _NUM.match(t) else None


@dataclass
class _Dim:
    value: float  # mm
    p0: float  # pixel coordinate of the first extension line (u, or v for vertical)
    p1: float
    at: float  # the dimension line's row (or column)
    vertical: bool
    text: _Text


def _centroid_1d(profile: FloatArray, centre: int, half: int = 3) -> float:
    lo, hi = max(0, centre - half), min(len(profile), centre + half + 1)
    w = profile[lo:hi]
    if w.sum() <= 0:
        return float(centre)
    return float(lo + (w * np.arange(hi - lo)).sum() / w.sum())


def _dimension(t: _Text, dark: FloatArray) -> _Dim | None:
    """The dimension line under (or right of) a number and its extension lines."""
    value = _parse_number(t.text)
    if value is None:
        return None
    h, w = dark.shape
    u0, v0, u1, v1 = t.box
    if not t.vertical:
        uc = int((u0 + u1) / 2)
        a, b = max(u0 - 15, 0), min(u1 + 15, w)
        rows = [(float((dark[v, a:b] > 0.15).mean()), -v) for v in range(v1 - 2, min(h, v1 + 35))]
        best, vl = max(rows)
        vl = -vl
        if best < 0.9:
            return None
        r = min(h - 1, vl + 8)
        line = dark[r]
        left = next((u for u in range(uc, 0, -1) if line[u] > 0.2), None)
        right = next((u for u in range(uc, w) if line[u] > 0.2), None)
        if left is None or right is None:
            return None
        return _Dim(float(value), _centroid_1d(line, left), _centroid_1d(line, right), vl, False, t)
    vc = int((v0 + v1) / 2)
    a, b = max(v0 - 15, 0), min(v1 + 15, h)
    cols = [(float((dark[a:b, u] > 0.15).mean()), -u) for u in range(u1 - 2, min(w, u1 + 35))]
    best, ul = max(cols)
    ul = -ul
    if best < 0.9:
        return None
    c = max(0, ul - 8)
    col = dark[:, c]
    top = next((v for v in range(vc, 0, -1) if col[v] > 0.2), None)
    bot = next((v for v in range(vc, h) if col[v] > 0.2), None)
    if top is None or bot is None:
        return None
    return _Dim(float(value), _centroid_1d(col, top), _centroid_1d(col, bot), ul, True, t)


# --- lines --------------------------------------------------------------------------------------


@dataclass
class _Line:
    theta: float  # direction angle in [0, pi) (image coordinates, v down)
    rho: float  # offset along the normal (-sin, cos)
    runs: list[tuple[float, float]]

    @property
    def d(self) -> FloatArray:
        return np.array([np.cos(self.theta), np.sin(self.theta)])

    @property
    def n(self) -> FloatArray:
        return np.array([-np.sin(self.theta), np.cos(self.theta)])


def _runs(t: FloatArray, gap: float = 6.0, min_len: float = 10.0) -> list[tuple[float, float]]:
    if len(t) == 0:
        return []
    t = np.sort(t)
    cuts = np.flatnonzero(np.diff(t) > gap) + 1
    out = []
    for g in np.split(t, cuts):
        if g[-1] - g[0] >= min_len:
            out.append((float(g[0]), float(g[-1])))
    return out


def _canon(theta: float, rho: float) -> tuple[float, float]:
    theta = theta % (2 * np.pi)
    if theta >= np.pi:
        theta -= np.pi
        rho = -rho
    if theta > np.pi - np.radians(2):
        theta -= np.pi
        rho = -rho
    return theta, rho


AXIS_SNAP_DEG = 1.5
"""Angle (degrees) within which a deskewed view's line is drawn along its axes: an upright's,
a ledger's or a guardrail's edge. Past the 1° within which :func:`_orient` reads a segment
as axis-parallel: a horizontal edge refitted from a Hough seed through the ticks where
stringers cross it settled 1.03° off and paired with nothing (5x3 seed 8 colour PNG: the top
deck's transom edge in the side view, seven transoms lost); no member leans that little (a
brace or raker within 5° of an axis is none)."""


def _snapped(theta: float, rho: float, at: FloatArray) -> tuple[float, float]:
    """A line (``theta``, ``rho``: :class:`_Line`'s) through the point ``at`` (u, v) within
    :data:`AXIS_SNAP_DEG` of an image axis, as drawn: along that axis through ``at``; any
    other as it is."""
    for axis in (0.0, np.pi / 2):
        if abs(theta - axis) <= np.radians(AXIS_SNAP_DEG):
            return axis, float(-np.sin(axis) * at[0] + np.cos(axis) * at[1])
    return theta, rho


def _lines(mask: BoolA, weight: float = 1.0) -> list[_Line]:
    """The straight lines of a mask of thin lines (H, W): Hough segments clustered by angle
    and offset, each refined by least squares on the pixels near it, with its runs.

    A line within :data:`AXIS_SNAP_DEG` of an axis is drawn along it (the view is deskewed;
    its residual skew is hundredths of a degree), so it is sought and refined along the axis:
    a tube edge seen in pieces (the ledger's top edge under a deck's hatched edge) gives short
    Hough segments a fraction of a degree off, whose least-squares line, swept across the
    view, picks up the tube's other edge a tube width away and settles between the two (a
    deck-level line read as pieces drifting down a pixel a metre, in two lanes)."""
    m8 = mask.astype(np.uint8) * 255
    edges = cv2.Canny(m8, 50, 150)
    hl = cv2.HoughLinesP(edges, 1, np.pi / 720, 14, minLineLength=14, maxLineGap=3)
    if hl is None:
        return []
    vv, uu = np.nonzero(mask)
    pts = np.stack([uu, vv], axis=1).astype(np.float64)
    segs = np.asarray(hl).reshape(-1, 4).astype(np.float64)
    length = np.hypot(segs[:, 2] - segs[:, 0], segs[:, 3] - segs[:, 1])
    clusters: list[list[float]] = []  # theta, rho
    for i in np.argsort(-length):
        x0, y0, x1, y1 = segs[i]
        th = float(np.arctan2(y1 - y0, x1 - x0))
        rho = -np.sin(th) * x0 + np.cos(th) * y0
        th, rho = _canon(th, rho)
        th, rho = _snapped(th, rho, np.array([(x0 + x1) / 2, (y0 + y1) / 2]))
        for c in clusters:
            if abs(c[0] - th) < np.radians(0.8) and abs(c[1] - rho) < max(2.5, weight):
                break
        else:
            clusters.append([th, rho])
    out: list[_Line] = []
    for th, rho in clusters:
        for tol in (max(2.0, weight / 2 + 1.0), max(1.5, weight / 2 + 0.5)):
            d = np.array([np.cos(th), np.sin(th)])
            n = np.array([-np.sin(th), np.cos(th)])
            near = np.abs(pts @ n - rho) <= tol
            sel = pts[near]
            if len(sel) < 10:
                break
            t = sel @ d
            runs = _runs(t)
            if not runs:
                break
            inrun = np.zeros(len(t), bool)
            for a, b in runs:
                inrun |= (t >= a) & (t <= b)
            sel = sel[inrun]
            c = sel.mean(axis=0)
            _, _, vt = np.linalg.svd(sel - c, full_matrices=False)
            dd = vt[0]
            th2 = float(np.arctan2(dd[1], dd[0]))
            th, rho = _canon(th2, float(-np.sin(th2) * c[0] + np.cos(th2) * c[1]))
            th, rho = _snapped(th, rho, c)
        else:
            d = np.array([np.cos(th), np.sin(th)])
            n = np.array([-np.sin(th), np.cos(th)])
            near = np.abs(pts @ n - rho) <= max(1.5, weight / 2 + 0.5)
            runs = _runs(pts[near] @ d)
            if runs:
                out.append(_Line(th, rho, runs))
    # one drawn line fitted twice (a part of it refitted a fraction of a degree off) is one:
    # the one seen longer, the other within two pixels of it all along its own runs (where it
    # is seen, not at the image's origin: there two lines 0.4° apart differ by their distance
    # from it times that angle, and the refit would pair with the line as a tube's two edges)
    out.sort(key=lambda ln: -sum(b - a for a, b in ln.runs))
    uniq: list[_Line] = []
    for ln in out:
        ends = [ln.rho * ln.n + t * ln.d for t in (ln.runs[0][0], ln.runs[-1][1])]
        for u in uniq:
            if abs(u.theta - ln.theta) < np.radians(0.8) and all(
                abs(e @ u.n - u.rho) < max(2.0, weight) for e in ends
            ):
                break
        else:
            uniq.append(ln)
    return uniq


def _run_lengths(mask: BoolA) -> npt.NDArray[np.int64]:
    """For every pixel of ``mask`` (row-major order of ``np.nonzero``), the length of the
    horizontal run of set pixels it is in."""
    m = np.pad(mask, ((0, 0), (1, 1))).astype(np.int8)
    d = np.diff(m, axis=1)
    starts = np.flatnonzero(d.ravel() == 1)
    ends = np.flatnonzero(d.ravel() == -1)
    lengths = ends - starts
    return np.repeat(lengths, lengths)


def _thickness(mask: BoolA) -> float:
    """Line weight of a mask of thin lines, pixels: the median over its pixels of the shorter of
    the horizontal and vertical runs through them."""
    if not mask.any():
        return 1.0
    h = _run_lengths(mask)
    v_t = _run_lengths(mask.T)
    # both in row-major order of their own arrays: put v into mask's order
    vv, uu = np.nonzero(mask)
    order = np.lexsort((vv, uu))  # column-major == row-major of the transpose
    v = np.empty_like(v_t)
    v[order] = v_t
    return float(np.median(np.minimum(h, v)))


def _ring(ink: npt.NDArray[np.float32], centre: FloatArray, r: float) -> float:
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


def _ring_closed(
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


def _edges_cover(mask: BoolA, p: FloatArray, q: FloatArray, r: float) -> float:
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


@dataclass
class _Seg:
    p: FloatArray  # (2,) view metres (a, b)
    q: FloatArray
    orient: str  # "h", "v", "i"


def _centrelines(
    mask: BoolA,
    width_px: float,
    weight: float = 1.0,
    *,
    borders: BoolA | None = None,
) -> list[tuple[FloatArray, FloatArray]]:
    """Pixel centrelines (p, q) of tube outlines: parallel edge pairs a tube width apart.

    ``borders`` (H, W), optional: the borders of fills where no outline shows, each a stand-in
    for a tube edge (a fill is drawn to the tube's edge, and under blur an outline along a
    fill's border can fade into it); they pair with outlines only, never with one another.
    """
    lines = _lines(mask, weight)
    n_lines = len(lines)
    if borders is not None and borders.any():
        lines += _lines(borders)
    out: list[tuple[FloatArray, FloatArray]] = []
    for i, a in enumerate(lines[:n_lines]):
        for b in lines[i + 1 :]:
            if abs(a.theta - b.theta) > np.radians(0.6):
                continue
            th = (a.theta + b.theta) / 2
            rho = (a.rho + b.rho) / 2
            d = np.array([np.cos(th), np.sin(th)])
            n = np.array([-np.sin(th), np.cos(th)])
            for s0, s1 in a.runs:
                for t0, t1 in b.runs:
                    lo, hi = max(s0, t0), min(s1, t1)
                    if hi - lo < max(10.0, 0.8 * width_px):
                        continue
                    # the edges a tube width apart where they run together, not at the
                    # image's origin: two lines a fraction of a degree apart in angle differ
                    # there in offset by their distance from it times that angle (a line's
                    # lower part refitted at 0.4° off, a pixel from the whole line, paired
                    # with it as a tube's other edge: a raker one edge off the true one)
                    gaps = [abs((a.rho * a.n + t * a.d) @ b.n - b.rho) for t in (lo, hi)]
                    if all(0.75 * width_px <= g <= 1.25 * width_px for g in gaps):
                        out.append((rho * n + lo * d, rho * n + hi * d))
    return out


# --- per view -----------------------------------------------------------------------------------


@dataclass
class _View:
    name: str
    box: tuple[int, int, int, int]
    masks: _Masks  # cropped to box
    s: float  # metres per pixel
    u_ref: float = 0.0  # pixel of view coordinate a = 0 (in the crop)
    v_ref: float = 0.0
    tubes: list[_Seg] = field(default_factory=list)
    stringers: list[_Seg] = field(default_factory=list)
    fills: dict[str, list[tuple[float, float, float, float]]] = field(default_factory=dict)
    treads: list[tuple[float, float, float, float]] = field(default_factory=list)
    px: list[tuple[FloatArray, FloatArray]] = field(default_factory=list)
    stair_px: list[tuple[FloatArray, FloatArray]] = field(default_factory=list)
    image: int = 0
    weight: float = 1.0  # line weight of the tube outlines, pixels
    fills_px: BoolA | None = None  # colour: the boards' and treads' fills (crop pixels)

    def ab(self, uv: FloatArray) -> FloatArray:
        return np.array([(uv[0] - self.u_ref) * self.s, (self.v_ref - uv[1]) * self.s])

    def uv(self, ab: FloatArray) -> FloatArray:
        return np.array([self.u_ref + ab[0] / self.s, self.v_ref - ab[1] / self.s])

    def rect(self, r: tuple[float, float, float, float]) -> tuple[float, float, float, float]:
        """Pixel-edge rectangle (u0, v0, u1, v1) to view metres (a0, b0, a1, b1)."""
        a0, b1 = self.ab(np.array([r[0], r[1]]))
        a1, b0 = self.ab(np.array([r[2], r[3]]))
        return float(a0), float(b0), float(a1), float(b1)


def _orient(p: FloatArray, q: FloatArray) -> str:
    d = q - p
    ang = abs(np.degrees(np.arctan2(d[1], d[0]))) % 180
    if ang < 1.0 or ang > 179.0:
        return "h"
    if abs(ang - 90) < 1.0:
        return "v"
    return "i"


def _merge_segs(segs: list[_Seg], tol: float, gap: float) -> list[_Seg]:
    """Collinear, overlapping or touching axis-parallel segments as one."""
    incl: list[_Seg] = []
    lanes_i: list[tuple[float, float, list[tuple[float, float]]]] = []  # angle, offset, ivs
    for s in (s for s in segs if s.orient == "i"):
        d = s.q - s.p
        ang = float(np.arctan2(d[1], d[0])) % np.pi
        dv = np.array([np.cos(ang), np.sin(ang)])
        nv = np.array([-dv[1], dv[0]])
        off = float(nv @ s.p)
        iv = tuple(sorted((float(dv @ s.p), float(dv @ s.q))))
        for k, (a, o, ivs) in enumerate(lanes_i):
            if abs(a - ang) < np.radians(0.5) and abs(o - off) < tol:
                ivs.append(iv)  # type: ignore[arg-type]
                lanes_i[k] = (a, o, ivs)
                break
        else:
            lanes_i.append((ang, off, [iv]))  # type: ignore[list-item]
    for ang, off, ivs in lanes_i:
        dv = np.array([np.cos(ang), np.sin(ang)])
        nv = np.array([-dv[1], dv[0]])
        ivs.sort()
        cur = list(ivs[0])
        merged = []
        for lo, hi in ivs[1:]:
            if lo <= cur[1] + gap:
                cur[1] = max(cur[1], hi)
            else:
                merged.append(cur)
                cur = [lo, hi]
        merged.append(cur)
        for lo, hi in merged:
            if hi - lo >= 0.2:
                incl.append(_Seg(off * nv + lo * dv, off * nv + hi * dv, "i"))
    axis_parallel: list[tuple[str, int, float, float, float, _Seg]] = []
    for orient, ax in (("h", 0), ("v", 1)):
        group = [s for s in segs if s.orient == orient]
        group.sort(key=lambda s: (s.p[1 - ax] + s.q[1 - ax]) / 2)
        items: list[list[float]] = []
        for s in group:
            mid = float(s.p[1 - ax] + s.q[1 - ax]) / 2
            lo, hi = sorted((float(s.p[ax]), float(s.q[ax])))
            items.append([mid, lo, hi])
        lanes: list[list[list[float]]] = []
        for it in items:
            for lane in lanes:
                if abs(lane[0][0] - it[0]) < tol:
                    lane.append(it)
                    break
            else:
                lanes.append([it])
        for lane in lanes:
            off = float(np.median([x[0] for x in lane]))
            ivs = sorted((x[1], x[2]) for x in lane)
            cur2 = list(ivs[0])
            merged2: list[list[float]] = []
            for lo, hi in ivs[1:]:
                if lo <= cur2[1] + gap:
                    cur2[1] = max(cur2[1], hi)
                else:
                    merged2.append(cur2)
                    cur2 = [lo, hi]
            merged2.append(cur2)
            for lo, hi in merged2:
                p = np.zeros(2)
                q = np.zeros(2)
                p[ax], q[ax] = lo, hi
                p[1 - ax] = q[1 - ax] = off
                axis_parallel.append((orient, ax, off, lo, hi, _Seg(p, q, orient)))
    # two tubes never lie side by side closer than a tube's width: of two overlapping lanes
    # that close (an edge paired with a stray line), the longer one is the tube
    axis_parallel.sort(key=lambda e: -(e[4] - e[3]))
    kept: list[tuple[str, int, float, float, float, _Seg]] = []
    for e in axis_parallel:
        clash = any(
            k[0] == e[0] and abs(k[2] - e[2]) < 0.6 * TUBE_DIAMETER and abs(k[2] - e[2]) > 1e-9
            and min(k[4], e[4]) - max(k[3], e[3]) > 0
            for k in kept
        )  # fmt: skip
        if not clash:
            kept.append(e)
    return _alongside(incl) + [e[5] for e in kept]


def _alongside(segs: list[_Seg]) -> list[_Seg]:
    """Of inclined segments (view metres), the longer of any two where the shorter lies
    along it, both its ends within 0.6 of a tube's width of the longer's line and within its
    extent: two tubes never lie side by side closer than that (the axis-parallel lanes' rule,
    :func:`_merge_segs`). A blurred thick line's edges give line fits a degree off along
    parts of a raker, two of them a tube width apart paired as a second, shorter raker on the
    first, a lane of its own at that angle."""
    kept: list[_Seg] = []
    for s in sorted(segs, key=lambda s: -float(np.linalg.norm(s.q - s.p))):
        clash = False
        for k in kept:
            d = k.q - k.p
            length = float(np.linalg.norm(d))
            d = d / length
            n = np.array([-d[1], d[0]])
            ends = np.array([s.p, s.q]) - k.p
            t = ends @ d
            if (
                np.all(np.abs(ends @ n) < 0.6 * TUBE_DIAMETER)
                and t.min() >= -TUBE_DIAMETER
                and t.max() <= length + TUBE_DIAMETER
            ):
                clash = True
                break
        if not clash:
            kept.append(s)
    return kept


def _rect_of(comp: BoolA, u_off: int, v_off: int) -> tuple[float, float, float, float]:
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


def _fill_rects(
    fill: BoolA,
    lines: BoolA,
    *,
    min_area: int = 20,
    kernel: tuple[int, int] | None = None,
    solid: float = 0.0,
    layers: int = 1,
) -> list[tuple[float, float, float, float]]:
    m = cv2.morphologyEx(fill.astype(np.uint8), cv2.MORPH_CLOSE, np.ones((5, 5), np.uint8))
    if kernel is not None:
        m = cv2.morphologyEx(m, cv2.MORPH_OPEN, np.ones(kernel, np.uint8))
    n, lab, stats = _label(m, connectivity=4)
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
        rect = _rect_of(sub, u0, v0)
        box_area = (rect[2] - rect[0] + 1) * (rect[3] - rect[1] + 1)
        if rect[2] - rect[0] >= 2 and rect[3] - rect[1] >= 2 and sub.sum() >= solid * box_area:
            out.append(rect)
    return out


def _mono_view(v: _View) -> None:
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
    n, lab, stats = _label(solid.astype(np.uint8), connectivity=8)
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
        if bw * v.s >= 0.4 and int(alike.sum()) < 3:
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


def _read_view(v: _View) -> None:
    m = v.masks
    if not m.colour:
        _mono_view(v)
    # the line weight: of the lines' cores where known (a blurred line's mask is wider)
    v.weight = _thickness(m.tube if m.core is None or not m.core.any() else m.core)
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
    px = _centrelines(m.tube, wpx, v.weight, borders=borders if v.name == "plan" else None)
    lines = m.lines()
    k_base = int(2 * v.weight) + 5  # bridge the tube lines drawn over a base plate
    nl = max(1, round((v.weight + 1) / 2)) if m.colour else 0
    v.fills = {
        "platform": _fill_rects(m.platform, lines | m.black, layers=nl),
        "base": _fill_rects(
            cv2.morphologyEx(
                m.base.astype(np.uint8), cv2.MORPH_CLOSE, np.ones((k_base, k_base), np.uint8)
            )
            > 0,
            lines,
            min_area=40,
            solid=0.5,
        ),
        "toe": _fill_rects(m.toe, lines, layers=nl),
        "toe_h": _fill_rects(m.toe, lines, kernel=(1, 25), layers=nl),
        "toe_v": _fill_rects(m.toe, lines, kernel=(25, 1), layers=nl),
    }
    # a tread crossed by a rail's outline is still one tread: bridge the lines across it
    k = int(2 * v.weight) + 3
    treads = cv2.morphologyEx(m.stair.astype(np.uint8), cv2.MORPH_CLOSE, np.ones((k, 1), np.uint8))
    tread_m = cv2.morphologyEx(treads, cv2.MORPH_OPEN, np.ones((5, 5), np.uint8))
    v.treads = _fill_rects(tread_m.astype(bool), np.zeros_like(m.stair), min_area=30)
    stair_px = _centrelines(m.stair, STRINGER_WIDTH / v.s)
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


def _finish_view(v: _View) -> None:
    """The view's segments in view metres (after its reference pixel is set)."""
    px, stair_px = v.px, v.stair_px
    tol = 3 * v.s
    v.tubes = _bridge_fills(
        v,
        _merge_segs(
            [_Seg(v.ab(p), v.ab(q), _orient(v.ab(p), v.ab(q))) for p, q in px], tol, gap=0.5
        ),
        tol,
    )
    v.stringers = [_Seg(v.ab(p), v.ab(q), _orient(v.ab(p), v.ab(q))) for p, q in stair_px]


def _bridge_fills(v: _View, segs: list[_Seg], tol: float, *, cover: float = 0.8) -> list[_Seg]:
    """Collinear axis-parallel segments one tube where the gap between them lies over a fill
    (a board or a tread: ``v.fills_px``): along the gap, the centreline or one of the tube's
    edges is over the fill for at least ``cover`` of its length (an outline drawn over a
    fill's border, or across a thin fill, can fade into it under blur and JPEG).

    On a blurred monochrome sheet (``v.masks.darkness`` set) a horizontal tube's end short of
    the nearest upright line across it (within half a metre) reaches that line the same way:
    where a deck's hatched edge and a stair head blur into a tube's line, its start fades too,
    and a member ends at a node, never over a board."""
    if v.fills_px is None:
        return segs
    fill = v.fills_px
    h, w = fill.shape

    def over(lo: float, hi: float, ax: int, at: float) -> bool:
        if hi <= lo:
            return False
        t = np.linspace(lo, hi, max(5, int((hi - lo) / v.s)))
        for off in (0.0, _R, -_R):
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
        lanes: list[list[_Seg]] = []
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
                    cur = _Seg(p, q, orient)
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
        left = [x for x in ups if lo - 0.5 <= x < lo - tol - _R]
        right = [x for x in ups if hi + tol + _R < x <= hi + 0.5]
        if any(abs(x - lo) <= tol + _R for x in ups):
            left = []
        if any(abs(x - hi) <= tol + _R for x in ups):
            right = []
        # the gap from the upright's outline (its line's pixels are no fill)
        if left and over(max(left) + _R, lo, 0, z):
            lo = max(left)
        if right and over(hi, min(right) - _R, 0, z):
            hi = min(right)
        out[k] = _Seg(np.array([lo, z]), np.array([hi, z]), "h")
    return out


def _offsets(view: _View, orient: str) -> list[float]:
    ax = 1 if orient == "h" else 0
    return [float(s.p[ax]) for s in view.tubes if s.orient == orient]


def _median_shift(ref: list[float], other: list[float], tol: float) -> float:
    """Median of (other - nearest ref) over the values of ``other`` within ``tol`` of one."""
    if not ref or not other:
        return 0.0
    r = np.asarray(ref)
    d = [o - float(r[np.argmin(np.abs(r - o))]) for o in other]
    near = [x for x in d if abs(x) <= tol]
    return float(np.median(near)) if near else 0.0


def _align(views: dict[str, _View]) -> None:
    """Align the views on the centrelines they share (sub-pixel): the plan's x on the front
    view's uprights, the side view's z on the front view's levels, its y on the plan's lines."""
    fr, pl, sd = views.get("front"), views.get("plan"), views.get("side")
    if fr is None:
        return
    tol = 0.03
    if pl is not None:
        d = _median_shift(_offsets(fr, "v"), _offsets(pl, "v"), tol)
        pl.u_ref += d / pl.s
        _finish_view(pl)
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
            _finish_view(pl)
        elif pl is not None:
            d = _median_shift(_offsets(pl, "h"), _offsets(sd, "v"), tol)
            sd.u_ref += d / sd.s
        _finish_view(sd)


# --- 3D -----------------------------------------------------------------------------------------


def _overlap(a: tuple[float, float], b: tuple[float, float]) -> tuple[float, float]:
    return max(min(a), min(b)), min(max(a), max(b))


def _snap(x: float, grid: Sequence[float], tol: float) -> float:
    if not grid:
        return x
    g = min(grid, key=lambda y: abs(y - x))
    return float(g) if abs(g - x) <= tol else x


def _split(lo: float, hi: float, grid: Sequence[float], tol: float) -> list[tuple[float, float]]:
    """The pieces of [lo, hi] between consecutive grid lines it spans: members end at nodes
    (a stub past the end line, the outline of a crossing tube, is no member). An end within
    the upright's outline (a tube radius of its line) reaches it: under blur the last of a
    tube's edges can merge into the upright's they end inside."""
    if not grid:
        return [(lo, hi)] if hi - lo > 2 * tol else []
    inside = [g for g in sorted(grid) if lo - tol - _R <= g <= hi + tol + _R]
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
    return bool(np.linalg.norm(a - b) < tol)


def _node(
    p: FloatArray, xs: Sequence[float], zs: Sequence[float], tol: float
) -> tuple[float, float] | None:
    """The grid node (x, z) nearest ``p`` (2,), if within ``tol``."""
    if not xs or not zs:
        return None
    x = min(xs, key=lambda v: abs(v - p[0]))
    z = min(zs, key=lambda v: abs(v - p[1]))
    return (float(x), float(z)) if np.hypot(x - p[0], z - p[1]) <= tol else None


def _groups(values: Sequence[float], tol: float) -> list[float]:
    if not values:
        return []
    v = np.sort(np.asarray(values, dtype=np.float64))
    cuts = np.flatnonzero(np.diff(v) > tol) + 1
    return [float(g.mean()) for g in np.split(v, cuts)]


def _build(views: dict[str, _View], problems: list[str]) -> list[Component]:
    fr, sd, pl = views.get("front"), views.get("side"), views.get("plan")
    if fr is None or sd is None or pl is None:
        missing = [k for k in ("front", "side", "plan") if k not in views]
        problems.append(f"views {', '.join(missing)} missing: no 3D design")
        return []
    s = fr.s
    tol = 3 * s
    r_px = _R / s
    comps: list[tuple[ComponentKind, Any, dict[str, Any]]] = []

    def own(view: _View, ab: FloatArray) -> FloatArray:
        """Where ``view`` itself draws a tube seen end on at ``ab`` (from the other two
        views): at its own lines across it within ``tol`` (its uprights' a, its members' b).
        The views align to a pixel or so, and a crossing's ring ratio climbs steeply off its
        centre: at an upright's top, where the top guardrail crosses it under its cap, a
        pixel left of the upright's line the circle's left diagonals lie on its outline
        (0.64 for 0.32, read as a ring on a JPEG sheet: an end guardrail where there is
        none); a ring's stays high a pixel or two off."""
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

    def ring(view: _View, ab: FloatArray) -> bool:
        # sample the ring's inner edge: a crossing's edges pass the diagonals at (r - t/2) √2
        rs = max(r_px - view.weight / 2 + 0.5, 2.0)
        ab = own(view, ab)
        if _ring(view.masks.ink, view.uv(ab), rs) < RING_MIN:
            return False
        m = view.masks
        if m.darkness is None:
            return True
        # blurred ink: the ratio alone takes a T of two tubes' lines for a ring
        closed = _ring_closed(m.darkness, view.uv(ab), r_px)
        return closed >= RING_CLOSED * m.line_dark

    dil = {
        k: cv2.dilate(v.masks.tube.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0
        for k, v in views.items()
    }

    def cover(view: _View, p: FloatArray, q: FloatArray) -> bool:
        return _edges_cover(dil[view.name], view.uv(p), view.uv(q), r_px) >= 0.8

    # uprights: front vertical x side vertical, a ring in plan
    ups = []
    for f in (t for t in fr.tubes if t.orient == "v"):
        for g in (t for t in sd.tubes if t.orient == "v"):
            z0, z1 = _overlap((f.p[1], f.q[1]), (g.p[1], g.q[1]))
            if z1 - z0 < 0.3:
                continue
            x, y = float(f.p[0]), float(g.p[0])
            if ring(pl, np.array([x, y])):
                ups.append((x, y, z0, z1))
    xs = _groups([u[0] for u in ups], tol)
    ys = _groups([u[1] for u in ups], tol)
    # one upright stands at a node of the plan grid: pieces of its outline there are one tube
    merged: list[tuple[float, float, float, float]] = []
    for x, y, z0, z1 in sorted(ups, key=lambda u: u[2]):
        for i, (mx, my, m0, m1) in enumerate(merged):
            if abs(mx - x) <= tol and abs(my - y) <= tol:
                merged[i] = (mx, my, min(m0, z0), max(m1, z1))
                break
        else:
            merged.append((x, y, z0, z1))
    ups = merged
    for x, y, z0, z1 in ups:
        comps.append((ComponentKind.UPRIGHT, Tube(_a([x, y, z0]), _a([x, y, z1])), {}))
    # along x: front horizontal x plan horizontal, a ring in the side view
    along_x = []
    for f in (t for t in fr.tubes if t.orient == "h"):
        for g in (t for t in pl.tubes if t.orient == "h"):
            x0, x1 = _overlap((f.p[0], f.q[0]), (g.p[0], g.q[0]))
            if x1 - x0 < 0.1:
                continue
            y, z = float(g.p[1]), float(f.p[1])
            if ring(sd, np.array([y, z])):
                along_x += [(a, b, y, z) for a, b in _split(x0, x1, xs, tol)]
    along_y = []
    for f in (t for t in sd.tubes if t.orient == "h"):
        for g in (t for t in pl.tubes if t.orient == "v"):
            y0, y1 = _overlap((f.p[0], f.q[0]), (g.p[1], g.q[1]))
            if y1 - y0 < 0.1:
                continue
            x, z = float(g.p[0]), float(f.p[1])
            if ring(fr, np.array([x, z])):
                along_y += [(x, a, b, z) for a, b in _split(y0, y1, ys, tol)]
    levels = _groups([z for *_, z in along_x] + [z for *_, z in along_y], tol)
    frame_z = [
        lv
        for lv in levels
        if len(_groups([y for *_, y, z in along_x if abs(z - lv) <= tol], tol)) >= 2
    ]
    decks = sorted(z + _R for z in frame_z)

    def is_frame(z: float) -> bool:
        return any(abs(z - fz) <= tol for fz in frame_z)

    def rail(z: float) -> dict[str, Any]:
        below = [d for d in decks if d < z]
        if not below:
            return {}
        return {"rail": "top" if z - below[-1] > 0.75 else "mid"}

    for x0, x1, y, z in along_x:
        kind = ComponentKind.LEDGER if is_frame(z) else ComponentKind.GUARDRAIL
        comps.append((kind, Tube(_a([x0, y, z]), _a([x1, y, z])), {} if is_frame(z) else rail(z)))
    for x, y0, y1, z in along_y:
        kind = ComponentKind.TRANSOM if is_frame(z) else ComponentKind.GUARDRAIL
        comps.append((kind, Tube(_a([x, y0, z]), _a([x, y1, z])), {} if is_frame(z) else rail(z)))
    zs = sorted(set(levels))
    # braces: inclined in the front view, on the outer face
    for f in (t for t in fr.tubes if t.orient == "i"):
        xa, xb = sorted((f.p[0], f.q[0]))
        run, rise = xb - xa, abs(float(f.q[1] - f.p[1]))
        if min(run, rise) < np.tan(np.radians(5.0)) * max(run, rise):
            # a brace leans across its bay (as a raker, below): a blurred piece of an
            # upright's outline a degree off vertical, paired with its other edge, is none
            # (5x3 seed 15 JPEG: one by the stair bay's upright, its ends on one node column)
            continue
        ok_y = []
        for g in (t for t in pl.tubes if t.orient == "h"):
            gx = sorted((g.p[0], g.q[0]))
            if gx[0] <= xa + tol and gx[1] >= xb - tol:
                y = float(g.p[1])
                if cover(sd, np.array([y, f.p[1]]), np.array([y, f.q[1]])):
                    ok_y.append(y)
        if ok_y:
            # a brace ends at two nodes of the grid (a fragment of one ends at none)
            y = max(ok_y)
            ends = _span_nodes(f.p, f.q, xs, zs, 0.03)
            if ends is not None:
                p = [ends[0][0], y, ends[0][1]]
                q = [ends[1][0], y, ends[1][1]]
                comps.append((ComponentKind.BRACE, Tube(_a(p), _a(q)), {}))
    # rakers: inclined in the side view
    for g in (t for t in sd.tubes if t.orient == "i"):
        ya, yb = sorted((g.p[0], g.q[0]))
        run, rise = yb - ya, abs(float(g.q[1] - g.p[1]))
        if min(run, rise) < np.tan(np.radians(5.0)) * max(run, rise):
            continue  # a raker leans; a blurred piece of an upright's outline a degree off is none
        for h in (t for t in pl.tubes if t.orient == "v"):
            hy = sorted((h.p[1], h.q[1]))
            if hy[0] <= ya + tol and hy[1] >= yb - tol:
                x = _snap(float(h.p[0]), xs, tol)
                if cover(fr, np.array([x, g.p[1]]), np.array([x, g.q[1]])):
                    p = [x, _snap(float(g.p[0]), ys, tol), _snap(float(g.p[1]), zs, tol)]
                    q = [x, _snap(float(g.q[0]), ys, tol), _snap(float(g.q[1]), zs, tol)]
                    comps.append((ComponentKind.RAKER, Tube(_a(p), _a(q)), {}))
    # dedupe tubes
    kept: list[tuple[ComponentKind, Any, dict[str, Any]]] = []
    for c in comps:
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
    comps = kept
    # base plates: plan squares x front fills
    plan_b = [pl.rect(r) for r in pl.fills["base"]]
    if not pl.masks.colour:
        plan_b = _mono_plan_bases(fr, sd, pl, ups)
    for a0, b0, a1, b1 in plan_b:
        foot = [
            u for u in ups if abs(u[0] - (a0 + a1) / 2) < 0.03 and abs(u[1] - (b0 + b1) / 2) < 0.03
        ]
        if not foot or not 0.04 < a1 - a0 < 0.6 or not 0.04 < b1 - b0 < 0.6:
            continue  # a base plate lies under an upright
        tops = [
            fb1
            for fa0, _, fa1, fb1 in (fr.rect(r) for r in fr.fills["base"])
            if _overlap((a0, a1), (fa0, fa1))[1] - _overlap((a0, a1), (fa0, fa1))[0] > 0
        ]
        if tops:
            z = max(tops)
            corners = [[a0, b0, z], [a1, b0, z], [a1, b1, z], [a0, b1, z]]
            comps.append((ComponentKind.BASE_PLATE, Board(_a(corners), thickness=0.006), {}))
    # platforms: front fills (x, the top on the transoms' tops) x side fills (y) at the same
    # level, each confirmed by a plan fill
    plan_p = [pl.rect(r) for r in pl.fills["platform"]]
    side_p = [sd.rect(r) for r in sd.fills["platform"]]
    pieces: list[tuple[float, float, float, float, list[tuple[float, float, float, float]]]] = []
    for fa0, fb0, fa1, fb1 in (fr.rect(r) for r in fr.fills["platform"]):
        if fa1 - fa0 < 0.1:
            continue

        def shared(r: tuple[float, float, float, float]) -> float:
            lo, hi = _overlap((fa0, fa1), (r[0], r[2]))  # noqa: B023
            return hi - lo

        inplan = [r for r in plan_p if shared(r) > 0.5 * (fa1 - fa0)]
        if inplan:
            pieces.append((fa0, fb0, fa1, fb1, inplan))
            continue
        # the edges of boards side by side fused across the upright between them (blurred
        # monochrome): one piece per plan fill within the edge
        within = [r for r in plan_p if shared(r) > 0.5 * (r[2] - r[0])]
        if len(within) < 2:
            problems.append(f"a platform edge at x {fa0:.2f}-{fa1:.2f} m has no plan fill")
            continue
        for r in within:
            pieces.append((max(fa0, r[0]), fb0, min(fa1, r[2]), fb1, [r]))
    for fa0, fb0, fa1, fb1, inplan in pieces:
        level = [r for r in side_p if abs(r[3] - fb1) <= tol]
        if level:
            b0, b1 = min(r[0] for r in level), max(r[2] for r in level)
        else:
            b0, b1 = inplan[0][1], inplan[0][3]
        z = _snap(fb1, decks, tol)
        corners = [[fa0, b0, z], [fa1, b0, z], [fa1, b1, z], [fa0, b1, z]]
        comps.append((ComponentKind.PLATFORM, Board(_a(corners), thickness=fb1 - fb0), {}))
    # toe-boards: thin plan fills x front (along x) or side (along y) fills
    cx = (min(xs) + max(xs)) / 2 if xs else 0.0
    cy = (min(ys) + max(ys)) / 2 if ys else 0.0
    for key, other, ax in (("toe_h", fr, 0), ("toe_v", sd, 1)):
        for a0, b0, a1, b1 in (pl.rect(r) for r in pl.fills[key]):
            lo_p, hi_p = (a0, a1) if ax == 0 else (b0, b1)
            for oa0, ob0, oa1, ob1 in (other.rect(r) for r in other.fills["toe"]):
                lo, hi = _overlap((lo_p, hi_p), (oa0, oa1))
                if hi - lo < 0.5 * (oa1 - oa0) or oa1 - oa0 < 0.1:
                    continue
                if ax == 0:
                    yf = b1 if (b0 + b1) / 2 > cy else b0
                    corners = [[oa0, yf, ob0], [oa1, yf, ob0], [oa1, yf, ob1], [oa0, yf, ob1]]
                    th = b1 - b0
                else:
                    xf = a1 if (a0 + a1) / 2 > cx else a0
                    corners = [[xf, oa0, ob0], [xf, oa1, ob0], [xf, oa1, ob1], [xf, oa0, ob1]]
                    th = a1 - a0
                comps.append((ComponentKind.TOE_BOARD, Board(_a(corners), thickness=th), {}))
    comps += _stairs(fr, pl, problems)
    counters: dict[str, int] = {}
    prefix = {
        ComponentKind.UPRIGHT: "U", ComponentKind.LEDGER: "L", ComponentKind.TRANSOM: "T",
        ComponentKind.GUARDRAIL: "G", ComponentKind.BRACE: "BR", ComponentKind.RAKER: "R",
        ComponentKind.PLATFORM: "P", ComponentKind.TOE_BOARD: "TB", ComponentKind.STAIR: "S",
        ComponentKind.BASE_PLATE: "BP",
    }  # fmt: skip
    out = []
    for kind, shape, attrs in comps:
        k = counters.get(prefix[kind], 0) + 1
        counters[prefix[kind]] = k
        out.append(Component(f"{prefix[kind]}{k}", kind, shape, attrs=attrs))
    return out


def _mono_plan_bases(
    fr: _View, sd: _View, pl: _View, ups: list[tuple[float, float, float, float]]
) -> list[tuple[float, float, float, float]]:
    """Monochrome plan base plates (drawn as outlines, cut by the tubes over them): under an
    upright, the front fill's x extent x the side fill's y extent, where the plan shows the
    square's two sides."""
    front = [fr.rect(r) for r in fr.fills["base"]]
    side = [sd.rect(r) for r in sd.fills["base"]]
    blk = cv2.dilate(pl.masks.black.astype(np.uint8), np.ones((5, 5), np.uint8)) > 0
    h, w = blk.shape
    out = []
    for x, y, *_ in ups:
        fx = [r for r in front if abs((r[0] + r[2]) / 2 - x) < 0.03]
        sy = [r for r in side if abs((r[0] + r[2]) / 2 - y) < 0.03]
        if not fx or not sy:
            continue
        a0, a1 = fx[0][0], fx[0][2]
        b0, b1 = sy[0][0], sy[0][2]
        ok = True
        for a, b in ((a0, y), (a1, y), (x, b0), (x, b1)):
            u, v = (int(np.rint(c)) for c in pl.uv(np.array([a, b])))
            ok = ok and 0 <= u < w and 0 <= v < h and bool(blk[v, u])
        if ok:
            out.append((a0, b0, a1, b1))
    return out


def _stairs(
    fr: _View, pl: _View, problems: list[str]
) -> list[tuple[ComponentKind, Any, dict[str, Any]]]:
    rects = [fr.rect(r) for r in fr.treads]
    if rects:
        # treads are alike: a blob of another size (stringer caps meeting at a landing) is none
        w = np.array([r[2] - r[0] for r in rects])
        h = np.array([r[3] - r[1] for r in rects])
        mw, mh = float(np.median(w)), float(np.median(h))
        rects = [
            r
            for r, a, b in zip(rects, w, h, strict=True)
            if abs(a - mw) <= 0.3 * mw and abs(b - mh) <= 0.3 * mh
        ]
    treads = [((a0 + a1) / 2, b1) for a0, _, a1, b1 in rects]
    if not treads:
        return []
    treads.sort(key=lambda t: t[1])
    flights: list[list[tuple[float, float]]] = [[treads[0]]]
    for t in treads[1:]:
        cur = flights[-1]
        if len(cur) >= 2:
            step = cur[-1][0] - cur[-2][0]
            dz = cur[-1][1] - cur[-2][1]
            same = np.sign(t[0] - cur[-1][0]) == np.sign(step) and t[1] - cur[-1][1] < 1.5 * dz
        else:
            same = t[1] - cur[-1][1] < 0.4 and abs(t[0] - cur[-1][0]) < 0.6
        if same:
            cur.append(t)
        else:
            flights.append([t])
    out: list[tuple[ComponentKind, Any, dict[str, Any]]] = []
    for fl in flights:
        if len(fl) < 2:
            problems.append(f"a stair tread at z {fl[0][1]:.2f} m belongs to no flight")
            continue
        k = np.arange(1, len(fl) + 1, dtype=np.float64)
        x = np.array([t[0] for t in fl])
        z = np.array([t[1] for t in fl])
        bx, ax_ = np.polyfit(k, x, 1)
        bz, az = np.polyfit(k, z, 1)
        n = len(fl)
        foot_x, head_x = ax_, ax_ + (n + 1) * bx
        zf, zh = az, az + (n + 1) * bz
        lo, hi = sorted((foot_x, head_x))
        ys = []
        for a0, b0, a1, b1 in (pl.rect(r) for r in _fill_rects(pl.masks.stair, pl.masks.stair)):
            if _overlap((lo, hi), (a0, a1))[1] - _overlap((lo, hi), (a0, a1))[0] > 0:
                ys += [b0, b1]
        if not ys:
            problems.append(f"a stair flight at x {lo:.2f}-{hi:.2f} m has no plan: skipped")
            continue
        ya, yb = min(ys), max(ys)
        corners = [[foot_x, ya, zf], [foot_x, yb, zf], [head_x, yb, zh], [head_x, ya, zh]]
        out.append(
            (ComponentKind.STAIR, Stair(_a(corners), n_steps=n, rise=abs(bz), going=abs(bx)), {})
        )
    return out


# --- the reader ---------------------------------------------------------------------------------


def _load(item: Any, k: int) -> tuple[str, U8]:
    if isinstance(item, np.ndarray):
        name = f"image {k + 1}"
        img: Any = item
    else:
        name, _ = checked_file(item)
        img = cv2.imread(name, cv2.IMREAD_COLOR)
        if img is None:
            raise InvalidInputError(f"{name}: not an image OpenCV can read (PNG, JPEG, TIFF)")
    if img.ndim == 2:
        img = cv2.cvtColor(img, cv2.COLOR_GRAY2BGR)
    if img.ndim != 3 or img.shape[2] != 3 or img.dtype != np.uint8:
        raise InvalidInputError(f"{name}: expected an 8-bit colour or grey image")
    return name, np.ascontiguousarray(img)


def _find_views(m: _Masks) -> list[tuple[int, int, int, int]]:
    geo = m.tube | m.platform | m.toe | m.stair | m.base
    if not m.colour:
        geo = m.black.copy()
        n, lab, stats = _label(geo.astype(np.uint8), connectivity=8)
        keep = np.zeros(n, bool)
        for i in range(1, n):
            w, h = stats[i, 2], stats[i, 3]
            keep[i] = min(w, h) >= 120
        geo = keep[lab]
    d = cv2.dilate(geo.astype(np.uint8), np.ones((31, 31), np.uint8))
    n, lab, stats = _label(d, connectivity=8)
    boxes = []
    for i in range(1, n):
        u, v, w, h, _ = (int(x) for x in stats[i])
        if w < 80 or h < 80:
            continue
        sub = geo[v : v + h, u : u + w]
        total = int(np.count_nonzero(sub))
        if total < 300:
            continue
        # a dimension (a long line between its extension lines: blurred, their ink joins
        # into one piece as wide as a view) has most of its ink in a band of a few pixels
        band = max(
            float(np.convolve(sub.sum(axis=ax), np.ones(5), mode="valid").max()) for ax in (0, 1)
        )
        if band >= 0.6 * total:
            continue
        boxes.append((u, v, u + w, v + h))
    boxes.sort(key=lambda b: -(b[2] - b[0]) * (b[3] - b[1]))
    return boxes[:3]


def _crop(m: _Masks, box: tuple[int, int, int, int]) -> _Masks:
    u0, v0, u1, v1 = box
    sl = (slice(v0, v1), slice(u0, u1))
    return _Masks(
        m.tube[sl], m.platform[sl], m.toe[sl], m.stair[sl], m.base[sl], m.black[sl], m.colour,
        m.ink[sl], None if m.solid is None else m.solid[sl],
        None if m.core is None else m.core[sl],
        None if m.darkness is None else m.darkness[sl], m.line_dark,
    )  # fmt: skip


def read_raster_design(
    paths: str | os.PathLike[str] | npt.NDArray[np.uint8] | Sequence[Any],
    *,
    recover: bool = False,
) -> DesignResult:
    """Read a design from raster drawings: one sheet with front, side and plan views, or up to
    three images with one view each (docs/drawings.md).

    Parameters
    ----------
    paths : path, image array, or sequence of them
        PNG/JPEG files (or BGR uint8 arrays (H, W, 3)).
    recover : bool
        Keep going past what cannot be read (an unidentified view, an unreadable dimension) and
        list it in ``DesignResult.problems``; by default the first problem raises.

    Returns
    -------
    DesignResult
        The design (``source`` design, in the design frame: metres, origin at the minimum
        corner, x along the façade, y away from the building, z up).

    Raises
    ------
    InvalidInputError
        An image that is not a drawing, a view that cannot be identified, a dimension that
        cannot be read (strict mode), naming the file.
    """
    items: list[Any] = [paths] if isinstance(paths, str | os.PathLike | np.ndarray) else list(paths)
    if not 1 <= len(items) <= 3:
        raise InvalidInputError(f"expected one sheet or up to three view images; got {len(items)}")
    problems: list[str] = []

    def problem(msg: str) -> None:
        if not recover:
            raise InvalidInputError(msg)
        problems.append(msg)

    views: dict[str, _View] = {}
    scales: list[float] = []
    pending: list[tuple[str, _View | None, list[tuple[int, int, int, int]], str]] = []
    for k, item in enumerate(items):
        name, img = _load(item, k)
        img, skew = _deskew(img)
        m = _masks(img)
        boxes = _find_views(m)
        if not boxes:
            raise InvalidInputError(
                f"{name}: no drawing found (no tube lines or fills of a scaffold design sheet)"
            )
        geo = np.zeros(m.black.shape, bool)
        for u0, v0, u1, v1 in boxes:
            geo[v0:v1, u0:u1] = True
        texts = _texts(img, m.black, geo)
        dark = (255.0 - cv2.cvtColor(img, cv2.COLOR_BGR2GRAY).astype(np.float64)) / 255.0
        dark = np.where(geo, 0.0, dark)
        dims = []
        for t in texts:
            if _parse_number(t.text) is None:
                continue
            dim = _dimension(t, dark)
            if dim is None or dim.p1 - dim.p0 < 20:
                problem(f"{name}: the dimension {t.text!r} at pixel {t.centre} has no line")
                continue
            dims.append(dim)
        if dims:
            values = np.array([d.value for d in dims])
            lengths = np.array([d.p1 - d.p0 for d in dims])
            ratio = values / lengths
            good = np.abs(ratio - np.median(ratio)) < 0.02 * np.median(ratio)
            for d, g in zip(dims, good, strict=True):
                if not g:
                    problem(f"{name}: the dimension {d.text.text!r} disagrees with the others")
            scale_mm = float(values[good].sum() / lengths[good].sum())
            scales.append(scale_mm)
            title = next((t for t in texts if "mm/px" in t.text.replace(" ", "")), None)
            if title is not None:
                mt = re.search(r"(\d+(?:\.\d+)?)\s*mm/px", title.text)
                if mt and abs(float(mt.group(1)) - scale_mm) > 0.01 * scale_mm:
                    problem(
                        f"{name}: the title block's scale {mt.group(1)} mm/px disagrees with "
                        f"the dimensions' {scale_mm:.3f} mm/px"
                    )
                elif mt:
                    # the stated scale, checked by the dimensions, is exact where they are
                    # good to a pixel
                    scales[-1] = float(mt.group(1))
        # which view is which: the caption under it, else the layout
        names: list[str | None] = []
        for box in boxes:
            cap = None
            for t in texts:
                word = t.text.upper().replace(" ", "")
                uc, vc = t.centre
                if box[0] - 50 <= uc <= box[2] + 50 and box[3] <= vc <= box[3] + 320:
                    for key in ("FRONT", "SIDE", "PLAN"):
                        if key in word and "VIEW" in word:
                            cap = key.lower()
            names.append(cap)
        if None in names:
            unknown = [i for i, n in enumerate(names) if n is None]
            if len(boxes) == 3:
                lay = _layout_names(boxes)
                for i in unknown:
                    names[i] = lay[i]
            problem(
                f"{name}: {len(unknown)} view(s) without a readable caption"
                + (" (identified from the layout)" if len(boxes) == 3 else "")
            )
        for box, vname in zip(boxes, names, strict=True):
            if vname is None or vname in views:
                if vname is not None:
                    problem(f"{name}: a second {vname} view ignored")
                continue
            pad = 6
            b = (
                max(box[0] - pad, 0),
                max(box[1] - pad, 0),
                min(box[2] + pad, img.shape[1]),
                min(box[3] + pad, img.shape[0]),
            )
            views[vname] = _View(vname, b, _crop(m, b), 0.0, image=k)
        pending.append((name, None, boxes, f"{skew:.2f}"))
    if not scales:
        raise InvalidInputError(
            f"{', '.join(p[0] for p in pending)}: no dimension could be read; the scale is unknown"
        )
    s = float(np.median(scales)) / 1000.0
    for v in views.values():
        v.s = s
        _read_view(v)
    # one sheet: the third-angle layout aligns the plan's x and the side view's z with the
    # front view's exactly
    fr = views.get("front")
    if fr is not None:
        for other, axis in (("plan", 0), ("side", 1)):
            o = views.get(other)
            if o is None or o.image != fr.image:
                continue
            if axis == 0:
                o.u_ref = fr.u_ref + fr.box[0] - o.box[0]
            else:
                o.v_ref = fr.v_ref + fr.box[1] - o.box[1]
    for v in views.values():
        _finish_view(v)
    _align(views)
    components = _build(views, problems)
    if not recover and problems:
        raise InvalidInputError(f"{pending[0][0]}: {problems[0]}")
    if components:
        shift = RigidTransform(translation=-design_origin(ScaffoldModel(tuple(components))))
        components = [c.transformed(shift) for c in components]
    model = assemble_design(
        components,
        metadata={
            "reader": "scaffscan.drawing.read_raster_design",
            "files": [p[0] for p in pending],
            "mm_per_px": s * 1000,
            "skew_deg": [float(p[3]) for p in pending],
            "views": sorted(views),
        },
    )
    return DesignResult(model, tuple(problems))


def _layout_names(boxes: list[tuple[int, int, int, int]]) -> list[str]:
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
