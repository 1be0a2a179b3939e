"""The reader contract, one test per failure class seen on real files from other tools.

Every file is generated here: a point-wise LAZ (as old LASzip wrote it) made from a chunked one,
an E57 with 16-bit colours, a PCD with ``COUNT`` > 1, LAS headers with garbage counts, a PLY
with x and y but no z. Each case checks the points read (or the one-line refusal) against the
values written.
"""

from __future__ import annotations

import struct
from pathlib import Path

import laspy
import numpy as np
import pytest

from scaffscan.cloud import PointCloud
from scaffscan.errors import InvalidInputError
from scaffscan.io import PlanarCloudError, _e57, _las, _registry, read_cloud, write_cloud
from scaffscan.pipeline import describe_cloud

from .conftest import site_cloud


def _one_line_about(exc: BaseException, path: Path) -> str:
    text = str(exc)
    assert "\n" not in text
    assert text.startswith(f"{path}: ")
    return text


# --------------------------------------------------------------------------- point-wise LAZ
def _las_data(n: int, *, seed: int) -> laspy.LasData:
    rng = np.random.default_rng(seed)
    header = laspy.LasHeader(point_format=1, version="1.2")
    header.scales = [0.001] * 3
    header.offsets = [835000, 817000, 0]
    las = laspy.LasData(header)
    las.x = 835000 + rng.uniform(0, 20, n)
    las.y = 817000 + rng.uniform(0, 5, n)
    las.z = rng.uniform(0, 8, n)
    las.intensity = rng.integers(0, 65535, n).astype(np.uint16)
    return las


def _laszip_record(raw: bytes) -> int:
    """Byte offset of the LASzip VLR's record (compressor u16, coder u16, ...)."""
    at = raw.find(b"laszip encoded")
    assert at > 0
    return at + 16 + 2 + 2 + 32


def pointwise_laz(path: Path, las: laspy.LasData) -> Path:
    """Write ``las`` as old LASzip's point-wise LAZ: one stream, no chunk table.

    A chunked LAZ with all its points in one chunk is the point-wise stream preceded by the
    8-byte chunk-table offset and followed by the table: drop both and mark the VLR
    ``compressor 1`` (point-wise), ``chunk_size 0``.
    """
    assert len(las.points) < 50_000  # one chunk
    chunked = path.with_name("chunked.laz")
    las.write(chunked)
    raw = bytearray(chunked.read_bytes())
    rec = _laszip_record(raw)
    struct.pack_into("<HHBBHII", raw, rec, 1, 0, 2, 2, 0, 0, 0)
    offset = struct.unpack_from("<I", raw, 96)[0]
    table = struct.unpack_from("<q", raw, offset)[0]
    path.write_bytes(bytes(raw[:offset] + raw[offset + 8 : table]))
    return path


def test_pointwise_laz_falls_back_to_laszip(tmp_path: Path) -> None:
    las = _las_data(3000, seed=11)
    p = pointwise_laz(tmp_path / "old.laz", las)
    # lazrs panics: a BaseException that ``except Exception`` would miss
    with pytest.raises(BaseException, match="no chunk table") as info:
        laspy.read(p, laz_backend=laspy.LazBackend.Lazrs)
    assert not isinstance(info.value, Exception)
    cloud = read_cloud(p)
    np.testing.assert_allclose(cloud.xyz, np.c_[las.x, las.y, las.z], rtol=0, atol=1e-9)
    np.testing.assert_array_equal(cloud["intensity"], las.intensity)


def test_laz_both_backends_fail_is_one_line(
    tmp_path: Path, capfd: pytest.CaptureFixture[str]
) -> None:
    """A point-wise LAZ cut 40 bytes into its points: lazrs panics, LASzip runs out of data;
    one line names both, and lazrs's panic text is not shown."""
    p = pointwise_laz(tmp_path / "cut.laz", _las_data(2000, seed=2))
    raw = p.read_bytes()
    p.write_bytes(raw[: struct.unpack_from("<I", raw, 96)[0] + 40])
    with pytest.raises(InvalidInputError) as info:
        read_cloud(p)
    text = _one_line_about(info.value, p)
    assert "(lazrs) (Variable-size chunks, but no chunk table)" in text
    assert "also tried laspy+laszip: cannot read the LAZ points (laszip: reading point" in text
    assert capfd.readouterr().err == ""


