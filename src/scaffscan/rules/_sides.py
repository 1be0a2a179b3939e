"""What stands along a bay side: the rails and toe-boards that serve it, found in plan.

A horizontal tube or a toe-board serves one side of a bay at one lift when it runs along the
side in plan (close to it, parallel, over enough of its length) at the right height above that
lift's deck. The thresholds are :class:`~scaffscan.rules.CheckParams` fields.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import cast

import numpy as np

from scaffscan.model import Bay, Board, Component, Tube
from scaffscan.rules._base import Scene, Side
from scaffscan.rules._params import CheckParams
from scaffscan.typing import FloatArray

__all__ = ["Rail", "rails_along", "side_name", "side_point", "toe_boards_along", "top_and_mid"]


def _cover(
    seg_a: FloatArray, seg_b: FloatArray, a: FloatArray, b: FloatArray, params: CheckParams
) -> float:
    """Fraction of plan edge a->b that plan segment seg_a->seg_b runs along (0 if off it)."""
    d = b - a
    length = float(np.linalg.norm(d))
    u = d / length
    s = seg_b - seg_a
    ls = float(np.linalg.norm(s))
    if ls < 1e-6 or abs(float(s @ u)) / ls < np.cos(np.radians(params.edge_parallel_deg)):
        return 0.0
    mid = (seg_a + seg_b) / 2 - a
    if abs(float(mid @ np.array([-u[1], u[0]]))) > params.edge_offset:
        return 0.0
    t = sorted((float((seg_a - a) @ u), float((seg_b - a) @ u)))
    return max(0.0, min(t[1], length) - max(t[0], 0.0)) / length


@dataclass(frozen=True)
class Rail:
    """A horizontal tube along a bay side at rail height above a lift's deck."""

    component: Component
    height: float  # top of the tube above the deck, metres
    diameter: float
    cover: float  # fraction of the side it runs along


def rails_along(
    scene: Scene,
    bay: Bay,
    lift: int,
    a: FloatArray,
    b: FloatArray,
    *,
    min_cover: float | None = None,
) -> list[Rail]:
    """Horizontal tubes along one bay side at rail height above a lift's deck, lowest first.

    ``min_cover`` is the least fraction of the side a tube must run along (default
    ``CheckParams.edge_cover``).
    """
    params = scene.params
    if min_cover is None:
        min_cover = params.edge_cover
    deck = scene.deck_z(bay, lift)
    out = []
    flat, top, mid = scene.horizontals
    reach = float(np.linalg.norm(b - a))  # a tube along the side has its centre this near
    near = (
        (top - deck >= params.rail_band[0])
        & (top - deck <= params.rail_band[1])
        & (np.linalg.norm(mid - (a + b) / 2, axis=1) <= reach)
    )
    for i in np.flatnonzero(near):
        c = flat[i]
        t = cast(Tube, c.shape)
        h = float(top[i] - deck)
        cover = _cover(t.start[:2], t.end[:2], a, b, params)
        if cover >= min_cover:
            out.append(Rail(c, h, t.diameter, cover))
    out.sort(key=lambda r: r.height)
    # one rail per level: tubes close in height are the same rail seen twice
    merged: list[Rail] = []
    for r in out:
        if merged and r.height - merged[-1].height < params.rail_merge:
            continue
        merged.append(r)
    return merged


def top_and_mid(rails: list[Rail], params: CheckParams) -> tuple[Rail | None, Rail | None]:
    """The top and the mid rail of a side's rails (lowest first); a lone rail is one of them."""
    if not rails:
        return None, None
    if len(rails) == 1:
        r = rails[0]
        return (r, None) if r.height >= params.top_rail_from else (None, r)
    return rails[-1], rails[-2]


def toe_boards_along(
    scene: Scene,
    bay: Bay,
    lift: int,
    a: FloatArray,
    b: FloatArray,
    *,
    min_cover: float | None = None,
) -> list[tuple[Board, float]]:
    """Toe-boards along one bay side at a lift's deck, with the fraction of the side each runs.

    ``min_cover`` is the least fraction of the side a board must run along (default
    ``CheckParams.edge_cover``).
    """
    params = scene.params
    if min_cover is None:
        min_cover = params.edge_cover
    deck = scene.deck_z(bay, lift)
    out = []
    boards, bottom, seg = scene.toe_boards
    reach = float(np.linalg.norm(b - a))
    mid = (seg[:, 0] + seg[:, 1]) / 2
    near = (np.abs(bottom - deck) <= params.toe_board_deck) & (
        np.linalg.norm(mid - (a + b) / 2, axis=1) <= reach
    )
    for i in np.flatnonzero(near):
        cover = _cover(seg[i, 0], seg[i, 1], a, b, params)
        if cover >= min_cover:
            out.append((boards[i], cover))
    return out


def side_point(bay: Bay, a: FloatArray, b: FloatArray, z: float) -> list[float]:
    """The middle of the bay side a->b in plan, at height ``z``: where a finding on it sits."""
    m = (a + b) / 2
    return [float(m[0]), float(m[1]), z]


def side_name(side: Side) -> str:
    """How a message names a side: ``"outer side"`` or ``"open end"``."""
    return "outer side" if side == "outer" else "open end"
