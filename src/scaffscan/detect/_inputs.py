"""Checks of what the deck, stair and toe-board detectors are given: a cloud, bays, normals."""

from __future__ import annotations

from typing import Any

from scaffscan._validate import as_points
from scaffscan.cloud import PointCloud
from scaffscan.errors import InvalidInputError
from scaffscan.model import Bay
from scaffscan.typing import FloatArray

__all__ = ["_check_bays", "_check_cloud", "_check_normals"]


def _check_normals(normals: Any, n: int) -> FloatArray:
    nrm = as_points(normals, name="normals")
    if len(nrm) != n:
        raise InvalidInputError(
            f"normals must have one row per point ({n}); got {len(nrm)}; pass the normals of "
            "this cloud or None to estimate them"
        )
    return nrm


def _check_bays(bays: Any) -> tuple[Bay, ...]:
    out = tuple(bays)
    for b in out:
        if not isinstance(b, Bay):
            raise InvalidInputError(f"bays must be Bay objects; got {type(b).__name__}")
    return out


def _check_cloud(cloud: Any) -> FloatArray:
    if not isinstance(cloud, PointCloud):
        raise InvalidInputError(f"cloud must be a PointCloud; got {type(cloud).__name__}")
    return cloud.xyz
