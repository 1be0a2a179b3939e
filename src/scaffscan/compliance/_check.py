"""Judge every designed component against the as-built model and the scan: the driver.

The steps below live in their own modules: anchors in :mod:`~scaffscan.compliance._anchor`,
deviations in :mod:`~scaffscan.compliance._deviation` and :mod:`~scaffscan.compliance._extent`,
evidence in :mod:`~scaffscan.compliance._pieces`, :mod:`~scaffscan.compliance._scan`,
:mod:`~scaffscan.compliance._own` and :mod:`~scaffscan.compliance._evidence`, line of sight in
:mod:`~scaffscan.compliance._sight`. The numbers quoted are the defaults of
:class:`~scaffscan.compliance.ComplianceTolerances` (named in backquotes) and of
:class:`~scaffscan.compliance.EvidenceParams` (the others).

Steps
-----
1. **Anchors.** The design's uprights are grouped into façade lines (rows along the façade,
   split where their cross-façade positions differ by more than 0.2 m). In each line the
   designed and as-built uprights (their plan position at the designed foot level) are paired
   in order along the façade by dynamic programming: the cost of a pairing is the change of the
   along-façade shift between consecutive pairs plus ``skip_cost`` for every upright left
   unpaired, plus a tenth of each pair's shift. A longer bay then costs one change of shift
   and everything beyond it stays paired, where a nearest-neighbour match would pair each
   upright with its neighbour's. Each designed upright gets a plan shift (its partner's
   position minus its own; unpaired: interpolated along its line).
2. **Matching.** Every tube end is moved by the shift of the nearest designed upright, every
   board and flight whole by the median of its corners' shifts; the moved design is matched
   one to one with the
   as-built model (:func:`scaffscan.model.match_components`, gates from the tolerances). A
   matched tube with a designed board beside it is confirmed only where at least 30 % of the
   scan points at its place are its own (see :func:`~scaffscan.compliance._own.own_share`);
   one that is not is judged by its place as an unmatched one (4.): ``missing`` where that
   shows it gone, else ``not_observed`` ("not confirmed").
3. **Deviations** of a matched pair are measured against the design *relative to its anchor*:
   ``position`` is the distance from the anchored design centre to the as-built axis (tubes),
   centre (boards, stairs); an upright's own ``position`` is its plan distance at the designed
   foot, unanchored, so a moved upright shows its move. ``length`` is as-built minus designed
   length (a stretched ledger in a longer bay), ``orientation_deg`` the angle between axes
   (tubes) or normals (boards), ``width`` a platform's width and ``height`` a toe-board's height
   error, ``steps`` the difference in treads. Beyond a tolerance: ``deviates``.
4. **Evidence** for a designed component without a match. Its *place* is sampled in pieces:
   every 5 cm along a tube's axis (leaving the last 10 cm at each end, where joints are), cells
   of 5 cm over a board (inset 5 cm) or stair footprint. A piece is *seen* when a scan point lies
   within the component's radius (tubes: half the diameter; boards: their slab, half the
   thickness plus 1 cm about the middle of a platform, a thickness plus 1 cm about a
   toe-board's face; stairs: 0.12 m) plus ``place_radius`` (3 cm) of it (a board's or a
   flight's piece stands for its cell: within ``place_radius`` of it along the face). The
   point must be the component's own: no nearer another designed component's surface (a
   tie within 5 mm goes to the component: absence is being shown), of a tube's 8 nearest
   points any one, of a board's the nearest. One tie goes to the neighbour: a board's end
   face that touches a tube's side (the board stops short of the axis), level with the axis,
   which a present tube would hide. On a noisy scan (a SLAM map: noise measured on the
   as-built uprights) a point must be nearer a tube than a board by twice the noise to be
   decisively its own; a tube piece with only ties with boards is judged by its open face
   (towards the scanners, clear of the boards: see ``_open_face`` in
   :mod:`~scaffscan.compliance._own`). With the scanner stations given, a piece no station's
   beam reached is left out of the place, and a place under 30 % in sight is ``not_observed``
   (:func:`~scaffscan.compliance._sight.in_sight`). Pieces within 3 cm of another designed
   component's pieces (a ledger under a deck edge), and a tube's pieces
   within 10 cm of another designed tube's axis (a node: a ledger's end at an upright, a brace
   crossing a rail), are left out of the place: points there cannot tell the two apart (the
   other member's end stands in the place, as at a tube's own ends); a place with
   under 30 % of its pieces left is ``not_observed``. Its *surroundings* are the pieces of the
   other designed components within ``surround_radius`` (0.8 m) of its place that lie inside its
   bay's footprint (10 cm margin across the façade) and clear of the bay's end columns by
   10 cm (the columns are shared with the neighbour bay and seen from it): the deck, rails,
   toe-boards, ledgers around it. A member on a column (transom, upright) belongs to every
   bay around it and the least seen of them counts; with no piece in reach the surround
   coverage is 0 (no evidence: ``not_observed``). The surround coverage is the mean over those
   components of the fraction of their pieces seen (each counts once). Then:

   - place coverage <= ``max_place_coverage`` (0.08) and surround coverage >=
     ``min_surround_coverage`` (0.4): ``missing`` (the scan saw around it, nothing is there);
   - place coverage above 0.08: ``not_observed`` (points are there but nothing was resolved,
     e.g. a transom flush under the deck planks, a base plate on the ground);
   - surround coverage below 0.4: ``not_observed`` (the scan did not see the place, e.g. a
     bay wrapped in sheeting).

   A third number tells a place the scanners could not reach (an inner ledger under the deck
   edge, behind the outer ledger) from an empty place: *see-through*, the fraction of its
   pieces with scan points behind them, within 4 cm of rays from the piece towards the
   building (level, rising 10° and 25°: the scanners stand outside and below), 8 cm to 1.5 m
   away. An absent component leaves its line of sight open and what lies behind it (the
   inner ledger, the deck, the wall) is scanned; a hidden one shadows it. ``missing`` also
   needs see-through >= ``min_see_through`` (0.5). The building side is the side with a wall
   of points beyond the scaffold (both sides where neither stands out).

   The numbers go into the item's ``evidence``.
5. **Pieces and parts.** A spare as-built tube along a designed one (or a spare board inside a
   designed board) is a further piece of it, not an ``extra``; lengths and sizes come from all
   its pieces and from the points along the designed place (a tube or deck the detector
   resolved only in part is not short where the points go on). Where a matched component is
   still shorter or narrower than its tolerance allows, the rest of its designed place must
   show it absent as ``missing`` would (no points, seen through); otherwise it is
   ``not_observed`` (seen in part), not ``deviates``.
6. Every as-built component left unmatched is ``extra``.
"""

