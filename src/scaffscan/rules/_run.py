"""Run a rule pack over a model: every rule, every finding, and the status of every bay."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from enum import StrEnum
from typing import Any

import numpy as np

from scaffscan._validate import as_vector, check_positive, check_range
from scaffscan.errors import InvalidInputError
from scaffscan.model import Bay, Finding, ScaffoldModel, Severity, Tube
from scaffscan.rules._base import RULES, Scene
from scaffscan.rules._pack import RulePack
from scaffscan.rules._params import CheckParams
from scaffscan.typing import ArrayLike, FloatArray

__all__ = ["Assessment", "BayStatus", "LiftStatus", "Status", "check_rules"]


class Status(StrEnum):
    """What a bay or lift is judged: ``not_observed`` is never ``safe``."""

    SAFE = "safe"
    UNSAFE = "unsafe"
    NOT_OBSERVED = "not_observed"


@dataclass(frozen=True)
class LiftStatus:
    """One lift of a bay: its status and the indices (into the findings) that decided it."""

    lift: int
    status: Status
    findings: tuple[int, ...] = ()


@dataclass(frozen=True)
class BayStatus:
    """A bay: the worst of its lifts (unsafe, then not observed, then safe)."""

    bay: str
    status: Status
    lifts: tuple[LiftStatus, ...]
    findings: tuple[int, ...] = ()


@dataclass(frozen=True)
class Assessment:
    """What the rules found: the findings, each bay's status and the pack used."""

    findings: tuple[Finding, ...]
    bays: tuple[BayStatus, ...]
    pack: RulePack

    def status_dict(self) -> dict[str, Any]:
        """The report's ``status`` section."""
        counts = {s.value: sum(1 for b in self.bays if b.status is s) for s in Status}
        unjudged = [b.bay for b in self.bays if b.status is Status.NOT_OBSERVED]
        return {
            "summary": counts,
            "judged": {
                "bays": len(self.bays),
                "judged": len(self.bays) - len(unjudged),
                "not_judged": len(unjudged),
                "not_judged_bays": unjudged,
            },
            "bays": [
                {
                    "bay": b.bay,
                    "status": b.status.value,
                    "findings": list(b.findings),
                    "lifts": [
                        {"lift": lf.lift, "status": lf.status.value, "findings": list(lf.findings)}
                        for lf in b.lifts
                    ],
                }
                for b in self.bays
            ],
        }


def _bays_of(f: Finding, scene: Scene) -> frozenset[str] | None:
    """The bays a finding concerns; ``None`` for the whole scaffold (or a whole lift)."""
    if f.bays:
        return frozenset(f.bays)
    if not f.components:
        return None
    owners = frozenset(b.id for b in scene.model.bays if any(c in b.uprights for c in f.components))
    if owners:
        return owners
    # a member with no bay (e.g. an as-built ledger on no single bay's edge): the bay at the
    # finding, else every bay -- a finding must never leave all bays safe
    here = scene.bay_of_point(f.location)
    return None if here is None else frozenset({here.id})


def _affects(f: Finding, where: frozenset[str] | None, bay: Bay, lift: int | None) -> bool:
    if where is not None and bay.id not in where:
        return False
    return f.lift is None or lift is None or f.lift == lift


def _decides(f: Finding) -> bool:
    return f.severity is not Severity.INFO


def bay_status(findings: Sequence[Finding], scene: Scene) -> tuple[BayStatus, ...]:
    """Each bay's status from the findings and the scan's coverage (see :class:`Status`)."""
    out = []
    where = [_bays_of(f, scene) for f in findings]
    for bay in scene.model.bays:
        lifts = []
        for lf in bay.lifts:
            hits = tuple(
                i
                for i, f in enumerate(findings)
                if _decides(f) and _affects(f, where[i], bay, lf.lift)
            )
            if any(findings[i].defect != "not_observed" for i in hits):
                status = Status.UNSAFE
            elif hits or not scene.observed(bay, lf.lift):
                status = Status.NOT_OBSERVED
            else:
                status = Status.SAFE
            lifts.append(LiftStatus(lf.lift, status, hits))
        mine = tuple(
            i for i, f in enumerate(findings) if _decides(f) and _affects(f, where[i], bay, None)
        )
        states = {x.status for x in lifts}
        if Status.UNSAFE in states or any(findings[i].defect != "not_observed" for i in mine):
            status = Status.UNSAFE
        elif Status.NOT_OBSERVED in states or mine or not lifts:
            status = Status.NOT_OBSERVED
        else:
            status = Status.SAFE
        out.append(BayStatus(bay.id, status, tuple(lifts), mine))
    return tuple(out)


