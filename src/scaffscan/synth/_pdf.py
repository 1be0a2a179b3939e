"""Design drawings as PDF (docs/drawings.md): the DXF sheet's three views drawn with PDF's own
operators, as CAD programs export them (vector), or a raster sheet placed on a page as a
scanner saves it (scanned).

The vector PDF is the 2D DXF of :func:`~scaffscan.synth.write_design_dxf` (exploded
dimensions, tubes as their two edge lines) at a drawing scale (``1:50`` by default) on one
page: each entity with PDF's line, rectangle and text operators, coloured by its layer (tubes
blue, platforms yellow, toe-boards green, base plates grey, stairs red, dimensions and text
black), boards filled, a title block stating the scale. A minimal PDF 1.4 writer, no
dependency: one page, the standard Helvetica font, an uncompressed content stream.
"""

from __future__ import annotations

import os
import tempfile
import zlib
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from scaffscan._sheet_colours import (
    BASE_PLATE_BGR,
    BLACK,
    PLATFORM_BGR,
    STAIR_BGR,
    TOE_BOARD_BGR,
    TUBE_BGR,
)
from scaffscan.errors import InvalidInputError
from scaffscan.model import ScaffoldModel
from scaffscan.synth._cad import _atomic, _out_path, write_design_dxf

__all__ = ["write_design_pdf", "write_scanned_pdf"]

PT_PER_MM = 72.0 / 25.4
"""PDF points per millimetre of paper."""
LAYER_BGR = {
    "TUBE": TUBE_BGR,
    "PLATFORM": PLATFORM_BGR,
    "TOE_BOARD": TOE_BOARD_BGR,
    "BASE_PLATE": BASE_PLATE_BGR,
    "STAIR": STAIR_BGR,
    "DIM": BLACK,
    "TEXT": BLACK,
}
"""The colour (BGR) each DXF layer is drawn in: the sheet palette."""
_FILLED = ("PLATFORM", "TOE_BOARD", "BASE_PLATE")
_MARGIN_MM = 15.0
_HELVETICA_EM = {**dict.fromkeys("0123456789", 0.556), " ": 0.278, ":": 0.278, ".": 0.278}
"""Helvetica advance widths (em) of digits and a few signs; capitals are about 0.667 em."""


def _rgb(bgr: tuple[int, int, int]) -> str:
    b, g, r = bgr
    return f"{r / 255:.4f} {g / 255:.4f} {b / 255:.4f}"


def _text_width(text: str, size: float) -> float:
    return sum(_HELVETICA_EM.get(ch, 0.667) for ch in text) * size


def _escape(text: str) -> str:
    return text.replace("\\", "\\\\").replace("(", "\\(").replace(")", "\\)")


def _pdf_bytes(content: bytes, width: float, height: float, image: bytes | None = None,
               image_size: tuple[int, int] = (0, 0),
               image_filter: str = "/DCTDecode") -> bytes:  # fmt: skip
    """A one-page PDF: the content stream (compressed), Helvetica, optionally one JPEG image
    named ``/Im1``."""
    stream = zlib.compress(content)
    objs = [
        b"<< /Type /Catalog /Pages 2 0 R >>",
        b"<< /Type /Pages /Kids [3 0 R] /Count 1 >>",
        (
            f"<< /Type /Page /Parent 2 0 R /MediaBox [0 0 {width:.3f} {height:.3f}] "
            "/Resources << /Font << /F1 4 0 R >>"
            + (" /XObject << /Im1 6 0 R >>" if image is not None else "")
            + " >> /Contents 5 0 R >>"
        ).encode(),
        b"<< /Type /Font /Subtype /Type1 /BaseFont /Helvetica >>",
        f"<< /Length {len(stream)} /Filter /FlateDecode >>\nstream\n".encode()
        + stream
        + b"\nendstream",
    ]
    if image is not None:
        w, h = image_size
        objs.append(
            f"<< /Type /XObject /Subtype /Image /Width {w} /Height {h} /ColorSpace /DeviceRGB "
            f"/BitsPerComponent 8 /Filter {image_filter} /Length {len(image)} >>\nstream\n".encode()
            + image
            + b"\nendstream"
        )
    out = bytearray(b"%PDF-1.4\n%\xe2\xe3\xcf\xd3\n")
    offsets = []
    for k, body in enumerate(objs, start=1):
        offsets.append(len(out))
        out += f"{k} 0 obj\n".encode() + body + b"\nendobj\n"
    xref = len(out)
    out += f"xref\n0 {len(objs) + 1}\n0000000000 65535 f \n".encode()
    for off in offsets:
        out += f"{off:010d} 00000 n \n".encode()
    out += f"trailer\n<< /Size {len(objs) + 1} /Root 1 0 R >>\nstartxref\n{xref}\n%%EOF\n".encode()
    return bytes(out)


