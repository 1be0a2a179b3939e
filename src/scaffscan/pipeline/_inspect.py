"""Inspection: extract a cloud's as-built model, check it against the rules and the
design."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from scaffscan._validate import as_points
from scaffscan.cloud import PointCloud
from scaffscan.compliance import ComplianceTolerances
from scaffscan.detect import (
    LEVEL_MODES,
    Levelled,
    LevelRecord,
    Surface,
    TubeFit,
    assign_roles,
    base_jacks,
    bays_behind_sheets,
    complete_bays,
    detect_base_plates,
    detect_bays,
    detect_platforms,
    detect_stairs,
    detect_toe_boards,
    detect_tubes,
    fill_lifts,
    fill_stairs,
    find_surfaces,
    frame_ground,
    ground_under,
    infer_stations,
    level_cloud,
    observe_bays,
    sheeting_components,
    stair_doubts,
    trim_to_foot,
)
from scaffscan.detect._bay_grid import BayGap, bay_gaps
from scaffscan.detect._runs import Run, find_runs, merge_runs
from scaffscan.detect._unplaced import UnplacedUprights, unplaced_uprights
from scaffscan.errors import DesignMismatchError, InvalidInputError
from scaffscan.geometry import RigidTransform, rotation_matrix
from scaffscan.model import (
    TUBE_KINDS,
    Bay,
    Component,
    ComponentKind,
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
from scaffscan.pipeline._safety import _check_safety
from scaffscan.pipeline._stations import StationSource
from scaffscan.rules import DEFAULT_PACK, RulePack, check_rules, load_rules
from scaffscan.typing import ArrayLike, FloatArray, RngLike

# ------------------------------------------------------------------------------ inspection
MIN_POINTS = 1000
"""Fewer points than this cannot show a scaffold; the report is empty and says why."""
MAX_JACK = 1.0
"""A base plate is looked for under an upright whose foot stands up to this high over the
ground under it (a base jack's reach on a slope or a step), metres; a foot higher up stands on
something else."""


def to_metres(cloud: PointCloud, units: str) -> PointCloud:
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
    stations: ArrayLike | StationSource | None = None,
    level: str = "auto",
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
    stations : array_like of shape (k, 3) or StationSource, optional
        Where the terrestrial scanner stood, in the cloud's frame and ``units``, row i the
        station of the points whose ``station`` field is i (see
        :func:`scaffscan.io.read_stations`), or those a file carries
        (:func:`scaffscan.pipeline.resolve_stations`); the report's ``metadata["stations"]``
        says where they came from (``"inferred"`` where not given: the detector then infers
        the stations that stood on a lift from the decks). A station standing on a lift is
        blind in a cone below it: the deck and toe-boards across that disc are found whole,
        the disc recorded as unseen (``attrs["unseen"]``; see
        :func:`scaffscan.detect.detect_platforms`). With a design, a tube's place no station's
        beam reached is ``not_observed``, not ``missing``
        (see docs/compliance.md).
    level : {"auto", "input", "structure"}
        Which vertical the scan is levelled on (see :func:`scaffscan.detect.level_cloud`):
        the input's own z (scanners and SLAM maps carry gravity), the structure's, or ``auto``
        (the input's unless the structure and the ground agree with each other and disagree
        with it). The report's ``frame.level`` records the choice, the angles and why, the
        ground's slope and each upright's base jack.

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
    check_level(level)
    pack = None if rules is None else rules if isinstance(rules, RulePack) else load_rules(rules)
    planned = _planned_design(design, design_units)
    tol = design_tolerances(tolerances, planned)
    tick = progress or (lambda fraction: None)
    cloud = to_metres(cloud, units)
    source = _station_source(stations, cloud)
    heads = _station_heads(source.positions, units)
    _check_scale(cloud, label)
    if len(cloud) < MIN_POINTS:
        return _too_few_points(cloud, label, input, pack, planned)

    ex, lev, scaffold = _extract(cloud, label, units, source, heads, level, rng, tick)
    findings, extra = _assess(ex, label, pack)
    if planned is not None and tol is not None:
        extra["compliance"] = check_against_design(
            planned, ex.local, scaffold, lev.cloud, lev.to_input, lev.ground_z, tol, heads
        )
    return Report(ex.local.transformed(ex.to_input), findings=findings, input=input, extra=extra)


@dataclass(frozen=True, eq=False)
class Extracted:
    """What the detectors made of one cloud, in its levelled frame, before the rules: all an
    inspection's report is built from (:func:`_assess`), and what a tile of a tiled inspection
    sends back (small: no points)."""

    local: ScaffoldModel
    """The as-built model in the levelled frame (its metadata as the report's)."""
    to_input: RigidTransform
    """The levelled frame to the input's."""
    ground_z: float
    """The ground level in the levelled frame."""
    wall_y: float | None
    """The wall's face (y) in the levelled frame, where a wall was seen."""
    tube_rms: FloatArray
    """The fit residual of every tube fitted (the scan's noise), metres."""
    runs: tuple[Run, ...]
    """The runs, where the scaffold has more than one."""
    source_notes: tuple[str, ...]
    """What the stations' source says."""
    grid_notes: tuple[str, ...]
    """What the bay grid says about bays placed where sheeting hid their uprights."""
    placed: tuple[str, ...]
    """The ids of those bays."""
    doubts: tuple[dict[str, Any], ...]
    """Places with points like a stair's but too few to report one."""
    unplaced: UnplacedUprights
    """Uprights seen outside every bay (levelled frame)."""
    level: LevelRecord | None
    """Which vertical the cloud was levelled on."""
    jacks: tuple[dict[str, Any], ...]
    """The report's ``frame.level.base_jacks`` records."""
    vertical: FloatArray | None = None
    """Gravity in the levelled frame, where the detectors worked in a frame turned onto a
    leaning scaffold's uprights (``None``: the frame's z)."""
    frame_to_input: RigidTransform | None = None
    """The gravity-levelled frame to the input's, the report's ``frame.local_to_input``
    (``None``: ``to_input``)."""


def _extract(
    cloud: PointCloud,
    label: str,
    units: str,
    source: StationSource,
    heads: FloatArray | None,
    level: str,
    rng: RngLike,
    tick: Progress,
) -> tuple[Extracted, Levelled, PointCloud]:
    """Level the cloud, detect the scaffold; the extraction, the levelled scan and its
    scaffold points (what the design check needs beside it)."""
    lev = level_cloud(cloud, rng=rng, reference=level)
    det = _detection_frame(cloud, lev, rng)
    tick(0.3)
    scaffold, surfaces, on_sheets = _scaffold_points(det)
    wall_y = 0.0 if det.masks["wall"].any() else None
    local_heads = None if heads is None else det.to_input.inverse().apply(heads)
    found = _detect(scaffold, det, wall_y, rng, tick, surfaces, on_sheets, local_heads)
    unplaced = unplaced_uprights(
        det.cloud.xyz, found.bays, above_ground=~det.masks["ground"], wall_y=wall_y
    )
    found, jacks = _with_jacks(found, det)
    local = ScaffoldModel(
        components=(*found.members, *found.parts),
        bays=found.bays,
        source=ModelSource.AS_BUILT,
        metadata={
            "n_tubes_fitted": len(found.tubes),
            "units": units,
            "stations": {
                **source.to_dict(),
                "positions": None if heads is None else np.round(heads, 4).tolist(),
            },
            **({"runs": found.by_run} if found.by_run else {}),
            **({"placed_bays": list(found.placed)} if found.placed else {}),
            **(
                {
                    "stair_doubts": [
                        {k: int(v) if k != "bay" else v for k, v in d.items()} for d in found.doubts
                    ]
                }
                if found.doubts
                else {}
            ),
        },
    )
    ex = Extracted(
        local=local,
        to_input=det.to_input,
        ground_z=det.ground_z,
        wall_y=wall_y,
        tube_rms=np.array([t.rms for t in found.tubes], dtype=np.float64),
        runs=found.runs,
        source_notes=tuple(source.notes),
        grid_notes=found.grid_notes,
        placed=found.placed,
        doubts=found.doubts,
        unplaced=unplaced,
        level=lev.level,
        jacks=tuple(jacks),
        # gravity (the vertical levelled on) in the detection frame: what plumb and slope are
        # measured against where the detectors worked in the structure's frame
        vertical=det.to_input.rotation.T @ (lev.to_input.rotation @ np.array([0.0, 0.0, 1.0])),
        frame_to_input=lev.to_input,
    )
    return ex, det, scaffold


def _assess(
    ex: Extracted, label: str, pack: RulePack | None
) -> tuple[tuple[Finding, ...], dict[str, Any]]:
    """The findings and the report's ``notes``, ``frame``, ``rules`` and ``status`` of an
    extraction."""
    local = ex.local
    members = [c for c in local.components if c.kind in TUBE_KINDS]
    parts = tuple(c for c in local.components if c.kind not in TUBE_KINDS)
    found = _Found([], members, local.bays, parts, ex.grid_notes, ex.placed, ex.doubts)
    by_run: dict[str, list[str]] | None = local.metadata.get("runs")
    notes = [*ex.source_notes, *_extraction_notes(label, found), *_doubt_notes(label, found)]
    notes += _unplaced_notes(label, ex.unplaced, ex.to_input)
    gaps = _gaps(local.bays, by_run)
    notes += _gap_notes(label, gaps, ex.to_input)
    extra: dict[str, Any] = {
        "notes": notes,
        "frame": {"local_to_input": (ex.frame_to_input or ex.to_input).matrix.tolist()},
    }
    if ex.level is not None:
        extra["frame"]["level"] = {**ex.level.to_dict(), "base_jacks": list(ex.jacks)}
        if ex.level.reference != "input":
            notes.append(
                f"{label}: the cloud was not levelled (its z is {ex.level.correction_deg:.1f}° "
                f"off the scaffold's and the ground's vertical); levelled on the "
                f"{ex.level.reference}: {ex.level.why}"
            )
    findings: tuple[Finding, ...] = ()
    if pack is not None:
        findings, used, status = _check_safety(
            local,
            pack,
            ex.ground_z,
            ex.to_input,
            ex.wall_y,
            ex.tube_rms,
            ex.runs,
            ex.vertical,
            unmodelled=ex.unplaced.xy,
        )
        sheets = [c.id for c in parts if c.kind == "sheeting"]
        if sheets:  # what nothing was judged behind: never an empty "safe"
            status["judged"]["hidden_by"] = sheets
        if len(ex.unplaced):  # a part of the scaffold not modelled: never "safe" for the whole
            status["judged"]["unmodelled_uprights"] = len(ex.unplaced)
        if gaps:  # a place between two bays no bay holds: nothing judged there
            status["judged"]["bay_gaps"] = len(gaps)
        extra.update(rules=used, status=status)
    return findings, extra


# ------------------------------------------------------------------------------ inspect's steps
def _detection_frame(cloud: PointCloud, lev: Levelled, rng: RngLike) -> Levelled:
    """The frame the detectors work in: ``lev``, but where the scaffold leans as a whole on a
    levelled cloud (``leaning_structure``, the input's vertical kept), ``lev`` turned so the
    uprights' common direction is +z (about the horizontal axis across it and the vertical,
    through the origin; the masks, the wall's among them, are ``lev``'s). The detectors find a
    system scaffold's members on a grid of plumb uprights and level lifts; in a frame leaning
    3° its top lift stands 0.35 m off its feet in plan, and its members there were left out.
    Turned, the scaffold is plumb on ground sloping by the lean (as on a sloped site); the
    rules measure it there, its plumb, lean and decks' slope against gravity (the input's
    vertical in that frame), its guardrails and toe-boards from its own decks."""
    rec = lev.level
    if rec is None or rec.situation != "leaning_structure" or rec.reference != "input":
        return lev
    z = np.array([0.0, 0.0, 1.0])
    on_structure = level_cloud(cloud, rng=rng, reference="structure")
    up = lev.to_input.rotation.T @ (on_structure.to_input.rotation @ z)
    axis = np.cross(up, z)
    if float(np.linalg.norm(axis)) < 1e-9:
        return lev
    turn = RigidTransform(
        rotation=rotation_matrix(axis, float(np.degrees(np.arccos(np.clip(up @ z, -1.0, 1.0)))))
    )
    plane = lev.ground_plane
    if plane is not None:
        n = turn.rotation @ np.asarray(plane[:3], dtype=np.float64)
        plane = (float(n[0]), float(n[1]), float(n[2]), float(plane[3]))
    return replace(
        lev,
        cloud=lev.cloud.with_xyz(turn.apply(lev.cloud.xyz)),
        to_input=lev.to_input @ turn.inverse(),
        ground_plane=plane,
    )


def check_level(level: str) -> None:
    """Refuse a ``level`` that is not one of :data:`scaffscan.detect.LEVEL_MODES`."""
    if level not in LEVEL_MODES:
        raise InvalidInputError(
            f"--level must be one of {', '.join(LEVEL_MODES)}; got {level!r} (auto: the input's "
            "vertical unless the scaffold and the ground agree it is tilted)"
        )


def _planned_design(
    design: DesignInput | PlannedDesign | None, design_units: str | None
) -> PlannedDesign | None:
    """The design to check against, read (and checked to agree) unless already read."""
    if design is None or isinstance(design, PlannedDesign):
        return design
    return read_designs(design, units=design_units)


def _station_source(stations: ArrayLike | StationSource | None, cloud: PointCloud) -> StationSource:
    """The stations as a :class:`StationSource`: given as an array, or none (inferred from a
    ``station`` field where the cloud has one)."""
    if isinstance(stations, StationSource):
        return stations
    if stations is not None:
        return StationSource(as_points(stations, min_count=1, name="stations"), "given")
    return StationSource(None, "inferred" if "station" in cloud else "none")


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


def _scaffold_points(lev: Levelled) -> tuple[PointCloud, list[Surface], np.ndarray]:
    """The levelled cloud's scaffold points, less sheeting and hoarding (no scaffold there);
    those surfaces (their ``points`` index the scaffold part of ``lev.cloud``); and which
    points of ``lev.cloud`` lie on them (n,)."""
    keep = lev.masks["scaffold"].copy()
    part = lev.cloud.select(keep)
    surfaces = find_surfaces(part)
    on = np.zeros(len(part), dtype=bool)
    for sf in surfaces:
        on[sf.points] = True
    on_sheets = np.zeros(len(keep), dtype=bool)
    on_sheets[np.flatnonzero(keep)[on]] = True
    keep[keep] = ~on
    return lev.cloud.select(keep), surfaces, on_sheets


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
    """Base plates, platforms, toe-boards, stairs and sheeting, in that order."""
    grid_notes: tuple[str, ...] = ()
    """What the report says about bays placed where sheeting hid their uprights."""
    placed: tuple[str, ...] = ()
    """The ids of those bays."""
    doubts: tuple[dict[str, Any], ...] = ()
    """Places with points like a stair's but too few to report one (``stair_doubts``)."""
    runs: tuple[Run, ...] = ()
    """The runs, where the scaffold has more than one (each detected in its own frame)."""
    by_run: dict[str, list[str]] | None = None
    """The bay ids of each run (``{"1": ["B1", ...], ...}``), where there are several."""


def _detect(
    scaffold: PointCloud,
    lev: Levelled,
    wall_y: float | None,
    rng: RngLike,
    tick: Progress,
    surfaces: list[Surface] | None = None,
    on_sheets: np.ndarray | None = None,
    heads: FloatArray | None = None,
) -> _Found:
    """Tubes and their roles, bays (the whole grid, where sheeting hides uprights), platforms,
    toe-boards, base plates, stairs and sheeting; ``heads`` (k, 3), the stations in the levelled
    frame, tell the decks' blind spots (without them, those of the stations that stood on a
    lift are inferred from a ``station`` field)."""
    tubes = detect_tubes(scaffold, stations=heads, rng=rng)
    tick(0.6)
    wall = lev.cloud.xyz[lev.masks["wall"]][::_WALL_SAMPLE]
    runs = find_runs(tubes, wall=wall, wall_y=wall_y)
    if len(runs) <= 1:
        return _detect_run(scaffold, lev, tubes, wall_y, rng, tick, surfaces, on_sheets, heads)
    found: list[_Found] = []
    for run in runs:
        sc, lv, tb, hd, sh = _in_run(run, scaffold, lev, tubes, heads, on_sheets)
        sf = [
            replace(x, outline=run.to_run.apply(x.outline), normal=run.to_run.rotation @ x.normal)
            for x in surfaces or []
        ]
        f = _detect_run(sc, lv, tb, run.wall, rng, tick, sf, sh, hd)
        found.append(f)
    comps, bays, by_run = merge_runs(
        [(r, [*f.members, *f.parts], f.bays) for r, f in zip(runs, found, strict=True)]
    )
    # each run's bay ids, as merge_runs renumbered them (run by run, in order)
    renamed = [
        dict(zip((b.id for b in f.bays), by_run[str(r.id)], strict=True))
        for r, f in zip(runs, found, strict=True)
    ]
    members = [c for c in comps if c.kind in TUBE_KINDS]
    parts = sorted(
        (c for c in comps if c.kind not in TUBE_KINDS), key=lambda c: _PART_ORDER.get(c.kind, 9)
    )
    return _Found(
        tubes,
        members,
        tuple(bays),
        tuple(parts),
        tuple(n for f in found for n in f.grid_notes),
        tuple(renamed[i].get(p, p) for i, f in enumerate(found) for p in f.placed),
        tuple(
            {**d, "bay": renamed[i].get(d["bay"], d["bay"])}
            for i, f in enumerate(found)
            for d in f.doubts
        ),
        runs=tuple(runs),
        by_run=by_run,
    )


_WALL_SAMPLE = 10
"""Every so many wall-mask points are looked at for each run's wall."""
_PART_ORDER = {
    ComponentKind.BASE_PLATE: 0,
    ComponentKind.PLATFORM: 1,
    ComponentKind.TOE_BOARD: 2,
    ComponentKind.STAIR: 3,
}
"""The order of the parts in a model of several runs: base plates, platforms, toe-boards, stairs,
then sheeting, as one run's."""


_RUN_REACH = (1.0, 0.6, 2.0)
"""A run is detected from the points within this of its upright lines' rectangle: along it,
behind its inner line, beyond its outer line (its guardrails, toe-boards, rakers' feet), m."""


def _near_run(run: Run, xyz: FloatArray) -> np.ndarray:
    """Which points (n,) of ``xyz`` (in the run's frame) lie near the run (``_RUN_REACH``)."""
    along, inner, outer = _RUN_REACH
    x, y = xyz[:, 0], xyz[:, 1]
    out: np.ndarray = (
        (x >= run.span[0] - along)
        & (x <= run.span[1] + along)
        & (y >= run.lines[0] - inner)
        & (y <= run.lines[1] + outer)
    )
    return out


def _in_run(
    run: Run,
    scaffold: PointCloud,
    lev: Levelled,
    tubes: list[TubeFit],
    heads: FloatArray | None,
    on_sheets: np.ndarray | None,
) -> tuple[PointCloud, Levelled, list[TubeFit], FloatArray | None, np.ndarray | None]:
    """The run's part of the scaffold cloud and of the levelled scan, its tubes (their points
    re-indexed, those outside left out), the stations and the sheets' points, in its frame."""
    t = run.to_run
    sxyz = t.apply(scaffold.xyz)
    keep = _near_run(run, sxyz)
    index = np.full(len(sxyz), -1, dtype=np.int64)
    index[keep] = np.arange(int(keep.sum()))
    sc = scaffold.select(keep).with_xyz(sxyz[keep])
    lxyz = t.apply(lev.cloud.xyz)
    lkeep = _near_run(run, lxyz)
    lv = replace(
        lev,
        cloud=lev.cloud.select(lkeep).with_xyz(lxyz[lkeep]),
        masks={k: m[lkeep] for k, m in lev.masks.items()},
    )
    tb = []
    for i in run.tubes:
        moved = index[tubes[i].point_index]
        tb.append(
            replace(tubes[i], tube=tubes[i].tube.transformed(t), point_index=moved[moved >= 0])
        )
    sheets = None if on_sheets is None else on_sheets[lkeep]
    return sc, lv, tb, None if heads is None else t.apply(heads), sheets


def _detect_run(
    scaffold: PointCloud,
    lev: Levelled,
    tubes: list[TubeFit],
    wall_y: float | None,
    rng: RngLike,
    tick: Progress,
    surfaces: list[Surface] | None = None,
    on_sheets: np.ndarray | None = None,
    heads: FloatArray | None = None,
) -> _Found:
    """Roles, bays, platforms, toe-boards, base plates, stairs and sheeting of one straight run
    from its tubes, in its frame (x along it, +y away from the wall at ``wall_y``)."""
    # the frame's ground: where its jacks are shortest (the ground under it may slope or step)
    base = frame_ground(lev, [t.tube for t in tubes])
    members = assign_roles(tubes, ground_z=base, cloud=scaffold)
    sheets = sheeting_components(surfaces or [], members)
    bays, members = detect_bays(members, ground_z=base)
    grid = complete_bays(bays, members, sheets=sheets, cloud=scaffold.xyz)
    bays, members = grid.bays, grid.components
    grid_notes, placed = grid.notes, grid.placed
    if not bays and sheets:  # all sheeting: the bays stand behind it, none judged
        behind = bays_behind_sheets(
            sheets,
            ground_z=lev.ground_z,
            wall_y=wall_y,
            ground_xy=lev.cloud.xyz[lev.masks["ground"], :2],
        )
        bays, grid_notes, placed = behind.bays, behind.notes, behind.placed
    if heads is None:
        inferred = infer_stations(scaffold, bays)
        heads = inferred if len(inferred) else None

    platforms = detect_platforms(
        scaffold, bays=bays, wall_y=wall_y, ground_z=base, stations=heads, rng=rng
    )
    bays = fill_lifts(bays, platforms)
    toe_boards = detect_toe_boards(scaffold, platforms, bays=bays, wall_y=wall_y, stations=heads)
    tick(0.85)
    uprights = [c for c in members if c.kind == "upright"]
    # each plate on the ground under its upright: sloped or stepped ground, jacks of any length
    base_plates = detect_base_plates(
        lev.cloud,
        uprights,
        ground_z=lev.ground_z,
        ground_at=lambda xy: ground_under(lev, xy)[0],
        max_foot_height=MAX_JACK,
    )
    stairs = detect_stairs(
        scaffold, bays=bays, platforms=platforms, uprights=uprights, ground_z=base
    )
    doubts = stair_doubts(scaffold, bays=bays, platforms=platforms, ground_z=base)
    bays = fill_stairs(bays, stairs)
    # a sheet's own points show nothing of the frame behind it
    seen = lev.cloud if on_sheets is None or not on_sheets.any() else lev.cloud.select(~on_sheets)
    bays = observe_bays(seen, bays)
    tick(1.0)
    return _Found(
        tubes,
        members,
        bays,
        (*base_plates, *platforms, *toe_boards, *stairs, *sheets),
        grid_notes,
        placed,
        tuple(doubts),
    )


def _doubt_notes(label: str, found: _Found) -> list[str]:
    """A note per place where points like a stair's were too few to report one."""
    return [
        f"{label}: bay {d['bay']} lift {d['lift']}: {d['n_points']} points fall like a stair's "
        f"({d['n_treads_seen']} of {d['n_steps']} treads made out), too few to report a stair; "
        "whether a stair is there is not observed"
        for d in found.doubts
    ]


def _with_jacks(found: _Found, lev: Levelled) -> tuple[_Found, list[dict[str, Any]]]:
    """The uprights with ``attrs["jack_extension"]`` (metres, from the ground under each foot
    seen; a tube fitted down its jack's stem cut back to the foot) and the report's
    ``frame.level.base_jacks`` records (the feet seen: a tube's low end is no foot)."""
    ups = [c for c in found.members if c.kind == "upright"]
    jacks = {j.upright: j for j in base_jacks(lev, ups) if j.measured}
    members = [
        replace(
            trim_to_foot(c, jacks[c.id]),
            attrs={**c.attrs, "jack_extension": round(jacks[c.id].extension, 4)},
        )
        if c.id in jacks
        else c
        for c in found.members
    ]
    return replace(found, members=members), [j.to_dict() for j in jacks.values()]


def _extraction_notes(label: str, found: _Found) -> list[str]:
    """What the report must say when no scaffold, or no bay, came out of the scan, and where
    sheeting hid part of it."""
    sheets = [c for c in found.parts if c.kind == "sheeting"]
    hide = ""
    if sheets:
        area = sum(
            float(c.attrs.get("width", 0.0)) * float(c.attrs.get("height", 0.0)) for c in sheets
        )
        hide = (
            f"; sheeting ({', '.join(c.id for c in sheets)}, {area:.1f} m2) hides what stands "
            "behind it: nothing there is judged; inspect it in person"
        )
    if not any(c.kind == "upright" for c in found.members) and not found.placed:
        return [
            f"{label}: no upright found, so no scaffold was extracted; if the cloud is in feet "
            f"or inches, pass --units ft or --units in{hide}"
        ]
    if not found.bays:
        return [
            f"{label}: {len(found.members)} tubes found but no bay (four uprights joined by "
            f"ledgers and transoms), so nothing can be checked bay by bay{hide}"
        ]
    notes = [f"{label}: {n}" for n in found.grid_notes]
    if sheets:
        notes.append(f"{label}: {len(sheets)} sheet(s) found{hide}")
    return notes


def _gaps(bays: Sequence[Bay], by_run: dict[str, list[str]] | None) -> list[BayGap]:
    """The gaps between consecutive bays of each run (see :func:`bay_gaps`)."""
    runs = list(by_run.values()) if by_run else [[b.id for b in bays]]
    of = {b.id: b for b in bays}
    return [g for ids in runs for g in bay_gaps([of[i] for i in ids if i in of])]


def _gap_notes(label: str, gaps: Sequence[BayGap], to_input: RigidTransform) -> list[str]:
    """One note per gap between two bays: where, how long, and that nothing there is judged."""
    out = []
    for g in gaps:
        x, y = to_input.apply(np.r_[g.centre, 0.0][None, :])[0, :2]
        out.append(
            f"{label}: no bay was modelled between bays {g.before} and {g.after}, a gap of "
            f"{g.length:.2f} m along the run centred at plan x {x:.2f} m, y {y:.2f} m (the input "
            "frame): a bay whose members the scan did not show well enough, or two scaffolds "
            "apart; it is not observed and nothing there is judged; inspect it in person"
        )
    return out


def _unplaced_notes(label: str, unplaced: UnplacedUprights, to_input: RigidTransform) -> list[str]:
    """The note saying where uprights stand that no bay holds (none where there are none)."""
    if not len(unplaced):
        return []
    xy = to_input.apply(np.c_[unplaced.xy, np.zeros(len(unplaced))])[:, :2]
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    turn = ""
    if unplaced.direction_deg is not None:
        turn = (
            f"; they run at {unplaced.direction_deg:.0f}° to the modelled run (0° along it, "
            "from the directions of the links between them)"
        )
    return [
        f"{label}: {len(unplaced)} upright(s) seen outside every bay, in plan x "
        f"{lo[0]:.2f}..{hi[0]:.2f} m, y {lo[1]:.2f}..{hi[1]:.2f} m (the input frame): a part of "
        f"the scaffold (a bay the grid missed, another run round a corner, or a tower) was not "
        f"modelled, so it is not "
        f"observed and nothing there is judged{turn}; inspect it in person"
    ]
