"""Design sheets: a scaffold drawn as front, side and plan views (docs/drawings.md).

The sheet convention is the one :func:`scaffscan.drawing.read_raster_design` reads: the model in
the design frame (origin at the minimum corner of the components' geometry), third-angle
projection (plan above the front view, side view right of it), tubes as outlines of their real
width, boards and stairs filled (hatched in monochrome), dimension lines in millimetres and a
title block with the scale.
"""

from __future__ import annotations

import itertools
import os
import tempfile
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

import cv2
import numpy as np
import numpy.typing as npt

from scaffscan._sheet_colours import (
    BASE_PLATE_BGR,
    BLACK,
    PLATFORM_BGR,
    STAIR_BGR,
    TOE_BOARD_BGR,
    TUBE_BGR,
    WHITE,
)
from scaffscan.errors import InvalidInputError
from scaffscan.geometry import RigidTransform
from scaffscan.model import (
    TUBE_KINDS,
    Board,
    Component,
    ComponentKind,
    ScaffoldModel,
    Stair,
    Tube,
)
from scaffscan.synth._scaffold import (
    STRINGER_SECTION,
    TREAD_THICKNESS,
    stair_stringers,
    stair_treads,
)
from scaffscan.synth._sheet_canvas import (
    _SHIFT,
    AXES,
    CAPTION_FONT_SCALE,
    CAPTIONS,
    MIN_BOARD_PX,
    UInt8Array,
    _Canvas,
    _fx,
)
from scaffscan.synth._sheet_style import FONTS, Style
from scaffscan.typing import FloatArray, RngLike

__all__ = ["FONTS", "VIEWS", "Sheet", "Style", "ViewMap", "render_sheet", "write_sheet"]

VIEWS = ("front", "side", "plan")
"""The views of a sheet."""


@dataclass(frozen=True)
class ViewMap:
    """Pixel to design frame for one view: ``a = (u - u0) * s``, ``b = (v0 - v) * s``.

    ``axes`` names the design axes (a, b) of the view (``("x", "z")`` for the front view), ``u0``
    and ``v0`` the pixel (column, row; pixel centres at integers) of the design frame's origin,
    ``mm_per_px`` the scale and ``box`` the drawn geometry's pixel box (u_min, v_min, u_max,
    v_max) in the image ``image`` of :class:`Sheet` (or ``images[view]``).
    """

    axes: tuple[str, str]
    u0: float
    v0: float
    mm_per_px: float
    box: tuple[int, int, int, int]

    def to_design(self, uv: npt.ArrayLike) -> FloatArray:
        """Pixel coordinates (n, 2) (u, v) to view coordinates (n, 2) (a, b), metres."""
        p = np.asarray(uv, dtype=np.float64).reshape(-1, 2)
        s = self.mm_per_px / 1000.0
        return np.stack([(p[:, 0] - self.u0) * s, (self.v0 - p[:, 1]) * s], axis=1)

    def to_pixel(self, ab: npt.ArrayLike) -> FloatArray:
        """View coordinates (n, 2), metres, to pixel coordinates (n, 2) (u, v)."""
        p = np.asarray(ab, dtype=np.float64).reshape(-1, 2)
        s = self.mm_per_px / 1000.0
        return np.stack([self.u0 + p[:, 0] / s, self.v0 - p[:, 1] / s], axis=1)


@dataclass(frozen=True, eq=False)
class Sheet:
    """A rendered design: one sheet ``image`` (H, W, 3) uint8 BGR, or with ``separate`` one image
    per view in ``images`` (``image`` is then ``None``).

    ``views`` maps each view name to its :class:`ViewMap` (for tests: the truth of where the
    design frame lies on the image, before any skew); ``origin`` (3,) is the design frame's
    origin in the model's frame, metres; ``model`` the drawn model in the design frame.
    """

    image: UInt8Array | None
    images: Mapping[str, UInt8Array]
    views: Mapping[str, ViewMap]
    mm_per_px: float
    origin: FloatArray
    model: ScaffoldModel
    colour: bool = True
    options: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "images", MappingProxyType(dict(self.images)))
        object.__setattr__(self, "views", MappingProxyType(dict(self.views)))
        object.__setattr__(self, "options", MappingProxyType(dict(self.options)))


