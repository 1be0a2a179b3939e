"""E57 through pye57: every scan, moved by its pose, concatenated.

Fields: ``intensity`` and ``rgb`` where every scan has them, ``station`` = scan index. Points whose
``cartesianInvalidState`` is set are dropped. libE57 prints debug text on stderr when it fails;
it is silenced at the file-descriptor level so only scaffscan's one-line message is seen. Writing
gives one scan per ``station`` value (one scan without it) with xyz, intensity and rgb; other
fields are not written. pye57 stores coordinates in single precision, so each scan is written
relative to the floor of its minimum with that offset as the scan's pose translation (readers
apply it): sub-millimetre precision is kept at site-grid coordinates.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from scaffscan.cloud import PointCloud
from scaffscan.errors import InvalidInputError
from scaffscan.io._common import build_cloud, quiet_stderr

__all__ = ["read_e57", "write_e57"]

_COLOURS = ("colorRed", "colorGreen", "colorBlue")


def _fail(label: str, exc: BaseException) -> InvalidInputError:
    text = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
    return InvalidInputError(
        f"{label}: cannot read the E57 file: {text}; the file is damaged, export it again"
    )


def read_e57(path: Path, label: str, size: int) -> PointCloud:
    """Read all scans of an E57 file (see the module docstring)."""
    import pye57

    parts: list[dict[str, npt.NDArray[Any]]] = []
    try:
        with quiet_stderr():
            e57 = pye57.E57(str(path))
            try:
                for i in range(e57.scan_count):
                    have = set(e57.get_header(i).point_fields)
                    scan = e57.read_scan(
                        i,
                        intensity="intensity" in have,
                        colors=set(_COLOURS) <= have,
                        transform=True,
                        ignore_missing_fields=True,
                    )
                    scan["station"] = np.full(len(scan["cartesianX"]), i, dtype=np.int16)
                    parts.append(scan)
            finally:
                e57.close()
    except InvalidInputError:
        raise
    except Exception as exc:
        raise _fail(label, exc) from exc
    if not parts:
        return PointCloud(np.empty((0, 3)))
    xyz = np.concatenate(
        [np.stack([p["cartesianX"], p["cartesianY"], p["cartesianZ"]], axis=1) for p in parts]
    ).astype(np.float64)
    fields: dict[str, npt.NDArray[Any]] = {"station": np.concatenate([p["station"] for p in parts])}
    if all("intensity" in p for p in parts):
        fields["intensity"] = np.concatenate([p["intensity"] for p in parts])
    if all(_COLOURS[0] in p for p in parts):
        fields["rgb"] = np.concatenate(
            [np.stack([p[c] for c in _COLOURS], axis=1) for p in parts]
        ).astype(np.uint8)
    return build_cloud(label, xyz, fields)


def write_e57(cloud: PointCloud, path: Path, label: str) -> None:
    """Write xyz, intensity and rgb, one scan per station (see the module docstring)."""
    import pye57

    if "station" in cloud and len(cloud):
        station = cloud["station"]
        groups = [np.flatnonzero(station == s) for s in np.unique(station)]
    else:
        groups = [np.arange(len(cloud))] if len(cloud) else []
    path.unlink(missing_ok=True)  # libE57 will not write over the temporary file
    with quiet_stderr():
        e57 = pye57.E57(str(path), mode="w")
        try:
            for k, idx in enumerate(groups):
                # pye57 stores coordinates in single precision: write them relative to the
                # scan's lowest corner and put that corner in the pose, which readers apply
                origin = np.floor(cloud.xyz[idx].min(axis=0))
                xyz = cloud.xyz[idx] - origin
                data: dict[str, npt.NDArray[Any]] = {
                    "cartesianX": np.ascontiguousarray(xyz[:, 0]),
                    "cartesianY": np.ascontiguousarray(xyz[:, 1]),
                    "cartesianZ": np.ascontiguousarray(xyz[:, 2]),
                }
                if "intensity" in cloud:
                    data["intensity"] = np.ascontiguousarray(cloud["intensity"][idx])
                if "rgb" in cloud:
                    rgb = cloud["rgb"][idx]
                    for j, c in enumerate(_COLOURS):
                        data[c] = np.ascontiguousarray(rgb[:, j])
                e57.write_scan_raw(
                    data,
                    name=f"station {k}",
                    rotation=np.array([1.0, 0.0, 0.0, 0.0]),
                    translation=origin,
                )
        finally:
            e57.close()
