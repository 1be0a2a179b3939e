"""A sheet's text and dimensions: text lines found and read by OCR, each number matched to its
dimension line and extension lines, the sheet's scale from them (docs/drawings.md)."""

from __future__ import annotations

import logging
import re
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np

from scaffscan.drawing._params import RasterParams
from scaffscan.drawing._raster_masks import BoolImage, UInt8Image, label_components
from scaffscan.typing import FloatArray

__all__ = ["Dimension", "Text", "find_texts", "parse_number", "read_dimension", "sheet_scale"]


_OCR: Any = None


def _ocr_engine() -> Any:
    """The OCR engine (RapidOCR), made on first use and kept (its log quietened)."""
    global _OCR
    if _OCR is None:
        logging.getLogger("RapidOCR").setLevel(logging.WARNING)
        from rapidocr import RapidOCR

        _OCR = RapidOCR()
        logging.getLogger("RapidOCR").setLevel(logging.WARNING)
    return _OCR


def _read_text(crop: UInt8Image) -> tuple[str, float]:
    """Recognise one line of text in a crop (BGR); (text, score)."""
    pad = cv2.copyMakeBorder(crop, 8, 8, 8, 8, cv2.BORDER_CONSTANT, value=(255, 255, 255))
    out = _ocr_engine()(pad, use_det=False, use_cls=False)
    txts = getattr(out, "txts", None) or ()
    scores = getattr(out, "scores", None) or ()
    if not txts:
        return "", 0.0
    return str(txts[0]).strip(), float(scores[0]) if scores else 0.0


@dataclass
class Text:
    """A line of text read on a sheet: its text, the OCR's score, its box in pixels and
    whether it runs up the sheet."""

    text: str
    score: float
    box: tuple[int, int, int, int]  # u0, v0, u1, v1
    vertical: bool

    @property
    def centre(self) -> tuple[float, float]:
        return (self.box[0] + self.box[2]) / 2, (self.box[1] + self.box[3]) / 2


def find_texts(
    img: UInt8Image, black: BoolImage, exclude: BoolImage, params: RasterParams
) -> list[Text]:
    """The lines of text of a sheet (H, W, 3), horizontal and vertical: blobs of its black
    ink ``black`` (H, W) outside ``exclude`` (H, W: the views) and off its long lines, of a
    line of text's size (:attr:`RasterParams.text_height`, ...), each read by OCR."""
    low, high = params.text_height
    m = (black & ~exclude).astype(np.uint8)
    long_h = cv2.morphologyEx(m, cv2.MORPH_OPEN, np.ones((1, 41), np.uint8))
    long_v = cv2.morphologyEx(m, cv2.MORPH_OPEN, np.ones((41, 1), np.uint8))
    rest = m & ~(np.asarray(long_h) | np.asarray(long_v))
    out: list[Text] = []
    for vertical in (False, True):
        k = np.ones((5, 15), np.uint8) if not vertical else np.ones((15, 5), np.uint8)
        blob = cv2.dilate(rest, k)
        n, _, stats = label_components(blob, connectivity=8)
        for i in range(1, n):
            u, v, w, h, _area = (int(x) for x in stats[i])
            long_side, short_side = (w, h) if not vertical else (h, w)
            if not (low <= short_side <= high and long_side >= params.text_aspect * short_side):
                continue
            if long_side > params.text_max_length:
                continue
            crop = img[v : v + h, u : u + w]
            if vertical:
                # read upwards (turned clockwise to level); else downwards
                txt, score = _read_text(np.ascontiguousarray(np.rot90(crop, k=-1)))
                if parse_number(txt) is None:
                    down = _read_text(np.ascontiguousarray(np.rot90(crop, k=1)))
                    if parse_number(down[0]) is not None:
                        txt, score = down
            else:
                txt, score = _read_text(crop)
            if txt:
                out.append(Text(txt, score, (u, v, u + w, v + h), vertical))
    return out


_NUM = re.compile(r"^[1-9]\d{1,5}$")


def parse_number(txt: str) -> int | None:
    """The whole number of 2-6 digits a text reads as (an O read for a 0), else ``None``; no
    leading zero (a length in millimetres has none: ``0002`` is ``2000`` read upside
    down)."""
    t = txt.replace(" ", "").replace("O", "0").replace("o", "0")
    return int(t) if _NUM.match(t) else None


@dataclass
class Dimension:
    """A dimension: its value (mm), its extension lines' pixel coordinates and its line's."""

    value: float  # mm
    p0: float  # pixel coordinate of the first extension line (u, or v for vertical)
    p1: float
    at: float  # the dimension line's row (or column)
    vertical: bool
    text: Text


def _centroid_1d(profile: FloatArray, centre: int, half: int = 3) -> float:
    """The weighted centre of a profile (n,) within ``half`` of index ``centre`` (a line's
    sub-pixel position); ``centre`` where it holds nothing."""
    lo, hi = max(0, centre - half), min(len(profile), centre + half + 1)
    w = profile[lo:hi]
    if w.sum() <= 0:
        return float(centre)
    return float(lo + (w * np.arange(hi - lo)).sum() / w.sum())


def _coverage(dark: FloatArray, row: int, lo: int, hi: int) -> float:
    """The fraction of a row's pixels ``lo:hi`` that are ink (darkness over 0.15)."""
    seg = dark[row, max(lo, 0) : max(min(hi, dark.shape[1]), 0)]
    return float((seg > 0.15).mean()) if seg.size else 0.0


