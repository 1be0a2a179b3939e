"""The shared corpus of real files: every readable file gives the manifest's count and the
bounds an independent reader gives; every malformed one is refused in one line.

References, none of them scaffscan's code: the LAS header's own bounds (written by the tool that
made the file; within half a scale step), the ``e57`` wheel (Rust, poses applied) for E57,
plyfile for PLY, numpy's text reader for text files and PCD (the three PCD encodings hold one
cloud, read from its ascii twin).
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import numpy.typing as npt
import pytest

from scaffscan.errors import InvalidInputError
from scaffscan.io import PlanarCloudError, read_cloud

from .conftest import CORPUS, needs_corpus


def _rows() -> list[dict[str, str]]:
    path = CORPUS / "MANIFEST.tsv"
    if not path.is_file():
        return []
    with open(path, newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f, delimiter="\t"))


def _malformed(row: dict[str, str]) -> bool:
    return (
        row["notes"].startswith("MALFORMED") and "points themselves are intact" not in row["notes"]
    )


def reference_bounds(path: Path) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], float]:
    """(lower corner, upper corner, tolerance in metres) from a reader that is not scaffscan's."""
    suffix = path.suffix.lower()
    if suffix in (".las", ".laz"):
        import laspy

        with laspy.open(path) as r:
            h = r.header
            return np.asarray(h.mins), np.asarray(h.maxs), float(np.max(h.scales)) / 2 + 1e-9
    if suffix == ".e57":
        import e57

        xyz = np.asarray(e57.read_points(str(path)).points, dtype=np.float64)
        return xyz.min(axis=0), xyz.max(axis=0), 1e-6
    if suffix == ".ply":
        import plyfile

        v = plyfile.PlyData.read(str(path))["vertex"].data
        xyz = np.c_[v["x"], v["y"], v["z"]].astype(np.float64)
        return xyz.min(axis=0), xyz.max(axis=0), 0.0
    if suffix == ".pcd":
        twin = path.with_name("pypcd4__ascii.pcd") if "pypcd4__binary" in path.name else path
        lines = twin.read_text().splitlines()
        start = next(i for i, s in enumerate(lines) if s.startswith("DATA")) + 1
        names = next(s.split()[1:] for s in lines if s.startswith("FIELDS"))
        table = np.loadtxt(lines[start:], ndmin=2)
        xyz = table[:, [names.index(a) for a in "xyz"]]
        xyz = xyz[np.isfinite(xyz).all(axis=1)]
        return xyz.min(axis=0), xyz.max(axis=0), 1e-6
    lines = [s for s in path.read_text().splitlines() if s.strip()]
    if suffix == ".pts":
        count = int(lines[0])
        rows = lines[1 : 1 + count]
    else:
        rows = lines[1:] if not lines[0].replace(",", " ").split()[0][0].isdigit() else lines
    sep = "," if "," in rows[0] else None
    xyz = np.array([[float(t) for t in r.split(sep)[:3]] for r in rows])
    return xyz.min(axis=0), xyz.max(axis=0), 1e-9


@needs_corpus
@pytest.mark.parametrize("row", _rows() or [None], ids=lambda r: r["file"] if r else "none")
def test_count_and_bounds(row: dict[str, str] | None) -> None:
    assert row is not None, f"{CORPUS}: no MANIFEST.tsv"
    path = CORPUS / row["file"]
    if _malformed(row):
        with pytest.raises(InvalidInputError) as info:
            read_cloud(path)
        assert str(info.value).startswith(f"{path}: ")
        assert "\n" not in str(info.value)
        return
    planar: PlanarCloudError | None = None
    try:
        cloud = read_cloud(path)
    except PlanarCloudError as exc:  # x and y only: described, refused by the 3-D readers
        planar = exc
    if planar is not None:
        assert len(planar.xy) == int(row["point_count"])
        return
    assert len(cloud) == int(row["point_count"])
    if len(cloud) == 0:
        return
    lo, hi, tol = reference_bounds(path)
    np.testing.assert_allclose(cloud.bounds[0], lo, rtol=0, atol=tol)
    np.testing.assert_allclose(cloud.bounds[1], hi, rtol=0, atol=tol)
