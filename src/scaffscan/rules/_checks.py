"""The rules: one small registered class per check, all run, every finding collected.

Every rule reads the :class:`~scaffscan.rules._base.Scene` and its pack :class:`Limit`, and
yields findings. Where a check needs a component that is not there, the bay's coverage decides
between *missing* (the frame around the place was seen) and ``not_observed`` (it was not).
Measured values are metres and degrees; a value within the scene's tolerance of its limit is
not reported, because the measurement cannot tell it from the limit.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any, cast

import numpy as np

from scaffscan.model import (
    Bay,
    Board,
    Component,
    ComponentKind,
    Finding,
    Severity,
    Stair,
    Tube,
)
from scaffscan.rules._base import Rule, Scene, Side, finding, register
from scaffscan.rules._limit import Limit
from scaffscan.typing import FloatArray

__all__: list[str] = []

_EDGE_OFFSET = 0.15
"""A rail or toe-board serves a bay side when its axis lies within this of the side in plan, m."""
_EDGE_COVER = 0.5
"""... and covers at least this fraction of the side's length."""
_RAIL_BAND = (0.25, 1.5)
"""Heights above the deck (top of the tube) at which a horizontal tube is a rail, metres."""
_TOP_RAIL_FROM = 0.7
"""A lone rail at least this high is a top rail, below it a mid rail, metres."""
_MIN_PLUMB_LENGTH = 1.0
"""Uprights shorter than this are not checked for plumb: their angle is not measured well, m."""


def _cover(seg_a: FloatArray, seg_b: FloatArray, a: FloatArray, b: FloatArray) -> float:
    """Fraction of plan edge a->b that plan segment seg_a->seg_b runs along (0 if off it)."""
    d = b - a
    length = float(np.linalg.norm(d))
    u = d / length
    s = seg_b - seg_a
    ls = float(np.linalg.norm(s))
    if ls < 1e-6 or abs(float(s @ u)) / ls < np.cos(np.radians(15.0)):
        return 0.0
    mid = (seg_a + seg_b) / 2 - a
    if abs(float(mid @ np.array([-u[1], u[0]]))) > _EDGE_OFFSET:
        return 0.0
    t = sorted((float((seg_a - a) @ u), float((seg_b - a) @ u)))
    return max(0.0, min(t[1], length) - max(t[0], 0.0)) / length


@dataclass(frozen=True)
class _Rail:
    component: Component
    height: float  # top of the tube above the deck, metres
    diameter: float
    cover: float  # fraction of the side it runs along


def _rails(
    scene: Scene,
    bay: Bay,
    lift: int,
    a: FloatArray,
    b: FloatArray,
    *,
    min_cover: float = _EDGE_COVER,
) -> list[_Rail]:
    """Horizontal tubes along one bay side at rail height above a lift's deck, lowest first."""
    deck = scene.deck_z(bay, lift)
    out = []
    flat, top, mid = scene.horizontals
    reach = float(np.linalg.norm(b - a))  # a tube along the side has its centre this near
    near = (
        (top - deck >= _RAIL_BAND[0])
        & (top - deck <= _RAIL_BAND[1])
        & (np.linalg.norm(mid - (a + b) / 2, axis=1) <= reach)
    )
    for i in np.flatnonzero(near):
        c = flat[i]
        t = cast(Tube, c.shape)
        h = float(top[i] - deck)
        cover = _cover(t.start[:2], t.end[:2], a, b)
        if cover >= min_cover:
            out.append(_Rail(c, h, t.diameter, cover))
    out.sort(key=lambda r: r.height)
    # one rail per level: tubes within 10 cm of each other are the same rail seen twice
    merged: list[_Rail] = []
    for r in out:
        if merged and r.height - merged[-1].height < 0.1:
            continue
        merged.append(r)
    return merged


def _top_and_mid(rails: list[_Rail]) -> tuple[_Rail | None, _Rail | None]:
    if not rails:
        return None, None
    if len(rails) == 1:
        r = rails[0]
        return (r, None) if r.height >= _TOP_RAIL_FROM else (None, r)
    return rails[-1], rails[-2]


def _toe_boards(
    scene: Scene,
    bay: Bay,
    lift: int,
    a: FloatArray,
    b: FloatArray,
    *,
    min_cover: float = _EDGE_COVER,
) -> list[tuple[Board, float]]:
    """Toe-boards along one bay side at a lift's deck, with the fraction of the side each runs."""
    deck = scene.deck_z(bay, lift)
    out = []
    boards, bottom, seg = scene.toe_boards
    reach = float(np.linalg.norm(b - a))
    mid = (seg[:, 0] + seg[:, 1]) / 2
    near = (np.abs(bottom - deck) <= 0.1) & (np.linalg.norm(mid - (a + b) / 2, axis=1) <= reach)
    for i in np.flatnonzero(near):
        cover = _cover(seg[i, 0], seg[i, 1], a, b)
        if cover >= min_cover:
            out.append((boards[i], cover))
    return out


