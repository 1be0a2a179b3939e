"""Bays and lifts from the uprights and horizontals that :func:`assign_roles` found.

1. **Columns.** Uprights are grouped in plan by their axes extended to the ground (stacked
   standards and fragments of one column fall together). A column's base is the foot of its
   lowest tube where that is near the ground (within ``BayParams.foot_on_ground``: an
   out-of-plumb upright is tilted about its foot), else the axis extended to the ground, or,
   for a tube within ``BayParams.near_plumb_deg`` of plumb, its low end's plan position (a
   part seen from afar is not known well enough in tilt to carry it down).
2. **Rectangles.** The bases are triangulated (Delaunay); two triangles sharing an edge whose four
   corners make a rectangle (every angle within ``angle_tolerance_deg`` of 90°, opposite sides
   equal within ``side_tolerance`` or ``BayParams.side_share`` of a side, whichever is more) are
   a bay. Best-shaped rectangles are taken first;
   a triangle serves one bay. Bay size is not judged beyond ``min_side``/``max_side``: an
   oversized bay is one long bay, a finding for the rules.
3. **A missing upright.** A triangle left over with a right angle is a bay whose fourth upright was
   not seen when horizontal members (ledgers, transoms, guardrails) end within
   ``node_tolerance`` of the missing corner: the frame shows the node the upright should hold.
   The corner is then completed as a parallelogram and its entry in ``Bay.uprights`` is ``""``
   (no upright seen there; the rules report it).
4. **Order and lifts.** Bays are numbered ``B1``, ``B2``, ... along the façade (the direction of
   the ledgers, pointing towards +x), corners ordered inner-start, inner-end, outer-end,
   outer-start. The lift levels are shared along the run: lift k lies at the median top (axis
   height plus the tube's radius, the deck level) of every ledger and transom of lift k in the
   scaffold. A bay has lift k where its frame shows it: a ledger or transom of that lift on one
   of its edges (the bay's level is then the median of those), or a guardrail of that lift on
   one of its edges (standing above the deck; the shared level is used). A full ring of members
   is not needed, and a lift with no member on the bay's edges is not given.
   ``stair`` stays ``None`` and ``platform`` ``None``: later stages fill them.
5. **Members' bays.** A ledger, guardrail or brace lying on the edge of exactly one bay gets that
   bay; on an edge two bays share (a transom's line), or on no bay's edge, ``bay=None``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, fields, replace
from typing import cast

import numpy as np
from scipy.spatial import Delaunay, QhullError

from scaffscan._validate import check_positive, check_range
from scaffscan.errors import InvalidInputError
from scaffscan.model import Bay, Component, ComponentKind, Lift, Tube
from scaffscan.typing import FloatArray

__all__ = ["BayParams", "detect_bays"]

_MEMBERS = (ComponentKind.LEDGER, ComponentKind.GUARDRAIL, ComponentKind.BRACE)
"""Members that take the bay on whose edge they lie."""
_FRAME = (ComponentKind.LEDGER, ComponentKind.TRANSOM, ComponentKind.GUARDRAIL)
"""Members whose ends show the node of an upright that was not seen."""


@dataclass(frozen=True, kw_only=True)
class BayParams:
    """Thresholds of :func:`detect_bays` that are not its keyword options; the defaults are the
    tuned ones.

    Examples
    --------
    >>> BayParams().side_share
    0.05
    >>> BayParams(foot_on_ground=0.3).foot_on_ground
    0.3
    """

    foot_on_ground: float = 0.5
    """A column's base is its lowest upright's own low end where that lies within this height of
    the ground (an out-of-plumb upright is tilted about its foot), else the axis extended to the
    ground, metres."""
    near_plumb_deg: float = 1.5
    """A column whose lowest upright's low end is higher than ``foot_on_ground`` stands under
    that end where the upright is within this of plumb (degrees): a fit of a part seen from
    afar is not known well enough in tilt to carry a degree down to the ground (1.8 m down,
    5 cm in plan: a bay lost); a leaning upright beyond it is followed down its axis."""
    side_share: float = 0.05
    """Opposite sides of a bay may differ by this share of a side where that is more than
    ``side_tolerance`` (a long bay is allowed a larger error), fraction in (0, 1]."""
    regular_share: float = 0.03
    """:func:`complete_bays`: bay lengths this share apart are one regular length, and a bay
    is ``k`` regular bays where its length is within this share (per bay) of ``k`` of them,
    fraction in (0, 1]."""
    hidden_margin: float = 0.1
    """:func:`complete_bays`: a sheet hides this much past its outline's edges along the
    façade (an upright on its edge line is half behind it), and a member must cross a placed
    column by more than this to be cut there, metres."""
    gap_hidden: float = 0.5
    """:func:`complete_bays`: a gap between two bays holds bays where hidden spans cover at
    least this fraction of it, in (0, 1]."""
    piece_reach: float = 0.04
    """:func:`complete_bays`: points within this of a cut piece's axis show it, metres (the
    tube's radius plus noise)."""
    node_margin: float = 0.1
    """:func:`complete_bays`: points this near either end of a cut piece do not count (the
    node's fittings and the next bay's members), metres."""
    corner_reach: float = 0.08
    """:func:`complete_bays`: an upright stands at a placed bay's corner where its foot, or
    the points of one seen in part, lie within this plan distance of it, metres."""
    upright_bins: float = 0.6
    """:func:`complete_bays`: an upright seen in part holds points in at least this fraction
    of the 0.25 m height bins from the ground to the uprights' top, in (0, 1]."""
    system_lengths: tuple[float, ...] = (0.73, 1.09, 1.4, 1.57, 2.07, 2.57, 3.07)
    """:func:`complete_bays`: the bay lengths system ledgers come in (node to node), metres: a
    long bay over a hidden column is two of them, a gap holds bays of the one that fits it."""

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "system_lengths":
                try:
                    sizes = tuple(check_positive(float(v), name=f.name) for v in value)
                except (TypeError, ValueError):
                    raise InvalidInputError(
                        f"bay parameter system_lengths must be lengths in metres; got {value!r}"
                    ) from None
                if not sizes or any(isinstance(v, bool) for v in value):
                    raise InvalidInputError(
                        f"bay parameter system_lengths must be lengths in metres; got {value!r}"
                    )
                object.__setattr__(self, f.name, tuple(sorted(sizes)))
                continue
            if isinstance(value, np.number):
                value = value.item()
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise InvalidInputError(f"bay parameter {f.name} must be a number; got {value!r}")
            v = check_positive(value, name=f.name)
            if f.name in ("side_share", "regular_share", "gap_hidden", "upright_bins"):
                v = check_range(v, name=f.name, low=0.0, high=1.0)
            object.__setattr__(self, f.name, v)


