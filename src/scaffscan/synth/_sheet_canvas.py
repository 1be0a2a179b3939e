"""The canvas a design sheet is drawn on: OpenCV primitives in fixed point, hatches, text."""

from __future__ import annotations

import cv2
import numpy as np
import numpy.typing as npt

from scaffscan._sheet_colours import BLACK
from scaffscan.synth._sheet_style import Style
from scaffscan.typing import FloatArray

UInt8Array = npt.NDArray[np.uint8]

HATCH_PITCH = 8
"""Monochrome hatch pitch, pixels along a row."""
CROSS_HATCH_PITCH = 4
MIN_BOARD_PX = 4.0
"""Boards thinner than this on the sheet are drawn this thick (their top face kept), pixels."""
FONT = cv2.FONT_HERSHEY_SIMPLEX
DIM_FONT_SCALE = 0.9  # cap height about 20 px
CAPTION_FONT_SCALE = 1.2
_SHIFT = 4
_ONE = 1 << _SHIFT
# (horizontal axis, vertical axis) of each view, as design-frame axis indices
AXES = {"front": (0, 2), "plan": (0, 1), "side": (1, 2)}
CAPTIONS = {"front": "FRONT VIEW", "side": "SIDE VIEW", "plan": "PLAN VIEW"}


def _fx(p: FloatArray) -> npt.NDArray[np.int32]:
    """Pixel coordinates (n, 2) to OpenCV fixed point."""
    return np.asarray(np.round(np.asarray(p) * _ONE), dtype=np.int32).reshape(-1, 2)