def write_design_pdf(
    model: ScaffoldModel,
    path: str | os.PathLike[str],
    *,
    scale: int = 50,
    drawing_number: str = "SC-0417",
) -> Path:
    """Write ``model`` as a vector PDF drawing: front, side and plan views at ``1:scale``.

    Parameters
    ----------
    model : ScaffoldModel
        Any scaffold, in any frame (drawn in the design frame).
    path : path-like
        The ``.pdf`` file; written atomically.
    scale : int
        The drawing scale's denominator (10 to 500): 1 m of scaffold is ``1000 / scale`` mm on
        the page. The title block states it (``SCALE 1:50``).
    drawing_number : str
        The title block's drawing number.

    Returns
    -------
    Path
        The file written.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from scaffscan.synth import generate_scaffold
    >>> p = write_design_pdf(generate_scaffold(n_bays=1, n_lifts=1, stair=False),
    ...                      pathlib.Path(tempfile.mkdtemp()) / "d.pdf")
    >>> p.read_bytes()[:8]
    b'%PDF-1.4'
    """
    from ezdxf.filemanagement import readfile

    if not isinstance(model, ScaffoldModel):
        raise InvalidInputError(f"model must be a ScaffoldModel; got {type(model).__name__}")
    if isinstance(scale, bool) or int(scale) != scale or not 10 <= scale <= 500:
        raise InvalidInputError(f"scale must be a whole number from 10 to 500; got {scale!r}")
    out = _out_path(path)
    with tempfile.TemporaryDirectory() as tmp:
        dxf = Path(tmp) / "sheet.dxf"
        write_design_dxf(model, dxf, exploded=True, drawn_tubes=True)
        doc = readfile(str(dxf))
    ents: list[tuple[str, str, Any]] = []
    pts: list[Any] = []
    e: Any
    for e in doc.modelspace():
        layer = str(e.dxf.layer).upper()
        kind = e.dxftype()
        if kind == "LINE":
            seg = np.array([e.dxf.start, e.dxf.end])[:, :2]
            ents.append((kind, layer, seg))
            pts.append(seg)
        elif kind == "LWPOLYLINE":
            poly = np.array([(x, y) for x, y, *_ in e.get_points()])
            ents.append((kind, layer, (poly, bool(e.closed))))
            pts.append(poly)
        elif kind == "TEXT":
            ins = np.array(e.dxf.get("align_point", e.dxf.insert))[:2]
            ents.append((kind, layer, (str(e.dxf.text), ins, float(e.dxf.get("rotation", 0.0)),
                                       float(e.dxf.height))))  # fmt: skip
            pts.append(ins[None])
    allp = np.concatenate(pts)
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    k = PT_PER_MM / scale  # points per drawing millimetre
    margin = _MARGIN_MM * PT_PER_MM
    title_w, title_h = 90 * PT_PER_MM, 28 * PT_PER_MM
    width = float((hi[0] - lo[0]) * k + 2 * margin)
    height = float((hi[1] - lo[1]) * k + 2 * margin + title_h + 10 * PT_PER_MM)
    y0 = margin + title_h + 10 * PT_PER_MM

    def xy(p: Any) -> tuple[float, float]:
        return float((p[0] - lo[0]) * k + margin), float((p[1] - lo[1]) * k + y0)

    ops: list[str] = ["1 J 1 j"]
    for kind, layer, data in ents:
        colour = _rgb(LAYER_BGR.get(layer, BLACK))
        if kind == "LINE":
            (ax, ay), (bx, by) = xy(data[0]), xy(data[1])
            lw = 0.25 if layer in ("DIM", "TEXT") else 0.35
            ops.append(f"{colour} RG {lw} w {ax:.3f} {ay:.3f} m {bx:.3f} {by:.3f} l S")
        elif kind == "LWPOLYLINE":
            poly, closed = data
            path_ops = [f"{x:.3f} {y:.3f} {'m' if i == 0 else 'l'}"
                        for i, (x, y) in enumerate(xy(p) for p in poly)]  # fmt: skip
            paint = "h B" if closed and layer in _FILLED else ("h S" if closed else "S")
            ops.append(f"{colour} RG {colour} rg 0.25 w " + " ".join(path_ops) + f" {paint}")
        else:
            text, ins, rot, size_mm = data
            size = max(size_mm * k, 4.0)
            w = _text_width(text, size)
            # centred on the insertion point (the DXF's middle-centre alignment)
            c, s_ = np.cos(np.radians(rot)), np.sin(np.radians(rot))
            cx, cy = xy(ins)
            bx = cx - c * w / 2 + s_ * 0.35 * size
            by = cy - s_ * w / 2 - c * 0.35 * size
            ops.append(
                f"0 0 0 rg BT /F1 {size:.3f} Tf {c:.6f} {s_:.6f} {-s_:.6f} {c:.6f} {bx:.3f} "
                f"{by:.3f} Tm ({_escape(text)}) Tj ET"
            )
    # the title block, bottom right
    tx, ty = width - margin - title_w, margin
    ops.append(f"0 0 0 RG 0.6 w {tx:.3f} {ty:.3f} {title_w:.3f} {title_h:.3f} re S")
    rows = ("SCAFFOLD ELEVATIONS AND PLAN", f"SCALE 1:{int(scale)}",
            f"DRG No. {drawing_number}", "DIMENSIONS IN mm")  # fmt: skip
    for r, text in enumerate(rows):
        size = 3.2 * PT_PER_MM
        ops.append(
            f"0 0 0 rg BT /F1 {size:.3f} Tf {tx + 4 * PT_PER_MM:.3f} "
            f"{ty + title_h - (r + 1) * 6.5 * PT_PER_MM:.3f} Td ({_escape(text)}) Tj ET"
        )
    data = _pdf_bytes("\n".join(ops).encode("latin-1"), width, height)
    with _atomic(out) as tmp_path:
        Path(tmp_path).write_bytes(data)
    return out