def check_rules(
    model: ScaffoldModel,
    pack: RulePack,
    *,
    outward: ArrayLike = (0.0, 1.0),
    wall: float | None = None,
    ground_z: float = 0.0,
    min_coverage: float = 0.3,
    length_tolerance: float = 0.01,
    angle_tolerance_deg: float = 0.3,
    params: CheckParams | None = None,
    neighbours: Sequence[Bay] = (),
    unmodelled: ArrayLike | None = None,
    vertical: ArrayLike | None = None,
) -> Assessment:
    """Run every rule of ``pack`` over ``model``; collect every finding; judge every bay.

    Parameters
    ----------
    model : ScaffoldModel
        In a levelled frame (z up, ground at z = 0), metres: the as-built model of the
        inspection's local frame, a truth model or a design.
    pack : RulePack
        From :func:`load_rules`.
    outward : (2,) array_like
        Plan direction away from the building (the outer side of each bay lies along it).
    wall : float, optional
        The building face's offset along ``outward``, where known (for the wall-gap rule).
    ground_z : float
        Ground level, metres (the first lift's height is measured from it).
    min_coverage : float
        A place whose frame the scan covered less than this (0..1) is *not observed*.
    length_tolerance, angle_tolerance_deg : float
        Measured values within this of a limit are not reported, metres and degrees.
    params : CheckParams, optional
        The checks' own geometry tolerances and evidence thresholds (how a check finds the
        rails of a bay side, how much of it must have been seen); the defaults where omitted.
    neighbours : sequence of Bay, optional
        Bays of the scaffold's other runs, in the model's frame, that are not judged here: a
        bay end along one of their sides (a corner) is not an open end.
    unmodelled : (m, 2) array_like, optional
        Plan positions, metres, of uprights seen outside every bay of ``model`` (a part of
        the scaffold that was not modelled, :func:`scaffscan.detect.unplaced_uprights`), in
        the model's frame. A rail, toe-board or brace not found on an open side beyond which
        one stands (within ``CheckParams.unmodelled_reach``) is ``not_observed``, not missing:
        that part may carry it.
    vertical : (3,) array_like, optional
        Gravity in the model's frame (default +z): an upright's plumb, the scaffold's lean and
        a platform's slope are measured against it, everything else in the model's frame (a
        model levelled on its leaning uprights, with gravity given, has its guardrails and
        toe-boards measured from its decks and its lean against gravity).

    Returns
    -------
    Assessment
        Findings in rule order, then per bay the status (``safe`` only where the scan saw the
        bay and no finding touches it).

    Examples
    --------
    >>> from scaffscan.rules import load_rules
    >>> from scaffscan.synth import generate_scaffold, inject_defect
    >>> model = inject_defect(generate_scaffold(n_bays=3, n_lifts=2, rng=1),
    ...                       "missing_platform", rng=1)
    >>> a = check_rules(model, load_rules("en"))
    >>> [(f.defect, f.bay, f.lift) for f in a.findings]
    [('missing_platform', 'B3', 1)]
    >>> [b.status.value for b in a.bays]
    ['safe', 'safe', 'unsafe', 'safe']
    """
    if not isinstance(model, ScaffoldModel):
        raise InvalidInputError(f"model must be a ScaffoldModel; got {type(model).__name__}")
    if not isinstance(pack, RulePack):
        raise InvalidInputError(
            f"pack must be a RulePack from load_rules(...); got {type(pack).__name__}"
        )
    out = as_vector(outward, dim=2, name="outward")
    check_positive(float(abs(out).sum()), name="outward length")
    check_range(min_coverage, name="min_coverage", low=0.0, high=1.0)
    check_positive(length_tolerance, name="length_tolerance", allow_zero=True)
    check_positive(angle_tolerance_deg, name="angle_tolerance_deg", allow_zero=True)
    scene = Scene(
        model=model,
        outward=out,
        wall=wall,
        ground_z=float(ground_z),
        min_coverage=float(min_coverage),
        length_tolerance=float(length_tolerance),
        angle_tolerance_deg=float(angle_tolerance_deg),
        params=params if params is not None else CheckParams(),
        neighbours=tuple(neighbours),
        unmodelled=_plan_points(unmodelled),
        vertical=(
            np.array([0.0, 0.0, 1.0])
            if vertical is None
            else as_vector(vertical, dim=3, name="vertical")
        ),
    )
    findings: list[Finding] = []
    for rule_id, cls in RULES.items():
        limit = pack.limits.get(rule_id)
        if limit is None:
            continue
        findings.extend(cls().check(scene, limit))
    findings = _outline_in_doubt(findings, scene)
    return Assessment(tuple(findings), bay_status(findings, scene), pack)


