"""The frame: uprights plumb, the scaffold not leaning as a whole, and a brace in every lift
at least every few bays.

Every angle is measured against the levelled frame's vertical: the input cloud's gravity unless
levelling found the cloud itself tilted (see ``scaffscan.detect.level_cloud``), so ground that
slopes under a plumb scaffold makes no finding. Uprights too short to give their angle well are
not checked for plumb (``CheckParams.min_plumb_length``). Where most uprights lean together
(:func:`frame_lean`), the scaffold leans as a whole: one ``scaffold_lean`` finding, not one per
upright; and where that common lean is itself past the plumb limit, each upright's plumb is
measured from the common direction (its own lean within the frame: a bent or loose upright),
since against gravity every upright would repeat the frame's lean. A run of unbraced bays of
which the scan did not cover one is ``not_observed``.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from typing import cast

import numpy as np

from scaffscan.model import Bay, Component, ComponentKind, Finding, Severity, Tube
from scaffscan.rules._base import Rule, Scene, finding, register
from scaffscan.rules._evidence import behind_sheeting
from scaffscan.rules._limit import Limit
from scaffscan.typing import FloatArray

__all__ = [
    "BaseJackExtension",
    "Bracing",
    "FrameLean",
    "ScaffoldLean",
    "UprightPlumb",
    "frame_lean",
]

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


@dataclass(frozen=True)
class FrameLean:
    """The uprights' common lean: ``vector`` (2,) the mean horizontal run per unit rise of the
    uprights that lean together (``components``), ``angle_deg`` its angle from the vertical,
    ``tolerance_deg`` what the measurement cannot tell, ``n_checked`` the uprights measured.
    ``vector`` is taken in gravity's frame; ``to_model`` (3, 3) turns that frame into the
    model's (the identity where the model's z is gravity)."""

    to_model: FloatArray
    vector: FloatArray
    angle_deg: float
    tolerance_deg: float
    components: tuple[str, ...]
    n_checked: int

    def direction(self) -> FloatArray:
        """Unit (3,) direction of the common lean (up), in the model's frame."""
        d = self.to_model @ np.array([*self.vector, 1.0])
        out: FloatArray = d / np.linalg.norm(d)
        return out


def _lean_of(tube: Tube, to_gravity: FloatArray) -> FloatArray:
    """A tube's horizontal run per unit rise (2,), taken upwards, against gravity (its axis
    turned by ``to_gravity`` (3, 3), which takes the vertical onto +z)."""
    d = to_gravity @ (tube.end - tube.start)
    if d[2] < 0:
        d = -d
    out: FloatArray = d[:2] / max(float(d[2]), 1e-9)
    return out


def frame_lean(scene: Scene) -> FrameLean | None:
    """The common lean of the uprights that lean together (see ``CheckParams.lean_*``); None
    where too few uprights are measured or too few of them agree."""
    prm = scene.params
    ups = [
        c
        for c in scene.of_kind(ComponentKind.UPRIGHT)
        if cast(Tube, c.shape).length >= prm.min_plumb_length
    ]
    if len(ups) < prm.lean_min_uprights:
        return None
    to_g = scene.to_gravity()
    v = np.array([_lean_of(cast(Tube, c.shape), to_g) for c in ups])
    med = np.median(v, axis=0)
    agree = np.linalg.norm(v - med, axis=1) <= np.tan(np.radians(prm.lean_agree_deg))
    k = int(agree.sum())
    if k < prm.lean_min_uprights or k < prm.lean_share * len(ups):
        return None
    mean = v[agree].mean(axis=0)
    tol = max(scene.angle_tolerance_deg / np.sqrt(k), prm.lean_tolerance_min_deg)
    return FrameLean(
        to_model=to_g.T,
        vector=mean,
        angle_deg=float(np.degrees(np.arctan(np.linalg.norm(mean)))),
        tolerance_deg=float(tol),
        components=tuple(c.id for c, a in zip(ups, agree, strict=True) if a),
        n_checked=len(ups),
    )


def _towards(scene: Scene, vector: FloatArray) -> str:
    """Where a lean's tops move, in the façade's words."""
    v = vector / max(float(np.linalg.norm(vector)), 1e-12)
    out = float(v @ scene.outward)
    along = float(v @ scene.along())
    if abs(out) >= abs(along):
        return "away from the wall" if out > 0 else "towards the wall"
    return "along the façade (+x)" if along > 0 else "along the façade (-x)"


