"""PCD v0.7 (the Point Cloud Library format): ascii, binary and binary_compressed (LZF).

Fields: ``x y z``; ``rgb`` / ``rgba`` packed in a float or uint32 -> ``rgb`` (n, 3) uint8;
``intensity``; ``normal_x normal_y normal_z`` -> ``normal``; PCL padding fields ``_`` dropped;
others by cleaned name. A field with ``COUNT`` k > 1 is a per-point field of shape (n, k); when
its name is a standard field of another shape it gets ``_array`` (``intensity`` with ``COUNT 4``
-> ``intensity_array``); a COUNT above 65536 is refused as damage. Organized clouds (HEIGHT > 1)
mark holes with NaN: those points are dropped. Writing gives ``DATA binary`` with double x y z.
"""

from __future__ import annotations

import struct
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np
import numpy.typing as npt

from scaffscan.cloud import PointCloud
from scaffscan.errors import InvalidInputError, UnsupportedFormatError
from scaffscan.io._common import build_cloud, check_fits, clean_name, map_columns

__all__ = ["read_pcd", "write_pcd"]

_KEYS = ("VERSION", "FIELDS", "SIZE", "TYPE", "COUNT", "WIDTH", "HEIGHT", "VIEWPOINT", "POINTS")
_MAX_HEADER = 1 << 20
_MAX_COUNT = 65536
"""The most values one PCD field may hold per point (PCL's largest descriptor, SHOT colour, has
1344): a larger COUNT is damage, and would be split into that many columns."""
_LZF_MAX_RATIO = 90
"""LZF's largest expansion: a back-reference of at most 264 bytes takes 3 (88 times)."""


def _parse_header(f: BinaryIO, label: str) -> tuple[dict[str, list[str]], str, int]:
    header: dict[str, list[str]] = {}
    while True:
        raw = f.readline(65536)
        if not raw or f.tell() > _MAX_HEADER:
            raise InvalidInputError(
                f"{label}: the file ends inside the PCD header (no DATA line); it is truncated "
                "or not a PCD file"
            )
        words = raw.decode("ascii", errors="replace").split()
        if not words or words[0].startswith("#"):
            continue
        key = words[0].upper()
        if key == "DATA":
            if len(words) < 2:
                raise InvalidInputError(f"{label}: the PCD DATA line names no encoding")
            return header, words[1].lower(), f.tell()
        if key not in _KEYS and not raw.endswith(b"\n"):
            raise InvalidInputError(
                f"{label}: the file ends inside the PCD header (no DATA line); it is truncated"
            )
        if key not in _KEYS:
            raise InvalidInputError(
                f"{label}: unknown PCD header line {raw.decode('ascii', 'replace').strip()!r}; "
                "the header is damaged"
            )
        header[key] = words[1:]


def _layout(header: dict[str, list[str]], label: str) -> tuple[list[str], np.dtype[Any], int, int]:
    try:
        names = header["FIELDS"]
        sizes = [int(s) for s in header["SIZE"]]
        types = [t.upper() for t in header["TYPE"]]
        counts = [int(c) for c in header.get("COUNT", ["1"] * len(names))]
        width = int(header["WIDTH"][0])
        height = int(header.get("HEIGHT", ["1"])[0])
        points = int(header.get("POINTS", [str(width * height)])[0])
    except (KeyError, IndexError, ValueError) as exc:
        raise InvalidInputError(
            f"{label}: the PCD header is incomplete or not numeric ({exc}); it needs FIELDS, "
            "SIZE, TYPE, WIDTH"
        ) from None
    if not (len(names) == len(sizes) == len(types) == len(counts)):
        raise InvalidInputError(
            f"{label}: the PCD header lists {len(names)} FIELDS but {len(sizes)} SIZE, "
            f"{len(types)} TYPE and {len(counts)} COUNT entries; the header is damaged"
        )
    big = [c for c in counts if not 1 <= c <= _MAX_COUNT]
    if big:
        raise InvalidInputError(
            f"{label}: the PCD header gives a field COUNT of {big[0]}; a field holds 1 to "
            f"{_MAX_COUNT} values per point, the header is damaged"
        )
    kinds = {"F": "f", "I": "i", "U": "u"}
    try:
        dt = np.dtype(
            [
                (f"f{j}", f"<{kinds[t]}{s}", (c,)) if c > 1 else (f"f{j}", f"<{kinds[t]}{s}")
                for j, (t, s, c) in enumerate(zip(types, sizes, counts, strict=True))
            ]
        )
    except (KeyError, TypeError) as exc:
        raise InvalidInputError(
            f"{label}: PCD TYPE/SIZE pair not supported ({exc}); expected F 4/8, I or U 1/2/4/8"
        ) from None
    if points != width * height:
        raise InvalidInputError(
            f"{label}: POINTS {points} is not WIDTH x HEIGHT = {width} x {height}; "
            "the header is damaged"
        )
    return names, dt, points, height


