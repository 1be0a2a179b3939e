"""Designs: read them from any supported file, and check a scan's as-built model against one."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from scaffscan.cloud import PointCloud
from scaffscan.compliance import Compliance, ComplianceTolerances, check_compliance
from scaffscan.drawing import (
    RASTER_SUFFIXES,
    DesignResult,
    read_design_file,
)
from scaffscan.errors import DesignMismatchError, InvalidInputError
from scaffscan.geometry import RigidTransform
from scaffscan.io import (
    read_report,
    write_report,
)
from scaffscan.model import (
    InputInfo,
    ModelSource,
    Report,
    ScaffoldModel,
)
from scaffscan.pipeline._common import UNITS, DesignInput
from scaffscan.register import (
    AlignmentFailure,
    align_design,
    mirror_model,
    upright_positions,
)
from scaffscan.typing import FloatArray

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
    if not len(result.model):
        # never an empty design written as if it were one (every reader should have said so)
        raise InvalidInputError(
            f"{first}: no scaffold component could be read; nothing written. Check that the "
            "drawing shows the scaffold's views (docs/drawings.md)"
        )
    info = InputInfo(path=str(first), format=Path(first).suffix.lower().lstrip("."), n_points=0)
    extra: dict[str, Any] = {"notes": [*result.problems, *result.warnings]}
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


def design_tolerances(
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


def check_against_design(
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
