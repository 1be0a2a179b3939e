"""Tiled inspection: scaffolds found in plan, tiles that partition each along its axis, points
routed to tiles from chunked reads, and the merged report against the untiled one."""

from __future__ import annotations

import collections
from pathlib import Path

import jsonschema
import numpy as np
import pytest

from scaffscan.cloud import PointCloud
from scaffscan.errors import InvalidInputError
from scaffscan.io import read_chunks, read_cloud, write_cloud, write_report
from scaffscan.model import ModelSource, Report, ScaffoldModel, report_schema
from scaffscan.pipeline import (
    TILE_OVERLAP,
    dask_runner,
    inspect,
    inspect_file,
    inspect_tiled,
    plan_tiles,
    run_here,
    simulate,
)
from scaffscan.pipeline._tiled import _read_tile, split_to_tiles


def _walls(seed: int, walls: list[tuple[float, float, float, float]]) -> PointCloud:
    """Points on tall vertical strips (x0, y0, length, yaw_deg) 6 m high over ground points."""
    rng = np.random.default_rng(seed)
    parts = []
    for x0, y0, length, yaw in walls:
        a = rng.uniform(0, length, 4000)
        u = np.array([np.cos(np.radians(yaw)), np.sin(np.radians(yaw))])
        xy = np.array([x0, y0]) + a[:, None] * u + rng.normal(0, 0.05, (4000, 1)) * [-u[1], u[0]]
        parts.append(np.c_[xy, rng.uniform(0, 6, 4000)])
    lo = np.min([p.min(axis=0) for p in parts], axis=0) - 5
    hi = np.max([p.max(axis=0) for p in parts], axis=0) + 5
    ground = np.c_[rng.uniform(lo[:2], hi[:2], (20000, 2)), rng.normal(0, 0.01, 20000)]
    return PointCloud(np.vstack([*parts, ground]))


def test_plan_tiles_finds_each_scaffold_and_partitions_it():
    cloud = _walls(1, [(0, 0, 31.0, 20.0), (60, 40, 12.0, -70.0)])
    tiles = plan_tiles([cloud], tile_length=7.0)
    by = collections.Counter(t.scaffold for t in tiles)
    assert by == {"S1": 5, "S2": 2}
    rng = np.random.default_rng(2)
    for sid, yaw, x0, y0, length in (("S1", 20.0, 0, 0, 31.0), ("S2", -70.0, 60, 40, 12.0)):
        mine = [t for t in tiles if t.scaffold == sid]
        u = np.array([np.cos(np.radians(yaw)), np.sin(np.radians(yaw))])
        assert abs(abs(float(np.dot(mine[0].direction, u))) - 1) < 1e-3
        # every place along the scaffold (and beyond its ends) is owned by exactly one tile
        a = rng.uniform(-10, length + 10, 500)
        xy = np.array([x0, y0]) + a[:, None] * u
        owners = np.sum([t.owns(xy) for t in mine], axis=0)
        assert (owners == 1).all()
        # and the tile owning a place on the scaffold holds everything within the overlap of it
        on = xy[(a >= 0) & (a <= length)]
        for t in mine:
            near = on[t.owns(on)][:, None, :] + np.array([-1, 1])[:, None] * u * TILE_OVERLAP
            assert t.holds(near.reshape(-1, 2)).all()


def test_plan_tiles_without_tall_structure_and_bad_lengths():
    flat = PointCloud(np.c_[np.random.default_rng(0).uniform(0, 30, (5000, 2)), np.zeros(5000)])
    assert plan_tiles([flat], tile_length=5.0) == []
    with pytest.raises(InvalidInputError, match="--tile"):
        plan_tiles([flat], tile_length=0.0)


@pytest.mark.parametrize("suffix", ["laz", "ply"])
def test_read_chunks_returns_the_cloud_in_order(tmp_path: Path, suffix: str):
    rng = np.random.default_rng(3)
    xyz = rng.uniform(-50, 50, (10_007, 3)).round(3)
    station = rng.integers(0, 4, len(xyz)).astype(np.int16)
    path = tmp_path / f"c.{suffix}"
    write_cloud(PointCloud(xyz, {"station": station}), path)
    chunks = list(read_chunks(path, chunk_points=3000))
    assert [len(c) for c in chunks] == [3000, 3000, 3000, 1007]
    whole = read_cloud(path)
    np.testing.assert_allclose(np.vstack([c.xyz for c in chunks]), whole.xyz, atol=1e-9)
    np.testing.assert_array_equal(np.concatenate([c["station"] for c in chunks]), station)
    with pytest.raises(InvalidInputError, match="chunk_points"):
        next(read_chunks(path, chunk_points=0))