def read_pcd(path: Path, label: str, size: int) -> PointCloud:
    """Read a PCD file (see the module docstring)."""
    with open(path, "rb") as f:
        header, data, start = _parse_header(f, label)
        names, dt, n, height = _layout(header, label)
        available = size - start
        if data == "ascii":
            values = sum(int(np.prod(dt[j].shape or (1,))) for j in range(len(dt.names or ())))
            check_fits(  # a value takes at least a digit and a separator
                label,
                what="the PCD header",
                declared=n,
                row_bytes=2 * values - 1,
                available=available + 1,
            )
            table = _read_ascii(f, label, dt, n)
        elif data == "binary":
            check_fits(
                label, what="the PCD header", declared=n, row_bytes=dt.itemsize, available=available
            )
            table = np.fromfile(f, dtype=dt, count=n)
        elif data == "binary_compressed":
            table = _read_compressed(f, label, dt, n, available)
        else:
            raise UnsupportedFormatError(
                f"{label}: PCD DATA {data!r} is not ascii, binary or binary_compressed"
            )
    cols: list[str] = []
    arrays: list[npt.NDArray[Any]] = []
    rgb: npt.NDArray[np.uint8] | None = None
    for j, name in enumerate(names):
        a = table[f"f{j}"]
        low = name.lower()
        if low == "_":
            continue
        if low in ("rgb", "rgba") and a.ndim == 1 and dt[j].itemsize == 4:
            packed = a.astype(np.float32).view(np.uint32) if a.dtype.kind == "f" else a
            packed = packed.astype(np.uint32)
            rgb = np.stack([(packed >> s) & 0xFF for s in (16, 8, 0)], axis=1).astype(np.uint8)
            continue
        if a.ndim == 2:
            cols.extend(f"{clean_name(name)}_{k}" for k in range(a.shape[1]))
            arrays.extend(a[:, k] for k in range(a.shape[1]))
        else:
            cols.append(name)
            arrays.append(a)
    xyz, fields = map_columns(label, cols, arrays, what="field in the PCD header")
    if rgb is not None:
        fields["rgb"] = rgb
    return build_cloud(label, xyz, fields, drop_invalid=height > 1)


def _read_ascii(f: BinaryIO, label: str, dt: np.dtype[Any], n: int) -> npt.NDArray[Any]:
    n_fields = len(dt.names or ())
    width = sum(int(np.prod(dt[j].shape or (1,))) for j in range(n_fields))
    if n == 0:
        return np.empty(0, dtype=dt)
    try:
        flat = np.loadtxt(f, dtype=np.float64, max_rows=n, ndmin=2)
    except ValueError as exc:
        raise InvalidInputError(
            f"{label}: a PCD data row is not {width} numbers ({exc}); fix or re-export the file"
        ) from exc
    if flat.shape != (n, width):
        raise InvalidInputError(
            f"{label}: the header declares {n} points of {width} values but the data has "
            f"{flat.shape[0]} rows of {flat.shape[1]}; the file is truncated or damaged"
        )
    out = np.empty(n, dtype=dt)
    k = 0
    for j in range(n_fields):
        c = int(np.prod(dt[j].shape or (1,)))
        part = flat[:, k : k + c]
        out[f"f{j}"] = part[:, 0] if c == 1 else part
        k += c
    return out


