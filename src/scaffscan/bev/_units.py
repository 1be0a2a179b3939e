"""Scaffold units on a bird's-eye raster: where they are, and whether each is safe.

A unit is one bay in plan with all its lifts (the study's unit). Units come from the as-built
bays where the geometric inspection ran (:func:`units_from_bays`), or from the raster itself
(:func:`scaffscan.bev.detect_units`). :func:`judge_units` then reads each unit's lifts off the
occupancy word:

- a lift is served by a deck where the deck window covers ``deck_present`` of the bay, or by a
  stair where the band below the lift (clear of both decks) covers ``stair_present``;
- it lacks both where the deck window covers under ``deck_absent`` of the bay *and* the bay's
  frame (ledgers, transoms) shows at that level over ``frame_seen`` of its outline: the map saw
  the place, and nothing to stand on is there;
- anything else is not observed: a deck seen in part, a frame the map does not show.

A unit is ``unsafe`` if a lift lacks both, else ``not_observed`` if any lift is not observed (or
no upright of a corner is seen), else ``safe``. So a unit is never ``safe`` without points
showing a deck or a stair at every lift it serves.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from enum import StrEnum
from itertools import pairwise
from typing import Any

import numpy as np
import numpy.typing as npt

from scaffscan.bev._params import BevParams
from scaffscan.bev._raster import N_SLICES, BevImage, _slice_mask
from scaffscan.errors import InvalidInputError
from scaffscan.geometry import RigidTransform
from scaffscan.model import Bay
from scaffscan.typing import ArrayLike, FloatArray

__all__ = [
    "LiftState",
    "Unit",
    "UnitStatus",
    "judge_units",
    "site_levels",
    "units_from_bays",
]


class UnitStatus(StrEnum):
    """A unit's verdict: ``not_observed`` is never ``safe``."""

    SAFE = "safe"
    UNSAFE = "unsafe"
    NOT_OBSERVED = "not_observed"


@dataclass(frozen=True)
class LiftState:
    """What the raster shows at one lift of a unit.

    ``state`` is ``"deck"``, ``"stair"``, ``"missing"`` or ``"not_observed"``; ``deck`` and
    ``stair`` the fractions of the bay (0..1) holding points in the deck window and in the
    stair band; ``frame`` the fraction of its outline holding points at the deck window.
    """

    z: float
    state: str
    deck: float
    stair: float
    frame: float


@dataclass(frozen=True, eq=False)
class Unit:
    """One scaffold unit (a bay in plan, all its lifts) on the raster.

    Parameters
    ----------
    id : str
    corners : array_like of shape (4, 2)
        The bay's corners in plan, in order around it, metres, raster frame.
    bay : str or None
        The as-built bay it is (units from :func:`units_from_bays`).
    levels : tuple of float
        Deck heights it serves, raster frame, metres (empty: the site's, see
        :func:`judge_units`).
    """

    id: str
    corners: FloatArray
    bay: str | None = None
    levels: tuple[float, ...] = ()
    source: str = "image"
    n_corners_seen: int = 4
    status: UnitStatus | None = None
    score: float = 0.0
    reason: str = ""
    lifts: tuple[LiftState, ...] = ()
    inspection_status: str | None = None
    inspection_findings: tuple[str, ...] = ()
    geometric_status: UnitStatus | None = None
    """The geometric judgement's verdict where the classifier ran (``status`` is then the
    combined one, see :func:`scaffscan.bev.classify_units`)."""
    classifier: Any = None
    """The classifier's :class:`~scaffscan.bev.ClassifierVerdict`, where it ran."""
    extra: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        c = np.asarray(self.corners, dtype=np.float64).copy()
        if c.shape != (4, 2) or not np.isfinite(c).all():
            raise InvalidInputError(f"unit {self.id} corners must be finite, shape (4, 2)")
        c.flags.writeable = False
        object.__setattr__(self, "corners", c)
        object.__setattr__(self, "levels", tuple(float(v) for v in self.levels))

    @property
    def centre(self) -> FloatArray:
        """The centre in plan (2,), metres, raster frame."""
        return np.asarray(self.corners.mean(axis=0))

    def to_dict(self, to_input: RigidTransform | None = None, z: float = 0.0) -> dict[str, Any]:
        """The unit as ``units.json`` writes it: ``x``, ``y`` its centre in the input frame
        (through ``to_input``), metres."""
        t = to_input or RigidTransform.identity()
        cx, cy, _ = t.apply([[*self.centre, z]])[0]
        corners = t.apply(np.column_stack([self.corners, np.full(4, z)]))[:, :2]
        return {
            "id": self.id,
            "x": round(float(cx), 3),
            "y": round(float(cy), 3),
            "status": None if self.status is None else self.status.value,
            "bay": self.bay,
            "score": round(float(self.score), 3),
            "reason": self.reason,
            "inspection_status": self.inspection_status,
            "inspection_findings": list(self.inspection_findings),
            "source": self.source,
            "geometric_status": None
            if self.geometric_status is None
            else self.geometric_status.value,
            "classifier": None if self.classifier is None else self.classifier.to_dict(),
            "corners": np.round(corners, 3).tolist(),
            "lifts": [
                {
                    "z": round(lf.z, 3),
                    "state": lf.state,
                    "deck": round(lf.deck, 3),
                    "stair": round(lf.stair, 3),
                    "frame": round(lf.frame, 3),
                }
                for lf in self.lifts
            ],
        }


