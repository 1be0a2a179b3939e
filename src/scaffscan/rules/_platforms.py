"""Platforms: every working level decked, level, wide enough, no gap between planks or to the
wall.

A platform's outline (its width, its gap to the wall) is measured only where the scan saw
enough of its bay's deck level (``CheckParams.deck_seen``); a deck level with points but no
platform resolved from them is ``not_observed``, not missing.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator
from typing import cast

import numpy as np

from scaffscan.model import Board, Component, ComponentKind, Finding, Severity
from scaffscan.rules._base import Rule, Scene, about, finding, register
from scaffscan.rules._evidence import behind_sheeting, not_checked, stair_doubt, unseen_finding
from scaffscan.rules._limit import Limit

__all__ = ["DeckGap", "PlatformPresent", "PlatformTilt", "PlatformWidth", "WallGap"]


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
                    yield unseen_finding(self, limit, scene, bay, lf.lift, "the platform")
                    continue
                if behind_sheeting(scene, bay, lf.lift):
                    yield not_checked(
                        self,
                        limit,
                        bay,
                        lf.lift,
                        lf.z,
                        "the platform not checked: sheeting hides the bay's outer side at the "
                        "deck; inspect it in person",
                    )
                    continue
                doubt = stair_doubt(scene, bay.id)
                if doubt is not None:  # a stair bay, perhaps: its stair serves it, not a deck
                    yield not_checked(
                        self,
                        limit,
                        bay,
                        lf.lift,
                        lf.z,
                        f"no platform, but points in the bay fall like a stair's "
                        f"({doubt['n_treads_seen']} of {doubt['n_steps']} treads made out); "
                        "not checked: rescan or inspect it in person",
                    )
                    continue
                deck = scene.coverage(bay, lf.lift, "deck")
                if deck is not None and deck >= scene.params.deck_evidence:
                    yield finding(
                        self,
                        limit,
                        defect="not_observed",
                        location=[*bay.centre[:2], lf.z],
                        bay=bay.id,
                        lift=lf.lift,
                        measured=deck,
                        limit=scene.params.deck_evidence,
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


def _platforms(scene: Scene) -> Iterator[tuple[Component, Board]]:
    """Every platform of the scene with its board."""
    for c in scene.of_kind(ComponentKind.PLATFORM):
        yield c, cast(Board, c.shape)


def _outline_unseen(
    rule: Rule, limit: Limit, scene: Scene, c: Component, board: Board, what: str
) -> Finding | None:
    """A not-observed finding where the platform's bay deck was seen too little, else None."""
    bays = {b.id: b for b in scene.model.bays}
    if c.bay not in bays or c.lift is None:
        return None
    cov = scene.coverage(bays[c.bay], c.lift, "deck")
    if cov is None or cov >= scene.params.deck_seen:
        return None
    return finding(
        rule,
        limit,
        defect="not_observed",
        location=board.centre,
        **about(c),
        measured=cov,
        limit=scene.params.deck_seen,
        unit="fraction",
        message=(
            f"platform {c.id}: {what} not checked: the scan saw {cov:.0%} of the deck level "
            f"(at least {scene.params.deck_seen:.0%} needed to measure its outline)"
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
            tilt = scene.from_vertical_deg(board.normal)
            if tilt > top + scene.angle_tolerance_deg:
                yield finding(
                    self,
                    limit,
                    defect="tilted_platform",
                    location=board.centre,
                    **about(c),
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
                    **about(c),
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
                **about(c),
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
        to_g = scene.to_gravity()  # the wall stands plumb: the gap is level, against gravity
        for c, board in _platforms(scene):
            corners = board.corners @ to_g.T
            gap = float((corners[:, :2] @ scene.outward).min() - scene.wall)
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
                **about(c),
                measured=gap,
                limit=top,
                unit="m",
                message=(
                    f"platform {c.id} stops {gap:.3f} m short of the building face; at most "
                    f"{limit.show(top)} allowed"
                ),
            )
