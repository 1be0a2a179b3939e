"""Inspection: describe a cloud, extract its as-built model, check it against the rules and the
design; score a report against a truth."""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from scaffscan._validate import as_points
from scaffscan.cloud import PointCloud, nearest_spacing
from scaffscan.compliance import ComplianceTolerances
from scaffscan.detect import (
    Levelled,
    TubeFit,
    assign_roles,
    detect_base_plates,
    detect_bays,
    detect_platforms,
    detect_stairs,
    detect_toe_boards,
    detect_tubes,
    fill_lifts,
    fill_stairs,
    level_cloud,
    mask_surfaces,
    observe_bays,
)
from scaffscan.errors import DesignMismatchError, InvalidInputError
from scaffscan.evaluate import Evaluation, evaluate, points_per_component
from scaffscan.io import (
    PlanarCloudError,
    cloud_format,
    read_cloud,
    read_report,
    read_stations,
    write_report,
)
from scaffscan.model import (
    Bay,
    Component,
    Finding,
    InputInfo,
    ModelSource,
    Report,
    ScaffoldModel,
)
from scaffscan.pipeline._common import UNITS, DesignInput, Progress
from scaffscan.pipeline._design import (
    PlannedDesign,
    check_against_design,
    design_tolerances,
    read_designs,
)
from scaffscan.rules import DEFAULT_PACK, RulePack, check_rules, load_rules
from scaffscan.typing import ArrayLike, FloatArray, RngLike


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


# ------------------------------------------------------------------------------ inspection
MIN_POINTS = 1000
"""Fewer points than this cannot show a scaffold; the report is empty and says why."""


def _to_metres(cloud: PointCloud, units: str) -> PointCloud:
    if units not in UNITS:
        raise InvalidInputError(f"unknown units {units!r}; expected one of {', '.join(UNITS)}")
    if UNITS[units] == 1.0:
        return cloud
    return cloud.with_xyz(cloud.xyz * UNITS[units])


