"""Scaffold units on a bird's-eye raster: where they are, and whether each is safe.

A unit is one bay in plan with all its lifts (the study's unit). Units come from the as-built
bays where the geometric inspection ran (:func:`units_from_bays`), or from the raster itself
(:func:`detect_units`: uprights are the pixel columns filled from the ground up, and a bay is
four of them on the scaffold's grid). :func:`judge_units` then reads each unit's lifts off
the occupancy word:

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
from typing import Any

import cv2
import numpy as np
import numpy.typing as npt

from scaffscan.bev._params import BevParams
from scaffscan.bev._raster import N_SLICES, BevImage
from scaffscan.errors import InvalidInputError
from scaffscan.geometry import RigidTransform
from scaffscan.model import Bay
from scaffscan.typing import ArrayLike, FloatArray

__all__ = [
    "LiftState",
    "Unit",
    "UnitStatus",
    "detect_units",
    "find_uprights",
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


# ------------------------------------------------------------------------------ from the image
def _highest_bit(words: npt.NDArray[np.uint64]) -> npt.NDArray[np.int64]:
    top = np.full(words.shape, -1, dtype=np.int64)
    for k in range(N_SLICES):
        top[((words >> np.uint64(k)) & np.uint64(1)) == 1] = k
    return top


def _lowest_bit(words: npt.NDArray[np.uint64]) -> npt.NDArray[np.int64]:
    low = (words & (~words + np.uint64(1))).astype(np.float64)  # exact powers of two
    out = np.full(words.shape, -1, dtype=np.int64)
    has = words != 0
    out[has] = np.log2(low[has]).astype(np.int64)
    return out


def find_uprights(image: BevImage, *, params: BevParams | None = None) -> FloatArray:
    """Upright positions in plan (k, 2), metres, raster frame: small blobs of pixels whose
    points fill ``upright_min_height`` and ``upright_fill`` of their height span."""
    p = params or BevParams()
    need = int(np.ceil(p.upright_min_height / image.slice_height))
    filled = np.bitwise_count(image.occupancy).astype(np.int64)
    cand = np.flatnonzero(filled >= need)
    if len(cand) == 0:
        return np.zeros((0, 2))
    words = image.occupancy.reshape(-1)[cand]
    span = _highest_bit(words) - _lowest_bit(words) + 1
    keep = cand[filled.reshape(-1)[cand] >= p.upright_fill * span]
    mask = np.zeros(image.grid.shape, dtype=np.uint8)
    mask.reshape(-1)[keep] = 1
    biggest = p.upright_max_size / image.grid.resolution + 1
    # a wall or a stack sampled sparsely breaks into small blobs: blobs that join into a large
    # one when grown by a pixel are not uprights
    grow = 1
    grown = cv2.dilate(mask, np.ones((2 * grow + 1, 2 * grow + 1), np.uint8))
    _, glab, gstats, _ = cv2.connectedComponentsWithStats(grown, connectivity=8)
    wide = (
        np.maximum(gstats[:, cv2.CC_STAT_WIDTH], gstats[:, cv2.CC_STAT_HEIGHT]) > biggest + 2 * grow
    )
    wide[0] = True
    mask[wide[np.asarray(glab, dtype=np.intp)]] = 0
    n, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
    weight = image.count.astype(np.float64)
    rows, cols = np.indices(image.grid.shape)
    out = []
    lab = labels.reshape(-1)
    for i in range(1, n):
        if max(stats[i, cv2.CC_STAT_WIDTH], stats[i, cv2.CC_STAT_HEIGHT]) > biggest:
            continue
        idx = np.flatnonzero(lab == i) if n < 64 else None
        if idx is None:
            x, y, w, h = (int(stats[i, k]) for k in range(4))
            sub = labels[y : y + h, x : x + w] == i
            ww = weight[y : y + h, x : x + w][sub]
            cc = cols[y : y + h, x : x + w][sub]
            rr = rows[y : y + h, x : x + w][sub]
        else:
            ww = weight.reshape(-1)[idx]
            cc, rr = cols.reshape(-1)[idx], rows.reshape(-1)[idx]
        ww = np.maximum(ww, 1.0)
        out.append([np.average(cc + 0.5, weights=ww), np.average(rr + 0.5, weights=ww)])
    if not out:
        return np.zeros((0, 2))
    return image.grid.to_metres(np.asarray(out))


def _clusters(values: FloatArray, gap: float) -> list[npt.NDArray[np.intp]]:
    order = np.argsort(values)
    v = values[order]
    cuts = np.flatnonzero(np.diff(v) > gap) + 1
    return [np.asarray(order[g], dtype=np.intp) for g in np.split(np.arange(len(v)), cuts)]


def _grid_axis(points: FloatArray, reach: float) -> float:
    """The scaffold grid's direction in plan, radians (mod 90 degrees): the mean of the
    directions between near uprights, folded four times round the circle."""
    d = points[None, :, :] - points[:, None, :]
    dist = np.hypot(d[..., 0], d[..., 1])
    near = (dist > 0.2) & (dist < reach)
    if not near.any():
        return 0.0
    phi = np.arctan2(d[..., 1][near], d[..., 0][near])
    s = np.exp(4j * phi).sum()
    return float(np.angle(s) / 4.0)


def detect_units(image: BevImage, *, params: BevParams | None = None) -> tuple[Unit, ...]:
    """Units found on the raster alone (a partial map, a live map, no inspection).

    The uprights (:func:`find_uprights`) are put on the scaffold's grid: its direction from
    the directions between near uprights, its lines from clustering the uprights across and
    along it; a unit is a cell of the grid between lines ``bay_min`` to ``bay_max`` apart with
    at least three of its four corner uprights seen (one corner unseen leaves it
    ``not_observed``). One straight or rectangular grid a site: an L-shaped run at another
    angle is not split out.
    """
    p = params or BevParams()
    ups = find_uprights(image, params=p)
    if len(ups) < 3:
        return ()
    theta = _grid_axis(ups, p.bay_max)
    c, s = np.cos(theta), np.sin(theta)
    rot = np.array([[c, s], [-s, c]])
    uv = ups @ rot.T
    tol = p.bay_min / 2
    cols = [float(uv[g, 0].mean()) for g in _clusters(uv[:, 0], tol)]
    # a line along the scaffold holds two uprights at least (a lone pole is not a row)
    rows = [float(uv[g, 1].mean()) for g in _clusters(uv[:, 1], tol) if len(g) >= 2]
    near = p.bay_min / 2

    def seen(u: float, v: float) -> bool:
        return bool((np.hypot(uv[:, 0] - u, uv[:, 1] - v) < near).any())

    units: list[Unit] = []
    for j in range(len(rows) - 1):
        if not p.bay_min <= rows[j + 1] - rows[j] <= p.bay_max:
            continue
        for i in range(len(cols) - 1):
            if not p.bay_min <= cols[i + 1] - cols[i] <= p.bay_max:
                continue
            quad = [(cols[i], rows[j]), (cols[i + 1], rows[j]), (cols[i + 1], rows[j + 1])]
            quad.append((cols[i], rows[j + 1]))
            n_seen = sum(seen(u, v) for u, v in quad)
            if n_seen < 3:
                continue
            corners = np.asarray(quad) @ rot
            units.append(Unit(f"U{len(units) + 1}", corners, n_corners_seen=n_seen))
    return tuple(units)


# ------------------------------------------------------------------------------ verdicts
@dataclass(frozen=True)
class _Masks:
    interior: npt.NDArray[np.intp]
    outline: npt.NDArray[np.intp]


def _unit_masks(image: BevImage, unit: Unit, p: BevParams) -> _Masks:
    """Flat pixel indices of a unit's interior (inset) and of its outline band."""
    g = image.grid
    px = g.to_pixel(unit.corners)
    pad = (p.edge + p.inset) / g.resolution + 2
    c_lo = int(max(np.floor(px[:, 0].min() - pad), 0))
    c_hi = int(min(np.ceil(px[:, 0].max() + pad), g.shape[1]))
    r_lo = int(max(np.floor(px[:, 1].min() - pad), 0))
    r_hi = int(min(np.ceil(px[:, 1].max() + pad), g.shape[0]))
    empty = _Masks(np.zeros(0, np.intp), np.zeros(0, np.intp))
    if c_hi <= c_lo or r_hi <= r_lo:
        return empty
    rr, cc = np.mgrid[r_lo:r_hi, c_lo:c_hi]
    xy = g.to_metres(np.column_stack([cc.ravel() + 0.5, rr.ravel() + 0.5]))
    o, a, b = unit.corners[0], unit.corners[1] - unit.corners[0], unit.corners[3] - unit.corners[0]
    la, lb = float(np.hypot(*a)), float(np.hypot(*b))
    if la < 1e-6 or lb < 1e-6:
        return empty
    u = (xy - o) @ (a / la)
    v = (xy - o) @ (b / lb)
    flat = (rr.ravel() * g.shape[1] + cc.ravel()).astype(np.intp)
    inside = (u > p.inset) & (u < la - p.inset) & (v > p.inset) & (v < lb - p.inset)
    within = (u > -p.edge) & (u < la + p.edge) & (v > -p.edge) & (v < lb + p.edge)
    rim = within & ~((u > p.edge) & (u < la - p.edge) & (v > p.edge) & (v < lb - p.edge))
    return _Masks(flat[inside], flat[rim])


