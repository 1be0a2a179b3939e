"""PLY specifics: encodings, property types, skipped elements, damaged headers."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from scaffscan.errors import InvalidInputError
from scaffscan.io import read_cloud, write_cloud

from .conftest import CORPUS, needs_corpus, site_cloud

HEAD = "ply\nformat {fmt} 1.0\nelement vertex {n}\nproperty double x\nproperty double y\n"
HEAD += "property double z\nproperty uchar label\nend_header\n"


def _binary(path: Path, n: int, *, declared: int | None = None, order: str = "<") -> Path:
    fmt = "binary_little_endian" if order == "<" else "binary_big_endian"
    data = np.zeros(n, dtype=[("x", order + "f8"), ("y", order + "f8"), ("z", order + "f8"),
                              ("label", "u1")])  # fmt: skip
    data["x"] = 835000.5 + np.arange(n)
    data["label"] = np.arange(n) % 7
    path.write_bytes(HEAD.format(fmt=fmt, n=n if declared is None else declared).encode()
                     + data.tobytes())  # fmt: skip
    return path


@pytest.mark.parametrize("order", ["<", ">"])
def test_binary_both_endians(tmp_path: Path, order: str) -> None:
    cloud = read_cloud(_binary(tmp_path / "b.ply", 10, order=order))
    np.testing.assert_array_equal(cloud.xyz[:, 0], 835000.5 + np.arange(10))
    assert cloud["label"].tolist() == [i % 7 for i in range(10)]


def test_truncated_binary(tmp_path: Path) -> None:
    p = _binary(tmp_path / "t.ply", 100)
    p.write_bytes(p.read_bytes()[:-500])
    with pytest.raises(InvalidInputError, match=r"t\.ply: .*declares 100 vertices.*truncated"):
        read_cloud(p)


def test_header_count_1e11_does_not_allocate(tmp_path: Path) -> None:
    p = _binary(tmp_path / "huge.ply", 10, declared=10**11)
    with pytest.raises(InvalidInputError, match=r"declares 100000000000 vertices"):
        read_cloud(p)


def test_ascii_with_faces_and_char_colour(tmp_path: Path) -> None:
    p = tmp_path / "a.ply"
    p.write_text(
        "ply\nformat ascii 1.0\ncomment x\nelement vertex 2\nproperty float x\nproperty float y\n"
        "property float z\nproperty uchar red\nproperty uchar green\nproperty char blue\n"
        "property float scalar_Intensity\nelement face 1\nproperty list uchar int vertex_indices\n"
        "end_header\n1 2 3 10 20 -1 0.5\n4 5 6 30 40 50 1.5\n3 0 1 1\n"
    )
    cloud = read_cloud(p)
    assert cloud["rgb"].tolist() == [[10, 20, 255], [30, 40, 50]]
    assert cloud["intensity"].tolist() == [0.5, 1.5]


def test_ascii_too_few_rows(tmp_path: Path) -> None:
    p = tmp_path / "few.ply"
    p.write_text(HEAD.format(fmt="ascii", n=3) + "1 2 3 4\n" * 2 + "9 9 9 9 9 9 9 9 9 9 9 9\n")
    with pytest.raises(InvalidInputError, match=r"few\.ply: "):
        read_cloud(p)


@needs_corpus
def test_missing_z_is_clear() -> None:
    with pytest.raises(InvalidInputError, match=r"sized_dims\.ply: no z property .*x, y, j, i"):
        read_cloud(CORPUS / "pdal__sized_dims.ply")


@needs_corpus
def test_vcglib_char_blue() -> None:
    cloud = read_cloud(CORPUS / "pdal__text_extradim.ply")
    assert cloud["rgb"].tolist() == [[63, 200, 64]]
    assert cloud["normal"].shape == (1, 3)
    assert cloud["omg"].tolist() == [1234]


def test_not_ply(tmp_path: Path) -> None:
    p = tmp_path / "n.ply"
    p.write_text("solid cube\n")
    with pytest.raises(InvalidInputError, match=r"n\.ply: not a PLY file"):
        read_cloud(p)


def test_header_cut_off(tmp_path: Path) -> None:
    p = tmp_path / "h.ply"
    p.write_text("ply\nformat ascii 1.0\nelement vertex 3\nproperty fl")
    with pytest.raises(InvalidInputError, match=r"h\.ply: .*PLY header"):
        read_cloud(p)


def test_written_header_is_binary_double(tmp_path: Path) -> None:
    write_cloud(site_cloud(5), tmp_path / "w.ply")
    head = (tmp_path / "w.ply").read_bytes().split(b"end_header")[0].decode()
    assert "format binary_little_endian 1.0" in head
    assert "property double x" in head
    assert "property uchar red" in head
    assert "property float nx" in head