_EVIDENCE = {"top_rail": 0.8, "mid_rail": 0.8, "toe_board": 0.5}
"""A zone whose cells hold points over at least this fraction shows something standing there. At
rail height a brace or a stair's stringers cross half a bay's side; a toe-board's narrow band
holds only the toe-board (and, on noisy scans, seldom all of it)."""
_DECK_EVIDENCE = 0.15
"""... and a deck level this much covered shows a deck: a deck seen from below through the frame
(the first lift from the ground) shows a fifth to a quarter of its cells; a bay with no deck
shows almost none."""


def _stands_there(scene: Scene, bay: Bay, lift: int, side: Side, zone: str) -> float | None:
    """The coverage of a rail or toe-board zone on a side where it shows something, else None.

    Points all along a side at rail (or toe-board) height where no rail was resolved mean the
    detector could not make one out (hidden by netting, too few points, bent): that is not
    evidence of a missing rail, and the check is reported *not observed*.
    """
    name = zone if side == "outer" else f"{zone}_ends"
    got = scene.coverage(bay, lift, name)
    return got if got is not None and got >= _EVIDENCE[zone] else None


def _unresolved(
    rule: Rule,
    limit: Limit,
    scene: Scene,
    bay: Bay,
    lift: int,
    zone: str,
    side: Side,
    cov: float,
) -> Finding:
    what = zone.replace("_", " ").replace("toe board", "toe-board")
    return finding(
        rule,
        limit,
        defect="not_observed",
        location=[*bay.centre[:2], scene.deck_z(bay, lift)],
        bay=bay.id,
        lift=lift,
        measured=cov,
        limit=_EVIDENCE[zone],
        unit="fraction",
        message=(
            f"bay {bay.id} lift {lift}: points stand along {cov:.0%} of the {_side_name(side)} "
            f"where the {what} would be, but no {what} was resolved from them; check it in person"
        ),
    )


def _part_unseen(scene: Scene, bay: Bay, lift: int, side: Side, shown: float) -> bool:
    """Whether the part of a bay side that a component does not cover may not have been seen.

    ``shown`` is the fraction of the side the component covers. The side's frame coverage
    (``frame_outer`` or ``frame_ends``; ``frame`` where those are not measured) less ``shown``
    is, at worst, what was seen of the rest; at least half the rest must have been seen for
    the component to be called missing there.
    """
    if not scene.observed(bay, lift):
        return True
    zone = "frame_outer" if side == "outer" else "frame_ends"
    seen = scene.coverage(bay, lift, zone)
    if seen is None:
        seen = scene.coverage(bay, lift, "frame")
    if seen is None:
        return False  # truth or design: everything is known
    rest = 1.0 - min(shown, 1.0)
    return seen - min(shown, 1.0) < 0.5 * rest


def _where(bay: Bay, a: FloatArray, b: FloatArray, z: float) -> list[float]:
    m = (a + b) / 2
    return [float(m[0]), float(m[1]), z]


def _side_name(side: Side) -> str:
    return "outer side" if side == "outer" else "open end"


def _unseen(
    rule: Rule,
    limit: Limit,
    scene: Scene,
    bay: Bay,
    lift: int,
    what: str,
    sides: tuple[Side, ...] = (),
) -> Finding:
    cov = scene.coverage(bay, lift) or 0.0
    if sides and scene.observed(bay, lift):
        names = " and the ".join(sorted({_side_name(x) for x in sides}))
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
    return finding(
        rule,
        limit,
        defect="not_observed",
        location=[*bay.centre[:2], scene.deck_z(bay, lift)],
        bay=bay.id,
        lift=lift,
        measured=cov,
        limit=scene.min_coverage,
        unit="fraction",
        message=(
            f"bay {bay.id} lift {lift}: {what} not checked: the scan saw {cov:.0%} of the frame "
            f"there (at least {scene.min_coverage:.0%} needed); rescan or inspect it in person"
        ),
    )


# ------------------------------------------------------------------------------ platforms
@register
class PlatformPresent(Rule):
    id = "platform_present"
    title = "every working level of every bay has a platform (a stair bay is served by its stair)"
    defects = ("missing_platform", "not_observed")
    severity = Severity.CRITICAL

    def check(self, scene: Scene, limit: Limit) -> Iterator[Finding]:
        levels: dict[int, list[float]] = {}
        for b in scene.model.bays:
            for lf in b.lifts:
                levels.setdefault(lf.lift, []).append(lf.z)
        for bay in scene.model.bays:
            if bay.stair is not None:
                continue
            have = {lf.lift for lf in bay.lifts}
            for lift in sorted(set(levels) - have):
                z = float(np.median(levels[lift]))
                yield finding(
                    self,
                    limit,
                    defect="not_observed",
                    location=[*bay.centre[:2], z],
                    bay=bay.id,
                    lift=lift,
                    message=(
                        f"bay {bay.id} lift {lift}: no member of this level seen in the bay "
                        f"(other bays have it at {z:.2f} m); its platform, guardrails and "
                        "toe-boards were not checked: rescan or inspect it in person"
                    ),
                )
            for lf in bay.lifts:
                if lf.platform is not None and lf.platform in scene.model:
                    continue
                if not scene.observed(bay, lf.lift):
                    yield _unseen(self, limit, scene, bay, lf.lift, "the platform")
                    continue
                deck = scene.coverage(bay, lf.lift, "deck")
                if deck is not None and deck >= _DECK_EVIDENCE:
                    yield finding(
                        self,
                        limit,
                        defect="not_observed",
                        location=[*bay.centre[:2], lf.z],
                        bay=bay.id,
                        lift=lf.lift,
                        measured=deck,
                        limit=_DECK_EVIDENCE,
                        unit="fraction",
                        message=(
                            f"bay {bay.id} lift {lf.lift}: points cover {deck:.0%} of the deck "
                            "level but no platform was resolved from them; check it in person"
                        ),
                    )
                    continue
                yield finding(
                    self,
                    limit,
                    defect="missing_platform",
                    location=[*bay.centre[:2], lf.z],
                    bay=bay.id,
                    lift=lf.lift,
                    message=(
                        f"bay {bay.id} lift {lf.lift}: no platform at {lf.z:.2f} m, although "
                        "the frame around it was seen"
                    ),
                )


