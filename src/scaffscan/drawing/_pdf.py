"""A scaffold design from a PDF drawing (docs/drawings.md).

A vector PDF (what CAD programs export) is read exactly from its drawing operators
(pdfplumber over pdfminer.six): its lines, rectangles, polylines, fills and text, each put on
the layer its colour names (the sheet palette: tubes blue, platforms yellow, toe-boards green,
base plates grey, stairs red; black lines are dimensions, black numbers their values, other
black text captions and notes), in paper metres, scaled to full size by the title block's
``SCALE 1:50`` (checked by the dimensions), and its views read as the DXF reader reads a 2D
sheet (:mod:`~scaffscan.drawing._dxf`). A scanned PDF (a page holding an image and no
drawing) is rendered at its image's resolution (pypdfium2) and read as a raster sheet
(:func:`~scaffscan.drawing.read_raster_design`).
"""

from __future__ import annotations

import itertools
import math
import os
import re
from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from scaffscan._sheet_colours import (
    BASE_PLATE_BGR,
    BLACK,
    PLATFORM_BGR,
    STAIR_BGR,
    TOE_BOARD_BGR,
    TUBE_BGR,
)
from scaffscan.drawing._dxf import read_2d_entities
from scaffscan.drawing._dxf_entities import Entities
from scaffscan.drawing._model import (
    DesignResult,
    Problems,
    assemble_design,
    checked_file,
    to_design_frame,
)
from scaffscan.drawing._params import DxfParams
from scaffscan.drawing._raster import read_raster_design
from scaffscan.errors import InvalidInputError, MissingDependencyError

__all__ = ["PDF_PARAMS", "read_pdf_design"]

M_PER_PT = 0.0254 / 72.0
"""Paper metres per PDF point."""
_LAYER_RGB = {
    "TUBE": TUBE_BGR[::-1],
    "PLATFORM": PLATFORM_BGR[::-1],
    "TOE_BOARD": TOE_BOARD_BGR[::-1],
    "BASE_PLATE": BASE_PLATE_BGR[::-1],
    "STAIR": STAIR_BGR[::-1],
    "DIM": BLACK,
}
"""The layer each palette colour (RGB) names."""
_COLOUR_TOL = 0.12
"""A colour within this (each channel, 0-1) of a palette colour is that colour."""
_SCALE = re.compile(r"SCALE\s*1\s*:\s*(\d+(?:[.,]\d+)?)", re.IGNORECASE)
_NUMBER = re.compile(r"[1-9]\d*(?:[.,]\d+)?")
PDF_PARAMS = DxfParams(repeat_tol=0.001)
"""The vector reader's default tolerances: the DXF reader's, but 3D segments within 1 mm at
both ends one (a PDF rounds its coordinates, 0.001 pt is 18 µm at 1:50, and a tube drawn twice,
a raker over another, is two near-copies that must not count twice)."""
_SCANNED_DPI = (72.0, 600.0)
"""The resolution range (pixels per inch) a scanned page is rendered at: its image's own."""


def _rgb(colour: Any) -> tuple[float, float, float] | None:
    """A pdfminer colour (grey, RGB or CMYK, 0-1) as RGB (0-1), ``None`` where unset."""
    if colour is None:
        return None
    if isinstance(colour, int | float):
        return float(colour), float(colour), float(colour)
    c = [float(x) for x in colour if isinstance(x, int | float)]
    if len(c) == 1:
        return c[0], c[0], c[0]
    if len(c) == 3:
        return c[0], c[1], c[2]
    if len(c) == 4:
        k = c[3]
        return tuple((1 - x) * (1 - k) for x in c[:3])  # type: ignore[return-value]
    return None


def _layer(colour: Any) -> str | None:
    """The layer a colour names (:data:`_LAYER_RGB`), ``None`` for any other colour."""
    rgb = _rgb(colour)
    if rgb is None:
        return None
    for layer, ref in _LAYER_RGB.items():
        if all(abs(a - b / 255.0) <= _COLOUR_TOL for a, b in zip(rgb, ref, strict=True)):
            return layer
    return None


