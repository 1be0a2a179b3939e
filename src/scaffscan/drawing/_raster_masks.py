"""A design sheet's pixels by what they show: tube, platform, toe-board, stair and base plate
ink and fills, black lines, and the tubes' ink for their end-on rings (docs/drawings.md).

A colour sheet is segmented by its palette's hues, its thin lines found again where blur and
JPEG faded them (by the hue they give their background, :func:`_ink_lines`, or by being bluer
than both sides, :func:`_bluer_lines`); a monochrome sheet by texture: hatches, cross-hatches,
solid fills and dashes (:func:`_mono_masks`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np
import numpy.typing as npt

from scaffscan._sheet_colours import BLACK, SHEET_PALETTE, STAIR_BGR, TUBE_BGR
from scaffscan.drawing._params import RasterParams
from scaffscan.typing import FloatArray

__all__ = [
    "BoolImage",
    "Masks",
    "UInt8Image",
    "crop_masks",
    "label_components",
    "sheet_masks",
]


UInt8Image = npt.NDArray[np.uint8]


BoolImage = npt.NDArray[np.bool_]


def label_components(
    mask: npt.NDArray[Any], *, connectivity: int
) -> tuple[int, npt.NDArray[np.int32], npt.NDArray[np.int32]]:
    """Connected components of a mask (H, W): their number, the label image and the stats
    (``cv2.connectedComponentsWithStats``), as plain numpy arrays."""
    n, lab, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=connectivity)
    return int(n), np.asarray(lab, dtype=np.int32), np.asarray(stats, dtype=np.int32)


def _as_float32(values: Any) -> npt.NDArray[np.float32]:
    """``values`` (an OpenCV result) as a float32 array."""
    return np.asarray(values, dtype=np.float32)


@dataclass
class Masks:
    """A sheet's (or a view's crop's) pixels by class, each (H, W): tube lines, platform,
    toe-board, stair and base plate ink or fills, black ink; whether the sheet is in colour;
    the tubes' ink for their end-on rings (:func:`~scaffscan.drawing._raster_tubes.ring_ratio`)."""

    tube: BoolImage
    platform: BoolImage
    toe: BoolImage
    stair: BoolImage
    base: BoolImage
    black: BoolImage
    colour: bool
    ink: npt.NDArray[np.float32]
    solid: BoolImage | None = None  # monochrome: solid fills (classified per view)
    core: BoolImage | None = None  # colour: the tube lines within their half-darkness width
    # blurred monochrome: the darkness (H, W) over the sheet's paper-to-ink contrast, and
    # its typical value on the tube lines' middles (for :func:`ring_closure`)
    darkness: npt.NDArray[np.float32] | None = None
    line_dark: float = 0.0
    grey: BoolImage | None = None  # sharp colour: base plate grey, its thin lines too

    def lines(self) -> BoolImage:
        """The drawn lines (H, W): tube, black and stair ink."""
        return self.tube | self.black | self.stair


def sheet_masks(img: UInt8Image, params: RasterParams | None = None) -> Masks:
    """A sheet's masks (:class:`Masks`) from its image (H, W, 3) BGR: by its palette's hues
    where it is in colour (:attr:`RasterParams.colour_fraction`), else by texture
    (:func:`_mono_masks`)."""
    p = RasterParams() if params is None else params
    b, g, r = cv2.split(img)
    mx = cv2.max(cv2.max(b, g), r)
    mn = cv2.min(cv2.min(b, g), r)
    sat = cv2.subtract(mx, mn)
    colourful = int(cv2.countNonZero((sat > p.saturation).astype(np.uint8)))
    inked = int(cv2.countNonZero((mn < p.ink_below).astype(np.uint8)))
    if colourful > p.colour_fraction * max(1, inked):
        return _colour_masks(img, (b, g, r), mx, mn, sat, p)
    return _mono_masks(img, p)