def _about(c: Component) -> dict[str, Any]:
    """The finding fields that say which component it is about: its bay, lift and id."""
    return {"bay": c.bay, "lift": c.lift, "components": (c.id,)}


def _platforms(scene: Scene) -> Iterator[tuple[Component, Board]]:
    for c in scene.of_kind(ComponentKind.PLATFORM):
        yield c, cast(Board, c.shape)


_DECK_SEEN = 0.8
"""A platform's outline is measured only where the scan saw this much of its bay's deck level: a
deck seen in part gives a lower bound of its width, and a false gap to the wall."""


def _outline_unseen(
    rule: Rule, limit: Limit, scene: Scene, c: Component, board: Board, what: str
) -> Finding | None:
    """A not-observed finding where the platform's bay deck was seen too little, else None."""
    bays = {b.id: b for b in scene.model.bays}
    if c.bay not in bays or c.lift is None:
        return None
    cov = scene.coverage(bays[c.bay], c.lift, "deck")
    if cov is None or cov >= _DECK_SEEN:
        return None
    return finding(
        rule,
        limit,
        defect="not_observed",
        location=board.centre,
        **_about(c),
        measured=cov,
        limit=_DECK_SEEN,
        unit="fraction",
        message=(
            f"platform {c.id}: {what} not checked: the scan saw {cov:.0%} of the deck level "
            f"(at least {_DECK_SEEN:.0%} needed to measure its outline)"
        ),
    )


@register
class PlatformTilt(Rule):
    id = "platform_tilt"
    title = "a platform is level: its slope is at most the limit"
    dimension = "angle"
    needs = frozenset({"max"})
    defects = ("tilted_platform",)
    severity = Severity.CRITICAL

    def check(self, scene: Scene, limit: Limit) -> Iterator[Finding]:
        top = cast(float, limit.max)
        for c, board in _platforms(scene):
            tilt = board.tilt_deg
            if tilt > top + scene.angle_tolerance_deg:
                yield finding(
                    self,
                    limit,
                    defect="tilted_platform",
                    location=board.centre,
                    **_about(c),
                    measured=tilt,
                    limit=top,
                    unit="deg",
                    message=f"platform {c.id} slopes {tilt:.1f}°; at most {top:.1f}° allowed",
                )


@register
class PlatformWidth(Rule):
    id = "platform_width"
    title = "a platform is at least the minimum width"
    dimension = "length"
    needs = frozenset({"min"})
    defects = ("narrow_platform",)

    def check(self, scene: Scene, limit: Limit) -> Iterator[Finding]:
        low = cast(float, limit.min)
        for c, board in _platforms(scene):
            width = min(board.length, board.width)
            if width < low - scene.length_tolerance:
                unseen = _outline_unseen(self, limit, scene, c, board, "its width")
                if unseen is not None:
                    yield unseen
                    continue
                yield finding(
                    self,
                    limit,
                    defect="narrow_platform",
                    location=board.centre,
                    **_about(c),
                    measured=width,
                    limit=low,
                    unit="m",
                    message=(
                        f"platform {c.id} is {width:.3f} m wide; at least {limit.show(low)} "
                        "required"
                    ),
                )


def _plank_gaps(board: Board) -> list[float]:
    """Gaps between neighbouring planks across the platform, metres."""
    if len(board.planks) < 2:
        return []
    e1 = board.corners[1, :2] - board.corners[0, :2]
    e2 = board.corners[3, :2] - board.corners[0, :2]
    across = e1 if np.linalg.norm(e1) < np.linalg.norm(e2) else e2
    u = across / np.linalg.norm(across)
    spans = sorted(
        (float((p.corners[:, :2] @ u).min()), float((p.corners[:, :2] @ u).max()))
        for p in board.planks
    )
    return [max(0.0, b[0] - a[1]) for a, b in itertools.pairwise(spans)]


