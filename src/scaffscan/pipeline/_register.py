"""Station scans registered into one cloud: files in, the merged cloud and the poses out."""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from scaffscan.cloud import PointCloud
from scaffscan.errors import InvalidInputError
from scaffscan.io import cloud_format, read_cloud, write_cloud, write_e57_stations
from scaffscan.pipeline._common import Progress
from scaffscan.pipeline._stations import StationSource
from scaffscan.register import Registration, StationParams, register_stations

__all__ = ["register", "registered_stations", "station_scans"]


def station_scans(paths: Sequence[str | os.PathLike[str]]) -> tuple[list[PointCloud], list[str]]:
    """The station scans of ``paths``, in order, and a name for each: one scan a file, or one
    a ``station`` value in order of value where a file holds several (an E57 of several
    scans)."""
    scans: list[PointCloud] = []
    names: list[str] = []
    for path in paths:
        cloud = read_cloud(path)
        label = Path(path).name
        if "station" in cloud and len(cloud):
            values = np.unique(cloud["station"])
            if len(values) > 1:
                for v in values:
                    scans.append(cloud.select(np.flatnonzero(cloud["station"] == v)))
                    names.append(f"{label} (scan {int(v)})")
                continue
        scans.append(cloud)
        names.append(label)
    return scans, names


def registered_stations(
    paths: Sequence[str | os.PathLike[str]],
    *,
    params: StationParams | None = None,
    progress: Progress | None = None,
) -> tuple[PointCloud, StationSource]:
    """Register the station scans of ``paths`` and merge the placed ones: the merged cloud (in
    the reference station's frame, ``station`` per point numbering the placed stations in
    order) and the scanner positions (each station's frame origin, where its scanner stood),
    with every station left out named (``unplaced``, and a note).

    Raises
    ------
    InvalidInputError
        Fewer than two scans, or no station placed beside the reference one (the message
        names each and why).
    """
    scans, names = station_scans(paths)
    if len(scans) < 2:
        raise InvalidInputError(
            f"{names[0] if names else 'no scan'}: registration needs two or more station "
            "scans; give every station's file"
        )
    reg = register_stations(scans, params=params, progress=progress)
    placed = [i for i, p in enumerate(reg.poses) if p is not None]
    if len(placed) < 2:
        why = "; ".join(f"{names[u.station]}: {u.reason}" for u in reg.unplaced)
        raise InvalidInputError(
            f"no station could be placed against another ({why}); scan with more overlap "
            "between the stations, or register them elsewhere and inspect the merged cloud"
        )
    parts, heads = [], []
    for k, i in enumerate(placed):
        pose = reg.poses[i]
        assert pose is not None  # placed
        parts.append(
            scans[i].transformed(pose).with_fields(station=np.full(len(scans[i]), k, np.int16))
        )
        heads.append(pose.translation)
    unplaced = tuple(
        {"station": u.station, "file": names[u.station], "reason": u.reason} for u in reg.unplaced
    )
    notes = tuple(
        f"{u['file']}: not placed ({u['reason']}); its points are left out of the inspection, "
        "and what only it saw is not observed"
        for u in unplaced
    )
    source = StationSource(np.array(heads), "registration", notes=notes, unplaced=unplaced)
    return PointCloud.concat(parts), source


def _check_target(path: str | os.PathLike[str], what: str) -> Path:
    out = Path(path)
    if out.is_dir():
        raise InvalidInputError(f"{out}: is a folder; pass {what} a file name")
    if not out.parent.is_dir():
        raise InvalidInputError(f"{out}: its folder {out.parent} does not exist; create it first")
    return out


def register(
    paths: Sequence[str | os.PathLike[str]],
    *,
    out: str | os.PathLike[str] | None = None,
    poses: str | os.PathLike[str] | None = None,
    e57: str | os.PathLike[str] | None = None,
    params: StationParams | None = None,
    progress: Progress | None = None,
) -> Registration:
    """Register the station scans in ``paths`` (see
    :func:`scaffscan.register.register_stations`) and write the merged cloud and the poses.

    Parameters
    ----------
    paths : sequence of str or path-like
        Two or more scan files, each in its scanner's frame (a file holding several scans, by
        its ``station`` field, gives one station each).
    out : str or path-like, optional
        The merged cloud (any writable format): every point once, station by station in the
        order given, each station's points in their input order, in the first station's
        frame, with ``station`` per point (0 for the first) and, for LAS, ``point_source_id``
        the same.
    poses : str or path-like, optional
        ``poses.json``: :meth:`Registration.to_dict` with the input names.
    e57 : str or path-like, optional
        The survey as one E57 file: each station's scan in its scanner's frame with its pose
        (:func:`scaffscan.io.write_e57_stations`).
    params : StationParams, optional
    progress : callable, optional

    Returns
    -------
    Registration

    Raises
    ------
    InvalidInputError
        A file missing or unreadable, fewer than two scans, or a station that cannot be
        placed (the message names it and says why); nothing is written then (nor where a
        write fails: the files this call wrote are removed).
    """
    targets = []
    if out is not None:
        targets.append(_check_target(out, "--out"))
        cloud_format(out)  # an unknown suffix fails before the work
    if poses is not None:
        targets.append(_check_target(poses, "--poses"))
    if e57 is not None:
        targets.append(_check_target(e57, "--e57"))
    scans, names = station_scans(paths)
    if len(scans) < 2:
        raise InvalidInputError(
            f"{names[0] if names else 'no scan'}: registration needs two or more station "
            "scans; give every station's file"
        )
    reg = register_stations(scans, params=params, progress=progress)
    if not reg:
        u = reg.unplaced[0]
        raise InvalidInputError(f"{names[u.station]}: {u.reason}")
    tmp: Path | None = None
    if poses is not None:
        doc = reg.to_dict(names)
        fd, name = tempfile.mkstemp(dir=Path(poses).parent, prefix=".poses.", suffix=".tmp")
        tmp = Path(name)
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(json.dumps(doc, indent=2, allow_nan=False) + "\n")
    written: list[Path] = []
    try:
        if e57 is not None:
            placed = [p for p in reg.poses if p is not None]
            written.append(write_e57_stations(scans, placed, e57))
        if out is not None:
            merged = reg.merge(scans)
            if "point_source_id" in merged or cloud_format(out) in ("las", "laz"):
                merged = merged.with_fields(point_source_id=merged["station"].astype(np.uint16))
            write_cloud(merged, out)
            written.append(Path(out))
        if tmp is not None and poses is not None:
            os.replace(tmp, poses)
            tmp = None
    except BaseException:
        for w in written:
            w.unlink(missing_ok=True)
        raise
    finally:
        if tmp is not None:
            tmp.unlink(missing_ok=True)
    return reg
