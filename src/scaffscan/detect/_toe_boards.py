"""Toe-boards: vertical boards standing on a platform's edges.

For each side of each platform, points within ``reach`` of the edge in plan (outside or inside),
from just above the deck to ``max_height`` above it, are searched for one or two faces parallel
to the edge (normals are not used: on a 15 mm-noise SLAM scan a board's normals scatter); the
board's outer and inner faces, where both are seen, give its thickness. Grid coverage along the
edge keeps a continuous band and rejects what is not a board: uprights at the corners are short
blobs, guardrails stand higher (0.5 and 1 m) than the window, the ledger under the edge lies below
the deck. The board's height is the band's vertical extent from the deck (or from its own lowest
point, where it stands clear of a sagging deck).

A lift where no deck was found (the planks taken away, the toe-boards left) is searched the same
way along its bay's edges, the upright axes standing in for the deck's edges and the lift's level
(its ledgers' tops) for the deck's top; with no deck to hide its foot, a board there must reach
down to that level, or it is only part of a board (its height would be read short).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, cast

import numpy as np

from scaffscan._validate import check_positive
from scaffscan.cloud import PointCloud
from scaffscan.detect._blind_spots import blind_discs, check_stations, in_blind
from scaffscan.detect._inputs import _check_cloud
from scaffscan.detect._param_check import check_params_type
from scaffscan.detect._toe_board_params import ToeBoardParams
from scaffscan.errors import InvalidInputError
from scaffscan.model import TUBE_DIAMETER, Bay, Board, Component, ComponentKind
from scaffscan.typing import ArrayLike, BoolArray, FloatArray

__all__ = ["detect_toe_boards"]

NOMINAL_TOE_BOARD_THICKNESS = 0.03
"""Toe-board thickness assumed where only one face is seen, metres."""


def detect_toe_boards(
    cloud: PointCloud,
    platforms: Sequence[Component],
    *,
    bays: Sequence[Bay] = (),
    wall_y: float | None = None,
    reach: float = 0.10,
    max_height: float = 0.35,
    min_height: float = 0.05,
    min_coverage: float = 0.6,
    min_points: int = 20,
    nominal_thickness: float = NOMINAL_TOE_BOARD_THICKNESS,
    stations: ArrayLike | None = None,
    params: ToeBoardParams | None = None,
) -> list[Component]:
    """Toe-boards along the edges of the platforms found, one per platform side that has one.

    Parameters
    ----------
    cloud : PointCloud
        In the local levelled frame, metres.
    platforms : sequence of Component
        Platforms (from :func:`detect_platforms`); others are ignored.
    bays : sequence of Bay
        Bays with their lifts (:func:`fill_lifts`): a lift with no platform found (a deck
        removed, its toe-boards left) is searched along the bay's edges at its level, the
        upright axes standing in for the deck's edges (not in stair bays, whose stringers
        cross the window). Such a board's ``platform`` is None.
    wall_y : float, optional
        y of the wall face; the long side nearer to it is "inner". Without it the long side at
        the smaller y is (the local frame has the wall at y < scaffold).
    reach : float
        Search distance from the edge, in and out, metres.
    max_height, min_height : float
        Heights above the deck searched, and the lowest board reported, metres.
    min_coverage : float
        Smallest fraction of 5 cm columns along the edge holding the board's points.
    min_points : int
        Fewest points on a board.
    nominal_thickness : float
        Thickness where only one face is seen, metres.
    stations : array_like of shape (k, 3), optional
        Where the terrestrial scanner stood, same frame, metres. A station standing on a deck
        (its head ``params.station_head`` above it) sees nothing in a cone below it: the
        columns of a board's edge in that blind disc with no point are unseen, not empty, so
        the coverage is judged on the others and the board runs on across a blind stretch to
        the deck's corner (``attrs["unseen"]``: the share of the edge hidden).
    params : ToeBoardParams, optional
        The inner thresholds (faces, the height band, the top, the ends, confidence);
        ``ToeBoardParams()`` where ``None``.

    Returns
    -------
    list of Component
        Kind ``toe_board``, ids ``TB1``, ...; ``Board`` corners on the outer face
        ``[start-bottom, end-bottom, end-top, start-top]``; ``bay`` and ``lift`` of the platform;
        attrs ``side`` ("outer", "inner", "end"), ``height``, ``length``, ``platform``,
        ``coverage``, ``thickness_assumed``.
    """
    xyz = _check_cloud(cloud)
    reach = check_positive(reach, name="reach")
    max_height = check_positive(max_height, name="max_height")
    min_height = check_positive(min_height, name="min_height")
    prm = check_params_type(params, ToeBoardParams)
    decks = _check_platforms(platforms)
    bare = _bare_decks(bays)
    if not decks and not bare:
        return []
    real = {d.id for d in decks}
    heads = check_stations(stations)
    found: list[_Found] = []
    for deck, side, pts, ends in _side_points(xyz, decks + bare, wall_y, reach, max_height, prm):
        discs = blind_discs(
            heads,
            float(side.a[2]),
            half_angle_deg=prm.blind_half_angle_deg,
            margin=prm.blind_margin,
            head_range=prm.station_head,
        )
        board = _board(
            pts,
            side,
            ends=ends,
            discs=discs if deck.id in real else None,  # a bare lift: no one stood there
            bare=deck.id not in real,
            min_height=min_height,
            min_coverage=min_coverage,
            min_points=min_points,
            nominal_thickness=nominal_thickness,
            prm=prm,
        )
        if board is not None:
            found.append((board[0], board[1], deck, board[2]))
    kept: list[_Found] = []
    for b, attrs, deck, n in found:  # a bare lift's board found along a deck already: once
        if deck.id in real or not any(_same_board(b, k[0], prm) for k in kept if k[2].id in real):
            kept.append((b, attrs, deck, n))
    return [
        _component(f"TB{i + 1}", found_board, wall_y, real, prm)
        for i, found_board in enumerate(kept)
    ]


_Found = tuple[Board, dict[str, Any], Component, int]
"""A board found: its shape, attrs, the deck (or bare lift) it stands on, its points."""


def _check_platforms(platforms: Sequence[Component]) -> list[Component]:
    """The platforms with a board shape; anything not a Component is refused."""
    decks = []
    for p in platforms:
        if not isinstance(p, Component):
            raise InvalidInputError(f"platforms must be Components; got {type(p).__name__}")
        if p.kind is ComponentKind.PLATFORM and isinstance(p.shape, Board):
            decks.append(p)
    return decks


def _bare_decks(bays: Sequence[Bay]) -> list[Component]:
    """A stand-in deck on each lift with no platform found (not in stair bays): the bay's
    corners at the lift's level, id ``"<bay>@<lift>"``."""
    return [
        Component(
            f"{bay.id}@{lf.lift}",
            ComponentKind.PLATFORM,
            Board(np.column_stack([np.asarray(bay.corners)[:, :2], np.full(4, lf.z)])),
            bay=bay.id,
            lift=lf.lift,
        )
        for bay in bays
        if bay.stair is None
        for lf in bay.lifts
        if lf.platform is None
    ]