from __future__ import annotations

from dataclasses import replace

from scaffscan._validate import as_points
from scaffscan.cloud import PointCloud
from scaffscan.compliance._anchor import anchored, facade, upright_shifts
from scaffscan.compliance._deviation import assign_parts, matched_item
from scaffscan.compliance._evidence import evidence, unmatched_item
from scaffscan.compliance._own import own_share
from scaffscan.compliance._params import EvidenceParams
from scaffscan.compliance._pieces import place_pieces
from scaffscan.compliance._scan import scan_near, scan_noise
from scaffscan.compliance._sight import in_sight, inward
from scaffscan.compliance._types import (
    Compliance,
    ComplianceItem,
    ComplianceTolerances,
    Verdict,
)
from scaffscan.errors import InvalidInputError
from scaffscan.model import Component, ComponentKind, ScaffoldModel, Tube, match_components
from scaffscan.typing import ArrayLike, FloatArray

__all__ = ["check_compliance"]


def check_compliance(
    design: ScaffoldModel,
    as_built: ScaffoldModel,
    cloud: PointCloud,
    *,
    tolerances: ComplianceTolerances | None = None,
    stations: ArrayLike | None = None,
    params: EvidenceParams | None = None,
) -> Compliance:
    """Say for every designed component whether the scan shows it, and how far off it is.

    Parameters
    ----------
    design : ScaffoldModel
        The design, already transformed into the as-built model's frame (z up, metres).
    as_built : ScaffoldModel
        The detected scaffold, in the same frame.
    cloud : PointCloud
        The scan in that frame (the levelled scan, surfaces masked), metres: the evidence for
        ``missing`` versus ``not_observed``.
    tolerances : ComplianceTolerances, optional
        Deviation tolerances, gates and evidence thresholds (defaults documented there).
    stations : array_like of shape (k, 3), optional
        Where the scanner stood (terrestrial stations), metres, same frame; row i scanned the
        points whose ``station`` field is i. A piece of a place no station's beam reached (its
        angular grid re-cast on the design, checked against its points: see
        :func:`~scaffscan.compliance._sight.in_sight`) is left out of it; a place hidden from
        every station is ``not_observed``, never ``missing``.
    params : EvidenceParams, optional
        How the design is anchored, its places sampled and the scan points there weighed
        (defaults documented there).

    Returns
    -------
    Compliance
        One item per designed component in design order, then one ``extra`` item per unmatched
        as-built component. See the module docstring for how each verdict is reached.

    Examples
    --------
    >>> import numpy as np
    >>> from scaffscan.cloud import PointCloud
    >>> from scaffscan.model import Component, ScaffoldModel, Tube
    >>> design = ScaffoldModel([Component("L1", "ledger", Tube([0, 0, 2], [2, 0, 2]))])
    >>> built = ScaffoldModel([Component("d1", "ledger", Tube([0, 0.01, 2], [2.3, 0.01, 2]))])
    >>> pts = np.c_[np.linspace(0, 2.3, 200), np.full(200, 0.01), np.full(200, 2.02)]
    >>> item = check_compliance(design, built, PointCloud(pts)).items[0]
    >>> item.status.value, item.exceeded, round(item.deviation["length"], 2)
    ('deviates', ('length',), 0.3)
    """
    heads, tol, p = _checked(design, as_built, cloud, tolerances, stations, params)
    along, across = facade(design, p)
    d_up = [c for c in design if c.kind is ComponentKind.UPRIGHT and isinstance(c.shape, Tube)]
    a_up = [c for c in as_built if c.kind is ComponentKind.UPRIGHT and isinstance(c.shape, Tube)]
    feet, shift = upright_shifts(d_up, a_up, along, across, tol, p)
    expected = anchored(design, d_up, feet, shift)
    matching = match_components(as_built, expected, tolerances=tol.match_gates())
    parts = {pair.truth: [pair.detected] for pair in matching.pairs}
    spare = assign_parts(expected, as_built, parts, matching.unmatched_detected, tol, p)
    pieces = place_pieces(expected, tol, p)
    scan = scan_near(pieces, cloud.xyz, p)
    sides = (
        inward(cloud.xyz, pieces.pts, along, across, p) if len(pieces.pts) else [-across, across]
    )
    shares = {cid: own_share(expected[cid], scan, pieces, expected, tol, p) for cid in parts}
    refused = {cid for cid, v in shares.items() if v is not None and v < p.min_own_share}
    unmatched = [c.id for c in design if c.id not in parts or c.id in refused]
    margin = max(p.tie, p.noise_ties * scan_noise(as_built, scan, p))
    sight = in_sight(expected, unmatched, pieces, heads, cloud, p)
    ev = evidence(
        expected, unmatched, scan, pieces, sides, along, tol, p, margin=margin, sight=sight
    )

    items: list[ComplianceItem] = []
    for comp in design:
        ids = parts.get(comp.id)
        if ids is None:
            items.append(unmatched_item(comp, ev[comp.id], tol, p))
            continue
        built = [as_built[i] for i in ids]
        share = shares[comp.id]
        if comp.id in refused and share is not None:
            items.append(_refused_item(comp, built[0], share, ev[comp.id], tol, p))
            continue
        item = matched_item(comp, expected[comp.id], built, scan, sides, tol, p)
        if share is not None:  # the evidence it was confirmed with
            item = replace(item, evidence={**item.evidence, "own_share": share})
        items.append(item)
    items += [_extra_item(as_built[cid]) for cid in spare]
    detected: dict[str, int] = {}
    for c in as_built:
        detected[c.kind.value] = detected.get(c.kind.value, 0) + 1
    return Compliance(items=tuple(items), tolerances=tol, detected=detected)


