"""register_stations: simulate a survey of station scans in their own frames, move each by a
random pose, recover the true poses; a scan of elsewhere is reported, not placed."""

from __future__ import annotations

import json

import numpy as np
import pytest

from scaffscan.cli import main
from scaffscan.cloud import PointCloud
from scaffscan.errors import InvalidInputError
from scaffscan.geometry import RigidTransform
from scaffscan.io import read_cloud, write_cloud
from scaffscan.register import (
    Registration,
    StationParams,
    UnplacedStation,
    register_stations,
)
from scaffscan.synth import StationSurvey, build_site, generate_scaffold, scan_survey

TOL_MM = 5.0
TOL_DEG = 0.05


def _survey(seed: int, n: int, step: float) -> StationSurvey:
    rng = np.random.default_rng(seed)
    site = build_site(generate_scaffold(n_bays=3, n_lifts=2, rng=rng), rng=rng)
    return scan_survey(site, n_stations=n, angular_resolution_deg=step, rng=rng)


def _moved(survey: StationSurvey, seed: int) -> tuple[list[PointCloud], list[RigidTransform]]:
    """Each scan turned by a further random heading about its scanner (the scanner stays at
    the origin, as it writes its scans), on top of the survey's random headings; the site's
    frame moved by an offset of up to 1 km. Returns the scans and each one's pose."""
    rng = np.random.default_rng(seed)
    site = RigidTransform.from_yaw_deg(float(rng.uniform(0, 360)), translation=[850e3, 820e3, 40])
    scans, poses = [], []
    for scan, pose in zip(survey.scans, survey.poses, strict=True):
        M = RigidTransform.from_yaw_deg(float(rng.uniform(0, 360)))
        scans.append(scan.transformed(M))
        poses.append(site @ pose @ M.inverse())
    return scans, poses


def _errors(reg: Registration, poses: list[RigidTransform]) -> list[tuple[float, float]]:
    """Each placed station's position error (mm) and rotation error (deg) in the reference
    station's frame."""
    inv = poses[reg.reference].inverse()
    out = []
    for est, true in zip(reg.poses, poses, strict=True):
        assert est is not None
        rel = inv @ true
        moved = est.apply(np.zeros((1, 3)))[0] - rel.apply(np.zeros((1, 3)))[0]
        out.append((1000 * float(np.linalg.norm(moved)), (est.inverse() @ rel).angle_deg))
    return out


@pytest.fixture(scope="module")
def survey() -> StationSurvey:
    return _survey(7, 4, 0.2)


@pytest.mark.slow
def test_survey_recovered_from_random_poses(survey):
    scans, poses = _moved(survey, seed=3)
    reg = register_stations(scans)
    assert reg, reg.unplaced
    errors = _errors(reg, poses)
    assert len(errors) == 4
    worst_mm = max(e[0] for e in errors)
    worst_deg = max(e[1] for e in errors)
    assert worst_mm < TOL_MM, errors
    assert worst_deg < TOL_DEG, errors
    assert any(p.used for p in reg.pairs)
    for p in reg.pairs:
        if p.used:
            assert p.overlap >= StationParams().min_overlap
            assert p.rmse < 0.01
    # merged: every point once, station by station, in the input order
    merged = reg.merge(scans)
    assert len(merged) == sum(len(s) for s in scans)
    assert np.array_equal(merged["station"], np.repeat(np.arange(4), [len(s) for s in scans]))
    first = len(scans[0])
    np.testing.assert_allclose(merged.xyz[:first], scans[0].xyz, atol=1e-9)
    doc = json.loads(json.dumps(reg.to_dict(), allow_nan=False))
    assert [s["station"] for s in doc["stations"]] == [0, 1, 2, 3]