def _side_points(
    xyz: FloatArray,
    decks: list[Component],
    wall_y: float | None,
    reach: float,
    max_height: float,
    prm: ToeBoardParams,
) -> list[tuple[Component, _Side, FloatArray, FloatArray]]:
    """Each deck side with the points near its edge and those of the uprights at its ends."""
    sides = []
    for deck in decks:
        c = np.asarray(cast(Board, deck.shape).corners)
        lo = c.min(axis=0) - reach - prm.box_margin
        hi = c.max(axis=0) + reach + prm.box_margin
        hi[2] = c[:, 2].max() + max(max_height, prm.post_window[1])
        box = np.flatnonzero(((xyz >= lo) & (xyz <= hi)).all(axis=1))
        near = xyz[box]
        for side in _sides(deck, wall_y):
            pts = near[_near_edge(near, side, reach, max_height, prm)]
            sides.append((deck, side, pts, near[_near_ends(near, side, reach, prm)]))
    return sides


def _component(
    tid: str, found: _Found, wall_y: float | None, real: set[str], prm: ToeBoardParams
) -> Component:
    b, attrs, deck, n = found
    platform = deck.id if deck.id in real else None
    attrs = {**attrs, "side": _Side.label(deck, b, wall_y, attrs), "platform": platform}
    attrs.pop("_long", None)
    conf = float(
        np.clip(attrs["coverage"] * min(1.0, n / prm.full_points), prm.min_confidence, 1.0)
    )
    return Component(
        tid,
        ComponentKind.TOE_BOARD,
        b,
        n_points=n,
        confidence=conf,
        bay=deck.bay,
        lift=deck.lift,
        attrs=attrs,
    )


