"""The one orchestrator: plain calls, top to bottom.

Each function here is a job a user runs; the CLI is a thin shell over them.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Literal

import numpy as np

from scaffscan._units import LENGTH_UNITS
from scaffscan._validate import as_points, check_positive
from scaffscan.cloud import PointCloud, nearest_spacing
from scaffscan.compliance import Compliance, ComplianceTolerances, check_compliance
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
from scaffscan.drawing import RASTER_SUFFIXES, DesignResult, design_origin, read_design_file
from scaffscan.errors import DesignMismatchError, InvalidInputError
from scaffscan.evaluate import Evaluation, evaluate, points_per_component
from scaffscan.geometry import RigidTransform
from scaffscan.io import (
    cloud_format,
    read_cloud,
    read_report,
    read_stations,
    write_cloud,
    write_report,
    write_stations,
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
from scaffscan.register import (
    AlignmentFailure,
    align_design,
    mirror_model,
    upright_positions,
)
from scaffscan.rules import DEFAULT_PACK, RulePack, check_rules, load_rules
from scaffscan.synth import (
    DEFECTS,
    build_site,
    default_stations,
    generate_scaffold,
    inject_defect,
    place,
    placement,
    scan_slam,
    scan_tls,
)
from scaffscan.typing import ArrayLike, FloatArray, RngLike

__all__ = [
    "UNITS",
    "CloudSummary",
    "DemoResult",
    "DesignInput",
    "PlannedDesign",
    "SyntheticScan",
    "demo",
    "describe_cloud",
    "design",
    "evaluate_report",
    "inspect",
    "inspect_file",
    "read_design",
    "read_designs",
    "simulate",
    "stations_path_for",
    "synth",
    "truth_path_for",
    "write_synthetic",
]

Progress = Callable[[float], None]
DesignInput = ScaffoldModel | str | os.PathLike[str] | Sequence[str | os.PathLike[str]]
"""A design: a model, one file, or several files (up to three view images, or designs of the
same scaffold to be checked against each other)."""
Scanner = Literal["tls", "slam"]


@dataclass(frozen=True)
class SyntheticScan:
    """A simulated scan and its ground truth, both in the delivered (placed) frame."""

    cloud: PointCloud
    truth: ScaffoldModel
    design: ScaffoldModel
    """The scaffold as designed, before any defect was injected, in its design frame (origin at
    the minimum corner, as drawings are read): what ``inspect(..., design=...)`` checks against."""


def simulate(
    *,
    n_bays: int = 5,
    n_lifts: int = 2,
    defects: Sequence[str] = (),
    scanner: Scanner = "tls",
    stair: bool = True,
    clutter: bool = True,
    noise: float | None = None,
    resolution_deg: float | None = None,
    yaw_deg: float = 0.0,
    tilt_deg: float = 0.0,
    offset: ArrayLike = (0.0, 0.0, 0.0),
    sheeted_bays: Sequence[str] = (),
    rng: RngLike = None,
    progress: Progress | None = None,
) -> SyntheticScan:
    """Generate a scaffold, inject defects, build its site, scan it and place it.

    Parameters
    ----------
    n_bays, n_lifts : int
        Working bays along the façade and lifts (working levels).
    defects : sequence of str
        Names from ``scaffscan.synth.DEFECTS``, injected in turn at random places.
    scanner : {"tls", "slam"}
        Terrestrial stations or a mobile SLAM walk.
    noise : float, optional
        Range noise sigma in metres (default: the scanner's, 2 mm TLS, 15 mm SLAM).
    resolution_deg : float, optional
        TLS angular step or SLAM horizontal step, degrees (default: the scanner's).
    yaw_deg, tilt_deg, offset
        Where the delivered cloud sits: see :func:`scaffscan.synth.placement`.
    sheeted_bays : sequence of str
        Bay ids (``"B2"``) wrapped in opaque sheeting, so that no scanner position sees inside
        them (see :func:`scaffscan.synth.build_site`); the truth's ``metadata["sheeted_bays"]``
        lists them. An id the scaffold does not have raises ``InvalidInputError``.
    rng : seed or Generator
    """
    gen = np.random.default_rng(rng)
    unknown = [d for d in defects if d not in DEFECTS]
    if unknown:
        raise InvalidInputError(
            f"unknown defect {unknown[0]!r}; expected one of {', '.join(DEFECTS)}"
        )
    if scanner not in ("tls", "slam"):
        raise InvalidInputError(f"scanner must be 'tls' or 'slam'; got {scanner!r}")
    model = generate_scaffold(n_bays=n_bays, n_lifts=n_lifts, stair=stair, rng=gen)
    planned = replace(
        model.transformed(RigidTransform(translation=-design_origin(model))),
        source=ModelSource.DESIGN,
    )
    for name in defects:
        model = inject_defect(model, name, rng=gen)
    site = build_site(
        model, clutter=clutter, people=clutter, rng=gen, sheeted_bays=tuple(sheeted_bays)
    )
    opts: dict[str, Any] = {"rng": gen, "progress": progress}
    heads = None
    if noise is not None:
        opts["range_noise"] = check_positive(noise, name="noise", allow_zero=True)
    if scanner == "tls":
        if resolution_deg is not None:
            opts["angular_resolution_deg"] = resolution_deg
        heads = default_stations(site)
        cloud = scan_tls(site, stations=heads, **opts)
    else:
        if resolution_deg is not None:
            opts["horizontal_resolution_deg"] = resolution_deg
        cloud = scan_slam(site, **opts)
    transform = placement(yaw_deg=yaw_deg, tilt_deg=tilt_deg, offset=offset)
    cloud, truth = place(cloud, site.model, transform)
    meta = dict(truth.metadata)
    meta.update(
        scanner=scanner,
        placement={"matrix": transform.matrix.tolist(), "yaw_deg": yaw_deg, "tilt_deg": tilt_deg},
    )
    if heads is not None:  # row i: where the points with ``station`` i were scanned from
        meta["stations"] = transform.apply(heads).tolist()
    truth = ScaffoldModel(truth.components, truth.bays, source=ModelSource.TRUTH, metadata=meta)
    return SyntheticScan(cloud=cloud, truth=truth, design=planned)


def truth_path_for(cloud_path: str | os.PathLike[str]) -> Path:
    """``site.las`` -> ``site.truth.json`` beside it."""
    p = Path(cloud_path)
    stem = p.name[: -len(p.suffix)] if p.suffix else p.name
    return p.with_name(stem + ".truth.json")


def stations_path_for(cloud_path: str | os.PathLike[str]) -> Path:
    """``site.las`` -> ``site.stations.txt`` beside it (terrestrial scans)."""
    p = Path(cloud_path)
    stem = p.name[: -len(p.suffix)] if p.suffix else p.name
    return p.with_name(stem + ".stations.txt")


def synth(out: str | os.PathLike[str], **options: Any) -> tuple[SyntheticScan, Path, Path]:
    """:func:`simulate` with ``options`` and write the result to ``out`` and its truth beside it.

    The output format is checked before the (long) simulation starts.
    """
    cloud_format(out)
    scan = simulate(**options)
    cloud_path, truth_path = write_synthetic(scan, out)
    return scan, cloud_path, truth_path


def write_synthetic(scan: SyntheticScan, path: str | os.PathLike[str]) -> tuple[Path, Path]:
    """Write the cloud to ``path`` and its truth beside it; returns both paths. A terrestrial
    scan's stations go beside them too (:func:`stations_path_for`: x y z per line, row i the
    station of the points whose ``station`` is i), for ``scaffscan inspect --stations``."""
    fmt = cloud_format(path)
    out = Path(path)
    truth = truth_path_for(out)
    write_cloud(scan.cloud, out)
    report = Report(
        model=scan.truth, input=InputInfo(path=str(out), format=fmt, n_points=len(scan.cloud))
    )
    heads = scan.truth.metadata.get("stations")
    where = stations_path_for(out)
    try:
        write_report(report, truth)
        if heads:
            write_stations(heads, where)
    except BaseException:
        out.unlink(missing_ok=True)  # nothing half-written
        truth.unlink(missing_ok=True)
        raise
    return out, truth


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

    def to_dict(self) -> dict[str, Any]:
        return {
            "path": self.path,
            "format": self.format,
            "n_points": self.n_points,
            "bounds": self.bounds,
            "fields": self.fields,
            "density": {"median_spacing": self.spacing, "points_per_m3": self.points_per_m3},
        }


def describe_cloud(path: str | os.PathLike[str]) -> CloudSummary:
    """Read a cloud and summarise it: count, bounds, fields, density."""
    cloud = read_cloud(path)
    fmt = cloud_format(path)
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


# ------------------------------------------------------------------------------ inspection
UNITS = LENGTH_UNITS
"""Length units a cloud may arrive in, and their size in metres."""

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
    tol = _tolerances(tolerances, planned)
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
        extra["compliance"] = _comply(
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
    tol = _tolerances(tolerances, planned)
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
_RASTER = RASTER_SUFFIXES


def read_design(
    paths: str | os.PathLike[str] | Sequence[str | os.PathLike[str]],
    *,
    units: str | None = None,
    recover: bool = False,
) -> DesignResult:
    """Read a design into a ``ScaffoldModel`` (``source`` ``"design"``, the design frame).

    Parameters
    ----------
    paths : path or sequence of paths
        One sheet image (PNG, JPEG, TIFF, BMP) with the front, side and plan views, or up to
        three images of one view each; a DXF (2D views or a 3D model); an IFC; or a
        ``design.json`` written by ``scaffscan design`` (the report schema, ``source`` design).
    units : {"mm", "cm", "m", "in", "ft"}, optional
        For a DXF that does not declare its units.
    recover : bool
        Keep going past what cannot be read and list it in ``problems`` (strict by default: the
        first problem is an error naming the file).
    """

    # a design.json is a report (scaffscan.io, which the drawing readers cannot import)
    def design_json(
        path: str | os.PathLike[str], *, units: str | None, recover: bool
    ) -> DesignResult:
        report = read_report(path)
        if report.model.source is not ModelSource.DESIGN:
            raise InvalidInputError(
                f"{path}: a {report.model.source.value} model, not a design; pass a design.json "
                "written by scaffscan design"
            )
        return DesignResult(report.model)

    return read_design_file(paths, units=units, recover=recover, readers={".json": design_json})


def design(
    paths: str | os.PathLike[str] | Sequence[str | os.PathLike[str]],
    out: str | os.PathLike[str],
    *,
    units: str | None = None,
    recover: bool = False,
) -> tuple[DesignResult, Path]:
    """Read a design (see :func:`read_design`) and write it as ``out`` (design.json, the
    report schema with ``source`` ``"design"``); returns the result and the path."""
    target = Path(out)
    if target.is_dir():
        target = target / "design.json"
    result = read_design(paths, units=units, recover=recover)
    first = paths if isinstance(paths, str | os.PathLike) else next(iter(paths))
    info = InputInfo(path=str(first), format=Path(first).suffix.lower().lstrip("."), n_points=0)
    extra: dict[str, Any] = {"notes": list(result.problems)}
    write_report(Report(result.model, input=info, extra=extra), target)
    return result, target


@dataclass(frozen=True)
class PlannedDesign:
    """A design ready to check a scan against: the model (design frame, metres) and where it
    came from (``info``: path, format, n_components, units), recorded in the report."""

    model: ScaffoldModel
    info: Mapping[str, Any]


def read_designs(design: DesignInput, *, units: str | None = None) -> PlannedDesign:
    """Read the design(s) given to :func:`inspect` into one :class:`PlannedDesign`.

    Several files that are not all drawing images are several designs of one scaffold (a DXF
    and an IFC, say): each is aligned to the first, and designs that do not coincide are an
    error, not a guess.
    """
    if units is not None and units not in UNITS:
        raise InvalidInputError(
            f"unknown design units {units!r}; expected one of {', '.join(UNITS)}"
        )

    factor = 1.0 if units is None else UNITS[units]
    if isinstance(design, ScaffoldModel):
        model = design if factor == 1.0 else design.scaled(factor)
        info = {"path": None, "format": "model", "n_components": len(model), "units": units or "m"}
        return PlannedDesign(model, info)
    items = [design] if isinstance(design, str | os.PathLike) else list(design)
    if not items:
        raise InvalidInputError("no design given; pass a drawing, a DXF, an IFC or a design.json")
    raster = all(Path(p).suffix.lower() in _RASTER for p in items)
    groups = [items] if raster else [[p] for p in items]
    models = []
    for group in groups:
        suffix = Path(group[0]).suffix.lower()
        result = read_design(group, units=units if suffix == ".dxf" else None)
        model = result.model
        if factor != 1.0 and suffix != ".dxf":
            model = model.scaled(factor)
        models.append(model)
    first = models[0]
    for other, group in zip(models[1:], groups[1:], strict=True):
        fit = align_design(other, first, allow_mirror=False, inlier_distance=0.05)
        n_up = len(other.of_kind("upright"))
        if not fit or fit.n_inliers < n_up or len(other) != len(first):
            raise DesignMismatchError(
                f"{groups[0][0]} and {group[0]} are designs of different scaffolds "
                f"({len(first)} and {len(other)} components; "
                f"{fit.n_inliers} of {n_up} uprights coincide); give the design of this scaffold"
            )
    info = {
        "path": ", ".join(str(p) for p in items),
        "format": "drawings" if raster else Path(items[0]).suffix.lower().lstrip("."),
        "n_components": len(first),
        "units": units or "m",
    }
    return PlannedDesign(first, info)


def _tolerances(
    tolerances: ComplianceTolerances | Mapping[str, float] | None,
    planned: PlannedDesign | None,
) -> ComplianceTolerances | None:
    if planned is None:
        if tolerances:
            raise InvalidInputError(
                "compliance tolerances apply to a check against a design; pass --design too"
            )
        return None

    if tolerances is None:
        return ComplianceTolerances()
    if isinstance(tolerances, ComplianceTolerances):
        return tolerances
    return ComplianceTolerances.from_mapping(tolerances)


def _comply(
    planned: PlannedDesign,
    local: ScaffoldModel,
    scaffold: PointCloud,
    levelled: PointCloud,
    to_input: RigidTransform,
    ground_z: float,
    tolerances: ComplianceTolerances,
    stations: FloatArray | None = None,
) -> dict[str, Any]:
    """Align the design to the as-built scaffold (local frame), judge every designed component
    and return the report's ``compliance`` section in the input frame.

    The uprights are found in ``scaffold`` (the scaffold's points); the evidence for missing
    versus not observed comes from ``levelled``, every point of the levelled scan: the wall
    seen behind an empty place is what shows it empty.
    """

    where = planned.info.get("path") or "the design"
    positions = upright_positions(scaffold, ground_z=ground_z)
    fit = align_design(planned.model, local, uprights=positions, ground_z=ground_z)
    if isinstance(fit, AlignmentFailure):
        raise DesignMismatchError(f"{where}: {fit.message}")
    model = mirror_model(planned.model) if fit.mirrored else planned.model
    heads = None if stations is None else to_input.inverse().apply(stations)
    result: Compliance = check_compliance(
        model.transformed(fit.transform), local, levelled, tolerances=tolerances, stations=heads
    )
    section: dict[str, Any] = {"design": dict(planned.info)}
    if stations is not None:
        section["n_stations"] = len(stations)
    section.update(fit.to_dict())
    section["transform"] = (to_input @ fit.transform).matrix.tolist()
    section.update(result.transformed(to_input).to_dict())
    return section


# ------------------------------------------------------------------------------ the demo
@dataclass(frozen=True)
class DemoResult:
    """What ``scaffscan demo`` did and found."""

    cloud_path: Path
    truth_path: Path
    report_path: Path
    n_points: int
    points_per_class: dict[str, int]
    truth_counts: dict[str, int]
    n_bays: int
    n_lifts: int
    n_stair_bays: int
    round_trip_error: float
    evaluation: Evaluation
    inspect_seconds: float
    report: Report
    defects: tuple[dict[str, Any], ...] = ()
    design_path: Path | None = None


def demo(
    out_dir: str | os.PathLike[str],
    *,
    n_bays: int = 3,
    n_lifts: int = 2,
    defects: Sequence[str] = ("missing_guardrail",),
    rng: RngLike = 0,
    progress: Progress | None = None,
) -> DemoResult:
    """Simulate a site, scan it, write it, read it back, inspect it and score the inspection.

    The scan is delivered at site-grid coordinates with a random yaw, as a real one would be;
    reading it back checks that millimetres survive the trip. The inspection sees only the
    coordinates and the intensity, never the simulator's labels. ``defects`` are injected
    (default: one missing guardrail) so the safety findings have something to find, and the
    scaffold as designed (before the defects) is written as ``design.json`` and checked against
    the scan, so the design compliance has something to find too.
    """
    import time

    from scaffscan.model import SemanticClass

    gen = np.random.default_rng(rng)
    tick = progress or (lambda fraction: None)
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise InvalidInputError(f"{out}: exists and is not a folder; pass --out a folder")
    scan = simulate(
        n_bays=n_bays,
        n_lifts=n_lifts,
        defects=defects,
        scanner="tls",
        resolution_deg=0.12,
        yaw_deg=float(gen.uniform(0, 360)),
        offset=(835000.0, 817000.0, 35.0),
        rng=gen,
        progress=lambda f: tick(0.2 * f),
    )
    out.mkdir(parents=True, exist_ok=True)
    cloud_path, truth_path = write_synthetic(scan, out / "site.laz")
    back = read_cloud(cloud_path)
    tick(0.3)
    if len(back) != len(scan.cloud):
        raise InvalidInputError(
            f"{cloud_path}: wrote {len(scan.cloud)} points but read back {len(back)}"
        )
    err = float(np.abs(back.xyz - scan.cloud.xyz).max()) if len(back) else 0.0
    labels = back["label"]
    per_class = {c.name.lower(): int(np.count_nonzero(labels == c)) for c in SemanticClass}
    seen = points_per_component(back, scan.truth)
    blind = back.without_fields(*(k for k in ("label", "component") if k in back))
    design_path = out / "design.json"
    write_report(Report(scan.design), design_path)
    t0 = time.perf_counter()
    info = InputInfo(path=str(cloud_path), format="laz", n_points=len(back))
    report = inspect(
        blind,
        input=info,
        design=design_path,
        rng=gen,
        progress=lambda f: tick(0.3 + 0.7 * f),
    )
    seconds = time.perf_counter() - t0
    report_path = out / "report.json"
    write_report(report, report_path)
    return DemoResult(
        cloud_path=cloud_path,
        truth_path=truth_path,
        report_path=report_path,
        n_points=len(back),
        points_per_class=per_class,
        truth_counts=scan.truth.counts(),
        n_bays=n_bays,
        n_lifts=n_lifts,
        n_stair_bays=sum(1 for b in scan.truth.bays if b.stair is not None),
        round_trip_error=err,
        evaluation=evaluate(report.model, scan.truth, truth_points=seen),
        inspect_seconds=seconds,
        report=report,
        defects=tuple(scan.truth.metadata.get("defects", ())),
        design_path=design_path,
    )