def _min_corner(model: ScaffoldModel) -> FloatArray:
    """The rule of ``scaffscan.drawing.design_origin`` (computed here: synth and drawing are
    siblings)."""
    pts = [c.shape.axis if isinstance(c.shape, Tube) else c.shape.corners for c in model.components]
    if not pts:
        return np.zeros(3)
    return np.asarray(np.concatenate(pts).min(axis=0))


# --- primitives in view coordinates -------------------------------------------------------------


@dataclass
class _Prim:
    kind: str  # "tube", "fill", "tread"
    role: ComponentKind
    pts: FloatArray  # tube: (2, 2) centreline; fill: (k, 2) convex polygon, view metres
    radius: float = 0.0  # tube half-width, metres
    face: bool = False  # a board seen on its face (hatched in monochrome), not on its edge


def _board_box(c: Component, centre: FloatArray, s: float) -> FloatArray:
    b = c.shape
    assert isinstance(b, Board)
    n = b.normal
    if c.kind is ComponentKind.TOE_BOARD:
        d = n.copy()
        if float(np.dot(centre[:2] - b.centre[:2], d[:2])) < 0:
            d = -d
    else:
        d = -n
    t = max(b.thickness, MIN_BOARD_PX * s)
    return np.asarray(np.concatenate([b.corners, b.corners + t * d]))


def _primitives(model: ScaffoldModel, s: float) -> dict[str, list[_Prim]]:
    out: dict[str, list[_Prim]] = {v: [] for v in VIEWS}
    allpts = [
        c.shape.axis if isinstance(c.shape, Tube) else c.shape.corners for c in model.components
    ]
    centre = np.concatenate(allpts).mean(axis=0) if allpts else np.zeros(3)
    for c in model.components:
        shape = c.shape
        for view, (ia, ib) in AXES.items():
            if isinstance(shape, Tube) and c.kind in TUBE_KINDS:
                pts = shape.axis[:, [ia, ib]]
                out[view].append(_Prim("tube", c.kind, pts, shape.diameter / 2))
            elif isinstance(shape, Board):
                box = _board_box(c, centre, s)[:, [ia, ib]]
                lo, hi = box.min(axis=0), box.max(axis=0)
                poly = np.array([[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]])
                face = bool(min(hi - lo) > 3 * MIN_BOARD_PX * s)
                out[view].append(_Prim("fill", c.kind, poly, face=face))
            elif isinstance(shape, Stair):
                for line in stair_stringers(shape):
                    pts = line[:, [ia, ib]]
                    out[view].append(_Prim("tube", c.kind, pts, STRINGER_SECTION[0] / 2))
                size = c.attrs.get("tread_size")
                across = shape.corners[1] - shape.corners[0]
                width = float(np.linalg.norm(across))
                if size is None:
                    size = [width - 2 * STRINGER_SECTION[0], 0.9 * shape.going, TREAD_THICKNESS]
                w, dep, th = (float(v) for v in size)
                fwd = shape.direction
                acr = across / max(width, 1e-9)
                for t in stair_treads(shape):
                    corners = [
                        t + sa * w / 2 * acr + sf * dep / 2 * fwd + sz * np.array([0, 0, th])
                        for sa in (-1, 1)
                        for sf in (-1, 1)
                        for sz in (0, -1)
                    ]
                    box = np.asarray(corners)[:, [ia, ib]]
                    lo, hi = box.min(axis=0), box.max(axis=0)
                    poly = np.array(
                        [[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]]
                    )
                    out[view].append(_Prim("tread", c.kind, poly, face=view != "plan"))
    return out


def _bounds(prims: list[_Prim]) -> tuple[float, float, float, float]:
    lo = np.array([np.inf, np.inf])
    hi = -lo
    for p in prims:
        lo = np.minimum(lo, p.pts.min(axis=0) - p.radius)
        hi = np.maximum(hi, p.pts.max(axis=0) + p.radius)
    if not np.isfinite(lo).all():
        return 0.0, 0.0, 0.0, 0.0
    return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])


# --- drawing ------------------------------------------------------------------------------------


def _groups(values: list[float], tol: float) -> list[float]:
    if not values:
        return []
    v = np.sort(np.asarray(values))
    cuts = np.flatnonzero(np.diff(v) > tol) + 1
    return [float(g.mean()) for g in np.split(v, cuts)]