def _chunked_laz(tmp_path: Path) -> tuple[Path, bytearray]:
    """A layered LAZ (LAS 1.4, point format 6) of one chunk, as scaffscan writes it."""
    p = tmp_path / "layered.laz"
    write_cloud(site_cloud(40), p)
    return p, bytearray(p.read_bytes())


def _table_offset(raw: bytearray) -> tuple[int, int]:
    offset = struct.unpack_from("<I", raw, 96)[0]
    return offset, struct.unpack_from("<q", raw, offset)[0]


# Found by benchmarks/bench_fuzz.py: lazrs aborted the process (Rust's out-of-memory abort,
# 3 to 66 GB asked for) on these; each is now refused before lazrs reads a chunk.
def test_fuzz_chunk_count_garbage(tmp_path: Path) -> None:
    p, raw = _chunked_laz(tmp_path)
    _, table = _table_offset(raw)
    struct.pack_into("<I", raw, table + 4, 3_660_885_526)
    p.write_bytes(bytes(raw))
    with pytest.raises(InvalidInputError, match=r"declares 3660885526 chunks but only \d+ bytes"):
        read_cloud(p)


def test_fuzz_table_offset_outside(tmp_path: Path) -> None:
    p, raw = _chunked_laz(tmp_path)
    offset, _ = _table_offset(raw)
    struct.pack_into("<q", raw, offset, 2**63 - 1)
    p.write_bytes(bytes(raw))
    with pytest.raises(InvalidInputError, match=r"chunk table is said to start at byte 9223"):
        read_cloud(p)


def test_fuzz_layer_sizes_garbage(tmp_path: Path) -> None:
    p, raw = _chunked_laz(tmp_path)
    offset, _ = _table_offset(raw)
    point_size = struct.unpack_from("<H", raw, 105)[0]
    first_layer = offset + 8 + point_size + 4  # after the raw first point and the point count
    struct.pack_into("<I", raw, first_layer, 3_099_780_031)
    p.write_bytes(bytes(raw))
    with pytest.raises(InvalidInputError, match=r"LAZ chunk 0 declares layers of \d+ bytes"):
        read_cloud(p)


def test_fuzz_layer_sizes_garbage_with_an_empty_table(tmp_path: Path) -> None:
    """A garbage layer size in a chunk the table does not list (its count damaged to 0): lazrs
    allocated and read the layer for seconds before failing; refused before it reads."""
    p, raw = _chunked_laz(tmp_path)
    offset, table = _table_offset(raw)
    struct.pack_into("<I", raw, table + 4, 0)
    point_size = struct.unpack_from("<H", raw, 105)[0]
    struct.pack_into("<I", raw, offset + 8 + point_size + 4 + 4 * 7, 960_051_501)
    p.write_bytes(bytes(raw))
    with pytest.raises(InvalidInputError, match=r"chunk 0 declares layers of \d+ bytes") as info:
        read_cloud(p)
    _one_line_about(info.value, p)


def _no_laszip_child(monkeypatch: pytest.MonkeyPatch) -> None:
    def forbidden(*args: object) -> None:
        raise AssertionError("LASzip tried on a file it cannot read either")

    monkeypatch.setattr(_las, "laszip_decompressed", forbidden)


@pytest.mark.parametrize(
    ("at", "fmt", "value", "match"),
    [
        (0, "<H", 31347, "names compressor 31347"),
        (0, "<H", 0, "names compressor 0"),
        (32, "<H", 0, "lists 0 items"),
        (34, "<H", 65535, "item 0 of type 65535"),
        (38, "<H", 1026, "version 1026"),
        (36, "<H", 31, r"item 0 \(type 10\) 31 bytes; that item is 30"),
    ],
)
def test_fuzz_laszip_vlr_damage_refused_once(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, at: int, fmt: str, value: int, match: str
) -> None:
    """A LASzip VLR naming a compressor, item or version neither library knows: refused by the
    header check, without a LASzip child (a Python start each) that fails the same way."""
    p, raw = _chunked_laz(tmp_path)
    struct.pack_into(fmt, raw, _laszip_record(bytes(raw)) + at, value)
    p.write_bytes(bytes(raw))
    _no_laszip_child(monkeypatch)
    with pytest.raises(InvalidInputError, match=match) as info:
        read_cloud(p)
    _one_line_about(info.value, p)


