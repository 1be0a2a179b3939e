"""The frame: uprights plumb, and a brace in every lift at least every few bays.

Uprights too short to give their angle well are not checked for plumb
(``CheckParams.min_plumb_length``); a run of unbraced bays of which the scan did not cover one
is ``not_observed``.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import cast

import numpy as np

from scaffscan.model import Bay, Component, ComponentKind, Finding, Tube
from scaffscan.rules._base import Rule, Scene, finding, register
from scaffscan.rules._evidence import behind_sheeting
from scaffscan.rules._limit import Limit
from scaffscan.typing import FloatArray

__all__ = ["Bracing", "UprightPlumb"]

_BRACE_MARK = 1.0
"""A missing-brace finding sits this far below the lift's level, in the storey where the brace
would be, metres (a place to look, not a threshold)."""


def _owners(scene: Scene, c: Component, point: FloatArray) -> tuple[str, ...]:
    """The bays an upright stands in: those listing it, else those whose corner it is."""
    listed = tuple(b.id for b in scene.model.bays if c.id in b.uprights)
    if listed:
        return listed
    return tuple(
        b.id
        for b in scene.model.bays
        if float(np.linalg.norm(b.corners[:, :2] - point[:2], axis=1).min())
        < scene.params.corner_reach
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
            if tube.length < scene.params.min_plumb_length:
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
            bay = scene.bay_of_point(mid, margin=scene.params.brace_margin)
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
        """The finding for a run of bays without a brace in a lift (not observed where the scan
        did not cover one of them, or sheeting hides its outer face, where braces stand)."""
        mid = run[len(run) // 2]
        z = float(np.mean([next(lf.z for lf in b.lifts if lf.lift == lift) for b in run]))
        names = run[0].id if len(run) == 1 else f"{run[0].id}–{run[-1].id}"
        unseen = [
            b.id for b in run if not scene.observed(b, lift) or behind_sheeting(scene, b, lift)
        ]
        loc = [*np.mean([b.centre[:2] for b in run], axis=0), z - _BRACE_MARK]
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
