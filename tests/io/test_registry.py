"""The registry and the public entry points: suffixes, round trips, bad paths, atomic writes."""

from __future__ import annotations

import csv
import os
import stat
from pathlib import Path

import numpy as np
import pytest

from scaffscan.cloud import PointCloud
from scaffscan.errors import InvalidInputError, UnsupportedFormatError
from scaffscan.io import SUPPORTED_FORMATS, _registry, cloud_format, read_cloud, write_cloud

from .conftest import CORPUS, needs_corpus, site_cloud

# which fields each format keeps (E57: xyz, intensity, rgb, station; PTS: intensity, rgb)
ALL = ("intensity", "rgb", "normal", "label", "component", "station")
KEPT = {"e57": ("intensity", "rgb", "station"), "pts": ("intensity", "rgb")}


def test_supported_formats() -> None:
    assert SUPPORTED_FORMATS == ("las", "laz", "ply", "pcd", "e57", "xyz", "pts", "csv", "txt")


@pytest.mark.parametrize(
    ("name", "fmt"), [("a.las", "las"), ("B.LAZ", "laz"), ("dir.v2/c.Ply", "ply"), ("d.TXT", "txt")]
)
def test_cloud_format_from_suffix(name: str, fmt: str) -> None:
    assert cloud_format(name) == fmt


@pytest.mark.parametrize("name", ["scan.obj", "scan", "scan.las.bak"])
def test_unknown_suffix_lists_supported(name: str) -> None:
    with pytest.raises(UnsupportedFormatError, match=r"^scan.*\.las, \.laz, \.ply.*\.txt"):
        cloud_format(name)


def test_unknown_suffix_on_read(tmp_path: Path) -> None:
    p = tmp_path / "scan.obj"
    p.write_text("v 0 0 0\n")
    with pytest.raises(UnsupportedFormatError, match=r"scan\.obj: suffix '\.obj'"):
        read_cloud(p)


def test_format_keyword_overrides_suffix(tmp_path: Path, cloud: PointCloud) -> None:
    p = tmp_path / "scan.bin"
    write_cloud(cloud, p, format="PLY")
    assert p.read_bytes().startswith(b"ply\n")
    assert len(read_cloud(p, format="ply")) == len(cloud)
    with pytest.raises(UnsupportedFormatError, match="format 'obj' is not one of"):
        read_cloud(p, format="obj")


@pytest.mark.parametrize("fmt", SUPPORTED_FORMATS)
def test_round_trip(tmp_path: Path, cloud: PointCloud, fmt: str) -> None:
    p = tmp_path / f"scan.{fmt}"
    write_cloud(cloud, p)
    back = read_cloud(p)
    assert len(back) == len(cloud)
    assert back.xyz.dtype == np.float64
    np.testing.assert_allclose(back.xyz, cloud.xyz, rtol=0, atol=0.0005)
    kept = KEPT.get(fmt, ALL)
    assert set(kept) <= set(back.field_names)
    for name in kept:
        if name == "normal":
            np.testing.assert_allclose(back[name], cloud[name], atol=1e-6)
        else:
            np.testing.assert_array_equal(back[name], cloud[name], err_msg=name)
    if fmt not in KEPT:  # the full-featured formats read back exactly the fields written
        assert set(back.field_names) == set(cloud.field_names)


@pytest.mark.parametrize("fmt", SUPPORTED_FORMATS)
def test_round_trip_empty(tmp_path: Path, fmt: str) -> None:
    p = tmp_path / f"empty.{fmt}"
    write_cloud(PointCloud(np.empty((0, 3))), p)
    assert len(read_cloud(p)) == 0


@pytest.mark.parametrize("fmt", ["las", "ply", "pcd", "xyz"])
def test_round_trip_other_fields(tmp_path: Path, fmt: str) -> None:
    """Fields outside the standard table keep their values, 2-D ones their shape."""
    rng = np.random.default_rng(3)
    base = site_cloud(50)
    cloud = base.with_fields(
        curvature=rng.random(50).astype(np.float32),
        hits=rng.integers(0, 1000, (50, 2)).astype(np.int32),
        intensity=rng.random(50),  # not an integer: LAS keeps it as extra bytes
    )
    p = tmp_path / f"extra.{fmt}"
    write_cloud(cloud, p)
    back = read_cloud(p)
    for name in ("curvature", "hits", "intensity"):
        assert back[name].shape == cloud[name].shape
        np.testing.assert_allclose(back[name], cloud[name], rtol=1e-6, err_msg=name)


def test_missing_path(tmp_path: Path) -> None:
    p = tmp_path / "nope.las"
    with pytest.raises(InvalidInputError, match=r"nope\.las: no such file"):
        read_cloud(p)


def test_directory(tmp_path: Path) -> None:
    d = tmp_path / "scan.ply"
    d.mkdir()
    with pytest.raises(InvalidInputError, match=r"scan\.ply: is a folder"):
        read_cloud(d)
    with pytest.raises(InvalidInputError, match="is a folder"):
        write_cloud(site_cloud(5), d)


@pytest.mark.parametrize("fmt", SUPPORTED_FORMATS)
def test_empty_file(tmp_path: Path, fmt: str) -> None:
    p = tmp_path / f"zero.{fmt}"
    p.touch()
    with pytest.raises(InvalidInputError, match=rf"zero\.{fmt}: the file is empty \(0 bytes\)"):
        read_cloud(p)