def _expected_pixels(unit: Unit, image: BevImage, p: BevParams) -> tuple[int, int]:
    """How many interior and outline pixels the unit would have on an unbounded raster."""
    a = unit.corners[1] - unit.corners[0]
    b = unit.corners[3] - unit.corners[0]
    la, lb = float(np.hypot(*a)), float(np.hypot(*b))
    r2 = image.grid.resolution**2
    inner = max(la - 2 * p.inset, 0) * max(lb - 2 * p.inset, 0) / r2
    rim = (
        (la + 2 * p.edge) * (lb + 2 * p.edge) - max(la - 2 * p.edge, 0) * max(lb - 2 * p.edge, 0)
    ) / r2
    return max(int(inner), 1), max(int(rim), 1)


def _fraction(hit: npt.NDArray[np.bool_], idx: npt.NDArray[np.intp], expected: int) -> float:
    """Share of the ``expected`` pixels that are hit (pixels off the raster count as empty)."""
    return min(float(hit.reshape(-1)[idx].sum()) / expected, 1.0) if len(idx) else 0.0


def site_levels(
    image: BevImage, units: Sequence[Unit], *, params: BevParams | None = None
) -> tuple[float, ...]:
    """The deck levels of the site, raster frame, metres: the heights (a metre or more above
    the ground) where some unit's interior is covered by ``deck_present`` at one slice."""
    p = params or BevParams()
    if not units:
        return ()
    best = np.zeros(N_SLICES)
    for u in units:
        m = _unit_masks(image, u, p)
        n_in, _ = _expected_pixels(u, image, p)
        if len(m.interior) == 0:
            continue
        words = image.occupancy.reshape(-1)[m.interior]
        for k in range(N_SLICES):
            frac = float(((words >> np.uint64(k)) & np.uint64(1)).sum()) / n_in
            best[k] = max(best[k], frac)
    zk = image.z0 + (np.arange(N_SLICES) + 0.5) * image.slice_height
    ground = _ground(image)
    on = (best >= p.deck_present) & (zk > ground + 1.0)
    levels: list[float] = []
    for k in np.flatnonzero(on).tolist():
        z = float(image.z0 + (k + 1) * image.slice_height)  # the top of the slice: the deck
        if levels and z - levels[-1] < p.same_level:
            levels[-1] = z
        else:
            levels.append(z)
    return tuple(levels)