def _texts(chars: Sequence[dict[str, Any]], height: float) -> list[tuple[str, Any, float]]:
    """The page's strings: consecutive characters of one direction and size, each starting
    where the last one ended; each (text, centre (x, y) in points with y up, rotation
    degrees)."""
    out: list[tuple[str, Any, float]] = []
    cur: list[dict[str, Any]] = []

    def flush() -> None:
        if not cur:
            return
        x0 = min(c["x0"] for c in cur)
        x1 = max(c["x1"] for c in cur)
        y0 = min(c["y0"] for c in cur)
        y1 = max(c["y1"] for c in cur)
        a, b = cur[0]["matrix"][:2]
        rot = math.degrees(math.atan2(b, a))
        out.append(("".join(c["text"] for c in cur), np.array([(x0 + x1) / 2, (y0 + y1) / 2]), rot))
        cur.clear()

    for c in chars:
        a, b, _, _, e, f = c["matrix"]
        if cur:
            p = cur[-1]
            pa, pb, _, _, pe, pf = p["matrix"]
            same_dir = abs(a - pa) < 1e-3 and abs(b - pb) < 1e-3
            n = math.hypot(pa, pb) or 1.0
            ux, uy = pa / n, pb / n
            gap = (e - pe) * ux + (f - pf) * uy - float(p.get("adv", 0.0)) * n
            across = -(e - pe) * uy + (f - pf) * ux
            size = float(p.get("size", 1.0))
            if not (same_dir and abs(gap) <= 0.3 * size and abs(across) <= 0.2 * size):
                flush()
        cur.append(c)
    flush()
    return out


def _vector_entities(page: Any) -> tuple[Entities, float | None, int]:
    """A page's drawing as :class:`Entities` in paper metres (z = 0), its title block's
    scale (``1:N``: N, or ``None``) and how many drawn objects had no palette colour."""
    ents = Entities(unit=0.001)  # dimension values in millimetres
    h = float(page.height)
    other = 0

    def xyz(pts: Sequence[tuple[float, float]]) -> Any:
        p = np.array([(x, h - y, 0.0) for x, y in pts], dtype=np.float64)
        return p * M_PER_PT

    for obj in page.lines:
        layer = _layer(obj.get("stroking_color"))
        if layer is None:
            other += 1
            continue
        pts = obj["pts"]
        ents.lines.setdefault(layer, []).append(xyz([pts[0], pts[-1]]))
    for obj in [*page.rects, *page.curves]:
        fill = bool(obj.get("fill"))
        layer = _layer(obj.get("non_stroking_color") if fill else obj.get("stroking_color"))
        if layer is None:
            layer = _layer(obj.get("stroking_color"))
        if layer is None:
            other += 1
            continue
        pts = list(obj["pts"])
        closed = (
            fill or obj["object_type"] == "rect" or any(op[0] == "h" for op in obj.get("path", []))
        )
        if len(pts) > 2 and np.allclose(pts[0], pts[-1]):
            pts, closed = pts[:-1], True
        p = xyz(pts)
        if closed and len(p) >= 3 and layer != "DIM":
            ents.polys.setdefault(layer, []).append(p)
        else:
            seq = [*p, p[0]] if closed else list(p)
            for a, b in itertools.pairwise(seq):
                ents.lines.setdefault(layer, []).append(np.stack([a, b]))
    scale = None
    for text, centre, rot in _texts(page.chars, h):
        m = _SCALE.search(text)
        if m:
            scale = float(m.group(1).replace(",", "."))
        ins = np.array([centre[0], centre[1], 0.0]) * M_PER_PT
        layer = "DIM" if _NUMBER.fullmatch(text.strip()) else "TEXT"
        ents.texts.append((layer, text, ins, rot))
    return ents, scale, other


def _scaled(ents: Entities, factor: float) -> Entities:
    return Entities(
        lines={k: [v * factor for v in vs] for k, vs in ents.lines.items()},
        polys={k: [v * factor for v in vs] for k, vs in ents.polys.items()},
        texts=[(la, t, ins * factor, rot) for la, t, ins, rot in ents.texts],
        unit=ents.unit,
    )