@pytest.mark.parametrize(
    ("item", "value", "match"),
    [("size", 7, r"item 2 \(type 8\) 7 bytes; that item is 6"),
     ("version", 3, "item 0 of type 6, version 3"),
     ("version", 0, "item 0 of type 6, version 0")],
)  # fmt: skip
def test_fuzz_laszip_item_damage_refused_once(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, item: str, value: int, match: str
) -> None:
    """Found by benchmarks/bench_fuzz.py: an RGB12 item of 7 bytes, a POINT10 item of version
    3 (LAS 1.2, point format 3: POINT10, GPSTIME11, RGB12). lazrs failed, then LASzip in its
    child refused the same VLR, a Python start later (over 10 s on a loaded machine)."""
    las = _las_data(40, seed=4)
    header = laspy.LasHeader(point_format=3, version="1.2")
    header.scales, header.offsets = las.header.scales, las.header.offsets
    rgb = laspy.LasData(header)
    rgb.x, rgb.y, rgb.z = las.x, las.y, las.z
    p = tmp_path / "item.laz"
    rgb.write(p)
    raw = bytearray(p.read_bytes())
    rec = _laszip_record(bytes(raw))
    k = 2 if item == "size" else 0
    struct.pack_into("<H", raw, rec + 34 + 6 * k + (2 if item == "size" else 4), value)
    p.write_bytes(bytes(raw))
    _no_laszip_child(monkeypatch)
    with pytest.raises(InvalidInputError, match=match) as info:
        read_cloud(p)
    _one_line_about(info.value, p)


