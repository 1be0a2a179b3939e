"""How well the scan saw each bay and lift: the evidence behind *not observed*.

A component that is absent and a component the scanner never saw both leave no points. What
tells them apart is the frame around the place: if the ledgers and transoms that bound a deck
were seen and the deck was not, the deck is missing; if the frame was not seen either, the place
was not observed. This module measures, per bay and lift, the fraction of cells with points in
each zone where components would be; the rules decide with those numbers.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from scaffscan._validate import check_positive
from scaffscan.cloud import PointCloud
from scaffscan.detect._coverage_params import CoverageParams
from scaffscan.detect._param_check import check_params_type
from scaffscan.model import Bay
from scaffscan.typing import FloatArray

__all__ = ["ZONES", "observe_bays"]

ZONES = (
    "frame",
    "frame_outer",
    "frame_ends",
    "deck",
    "guardrail",
    "top_rail",
    "mid_rail",
    "toe_board",
    "top_rail_ends",
    "mid_rail_ends",
    "toe_board_ends",
)
"""Zone names written into ``Lift.coverage`` (cells are ``cell`` long, 5 cm by default):

- ``frame``: the four bay edges at deck level (where ledgers and transoms run), cells along
  them, points within ±6 cm of the edge line and ±8 cm of the deck level;
- ``frame_outer``, ``frame_ends``: the same for the outer edge alone and for the bay's open ends
  (edges across the façade that no other bay shares; absent where there is none): where a rail
  or toe-board on that side would be judged missing, the part of the side without one must have
  been seen;