def _draw_view(cv: _Canvas, prims: list[_Prim], to_px: Any, view: str) -> None:
    fills = {
        ComponentKind.BASE_PLATE: (BASE_PLATE_BGR, ""),
        ComponentKind.TOE_BOARD: (TOE_BOARD_BGR, "cross"),
        ComponentKind.PLATFORM: (PLATFORM_BGR, "45"),
    }
    # platforms under the toe-boards standing on them; base plates on top where they overlap
    for role in (ComponentKind.PLATFORM, ComponentKind.TOE_BOARD, ComponentKind.BASE_PLATE):
        bgr, hatch = fills[role]
        for p in prims:
            if p.kind == "fill" and p.role is role:
                poly = to_px(p.pts)
                if role is ComponentKind.BASE_PLATE and view == "plan" and not cv.colour:
                    cv.outline(poly, BLACK)
                    continue
                board = cv.style.board
                if board == "outline":
                    cv2.polylines(cv.img, [_fx(poly)], True, cv.c(bgr), 1, cv2.LINE_8, _SHIFT)
                elif board == "hatch" and p.face:
                    cv.hatched(poly, cv.c(bgr), hatch or "45")
                else:
                    cv.polygon(poly, bgr, hatch if p.face else "")
                inset_line = cv.colour and board == "fill"
                if role is ComponentKind.PLATFORM and view == "plan" and inset_line:
                    lo, hi = poly.min(axis=0), poly.max(axis=0)
                    inset = np.array(
                        [[lo[0] + 0.5, lo[1] + 0.5], [hi[0] - 0.5, lo[1] + 0.5],
                         [hi[0] - 0.5, hi[1] - 0.5], [lo[0] + 0.5, hi[1] - 0.5]]
                    )  # fmt: skip
                    cv2.polylines(cv.img, [_fx(inset)], True, BLACK, 1, cv2.LINE_8, _SHIFT)
    for p in prims:
        if p.kind == "tread":
            poly = to_px(p.pts)
            if view == "plan":
                cv.outline(poly, cv.c(STAIR_BGR))
            else:
                cv.polygon(poly, STAIR_BGR)
    for stair in (True, False):  # stringers under the tubes
        for p in prims:
            if p.kind == "tube" and (p.role is ComponentKind.STAIR) is stair:
                a, b = to_px(p.pts)
                cv.tube(a, b, p.radius / cv.s, STAIR_BGR if stair else TUBE_BGR, dashed=stair)


