"""E57 scan poses: written where the scanner stood, read back from the XML section alone."""

from __future__ import annotations

import numpy as np
import pytest

from scaffscan.cloud import PointCloud
from scaffscan.errors import InvalidInputError
from scaffscan.geometry import RigidTransform
from scaffscan.io import read_cloud, read_e57_poses, write_cloud, write_e57_stations

GRID = np.array([512_345.0, 6_123_456.0, 42.0])


def _survey(seed: int, k: int) -> tuple[PointCloud, np.ndarray]:
    """``k`` stations at site-grid coordinates, each with points 2 to 30 m around it and the
    ground 1.5 m under it; the cloud with ``station`` and ``intensity``, and the heads."""
    rng = np.random.default_rng(seed)
    heads = GRID + rng.uniform(-20, 20, (k, 3)) * [1, 1, 0.05]
    parts, tags = [], []
    for i, head in enumerate(heads):
        d = rng.normal(size=(3000, 3))
        d /= np.linalg.norm(d, axis=1)[:, None]
        pts = head + d * rng.uniform(2, 30, (3000, 1))
        pts[:, 2] = np.maximum(pts[:, 2], head[2] - 1.5)
        parts.append(pts)
        tags.append(np.full(len(pts), i, dtype=np.int16))
    xyz = np.concatenate(parts)
    fields = {"station": np.concatenate(tags), "intensity": rng.uniform(0, 1, len(xyz))}
    return PointCloud(xyz, fields=fields), heads


def test_write_cloud_puts_each_scanner_in_its_pose(tmp_path):
    cloud, heads = _survey(4, 3)
    path = tmp_path / "survey.e57"
    write_cloud(cloud, path, stations=heads)
    poses = read_e57_poses(path)
    assert len(poses) == 3
    for pose, head in zip(poses, heads, strict=True):
        assert pose is not None
        np.testing.assert_array_equal(pose.translation, head)
        np.testing.assert_allclose(pose.rotation, np.eye(3), atol=1e-12)
    back = read_cloud(path)  # the points relative to their scanner: single precision kept
    np.testing.assert_array_equal(back["station"], cloud["station"])
    assert np.abs(back.xyz - cloud.xyz).max() < 1e-5


def test_without_positions_the_offset_lies_below_every_point(tmp_path):
    cloud, _ = _survey(5, 2)
    path = tmp_path / "plain.e57"
    write_cloud(cloud, path)
    for i, pose in enumerate(read_e57_poses(path)):
        assert pose is not None
        own = cloud.xyz[cloud["station"] == i]
        assert (pose.translation <= own.min(axis=0)).all()  # never a scanner's position
    assert np.abs(read_cloud(path).xyz - cloud.xyz).max() < 1e-5


def test_station_scans_keep_their_poses(tmp_path):
    rng = np.random.default_rng(9)
    scans = [PointCloud(rng.normal(size=(500, 3)) * 8) for _ in range(3)]
    poses = [
        RigidTransform.from_yaw_deg(
            float(rng.uniform(0, 360)), translation=GRID + rng.normal(size=3)
        )
        for _ in range(3)
    ]
    path = write_e57_stations(scans, poses, tmp_path / "stations.e57")
    got = read_e57_poses(path)
    for g, p in zip(got, poses, strict=True):
        assert g is not None
        np.testing.assert_allclose(g.translation, p.translation, atol=1e-9)
        np.testing.assert_allclose(g.rotation, p.rotation, atol=1e-9)
    merged = read_cloud(path)
    np.testing.assert_allclose(merged.xyz[:500], poses[0].apply(scans[0].xyz), atol=1e-4)


def test_bad_files_are_refused(tmp_path):
    cloud, heads = _survey(6, 2)
    path = tmp_path / "s.e57"
    write_cloud(cloud, path, stations=heads)
    cut = tmp_path / "cut.e57"
    cut.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    with pytest.raises(InvalidInputError, match=r"cut\.e57.*truncated"):
        read_e57_poses(cut)
    other = tmp_path / "other.e57"
    other.write_bytes(b"PLY\n" + bytes(100))
    with pytest.raises(InvalidInputError, match=r"other\.e57: not an E57 file"):
        read_e57_poses(other)
    with pytest.raises(InvalidInputError, match="no such file"):
        read_e57_poses(tmp_path / "none.e57")
    with pytest.raises(InvalidInputError, match="one position a station"):
        write_cloud(cloud, tmp_path / "few.e57", stations=heads[:1])
    assert not (tmp_path / "few.e57").exists()
