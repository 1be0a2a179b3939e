"""Judge every designed component against the as-built model and the scan.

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
   scan points at its place are its own (see :func:`_own_share`); one that is not is judged
   by its place as an unmatched one (4.): ``missing`` where that shows it gone, else
   ``not_observed`` ("not confirmed").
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
   (towards the scanners, clear of the boards: see :func:`_open_face`). With the scanner
   stations given, a piece no station's beam reached is left out of the place, and a place
   under 30 % in sight is ``not_observed`` (:func:`_in_sight`). Pieces within 3 cm
   of another designed component's pieces (a ledger under a deck edge), and a tube's pieces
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

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
from pykdtree.kdtree import KDTree
from scipy.spatial import cKDTree

from scaffscan._validate import as_points
from scaffscan.cloud import PointCloud
from scaffscan.compliance._types import (
    Compliance,
    ComplianceItem,
    ComplianceTolerances,
    Verdict,
)
from scaffscan.errors import InvalidInputError
from scaffscan.geometry import Line, RayCaster, perpendicular_frame, segment_distance
from scaffscan.model import (
    Bay,
    Board,
    Component,
    ComponentKind,
    ScaffoldModel,
    Stair,
    Tube,
    match_components,
    mesh_scaffold,
)
from scaffscan.typing import ArrayLike, BoolArray, FloatArray, IntArray

__all__ = ["check_compliance"]

_PIECE = 0.05
"""Length of a place piece along a tube, and cell size over a board, metres."""
_END_CLEAR = 0.10
"""Pieces this close to a tube's ends (joints, couplers) are left out, metres."""
_BOARD_INSET = 0.05
_STAIR_RADIUS = 0.12
_ROW_GAP = 0.2
_ROW_GATE = 0.25
_SHIFT_WEIGHT = 0.1
_MAX_STEP = 3
_VERTICAL_DEG = 45.0
_TIE = 0.005
"""A scan point this much nearer a neighbour's surface than a component's is still as near
both, metres (a few times the noise of a terrestrial scan)."""
_SHARED = 0.03
"""Place pieces this close to another designed component's pieces are not counted, metres."""
_MIN_OWN = 0.3
"""A place with fewer than this fraction of its pieces its own is ``not_observed``."""
_BEHIND = 1.5
"""How far behind a place (towards the building) points count as seen through it, metres."""
_BEHIND_RADIUS = 0.04
_BEHIND_TILTS_DEG = (0.0, 10.0, 25.0)
_COLUMN_CLEAR = 0.1
"""Surround pieces within this distance of a bay's end columns are left out: the columns and
the members on them are shared with the neighbour bay and seen from it, metres."""
_JACK = 0.2
_BOARD_ROW = 0.12
"""A row or column of a board's inner cells holding points in this fraction of them shows the
board going on (a deck seen at a grazing angle from the ground holds a point in 15 to 45 %
of its cells; where a deck is not, the scan sees through and the cells hold none)."""
_BOARD_EDGE = 0.1
"""Cells this close to a board's sides are left out of its rows and columns (the ledgers and
transoms under its edges), metres."""
"""An as-built upright may run this far below its designed foot (the base jack), metres."""


def check_compliance(
    design: ScaffoldModel,
    as_built: ScaffoldModel,
    cloud: PointCloud,
    *,
    tolerances: ComplianceTolerances | None = None,
    stations: ArrayLike | None = None,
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
        :func:`_in_sight`) is left out of it; a place hidden from every station is
        ``not_observed``, never ``missing``.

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

    along, across = _facade(design)
    d_up = [c for c in design if c.kind is ComponentKind.UPRIGHT and isinstance(c.shape, Tube)]
    a_up = [c for c in as_built if c.kind is ComponentKind.UPRIGHT and isinstance(c.shape, Tube)]
    feet, shift = _upright_shifts(d_up, a_up, along, across, tol)
    expected = _anchored(design, d_up, feet, shift)
    matching = match_components(as_built, expected, tolerances=tol.match_gates())
    parts = {p.truth: [p.detected] for p in matching.pairs}
    spare = _assign_parts(expected, as_built, parts, matching.unmatched_detected, tol)
    pieces = _pieces(expected, tol)
    scan = _scan_near(pieces, cloud.xyz)
    inward = _inward(cloud.xyz, pieces.pts, along, across) if len(pieces.pts) else [-across, across]
    shares = {cid: _own_share(expected[cid], scan, pieces, expected, tol) for cid in parts}
    refused = {cid for cid, v in shares.items() if v is not None and v < _MIN_OWN_SHARE}
    unmatched = [c.id for c in design if c.id not in parts or c.id in refused]
    margin = max(_TIE, _NOISE_TIES * _scan_noise(as_built, scan))
    sight = _in_sight(expected, unmatched, pieces, heads, cloud)
    evidence = _evidence(expected, unmatched, scan, pieces, inward, along, tol, margin, sight)

    items: list[ComplianceItem] = []
    for comp in design:
        ids = parts.get(comp.id)
        if ids is None:
            items.append(_unmatched_item(comp, evidence[comp.id], tol))
            continue
        built = [as_built[i] for i in ids]
        share = shares[comp.id]
        if comp.id in refused and share is not None:
            # the detected tube is the board's points: the place is judged as with no match
            alone = _unmatched_item(comp, evidence[comp.id], tol)
            if alone.status is Verdict.MISSING:
                items.append(
                    replace(
                        alone,
                        as_built=None,
                        evidence={**alone.evidence, "own_share": share},
                        message=(
                            f"{alone.message}; {built[0].id}, detected there, is the points of "
                            f"the board beside it ({share:.0%} its own)"
                        ),
                    )
                )
                continue
            items.append(
                ComplianceItem(
                    design_id=comp.id,
                    kind=comp.kind,
                    status=Verdict.NOT_OBSERVED,
                    location=comp.centre,
                    as_built=built[0].id,
                    evidence={**evidence[comp.id], "own_share": share},
                    bay=comp.bay,
                    lift=comp.lift,
                    message=(
                        f"{comp.kind.value} {comp.id} not confirmed: the points of {built[0].id} "
                        f"lie on the board beside its place ({share:.0%} its own); the scan "
                        "cannot tell it is there"
                    ),
                )
            )
            continue
        item = _matched_item(comp, expected[comp.id], built, scan, inward, tol)
        if share is not None:  # the evidence it was confirmed with
            item = replace(item, evidence={**item.evidence, "own_share": share})
        items.append(item)
    for cid in spare:
        c = as_built[cid]
        items.append(
            ComplianceItem(
                design_id=None,
                kind=c.kind,
                status=Verdict.EXTRA,
                location=c.centre,
                as_built=c.id,
                bay=c.bay,
                lift=c.lift,
                message=f"{c.kind.value} {c.id} is not in the design",
            )
        )
    detected: dict[str, int] = {}
    for c in as_built:
        detected[c.kind.value] = detected.get(c.kind.value, 0) + 1
    return Compliance(items=tuple(items), tolerances=tol, detected=detected)


# --------------------------------------------------------------------------- anchors
def _facade(design: ScaffoldModel) -> tuple[FloatArray, FloatArray]:
    """Plan unit vectors along and across the façade (principal axis of the uprights)."""
    ups = [c.shape for c in design if c.kind is ComponentKind.UPRIGHT]
    feet = np.array([_foot(t) for t in ups if isinstance(t, Tube)]).reshape(-1, 3)[:, :2]
    along = np.array([1.0, 0.0])
    if len(feet) >= 2:
        w, v = np.linalg.eigh(np.cov((feet - feet.mean(axis=0)).T))
        if w[1] > 2.0 * max(w[0], 1e-12):
            along = v[:, 1]
    elif design.bays:
        e = design.bays[0].corners[1, :2] - design.bays[0].corners[0, :2]
        if np.linalg.norm(e) > 1e-9:
            along = e / np.linalg.norm(e)
    if abs(along[0]) >= abs(along[1]):
        along = along if along[0] >= 0 else -along
    else:
        along = along if along[1] >= 0 else -along
    return along, np.array([-along[1], along[0]])


def _foot(t: Tube) -> FloatArray:
    return np.asarray(t.start if t.start[2] <= t.end[2] else t.end)


def _at_height(t: Tube, z: float) -> FloatArray | None:
    """Plan point of the tube's axis line at height ``z`` (None for a near-horizontal tube)."""
    d = t.end - t.start
    if abs(d[2]) < 1e-6 or np.degrees(np.arccos(min(1.0, abs(d[2]) / np.linalg.norm(d)))) > 30:
        return None
    s = (z - t.start[2]) / d[2]
    return np.asarray((t.start + s * d)[:2])


