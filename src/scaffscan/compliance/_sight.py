"""Line of sight: what the scanners could see of a place, and what lies behind it.

Three questions about a designed component's place, none of which asks whether it holds
points: which side the building stands on (:func:`inward`), whether the scan holds points
behind the place, seen through it from outside (:func:`see_through`), and, with the scanner
stations known, which of its pieces a station's beam reached (:func:`in_sight`: the station's
angular grid re-cast on the design's mesh and checked against its points).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.spatial import cKDTree

from scaffscan.cloud import PointCloud
from scaffscan.compliance._params import EvidenceParams
from scaffscan.compliance._pieces import Pieces
from scaffscan.compliance._scan import Scan
from scaffscan.geometry import RayCaster
from scaffscan.model import ScaffoldModel, Tube, mesh_scaffold
from scaffscan.typing import BoolArray, FloatArray

__all__ = ["angular_step", "in_sight", "inward", "see_through"]


def inward(
    xyz: FloatArray, pts: FloatArray, along: FloatArray, across: FloatArray, p: EvidenceParams
) -> list[FloatArray]:
    """Plan direction(s) from the scaffold towards the building: the side with a wall of points
    beyond the scaffold's last line of pieces (both sides where neither stands out)."""
    s, t = pts[:, :2] @ along, pts[:, :2] @ across
    z0 = float(pts[:, 2].min()) + p.wall_above
    ps, pt = xyz[:, :2] @ along, xyz[:, :2] @ across
    body = (ps >= s.min()) & (ps <= s.max()) & (xyz[:, 2] > z0)
    n_lo = int(
        np.count_nonzero(body & (pt >= t.min() - p.wall_far) & (pt <= t.min() - p.wall_near))
    )
    n_hi = int(
        np.count_nonzero(body & (pt >= t.max() + p.wall_near) & (pt <= t.max() + p.wall_far))
    )
    if n_lo > p.wall_ratio * n_hi:
        return [-across]
    if n_hi > p.wall_ratio * n_lo:
        return [across]
    return [-across, across]


def see_through(
    scan: Scan, pts: FloatArray, inward: Sequence[FloatArray], p: EvidenceParams
) -> BoolArray:
    """For each place piece, whether the scan holds points behind it (seen from outside):
    within ``behind_radius`` of rays from the piece towards the building, level or rising
    (``behind_tilts_deg``: the scanners stand outside and below), from ``behind_start`` to
    ``behind`` away."""
    if not len(pts):
        return np.zeros(0, dtype=bool)
    dist = np.arange(p.behind_start, p.behind + 1e-9, p.piece)
    rays = []
    for w in inward:
        for tilt in np.radians(p.behind_tilts_deg):
            rays.append(np.array([w[0] * np.cos(tilt), w[1] * np.cos(tilt), np.sin(tilt)]))
    ray = np.array(rays)  # (r, 3)
    q = pts[:, None, None, :] + dist[None, None, :, None] * ray[None, :, None, :]
    hit = scan.near(q.reshape(-1, 3), p.behind_radius).reshape(len(pts), -1)
    return np.asarray(hit.any(axis=1))