def test_split_to_tiles_keeps_each_tiles_points_in_order(tmp_path: Path):
    cloud = _walls(4, [(0, 0, 25.0, 0.0)])
    cloud = cloud.with_fields(station=np.arange(len(cloud)) % 3)
    tiles = plan_tiles([cloud], tile_length=6.0)
    chunks = [
        cloud.select(np.arange(s, min(s + 7000, len(cloud)))) for s in range(0, len(cloud), 7000)
    ]
    counts = split_to_tiles(chunks, tiles, tmp_path)
    for k, t in enumerate(tiles):
        got = _read_tile(tmp_path, k)
        want = cloud.select(t.holds(cloud.xyz))
        assert counts[k] == len(want) == len(got)
        np.testing.assert_array_equal(got.xyz, want.xyz)
        np.testing.assert_array_equal(got["station"], want["station"])


def _ends(c: dict) -> np.ndarray:
    return np.asarray(c["axis"] if "axis" in c else c["corners"])


def _centre(c: dict) -> np.ndarray:
    return _ends(c).mean(axis=0)


def _line_offset(a: np.ndarray, b: np.ndarray) -> float:
    """How far the ends of axis ``b`` lie from the line through axis ``a``."""
    d = (a[1] - a[0]) / np.linalg.norm(a[1] - a[0])
    return max(float(np.linalg.norm(np.cross(p - a[0], d))) for p in b)


def _compare(untiled: dict, tiled: dict) -> dict[str, float]:
    """Match every untiled component to the tiled one of its kind nearest it: the share matched
    within 5 cm (centre), and the largest offset of a matched tube's axis line, metres."""
    matched, line = 0, 0.0
    for c in untiled["components"]:
        pool = [h for h in tiled["components"] if h["kind"] == c["kind"]]
        h = min(pool, key=lambda h: float(np.linalg.norm(_centre(h) - _centre(c))))
        if float(np.linalg.norm(_centre(h) - _centre(c))) > 0.05:
            continue
        matched += 1
        if "axis" in c:
            line = max(line, _line_offset(_ends(c), _ends(h)))
    return {"matched": matched / len(untiled["components"]), "line": line}


def _findings(doc: dict, *, seen_only: bool = False) -> list[tuple]:
    return sorted(
        (f["defect"], f["severity"], f["lift"])
        for f in doc["findings"]
        if not (seen_only and f["defect"] == "not_observed")
    )


@pytest.mark.slow
def test_tiled_report_matches_the_untiled_one():
    # tolerances: the detectors' sampling and evidence thresholds follow the cloud they are
    # given, so a borderline member (an end rail, a base plate seen by a few points) may come
    # out in a tile and not in the whole cloud: a kind's count within one, a not_observed
    # finding may come or go; every other finding and every bay the same
    scan = simulate(n_bays=8, n_lifts=2, rng=3, resolution_deg=0.12, defects=["missing_toe_board"])
    untiled = inspect(scan.cloud).to_dict()
    tiled = inspect_tiled(scan.cloud, tile=7.0).to_dict()
    jsonschema.validate(tiled, report_schema())
    assert len(tiled["metadata"]["scaffolds"][0]["tiles"]) >= 3
    kinds = collections.Counter(c["kind"] for c in untiled["components"])
    got = collections.Counter(c["kind"] for c in tiled["components"])
    assert all(abs(got[k] - n) <= 1 for k, n in kinds.items()), (got, kinds)
    assert len({c["id"] for c in tiled["components"]}) == len(tiled["components"])
    centres = [np.mean(b["corners"], axis=0) for b in untiled["bays"]]
    assert len(tiled["bays"]) == len(centres)
    for b, c in zip(tiled["bays"], centres, strict=True):
        assert np.linalg.norm(np.mean(b["corners"], axis=0) - c) <= 0.01
    assert _findings(tiled, seen_only=True) == _findings(untiled, seen_only=True)
    for a, b in zip(tiled["status"]["bays"], untiled["status"]["bays"], strict=True):
        assert a["status"] == b["status"] or "not_observed" in (a["status"], b["status"])
    worst = _compare(untiled, tiled)
    assert worst["matched"] >= 0.9, worst
    assert worst["line"] <= 0.015, worst  # measured 7 mm: short transoms' fits
    assert all(c["scaffold"] == "S1" for c in tiled["components"])
    assert all(b["scaffold"] == "S1" for b in tiled["bays"])
    # every bay's references resolve to components of the merged model
    ids = {c["id"] for c in tiled["components"]}
    for b in tiled["bays"]:
        assert set(b["uprights"]) <= ids | {""}
        assert {lf["platform"] for lf in b["lifts"]} <= ids | {None}


