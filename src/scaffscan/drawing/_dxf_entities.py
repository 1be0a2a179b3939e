"""A DXF's entities as the readers use them: lines, closed outlines, faces, texts and
dimensions by layer, in metres, block references expanded (docs/drawings.md names the layers).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from scaffscan.model import ComponentKind
from scaffscan.typing import FloatArray

__all__ = ["BOARD_LAYERS", "Entities", "collect_entities"]

BOARD_LAYERS = {
    "PLATFORM": ComponentKind.PLATFORM,
    "TOE_BOARD": ComponentKind.TOE_BOARD,
    "BASE_PLATE": ComponentKind.BASE_PLATE,
}
"""The layers boards are drawn on, and their kinds."""


@dataclass
class Entities:
    """The drawing's entities by kind, in metres (sheet coordinates for 2D)."""

    lines: dict[str, list[FloatArray]] = field(default_factory=dict)  # layer -> (2, 3)
    polys: dict[str, list[FloatArray]] = field(default_factory=dict)  # layer -> (k, 3) closed
    faces: dict[str, list[FloatArray]] = field(default_factory=dict)  # layer -> (4, 3)
    texts: list[tuple[str, str, FloatArray, float]] = field(default_factory=list)
    dims: list[dict[str, Any]] = field(default_factory=list)
    unit: float = 1.0  # metres per drawing unit


def _flatten(entities: Any, layer: str | None = None, depth: int = 0) -> Any:
    """The entities with block references (INSERT) replaced by their transformed contents,
    entities on layer ``0`` inside a block taking the reference's layer; yields
    (entity, layer)."""
    for e in entities:
        own = str(e.dxf.get("layer", "0")).upper()
        if layer is not None and own == "0":
            own = layer
        if e.dxftype() == "INSERT" and depth < 8:
            try:
                inner = list(e.virtual_entities())
            except Exception:  # a broken block reference: skip it, as CAD programs do
                continue
            yield from _flatten(inner, own, depth + 1)
        else:
            yield e, own


def collect_entities(msp: Any, scale: float) -> Entities:
    """The entities of a DXF's model space (block references expanded), scaled by ``scale``
    metres per drawing unit; an entity with missing attributes is skipped."""
    out = Entities(unit=scale)
    for e, layer in _flatten(msp):
        kind = e.dxftype()
        try:
            if kind == "LINE":
                seg = np.array([e.dxf.start, e.dxf.end], dtype=np.float64) * scale
                out.lines.setdefault(layer, []).append(seg)
            elif kind == "LWPOLYLINE":
                pts = np.array([(x, y, 0.0) for x, y, *_ in e.get_points()], dtype=np.float64)
                pts = pts * scale
                if e.closed or (len(pts) > 2 and np.allclose(pts[0], pts[-1])):
                    if len(pts) > 2 and np.allclose(pts[0], pts[-1]):
                        pts = pts[:-1]
                    out.polys.setdefault(layer, []).append(pts)
                else:
                    for a, b in itertools.pairwise(pts):
                        out.lines.setdefault(layer, []).append(np.stack([a, b]))
            elif kind == "3DFACE":
                pts = np.array([e.dxf.vtx0, e.dxf.vtx1, e.dxf.vtx2, e.dxf.vtx3]) * scale
                out.faces.setdefault(layer, []).append(pts.astype(np.float64))
            elif kind in ("TEXT", "MTEXT"):
                text = e.plain_text() if kind == "MTEXT" else e.dxf.text
                if kind == "TEXT" and e.dxf.get("halign", 0) in (1, 2, 4):
                    ins = e.dxf.get("align_point", e.dxf.insert)
                else:
                    ins = e.dxf.insert
                rot = float(e.dxf.get("rotation", 0.0))
                out.texts.append((layer, str(text), np.array(ins, dtype=np.float64) * scale, rot))
            elif kind == "DIMENSION":
                p2 = np.array(e.dxf.defpoint2, dtype=np.float64) * scale
                p3 = np.array(e.dxf.defpoint3, dtype=np.float64) * scale
                dimtype = int(e.dxf.get("dimtype", 0)) & 0x0F
                angle = float(e.dxf.get("angle", 0.0))
                if dimtype == 1:  # aligned: the distance between the definition points
                    drawn = float(np.linalg.norm(p3[:2] - p2[:2]))
                else:  # linear (rotated): the distance along the dimension line's direction
                    u = np.array([np.cos(np.radians(angle)), np.sin(np.radians(angle))])
                    drawn = float(abs((p3[:2] - p2[:2]) @ u))
                text = str(e.dxf.get("text", "") or "")
                out.dims.append({"p1": p2, "p2": p3, "drawn": drawn, "text": text, "layer": layer})
        except (AttributeError, TypeError, ValueError):  # an entity with missing attributes
            continue
    return out