@dataclass(frozen=True)
class _RectShape:
    """What four corners must be to make a bay: corner angles within ``angle_tol`` of 90°
    (degrees), opposite sides equal within ``max(side_tol, side_share * side)`` and every side
    from ``min_side`` to ``max_side`` (metres)."""

    angle_tol: float
    side_tol: float
    min_side: float
    max_side: float
    side_share: float

    def error(self, q: FloatArray) -> float | None:
        """Largest corner-angle deviation from 90° (degrees) of an ordered quad (4, 2), or None
        where it is no bay."""
        e = np.roll(q, -1, axis=0) - q
        side = np.linalg.norm(e, axis=1)
        if side.min() < self.min_side or side.max() > self.max_side:
            return None
        for k in (0, 1):
            if abs(side[k] - side[k + 2]) > max(self.side_tol, self.side_share * side[k]):
                return None
        u = e / side[:, None]
        cosang = np.abs(np.sum(u * np.roll(u, 1, axis=0), axis=1))
        dev = float(np.degrees(np.arcsin(np.clip(cosang, 0.0, 1.0))).max())
        return dev if dev <= self.angle_tol else None


def _columns(
    uprights: list[Component],
    ground_z: float,
    eps: float,
    foot_on_ground: float,
    near_plumb_deg: float = 90.0,
) -> tuple[FloatArray, list[str], list[str]]:
    """Column bases (m, 2), the id of each column's lowest upright, and its side attr."""
    ends = [_low(cast(Tube, c.shape)) for c in uprights]
    lo = np.array([e[0] for e in ends]).reshape(-1, 3)
    hi = np.array([e[1] for e in ends]).reshape(-1, 3)
    v = hi - lo
    foot = lo[:, :2] + v[:, :2] * ((ground_z - lo[:, 2]) / v[:, 2])[:, None]
    lean = np.degrees(np.arctan2(np.linalg.norm(v[:, :2], axis=1), np.abs(v[:, 2])))
    under = np.where((lean < near_plumb_deg)[:, None], lo[:, :2], foot)
    n = len(uprights)
    label = np.arange(n)
    for i in range(n):  # single linkage, few hundred uprights at most
        near = np.nonzero(np.linalg.norm(foot - foot[i], axis=1) < eps)[0]
        label[np.isin(label, label[near])] = label[near].min()
    bases, ids, sides = [], [], []
    for g in np.unique(label):
        members = np.nonzero(label == g)[0]
        first = members[np.argmin(lo[members, 2])]
        bases.append(lo[first, :2] if lo[first, 2] - ground_z <= foot_on_ground else under[first])
        ids.append(uprights[first].id)
        sides.append(str(uprights[first].attrs.get("side", "")))
    return np.array(bases).reshape(-1, 2), ids, sides