def _colour_masks(
    img: UInt8Image,
    bgr: tuple[Any, Any, Any],
    mx: Any,
    mn: Any,
    sat: Any,
    p: RasterParams,
) -> Masks:
    """A colour sheet's masks from its image (H, W, 3), its channels ``bgr``, their maximum
    ``mx``, minimum ``mn`` and saturation ``sat`` (OpenCV's uint8 images (H, W))."""
    b, g, r = bgr
    # lines: a quarter of the ink's contrast (thin lines fade under blur and JPEG);
    # fills: half of it (their borders where they are)
    blue = cv2.subtract(b, cv2.max(g, r))
    strong = blue[blue > p.blue_floor]
    # half the lines' peak contrast: blurred lines stay about as thin as drawn
    floor = float(p.blue_floor)
    thr = (
        max(floor, p.blue_line_fraction * float(np.percentile(strong, p.blue_line_percentile)))
        if strong.size
        else floor
    )
    red_over_blue, green_over_blue = p.platform_excess
    platform = (cv2.subtract(r, b) > red_over_blue) & (cv2.subtract(g, b) > green_over_blue)
    toe = cv2.subtract(g, cv2.max(b, r)) > p.toe_excess
    platform = _unhatched(platform, p)
    toe = _unhatched(toe, p)
    tube = (blue > thr) & (b > p.tube_blue)
    pure = tube.copy()
    red_over_green, red_over_blue = p.stair_excess
    stair = (cv2.subtract(r, g) > red_over_green) & (cv2.subtract(r, b) > red_over_blue)
    line = np.zeros(tube.shape, bool)
    sharp = _is_sharp(img, np.asarray(mn, np.uint8), p)
    if not sharp:
        line = _add_faded_lines(img, bgr, mn, tube, stair, p)
    saturation, brightest, darkest = p.base_grey
    grey_px = _unhatched((sat < saturation) & (mx < brightest) & (mn > darkest), p)
    # a base plate is a fill, not the thin greyish seam blur leaves along a line
    grey = cv2.morphologyEx(grey_px.astype(np.uint8), cv2.MORPH_OPEN, np.ones((3, 3), np.uint8)) > 0
    base = grey & ~tube
    brightest, saturation = p.black_below
    black = (mx < brightest) & (sat < saturation)
    # the tubes' ink for their end-on rings (:func:`ring_ratio`): their darkness, within the
    # lines' half-darkness width (a blurred line's flanks, JPEG's ringing around it,
    # would fill a crossing's diagonals); or the tube colour where it is pure
    dark = 255.0 - cv2.cvtColor(img, cv2.COLOR_BGR2GRAY).astype(np.float32)
    core = tube & (line | pure)
    ink = np.where(core, dark / 255.0, 0.0).astype(np.float32)
    # the thin grey lines of base plates outlined or hatched, on a sheet as drawn (blur and
    # JPEG leave grey seams along every line)
    grey_lines = grey_px & ~tube if sharp else None
    return Masks(tube, platform, toe, stair, base, black, True, ink, core=core, grey=grey_lines)


def _unhatched(mask: BoolImage, p: RasterParams) -> BoolImage:
    """A board mask (H, W) with its hatched pieces made solid: a piece covering less than
    :attr:`RasterParams.hatch_fraction` of its box (a hatch in the board's colour, not a fill)
    closed over the hatch's pitch (:attr:`RasterParams.hatch_close` px) and filled inside its
    outer contour; solid fills as they are."""
    n, lab, stats = label_components(mask.astype(np.uint8), connectivity=8)
    hollow = [
        i
        for i in range(1, n)
        if stats[i, 4] >= 40 and stats[i, 4] < p.hatch_fraction * stats[i, 2] * stats[i, 3]
    ]
    if not hollow:
        return mask
    k = p.hatch_close
    picked = np.isin(lab, hollow).astype(np.uint8)
    sel = np.asarray(cv2.morphologyEx(picked, cv2.MORPH_CLOSE, np.ones((k, k), np.uint8)))
    contours, _ = cv2.findContours(sel, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    out = mask.astype(np.uint8)
    cv2.drawContours(out, contours, -1, 1, thickness=-1)
    return np.asarray(out > 0)


def _add_faded_lines(
    img: UInt8Image,
    bgr: tuple[Any, Any, Any],
    mn: Any,
    tube: BoolImage,
    stair: BoolImage,
    p: RasterParams,
) -> BoolImage:
    """Add to the ``tube`` and ``stair`` masks (H, W, in place) the thin lines of a blurred or
    JPEG-compressed sheet, faded out of the colour tests: by the hue of what they do to their
    background, or (a tube line between two fills) by being bluer than both; never a pixel
    drawn in another colour (a sheet drawn in its palette alone, every ink pixel a pure
    colour, has none). Returns the mask of all the thin lines (H, W)."""
    b, g, r = bgr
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
        _bluer_lines(_as_float32(cv2.subtract(b, cv2.max(g, r), dtype=cv2.CV_32F)))
        | _bluer_lines(_as_float32(cv2.subtract(b, g)))
    ) & (mn < p.bluer_below)
    tol = p.palette_tol
    more = (by_ink[0] | bluer) & ~tube
    tube |= more & ~_in_palette(img, more, [c for c in SHEET_PALETTE if c != TUBE_BGR], tol=tol)
    more = by_ink[1] & ~stair
    stair |= more & ~_in_palette(img, more, [c for c in SHEET_PALETTE if c != STAIR_BGR], tol=tol)
    return line