def _upright_shifts(
    d_up: Sequence[Component],
    a_up: Sequence[Component],
    along: FloatArray,
    across: FloatArray,
    tol: ComplianceTolerances,
) -> tuple[FloatArray, FloatArray]:
    """Designed upright feet (k, 3) and each one's plan shift to its as-built partner (k, 2)."""
    if not d_up:
        return np.zeros((0, 3)), np.zeros((0, 2))
    feet = np.array([_foot(c.shape) for c in d_up if isinstance(c.shape, Tube)])
    shift = np.zeros((len(d_up), 2))
    paired = np.zeros(len(d_up), dtype=bool)
    z0 = float(feet[:, 2].min())
    a_xy = [_at_height(c.shape, z0) for c in a_up if isinstance(c.shape, Tube)]
    a_pts = np.array([p for p in a_xy if p is not None]).reshape(-1, 2)
    s_d, t_d = feet[:, :2] @ along, feet[:, :2] @ across
    rows = _rows(t_d)
    if len(a_pts):
        s_a, t_a = a_pts @ along, a_pts @ across
        row_t = np.array([np.median(t_d[r]) for r in rows])
        nearest = np.argmin(np.abs(t_a[:, None] - row_t[None]), axis=1)
        close = np.abs(t_a - row_t[nearest]) <= _ROW_GATE
        for k, r in enumerate(rows):
            cand = np.flatnonzero(close & (nearest == k))
            if not len(cand):
                continue
            r_sorted = r[np.argsort(s_d[r])]
            c_sorted = cand[np.argsort(s_a[cand])]
            for i, j in _pair_in_order(s_d[r_sorted], s_a[c_sorted], tol.skip_cost):
                di, aj = r_sorted[i], c_sorted[j]
                shift[di] = a_pts[aj] - feet[di, :2]
                paired[di] = True
    # unpaired uprights: interpolate along their line, else along all lines, else no shift
    for r in rows:
        for group in (r, np.arange(len(d_up))):
            ok = group[paired[group]]
            if len(ok):
                order = ok[np.argsort(s_d[ok])]
                todo = r[~paired[r]]
                for dim in range(2):
                    shift[todo, dim] = np.interp(s_d[todo], s_d[order], shift[order, dim])
                break
    return feet, shift


def _rows(t: FloatArray) -> list[IntArray]:
    order = np.argsort(t)
    cuts = np.flatnonzero(np.diff(t[order]) > _ROW_GAP) + 1
    return [np.asarray(g, dtype=np.int64) for g in np.split(order, cuts)]


def _pair_in_order(sd: FloatArray, sa: FloatArray, skip: float) -> list[tuple[int, int]]:
    """Monotone pairing of two sorted position lists minimising shift changes plus skips."""
    nd, na = len(sd), len(sa)
    sh = sa[None, :] - sd[:, None]
    cost = np.full((nd, na), np.inf)
    back: dict[tuple[int, int], tuple[int, int] | None] = {}
    for i in range(nd):
        for j in range(na):
            best = skip * (i + j) + _SHIFT_WEIGHT * abs(sh[i, j])
            arg: tuple[int, int] | None = None
            for pi in range(max(0, i - _MAX_STEP), i):
                for pj in range(max(0, j - _MAX_STEP), j):
                    c = (
                        cost[pi, pj]
                        + abs(sh[i, j] - sh[pi, pj])
                        + _SHIFT_WEIGHT * abs(sh[i, j])
                        + skip * (i - pi - 1 + j - pj - 1)
                    )
                    if c < best:
                        best, arg = c, (pi, pj)
            cost[i, j] = best
            back[(i, j)] = arg
    if nd == 0 or na == 0:
        return []
    total = cost + skip * ((nd - 1 - np.arange(nd))[:, None] + (na - 1 - np.arange(na))[None])
    flat = int(np.argmin(total))
    i, j = flat // na, flat % na
    if total[i, j] >= skip * (nd + na):
        return []
    out: list[tuple[int, int]] = []
    node: tuple[int, int] | None = (int(i), int(j))
    while node is not None:
        out.append(node)
        node = back[node]
    return out[::-1]


def _point_shift(pts: FloatArray, feet: FloatArray, shift: FloatArray) -> FloatArray:
    """(n, 3) offsets: each point moves by the shift of the nearest designed upright (plan)."""
    out = np.zeros((len(pts), 3))
    if len(feet):
        d = np.linalg.norm(pts[:, None, :2] - feet[None, :, :2], axis=2)
        out[:, :2] = shift[np.argmin(d, axis=1)]
    return out


def _anchored(
    design: ScaffoldModel, d_up: Sequence[Component], feet: FloatArray, shift: FloatArray
) -> ScaffoldModel:
    """The design with every point moved by its anchor's shift: uprights by their own, tube
    ends by their nearest upright's, boards and flights whole by the median of their corners'
    (one moved upright does not move or skew the deck beside it; a bay built longer upstream
    moves it)."""
    own = {c.id: k for k, c in enumerate(d_up)}
    comps = []
    for c in design:
        s = c.shape
        if isinstance(s, Tube):
            if c.id in own:
                off = np.zeros(3)
                off[:2] = shift[own[c.id]]
                new: Tube | Board | Stair = replace(s, start=s.start + off, end=s.end + off)
            else:
                o = _point_shift(s.axis, feet, shift)
                new = replace(s, start=s.start + o[0], end=s.end + o[1])
        else:  # a board or flight moves whole, as the median of its corners' uprights
            off = np.median(_point_shift(s.corners, feet, shift), axis=0)
            if isinstance(s, Board):
                new = replace(s, corners=s.corners + off, planks=())
            else:
                new = replace(s, corners=s.corners + off)
        comps.append(replace(c, shape=new))
    return replace(design, components=tuple(comps))


# --------------------------------------------------------------------------- deviations
def _angle(u: FloatArray, v: FloatArray) -> float:
    c = abs(float(u @ v)) / max(float(np.linalg.norm(u) * np.linalg.norm(v)), 1e-12)
    return float(np.degrees(np.arccos(min(1.0, c))))


def _line_distance(p: FloatArray, a: FloatArray, b: FloatArray) -> float:
    """Distance of point ``p`` (3,) from the infinite line through ``a`` and ``b``, metres."""
    u = (b - a) / max(float(np.linalg.norm(b - a)), 1e-12)
    return float(Line(point=a, direction=u, rms=0.0).distance(p[None])[0])


def _assign_parts(
    expected: ScaffoldModel,
    as_built: ScaffoldModel,
    parts: dict[str, list[str]],
    unmatched: Sequence[str],
    tol: ComplianceTolerances,
) -> list[str]:
    """Give each unmatched as-built piece of a designed component to it (in place in ``parts``:
    designed id -> as-built ids, the matched one first); return the pieces left (extras).

    A tube detected in pieces (a shadow, a coupler) or a deck detected as two boards is one
    designed component: a spare tube lying along a designed one of the same family (within
    ``tube_angle_deg`` and ``_PART_OFFSET`` of its axis, at least half of it within its
    length), or a spare board of the same kind with its centre inside a designed board's
    rectangle, is a part of it.
    """
    spare: list[str] = []
    for bid in unmatched:
        piece = as_built[bid]
        best: tuple[float, str] | None = None
        for c in expected:
            fit = _part_fit(piece, c, tol)
            if fit is not None and (best is None or fit < best[0]):
                best = (fit, c.id)
        if best is None:
            spare.append(bid)
        else:
            parts.setdefault(best[1], []).append(bid)
    return spare


_HORIZONTAL = {ComponentKind.LEDGER, ComponentKind.TRANSOM, ComponentKind.GUARDRAIL}
_PART_OFFSET = 0.08
"""A piece of a designed tube lies this close to its axis, metres."""


