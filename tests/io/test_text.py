"""Text clouds: headers, separators, column heuristics, PTS rules, bad rows, speed."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from scaffscan.errors import InvalidInputError
from scaffscan.io import read_cloud

from .conftest import CORPUS, needs_corpus


@pytest.mark.parametrize(
    "text",
    [
        "//X,Y,Z,R,G,B,Nx,Ny,Nz\n835000.1,1,2,10,20,30,0,0,1\n835000.2,1,2,40,50,60,0,1,0\n",
        "X;Y;Z;Red;Green;Blue;Nx;Ny;Nz\n835000.1;1;2;10;20;30;0;0;1\n835000.2;1;2;40;50;60;0;1;0\n",
        "x\ty\tz\tr\tg\tb\tnx\tny\tnz\n835000.1\t1\t2\t10\t20\t30\t0\t0\t1\n"
        "\n835000.2\t1\t2\t40\t50\t60\t0\t1\t0\n",
    ],
)
def test_headers_and_separators(tmp_path: Path, text: str) -> None:
    p = tmp_path / "h.txt"
    p.write_text(text)
    cloud = read_cloud(p)
    assert cloud.xyz[:, 0].tolist() == [835000.1, 835000.2]
    assert cloud["rgb"].tolist() == [[10, 20, 30], [40, 50, 60]]
    assert cloud["normal"].tolist() == [[0, 0, 1], [0, 1, 0]]


def test_extra_columns_by_header_name(tmp_path: Path) -> None:
    p = tmp_path / "e.csv"
    p.write_text("X,Y,Z,Intensity,Scalar field #1,label\n1,2,3,100,0.5,4\n")
    cloud = read_cloud(p)
    assert cloud["intensity"].tolist() == [100]
    assert cloud["scalar_field__1"].tolist() == [0.5]
    assert cloud["label"].tolist() == [4]


@pytest.mark.parametrize(
    ("row", "fields"),
    [
        ("1 2 3", ()),
        ("1 2 3 40", ("intensity",)),
        ("1 2 3 10 20 30", ("rgb",)),
        ("1 2 3 0.0 0.6 0.8", ("normal",)),
        ("1 2 3 7 10 20 30", ("intensity", "rgb")),
        ("1 2 3 7.5 1000 2 3 9", ("col3", "col4", "col5", "col6", "col7")),
    ],
)
def test_no_header_heuristics(tmp_path: Path, row: str, fields: tuple[str, ...]) -> None:
    p = tmp_path / "n.xyz"
    p.write_text(row + "\n" + row + "\n")
    assert sorted(read_cloud(p).field_names) == sorted(fields)


def test_malformed_row_names_the_line(tmp_path: Path) -> None:
    p = tmp_path / "bad.xyz"
    p.write_text("x y z\n" + "1 2 3\n" * 15 + "abc\n" + "1 2 3\n")
    with pytest.raises(InvalidInputError, match=r"^.*bad\.xyz: line 17: expected 3 numeric "
                       r"columns, got 'abc'"):  # fmt: skip
        read_cloud(p)


def test_ragged_row(tmp_path: Path) -> None:
    p = tmp_path / "r.csv"
    p.write_text("1,2,3\n4,5,6\n7,8\n")
    with pytest.raises(InvalidInputError, match=r"r\.csv: line 3: expected 3 numeric columns"):
        read_cloud(p)


def test_header_only_is_empty(tmp_path: Path) -> None:
    p = tmp_path / "h.csv"
    p.write_text("x,y,z\n")
    assert len(read_cloud(p)) == 0


def test_blank_file(tmp_path: Path) -> None:
    p = tmp_path / "b.xyz"
    p.write_text("\n\n  \n")
    with pytest.raises(InvalidInputError, match=r"b\.xyz: the file holds no data rows"):
        read_cloud(p)


def test_pts_count_and_intensity_shift(tmp_path: Path) -> None:
    p = tmp_path / "s.pts"
    p.write_text("2\n1 2 3 -2048 1 2 3\n4 5 6 2047 4 5 6\n7 8 9 0 7 8 9\n")
    cloud = read_cloud(p)
    assert len(cloud) == 2
    assert cloud["intensity"].tolist() == [0, 4095]


def test_pts_too_few_rows(tmp_path: Path) -> None:
    p = tmp_path / "f.pts"
    p.write_text("5\n1 2 3\n4 5 6\n")
    with pytest.raises(InvalidInputError, match=r"f\.pts: the count line says 5 points"):
        read_cloud(p)


@needs_corpus
def test_pdal_pts_intensity() -> None:
    cloud = read_cloud(CORPUS / "pdal__autzen.pts")
    assert cloud["intensity"][0] == -1613 + 2048
    assert cloud["rgb"][0].tolist() == [52, 70, 64]


def test_large_file(tmp_path: Path) -> None:
    rng = np.random.default_rng(1)
    table = np.column_stack([835000 + rng.random(200_000), rng.random((200_000, 3))])
    p = tmp_path / "big.txt"
    np.savetxt(p, table, fmt="%.4f")
    cloud = read_cloud(p)
    np.testing.assert_allclose(cloud.xyz[:, 0], table[:, 0], atol=1e-4)
