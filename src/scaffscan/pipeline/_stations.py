"""Where the scanner stood, from what the user gives and what the scan's files carry.

Precedence: a stations file (``--stations``) or a SLAM trajectory (``--trajectory``) given by the
user; then what the scan file carries: an E57 file's scan poses (E57 defines each scan's frame
as its scanner's, so a pose's translation is where the scanner stood), or a LAS/LAZ file's
``point_source_id`` per station with the positions from the poses file that
``scaffscan register --poses`` writes beside it (``NAME.poses.json``); then inference from the
points (the stations that stood on a lift, from the holes their blind cones left in the decks;
see :func:`scaffscan.detect.infer_stations`). :class:`StationSource` says which was used; the
report carries it in ``metadata.stations``.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from scaffscan._validate import as_points
from scaffscan.bev import read_trajectory
from scaffscan.cloud import PointCloud
from scaffscan.errors import InvalidInputError
from scaffscan.io import cloud_format, read_e57_poses, read_stations
from scaffscan.report import write_text_atomic
from scaffscan.typing import ArrayLike, FloatArray

__all__ = [
    "STATION_SOURCES",
    "StationSource",
    "carried_stations",
    "poses_path_for",
    "resolve_stations",
    "stations_line",
    "trajectory_stations",
    "write_poses",
]

STATION_SOURCES: tuple[str, ...] = (
    "stations file",
    "trajectory",
    "e57 poses",
    "poses file",
    "registration",
    "given",
    "inferred",
    "none",
)
"""Where the stations of an inspection came from: a stations file, a SLAM trajectory, the E57
scans' poses, the poses file beside a LAS/LAZ (``point_source_id`` per station), the
registration of several station files, an array given to :func:`scaffscan.pipeline.inspect`,
inferred from the points, or none."""

TRAJECTORY_SPACING = 0.5
"""A SLAM trajectory is taken as scanner positions this far apart along its path, metres."""

MAX_TRAJECTORY_STATIONS = 40
"""At most this many positions of a trajectory are used (evenly along its path): each costs a
re-cast of the design from it."""


@dataclass(frozen=True)
class StationSource:
    """Scanner positions and where they came from.

    Attributes
    ----------
    positions : ndarray of shape (k, 3) or None
        In the cloud's frame and units, row i the station of the points whose ``station`` field
        is i (a trajectory's positions are not tied to points); ``None`` where not known.
    source : str
        One of :data:`STATION_SOURCES`.
    file : str or None
        The file they were read from.
    notes : tuple of str
        Why what the file carried was not used, where it was not; each station that could not
        be placed.
    unplaced : tuple of dict
        Registered station files: each station left out, ``{"station", "file", "reason"}``.
    """

    positions: FloatArray | None
    source: str
    file: str | None = None
    notes: tuple[str, ...] = ()
    unplaced: tuple[dict[str, Any], ...] = ()

    def to_dict(self) -> dict[str, Any]:
        """``{"source", "file", "n", "positions"}`` (and ``"unplaced"`` where a station could
        not be placed) for the report's ``metadata.stations``."""
        doc: dict[str, Any] = {
            "source": self.source,
            "file": self.file,
            "n": 0 if self.positions is None else len(self.positions),
            "positions": None
            if self.positions is None
            else [[round(float(v), 4) for v in row] for row in self.positions],
        }
        if self.unplaced:
            doc["unplaced"] = [dict(u) for u in self.unplaced]
        return doc


def stations_line(doc: Mapping[str, Any]) -> str:
    """One line for the terminal from a report's ``metadata["stations"]`` (see
    :meth:`StationSource.to_dict`): how many stations, from where, and any left out."""
    n, file = doc.get("n", 0), doc.get("file")
    where = {
        "stations file": f"the stations file {file}",
        "trajectory": f"the trajectory {file} (one every {TRAJECTORY_SPACING} m of its path)",
        "e57 poses": f"the E57 scan poses of {file}",
        "poses file": f"point_source_id and the poses file {file}",
        "registration": "the registration of the station scans",
        "given": "the positions given",
    }.get(str(doc.get("source")))
    if where is None:
        return "stations: not known; any that stood on a lift inferred from its hole in the deck"
    left = [u.get("file", "?") for u in doc.get("unplaced", [])]
    return f"stations: {n} from {where}" + (f"; not placed: {', '.join(left)}" if left else "")


def poses_path_for(cloud_path: str | os.PathLike[str]) -> Path:
    """``merged.laz`` -> ``merged.poses.json`` beside it (``scaffscan register --poses``)."""
    p = Path(cloud_path)
    stem = p.name[: -len(p.suffix)] if p.suffix else p.name
    return p.with_name(stem + ".poses.json")


def write_poses(positions: ArrayLike, path: str | os.PathLike[str]) -> Path:
    """Write a poses file as ``scaffscan register --poses`` writes it, for level scanners (no
    rotation) at ``positions`` (k, 3), station i at row i, so that a LAS/LAZ cloud whose
    ``point_source_id`` (or ``station``) names the stations carries them
    (:func:`carried_stations`); returns the path. Written whole or not at all.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = write_poses([[1.0, 2.0, 1.5]], pathlib.Path(tempfile.mkdtemp()) / "a.poses.json")
    >>> json.loads(p.read_text())["stations"][0]["position"]
    [1.0, 2.0, 1.5]
    """
    heads = as_points(positions, min_count=1, name="positions")
    rows = []
    for i, head in enumerate(heads):
        matrix = np.eye(4)
        matrix[:3, 3] = head
        rows.append(
            {
                "station": i,
                "placed": True,
                "matrix": matrix.tolist(),
                "position": head.tolist(),
                "yaw_deg": 0.0,
            }
        )
    doc = {"reference": 0, "stations": rows, "pairs": [], "unplaced": []}
    out = Path(path)
    write_text_atomic(out, json.dumps(doc, indent=2) + "\n")
    return out


def _head_above(cloud: PointCloud, tag: np.ndarray, i: int, head: FloatArray) -> bool:
    """A scanner stands above the lowest point it saw (the ground or deck it stands on); a
    scan with no point says nothing against its pose (no point refers to it)."""
    own = cloud.xyz[tag == i]
    return not len(own) or float(head[2]) > float(own[:, 2].min())


def _e57_stations(path: Path, cloud: PointCloud) -> tuple[PointCloud, StationSource]:
    label = path.name
    poses = read_e57_poses(path)
    if not poses:
        return cloud, StationSource(None, "none")
    if "station" not in cloud and len(poses) > 1:
        note = f"{label}: its scans cannot be told apart; their poses are not used as stations"
        return cloud, StationSource(None, "none", notes=(note,))
    tag = (
        np.asarray(cloud["station"], dtype=np.int64)
        if "station" in cloud
        else np.zeros(len(cloud), dtype=np.int64)
    )
    bad = [i for i, p in enumerate(poses) if p is None]
    heads = np.array([np.zeros(3) if p is None else p.translation for p in poses])
    bad += [
        i for i in range(len(poses)) if i not in bad and not _head_above(cloud, tag, i, heads[i])
    ]
    if bad:
        note = (
            f"{label}: the pose of scan {bad[0]} is no scanner position (none, or below every "
            "point of its scan); the poses are not used as stations: give --stations"
        )
        return cloud, StationSource(None, "none", notes=(note,))
    return cloud, StationSource(heads, "e57 poses", file=str(path))


def _source_ids(cloud: PointCloud) -> np.ndarray | None:
    """The station of each point from ``point_source_id`` (its value), where the cloud has no
    ``station`` field."""
    if "station" in cloud or "point_source_id" not in cloud or not len(cloud):
        return None
    return np.asarray(cloud["point_source_id"], dtype=np.int64)


def _poses_file_stations(path: Path, cloud: PointCloud) -> tuple[PointCloud, StationSource] | None:
    """The positions of the poses file beside a LAS/LAZ, the station of each point from its
    ``station`` field or ``point_source_id``; ``None`` without a poses file."""
    side = poses_path_for(path)
    if not side.is_file():
        return None
    try:
        doc = json.loads(side.read_text(encoding="utf-8"))
        rows = {int(s["station"]): s for s in doc["stations"]}
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise InvalidInputError(
            f"{side.name}: not a poses file of scaffscan register ({exc}); remove it or "
            "write it again with scaffscan register --poses"
        ) from exc
    ids = _source_ids(cloud)
    tag = (
        ids
        if ids is not None
        else (np.asarray(cloud["station"], dtype=np.int64) if "station" in cloud else None)
    )
    if tag is None:
        note = f"{path.name}: no station or point_source_id per point; {side.name} is not used"
        return cloud, StationSource(None, "none", notes=(note,))
    values = np.unique(tag)
    missing = [
        int(v)
        for v in values
        if v not in rows or not rows[v].get("placed", True) or "position" not in rows[v]
    ]
    if missing:
        note = (
            f"{path.name}: station {missing[0]} has no position in {side.name}; the poses are "
            "not used as stations"
        )
        return cloud, StationSource(None, "none", notes=(note,))
    # the stations numbered 0.. in the order of their values, each with its position
    heads = np.array([rows[int(v)]["position"] for v in values], dtype=np.float64).reshape(-1, 3)
    if not np.array_equal(values, np.arange(len(values))) or ids is not None:
        cloud = cloud.with_fields(station=np.searchsorted(values, tag).astype(np.int16))
    return cloud, StationSource(heads, "poses file", file=str(side))


def carried_stations(
    path: str | os.PathLike[str], cloud: PointCloud
) -> tuple[PointCloud, StationSource]:
    """The stations the scan file at ``path`` carries, and the cloud read from it with the
    ``station`` field they refer to.

    An E57 file: its scans' poses (the translations), where every scan has one standing above
    the lowest point of its scan. A LAS/LAZ file: ``point_source_id`` per station becomes the
    ``station`` field (where the file has none; numbered 0.. in the order of the values), the
    positions those of the poses file beside it (:func:`poses_path_for`); without one, the
    stations are told apart but not placed. Otherwise none (``source`` ``"none"``).
    """
    p = Path(path)
    fmt = cloud_format(p)
    if fmt == "e57":
        return _e57_stations(p, cloud)
    if fmt in ("las", "laz"):
        got = _poses_file_stations(p, cloud)
        if got is not None:
            return got
        ids = _source_ids(cloud)
        if ids is not None and len(np.unique(ids)) > 1:
            ranks = np.unique(ids, return_inverse=True)[1]
            cloud = cloud.with_fields(station=ranks.astype(np.int16))
            note = (
                f"{p.name}: point_source_id tells {len(np.unique(ids))} stations apart, but no "
                f"{poses_path_for(p).name} beside it says where they stood"
            )
            return cloud, StationSource(None, "none", notes=(note,))
    return cloud, StationSource(None, "none")


def trajectory_stations(path: str | os.PathLike[str]) -> StationSource:
    """A SLAM trajectory (TUM ``t x y z qx qy qz qw`` or CSV ``t,x,y,z``; see
    :func:`scaffscan.bev.read_trajectory`) as scanner positions: one every
    :data:`TRAJECTORY_SPACING` along its path, at most :data:`MAX_TRAJECTORY_STATIONS`."""
    _, xyz = read_trajectory(path)
    step = np.linalg.norm(np.diff(xyz, axis=0), axis=1)
    along = np.concatenate([[0.0], np.cumsum(step)])
    n = int(min(MAX_TRAJECTORY_STATIONS, max(1, along[-1] // TRAJECTORY_SPACING + 1)))
    at = np.linspace(0.0, along[-1], n)
    idx = np.unique(np.searchsorted(along, at).clip(0, len(xyz) - 1))
    return StationSource(xyz[idx].copy(), "trajectory", file=str(path))


def resolve_stations(
    path: str | os.PathLike[str] | None,
    cloud: PointCloud,
    *,
    stations: str | os.PathLike[str] | ArrayLike | None = None,
    trajectory: str | os.PathLike[str] | StationSource | None = None,
) -> tuple[PointCloud, StationSource]:
    """The stations to inspect ``cloud`` (read from ``path``) with, by precedence: the
    ``stations`` file (or array), the ``trajectory``, what the file carries
    (:func:`carried_stations`), else none (the detector then infers those that stood on a
    lift). Returns the cloud (its ``station`` field as the stations refer to it: from
    ``point_source_id``, or removed with a trajectory, whose positions are not tied to points)
    and the :class:`StationSource`.

    Raises
    ------
    InvalidInputError
        Both ``stations`` and ``trajectory``; a stations file or trajectory that does not
        read; a stations file with fewer rows than the cloud's stations.
    """
    if stations is not None and trajectory is not None:
        raise InvalidInputError(
            "give --stations or --trajectory, not both: a stations file for terrestrial "
            "stations, a trajectory for a SLAM map"
        )
    if stations is not None:
        if isinstance(stations, str | os.PathLike):
            heads, file = read_stations(stations), str(stations)
        else:
            heads, file = as_points(stations, min_count=1, name="stations"), None
        if "station" in cloud and len(cloud):
            top = int(np.max(cloud["station"]))
            if top >= len(heads):
                raise InvalidInputError(
                    f"{file or 'stations'}: {len(heads)} stations, but the scan's points name "
                    f"station {top}; give one x y z line a station, in the order of the scans"
                )
        return cloud, StationSource(heads, "stations file" if file else "given", file=file)
    if trajectory is not None:
        src = (
            trajectory if isinstance(trajectory, StationSource) else trajectory_stations(trajectory)
        )
        if "station" in cloud:
            cloud = cloud.without_fields("station")
        return cloud, src
    if path is None:
        return cloud, StationSource(None, "none")
    return carried_stations(path, cloud)