def _same_board(a: Board, b: Board, prm: ToeBoardParams) -> bool:
    """Whether two boards' bottom edges lie within ``prm.same_board_offset`` (5 cm) of each
    other over ``prm.same_board_overlap`` (half) of the shorter."""
    pa, pb = np.asarray(a.corners)[:2], np.asarray(b.corners)[:2]
    u = pa[1] - pa[0]
    la = float(np.linalg.norm(u[:2]))
    if la < 1e-9:
        return False
    u = u / la
    off = np.abs((pb - pa[0])[:, :2] @ np.array([-u[1], u[0]]))
    dz = abs(float(pb[:, 2].mean() - pa[:, 2].mean()))
    if off.max() > prm.same_board_offset or dz > prm.same_board_offset:
        return False
    tb = np.sort((pb - pa[0])[:, :2] @ u[:2])
    overlap = min(la, tb[1]) - max(0.0, tb[0])
    return overlap > prm.same_board_overlap * min(la, tb[1] - tb[0])


class _Side:
    """One edge of a deck: from ``a`` to ``b`` (3,) on the top face, ``out`` the unit outward
    normal in plan, ``long`` whether it is a long side, ``z_a``/``z_b`` the deck top there."""

    def __init__(self, a: FloatArray, b: FloatArray, out: FloatArray, long: bool) -> None:
        self.a, self.b, self.out, self.long = a, b, out, long
        e = np.array([b[0] - a[0], b[1] - a[1], 0.0])
        self.length = float(np.linalg.norm(e))
        self.along = e / self.length

    @staticmethod
    def label(deck: Component, board: Board, wall_y: float | None, attrs: dict[str, Any]) -> str:
        if not attrs["_long"]:
            return "end"
        c = cast(Board, deck.shape).corners
        yb = float(board.centre[1])
        if wall_y is not None:
            near = abs(yb - wall_y) < abs(float(c[:, 1].mean()) - wall_y)
        else:
            near = yb < float(c[:, 1].mean())
        return "inner" if near else "outer"


def _sides(deck: Component, wall_y: float | None) -> list[_Side]:
    """The four edges of a deck's top rectangle, each from smaller to larger x (y for ends),
    at the deck's highest level (a tilted deck hangs from its hinge; the boards stay there)."""
    c = np.asarray(cast(Board, deck.shape).corners).copy()
    top = float(c[:, 2].max())
    c[:, 2] = top
    centre = c.mean(axis=0)
    lens = [float(np.linalg.norm((c[(i + 1) % 4] - c[i])[:2])) for i in range(4)]
    out = []
    for i in range(4):
        a, b = c[i], c[(i + 1) % 4]
        e = (b - a)[:2]
        if (abs(e[0]) >= abs(e[1]) and e[0] < 0) or (abs(e[0]) < abs(e[1]) and e[1] < 0):
            a, b = b, a
            e = -e
        e = e / lens[i]
        nrm = np.array([e[1], -e[0], 0.0])
        if nrm[:2] @ ((a + b) / 2 - centre)[:2] < 0:
            nrm = -nrm
        # the longer pair of opposite sides (a bay's sides, from measured uprights, differ by
        # millimetres)
        pair, other = lens[i] + lens[(i + 2) % 4], lens[(i + 1) % 4] + lens[(i + 3) % 4]
        out.append(_Side(a, b, nrm, pair >= other - 1e-9))
    return out


