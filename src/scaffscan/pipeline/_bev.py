"""The bird's-eye monitor: units of a scan judged from its bird's-eye view (``scaffscan bev``),
and the same on a growing map, once a second (``scaffscan watch``)."""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from scaffscan.bev import (
    BevAccumulator,
    BevImage,
    BevParams,
    TrainResult,
    Unit,
    UnitClassifier,
    UnitStatus,
    classifier_disagreements,
    classify_units,
    detect_units,
    draw_bev,
    is_bag,
    judge_units,
    latest_snapshot,
    read_bag_clouds,
    train_unit_classifier,
    units_from_bays,
    write_atomic,
    write_png,
)
from scaffscan.cloud import PointCloud
from scaffscan.errors import InvalidInputError
from scaffscan.geometry import RigidTransform
from scaffscan.io import cloud_format, read_cloud
from scaffscan.model import InputInfo, Report
from scaffscan.pipeline._common import UNITS, Progress
from scaffscan.pipeline._inspect import MIN_POINTS, inspect
from scaffscan.rules import DEFAULT_PACK
from scaffscan.typing import FloatArray, RngLike

__all__ = [
    "BEV_SCHEMA",
    "BevResult",
    "LiveMap",
    "WatchUpdate",
    "bev",
    "bev_file",
    "train_bev",
    "watch",
    "write_bev",
]

BEV_SCHEMA = "scaffscan.bev/1"
"""The ``schema`` of units.json."""


@dataclass(frozen=True)
class BevResult:
    """A scan's bird's-eye view and its units.

    ``image`` is in the raster frame (the levelled frame where the inspection ran, else the
    input's); ``image.grid.to_input`` takes it to the input frame, in which ``to_dict`` writes
    the units' ``x`` and ``y``. ``disagreements`` lists the units whose bird's-eye verdict and
    inspection verdict are both decided and differ; ``classifier_disagreements`` those whose
    geometric and classifier verdicts differ (where the classifier ran).
    """

    image: BevImage
    units: tuple[Unit, ...]
    params: BevParams
    inspected: bool = False
    disagreements: tuple[dict[str, Any], ...] = ()
    notes: tuple[str, ...] = ()
    extra: dict[str, Any] = field(default_factory=dict)
    classified: bool = False
    classifier_disagreements: tuple[dict[str, Any], ...] = ()

    def summary(self) -> dict[str, int]:
        return {s.value: sum(1 for u in self.units if u.status is s) for s in UnitStatus}

    def units_dicts(self) -> list[dict[str, Any]]:
        t = self.image.grid.to_input
        return [u.to_dict(t, z=self.image.z0) for u in self.units]

    def to_dict(self) -> dict[str, Any]:
        g = self.image.grid
        return {
            "schema": BEV_SCHEMA,
            "units": self.units_dicts(),
            "summary": self.summary(),
            "disagreements": list(self.disagreements),
            "classifier_disagreements": list(self.classifier_disagreements),
            "inspected": self.inspected,
            "classified": self.classified,
            "n_points": self.image.n_points,
            "grid": {
                "x0": g.x0,
                "y1": g.y1,
                "resolution": g.resolution,
                "shape": list(g.shape),
                "z0": self.image.z0,
                "slice_height": self.image.slice_height,
                "raster_to_input": g.to_input.matrix.tolist(),
            },
            "params": asdict(self.params),
            "notes": list(self.notes),
            **self.extra,
        }


def _inspection_of(report: Report) -> dict[str, tuple[str, tuple[str, ...]]]:
    """Each inspected bay's status and the codes of the findings that decided it."""
    status = report.extra.get("status", {})
    out = {}
    for b in status.get("bays", []):
        codes = sorted({report.findings[i].defect for i in b.get("findings", [])})
        out[b["bay"]] = (b["status"], tuple(codes))
    return out


