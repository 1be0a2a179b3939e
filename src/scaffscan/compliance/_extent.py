"""How far a matched member goes on where the points show it: a tube's length, a board's size.

A tube or deck the detector resolved only in part (a shadow, a coupler, a fused plane split)
is not short where the scan points go on along its designed place: the as-built span is grown
through the designed pieces beyond it that hold points. What is left beyond it is the evidence
"built short" must show empty (see step 5 of :mod:`scaffscan.compliance._check`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from scaffscan.compliance._params import EvidenceParams
from scaffscan.compliance._pieces import slab
from scaffscan.compliance._scan import Scan
from scaffscan.compliance._types import ComplianceTolerances
from scaffscan.model import Board, Tube
from scaffscan.typing import BoolArray, FloatArray

__all__ = ["board_extent", "tube_span"]


def _grown(
    lo: float,
    hi: float,
    centres: FloatArray,
    covered: BoolArray,
    end: float,
    p: EvidenceParams,
    *,
    bridge: int,
) -> tuple[float, float]:
    """The span [lo, hi] grown through the covered pieces (centres along [0, end]) next to it,
    gaps of up to ``bridge`` uncovered pieces bridged; a growth that reaches the first or last
    piece reaches 0 or ``end``. Never shrinks."""
    n = len(centres)
    if not n:
        return lo, hi
    idx = np.flatnonzero((centres >= lo) & (centres <= hi))
    first = int(idx[0]) if len(idx) else int(np.searchsorted(centres, lo))
    last = int(idx[-1]) if len(idx) else first - 1
    new_lo, new_hi = lo, hi
    k, gap = first - 1, 0
    while k >= 0 and gap <= bridge:
        if covered[k]:
            new_lo, gap = min(new_lo, float(centres[k]) - p.piece / 2), 0
        else:
            gap += 1
        k -= 1
    k, gap = last + 1, 0
    while k < n and gap <= bridge:
        if covered[k]:
            new_hi, gap = max(new_hi, float(centres[k]) + p.piece / 2), 0
        else:
            gap += 1
        k += 1
    if new_lo < lo and new_lo <= float(centres[0]):
        new_lo = min(lo, 0.0)
    if new_hi > hi and new_hi >= float(centres[-1]):
        new_hi = max(hi, end)
    return new_lo, new_hi


def tube_span(
    a: Tube,
    built: Sequence[Tube],
    scan: Scan,
    tol: ComplianceTolerances,
    p: EvidenceParams,
    *,
    upright: bool,
) -> tuple[float, FloatArray, BoolArray, float]:
    """The as-built tube's length as the points show it (m), the designed pieces beyond it
    (k, 3) with whether each holds points (k,), and the fraction of the pieces within it that
    hold points (how well the part seen was seen).

    The as-built pieces' axes projected on the anchored designed one, their span grown through
    the designed pieces (``piece`` long) beyond it that hold scan points within the tube's
    radius plus ``place_radius`` (gaps of ``upright_bridge`` pieces bridged along an upright,
    ``bridge`` along other tubes): a tube the detector resolved only in part (a shadow, a
    coupler) is not a short tube where the points show it going on. An upright's run down
    into its base jack (up to ``jack`` below the designed foot) is not counted. The pieces
    beyond leave out the last ``end_clear`` at each designed end (the joints, where other
    members' points lie).
    """
    u, length = a.direction, a.length
    ts = [float((q - a.start) @ u) for t in built for q in (t.start, t.end)]
    lo, hi = min(ts), max(ts)
    if upright and -p.jack <= lo < 0.0 and u[2] > 0:
        lo = 0.0
    n = max(int(length // p.piece), 1)
    centres = (np.arange(n) + 0.5) * length / n
    pts = a.start + centres[:, None] * u
    covered = scan.near(pts, a.diameter / 2 + tol.place_radius)
    bridge = p.upright_bridge if upright else p.bridge
    lo2, hi2 = _grown(max(lo, 0.0), min(hi, length), centres, covered, length, p, bridge=bridge)
    lo2, hi2 = min(lo, lo2), max(hi, hi2)
    clear = min(p.end_clear, length / 4)
    inner = (centres > clear) & (centres < length - clear)
    beyond = ((centres < lo2) | (centres > hi2)) & inner
    within = ~beyond & inner
    ref = float(covered[within].mean()) if within.any() else 0.0
    return float(hi2 - lo2), np.asarray(pts[beyond]), np.asarray(covered[beyond]), ref


def board_extent(
    a: Board,
    built: Sequence[Board],
    scan: Scan,
    tol: ComplianceTolerances,
    p: EvidenceParams,
) -> tuple[FloatArray, float, float, FloatArray, BoolArray, float]:
    """Centre (3,), length and width (m) of the as-built board as the points show it, the
    designed cells beyond it (k, 3) with whether each holds points (k,), and the fraction of
    the cells within it that hold points.

    The as-built pieces' rectangles, in the anchored designed board's axes, their extent grown
    through the rows and columns of the designed board's ``piece`` cells (in its slab, see
    :func:`scaffscan.compliance._pieces.slab`) where ``board_row`` of the inner cells (clear of
    its sides by ``board_edge``) hold scan points within the slab plus ``place_radius``: a deck
    the detector cut short (a fused plane split, a shadow) is not a short deck where the points
    cover the design. The cells beyond leave out the designed board's ``board_inset`` margin.
    """
    b = built[0]
    o, e1, e2 = a.corners[0], a.corners[1] - a.corners[0], a.corners[3] - a.corners[0]
    l1, l2 = float(np.linalg.norm(e1)), float(np.linalg.norm(e2))
    none = np.zeros((0, 3))
    if l1 < 1e-9 or l2 < 1e-9:
        return np.asarray(b.centre), b.length, b.width, none, np.zeros(0, dtype=bool), 0.0
    u1, u2 = e1 / l1, e2 / l2
    off, radius = slab(a, p)
    q = np.concatenate([k.corners for k in built]) - o
    iv1 = (float((q @ u1).min()), float((q @ u1).max()))
    iv2 = (float((q @ u2).min()), float((q @ u2).max()))
    n1, n2 = max(int(l1 // p.piece), 1), max(int(l2 // p.piece), 1)
    c1 = (np.arange(n1) + 0.5) * l1 / n1
    c2 = (np.arange(n2) + 0.5) * l2 / n2
    g1, g2 = np.meshgrid(c1, c2, indexing="ij")
    cells = o + off + g1.reshape(-1, 1) * u1 + g2.reshape(-1, 1) * u2
    hit = scan.near(cells, radius + tol.place_radius).reshape(n1, n2)
    # rows and columns are judged on their inner cells: tubes run under a board's edges
    m1, m2 = min(p.board_edge, l1 / 4), min(p.board_edge, l2 / 4)
    inside2 = (c2 >= max(iv2[0], m2)) & (c2 <= min(iv2[1], l2 - m2))
    inside1 = (c1 >= max(iv1[0], m1)) & (c1 <= min(iv1[1], l1 - m1))
    cols = hit[:, inside2].mean(axis=1) >= p.board_row if inside2.any() else np.zeros(n1, bool)
    rows = hit[inside1, :].mean(axis=0) >= p.board_row if inside1.any() else np.zeros(n2, bool)
    lo1, hi1 = _grown(max(iv1[0], 0.0), min(iv1[1], l1), c1, cols, l1, p, bridge=p.bridge)
    lo2, hi2 = _grown(max(iv2[0], 0.0), min(iv2[1], l2), c2, rows, l2, p, bridge=p.bridge)
    lo1, hi1 = min(lo1, iv1[0]), max(hi1, iv1[1])
    lo2, hi2 = min(lo2, iv2[0]), max(hi2, iv2[1])
    # the as-built board's offset off the designed plane stays its own
    base = b.centre - ((b.centre - o) @ u1) * u1 - ((b.centre - o) @ u2) * u2
    centre = base + (lo1 + hi1) / 2 * u1 + (lo2 + hi2) / 2 * u2
    s1, s2 = hi1 - lo1, hi2 - lo2
    out1 = (c1 < lo1) | (c1 > hi1)
    out2 = (c2 < lo2) | (c2 > hi2)
    margin1 = (c1 > p.board_inset) & (c1 < l1 - p.board_inset)
    margin2 = (c2 > p.board_inset) & (c2 < l2 - p.board_inset)
    inner = (margin1[:, None] & margin2[None, :]).ravel()
    beyond = (out1[:, None] | out2[None, :]).ravel() & inner
    within = ~beyond & inner
    return (
        np.asarray(centre),
        float(max(s1, s2)),
        float(min(s1, s2)),
        np.asarray(cells[beyond], dtype=np.float64),
        np.asarray(hit.ravel()[beyond], dtype=bool),
        float(hit.ravel()[within].mean()) if within.any() else 0.0,
    )