def test_tiled_file_with_no_scaffold_gives_an_empty_report(tmp_path: Path):
    flat = PointCloud(np.c_[np.random.default_rng(6).uniform(0, 30, (5000, 2)), np.zeros(5000)])
    write_cloud(flat, tmp_path / "flat.laz")
    report, path = inspect_file(tmp_path / "flat.laz", tmp_path / "out", tile=5.0, formats=())
    assert path.exists()
    assert not report.model.components
    assert report.input is not None
    assert report.input.n_points == 5000
    assert any("no tall structure" in n for n in report.extra["notes"])
    assert report.extra["status"]["judged"]["bays"] == 0


def _two_scaffolds() -> tuple[PointCloud, list]:
    """Two scaffolds 70 m apart, the second with a missing toe-board; their scans."""
    a = simulate(n_bays=3, n_lifts=1, rng=21, resolution_deg=0.15, clutter=False)
    b = simulate(
        n_bays=4,
        n_lifts=1,
        rng=22,
        resolution_deg=0.15,
        clutter=False,
        defects=["missing_toe_board"],
        offset=(70.0, 5.0, 0.0),
        yaw_deg=30.0,
    )
    return PointCloud.concat([a.cloud, b.cloud]), [a, b]


@pytest.fixture(scope="module")
def two_scaffolds() -> tuple[PointCloud, list, dict]:
    """The two scaffolds' cloud, their scans and their tiled report (one tile each, inspected in
    this process), built once for the tests that read them."""
    cloud, scans = _two_scaffolds()
    return cloud, scans, inspect_tiled(cloud, tile=None, runner=run_here).to_dict()


@pytest.mark.slow
def test_several_scaffolds_each_reported_with_its_id(two_scaffolds):
    _, scans, report = two_scaffolds
    jsonschema.validate(report, report_schema())
    scaffolds = report["metadata"]["scaffolds"]
    assert [s["id"] for s in scaffolds] == ["S1", "S2"]
    for s, scan in zip(scaffolds, scans, strict=True):
        assert len(s["bays"]) == len(scan.truth.bays)
        assert {b["scaffold"] for b in report["bays"] if b["id"] in s["bays"]} == {s["id"]}
        mine = [c for c in report["components"] if c["scaffold"] == s["id"]]
        assert len(mine) == s["n_components"] > 0
        # every upright of the truth found, within 5 cm in plan, in its own scaffold
        ups = [np.mean(c["axis"], axis=0)[:2] for c in mine if c["kind"] == "upright"]
        for t in scan.truth.of_kind("upright"):
            near = min(float(np.linalg.norm(u - t.shape.centre[:2])) for u in ups)
            assert near <= 0.05
    assert len({b["id"] for b in report["bays"]}) == len(report["bays"])
    assert len({c["id"] for c in report["components"]}) == len(report["components"])
    missing = [f for f in report["findings"] if f["defect"] == "missing_toe_board"]
    assert missing
    assert all(f["bay"] in scaffolds[1]["bays"] for f in missing)


def _same(a: object, b: object, where: str = "report") -> None:
    """``a`` and ``b`` alike: the same keys, lengths, strings and integers, floats within
    1e-9 (relative, and absolute near zero)."""
    if isinstance(a, dict) and isinstance(b, dict):
        assert a.keys() == b.keys(), where
        for k in a:
            _same(a[k], b[k], f"{where}.{k}")
    elif isinstance(a, list) and isinstance(b, list):
        assert len(a) == len(b), where
        for k, (x, y) in enumerate(zip(a, b, strict=True)):
            _same(x, y, f"{where}[{k}]")
    elif isinstance(a, float) and isinstance(b, float):
        assert abs(a - b) <= 1e-9 * max(1.0, abs(a), abs(b)), (where, a, b)
    else:
        assert a == b, (where, a, b)


@pytest.mark.slow
def test_dask_local_cluster_gives_the_single_process_report(two_scaffolds):
    # Dask's workers run their numerical libraries on one thread each: sums may round apart
    # from this process's in the last bits, so floats are compared to 1e-9
    cloud, _, here = two_scaffolds
    on_dask = inspect_tiled(cloud, tile=None, runner=dask_runner(workers=2)).to_dict()
    _same(on_dask, here)


def test_tiled_refuses_what_it_cannot_do(tmp_path: Path):
    path = tmp_path / "c.laz"
    write_cloud(_walls(5, [(0, 0, 10.0, 0.0)]), path)
    old = tmp_path / "old.json"
    write_report(Report(ScaffoldModel(source=ModelSource.AS_BUILT)), old)
    with pytest.raises(InvalidInputError, match="--previous"):
        inspect_file(path, tmp_path / "o", tile=5.0, previous=old, formats=())
    with pytest.raises(InvalidInputError, match="las"):
        inspect_file(path, tmp_path / "o", tile=5.0, formats=("las",))
    with pytest.raises(InvalidInputError, match="not both"):
        dask_runner(workers=2, scheduler="tcp://localhost:8786")
    with pytest.raises(InvalidInputError, match="scheduler address"):
        dask_runner(scheduler="localhost")
    assert not (tmp_path / "o").exists()