# ------------------------------------------------------------------------------ from bays
def units_from_bays(
    bays: Sequence[Bay], *, to_raster: RigidTransform | None = None
) -> tuple[Unit, ...]:
    """One unit per bay, its corners and deck levels moved into the raster frame.

    Parameters
    ----------
    bays : sequence of Bay
        As-built (or truth) bays.
    to_raster : RigidTransform, optional
        The bays' frame -> the raster's (identity by default).
    """
    t = to_raster or RigidTransform.identity()
    out = []
    for b in bays:
        corners = t.apply(b.corners)
        levels = tuple(
            float(t.apply([[*b.centre[:2], lf.z]])[0, 2]) for lf in b.lifts if np.isfinite(lf.z)
        )
        out.append(Unit(b.id, corners[:, :2], bay=b.id, levels=levels, source="bays"))
    return tuple(out)


# ------------------------------------------------------------------------------ verdicts
@dataclass(frozen=True)
class _Masks:
    """A unit's pixels: the interior (inset) split into cells of about ``cell`` metres, and
    the outline band split into segments of about ``cell`` along each side. Pixels off the
    raster are left out; the counts are those of the whole unit."""

    interior: npt.NDArray[np.intp]
    interior_cell: npt.NDArray[np.intp]
    n_cells: int
    cell_pixels: float
    outline: npt.NDArray[np.intp]
    outline_segment: npt.NDArray[np.intp]
    n_segments: int