_FROM_OUTLINE = frozenset(
    {"missing_platform", "missing_guardrail", "missing_toe_board", "missing_brace", "oversized_bay"}
)
"""The defects a bay's outline decides: a bay whose outline is in doubt is not judged on them."""


def _outline_in_doubt(findings: list[Finding], scene: Scene) -> list[Finding]:
    """``findings`` with those that uprights no bay holds (``Scene.unmodelled``) contradict
    made ``not_observed``: each one of :data:`_FROM_OUTLINE` at a bay that spans such an
    upright (:meth:`Scene.spans_unmodelled`: two bays taken for one, say), and a member too
    long for the scaffold that runs past one (two members taken for one)."""
    if not len(scene.unmodelled):
        return findings
    doubt = {b.id for b in scene.model.bays if scene.spans_unmodelled(b)}
    out = []
    for f in findings:
        if f.defect == "oversized_bay" and f.bay is None and _passes_unmodelled(scene, f):
            f = _unjudged(
                f,
                "it passes an upright seen there that no bay holds, so it may be two members "
                "taken for one",
            )
        elif f.defect in _FROM_OUTLINE and ({f.bay, *f.bays} & doubt):
            inside = next(b for b in (f.bay, *f.bays) if b in doubt)
            f = _unjudged(
                f,
                f"an upright seen inside bay {inside} belongs to no bay, so the bay's outline "
                "is in doubt",
            )
        out.append(f)
    return out


def _unjudged(f: Finding, why: str) -> Finding:
    """``f`` as a not-observed finding, its message followed by ``why`` it is not judged."""
    return replace(
        f,
        defect="not_observed",
        severity=Severity.MAJOR,
        measured=None,
        limit=None,
        unit=None,
        message=f"{f.message}; but {why}: not judged, inspect it in person",
    )


def _plan_points(xy: ArrayLike | None) -> FloatArray:
    """``xy`` as plan points (m, 2), metres; none where ``None``."""
    if xy is None:
        return np.zeros((0, 2))
    pts = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    if not np.isfinite(pts).all():
        raise InvalidInputError("unmodelled must hold finite plan points (m, 2), metres")
    return pts


def _passes_unmodelled(scene: Scene, f: Finding) -> bool:
    """Whether a member of the finding ``f`` runs past an upright that no bay holds: within
    ``CheckParams.edge_offset`` of its axis in plan, more than ``shared_corner`` from its
    ends."""
    near, clear = scene.params.edge_offset, scene.params.shared_corner
    for cid in f.components:
        shape = scene.model[cid].shape if cid in scene.model else None
        if not isinstance(shape, Tube):
            continue
        a, b = shape.start[:2], shape.end[:2]
        length = float(np.linalg.norm(b - a))
        if length <= 2 * clear:
            continue
        u = (b - a) / length
        w = scene.unmodelled - a
        t = w @ u
        off = np.abs(w @ np.array([-u[1], u[0]]))
        if ((t > clear) & (t < length - clear) & (off < near)).any():
            return True
    return False