def _near_edge(
    xyz: FloatArray, side: _Side, reach: float, max_height: float, prm: ToeBoardParams
) -> BoolArray:
    """Points within ``reach`` of a side's edge in plan, from just over the deck to
    ``max_height`` above it."""
    d = xyz - side.a
    t = d @ side.along
    w = d @ side.out
    z = side.a[2]
    # past the corners too: a deck found short of its end still has its board up to the upright
    out: BoolArray = (
        (t > -prm.end_reach)
        & (t < side.length + prm.end_reach)
        & (np.abs(w) < reach)
        & (xyz[:, 2] > z + prm.min_clearance)
        & (xyz[:, 2] < z + max_height)
    )
    return out


def _near_ends(xyz: FloatArray, side: _Side, reach: float, prm: ToeBoardParams) -> BoolArray:
    """Points of the uprights at a side's two ends: in line with the edge, near its corners,
    between the toe-board's top and the mid rail."""
    d = xyz - side.a
    t = d @ side.along
    w = d @ side.out
    h = xyz[:, 2] - side.a[2]
    at_end = (np.abs(t) < prm.end_reach) | (np.abs(t - side.length) < prm.end_reach)
    lo, hi = prm.post_window
    out: BoolArray = at_end & (np.abs(w) < reach) & (h > lo) & (h < hi)
    return out


def _faces(
    w: FloatArray, t: FloatArray, length: float, prm: ToeBoardParams
) -> tuple[list[float], float]:
    """The offsets from the edge of a board's one or two faces, and their tolerance.

    The faces are peaks of the offsets ``w`` of the points (``t`` along the edge of ``length``),
    with a tolerance from their spread; a second face must be well covered along the edge.
    """
    step = prm.face_bin
    k = np.round(w / step).astype(np.int64)
    vals, counts = np.unique(k, return_counts=True)
    j = int(np.argmax(counts))
    near = np.abs(w - vals[j] * step) < prm.face_window
    f1 = float(np.median(w[near]))
    sigma = 1.4826 * float(np.median(np.abs(w[near] - f1)))
    tol = float(np.clip(prm.tol_sigmas * sigma, prm.min_tol, prm.face_window))
    near1 = np.abs(w - f1) < tol
    faces = [f1]
    sep = np.abs(vals * step - f1)
    other = (sep >= max(prm.min_face_gap, prm.face_gap_tols * tol)) & (sep <= prm.max_face_gap)
    if other.any():
        j2 = int(np.argmax(np.where(other, counts, 0)))
        f2 = float(np.median(w[np.abs(w - vals[j2] * step) < tol]))
        near2 = np.abs(w - f2) < tol
        enough = near2.sum() >= max(prm.min_face_points, prm.min_face_share * near1.sum())
        if enough and _coverage(t[near2], length, prm.cover_bin) > prm.min_face_coverage:
            faces.append(f2)
    return faces, tol


def _height_band(
    t: FloatArray, h: FloatArray, length: float, n_mid: int, prm: ToeBoardParams
) -> tuple[BoolArray, BoolArray] | None:
    """The points (mask) in the most populated band of height bins, away from the uprights at
    the ends, and which of them lie in the edge's middle; ``None``: too few in the middle, or
    no height bin holding two of them.

    The uprights stand higher than a board: with too few points between them, no board.
    """
    lo, hi = prm.mid_span
    mid = (t > lo * length) & (t < hi * length)
    if mid.sum() < n_mid:
        return None
    zb = np.floor(h / prm.height_bin).astype(np.int64)
    counts_z = np.bincount(np.clip(zb[mid], 0, None))
    occ = np.flatnonzero(counts_z > max(1, prm.band_share * counts_z.max()))
    if len(occ) == 0:  # no bin holds two points: a sparse scan shows no band, so no board
        return None
    runs = np.split(occ, np.flatnonzero(np.diff(occ) > prm.max_band_hole) + 1)  # scan lines
    run = max(runs, key=lambda r: counts_z[r].sum())
    in_band = (zb >= run[0]) & (zb <= run[-1])
    return in_band, mid[in_band]