def _unit_masks(image: BevImage, unit: Unit, p: BevParams) -> _Masks:
    """The flat pixel indices of a unit's interior and outline, and their cells."""
    g = image.grid
    o, a, b = unit.corners[0], unit.corners[1] - unit.corners[0], unit.corners[3] - unit.corners[0]
    la, lb = float(np.hypot(*a)), float(np.hypot(*b))
    ia, ib = max(la - 2 * p.inset, g.resolution), max(lb - 2 * p.inset, g.resolution)
    nu, nv = max(round(ia / p.cell), 1), max(round(ib / p.cell), 1)
    sides = np.array([lb, la, lb, la])  # the sides u = 0, v = 0, u = la, v = lb
    n_seg = np.maximum(np.round(sides / p.cell).astype(np.intp), 1)
    offsets = np.concatenate([[0], np.cumsum(n_seg)[:-1]])
    cell_px = ia / nu * ib / nv / g.resolution**2
    none = np.zeros(0, np.intp)
    empty = _Masks(none, none, nu * nv, cell_px, none, none, int(n_seg.sum()))
    px = g.to_pixel(unit.corners)
    pad = (p.edge + p.inset) / g.resolution + 2
    c_lo = int(max(np.floor(px[:, 0].min() - pad), 0))
    c_hi = int(min(np.ceil(px[:, 0].max() + pad), g.shape[1]))
    r_lo = int(max(np.floor(px[:, 1].min() - pad), 0))
    r_hi = int(min(np.ceil(px[:, 1].max() + pad), g.shape[0]))
    if c_hi <= c_lo or r_hi <= r_lo or la < 1e-6 or lb < 1e-6:
        return empty
    rr, cc = np.mgrid[r_lo:r_hi, c_lo:c_hi]
    xy = g.to_metres(np.column_stack([cc.ravel() + 0.5, rr.ravel() + 0.5]))
    u = (xy - o) @ (a / la)
    v = (xy - o) @ (b / lb)
    flat = (rr.ravel() * g.shape[1] + cc.ravel()).astype(np.intp)
    inside = (u > p.inset) & (u < la - p.inset) & (v > p.inset) & (v < lb - p.inset)
    iu = np.clip(((u[inside] - p.inset) / ia * nu).astype(np.intp), 0, nu - 1)
    iv = np.clip(((v[inside] - p.inset) / ib * nv).astype(np.intp), 0, nv - 1)
    within = (u > -p.edge) & (u < la + p.edge) & (v > -p.edge) & (v < lb + p.edge)
    rim = within & ~((u > p.edge) & (u < la - p.edge) & (v > p.edge) & (v < lb - p.edge))
    ur, vr = u[rim], v[rim]
    side = np.argmin(
        np.column_stack([np.abs(ur), np.abs(vr), np.abs(ur - la), np.abs(vr - lb)]), axis=1
    )
    along = np.clip(np.where(side % 2 == 0, vr, ur), 0.0, None)
    seg = np.minimum((along / sides[side] * n_seg[side]).astype(np.intp), n_seg[side] - 1)
    return _Masks(
        flat[inside],
        (iu * nv + iv).astype(np.intp),
        nu * nv,
        cell_px,
        flat[rim],
        (seg + offsets[side]).astype(np.intp),
        int(n_seg.sum()),
    )


def _closed(image: BevImage, reach: int) -> npt.NDArray[np.uint64]:
    """The occupancy word of each pixel or'ed with its neighbours' within ``reach`` pixels: a
    sparse scan's lines leave gaps between them on a deck that are not holes in it."""
    occ = image.occupancy
    if reach <= 0 or occ.size == 0:
        return occ
    rows, cols = occ.shape
    pad = np.zeros((rows + 2 * reach, cols + 2 * reach), np.uint64)
    out = np.zeros_like(occ)
    pad[reach : reach + rows, reach : reach + cols] = occ
    for dr in range(2 * reach + 1):
        for dc in range(2 * reach + 1):
            out |= pad[dr : dr + rows, dc : dc + cols]
    return out


def _band(image: BevImage, z_lo: float, z_hi: float) -> np.uint64:
    """The occupancy bits of the slices meeting ``z_lo..z_hi``."""
    return _slice_mask(*image.slices(z_lo, z_hi))


def _cells_covered(occ: npt.NDArray[np.uint64], word: np.uint64, m: _Masks, fill: float) -> float:
    """Share of the unit's interior cells with ``fill`` of their pixels holding a point in
    the slices of ``word``."""
    if not len(m.interior):
        return 0.0
    hit = (occ.reshape(-1)[m.interior] & word) != 0
    per = np.bincount(m.interior_cell[hit], minlength=m.n_cells)
    return float((per >= fill * m.cell_pixels).sum()) / m.n_cells


def _pixels_hit(occ: npt.NDArray[np.uint64], word: np.uint64, m: _Masks) -> float:
    """Share of the unit's interior pixels (off-raster ones count as empty) holding a point in
    the slices of ``word``."""
    if not len(m.interior):
        return 0.0
    n = max(m.n_cells * m.cell_pixels, 1.0)
    return min(float(((occ.reshape(-1)[m.interior] & word) != 0).sum()) / n, 1.0)