@register
class DeckGap(Rule):
    id = "deck_gap"
    title = "a platform is fully decked: gaps between planks at most the limit"
    dimension = "length"
    needs = frozenset({"max"})
    defects = ("platform_gap",)

    def check(self, scene: Scene, limit: Limit) -> Iterator[Finding]:
        top = cast(float, limit.max)
        for c, board in _platforms(scene):
            gaps = _plank_gaps(board)
            gap = max(gaps) if gaps else c.attrs.get("max_gap")
            if gap is None or gap <= top + scene.length_tolerance:
                continue
            yield finding(
                self,
                limit,
                defect="platform_gap",
                location=board.centre,
                **_about(c),
                measured=float(gap),
                limit=top,
                unit="m",
                message=(
                    f"platform {c.id}: a {float(gap) * 1000:.0f} mm gap between planks; at most "
                    f"{limit.show(top)} allowed"
                ),
            )


@register
class WallGap(Rule):
    id = "wall_gap"
    title = "the gap between the platform and the building face is at most the limit"
    dimension = "length"
    needs = frozenset({"max"})
    defects = ("platform_gap",)

    def check(self, scene: Scene, limit: Limit) -> Iterator[Finding]:
        if scene.wall is None:
            return
        top = cast(float, limit.max)
        for c, board in _platforms(scene):
            gap = float((board.corners[:, :2] @ scene.outward).min() - scene.wall)
            if gap <= top + scene.length_tolerance:
                continue
            unseen = _outline_unseen(self, limit, scene, c, board, "its gap to the wall")
            if unseen is not None:
                yield unseen
                continue
            yield finding(
                self,
                limit,
                defect="platform_gap",
                location=board.centre,
                **_about(c),
                measured=gap,
                limit=top,
                unit="m",
                message=(
                    f"platform {c.id} stops {gap:.3f} m short of the building face; at most "
                    f"{limit.show(top)} allowed"
                ),
            )


# ------------------------------------------------------------------------------ bay sizes
@register
class BayLength(Rule):
    id = "bay_length"
    title = "a bay's length along the façade (upright spacing) is within the allowed sizes"
    dimension = "length"
    needs = frozenset({"max"})
    accepts = frozenset({"sizes", "tolerance"})
    defects = ("oversized_bay", "not_observed")

    def check(self, scene: Scene, limit: Limit) -> Iterator[Finding]:
        top = cast(float, limit.max)
        tol = limit.tolerance if limit.tolerance is not None else 0.05
        flagged: set[str] = set()
        for bay in scene.model.bays:
            if "" in bay.uprights:
                flagged.add(bay.id)
                yield _corner_unseen(self, limit, bay)
                continue
            length, _ = scene.bay_size(bay)
            long = length > top + scene.length_tolerance
            odd = bool(limit.sizes) and min(abs(length - x) for x in limit.sizes) > tol
            seen = _run_seen(scene, bay)
            if (long or odd) and seen is not None and seen < _RUN_SEEN:
                flagged.add(bay.id)
                yield finding(
                    self,
                    limit,
                    defect="not_observed",
                    location=[*bay.centre[:2], float(bay.corners[:, 2].mean())],
                    bay=bay.id,
                    measured=seen,
                    limit=_RUN_SEEN,
                    unit="fraction",
                    message=(
                        f"bay {bay.id} spans {length:.2f} m between the uprights seen, but its "
                        f"ledgers were seen along only {seen:.0%} of it: an upright between may "
                        "be hidden, so its size was not checked; inspect it in person"
                    ),
                )
                continue
            members = tuple(
                c.id
                for c in scene.of_kind(ComponentKind.LEDGER, ComponentKind.GUARDRAIL)
                if c.bay == bay.id and cast(Tube, c.shape).length > top + scene.length_tolerance
            )
            loc = [*bay.centre[:2], float(bay.corners[:, 2].mean())]
            if length > top + scene.length_tolerance:
                flagged.add(bay.id)
                yield finding(
                    self,
                    limit,
                    defect="oversized_bay",
                    location=loc,
                    bay=bay.id,
                    components=members,
                    measured=length,
                    limit=top,
                    unit="m",
                    message=(
                        f"bay {bay.id} is {length:.2f} m long; at most {limit.show(top)} allowed"
                    ),
                )
            elif limit.sizes and min(abs(length - s) for s in limit.sizes) > tol:
                flagged.add(bay.id)
                near = min(limit.sizes, key=lambda s: abs(length - s))
                yield finding(
                    self,
                    limit,
                    defect="oversized_bay",
                    location=loc,
                    bay=bay.id,
                    components=members,
                    measured=length,
                    limit=near,
                    unit="m",
                    message=(
                        f"bay {bay.id} is {length:.2f} m long, not one of the system's sizes "
                        f"(nearest {near:.2f} m); its members are not standard"
                    ),
                )
        for c in scene.of_kind(ComponentKind.LEDGER, ComponentKind.GUARDRAIL):
            tube = cast(Tube, c.shape)
            if c.bay in flagged or tube.length <= top + scene.length_tolerance:
                continue
            yield finding(
                self,
                limit,
                defect="oversized_bay",
                location=tube.centre,
                **_about(c),
                measured=tube.length,
                limit=top,
                unit="m",
                message=(
                    f"{c.kind.value} {c.id} is {tube.length:.2f} m long; no member longer than "
                    f"{limit.show(top)} belongs in this scaffold"
                ),
            )


_RUN_SEEN = 0.7
"""An oversized bay is claimed only where its outer edge was seen along this much of every lift:
a bay that spans a hidden upright looks long."""