def _part_fit(piece: Component, c: Component, tol: ComplianceTolerances) -> float | None:
    """How far (m) ``piece`` lies from designed ``c`` where it can be a part of it, else None."""
    p, d = piece.shape, c.shape
    same = piece.kind is c.kind or {piece.kind, c.kind} <= _HORIZONTAL
    if not same:
        return None
    if isinstance(p, Tube) and isinstance(d, Tube):
        if _angle(p.end - p.start, d.end - d.start) > tol.tube_angle_deg:
            return None
        off = max(_line_distance(q, d.start, d.end) for q in (p.start, p.end))
        if off > _PART_OFFSET:
            return None
        t = np.sort([(q - d.start) @ d.direction for q in (p.start, p.end)])
        inside = max(0.0, min(t[1], d.length) - max(t[0], 0.0))
        return off if inside >= 0.5 * max(t[1] - t[0], 1e-9) else None
    if isinstance(p, Board) and isinstance(d, Board):
        if _angle(p.normal, d.normal) > tol.board_angle_deg:
            return None
        o, e1, e2 = d.corners[0], d.corners[1] - d.corners[0], d.corners[3] - d.corners[0]
        q = p.centre - o
        u, v = (q @ e1) / (e1 @ e1), (q @ e2) / (e2 @ e2)
        dist = abs(float(q @ d.normal))
        if 0 <= u <= 1 and 0 <= v <= 1 and dist <= 0.1:
            return dist
    return None


def _matched_item(
    comp: Component,
    anchored: Component,
    built: Sequence[Component],
    scan: _Scan,
    inward: Sequence[FloatArray],
    tol: ComplianceTolerances,
) -> ComplianceItem:
    """The verdict on a designed component matched with ``built`` (the matched as-built
    component first, then any further pieces of it)."""
    dev: dict[str, float] = {}
    lim: dict[str, float] = {}
    d, a, b = comp.shape, anchored.shape, built[0].shape
    short = np.zeros((0, 3))  # designed pieces beyond what the as-built shows
    short_seen = np.zeros(0, dtype=bool)
    ref = 0.0
    if isinstance(d, Tube) and isinstance(b, Tube) and isinstance(a, Tube):
        vertical = _angle(d.end - d.start, np.array([0.0, 0.0, 1.0])) <= _VERTICAL_DEG
        foot_b = _at_height(b, float(_foot(d)[2])) if vertical else None
        if comp.kind is ComponentKind.UPRIGHT and foot_b is not None:
            dev["position"] = float(np.linalg.norm(foot_b - _foot(d)[:2]))
        else:
            dev["position"] = _line_distance((a.start + a.end) / 2, b.start, b.end)
        upright = comp.kind is ComponentKind.UPRIGHT
        tubes = [c.shape for c in built if isinstance(c.shape, Tube)]
        length, short, short_seen, ref = _tube_span(a, tubes, scan, tol, upright=upright)
        dev["length"] = length - d.length
        dev["orientation_deg"] = _angle(b.end - b.start, d.end - d.start)
        diagonal = comp.kind in (ComponentKind.BRACE, ComponentKind.RAKER)
        lim = {
            "position": tol.position,
            "length": tol.diagonal_length if diagonal else tol.length,
            "orientation_deg": tol.orientation_deg,
        }
    elif isinstance(d, Board) and isinstance(b, Board) and isinstance(a, Board):
        boards = [c.shape for c in built if isinstance(c.shape, Board)]
        centre, length, width, short, short_seen, ref = _board_extent(a, boards, scan, tol)
        dev["position"] = float(np.linalg.norm(centre - a.centre))
        dev["length"] = length - d.length
        size = "height" if comp.kind is ComponentKind.TOE_BOARD else "width"
        dev[size] = width - d.width
        dev["orientation_deg"] = _angle(b.normal, d.normal)
        lim = {
            "position": tol.position,
            "length": tol.length,
            size: tol.board_size,
            "orientation_deg": tol.orientation_deg,
        }
    elif isinstance(d, Stair) and isinstance(b, Stair) and isinstance(a, Stair):
        dev["position"] = float(np.linalg.norm(b.centre - a.centre))
        dev["steps"] = float(b.n_steps - d.n_steps)
        lim = {"position": tol.stair_position, "steps": float(tol.steps)}
    exceeded = tuple(k for k, v in dev.items() if abs(v) > lim[k] + 1e-9)
    ids = ", ".join(c.id for c in built)
    name = f"{comp.kind.value} {comp.id}"
    evidence: dict[str, float] = {}
    shorter = [k for k in exceeded if k in ("length", "width", "height") and dev[k] < 0]
    if shorter and len(short):
        # "built short" claims the rest of the designed place is empty: the evidence "missing"
        # needs (no points there, the scan saw through it, and saw the part that is there well)
        cover = float(short_seen.mean())
        through = float(_see_through(scan, short, inward).mean())
        evidence = {"short_coverage": cover, "short_see_through": through, "seen_part": ref}
        if cover > tol.max_place_coverage:
            why = f"{cover:.0%} of the rest of its place holds points"
        elif through < tol.min_see_through:
            why = f"the scan saw through only {through:.0%} of the rest of its place"
        elif ref < tol.min_surround_coverage:
            why = f"points cover only {ref:.0%} of the part seen, too few to call the rest empty"
        else:
            why = ""
        if why:
            what = " and ".join(shorter)
            return ComplianceItem(
                design_id=comp.id,
                kind=comp.kind,
                status=Verdict.NOT_OBSERVED,
                location=comp.centre,
                as_built=built[0].id,
                deviation=dev,
                tolerance=lim,
                evidence=evidence,
                bay=comp.bay,
                lift=comp.lift,
                message=(
                    f"{name} seen only in part as {ids} ({what} {_fmt('length', dev[shorter[0]])}"
                    f"); not judged: {why}"
                ),
            )
    status = Verdict.DEVIATES if exceeded else Verdict.PRESENT
    if exceeded:
        parts = ", ".join(f"{k} {_fmt(k, dev[k])} (tolerance {_fmt(k, lim[k])})" for k in exceeded)
        msg = f"{name} deviates: {parts}"
    else:
        msg = f"{name} present as {ids}"
    return ComplianceItem(
        design_id=comp.id,
        kind=comp.kind,
        status=status,
        location=comp.centre,
        as_built=built[0].id,
        deviation=dev,
        tolerance=lim,
        exceeded=exceeded,
        evidence=evidence,
        bay=comp.bay,
        lift=comp.lift,
        message=msg,
    )


def _grown(
    lo: float,
    hi: float,
    centres: FloatArray,
    covered: BoolArray,
    end: float,
    *,
    bridge: int = 1,
) -> tuple[float, float]:
    """The span [lo, hi] grown through the covered pieces (centres along [0, end]) next to it,
    gaps of up to ``bridge`` uncovered pieces bridged; a growth that reaches the first or last
    piece reaches 0 or ``end``. Never shrinks."""
    n = len(centres)
    if not n:
        return lo, hi
    idx = np.flatnonzero((centres >= lo) & (centres <= hi))
    first = int(idx[0]) if len(idx) else int(np.searchsorted(centres, lo))
    last = int(idx[-1]) if len(idx) else first - 1
    new_lo, new_hi = lo, hi
    k, gap = first - 1, 0
    while k >= 0 and gap <= bridge:
        if covered[k]:
            new_lo, gap = min(new_lo, float(centres[k]) - _PIECE / 2), 0
        else:
            gap += 1
        k -= 1
    k, gap = last + 1, 0
    while k < n and gap <= bridge:
        if covered[k]:
            new_hi, gap = max(new_hi, float(centres[k]) + _PIECE / 2), 0
        else:
            gap += 1
        k += 1
    if new_lo < lo and new_lo <= float(centres[0]):
        new_lo = min(lo, 0.0)
    if new_hi > hi and new_hi >= float(centres[-1]):
        new_hi = max(hi, end)
    return new_lo, new_hi


_UPRIGHT_BRIDGE = 10
"""Gaps of up to this many pieces (0.5 m) are bridged along an upright, where decks and
toe-boards hide it at every lift; along other tubes one piece is (their ends are at joints)."""