def render_sheet(
    model: ScaffoldModel,
    *,
    mm_per_px: float = 4.0,
    colour: bool = True,
    line_px: int = 1,
    separate: bool = False,
    jpeg_quality: int | None = None,
    blur_px: float = 0.0,
    skew_deg: float = 0.0,
    noise: float = 0.0,
    rng: RngLike = None,
    style: Style | None = None,
) -> Sheet:
    """Draw a scaffold as a design sheet (docs/drawings.md).

    Parameters
    ----------
    model : ScaffoldModel
        Any model (a simulator's truth, say), in any frame: it is drawn in the design frame
        (moved by minus the minimum corner of its components' geometry).
    mm_per_px : float
        Scale, millimetres per pixel (0.5 to 50).
    colour : bool
        Colour (tubes blue, platforms yellow, toe-boards green, stairs red, base plates grey) or
        monochrome (black; platforms hatched at 45°, toe-boards cross-hatched, stringers dashed).
    line_px : int
        Line weight of the tube outlines, pixels (1 to 3).
    separate : bool
        One image per view (each with its caption) instead of one sheet.
    jpeg_quality : int, optional
        Pass the images through JPEG at this quality (10 to 100).
    blur_px : float
        Gaussian blur sigma, pixels.
    skew_deg : float
        Rotation about the image centre, degrees counter-clockwise (as from a scanned print).
    noise : float
        Fraction of pixels set to black or white at random (salt and pepper), 0 to 0.2.
    rng : seed or Generator
        For the noise.
    style : Style, optional
        Every choice of how the sheet is drawn (captions, layout, title block, tube and board
        drawing, dimensions, font, degradations); given, it replaces the options above, which
        must then be left at their defaults. Without it the sheet is the project's own style
        (``Style()`` with the options above).

    Returns
    -------
    Sheet

    Examples
    --------
    >>> from scaffscan.synth import generate_scaffold
    >>> sheet = render_sheet(generate_scaffold(n_bays=1, n_lifts=1, stair=False))
    >>> sheet.image.shape[2], sorted(sheet.views)
    (3, ['front', 'plan', 'side'])
    """
    if not isinstance(model, ScaffoldModel):
        raise InvalidInputError(f"model must be a ScaffoldModel; got {type(model).__name__}")
    if not model.components:
        raise InvalidInputError("model has no components to draw")
    given: dict[str, Any] = {
        "mm_per_px": mm_per_px, "colour": colour, "line_px": line_px, "separate": separate,
        "jpeg_quality": jpeg_quality, "blur_px": blur_px, "skew_deg": skew_deg, "noise": noise,
    }  # fmt: skip
    if style is None:
        style = Style(**given)  # validates the options
    elif not isinstance(style, Style):
        raise InvalidInputError(f"style must be a Style; got {type(style).__name__}")
    else:
        base = Style()
        odd = [k for k, v in given.items() if v != getattr(base, k)]
        if odd:
            raise InvalidInputError(
                f"give the options {', '.join(odd)} in the style, not beside it"
            )
    gen = np.random.default_rng(rng)
    mm_per_px = float(style.mm_per_px)
    s = mm_per_px / 1000.0
    origin = _min_corner(model)
    design = model.transformed(RigidTransform(translation=-origin))
    prims = _primitives(design, s)
    bounds = {v: _bounds(prims[v]) for v in VIEWS}
    dims = _dimensions(design)
    jq = None if style.jpeg_quality is None else int(style.jpeg_quality)
    options: dict[str, Any] = {
        "mm_per_px": mm_per_px, "colour": style.colour, "line_px": int(style.line_px),
        "separate": style.separate, "jpeg_quality": jq, "blur_px": float(style.blur_px),
        "skew_deg": float(style.skew_deg), "noise": float(style.noise),
    }  # fmt: skip
    if style != Style(**given):
        options["style"] = style.changed()
    degrade = (jq, float(style.blur_px), float(style.skew_deg), float(style.noise), gen)
    if style.separate:
        images: dict[str, UInt8Array] = {}
        views: dict[str, ViewMap] = {}
        for v in VIEWS:
            img, vm = _layout(prims, bounds, dims, s, style, only=v)
            images[v] = _degrade(img, *degrade)
            views[v] = vm[v]
        return Sheet(None, images, views, mm_per_px, origin, design, style.colour, options)
    img, vms = _layout(prims, bounds, dims, s, style, only=None)
    img = _degrade(img, *degrade)
    return Sheet(img, {}, vms, mm_per_px, origin, design, style.colour, options)


@dataclass
class _Dims:
    columns: list[float]  # upright x, metres
    lines: list[float]  # upright y
    levels: list[float]  # ground (0) and deck tops


def _dimensions(design: ScaffoldModel) -> _Dims:
    ups = [c.shape for c in design.of_kind(ComponentKind.UPRIGHT) if isinstance(c.shape, Tube)]
    xs = _groups([float(t.centre[0]) for t in ups], 0.05)
    ys = _groups([float(t.centre[1]) for t in ups], 0.05)
    decks = [
        float(c.shape.corners[:, 2].max())
        for c in design.of_kind(ComponentKind.PLATFORM)
        if isinstance(c.shape, Board)
    ]
    levels = [0.0, *[z for z in _groups(decks, 0.05) if z > 0.3]]
    return _Dims(xs, ys, levels)