def _run_seen(scene: Scene, bay: Bay) -> float | None:
    """The least coverage of the bay's outer edge over its lifts (None: not measured)."""
    got = [scene.coverage(bay, lf.lift, "frame_outer") for lf in bay.lifts]
    vals = [g for g in got if g is not None]
    return min(vals) if vals else None


def _corner_unseen(rule: Rule, limit: Limit, bay: Bay) -> Finding:
    k = bay.uprights.index("")
    corner = bay.corners[k]
    return finding(
        rule,
        limit,
        defect="not_observed",
        location=[float(corner[0]), float(corner[1]), float(bay.corners[:, 2].mean())],
        bay=bay.id,
        message=(
            f"bay {bay.id}: no upright seen at corner {k + 1} (see location) although the "
            "ledgers and transoms meet there; the upright is hidden or missing, so the bay's "
            "size was not checked: inspect it in person"
        ),
    )


@register
class BayWidth(Rule):
    id = "bay_width"
    title = "a bay's width across the façade (upright spacing) is at most the limit"
    dimension = "length"
    needs = frozenset({"max"})
    defects = ("oversized_bay",)

    def check(self, scene: Scene, limit: Limit) -> Iterator[Finding]:
        top = cast(float, limit.max)
        for bay in scene.model.bays:
            if "" in bay.uprights:
                continue  # bay_length reports the unseen corner
            _, width = scene.bay_size(bay)
            if width > top + scene.length_tolerance:
                yield finding(
                    self,
                    limit,
                    defect="oversized_bay",
                    location=[*bay.centre[:2], float(bay.corners[:, 2].mean())],
                    bay=bay.id,
                    measured=width,
                    limit=top,
                    unit="m",
                    message=f"bay {bay.id} is {width:.2f} m wide; at most {limit.show(top)}",
                )


@register
class LiftHeight(Rule):
    id = "lift_height"
    title = "the vertical spacing of ledgers (lift height) is at most the limit"
    dimension = "length"
    needs = frozenset({"max"})
    defects = ("oversized_bay",)

    def check(self, scene: Scene, limit: Limit) -> Iterator[Finding]:
        top = cast(float, limit.max)
        for bay in scene.model.bays:
            below = scene.ground_z
            for lf in sorted(bay.lifts, key=lambda x: x.z):
                height = lf.z - below
                if height > top + scene.length_tolerance:
                    yield finding(
                        self,
                        limit,
                        defect="oversized_bay",
                        location=[*bay.centre[:2], (lf.z + below) / 2],
                        bay=bay.id,
                        lift=lf.lift,
                        measured=height,
                        limit=top,
                        unit="m",
                        message=(
                            f"bay {bay.id} lift {lf.lift}: {height:.2f} m between ledger "
                            f"levels; at most {limit.show(top)}"
                        ),
                    )
                below = lf.z


# ------------------------------------------------------------------------------ side protection
@register
class GuardrailPresent(Rule):
    id = "guardrail_present"
    title = "every open side of every lift has a top rail and a mid rail"
    defects = ("missing_guardrail", "not_observed")
    severity = Severity.CRITICAL

    def check(self, scene: Scene, limit: Limit) -> Iterator[Finding]:
        for bay in scene.model.bays:
            for lf in bay.lifts:
                unseen: list[Side] = []
                for side, a, b in scene.sides[bay.id].open_sides():
                    top, mid = _top_and_mid(_rails(scene, bay, lf.lift, a, b))
                    if top is not None and mid is not None:
                        continue
                    partial = _rails(scene, bay, lf.lift, a, b, min_cover=0.05)
                    shown = min(
                        max(
                            (r.cover for r in partial if (r.height >= _TOP_RAIL_FROM) == is_top),
                            default=0.0,
                        )
                        for is_top, r in ((True, top), (False, mid))
                        if r is None
                    )
                    if _part_unseen(scene, bay, lf.lift, side, shown):
                        unseen.append(side)
                        continue
                    absent = [
                        (n, z)
                        for n, z, r in (
                            ("top rail", "top_rail", top),
                            ("mid rail", "mid_rail", mid),
                        )
                        if r is None
                    ]
                    hints = [(n, z, _stands_there(scene, bay, lf.lift, side, z)) for n, z in absent]
                    for _, z, cov in hints:
                        if cov is not None:
                            yield _unresolved(self, limit, scene, bay, lf.lift, z, side, cov)
                    lacking = " and ".join(n for n, _, cov in hints if cov is None)
                    if not lacking:
                        continue
                    have = [r.component.id for r in (top, mid) if r is not None]
                    deck = scene.deck_z(bay, lf.lift)
                    yield finding(
                        self,
                        limit,
                        defect="missing_guardrail",
                        location=_where(bay, a, b, deck + 0.75),
                        bay=bay.id,
                        lift=lf.lift,
                        components=tuple(have),
                        message=(
                            f"bay {bay.id} lift {lf.lift}: no {lacking} on the {_side_name(side)}"
                        ),
                    )
                if unseen:
                    yield _unseen(self, limit, scene, bay, lf.lift, "the guardrails", tuple(unseen))


