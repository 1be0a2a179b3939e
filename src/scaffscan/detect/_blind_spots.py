"""Station blind spots: the round patch of a deck that a scanner standing on it cannot see.

A terrestrial scanner sees nothing in a cone below its head (about 30° half-angle: a 300°
vertical field of view, as the FARO Focus and the Leica RTC360 have), so a station whose head
stands ``h`` above a deck leaves a disc of radius ``h * tan(30°)`` (0.87 m at 1.5 m) on the deck,
and on the toe-board beside it, without a point from that station. Where no other station sees
the disc, the deck and the toe-board have a round hole that is no gap: what lies there is not
observed, and the scanner standing there is itself evidence of a deck.

The stations come from ``--stations``, in the detectors' levelled frame, or, where a cloud
says which station saw each point (a ``station`` field) but not where it stood, are inferred
from the station's own points (:func:`infer_stations`: a round void in a deck under a dense,
range-graded ring, nothing in the cone below). A station stands on a lift where its head lies
``head_range`` above the lift's level.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from scaffscan._validate import as_points
from scaffscan.cloud import PointCloud
from scaffscan.detect._platform_params import PlatformParams
from scaffscan.model import Bay
from scaffscan.typing import ArrayLike, BoolArray, FloatArray

__all__ = ["blind_discs", "check_stations", "in_blind", "infer_stations"]


def check_stations(stations: ArrayLike | None) -> FloatArray | None:
    """The station heads (k, 3) in metres, or ``None``; anything else raises."""
    if stations is None:
        return None
    return as_points(stations, min_count=1, name="stations")


def blind_discs(
    stations: FloatArray | None,
    level: float,
    *,
    half_angle_deg: float,
    margin: float,
    head_range: tuple[float, float],
) -> FloatArray:
    """The blind discs ``(x, y, r)`` (k, 3) at height ``level`` of the stations standing there.

    A station stands on the level where its head lies between ``head_range[0]`` and
    ``head_range[1]`` metres above it; its disc has radius ``(head - level) * tan(half_angle)``
    plus ``margin`` (the tripod's legs, the beam's width, the sample spacing at the rim).

    Examples
    --------
    >>> d = blind_discs(np.array([[1.0, 0.6, 3.5]]), 2.0, half_angle_deg=30.0, margin=0.0,
    ...                 head_range=(0.8, 2.5))
    >>> np.round(d, 3).tolist()
    [[1.0, 0.6, 0.866]]
    """
    if stations is None or len(stations) == 0:
        return np.zeros((0, 3))
    h = stations[:, 2] - float(level)
    on = (h >= head_range[0]) & (h <= head_range[1])
    r = h[on] * np.tan(np.radians(half_angle_deg)) + margin
    return np.column_stack([stations[on, :2], r])


def in_blind(xy: FloatArray, discs: FloatArray) -> BoolArray:
    """Whether each plan point (n, 2) lies in one of the discs ``(x, y, r)`` (k, 3)."""
    out = np.zeros(len(xy), dtype=bool)
    for x, y, r in discs:
        out |= (xy[:, 0] - x) ** 2 + (xy[:, 1] - y) ** 2 <= r * r
    return out


def infer_stations(
    cloud: PointCloud, bays: Sequence[Bay], *, params: PlatformParams | None = None
) -> FloatArray:
    """Where the stations that stood on a lift were, inferred from their own points (k, 3).

    For the clouds that say which station saw each point (a ``station`` field: E57 scans,
    scaffscan's LAS/LAZ) but not where it stood. ``cloud`` in the levelled frame (the façade
    along x), ``bays`` with their lifts; the cone's half-angle and the heights a head may stand
    above a deck are ``params.blind_half_angle_deg`` and ``params.station_head``
    (:class:`PlatformParams`). See :func:`_infer_heads` for the test; none without a
    ``station`` field.
    """
    prm = params if params is not None else PlatformParams()
    if "station" not in cloud or not len(cloud):
        return np.zeros((0, 3))
    levels = [lf.z for b in bays for lf in b.lifts]
    return _infer_heads(
        cloud.xyz,
        cloud["station"],
        levels,
        half_angle_deg=prm.blind_half_angle_deg,
        head_range=prm.station_head,
    )


def _infer_heads(
    xyz: FloatArray,
    station: ArrayLike,
    levels: ArrayLike,
    *,
    half_angle_deg: float,
    head_range: tuple[float, float],
    band: float = 0.03,
    min_points: int = 200,
) -> FloatArray:
    """The heads (k, 3) of the stations that stood on a level, inferred from their own points.

    For each station (``station``: one id per point of ``xyz`` (n, 3), levelled frame, the
    façade along x) and each level (metres), the station's points within ``band`` of the level
    are deck tops. A station standing on the deck left a round void in them: the circle
    through its rim (the points nearest the void, beside the densest 10 cm column along the
    deck, and on the far side where seen) has a radius ``r = h * tan(half_angle)`` for a head
    ``h`` in ``head_range`` above the level, no point lies well inside it, the ring round it is
    denser than the points a metre farther out (range-graded), and no point of that station
    lies anywhere in the cone below the head (all the way down: a hole seen through shows what
    is below). The circle's centre is the head's plan position, ``level + r / tan(half_angle)``
    its height. A station with fewer than ``min_points`` deck-top points at a level is not
    looked at there.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> p = np.column_stack([rng.uniform(-3, 3, 40000), rng.uniform(0.25, 0.95, 40000)])
    >>> d = np.hypot(p[:, 0], p[:, 1] - 0.6)
    >>> p = p[(d > 0.866) & (rng.random(40000) < (0.866 / d) ** 3)]
    >>> xyz = np.column_stack([p, np.full(len(p), 2.0)])
    >>> h = _infer_heads(xyz, np.zeros(len(p)), [2.0], half_angle_deg=30.0, head_range=(0.8, 2.5))
    >>> (np.round(h, 1) + 0.0).tolist()
    [[0.0, 0.6, 3.5]]
    """
    ids = np.asarray(station)
    tan = float(np.tan(np.radians(half_angle_deg)))
    r_lo, r_hi = head_range[0] * tan, head_range[1] * tan
    heads: list[list[float]] = []
    for s in np.unique(ids):
        p = xyz[ids == s]
        for level in np.unique(np.round(np.asarray(levels, dtype=np.float64), 2)):
            q = p[np.abs(p[:, 2] - level) < band]
            if len(q) < min_points:
                continue
            void = _void_in(q, r_lo, r_hi)
            if void is None:
                continue
            cx, cy, r = void
            head = np.array([cx, cy, float(level) + r / tan])
            below = p[p[:, 2] < head[2]]
            reach = 0.9 * (head[2] - below[:, 2]) * tan
            inside = np.hypot(below[:, 0] - cx, below[:, 1] - cy) < reach
            if np.count_nonzero(inside) <= 0.001 * len(p):
                heads.append(head.tolist())
    return np.array(heads, dtype=np.float64).reshape(-1, 3)


def _void_in(q: FloatArray, r_lo: float, r_hi: float) -> tuple[float, float, float] | None:
    """The void ``(x, y, radius)`` beside the densest column of deck points ``q`` (m, 3): the
    circle through its rim (the points nearest the void in 2 cm slices across the deck, on the
    near side and, where seen, the far one), flanked by a ring denser than the points a metre
    beyond it."""
    col = np.floor(q[:, 0] / 0.1).astype(np.int64)
    ks, counts = np.unique(col, return_counts=True)
    peak = (ks[int(np.argmax(counts))] + 0.5) * 0.1
    ahead = np.count_nonzero((q[:, 0] > peak + 0.15) & (q[:, 0] < peak + 0.6))
    behind = np.count_nonzero((q[:, 0] < peak - 0.15) & (q[:, 0] > peak - 0.6))
    sign = 1.0 if ahead < behind else -1.0  # the void lies on the emptier side
    d = sign * (q[:, 0] - peak)  # distance from the peak towards the void
    mid = float(np.median(q[np.abs(d) < 0.1, 1]))  # across the deck: its middle, clear of
    across = np.abs(q[:, 1] - mid) < 0.3  # the ledgers and uprights along its edges
    near = q[(np.abs(d) < 0.3) & across]
    rim = _rim(near, toward=sign)
    if rim is None:
        return None
    fit = _circle(rim)
    if fit is None:
        return None
    cx, cy, r = fit
    far = q[(d > 0.3) & across]  # beyond the void: its far rim, where that deck is seen
    far_rim = _rim(far, toward=-sign) if len(far) else None
    if far_rim is not None:
        both = _circle(np.vstack([rim, far_rim]))
        if both is not None:
            cx, cy, r = both
    if not r_lo <= r <= r_hi:
        return None
    dist = np.hypot(q[:, 0] - cx, q[:, 1] - cy)
    if np.count_nonzero(dist < 0.9 * r) > max(5, 0.01 * len(q)):
        return None
    ring = np.count_nonzero(dist < r + 0.3)
    beyond = np.count_nonzero((dist >= r + 1.0) & (dist < r + 1.3))
    if ring < 20 or ring <= 1.15 * beyond:  # no range-graded ring round it
        return None
    return cx, cy, r


def _rim(p: FloatArray, *, toward: float) -> FloatArray | None:
    """The rim (k, 2): in each 2 cm slice across x, the point farthest ``toward`` (+1: +x)."""
    if len(p) < 10:
        return None
    sl = np.floor(p[:, 1] / 0.02).astype(np.int64)
    out = []
    for k in np.unique(sl):
        m = sl == k
        xs = p[m, 0]
        out.append([float(xs.max() if toward > 0 else xs.min()), float(np.median(p[m, 1]))])
    return np.array(out) if len(out) >= 8 else None


def _circle(xy: FloatArray) -> tuple[float, float, float] | None:
    """The circle ``(x, y, r)`` through plan points (k, 2): Kasa's least-squares fit, refitted
    three times on the points within 2.5 robust sigmas (at least 5 mm) of it (a transom's edge
    or an upright beside the rim is no rim); ``None`` where fewer than 8 points are left or
    they miss it by more than 1 cm (rms)."""
    keep = np.ones(len(xy), dtype=bool)
    fit = None
    for _ in range(4):
        p = xy[keep]
        if len(p) < 8:
            return None
        a = np.column_stack([2 * p[:, 0], 2 * p[:, 1], np.ones(len(p))])
        sol, *_ = np.linalg.lstsq(a, (p**2).sum(axis=1), rcond=None)
        cx, cy, c = (float(v) for v in sol)
        r2 = c + cx * cx + cy * cy
        if r2 <= 0:
            return None
        fit = (cx, cy, float(np.sqrt(r2)))
        res = np.hypot(xy[:, 0] - cx, xy[:, 1] - cy) - fit[2]
        sigma = 1.4826 * float(np.median(np.abs(res[keep])))
        keep = np.abs(res) < max(0.005, 2.5 * sigma)
    assert fit is not None
    res = np.hypot(xy[keep, 0] - fit[0], xy[keep, 1] - fit[1]) - fit[2]
    return fit if keep.sum() >= 8 and float(np.sqrt(np.mean(res**2))) < 0.01 else None
