"""Change since the last inspection: two report.json files in, the changes (and changes.json)
out."""

from __future__ import annotations

import json
import os
from dataclasses import replace
from pathlib import Path

from scaffscan._units import LENGTH_UNITS
from scaffscan.changes import ChangeParams, Changes, ScanPoints, compare_reports
from scaffscan.cloud import PointCloud
from scaffscan.errors import InvalidInputError, ScaffscanError
from scaffscan.io import read_cloud, read_report, read_stations
from scaffscan.model import Report
from scaffscan.pipeline._simulate import stations_path_for
from scaffscan.register import AlignmentFailure
from scaffscan.report import write_text_atomic
from scaffscan.typing import FloatArray

__all__ = ["diff", "report_scan", "with_changes", "write_changes"]


def report_scan(
    report: Report, report_path: str | os.PathLike[str] | None = None
) -> tuple[ScanPoints | None, str | None]:
    """The scan a report was made from, as evidence for change detection, or ``None`` and a
    sentence saying why not.

    The cloud is the report's ``input.path``: as written (from the current folder), then
    beside the report, then its name beside the report. It must still hold the
    ``input.n_points`` points the report was made from. Its length unit is the report's
    (``metadata.units``); the stations are ``site.stations.txt`` beside ``site.las`` where
    there is one (``scaffscan synth`` writes it), and the cloud's ``station`` field says which
    saw each point.
    """
    info = report.input
    label = "the report" if report_path is None else Path(report_path).name
    if info is None or not info.path:
        return None, f"{label} names no scan"
    given = Path(info.path)
    here = Path(report_path).parent if report_path is not None else None
    tries = [given]
    if here is not None and not given.is_absolute():
        tries.append(here / given)
    if here is not None:
        tries.append(here / given.name)
    path = next((t for t in tries if t.is_file()), None)
    if path is None:
        return None, f"{label}: its scan {info.path} was not found"
    try:
        cloud = read_cloud(path)
        if len(cloud) != info.n_points:
            return None, (
                f"{label}: its scan {path} holds {len(cloud)} points, not the report's "
                f"{info.n_points}; it is not the scan the report was made from"
            )
        heads_path = stations_path_for(path)
        heads = read_stations(heads_path) if heads_path.is_file() else None
    except ScaffscanError as exc:
        return None, f"{label}: its scan could not be read ({exc})"
    unit = str(report.model.metadata.get("units", "m"))
    scale = float(LENGTH_UNITS.get(unit, 1.0))
    return ScanPoints.from_cloud(cloud, report.model, scale=scale, stations=heads), None


def write_changes(changes: Changes, path: str | os.PathLike[str]) -> Path:
    """Write ``changes.json`` (:meth:`Changes.to_dict`, indent 2) atomically: a failed write
    leaves nothing behind."""
    out = Path(path)
    if out.is_dir():
        raise InvalidInputError(f"{out}: is a folder; pass --out a file name such as changes.json")
    if not out.parent.is_dir():
        raise InvalidInputError(f"{out}: its folder {out.parent} does not exist; create it first")
    doc = json.dumps(changes.to_dict(), indent=2, allow_nan=False) + "\n"
    write_text_atomic(out, doc)
    return out


def diff(
    old_report: str | os.PathLike[str],
    new_report: str | os.PathLike[str],
    *,
    out: str | os.PathLike[str] | None = None,
    params: ChangeParams | None = None,
    points: bool = True,
) -> Changes:
    """What changed between two inspections of one scaffold (see :mod:`scaffscan.changes`).

    Parameters
    ----------
    old_report, new_report : str or path-like
        The earlier and the later ``report.json`` (``scaffscan inspect``).
    out : str or path-like, optional
        Where to write ``changes.json``; nothing is written when anything fails.
    params : ChangeParams, optional
    points : bool
        Read the two scans (:func:`report_scan`) and judge what one model lacks by the other
        scan's points (see :func:`scaffscan.changes.compare_reports`); a scan that cannot be
        read is said in ``Changes.evidence["notes"]`` and its side judged on the reports
        alone. ``False``: the reports alone.

    Returns
    -------
    Changes
        Every change located in the new report's frame.

    Raises
    ------
    InvalidInputError
        A file missing or not a report (the message names it), or two models that cannot be
        aligned (the message names the new report and says why).
    """
    old = read_report(old_report)
    new = read_report(new_report)
    scans: dict[str, ScanPoints | None] = {"old_scan": None, "new_scan": None}
    why: list[str] = []
    if points:
        for key, report, path in (("old_scan", old, old_report), ("new_scan", new, new_report)):
            scans[key], note = report_scan(report, path)
            if note is not None:
                why.append(note)
    result = compare_reports(old, new, params=params, **scans)
    if isinstance(result, AlignmentFailure):
        raise InvalidInputError(
            f"{Path(new_report).name}: cannot be aligned with {Path(old_report).name}: "
            f"{result.message}; check that both reports are of the same scaffold"
        )
    if why:
        notes = [*why, *result.evidence.get("notes", [])]
        result = replace(result, evidence={**result.evidence, "notes": notes})
    if out is not None:
        write_changes(result, out)
    return result


def with_changes(
    report: Report,
    previous: Report,
    previous_path: str | os.PathLike[str],
    cloud: PointCloud,
    *,
    units: str = "m",
    stations: FloatArray | None = None,
    cloud_path: str | os.PathLike[str] | None = None,
    params: ChangeParams | None = None,
) -> Report:
    """``report`` with ``extra["changes"]``: what changed since ``previous`` (read from
    ``previous_path``), judged with both scans' points where the previous one can be read
    (:func:`report_scan`), ``cloud`` (in ``units``, ``stations`` likewise; where ``None``, the
    stations file beside ``cloud_path``, if any) being the new one. Two models that cannot be
    aligned give a note, not an error: the inspection stands."""
    scale = float(LENGTH_UNITS[units])
    if stations is None and cloud_path is not None:
        beside = stations_path_for(cloud_path)
        stations = read_stations(beside) if beside.is_file() else None
    new_scan = ScanPoints.from_cloud(cloud, report.model, scale=scale, stations=stations)
    old_scan, why = report_scan(previous, previous_path)
    result = compare_reports(previous, report, params=params, old_scan=old_scan, new_scan=new_scan)
    label = Path(previous_path).name
    extra = dict(report.extra)
    if isinstance(result, AlignmentFailure):
        extra["notes"] = [
            *extra.get("notes", []),
            f"{label}: cannot be aligned with this inspection ({result.message}); no changes "
            "listed",
        ]
        return replace(report, extra=extra)
    if why is not None:
        notes = [why, *result.evidence.get("notes", [])]
        result = replace(result, evidence={**result.evidence, "notes": notes})
    extra["changes"] = {"previous": str(previous_path), **result.to_dict()}
    return replace(report, extra=extra)