@register
class UprightPlumb(Rule):
    id = "upright_plumb"
    title = "an upright is plumb: it leans at most the limit from the vertical"
    dimension = "angle"
    needs = frozenset({"max"})
    defects = ("upright_out_of_plumb",)

    def check(self, scene: Scene, limit: Limit) -> Iterator[Finding]:
        top = cast(float, limit.max)
        lean = frame_lean(scene)
        # the frame leans past the plumb limit as a whole (scaffold_lean says so once): each
        # upright is measured from the frame's common direction, not from the vertical
        frame = lean if lean is not None and lean.angle_deg > top + lean.tolerance_deg else None
        for c in scene.of_kind(ComponentKind.UPRIGHT):
            tube = cast(Tube, c.shape)
            if tube.length < scene.params.min_plumb_length:
                continue
            tilt = plumb = scene.from_vertical_deg(tube.direction)
            if frame is not None:
                tilt = float(
                    np.degrees(np.arccos(min(1.0, abs(float(tube.direction @ frame.direction())))))
                )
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
                    f"upright {c.id} leans {tilt:.1f}° ({lean_mm:.0f} mm per metre)"
                    + (
                        f" from the frame, which leans {frame.angle_deg:.1f}° as a whole "
                        f"({plumb:.1f}° from the vertical)"
                        if frame is not None
                        else ""
                    )
                    + f"; at most {top:.1f}° allowed"
                ),
            )


@register
class ScaffoldLean(Rule):
    id = "scaffold_lean"
    title = "the scaffold stands plumb as a whole: its uprights' common lean is at most the limit"
    dimension = "angle"
    needs = frozenset({"max"})
    defects = ("scaffold_lean",)
    severity = Severity.CRITICAL

    def check(self, scene: Scene, limit: Limit) -> Iterator[Finding]:
        top = cast(float, limit.max)
        lean = frame_lean(scene)
        if lean is None or lean.angle_deg <= top + lean.tolerance_deg:
            return
        ups = [scene.model[i] for i in lean.components]
        centres = np.array([cast(Tube, c.shape).centre for c in ups])
        mm = 1000 * np.tan(np.radians(lean.angle_deg))
        yield finding(
            self,
            limit,
            defect="scaffold_lean",
            location=centres.mean(axis=0),
            bays=tuple(scene.order),
            components=lean.components,
            measured=lean.angle_deg,
            limit=top,
            unit="deg",
            message=(
                f"the scaffold leans {lean.angle_deg:.1f}° as a whole ({mm:.0f} mm per metre) "
                f"{_towards(scene, lean.vector)}: {len(ups)} of {lean.n_checked} uprights lean "
                f"together; at most {top:.1f}° allowed (check the ties and the footings)"
            ),
        )


@register
class BaseJackExtension(Rule):
    id = "base_jack"
    title = "a base jack is extended at most the limit (ground sloping under a level scaffold)"
    dimension = "length"
    needs = frozenset({"max"})
    defects = ("long_base_jack",)

    def check(self, scene: Scene, limit: Limit) -> Iterator[Finding]:
        top = cast(float, limit.max)
        for c in scene.of_kind(ComponentKind.UPRIGHT):
            ext = c.attrs.get("jack_extension")
            if ext is None or float(ext) <= top + scene.length_tolerance:
                continue
            tube = cast(Tube, c.shape)
            low = tube.start if tube.start[2] < tube.end[2] else tube.end
            owners = _owners(scene, c, low)
            yield finding(
                self,
                limit,
                defect="long_base_jack",
                location=low,
                bay=next(iter(owners), None),
                bays=owners,
                components=(c.id,),
                measured=float(ext),
                limit=top,
                unit="m",
                message=(
                    f"upright {c.id}: its base jack is extended {float(ext):.2f} m to the ground; "
                    f"at most {top:.2f} m allowed (step the base or add a ledger frame low down)"
                ),
            )


def _goes_on_past(scene: Scene, run: list[Bay]) -> list[str]:
    """The bays at the ends of the modelled run among ``run`` past whose open sides the
    scaffold goes on in a part that was not modelled (:meth:`Scene.goes_on`)."""
    ends = {scene.order[0], scene.order[-1]}
    out = []
    for bay in run[:1] if len(run) == 1 else (run[0], run[-1]):
        if bay.id in ends and any(
            scene.goes_on(bay, a, b) for _, a, b in scene.sides[bay.id].open_sides()
        ):
            out.append(bay.id)
    return out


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
        beyond = [] if len(run) >= every else _goes_on_past(scene, run)
        why = (  # fewer bays than the rule spans, and more scaffold past them, not modelled
            f"the scaffold goes on past {', '.join(beyond)} in a part that was not modelled "
            "(uprights seen beyond it), where one may be"
            if beyond
            else f"the scan did not cover {', '.join(unseen)}"
            if unseen
            else None
        )
        if why is not None:
            return finding(
                self,
                limit,
                defect="not_observed",
                location=loc,
                bay=mid.id,
                bays=tuple(b.id for b in run),
                lift=lift,
                message=f"bays {names} lift {lift}: no brace seen, but {why}; bracing not "
                "checked there",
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
