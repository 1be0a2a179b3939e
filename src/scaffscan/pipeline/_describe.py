"""What a point-cloud file holds, without inspecting it: count, bounds, fields, spacing."""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any

import numpy as np

from scaffscan.cloud import nearest_spacing
from scaffscan.errors import InvalidInputError
from scaffscan.io import PlanarCloudError, cloud_format, read_cloud

__all__ = ["CloudSummary", "describe_cloud"]


@dataclass(frozen=True)
class CloudSummary:
    """What ``scaffscan info`` shows about a cloud."""

    path: str
    format: str
    n_points: int
    bounds: list[list[float]]
    fields: dict[str, dict[str, Any]]
    spacing: float | None
    points_per_m3: float | None
    note: str | None = None
    """Why the file cannot be inspected although it reads (a 2-D file: no z)."""

    def to_dict(self) -> dict[str, Any]:
        out = {
            "path": self.path,
            "format": self.format,
            "n_points": self.n_points,
            "bounds": self.bounds,
            "fields": self.fields,
            "density": {"median_spacing": self.spacing, "points_per_m3": self.points_per_m3},
        }
        if self.note is not None:
            out["note"] = self.note
        return out


def describe_cloud(path: str | os.PathLike[str]) -> CloudSummary:
    """Read a cloud and summarise it: count, bounds, fields, density.

    A file with x and y but no z is described in 2-D (bounds of x and y, no density), with a
    ``note`` that the 3-D commands refuse it.
    """
    fmt = cloud_format(path)
    try:
        cloud = read_cloud(path)
    except PlanarCloudError as exc:
        return _describe_planar(str(path), fmt, exc)
    n = len(cloud)
    fields = {
        name: {"dtype": arr.dtype.name, "shape": list(arr.shape[1:])}
        for name, arr in cloud.fields.items()
    }
    if n == 0:
        raise InvalidInputError(
            f"{path}: the file is a valid {fmt.upper()} file but holds no points; "
            "check the export settings of the software that wrote it"
        )
    b = cloud.bounds
    volume = float(np.prod(np.maximum(b[1] - b[0], 1e-3)))
    spacing = nearest_spacing(cloud) if n > 1 else None  # NaN-free: n >= 2
    return CloudSummary(
        path=str(path),
        format=fmt,
        n_points=n,
        bounds=b.tolist(),
        fields=fields,
        spacing=spacing,
        points_per_m3=n / volume,
    )


def _describe_planar(path: str, fmt: str, planar: PlanarCloudError) -> CloudSummary:
    xy = planar.xy
    finite = np.isfinite(xy).all(axis=1)
    if not finite.any():
        raise InvalidInputError(
            f"{path}: a 2-D {fmt.upper()} file (no z) without a point of finite x and y; "
            "export the cloud again"
        )
    ok = xy[finite]
    return CloudSummary(
        path=path,
        format=fmt,
        n_points=len(xy),
        bounds=[ok.min(axis=0).tolist(), ok.max(axis=0).tolist()],
        fields={
            name: {"dtype": arr.dtype.name, "shape": list(arr.shape[1:])}
            for name, arr in planar.fields.items()
        },
        spacing=None,
        points_per_m3=None,
        note="2-D: x and y but no z; commands that need 3-D coordinates refuse this file",
    )