def _elsewhere(n: int, seed: int) -> PointCloud:
    """A scan of somewhere else: points on the faces of a few random boxes around the origin."""
    rng = np.random.default_rng(seed)
    parts = []
    for _ in range(6):
        centre = rng.uniform(-12, 12, 3) * [1, 1, 0.2]
        size = rng.uniform(0.5, 4, 3)
        p = rng.uniform(-0.5, 0.5, (n // 6, 3))
        face = rng.integers(0, 3, len(p))
        p[np.arange(len(p)), face] = rng.choice([-0.5, 0.5], len(p))
        parts.append(centre + p * size)
    ground = np.column_stack([rng.uniform(-20, 20, (n // 2, 2)), np.full(n // 2, -1.5)])
    return PointCloud(
        np.concatenate([*parts, ground]) + rng.normal(0, 0.002, (n // 6 * 6 + n // 2, 3))
    )


@pytest.mark.slow
def test_station_overlapping_nothing_is_reported(survey):
    scans = [*survey.scans[:3], _elsewhere(60_000, seed=5)]
    reg = register_stations(scans)
    assert not reg
    assert [u.station for u in reg.unplaced] == [3]
    u = reg.unplaced[0]
    assert isinstance(u, UnplacedStation)
    assert not u
    assert "station 3" in u.reason
    assert "overlaps no other station" in u.reason
    assert reg.poses[3] is None
    assert all(p is not None for p in reg.poses[:3])
    with pytest.raises(InvalidInputError, match="station 3"):
        reg.merge(scans)


def test_bad_input_raises():
    far = np.random.default_rng(0).normal(size=(5000, 3)) + [500.0, 0.0, 0.0]
    with pytest.raises(InvalidInputError, match="station 1: its nearest point lies 49"):
        register_stations([np.random.default_rng(0).normal(size=(5000, 3)), far])
    with pytest.raises(InvalidInputError, match="at least two"):
        register_stations([np.zeros((5000, 3))])
    with pytest.raises(InvalidInputError, match="station 1: holds 10 points"):
        register_stations([np.random.default_rng(0).normal(size=(5000, 3)), np.zeros((10, 3))])
    bad = np.random.default_rng(0).normal(size=(5000, 3))
    bad[3] = np.nan
    with pytest.raises(InvalidInputError, match="station 0: holds NaN"):
        register_stations([bad, bad])
    with pytest.raises(InvalidInputError, match="min_overlap"):
        StationParams(min_overlap=1.5)
    with pytest.raises(InvalidInputError, match="fine_voxel"):
        StationParams(fine_voxel=0.0)


@pytest.fixture(scope="module")
def station_files(tmp_path_factory, survey):
    folder = tmp_path_factory.mktemp("stations")
    paths = []
    for i, scan in enumerate(survey.scans[:3]):
        p = folder / f"station{i}.laz"
        write_cloud(scan, p)
        paths.append(str(p))
    return folder, paths


@pytest.mark.slow
def test_cli_register_round_trip(station_files, survey, capsys):
    folder, paths = station_files
    out, poses, e57 = folder / "merged.laz", folder / "poses.json", folder / "survey.e57"
    argv = ["--out", str(out), "--poses", str(poses), "--e57", str(e57), "--quiet"]
    code = main(["register", *paths, *argv])
    assert code == 0, capsys.readouterr().err
    merged = read_cloud(out)
    sizes = [len(s) for s in survey.scans[:3]]
    assert len(merged) == sum(sizes)
    expected = np.repeat(np.arange(3), sizes)
    assert np.array_equal(merged["station"], expected)
    assert np.array_equal(merged["point_source_id"], expected)
    doc = json.loads(poses.read_text())
    assert [s["file"] for s in doc["stations"]] == ["station0.laz", "station1.laz", "station2.laz"]
    truth = survey.relative_poses(0)
    for st, true in zip(doc["stations"], truth, strict=False):
        est = RigidTransform.from_matrix(st["matrix"])
        assert np.linalg.norm(est.translation - true.translation) < TOL_MM / 1000
        assert (est.inverse() @ true).angle_deg < TOL_DEG
    # the first station's points are where they were (its frame is the merged one), to the
    # LAZ scale of 0.1 mm
    np.testing.assert_allclose(merged.xyz[: sizes[0]], survey.scans[0].xyz, atol=1e-4)
    # the E57 holds each scan in its frame with its pose: read back, it is the merged cloud
    back = read_cloud(e57)
    assert np.array_equal(back["station"], expected)
    np.testing.assert_allclose(back.xyz, merged.xyz, atol=2e-4)


def test_cli_register_bad_input_writes_nothing(tmp_path, station_files, capsys):
    _, paths = station_files
    out = tmp_path / "merged.laz"
    missing = str(tmp_path / "nope.laz")
    assert main(["register", paths[0], missing, "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert "nope.laz" in err
    assert main(["register", paths[0], "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert "two or more" in err
    no_dir = tmp_path / "absent" / "merged.laz"
    assert main(["register", *paths[:2], "--out", str(no_dir), "--quiet"]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == []


@pytest.mark.slow
def test_cli_register_refuses_a_station_it_cannot_place(tmp_path, station_files, capsys):
    _, paths = station_files
    other = tmp_path / "elsewhere.laz"
    write_cloud(_elsewhere(60_000, seed=5), other)
    out, poses = tmp_path / "merged.laz", tmp_path / "poses.json"
    argv = ["register", *paths, str(other), "--out", str(out), "--poses", str(poses), "--quiet"]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert err.startswith("scaffscan: error: elsewhere.laz: station 3 overlaps no other station")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["elsewhere.laz"]