NAN_FILES = {
    "nan.xyz": "1 2 3\nnan 2 3\n4 5 6\n7 inf 9\n1 2 -inf\n",
    "nan.csv": "x,y,z\n1,2,3\nnan,2,3\n4,5,nan\n7,inf,9\n",
    "nan.ply": "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
    "property float z\nend_header\n1 2 3\nnan 2 3\n4 nan 6\n7 8 inf\n",
    "nan.pcd": "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 4\n"
    "HEIGHT 1\nPOINTS 4\nDATA ascii\n1 2 3\nnan nan nan\n4 nan 6\n7 8 inf\n",
}


@pytest.mark.parametrize("name", sorted(NAN_FILES))
def test_nan_coordinates(tmp_path: Path, name: str) -> None:
    p = tmp_path / name
    p.write_text(NAN_FILES[name])
    with pytest.raises(InvalidInputError, match=rf"{name}: 3 points have NaN or Inf coordinates"):
        read_cloud(p)


def test_write_missing_folder(tmp_path: Path) -> None:
    with pytest.raises(InvalidInputError, match="does not exist"):
        write_cloud(site_cloud(5), tmp_path / "no" / "scan.las")


def test_write_needs_a_cloud(tmp_path: Path) -> None:
    with pytest.raises(InvalidInputError, match="expected a PointCloud"):
        write_cloud(np.zeros((3, 3)), tmp_path / "a.las")  # type: ignore[arg-type]


def test_failed_write_leaves_nothing(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    def half_then_fail(cloud: PointCloud, path: Path, label: str) -> None:
        path.write_bytes(b"ply\nformat binary_little_endian 1.0\n")
        raise RuntimeError("disk on fire")

    formats = dict(_registry._FORMATS)
    formats["ply"] = (formats["ply"][0], half_then_fail)
    monkeypatch.setattr(_registry, "_FORMATS", formats)
    target = tmp_path / "scan.ply"
    with pytest.raises(InvalidInputError, match=r"scan\.ply: writing the PLY file failed"):
        write_cloud(site_cloud(5), target)
    assert list(tmp_path.iterdir()) == []


def test_failed_write_keeps_the_old_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    target = tmp_path / "scan.xyz"
    write_cloud(site_cloud(5), target)
    before = target.read_bytes()

    def fail(cloud: PointCloud, path: Path, label: str) -> None:
        raise OSError(28, "No space left on device")

    formats = dict(_registry._FORMATS)
    formats["xyz"] = (formats["xyz"][0], fail)
    monkeypatch.setattr(_registry, "_FORMATS", formats)
    with pytest.raises(InvalidInputError, match="No space left on device"):
        write_cloud(site_cloud(9), target)
    assert target.read_bytes() == before
    assert [q.name for q in tmp_path.iterdir()] == ["scan.xyz"]


def test_library_errors_are_wrapped(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    def boom(path: Path, label: str, size: int) -> PointCloud:
        raise KeyError("internal")

    formats = dict(_registry._FORMATS)
    formats["las"] = ((("boom", boom),), formats["las"][1])
    monkeypatch.setattr(_registry, "_FORMATS", formats)
    p = tmp_path / "a.las"
    p.write_bytes(b"x")
    with pytest.raises(InvalidInputError, match=r"^.*a\.las: cannot read the LAS file"):
        read_cloud(p)


# ------------------------------------------------------------------------- the shared corpus
def _manifest() -> list[dict[str, str]]:
    path = CORPUS / "MANIFEST.tsv"
    if not path.is_file():
        return []
    with open(path, newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f, delimiter="\t"))


# Files the brief requires to fail although the manifest gives a count: a vertex element without z.
MUST_FAIL = {"pdal__sized_dims.ply"}


def _corpus_rows() -> list[dict[str, str] | None]:
    """The manifest's rows; without any, one ``None`` (a test that fails in CI, see conftest)."""
    return [*_manifest()] or [None]


@needs_corpus
@pytest.mark.parametrize("row", _corpus_rows(), ids=lambda r: r["file"] if r else "no-manifest")
def test_corpus(row: dict[str, str] | None, capfd: pytest.CaptureFixture[str]) -> None:
    assert row is not None, f"{CORPUS / 'MANIFEST.tsv'}: no such file, or it lists no file"
    path = CORPUS / row["file"]
    malformed = row["notes"].startswith("MALFORMED")
    intact = "points themselves are intact" in row["notes"]
    if row["file"] in MUST_FAIL or (malformed and not intact):
        with pytest.raises(InvalidInputError) as info:
            read_cloud(path)
        assert str(info.value).startswith(os.fspath(path) + ": ")
        out, err = capfd.readouterr()
        assert (out, err) == ("", ""), "a library printed to the terminal"
        return
    cloud = read_cloud(path)
    assert len(cloud) == int(row["point_count"])
    assert cloud.xyz.dtype == np.float64
    assert np.isfinite(cloud.xyz).all()


def test_written_files_get_the_usual_mode(tmp_path: Path) -> None:
    old = os.umask(0o022)
    try:
        target = tmp_path / "scan.las"
        write_cloud(site_cloud(5), target)
    finally:
        os.umask(old)
    assert stat.S_IMODE(target.stat().st_mode) == 0o644