def _with_inspection(
    units: tuple[Unit, ...], report: Report
) -> tuple[tuple[Unit, ...], tuple[dict[str, Any], ...]]:
    from dataclasses import replace

    verdicts = _inspection_of(report)
    out, disagree = [], []
    for u in units:
        if u.bay not in verdicts:
            out.append(u)
            continue
        st, codes = verdicts[u.bay]
        u = replace(u, inspection_status=st, inspection_findings=codes)
        out.append(u)
        decided = {UnitStatus.SAFE.value, UnitStatus.UNSAFE.value}
        bev_st = None if u.status is None else u.status.value
        if bev_st in decided and st in decided and bev_st != st:
            disagree.append(
                {
                    "unit": u.id,
                    "bay": u.bay,
                    "bev": bev_st,
                    "inspection": st,
                    "inspection_findings": list(codes),
                    "note": "the bird's-eye view judges decks and stairs only; the inspection "
                    "also judges rails, toe-boards, braces, plumb and bay sizes"
                    if u.status is UnitStatus.SAFE
                    else "the bird's-eye view sees no deck nor stair where the inspection "
                    "raised no finding: check the unit",
                }
            )
    return tuple(out), tuple(disagree)


def bev(
    cloud: PointCloud,
    *,
    inspect_scan: bool = True,
    units: str = "m",
    rules: str | None = DEFAULT_PACK,
    params: BevParams | None = None,
    input: InputInfo | None = None,
    rng: RngLike = 0,
    classify: bool = True,
    classifier: UnitClassifier | None = None,
    progress: Progress | None = None,
) -> BevResult:
    """The bird's-eye view of a scan and its units, judged safe, unsafe or not observed.

    Parameters
    ----------
    cloud : PointCloud
        The scan, in ``units``.
    inspect_scan : bool
        Run the geometric inspection first (see :func:`inspect`): units are then its as-built
        bays, the raster is drawn in its levelled frame, and each unit carries the
        inspection's verdict. Where it finds no bay (a partial map), or with ``False``, units
        are found on the raster (:func:`scaffscan.bev.detect_units`) and the cloud's z must
        be up (a SLAM map is).
    rules : str or None
        The inspection's rule pack.
    params : BevParams, optional
    classify : bool
        Run the learned stage on the judged units (:func:`scaffscan.bev.classify_units`:
        the classifier can make a unit less safe, never safer).
    classifier : UnitClassifier, optional
        Default: the shipped network.

    Returns
    -------
    BevResult
    """
    p = params or BevParams()
    if units not in UNITS:
        raise InvalidInputError(f"unknown units {units!r}; expected one of {', '.join(UNITS)}")
    xyz = cloud.xyz * UNITS[units]
    notes: list[str] = []
    tick = progress or (lambda fraction: None)
    report: Report | None = None
    to_input = RigidTransform.identity()
    if inspect_scan and len(cloud) >= MIN_POINTS:
        report = inspect(
            PointCloud(xyz), input=input, rules=rules, rng=rng, progress=lambda f: tick(0.8 * f)
        )
        to_input = RigidTransform.from_matrix(report.extra["frame"]["local_to_input"])
        notes.extend(report.extra.get("notes", []))
    local = to_input.inverse().apply(xyz) if report is not None else xyz
    image = BevAccumulator(params=p, to_input=to_input).add(local).image()
    tick(0.9)
    found: tuple[Unit, ...] = ()
    if report is not None and report.model.bays:
        found = units_from_bays(report.model.bays, to_raster=to_input.inverse())
    if not found:
        if report is not None:
            notes.append("the inspection found no bay: units were found on the bird's-eye image")
        found = detect_units(image, params=p)
    judged = judge_units(image, found, params=p)
    between: tuple[dict[str, Any], ...] = ()
    if classify:
        judged = classify_units(image, judged, classifier=classifier, params=p)
        between = classifier_disagreements(judged)
    disagreements: tuple[dict[str, Any], ...] = ()
    if report is not None:
        judged, disagreements = _with_inspection(judged, report)
    if not judged:
        notes.append("no scaffold unit found in the map")
    tick(1.0)
    return BevResult(
        image,
        judged,
        p,
        report is not None,
        disagreements,
        tuple(notes),
        classified=classify,
        classifier_disagreements=between,
    )