def _low(t: Tube) -> tuple[FloatArray, FloatArray]:
    return (t.start, t.end) if t.start[2] <= t.end[2] else (t.end, t.start)


def _frame(components: Sequence[Component], bases: FloatArray) -> FloatArray:
    """Unit along-façade plan vector (2,), pointing towards +x."""
    d = [
        c.shape.end - c.shape.start
        for c in components
        if c.kind is ComponentKind.LEDGER and isinstance(c.shape, Tube)
    ]
    a: FloatArray
    if d:
        dd = np.array(d)
        w = np.linalg.norm(dd[:, :2], axis=1)
        th = np.arctan2(dd[:, 1], dd[:, 0])
        ang = 0.5 * np.arctan2(float(np.sum(w * np.sin(2 * th))), np.sum(w * np.cos(2 * th)))
        a = np.array([np.cos(ang), np.sin(ang)])
    elif len(bases) >= 2:
        _, _, vt = np.linalg.svd(bases - bases.mean(axis=0), full_matrices=False)
        a = np.asarray(vt[0], dtype=np.float64)
    else:
        a = np.array([1.0, 0.0])
    if a[0] < -1e-9 or (abs(a[0]) <= 1e-9 and a[1] < 0):
        a = -a
    return a


def _ordered(quad: FloatArray) -> FloatArray:
    """Four plan points (4, 2) in order around their centre."""
    c = quad.mean(axis=0)
    return np.asarray(quad[np.argsort(np.arctan2(quad[:, 1] - c[1], quad[:, 0] - c[0]))])


def _touching(segs: FloatArray, quads: list[FloatArray], tol: float) -> FloatArray:
    """Boolean (m, n_bays): plan segment ``segs[i]`` (2, 2) lies on an edge of bay j."""
    if not quads or len(segs) == 0:
        return np.zeros((len(segs), len(quads)), dtype=bool)
    q = np.array(quads)  # (n, 4, 2)
    a = q.reshape(-1, 2)
    e = np.roll(q, -1, axis=1).reshape(-1, 2) - a  # (4n, 2)
    ln = np.linalg.norm(e, axis=1)
    u = e / ln[:, None]
    rel = segs[:, :, None, :] - a[None, None, :, :]  # (m, 2, 4n, 2)
    off = np.abs(rel[..., 0] * u[:, 1] - rel[..., 1] * u[:, 0]).max(axis=1)  # (m, 4n)
    mid = (rel * u).sum(axis=-1).mean(axis=1)
    on = (off <= tol) & (mid > 0.0) & (mid < ln)
    return np.asarray(on.reshape(len(segs), len(quads), 4).any(axis=2))


