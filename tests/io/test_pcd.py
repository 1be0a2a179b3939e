"""PCD specifics: the three encodings, packed colour, organized clouds, damaged files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from scaffscan.errors import InvalidInputError
from scaffscan.io import _pcd, read_cloud

from .conftest import CORPUS, needs_corpus, site_cloud


@needs_corpus
def test_three_encodings_agree() -> None:
    clouds = [
        read_cloud(CORPUS / f"pypcd4__{k}.pcd") for k in ("ascii", "binary", "binary_compressed")
    ]
    for c in clouds[1:]:
        np.testing.assert_allclose(c.xyz, clouds[0].xyz, atol=1e-5)
        np.testing.assert_array_equal(c["rgb"], clouds[0]["rgb"])


def test_compressed_round_trip(tmp_path: Path) -> None:
    cloud = site_cloud(300)
    p = tmp_path / "c.pcd"
    _pcd.write_pcd(cloud, p, str(p), data="binary_compressed")
    back = read_cloud(p)
    np.testing.assert_array_equal(back.xyz, cloud.xyz)
    for name in cloud.field_names:
        np.testing.assert_array_equal(back[name], cloud[name], err_msg=name)


def test_organized_nan_dropped(tmp_path: Path) -> None:
    p = tmp_path / "o.pcd"
    p.write_text(
        "VERSION 0.7\nFIELDS x y z intensity\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 1\n"
        "WIDTH 2\nHEIGHT 2\nPOINTS 4\nDATA ascii\n0 0 0 1\nnan nan nan 2\n1 1 1 3\nnan nan nan 4\n"
    )
    cloud = read_cloud(p)
    assert len(cloud) == 2
    assert cloud["intensity"].tolist() == [1, 3]


def _binary(path: Path, n: int, *, points: int | None = None) -> Path:
    data = np.arange(n * 3, dtype="<f4").tobytes()
    head = (
        "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
        f"WIDTH {points or n}\nHEIGHT 1\nPOINTS {points or n}\nDATA binary\n"
    )
    path.write_bytes(head.encode() + data)
    return path


def test_truncated_binary(tmp_path: Path) -> None:
    p = _binary(tmp_path / "t.pcd", 100)
    p.write_bytes(p.read_bytes()[:-100])
    with pytest.raises(InvalidInputError, match=r"t\.pcd: .*declares 100 points.*truncated"):
        read_cloud(p)


def test_count_lie_does_not_allocate(tmp_path: Path) -> None:
    p = _binary(tmp_path / "big.pcd", 10, points=10**11)
    with pytest.raises(InvalidInputError, match=r"declares 100000000000 points"):
        read_cloud(p)


def test_compressed_size_lie(tmp_path: Path) -> None:
    p = tmp_path / "c.pcd"
    _pcd.write_pcd(site_cloud(50), p, str(p), data="binary_compressed")
    p.write_bytes(p.read_bytes()[:-40])
    with pytest.raises(InvalidInputError, match=r"c\.pcd: the compressed PCD block needs"):
        read_cloud(p)


def test_points_disagree_with_width(tmp_path: Path) -> None:
    p = tmp_path / "w.pcd"
    p.write_text("VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 3\nHEIGHT 1\n"
                 "POINTS 5\nDATA ascii\n1 2 3\n")  # fmt: skip
    with pytest.raises(InvalidInputError, match=r"POINTS 5 is not WIDTH x HEIGHT"):
        read_cloud(p)


@needs_corpus
def test_cut_header() -> None:
    with pytest.raises(InvalidInputError, match=r"ascii_invalid_header\.pcd: .*header"):
        read_cloud(CORPUS / "pypcd4__ascii_invalid_header.pcd")
