"""Missing or not observed: the scan's evidence that tells them apart, and the findings that
say a check could not be made.

Where a check needs a component that is not there, the bay's coverage decides between
*missing* (the frame around the place was seen) and ``not_observed`` (it was not, or points
stand where the component would be but none was resolved from them). The thresholds are
:class:`~scaffscan.rules.CheckParams` fields.
"""

from __future__ import annotations

from typing import Any, cast

import numpy as np

from scaffscan.model import Bay, Board, ComponentKind, Finding
from scaffscan.rules._base import Rule, Scene, Side, finding
from scaffscan.rules._limit import Limit
from scaffscan.rules._sides import side_name

__all__ = [
    "behind_sheeting",
    "not_checked",
    "part_unseen",
    "sheeted",
    "stair_doubt",
    "stands_there",
    "unresolved_finding",
    "unseen_finding",
]


def behind_sheeting(scene: Scene, bay: Bay, lift: int) -> bool:
    """Whether sheeting hides most of a bay's outer side (``CheckParams.rest_seen`` of it or
    more) at a lift's deck (0.3 m either side of it): from the ground in front, nothing on
    that deck shows, so nothing there is called missing."""
    sides = scene.sides[bay.id]
    deck = scene.deck_z(bay, lift)
    return any(
        kind == "outer" and sheeted(scene, a, b, deck - 0.3, deck + 0.3) >= scene.params.rest_seen
        for (a, b), kind in zip(sides.edges, sides.kinds, strict=True)
    )


def stair_doubt(
    scene: Scene, bay_id: str | None = None, lift: int | None = None
) -> dict[str, Any] | None:
    """A place where points fall like a stair's but too few to report one
    (``model.metadata["stair_doubts"]``, each ``{"bay", "lift", "n_treads_seen", "n_steps"}``),
    in bay ``bay_id`` (any bay when None) reaching ``lift`` (any lift when None); None if there
    is none. A stair may stand there: what a stair bay does not need (a toe-board, a deck) and
    whether a stair reaches that lift are not observed, not missing."""
    for d in scene.model.metadata.get("stair_doubts", ()):
        if (bay_id is None or d.get("bay") == bay_id) and (lift is None or d.get("lift") == lift):
            return cast(dict[str, Any], d)
    return None


def sheeted(scene: Scene, a: np.ndarray, b: np.ndarray, z0: float, z1: float) -> float:
    """The fraction of the plan edge a->b (2,) that a ``sheeting`` component hides between
    heights z0 and z1: the sheet runs along it (parallel within ``CheckParams.edge_parallel_deg``,
    within ``CheckParams.sheet_offset`` of it in plan) and spans most of z0..z1."""
    d = b - a
    length = float(np.linalg.norm(d))
    if length < 1e-6:
        return 0.0
    u = d / length
    n = np.array([-u[1], u[0]])
    prm = scene.params
    covered: list[tuple[float, float]] = []
    for c in scene.of_kind(ComponentKind.SHEETING):
        k = cast(Board, c.shape).corners
        lo, hi = float(k[:, 2].min()), float(k[:, 2].max())
        if min(hi, z1) - max(lo, z0) < 0.5 * (z1 - z0):
            continue
        p, q = k[0, :2], k[1, :2]
        e = q - p
        le = float(np.linalg.norm(e))
        if le < 1e-6 or abs(float(e @ u)) / le < np.cos(np.radians(prm.edge_parallel_deg)):
            continue
        if abs(float(((p + q) / 2 - a) @ n)) > prm.sheet_offset:
            continue
        t = sorted((float((p - a) @ u), float((q - a) @ u)))
        if t[1] > 0 and t[0] < length:
            covered.append((max(t[0], 0.0), min(t[1], length)))
    if not covered:
        return 0.0
    total, end = 0.0, 0.0
    for t0, t1 in sorted(covered):
        t0 = max(t0, end)
        if t1 > t0:
            total += t1 - t0
            end = t1
    return total / length


def stands_there(scene: Scene, bay: Bay, lift: int, side: Side, zone: str) -> float | None:
    """The coverage of a rail or toe-board zone on a side where it shows something, else None.

    Points all along a side at rail (or toe-board) height where no rail was resolved mean the
    detector could not make one out (hidden by netting, too few points, bent): that is not
    evidence of a missing rail, and the check is reported *not observed*.
    """
    name = zone if side == "outer" else f"{zone}_ends"
    got = scene.coverage(bay, lift, name)
    least = scene.params.evidence(zone, end=side == "end")
    return got if got is not None and got >= least else None