def detect_bays(
    components: Sequence[Component],
    *,
    ground_z: float = 0.0,
    angle_tolerance_deg: float = 8.0,
    side_tolerance: float = 0.06,
    min_side: float = 0.3,
    max_side: float = 6.0,
    merge_distance: float = 0.15,
    node_tolerance: float = 0.2,
    edge_tolerance: float = 0.15,
    params: BayParams | None = None,
) -> tuple[tuple[Bay, ...], list[Component]]:
    """Find the bays between the uprights, their lifts, and the bay of each per-bay member.

    Parameters
    ----------
    components : sequence of Component
        Tube components with roles, as from :func:`assign_roles` (others pass through).
    ground_z : float
        Ground level, metres; the bays' corners lie on it.
    angle_tolerance_deg : float
        Largest deviation of a bay's corner angles from 90°, degrees.
    side_tolerance : float
        Opposite sides of a bay differ by at most this or ``BayParams.side_share`` of a side,
        whichever is more, metres.
    min_side, max_side : float
        Range of a bay's side lengths, metres.
    merge_distance : float
        Upright feet closer than this in plan are one column, metres.
    node_tolerance : float
        Distance from a missing corner within which horizontal members must end for a bay with
        three uprights to be reported, metres.
    edge_tolerance : float
        Plan distance within which a member lies on a bay's edge, metres.
    params : BayParams, optional
        The stage's other thresholds (see :class:`BayParams`); default ``BayParams()``.

    Returns
    -------
    bays : tuple of Bay
        Ordered along the façade, ids ``B1``, ``B2``, ...; ``stair=None`` and every
        ``Lift.platform=None`` (later stages set them).
    components : list of Component
        The input, with ``bay`` set from these bays for ledgers, guardrails and braces.

    Raises
    ------
    InvalidInputError
        For components that are not Component, an option out of range or ``params`` that is
        not a BayParams.

    Examples
    --------
    >>> from scaffscan.model import Tube
    >>> ups = [Component(f"U{i}", "upright", Tube([x, y, 0.15], [x, y, 4.0]))
    ...        for i, (x, y) in enumerate([(0, .3), (2.07, .3), (0, 1.03), (2.07, 1.03)])]
    >>> bays, _ = detect_bays(ups)
    >>> [b.id for b in bays], round(bays[0].length, 2), round(bays[0].width, 2)
    (['B1'], 2.07, 0.73)
    """
    comps = list(components)
    for i, c in enumerate(comps):
        if not isinstance(c, Component):
            raise InvalidInputError(f"components[{i}] must be a Component; got {type(c).__name__}")
    ground_z = check_range(ground_z, name="ground_z", low=-1e7, high=1e7)
    angle_tol = check_range(angle_tolerance_deg, name="angle_tolerance_deg", low=0.0, high=45.0)
    side_tol = check_positive(side_tolerance, name="side_tolerance")
    eps = check_positive(merge_distance, name="merge_distance")
    node_tol = check_positive(node_tolerance, name="node_tolerance")
    edge_tol = check_positive(edge_tolerance, name="edge_tolerance")
    p = _checked_params(params)
    uprights = [c for c in comps if c.kind is ComponentKind.UPRIGHT and isinstance(c.shape, Tube)]
    if len(uprights) < 3:
        return (), comps
    bases, col_ids, col_sides = _columns(
        uprights, ground_z, eps, p.foot_on_ground, p.near_plumb_deg
    )
    if len(bases) < 3:
        return (), comps
    try:
        tri = Delaunay(bases)
    except QhullError:  # all columns on one line: no bay
        return (), comps
    shape = _RectShape(angle_tol, side_tol, min_side, max_side, p.side_share)
    quads, used = _rectangles(tri, bases, col_ids, shape)
    _add_bays_missing_an_upright(
        quads, used, tri.simplices, bases, col_ids, _frame_ends(comps), shape, eps, node_tol
    )
    a = _frame(comps, bases)
    b = _outwards(a, bases, col_sides)
    quads.sort(key=lambda qd: float(qd[0].mean(axis=0) @ a))
    bays, plan_corners = _numbered_bays(quads, a, b, ground_z)
    return _members_and_lifts(comps, bays, plan_corners, edge_tol)


def _checked_params(params: BayParams | None) -> BayParams:
    if params is None:
        return BayParams()
    if not isinstance(params, BayParams):
        raise InvalidInputError(f"params must be a BayParams; got {type(params).__name__}")
    return params


