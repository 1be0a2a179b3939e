"""``scaffscan info`` on the damaged files users met: a damaged file in any format is one line on
stderr and exit code 2, with nothing else on the terminal (no traceback, no library's debug
text, no Rust backtrace); a 2-D file is described; the 3-D commands refuse it with the reason."""

from __future__ import annotations

import io
import json
import struct
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import laspy
import numpy as np
import pytest

from scaffscan.cli import main
from scaffscan.cloud import PointCloud
from scaffscan.io import write_cloud


def _las(n: int = 30) -> bytearray:
    header = laspy.LasHeader(point_format=1, version="1.2")
    las = laspy.LasData(header)
    rng = np.random.default_rng(1)
    las.x, las.y, las.z = rng.uniform(0, 5, (3, n))
    buf = io.BytesIO()
    las.write(buf)
    return bytearray(buf.getvalue())


def _vlr_hang(tmp: Path) -> Path:
    """The file that hung ``scaffscan info``: a billion VLRs, points at 227, a few bytes short."""
    raw = _las()
    struct.pack_into("<I", raw, 100, 1_200_000_000)
    p = tmp / "vlrs.las"
    p.write_bytes(bytes(raw[:-5]))
    return p


def _cut_laz(tmp: Path) -> Path:
    p = tmp / "cut.laz"
    write_cloud(PointCloud(np.random.default_rng(2).uniform(0, 5, (5000, 3))), p)
    p.write_bytes(p.read_bytes()[:3000])
    return p


def _e57_length_lie(tmp: Path) -> Path:
    p = tmp / "lie.e57"
    write_cloud(PointCloud(np.random.default_rng(3).uniform(0, 5, (50, 3))), p)
    raw = bytearray(p.read_bytes())
    struct.pack_into("<Q", raw, 16, 10**12)
    p.write_bytes(bytes(raw))
    return p


def _e57_garbage(tmp: Path) -> Path:
    p = tmp / "garbage.e57"
    write_cloud(PointCloud(np.random.default_rng(3).uniform(0, 5, (50, 3))), p)
    raw = bytearray(p.read_bytes())
    raw[1024:1100] = b"\xff" * 76  # a page's data: its checksum fails in libE57 and in e57
    p.write_bytes(bytes(raw))
    return p


def _pcd_count_lie(tmp: Path) -> Path:
    p = tmp / "lie.pcd"
    p.write_bytes(
        b"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1000000\n"
        b"HEIGHT 1\nPOINTS 1000000\nDATA binary\n" + bytes(120)
    )
    return p


def _planar_ply(tmp: Path) -> Path:
    p = tmp / "plan.ply"
    p.write_text(
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty double y\nproperty ushort n\n"
        "property double x\nend_header\n2 7 1\n3 8 4\n5 9 0\n"
    )
    return p


BAD: dict[str, tuple[Callable[[Path], Path], str]] = {
    "vlr-hang": (_vlr_hang, "declares 30 points"),
    "cut-laz": (_cut_laz, "cut.laz: "),
    "e57-length": (_e57_length_lie, "length of 1000000000000"),
    "e57-garbage": (_e57_garbage, "cannot read the E57 file"),
    "pcd-lie": (_pcd_count_lie, "declares 1000000 points"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_info_damaged_is_one_line_exit_2(
    tmp_path: Path, capfd: pytest.CaptureFixture[str], case: str
) -> None:
    make, needle = BAD[case]
    path = make(tmp_path)
    capfd.readouterr()
    assert main(["info", str(path)]) == 2
    out, err = capfd.readouterr()
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1, lines
    assert lines[0].startswith(f"scaffscan: error: {path}: ")
    assert needle in lines[0]


def test_info_the_hang_file_as_a_user_runs_it(tmp_path: Path) -> None:
    """The console script on the file that hung; the timeout only guards the test run."""
    path = _vlr_hang(tmp_path)
    proc = subprocess.run(
        [sys.executable, "-m", "scaffscan", "info", str(path)],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert proc.returncode == 2
    assert proc.stdout == ""
    assert len(proc.stderr.strip().splitlines()) == 1
    assert "Traceback" not in proc.stderr
    assert "the file is truncated" in proc.stderr


def test_info_describes_a_2d_file(tmp_path: Path, capfd: pytest.CaptureFixture[str]) -> None:
    path = _planar_ply(tmp_path)
    assert main(["info", "--json", str(path)]) == 0
    doc = json.loads(capfd.readouterr().out)
    assert doc["n_points"] == 3
    assert doc["bounds"] == [[0.0, 2.0], [4.0, 5.0]]  # x then y, though y is declared first
    assert doc["fields"] == {"n": {"dtype": "uint16", "shape": []}}
    assert "no z" in doc["note"]
    assert main(["info", str(path)]) == 0
    text = capfd.readouterr().out
    assert "0.000..4.000  2.000..5.000" in text
    assert "no z" in text


def test_inspect_refuses_a_2d_file_with_the_reason(
    tmp_path: Path, capfd: pytest.CaptureFixture[str]
) -> None:
    path = _planar_ply(tmp_path)
    assert main(["inspect", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capfd.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert "no z property" in err[0]
    assert "need x, y and z" in err[0]
    assert not (tmp_path / "out").exists() or list((tmp_path / "out").iterdir()) == []