def _is_sharp(img: UInt8Image, mn: UInt8Image, p: RasterParams) -> bool:
    """Whether a sheet (H, W, 3) is drawn as it was drawn: at least
    :attr:`RasterParams.sharp_fraction` of its ink pixels (a sample of those whose darkest
    channel ``mn`` (H, W) is below :attr:`RasterParams.ink_below`) show a pure palette colour
    (black on a monochrome sheet)."""
    sample = img[::4, ::4][mn[::4, ::4] < p.ink_below]
    if not len(sample):
        return True
    where = np.ones((1, len(sample)), bool)
    hit = _in_palette(sample[None], where, SHEET_PALETTE, tol=p.palette_tol)
    return bool(hit.mean() >= p.sharp_fraction)


def _in_palette(
    img: UInt8Image, where: BoolImage, colours: Sequence[tuple[int, ...]], *, tol: int
) -> BoolImage:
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
    img: UInt8Image,
    inks: Sequence[tuple[int, int, int]],
    *,
    min_contrast: float = 20.0,
    chroma_sigma: float = 2.0,
    dilution: tuple[float, float] = (0.25, 1.25),
    max_residual: float = 0.4,
) -> tuple[list[BoolImage], BoolImage]:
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


def _middle(x: npt.NDArray[np.float32]) -> BoolImage:
    """Where a line strength ``x`` (H, W) peaks across its line: a maximum (ties kept) along
    the row or the column, whichever it bends more along."""
    pad = np.pad(x, 1, mode="edge")
    c = pad[1:-1, 1:-1]
    lf, rt, up, dn = pad[1:-1, :-2], pad[1:-1, 2:], pad[:-2, 1:-1], pad[2:, 1:-1]
    across_row = (2 * c - lf - rt) >= (2 * c - up - dn)
    return np.asarray(np.where(across_row, (c >= lf) & (c >= rt), (c >= up) & (c >= dn)))