def _segments_seen(occ: npt.NDArray[np.uint64], word: np.uint64, m: _Masks) -> float:
    """Share of the unit's outline segments where two pixels at least hold a point in the
    slices of ``word``."""
    if not len(m.outline):
        return 0.0
    hit = (occ.reshape(-1)[m.outline] & word) != 0
    per = np.bincount(m.outline_segment[hit], minlength=m.n_segments)
    return float((per >= 2).sum()) / m.n_segments


_PAIRS = np.array([_slice_mask(k, k + 2) for k in range(N_SLICES - 1)], dtype=np.uint64)
"""The occupancy bits of each window of two slices, ``k`` and ``k + 1``."""


def _group_matrix(group: npt.NDArray[np.intp], n_groups: int) -> npt.NDArray[np.float32]:
    """The (n_groups, n) 0/1 matrix of which group each of n pixels is in."""
    g = np.zeros((n_groups, len(group)), np.float32)
    g[group, np.arange(len(group))] = 1.0
    return g


def _pair_profiles(
    occ: npt.NDArray[np.uint64], m: _Masks, fill: float
) -> tuple[FloatArray, FloatArray]:
    """For every two-slice window (63,): the share of the unit's interior cells covered (as
    :func:`_cells_covered`) and of its outline segments seen (as :func:`_segments_seen`)."""
    covered, seen = np.zeros(N_SLICES - 1), np.zeros(N_SLICES - 1)
    if len(m.interior):
        hit = ((occ.reshape(-1)[m.interior][:, None] & _PAIRS[None, :]) != 0).astype(np.float32)
        counts = _group_matrix(m.interior_cell, m.n_cells) @ hit
        covered = (counts >= fill * m.cell_pixels).sum(axis=0) / m.n_cells
    if len(m.outline):
        hit = ((occ.reshape(-1)[m.outline][:, None] & _PAIRS[None, :]) != 0).astype(np.float32)
        counts = _group_matrix(m.outline_segment, m.n_segments) @ hit
        seen = (counts >= 2).sum(axis=0) / m.n_segments
    return covered, seen


@dataclass(frozen=True)
class _View:
    """A unit's pixels and its two-slice profiles, computed once a judgement."""

    masks: _Masks
    covered: FloatArray
    seen: FloatArray
    top: float = -np.inf
    """The height its corner uprights reach (:func:`_unit_top`), metres."""


def _view(image: BevImage, occ: npt.NDArray[np.uint64], unit: Unit, p: BevParams) -> _View:
    m = _unit_masks(image, unit, p)
    return _View(m, *_pair_profiles(occ, m, p.cell_fill), top=_unit_top(image, unit))


def _ground(image: BevImage) -> float:
    """The ground height, metres (see :attr:`BevImage.ground`)."""
    return image.ground


def site_levels(
    image: BevImage, units: Sequence[Unit], *, params: BevParams | None = None
) -> tuple[float, ...]:
    """The deck levels of the site, raster frame, metres: the heights (a metre or more above
    the ground) where some unit's interior cells are covered by ``level_present`` within two
    slices and its frame is seen all round (``frame_seen``) there: a level is looked for
    leniently, each unit's deck on it is then judged strictly."""
    p = params or BevParams()
    occ = _closed(image, p.close_gaps)
    return _site_levels(image, [_view(image, occ, u, p) for u in units], p)


_GUARD_ABOVE = 0.5
"""A site level is a deck where some bay's uprights rise this far above it at least, metres
(guard rails stand a metre above a deck; a roof sheet over a bay tops its uprights)."""


def _site_levels(image: BevImage, views: Sequence[_View], p: BevParams) -> tuple[float, ...]:
    if not views:
        return ()
    best = np.zeros(N_SLICES - 1)
    zk = image.z0 + (np.arange(N_SLICES - 1) + 1.0) * image.slice_height
    for v in views:
        # a level holds a deck over much of some bay, and that bay's frame all round, with
        # the bay's uprights (its guard rails) rising above it: a sheeting's roof is no deck
        framed = (v.seen >= p.frame_seen) & (v.top >= zk + _GUARD_ABOVE)
        best = np.maximum(best, np.where(framed, v.covered, 0.0))
    on = (best >= p.level_present) & (zk > _ground(image) + 1.0)
    levels: list[float] = []
    for k in np.flatnonzero(on).tolist():
        z = float(zk[k])  # the boundary between the pair's slices: the deck
        if levels and z - levels[-1] < p.same_level:
            levels[-1] = (levels[-1] + z) / 2
        else:
            levels.append(z)
    return tuple(levels)