def _layout(
    prims: dict[str, list[_Prim]],
    bounds: dict[str, tuple[float, float, float, float]],
    dims: _Dims,
    s: float,
    style: Style,
    only: str | None,
) -> tuple[UInt8Array, dict[str, ViewMap]]:
    m = 80  # margin
    fx0, _, fx1, _ = bounds["front"]
    _, fz0, _, fz1 = bounds["front"]
    px0, py0, px1, py1 = bounds["plan"]
    sy0, sz0, sy1, sz1 = bounds["side"]
    w_front = (max(fx1, px1) - min(fx0, px0)) / s
    h_front = (max(fz1, sz1) - min(fz0, sz0)) / s
    w_side = (sy1 - sy0) / s
    h_plan = (py1 - py0) / s
    below = 330  # dimensions and caption below the front and side views
    left = 260  # lift dimensions left of the front view
    gap_plan = 140  # caption of the plan view between it and the front view
    gap_side = 140
    right = 260  # right of the side view
    title_h, title_w = 170, 660
    # room for what a style adds: captions above (a row) or beside (a column), grid bubbles
    # above the views and left of the plan, a taller title block, a border
    top = 0
    if style.caption == "above":
        top += 70
    if style.grid:
        top += 100
    gap_plan += top
    if style.caption == "beside":
        gap_side += 300
        right += 300
    if style.grid:
        left += 100
    if style.north_arrow:
        gap_side = max(gap_side, 240)
    if style.title == "office":
        title_h, title_w = 230, 700
    if style.border or style.title == "office":
        m += 40
    if only is None and style.projection == "third":
        u_front = m + left - min(fx0, px0) / s
        v_plan = m + top + py1 / s
        v_front = m + top + h_plan + gap_plan + max(fz1, sz1) / s
        u_side = m + left + w_front + gap_side - sy0 / s
        width = int(m + left + w_front + gap_side + w_side + max(m, right))
        width = max(width, int(m + left + w_front + title_w + m))
        height = int(m + top + h_plan + gap_plan + h_front + below + title_h + m)
        origins = {
            "front": (u_front, v_front),
            "plan": (u_front, v_plan),
            "side": (u_side, v_front),
        }
    elif only is None:  # first angle: plan below the front view, side view left of it
        u_side = m - sy0 / s
        u_front = m + w_side + gap_side + left - min(fx0, px0) / s
        v_front = m + top + max(fz1, sz1) / s
        v_plan = v_front - min(fz0, sz0) / s + below + top + py1 / s
        width = int(m + w_side + gap_side + left + w_front + max(m, right))
        width = max(width, int(m + w_side + gap_side + left + title_w + m))
        height = int(v_plan - py0 / s + 160 + title_h + m)
        origins = {
            "front": (u_front, v_front),
            "plan": (u_front, v_plan),
            "side": (u_side, v_front),
        }
    else:
        a0, b0, a1, b1 = bounds[only]
        extra_left = left if only == "front" else (100 if style.grid and only == "plan" else 0)
        extra_right = right - 260 if style.caption == "beside" else 0
        if style.north_arrow and only == "plan":
            extra_right += 160
        u_o = m + extra_left - a0 / s
        v_o = m + top + b1 / s
        width = int(m + extra_left + (a1 - a0) / s + m + extra_right)
        width = max(width, 500)
        height = int(m + top + (b1 - b0) / s + (below if only != "plan" else 160) + m)
        origins = {only: (u_o, v_o)}
    cv = _Canvas(height, width, style.colour, int(style.line_px), s, style)
    maps: dict[str, ViewMap] = {}
    for view, (u0, v0) in origins.items():

        def to_px(ab: FloatArray, u0: float = u0, v0: float = v0) -> FloatArray:
            p = np.asarray(ab, dtype=np.float64).reshape(-1, 2)
            return np.stack([u0 + p[:, 0] / s, v0 - p[:, 1] / s], axis=1)

        _draw_view(cv, prims[view], to_px, view)
        a0, b0, a1, b1 = bounds[view]
        box = (
            int(np.floor(u0 + a0 / s)),
            int(np.floor(v0 - b1 / s)),
            int(np.ceil(u0 + a1 / s)),
            int(np.ceil(v0 - b0 / s)),
        )
        maps[view] = ViewMap(
            (("x", "y", "z")[AXES[view][0]], ("x", "y", "z")[AXES[view][1]]),
            float(u0), float(v0), s * 1000.0, box,
        )  # fmt: skip
        _annotate(cv, view, box, to_px, dims, only is None)
        _decorate(cv, view, box, to_px, dims)
    if only is None:
        _title(cv, width - m - title_w, height - m - title_h, title_w, title_h, s)
        if style.notes:
            _notes(cv, width - m - title_w, m)
    if style.border or (style.title == "office" and only is None):
        cv2.rectangle(cv.img, (40, 40), (width - 41, height - 41), BLACK, 3)
    return cv.img, maps


