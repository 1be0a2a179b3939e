"""Tube kinds from their axes, and a design's components with ids by kind: what the CAD readers
(DXF and IFC) make of the tubes, boards and stairs they read.

A tube's kind follows from its direction and height alone (:func:`classify_tubes`): plumb or
nearly plumb off the ground an upright, horizontal at a lift level a ledger or a transom,
horizontal elsewhere a guardrail, inclined to the ground a raker, else a brace. The thresholds
are module constants shared with the DXF reader's structural filter
(:func:`scaffscan.drawing._dxf_matching.structural_filter`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from scaffscan.drawing._model import ID_PREFIX, cluster_centres
from scaffscan.model import TUBE_DIAMETER, Board, Component, ComponentKind, Stair, Tube
from scaffscan.typing import FloatArray

__all__ = [
    "GROUND_REACH",
    "HORIZONTAL_SIN",
    "LEVEL_TOL",
    "LIFT_TOL",
    "PLUMB_COS",
    "UPRIGHT_COS",
    "classify_tubes",
    "ledger_levels",
    "tubes_to_components",
]

PLUMB_COS = float(np.cos(np.radians(2.0)))
"""Cosine of 2°: a tube within 2° of vertical is plumb, an upright."""
UPRIGHT_COS = float(np.cos(np.radians(20.0)))
"""Cosine of 20°: a tube within 20° of vertical that does not reach the ground is an upright
out of plumb (braces lean 35-60° from the vertical)."""
HORIZONTAL_SIN = 0.02
"""A tube whose direction's vertical component is under this (about 1.1°) is horizontal."""
LEVEL_TOL = 0.01
"""Horizontal tubes' heights this close (metres) are one level."""
LIFT_TOL = 0.015
"""A horizontal tube within this (metres) of a lift level is at that lift."""
GROUND_REACH = 0.05
"""A tube whose lower end is within this (metres) of the ground (the uprights' lowest foot, or
z = 0) reaches the ground."""
DECK_TOL = 0.03
"""A level whose top (its height plus a tube radius) is within this (metres) of a deck carries
that deck."""
GUARDRAIL_RANGE = (0.3, 1.25)
"""Heights above a lift's deck (metres) at which horizontal tubes are guardrails, not a lift."""


def ledger_levels(
    levels: Sequence[float], decks: Sequence[float], radius: float = TUBE_DIAMETER / 2
) -> list[float]:
    """The horizontal member levels (axis z, sorted) that are lifts or the base frame: a level
    whose top is a deck, the lowest level, and any level not 0.3..1.25 m above a lift's deck
    where guardrails would be (:data:`GUARDRAIL_RANGE`)."""
    out: list[float] = []
    low, high = GUARDRAIL_RANGE
    for k, z in enumerate(sorted(levels)):
        if any(abs(z + radius - d) < DECK_TOL for d in decks) or k == 0:
            out.append(z)
            continue
        deck_below = [lv + radius for lv in out if lv + radius < z]
        if deck_below and low <= z - max(deck_below) <= high:
            continue
        out.append(z)
    return out


def classify_tubes(
    axes: Sequence[FloatArray], *, decks: Sequence[float] = ()
) -> list[ComponentKind]:
    """The kind of each tube axis (2, 3) of a design, from its direction and height.

    Within 2° of vertical, or within 20° without reaching the ground: upright (braces lean
    35-60° from the vertical). Horizontal: a ledger (along the façade, x) or transom
    (across, y) at a lift level (:func:`ledger_levels`: the deck levels ``decks``, the lowest
    level, levels not in a guardrail's range above a deck), else a guardrail. Inclined: a raker
    where its lower end reaches the ground (within 5 cm of z = 0 or below), else a brace.
    """
    kinds: list[ComponentKind] = []
    arr = [np.asarray(a, dtype=np.float64) for a in axes]
    dirs = [(a[1] - a[0]) / max(float(np.linalg.norm(a[1] - a[0])), 1e-12) for a in arr]
    horiz = [
        float(a[:, 2].mean()) for a, d in zip(arr, dirs, strict=True) if abs(d[2]) < HORIZONTAL_SIN
    ]
    levels = cluster_centres(horiz, LEVEL_TOL)
    ledger = ledger_levels(levels, decks)
    up_feet = [
        float(a[:, 2].min()) for a, d in zip(arr, dirs, strict=True) if abs(d[2]) > PLUMB_COS
    ]
    ground = min(up_feet) if up_feet else 0.0
    for a, d in zip(arr, dirs, strict=True):
        to_ground = float(a[:, 2].min()) <= min(ground, 0.0) + GROUND_REACH
        if abs(d[2]) > PLUMB_COS or (abs(d[2]) > UPRIGHT_COS and not to_ground):
            kinds.append(ComponentKind.UPRIGHT)
        elif abs(d[2]) < HORIZONTAL_SIN:
            z = float(a[:, 2].mean())
            at_lift = any(abs(z - lv) < LIFT_TOL for lv in ledger)
            if not at_lift:
                kinds.append(ComponentKind.GUARDRAIL)
            elif abs(d[0]) >= abs(d[1]):
                kinds.append(ComponentKind.LEDGER)
            else:
                kinds.append(ComponentKind.TRANSOM)
        elif to_ground:
            kinds.append(ComponentKind.RAKER)
        else:
            kinds.append(ComponentKind.BRACE)
    return kinds


def tubes_to_components(
    axes: Sequence[FloatArray],
    *,
    kinds: Sequence[ComponentKind | None] | None = None,
    diameters: Sequence[float] | None = None,
    boards: Sequence[tuple[ComponentKind, Board]] = (),
    stairs: Sequence[Stair] = (),
) -> list[Component]:
    """Components with ids by kind (``U1``, ``L1``, ...) from tube axes (classified where
    ``kinds`` gives none), boards and stairs, in the order uprights, base plates, ledgers, ..."""
    decks = [float(b.corners[:, 2].max()) for k, b in boards if k is ComponentKind.PLATFORM]
    auto = classify_tubes(axes, decks=decks) if axes else []
    given = list(kinds) if kinds is not None else [None] * len(axes)
    diam = list(diameters) if diameters is not None else [TUBE_DIAMETER] * len(axes)
    items: list[tuple[ComponentKind, Tube | Board | Stair]] = []
    for a, k, g, dm in zip(axes, auto, given, diam, strict=True):
        items.append((g or k, Tube(a[0], a[1], diameter=dm)))
    items += list(boards)
    items += [(ComponentKind.STAIR, s) for s in stairs]
    order = list(ID_PREFIX)
    items.sort(key=lambda it: order.index(it[0]))
    count: dict[ComponentKind, int] = {}
    comps = []
    for kind, shape in items:
        count[kind] = count.get(kind, 0) + 1
        attrs: dict[str, Any] = {}
        if kind is ComponentKind.STAIR and isinstance(shape, Stair):
            attrs = {"climb": float(shape.corners[3, 2] - shape.corners[0, 2])}
        comps.append(Component(f"{ID_PREFIX[kind]}{count[kind]}", kind, shape, attrs=attrs))
    return comps