def _read_compressed(
    f: BinaryIO, label: str, dt: np.dtype[Any], n: int, available: int
) -> npt.NDArray[Any]:
    import lzf

    head = f.read(8)
    if len(head) < 8:
        raise InvalidInputError(
            f"{label}: the compressed PCD data is cut off before its size words; "
            "the file is truncated"
        )
    csize, usize = struct.unpack("<II", head)
    if usize != n * dt.itemsize:
        raise InvalidInputError(
            f"{label}: the header declares {n} points ({n * dt.itemsize} bytes) but the "
            f"compressed block unpacks to {usize} bytes; the file is damaged"
        )
    if usize > _LZF_MAX_RATIO * csize + 64:  # before lzf allocates usize bytes
        raise InvalidInputError(
            f"{label}: the compressed PCD block says {csize} bytes unpack to {usize}, more than "
            f"LZF can expand ({_LZF_MAX_RATIO} times); the header is damaged"
        )
    if csize > available - 8:
        raise InvalidInputError(
            f"{label}: the compressed PCD block needs {csize} bytes but only {available - 8} "
            "follow; the file is truncated, export it again"
        )
    if n == 0:
        return np.empty(0, dtype=dt)
    raw = lzf.decompress(f.read(csize), usize)
    if raw is None or len(raw) != usize:
        raise InvalidInputError(f"{label}: the LZF data does not unpack; the file is damaged")
    out = np.empty(n, dtype=dt)
    pos = 0
    for j in range(len(dt.names or ())):  # structure of arrays: each field's n values in a row
        sub = dt[j]
        nbytes = n * sub.itemsize
        out[f"f{j}"] = np.frombuffer(raw, dtype=sub, count=n, offset=pos)
        pos += nbytes
    return out


_PCD_TYPE = {"f": "F", "i": "I", "u": "U", "b": "U"}


def _pcd_columns(cloud: PointCloud) -> list[tuple[str, npt.NDArray[Any]]]:
    cols: list[tuple[str, npt.NDArray[Any]]] = [
        ("x", cloud.xyz[:, 0]),
        ("y", cloud.xyz[:, 1]),
        ("z", cloud.xyz[:, 2]),
    ]
    for name, values in cloud.fields.items():
        if name == "normal":
            cols.extend((f"normal_{a}", values[:, k]) for k, a in enumerate("xyz"))
        elif name == "rgb":
            v = values.astype(np.uint32)
            packed = (v[:, 0] << 16) | (v[:, 1] << 8) | v[:, 2]
            cols.append(("rgb", packed.view(np.float32)))  # PCL's convention: packed in a float
        elif values.dtype.kind == "b":
            cols.append((name, values.astype(np.uint8)))
        elif values.dtype.kind == "f" and values.dtype.itemsize < 4:
            cols.append((name, values.astype(np.float32)))
        else:
            cols.append((name, values))
    return cols


def write_pcd(cloud: PointCloud, path: Path, label: str, *, data: str = "binary") -> None:
    """Write PCD v0.7 ``DATA binary`` (or ``binary_compressed``) with double x y z."""
    cols = _pcd_columns(cloud)
    n = len(cloud)
    dt = np.dtype([(f"f{j}", "<" + v.dtype.str[1:], v.shape[1:]) for j, (_, v) in enumerate(cols)])
    lines = [
        "# .PCD v0.7 - Point Cloud Data file format (written by scaffscan)",
        "VERSION 0.7",
        "FIELDS " + " ".join(nm for nm, _ in cols),
        "SIZE " + " ".join(str(v.dtype.itemsize) for _, v in cols),
        "TYPE " + " ".join(_PCD_TYPE[v.dtype.kind] for _, v in cols),
        "COUNT " + " ".join(str(v.shape[1] if v.ndim > 1 else 1) for _, v in cols),
        f"WIDTH {n}",
        "HEIGHT 1",
        "VIEWPOINT 0 0 0 1 0 0 0",
        f"POINTS {n}",
        f"DATA {data}",
    ]
    with open(path, "wb") as f:
        f.write(("\n".join(lines) + "\n").encode("ascii"))
        if data == "binary":
            table = np.empty(n, dtype=dt)
            for j, (_, v) in enumerate(cols):
                table[f"f{j}"] = v
            table.tofile(f)
        else:
            import lzf

            raw = b"".join(
                np.ascontiguousarray(v, dtype=dt[j].base).tobytes() for j, (_, v) in enumerate(cols)
            )
            packed = lzf.compress(raw) if raw else b""
            if packed is None:  # incompressible: LZF gives up when the output would be larger
                packed = lzf.compress(raw, len(raw) + len(raw) // 16 + 64)
            f.write(struct.pack("<II", len(packed), len(raw)))
            f.write(packed)