def unresolved_finding(
    rule: Rule,
    limit: Limit,
    scene: Scene,
    bay: Bay,
    lift: int,
    zone: str,
    side: Side,
    cov: float,
) -> Finding:
    """The not-observed finding for a side where points stand but no component was resolved."""
    what = zone.replace("_", " ").replace("toe board", "toe-board")
    return finding(
        rule,
        limit,
        defect="not_observed",
        location=[*bay.centre[:2], scene.deck_z(bay, lift)],
        bay=bay.id,
        lift=lift,
        measured=cov,
        limit=scene.params.evidence(zone, end=side == "end"),
        unit="fraction",
        message=(
            f"bay {bay.id} lift {lift}: points stand along {cov:.0%} of the {side_name(side)} "
            f"where the {what} would be, but no {what} was resolved from them; check it in person"
        ),
    )


def part_unseen(
    scene: Scene,
    bay: Bay,
    lift: int,
    side: Side,
    shown: float,
    *,
    edge: tuple[np.ndarray, np.ndarray] | None = None,
) -> bool:
    """Whether the part of a bay side that a component does not cover may not have been seen.

    ``shown`` is the fraction of the side the component covers. The side's frame coverage
    (``frame_outer`` or ``frame_ends``; ``frame`` where those are not measured) less ``shown``
    is, at worst, what was seen of the rest; at least ``CheckParams.rest_seen`` of the rest
    must have been seen for the component to be called missing there. With the side's plan
    ``edge`` (a, b), the part that sheeting hides at the lift's side protection (from the deck
    to ``CheckParams.rail_band``'s top above it; see :func:`sheeted`) counts as not seen,
    whatever points stand there: a glimpse past a sheet's edge does not show what it hides.
    """
    if not scene.observed(bay, lift):
        return True
    if edge is not None:
        deck = scene.deck_z(bay, lift)
        hidden = sheeted(scene, edge[0], edge[1], deck, deck + scene.params.rail_band[1])
        if hidden > 0.0 and 1.0 - hidden - min(shown, 1.0) < scene.params.rest_seen * (
            1.0 - min(shown, 1.0)
        ):
            return True
    zone = "frame_outer" if side == "outer" else "frame_ends"
    seen = scene.coverage(bay, lift, zone)
    if seen is None:
        seen = scene.coverage(bay, lift, "frame")
    if seen is None:
        return False  # truth or design: everything is known
    rest = 1.0 - min(shown, 1.0)
    return seen - min(shown, 1.0) < scene.params.rest_seen * rest


def not_checked(rule: Rule, limit: Limit, bay: Bay, lift: int, z: float, why: str) -> Finding:
    """The not-observed finding at a bay's lift (``z`` its deck level, metres) for a reason the
    caller gives in ``why`` (the message after ``"bay B lift L: "``)."""
    return finding(
        rule,
        limit,
        defect="not_observed",
        location=[*bay.centre[:2], z],
        bay=bay.id,
        lift=lift,
        message=f"bay {bay.id} lift {lift}: {why}",
    )


def unseen_finding(
    rule: Rule,
    limit: Limit,
    scene: Scene,
    bay: Bay,
    lift: int,
    what: str,
    sides: tuple[Side, ...] = (),
) -> Finding:
    """The not-observed finding for ``what`` at a bay's lift: on ``sides`` too little seen, or
    (no sides, or the frame not observed) the frame seen too little."""
    cov = scene.coverage(bay, lift) or 0.0
    if sides and scene.observed(bay, lift):
        names = " and the ".join(sorted({side_name(x) for x in sides}))
        return finding(
            rule,
            limit,
            defect="not_observed",
            location=[*bay.centre[:2], scene.deck_z(bay, lift)],
            bay=bay.id,
            lift=lift,
            message=(
                f"bay {bay.id} lift {lift}: {what} not checked on the {names}: too little of "
                "it was seen where none was found (hidden or missing); rescan or inspect it "
                "in person"
            ),
        )
    need = scene.min_coverage
    if "" in bay.uprights and bay.id in scene.model.metadata.get("placed_bays", ()):
        need = max(need, scene.params.placed_seen)  # placed behind sheeting: see Scene.observed
    return finding(
        rule,
        limit,
        defect="not_observed",
        location=[*bay.centre[:2], scene.deck_z(bay, lift)],
        bay=bay.id,
        lift=lift,
        measured=cov,
        limit=need,
        unit="fraction",
        message=(
            f"bay {bay.id} lift {lift}: {what} not checked: the scan saw {cov:.0%} of the frame "
            f"there (at least {need:.0%} needed); rescan or inspect it in person"
        ),
    )
