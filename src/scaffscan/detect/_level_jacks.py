"""The ground under each upright's foot, and how far its base jack reaches down to it.

On sloped or stepped ground a plumb, level scaffold stands on base jacks of different
extensions; the frame makes no finding, but each jack's extension is worth reporting (a long
one is a finding of its own where the rule pack sets a limit).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any, cast

import numpy as np

from scaffscan.detect._types import Levelled
from scaffscan.geometry import near_plan_boxes
from scaffscan.model import Component, Tube
from scaffscan.typing import FloatArray

__all__ = ["BaseJack", "base_jacks", "frame_ground", "ground_under", "trim_to_foot"]

PLATE_THICKNESS = 0.006
"""A base plate's thickness, metres: the jack reaches from the plate's top to the foot."""

_SLICE = 0.05
"""Height of the slices the foot is looked for in, metres."""
_FOOT_BOX = 0.2
_FOOT_SPLIT_POINTS = 8
"""Fewest points in the two slices round the foot for it to be placed between points."""
_FOOT_SPLIT_MISFIT = 0.25
"""...and the share of them at most on the wrong side of the split (else the slice's middle)."""
"""Half the side of the plan box round an upright's low end its foot is looked for in, metres."""


@dataclass(frozen=True)
class BaseJack:
    """An upright's foot over the ground (local levelled frame, metres).

    ``foot_z`` is the upright tube's foot (``foot_from``): ``"stem"``, where the points up its
    axis turn from the thinner jack stem's radius to the tube's; ``"level"``, the height the
    feet found so share (a level frame's feet stand at one height whatever the ground does);
    ``"tube_end"``, the tube's fitted low end where neither is known (not a measured foot: the
    fit may stop short of it or run down the stem, so no finding rests on it). ``ground_z`` is
    the ground under it (the median of the ground points within ``radius`` in plan, else the
    ground plane: ``source`` "points" or "plane"); ``extension`` the jack between the plate's
    top and the foot.
    """

    upright: str
    foot: tuple[float, float]
    foot_z: float
    ground_z: float
    extension: float
    source: str
    foot_from: str = "stem"

    @property
    def measured(self) -> bool:
        """Whether the foot was seen (``foot_from`` is not ``"tube_end"``)."""
        return self.foot_from != "tube_end"

    def to_dict(self) -> dict[str, Any]:
        return {
            "upright": self.upright,
            "foot_z": round(self.foot_z, 4),
            "ground_z": round(self.ground_z, 4),
            "extension": round(self.extension, 4),
            "ground_from": self.source,
            "foot_from": self.foot_from,
        }


def ground_under(
    lev: Levelled, xy: FloatArray, *, radius: float = 0.5, min_points: int = 10
) -> tuple[FloatArray, list[str]]:
    """The ground's height under plan points ``xy`` (n, 2) of the levelled frame, metres (n,),
    and where each came from.

    The median height of the ground points (``lev.masks["ground"]``) within ``radius`` in
    plan (``"points"``: it follows a step or a hollow), else the ground plane (``"plane"``),
    else ``lev.ground_z`` (``"level"``: no ground seen).

    Examples
    --------
    >>> from scaffscan.synth._testscene import small_site
    >>> from scaffscan.synth import scan_tls
    >>> from scaffscan.detect import level_cloud
    >>> lev = level_cloud(scan_tls(small_site(), angular_resolution_deg=0.5, rng=0))
    >>> z, src = ground_under(lev, np.array([[0.0, 1.0]]))
    >>> abs(float(z[0])) < 0.02, src
    (True, ['points'])
    """
    q = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    ground = lev.cloud.xyz[lev.masks["ground"]] if "ground" in lev.masks else np.zeros((0, 3))
    ground = ground[near_plan_boxes(ground[:, :2], q, radius)]  # one pass, not one per point
    out = np.full(len(q), float(lev.ground_z))
    how = ["level"] * len(q)
    for i, p in enumerate(q):
        box = (np.abs(ground[:, 0] - p[0]) < radius) & (np.abs(ground[:, 1] - p[1]) < radius)
        cand = ground[box]
        near = cand[np.linalg.norm(cand[:, :2] - p, axis=1) < radius]
        if len(near) >= min_points:
            out[i], how[i] = float(np.median(near[:, 2])), "points"
        elif lev.ground_plane is not None:
            nx, ny, nz, d = lev.ground_plane
            out[i], how[i] = (d - nx * float(p[0]) - ny * float(p[1])) / nz, "plane"
    return out, how


def frame_ground(
    lev: Levelled,
    tubes: list[Tube] | tuple[Tube, ...],
    *,
    max_tilt_deg: float = 10.0,
    min_length: float = 1.0,
    reach: float = 2.5,
    margin: float = 0.05,
) -> float:
    """The ground level the frame is measured from: the highest ground a standing upright's
    foot is over, metres (``lev.ground_z`` on level ground, or where no tube stands on it).

    On sloped or stepped ground a level frame's feet stand at one height over ground that
    falls away: its jacks are shortest where the ground is highest, and there the frame stands
    as on level ground (a foot within a jack's reach of it, the lowest lift above it). The
    candidates are the tubes within ``max_tilt_deg`` of vertical and at least ``min_length``
    long whose low end is within ``reach`` above the ground under it
    (:func:`ground_under`); ground sloping away under them does not lower the level. Ground
    within ``margin`` of ``lev.ground_z`` is level ground: ``lev.ground_z`` is kept.
    """
    lows = []
    for t in tubes:
        d = t.direction
        if t.length < min_length or abs(float(d[2])) < np.cos(np.radians(max_tilt_deg)):
            continue
        lows.append(t.start if t.start[2] < t.end[2] else t.end)
    if not lows or "ground" not in lev.masks or not lev.masks["ground"].any():
        return float(lev.ground_z)
    low = np.array(lows)
    gz, how = ground_under(lev, low[:, :2])
    height = low[:, 2] - gz
    ok = np.array([h != "level" for h in how]) & (height > -0.1) & (height < reach)
    if not ok.any():
        return float(lev.ground_z)
    top = float(gz[ok].max())
    return top if top > float(lev.ground_z) + margin else float(lev.ground_z)


def base_jacks(
    lev: Levelled,
    uprights: list[Component] | tuple[Component, ...],
    *,
    radius: float = 0.5,
    reach: float = 2.5,
    unseen_stem: float = 0.6,
    min_points: int = 10,
    level_band: float = 0.1,
    same_level: float = 0.5,
) -> tuple[BaseJack, ...]:
    """The base jack of every upright whose foot is within ``reach`` metres of the ground.

    Parameters
    ----------
    lev : Levelled
        The levelled scan (its ``ground`` mask and ``ground_plane``).
    uprights : sequence of Component
        Uprights (tubes) in the local frame; stacked ones (their foot high above the ground)
        have no jack and are left out.
    radius : float
        Ground points within this plan distance of a foot give its ground level, metres...
    reach : float
        ...and the stem is looked for this far up the upright's axis from it, metres: an
        upright whose tube ends higher has a jack only where its stem and tube are seen
        there...
    unseen_stem : float
        ...nor one more than this above it where no stem is told apart from the tube, metres
        (a stacked upright's low end), unless its tube ends within ``same_level`` of the
        level the other feet share (a long jack under a level frame on sloped ground).
    min_points : int
        Fewest ground points for their median; with fewer the ground plane is used (none: the
        foot is left out: no ground seen, no extension claimed).
    level_band, same_level : float
        A level frame's feet stand at one height whatever the ground does: the height most
        feet found on their stems share (at least two within ``level_band`` of one another,
        metres) is every foot's within ``same_level`` of it and every foot's not found (metres;
        one foot's profile read wrong does not make its jack long); a foot further off (a
        stepped base) keeps its own.
    """
    seen: list[tuple[Component, FloatArray, float, str, float | None]] = []
    tubes = [cast(Tube, c.shape) for c in uprights]
    lows = np.array([t.start if t.start[2] < t.end[2] else t.end for t in tubes]).reshape(-1, 3)
    zs, froms = ground_under(lev, lows[:, :2], radius=radius, min_points=min_points)
    xyz = lev.cloud.xyz
    feet = xyz[near_plan_boxes(xyz[:, :2], lows[:, :2], _FOOT_BOX)]  # the points _foot looks at
    for c, tube, low, gz_i, source in zip(uprights, tubes, lows, zs, froms, strict=True):
        gz = float(gz_i)
        if source == "level":
            continue
        height = float(low[2]) - gz
        if height < -radius:
            continue
        # a tube fitted to the upper part only (its lower part seen too sparsely for a fit)
        # still shows the stem and the tube up its axis
        foot = _foot(feet, tube, gz, reach)
        if foot is not None and foot - gz > _LONGEST_STEM:
            foot = None  # no jack screw is that long: the profile read noise, not a stem
        if height > reach and foot is None:
            continue
        seen.append((c, low, gz, source, foot))
    level = _common_foot([f for *_, f in seen if f is not None], level_band)
    out: list[BaseJack] = []
    for c, low, gz, source, own in seen:
        # no stem told apart and the tube ends high: a foot only where the tube ends at the
        # level the other feet share (a long jack under a level frame), else a stacked
        # upright's low end
        high = own is None and float(low[2]) - gz > unseen_stem
        if high and (level is None or abs(float(low[2]) - level) >= same_level):
            continue
        if level is not None and (own is None or abs(own - level) < same_level):
            foot, how = level, "level"
        elif own is not None:
            foot, how = own, "stem"
        else:
            foot, how = float(low[2]), "tube_end"
        out.append(
            BaseJack(
                upright=c.id,
                foot=(float(low[0]), float(low[1])),
                foot_z=foot,
                ground_z=gz,
                extension=max(0.0, foot - gz - PLATE_THICKNESS),
                source=source,
                foot_from=how,
            )
        )
    return tuple(out)


_LONGEST_STEM = 1.0
"""A foot read from the stem's profile higher than this above the ground is no foot: base
jack screws are at most about a metre long, and on a noisy (SLAM) scan the stem and the tube
cannot be told apart, metres."""


def _common_foot(feet: list[float], band: float) -> float | None:
    """The level most feet share (the median of the largest group within ``band`` of one
    another, at least two); None without such a group."""
    if len(feet) < 2:
        return None
    f = np.sort(np.asarray(feet))
    counts = [int(((f >= x - band) & (f <= x + band)).sum()) for x in f]
    if max(counts) < 2:
        return None
    x = f[int(np.argmax(counts))]
    return float(np.median(f[(f >= x - band) & (f <= x + band)]))


def trim_to_foot(c: Component, jack: BaseJack, *, margin: float = 0.05) -> Component:
    """The upright ``c`` without the jack stem its tube fit ran down into: its low end moved up
    its axis to the foot where the foot lies more than ``margin`` above it (the stem is seen
    there, so the tube's end is too); else ``c`` unchanged."""
    tube = cast(Tube, c.shape)
    lo, hi = (tube.start, tube.end) if tube.start[2] < tube.end[2] else (tube.end, tube.start)
    if jack.foot_z <= float(lo[2]) + margin or jack.foot_z >= float(hi[2]) - margin:
        return c
    t = (jack.foot_z - float(lo[2])) / float(hi[2] - lo[2])
    foot = lo + t * (hi - lo)
    shape = (
        Tube(foot, hi, diameter=tube.diameter)
        if lo is tube.start
        else Tube(hi, foot, diameter=tube.diameter)
    )
    return replace(c, shape=shape)


def _foot(xyz: np.ndarray, tube: Tube, ground_z: float, reach: float) -> float | None:
    """The z of the upright's foot: up its axis from the ground to ``reach`` above it, the
    slices (``_SLICE``) split by their points' median distance from the axis into the thinner
    stem and the tube (two clusters at least 2.5 mm apart); walking down from the top, the foot
    is the middle of the lowest tube slice before three stem slices in a row, with most slices
    below it thin and most above it not. None where no stem is told apart (a short jack, too
    few points)."""
    d = tube.direction if tube.direction[2] > 0 else -tube.direction
    low = tube.start if tube.start[2] < tube.end[2] else tube.end
    top = ground_z + reach
    box = (np.abs(xyz[:, 0] - low[0]) < _FOOT_BOX) & (np.abs(xyz[:, 1] - low[1]) < _FOOT_BOX)
    q = xyz[box & (xyz[:, 2] > ground_z + 0.02) & (xyz[:, 2] < top)]
    if len(q) < 20:
        return None
    off = q - low
    r = np.linalg.norm(off - np.outer(off @ d, d), axis=1)
    near = r < tube.diameter / 2 + 0.01
    q, r = q[near], r[near]
    edges = np.arange(ground_z + 0.02, top, _SLICE)
    idx = np.digitize(q[:, 2], edges) - 1
    med = np.full(len(edges), np.nan)
    for i in np.unique(idx):
        sel = idx == i
        if sel.sum() >= 2:
            med[i] = float(np.median(r[sel]))
    seen = np.flatnonzero(~np.isnan(med))
    if len(seen) < 4:
        return None
    v = med[seen]
    lo_c, hi_c = float(v.min()), float(v.max())
    for _ in range(10):  # two means in one dimension
        thin = np.abs(v - lo_c) < np.abs(v - hi_c)
        if thin.all() or not thin.any():
            return None
        lo_c, hi_c = float(v[thin].mean()), float(v[~thin].mean())
    if hi_c - lo_c < 0.0025:
        return None
    thin_at = {int(i): bool(abs(med[i] - lo_c) < abs(med[i] - hi_c)) for i in seen}
    foot, first, stems = None, None, 0
    for i in seen[::-1]:
        if thin_at[int(i)]:
            stems += 1
            if stems >= 3 and foot is not None:
                break
        else:
            stems, foot, first = 0, float(edges[i]) + _SLICE / 2, int(i)
    if foot is None or first is None:
        return None
    # the stem below the foot: most slices there are thin
    below = [thin_at[int(i)] for i in seen if i < first]
    above = [not thin_at[int(i)] for i in seen if i >= first]
    if len(below) < 2 or np.mean(below) < 0.6 or len(above) < 2 or np.mean(above) < 0.6:
        return None  # no clear stem under a clear tube: an axis a few mm off reads all thin
    return _foot_between(q[:, 2], r, float(edges[first]), foot, lo_c, hi_c)


def _foot_between(
    z: FloatArray, r: FloatArray, bottom: float, mid: float, lo_c: float, hi_c: float
) -> float:
    """The foot to the point, not the slice: in the lowest tube slice and the slice under it
    (``bottom`` is the tube slice's lower edge, ``mid`` its middle), the height splitting the
    points most cleanly into thin (``r`` nearer ``lo_c``) below and thick above; ``mid`` where
    too few points tell (the slice grid alone reads the foot up to a slice high: 4.5 cm on
    every foot of a level frame on flat ground)."""
    w = (z >= bottom - _SLICE) & (z < bottom + _SLICE)
    if w.sum() < _FOOT_SPLIT_POINTS:
        return mid
    order = np.argsort(z[w])
    zs = z[w][order]
    thick = (np.abs(r[w][order] - hi_c) < np.abs(r[w][order] - lo_c)).astype(np.int64)
    # misfits of a split before point k: thick points below it plus thin points from k on
    below_thick = np.r_[0, np.cumsum(thick)]
    from_thin = np.r_[np.cumsum((1 - thick)[::-1])[::-1], 0]
    cost = below_thick + from_thin
    k = int(np.argmin(cost[1:-1])) + 1  # a split with points on both sides
    if cost[k] > _FOOT_SPLIT_MISFIT * len(zs):
        return mid
    return float((zs[k - 1] + zs[k]) / 2)