def _annotate(
    cv: _Canvas,
    view: str,
    box: tuple[int, int, int, int],
    to_px: Any,
    dims: _Dims,
    sheet: bool,
) -> None:
    u_lo, v_lo, u_hi, v_hi = box
    caption = cv.style.caption
    if caption == "below":
        cap_v = v_hi + (250 if view != "plan" else 70)
        cv.text(CAPTIONS[view], ((u_lo + u_hi) / 2, cap_v), CAPTION_FONT_SCALE)
    elif caption == "above":
        lift = 100 if cv.style.grid else 0
        cv.text_left(CAPTIONS[view], u_lo - 4, v_lo - 45 - lift, CAPTION_FONT_SCALE)
    elif caption == "beside":
        cv.text_left(CAPTIONS[view], u_hi + 40, v_lo + 20, CAPTION_FONT_SCALE)
    if view == "front":
        cols = [float(to_px(np.array([[x, 0.0]]))[0, 0]) for x in dims.columns]
        for a, b in itertools.pairwise(cols):
            cv.dim_h(a, b, v_hi + 90, v_hi + 40, (b - a) * cv.s * 1000)
        if len(cols) > 2:
            cv.dim_h(cols[0], cols[-1], v_hi + 170, v_hi + 40,
                     (cols[-1] - cols[0]) * cv.s * 1000)  # fmt: skip
        levels = [float(to_px(np.array([[0.0, z]]))[0, 1]) for z in dims.levels]
        for a, b in itertools.pairwise(levels):
            cv.dim_v(a, b, u_lo - 90, u_lo - 40, (a - b) * cv.s * 1000)
    elif view == "side" and len(dims.lines) >= 2:
        ys = [float(to_px(np.array([[y, 0.0]]))[0, 0]) for y in dims.lines]
        for a, b in itertools.pairwise(ys):
            cv.dim_h(a, b, v_hi + 90, v_hi + 40, (b - a) * cv.s * 1000)


