"""Tiled inspection of large sites: the cloud read in chunks, found to hold one or several
scaffolds (clusters of tall structure in plan), cut into overlapping tiles along each, every tile
inspected on its own (in this process or as Dask tasks), and the tiles merged into one report.

Memory is bounded by a tile: a first pass over the file's chunks builds a coarse plan grid (the
height each 0.5 m cell's points span), a second routes each chunk's points into the tiles that
hold them, spilled to one file per tile; a tile is then read alone. A tile is a rectangle along
its scaffold's long axis: its *core* (the tiles of a scaffold partition its length) widened by
the overlap on both sides, so a bay or a component whose centre lies in a core is seen whole, with
its neighbours, by that core's tile. Each component and bay is kept from the tile whose core
holds its centre, so one that crosses a tile border is reported exactly once; the references
between them (a component's bay, a bay's uprights and platforms, a base plate's upright) are
matched across tiles by position. The rules are then run once over each merged scaffold, in the
levelled frame of its tile holding the most bays, as an untiled inspection runs them.
"""

from __future__ import annotations

import collections
import math
import os
import shutil
import tempfile
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy import ndimage

from scaffscan.cloud import PointCloud
from scaffscan.errors import InvalidInputError
from scaffscan.io import cloud_format, read_chunks, read_stations
from scaffscan.model import (
    Bay,
    Component,
    Finding,
    InputInfo,
    ModelSource,
    Report,
    ScaffoldModel,
)
from scaffscan.pipeline._common import UNITS
from scaffscan.pipeline._inspect import (
    MIN_POINTS,
    Extracted,
    _assess,
    _extract,
    _station_heads,
    check_level,
)
from scaffscan.pipeline._stations import StationSource
from scaffscan.pipeline._tile import Tile
from scaffscan.pipeline._tile_merge import _Ids, merge_tiles
from scaffscan.rules import DEFAULT_PACK, RulePack, load_rules
from scaffscan.typing import RngLike

__all__ = [
    "PLAN_CELL",
    "TILE_OVERLAP",
    "Tile",
    "TileJob",
    "inspect_tile",
    "inspect_tiled",
    "plan_tiles",
]

PLAN_CELL = 0.5
"""Edge of the plan grid the first pass builds, metres."""
TALL = 2.0
"""A plan cell whose points span at least this height holds tall structure (a scaffold, its
wall), metres."""
SCAFFOLD_GAP = 3.0
"""Tall cells closer than this in plan belong to one scaffold, metres; two scaffolds further
apart are found and reported apart."""
MIN_SCAFFOLD_LENGTH = 2.0
"""A cluster of tall cells shorter than this along its long axis (a post, a tree, a person on a
ladder) is no scaffold, metres."""
TILE_OVERLAP = 4.0
"""How far a tile reaches past its core on each side along the scaffold, metres: at least a bay
(the longest system bays are 3.07 m) and the reach of its members beyond its uprights, so that a
bay whose centre lies in a core stands whole, with its neighbours, in the tile."""
TILE_MARGIN = 4.0
"""How far a tile reaches across its scaffold beyond the tall cells, and beyond its ends: the
ground either side (the levelling and the base plates look at it), metres."""