_Quad = tuple[FloatArray, list[str]]
"""A bay's plan corners (4, 2) in order around its centre, and the upright id at each ("" where
none was seen)."""


def _rectangles(
    tri: Delaunay, bases: FloatArray, col_ids: list[str], shape: _RectShape
) -> tuple[list[_Quad], set[int]]:
    """Bays from pairs of triangles sharing an edge whose corners make a rectangle, the best
    shaped first, each triangle in one bay; and the triangles used."""
    simplices = tri.simplices
    cands: list[tuple[float, int, int, tuple[int, ...]]] = []
    for t, nbrs in enumerate(tri.neighbors):
        for u in nbrs:
            if u <= t:
                continue
            verts = tuple(sorted(set(simplices[t]) | set(simplices[u])))
            if len(verts) != 4:
                continue
            q = _ordered(bases[list(verts)])
            err = shape.error(q)
            if err is not None:
                cands.append((err, t, int(u), verts))
    used: set[int] = set()
    quads: list[_Quad] = []
    for _err, t, u, verts in sorted(cands):
        if t in used or u in used:
            continue
        used |= {t, u}
        order = np.argsort(
            np.arctan2(*(bases[list(verts)] - bases[list(verts)].mean(axis=0)).T[::-1])
        )
        vs = [verts[k] for k in order]
        quads.append((bases[vs], [col_ids[v] for v in vs]))
    return quads, used


def _frame_ends(comps: Sequence[Component]) -> FloatArray:
    """The plan ends (m, 2) of the ledgers, transoms and guardrails."""
    return np.array(
        [
            p[:2]
            for c in comps
            if c.kind in _FRAME and isinstance(c.shape, Tube)
            for p in c.shape.axis
        ]
    ).reshape(-1, 2)


def _add_bays_missing_an_upright(
    quads: list[_Quad],
    used: set[int],
    simplices: np.ndarray,
    bases: FloatArray,
    col_ids: list[str],
    ends: FloatArray,
    shape: _RectShape,
    eps: float,
    node_tol: float,
) -> None:
    """Add to ``quads`` (and ``used``) the bays whose fourth upright was not seen: a triangle
    left over with a right angle, the frame's member ``ends`` within ``node_tol`` of the missing
    corner, overlapping no bay found."""
    for t, simplex in enumerate(simplices):
        if t in used:
            continue
        for k in range(3):
            v, p, r = simplex[k], simplex[(k + 1) % 3], simplex[(k + 2) % 3]
            missing = bases[p] + bases[r] - bases[v]
            if np.min(np.linalg.norm(bases - missing, axis=1)) < eps:
                continue  # the corner has an upright; a rectangle would have been found
            q = _ordered(np.stack([bases[v], bases[p], missing, bases[r]]))
            if shape.error(q) is None:
                continue
            if len(ends) == 0 or np.min(np.linalg.norm(ends - missing, axis=1)) > node_tol:
                continue
            centre = q.mean(axis=0)
            if any(_inside(centre, b) or _inside(b.mean(axis=0), q) for b, _ in quads):
                continue
            id_at = {
                tuple(bases[v]): col_ids[v],
                tuple(bases[p]): col_ids[p],
                tuple(bases[r]): col_ids[r],
            }
            quads.append((q, [id_at.get(tuple(x), "") for x in q]))
            used.add(t)
            break


def _outwards(a: FloatArray, bases: FloatArray, col_sides: list[str]) -> FloatArray:
    """The across-façade plan vector (2,): ``a`` turned 90° anticlockwise, or the other way
    where the outer columns lie on the other side of the inner ones."""
    b = np.array([-a[1], a[0]])
    inner = [bases[i] for i, s in enumerate(col_sides) if s == "inner"]
    outer = [bases[i] for i, s in enumerate(col_sides) if s == "outer"]
    if inner and outer and float(np.mean(outer, axis=0) @ b) < float(np.mean(inner, axis=0) @ b):
        b = -b
    return b