def _bubble(cv: _Canvas, centre: tuple[float, float], label: str) -> None:
    """A grid bubble: a circle with the grid line's label."""
    c = (round(centre[0]), round(centre[1]))
    cv2.circle(cv.img, c, 17, BLACK, 2, cv2.LINE_AA)
    (tw, th), _ = cv2.getTextSize(label, cv.font, 0.7 * cv.font_factor, 2)
    cv2.putText(cv.img, label, (c[0] - tw // 2, c[1] + th // 2), cv.font,
                0.7 * cv.font_factor, BLACK, 2, cv2.LINE_AA)  # fmt: skip


def _decorate(cv: _Canvas, view: str, box: tuple[int, int, int, int], to_px: Any,
              dims: _Dims) -> None:  # fmt: skip
    """What an office adds round a view: grid lines with bubbles (columns ``1 2 3`` over the
    front view, lines ``A B`` left of the plan and over the side view), a north arrow beside
    the plan."""
    u_lo, v_lo, u_hi, _ = box
    if cv.style.grid:
        if view in ("front", "side"):
            values = dims.columns if view == "front" else dims.lines
            labels = (
                [str(k + 1) for k in range(len(values))]
                if view == "front"
                else [chr(ord("A") + k) for k in range(len(values))]
            )
            for x, lab in zip(values, labels, strict=True):
                u = float(to_px(np.array([[x, 0.0]]))[0, 0])
                _dashed(cv, np.array([u, v_lo - 12.0]), np.array([u, v_lo - 60.0]))
                _bubble(cv, (u, v_lo - 78), lab)
        else:
            for k, y in enumerate(dims.lines):
                v = float(to_px(np.array([[0.0, y]]))[0, 1])
                _dashed(cv, np.array([u_lo - 12.0, v]), np.array([u_lo - 60.0, v]))
                _bubble(cv, (u_lo - 78, v), chr(ord("A") + k))
    if cv.style.north_arrow and view == "plan":
        u, v = u_hi + 90, v_lo + 60
        tri = np.array([[u, v - 40], [u - 14, v + 10], [u, v], [u + 14, v + 10]], float)
        cv2.fillPoly(cv.img, [_fx(tri)], BLACK, cv2.LINE_8, _SHIFT)
        cv.text("N", (u, v - 62), 0.8)


def _dashed(cv: _Canvas, p: FloatArray, q: FloatArray) -> None:
    """A thin dash-dot line (a grid line)."""
    n = float(np.linalg.norm(q - p))
    d = (q - p) / max(n, 1e-9)
    t = 0.0
    while t < n:
        cv._line(p + t * d, p + min(t + 10, n) * d, BLACK, 1)
        t += 16


def _notes(cv: _Canvas, u: int, v: int) -> None:
    """A block of general notes at the sheet's top right."""
    lines = (
        "GENERAL NOTES",
        "1. ALL DIMENSIONS IN mm",
        "2. TUBES 48.3 OD STEEL",
        "3. DO NOT SCALE FROM DRAWING",
        "4. TIES EVERY 4 m",
    )
    for k, txt in enumerate(lines):
        cv.text_left(txt, u, v + 20 + 34 * k, 0.6)


def _title(cv: _Canvas, u: int, v: int, w: int, h: int, s: float) -> None:
    cv2.rectangle(cv.img, (u, v), (u + w, v + h), BLACK, 2)
    mm = s * 1000
    if cv.style.title == "office":
        rows = (
            "SCAFFOLD ELEVATIONS AND PLAN",
            "SCALE 1:50",
            f"DRG No. {cv.style.drawing_number} REV B",
            "DIMENSIONS IN mm",
        )
        for k, txt in enumerate(rows):
            cv.text(txt, (u + w / 2, v + 32 + k * 52), 0.9)
        for k in range(1, len(rows)):
            cv2.line(cv.img, (u, v + 6 + k * 52), (u + w, v + 6 + k * 52), BLACK, 1)
        return
    scale = f"SCALE {mm:g} mm/px"
    for k, txt in enumerate(("SCAFFOLD DESIGN", scale, "DIMENSIONS IN mm")):
        cv.text(txt, (u + w / 2, v + 32 + k * 52), 1.0)


def _degrade(
    img: UInt8Array,
    jpeg_quality: int | None,
    blur_px: float,
    skew_deg: float,
    noise: float,
    rng: np.random.Generator,
) -> UInt8Array:
    out: Any = img
    if skew_deg:
        h, w = out.shape[:2]
        rot = cv2.getRotationMatrix2D((w / 2, h / 2), skew_deg, 1.0)
        out = cv2.warpAffine(out, rot, (w, h), flags=cv2.INTER_LINEAR, borderValue=WHITE)
    if blur_px > 0:
        out = cv2.GaussianBlur(out, (0, 0), blur_px)
    if noise > 0:
        out = out.copy()
        hit = rng.random(out.shape[:2]) < noise
        val = np.where(rng.random(int(hit.sum())) < 0.5, 0, 255).astype(np.uint8)
        out[hit] = val[:, None]
    if jpeg_quality is not None:
        ok, buf = cv2.imencode(".jpg", out, [cv2.IMWRITE_JPEG_QUALITY, jpeg_quality])
        if not ok:  # pragma: no cover - OpenCV always encodes a uint8 image
            raise InvalidInputError("JPEG encoding failed")
        out = cv2.imdecode(buf, cv2.IMREAD_COLOR)
    return np.ascontiguousarray(out, dtype=np.uint8)


def write_sheet(sheet: Sheet, path: str | os.PathLike[str]) -> tuple[Path, ...]:
    """Write a sheet as PNG or JPEG (by the suffix), atomically (a temporary file, then rename).

    A sheet of separate views writes one file per view, ``<stem>_<view><suffix>``.

    Returns
    -------
    tuple of Path
        The files written (front, side, plan for separate views).
    """
    if not isinstance(sheet, Sheet):
        raise InvalidInputError(f"sheet must be a Sheet; got {type(sheet).__name__}")
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix not in (".png", ".jpg", ".jpeg"):
        raise InvalidInputError(f"{p}: a sheet is written as .png, .jpg or .jpeg; got {suffix!r}")
    if sheet.image is not None:
        items = [(p, sheet.image)]
    else:
        items = [(p.with_name(f"{p.stem}_{v}{p.suffix}"), sheet.images[v]) for v in VIEWS]
    params = [cv2.IMWRITE_JPEG_QUALITY, 95] if suffix != ".png" else []
    written = []
    for target, img in items:
        ok, buf = cv2.imencode(suffix, img, params)
        if not ok:  # pragma: no cover
            raise InvalidInputError(f"{target}: encoding failed")
        fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
        try:
            with os.fdopen(fd, "wb") as fh:
                fh.write(buf.tobytes())
            os.replace(tmp, target)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
        written.append(target)
    return tuple(written)