def test_laspy_header_error_not_retried_with_laszip(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """No VLRs left (the count set to 0): laspy finds no LASzip VLR; the LASzip path would parse
    the same header with the same laspy code, so it is not tried."""
    p, raw = _chunked_laz(tmp_path)
    struct.pack_into("<I", raw, 100, 0)
    p.write_bytes(bytes(raw))
    _no_laszip_child(monkeypatch)
    with pytest.raises(InvalidInputError, match="LasZipVlr") as info:
        read_cloud(p)
    assert "also tried" not in _one_line_about(info.value, p)


class _Panic(BaseException):
    """Stands for pyo3's PanicException (a BaseException, not an Exception)."""


def _laz_readers(monkeypatch: pytest.MonkeyPatch, first: object, second: object) -> None:
    formats = dict(_registry._FORMATS)
    formats["laz"] = ((("first", first), ("second", second)), formats["laz"][1])
    monkeypatch.setattr(_registry, "_FORMATS", formats)


def test_fallback_is_chosen_by_what_failed(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    p = tmp_path / "a.laz"
    write_cloud(site_cloud(40), p)
    calls: list[str] = []

    def panics(path: Path, label: str, size: int) -> PointCloud:
        calls.append("panics")
        with _las.library_errors(label, "LAZ points (test)"):
            raise _Panic("Variable-size chunks, but no chunk table")

    def refuses(path: Path, label: str, size: int) -> PointCloud:
        calls.append("refuses")
        raise InvalidInputError(f"{label}: the header declares 9 points; the file is truncated")

    def reads(path: Path, label: str, size: int) -> PointCloud:
        calls.append("reads")
        return _las.read_las(path, label, size, backend="laszip")

    _laz_readers(monkeypatch, panics, reads)  # a library failed: the next reader is tried
    assert len(read_cloud(p)) == 40
    assert calls == ["panics", "reads"]
    calls.clear()
    _laz_readers(monkeypatch, refuses, reads)  # scaffscan's own check refused: no fallback
    with pytest.raises(InvalidInputError, match="declares 9 points"):
        read_cloud(p)
    assert calls == ["refuses"]


def test_panic_outside_a_guard_is_contained(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    p = tmp_path / "a.laz"
    p.write_bytes(b"LASF")

    def raw_panic(path: Path, label: str, size: int) -> PointCloud:
        raise _Panic("index out of bounds: the len is 1 but the index is 1\nbacktrace...")

    _laz_readers(monkeypatch, raw_panic, raw_panic)
    with pytest.raises(InvalidInputError, match=r"index out of bounds.*also tried second") as info:
        read_cloud(p)
    _one_line_about(info.value, p)


@pytest.mark.parametrize("exc", [KeyboardInterrupt, SystemExit])
def test_interrupts_pass(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, exc: type) -> None:
    p = tmp_path / "a.laz"
    p.write_bytes(b"LASF")
    seen: list[int] = []

    def interrupted(path: Path, label: str, size: int) -> PointCloud:
        seen.append(1)
        raise exc()

    _laz_readers(monkeypatch, interrupted, interrupted)
    with pytest.raises(exc):
        read_cloud(p)
    assert seen == [1]  # not retried with the other backend


# ---------------------------------------------------------------------- LAS header counts
def _las_bytes(n: int = 30) -> bytearray:
    import io

    buf = io.BytesIO()
    _las_data(n, seed=5).write(buf)
    return bytearray(buf.getvalue())


def test_billion_vlrs_short_file_refused(tmp_path: Path) -> None:
    """The file that hung ``scaffscan info``: a billion VLRs declared, the points at byte 227,
    the file a few bytes short."""
    raw = _las_bytes()
    struct.pack_into("<I", raw, 100, 1_200_000_000)
    p = tmp_path / "hang.las"
    p.write_bytes(bytes(raw[:-5]))
    with pytest.raises(InvalidInputError, match=r"declares 30 points .* truncated") as info:
        read_cloud(p)
    _one_line_about(info.value, p)


def test_billion_vlrs_intact_points_read(tmp_path: Path) -> None:
    raw = _las_bytes()
    struct.pack_into("<I", raw, 100, 1_200_000_000)
    p = tmp_path / "vlrs.las"
    p.write_bytes(bytes(raw))
    cloud = read_cloud(p)
    truth = laspy.read(_write(tmp_path / "truth.las", _las_bytes()))
    np.testing.assert_allclose(cloud.xyz, np.c_[truth.x, truth.y, truth.z], atol=1e-9)


def _write(path: Path, raw: bytearray) -> Path:
    path.write_bytes(bytes(raw))
    return path


def test_evlr_count_beyond_the_file(tmp_path: Path) -> None:
    cloud = site_cloud(60)
    p = tmp_path / "e.las"
    write_cloud(cloud, p)  # LAS 1.4: has the EVLR fields
    raw = bytearray(p.read_bytes())
    struct.pack_into("<QI", raw, 235, len(raw) - 10, 4_000_000_000)
    p.write_bytes(bytes(raw))
    np.testing.assert_allclose(read_cloud(p).xyz, cloud.xyz, atol=1e-4)


@pytest.mark.parametrize(
    ("at", "fmt", "value", "needle"),
    [
        (96, "<I", 4_000_000_000, "puts the points at byte 4000000000"),
        (96, "<I", 100, "puts the points at byte 100"),
        (94, "<H", 12, "header says it is 12 bytes"),
        (94, "<H", 65535, "header says it is 65535 bytes"),
    ],
)
def test_header_offsets_outside_the_file(
    tmp_path: Path, at: int, fmt: str, value: int, needle: str
) -> None:
    raw = _las_bytes()
    struct.pack_into(fmt, raw, at, value)
    p = _write(tmp_path / "o.las", raw)
    with pytest.raises(InvalidInputError, match=needle) as info:
        read_cloud(p)
    _one_line_about(info.value, p)


def test_vlr_walk_is_bounded_by_the_bytes() -> None:
    """However many VLRs are declared, the walk takes at most (bytes / 54) steps."""
    import io

    raw = _las_bytes()
    struct.pack_into("<I", raw, 100, 2**32 - 1)
    f = io.BytesIO(bytes(raw))
    patches = _las.check_las_header(f, len(raw), "x.las")
    assert patches == {100: struct.pack("<I", 0)}  # laspy wrote no VLR before the points


# --------------------------------------------------------------------------- E57 16-bit colour
def _e57_16bit(path: Path, monkeypatch: pytest.MonkeyPatch, n: int = 60) -> dict[str, np.ndarray]:
    """An E57 with colours stored as 16-bit integers (0..65535) and a pose, as las2e57 writes.

    pye57 writes colour limits 0..255 in 8-bit buffers; its integer nodes are widened here.
    """
    import pye57
    import pye57.e57 as pe

    rng = np.random.default_rng(9)
    local = rng.uniform(-2, 2, (n, 3))
    rgb16 = rng.integers(0, 65536, (n, 3)).astype(np.uint16)
    rgb16[0] = [0, 65535, 257 * 100]
    real = pe.libe57.IntegerNode

    def wide(imf: object, value: int = 0, lo: int | None = None, hi: int | None = None) -> object:
        if lo is None:
            return real(imf, 65535 if value == 255 else value)
        return real(imf, value, lo, 65535 if hi == 255 else hi)

    fields = dict(pe.SUPPORTED_POINT_FIELDS)
    fields.update(colorRed="H", colorGreen="H", colorBlue="H")
    monkeypatch.setattr(pe.libe57, "IntegerNode", wide)
    monkeypatch.setattr(pe, "SUPPORTED_POINT_FIELDS", fields)
    quarter = np.array([np.cos(np.pi / 8), 0, 0, np.sin(np.pi / 8)])  # 45° about z
    e = pye57.E57(str(path), mode="w")
    e.write_scan_raw(
        {
            "cartesianX": local[:, 0],
            "cartesianY": local[:, 1],
            "cartesianZ": local[:, 2],
            "colorRed": rgb16[:, 0],
            "colorGreen": rgb16[:, 1],
            "colorBlue": rgb16[:, 2],
        },
        name="las2e57",
        rotation=quarter,
        translation=np.array([835000.0, 817000.0, 12.0]),
    )
    e.close()
    monkeypatch.undo()
    c, s = np.cos(np.pi / 4), np.sin(np.pi / 4)
    rot = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    world = local.astype(np.float32).astype(np.float64) @ rot.T + [835000.0, 817000.0, 12.0]
    return {"xyz": world, "rgb16": rgb16}


def test_e57_16bit_colour_falls_back(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capfd: pytest.CaptureFixture[str]
) -> None:
    p = tmp_path / "c16.e57"
    truth = _e57_16bit(p, monkeypatch)
    with pytest.raises(InvalidInputError, match=r"not representable|ValueNotRepresentable"):
        _e57.read_e57(p, str(p), p.stat().st_size)  # pye57 alone refuses it
    cloud = read_cloud(p)
    np.testing.assert_allclose(cloud.xyz, truth["xyz"], rtol=0, atol=1e-6)  # pose applied
    expected = np.rint(truth["rgb16"] / 257.0)
    assert np.abs(cloud["rgb"].astype(int) - expected).max() <= 1
    assert cloud["rgb"][0].tolist() == [0, 255, 100]
    assert cloud["station"].tolist() == [0] * len(truth["xyz"])
    assert capfd.readouterr().err == ""


def test_e57_wheel_panic_is_contained(tmp_path: Path, capfd: pytest.CaptureFixture[str]) -> None:
    """The e57 wheel panics on a file without scans; pye57 reads it as empty."""
    import pye57

    p = tmp_path / "none.e57"
    pye57.E57(str(p), mode="w").close()
    assert len(read_cloud(p)) == 0
    with pytest.raises(InvalidInputError, match=r"none\.e57: cannot read the E57 file") as info:
        _registry._contained(_e57.read_e57_rust, p, str(p), p.stat().st_size, "e57")
    _one_line_about(info.value, p)
    assert capfd.readouterr().err == ""


@pytest.mark.parametrize(
    ("at", "value", "needle"),
    [(16, 10**12, "length of 1000000000000"), (40, 4096, "pages of 4096"),
     (24, 10**15, "beyond the file")],
)  # fmt: skip
def test_e57_header_checked_before_the_library(
    tmp_path: Path, at: int, value: int, needle: str
) -> None:
    p = tmp_path / "h.e57"
    write_cloud(site_cloud(20), p)
    raw = bytearray(p.read_bytes())
    struct.pack_into("<Q", raw, at, value)
    p.write_bytes(bytes(raw))
    with pytest.raises(InvalidInputError, match=needle) as info:
        read_cloud(p)
    _one_line_about(info.value, p)


# --------------------------------------------------------------------------- PCD COUNT > 1
PCD_HEAD = (
    "VERSION 0.7\nFIELDS x y z {name}\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 {k}\n"
    "WIDTH {n}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {n}\nDATA {data}\n"
)


@pytest.mark.parametrize("data", ["ascii", "binary"])
@pytest.mark.parametrize(("name", "field"), [("intensity", "intensity_array"), ("fpfh", "fpfh")])
def test_pcd_array_field(tmp_path: Path, data: str, name: str, field: str) -> None:
    rng = np.random.default_rng(4)
    n, k = 8, 4
    xyz = rng.uniform(0, 10, (n, 3)).astype(np.float32)
    arr = rng.uniform(0, 100, (n, k)).astype(np.float32)
    head = PCD_HEAD.format(name=name, k=k, n=n, data=data).encode()
    table = np.hstack([xyz, arr])
    body = ("".join(" ".join(f"{v:.9g}" for v in row) + "\n" for row in table).encode()
            if data == "ascii" else table.astype("<f4").tobytes())  # fmt: skip
    p = tmp_path / "a.pcd"
    p.write_bytes(head + body)
    cloud = read_cloud(p)
    np.testing.assert_allclose(cloud.xyz, xyz, rtol=1e-6)
    assert cloud[field].shape == (n, k)
    np.testing.assert_allclose(cloud[field], arr, rtol=1e-6)


# ------------------------------------------------------------------------------ 2-D PLY
def _planar_ply(path: Path) -> dict[str, np.ndarray]:
    """x and y but no z, legacy type names (ushort, char, double), y declared before x."""
    rng = np.random.default_rng(8)
    n = 25
    x, y = 835000 + rng.uniform(0, 9, n), 817000 + rng.uniform(0, 4, n)
    hits = rng.integers(0, 60000, n).astype("<u2")
    flag = rng.integers(-5, 5, n).astype("i1")
    head = (
        "ply\nformat binary_little_endian 1.0\ncomment made by a GIS export\n"
        f"element vertex {n}\nproperty double y\nproperty ushort hits\nproperty double x\n"
        "property char flag\nend_header\n"
    )
    rows = np.empty(n, dtype=[("y", "<f8"), ("hits", "<u2"), ("x", "<f8"), ("flag", "i1")])
    rows["y"], rows["hits"], rows["x"], rows["flag"] = y, hits, x, flag
    path.write_bytes(head.encode() + rows.tobytes())
    return {"x": x, "y": y, "hits": hits, "flag": flag}


def test_planar_ply_refused_by_3d_readers_with_the_reason(tmp_path: Path) -> None:
    p = tmp_path / "plan.ply"
    _planar_ply(p)
    with pytest.raises(
        InvalidInputError, match=r"no z property .*y, hits, x, flag.*need x, y and z"
    ):
        read_cloud(p)


def test_planar_ply_described_in_2d(tmp_path: Path) -> None:
    p = tmp_path / "plan.ply"
    truth = _planar_ply(p)
    with pytest.raises(PlanarCloudError) as info:
        read_cloud(p)
    np.testing.assert_array_equal(info.value.xy, np.c_[truth["x"], truth["y"]])
    s = describe_cloud(p)
    assert s.n_points == 25
    lo, hi = np.asarray(s.bounds)
    np.testing.assert_allclose(lo, [truth["x"].min(), truth["y"].min()])
    np.testing.assert_allclose(hi, [truth["x"].max(), truth["y"].max()])
    assert s.fields == {
        "hits": {"dtype": "uint16", "shape": []},
        "flag": {"dtype": "int8", "shape": []},
    }
    assert s.note is not None
    assert "no z" in s.note


# Found by benchmarks/bench_fuzz.py in the text and PCD readers.
def test_fuzz_pts_count_line_beyond_the_file(tmp_path: Path) -> None:
    """numpy preallocates the rows a PTS count line asks for: 2^31 rows ran out of memory."""
    p = tmp_path / "c.pts"
    p.write_text("2147483648\n1 2 3\n4 5 6\n")
    with pytest.raises(InvalidInputError, match=r"says 2147483648 points but the 12 bytes"):
        read_cloud(p)


@pytest.mark.parametrize(
    ("name", "text"),
    [
        ("big.xyz", "x y z intensity\n1 2 3 1e308\n4 5 6 7\n"),  # overflows float32
        ("nan.xyz", "x y z r g b\n1 2 3 nan 0 0\n4 5 6 1 2 3\n"),  # a NaN colour
    ],
)
def test_fuzz_damaged_values_print_nothing(
    tmp_path: Path, capfd: pytest.CaptureFixture[str], name: str, text: str
) -> None:
    """Casting a damaged value warned on the terminal (and failed under -W error)."""
    p = tmp_path / name
    p.write_text(text)
    cloud = read_cloud(p)
    np.testing.assert_array_equal(cloud.xyz, [[1, 2, 3], [4, 5, 6]])
    if "rgb" in cloud:
        assert cloud["rgb"].tolist() == [[0, 0, 0], [1, 2, 3]]
    else:
        assert np.isinf(cloud["intensity"][0])
    assert capfd.readouterr().err == ""


def test_e57_pose_applied_by_both_readers(tmp_path: Path) -> None:
    """A scan rotated 45° about z and moved to site-grid coordinates: pye57 and the e57 wheel
    both give the world coordinates (the corpus has no E57 with a pose)."""
    import pye57

    rng = np.random.default_rng(12)
    local = rng.uniform(-3, 3, (80, 3))
    half = np.pi / 8
    p = tmp_path / "pose.e57"
    e = pye57.E57(str(p), mode="w")
    e.write_scan_raw(
        {"cartesianX": local[:, 0], "cartesianY": local[:, 1], "cartesianZ": local[:, 2]},
        name="s",
        rotation=np.array([np.cos(half), 0, 0, np.sin(half)]),
        translation=np.array([835000.0, 817000.0, 12.0]),
    )
    e.close()
    c = s = np.sqrt(0.5)
    world = local.astype(np.float32).astype(np.float64) @ np.array(
        [[c, -s, 0], [s, c, 0], [0, 0, 1]]
    ).T + [835000.0, 817000.0, 12.0]
    size = p.stat().st_size
    for reader in (_e57.read_e57, _e57.read_e57_rust):
        cloud = reader(p, str(p), size)
        np.testing.assert_allclose(cloud.xyz, world, rtol=0, atol=1e-6, err_msg=reader.__name__)


def test_fuzz_pcd_count_of_millions_with_no_points(tmp_path: Path) -> None:
    """``COUNT 1 1 331515975 1`` with ``POINTS 0`` hung the reader: the field was split into
    331 million named columns before a point was read."""
    p = tmp_path / "c.pcd"
    p.write_text(
        "VERSION .7\nFIELDS x y z rgb\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 331515975 1\n"
        "WIDTH 0\nHEIGHT 0\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 0\nDATA ascii\n"
    )
    with pytest.raises(InvalidInputError, match=r"field COUNT of 331515975; a field holds 1 to"):
        read_cloud(p)


@pytest.mark.parametrize(
    ("name", "text", "n"),
    [
        ("blank.pcd", "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
         "WIDTH 3\nHEIGHT 1\nPOINTS 3\nDATA ascii\n1 2 3\n\n4 5 6\n7 8 9\n", 3),
        ("blank.pts", "2\n1 2 3\n\n4 5 6\n", 2),
        ("row.ply", "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
         "property float z\nproperty list uchar int vertex_index\nend_header\n1 2 3 0\n4 5 6\n", 0),
    ],
)  # fmt: skip
def test_fuzz_library_warnings_stay_off_the_terminal(
    tmp_path: Path, capfd: pytest.CaptureFixture[str], name: str, text: str, n: int
) -> None:
    """numpy's loadtxt warns on a blank line inside max_rows, plyfile on a short row: found
    printed by the fuzzer (and raised under -W error)."""
    p = tmp_path / name
    p.write_text(text)
    if n:
        assert len(read_cloud(p)) == n
    else:
        with pytest.raises(InvalidInputError, match=r"row\.ply: "):
            read_cloud(p)
    assert capfd.readouterr().err == ""