def _numbered_bays(
    quads: list[_Quad], a: FloatArray, b: FloatArray, ground_z: float
) -> tuple[list[Bay], list[FloatArray]]:
    """Bays ``B1``, ``B2``, ... of the quads (in façade order), corners ordered inner-start,
    inner-end, outer-end, outer-start; and their plan corners (4, 2) in that order."""
    bays: list[Bay] = []
    plan_corners: list[FloatArray] = []
    for n, (q, ids) in enumerate(quads, start=1):
        rel = q - q.mean(axis=0)
        s, t = rel @ a, rel @ b
        slot = np.where(t < 0, np.where(s < 0, 0, 1), np.where(s < 0, 3, 2))
        if len(set(slot.tolist())) != 4:  # a rectangle turned 45° to the façade
            slot = np.arange(4)
        order = np.argsort(slot)
        corners = np.column_stack([q[order], np.full(4, ground_z)])
        plan_corners.append(q[order])
        bays.append(Bay(f"B{n}", corners, uprights=tuple(ids[k] for k in order)))
    return bays, plan_corners


def _members_and_lifts(
    comps: list[Component], bays: list[Bay], plan_corners: list[FloatArray], edge_tol: float
) -> tuple[tuple[Bay, ...], list[Component]]:
    """The bays with their lifts, and the components with the bays of the members on their
    edges (a member on one bay's edge gets that bay; on a shared edge or none, ``None``)."""
    levels: list[dict[int, list[float]]] = [{} for _ in bays]
    out: list[Component] = []
    wanted = [
        i
        for i, c in enumerate(comps)
        if isinstance(c.shape, Tube) and c.kind in (*_MEMBERS, ComponentKind.TRANSOM)
    ]
    segs = np.array([cast(Tube, comps[i].shape).axis[:, :2] for i in wanted]).reshape(-1, 2, 2)
    touch = dict(zip(wanted, _touching(segs, plan_corners, edge_tol), strict=True))
    shared: dict[int, list[float]] = {}  # lift -> deck tops of every ledger and transom
    framed: list[set[int]] = [set() for _ in bays]  # lifts with a guardrail on the bay's edge
    for i, c in enumerate(comps):
        if i not in touch or not isinstance(c.shape, Tube):
            out.append(c)
            continue
        touching = np.nonzero(touch[i])[0].tolist()
        if c.kind in (ComponentKind.LEDGER, ComponentKind.TRANSOM) and c.lift and c.lift >= 1:
            top = float(c.shape.centre[2] + c.shape.diameter / 2)
            shared.setdefault(int(c.lift), []).append(top)
            for j in touching:
                levels[j].setdefault(int(c.lift), []).append(top)
        if c.kind is ComponentKind.GUARDRAIL and c.lift and c.lift >= 1:
            for j in touching:
                framed[j].add(int(c.lift))
        if c.kind in _MEMBERS:
            bay = bays[touching[0]].id if len(touching) == 1 else None
            c = replace(c, bay=bay)
        out.append(c)
    return _with_lifts(bays, levels, shared, framed), out


def _with_lifts(
    bays: list[Bay],
    levels: list[dict[int, list[float]]],
    shared: dict[int, list[float]],
    framed: list[set[int]],
) -> tuple[Bay, ...]:
    """The bays with the lifts their frames show.

    Lift k lies at the median of ``shared[k]`` (the deck tops of every ledger and transom of
    lift k); a bay has it where a ledger or transom of lift k is on its edges (``levels[j]``,
    the bay's level then their median) or a guardrail of it (``framed[j]``; the shared level).
    """
    level_z = {k: float(np.median(zs)) for k, zs in shared.items()}
    lifts_of: list[tuple[Lift, ...]] = []
    for j in range(len(bays)):
        ks = sorted((set(levels[j]) | framed[j]) & set(level_z))
        lifts_of.append(
            tuple(
                Lift(lift=k, z=float(np.median(levels[j][k])) if k in levels[j] else level_z[k])
                for k in ks
            )
        )
    return tuple(replace(bay, lifts=lifts_of[j]) for j, bay in enumerate(bays))


def _inside(p: FloatArray, quad: FloatArray) -> bool:
    """Whether plan point p (2,) lies inside the convex quad (4, 2) ordered around itself."""
    e = np.roll(quad, -1, axis=0) - quad
    r = p - quad
    cross = e[:, 0] * r[:, 1] - e[:, 1] * r[:, 0]
    return bool(np.all(cross > 0) or np.all(cross < 0))
