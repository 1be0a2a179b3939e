"""Whose points: whether a scan point at a component's place is its own, a neighbour's or a tie.

A point is a component's when it lies nearer its designed surface than any neighbour's. A point
the scan cannot tell apart (within ``tie`` of as near both) goes the safe way: to the
component when its absence is being shown, to the neighbour when its presence is being
confirmed. The cases where a tie shows a tube absent (a board's end face at its side) and where
a tube's open face decides are described at :func:`own_points` and its helpers.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.spatial import cKDTree

from scaffscan.compliance._params import EvidenceParams
from scaffscan.compliance._pieces import Pieces, samples, surface_distance
from scaffscan.compliance._scan import Scan
from scaffscan.compliance._types import ComplianceTolerances
from scaffscan.geometry import perpendicular_frame
from scaffscan.model import Board, Component, ComponentKind, ScaffoldModel, Tube
from scaffscan.typing import BoolArray, FloatArray, IntArray

__all__ = ["own", "own_points", "own_share"]


def own_points(
    scan: Scan,
    c: Component,
    place: FloatArray,
    radius: FloatArray,
    mine: FloatArray,
    pts: FloatArray,
    who: IntArray,
    expected: ScaffoldModel,
    reach: float,
    p: EvidenceParams,
    *,
    margin: float,
    outward: FloatArray | None = None,
) -> BoolArray:
    """For each place piece of ``c``, whether it holds a scan point (within ``radius``) that
    is its own (see :func:`own`, ties to the component: absence is being shown). A board's
    piece is judged by its nearest point on its cell (see :func:`_board_nearest`); a tube's
    by its ``around`` nearest, any of them its own (see :func:`_tube_own`); ``margin``: how
    much nearer a tube than a board a scan point must be to be decisively the tube's."""
    if not len(place):
        return np.zeros(0, dtype=bool)
    lo, hi = mine.min(axis=0) - p.beside_reach, mine.max(axis=0) + p.beside_reach
    box = ((pts >= lo) & (pts <= hi)).all(axis=1)
    k_self = expected.index_of(c.id)
    others = [expected.components[int(k)] for k in np.unique(who[box]) if k != k_self]
    if isinstance(c.shape, Tube):
        near, q = scan.around(place, float(radius.max()), p.around)
        near &= np.linalg.norm(q - place[:, None], axis=2) <= radius[:, None]
        if not others or not near.any():
            return np.asarray(near.any(axis=1))
        boards = [o for o in others if isinstance(o.shape, Board)]
        face = None
        if outward is not None and boards:
            face = _open_face(scan, c.shape, place, boards, margin, outward, p)
        return _tube_own(c, others, place, q, near, p, margin=margin, open_face=face)
    ok, q = _board_nearest(scan, c, place, radius, reach, p)
    if not ok.any() or not others:
        return ok
    out = ok.copy()
    out[ok] = own(c, others, q[ok], p, confirm=False)
    return out