def _check_scale(cloud: PointCloud, label: str) -> None:
    """Refuse a cloud whose size says it is not in metres (a scaffold site is metres to 100s)."""
    if len(cloud) < 2:
        return
    sample = cloud.xyz[:: max(len(cloud) // 200_000, 1)]
    lo, hi = np.percentile(sample, [1, 99], axis=0)
    extent = float((hi - lo).max())
    if extent > 2000.0:
        raise InvalidInputError(
            f"{label}: the points span {extent:,.0f} units; a scaffold scan in metres spans "
            "metres to a few hundred; this looks like millimetres: pass --units mm "
            "(or --units cm / ft / in)"
        )


def inspect(
    cloud: PointCloud,
    *,
    input: InputInfo | None = None,
    units: str = "m",
    rules: str | os.PathLike[str] | RulePack | None = DEFAULT_PACK,
    design: DesignInput | PlannedDesign | None = None,
    design_units: str | None = None,
    tolerances: ComplianceTolerances | Mapping[str, float] | None = None,
    stations: ArrayLike | None = None,
    rng: RngLike = 0,
    progress: Progress | None = None,
) -> Report:
    """Extract the as-built scaffold from a scan, check it against a rule pack and, where a
    design is given, against the design.

    Parameters
    ----------
    cloud : PointCloud
        The scan, in any frame (site-grid coordinates, any yaw, not levelled).
    input : InputInfo, optional
        Where the cloud came from, recorded in the report.
    units : {"m", "cm", "mm", "ft", "in"}
        The cloud's length unit; everything is reported in metres.
    rules : str, path, RulePack or None
        The rule pack: a built-in id (``"en"``, ``"osha"``, ``"hk"``, ``"kr"``), a pack file,
        a loaded pack, or ``None`` for no safety checks.
    design : ScaffoldModel, path or sequence of paths, optional
        The approved design (see :func:`read_design`), or several designs of the same scaffold
        (they are checked to agree). Each designed component is judged present, deviates,
        missing or not observed; as-built components not in the design are listed as extra.
    design_units : {"m", "cm", "mm", "ft", "in"}, optional
        The design's length unit where it is not metres (a DXF that does not declare its
        units, a model or design.json written in millimetres).
    tolerances : ComplianceTolerances or mapping, optional
        Deviation tolerances and matching gates (see
        :class:`scaffscan.compliance.ComplianceTolerances`); unknown names are refused.
    stations : array_like of shape (k, 3), optional
        Where the terrestrial scanner stood, in the cloud's frame and ``units``, row i the
        station of the points whose ``station`` field is i (see
        :func:`scaffscan.io.read_stations`). With a design, a tube's place no station's beam
        reached is ``not_observed``, not ``missing`` (see docs/compliance.md).

    Returns
    -------
    Report
        The as-built model in the input cloud's frame (metres), bays with per-lift coverage,
        the findings, ``extra["status"]`` (each bay and lift safe, unsafe or not observed),
        ``extra["rules"]`` (the pack and the values used), ``extra["compliance"]`` (with a
        design: the alignment, an item per component and a summary per kind, in the input
        frame) and ``extra["notes"]`` saying what could not be done.

    Raises
    ------
    DesignMismatchError
        When the design cannot be aligned to the scan (another scaffold, other units, no
        overlap), or several designs disagree: nothing is forced.
    """
    label = input.path if input is not None else "the cloud"
    pack = None if rules is None else rules if isinstance(rules, RulePack) else load_rules(rules)
    planned = _planned_design(design, design_units)
    tol = design_tolerances(tolerances, planned)
    tick = progress or (lambda fraction: None)
    cloud = _to_metres(cloud, units)
    heads = _station_heads(stations, units)
    _check_scale(cloud, label)
    if len(cloud) < MIN_POINTS:
        return _too_few_points(cloud, label, input, pack, planned)

    lev = level_cloud(cloud, rng=rng)
    tick(0.3)
    scaffold = _scaffold_points(lev)
    wall_y = 0.0 if lev.masks["wall"].any() else None
    found = _detect(scaffold, lev, wall_y, rng, tick)
    notes = _extraction_notes(label, found)
    local = ScaffoldModel(
        components=(*found.members, *found.parts),
        bays=found.bays,
        source=ModelSource.AS_BUILT,
        metadata={"n_tubes_fitted": len(found.tubes), "units": units},
    )
    model = local.transformed(lev.to_input)
    extra: dict[str, Any] = {
        "notes": notes,
        "frame": {"local_to_input": lev.to_input.matrix.tolist()},
    }
    findings: tuple[Finding, ...] = ()
    if pack is not None:
        findings, used, status = _check_safety(local, pack, lev, wall_y, found.tubes)
        extra.update(rules=used, status=status)
    if planned is not None and tol is not None:
        extra["compliance"] = check_against_design(
            planned, local, scaffold, lev.cloud, lev.to_input, lev.ground_z, tol, heads
        )
    return Report(model, findings=findings, input=input, extra=extra)


# ------------------------------------------------------------------------------ inspect's steps
def _planned_design(
    design: DesignInput | PlannedDesign | None, design_units: str | None
) -> PlannedDesign | None:
    """The design to check against, read (and checked to agree) unless already read."""
    if design is None or isinstance(design, PlannedDesign):
        return design
    return read_designs(design, units=design_units)


def _station_heads(stations: ArrayLike | None, units: str) -> FloatArray | None:
    """The scanner stations (k, 3) in metres, in the cloud's frame, where given."""
    if stations is None:
        return None
    return as_points(stations, min_count=1, name="stations") * UNITS[units]


def _too_few_points(
    cloud: PointCloud,
    label: str,
    info: InputInfo | None,
    pack: RulePack | None,
    planned: PlannedDesign | None,
) -> Report:
    """The empty report of a cloud too small to show a scaffold; with a design, an error."""
    notes = [
        f"{label}: only {len(cloud)} points; at least {MIN_POINTS} are needed to show a "
        "scaffold, so nothing was extracted"
    ]
    empty = ScaffoldModel(source=ModelSource.AS_BUILT)
    extra: dict[str, Any] = {"notes": notes}
    if planned is not None:
        raise DesignMismatchError(
            f"{label}: only {len(cloud)} points, no scaffold to check the design against; "
            "rescan, or inspect without --design"
        )
    if pack is not None:
        checked = check_rules(empty, pack)
        extra.update(rules=pack.to_dict(), status=checked.status_dict())
    return Report(empty, input=info, extra=extra)


def _scaffold_points(lev: Levelled) -> PointCloud:
    """The levelled cloud's scaffold points, less sheeting and hoarding (no scaffold there)."""
    keep = lev.masks["scaffold"].copy()
    keep[keep] = ~mask_surfaces(lev.cloud.select(keep))
    return lev.cloud.select(keep)


@dataclass(frozen=True)
class _Found:
    """What the detectors found in the levelled frame."""

    tubes: list[TubeFit]
    """Every tube fitted, before roles were given (their fit residuals say the scan's noise)."""
    members: list[Component]
    """The tubes with their roles (uprights, ledgers, ...), as the bays left them."""
    bays: tuple[Bay, ...]
    """The bays, their lifts filled, their stairs and their coverage observed."""
    parts: tuple[Component, ...]
    """Base plates, platforms, toe-boards and stairs, in that order."""


def _detect(
    scaffold: PointCloud, lev: Levelled, wall_y: float | None, rng: RngLike, tick: Progress
) -> _Found:
    """Tubes and their roles, bays, platforms, toe-boards, base plates and stairs."""
    tubes = detect_tubes(scaffold, rng=rng)
    tick(0.6)
    members = assign_roles(tubes, ground_z=lev.ground_z, cloud=scaffold)
    bays, members = detect_bays(members, ground_z=lev.ground_z)

    platforms = detect_platforms(scaffold, bays=bays, wall_y=wall_y, ground_z=lev.ground_z, rng=rng)
    bays = fill_lifts(bays, platforms)
    toe_boards = detect_toe_boards(scaffold, platforms, bays=bays, wall_y=wall_y)
    tick(0.85)
    uprights = [c for c in members if c.kind == "upright"]
    base_plates = detect_base_plates(lev.cloud, uprights, ground_z=lev.ground_z)
    stairs = detect_stairs(
        scaffold, bays=bays, platforms=platforms, uprights=uprights, ground_z=lev.ground_z
    )
    bays = fill_stairs(bays, stairs)
    bays = observe_bays(lev.cloud, bays)
    tick(1.0)
    return _Found(tubes, members, bays, (*base_plates, *platforms, *toe_boards, *stairs))


def _extraction_notes(label: str, found: _Found) -> list[str]:
    """What the report must say when no scaffold, or no bay, came out of the scan."""
    if not any(c.kind == "upright" for c in found.members):
        return [
            f"{label}: no upright found, so no scaffold was extracted; if the cloud is in feet "
            "or inches, pass --units ft or --units in"
        ]
    if not found.bays:
        return [
            f"{label}: {len(found.members)} tubes found but no bay (four uprights joined by "
            "ledgers and transoms), so nothing can be checked bay by bay"
        ]
    return []


def _check_safety(
    local: ScaffoldModel,
    pack: RulePack,
    lev: Levelled,
    wall_y: float | None,
    tubes: list[TubeFit],
) -> tuple[tuple[Finding, ...], dict[str, Any], dict[str, Any]]:
    """The rules over the as-built model: its findings in the input frame, the pack and the
    tolerances used (the report's ``rules``) and each bay's status (its ``status``)."""
    # a value within the measurement's reach of its limit is not reported: twice the
    # scan's noise (the tubes' median fit residual), at least 1 cm and 0.3 degrees
    noise = float(np.median([t.rms for t in tubes])) if tubes else 0.0
    length_tol = max(0.01, 2.0 * noise)
    angle_tol = 0.3 + float(np.degrees(np.arctan(noise / 2.0)))
    checked = check_rules(
        local,
        pack,
        wall=wall_y,
        ground_z=lev.ground_z,
        length_tolerance=length_tol,
        angle_tolerance_deg=angle_tol,
    )
    findings = tuple(
        replace(f, location=lev.to_input.apply(f.location[None, :])[0]) for f in checked.findings
    )
    used = pack.to_dict()
    used["tolerance"] = {
        "noise": round(noise, 5),
        "length": round(length_tol, 5),
        "angle_deg": round(angle_tol, 4),
    }
    return findings, used, checked.status_dict()


def inspect_file(
    path: str | os.PathLike[str],
    out_dir: str | os.PathLike[str],
    *,
    units: str = "m",
    rules: str | os.PathLike[str] | RulePack | None = DEFAULT_PACK,
    design: DesignInput | None = None,
    design_units: str | None = None,
    tolerances: ComplianceTolerances | Mapping[str, float] | None = None,
    stations: str | os.PathLike[str] | None = None,
    rng: RngLike = 0,
    progress: Progress | None = None,
) -> tuple[Report, Path]:
    """Read a scan, inspect it (see :func:`inspect`) and write ``out_dir/report.json``; returns
    the report and path. ``stations``: a text file of scanner positions (see
    :func:`scaffscan.io.read_stations`).

    The rule pack, the tolerances, the design and the stations are read before the scan, so a
    bad one fails at once; nothing is written when anything fails.
    """
    fmt = cloud_format(path)
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise InvalidInputError(f"{out}: exists and is not a folder; pass --out a folder")
    pack = None if rules is None else rules if isinstance(rules, RulePack) else load_rules(rules)
    planned = None if design is None else read_designs(design, units=design_units)
    tol = design_tolerances(tolerances, planned)
    heads = None if stations is None else read_stations(stations)
    if heads is not None and planned is None:
        raise InvalidInputError(
            f"{stations}: scanner stations decide what a design check could see; pass --design too"
        )
    cloud = read_cloud(path)
    if len(cloud) == 0:
        raise InvalidInputError(f"{path}: the file holds no points; nothing to inspect")
    info = InputInfo(path=str(path), format=fmt, n_points=len(cloud))
    report = inspect(
        cloud,
        input=info,
        units=units,
        rules=pack,
        design=planned,
        tolerances=tol,
        stations=heads,
        rng=rng,
        progress=progress,
    )
    out.mkdir(parents=True, exist_ok=True)
    target = out / "report.json"
    write_report(report, target)
    return report, target


def evaluate_report(
    report_path: str | os.PathLike[str],
    truth_path: str | os.PathLike[str],
    *,
    cloud_path: str | os.PathLike[str] | None = None,
) -> Evaluation:
    """Compare an as-built report with a truth (or design) report; returns an ``Evaluation``.

    Truth components with too few points in the scan are left out of recall when the scan is
    at hand (``cloud_path``, or the truth's own ``input.path`` if that file exists).
    """
    detected = read_report(report_path)
    truth = read_report(truth_path)
    if cloud_path is None and truth.input is not None:
        guess = Path(truth.input.path)
        if not guess.is_absolute():
            guess = Path(truth_path).parent / guess.name
        cloud_path = guess if guess.is_file() else None
    seen = None
    if cloud_path is not None:
        cloud = read_cloud(cloud_path)
        if "component" in cloud:
            seen = points_per_component(cloud, truth.model)
    return evaluate(detected.model, truth.model, truth_points=seen)


# ------------------------------------------------------------------------------ designs