def _bluer_lines(blueness: npt.NDArray[np.float32], *, min_rise: float = 12.0) -> BoolImage:
    """Thin lines bluer than what is on both sides of them (H, W): where a blueness (H, W)
    (blue less the larger of green and red, or blue in excess of green: see :func:`sheet_masks`),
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


def _mono_masks(img: UInt8Image, p: RasterParams) -> Masks:
    """Monochrome: classes by texture. A 45° hatch (thin anti-diagonal lines a hatch pitch apart
    along a row) is a platform seen on its face, a cross-hatch a toe-board; solid fills (at
    least 3 px thick) are boards seen on edge, treads and base plates (told apart per view, see
    :func:`~scaffscan.drawing._raster_views.read_view`); short isolated dashes are stringers;
    the rest of the black lines are tube outlines."""
    gray = np.asarray(cv2.cvtColor(img, cv2.COLOR_BGR2GRAY), np.uint8)
    ink_ = _mono_ink(gray, sharp=_is_sharp(img, gray, p), ink_below=p.mono_ink_below)
    blk = ink_.black
    k3 = np.ones((3, 3), np.uint8)
    solid = cv2.morphologyEx(ink_.fill.astype(np.uint8), cv2.MORPH_OPEN, k3) > 0
    hatch, cross, hatch_px = _hatches(ink_, solid, p.hatch_pitch)
    interior = cv2.erode(solid.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0
    lines = blk & ~hatch_px & ~interior
    # dashes: small pieces of line on their own
    _, lab, stats = label_components(lines.astype(np.uint8), connectivity=8)
    longest, largest = p.dash_size
    small = (np.maximum(stats[:, 2], stats[:, 3]) <= longest) & (stats[:, 4] <= largest)
    small[0] = False
    dash = small[lab]
    tube = lines & ~dash
    if not ink_.sharp:
        # the tubes' ink for their end-on rings (:func:`ring_ratio`): their darkness over their
        # lines' full width (a line's middle alone misses a ring drawn between two pixels)
        near = cv2.dilate(tube.astype(np.uint8), k3) > 0
        ink = np.where(near & ink_.wide, 255 - gray, 0).astype(np.float32)
    else:
        ink = np.where(tube, 255 - gray, 0).astype(np.float32)
    z = np.zeros_like(blk)
    m = Masks(tube, hatch, cross, dash, z.copy(), blk, False, ink)
    m.solid = solid
    if ink_.darkness is not None and tube.any():
        m.darkness = ink_.darkness
        m.line_dark = float(np.median(ink_.darkness[tube]))
    return m


def _shifted(m: BoolImage, du: int) -> BoolImage:
    """A mask (H, W) moved ``du`` pixels along its rows (right where positive), filled with
    False."""
    out = np.zeros_like(m)
    if du > 0:
        out[:, du:] = m[:, :-du]
    else:
        out[:, :du] = m[:, -du:]
    return out


def _hatches(
    ink_: _MonoInk, solid: BoolImage, pitch: int
) -> tuple[BoolImage, BoolImage, BoolImage]:
    """A monochrome sheet's hatched rectangles (H, W), its cross-hatched ones (H, W) and the
    hatch lines' pixels (H, W): parallel diagonals ``pitch`` pixels apart along a row, clear of
    the solid fills ``solid`` (H, W)."""
    blk, tone = ink_.black, ink_.tone
    k3 = np.ones((3, 3), np.uint8)
    near_solid = cv2.dilate(solid.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0
    kd = np.eye(7, dtype=np.uint8)  # along (1, 1): u - v constant
    ka = np.ascontiguousarray(np.fliplr(kd))  # along (1, -1): u + v constant
    w8 = ink_.wide.astype(np.uint8)
    dm = (cv2.morphologyEx(w8, cv2.MORPH_OPEN, kd) > 0) & ~near_solid
    da = (cv2.morphologyEx(w8, cv2.MORPH_OPEN, ka) > 0) & ~near_solid
    # a hatch: parallel diagonals a pitch apart (a brace's two edges are farther apart); a
    # cross-hatch: diagonals crossed by diagonals a few pixels away
    per_a = da & (_shifted(da, pitch) | _shifted(da, -pitch))
    per_m = dm & (_shifted(dm, pitch) | _shifted(dm, -pitch))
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
            cuts |= long_v & (_shifted(long_v, g) | _shifted(long_v, -g))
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
    return hatch, cross, hatch_px


@dataclass
class _MonoInk:
    """What a monochrome sheet (H, W) shows in black, each (H, W): ``black`` its lines and
    fills as drawn (lines about a pixel wide); ``fill`` the pixels its solid fills are found
    in; ``wide`` its lines at their full width (where hatch lines are sought); ``tone`` its
    even grey fills (a hatch too fine for the sheet's blur, fused)."""

    black: BoolImage
    fill: BoolImage
    wide: BoolImage
    tone: BoolImage
    sharp: bool
    darkness: npt.NDArray[np.float32] | None = None  # blurred: (paper - grey) / contrast


def _mono_ink(gray: UInt8Image, *, sharp: bool, ink_below: int) -> _MonoInk:
    """The black ink of a monochrome sheet's grey image (H, W) (see :class:`_MonoInk`).

    A sharp sheet's ink is its dark pixels (below ``ink_below``), all of it, and it has no
    tone. On a
    blurred or JPEG-compressed one (not ``sharp``, see :func:`_is_sharp`) a thin line is grey and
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
        blk = gray < ink_below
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
    n, lab, _ = label_components(half.astype(np.uint8), connectivity=8)
    core = np.zeros(n, bool)
    core[lab[gray < ink + 0.15 * contrast]] = True
    core[0] = False
    fill = core[lab]
    grey = (gray < paper - 0.2 * contrast) & ~half & ~line
    k5 = np.ones((5, 5), np.uint8)
    tone = cv2.morphologyEx(grey.astype(np.uint8), cv2.MORPH_OPEN, k5) > 0
    darkness = np.clip((paper - gray.astype(np.float32)) / contrast, 0.0, 1.0)
    return _MonoInk(line | half, fill, wide | half, tone, False, darkness.astype(np.float32))


def _hatch_rects(
    px: BoolImage, blk: BoolImage, cuts: BoolImage, through: BoolImage, *, close: int = 11
) -> BoolImage:
    """The rectangles a hatch's pixels fill: regions of hatch lines (closed across their
    pitch, ``close`` pixels, bounded by the long lines ``cuts``), each as the extent of its own
    hatch pixels (a hatch is drawn to its border), out to its outline (past the long lines
    ``through`` it)."""
    reg = cv2.morphologyEx(px.astype(np.uint8), cv2.MORPH_CLOSE, np.ones((close, close), np.uint8))
    reg[cuts] = 0
    reg = cv2.morphologyEx(reg, cv2.MORPH_OPEN, np.ones((5, 5), np.uint8))
    n, lab, stats = label_components(reg, connectivity=8)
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


def crop_masks(m: Masks, box: tuple[int, int, int, int]) -> Masks:
    """The masks within a box (u0, v0, u1, v1), pixels (views of the arrays)."""
    u0, v0, u1, v1 = box
    sl = (slice(v0, v1), slice(u0, u1))
    return Masks(
        m.tube[sl], m.platform[sl], m.toe[sl], m.stair[sl], m.base[sl], m.black[sl], m.colour,
        m.ink[sl], None if m.solid is None else m.solid[sl],
        None if m.core is None else m.core[sl],
        None if m.darkness is None else m.darkness[sl], m.line_dark,
        None if m.grey is None else m.grey[sl],
    )  # fmt: skip