def _board(
    p: FloatArray,
    side: _Side,
    *,
    ends: FloatArray,
    discs: FloatArray | None = None,
    bare: bool = False,
    min_height: float,
    min_coverage: float,
    min_points: int,
    nominal_thickness: float,
    prm: ToeBoardParams,
) -> tuple[Board, dict[str, Any], int] | None:
    """The board along ``side`` in its points ``p``: its shape, attrs and points; or ``None``."""
    if len(p) < min_points:
        return None
    d = p - side.a
    t, w = d @ side.along, d @ side.out
    h = p[:, 2] - side.a[2]
    faces, tol = _faces(w, t, side.length, prm)
    on = np.zeros(len(p), dtype=bool)
    for f in faces:
        on |= np.abs(w - f) < tol
    t, w, h = t[on], w[on], h[on]
    if len(t) < min_points:
        return None
    # vertical extent: the most populated band of 1 cm bins, away from the uprights at the ends
    n_mid = max(prm.min_mid_points, min_points // 2)
    band = _height_band(t, h, side.length, n_mid, prm)
    if band is None:
        return None
    in_band, mid = band
    t, w, h = t[in_band], w[in_band], h[in_band]
    cov = _coverage(t, side.length, prm.cover_bin)
    hidden = _hidden_columns(t, side, discs, prm.cover_bin)
    unseen = float(hidden.mean()) if len(hidden) else 0.0
    seen_cov = cov / (1.0 - unseen) if unseen < 1.0 else 0.0
    if len(t) < min_points or seen_cov < min_coverage:
        return None
    if unseen > 0 and cov < prm.min_seen_share:
        return None
    hm = h[mid] if mid.sum() >= n_mid else h
    top = _top(hm, prm)
    bottom = float(np.percentile(hm, 0.5))
    if bare and bottom > prm.bare_foot:
        return None  # no deck hides a board's foot on a bare lift: a band higher up is a part
    base = bottom if bottom > prm.stands_clear else 0.0
    height = top - base
    if height < min_height:
        return None
    outer = max(faces)
    thickness = abs(faces[0] - faces[1]) if len(faces) == 2 else nominal_thickness
    inner_alone = len(faces) == 1 and outer < -prm.inner_face_share * nominal_thickness
    if inner_alone:  # the inner face seen alone
        outer += nominal_thickness
    t0, t1 = _extent(t, ends, side, outer, prm)
    if hidden.any():
        t0, t1 = _across_blind(t, t0, t1, hidden, side.length, prm.cover_bin)
    if t1 - t0 < prm.min_length:
        return None

    def pt(tt: float, hh: float) -> FloatArray:
        xy = side.a + tt * side.along + outer * side.out
        return np.array([xy[0], xy[1], side.a[2] + hh])

    corners = np.stack([pt(t0, base), pt(t1, base), pt(t1, top), pt(t0, top)])
    attrs = {
        "height": round(height, 4),
        "length": round(t1 - t0, 4),
        "thickness_assumed": len(faces) == 1,
        "coverage": round(cov, 4),
        "_long": side.long,
    }
    if unseen > 0:
        attrs["unseen"] = round(unseen, 4)  # the share of the edge in a blind spot
    return Board(corners, thickness), attrs, len(t)


def _top(h: FloatArray, prm: ToeBoardParams) -> float:
    """The board's top from its points' heights ``h`` above the deck.

    A SLAM scanner's rings cross a board in bands with empty gaps between them; the top lies in
    the gap over the last band, so where the points come in regular bands the top is put in the
    middle of that gap (the last band's end alone is low by half a gap). Elsewhere the 99.5th
    percentile.
    """
    top = float(np.percentile(h, 99.5))
    if len(h) < prm.min_ring_points:
        return top
    hist = np.bincount(np.clip((h / prm.ring_bin).astype(np.int64), 0, None))
    occ = np.flatnonzero(hist >= prm.ring_share * hist.max())
    runs = np.split(occ, np.flatnonzero(np.diff(occ) > 1) + 1)
    if len(runs) < prm.min_rings:
        return top
    starts = np.array([r[0] for r in runs], dtype=np.float64) * prm.ring_bin
    stops = np.array([r[-1] + 1 for r in runs], dtype=np.float64) * prm.ring_bin
    step = np.diff(starts)
    gap = float(np.median(starts[1:] - stops[:-1]))
    if float(np.std(step)) > prm.ring_regularity * float(np.median(step)) or gap <= 0:
        return top
    return float(np.clip(stops[-1] + gap / 2, top, top + gap))


def _extent(
    t: FloatArray, ends: FloatArray, side: _Side, outer: float, prm: ToeBoardParams
) -> tuple[float, float]:
    """The board's ends along the side: its points' extent, clipped at the uprights it runs
    between (their points over the board, in line with it) less a tube's radius; the uprights
    stand in the board's line, so their points would otherwise lengthen it."""
    t0, t1 = float(np.percentile(t, 0.5)), float(np.percentile(t, 99.5))
    # without an upright seen, no further than 5 cm past the deck's corner (the next bay's
    # board runs on in line)
    lim0, lim1 = -prm.past_corner, side.length + prm.past_corner
    d = ends - side.a
    te = d @ side.along
    we = d @ side.out
    inline = np.abs(we - outer) < prm.inline
    r = TUBE_DIAMETER / 2
    for at_start in (True, False):
        sel = inline & ((te < 0.5 * side.length) if at_start else (te >= 0.5 * side.length))
        if sel.sum() < prm.min_post_points:
            t0, t1 = (max(t0, lim0), t1) if at_start else (t0, min(t1, lim1))
            continue
        # the upright: the densest tube's width of points (a brace crossing the window
        # near the node is spread along the edge)
        ts = np.sort(te[sel])
        n_in = np.searchsorted(ts, ts + 2 * r, side="right") - np.arange(len(ts))
        j = int(np.argmax(n_in))
        centre = float(np.median(ts[j : j + n_in[j]]))
        if at_start:
            t0 = max(t0, centre + r)
        else:
            t1 = min(t1, centre - r)
    return t0, t1


def _hidden_columns(
    t: FloatArray, side: _Side, discs: FloatArray | None, bin_size: float
) -> BoolArray:
    """Which columns along the edge (as in :func:`_coverage`) hold no point of ``t`` and lie
    in a station's blind disc (x, y, r) (k, 3)."""
    n = max(1, int(np.ceil(side.length / bin_size)))
    if discs is None or len(discs) == 0:
        return np.zeros(n, dtype=bool)
    centre = (np.arange(n) + 0.5) * bin_size
    xy = side.a[:2] + centre[:, None] * side.along[:2]
    k = np.floor(t / bin_size).astype(np.int64)
    seen = np.zeros(n, dtype=bool)
    seen[k[(k >= 0) & (k < n)]] = True
    out: BoolArray = in_blind(xy, discs) & ~seen
    return out


def _across_blind(
    t: FloatArray, t0: float, t1: float, hidden: BoolArray, length: float, bin_size: float
) -> tuple[float, float]:
    """The board's ends run on to the deck's corners across a blind stretch: where every
    column between an end and the corner is seen or hidden, and one hidden."""
    n = len(hidden)
    k = np.floor(t / bin_size).astype(np.int64)
    seen = np.zeros(n, dtype=bool)
    seen[k[(k >= 0) & (k < n)]] = True
    ok = seen | hidden
    c0 = int(np.floor(max(t0, 0.0) / bin_size))
    c1 = int(np.ceil(min(t1, length) / bin_size))
    if c0 > 0 and ok[:c0].all() and hidden[:c0].any():
        t0 = min(t0, 0.0)
    if c1 < n and ok[c1:].all() and hidden[c1:].any():
        t1 = max(t1, length)
    return t0, t1


def _coverage(t: FloatArray, length: float, bin_size: float) -> float:
    """The share of ``bin_size`` columns along an edge of ``length`` holding a point of ``t``."""
    n = max(1, int(np.ceil(length / bin_size)))
    k = np.floor(t / bin_size).astype(np.int64)
    k = k[(k >= 0) & (k < n)]
    return float(len(np.unique(k)) / n)