class _Canvas:
    def __init__(self, h: int, w: int, colour: bool, line_px: int, s: float,
                 style: Style | None = None) -> None:  # fmt: skip
        self.img = np.full((h, w, 3), 255, np.uint8)
        self.s = s
        self.colour = colour
        self.line_px = line_px
        self.style = Style() if style is None else style
        self.font = self.style.font
        # the font scaled to the default font's cap height
        ref = cv2.getTextSize("0", FONT, 1.0, 2)[0][1]
        own = cv2.getTextSize("0", self.font, 1.0, 2)[0][1]
        self.font_factor = 1.0 if self.font == FONT else ref / max(own, 1)

    def c(self, bgr: tuple[int, int, int]) -> tuple[int, int, int]:
        return bgr if self.colour else BLACK

    def polygon(self, poly_px: FloatArray, bgr: tuple[int, int, int], hatch: str = "") -> None:
        if self.colour or not hatch:
            cv2.fillConvexPoly(self.img, _fx(poly_px), self.c(bgr), cv2.LINE_8, _SHIFT)
            return
        self.hatched(poly_px, BLACK, hatch)

    def hatched(self, poly_px: FloatArray, bgr: tuple[int, int, int], hatch: str) -> None:
        """A polygon hatched (``"45"``, or ``"cross"``) in ``bgr`` and outlined."""
        h, w = self.img.shape[:2]
        u0, v0 = np.floor(poly_px.min(axis=0)).astype(int) - 1
        u1, v1 = np.ceil(poly_px.max(axis=0)).astype(int) + 2
        u0, v0, u1, v1 = max(u0, 0), max(v0, 0), min(u1, w), min(v1, h)
        if u1 <= u0 or v1 <= v0:
            return
        m = np.zeros((v1 - v0, u1 - u0), np.uint8)
        cv2.fillConvexPoly(m, _fx(poly_px - [u0, v0]), 1, cv2.LINE_8, _SHIFT)
        vv, uu = np.mgrid[v0:v1, u0:u1]
        if hatch == "cross":
            pat = ((uu + vv) % CROSS_HATCH_PITCH == 0) | ((uu - vv) % CROSS_HATCH_PITCH == 0)
        else:
            pat = (uu + vv) % HATCH_PITCH == 0
        sub = self.img[v0:v1, u0:u1]
        sub[(m > 0) & pat] = bgr
        cv2.polylines(self.img, [_fx(poly_px)], True, bgr, 1, cv2.LINE_8, _SHIFT)

    def outline(self, poly_px: FloatArray, bgr: tuple[int, int, int]) -> None:
        cv2.polylines(self.img, [_fx(poly_px)], True, bgr, self.line_px, cv2.LINE_8, _SHIFT)

    def tube(self, a: FloatArray, b: FloatArray, r: float, bgr: tuple[int, int, int],
             dashed: bool = False) -> None:  # fmt: skip
        d = b - a
        n = float(np.linalg.norm(d))
        col = self.c(bgr)
        kind = self.style.tube
        if n < 0.5 * r:
            thick = -1 if kind == "filled" else self.line_px
            cv2.circle(self.img, tuple(_fx(a)[0]), round(r * _ONE), col, thick,
                       cv2.LINE_8, _SHIFT)  # fmt: skip
            return
        e = np.array([-d[1], d[0]]) / n * r
        if kind == "filled":
            cv2.fillConvexPoly(self.img, _fx(np.array([a + e, b + e, b - e, a - e])), col,
                               cv2.LINE_8, _SHIFT)  # fmt: skip
            return
        if kind == "centre":
            edges = [(a, b)]
        else:
            edges = [(a + e, b + e), (a - e, b - e), (a + e, a - e), (b + e, b - e)]
        for p, q in edges:
            if dashed and not self.colour and float(np.linalg.norm(q - p)) > 4 * r:
                m = int(np.linalg.norm(q - p) // 12)
                ts = np.linspace(0, 1, 2 * m + 2)
                for k in range(0, len(ts) - 1, 2):
                    self._line(p + ts[k] * (q - p), p + ts[k + 1] * (q - p), col)
            else:
                self._line(p, q, col)

    def _line(self, p: FloatArray, q: FloatArray, col: tuple[int, int, int], w: int = 0) -> None:
        cv2.line(self.img, tuple(_fx(p)[0]), tuple(_fx(q)[0]), col, w or self.line_px,
                 cv2.LINE_8, _SHIFT)  # fmt: skip

    def text_size(self, txt: str, scale: float, thick: int = 2) -> tuple[int, int]:
        """The (width, height) in pixels of a text's tile (as :meth:`text` draws it)."""
        (tw, th), base = cv2.getTextSize(txt, self.font, scale * self.font_factor, thick)
        return tw + 8, th + base + 8

    def text(self, txt: str, centre: tuple[float, float], scale: float, rotate: bool = False,
             thick: int = 2) -> None:  # fmt: skip
        scale = scale * self.font_factor
        (tw, th), base = cv2.getTextSize(txt, self.font, scale, thick)
        pad = 4
        tile = np.full((th + base + 2 * pad, tw + 2 * pad, 3), 255, np.uint8)
        cv2.putText(tile, txt, (pad, pad + th), self.font, scale, BLACK, thick, cv2.LINE_AA)
        if rotate:
            turn = 1 if self.style.vertical_text == "up" else -1
            tile = np.ascontiguousarray(np.rot90(tile, turn))
        hh, ww = tile.shape[:2]
        u0 = round(centre[0] - ww / 2)
        v0 = round(centre[1] - hh / 2)
        h, w = self.img.shape[:2]
        if u0 < 0 or v0 < 0 or u0 + ww > w or v0 + hh > h:
            return
        region = self.img[v0 : v0 + hh, u0 : u0 + ww]
        np.minimum(region, tile, out=region)

    def text_left(self, txt: str, left: float, v: float, scale: float, thick: int = 2) -> None:
        """A text whose tile starts at column ``left``, centred on row ``v``."""
        ww, _ = self.text_size(txt, scale, thick)
        self.text(txt, (left + ww / 2, v), scale, thick=thick)

    def arrow(self, tip: FloatArray, back: FloatArray) -> None:
        d = back - tip
        d = d / np.linalg.norm(d)
        e = np.array([-d[1], d[0]])
        end = self.style.dim_end
        if end == "tick":
            t = 6 * (d + e) / np.sqrt(2)
            self._line(tip - t, tip + t, BLACK, 2)
            return
        if end == "dot":
            cv2.circle(self.img, tuple(_fx(tip)[0]), 4 * _ONE, BLACK, -1, cv2.LINE_8, _SHIFT)
            return
        tri = np.array([tip, tip + 14 * d + 4 * e, tip + 14 * d - 4 * e])
        cv2.fillConvexPoly(self.img, _fx(tri), BLACK, cv2.LINE_8, _SHIFT)

    def _dim_line(self, p: FloatArray, q: FloatArray, label: str, vertical: bool) -> None:
        """The dimension line from ``p`` to ``q``, broken round its number where the number
        is inside it."""
        if self.style.dim_text != "inside":
            self._line(p, q, BLACK, 1)
            return
        ww, hh = self.text_size(label, DIM_FONT_SCALE)
        half = (hh if vertical else ww) / 2 + 2
        mid = (p + q) / 2
        d = (q - p) / max(float(np.linalg.norm(q - p)), 1e-9)
        if float(np.linalg.norm(q - p)) <= 2 * half + 8:
            self._line(p, q, BLACK, 1)
            return
        self._line(p, mid - half * d, BLACK, 1)
        self._line(mid + half * d, q, BLACK, 1)

    def dim_h(self, u1: float, u2: float, v: float, v_from: float, value_mm: float) -> None:
        label = f"{value_mm:.0f}"
        for u in (u1, u2):
            self._line(np.array([u, v_from]), np.array([u, v + 10]), BLACK, 1)
        self._dim_line(np.array([u1, v]), np.array([u2, v]), label, False)
        self.arrow(np.array([u1, v]), np.array([u2, v]))
        self.arrow(np.array([u2, v]), np.array([u1, v]))
        off = {"above": -20, "below": 24, "inside": 0}[self.style.dim_text]
        self.text(label, ((u1 + u2) / 2, v + off), DIM_FONT_SCALE)

    def dim_v(self, v1: float, v2: float, u: float, u_from: float, value_mm: float) -> None:
        label = f"{value_mm:.0f}"
        for v in (v1, v2):
            self._line(np.array([u_from, v]), np.array([u - 10, v]), BLACK, 1)
        self._dim_line(np.array([u, v1]), np.array([u, v2]), label, True)
        self.arrow(np.array([u, v1]), np.array([u, v2]))
        self.arrow(np.array([u, v2]), np.array([u, v1]))
        off = {"above": -22, "below": 24, "inside": 0}[self.style.dim_text]
        self.text(label, (u + off, (v1 + v2) / 2), DIM_FONT_SCALE, rotate=True)