def _line_rows(box: tuple[int, int, int, int], dark: FloatArray) -> list[tuple[int, int, int]]:
    """The rows a number's dimension line may run in, with the side its extension lines are
    sought on (+1 below the line, -1 above): the first full line under the number, the last
    above it, and a line broken round it (the number inside the line); each (distance from
    the number, row, side)."""
    h = dark.shape[0]
    u0, v0, u1, v1 = box
    out = []
    under = [
        v
        for v in range(max(v1 - 2, 0), min(h, v1 + 35))
        if _coverage(dark, v, u0 - 15, u1 + 15) >= 0.9
    ]
    if under:
        out.append((under[0] - v1, under[0], 1))
    over = [
        v
        for v in range(max(v0 - 35, 0), min(h, v0 + 3))
        if _coverage(dark, v, u0 - 15, u1 + 15) >= 0.9
    ]
    if over:
        out.append((v0 - over[-1], over[-1], -1))
    inside = [
        (min(_coverage(dark, v, u0 - 25, u0 - 3), _coverage(dark, v, u1 + 3, u1 + 25)), v)
        for v in range(max(v0, 0), min(h, v1 + 1))
    ]
    best = max(inside, default=(0.0, 0))
    if best[0] >= 0.9:
        out.append((0, best[1], 1))
    return sorted(out)


def _along(
    value: int, box: tuple[int, int, int, int], dark: FloatArray
) -> tuple[float, float, int] | None:
    """A horizontal number's dimension: its extension lines' columns and its line's row."""
    w = dark.shape[1]
    u0, _, u1, _ = box
    for _, vl, side in _line_rows(box, dark):
        for off in (8 * side, -8 * side):
            r = min(max(vl + off, 0), dark.shape[0] - 1)
            line = dark[r]
            left = next((u for u in range(min(u0, w - 1), 0, -1) if line[u] > 0.2), None)
            right = next((u for u in range(max(u1, 0), w) if line[u] > 0.2), None)
            if left is not None and right is not None:
                return _centroid_1d(line, left), _centroid_1d(line, right), vl
    return None


def read_dimension(t: Text, dark: FloatArray) -> Dimension | None:
    """The dimension line of a number, its extension lines: the line under, over or through
    the number (right of, left of or through a vertical one), the extension lines the
    nearest ink either side of the number beside the line, on its far side from the number
    first."""
    value = parse_number(t.text)
    if value is None:
        return None
    u0, v0, u1, v1 = t.box
    if not t.vertical:
        found = _along(value, (u0, v0, u1, v1), dark)
    else:
        found = _along(value, (v0, u0, v1, u1), dark.T)
    if found is None:
        return None
    p0, p1, at = found
    return Dimension(float(value), p0, p1, at, t.vertical, t)


def sheet_scale(
    name: str,
    img: UInt8Image,
    texts: list[Text],
    views_px: BoolImage,
    problem: Callable[[str], None],
    params: RasterParams,
    *,
    warn: Callable[[str], None] | None = None,
) -> float | None:
    """A sheet's scale, millimetres per pixel: the annotated lengths over the pixel lengths of
    its dimensions (those within 2 % of their median ratio,
    :attr:`RasterParams.dimension_agreement`), or the title block's stated scale where the
    dimensions confirm it (within 1 %, :attr:`RasterParams.title_agreement`); ``None`` where
    no dimension can be read.

    ``img`` is the sheet (H, W, 3), ``texts`` its text, ``views_px`` (H, W) the views' boxes
    (no dimension is drawn inside one). A number with no dimension line and a dimension that
    disagrees with the others, where others agree, are each a ``warn`` (a sentence naming the
    sheet ``name`` and the number's pixel position; ``problem`` where ``warn`` is not given);
    a title block that disagrees with the dimensions is a ``problem``.
    """
    warn = problem if warn is None else warn
    dark = (255.0 - cv2.cvtColor(img, cv2.COLOR_BGR2GRAY).astype(np.float64)) / 255.0
    dark = np.where(views_px, 0.0, dark)
    dims = []
    lost: list[Text] = []
    for t in texts:
        if parse_number(t.text) is None:
            continue
        dim = read_dimension(t, dark)
        if dim is None or dim.p1 - dim.p0 < params.dimension_min_px:
            lost.append(t)
            continue
        dims.append(dim)
    if not dims:
        return None
    for t in lost:
        uc, vc = t.centre
        warn(
            f"{name}: the number {t.text!r} at pixel ({uc:.0f}, {vc:.0f}) has no dimension "
            "line; not used for the scale"
        )
    values = np.array([d.value for d in dims])
    lengths = np.array([d.p1 - d.p0 for d in dims])
    ratio = values / lengths
    good = np.abs(ratio - np.median(ratio)) < params.dimension_agreement * np.median(ratio)
    if not good.any():
        problem(f"{name}: no two dimensions agree on the scale; check the dimensions")
        return None
    for d, g in zip(dims, good, strict=True):
        if not g:
            uc, vc = d.text.centre
            warn(
                f"{name}: the dimension {d.text.text!r} at pixel ({uc:.0f}, {vc:.0f}) reads "
                f"{d.value / (d.p1 - d.p0):.3f} mm/px, the others "
                f"{float(np.median(ratio[good])):.3f}; not used for the scale"
            )
    scale_mm = float(values[good].sum() / lengths[good].sum())
    title = next((t for t in texts if "mm/px" in t.text.replace(" ", "")), None)
    if title is not None:
        mt = re.search(r"(\d+(?:\.\d+)?)\s*mm/px", title.text)
        if mt and abs(float(mt.group(1)) - scale_mm) > params.title_agreement * scale_mm:
            problem(
                f"{name}: the title block's scale {mt.group(1)} mm/px disagrees with "
                f"the dimensions' {scale_mm:.3f} mm/px"
            )
        elif mt:
            # the stated scale, checked by the dimensions, is exact where they are good to
            # a pixel
            return float(mt.group(1))
    return scale_mm