def _tube_span(
    a: Tube, built: Sequence[Tube], scan: _Scan, tol: ComplianceTolerances, *, upright: bool
) -> tuple[float, FloatArray, BoolArray, float]:
    """The as-built tube's length as the points show it (m), the designed pieces beyond it
    (k, 3) with whether each holds points (k,), and the fraction of the pieces within it that
    hold points (how well the part seen was seen).

    The as-built pieces' axes projected on the anchored designed one, their span grown through
    the designed pieces (5 cm) beyond it that hold scan points within the tube's radius plus
    ``place_radius``: a tube the detector resolved only in part (a shadow, a coupler) is not
    a short tube where the points show it going on. An upright's run down into its base jack
    (up to ``_JACK`` below the designed foot) is not counted. The pieces beyond leave out the
    last ``_END_CLEAR`` at each designed end (the joints, where other members' points lie).
    """
    u, length = a.direction, a.length
    ts = [float((p - a.start) @ u) for t in built for p in (t.start, t.end)]
    lo, hi = min(ts), max(ts)
    if upright and -_JACK <= lo < 0.0 and u[2] > 0:
        lo = 0.0
    n = max(int(length // _PIECE), 1)
    centres = (np.arange(n) + 0.5) * length / n
    pts = a.start + centres[:, None] * u
    covered = scan.near(pts, a.diameter / 2 + tol.place_radius)
    bridge = _UPRIGHT_BRIDGE if upright else 1
    lo2, hi2 = _grown(max(lo, 0.0), min(hi, length), centres, covered, length, bridge=bridge)
    lo2, hi2 = min(lo, lo2), max(hi, hi2)
    clear = min(_END_CLEAR, length / 4)
    inner = (centres > clear) & (centres < length - clear)
    beyond = ((centres < lo2) | (centres > hi2)) & inner
    within = ~beyond & inner
    ref = float(covered[within].mean()) if within.any() else 0.0
    return float(hi2 - lo2), np.asarray(pts[beyond]), np.asarray(covered[beyond]), ref


def _board_extent(
    a: Board, built: Sequence[Board], scan: _Scan, tol: ComplianceTolerances
) -> tuple[FloatArray, float, float, FloatArray, BoolArray, float]:
    """Centre (3,), length and width (m) of the as-built board as the points show it, the
    designed cells beyond it (k, 3) with whether each holds points (k,), and the fraction of
    the cells within it that hold points.

    The as-built pieces' rectangles, in the anchored designed board's axes, their extent grown
    through the rows and columns of the designed board's 5 cm cells (in its slab, see
    :func:`_slab`) where ``_BOARD_ROW`` of the inner cells hold scan points within the slab
    plus ``place_radius``: a deck the detector cut short (a fused plane split, a shadow) is not
    a short deck where the points cover the design. The cells beyond leave out the designed
    board's 5 cm margin.
    """
    b = built[0]
    o, e1, e2 = a.corners[0], a.corners[1] - a.corners[0], a.corners[3] - a.corners[0]
    l1, l2 = float(np.linalg.norm(e1)), float(np.linalg.norm(e2))
    none = np.zeros((0, 3))
    if l1 < 1e-9 or l2 < 1e-9:
        return np.asarray(b.centre), b.length, b.width, none, np.zeros(0, dtype=bool), 0.0
    u1, u2 = e1 / l1, e2 / l2
    off, radius = _slab(a)
    q = np.concatenate([p.corners for p in built]) - o
    iv1 = (float((q @ u1).min()), float((q @ u1).max()))
    iv2 = (float((q @ u2).min()), float((q @ u2).max()))
    n1, n2 = max(int(l1 // _PIECE), 1), max(int(l2 // _PIECE), 1)
    c1 = (np.arange(n1) + 0.5) * l1 / n1
    c2 = (np.arange(n2) + 0.5) * l2 / n2
    g1, g2 = np.meshgrid(c1, c2, indexing="ij")
    cells = o + off + g1.reshape(-1, 1) * u1 + g2.reshape(-1, 1) * u2
    hit = scan.near(cells, radius + tol.place_radius).reshape(n1, n2)
    # rows and columns are judged on their inner cells: tubes run under a board's edges
    m1, m2 = min(_BOARD_EDGE, l1 / 4), min(_BOARD_EDGE, l2 / 4)
    inside2 = (c2 >= max(iv2[0], m2)) & (c2 <= min(iv2[1], l2 - m2))
    inside1 = (c1 >= max(iv1[0], m1)) & (c1 <= min(iv1[1], l1 - m1))
    cols = hit[:, inside2].mean(axis=1) >= _BOARD_ROW if inside2.any() else np.zeros(n1, bool)
    rows = hit[inside1, :].mean(axis=0) >= _BOARD_ROW if inside1.any() else np.zeros(n2, bool)
    lo1, hi1 = _grown(max(iv1[0], 0.0), min(iv1[1], l1), c1, cols, l1)
    lo2, hi2 = _grown(max(iv2[0], 0.0), min(iv2[1], l2), c2, rows, l2)
    lo1, hi1 = min(lo1, iv1[0]), max(hi1, iv1[1])
    lo2, hi2 = min(lo2, iv2[0]), max(hi2, iv2[1])
    # the as-built board's offset off the designed plane stays its own
    base = b.centre - ((b.centre - o) @ u1) * u1 - ((b.centre - o) @ u2) * u2
    centre = base + (lo1 + hi1) / 2 * u1 + (lo2 + hi2) / 2 * u2
    s1, s2 = hi1 - lo1, hi2 - lo2
    out1 = (c1 < lo1) | (c1 > hi1)
    out2 = (c2 < lo2) | (c2 > hi2)
    margin1 = (c1 > _BOARD_INSET) & (c1 < l1 - _BOARD_INSET)
    margin2 = (c2 > _BOARD_INSET) & (c2 < l2 - _BOARD_INSET)
    inner = (margin1[:, None] & margin2[None, :]).ravel()
    beyond = (out1[:, None] | out2[None, :]).ravel() & inner
    within = ~beyond & inner
    return (
        np.asarray(centre),
        float(max(s1, s2)),
        float(min(s1, s2)),
        np.asarray(cells[beyond], dtype=np.float64),
        np.asarray(hit.ravel()[beyond], dtype=bool),
        float(hit.ravel()[within].mean()) if within.any() else 0.0,
    )


def _fmt(key: str, v: float) -> str:
    if key == "steps":
        return f"{round(v):+d}"
    if key.endswith("_deg"):
        return f"{v:.1f}°"
    return f"{v:+.3f} m" if key == "length" else f"{v:.3f} m"


# --------------------------------------------------------------------------- evidence
def _samples(c: Component) -> tuple[FloatArray, float]:
    """Place pieces of a component (m, 3) and the radius a scan point must be within."""
    s = c.shape
    if isinstance(s, Tube):
        length = s.length
        clear = min(_END_CLEAR, length / 4)
        n = max(int((length - 2 * clear) // _PIECE), 1)
        t = clear + (np.arange(n) + 0.5) * (length - 2 * clear) / n
        return s.start + t[:, None] * s.direction[None], s.diameter / 2
    if isinstance(s, Board):
        off, radius = _slab(s)
        return _grid(s.corners, _BOARD_INSET) + off, radius
    return _grid(s.corners, 0.0), _STAIR_RADIUS


def _slab(b: Board) -> tuple[FloatArray, float]:
    """Where a board's points lie: the offset (3,) from its corners' face to the middle of its
    slab and the slab's half-thickness plus 1 cm, metres. A platform's corners lie on its top
    face (a scanner below sees its underside, a thickness lower); a toe-board's on one face,
    so its slab is taken a thickness either side."""
    n = b.normal
    if abs(float(n[2])) >= np.cos(np.radians(45.0)):
        return np.asarray(-n * b.thickness / 2), b.thickness / 2 + 0.01
    return np.zeros(3), b.thickness + 0.01


def _grid(corners: FloatArray, inset: float) -> FloatArray:
    o, e1, e2 = corners[0], corners[1] - corners[0], corners[3] - corners[0]
    l1, l2 = float(np.linalg.norm(e1)), float(np.linalg.norm(e2))
    i1, i2 = min(inset, 0.3 * l1), min(inset, 0.3 * l2)
    n1 = max(int((l1 - 2 * i1) // _PIECE), 1)
    n2 = max(int((l2 - 2 * i2) // _PIECE), 1)
    a = (i1 + (np.arange(n1) + 0.5) * (l1 - 2 * i1) / n1) / l1
    b = (i2 + (np.arange(n2) + 0.5) * (l2 - 2 * i2) / n2) / l2
    aa, bb = np.meshgrid(a, b, indexing="ij")
    return np.asarray(o + aa.ravel()[:, None] * e1 + bb.ravel()[:, None] * e2)


class _Scan:
    """The scan points near the design, in one kd-tree, for batched "is a point near" queries."""

    def __init__(self, xyz: FloatArray, lo: FloatArray, hi: FloatArray) -> None:
        near = xyz[((xyz >= lo) & (xyz <= hi)).all(axis=1)]
        self.empty = not len(near)
        self.centre = near.mean(axis=0) if len(near) else np.zeros(3)
        q = near - self.centre
        if not self.empty:
            # a spatial sort makes the tree's build and queries cache-friendly
            key = np.floor((q - q.min(axis=0)) / 0.5).astype(np.int64)
            q = q[np.lexsort((key[:, 2], key[:, 1], key[:, 0]))]
        self.q = np.ascontiguousarray(q if len(q) else np.zeros((1, 3)))
        self.tree = KDTree(self.q)

    def around(self, pts: FloatArray, radius: float, k: int) -> tuple[BoolArray, FloatArray]:
        """The ``k`` nearest scan points of each point within ``radius``: a mask (n, k) and the
        points (n, k, 3) (meaningless where the mask is off)."""
        if self.empty or not len(pts):
            return np.zeros((len(pts), k), dtype=bool), np.zeros((len(pts), k, 3))
        dist, idx = self.tree.query(
            np.ascontiguousarray(pts - self.centre), k=k, distance_upper_bound=float(radius)
        )
        dist, idx = dist.reshape(len(pts), k), idx.reshape(len(pts), k)
        ok = np.asarray(dist <= radius)
        safe = np.where(ok, idx, 0).astype(np.int64)
        return ok, np.asarray(self.q[safe] + self.centre)

    def nearest(self, pts: FloatArray, radius: FloatArray | float) -> tuple[BoolArray, FloatArray]:
        """For each point, whether a scan point lies within ``radius`` of it, and the nearest
        scan point (n, 3) (meaningless where not)."""
        if self.empty or not len(pts):
            return np.zeros(len(pts), dtype=bool), np.zeros((len(pts), 3))
        r = np.broadcast_to(np.asarray(radius, dtype=np.float64), (len(pts),))
        dist, idx = self.tree.query(
            np.ascontiguousarray(pts - self.centre), k=1, distance_upper_bound=float(r.max())
        )
        ok = np.asarray(dist <= r)
        safe = np.where(ok, idx, 0).astype(np.int64)
        return ok, np.asarray(self.q[safe] + self.centre)

    def near(self, pts: FloatArray, radius: FloatArray | float) -> BoolArray:
        """For each point, whether a scan point lies within ``radius`` of it."""
        if self.empty or not len(pts):
            return np.zeros(len(pts), dtype=bool)
        r = np.broadcast_to(np.asarray(radius, dtype=np.float64), (len(pts),))
        dist, _ = self.tree.query(
            np.ascontiguousarray(pts - self.centre), k=1, distance_upper_bound=float(r.max())
        )
        return np.asarray(dist <= r)


def _inward(
    xyz: FloatArray, pts: FloatArray, along: FloatArray, across: FloatArray
) -> list[FloatArray]:
    """Plan direction(s) from the scaffold towards the building: the side with a wall of points
    beyond the scaffold's last line of pieces (both sides where neither stands out)."""
    s, t = pts[:, :2] @ along, pts[:, :2] @ across
    z0 = float(pts[:, 2].min()) + 0.5
    ps, pt = xyz[:, :2] @ along, xyz[:, :2] @ across
    body = (ps >= s.min()) & (ps <= s.max()) & (xyz[:, 2] > z0)
    n_lo = int(np.count_nonzero(body & (pt >= t.min() - 0.6) & (pt <= t.min() - 0.1)))
    n_hi = int(np.count_nonzero(body & (pt >= t.max() + 0.1) & (pt <= t.max() + 0.6)))
    if n_lo > 2 * n_hi:
        return [-across]
    if n_hi > 2 * n_lo:
        return [across]
    return [-across, across]


def _see_through(scan: _Scan, pts: FloatArray, inward: Sequence[FloatArray]) -> BoolArray:
    """For each place piece, whether the scan holds points behind it (seen from outside):
    within ``_BEHIND_RADIUS`` of rays from the piece towards the building, level or rising
    (the scanners stand outside and below), from 8 cm to ``_BEHIND`` away."""
    if not len(pts):
        return np.zeros(0, dtype=bool)
    dist = np.arange(0.08, _BEHIND + 1e-9, _PIECE)
    rays = []
    for w in inward:
        for tilt in np.radians(_BEHIND_TILTS_DEG):
            rays.append(np.array([w[0] * np.cos(tilt), w[1] * np.cos(tilt), np.sin(tilt)]))
    ray = np.array(rays)  # (r, 3)
    q = pts[:, None, None, :] + dist[None, None, :, None] * ray[None, :, None, :]
    hit = scan.near(q.reshape(-1, 3), _BEHIND_RADIUS).reshape(len(pts), -1)
    return np.asarray(hit.any(axis=1))


def _in_sight(
    expected: ScaffoldModel,
    ids: Sequence[str],
    pieces: _Pieces,
    stations: FloatArray | None,
    cloud: PointCloud,
) -> BoolArray | None:
    """For each place piece (m,), whether a scanner station's beam reached it (computed for
    the pieces of the tubes among ``ids``; the others are ``True``); ``None`` without stations.
    Boards and stairs are judged as without stations: a deck seen from the ground at a grazing
    angle holds a point in 15 to 45 % of its cells (c-3x2-tls P2, removed: 117 and 79 rays of
    the two front stations would have hit its 418 pieces), and its rows and columns of cells
    carry that evidence already.

    Each station's scan is re-cast on the design as drawn: rays on its angular grid (the step
    measured from its points, :func:`_angular_step`; at most ``_SIGHT_RAYS`` rays per
    component, a coarser grid weighted to match) over the component's angular box, against the
    design's mesh (:func:`scaffscan.model.mesh_scaffold`, the component included). A ray whose
    first hit is the component would have put a point on the piece it hits. It counts where
    the scan shows the beam got there: the station's point in that direction (within 0.75 of
    a step) lies no nearer than 3 cm short of the hit (the component itself, or what lies
    behind its empty place). A return well short of it is something in the way; none at all is
    a beam stopped inside the scanner's minimum range (a person beside it) or lost; either
    way that ray says nothing. A piece is in sight with at least ``_SIGHT_HITS`` such rays from
    one station. With several stations and no ``station`` field to tell their points apart,
    the rays are not checked against the scan.

    An inner ledger at the first lift, flush with the deck's underside, is hidden from stations
    on the ground in front: their rays meet the deck. The design as drawn stands in for what
    was built: a missing component still blocks the view (the safe side)."""
    if stations is None:
        return None
    out = np.ones(len(pieces.pts), dtype=bool)
    keys = [
        k for k in map(expected.index_of, ids) if isinstance(expected.components[k].shape, Tube)
    ]
    idx = np.flatnonzero(np.isin(pieces.who, keys))
    if not len(idx) or not len(expected):
        return out
    caster = RayCaster(mesh_scaffold(expected, tube_sections=16))
    tag = np.asarray(cloud["station"], dtype=np.int64) if "station" in cloud else None
    check = tag is not None or len(stations) == 1
    hits = np.zeros(len(pieces.pts))
    for i, head in enumerate(stations):
        own = cloud.xyz if tag is None else cloud.xyz[tag == i]
        rel = own - head
        rng_ = np.linalg.norm(rel, axis=1)
        keep = rng_ > 1e-6
        dirs, rng_ = rel[keep] / rng_[keep, None], rng_[keep]
        if check and len(dirs) < 50:
            continue  # (almost) no point of this station: its beams reached nothing
        step = _angular_step(dirs) if len(dirs) >= 50 else float(np.radians(0.1))
        tree = cKDTree(dirs) if check else None
        counts = np.zeros(len(pieces.pts))
        for k in keys:
            mine = np.flatnonzero(pieces.who == k)
            if not len(mine):
                continue
            radius = float(pieces.radius[mine].max())
            d, weight = _ray_grid(pieces.pts[mine], head, step, radius)
            far = float(np.linalg.norm(pieces.pts[mine] - head, axis=1).max()) + radius + 1.0
            t, face = caster.cast(head, d, max_range=far)
            ok = (face >= 0) & (caster.face_component[np.maximum(face, 0)] == k)
            if not ok.any():
                continue
            t_ok = t[ok].astype(np.float64)
            at = head + d[ok] * t_ok[:, None]
            if tree is not None:
                got, j = tree.query(d[ok], k=1, distance_upper_bound=0.75 * step)
                found = np.isfinite(got)
                reach = np.zeros(len(at), dtype=bool)
                reach[found] = rng_[j[found]] >= t_ok[found] - 0.03
                at = at[reach]
            if not len(at):
                continue
            gap, which = cKDTree(pieces.pts[mine]).query(at, k=1)
            near = gap <= pieces.radius[mine][which] + _PIECE
            np.add.at(counts, mine[which[near]], weight)
        hits = np.maximum(hits, counts)
    out[idx] = hits[idx] >= _SIGHT_HITS
    return out


def _angular_step(dirs: FloatArray) -> float:
    """A terrestrial scan's angular step, radians: the median angle between a sample of its
    unit ray directions (n, 3) and their nearest neighbours (neighbours on the grid are a step
    apart, whatever the distances of the surfaces they hit)."""
    gen = np.random.default_rng(0)
    sample = dirs[gen.choice(len(dirs), size=min(len(dirs), 20000), replace=False)]
    dist, _ = cKDTree(dirs).query(sample, k=2)
    return float(max(np.median(dist[:, 1]), np.radians(0.005)))


def _ray_grid(
    pts: FloatArray, head: FloatArray, step: float, radius: float
) -> tuple[FloatArray, float]:
    """Unit ray directions (n, 3) from ``head`` over the angular box of the points ``pts``
    (grown by ``radius``), on a grid of ``step`` radians or coarser (at most about
    ``_SIGHT_RAYS`` rays), and the weight of one ray (the rays of the ``step`` grid it stands
    for)."""
    rel = pts - head
    dist = np.linalg.norm(rel, axis=1)
    centre = rel.mean(axis=0)
    az0 = float(np.arctan2(centre[1], centre[0]))
    az = np.angle(np.exp(1j * (np.arctan2(rel[:, 1], rel[:, 0]) - az0)))
    el = np.arcsin(np.clip(rel[:, 2] / np.maximum(dist, 1e-9), -1.0, 1.0))
    pad = float(np.arctan2(radius, max(float(dist.min()), 0.1)))
    lo_a, hi_a = float(az.min()) - pad, float(az.max()) + pad
    lo_e, hi_e = float(el.min()) - pad, float(el.max()) + pad
    n = max((hi_a - lo_a) / step, 1.0) * max((hi_e - lo_e) / step, 1.0)
    coarse = step * max(1.0, float(np.sqrt(n / _SIGHT_RAYS)))
    a = np.arange(lo_a, hi_a + coarse / 2, coarse) + az0
    e = np.arange(lo_e, hi_e + coarse / 2, coarse)
    grid_a, grid_e = np.meshgrid(a, e)
    d = np.stack(
        [np.cos(grid_e) * np.cos(grid_a), np.cos(grid_e) * np.sin(grid_a), np.sin(grid_e)],
        axis=-1,
    )
    return d.reshape(-1, 3), (coarse / step) ** 2


@dataclass(frozen=True, eq=False)
class _Pieces:
    """The place pieces of every designed component, made once: positions ``pts`` (m, 3), the
    index of the component of each ``who`` (m,), the radius a scan point must be within
    ``radius`` (m,) (the component's own plus ``place_radius``), and per component whether
    it is a board ``board`` (k,) (base plates are not: they hide nothing)."""

    pts: FloatArray
    who: IntArray
    radius: FloatArray
    board: BoolArray


def _pieces(expected: ScaffoldModel, tol: ComplianceTolerances) -> _Pieces:
    pts, who, radius = [np.zeros((0, 3))], [np.zeros(0, dtype=np.int64)], [np.zeros(0)]
    for k, c in enumerate(expected):
        p, r = _samples(c)
        pts.append(p)
        who.append(np.full(len(p), k, dtype=np.int64))
        radius.append(np.full(len(p), r + tol.place_radius))
    board = np.array(
        [isinstance(c.shape, Board) and c.kind is not ComponentKind.BASE_PLATE for c in expected],
        dtype=bool,
    )
    return _Pieces(np.concatenate(pts), np.concatenate(who), np.concatenate(radius), board)


def _scan_near(pieces: _Pieces, xyz: FloatArray) -> _Scan:
    """The scan points within reach of the (anchored) design's pieces, in one kd-tree."""
    if not len(pieces.pts):
        return _Scan(xyz, np.zeros(3), -np.ones(3))
    reach = _BEHIND + _BEHIND_RADIUS + 0.2
    return _Scan(xyz, pieces.pts.min(axis=0) - reach, pieces.pts.max(axis=0) + reach)


def _evidence(
    expected: ScaffoldModel,
    ids: Sequence[str],
    scan: _Scan,
    pieces: _Pieces,
    inward: Sequence[FloatArray],
    along: FloatArray,
    tol: ComplianceTolerances,
    margin: float = _TIE,
    sight: BoolArray | None = None,
) -> dict[str, dict[str, float]]:
    """Place and surround coverage of each unmatched designed component (see module doc);
    ``margin``: how much nearer a tube than a board a scan point must be to be decisively the
    tube's (see :func:`_tube_own`); ``sight`` (m,): whether each piece is in sight of a
    scanner station (see :func:`_in_sight`), ``None`` where the stations are not known."""
    if not ids:
        return {}
    pts, who, radii_all = pieces.pts, pieces.who, pieces.radius
    seen = scan.near(pts, radii_all)
    # pieces within _SHARED of another component's pieces cannot tell the two apart
    dist, nb = cKDTree(pts).query(pts, k=16, distance_upper_bound=_SHARED)
    nb = np.where(np.isfinite(dist), nb, np.arange(len(pts))[:, None])
    shared = (who[nb] != who[:, None]).any(axis=1) | _joints(expected, pts, who)
    bays = {b.id: b for b in expected.bays}
    out: dict[str, dict[str, float]] = {}
    reach = tol.surround_radius
    for cid in ids:
        k = expected.index_of(cid)
        c = expected.components[k]
        own = who == k
        mine = pts[own]
        free = own & ~shared
        n_free = int(free.sum())
        in_sight = float(sight[free].mean()) if sight is not None and n_free else 1.0
        if sight is not None and in_sight >= _MIN_OWN:
            free &= sight  # judged where a station could see
        place = _own_points(
            scan,
            c,
            pts[free],
            radii_all[free],
            mine,
            pts,
            who,
            expected,
            tol.place_radius,
            margin=margin,
            outward=-inward[0] if len(inward) == 1 else None,
        )
        through = _see_through(scan, pts[free], inward)
        # surroundings: other components' pieces within reach of the place
        box = ((pts >= mine.min(axis=0) - reach) & (pts <= mine.max(axis=0) + reach)).all(axis=1)
        cand = np.flatnonzero(box & ~own)
        if len(cand):
            dist, _ = cKDTree(mine).query(pts[cand], k=1, distance_upper_bound=reach)
            cand = cand[np.isfinite(dist)]
        around = _surround(seen[cand], pts[cand], who[cand], c, bays, along)
        beside = 1.0
        if isinstance(c.shape, Tube):  # a tube hides behind a board; a board behind no tube
            boards = cand[pieces.board[who[cand]]]
            beside = _neighbour_coverage(seen[boards], pts[boards], who[boards], mine, inward)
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


def _joints(expected: ScaffoldModel, pts: FloatArray, who: IntArray) -> BoolArray:
    """For each place piece (m,) of a tube, whether it lies within ``_END_CLEAR`` of another
    designed tube's axis: a node inside it (a ledger's end at an upright, a brace's coupler on
    a rail), where the other member's end stands in its place, as a tube's own ends are left
    out."""
    out = np.zeros(len(pts), dtype=bool)
    tubes = [(k, c.shape) for k, c in enumerate(expected) if isinstance(c.shape, Tube)]
    if len(tubes) < 2:
        return out
    ends = np.array([t.axis for _, t in tubes])  # (k, 2, 3)
    ids = np.array([k for k, _ in tubes])
    lo, hi = ends.min(axis=1) - _END_CLEAR, ends.max(axis=1) + _END_CLEAR
    for k, _t in tubes:
        mine = np.flatnonzero(who == k)
        if not len(mine):
            continue
        q = pts[mine]
        near = (ids != k) & (lo <= q.max(axis=0)).all(axis=1) & (hi >= q.min(axis=0)).all(axis=1)
        for j in np.flatnonzero(near):
            out[mine[segment_distance(q, ends[j, 0], ends[j, 1]) < _END_CLEAR]] = True
    return out


def _scan_noise(as_built: ScaffoldModel, scan: _Scan) -> float:
    """Radial noise of the scan on the as-built uprights, metres: 1.4826 x the median distance
    from an upright's surface of the scan points within ``_NOISE_WINDOW`` of it (uprights over
    1 m long, 20 cm clear of their ends; at most ``_NOISE_SAMPLE`` scan points looked at), 0
    with under 50 points. A SLAM map (range noise, passes a centimetre apart) spreads a
    surface over centimetres, a terrestrial scan over millimetres: the margin by which a
    point must be nearer a tube than a board to be the tube's follows it (:func:`_tube_own`).
    """
    q = scan.q[:: max(1, len(scan.q) // _NOISE_SAMPLE)] + scan.centre
    res = [np.zeros(0)]
    for c in as_built:
        t = c.shape
        if c.kind is not ComponentKind.UPRIGHT or not isinstance(t, Tube) or t.length < 1.0:
            continue
        r = t.diameter / 2
        a, b = t.start + 0.2 * t.direction, t.end - 0.2 * t.direction
        box = (
            (q >= np.minimum(a, b) - r - _NOISE_WINDOW)
            & (q <= np.maximum(a, b) + r + _NOISE_WINDOW)
        ).all(axis=1)
        d = np.abs(segment_distance(q[box], a, b) - r)
        res.append(d[d <= _NOISE_WINDOW])
    d = np.concatenate(res)
    return float(1.4826 * np.median(d)) if len(d) >= 50 else 0.0


def _own_points(
    scan: _Scan,
    c: Component,
    place: FloatArray,
    radius: FloatArray,
    mine: FloatArray,
    pts: FloatArray,
    who: IntArray,
    expected: ScaffoldModel,
    reach: float,
    *,
    margin: float = _TIE,
    outward: FloatArray | None = None,
) -> BoolArray:
    """For each place piece of ``c``, whether it holds a scan point (within ``radius``) that
    is its own (see :func:`_own`, ties to the component: absence is being shown). A board's
    piece is judged by its nearest point on its cell (see :func:`_board_nearest`); a tube's
    by its ``_AROUND`` nearest, any of them its own (see :func:`_tube_own`)."""
    if not len(place):
        return np.zeros(0, dtype=bool)
    lo, hi = mine.min(axis=0) - _BESIDE_REACH, mine.max(axis=0) + _BESIDE_REACH
    box = ((pts >= lo) & (pts <= hi)).all(axis=1)
    k_self = expected.index_of(c.id)
    others = [expected.components[int(k)] for k in np.unique(who[box]) if k != k_self]
    if isinstance(c.shape, Tube):
        near, q = scan.around(place, float(radius.max()), _AROUND)
        near &= np.linalg.norm(q - place[:, None], axis=2) <= radius[:, None]
        if not others or not near.any():
            return np.asarray(near.any(axis=1))
        boards = [o for o in others if isinstance(o.shape, Board)]
        face = None
        if outward is not None and boards:
            face = _open_face(scan, c.shape, place, boards, margin, outward)
        return _tube_own(c, others, place, q, near, margin=margin, open_face=face)
    ok, q = _board_nearest(scan, c, place, radius, reach)
    if not ok.any() or not others:
        return ok
    out = ok.copy()
    out[ok] = _own(c, others, q[ok], confirm=False)
    return out


def _board_nearest(
    scan: _Scan, c: Component, place: FloatArray, radius: FloatArray, reach: float
) -> tuple[BoolArray, FloatArray]:
    """For each place piece (n, 3) of a board, whether a scan point lies within ``radius``
    of it across the board's face and within ``reach`` (``place_radius``) along it, and the
    nearest such point (n, 3). Along the face a piece stands for its own cell: a ball of the
    slab's radius around a toe-board's one row of pieces reached the crown of the ledger
    under its foot, 7 cm down (c-slam-3x2-long TB1, removed: its place read 100 % covered
    by the ledger's points)."""
    near, q = scan.around(place, float(radius.max()), _AROUND)
    d = q - place[:, None]
    assert not isinstance(c.shape, Tube)
    k = c.shape.corners  # a board's or a flight's footprint
    n = np.cross(k[1] - k[0], k[3] - k[0])
    n = n / max(float(np.linalg.norm(n)), 1e-12)
    across = np.abs(d @ n)
    along = np.sqrt(np.maximum(np.einsum("nkj,nkj->nk", d, d) - across**2, 0.0))
    near &= (across <= radius[:, None]) & (along <= reach)
    first = np.argmax(near, axis=1)
    return np.asarray(near.any(axis=1)), np.asarray(q[np.arange(len(place)), first])


def _tube_own(
    c: Component,
    others: Sequence[Component],
    place: FloatArray,
    q: FloatArray,
    near: BoolArray,
    *,
    margin: float = _TIE,
    open_face: tuple[BoolArray, BoolArray] | None = None,
) -> BoolArray:
    """For each place piece (n, 3) of a tube, whether one of its scan points ``q`` (n, k, 3)
    (those where ``near`` (n, k), nearest first) is the tube's own.

    As :func:`_own` (ties to the tube), but for one case: a piece whose points are at best
    ties (none decisively the tube's), the nearest of them with a designed board whose slab
    stops short of the tube's axis (by more than half its radius) and level with the axis
    across that board (within half the radius along its normal). The board's end face then
    touches the tube's side, and the tie is that face at the tangent line, which a present
    tube hides (a ray to it from any side but a steep one passes through the tube): it shows
    the tube absent, and the piece holds nothing of it. Elsewhere the tie stays the tube's:
    where the board covers the axis (a transom flush inside a deck's slab: ``not_observed``,
    never ``missing``) and at a board's corner above or below the axis, which a scanner sees
    past a present tube. (c-8x1-mixed T17, removed under the lift-1 deck: every piece held
    only the plank ends' faces, 22 to 24 mm from its axis, and its place read 100 %
    covered.)"""
    assert isinstance(c.shape, Tube)
    t = c.shape
    piece = np.nonzero(near)[0]  # row-major: each piece's points nearest first
    flat = q[near]
    own = _surface_distance(c, flat)
    dist = np.stack([_surface_distance(o, flat) for o in others])
    nb = dist.argmin(axis=0)
    other = dist[nb, np.arange(len(flat))]
    decisive = own + margin < other
    tie = (own <= other + _TIE) & ~decisive
    r = t.diameter / 2
    along = np.clip((flat - t.start) @ t.direction, 0.0, t.length)
    off = flat - (t.start + along[:, None] * t.direction[None])  # from the axis to the point
    face = np.zeros(len(flat), dtype=bool)
    for j, o in enumerate(others):
        if not isinstance(o.shape, Board) or o.kind is ComponentKind.BASE_PLATE:
            continue
        mine = np.flatnonzero(tie & (other <= own + _TIE) & (nb == j))  # the face: as near
        short = _surface_distance(o, place[piece[mine]]) > r / 2
        face[mine] = short & (np.abs(off[mine] @ o.shape.normal) <= r / 2)
    out = np.zeros(len(place), dtype=bool)
    out[piece[decisive]] = True
    ties = np.flatnonzero(tie)
    pieces, first = np.unique(piece[ties], return_index=True)  # each piece's nearest tie
    nearer = np.bincount(piece[ties], weights=own[ties] + _TIE < other[ties], minlength=len(place))
    held = ~face[ties[first]] | (nearer[pieces] > 0)  # a face's tie or nearer the tube (noise)
    if open_face is not None and len(pieces):
        # ties all with boards: the tube's open face (clear of them) shows it or not
        on_board = np.array([isinstance(o.shape, Board) for o in others])[nb[ties]]
        with_board = np.bincount(piece[ties], weights=on_board, minlength=len(place))
        n_ties = np.bincount(piece[ties], minlength=len(place))
        judged = open_face[0][pieces] & (with_board[pieces] == n_ties[pieces])
        held = np.where(judged, open_face[1][pieces], held)
    out[pieces] |= held
    return out


def _open_face(
    scan: _Scan,
    t: Tube,
    pts: FloatArray,
    boards: Sequence[Component],
    margin: float,
    outward: FloatArray,
) -> tuple[BoolArray, BoolArray]:
    """For each axis point (n, 3) of a tube: whether the tube's surface there has an *open
    face*, a part that faces the scanners (its normal within 60° of ``outward`` in plan) and
    lies farther than ``margin`` from every board in ``boards``; and whether that face shows
    the tube: some point of it (sampled every 22.5° around) has at least two scan points
    within ``margin``, each farther than ``margin`` from every board. A present tube puts its
    points there; the smear of the boards beside an empty place reaches it rarely."""
    n = len(pts)
    none = np.zeros(n, dtype=bool)
    if not n:
        return none, none
    e1, e2 = (f[0] for f in perpendicular_frame(t.direction))
    ang = np.radians(np.arange(0.0, 360.0, 22.5))
    normal = np.cos(ang)[:, None] * e1[None] + np.sin(ang)[:, None] * e2[None]  # (a, 3)
    w = np.array([outward[0], outward[1], 0.0]) / max(float(np.linalg.norm(outward[:2])), 1e-12)
    facing = normal @ w >= 0.5
    if not facing.any():
        return none, none
    surf = (pts[:, None, :] + (t.diameter / 2) * normal[facing][None]).reshape(-1, 3)
    clear = np.ones(len(surf), dtype=bool)
    for b in boards:
        clear &= _surface_distance(b, surf) > margin
    shown = np.zeros(len(surf), dtype=bool)
    if clear.any():
        ok, q = scan.around(surf[clear], margin, _AROUND)
        free = ok.copy()
        for b in boards:
            free[ok] &= _surface_distance(b, q[ok]) > margin
        shown[clear] = free.sum(axis=1) >= 2
    f = int(facing.sum())
    return np.asarray(clear.reshape(n, f).any(axis=1)), np.asarray(shown.reshape(n, f).any(axis=1))


def _own(c: Component, others: Sequence[Component], q: FloatArray, *, confirm: bool) -> BoolArray:
    """For each scan point (n, 3), whether it is ``c``'s: nearer its designed surface than any
    of ``others``'.

    A point within ``_TIE`` of as near both is what the scan cannot tell apart, and it goes
    the safe way: to the component when absence is being shown (a transom flush inside a
    deck's slab is ``not_observed``, never ``missing``), to the neighbour when presence is
    being confirmed (``confirm``: the foot of a toe-board does not confirm a ledger). The
    edge of a deck 4 cm beside a ledger is the deck's either way."""
    own = _surface_distance(c, q)
    other = np.min([_surface_distance(k, q) for k in others], axis=0)
    return np.asarray((own + _TIE < other) if confirm else (own <= other + _TIE))


def _surface_distance(c: Component, p: FloatArray) -> FloatArray:
    """Distance (n,) of points (n, 3) from a designed component's surface, metres: a tube's
    cylinder, a board's slab (see :func:`_slab`), a flight's footprint 0.12 m either side."""
    s = c.shape
    if isinstance(s, Tube):
        return np.asarray(np.abs(segment_distance(p, s.start, s.end) - s.diameter / 2))
    o, e1, e2 = s.corners[0], s.corners[1] - s.corners[0], s.corners[3] - s.corners[0]
    l1, l2 = float(np.linalg.norm(e1)), float(np.linalg.norm(e2))
    n = np.cross(e1, e2)
    n = n / max(float(np.linalg.norm(n)), 1e-12)
    if isinstance(s, Board):
        off, half = _slab(s)
        centre_h = float(off @ n)
    else:
        centre_h, half = 0.0, _STAIR_RADIUS
    q = p - o
    a = q @ (e1 / l1)
    b = q @ (e2 / l2)
    h = q @ n - centre_h
    da = np.maximum(np.maximum(-a, a - l1), 0.0)
    db = np.maximum(np.maximum(-b, b - l2), 0.0)
    dh = np.maximum(np.abs(h) - half, 0.0)
    return np.asarray(np.sqrt(da**2 + db**2 + dh**2))


_BESIDE = 0.15
"""Designed components with pieces this close to a place are beside it (and could hide it)."""
_BESIDE_REACH = 0.3
"""Their pieces this close to the place show how well the scan saw beside it, metres."""


_AROUND = 8
_SIGHT_RAYS = 20000
"""At most about this many rays per component and station are re-cast on the design (a
coarser grid, weighted, beyond it)."""
_SIGHT_HITS = 2.0
"""A place piece is in sight of a station whose grid puts at least this many rays on it that
the scan shows reached it."""
_NOISE_TIES = 2.0
"""On a noisy scan a point must be nearer a tube than a board by this many times the scan's
noise (:func:`_scan_noise`), and at least ``_TIE``, to be decisively the tube's."""
_NOISE_WINDOW = 0.04
"""Scan points this close to an as-built upright's surface measure the scan's noise, metres."""
_NOISE_SAMPLE = 500_000
_MIN_OWN_SHARE = 0.3
"""A matched tube beside a board needs at least this share of the scan points at its place to
be its own (nearer its surface than the board's), else it is not confirmed. On
benchmarks/bench_compliance.py: at most 0.11 where a tube was removed, at least 0.31 on the
present tubes beside boards (SLAM; 0.39 terrestrial)."""


def _own_share(
    c: Component,
    scan: _Scan,
    pieces: _Pieces,
    expected: ScaffoldModel,
    tol: ComplianceTolerances,
) -> float | None:
    """For a tube with a designed board beside its place (within ``_BESIDE``), the share of
    the scan points at its place (the ``_AROUND`` nearest each piece within its radius plus
    ``place_radius``, averaged over the pieces holding any) that are its own: nearer its
    surface than the board's by ``_TIE`` (see :func:`_own`); ``None`` for a board, a
    tube with no board beside it, or a place with under 3 pieces holding points. A
    toe-board's foot and a deck's edge make a line of points that a detector can take for a
    ledger: this is where they show it."""
    on_board = pieces.board[pieces.who]
    if not isinstance(c.shape, Tube) or not on_board.any():
        return None
    place, r = _samples(c)
    dist, _ = cKDTree(place).query(pieces.pts[on_board], k=1, distance_upper_bound=_BESIDE)
    near = np.isfinite(dist)
    if not near.any():
        return None
    ok, q = scan.around(place, r + tol.place_radius, _AROUND)
    held = ok.any(axis=1)
    if held.sum() < 3:
        return None
    beside = [expected.components[int(k)] for k in np.unique(pieces.who[on_board][near])]
    mine = np.zeros(ok.shape)
    mine[ok] = _own(c, beside, q[ok], confirm=True)
    share = mine[held].sum(axis=1) / ok[held].sum(axis=1)
    return float(share.mean())


def _neighbour_coverage(
    seen: BoolArray,
    pts: FloatArray,
    who: IntArray,
    place: FloatArray,
    inward: Sequence[FloatArray],
) -> float:
    """The least seen designed board beside a tube's place: per board with pieces within
    ``_BESIDE`` of the place, the fraction of its pieces within ``_BESIDE_REACH`` that hold
    points; the minimum over them (1 where none is beside it). A ledger hidden under the edge
    of a deck the scan barely saw leaves no points either: the deck beside it says so.

    A board whose close pieces all lie behind the place, towards the building (``inward``,
    one side known), is left out: the scanners stand outside, and from there it hides nothing
    in front of it (a brace in the outer face before the toe-board: c-4x2-long's brace, read
    from the drawing sheet, removed, was ``not_observed`` for a toe-board seen at 31 %)."""
    if not len(pts) or not len(place):
        return 1.0
    dist, at = cKDTree(place).query(pts, k=1, distance_upper_bound=_BESIDE_REACH)
    near = np.isfinite(dist)
    close = dist <= _BESIDE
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
) -> tuple[float, float]:
    """Coverage and count of surround pieces: per bay the component belongs to (its own, or
    for a shared member such as a transom every bay around it), the pieces inside that bay
    clear of its end columns; the least seen bay decides. Without bays: all pieces."""
    if c.bay is not None and c.bay in bays:
        mine = [bays[c.bay]]
    else:
        centre = c.centre
        mine = [b for b in bays.values() if _in_bay(centre[None], b.corners, along, 0.1, 0.1)[0]]
    if not mine:
        return _per_component(seen, who), float(len(seen))
    worst = (np.inf, 0.0)
    for b in mine:
        inside = _in_bay(pts, b.corners, along, -_COLUMN_CLEAR, 0.1)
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
    across = np.array([-along[1], along[0]])
    s, t = corners[:, :2] @ along, corners[:, :2] @ across
    ps, pt = pts[:, :2] @ along, pts[:, :2] @ across
    in_s = (ps >= s.min() - margin_s) & (ps <= s.max() + margin_s)
    return np.asarray(in_s & (pt >= t.min() - margin_t) & (pt <= t.max() + margin_t))


def _unmatched_item(
    comp: Component, ev: dict[str, float], tol: ComplianceTolerances
) -> ComplianceItem:
    place, around = ev["place_coverage"], ev["surround_coverage"]
    name = f"{comp.kind.value} {comp.id}"
    hidden = ev.get("hidden_pieces", 0.0)
    total = ev["place_pieces"] + ev["shared_pieces"] + hidden
    if ev["place_pieces"] + hidden < _MIN_OWN * total:
        status = Verdict.NOT_OBSERVED
        msg = f"{name} not resolved: its place lies against other components, the scan cannot tell"
    elif ev.get("in_sight", 1.0) < _MIN_OWN:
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