def _board_nearest(
    scan: Scan,
    c: Component,
    place: FloatArray,
    radius: FloatArray,
    reach: float,
    p: EvidenceParams,
) -> tuple[BoolArray, FloatArray]:
    """For each place piece (n, 3) of a board, whether a scan point lies within ``radius``
    of it across the board's face and within ``reach`` (``place_radius``) along it, and the
    nearest such point (n, 3). Along the face a piece stands for its own cell: a ball of the
    slab's radius around a toe-board's one row of pieces reached the crown of the ledger
    under its foot, 7 cm down (c-slam-3x2-long TB1, removed: its place read 100 % covered
    by the ledger's points)."""
    near, q = scan.around(place, float(radius.max()), p.around)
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
    p: EvidenceParams,
    *,
    margin: float,
    open_face: tuple[BoolArray, BoolArray] | None = None,
) -> BoolArray:
    """For each place piece (n, 3) of a tube, whether one of its scan points ``q`` (n, k, 3)
    (those where ``near`` (n, k), nearest first) is the tube's own.

    As :func:`own` (ties to the tube), but for one case: a piece whose points are at best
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
    tie_m = p.tie
    piece = np.nonzero(near)[0]  # row-major: each piece's points nearest first
    flat = q[near]
    own_d = surface_distance(c, flat, p)
    dist = np.stack([surface_distance(o, flat, p) for o in others])
    nb = dist.argmin(axis=0)
    other = dist[nb, np.arange(len(flat))]
    decisive = own_d + margin < other
    tie = (own_d <= other + tie_m) & ~decisive
    r = t.diameter / 2
    along = np.clip((flat - t.start) @ t.direction, 0.0, t.length)
    off = flat - (t.start + along[:, None] * t.direction[None])  # from the axis to the point
    face = np.zeros(len(flat), dtype=bool)
    for j, o in enumerate(others):
        if not isinstance(o.shape, Board) or o.kind is ComponentKind.BASE_PLATE:
            continue
        mine = np.flatnonzero(tie & (other <= own_d + tie_m) & (nb == j))  # the face: as near
        short = surface_distance(o, place[piece[mine]], p) > r / 2
        face[mine] = short & (np.abs(off[mine] @ o.shape.normal) <= r / 2)
    out = np.zeros(len(place), dtype=bool)
    out[piece[decisive]] = True
    ties = np.flatnonzero(tie)
    pieces, first = np.unique(piece[ties], return_index=True)  # each piece's nearest tie
    nearer = np.bincount(
        piece[ties], weights=own_d[ties] + tie_m < other[ties], minlength=len(place)
    )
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
    scan: Scan,
    t: Tube,
    pts: FloatArray,
    boards: Sequence[Component],
    margin: float,
    outward: FloatArray,
    p: EvidenceParams,
) -> tuple[BoolArray, BoolArray]:
    """For each axis point (n, 3) of a tube: whether the tube's surface there has an *open
    face*, a part that faces the scanners (its normal within 60° of ``outward`` in plan:
    ``open_face_cos``) and lies farther than ``margin`` from every board in ``boards``; and
    whether that face shows the tube: some point of it (sampled every ``open_face_step_deg``
    around) has at least ``open_face_points`` scan points within ``margin``, each farther than
    ``margin`` from every board. A present tube puts its points there; the smear of the boards
    beside an empty place reaches it rarely."""
    n = len(pts)
    none = np.zeros(n, dtype=bool)
    if not n:
        return none, none
    e1, e2 = (f[0] for f in perpendicular_frame(t.direction))
    ang = np.radians(np.arange(0.0, 360.0, p.open_face_step_deg))
    normal = np.cos(ang)[:, None] * e1[None] + np.sin(ang)[:, None] * e2[None]  # (a, 3)
    w = np.array([outward[0], outward[1], 0.0]) / max(float(np.linalg.norm(outward[:2])), 1e-12)
    facing = normal @ w >= p.open_face_cos
    if not facing.any():
        return none, none
    surf = (pts[:, None, :] + (t.diameter / 2) * normal[facing][None]).reshape(-1, 3)
    clear = np.ones(len(surf), dtype=bool)
    for b in boards:
        clear &= surface_distance(b, surf, p) > margin
    shown = np.zeros(len(surf), dtype=bool)
    if clear.any():
        ok, q = scan.around(surf[clear], margin, p.around)
        free = ok.copy()
        for b in boards:
            free[ok] &= surface_distance(b, q[ok], p) > margin
        shown[clear] = free.sum(axis=1) >= p.open_face_points
    f = int(facing.sum())
    return np.asarray(clear.reshape(n, f).any(axis=1)), np.asarray(shown.reshape(n, f).any(axis=1))


def own(
    c: Component, others: Sequence[Component], q: FloatArray, p: EvidenceParams, *, confirm: bool
) -> BoolArray:
    """For each scan point (n, 3), whether it is ``c``'s: nearer its designed surface than any
    of ``others``'.

    A point within ``tie`` of as near both is what the scan cannot tell apart, and it goes
    the safe way: to the component when absence is being shown (a transom flush inside a
    deck's slab is ``not_observed``, never ``missing``), to the neighbour when presence is
    being confirmed (``confirm``: the foot of a toe-board does not confirm a ledger). The
    edge of a deck 4 cm beside a ledger is the deck's either way."""
    mine = surface_distance(c, q, p)
    other = np.min([surface_distance(k, q, p) for k in others], axis=0)
    return np.asarray((mine + p.tie < other) if confirm else (mine <= other + p.tie))


def own_share(
    c: Component,
    scan: Scan,
    pieces: Pieces,
    expected: ScaffoldModel,
    tol: ComplianceTolerances,
    p: EvidenceParams,
) -> float | None:
    """For a tube with a designed board beside its place (within ``beside``), the share of
    the scan points at its place (the ``around`` nearest each piece within its radius plus
    ``place_radius``, averaged over the pieces holding any) that are its own: nearer its
    surface than the board's by ``tie`` (see :func:`own`); ``None`` for a board, a tube with
    no board beside it, or a place with under ``min_share_pieces`` pieces holding points. A
    toe-board's foot and a deck's edge make a line of points that a detector can take for a
    ledger: this is where they show it."""
    on_board = pieces.board[pieces.who]
    if not isinstance(c.shape, Tube) or not on_board.any():
        return None
    place, r = samples(c, p)
    dist, _ = cKDTree(place).query(pieces.pts[on_board], k=1, distance_upper_bound=p.beside)
    near = np.isfinite(dist)
    if not near.any():
        return None
    ok, q = scan.around(place, r + tol.place_radius, p.around)
    held = ok.any(axis=1)
    if held.sum() < p.min_share_pieces:
        return None
    beside = [expected.components[int(k)] for k in np.unique(pieces.who[on_board][near])]
    mine = np.zeros(ok.shape)
    mine[ok] = own(c, beside, q[ok], p, confirm=True)
    share = mine[held].sum(axis=1) / ok[held].sum(axis=1)
    return float(share.mean())