def write_bev(result: BevResult, out_dir: str | os.PathLike[str]) -> tuple[Path, Path]:
    """Write ``out_dir/units.json`` and ``out_dir/bev.png`` (the units drawn), each atomically."""
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise InvalidInputError(f"{out}: exists and is not a folder; pass --out a folder")
    out.mkdir(parents=True, exist_ok=True)
    png = write_png(out / "bev.png", draw_bev(result.image, result.units))
    doc = json.dumps(result.to_dict(), indent=2, allow_nan=False)
    js = write_atomic(out / "units.json", (doc + "\n").encode())
    return js, png


def bev_file(
    path: str | os.PathLike[str],
    out_dir: str | os.PathLike[str],
    *,
    inspect_scan: bool = True,
    units: str = "m",
    rules: str | None = DEFAULT_PACK,
    params: BevParams | None = None,
    rng: RngLike = 0,
    classify: bool = True,
    progress: Progress | None = None,
) -> tuple[BevResult, Path, Path]:
    """Read a scan, judge its units (see :func:`bev`) and write ``out_dir/units.json`` and
    ``out_dir/bev.png``; nothing is written when anything fails."""
    fmt = cloud_format(path)
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise InvalidInputError(f"{out}: exists and is not a folder; pass --out a folder")
    cloud = read_cloud(path)
    if len(cloud) == 0:
        raise InvalidInputError(f"{path}: the file holds no points; nothing to view")
    info = InputInfo(path=str(path), format=fmt, n_points=len(cloud))
    res = bev(
        cloud,
        inspect_scan=inspect_scan,
        units=units,
        rules=rules,
        params=params,
        input=info,
        rng=rng,
        classify=classify,
        progress=progress,
    )
    js, png = write_bev(res, out)
    return res, js, png


# ------------------------------------------------------------------------------ live
@dataclass(frozen=True)
class WatchUpdate:
    """One update of a live map: when (source time, seconds), points so far, points new in this
    update, the units judged, and the seconds the update took (reading excluded)."""

    t: float
    n_points: int
    n_new: int
    result: BevResult
    seconds: float

    def to_dict(self) -> dict[str, Any]:
        return {
            "t": round(self.t, 3),
            "n_points": self.n_points,
            "n_new": self.n_new,
            "units": [
                {k: d[k] for k in ("id", "x", "y", "status", "score", "reason")}
                for d in self.result.units_dicts()
            ],
        }