class _RailHeight(Rule):
    """Shared body of the top and mid rail height rules."""

    which: int  # 0 top, 1 mid
    label: str

    def check(self, scene: Scene, limit: Limit) -> Iterator[Finding]:
        tol = scene.length_tolerance
        for bay in scene.model.bays:
            for lf in bay.lifts:
                if lf.platform is None:
                    continue  # no walking surface to measure from (a stair bay, a gone deck)
                for side, a, b in scene.sides[bay.id].open_sides():
                    rail = _top_and_mid(_rails(scene, bay, lf.lift, a, b))[self.which]
                    if rail is None:
                        continue
                    h = rail.height
                    low = limit.min if limit.min is not None and h < limit.min - tol else None
                    high = limit.max if limit.max is not None and h > limit.max + tol else None
                    bound = low if low is not None else high
                    if bound is None:
                        continue
                    word = "at least" if low is not None else "at most"
                    yield finding(
                        self,
                        limit,
                        defect="guardrail_height",
                        location=_where(bay, a, b, scene.deck_z(bay, lf.lift) + h),
                        bay=bay.id,
                        lift=lf.lift,
                        components=(rail.component.id,),
                        measured=h,
                        limit=bound,
                        unit="m",
                        message=(
                            f"bay {bay.id} lift {lf.lift}: {self.label} on the "
                            f"{_side_name(side)} {h:.2f} m above the deck; {word} "
                            f"{limit.show(bound)} required"
                        ),
                    )


@register
class TopRailHeight(_RailHeight):
    id = "top_rail_height"
    title = "the top rail (its top edge) is within the allowed height above the deck"
    dimension = "length"
    accepts = frozenset({"min", "max"})
    defects = ("guardrail_height",)
    which = 0
    label = "top rail"


@register
class MidRailHeight(_RailHeight):
    id = "mid_rail_height"
    title = "the mid rail (its top edge) is within the allowed height above the deck"
    dimension = "length"
    accepts = frozenset({"min", "max"})
    defects = ("guardrail_height",)
    which = 1
    label = "mid rail"


@register
class SideGap(Rule):
    id = "side_gap"
    title = "no clear gap in the side protection (deck or toe-board to mid rail to top rail) "
    "is wider than the limit"
    dimension = "length"
    needs = frozenset({"max"})
    defects = ("guardrail_height",)

    def check(self, scene: Scene, limit: Limit) -> Iterator[Finding]:
        top_gap = cast(float, limit.max)
        for bay in scene.model.bays:
            for lf in bay.lifts:
                if lf.platform is None:
                    continue  # no walking surface to measure from (a stair bay, a gone deck)
                deck = scene.deck_z(bay, lf.lift)
                for side, a, b in scene.sides[bay.id].open_sides():
                    top, mid = _top_and_mid(_rails(scene, bay, lf.lift, a, b))
                    if top is None or mid is None:
                        continue  # guardrail_present reports it
                    toes = _toe_boards(scene, bay, lf.lift, a, b)
                    base = max((float(t.corners[:, 2].max()) - deck for t, _ in toes), default=0.0)
                    gaps = [
                        mid.height - mid.diameter - base,
                        top.height - top.diameter - mid.height,
                    ]
                    if not toes and _stands_there(scene, bay, lf.lift, side, "toe_board"):
                        gaps[0] = 0.0  # a toe-board may stand there unresolved: base unknown
                    gap = max(gaps)
                    if gap <= top_gap + scene.length_tolerance:
                        continue
                    where = "below the mid rail" if gaps[0] >= gaps[1] else "between the rails"
                    yield finding(
                        self,
                        limit,
                        defect="guardrail_height",
                        location=_where(bay, a, b, deck + mid.height),
                        bay=bay.id,
                        lift=lf.lift,
                        components=(top.component.id, mid.component.id),
                        measured=gap,
                        limit=top_gap,
                        unit="m",
                        message=(
                            f"bay {bay.id} lift {lf.lift}: a {gap:.2f} m gap {where} on the "
                            f"{_side_name(side)}; at most {limit.show(top_gap)} allowed"
                        ),
                    )


@register
class ToeBoardPresent(Rule):
    id = "toe_board_present"
    title = "every open side of a working platform has a toe-board"
    defects = ("missing_toe_board", "not_observed")
    severity = Severity.CRITICAL

    def check(self, scene: Scene, limit: Limit) -> Iterator[Finding]:
        for bay in scene.model.bays:
            if bay.stair is not None:
                continue
            for lf in bay.lifts:
                unseen: list[Side] = []
                for side, a, b in scene.sides[bay.id].open_sides():
                    if _toe_boards(scene, bay, lf.lift, a, b):
                        continue
                    shown = sum(
                        c for _, c in _toe_boards(scene, bay, lf.lift, a, b, min_cover=0.05)
                    )
                    if _part_unseen(scene, bay, lf.lift, side, shown):
                        unseen.append(side)
                        continue
                    cov = _stands_there(scene, bay, lf.lift, side, "toe_board")
                    if cov is not None:
                        yield _unresolved(self, limit, scene, bay, lf.lift, "toe_board", side, cov)
                        continue
                    yield finding(
                        self,
                        limit,
                        defect="missing_toe_board",
                        location=_where(bay, a, b, scene.deck_z(bay, lf.lift)),
                        bay=bay.id,
                        lift=lf.lift,
                        message=f"bay {bay.id} lift {lf.lift}: no toe-board on the "
                        f"{_side_name(side)}",
                    )
                if unseen:
                    yield _unseen(self, limit, scene, bay, lf.lift, "the toe-boards", tuple(unseen))


