"""Array operations on clouds that every stage needs."""

from __future__ import annotations

import numpy as np

from scaffscan._validate import check_positive
from scaffscan.cloud._pointcloud import PointCloud
from scaffscan.typing import RngLike

__all__ = ["nearest_spacing", "voxel_downsample"]


def voxel_downsample(cloud: PointCloud, *, voxel: float) -> PointCloud:
    """Keep the first point of every occupied voxel of edge ``voxel`` metres.

    Voxel keys are computed relative to the cloud's minimum corner, so site-grid coordinates are
    binned exactly.

    Examples
    --------
    >>> c = PointCloud([[0, 0, 0], [0.001, 0, 0], [1, 0, 0]])
    >>> len(voxel_downsample(c, voxel=0.01))
    2
    """
    v = check_positive(voxel, name="voxel")
    if len(cloud) == 0:
        return cloud
    keys = np.floor((cloud.xyz - cloud.xyz.min(axis=0)) / v).astype(np.int64)
    _, first = np.unique(keys, axis=0, return_index=True)
    return cloud.select(np.sort(first))


def nearest_spacing(cloud: PointCloud, *, sample: int = 20000, rng: RngLike = 0) -> float:
    """Median distance from a point to its nearest neighbour, metres (NaN below 2 points).

    Computed on a random sample of at most ``sample`` query points against the whole cloud.
    """
    from scipy.spatial import cKDTree

    n = len(cloud)
    if n < 2:
        return float("nan")
    gen = np.random.default_rng(rng)
    q = cloud.xyz if n <= sample else cloud.xyz[gen.choice(n, sample, replace=False)]
    origin = cloud.xyz.min(axis=0)
    tree = cKDTree(cloud.xyz - origin)
    d, _ = tree.query(q - origin, k=2, workers=-1)
    return float(np.median(d[:, 1]))
