"""LAS / LAZ specifics: precision, colour depth, extra bytes, chunking, damaged headers."""

from __future__ import annotations

import struct
from pathlib import Path

import laspy
import numpy as np
import pytest

from scaffscan.cloud import PointCloud
from scaffscan.errors import InvalidInputError
from scaffscan.io import _las, read_cloud, write_cloud

from .conftest import CORPUS, needs_corpus, site_cloud


def _las_file(path: Path, *, n: int = 20, rgb: np.ndarray | None = None) -> Path:
    header = laspy.LasHeader(point_format=3 if rgb is not None else 1, version="1.2")
    header.scales = [0.001, 0.001, 0.001]
    header.offsets = [835000, 817000, 0]
    las = laspy.LasData(header)
    las.x = 835000.123 + np.arange(n) * 0.01
    las.y = 817000.456 + np.zeros(n)
    las.z = np.linspace(0, 2, n)
    las.intensity = np.arange(n, dtype=np.uint16)
    if rgb is not None:
        las.red, las.green, las.blue = rgb[:, 0], rgb[:, 1], rgb[:, 2]
    las.write(path)
    return path


def test_site_grid_precision(tmp_path: Path) -> None:
    cloud = PointCloud([[835000.1234, 817000.4567, 12.3456], [835000.1235, 817000.4566, 0.0]])
    write_cloud(cloud, tmp_path / "p.las")
    back = read_cloud(tmp_path / "p.las")
    np.testing.assert_allclose(back.xyz, cloud.xyz, rtol=0, atol=0.00005)


def test_foreign_file_fields(tmp_path: Path) -> None:
    rgb = np.tile(np.array([[0, 32768, 65535]], np.uint16), (20, 1))
    back = read_cloud(_las_file(tmp_path / "f.las", rgb=rgb))
    assert set(back.field_names) >= {"intensity", "gps_time", "classification", "rgb"}
    assert back["rgb"][0].tolist() == [0, 128, 255]  # 16-bit colour scaled to 8 bits
    assert back["intensity"].tolist() == list(range(20))
    np.testing.assert_allclose(back.xyz[:, 0], 835000.123 + np.arange(20) * 0.01, atol=1e-9)


def test_8bit_colour_in_16bit_fields_kept(tmp_path: Path) -> None:
    rgb = np.tile(np.array([[3, 200, 255]], np.uint16), (20, 1))
    assert read_cloud(_las_file(tmp_path / "f.las", rgb=rgb))["rgb"][0].tolist() == [3, 200, 255]


def test_chunked_read(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    cloud = site_cloud(1000)
    write_cloud(cloud, tmp_path / "c.laz")
    monkeypatch.setattr(_las, "_CHUNK", 64)  # 16 chunks, the last one short
    back = read_cloud(tmp_path / "c.laz")
    np.testing.assert_allclose(back.xyz, cloud.xyz, atol=0.0001)
    np.testing.assert_array_equal(back["label"], cloud["label"])


@needs_corpus
def test_extra_bytes_array_dims() -> None:
    cloud = read_cloud(CORPUS / "laspy__extrabytes.las")
    assert cloud["colors"].shape == (1065, 3)
    assert cloud["colors"].dtype == np.uint16
    assert cloud["reserved"].shape == (1065, 7)
    assert cloud["flags"].dtype == np.int8
    assert cloud["flags"].shape == (1065, 2)
    np.testing.assert_array_equal(cloud["colors"], cloud["rgb"])  # the same 8-bit colours


@needs_corpus
def test_pf8_laz_with_extra_bytes() -> None:
    cloud = read_cloud(CORPUS / "laspy__append-bug.laz")
    assert {"deviation", "extrabytes", "rgb", "gps_time"} <= set(cloud.field_names)


def test_scale_zero(tmp_path: Path) -> None:
    p = _las_file(tmp_path / "s.las")
    raw = bytearray(p.read_bytes())
    raw[131:139] = struct.pack("<d", 0.0)  # x scale factor
    p.write_bytes(bytes(raw))
    with pytest.raises(InvalidInputError, match=r"s\.las: the header's x scale is \[0\.0"):
        read_cloud(p)


def test_truncated(tmp_path: Path) -> None:
    p = _las_file(tmp_path / "t.las", n=100)
    p.write_bytes(p.read_bytes()[:-700])
    with pytest.raises(InvalidInputError, match=r"t\.las: .*declares 100 points.*truncated"):
        read_cloud(p)


def test_header_count_lie_does_not_allocate(tmp_path: Path) -> None:
    p = _las_file(tmp_path / "big.las")
    raw = bytearray(p.read_bytes())
    raw[107:111] = struct.pack("<I", 4_000_000_000)  # legacy point count
    p.write_bytes(bytes(raw))
    with pytest.raises(InvalidInputError, match=r"declares 4000000000 points"):
        read_cloud(p)


def test_truncated_laz(tmp_path: Path) -> None:
    p = tmp_path / "t.laz"
    write_cloud(site_cloud(5000), p)
    p.write_bytes(p.read_bytes()[: p.stat().st_size // 2])
    with pytest.raises(InvalidInputError, match=r"^.*t\.laz: "):
        read_cloud(p)


def test_garbage(tmp_path: Path) -> None:
    p = tmp_path / "g.las"
    p.write_bytes(b"this is not a las file at all" * 20)
    with pytest.raises(InvalidInputError, match=r"g\.las: not a LAS file \(it does not start"):
        read_cloud(p)


def test_wide_extent_coarser_scale(tmp_path: Path) -> None:
    cloud = PointCloud([[0.0, 0.0, 0.0], [300_000.0, 1.0, 2.0]])  # 300 km: 0.1 mm overflows
    write_cloud(cloud, tmp_path / "w.las")
    np.testing.assert_allclose(read_cloud(tmp_path / "w.las").xyz, cloud.xyz, atol=0.001)


@pytest.mark.parametrize("point_format", range(11))
@pytest.mark.parametrize("suffix", [".las", ".laz"])
def test_every_point_format_reads(tmp_path: Path, point_format: int, suffix: str) -> None:
    version = "1.2" if point_format <= 3 else "1.3" if point_format <= 5 else "1.4"
    header = laspy.LasHeader(point_format=point_format, version=version)
    header.scales = [0.0001] * 3
    header.offsets = [835000, 817000, 0]
    las = laspy.LasData(header)
    n = 50
    rng = np.random.default_rng(point_format)
    xyz = np.c_[835000 + rng.uniform(0, 20, n), 817000 + rng.uniform(0, 5, n), rng.uniform(0, 8, n)]
    las.x, las.y, las.z = xyz.T
    las.intensity = rng.integers(0, 65535, n).astype(np.uint16)
    has_rgb = "red" in las.point_format.dimension_names
    if has_rgb:
        rgb = rng.integers(0, 65535, (n, 3)).astype(np.uint16)
        las.red, las.green, las.blue = rgb.T
    path = tmp_path / f"pf{point_format}{suffix}"
    las.write(path)
    cloud = read_cloud(path)
    assert len(cloud) == n
    np.testing.assert_allclose(cloud.xyz, xyz, atol=1e-4)
    np.testing.assert_array_equal(cloud["intensity"], las.intensity)
    assert ("rgb" in cloud) == has_rgb
