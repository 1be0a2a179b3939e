"""Where the scanner stood: read from what the scan's files carry, by precedence; several
station scans registered before they are inspected."""

from __future__ import annotations

import json

import numpy as np
import pytest

from scaffscan.cloud import PointCloud
from scaffscan.errors import InvalidInputError
from scaffscan.io import read_cloud, write_cloud, write_stations
from scaffscan.pipeline import (
    MAX_TRAJECTORY_STATIONS,
    TRAJECTORY_SPACING,
    carried_stations,
    inspect,
    poses_path_for,
    registered_stations,
    resolve_stations,
    simulate,
    trajectory_path_for,
    trajectory_stations,
    write_poses,
    write_synthetic,
)
from scaffscan.synth import build_site, generate_scaffold, scan_survey

GRID = np.array([731_250.0, 5_402_118.0, 18.0])


def _survey(seed: int, k: int) -> tuple[PointCloud, np.ndarray]:
    """``k`` stations at site-grid coordinates with points 2 to 30 m around each and the ground
    1.5 m under it: the cloud (``station`` per point) and the heads."""
    rng = np.random.default_rng(seed)
    heads = GRID + rng.uniform(-20, 20, (k, 3)) * [1, 1, 0.05]
    parts = []
    for head in heads:
        d = rng.normal(size=(2000, 3))
        d /= np.linalg.norm(d, axis=1)[:, None]
        pts = head + d * rng.uniform(2, 30, (2000, 1))
        pts[:, 2] = np.maximum(pts[:, 2], head[2] - 1.5)
        parts.append(pts)
    tag = np.repeat(np.arange(k, dtype=np.int16), 2000)
    return PointCloud(np.concatenate(parts), fields={"station": tag}), heads


def test_e57_poses_are_the_stations(tmp_path):
    cloud, heads = _survey(1, 3)
    path = tmp_path / "scan.e57"
    write_cloud(cloud, path, stations=heads)
    got, src = resolve_stations(path, read_cloud(path))
    assert src.source == "e57 poses"
    assert src.positions is not None
    np.testing.assert_allclose(src.positions, heads, atol=1e-9)
    np.testing.assert_array_equal(got["station"], cloud["station"])
    assert src.to_dict()["n"] == 3


def test_an_e57_offset_is_not_taken_for_a_scanner(tmp_path):
    cloud, _ = _survey(2, 2)
    path = tmp_path / "plain.e57"
    write_cloud(cloud, path)  # no positions: each pose carries an offset below its points
    _, src = carried_stations(path, read_cloud(path))
    assert src.source == "none"
    assert src.positions is None
    assert "no scanner position" in src.notes[0]


def test_point_source_id_and_the_poses_file(tmp_path):
    cloud, heads = _survey(3, 3)
    ids = np.asarray(cloud["station"]).astype(np.uint16)
    las = tmp_path / "merged.laz"
    # numbered as registration software often does: from 1001 on
    write_cloud(cloud.without_fields("station").with_fields(point_source_id=ids + 1001), las)
    _, bare = resolve_stations(las, read_cloud(las))  # told apart, not placed
    assert bare.source == "none"
    assert "3 stations apart" in bare.notes[0]
    write_poses(heads, poses_path_for(las))
    doc = json.loads(poses_path_for(las).read_text())
    for row in doc["stations"]:
        row["station"] += 1001
    poses_path_for(las).write_text(json.dumps(doc))
    got, src = resolve_stations(las, read_cloud(las))
    assert src.source == "poses file"
    assert src.file == str(tmp_path / "merged.poses.json")
    np.testing.assert_allclose(src.positions, heads, atol=1e-12)
    np.testing.assert_array_equal(got["station"], ids)
    # a station the poses file does not place: no positions, and says which
    doc["stations"][2]["placed"] = False
    poses_path_for(las).write_text(json.dumps(doc))
    _, src = resolve_stations(las, read_cloud(las))
    assert src.positions is None
    assert "station 1003 has no position" in src.notes[0]


def test_precedence_stations_file_then_trajectory_then_the_file(tmp_path):
    cloud, heads = _survey(4, 2)
    path = tmp_path / "scan.e57"
    write_cloud(cloud, path, stations=heads)
    given = write_stations(heads + [0, 0, 0.5], tmp_path / "st.txt")
    got, src = resolve_stations(path, cloud, stations=given)
    assert src.source == "stations file"
    np.testing.assert_allclose(src.positions, heads + [0, 0, 0.5], atol=1e-4)
    track = tmp_path / "walk.txt"
    t = np.linspace(0, 10, 101)
    rows = np.column_stack([t, GRID[0] + t, np.full_like(t, GRID[1]), np.full_like(t, GRID[2])])
    np.savetxt(track, np.column_stack([rows, np.zeros((len(t), 3)), np.ones(len(t))]))
    got, src = resolve_stations(path, cloud, trajectory=track)
    assert src.source == "trajectory"
    assert "station" not in got  # pass indices are not the trajectory's positions
    with pytest.raises(InvalidInputError, match="not both"):
        resolve_stations(path, cloud, stations=given, trajectory=track)
    short = write_stations(heads[:1], tmp_path / "one.txt")
    with pytest.raises(InvalidInputError, match="name station 1"):
        resolve_stations(path, cloud, stations=short)


