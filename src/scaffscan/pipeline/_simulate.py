"""Simulated scans with their truth: make them, and write them beside their truth and stations."""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from scaffscan._validate import check_positive
from scaffscan.cloud import PointCloud
from scaffscan.drawing import (
    design_origin,
)
from scaffscan.errors import InvalidInputError
from scaffscan.geometry import RigidTransform
from scaffscan.io import (
    cloud_format,
    write_cloud,
    write_report,
    write_stations,
)
from scaffscan.model import (
    InputInfo,
    ModelSource,
    Report,
    ScaffoldModel,
)
from scaffscan.pipeline._common import Progress, Scanner
from scaffscan.pipeline._stations import poses_path_for, write_poses
from scaffscan.synth import (
    DEFECTS,
    SCAN_PLANS,
    angled_plan_scaffold,
    angled_plan_stations,
    build_site,
    default_path,
    default_stations,
    generate_scaffold,
    inject_defect,
    l_plan_scaffold,
    l_plan_stations,
    o_plan_scaffold,
    place,
    placement,
    scan_slam,
    scan_tls,
    tower_plan_scaffold,
    tower_plan_stations,
    u_plan_scaffold,
)
from scaffscan.typing import ArrayLike, RngLike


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
    bay_length: float | Sequence[float] | None = None,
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
    scan_plan: str | None = None,
    plan: str = "straight",
    side_bays: int = 2,
    side_angle_deg: float = 45.0,
    rng: RngLike = None,
    progress: Progress | None = None,
) -> SyntheticScan:
    """Generate a scaffold, inject defects, build its site, scan it and place it.

    Parameters
    ----------
    n_bays, n_lifts : int
        Working bays along the façade and lifts (working levels).
    bay_length : float or sequence of float, optional
        Bay lengths, metres, one value or one per working bay (see
        :func:`scaffscan.synth.generate_scaffold`); default its 2.07 m.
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
    scan_plan : str, optional
        Where the terrestrial stations stand: a plan of ``scaffscan.synth.SCAN_PLANS``
        (``"front"``, ``"front+ends"``, ``"front+lifts"``, ``"front+ends+lifts"``: stations
        standing on every working lift, each blind in a cone below it; see
        :func:`scaffscan.synth.default_stations`). ``None``: the front stations and one on the
        top lift, as before plans existed (the same scene for the same seed).
    plan : {"straight", "L", "U", "O", "T", "A"}
        The scaffold's plan: one straight run along the façade, an L round the building's
        external corner (:func:`scaffscan.synth.l_plan_scaffold`: ``n_bays`` along the front,
        ``side_bays`` along the side face, no stair bay) or a U round both its corners
        (:func:`scaffscan.synth.u_plan_scaffold`: ``side_bays`` along each side face) or a
        closed plan round all four faces (:func:`scaffscan.synth.o_plan_scaffold`: a back run
        of ``n_bays`` too),
        scanned from stations that follow the building round
        (:func:`scaffscan.synth.l_plan_stations`; ``scan_plan`` must then be ``None``), or a
        run of ``n_bays`` and a free-standing tower beside it
        (:func:`scaffscan.synth.tower_plan_scaffold`, scanned from the run's stations and one
        on the tower's top deck: :func:`scaffscan.synth.tower_plan_stations`), or two runs
        at ``side_angle_deg`` to each other round an obtuse corner
        (:func:`scaffscan.synth.angled_plan_scaffold`, ``side_bays`` along the second face;
        stations beyond each run and on each top lift:
        :func:`scaffscan.synth.angled_plan_stations`).
    side_bays : int
        Bays of an L, U, O or angled plan's side runs.
    side_angle_deg : float
        An angled plan's angle between its runs, 30 to 60 degrees.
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
    if scan_plan is not None and (scanner != "tls" or scan_plan not in SCAN_PLANS):
        raise InvalidInputError(
            f"scan_plan must be one of {', '.join(SCAN_PLANS)} with the tls scanner; got "
            f"{scan_plan!r} with {scanner!r}"
        )
    if plan not in ("straight", "L", "U", "O", "T", "A"):
        raise InvalidInputError(f"plan must be 'straight', 'L', 'U', 'O', 'T' or 'A'; got {plan!r}")
    if plan != "straight" and (scanner != "tls" or scan_plan is not None):
        raise InvalidInputError(f"an {plan} plan is scanned with the tls scanner and no scan_plan")
    sizes: dict[str, Any] = {} if bay_length is None else {"bay_length": bay_length}
    one_length = bay_length is None or isinstance(bay_length, int | float)
    if plan in ("L", "U", "O", "T", "A") and not one_length:
        raise InvalidInputError(f"an {plan} plan takes one bay_length for every bay")
    if plan in ("L", "U", "O"):
        build = {"L": l_plan_scaffold, "U": u_plan_scaffold, "O": o_plan_scaffold}[plan]
        model = build(front_bays=n_bays, side_bays=side_bays, n_lifts=n_lifts, **sizes)
    elif plan == "T":
        model = tower_plan_scaffold(front_bays=n_bays, n_lifts=n_lifts, **sizes)
    elif plan == "A":
        model = angled_plan_scaffold(
            front_bays=n_bays,
            side_bays=side_bays,
            angle_deg=side_angle_deg,
            n_lifts=n_lifts,
            **sizes,
        )
    else:
        model = generate_scaffold(n_bays=n_bays, n_lifts=n_lifts, stair=stair, rng=gen, **sizes)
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
    heads = walk = None
    if noise is not None:
        opts["range_noise"] = check_positive(noise, name="noise", allow_zero=True)
    if scanner == "tls":
        if resolution_deg is not None:
            opts["angular_resolution_deg"] = resolution_deg
        if plan in ("L", "U", "O"):
            heads = l_plan_stations(site)
        elif plan == "T":
            heads = tower_plan_stations(site)
        elif plan == "A":
            heads = angled_plan_stations(site)
        elif scan_plan is None:
            heads = default_stations(site)
        else:  # a stream of its own: the plan leaves every other draw of the scene unchanged
            heads = default_stations(site, plan=scan_plan, rng=gen.spawn(1)[0])
        cloud = scan_tls(site, stations=heads, **opts)
    else:
        if resolution_deg is not None:
            opts["horizontal_resolution_deg"] = resolution_deg
        walk = default_path(site)
        cloud = scan_slam(site, path=walk, **opts)
    transform = placement(yaw_deg=yaw_deg, tilt_deg=tilt_deg, offset=offset)
    cloud, truth = place(cloud, site.model, transform)
    meta = dict(truth.metadata)
    meta.update(
        scanner=scanner,
        **({} if scan_plan is None else {"scan_plan": scan_plan}),
        **({} if plan == "straight" else {"plan_kind": plan}),
        placement={"matrix": transform.matrix.tolist(), "yaw_deg": yaw_deg, "tilt_deg": tilt_deg},
    )
    if heads is not None:  # row i: where the points with ``station`` i were scanned from
        meta["stations"] = transform.apply(heads).tolist()
    if walk is not None:  # the SLAM sensor's path (its waypoints), as its trajectory gives it
        meta["trajectory"] = transform.apply(walk).tolist()
    truth = ScaffoldModel(truth.components, truth.bays, source=ModelSource.TRUTH, metadata=meta)
    return SyntheticScan(cloud=cloud, truth=truth, design=planned)


def trajectory_path_for(cloud_path: str | os.PathLike[str]) -> Path:
    """``walk.laz`` -> ``walk.trajectory.txt`` beside it (SLAM scans, TUM format)."""
    p = Path(cloud_path)
    stem = p.name[: -len(p.suffix)] if p.suffix else p.name
    return p.with_name(stem + ".trajectory.txt")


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
    station of the points whose ``station`` is i), for ``scaffscan inspect --stations``, and
    into the file as a scanner's files carry them: an E57 file holds one scan a station in its
    scanner's frame, the pose's translation where the scanner stood; a LAS/LAZ file holds
    ``point_source_id`` (the station) per point and the poses file that ``scaffscan register``
    writes beside it (``NAME.poses.json``, :func:`scaffscan.pipeline.poses_path_for`). A SLAM
    scan's path goes beside it as a TUM trajectory (:func:`trajectory_path_for`: ``t x y z qx qy
    qz qw``, t the distance along the path at 1 m/s), for ``scaffscan inspect --trajectory``."""
    fmt = cloud_format(path)
    out = Path(path)
    truth = truth_path_for(out)
    heads = scan.truth.metadata.get("stations")
    cloud = scan.cloud
    tls = bool(heads) and "station" in cloud
    if tls and fmt in ("las", "laz"):
        cloud = cloud.with_fields(point_source_id=cloud["station"].astype(np.uint16))
    write_cloud(cloud, out, stations=heads if tls else None)
    report = Report(
        model=scan.truth, input=InputInfo(path=str(out), format=fmt, n_points=len(scan.cloud))
    )
    where = stations_path_for(out)
    poses = poses_path_for(out)
    track = trajectory_path_for(out)
    try:
        write_report(report, truth)
        if heads:
            write_stations(heads, where)
        if heads and tls and fmt in ("las", "laz"):
            write_poses(heads, poses)
        if scan.truth.metadata.get("trajectory"):
            _write_tum(scan.truth.metadata["trajectory"], track)
    except BaseException:
        out.unlink(missing_ok=True)  # nothing half-written
        truth.unlink(missing_ok=True)
        where.unlink(missing_ok=True)
        poses.unlink(missing_ok=True)
        track.unlink(missing_ok=True)
        raise
    return out, truth


def _write_tum(waypoints: ArrayLike, path: Path) -> None:
    """Waypoints (m, 3) as a TUM trajectory, time the distance along them (1 m/s), no turn."""
    xyz = np.asarray(waypoints, dtype=np.float64).reshape(-1, 3)
    t = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xyz, axis=0), axis=1))])
    lines = "".join(
        f"{a:.4f} {x:.4f} {y:.4f} {z:.4f} 0 0 0 1\n" for a, (x, y, z) in zip(t, xyz, strict=True)
    )
    tmp = path.with_name(f".{path.name}.tmp")
    try:
        tmp.write_text("# t x y z qx qy qz qw\n" + lines, encoding="utf-8")
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