def in_sight(
    expected: ScaffoldModel,
    ids: Sequence[str],
    pieces: Pieces,
    stations: FloatArray | None,
    cloud: PointCloud,
    p: EvidenceParams,
) -> BoolArray | None:
    """For each place piece (m,), whether a scanner station's beam reached it (computed for
    the pieces of the tubes among ``ids``; the others are ``True``); ``None`` without stations.
    Boards and stairs are judged as without stations: a deck seen from the ground at a grazing
    angle holds a point in 15 to 45 % of its cells (c-3x2-tls P2, removed: 117 and 79 rays of
    the two front stations would have hit its 418 pieces), and its rows and columns of cells
    carry that evidence already.

    Each station's scan is re-cast on the design as drawn: rays on its angular grid (the step
    measured from its points, :func:`angular_step`; at most ``sight_rays`` rays per
    component, a coarser grid weighted to match) over the component's angular box, against the
    design's mesh (:func:`scaffscan.model.mesh_scaffold`, the component included). A ray whose
    first hit is the component would have put a point on the piece it hits. It counts where
    the scan shows the beam got there: the station's point in that direction (within
    ``sight_match`` of a step) lies no nearer than ``sight_short`` short of the hit (the
    component itself, or what lies behind its empty place). A return well short of it is
    something in the way; none at all is a beam stopped inside the scanner's minimum range (a
    person beside it) or lost; either way that ray says nothing. A piece is in sight with at
    least ``sight_hits`` such rays from one station. With several stations and no ``station``
    field to tell their points apart, the rays are not checked against the scan.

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
    caster = RayCaster(mesh_scaffold(expected, tube_sections=p.sight_sections))
    tag = np.asarray(cloud["station"], dtype=np.int64) if "station" in cloud else None
    check = tag is not None or len(stations) == 1
    hits = np.zeros(len(pieces.pts))
    for i, head in enumerate(stations):
        own = cloud.xyz if tag is None else cloud.xyz[tag == i]
        counts = _station_counts(caster, head, own, keys, pieces, p, check=check)
        if counts is not None:
            hits = np.maximum(hits, counts)
    out[idx] = hits[idx] >= p.sight_hits
    return out


def _station_counts(
    caster: RayCaster,
    head: FloatArray,
    xyz: FloatArray,
    keys: Sequence[int],
    pieces: Pieces,
    p: EvidenceParams,
    *,
    check: bool,
) -> FloatArray | None:
    """The rays of the station at ``head`` (3,) that reached each place piece (m,), weighted,
    for the components ``keys``; ``xyz`` (n, 3) its points (all the scan's where they cannot be
    told apart); ``check``: whether the rays are checked against them. ``None`` for a station
    whose points are checked and that has (almost) none: its beams reached nothing."""
    rel = xyz - head
    ranges = np.linalg.norm(rel, axis=1)
    keep = ranges > 1e-6
    dirs, ranges = rel[keep] / ranges[keep, None], ranges[keep]
    if check and len(dirs) < p.sight_min_points:
        return None
    if len(dirs) >= p.sight_min_points:
        step = angular_step(dirs, p)
    else:
        step = float(np.radians(p.sight_step_deg))
    tree = cKDTree(dirs) if check else None
    counts = np.zeros(len(pieces.pts))
    for k in keys:
        mine = np.flatnonzero(pieces.who == k)
        if not len(mine):
            continue
        radius = float(pieces.radius[mine].max())
        at, weight = _reached(caster, head, k, pieces.pts[mine], radius, step, tree, ranges, p)
        if not len(at):
            continue
        gap, which = cKDTree(pieces.pts[mine]).query(at, k=1)
        near = gap <= pieces.radius[mine][which] + p.piece
        np.add.at(counts, mine[which[near]], weight)
    return counts


def _reached(
    caster: RayCaster,
    head: FloatArray,
    k: int,
    pts: FloatArray,
    radius: float,
    step: float,
    tree: cKDTree | None,
    ranges: FloatArray,
    p: EvidenceParams,
) -> tuple[FloatArray, float]:
    """Where the station's rays over component ``k``'s pieces ``pts`` (n, 3) first hit it,
    among those the scan shows reached it (``tree`` of its ray directions and their
    ``ranges``; every hit without a tree), (h, 3); and the weight of one ray."""
    d, weight = _ray_grid(pts, head, step, radius, p)
    far = float(np.linalg.norm(pts - head, axis=1).max()) + radius + p.sight_reach
    t, face = caster.cast(head, d, max_range=far)
    ok = (face >= 0) & (caster.face_component[np.maximum(face, 0)] == k)
    if not ok.any():
        return np.zeros((0, 3)), weight
    t_ok = t[ok].astype(np.float64)
    at = head + d[ok] * t_ok[:, None]
    if tree is not None:
        got, j = tree.query(d[ok], k=1, distance_upper_bound=p.sight_match * step)
        found = np.isfinite(got)
        reach = np.zeros(len(at), dtype=bool)
        reach[found] = ranges[j[found]] >= t_ok[found] - p.sight_short
        at = at[reach]
    return np.asarray(at), weight


def angular_step(dirs: FloatArray, p: EvidenceParams) -> float:
    """A terrestrial scan's angular step, radians: the median angle between a sample of its
    unit ray directions (n, 3) (at most ``step_sample``) and their nearest neighbours
    (neighbours on the grid are a step apart, whatever the distances of the surfaces they
    hit); at least ``min_step_deg``."""
    gen = np.random.default_rng(0)
    sample = dirs[gen.choice(len(dirs), size=min(len(dirs), p.step_sample), replace=False)]
    dist, _ = cKDTree(dirs).query(sample, k=2)
    return float(max(np.median(dist[:, 1]), np.radians(p.min_step_deg)))


def _ray_grid(
    pts: FloatArray, head: FloatArray, step: float, radius: float, p: EvidenceParams
) -> tuple[FloatArray, float]:
    """Unit ray directions (n, 3) from ``head`` over the angular box of the points ``pts``
    (grown by ``radius``), on a grid of ``step`` radians or coarser (at most about
    ``sight_rays`` rays), and the weight of one ray (the rays of the ``step`` grid it stands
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
    coarse = step * max(1.0, float(np.sqrt(n / p.sight_rays)))
    a = np.arange(lo_a, hi_a + coarse / 2, coarse) + az0
    e = np.arange(lo_e, hi_e + coarse / 2, coarse)
    grid_a, grid_e = np.meshgrid(a, e)
    d = np.stack(
        [np.cos(grid_e) * np.cos(grid_a), np.cos(grid_e) * np.sin(grid_a), np.sin(grid_e)],
        axis=-1,
    )
    return d.reshape(-1, 3), (coarse / step) ** 2