- ``deck``: the bay rectangle shrunk by 8 cm, square cells, points within ±6 cm of the deck level;
- ``guardrail``: the outer edge, points 0.35–1.2 m above the deck within ±8 cm of it;
- ``top_rail``, ``mid_rail``: the outer edge, points 0.8–1.2 m and 0.35–0.7 m above the deck;
- ``toe_board``: the outer edge, points 0.05–0.2 m above the deck (above the deck's own points);
- ``top_rail_ends``, ``mid_rail_ends``, ``toe_board_ends``: the same along the open ends.

The rail and toe-board zones are the evidence that something stands there: a side with points
all along rail height and no rail resolved is not called missing. The distances and heights are
the defaults of :class:`CoverageParams`.
"""


def _edge_cells(
    xyz: FloatArray, a: FloatArray, b: FloatArray, *, cell: float, half_width: float
) -> float:
    """Fraction of ``cell``-long pieces of segment a->b (plan) with a point within half_width."""
    d = b - a
    length = float(np.linalg.norm(d))
    if length < cell:
        return 0.0
    u = d / length
    rel = xyz[:, :2] - a
    t = rel @ u
    off = np.abs(rel @ np.array([-u[1], u[0]]))
    keep = (t >= 0) & (t < length) & (off <= half_width)
    n_cells = max(int(length // cell), 1)
    hit = np.unique(np.minimum((t[keep] // cell).astype(np.int64), n_cells - 1))
    return len(hit) / n_cells


def _area_cells(xyz: FloatArray, corners: FloatArray, *, cell: float, inset: float) -> float:
    """Fraction of cells of the (inset) bay rectangle in plan that hold a point."""
    o = corners[0, :2]
    e1 = corners[1, :2] - o
    e2 = corners[3, :2] - o
    l1, l2 = float(np.linalg.norm(e1)), float(np.linalg.norm(e2))
    if l1 <= 2 * inset + cell or l2 <= 2 * inset + cell:
        return 0.0
    u1, u2 = e1 / l1, e2 / l2
    rel = xyz[:, :2] - o
    s, t = rel @ u1 - inset, rel @ u2 - inset
    w1, w2 = l1 - 2 * inset, l2 - 2 * inset
    keep = (s >= 0) & (s < w1) & (t >= 0) & (t < w2)
    n1, n2 = max(int(w1 // cell), 1), max(int(w2 // cell), 1)
    i = np.minimum((s[keep] // cell).astype(np.int64), n1 - 1)
    j = np.minimum((t[keep] // cell).astype(np.int64), n2 - 1)
    return len(np.unique(i * n2 + j)) / (n1 * n2)


def observe_bays(
    cloud: PointCloud,
    bays: Sequence[Bay],
    *,
    outward: tuple[float, float] = (0.0, 1.0),
    cell: float = 0.05,
    params: CoverageParams | None = None,
) -> tuple[Bay, ...]:
    """Each bay with ``coverage`` filled in on every lift (see :data:`ZONES`).

    Parameters
    ----------
    cloud : PointCloud
        The scan in the frame of ``bays`` (the levelled local frame), metres.
    bays : sequence of Bay
    outward : (2,) tuple
        Plan direction away from the building; the bay side furthest along it is the outer side.
    cell : float
        Cell size, metres.
    params : CoverageParams, optional
        The zones' bands and widths; ``CoverageParams()`` where ``None``.
    """
    check_positive(cell, name="cell")
    prm = check_params_type(params, CoverageParams)
    out_dir = np.asarray(outward, dtype=np.float64)
    out_dir = out_dir / max(float(np.linalg.norm(out_dir)), 1e-12)
    xyz = cloud.xyz
    result = []
    for bay in bays:
        c = bay.corners
        lo, hi = c[:, :2].min(axis=0) - prm.margin, c[:, :2].max(axis=0) + prm.margin
        near = xyz[((xyz[:, :2] >= lo) & (xyz[:, :2] <= hi)).all(axis=1)]
        edges = [(c[k], c[(k + 1) % 4]) for k in range(4)]
        mids = np.array([(a[:2] + b[:2]) / 2 for a, b in edges])
        k_out, k_in = int(np.argmax(mids @ out_dir)), int(np.argmin(mids @ out_dir))
        others = [o.corners[:, :2] for o in bays if o is not bay]
        ends = [
            (a, b)
            for k, (a, b) in enumerate(edges)
            if k not in (k_out, k_in)
            and not any(
                np.linalg.norm(oc - a[:2], axis=1).min() < prm.shared_corner
                and np.linalg.norm(oc - b[:2], axis=1).min() < prm.shared_corner
                for oc in others
            )
        ]
        lifts = [
            replace(lf, coverage=_lift_coverage(near, c, lf.z, edges, k_out, ends, cell, prm))
            for lf in bay.lifts
        ]
        result.append(replace(bay, lifts=tuple(lifts)))
    return tuple(result)


def _lift_coverage(
    near: FloatArray,
    corners: FloatArray,
    z: float,
    edges: list[tuple[FloatArray, FloatArray]],
    k_out: int,
    ends: list[tuple[FloatArray, FloatArray]],
    cell: float,
    prm: CoverageParams,
) -> dict[str, float]:
    """The zones' coverage (see :data:`ZONES`) of one lift at deck level ``z``, from the bay's
    points ``near``; ``edges`` the bay's four edges, ``k_out`` the outer one, ``ends`` the
    open ends."""
    dz = near[:, 2] - z
    at_deck = near[np.abs(dz) <= prm.frame_band]
    frame_w, rail_w = prm.frame_half_width, prm.rail_half_width
    per_edge = [_edge_cells(at_deck, a[:2], b[:2], cell=cell, half_width=frame_w) for a, b in edges]
    frame = np.mean(per_edge)
    deck = _area_cells(near[np.abs(dz) <= prm.deck_band], corners, cell=cell, inset=prm.deck_inset)
    g_lo, g_hi = prm.guardrail_band
    rail = near[(dz >= g_lo) & (dz <= g_hi)]
    a, b = edges[k_out][0][:2], edges[k_out][1][:2]
    cov = {
        "frame": float(frame),
        "frame_outer": per_edge[k_out],
        "deck": deck,
        "guardrail": _edge_cells(rail, a, b, cell=cell, half_width=rail_w),
    }
    for zone, (z0, z1) in prm.bands.items():
        band = near[(dz >= z0) & (dz <= z1)]
        cov[zone] = _edge_cells(band, a, b, cell=cell, half_width=rail_w)
        if ends:
            cov[f"{zone}_ends"] = float(
                np.mean(
                    [
                        _edge_cells(band, e0[:2], e1[:2], cell=cell, half_width=rail_w)
                        for e0, e1 in ends
                    ]
                )
            )
    if ends:
        cov["frame_ends"] = float(
            np.mean(
                [
                    _edge_cells(at_deck, e0[:2], e1[:2], cell=cell, half_width=frame_w)
                    for e0, e1 in ends
                ]
            )
        )
    return cov