# ------------------------------------------------------------------------------ tiles
def _plan_grid(
    chunks: Iterable[PointCloud], scale: float, counted: list[int] | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """The occupied plan cells (k, 2) of ``PLAN_CELL`` and the height their points span (k,),
    from one pass over the chunks (coordinates times ``scale``: metres); the points counted
    are appended to ``counted``."""
    keys: list[np.ndarray] = []
    lo: list[np.ndarray] = []
    hi: list[np.ndarray] = []

    def reduce(k: np.ndarray, zl: np.ndarray, zh: np.ndarray) -> tuple[np.ndarray, ...]:
        u, inv = np.unique(k, axis=0, return_inverse=True)
        inv = inv.ravel()
        zmin = np.full(len(u), np.inf)
        zmax = np.full(len(u), -np.inf)
        np.minimum.at(zmin, inv, zl)
        np.maximum.at(zmax, inv, zh)
        return u, zmin, zmax

    n = 0
    for c in chunks:
        n += len(c)
        xyz = c.xyz * scale
        cell = np.floor(xyz[:, :2] / PLAN_CELL).astype(np.int64)
        u, zl, zh = reduce(cell, xyz[:, 2], xyz[:, 2])
        keys.append(u)
        lo.append(zl)
        hi.append(zh)
        if len(keys) > 8:  # keep the running grid small
            u, zl, zh = reduce(np.concatenate(keys), np.concatenate(lo), np.concatenate(hi))
            keys, lo, hi = [u], [zl], [zh]
    if counted is not None:
        counted.append(n)
    if not keys:
        return np.zeros((0, 2), dtype=np.int64), np.zeros(0)
    u, zl, zh = reduce(np.concatenate(keys), np.concatenate(lo), np.concatenate(hi))
    return u, zh - zl


def plan_tiles(
    chunks: Iterable[PointCloud],
    *,
    tile_length: float | None = None,
    overlap: float = TILE_OVERLAP,
    scale: float = 1.0,
    counted: list[int] | None = None,
) -> list[Tile]:
    """Find the scaffolds in plan and cut each into overlapping tiles along its long axis.

    Parameters
    ----------
    chunks : iterable of PointCloud
        The cloud, in chunks (see :func:`scaffscan.io.read_chunks`), read once.
    tile_length : float, optional
        The length of a tile's core along its scaffold, metres; ``None``: one tile per
        scaffold.
    overlap : float
        How far each tile reaches past its core on both sides, metres; at least a bay.
    scale : float
        The chunks' coordinates times this are metres.
    counted : list, optional
        The number of points read is appended to it.

    Returns
    -------
    list of Tile
        Scaffold by scaffold (``"S1"``, ``"S2"``, ... ordered by the plan position of their
        centre, x then y), each one's tiles in order along its axis; empty where the cloud
        holds no tall structure.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> wall = np.c_[rng.uniform(0, 20, 5000), rng.uniform(0, 1, 5000), rng.uniform(0, 6, 5000)]
    >>> tiles = plan_tiles([PointCloud(wall)], tile_length=8.0)
    >>> [(t.scaffold, t.index) for t in tiles]
    [('S1', 0), ('S1', 1), ('S1', 2)]
    """
    if tile_length is not None and not tile_length > 0:
        raise InvalidInputError(f"--tile must be a length in metres > 0; got {tile_length!r}")
    if not overlap >= 0:
        raise InvalidInputError(f"the tiles' overlap must be >= 0 m; got {overlap!r}")
    cells, height = _plan_grid(chunks, scale, counted)
    tall = cells[height >= TALL]
    if not len(tall):
        return []
    lo = tall.min(axis=0)
    grid = np.zeros(tuple(tall.max(axis=0) - lo + 1), dtype=bool)
    grid[tuple((tall - lo).T)] = True
    reach = math.ceil(SCAFFOLD_GAP / PLAN_CELL / 2)
    joined = ndimage.binary_dilation(grid, structure=np.ones((2 * reach + 1,) * 2, dtype=bool))
    labels, n = ndimage.label(joined)
    of_cell = labels[tuple((tall - lo).T)]
    clusters = []
    for k in range(1, n + 1):
        xy = (tall[of_cell == k] + 0.5) * PLAN_CELL
        if len(xy) < 2:
            continue
        centre = xy.mean(axis=0)
        w, v = np.linalg.eigh(np.cov((xy - centre).T))
        u = v[:, int(np.argmax(w))]
        if u[0] < -1e-9 or (abs(u[0]) <= 1e-9 and u[1] < 0):
            u = -u
        a = (xy - centre) @ u
        b = (xy - centre) @ np.array([-u[1], u[0]])
        half = PLAN_CELL / 2
        a0, a1 = float(a.min() - half), float(a.max() + half)
        if a1 - a0 < MIN_SCAFFOLD_LENGTH:
            continue
        b0, b1 = float(b.min() - half), float(b.max() + half)
        clusters.append((centre, u, a0, a1, b0, b1))
    clusters.sort(key=lambda c: (round(float(c[0][0]), 1), round(float(c[0][1]), 1)))
    tiles: list[Tile] = []
    for i, (centre, u, a0, a1, b0, b1) in enumerate(clusters):
        n_tiles = 1 if tile_length is None else max(1, math.ceil((a1 - a0) / tile_length))
        edges = np.linspace(a0, a1, n_tiles + 1)
        for k in range(n_tiles):
            core = (
                -math.inf if k == 0 else float(edges[k]),
                math.inf if k == n_tiles - 1 else float(edges[k + 1]),
            )
            tiles.append(
                Tile(
                    scaffold=f"S{i + 1}",
                    index=k,
                    origin=(float(centre[0]), float(centre[1])),
                    direction=(float(u[0]), float(u[1])),
                    core=core,
                    reach=(
                        float(a0 - TILE_MARGIN if k == 0 else edges[k] - overlap),
                        float(a1 + TILE_MARGIN if k == n_tiles - 1 else edges[k + 1] + overlap),
                    ),
                    across=(b0 - TILE_MARGIN, b1 + TILE_MARGIN),
                )
            )
    return tiles


# ------------------------------------------------------------------------------ points to tiles
_SPILL_FIELDS = ("station",)
"""The fields a tile's points carry (the rest of the file's are not needed to inspect it)."""


def split_to_tiles(
    chunks: Iterable[PointCloud], tiles: Sequence[Tile], folder: Path, *, scale: float = 1.0
) -> list[int]:
    """Route each chunk's points into the tiles that hold them, appended to one file per tile
    and field in ``folder`` (``tile-K.xyz`` float64 in metres, ``tile-K.FIELD``); the number of
    points of each tile."""
    folder.mkdir(parents=True, exist_ok=True)
    counts = [0] * len(tiles)
    handles: dict[tuple[int, str], Any] = {}
    try:
        for c in chunks:
            xyz = c.xyz * scale
            for k, t in enumerate(tiles):
                m = t.holds(xyz)
                if not m.any():
                    continue
                counts[k] += int(m.sum())
                for name, arr in (("xyz", xyz), *((f, c[f]) for f in _SPILL_FIELDS if f in c)):
                    h = handles.get((k, name))
                    if h is None:
                        h = handles[(k, name)] = open(folder / f"tile-{k}.{name}", "wb")  # noqa: SIM115
                        if name != "xyz":
                            (folder / f"tile-{k}.{name}.dtype").write_text(arr.dtype.str)
                    np.ascontiguousarray(arr[m]).tofile(h)
    finally:
        for h in handles.values():
            h.close()
    return counts


def _read_tile(folder: Path, k: int) -> PointCloud:
    """The points a tile's files hold (see :func:`split_to_tiles`)."""
    path = folder / f"tile-{k}.xyz"
    xyz = np.fromfile(path, dtype=np.float64).reshape(-1, 3) if path.exists() else np.zeros((0, 3))
    fields = {}
    for f in _SPILL_FIELDS:
        p = folder / f"tile-{k}.{f}"
        if p.exists():
            fields[f] = np.fromfile(p, dtype=np.dtype((folder / f"tile-{k}.{f}.dtype").read_text()))
    return PointCloud(xyz, fields, copy=False)


# ------------------------------------------------------------------------------ one tile
@dataclass(frozen=True)
class TileJob:
    """What a worker needs to inspect one tile: where its points are, and the options."""

    tile: Tile
    folder: str
    """The folder :func:`split_to_tiles` wrote the tile's points to (shared with the workers)."""
    position: int
    """The tile's number among the site's tiles (its files' name)."""
    label: str
    level: str = "auto"
    rng: RngLike = 0
    stations: tuple[tuple[float, float, float], ...] | None = None
    """The scanner stations in metres, in the input frame, where given."""


def inspect_tile(job: TileJob) -> tuple[Extracted | None, int]:
    """Inspect one tile: its extraction (``None`` where it holds too few points) and its point
    count. Runs in this process or on a Dask worker: it reads the tile's points from its files
    and returns no points."""
    cloud = _read_tile(Path(job.folder), job.position)
    if len(cloud) < MIN_POINTS:
        return None, len(cloud)
    heads = None if job.stations is None else np.asarray(job.stations, dtype=np.float64)
    source = (
        StationSource(heads, "given")
        if heads is not None
        else StationSource(None, "inferred" if "station" in cloud else "none")
    )
    ex, _, _ = _extract(cloud, job.label, "m", source, heads, job.level, job.rng, lambda f: None)
    return ex, len(cloud)


# ------------------------------------------------------------------------------ the site
def site_report(
    merged: Sequence[tuple[str, Extracted, list[Tile]]],
    *,
    label: str,
    pack: RulePack | None,
    info: InputInfo | None,
    notes: Sequence[str] = (),
) -> Report:
    """The report of a site of one or several merged scaffolds: each scaffold's rules run in
    its own frame; components, bays and findings one after another, the status added up, and
    ``metadata.scaffolds`` saying each one's bays, tiles and frame."""
    components: list[Component] = []
    bays: list[Bay] = []
    findings: list[Finding] = []
    all_notes = list(notes)
    status: dict[str, Any] | None = None
    scaffolds = []
    extra: dict[str, Any] = {}
    for sid, ex, tiles in merged:
        f, e = _assess(ex, label, pack)
        model = ex.local.transformed(ex.to_input)
        components += model.components
        bays += model.bays
        offset = len(findings)
        findings += f
        all_notes += [n for n in e["notes"] if n not in all_notes]
        if not extra:
            extra = {k: v for k, v in e.items() if k not in ("notes", "status")}
        if "status" in e:
            status = _add_status(status, e["status"], offset)
        scaffolds.append(
            {
                "id": sid,
                "bays": [b.id for b in model.bays],
                "n_components": len(model.components),
                "tiles": [t.to_dict() for t in tiles],
                "frame": e["frame"],
                **({"tolerance": e["rules"]["tolerance"]} if "rules" in e else {}),
            }
        )
    meta = dict(merged[0][1].local.metadata) if merged else {}
    meta["scaffolds"] = scaffolds
    if len(merged) > 1:
        meta["n_tubes_fitted"] = sum(
            int(ex.local.metadata.get("n_tubes_fitted", 0)) for _, ex, _ in merged
        )
    model = ScaffoldModel(
        tuple(components), tuple(bays), source=ModelSource.AS_BUILT, metadata=meta
    )
    extra["notes"] = all_notes
    if status is not None:
        extra["status"] = status
    elif pack is not None:
        extra["status"] = _empty_status()
        extra["rules"] = pack.to_dict()
    return Report(model, findings=tuple(findings), input=info, extra=extra)


def _empty_status() -> dict[str, Any]:
    return {
        "summary": {"safe": 0, "unsafe": 0, "not_observed": 0},
        "judged": {"bays": 0, "judged": 0, "not_judged": 0, "not_judged_bays": []},
        "bays": [],
    }


def _add_status(total: dict[str, Any] | None, st: dict[str, Any], offset: int) -> dict[str, Any]:
    """Two scaffolds' ``status`` as one (the second's finding indices moved by ``offset``)."""
    moved = [
        {
            **b,
            "findings": [i + offset for i in b["findings"]],
            "lifts": [
                {**lf, "findings": [i + offset for i in lf["findings"]]} for lf in b["lifts"]
            ],
        }
        for b in st["bays"]
    ]
    if total is None:
        return {**st, "bays": moved}
    out = {**total, "bays": total["bays"] + moved}
    out["summary"] = {
        k: total["summary"].get(k, 0) + st["summary"].get(k, 0)
        for k in {*total["summary"], *st["summary"]}
    }
    judged = dict(total["judged"])
    for k, v in st["judged"].items():
        if isinstance(v, list):
            judged[k] = [*judged.get(k, []), *v]
        else:
            judged[k] = judged.get(k, 0) + v
    out["judged"] = judged
    return out


# ------------------------------------------------------------------------------ the job
Runner = Callable[[Sequence[TileJob]], list[tuple[Extracted | None, int]]]
"""Runs the tile jobs (in this process, or as Dask tasks) and returns their results in order."""


def run_here(jobs: Sequence[TileJob]) -> list[tuple[Extracted | None, int]]:
    """The tile jobs one after another in this process."""
    return [inspect_tile(j) for j in jobs]


def inspect_tiled(
    source: str | os.PathLike[str] | PointCloud,
    *,
    tile: float | None = None,
    overlap: float = TILE_OVERLAP,
    units: str = "m",
    rules: str | os.PathLike[str] | RulePack | None = DEFAULT_PACK,
    stations: str | os.PathLike[str] | None = None,
    level: str = "auto",
    rng: RngLike = 0,
    chunk_points: int | None = None,
    spill: str | os.PathLike[str] | None = None,
    runner: Runner | None = None,
    input: InputInfo | None = None,
) -> Report:
    """Inspect a site in tiles, with memory bounded by a tile: see the module's description.

    Parameters
    ----------
    source : path or PointCloud
        A cloud file (read twice, in chunks: :func:`scaffscan.io.read_chunks`), or a cloud.
    tile : float, optional
        The length of a tile's core along its scaffold, metres; ``None``: one tile per scaffold
        (a site of several scaffolds, each inspected on its own).
    overlap : float
        How far a tile reaches past its core on each side, metres (at least a bay).
    units, rules, level, rng
        As for :func:`scaffscan.pipeline.inspect`; every tile is inspected with them.
    stations : path, optional
        A text file of scanner positions (``x y z`` lines, the cloud's frame and units).
    chunk_points : int, optional
        Points per chunk read (default :data:`scaffscan.io.CHUNK_POINTS`).
    spill : path, optional
        The folder the tiles' points are written to, one file per tile (a temporary folder,
        removed after, where not given). A Dask cluster's workers must be able to read it.
    runner : callable, optional
        Runs the tile jobs: :func:`run_here` (default) or a Dask client's
        (:func:`scaffscan.pipeline.dask_runner`).
    input : InputInfo, optional
        Where the cloud came from, recorded in the report (a file's path, format and point
        count where not given).

    Returns
    -------
    Report
        Like :func:`scaffscan.pipeline.inspect`'s, every component and bay carrying its
        ``scaffold``; ``metadata.scaffolds`` lists each scaffold's bays, tiles and levelled
        frame (``frame`` is the first scaffold's).
    """
    check_level(level)
    if units not in UNITS:
        raise InvalidInputError(f"unknown units {units!r}; expected one of {', '.join(UNITS)}")
    pack = None if rules is None else rules if isinstance(rules, RulePack) else load_rules(rules)
    scale = UNITS[units]
    heads = None if stations is None else _station_heads(read_stations(stations), units)
    label = input.path if input is not None else "the cloud"
    chunk = chunk_points or 2_000_000

    def chunks() -> Iterator[PointCloud]:
        if isinstance(source, PointCloud):
            for s in range(0, len(source), chunk):
                sl = slice(s, s + chunk)
                yield PointCloud(
                    source.xyz[sl],
                    {f: source[f][sl] for f in _SPILL_FIELDS if f in source},
                    copy=False,
                )
        else:
            yield from read_chunks(source, chunk_points=chunk, fields=_SPILL_FIELDS)

    fmt = None if isinstance(source, PointCloud) else cloud_format(source)
    counted: list[int] = []
    tiles = plan_tiles(chunks(), tile_length=tile, overlap=overlap, scale=scale, counted=counted)
    if input is None and fmt is not None:
        input = InputInfo(path=str(source), format=fmt, n_points=counted[0])
        label = input.path
    folder = Path(spill) if spill is not None else Path(tempfile.mkdtemp(prefix="scaffscan-tiles-"))

    def run(these: Sequence[Tile], where: Path) -> list[tuple[Extracted | None, int]]:
        split_to_tiles(chunks(), these, where, scale=scale)
        jobs = [
            TileJob(
                tile=t,
                folder=str(where),
                position=k,
                label=f"{label} (scaffold {t.scaffold}, tile {t.index + 1})",
                level=level,
                rng=rng,
                stations=None if heads is None else tuple(map(tuple, heads.tolist())),
            )
            for k, t in enumerate(these)
        ]
        return (runner or run_here)(jobs)

    notes = []
    try:
        results = run(tiles, folder)
        # a tile holding several runs (a corner): its scaffold is judged run by run in one tile
        cornered = {
            t.scaffold
            for t, (ex, _) in zip(tiles, results, strict=True)
            if ex is not None and len(ex.runs) > 1
        }
        split = collections.Counter(t.scaffold for t in tiles)
        cornered = {sid for sid in cornered if split[sid] > 1}
        if cornered:
            whole = [
                t
                for t in plan_tiles(chunks(), tile_length=None, overlap=overlap, scale=scale)
                if t.scaffold in cornered
            ]
            again = dict(
                zip((t.scaffold for t in whole), run(whole, folder / "whole"), strict=True)
            )
            kept = [
                (t, r) for t, r in zip(tiles, results, strict=True) if t.scaffold not in cornered
            ]
            tiles = [*(t for t, _ in kept), *whole]
            results = [*(r for _, r in kept), *(again[t.scaffold] for t in whole)]
            notes += [
                f"{label}: scaffold {sid} turns a corner (several runs in one tile); it was "
                "inspected as one tile, so that each run is judged in its own frame"
                for sid in sorted(cornered)
            ]
    finally:
        if spill is None:
            shutil.rmtree(folder, ignore_errors=True)
    ids = _Ids()
    merged = []
    for sid in sorted(dict.fromkeys(t.scaffold for t in tiles), key=lambda x: int(x[1:])):
        mine = [(t, r[0]) for t, r in zip(tiles, results, strict=True) if t.scaffold == sid]
        ex = merge_tiles(sid, [(t, e) for t, e in mine if e is not None], ids)
        if ex is None or not ex.local.components:
            notes.append(
                f"{label}: tall structure in plan (scaffold {sid}) held no scaffold component"
            )
            continue
        merged.append((sid, ex, [t for t, _ in mine]))
    if not tiles:
        notes.append(f"{label}: no tall structure in plan, so no scaffold was extracted")
    return site_report(merged, label=label, pack=pack, info=input, notes=notes)
