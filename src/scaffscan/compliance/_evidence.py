"""Evidence for a designed component without a match, and the verdict it gives.

Its place's coverage (the fraction of its own pieces holding its own points), how much of it
the scan saw through, how well the scan saw its surroundings (the other designed components
in its bay) and the boards beside it that could hide it (see step 4 of
:mod:`scaffscan.compliance._check`). :func:`unmatched_item` reads them against the
tolerances: ``missing`` or ``not_observed``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.spatial import cKDTree

from scaffscan.compliance._own import own_points
from scaffscan.compliance._params import EvidenceParams
from scaffscan.compliance._pieces import Pieces, joints
from scaffscan.compliance._scan import Scan
from scaffscan.compliance._sight import see_through
from scaffscan.compliance._types import ComplianceItem, ComplianceTolerances, Verdict
from scaffscan.model import Bay, Component, ScaffoldModel, Tube
from scaffscan.typing import BoolArray, FloatArray, IntArray

__all__ = ["evidence", "unmatched_item"]


def evidence(
    expected: ScaffoldModel,
    ids: Sequence[str],
    scan: Scan,
    pieces: Pieces,
    inward: Sequence[FloatArray],
    along: FloatArray,
    tol: ComplianceTolerances,
    p: EvidenceParams,
    *,
    margin: float,
    sight: BoolArray | None = None,
) -> dict[str, dict[str, float]]:
    """Place and surround coverage of each unmatched designed component (see module doc);
    ``margin``: how much nearer a tube than a board a scan point must be to be decisively the
    tube's (see :func:`scaffscan.compliance._own.own_points`); ``sight`` (m,): whether each
    piece is in sight of a scanner station (see :func:`scaffscan.compliance._sight.in_sight`),
    ``None`` where the stations are not known."""
    if not ids:
        return {}
    pts, who, radii_all = pieces.pts, pieces.who, pieces.radius
    seen = scan.near(pts, radii_all)
    # pieces within `shared` of another component's pieces cannot tell the two apart
    dist, nb = cKDTree(pts).query(pts, k=p.shared_k, distance_upper_bound=p.shared)
    nb = np.where(np.isfinite(dist), nb, np.arange(len(pts))[:, None])
    shared = (who[nb] != who[:, None]).any(axis=1) | joints(expected, pts, who, p)
    bays = {b.id: b for b in expected.bays}
    out: dict[str, dict[str, float]] = {}
    for cid in ids:
        k = expected.index_of(cid)
        c = expected.components[k]
        own = who == k
        mine = pts[own]
        free = own & ~shared
        n_free = int(free.sum())
        in_sight = float(sight[free].mean()) if sight is not None and n_free else 1.0
        if sight is not None and in_sight >= p.min_own:
            free &= sight  # judged where a station could see
        place = own_points(
            scan,
            c,
            pts[free],
            radii_all[free],
            mine,
            pts,
            who,
            expected,
            tol.place_radius,
            p,
            margin=margin,
            outward=-inward[0] if len(inward) == 1 else None,
        )
        through = see_through(scan, pts[free], inward, p)
        around, beside = _surroundings(c, own, seen, pieces, bays, inward, along, tol, p)
        out[cid] = {
            "place_coverage": float(place.mean()) if len(place) else 0.0,
            "place_pieces": float(len(place)),
            "shared_pieces": float(np.count_nonzero(own & shared)),
            "see_through": float(through.mean()) if len(through) else 0.0,
            "surround_coverage": around[0],
            "surround_pieces": around[1],
            "neighbour_coverage": beside,
        }
        if sight is not None:
            out[cid]["in_sight"] = in_sight
            out[cid]["hidden_pieces"] = float(n_free - len(place))
    return out


def _surroundings(
    c: Component,
    own: BoolArray,
    seen: BoolArray,
    pieces: Pieces,
    bays: dict[str, Bay],
    inward: Sequence[FloatArray],
    along: FloatArray,
    tol: ComplianceTolerances,
    p: EvidenceParams,
) -> tuple[tuple[float, float], float]:
    """The surround coverage and count of ``c``'s place (its pieces ``own`` (m,)) from the
    other components' pieces within ``surround_radius`` of it (see :func:`_surround`), and the
    coverage of the boards beside a tube (see :func:`_neighbour_coverage`; 1 for a board)."""
    pts, who = pieces.pts, pieces.who
    mine = pts[own]
    reach = tol.surround_radius
    box = ((pts >= mine.min(axis=0) - reach) & (pts <= mine.max(axis=0) + reach)).all(axis=1)
    cand = np.flatnonzero(box & ~own)
    if len(cand):
        dist, _ = cKDTree(mine).query(pts[cand], k=1, distance_upper_bound=reach)
        cand = cand[np.isfinite(dist)]
    around = _surround(seen[cand], pts[cand], who[cand], c, bays, along, p)
    beside = 1.0
    if isinstance(c.shape, Tube):  # a tube hides behind a board; a board behind no tube
        boards = cand[pieces.board[who[cand]]]
        beside = _neighbour_coverage(seen[boards], pts[boards], who[boards], mine, inward, p)
    return around, beside


def _neighbour_coverage(
    seen: BoolArray,
    pts: FloatArray,
    who: IntArray,
    place: FloatArray,
    inward: Sequence[FloatArray],
    p: EvidenceParams,
) -> float:
    """The least seen designed board beside a tube's place: per board with pieces within
    ``beside`` of the place, the fraction of its pieces within ``beside_reach`` that hold
    points; the minimum over them (1 where none is beside it). A ledger hidden under the edge
    of a deck the scan barely saw leaves no points either: the deck beside it says so.

    A board whose close pieces all lie behind the place, towards the building (``inward``,
    one side known), is left out: the scanners stand outside, and from there it hides nothing
    in front of it (a brace in the outer face before the toe-board: c-4x2-long's brace, read
    from the drawing sheet, removed, was ``not_observed`` for a toe-board seen at 31 %)."""
    if not len(pts) or not len(place):
        return 1.0
    dist, at = cKDTree(place).query(pts, k=1, distance_upper_bound=p.beside_reach)
    near = np.isfinite(dist)
    close = dist <= p.beside
    worst = 1.0
    for k in np.unique(who[close]):
        mine = near & (who == k)
        if len(inward) == 1:
            c = np.flatnonzero(close & (who == k))
            depth = (pts[c, :2] - place[at[c], :2]) @ inward[0][:2]
            if depth.min() > 0.0:
                continue
        worst = min(worst, float(seen[mine].mean()))
    return worst


def _surround(
    seen: BoolArray,
    pts: FloatArray,
    who: IntArray,
    c: Component,
    bays: dict[str, Bay],
    along: FloatArray,
    p: EvidenceParams,
) -> tuple[float, float]:
    """Coverage and count of surround pieces: per bay the component belongs to (its own, or
    for a shared member such as a transom every bay around it), the pieces inside that bay
    clear of its end columns; the least seen bay decides. Without bays: all pieces."""
    margin = p.bay_margin
    if c.bay is not None and c.bay in bays:
        mine = [bays[c.bay]]
    else:
        centre = c.centre
        mine = [
            b for b in bays.values() if _in_bay(centre[None], b.corners, along, margin, margin)[0]
        ]
    if not mine:
        return _per_component(seen, who), float(len(seen))
    worst = (np.inf, 0.0)
    for b in mine:
        inside = _in_bay(pts, b.corners, along, -p.column_clear, margin)
        cov = _per_component(seen[inside], who[inside])
        if cov < worst[0]:
            worst = (cov, float(inside.sum()))
    return worst


def _per_component(seen: BoolArray, who: IntArray) -> float:
    """Mean over components of the fraction of their pieces seen (each component counts once,
    so a large deck does not outweigh the rails around it); 0 without pieces."""
    if not len(who):
        return 0.0
    _, inv = np.unique(who, return_inverse=True)
    hits = np.bincount(inv, weights=seen.astype(np.float64))
    return float(np.mean(hits / np.bincount(inv)))


def _in_bay(
    pts: FloatArray, corners: FloatArray, along: FloatArray, margin_s: float, margin_t: float
) -> BoolArray:
    """Whether each point (n, 3) lies in plan inside the bay's footprint ``corners`` (4, 3)
    grown by ``margin_s`` along the façade and ``margin_t`` across it."""
    across = np.array([-along[1], along[0]])
    s, t = corners[:, :2] @ along, corners[:, :2] @ across
    ps, pt = pts[:, :2] @ along, pts[:, :2] @ across
    in_s = (ps >= s.min() - margin_s) & (ps <= s.max() + margin_s)
    return np.asarray(in_s & (pt >= t.min() - margin_t) & (pt <= t.max() + margin_t))


def unmatched_item(
    comp: Component, ev: dict[str, float], tol: ComplianceTolerances, p: EvidenceParams
) -> ComplianceItem:
    """The verdict on a designed component without a match, from its evidence ``ev``:
    ``missing`` where every test passes, else ``not_observed`` with the first that failed."""
    place, around = ev["place_coverage"], ev["surround_coverage"]
    name = f"{comp.kind.value} {comp.id}"
    hidden = ev.get("hidden_pieces", 0.0)
    total = ev["place_pieces"] + ev["shared_pieces"] + hidden
    if ev["place_pieces"] + hidden < p.min_own * total:
        status = Verdict.NOT_OBSERVED
        msg = f"{name} not resolved: its place lies against other components, the scan cannot tell"
    elif ev.get("in_sight", 1.0) < p.min_own:
        status = Verdict.NOT_OBSERVED
        msg = (
            f"{name} not observed: only {ev['in_sight']:.0%} of its place is in sight of a "
            "scanner station (hidden by other components)"
        )
    elif place > tol.max_place_coverage:
        status = Verdict.NOT_OBSERVED
        msg = (
            f"{name} not resolved: {place:.0%} of its place holds points but no matching "
            "component was found there"
        )
    elif around < tol.min_surround_coverage:
        status = Verdict.NOT_OBSERVED
        msg = f"{name} not observed: the scan saw only {around:.0%} of its surroundings"
    elif ev.get("neighbour_coverage", 1.0) < tol.min_surround_coverage:
        status = Verdict.NOT_OBSERVED
        msg = (
            f"{name} not observed: no points at its place, but a component beside it (which "
            f"could hide it) was seen at only {ev['neighbour_coverage']:.0%}"
        )
    elif ev["see_through"] < tol.min_see_through:
        status = Verdict.NOT_OBSERVED
        msg = (
            f"{name} not observed: no points at its place, but the scan saw through only "
            f"{ev['see_through']:.0%} of it (hidden behind other members?)"
        )
    else:
        status = Verdict.MISSING
        msg = (
            f"{name} missing: {place:.0%} of its place holds points, the scan saw through "
            f"{ev['see_through']:.0%} of it and {around:.0%} of its surroundings"
        )
    return ComplianceItem(
        design_id=comp.id,
        kind=comp.kind,
        status=status,
        location=comp.centre,
        evidence=ev,
        bay=comp.bay,
        lift=comp.lift,
        message=msg,
    )