def write_scanned_pdf(
    image: Any,
    path: str | os.PathLike[str],
    *,
    dpi: float = 300.0,
    jpeg_quality: int | None = 90,
) -> Path:
    """Write a sheet image (H, W, 3) BGR uint8 as a scanned PDF: one image filling one page at
    ``dpi`` (50 to 1200) pixels per inch, no vector content; JPEG at ``jpeg_quality`` (10 to
    100, as scanners save), or lossless (Flate) where ``None``."""
    img = np.asarray(image)
    if img.ndim != 3 or img.shape[2] != 3 or img.dtype != np.uint8:
        raise InvalidInputError("image must be a BGR uint8 image of shape (H, W, 3)")
    if not 50 <= float(dpi) <= 1200:
        raise InvalidInputError(f"dpi must be from 50 to 1200; got {dpi!r}")
    if jpeg_quality is None:
        raw = zlib.compress(np.ascontiguousarray(img[..., ::-1]).tobytes())
        filt = "/FlateDecode"
    else:
        if not 10 <= int(jpeg_quality) <= 100:
            raise InvalidInputError(f"jpeg_quality must be from 10 to 100; got {jpeg_quality!r}")
        ok, buf = cv2.imencode(".jpg", img, [cv2.IMWRITE_JPEG_QUALITY, int(jpeg_quality)])
        if not ok:  # pragma: no cover
            raise InvalidInputError("JPEG encoding failed")
        raw, filt = buf.tobytes(), "/DCTDecode"
    h, w = img.shape[:2]
    pw, ph = w / dpi * 72.0, h / dpi * 72.0
    content = f"q {pw:.3f} 0 0 {ph:.3f} 0 0 cm /Im1 Do Q".encode()
    data = _pdf_bytes(content, pw, ph, image=raw, image_size=(w, h), image_filter=filt)
    out = _out_path(path)
    with _atomic(out) as tmp_path:
        Path(tmp_path).write_bytes(data)
    return out
