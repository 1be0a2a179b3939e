"""Side protection: guardrails (top and mid rail, their heights, the gaps between them) and
toe-boards on every open side of every lift.

An open side is one that is not the inner (building) side and that no neighbouring bay shares.
A rail or toe-board not found there is *missing* only where enough of the side was seen; where
points stand at its height but none was resolved from them, it is ``not_observed``.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import cast

from scaffscan.model import Bay, Board, ComponentKind, Finding, Severity
from scaffscan.rules._base import Rule, Scene, Side, about, finding, register
from scaffscan.rules._evidence import (
    part_unseen,
    stair_doubt,
    stands_there,
    unresolved_finding,
    unseen_finding,
)
from scaffscan.rules._limit import Limit
from scaffscan.rules._sides import (
    rails_along,
    side_name,
    side_point,
    toe_boards_along,
    top_and_mid,
)
from scaffscan.typing import FloatArray

__all__ = [
    "GuardrailPresent",
    "MidRailHeight",
    "SideGap",
    "ToeBoardHeight",
    "ToeBoardPresent",
    "TopRailHeight",
]

_GUARDRAIL_MARK = 0.75
"""A missing-guardrail finding sits this high above the deck, at the middle of its side: between
where a mid and a top rail would be, metres (a place to look, not a threshold)."""


def _goes_on(
    rule: Rule,
    limit: Limit,
    bay: Bay,
    lift: int,
    side: Side,
    a: FloatArray,
    b: FloatArray,
    z: float,
    what: str,
) -> Finding:
    """The not-observed finding for ``what`` not found on an open side beyond which the
    scaffold goes on in a part that was not modelled (:meth:`Scene.goes_on`): that part may
    carry it, or join this bay's deck there."""
    return finding(
        rule,
        limit,
        defect="not_observed",
        location=side_point(bay, a, b, z),
        bay=bay.id,
        lift=lift,
        message=(
            f"bay {bay.id} lift {lift}: no {what} found on the {side_name(side)}, but "
            "uprights seen beyond it belong to a part of the scaffold that was not modelled; "
            "not checked there: inspect it in person"
        ),
    )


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
                    top, mid = top_and_mid(rails_along(scene, bay, lf.lift, a, b), scene.params)
                    if top is not None and mid is not None:
                        continue
                    partial = rails_along(
                        scene, bay, lf.lift, a, b, min_cover=scene.params.partial_cover
                    )
                    shown = min(
                        max(
                            (
                                r.cover
                                for r in partial
                                if (r.height >= scene.params.top_rail_from) == is_top
                            ),
                            default=0.0,
                        )
                        for is_top, r in ((True, top), (False, mid))
                        if r is None
                    )
                    if part_unseen(scene, bay, lf.lift, side, shown, edge=(a, b)):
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
                    hints = [(n, z, stands_there(scene, bay, lf.lift, side, z)) for n, z in absent]
                    for _, z, cov in hints:
                        if cov is not None:
                            yield unresolved_finding(self, limit, scene, bay, lf.lift, z, side, cov)
                    lacking = " and ".join(n for n, _, cov in hints if cov is None)
                    if not lacking:
                        continue
                    have = [r.component.id for r in (top, mid) if r is not None]
                    deck = scene.deck_z(bay, lf.lift)
                    if scene.goes_on(bay, a, b):
                        mark = deck + _GUARDRAIL_MARK
                        yield _goes_on(self, limit, bay, lf.lift, side, a, b, mark, lacking)
                        continue
                    yield finding(
                        self,
                        limit,
                        defect="missing_guardrail",
                        location=side_point(bay, a, b, deck + _GUARDRAIL_MARK),
                        bay=bay.id,
                        lift=lf.lift,
                        components=tuple(have),
                        message=(
                            f"bay {bay.id} lift {lf.lift}: no {lacking} on the {side_name(side)}"
                        ),
                    )
                if unseen:
                    yield unseen_finding(
                        self, limit, scene, bay, lf.lift, "the guardrails", tuple(unseen)
                    )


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
                    rail = top_and_mid(rails_along(scene, bay, lf.lift, a, b), scene.params)[
                        self.which
                    ]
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
                        location=side_point(bay, a, b, scene.deck_z(bay, lf.lift) + h),
                        bay=bay.id,
                        lift=lf.lift,
                        components=(rail.component.id,),
                        measured=h,
                        limit=bound,
                        unit="m",
                        message=(
                            f"bay {bay.id} lift {lf.lift}: {self.label} on the "
                            f"{side_name(side)} {h:.2f} m above the deck; {word} "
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
                    top, mid = top_and_mid(rails_along(scene, bay, lf.lift, a, b), scene.params)
                    if top is None or mid is None:
                        continue  # guardrail_present reports it
                    toes = toe_boards_along(scene, bay, lf.lift, a, b)
                    base = max((float(t.corners[:, 2].max()) - deck for t, _ in toes), default=0.0)
                    gaps = [
                        mid.height - mid.diameter - base,
                        top.height - top.diameter - mid.height,
                    ]
                    if not toes and stands_there(scene, bay, lf.lift, side, "toe_board"):
                        gaps[0] = 0.0  # a toe-board may stand there unresolved: base unknown
                    gap = max(gaps)
                    if gap <= top_gap + scene.length_tolerance:
                        continue
                    where = "below the mid rail" if gaps[0] >= gaps[1] else "between the rails"
                    yield finding(
                        self,
                        limit,
                        defect="guardrail_height",
                        location=side_point(bay, a, b, deck + mid.height),
                        bay=bay.id,
                        lift=lf.lift,
                        components=(top.component.id, mid.component.id),
                        measured=gap,
                        limit=top_gap,
                        unit="m",
                        message=(
                            f"bay {bay.id} lift {lf.lift}: a {gap:.2f} m gap {where} on the "
                            f"{side_name(side)}; at most {limit.show(top_gap)} allowed"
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
                    if toe_boards_along(scene, bay, lf.lift, a, b):
                        continue
                    shown = sum(
                        c
                        for _, c in toe_boards_along(
                            scene, bay, lf.lift, a, b, min_cover=scene.params.partial_cover
                        )
                    )
                    if part_unseen(scene, bay, lf.lift, side, shown, edge=(a, b)):
                        unseen.append(side)
                        continue
                    cov = stands_there(scene, bay, lf.lift, side, "toe_board")
                    if cov is not None:
                        yield unresolved_finding(
                            self, limit, scene, bay, lf.lift, "toe_board", side, cov
                        )
                        continue
                    doubt = stair_doubt(scene, bay.id)
                    if doubt is not None:  # a stair bay, perhaps: it needs no toe-board
                        yield finding(
                            self,
                            limit,
                            defect="not_observed",
                            location=side_point(bay, a, b, scene.deck_z(bay, lf.lift)),
                            bay=bay.id,
                            lift=lf.lift,
                            message=f"bay {bay.id} lift {lf.lift}: no toe-board on the "
                            f"{side_name(side)}, but points in the bay fall like a stair's "
                            f"({doubt['n_treads_seen']} of {doubt['n_steps']} treads made out), "
                            "which needs none; not checked: rescan or inspect it in person",
                        )
                        continue
                    if scene.goes_on(bay, a, b):
                        deck = scene.deck_z(bay, lf.lift)
                        yield _goes_on(self, limit, bay, lf.lift, side, a, b, deck, "toe-board")
                        continue
                    yield finding(
                        self,
                        limit,
                        defect="missing_toe_board",
                        location=side_point(bay, a, b, scene.deck_z(bay, lf.lift)),
                        bay=bay.id,
                        lift=lf.lift,
                        message=f"bay {bay.id} lift {lf.lift}: no toe-board on the "
                        f"{side_name(side)}",
                    )
                if unseen:
                    yield unseen_finding(
                        self, limit, scene, bay, lf.lift, "the toe-boards", tuple(unseen)
                    )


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
                **about(c),
                measured=h,
                limit=low,
                unit="m",
                message=(
                    f"toe-board {c.id} rises {h * 1000:.0f} mm above the deck; at least "
                    f"{limit.show(low)} required"
                ),
            )