class LiveMap:
    """A growing map and its units: the accumulator, what the last snapshot held, and the
    writer of ``bev.png`` and ``units.json``.

    ``units.json`` is written at each :meth:`update`; ``bev.png`` is encoded and written on a
    background thread (PNG encoding is the slowest step and releases the interpreter), one at a
    time, so it may trail ``units.json`` by one update; :meth:`close` waits for the last one.

    Parameters
    ----------
    out_dir : path
        Where ``bev.png`` and ``units.json`` are written.
    params : BevParams, optional
    """

    def __init__(self, out_dir: str | os.PathLike[str], *, params: BevParams | None = None) -> None:
        self.params = params or BevParams()
        self.out = Path(out_dir)
        if self.out.exists() and not self.out.is_dir():
            raise InvalidInputError(f"{self.out}: exists and is not a folder; pass --out a folder")
        self.acc = BevAccumulator(params=self.params)
        self.n = 0
        self._probe: FloatArray | None = None
        self._probe_rows = np.zeros(0, np.int64)
        self._pool = ThreadPoolExecutor(max_workers=1)
        self._png: Future[Path] | None = None

    def take_snapshot(self, xyz: FloatArray) -> int:
        """Fold a whole-map snapshot in: only the rows beyond the last snapshot's where the
        snapshot starts with the last one's rows (checked on a sample), else the whole map
        again. Returns the points folded in."""
        same = (
            self._probe is not None
            and len(xyz) >= self.n
            and np.array_equal(xyz[self._probe_rows], self._probe)
        )
        if not same:
            self.acc = BevAccumulator(params=self.params)
            self.n = 0
        new = xyz[self.n :]
        self.acc.add(new)
        self.n = len(xyz)
        self._probe_rows = np.unique(np.linspace(0, len(xyz) - 1, 64).astype(np.int64))
        self._probe = xyz[self._probe_rows].copy() if len(xyz) else None
        return len(new)

    def take_points(self, xyz: FloatArray) -> int:
        """Fold new points (n, 3) in; returns n."""
        self.acc.add(xyz)
        self.n += len(xyz)
        return len(xyz)

    def update(self) -> BevResult:
        """Judge the units of the map so far, write ``units.json`` and hand ``bev.png`` to the
        writer (after the previous one is written)."""
        image = self.acc.image()
        units = judge_units(image, detect_units(image, params=self.params), params=self.params)
        res = BevResult(image, units, self.params)
        rgb = draw_bev(image, units)
        self.out.mkdir(parents=True, exist_ok=True)
        self.wait()
        self._png = self._pool.submit(write_png, self.out / "bev.png", rgb)
        doc = json.dumps(res.to_dict(), indent=2, allow_nan=False)
        write_atomic(self.out / "units.json", (doc + "\n").encode())
        return res

    def wait(self) -> None:
        """Wait until the ``bev.png`` in hand is written."""
        if self._png is not None:
            self._png.result()

    def close(self) -> None:
        """Wait for the last ``bev.png`` and stop the writer."""
        self.wait()
        self._pool.shutdown(wait=True)


def _emit(
    live: LiveMap, t: float, n_new: int, t0: float, on_update: Callable[[WatchUpdate], None]
) -> None:
    res = live.update()
    on_update(WatchUpdate(t, live.n, n_new, res, time.perf_counter() - t0))


def watch(
    source: str | os.PathLike[str],
    out_dir: str | os.PathLike[str],
    *,
    on_update: Callable[[WatchUpdate], None],
    on_note: Callable[[str], None] = lambda line: None,
    min_interval: float = 1.0,
    poll: float = 0.2,
    timeout: float | None = None,
    topic: str | None = None,
    bag_messages: str = "scans",
    params: BevParams | None = None,
    stop: Callable[[], bool] = lambda: False,
) -> int:
    """Follow a growing map and judge its units at most once every ``min_interval`` seconds.

    Parameters
    ----------
    source : path
        A folder map snapshots are written into (PCD, PLY, LAS/LAZ; names starting with a dot
        are still being written), or a ROS 1 / ROS 2 bag of ``sensor_msgs/PointCloud2``.
    out_dir : path
        ``bev.png`` and ``units.json`` are rewritten there, atomically, at each update.
    on_update : callable
        Called with each :class:`WatchUpdate`.
    on_note : callable
        Called with one line for what the monitor waits on or skips (a snapshot that cannot be
        read yet, an empty folder).
    min_interval : float
        Seconds between updates at least (bag time for a bag, wall time for a folder).
    poll : float
        Seconds between looks into the folder.
    timeout : float, optional
        A folder: stop after this many seconds without a new snapshot; if none ever arrived,
        raise. ``None`` waits until ``stop()`` says so.
    topic : str, optional
        The bag's PointCloud2 topic (default: every PointCloud2 topic).
    bag_messages : {"scans", "maps"}
        Whether a bag's messages are new points (registered scans, the default) or the whole
        map so far (a map topic): a map message is folded in as a snapshot.

    Returns
    -------
    int
        The updates emitted.

    Raises
    ------
    InvalidInputError
        A source that is neither a folder nor a bag, a bag with no PointCloud2 message, or a
        folder where no snapshot arrived within ``timeout``.
    """
    p = params or BevParams()
    src, out = Path(source), Path(out_dir)
    if bag_messages not in ("scans", "maps"):
        raise InvalidInputError(f"bag_messages must be 'scans' or 'maps'; got {bag_messages!r}")
    if is_bag(src):
        return _watch_bag(src, out, on_update, min_interval, topic, bag_messages, p)
    if not src.is_dir():
        raise InvalidInputError(
            f"{src}: not a folder of map snapshots nor a ROS bag (.bag, .db3, .mcap); "
            "pass the folder the mapper writes its snapshots into, or a bag"
        )
    return _watch_folder(src, out, on_update, on_note, min_interval, poll, timeout, p, stop)