@register
class ToeBoardHeight(Rule):
    id = "toe_board_height"
    title = "a toe-board's top edge is at least the minimum height above the deck"
    dimension = "length"
    needs = frozenset({"min"})
    defects = ("toe_board_height",)

    def check(self, scene: Scene, limit: Limit) -> Iterator[Finding]:
        low = cast(float, limit.min)
        for c in scene.of_kind(ComponentKind.TOE_BOARD):
            board = cast(Board, c.shape)
            bay = scene.model.bay(c.bay) if c.bay in {b.id for b in scene.model.bays} else None
            deck = float(board.corners[:, 2].min())
            if bay is not None and c.lift is not None and c.lift in {lf.lift for lf in bay.lifts}:
                deck = scene.deck_z(bay, c.lift)
            h = float(board.corners[:, 2].max()) - deck
            if h >= low - scene.length_tolerance:
                continue
            yield finding(
                self,
                limit,
                defect="toe_board_height",
                location=board.centre,
                **_about(c),
                measured=h,
                limit=low,
                unit="m",
                message=(
                    f"toe-board {c.id} rises {h * 1000:.0f} mm above the deck; at least "
                    f"{limit.show(low)} required"
                ),
            )


# ------------------------------------------------------------------------------ frame
def _owners(scene: Scene, c: Component, point: FloatArray) -> tuple[str, ...]:
    """The bays an upright stands in: those listing it, else those whose corner it is."""
    listed = tuple(b.id for b in scene.model.bays if c.id in b.uprights)
    if listed:
        return listed
    return tuple(
        b.id
        for b in scene.model.bays
        if float(np.linalg.norm(b.corners[:, :2] - point[:2], axis=1).min()) < 0.3
    )


@register
class UprightPlumb(Rule):
    id = "upright_plumb"
    title = "an upright is plumb: it leans at most the limit from the vertical"
    dimension = "angle"
    needs = frozenset({"max"})
    defects = ("upright_out_of_plumb",)

    def check(self, scene: Scene, limit: Limit) -> Iterator[Finding]:
        top = cast(float, limit.max)
        for c in scene.of_kind(ComponentKind.UPRIGHT):
            tube = cast(Tube, c.shape)
            if tube.length < _MIN_PLUMB_LENGTH:
                continue
            tilt = tube.tilt_deg
            if tilt <= top + scene.angle_tolerance_deg:
                continue
            lean_mm = 1000 * np.tan(np.radians(tilt))
            low = tube.start if tube.start[2] < tube.end[2] else tube.end
            owners = _owners(scene, c, low)
            yield finding(
                self,
                limit,
                defect="upright_out_of_plumb",
                location=tube.centre,
                bay=next(iter(owners), None),
                bays=owners,
                components=(c.id,),
                measured=tilt,
                limit=top,
                unit="deg",
                message=(
                    f"upright {c.id} leans {tilt:.1f}° ({lean_mm:.0f} mm per metre); at most "
                    f"{top:.1f}° allowed"
                ),
            )


