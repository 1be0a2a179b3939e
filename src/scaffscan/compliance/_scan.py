"""The scan near the design in one kd-tree, for batched "is a point near" queries, and its noise.

On a noisy scan (a SLAM map) a point must be nearer a tube than a board by a margin that
follows the noise, measured here on the as-built uprights (see :func:`scan_noise`).
"""

from __future__ import annotations

import numpy as np
from pykdtree.kdtree import KDTree

from scaffscan.compliance._params import EvidenceParams
from scaffscan.compliance._pieces import Pieces
from scaffscan.geometry import segment_distance
from scaffscan.model import ComponentKind, ScaffoldModel, Tube
from scaffscan.typing import BoolArray, FloatArray

__all__ = ["Scan", "scan_near", "scan_noise"]

_SORT_CELL = 0.5
"""Cell of the spatial sort of the points before the tree is built, metres: it makes the
tree's build and queries cache-friendly (a speed setting, not a threshold)."""
_MAD_TO_SIGMA = 1.4826
"""The median absolute deviation of normal noise times this is its standard deviation."""


class Scan:
    """The scan points near the design, in one kd-tree, for batched "is a point near" queries.

    Parameters
    ----------
    xyz : ndarray of shape (n, 3)
        The scan, metres.
    lo, hi : ndarray of shape (3,)
        The box of the points kept.
    """

    def __init__(self, xyz: FloatArray, lo: FloatArray, hi: FloatArray) -> None:
        near = xyz[((xyz >= lo) & (xyz <= hi)).all(axis=1)]
        self.empty = not len(near)
        self.centre = near.mean(axis=0) if len(near) else np.zeros(3)
        q = near - self.centre
        if not self.empty:
            # a spatial sort makes the tree's build and queries cache-friendly
            key = np.floor((q - q.min(axis=0)) / _SORT_CELL).astype(np.int64)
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


def scan_near(pieces: Pieces, xyz: FloatArray, p: EvidenceParams) -> Scan:
    """The scan points within reach of the (anchored) design's pieces, in one kd-tree: within
    the reach of the rays behind a place (``behind`` plus ``behind_radius``) and
    ``scan_margin``."""
    if not len(pieces.pts):
        return Scan(xyz, np.zeros(3), -np.ones(3))
    reach = p.behind + p.behind_radius + p.scan_margin
    return Scan(xyz, pieces.pts.min(axis=0) - reach, pieces.pts.max(axis=0) + reach)


def scan_noise(as_built: ScaffoldModel, scan: Scan, p: EvidenceParams) -> float:
    """Radial noise of the scan on the as-built uprights, metres: 1.4826 x the median distance
    from an upright's surface of the scan points within ``noise_window`` of it (uprights over
    ``noise_min_length`` long, ``noise_end_clear`` clear of their ends; about
    ``noise_sample`` scan points looked at at most), 0 with under ``noise_min_points`` points.
    A SLAM map (range noise, passes a centimetre apart) spreads a surface over centimetres, a
    terrestrial scan over millimetres: the margin by which a point must be nearer a tube than a
    board to be the tube's follows it (see :func:`scaffscan.compliance._own.own_points`).
    """
    q = scan.q[:: max(1, len(scan.q) // p.noise_sample)] + scan.centre
    window = p.noise_window
    res = [np.zeros(0)]
    for c in as_built:
        t = c.shape
        if (
            c.kind is not ComponentKind.UPRIGHT
            or not isinstance(t, Tube)
            or t.length < p.noise_min_length
        ):
            continue
        r = t.diameter / 2
        a, b = t.start + p.noise_end_clear * t.direction, t.end - p.noise_end_clear * t.direction
        box = ((q >= np.minimum(a, b) - r - window) & (q <= np.maximum(a, b) + r + window)).all(
            axis=1
        )
        d = np.abs(segment_distance(q[box], a, b) - r)
        res.append(d[d <= window])
    d = np.concatenate(res)
    return float(_MAD_TO_SIGMA * np.median(d)) if len(d) >= p.noise_min_points else 0.0