def _watch_bag(
    src: Path,
    out: Path,
    on_update: Callable[[WatchUpdate], None],
    min_interval: float,
    topic: str | None,
    bag_messages: str,
    p: BevParams,
) -> int:
    live = LiveMap(out, params=p)
    n_updates, last_emit, pending, t = 0, -np.inf, 0, 0.0
    t_start = time.perf_counter()
    try:
        for msg in read_bag_clouds(src, topic=topic):
            t = msg.t
            if bag_messages == "maps":
                pending += live.take_snapshot(msg.xyz)
            else:
                pending += live.take_points(msg.xyz)
            if t - last_emit >= min_interval:
                _emit(live, t, pending, t_start, on_update)
                n_updates, last_emit, pending = n_updates + 1, t, 0
                t_start = time.perf_counter()
        if pending:
            _emit(live, t, pending, t_start, on_update)
            n_updates += 1
    finally:
        live.close()
    return n_updates


def _watch_folder(
    src: Path,
    out: Path,
    on_update: Callable[[WatchUpdate], None],
    on_note: Callable[[str], None],
    min_interval: float,
    poll: float,
    timeout: float | None,
    p: BevParams,
    stop: Callable[[], bool],
) -> int:
    live = LiveMap(out, params=p)
    seen: tuple[str, float, int] | None = None
    bad: set[tuple[str, float, int]] = set()
    n_updates, last_emit = 0, -np.inf
    start = last_new = time.monotonic()
    told_empty = False
    try:
        while not stop():
            now = time.monotonic()
            if timeout is not None and now - last_new > timeout:
                if n_updates == 0:
                    raise InvalidInputError(
                        f"{src}: no readable map snapshot (PCD, PLY, LAS) arrived in "
                        f"{timeout:g} s; check that the mapper writes its snapshots into this "
                        "folder"
                    )
                break
            snap = latest_snapshot(src)
            if snap is None:
                if not told_empty:
                    on_note(f"{src}: no map snapshot yet (PCD, PLY, LAS); waiting")
                    told_empty = True
                time.sleep(poll)
                continue
            try:
                st = snap.stat()
            except FileNotFoundError:  # renamed or removed by the mapper meanwhile
                continue
            key = (snap.name, st.st_mtime, st.st_size)
            if key == seen or key in bad or now - last_emit < min_interval:
                time.sleep(poll)
                continue
            try:
                cloud = read_cloud(snap)
            except (InvalidInputError, OSError) as exc:
                bad.add(key)
                on_note(f"{exc}; skipped, waiting for the next snapshot")
                continue
            t0 = time.perf_counter()
            n_new = live.take_snapshot(cloud.xyz)
            seen, last_new, last_emit = key, time.monotonic(), time.monotonic()
            _emit(live, time.monotonic() - start, n_new, t0, on_update)
            n_updates += 1
    finally:
        live.close()
    return n_updates


def train_bev(
    out: str | os.PathLike[str],
    *,
    seed: int = 0,
    n_sites: int = 60,
    epochs: int = 30,
    max_steps: int | None = None,
    scanned: bool = True,
    progress: Callable[[str], None] | None = None,
) -> TrainResult:
    """Train the bird's-eye unit classifier on simulated units and write it to ``out`` as ONNX
    (:func:`scaffscan.bev.train_unit_classifier`; ``scaffscan train-bev``). The defaults with
    ``seed=0`` give the shipped network."""
    return train_unit_classifier(
        out,
        seed=seed,
        n_sites=n_sites,
        epochs=epochs,
        max_steps=max_steps,
        scanned=scanned,
        progress=progress,
    )