def _stair(
    image: BevImage, occ: npt.NDArray[np.uint64], m: _Masks, below: float, z: float, p: BevParams
) -> tuple[float, float]:
    """The share of the bay's cells holding points in the band between two levels (clear of
    both decks), and the share of the band's slices that hold points over 3 % of the bay: a
    flight climbs through them all, a person or a stack on the deck below fills few pixels."""
    lo = below + p.deck_above + image.slice_height
    hi = z - p.deck_below - image.slice_height
    k_lo, k_hi = image.slices(lo, hi)
    k_lo, k_hi = max(k_lo, 0), min(k_hi, N_SLICES)
    if hi <= lo or k_hi <= k_lo:
        return 0.0, 0.0
    union = _cells_covered(occ, _slice_mask(k_lo, k_hi), m, p.cell_fill)
    per = [_pixels_hit(occ, _slice_mask(k, k + 1), m) for k in range(k_lo, k_hi)]
    return union, sum(f >= 0.03 for f in per) / len(per)


def _unit_top(image: BevImage, unit: Unit) -> float:
    """The height the unit's corner uprights reach, metres (the median of the corners seen;
    ``-inf`` where none is)."""
    g = image.grid
    tops = []
    for col, row in np.floor(g.to_pixel(unit.corners)).astype(int):
        r0, r1 = max(row - 2, 0), min(row + 3, g.shape[0])
        c0, c1 = max(col - 2, 0), min(col + 3, g.shape[1])
        patch = image.max_z[r0:r1, c0:c1]
        if patch.size and np.isfinite(patch).any():
            tops.append(float(np.nanmax(patch)))
    return float(np.median(tops)) if tops else -np.inf


def _ledger_level(image: BevImage, view: _View, lo: float, hi: float, p: BevParams) -> float | None:
    """The lowest height in ``lo..hi`` where the unit's frame is seen all round (its ledgers
    and transoms: a lift), or ``None``."""
    k_lo, k_hi = image.slices(lo, hi)
    for k in range(max(k_lo, 0), min(k_hi, N_SLICES - 1)):
        if view.seen[k] >= p.frame_seen:
            return float(image.z0 + (k + 1) * image.slice_height)
    return None


def _all_levels(
    image: BevImage,
    view: _View,
    unit: Unit,
    levels: Sequence[float],
    p: BevParams,
) -> list[tuple[float, bool]]:
    """The unit's levels, each with whether the map shows where it is: the levels given, plus
    a lift wherever the uprights leave a gap no scaffold leaves between its working levels
    (over ``max_lift_gap`` from the ground or between two levels, over ``guard_reach`` above
    the top one): at the frame's level where its ledgers show, else an unseen level there."""
    ground = _ground(image)
    top = _unit_top(image, unit)
    out = [(float(z), True) for z in sorted(levels)]
    for _ in range(8):  # each pass fills one gap; scaffolds have few lifts
        zs = [ground, *(z for z, _ in out)]
        gap = None
        for lo, hi in pairwise(zs):
            if hi - lo > p.max_lift_gap:
                start = lo + 1.0 if lo == ground else lo + p.guard_reach - 0.3
                gap = (start, hi - 1.0, lo)
                break
        if gap is None and np.isfinite(top) and top - zs[-1] > p.guard_reach:
            start = zs[-1] + p.guard_reach - 0.3 if len(zs) > 1 else ground + 1.0
            gap = (start, top - 0.3, zs[-1])
        if gap is None:
            break
        z = _ledger_level(image, view, gap[0], gap[1], p)
        out.append((z, True) if z is not None else (min(gap[2] + 2.0, gap[1]), False))
        out.sort()
    return out