def _ground(image: BevImage) -> float:
    """The ground height, metres: the median lowest point of the occupied pixels."""
    has = image.count > 0
    return float(np.median(image.min_z[has])) if has.any() else image.z0


def _judge(image: BevImage, unit: Unit, levels: Sequence[float], p: BevParams) -> Unit:
    m = _unit_masks(image, unit, p)
    n_in, n_rim = _expected_pixels(unit, image, p)
    rim_top = image.max_z.reshape(-1)[m.outline] if len(m.outline) else np.zeros(0)
    top = float(np.nanmax(rim_top)) if len(rim_top) and np.isfinite(rim_top).any() else -np.inf
    ground = _ground(image)
    served = [z for z in sorted(levels) if z <= top - 0.3]
    states = []
    below = ground
    for z in served:
        deck_hit = image.occupied(z - p.deck_below, z + p.deck_above)
        deck = _fraction(deck_hit, m.interior, n_in)
        frame = _fraction(deck_hit, m.outline, n_rim)
        lo, hi = below + p.deck_above + image.slice_height, z - p.deck_below - image.slice_height
        stair = _fraction(image.occupied(lo, hi), m.interior, n_in) if hi > lo else 0.0
        if deck >= p.deck_present:
            state = "deck"
        elif stair >= p.stair_present:
            state = "stair"
        elif frame >= p.frame_seen and deck <= p.deck_absent:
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
            score=min(lf.frame, 1.0) * (1.0 - lf.deck / max(p.deck_absent, 1e-9)) * 0.5 + 0.5,
            reason=f"no deck nor stair at {lf.z:.2f} m: {lf.deck:.0%} of the bay holds points "
            f"at deck level while {lf.frame:.0%} of its frame is seen there",
        )
    if not lifts:
        return replace(
            unit,
            status=UnitStatus.NOT_OBSERVED,
            score=0.0,
            reason="no working level seen in this unit",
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
            reason=f"the map does not show the level at {lf.z:.2f} m: deck {lf.deck:.0%} of "
            f"the bay, frame {lf.frame:.0%} seen",
        )
    ev = [
        min((lf.deck if lf.state == "deck" else lf.stair / p.stair_present * p.deck_present), 1.0)
        for lf in lifts
    ]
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
        The site's deck levels, raster frame, metres. Default: the union of the units' own
        levels, or, where none has any, :func:`site_levels`. A unit serves the levels below
        its frame's top.
    """
    p = params or BevParams()
    if levels is None:
        own = sorted({z for u in units for z in u.levels})
        merged: list[float] = []
        for z in own:
            if merged and z - merged[-1] < p.same_level:
                continue
            merged.append(z)
        lv: Sequence[float] = merged or site_levels(image, units, params=p)
    else:
        lv = [float(z) for z in np.atleast_1d(np.asarray(levels, dtype=np.float64))]
    return tuple(_judge(image, u, lv, p) for u in units)