def read_pdf_design(
    path: str | os.PathLike[str],
    *,
    recover: bool = False,
    params: DxfParams | None = None,
) -> DesignResult:
    """Read a scaffold design from a PDF drawing: vector (front, side and plan views drawn with
    PDF's operators) or scanned (one image on the page).

    Parameters
    ----------
    path : path-like
        The ``.pdf`` file; its first page is read.
    recover : bool
        Keep going past what cannot be read and list it in ``problems`` (strict by default:
        the first problem is an :class:`~scaffscan.errors.InvalidInputError` naming the file).
    params : DxfParams, optional
        The vector reader's tolerances (those of the DXF reader, full-size metres);
        :data:`PDF_PARAMS` by default.

    Returns
    -------
    DesignResult
        The design (``source`` design, the design frame, metres); ``metadata["format"]``
        ``"pdf"`` or ``"pdf-scanned"``.
    """
    try:
        import pdfplumber
    except ImportError as exc:  # pragma: no cover - a dependency
        raise MissingDependencyError(
            "reading PDF needs pdfplumber; pip install pdfplumber"
        ) from exc
    params = PDF_PARAMS if params is None else params
    label, p = checked_file(path)
    try:
        pdf = pdfplumber.open(str(p))
        pages = list(pdf.pages)
    except Exception as exc:  # pdfminer raises many types on a damaged file
        raise InvalidInputError(
            f"{label}: not a readable PDF ({type(exc).__name__}); export the drawing again"
        ) from exc
    if not pages:
        raise InvalidInputError(f"{label}: the PDF has no page; export the drawing again")
    try:
        page = pages[0]
        drawn = len(page.lines) + len(page.rects) + len(page.curves)
        if drawn == 0 and page.images:
            return _read_scanned(label, p, page, recover)
        if drawn == 0:
            raise InvalidInputError(
                f"{label}: the first page has no drawing (no lines, no image); give the "
                "scaffold's design drawing"
            )
        ents, scale, other = _vector_entities(page)
    finally:
        pdf.close()
    problems = Problems(label, recover)
    meta: dict[str, object] = {"source_file": label, "format": "pdf", "pdf_pages": len(pages)}
    if other:
        meta["pdf_unread_objects"] = other
    if scale is None:
        meta["pdf_scale"] = "from the dimensions (no SCALE 1:N in the title block)"
        factor = 1.0
    else:
        meta["pdf_scale"] = f"1:{scale:g}"
        factor = scale
    comps = read_2d_entities(_scaled(ents, factor), problems, meta, params)
    if not comps:
        raise InvalidInputError(
            f"{label}: no scaffold components found (no tubes drawn in the palette's blue, no "
            "boards, no stairs); docs/drawings.md gives the colours a PDF is read by"
        )
    model = assemble_design(to_design_frame(comps), metadata=meta)
    return DesignResult(model=model, problems=tuple(problems.items))


def _read_scanned(label: str, path: Any, page: Any, recover: bool) -> DesignResult:
    """A scanned page rendered at its image's resolution and read as a raster sheet."""
    try:
        import pypdfium2  # type: ignore[import-untyped]
    except ImportError as exc:  # pragma: no cover - a dependency of pdfplumber
        raise MissingDependencyError("reading a scanned PDF needs pypdfium2") from exc
    im = max(page.images, key=lambda i: float(i["width"]) * float(i["height"]))
    src_w = float(im.get("srcsize", (0, 0))[0] or 0)
    dpi = src_w / max(float(im["width"]), 1e-9) * 72.0 if src_w else 300.0
    dpi = float(np.clip(dpi, *_SCANNED_DPI))
    doc = pypdfium2.PdfDocument(str(path))
    try:
        bitmap = doc[0].render(scale=dpi / 72.0)
        px = np.asarray(bitmap.to_numpy())
        mode = str(getattr(bitmap, "mode", "BGR"))
    finally:
        doc.close()
    if px.ndim == 2:
        px = np.repeat(px[..., None], 3, axis=2)
    # pdfium renders BGR(A) unless asked for RGB
    px = px[..., :3] if mode.startswith("BGR") else px[..., 2::-1]
    bgr = np.ascontiguousarray(px, dtype=np.uint8)
    try:
        res = read_raster_design(bgr, recover=recover)
    except InvalidInputError as exc:
        raise InvalidInputError(str(exc).replace("image 1", label)) from exc
    model = res.model
    meta = {**dict(model.metadata), "format": "pdf-scanned", "source_file": label,
            "files": [label], "pdf_render_dpi": round(dpi, 1)}  # fmt: skip
    return DesignResult(
        replace(model, metadata=meta),
        tuple(s.replace("image 1", label) for s in res.problems),
        tuple(s.replace("image 1", label) for s in res.warnings),
    )
