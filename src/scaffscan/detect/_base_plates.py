"""Base plates under the uprights, from the points of the plate and its jack stem."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from scaffscan.cloud import PointCloud
from scaffscan.detect._base_plate_params import BasePlateParams
from scaffscan.detect._param_check import check_params_type
from scaffscan.geometry import near_plan_boxes
from scaffscan.model import Board, Component, ComponentKind, Tube
from scaffscan.typing import FloatArray

__all__ = ["detect_base_plates"]

PLATE_SIZE = 0.15
"""Side of a standard base plate, metres (EN 12811: at least 150 × 150 mm)."""
PLATE_THICKNESS = 0.006
"""Thickness of a standard base plate, metres: its top face stands this far over the ground."""


def detect_base_plates(
    cloud: PointCloud,
    uprights: Sequence[Component],
    *,
    ground_z: float = 0.0,
    ground_at: Callable[[FloatArray], FloatArray] | None = None,
    max_foot_height: float = 0.5,
    min_points: int = 8,
    params: BasePlateParams | None = None,
) -> list[Component]:
    """One base plate under each upright whose foot shows a plate or a jack stem.

    Parameters
    ----------
    cloud : PointCloud
        The levelled cloud *with* its ground points (plates lie on the ground), metres.
    uprights : sequence of Component
        Uprights; those whose lower end is more than ``max_foot_height`` above the ground stand
        on something else and are skipped.
    ground_z : float
        Ground level, metres (where ``ground_at`` is not given).
    ground_at : callable, optional
        The ground's height (n,) under plan points (n, 2), metres: on sloped or stepped ground
        each upright's plate is looked for, and its foot's height measured, on the ground under
        it (see :func:`scaffscan.detect.ground_under`); ``ground_z`` everywhere where ``None``.
    min_points : int
        Points needed above the local ground within the plate's footprint: the stem between the
        plate and the upright's foot, or the plate's top face standing out of the ground.
    params : BasePlateParams, optional
        The search band and annulus, the noise rule and confidence; ``BasePlateParams()``
        where ``None``.

    Returns
    -------
    list of Component
        Base plates ``"BP1"``…, a 150 mm square Board centred under the upright, on the local
        ground, with ``attrs["upright"]`` and ``n_points`` the points that show it.
    """
    prm = check_params_type(params, BasePlateParams)
    r_in, r_out = prm.ring
    xyz = cloud.xyz
    out: list[Component] = []
    if len(xyz) == 0:
        return out
    ups = [u for u in uprights if u.kind is ComponentKind.UPRIGHT and isinstance(u.shape, Tube)]
    feet = np.array([_low_end(u) for u in ups]).reshape(-1, 3)
    gs = np.full(len(feet), float(ground_z)) if ground_at is None else ground_at(feet[:, :2])
    xyz = xyz[near_plan_boxes(xyz[:, :2], feet[:, :2], r_out)]  # one pass, not one per upright
    for up, foot, g_i in zip(ups, feet, gs, strict=True):
        g = float(g_i)
        if foot[2] - g > max_foot_height:
            continue
        d = np.abs(xyz[:, :2] - foot[:2])
        near = (d <= r_out).all(axis=1) & (np.abs(xyz[:, 2] - g) < prm.ground_band)
        pts = xyz[near]
        r = np.linalg.norm(pts[:, :2] - foot[:2], axis=1)
        ring = pts[(r > r_in) & (r <= r_out)]
        if len(ring) < prm.min_ring_points:
            continue  # the ground around the foot was not seen: no evidence either way
        local_ground = float(np.median(ring[:, 2]))
        noise = float(np.median(np.abs(ring[:, 2] - local_ground))) * 1.4826
        inside = pts[(np.abs(pts[:, :2] - foot[:2]) <= PLATE_SIZE / 2).all(axis=1)]
        lift = inside[:, 2] - local_ground
        stands = max(PLATE_THICKNESS / 2, prm.noise_sigmas * noise)
        above = (lift > stands) & (lift < foot[2] - local_ground)
        n = int(np.count_nonzero(above))
        if n < min_points:
            continue
        z = local_ground + PLATE_THICKNESS
        h = PLATE_SIZE / 2
        x, y = foot[0], foot[1]
        corners = np.array(
            [[x - h, y - h, z], [x + h, y - h, z], [x + h, y + h, z], [x - h, y + h, z]]
        )
        out.append(
            Component(
                id=f"BP{len(out) + 1}",
                kind=ComponentKind.BASE_PLATE,
                shape=Board(corners=corners, thickness=PLATE_THICKNESS),
                n_points=n,
                confidence=float(min(1.0, n / (prm.full_points_factor * min_points))),
                attrs={"upright": up.id, "size_assumed": True},
            )
        )
    return out


def _low_end(upright: Component) -> FloatArray:
    """The lower end (3,) of an upright's tube, metres."""
    tube = upright.shape
    assert isinstance(tube, Tube)
    return tube.start if tube.start[2] <= tube.end[2] else tube.end
