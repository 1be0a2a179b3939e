"""Tubes and boards drawn in other styles than two edge lines and colour fills, made into the
reader's own masks: tubes as filled bars or single centre lines (outlined at tube width), boards
as outlines only (the paper between their lines filled in)."""

from __future__ import annotations

import cv2
import numpy as np
import numpy.typing as npt

from scaffscan.drawing._params import RasterParams
from scaffscan.drawing._raster_lines import (
    line_weight,
)
from scaffscan.drawing._raster_masks import BoolImage, Masks, label_components

__all__ = ["tube_drawing"]


def tube_drawing(mask: BoolImage, width_px: float, params: RasterParams) -> str:
    """How a view's tubes are drawn (their ink ``mask`` (H, W), a tube ``width_px`` wide):
    ``"outline"`` (two edge lines a tube width apart), ``"filled"`` (bars a tube width thick:
    the ink's line weight at least :attr:`RasterParams.filled_weight` of the width) or
    ``"centre"`` (single lines: under :attr:`RasterParams.paired_ink` of the ink has ink a
    tube width across it, along a row or a column)."""
    if not mask.any():
        return "outline"
    if line_weight(mask) >= params.filled_weight * width_px:
        return "filled"
    w = max(1, round(width_px))
    m8 = mask.astype(np.uint8)
    paired = total = 0
    # the rows' lines with a partner a tube width up or down, the columns' left or right
    for axis, kernel in ((0, (1, 9)), (1, (9, 1))):
        lines = cv2.morphologyEx(m8, cv2.MORPH_OPEN, np.ones(kernel, np.uint8)) > 0
        near = cv2.dilate(lines.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0
        partner = np.roll(near, w, axis=axis) | np.roll(near, -w, axis=axis)
        paired += int((partner & lines).sum())
        total += int(lines.sum())
    if not total:
        return "outline"
    return "centre" if paired / total < params.paired_ink else "outline"


def _bars(filled: BoolImage, width_px: float) -> BoolImage:
    """The outlines (H, W) of filled tube bars ``filled`` (H, W) a tube ``width_px`` wide,
    each bar outlined in full as an outline drawing draws it: the bars along the rows and
    along the columns (the runs of four tube widths or more) outlined apart, their lines on
    through the bars they cross (where the fill hides where one tube ends on another); the
    rest of the fill (inclined bars, end-on discs) by its own border."""
    m8 = filled.astype(np.uint8)
    k3 = np.ones((3, 3), np.uint8)
    run = max(9, round(4 * width_px))
    edge = m8.astype(bool) & ~(cv2.erode(m8, k3) > 0)
    for kernel in ((1, run), (run, 1)):
        bars = cv2.morphologyEx(m8, cv2.MORPH_OPEN, np.ones(kernel, np.uint8))
        edge |= (bars > 0) & ~(cv2.erode(bars, k3) > 0)
    return np.asarray(edge, dtype=bool)


def _inclined_outlines(lines: BoolImage, width_px: float) -> BoolImage:
    """The outlines (H, W) of inclined single centre lines ``lines`` (H, W) drawn as tubes
    ``width_px`` wide: each straight line (the longest a Hough transform finds in a piece,
    its pixels within 1.5 px of it, their principal axis and extreme ends; then the next in
    what is left) outlined as an outline drawing draws a tube, its two edges and its ends;
    lines no longer than three tube widths (a tube's end-on circle) left out."""
    out = np.zeros(lines.shape, np.uint8)
    bridged = cv2.dilate(lines.astype(np.uint8), np.ones((3, 3), np.uint8))
    n, lab, stats = label_components(bridged, connectivity=8)
    r = width_px / 2
    least = 3 * width_px
    for i in range(1, n):
        bu, bv, bw, bh = (int(x) for x in stats[i, :4])
        if max(bw, bh) <= least:
            continue
        left = (lab[bv : bv + bh, bu : bu + bw] == i) & lines[bv : bv + bh, bu : bu + bw]
        for _ in range(8):
            if int(left.sum()) < least:
                break
            found = cv2.HoughLinesP(
                left.astype(np.uint8), 1, np.pi / 360, threshold=max(8, round(least / 2)),
                minLineLength=least, maxLineGap=3,
            )  # fmt: skip
            if found is None:
                break
            segs = np.asarray(found, np.float64).reshape(-1, 4)
            if not len(segs):
                break
            u0, v0, u1, v1 = segs[
                np.argmax(np.hypot(segs[:, 2] - segs[:, 0], segs[:, 3] - segs[:, 1]))
            ]
            d = np.array([u1 - u0, v1 - v0]) / max(float(np.hypot(u1 - u0, v1 - v0)), 1e-9)
            vv, uu = np.nonzero(left)
            pts = np.stack([uu, vv], axis=1).astype(np.float64)
            rel = pts - np.array([u0, v0])
            off = np.abs(rel @ np.array([-d[1], d[0]]))
            along = rel @ d
            span = float(np.hypot(u1 - u0, v1 - v0))
            on = (off <= 1.5) & (along >= -3) & (along <= span + 3)
            if int(on.sum()) < least:
                break
            left[vv[on], uu[on]] = False
            q = pts[on]
            c = q.mean(axis=0)
            _, _, vt = np.linalg.svd(q - c, full_matrices=False)
            dd = vt[0]
            t = (q - c) @ dd
            a, b = c + t.min() * dd, c + t.max() * dd
            e = np.array([-dd[1], dd[0]]) * r
            poly = np.array([a + e, b + e, b - e, a - e]) + np.array([bu, bv])
            cv2.polylines(out, [np.round(poly).astype(np.int32)], True, 1, 1, cv2.LINE_8)
    return out > 0


def _as_outlines(m: Masks, kind: str, width_px: float) -> None:
    """A view's tube lines (``m.tube``, ``m.core``, in place) drawn as outlines: the edges of
    filled bars (their ink ``m.ink`` too, :func:`_bars`); single centre lines widened to a
    tube's width first (their ink kept: a tube seen end on is drawn as a circle of its
    radius, which :func:`~scaffscan.drawing._raster_tubes.ring_ratio` finds as it finds an
    outline's)."""
    tube = m.tube.astype(np.uint8)
    k3 = np.ones((3, 3), np.uint8)
    if kind == "centre":
        # the lines along the columns widened across only (an upright's ends stay where
        # drawn), those along the rows all round (a member drawn from the node it ends on
        # reaches the far edge of the upright there, as an outline drawing draws it), the
        # inclined ones outlined from their ends; each outlined apart
        d = max(3, round(width_px) | 1)
        run = max(9, 2 * d)
        rows = np.asarray(cv2.morphologyEx(tube, cv2.MORPH_OPEN, np.ones((1, run), np.uint8)))
        cols = np.asarray(cv2.morphologyEx(tube, cv2.MORPH_OPEN, np.ones((run, 1), np.uint8)))
        rest = (tube > 0) & ~((rows > 0) | (cols > 0))
        edge = _inclined_outlines(rest, width_px)
        for bar in (
            cv2.dilate(rows, np.ones((d, d), np.uint8)),
            cv2.dilate(cols, np.ones((1, d), np.uint8)),
        ):
            edge |= (bar > 0) & ~(cv2.erode(bar, k3) > 0)
    else:
        edge = _bars(tube > 0, width_px)
    m.tube = edge
    m.core = edge


def _fill_outlines(m: Masks, s: float, plan: bool, params: RasterParams) -> None:
    """A colour view's boards drawn as outlines only (``m.platform``, ``m.toe``, ``m.base``,
    in place): each board's lines of at most :attr:`RasterParams.outline_weight` pixels, the
    paper they enclose (with the tube lines drawn over their borders) filled in. A piece of
    paper is a board's inside where at least :attr:`RasterParams.outline_share` of its border
    is that board's colour (the rest the tubes, or another board, drawn over it); the paper
    round the drawing and between tubes is bordered by tube lines. ``s``: metres per
    pixel; ``plan``: whether the view is the plan."""
    boards = {"platform": m.platform, "toe": m.toe, "base": m.base}
    thin = [k for k, b in boards.items() if b.any() and line_weight(b) <= params.outline_weight]
    if m.grey is not None and m.grey.any():
        # base plates' outlines or hatches, thin grey lines (a fill's mask keeps none):
        # closed over the tube lines drawn across them, each square piece's box filled (a
        # corner may be drawn over; a fill's squares stay as they are)
        kc = 2 * max(1, round(line_weight(m.tube))) + 3
        closed = _closed(m.grey, kc).astype(np.uint8)
        n, _, stats = label_components(closed, connectivity=8)
        m.base = m.base.copy()
        least, most = (x / s for x in params.base_plate_size)
        for bu, bv, bw, bh, area in stats[1:]:
            side = min(bw, bh)
            square = max(bw, bh) <= 1.5 * side and least <= side <= most
            box = m.base[bv : bv + bh, bu : bu + bw]
            # half its outline drawn, at least; a filled square (its fill read) as it is
            if square and area >= bw + bh and float(box.mean()) < 0.5:
                box[:] = True
        thin = [b for b in thin if b != "base"]
    if not thin:
        return
    ink = m.tube | m.platform | m.toe | m.stair | m.base | m.black
    paper = (~ink).astype(np.uint8)
    n, lab, stats = label_components(paper, connectivity=4)
    if n <= 1:
        return
    k3 = np.ones((3, 3), np.uint8)
    border = (paper > 0) & (cv2.dilate((~(paper > 0)).astype(np.uint8), k3) > 0)
    h, w = paper.shape
    at = lab[border]
    n_border = np.bincount(at, minlength=n).astype(float)
    shares = {
        k: np.bincount(at[(cv2.dilate(boards[k].astype(np.uint8), k3) > 0)[border]], minlength=n)
        / np.maximum(n_border, 1.0)
        for k in thin
    }
    big = stats[:, 4] > params.outline_max_area * h * w
    edge = (stats[:, 0] == 0) | (stats[:, 1] == 0)
    edge |= (stats[:, 0] + stats[:, 2] >= w) | (stats[:, 1] + stats[:, 3] >= h)
    best = np.stack([shares[k] for k in thin]).max(axis=0)
    cand = np.flatnonzero((best >= params.outline_share) & ~big & ~edge)
    near = {k: cv2.dilate(b.astype(np.uint8), k3) > 0 for k, b in boards.items()}
    others = {k: np.logical_or.reduce([b for o, b in near.items() if o != k]) for k in thin}
    picked: dict[str, list[int]] = {k: [] for k in thin}
    # in the front and side views a toe-board stands on a deck, its foot on a tube's line
    under = None if plan else cv2.dilate(m.tube.astype(np.uint8), k3) > 0
    for i in cand[cand > 0]:
        # a toe-board lies on a deck: a thin piece between their lines is the toe-board's,
        # a wide one the deck's
        thin_piece = min(stats[i, 2], stats[i, 3]) * s <= params.outline_toe_width
        first = ("toe", "platform") if thin_piece else ("platform", "toe")
        order = sorted(thin, key=(*first, "base").index)
        scores = [_between(near[k], others[k], stats[i], under if k == "toe" else None)
                  for k in order]  # fmt: skip
        if max(scores) > 0:
            picked[order[int(np.argmax(scores))]].append(int(i))
    for name, ids in picked.items():
        if ids:
            setattr(m, name, boards[name] | np.isin(lab, ids))


def _between(
    own: BoolImage, other: BoolImage, stat: npt.NDArray[np.int32], under: BoolImage | None
) -> int:
    """How a piece of paper (its ``stat``: box u, v, width, height) lies between a board's
    lines: 2 where the board's (``own`` (H, W): within a pixel of its lines) run along most
    of two opposite sides of its box (its top and bottom, or its left and right), 1 where
    one side is the board's, the other another board's drawn over it (``other``) or, its
    bottom, a line of ``under`` (H, W) where given, else 0."""
    bu, bv, bw, bh = (int(x) for x in stat[:4])
    h, w = own.shape

    def along(mask: BoolImage, row: int | None = None, col: int | None = None) -> bool:
        if row is not None:
            return 0 <= row < h and float(mask[row, bu : bu + bw].mean()) >= 0.5
        assert col is not None
        return 0 <= col < w and float(mask[bv : bv + bh, col].mean()) >= 0.5

    best = 0
    for a, b in (({"row": bv - 1}, {"row": bv + bh}), ({"col": bu - 1}, {"col": bu + bw})):
        own_a, own_b = along(own, **a), along(own, **b)
        if own_a and own_b:
            return 2
        if (own_a and along(other, **b)) or (own_b and along(other, **a)):
            best = 1
        if under is not None and "row" in b and own_a and along(under, **b):
            best = 1
    return best


def _closed(mask: BoolImage, k: int) -> BoolImage:
    """A mask (H, W) closed over ``k`` x ``k`` pixels, nothing closed onto its border (OpenCV
    erodes as if the image went on beyond it)."""
    padded = np.pad(mask.astype(np.uint8), k)
    out = cv2.morphologyEx(padded, cv2.MORPH_CLOSE, np.ones((k, k), np.uint8))
    return np.ascontiguousarray(out[k:-k, k:-k] > 0)