@register
class Bracing(Rule):
    id = "bracing"
    title = "every lift has a brace at least every N bays along the façade"
    dimension = "count"
    needs = frozenset({"value"})
    defects = ("missing_brace", "not_observed")

    def check(self, scene: Scene, limit: Limit) -> Iterator[Finding]:
        every = max(1, round(cast(float, limit.value)))
        bays = [scene.model.bay(i) for i in scene.order]
        braced: set[tuple[str, int]] = set()
        for c in scene.of_kind(ComponentKind.BRACE):
            mid = cast(Tube, c.shape).centre
            bay = scene.bay_of_point(mid, margin=0.2)
            if bay is None:
                continue
            lift = scene.lift_of_height(bay, float(mid[2]))
            if lift is not None:
                braced.add((bay.id, lift))
        lifts = sorted({lf.lift for b in bays for lf in b.lifts})
        for lift in lifts:
            run: list[Bay] = []
            for bay in [*bays, None]:
                has = bay is not None and (
                    (bay.id, lift) in braced or lift not in {lf.lift for lf in bay.lifts}
                )
                if bay is not None and not has:
                    run.append(bay)
                    continue
                if len(run) >= min(every, len(bays)):
                    yield self._gap(scene, limit, run, lift, every)
                run = []

    def _gap(self, scene: Scene, limit: Limit, run: list[Bay], lift: int, every: int) -> Finding:
        mid = run[len(run) // 2]
        z = float(np.mean([next(lf.z for lf in b.lifts if lf.lift == lift) for b in run]))
        names = run[0].id if len(run) == 1 else f"{run[0].id}–{run[-1].id}"
        unseen = [b.id for b in run if not scene.observed(b, lift)]
        loc = [*np.mean([b.centre[:2] for b in run], axis=0), z - 1.0]
        if unseen:
            return finding(
                self,
                limit,
                defect="not_observed",
                location=loc,
                bay=mid.id,
                bays=tuple(b.id for b in run),
                lift=lift,
                message=(
                    f"bays {names} lift {lift}: no brace seen, but the scan did not cover "
                    f"{', '.join(unseen)}; bracing not checked there"
                ),
            )
        return finding(
            self,
            limit,
            defect="missing_brace",
            location=loc,
            bay=mid.id,
            bays=tuple(b.id for b in run),
            lift=lift,
            measured=float(len(run)),
            limit=float(every),
            unit="bays",
            message=(
                f"bays {names} lift {lift}: {len(run)} bays in a row without a brace; at least "
                f"one every {every} bays required"
            ),
        )


# ------------------------------------------------------------------------------ stairs, access
def _runs(positions: list[int]) -> list[list[int]]:
    """Consecutive runs of sorted integers: [1, 2, 5] -> [[1, 2], [5]]."""
    runs: list[list[int]] = []
    for i in positions:
        if runs and i == runs[-1][-1] + 1:
            runs[-1].append(i)
        else:
            runs.append([i])
    return runs


_TREAD_SEEN = 20
"""Points a tread next to an empty one must show for the empty one to count as gone."""


@register
class StairRise(Rule):
    """A tread gone between two well-seen treads makes one riser twice as high: uneven.

    Gone means its window holds (almost) no point while the treads above and below show at
    least ``_TREAD_SEEN`` each. A tread not confirmed otherwise (a few points off its line,
    the foot or head of a flight hidden by the flight below or a landing) is ``not_observed``.
    """

    id = "stair_rise"
    title = "a stair flight's risers are uniform (no tread missing)"
    dimension = "length"
    needs = frozenset({"max"})
    defects = ("uneven_stair", "not_observed")

    def check(self, scene: Scene, limit: Limit) -> Iterator[Finding]:
        top = cast(float, limit.max)
        for c in scene.of_kind(ComponentKind.STAIR):
            stair = cast(Stair, c.shape)
            gone = sorted(int(i) for i in c.attrs.get("missing_treads", ()))
            if not gone:
                continue
            empty = {int(i) for i in c.attrs.get("empty_treads", ())}
            counts = [int(v) for v in c.attrs.get("tread_points", ())]

            shown = {i + 1 for i, n in enumerate(counts) if n >= _TREAD_SEEN and i + 1 not in gone}
            uneven = [i for i in gone if i in empty and {i - 1, i + 1} <= shown]
            unclear = [i for i in gone if i not in uneven]
            where = stair.corners.mean(axis=0)
            if uneven and stair.rise > top + scene.length_tolerance:
                yield finding(
                    self,
                    limit,
                    defect="uneven_stair",
                    location=where,
                    **_about(c),
                    measured=2 * stair.rise,
                    limit=stair.rise + top,
                    unit="m",
                    message=(
                        f"stair {c.id}: tread{'s' if len(uneven) > 1 else ''} "
                        f"{', '.join(map(str, uneven))} gone between seen treads, so a riser "
                        f"is {2 * stair.rise:.2f} m against {stair.rise:.2f} m; risers must "
                        f"agree within {limit.show(top)}"
                    ),
                )
            if unclear:
                yield finding(
                    self,
                    limit,
                    defect="not_observed",
                    location=where,
                    **_about(c),
                    message=(
                        f"stair {c.id}: tread{'s' if len(unclear) > 1 else ''} "
                        f"{', '.join(map(str, unclear))} of {stair.n_steps} not made out (hidden, "
                        "partly seen or missing); check the flight in person"
                    ),
                )


@register
class Access(Rule):
    id = "access"
    title = "a stair reaches every working level"
    defects = ("no_access", "not_observed")

    def check(self, scene: Scene, limit: Limit) -> Iterator[Finding]:
        bays = scene.model.bays
        if not bays:
            return
        reached: set[int] = set()
        for c in scene.of_kind(ComponentKind.STAIR):
            if c.lift is not None:
                reached.add(int(c.lift))
        lifts = sorted({lf.lift for b in bays for lf in b.lifts if lf.platform is not None})
        for lift in lifts:
            if lift in reached:
                continue
            at = [b for b in bays if lift in {lf.lift for lf in b.lifts}]
            z = float(np.mean([next(lf.z for lf in b.lifts if lf.lift == lift) for b in at]))
            loc = [*np.mean([b.centre[:2] for b in at], axis=0), z]
            unseen = [b.id for b in at if not scene.observed(b, lift)]
            if unseen:
                yield finding(
                    self,
                    limit,
                    defect="not_observed",
                    location=loc,
                    lift=lift,
                    message=(
                        f"lift {lift}: no stair found to it, but the scan did not cover "
                        f"{', '.join(unseen)}, where one may be; access not checked"
                    ),
                )
                continue
            yield finding(
                self,
                limit,
                defect="no_access",
                location=loc,
                lift=lift,
                message=(
                    f"lift {lift}: no stair reaches it (ladders are not detected: check that "
                    "one serves this level)"
                ),
            )
