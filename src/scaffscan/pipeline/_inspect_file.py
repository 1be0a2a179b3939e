"""Inspection of scan files: read the scan (or register several station scans), take the
stations from what the user gives or the file carries, inspect, write the report and outputs."""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import replace
from pathlib import Path

from scaffscan.compliance import ComplianceTolerances
from scaffscan.errors import InvalidInputError
from scaffscan.io import cloud_format, read_cloud, read_report, read_stations, write_report
from scaffscan.model import InputInfo, Report
from scaffscan.pipeline._changes import with_changes
from scaffscan.pipeline._common import DesignInput, Progress
from scaffscan.pipeline._dask import dask_runner
from scaffscan.pipeline._design import design_tolerances, read_designs
from scaffscan.pipeline._inspect import check_level, inspect, to_metres
from scaffscan.pipeline._outputs import check_out_dir, parse_formats, write_outputs
from scaffscan.pipeline._register import registered_stations
from scaffscan.pipeline._stations import resolve_stations, trajectory_stations
from scaffscan.pipeline._tiled import TILE_OVERLAP, inspect_tiled
from scaffscan.rules import DEFAULT_PACK, RulePack, load_rules
from scaffscan.typing import RngLike

__all__ = ["inspect_file"]


def inspect_file(
    path: str | os.PathLike[str] | Sequence[str | os.PathLike[str]],
    out_dir: str | os.PathLike[str],
    *,
    units: str = "m",
    rules: str | os.PathLike[str] | RulePack | None = DEFAULT_PACK,
    design: DesignInput | None = None,
    design_units: str | None = None,
    tolerances: ComplianceTolerances | Mapping[str, float] | None = None,
    stations: str | os.PathLike[str] | None = None,
    trajectory: str | os.PathLike[str] | None = None,
    level: str = "auto",
    rng: RngLike = 0,
    progress: Progress | None = None,
    formats: Sequence[str] = (),
    on_written: Callable[[str, Path, float], None] | None = None,
    previous: str | os.PathLike[str] | None = None,
    tile: float | None = None,
    overlap: float | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    spill: str | os.PathLike[str] | None = None,
) -> tuple[Report, Path]:
    """Read a scan, inspect it (see :func:`inspect`) and write ``out_dir/report.json``; returns
    the report and path. ``formats``: more files to write beside it (``html``, ``ifc``, ``glb``,
    ``dxf``, ``las``, ``bcf``; see :func:`write_outputs`), the labelled cloud and the 3D view in
    metres. ``previous``: an earlier ``report.json`` of this scaffold; what changed since is
    added as ``changes`` (see :func:`scaffscan.pipeline.with_changes`), judged with the
    stations this inspection used.

    Where the scanner stood, by precedence (:func:`scaffscan.pipeline.resolve_stations`):
    ``stations``, a text file of scanner positions (:func:`scaffscan.io.read_stations`), or
    ``trajectory``, a SLAM trajectory (TUM or CSV); then what the file carries (E57 scan poses;
    LAS/LAZ ``point_source_id`` with the poses file ``scaffscan register --poses`` wrote
    beside it); else inferred. The report's ``metadata["stations"]`` says which.

    Several paths are station scans not yet registered, each in its scanner's frame: they are
    registered first (:func:`scaffscan.register.register_stations`) and the merged cloud, in
    the first placed station's frame, is inspected with the registered positions as its
    stations. A station that cannot be placed is left out and named in the report's notes
    (``metadata["stations"]["unplaced"]``); where none but one can be placed, nothing is
    inspected.

    ``tile`` (metres), ``workers`` or ``scheduler``: a tiled inspection
    (:func:`scaffscan.pipeline.inspect_tiled`): the file read in chunks, cut into tiles along
    each scaffold it holds (``tile`` long, ``overlap`` past each end; one tile per scaffold
    where ``tile`` is not given), the tiles inspected in this process, on a local Dask cluster
    of ``workers`` processes, or on the Dask ``scheduler`` at that address; ``spill``: the folder
    the tiles' points go to (a temporary one where not given; a cluster's workers must read it).
    A tiled inspection takes one scan file and no design, trajectory or previous report.

    The rule pack, the tolerances, the design, the stations and the previous report are read
    before the scan, so a bad one fails at once; nothing is written when anything fails.
    """
    paths = [path] if isinstance(path, str | os.PathLike) else list(path)
    if not paths:
        raise InvalidInputError("no scan given; give a scan file, or several station scans")
    fmt = cloud_format(paths[0])
    for p in paths[1:]:
        cloud_format(p)
    check_level(level)
    out = check_out_dir(out_dir)
    formats = parse_formats(formats) if formats else ()
    pack = None if rules is None else rules if isinstance(rules, RulePack) else load_rules(rules)
    planned = None if design is None else read_designs(design, units=design_units)
    tol = design_tolerances(tolerances, planned)
    if stations is not None and trajectory is not None:
        raise InvalidInputError(
            "give --stations or --trajectory, not both: a stations file for terrestrial "
            "stations, a trajectory for a SLAM map"
        )
    given = None if stations is None else read_stations(stations)
    track = None if trajectory is None else trajectory_stations(trajectory)
    before = None if previous is None else read_report(previous)
    if tile is not None or workers is not None or scheduler is not None:
        _check_tiled(planned, trajectory, previous, paths, formats)
        runner = (
            None
            if workers is None and scheduler is None
            else dask_runner(workers=workers, scheduler=scheduler)
        )
        report = inspect_tiled(
            paths[0],
            tile=tile,
            overlap=TILE_OVERLAP if overlap is None else overlap,
            units=units,
            rules=pack,
            stations=stations,
            level=level,
            rng=rng,
            spill=spill,
            runner=runner,
        )
        out.mkdir(parents=True, exist_ok=True)
        target = out / "report.json"
        write_report(report, target)
        if formats:
            write_outputs(report, out, formats, cloud=None, rng=rng, on_written=on_written)
        return report, target
    if len(paths) > 1:
        cloud, source = registered_stations(paths)
        if given is not None or track is not None:
            cloud, source = resolve_stations(None, cloud, stations=given, trajectory=track)
        label = f"{Path(paths[0]).name} and {len(paths) - 1} more station scans"
    else:
        cloud = read_cloud(paths[0])
        if len(cloud) == 0:
            raise InvalidInputError(f"{paths[0]}: the file holds no points; nothing to inspect")
        cloud, source = resolve_stations(paths[0], cloud, stations=given, trajectory=track)
        label = str(paths[0])
    if source.source == "given" and stations is not None:
        source = replace(source, source="stations file", file=str(stations))
    info = InputInfo(path=label, format=fmt, n_points=len(cloud))
    report = inspect(
        cloud,
        input=info,
        units=units,
        rules=pack,
        design=planned,
        tolerances=tol,
        stations=source,
        level=level,
        rng=rng,
        progress=progress,
    )
    if before is not None and previous is not None:
        report = with_changes(
            report,
            before,
            previous,
            cloud,
            units=units,
            stations=source.positions,
            cloud_path=paths[0] if len(paths) == 1 else None,
        )
    out.mkdir(parents=True, exist_ok=True)
    target = out / "report.json"
    write_report(report, target)
    if formats:
        metres = to_metres(cloud, units)
        write_outputs(report, out, formats, cloud=metres, rng=rng, on_written=on_written)
    return report, target


def _check_tiled(
    planned: object,
    trajectory: object,
    previous: object,
    paths: Sequence[object],
    formats: Sequence[str],
) -> None:
    """Refuse what a tiled inspection does not take: a design, a trajectory, a previous report,
    several station scans, a labelled cloud."""
    refused = [
        name
        for name, given_ in (
            ("--design", planned),
            ("--trajectory", trajectory),
            ("--previous", previous),
            ("several scans", list(paths[1:]) or None),
        )
        if given_ is not None
    ]
    if refused:
        raise InvalidInputError(
            f"a tiled inspection (--tile, --workers, --scheduler) takes one scan and no "
            f"{', '.join(refused)}; inspect without tiles for those"
        )
    if "las" in formats:
        raise InvalidInputError(
            "--formats las: a tiled inspection does not hold the whole scan to label; "
            "leave las out, or inspect without tiles"
        )
