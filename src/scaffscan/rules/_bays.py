"""Bay sizes: a bay's length along the façade, its width across it, and its lift heights.

A bay that looks too long may span an upright the scan did not show: its size is claimed only
where its outer edge was seen along most of every lift (``CheckParams.run_seen``), and a bay
with a corner where no upright was seen is ``not_observed``.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import cast

from scaffscan.model import Bay, ComponentKind, Finding, Tube
from scaffscan.rules._base import Rule, Scene, about, finding, register
from scaffscan.rules._limit import Limit

__all__ = ["BayLength", "BayWidth", "LiftHeight"]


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
        tol = limit.tolerance if limit.tolerance is not None else scene.params.size_tolerance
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
            if (long or odd) and seen is not None and seen < scene.params.run_seen:
                flagged.add(bay.id)
                yield finding(
                    self,
                    limit,
                    defect="not_observed",
                    location=[*bay.centre[:2], float(bay.corners[:, 2].mean())],
                    bay=bay.id,
                    measured=seen,
                    limit=scene.params.run_seen,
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
        yield from self._long_members(scene, limit, flagged)

    def _long_members(self, scene: Scene, limit: Limit, flagged: set[str]) -> Iterator[Finding]:
        """Ledgers and guardrails longer than the limit, outside the bays already reported."""
        top = cast(float, limit.max)
        for c in scene.of_kind(ComponentKind.LEDGER, ComponentKind.GUARDRAIL):
            tube = cast(Tube, c.shape)
            if c.bay in flagged or tube.length <= top + scene.length_tolerance:
                continue
            yield finding(
                self,
                limit,
                defect="oversized_bay",
                location=tube.centre,
                **about(c),
                measured=tube.length,
                limit=top,
                unit="m",
                message=(
                    f"{c.kind.value} {c.id} is {tube.length:.2f} m long; no member longer than "
                    f"{limit.show(top)} belongs in this scaffold"
                ),
            )


def _run_seen(scene: Scene, bay: Bay) -> float | None:
    """The least coverage of the bay's outer edge over its lifts (None: not measured)."""
    got = [scene.coverage(bay, lf.lift, "frame_outer") for lf in bay.lifts]
    vals = [g for g in got if g is not None]
    return min(vals) if vals else None


def _corner_unseen(rule: Rule, limit: Limit, bay: Bay) -> Finding:
    """The not-observed finding for a bay with a corner where no upright was seen."""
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
