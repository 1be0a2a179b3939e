"""Place pieces: where a designed component's scan points would lie, and its designed surface.

A component's *place* is sampled in pieces (every ``piece`` along a tube's axis clear of its
ends, cells over a board or a flight's footprint), each with the radius a scan point must lie
within to count there. The distance of a point from a designed surface decides whose it is.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from scaffscan.compliance._params import EvidenceParams
from scaffscan.compliance._types import ComplianceTolerances
from scaffscan.geometry import segment_distance
from scaffscan.model import Board, Component, ComponentKind, ScaffoldModel, Tube
from scaffscan.typing import BoolArray, FloatArray, IntArray

__all__ = ["Pieces", "joints", "place_pieces", "samples", "slab", "surface_distance"]


def samples(c: Component, p: EvidenceParams) -> tuple[FloatArray, float]:
    """Place pieces of a component (m, 3) and the radius a scan point must be within."""
    s = c.shape
    if isinstance(s, Tube):
        length = s.length
        clear = min(p.end_clear, length / 4)
        n = max(int((length - 2 * clear) // p.piece), 1)
        t = clear + (np.arange(n) + 0.5) * (length - 2 * clear) / n
        return s.start + t[:, None] * s.direction[None], s.diameter / 2
    if isinstance(s, Board):
        off, radius = slab(s, p)
        return _grid(s.corners, p.board_inset, p) + off, radius
    return _grid(s.corners, 0.0, p), p.stair_radius


def slab(b: Board, p: EvidenceParams) -> tuple[FloatArray, float]:
    """Where a board's points lie: the offset (3,) from its corners' face to the middle of its
    slab and the slab's half-thickness plus ``slab_margin``, metres. A platform's corners lie
    on its top face (a scanner below sees its underside, a thickness lower); a toe-board's on
    one face, so its slab is taken a thickness either side."""
    n = b.normal
    if abs(float(n[2])) >= np.cos(np.radians(p.platform_deg)):
        return np.asarray(-n * b.thickness / 2), b.thickness / 2 + p.slab_margin
    return np.zeros(3), b.thickness + p.slab_margin


def _grid(corners: FloatArray, inset: float, p: EvidenceParams) -> FloatArray:
    """Centres (m, 3) of ``piece`` cells over the rectangle ``corners`` (4, 3), kept ``inset``
    inside its edges (at most 0.3 of a side)."""
    o, e1, e2 = corners[0], corners[1] - corners[0], corners[3] - corners[0]
    l1, l2 = float(np.linalg.norm(e1)), float(np.linalg.norm(e2))
    i1, i2 = min(inset, 0.3 * l1), min(inset, 0.3 * l2)
    n1 = max(int((l1 - 2 * i1) // p.piece), 1)
    n2 = max(int((l2 - 2 * i2) // p.piece), 1)
    a = (i1 + (np.arange(n1) + 0.5) * (l1 - 2 * i1) / n1) / l1
    b = (i2 + (np.arange(n2) + 0.5) * (l2 - 2 * i2) / n2) / l2
    aa, bb = np.meshgrid(a, b, indexing="ij")
    return np.asarray(o + aa.ravel()[:, None] * e1 + bb.ravel()[:, None] * e2)


@dataclass(frozen=True, eq=False)
class Pieces:
    """The place pieces of every designed component, made once: positions ``pts`` (m, 3), the
    index of the component of each ``who`` (m,), the radius a scan point must be within
    ``radius`` (m,) (the component's own plus ``place_radius``), and per component whether
    it is a board ``board`` (k,) (base plates are not: they hide nothing)."""

    pts: FloatArray
    who: IntArray
    radius: FloatArray
    board: BoolArray


def place_pieces(expected: ScaffoldModel, tol: ComplianceTolerances, p: EvidenceParams) -> Pieces:
    """The place pieces of every component of the (anchored) design."""
    pts, who, radius = [np.zeros((0, 3))], [np.zeros(0, dtype=np.int64)], [np.zeros(0)]
    for k, c in enumerate(expected):
        q, r = samples(c, p)
        pts.append(q)
        who.append(np.full(len(q), k, dtype=np.int64))
        radius.append(np.full(len(q), r + tol.place_radius))
    board = np.array(
        [isinstance(c.shape, Board) and c.kind is not ComponentKind.BASE_PLATE for c in expected],
        dtype=bool,
    )
    return Pieces(np.concatenate(pts), np.concatenate(who), np.concatenate(radius), board)


def surface_distance(c: Component, pts: FloatArray, p: EvidenceParams) -> FloatArray:
    """Distance (n,) of points (n, 3) from a designed component's surface, metres: a tube's
    cylinder, a board's slab (see :func:`slab`), a flight's footprint ``stair_radius`` either
    side."""
    s = c.shape
    if isinstance(s, Tube):
        return np.asarray(np.abs(segment_distance(pts, s.start, s.end) - s.diameter / 2))
    o, e1, e2 = s.corners[0], s.corners[1] - s.corners[0], s.corners[3] - s.corners[0]
    l1, l2 = float(np.linalg.norm(e1)), float(np.linalg.norm(e2))
    n = np.cross(e1, e2)
    n = n / max(float(np.linalg.norm(n)), 1e-12)
    if isinstance(s, Board):
        off, half = slab(s, p)
        centre_h = float(off @ n)
    else:
        centre_h, half = 0.0, p.stair_radius
    q = pts - o
    a = q @ (e1 / l1)
    b = q @ (e2 / l2)
    h = q @ n - centre_h
    da = np.maximum(np.maximum(-a, a - l1), 0.0)
    db = np.maximum(np.maximum(-b, b - l2), 0.0)
    dh = np.maximum(np.abs(h) - half, 0.0)
    return np.asarray(np.sqrt(da**2 + db**2 + dh**2))


def joints(expected: ScaffoldModel, pts: FloatArray, who: IntArray, p: EvidenceParams) -> BoolArray:
    """For each place piece (m,) of a tube, whether it lies within ``end_clear`` of another
    designed tube's axis: a node inside it (a ledger's end at an upright, a brace's coupler on
    a rail), where the other member's end stands in its place, as a tube's own ends are left
    out."""
    out = np.zeros(len(pts), dtype=bool)
    tubes = [(k, c.shape) for k, c in enumerate(expected) if isinstance(c.shape, Tube)]
    if len(tubes) < 2:
        return out
    ends = np.array([t.axis for _, t in tubes])  # (k, 2, 3)
    ids = np.array([k for k, _ in tubes])
    lo, hi = ends.min(axis=1) - p.end_clear, ends.max(axis=1) + p.end_clear
    for k, _t in tubes:
        mine = np.flatnonzero(who == k)
        if not len(mine):
            continue
        q = pts[mine]
        near = (ids != k) & (lo <= q.max(axis=0)).all(axis=1) & (hi >= q.min(axis=0)).all(axis=1)
        for j in np.flatnonzero(near):
            out[mine[segment_distance(q, ends[j, 0], ends[j, 1]) < p.end_clear]] = True
    return out
