"""Upright positions from horizontal slices of a levelled scan (circle fits, then a vote)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from dbscan import DBSCAN

from scaffscan._validate import check_positive
from scaffscan.cloud import PointCloud
from scaffscan.errors import InvalidInputError
from scaffscan.geometry import Circle2D, fit_circle
from scaffscan.model import TUBE_DIAMETER
from scaffscan.register._params import UprightParams
from scaffscan.typing import FloatArray, IntArray

__all__ = ["upright_positions"]


def upright_positions(
    cloud: PointCloud,
    *,
    ground_z: float = 0.0,
    start_height: float = 0.3,
    slice_step: float = 0.4,
    slice_thickness: float = 0.05,
    radius_range: tuple[float, float] = (0.015, 0.040),
    max_rms: float = 0.012,
    cluster_eps: float = 0.03,
    merge_eps: float = 0.05,
    min_slices: int = 3,
    min_points: int = 4,
    params: UprightParams | None = None,
) -> FloatArray:
    """Plan centres of the uprights standing in a levelled scan.

    The design-compliance study's upright detection: thin horizontal slices at several heights
    above the ground; in each slice the points are clustered in plan and a circle is fitted to
    every compact cluster (a partial arc seen from one side is enough), kept where its radius and
    RMS residual are those of a scaffold tube. Clusters elongated like a horizontal tube cut
    lengthwise, boards and the wall are too large to pass. The accepted centres of all slices are
    then clustered in plan; a cluster seen in at least ``min_slices`` slices is an upright, at the
    robust mean of its centres.

    Parameters
    ----------
    cloud : PointCloud
        A levelled scan (+z up), e.g. ``level_cloud(...).cloud``, metres; a cloud thinned to
        about 1 cm is as good and faster (its time is part of benchmarks/bench_compliance.py).
    ground_z : float
        Ground level in the cloud's frame, metres.
    start_height : float
        Height of the lowest slice above the ground (above base plates and jacks), metres.
    slice_step, slice_thickness : float
        Spacing and thickness of the slices, metres; slices run up to the top of the cloud.
    radius_range : (float, float)
        Accepted circle radii, metres (a scaffold tube is 24 mm).
    max_rms : float
        Largest RMS radial residual of an accepted circle, metres. Where a free fit misses the
        radius range (noisy SLAM arcs), a fit with the radius fixed at the tube's is tried.
    cluster_eps : float
        DBSCAN radius of the in-slice clustering, metres.
    merge_eps : float
        DBSCAN radius of the clustering of centres over all slices, metres.
    min_slices : int
        Slices an upright must be seen in.
    min_points : int
        Points a cross-section needs for a circle fit (>= 3).
    params : UprightParams, optional
        The tube tests' other thresholds; default ``UprightParams()``.

    Returns
    -------
    ndarray of shape (k, 2)
        Plan positions (x, y) of the uprights in the cloud's frame, metres, sorted by x then y.

    Examples
    --------
    >>> t = np.linspace(0, np.pi, 30)
    >>> ring = np.c_[0.024 * np.cos(t), 0.024 * np.sin(t)]
    >>> zs = np.arange(0.3, 3.0, 0.01)
    >>> xyz = np.concatenate([np.c_[ring + [1.0, 2.0], np.full(30, z)] for z in zs])
    >>> upright_positions(PointCloud(xyz)).round(3).tolist()
    [[1.0, 2.0]]
    """
    p = _check_params(params)
    step = check_positive(slice_step, name="slice_step")
    thick = check_positive(slice_thickness, name="slice_thickness")
    eps = check_positive(cluster_eps, name="cluster_eps")
    meps = check_positive(merge_eps, name="merge_eps")
    rmax_rms = check_positive(max_rms, name="max_rms")
    rlo, rhi = (float(v) for v in radius_range)
    if not 0 < rlo < rhi:
        raise InvalidInputError(
            f"radius_range must be (low, high) with 0 < low < high; got {radius_range}"
        )
    if thick >= step:
        raise InvalidInputError(
            f"slice_thickness ({thick}) must be smaller than slice_step ({step})"
        )
    if int(min_points) < 3:
        raise InvalidInputError(f"min_points must be >= 3; got {min_points}")
    if int(min_slices) < 1:
        raise InvalidInputError(f"min_slices must be >= 1; got {min_slices}")
    empty = np.zeros((0, 2))
    xyz = cloud.xyz
    if len(xyz) == 0:
        return empty
    sliced = _slices(xyz, float(ground_z) + float(start_height), step, thick)
    if sliced is None:
        return empty
    origin, plan, slc = sliced
    test = _TubeTest(rlo, rhi, rmax_rms, int(min_points), p)
    centres, cslice = _slice_centres(plan, slc, eps, test)
    if not centres:
        return empty
    out = _vote(np.asarray(centres), np.asarray(cslice), meps, int(min_slices), test)
    if not out:
        return empty
    res = np.asarray(out) + origin
    return np.asarray(res[np.lexsort((res[:, 1], res[:, 0]))])


def _check_params(params: object) -> UprightParams:
    if params is None:
        return UprightParams()
    if not isinstance(params, UprightParams):
        raise InvalidInputError(f"params must be an UprightParams; got {type(params).__name__}")
    return params


@dataclass(frozen=True)
class _TubeTest:
    """What a slice's cluster must show to be a tube's cross-section."""

    rlo: float
    """Smallest radius, metres."""
    rhi: float
    """Largest radius, metres."""
    max_rms: float
    """Largest RMS radial residual, metres."""
    min_points: int
    """Fewest points."""
    params: UprightParams


def _slices(
    xyz: FloatArray, base: float, step: float, thick: float
) -> tuple[FloatArray, FloatArray, IntArray] | None:
    """The points of the slices ``thick`` metres thick, every ``step`` from height ``base``:
    the plan origin (2,), their plan positions from it (n, 2) and slice numbers (n,); ``None``
    where fewer than 3 points lie in slices."""
    rel = xyz[:, 2] - base
    idx = np.floor(rel / step)
    keep = (rel >= 0) & (rel - idx * step < thick)
    if np.count_nonzero(keep) < 3:
        return None
    origin = xyz[keep, :2].min(axis=0)
    plan = xyz[keep, :2] - origin
    return origin, plan, idx[keep].astype(np.int64)


def _slice_centres(
    plan: FloatArray, slc: IntArray, eps: float, test: _TubeTest
) -> tuple[list[FloatArray], list[int]]:
    """The centres (2,) of the tube cross-sections found in the slices, and their slices."""
    # one clustering for all slices: slices sit 1 m apart along a third axis
    pts = np.ascontiguousarray(np.c_[plan, slc * (10.0 * eps + 1.0)])
    labels, _ = DBSCAN(pts, eps=eps, min_samples=test.params.min_cluster_points)
    ok = labels >= 0
    if not ok.any():
        return [], []
    lab = labels[ok]
    order = np.argsort(lab, kind="stable")
    lab = lab[order]
    p2 = plan[ok][order]
    s2 = slc[ok][order]
    starts = np.flatnonzero(np.r_[True, lab[1:] != lab[:-1]])
    counts = np.diff(np.r_[starts, len(lab)])
    lo = np.minimum.reduceat(p2, starts, axis=0)
    hi = np.maximum.reduceat(p2, starts, axis=0)
    extent = (hi - lo).max(axis=1)
    # a tube cross-section with noise: at most a diameter and a few noise widths across
    wide = 2.0 * test.rhi + test.params.noise_widths * test.max_rms
    small = (counts >= test.min_points) & (extent <= wide)
    centres: list[FloatArray] = []
    cslice: list[int] = []
    r_tube = TUBE_DIAMETER / 2.0
    for k in np.flatnonzero(small):
        q = p2[starts[k] : starts[k] + counts[k]]
        centre = _tube_centre(q, test, r_tube)
        if centre is not None:
            centres.append(centre)
            cslice.append(int(s2[starts[k]]))
    return centres, cslice


def _vote(
    c: FloatArray, cs: IntArray, meps: float, min_slices: int, test: _TubeTest
) -> list[FloatArray]:
    """The uprights: the centres ``c`` (m, 2) clustered in plan, each cluster seen in at least
    ``min_slices`` of the slices ``cs`` (m,) at the robust mean of its centres."""
    glab, _ = DBSCAN(np.ascontiguousarray(c), eps=meps, min_samples=1)
    out: list[FloatArray] = []
    near_radius = max(test.params.vote_radius, test.params.vote_rms_factor * test.max_rms)
    for g in np.unique(glab[glab >= 0]):
        members = glab == g
        if len(np.unique(cs[members])) < min_slices:
            continue
        pts_g = c[members]
        med = np.median(pts_g, axis=0)
        near = np.linalg.norm(pts_g - med, axis=1) <= near_radius
        out.append(pts_g[near].mean(axis=0) if near.any() else med)
    return out


def _tube_centre(q: FloatArray, test: _TubeTest, r_tube: float) -> FloatArray | None:
    """Centre (2,) of a tube cross-section, or ``None`` where the points are no tube's."""
    rlo, rhi, max_rms = test.rlo, test.rhi, test.max_rms
    mu = q.mean(axis=0)
    # a straight run of points (a wall or board face between shadows) is no tube
    ev = np.linalg.eigvalsh(np.cov((q - mu).T))
    if ev[0] < (test.params.min_roundness**2) * ev[1]:
        return None
    fit = fit_circle(q)
    cen = mu
    if isinstance(fit, Circle2D):
        near = float(np.linalg.norm(fit.centre - mu)) <= rhi
        if near and rlo <= fit.radius <= rhi and fit.rms <= max_rms:
            return np.asarray(fit.centre)
        if near:
            cen = np.asarray(fit.centre)
    # noisy arc: fit the centre with the radius fixed at the tube's (Gauss-Newton)
    for _ in range(test.params.fixed_radius_iterations):
        d = q - cen
        dist = np.linalg.norm(d, axis=1)
        if (dist < 1e-9).any():
            return None
        j = -d / dist[:, None]
        res = dist - r_tube
        step, *_ = np.linalg.lstsq(j, -res, rcond=None)
        cen = cen + step
        if float(np.abs(step).max()) < test.params.fixed_radius_converged:
            break
    res = np.linalg.norm(q - cen, axis=1) - r_tube
    rms = float(np.sqrt(np.mean(res**2)))
    if rms > max_rms or float(np.linalg.norm(cen - mu)) > rhi:
        return None
    return np.asarray(cen)