def _checked(
    design: object,
    as_built: object,
    cloud: object,
    tolerances: object,
    stations: ArrayLike | None,
    params: object,
) -> tuple[FloatArray | None, ComplianceTolerances, EvidenceParams]:
    """The public edge: the inputs checked; the stations (k, 3), tolerances and parameters."""
    for name, model in (("design", design), ("as_built", as_built)):
        if not isinstance(model, ScaffoldModel):
            raise InvalidInputError(f"{name} must be a ScaffoldModel; got {type(model).__name__}")
    if not isinstance(cloud, PointCloud):
        raise InvalidInputError(f"cloud must be a PointCloud; got {type(cloud).__name__}")
    heads = None if stations is None else as_points(stations, min_count=1, name="stations")
    tol = ComplianceTolerances() if tolerances is None else tolerances
    if not isinstance(tol, ComplianceTolerances):
        raise InvalidInputError(
            f"tolerances must be a ComplianceTolerances; got {type(tolerances).__name__}"
        )
    p = EvidenceParams() if params is None else params
    if not isinstance(p, EvidenceParams):
        raise InvalidInputError(f"params must be an EvidenceParams; got {type(params).__name__}")
    return heads, tol, p


def _refused_item(
    comp: Component,
    built: Component,
    share: float,
    ev: dict[str, float],
    tol: ComplianceTolerances,
    p: EvidenceParams,
) -> ComplianceItem:
    """The verdict on a designed tube whose match ``built`` holds under ``min_own_share`` of
    its own points (the board's beside it): judged by its place as with no match, ``missing``
    where that shows it gone, else ``not_observed`` ("not confirmed")."""
    # the detected tube is the board's points: the place is judged as with no match
    alone = unmatched_item(comp, ev, tol, p)
    if alone.status is Verdict.MISSING:
        return replace(
            alone,
            as_built=None,
            evidence={**alone.evidence, "own_share": share},
            message=(
                f"{alone.message}; {built.id}, detected there, is the points of "
                f"the board beside it ({share:.0%} its own)"
            ),
        )
    return ComplianceItem(
        design_id=comp.id,
        kind=comp.kind,
        status=Verdict.NOT_OBSERVED,
        location=comp.centre,
        as_built=built.id,
        evidence={**ev, "own_share": share},
        bay=comp.bay,
        lift=comp.lift,
        message=(
            f"{comp.kind.value} {comp.id} not confirmed: the points of {built.id} "
            f"lie on the board beside its place ({share:.0%} its own); the scan "
            "cannot tell it is there"
        ),
    )


def _extra_item(c: Component) -> ComplianceItem:
    """The item of an as-built component that is not in the design."""
    return ComplianceItem(
        design_id=None,
        kind=c.kind,
        status=Verdict.EXTRA,
        location=c.centre,
        as_built=c.id,
        bay=c.bay,
        lift=c.lift,
        message=f"{c.kind.value} {c.id} is not in the design",
    )