def test_trajectory_taken_every_half_metre(tmp_path):
    t = np.linspace(0, 100, 2001)
    x = 0.1 * t  # 10 m of path
    track = tmp_path / "walk.csv"
    lines = ["t,x,y,z", *(f"{a},{b},2.0,1.2" for a, b in zip(t, x, strict=True))]
    track.write_text("\n".join(lines) + "\n")
    src = trajectory_stations(track)
    assert src.positions is not None
    gaps = np.linalg.norm(np.diff(src.positions, axis=0), axis=1)
    assert len(src.positions) == int(10 / TRAJECTORY_SPACING) + 1
    np.testing.assert_allclose(gaps, TRAJECTORY_SPACING, atol=0.01)
    long = tmp_path / "long.csv"
    lines = ["t,x,y,z", *(f"{a},{10 * a},0,1" for a in t)]
    long.write_text("\n".join(lines) + "\n")
    assert len(trajectory_stations(long).positions) == MAX_TRAJECTORY_STATIONS


@pytest.mark.slow
def test_inspect_records_where_the_stations_came_from(tmp_path):
    scan = simulate(n_bays=2, n_lifts=1, resolution_deg=0.2, clutter=False, rng=11)
    truth = np.array(scan.truth.metadata["stations"])
    path, _ = write_synthetic(scan, tmp_path / "site.e57")
    cloud, src = resolve_stations(path, read_cloud(path))
    np.testing.assert_allclose(src.positions, truth, atol=1e-9)
    report = inspect(cloud, stations=src, rules=None)
    meta = report.model.metadata["stations"]
    assert meta["source"] == "e57 poses"
    np.testing.assert_allclose(meta["positions"], truth, atol=1e-4)
    bare = inspect(cloud, rules=None)
    assert bare.model.metadata["stations"]["source"] == "inferred"
    assert bare.model.metadata["stations"]["positions"] is None


def _station_scans(seed: int, n: int) -> tuple[list[PointCloud], np.ndarray]:
    rng = np.random.default_rng(seed)
    site = build_site(generate_scaffold(n_bays=3, n_lifts=2, rng=rng), rng=rng)
    survey = scan_survey(site, n_stations=n, angular_resolution_deg=0.25, rng=rng)
    rel = survey.relative_poses(0)
    return list(survey.scans), np.array([p.translation for p in rel])


@pytest.mark.slow
def test_station_scans_are_registered_and_the_unplaced_named(tmp_path, boxes):
    scans, truth = _station_scans(7, 3)
    paths = []
    for i, scan in enumerate([*scans, boxes(5)]):
        paths.append(tmp_path / f"st{i}.laz")
        write_cloud(scan, paths[-1])
    cloud, src = registered_stations(paths)
    assert src.source == "registration"
    assert [u["file"] for u in src.unplaced] == ["st3.laz"]
    assert "st3.laz: not placed" in src.notes[0]
    assert src.positions is not None
    assert len(src.positions) == 3
    # registration accuracy is tests/register's; here: the positions are the poses' origins
    assert np.linalg.norm(src.positions - truth, axis=1).max() < 0.01  # metres
    assert len(cloud) == sum(len(s) for s in scans)
    np.testing.assert_array_equal(np.unique(cloud["station"]), [0, 1, 2])
    with pytest.raises(InvalidInputError, match="no station could be placed"):
        registered_stations([paths[0], paths[3]])


@pytest.mark.slow
def test_a_slam_map_with_its_trajectory(tmp_path):
    scan = simulate(n_bays=2, n_lifts=1, scanner="slam", resolution_deg=0.6, clutter=False, rng=3)
    path, _ = write_synthetic(scan, tmp_path / "walk.laz")
    track = trajectory_path_for(path)
    walk = np.array(scan.truth.metadata["trajectory"])
    src = trajectory_stations(track)
    assert src.positions is not None
    # every position the inspection takes lies on the sensor's path
    seg_a, seg_b = walk[:-1], walk[1:]
    for p in src.positions:
        d = seg_b - seg_a
        u = np.clip(np.einsum("ij,ij->i", p - seg_a, d) / np.einsum("ij,ij->i", d, d), 0, 1)
        assert np.linalg.norm(seg_a + u[:, None] * d - p, axis=1).min() < 1e-3
    cloud, src = resolve_stations(path, read_cloud(path), trajectory=track)
    report = inspect(cloud, stations=src, rules=None)
    assert report.model.metadata["stations"]["source"] == "trajectory"
    assert report.model.metadata["stations"]["n"] == len(src.positions)
