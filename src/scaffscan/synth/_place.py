"""Put a simulated scan where real ones arrive: any yaw, a small tilt, site-grid coordinates."""

from __future__ import annotations

import numpy as np

from scaffscan._validate import as_vector, check_range
from scaffscan.cloud import PointCloud
from scaffscan.geometry import RigidTransform
from scaffscan.model import ScaffoldModel
from scaffscan.typing import ArrayLike

__all__ = ["place", "placement"]


def placement(
    *,
    yaw_deg: float = 0.0,
    tilt_deg: float = 0.0,
    tilt_azimuth_deg: float = 0.0,
    offset: ArrayLike = (0.0, 0.0, 0.0),
) -> RigidTransform:
    """The transform from the local site frame to the frame the cloud is delivered in.

    A tilt of ``tilt_deg`` about the horizontal axis at ``tilt_azimuth_deg`` (an unlevelled
    scanner), then a yaw about +z, then the ``offset`` (e.g. site-grid ``(835000, 817000, 0)``).

    Examples
    --------
    >>> T = placement(yaw_deg=90, offset=(835000.0, 817000.0, 0.0))
    >>> T.apply([[1.0, 0.0, 0.0]]).round(6).tolist()
    [[835000.0, 817001.0, 0.0]]
    """
    check_range(tilt_deg, name="tilt_deg", low=-45.0, high=45.0)
    a = np.deg2rad(float(tilt_azimuth_deg))
    tilt = RigidTransform.from_axis_angle_deg([np.cos(a), np.sin(a), 0.0], tilt_deg)
    yaw = RigidTransform.from_yaw_deg(yaw_deg)
    shift = RigidTransform(translation=as_vector(offset, name="offset"))
    return shift @ yaw @ tilt


def place(
    cloud: PointCloud, model: ScaffoldModel, transform: RigidTransform
) -> tuple[PointCloud, ScaffoldModel]:
    """Move a local-frame scan and its truth model together by ``transform``."""
    return cloud.transformed(transform), model.transformed(transform)
