"""Platforms (decks) from near-horizontal planar points: one per bay and lift, with its planks.

Method (after the design-compliance study, §3.2.2, extended): points whose normals are within
``max_tilt_deg + 10°`` of the vertical are kept; with bays, each bay's footprint (inset clear of
the ledgers and transoms) and each lift's level give a search cell, without them a Z histogram
(10 cm bins) of those points gives candidate levels and DBSCAN in plan separates the platforms at
one level. In each cell one deck is fitted (:mod:`scaffscan.detect._deck_fit`: an MSAC plane,
tilted planes allowed, a second parallel face 1.5–10 cm away for the thickness, row and column
coverage on a 2.5 cm grid that keeps the main run of the deck and rejects tube tops, the
rectangle aligned with the bay or the minimum-area rectangle without bays, the gaps between
planks from the point profile across the deck). A bay's deck is reported once: where two of its
lifts are closer than their search windows (a level taken from a deck edge), the planks found
from both are one platform, at the lift whose level they lie nearest. Every inner threshold is
a field of :class:`PlatformParams`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from scaffscan._validate import check_positive, check_range
from scaffscan.cloud import PointCloud
from scaffscan.detect._bay_frame import _Frame
from scaffscan.detect._blind_spots import blind_discs, check_stations, in_blind
from scaffscan.detect._deck_fit import _Deck, _fit_deck
from scaffscan.detect._deck_outline import _grid_cells, _grid_coverage
from scaffscan.detect._inputs import _check_bays, _check_cloud, _check_normals
from scaffscan.detect._param_check import check_params_type
from scaffscan.detect._platform_params import PlatformParams
from scaffscan.model import Bay, Board, Component, ComponentKind
from scaffscan.typing import ArrayLike, BoolArray, FloatArray, RngLike

__all__ = ["deck_coverage", "detect_platforms", "fill_lifts"]

NOMINAL_DECK_THICKNESS = 0.05
"""Deck thickness assumed where only one face of the planks is seen, metres."""


def _estimate_normals(xyz: FloatArray, *, k: int) -> FloatArray:
    """Unit normals (n, 3) of points (n, 3) from the PCA of ``k`` neighbours, +z up."""
    if len(xyz) < 3:
        out = np.zeros((len(xyz), 3))
        out[:, 2] = 1.0
        return out
    from scaffscan.detect._features import point_features

    return np.asarray(point_features(xyz, k=min(k, len(xyz))).normal)


def _normals_for(
    xyz: FloatArray, normals: FloatArray | None, mask: BoolArray, *, k: int
) -> FloatArray:
    """Normals of ``xyz[mask]``: the given ones, or estimated on that subset (``k`` neighbours)."""
    if normals is not None:
        return np.asarray(normals[mask])
    return _estimate_normals(xyz[mask], k=k)


@dataclass(frozen=True)
class _Options:
    """The checked options of one call, with the inner thresholds ``prm``."""

    min_nz_point: float
    min_nz_plane: float
    thr: float
    nominal_thickness: float
    min_length: float
    min_width: float
    min_coverage: float
    min_points: int
    prm: PlatformParams


def _options(
    max_tilt_deg: float,
    distance_threshold: float,
    nominal_thickness: float,
    min_length: float,
    min_width: float,
    min_coverage: float,
    min_points: int,
    prm: PlatformParams,
) -> _Options:
    tilt = check_range(max_tilt_deg, name="max_tilt_deg", low=0.0, high=45.0)
    return _Options(
        min_nz_point=float(np.cos(np.radians(tilt + prm.point_tilt_margin_deg))),
        min_nz_plane=float(np.cos(np.radians(tilt))),
        thr=check_positive(distance_threshold, name="distance_threshold"),
        nominal_thickness=check_positive(nominal_thickness, name="nominal_thickness"),
        min_length=check_positive(min_length, name="min_length"),
        min_width=check_positive(min_width, name="min_width"),
        min_coverage=check_range(min_coverage, name="min_coverage", low=0.0, high=1.0),
        min_points=int(check_positive(min_points, name="min_points")),
        prm=prm,
    )


@dataclass(frozen=True)
class _Cell:
    """One bay and lift: the deck fitted there (or ``None``), the share of the bay's deck its
    points cover, the share hidden in a station's blind spot (no point there), and what shows
    the deck: ``"points"``, or ``"station"`` where a scanner stood on it and its points alone
    would not make a deck."""

    bay: Bay
    lift: int
    level: float
    deck: _Deck | None
    coverage: float
    unseen: float = 0.0
    evidence: str = "points"

    @property
    def seen_coverage(self) -> float:
        """The share of the deck outside the blind spots that the points cover."""
        return self.coverage / (1.0 - self.unseen) if self.unseen < 1.0 else 0.0


@dataclass(frozen=True)
class _Window:
    """The search window of one bay and lift: points of bay ``i`` between ``lo`` and ``hi``."""

    i: int
    lift: int
    level: float
    lo: float
    hi: float


def _bay_windows(
    xyz: FloatArray,
    bays: Sequence[Bay],
    frames: list[_Frame],
    max_tilt_deg: float,
    prm: PlatformParams,
) -> tuple[list[_Window], list[BoolArray], BoolArray]:
    """Each bay and lift's window, each bay's inside mask (n,), and the points in any window."""
    sin_t = float(np.sin(np.radians(max_tilt_deg)))
    windows: list[_Window] = []
    cand = np.zeros(len(xyz), dtype=bool)
    inside = []
    for i, (bay, fr) in enumerate(zip(bays, frames, strict=True)):
        ins = fr.inside(xyz, prm.inset)
        inside.append(ins)
        drop = min(fr.width, fr.length) * sin_t
        for lf in bay.lifts:
            lo, hi = lf.z - drop - prm.below, lf.z + prm.above
            windows.append(_Window(i, lf.lift, lf.z, lo, hi))
            cand |= ins & (xyz[:, 2] > lo) & (xyz[:, 2] < hi)
    return windows, inside, cand


def _bay_cells(
    xyz: FloatArray,
    normals: FloatArray | None,
    bays: Sequence[Bay],
    opt: _Options,
    max_tilt_deg: float,
    rng: np.random.Generator,
    heads: FloatArray | None = None,
) -> list[_Cell]:
    """One cell per bay and lift, with the deck fitted in it (or ``None``) and its coverage;
    with the station ``heads`` (k, 3), across the blind spots of those standing on it."""
    prm = opt.prm
    frames = [_Frame.of(b) for b in bays]
    windows, inside, cand = _bay_windows(xyz, bays, frames, max_tilt_deg, prm)
    idx = np.flatnonzero(cand)
    nrm = _normals_for(xyz, normals, cand, k=prm.normal_neighbours)
    horiz = np.abs(nrm[:, 2]) >= opt.min_nz_point
    idx, nrm = idx[horiz], nrm[horiz]
    sub = xyz[idx]
    cells: list[_Cell] = []
    for w in windows:
        bay, fr = bays[w.i], frames[w.i]
        m = inside[w.i][idx] & (sub[:, 2] > w.lo) & (sub[:, 2] < w.hi)
        deck = None
        cover = 0.0
        if m.sum() >= max(3, opt.min_points):
            deck = _fit_deck(
                sub[m],
                nrm[m],
                axis_u=fr.u,
                level=w.level,
                thr=opt.thr,
                min_nz=opt.min_nz_plane,
                nominal_thickness=opt.nominal_thickness,
                max_hole=prm.max_hole_bay,
                rng=rng,
                prm=prm,
            )
        iu, iv = prm.inset
        extent = (iu, fr.length - iu, iv, fr.width - iv)
        discs = blind_discs(
            heads,
            w.level,
            half_angle_deg=prm.blind_half_angle_deg,
            margin=prm.blind_margin,
            head_range=prm.station_head,
        )
        if deck is not None and len(discs) == 0:
            a, b = fr.local(deck.points)
            cover = _grid_coverage(a, b, extent, cell=prm.cover_bin)
        if len(discs):
            cells.append(
                _blind_cell(
                    _Cell(bay, w.lift, w.level, deck, 0.0), sub[m], fr, extent, discs, heads, opt
                )
            )
        else:
            cells.append(_Cell(bay, w.lift, w.level, deck, cover))
    return cells


def _blind_cell(
    cell: _Cell,
    pts: FloatArray,
    fr: _Frame,
    extent: tuple[float, float, float, float],
    discs: FloatArray,
    heads: FloatArray | None,
    opt: _Options,
) -> _Cell:
    """A cell whose deck lies partly in a station's blind spot (``discs``: x, y, r).

    The coverage grid's cells in a disc with no point are unseen, not empty; the deck's
    rectangle runs on across a blind strip to the bay's edge (every cell between seen on the
    deck or unseen, one unseen at least: a hole seen through stops it); where a station stands
    over the bay (``station_inset`` inside it) and its points alone make no deck, the deck is
    the bay's at the lift's level (evidence ``"station"``), given ``station_min_points`` points
    on the lift's level there.
    """
    prm = opt.prm
    deck = cell.deck
    src = deck.points if deck is not None else pts[np.abs(pts[:, 2] - cell.level) < opt.thr]
    a, b = fr.local(src)
    grid = _grid_cells(a, b, extent, cell=prm.cover_bin)
    na, nb = grid.shape
    ca = extent[0] + (np.arange(na) + 0.5) * prm.cover_bin
    cb = extent[2] + (np.arange(nb) + 0.5) * prm.cover_bin
    ga, gb = np.meshgrid(ca, cb, indexing="ij")
    xy = fr.origin[:2] + ga.reshape(-1, 1) * fr.u[:2] + gb.reshape(-1, 1) * fr.v[:2]
    hidden = in_blind(xy, discs).reshape(na, nb) & ~grid
    cover, unseen = float(grid.mean()), float(hidden.mean())
    if deck is not None:
        deck = _across_blind(deck, fr, grid, hidden, ca, cb, extent)
        out = replace(cell, deck=deck, coverage=cover, unseen=unseen)
        if _accept(deck, out.seen_coverage, opt):
            return out
    if (
        heads is None
        or len(pts) < prm.station_min_points
        or not _stands_on(heads, fr, cell.level, prm)
    ):
        return replace(cell, deck=deck, coverage=cover, unseen=unseen)
    board = Board(_rect(fr, extent, cell.level), opt.nominal_thickness)
    base = deck if deck is not None else _Deck(board, len(src), 0.0, "none", 0.0, None, src)
    deck = replace(base, board=replace(base.board, corners=board.corners)) if deck else base
    return replace(cell, deck=deck, coverage=cover, unseen=unseen, evidence="station")


def _stands_on(heads: FloatArray, fr: _Frame, level: float, prm: PlatformParams) -> bool:
    """Whether a station's head stands over the bay (in plan, ``station_inset`` inside its
    upright lines along it) at a tripod's height above ``level``: a scanner stood on a deck
    there."""
    h = heads[:, 2] - level
    lo, hi = prm.station_head
    up = (h >= lo) & (h <= hi)
    return bool((fr.inside(heads, (prm.station_inset, 0.0)) & up).any())


def _rect(fr: _Frame, extent: tuple[float, float, float, float], z: float) -> FloatArray:
    """The corners (4, 3) of the rectangle ``extent`` (a0, a1, b0, b1) of the bay's frame at
    height ``z``."""
    a0, a1, b0, b1 = extent
    pts = [fr.origin + a * fr.u + b * fr.v for a, b in ((a0, b0), (a1, b0), (a1, b1), (a0, b1))]
    out = np.array(pts)
    out[:, 2] = z
    return out


def _across_blind(
    deck: _Deck,
    fr: _Frame,
    grid: BoolArray,
    hidden: BoolArray,
    ca: FloatArray,
    cb: FloatArray,
    extent: tuple[float, float, float, float],
) -> _Deck:
    """The deck's rectangle (and its planks' ends) run on to the bay's edges across the blind
    strips beside it: a side moves where every grid cell between it and the edge is covered or
    unseen and one is unseen."""
    ka, kb = fr.local(deck.board.corners)
    lo_a, hi_a, lo_b, hi_b = float(ka.min()), float(ka.max()), float(kb.min()), float(kb.max())
    ok = grid | hidden

    def runs_on(strip: BoolArray) -> bool:
        return bool(strip.any() and ok[strip].all() and hidden[strip].any())

    full_a = np.ones_like(grid, dtype=bool)
    row_a = np.broadcast_to(ca[:, None], grid.shape)
    row_b = np.broadcast_to(cb[None, :], grid.shape)
    new = [lo_a, hi_a, lo_b, hi_b]
    if runs_on(full_a & (row_a < lo_a)):
        new[0] = extent[0]
    if runs_on(full_a & (row_a > hi_a)):
        new[1] = extent[1]
    if runs_on(full_a & (row_b < lo_b)):
        new[2] = extent[2]
    if runs_on(full_a & (row_b > hi_b)):
        new[3] = extent[3]
    if new == [lo_a, hi_a, lo_b, hi_b]:
        return deck
    shift = (new[0] - lo_a, new[1] - hi_a, new[2] - lo_b, new[3] - hi_b)
    planks = tuple(
        _stretch(p, fr, shift, ends=(lo_a, hi_a), across=False) for p in deck.board.planks
    )
    board = replace(_stretch(deck.board, fr, shift), planks=planks)
    return replace(deck, board=board)


def _stretch(
    board: Board,
    fr: _Frame,
    shift: tuple[float, float, float, float],
    *,
    ends: tuple[float, float] | None = None,
    across: bool = True,
) -> Board:
    """``board`` with its sides moved by ``shift`` (low and high along the bay, low and high
    across it, metres of the bay's frame) in its own plane; with ``ends``, only a side that
    lay at those ends (within 1 cm) moves along the bay, and ``across=False`` keeps the width."""
    c = np.asarray(board.corners, dtype=np.float64)
    ka, kb = fr.local(c)
    eu = c[1] - c[0]
    ev = c[3] - c[0]
    if abs(float(eu[:2] @ fr.u[:2])) < abs(float(ev[:2] @ fr.u[:2])):
        eu, ev = ev, eu
    eu = eu / float(eu[:2] @ fr.u[:2])
    ev = ev / float(ev[:2] @ fr.v[:2])
    mid_a, mid_b = float(ka.mean()), float(kb.mean())
    out = c.copy()
    for k in range(4):
        lo = ka[k] < mid_a
        da = shift[0] if lo else shift[1]
        if ends is not None and abs(ka[k] - (ends[0] if lo else ends[1])) > 0.01:
            da = 0.0
        db = (shift[2] if kb[k] < mid_b else shift[3]) if across else 0.0
        out[k] = c[k] + da * eu + db * ev
    return replace(board, corners=out)


def _accept(deck: _Deck | None, cover: float, opt: _Options, evidence: str = "points") -> bool:
    if deck is None:
        return False
    if evidence == "station":  # a scanner stood on it: the deck is there, whatever its points
        return True
    return (
        deck.board.length >= opt.min_length
        and deck.board.width >= opt.min_width
        and deck.n_points >= opt.min_points
        and cover >= opt.min_coverage
    )


def _one_deck_per_surface(cells: list[_Cell], same_deck: float) -> list[_Cell]:
    """The cells whose deck is not one already found in the same bay at another lift.

    Two lifts of a bay closer than their search windows (a level taken from a deck edge or a
    toe-board) find the same planks; the deck is kept once, at the lift whose level it lies
    nearest (then the better covered); decks closer in height than ``same_deck`` are one.
    """

    def key(c: _Cell) -> tuple[float, float]:
        assert c.deck is not None
        return abs(float(c.deck.board.centre[2]) - c.level), -c.coverage

    kept: list[_Cell] = []
    for cell in sorted(cells, key=key):
        assert cell.deck is not None
        z = float(cell.deck.board.centre[2])
        if not any(
            k.bay.id == cell.bay.id
            and k.deck is not None
            and abs(float(k.deck.board.centre[2]) - z) < same_deck
            for k in kept
        ):
            kept.append(cell)
    return kept


def _component(
    pid: str,
    deck: _Deck,
    cover: float,
    bay: str | None,
    lift: int | None,
    wall_y: float | None,
    prm: PlatformParams,
    blind: tuple[float, str] = (0.0, "points"),
) -> Component:
    wall_gap = None
    if wall_y is not None:
        wall_gap = float(deck.board.corners[:, 1].min() - wall_y)
    attrs: dict[str, Any] = {
        "tilt_deg": round(deck.tilt_deg, 4),
        "length": round(deck.board.length, 4),
        "width": round(deck.board.width, 4),
        "thickness": round(deck.board.thickness, 4),
        "thickness_assumed": deck.faces != "both",
        "faces": deck.faces,
        "coverage": round(cover, 4),
        "max_gap": None if deck.max_gap is None else round(deck.max_gap, 4),
        "n_planks": len(deck.board.planks) or None,
        "wall_gap": None if wall_gap is None else round(wall_gap, 4),
        "rms": round(deck.rms, 5),
    }
    if blind[0] > 0 or blind[1] != "points":
        attrs["unseen"] = round(blind[0], 4)  # the share of the bay's deck in a blind spot
        attrs["evidence"] = blind[1]
    seen = min(1.0, cover / prm.full_coverage) * min(1.0, deck.n_points / prm.full_points)
    confidence = float(np.clip(seen, prm.min_confidence, 1.0))
    return Component(
        pid,
        ComponentKind.PLATFORM,
        deck.board,
        n_points=deck.n_points,
        confidence=confidence,
        bay=bay,
        lift=lift,
        attrs=attrs,
    )


def detect_platforms(
    cloud: PointCloud,
    *,
    bays: Sequence[Bay] | None = None,
    normals: Any = None,
    wall_y: float | None = None,
    ground_z: float = 0.0,
    max_tilt_deg: float = 20.0,
    distance_threshold: float = 0.03,
    nominal_thickness: float = NOMINAL_DECK_THICKNESS,
    min_length: float = 0.6,
    min_width: float = 0.3,
    min_coverage: float = 0.5,
    min_points: int = 30,
    min_height: float = 1.0,
    stations: ArrayLike | None = None,
    rng: RngLike = 0,
    params: PlatformParams | None = None,
) -> list[Component]:
    """Platforms (decks) in a levelled cloud: one per bay and lift, with planks and tilt.

    Parameters
    ----------
    cloud : PointCloud
        In the local levelled frame (+z up, ground near ``ground_z``), metres.
    bays : sequence of Bay, optional
        Bays with their lifts (deck levels). With them each bay's footprint and each lift's level
        is one search cell and each platform found gets ``bay`` and ``lift``; without them
        levels come from a Z histogram and platforms are separated by DBSCAN in plan (adjacent
        decks at one level, joined over a transom, may then come out as one).
    normals : array_like of shape (n, 3), optional
        Unit normals of ``cloud``; estimated (10-neighbour PCA) on the candidate points if not
        given.
    wall_y : float, optional
        y of the building wall's face (the local frame has the wall parallel to x); gives
        ``attrs["wall_gap"]``.
    ground_z : float
        Ground level; without bays, nothing lower than ``ground_z + min_height`` is a platform.
    max_tilt_deg : float
        Steepest deck reported, degrees (a tilted deck is reported with its tilt).
    distance_threshold : float
        MSAC inlier distance, metres (tightened to 2.5 sigma of the residuals after the fit).
    nominal_thickness : float
        Thickness used where only one face is seen (``attrs["thickness_assumed"]``), metres.
    min_length, min_width : float
        Smallest platform, metres (stair treads and tube tops are narrower).
    min_coverage : float
        Smallest fraction of the bay's deck covered: 10 cm cells with a point in them or next
        to them (so a sparse but complete scan counts; a tread or a tube top does not).
    min_points : int
        Fewest points on a platform.
    min_height : float
        See ``ground_z``.
    stations : array_like of shape (k, 3), optional
        Where the terrestrial scanner stood, in the cloud's frame, metres. With bays, a
        station whose head stands a tripod's height over a lift (``params.station_head``) is
        blind in a cone below it (``params.blind_half_angle_deg``): the disc of its deck it
        could not see is unseen, not empty. A deck's coverage is then judged on the part
        outside the disc, its rectangle runs on across the disc to the bay's edges (never
        across a hole seen through) and ``attrs["unseen"]`` records the share of the bay's
        deck hidden; where a station stands over a bay whose points alone make no deck, the
        deck is reported at the lift's level with ``attrs["evidence"] = "station"`` (the
        scanner stood on it). Ignored without bays.
    rng : seed or Generator
        For the MSAC samples.
    params : PlatformParams, optional
        The inner thresholds (search windows, plane and face fits, plank gaps, decks without
        bays); ``PlatformParams()`` where ``None``.

    Returns
    -------
    list of Component
        Kind ``platform``, ids ``P1``, ``P2``, ... by lift then along the bay axis; ``Board``
        corners on the top face (a seen underside is moved up by the thickness), ``planks``
        the planks found between gaps (empty where the points are too sparse to see the gaps);
        ``attrs``: ``tilt_deg``, ``length``, ``width``, ``thickness``, ``thickness_assumed``,
        ``faces`` ("top", "bottom", "both"), ``coverage`` (the bay's deck fraction seen),
        ``max_gap`` (widest gap between planks, metres; ``None`` where unresolved),
        ``n_planks``, ``wall_gap`` (inner edge to the wall, metres), ``rms``; with a blind
        spot on it, ``unseen`` and ``evidence`` ("points" or "station").

    See Also
    --------
    deck_coverage : the covered fraction of every bay deck, platform found or not.

    Examples
    --------
    >>> from scaffscan.synth import build_site, generate_scaffold, scan_tls
    >>> model = generate_scaffold(n_bays=2, n_lifts=1, stair=False)
    >>> cloud = scan_tls(build_site(model, rng=0), angular_resolution_deg=0.25, rng=0)
    >>> found = detect_platforms(cloud, bays=model.bays)
    >>> [(p.id, p.bay, p.lift) for p in found]
    [('P1', 'B1', 1), ('P2', 'B2', 1)]
    """
    xyz = _check_cloud(cloud)
    nrm = None if normals is None else _check_normals(normals, len(xyz))
    prm = check_params_type(params, PlatformParams)
    opt = _options(
        max_tilt_deg,
        distance_threshold,
        nominal_thickness,
        min_length,
        min_width,
        min_coverage,
        min_points,
        prm,
    )
    gen = np.random.default_rng(rng)
    wy = None if wall_y is None else float(wall_y)
    heads = check_stations(stations)
    if bays is not None:
        found = _bay_platforms(xyz, nrm, _check_bays(bays), opt, max_tilt_deg, gen, heads)
    else:
        z_min = float(ground_z) + float(min_height)
        found = [
            ((0, c[2], c[0], c[1]), deck, cover, None, None, (0.0, "points"))
            for deck, cover in _free_decks(xyz, nrm, opt, z_min, gen)
            for c in [deck.board.centre]
        ]
    found.sort(key=lambda f: f[0])
    return [
        _component(f"P{i + 1}", deck, cover, bay, lift, wy, prm, seen)
        for i, (_, deck, cover, bay, lift, seen) in enumerate(found)
    ]


_Found = tuple[tuple[float, ...], _Deck, float, str | None, int | None, tuple[float, str]]
"""A platform found: its sort key, deck, coverage, bay, lift, and its unseen share and
evidence."""


def _bay_platforms(
    xyz: FloatArray,
    normals: FloatArray | None,
    bays: Sequence[Bay],
    opt: _Options,
    max_tilt_deg: float,
    rng: np.random.Generator,
    heads: FloatArray | None = None,
) -> list[_Found]:
    """The decks accepted in the bays' cells, one per deck surface, keyed by lift then plan."""
    cells = [
        cell
        for cell in _bay_cells(xyz, normals, bays, opt, max_tilt_deg, rng, heads)
        if cell.deck is not None and _accept(cell.deck, cell.seen_coverage, opt, cell.evidence)
    ]
    found: list[_Found] = []
    for cell in _one_deck_per_surface(cells, opt.prm.same_deck):
        assert cell.deck is not None
        c = cell.deck.board.centre
        found.append(
            (
                (cell.lift, c[0], c[1]),
                cell.deck,
                cell.coverage,
                cell.bay.id,
                cell.lift,
                (cell.unseen, cell.evidence),
            )
        )
    return found


def _free_levels(z: FloatArray, opt: _Options) -> list[tuple[float, float]]:
    """The slabs ``(lo, hi)`` of the busy levels of the Z histogram of candidate heights ``z``."""
    prm = opt.prm
    z0 = float(z.min())
    k = np.floor((z - z0) / prm.level_bin).astype(np.int64)
    counts = np.bincount(k)
    nz = counts[counts > 0]
    thresh = max(float(opt.min_points), prm.busy_factor * float(np.median(nz)))
    busy = np.flatnonzero(counts >= thresh)
    if len(busy) == 0:
        return []
    groups = np.split(busy, np.flatnonzero(np.diff(busy) > 1) + 1)
    return [
        (
            z0 + g[0] * prm.level_bin - prm.level_margin,
            z0 + (g[-1] + 1) * prm.level_bin + prm.level_margin,
        )
        for g in groups
    ]


def _own_coverage(deck: _Deck, prm: PlatformParams) -> float:
    """The share of a deck's own rectangle that its points cover."""
    w = deck.board.corners
    e1 = w[1] - w[0]
    e2 = w[3] - w[0]
    a = (deck.points - w[0]) @ (e1 / np.linalg.norm(e1))
    b = (deck.points - w[0]) @ (e2 / np.linalg.norm(e2))
    extent = (0.0, float(np.linalg.norm(e1)), 0.0, float(np.linalg.norm(e2)))
    return _grid_coverage(a, b, extent, cell=prm.cover_bin)


def _free_decks(
    xyz: FloatArray,
    normals: FloatArray | None,
    opt: _Options,
    z_min: float,
    rng: np.random.Generator,
) -> list[tuple[_Deck, float]]:
    """Decks without bays: Z-histogram levels, DBSCAN in plan, one deck per cluster."""
    from dbscan import DBSCAN

    prm = opt.prm
    cand = xyz[:, 2] >= z_min
    idx = np.flatnonzero(cand)
    nrm = _normals_for(xyz, normals, cand, k=prm.normal_neighbours)
    horiz = np.abs(nrm[:, 2]) >= opt.min_nz_point
    idx, nrm = idx[horiz], nrm[horiz]
    p = xyz[idx]
    if len(p) < opt.min_points:
        return []
    out: list[tuple[_Deck, float]] = []
    for lo, hi in _free_levels(p[:, 2], opt):
        m = (p[:, 2] > lo) & (p[:, 2] < hi)
        pts, nn = p[m], nrm[m]
        labels, _ = DBSCAN(
            np.ascontiguousarray(pts[:, :2]),
            eps=prm.cluster_eps,
            min_samples=prm.cluster_min_samples,
        )
        labels = np.asarray(labels)
        for lab in np.unique(labels[labels >= 0]):
            s = labels == lab
            if s.sum() < opt.min_points:
                continue
            deck = _fit_deck(
                pts[s],
                nn[s],
                axis_u=None,
                level=None,
                thr=opt.thr,
                min_nz=opt.min_nz_plane,
                nominal_thickness=opt.nominal_thickness,
                max_hole=prm.max_hole,
                rng=rng,
                prm=prm,
            )
            if deck is None:
                continue
            cover = _own_coverage(deck, prm)
            # without a bay to bound it, a deck must fill its own rectangle well: the tops of a
            # bay's guardrails make an L that covers half of it
            if _accept(deck, cover, opt) and cover >= prm.free_min_coverage:
                out.append((deck, cover))
    return out


def deck_coverage(
    cloud: PointCloud,
    bays: Sequence[Bay],
    *,
    normals: Any = None,
    max_tilt_deg: float = 20.0,
    distance_threshold: float = 0.03,
    rng: RngLike = 0,
    params: PlatformParams | None = None,
) -> dict[tuple[str, int], float]:
    """The fraction of each bay's deck, lift by lift, that the cloud shows a deck surface on.

    The deck plane is fitted as in :func:`detect_platforms`; the fraction is that of 10 cm
    columns along the bay times that of 10 cm rows across it holding its points (so a sparse
    but complete scan of an underside still counts as seen). ``0.0`` where no plane is found:
    either the platform is missing or that deck was not seen; 0.05–0.2 is typical of a stair
    tread or a tube top, not a deck. ``params`` (:class:`PlatformParams`) as in
    :func:`detect_platforms`.

    Returns
    -------
    dict
        ``{(bay_id, lift): fraction}`` for every bay and lift.
    """
    xyz = _check_cloud(cloud)
    nrm = None if normals is None else _check_normals(normals, len(xyz))
    prm = check_params_type(params, PlatformParams)
    opt = _options(max_tilt_deg, distance_threshold, NOMINAL_DECK_THICKNESS, 0.6, 0.3, 0.3, 30, prm)
    cells = _bay_cells(xyz, nrm, _check_bays(bays), opt, max_tilt_deg, np.random.default_rng(rng))
    return {(c.bay.id, c.lift): c.coverage for c in cells}


def fill_lifts(bays: Sequence[Bay], platforms: Sequence[Component]) -> tuple[Bay, ...]:
    """Bays whose ``Lift.platform`` names the platform found for that bay and lift (or ``None``).

    Examples
    --------
    >>> from scaffscan.model import Board, Lift
    >>> bay = Bay("B1", [[0, 0, 0], [2, 0, 0], [2, 1, 0], [0, 1, 0]], lifts=[Lift(1, 2.0)])
    >>> deck = Component("P1", "platform", Board([[0, 0, 2], [2, 0, 2], [2, 1, 2], [0, 1, 2]]),
    ...                  bay="B1", lift=1)
    >>> fill_lifts([bay], [deck])[0].lifts[0].platform
    'P1'
    """
    by_cell: dict[tuple[str | None, int | None], str] = {}
    for p in platforms:
        if p.kind is ComponentKind.PLATFORM:
            by_cell.setdefault((p.bay, p.lift), p.id)
    return tuple(
        replace(
            b,
            lifts=tuple(replace(lf, platform=by_cell.get((b.id, lf.lift))) for lf in b.lifts),
        )
        for b in _check_bays(bays)
    )