def _judge(
    image: BevImage,
    occ: npt.NDArray[np.uint64],
    unit: Unit,
    view: _View,
    levels: Sequence[float],
    p: BevParams,
) -> Unit:
    m = view.masks
    states = []
    below = _ground(image)
    for z, shown in _all_levels(image, view, unit, levels, p):
        window = _band(image, z - p.deck_below, z + p.deck_above)
        deck = _cells_covered(occ, window, m, p.cell_fill)
        frame = _segments_seen(occ, window, m)
        stair, spread = _stair(image, occ, m, below, z, p)
        if deck >= p.deck_present:
            state = "deck"
        elif stair >= p.stair_present and spread >= p.stair_spread:
            state = "stair"
        elif shown and frame >= p.frame_seen and deck <= p.deck_absent:
            state = "missing"
        else:
            state = "not_observed"
        states.append(LiftState(z, state, deck, stair, frame))
        below = z
    return _verdict(replace(unit, lifts=tuple(states)), p)


def _verdict(unit: Unit, p: BevParams) -> Unit:
    lifts = unit.lifts
    missing = [lf for lf in lifts if lf.state == "missing"]
    unseen = [lf for lf in lifts if lf.state == "not_observed"]
    if missing and unit.n_corners_seen == 4:
        lf = missing[0]
        return replace(
            unit,
            status=UnitStatus.UNSAFE,
            score=0.5 + 0.5 * lf.frame * (1.0 - lf.deck / max(p.deck_absent, 1e-9)),
            reason=f"no deck nor stair at {lf.z:.2f} m: {lf.deck:.0%} of the bay's cells hold "
            f"points at deck level while {lf.frame:.0%} of its frame is seen there",
        )
    if not lifts:
        return replace(
            unit, status=UnitStatus.NOT_OBSERVED, score=0.0, reason="no working level known"
        )
    if unit.n_corners_seen < 4:
        return replace(
            unit,
            status=UnitStatus.NOT_OBSERVED,
            score=0.0,
            reason=f"only {unit.n_corners_seen} of the bay's 4 uprights are seen",
        )
    if unseen:
        lf = unseen[0]
        return replace(
            unit,
            status=UnitStatus.NOT_OBSERVED,
            score=1.0 - len(unseen) / len(lifts),
            reason=f"the map does not show the level at {lf.z:.2f} m: deck on {lf.deck:.0%} of "
            f"the bay's cells, {lf.frame:.0%} of its frame seen",
        )
    ev = [lf.deck if lf.state == "deck" else lf.stair for lf in lifts]
    kinds = "/".join(lf.state for lf in lifts)
    return replace(
        unit,
        status=UnitStatus.SAFE,
        score=float(min(ev)),
        reason=f"{len(lifts)} level(s) served ({kinds}), the least covered {min(ev):.0%}",
    )


def judge_units(
    image: BevImage,
    units: Sequence[Unit],
    *,
    levels: ArrayLike | None = None,
    params: BevParams | None = None,
) -> tuple[Unit, ...]:
    """Each unit with its status, score (0..1: how clearly the map shows the verdict), reason
    and per-lift states (see the module docstring).

    Parameters
    ----------
    image : BevImage
    units : sequence of Unit
        From :func:`units_from_bays` or :func:`detect_units`.
    levels : array_like of float, optional
        The deck levels every unit serves, raster frame, metres. Default: each unit's own
        (a bay's lifts), else the site's (:func:`site_levels`). A level the map does not show
        in a unit leaves it ``not_observed``: an unseen top lift is not a lift that is not
        there.
    params : BevParams, optional
    """
    p = params or BevParams()
    occ = _closed(image, p.close_gaps)
    views = [_view(image, occ, u, p) for u in units]
    if levels is not None:
        given = [float(z) for z in np.atleast_1d(np.asarray(levels, dtype=np.float64))]
        return tuple(_judge(image, occ, u, v, given, p) for u, v in zip(units, views, strict=True))
    site: Sequence[float] | None = None
    out = []
    for u, v in zip(units, views, strict=True):
        if not u.levels and site is None:
            site = _site_levels(image, views, p)
        out.append(_judge(image, occ, u, v, u.levels or site or (), p))
    return tuple(out)
