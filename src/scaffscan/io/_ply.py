"""PLY (ascii, binary little and big endian): a numpy reader and a binary writer.

Only the ``vertex`` element is read; faces, edges and other elements are skipped. Binary vertex
data is read straight into a structured array after the header's counts are checked against the
file size; files where a list element comes before the vertices go through plyfile instead.

Vertex properties: ``x y z`` (any numeric type) -> xyz; ``intensity`` / ``scalar_intensity``
-> ``intensity``; ``red green blue`` (``uchar``, or ``char`` as some writers use) -> ``rgb``;
``nx ny nz`` -> ``normal``; others by cleaned name. Writing gives binary little endian with
double x y z.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np
import numpy.typing as npt

from scaffscan.cloud import PointCloud
from scaffscan.errors import InvalidInputError, UnsupportedFormatError
from scaffscan.io._common import build_cloud, check_fits, flat_columns, map_columns

__all__ = ["read_ply", "write_ply"]

_TYPES = {
    "char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1",
    "short": "i2", "int16": "i2", "ushort": "u2", "uint16": "u2",
    "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
    "float": "f4", "float32": "f4", "double": "f8", "float64": "f8",
}  # fmt: skip
_PLY_NAME = {"i1": "char", "u1": "uchar", "i2": "short", "u2": "ushort",
             "i4": "int", "u4": "uint", "f4": "float", "f8": "double"}  # fmt: skip
_MAX_HEADER = 1 << 20


@dataclass
class _Element:
    name: str
    count: int
    props: list[tuple[str, str]] = field(default_factory=list)  # (name, dtype code)
    has_list: bool = False


def _parse_header(f: BinaryIO, label: str) -> tuple[str, list[_Element], int]:
    if f.readline(8).rstrip(b"\r\n") != b"ply":
        raise InvalidInputError(
            f"{label}: not a PLY file (the first line is not 'ply'); check the file or its suffix"
        )
    fmt = ""
    elements: list[_Element] = []
    line_no = 1
    while True:
        raw = f.readline(4096)
        line_no += 1
        if not raw:
            raise InvalidInputError(
                f"{label}: the file ends inside the PLY header (no 'end_header'); it is truncated"
            )
        if f.tell() > _MAX_HEADER:
            raise InvalidInputError(f"{label}: no 'end_header' in the first 1 MiB; not a PLY file")
        words = raw.decode("ascii", errors="replace").split()
        if not words or words[0] in ("comment", "obj_info"):
            continue
        key = words[0]
        try:
            if key == "end_header":
                break
            if key == "format":
                fmt = words[1]
            elif key == "element":
                elements.append(_Element(words[1], int(words[2])))
            elif key == "property" and words[1] == "list":
                elements[-1].has_list = True
                elements[-1].props.append((words[4], "list"))
            elif key == "property":
                elements[-1].props.append((words[2], _TYPES[words[1]]))
            else:
                raise ValueError(key)
        except (IndexError, KeyError, ValueError):
            text = raw.decode("ascii", errors="replace").strip()
            raise InvalidInputError(
                f"{label}: line {line_no} of the PLY header is not valid: {text!r}"
            ) from None
    if fmt not in ("ascii", "binary_little_endian", "binary_big_endian"):
        raise UnsupportedFormatError(
            f"{label}: PLY format {fmt!r} is not ascii, binary_little_endian or "
            "binary_big_endian; convert the file"
        )
    return fmt, elements, f.tell()


def read_ply(path: Path, label: str, size: int) -> PointCloud:
    """Read the vertex element of a PLY file (see the module docstring)."""
    with open(path, "rb") as f:
        fmt, elements, start = _parse_header(f, label)
        names = [e.name for e in elements]
        if "vertex" not in names:
            if fmt == "ascii":
                _check_ascii_size(label, elements, size - start)
            raise InvalidInputError(
                f"{label}: no 'vertex' element (it has: {', '.join(names) or 'none'}); "
                "scaffscan reads points from the vertex element"
            )
        k = names.index("vertex")
        vertex = elements[k]
        if vertex.has_list or (fmt != "ascii" and any(e.has_list for e in elements[:k])):
            return _read_with_plyfile(path, label)
        if fmt == "ascii":
            _check_ascii_size(label, elements, size - start)
            skip = sum(e.count for e in elements[:k])
            cols = _read_ascii(f, label, vertex, skip, start)
        else:
            order = "<" if fmt == "binary_little_endian" else ">"
            dt = np.dtype([(nm, order + code) for nm, code in vertex.props])
            offset = start + sum(e.count * _row_bytes(e, order) for e in elements[:k])
            check_fits(
                label,
                what="the PLY header",
                declared=vertex.count,
                row_bytes=dt.itemsize,
                available=size - offset,
                unit="vertices",
            )
            f.seek(offset)
            data = np.fromfile(f, dtype=dt, count=vertex.count)
            cols = [data[nm] for nm, _ in vertex.props]
    xyz, fields = map_columns(
        label,
        [nm for nm, _ in vertex.props],
        cols,
        what="property in the vertex element",
    )
    return build_cloud(label, xyz, fields)


def _row_bytes(e: _Element, order: str) -> int:
    return np.dtype([(nm, order + code) for nm, code in e.props]).itemsize


def _check_ascii_size(label: str, elements: list[_Element], available: int) -> None:
    # every value takes at least one character and one separator
    need = sum(e.count * 2 * max(len(e.props), 1) for e in elements) - 1
    if need > available:
        declared = ", ".join(f"{e.count} {e.name}" for e in elements)
        raise InvalidInputError(
            f"{label}: the header declares {declared} rows but only {available} bytes of data "
            "follow; the file is truncated, export it again"
        )


def _read_ascii(
    f: BinaryIO, label: str, vertex: _Element, skip: int, start: int
) -> list[npt.NDArray[Any]]:
    f.seek(start)
    n, m = vertex.count, len(vertex.props)
    try:
        if n == 0:
            table = np.empty((0, m))
        else:
            table = np.loadtxt(f, dtype=np.float64, skiprows=skip, max_rows=n, ndmin=2)
    except ValueError as exc:
        raise InvalidInputError(
            f"{label}: a vertex row is not {m} numbers ({exc}); fix or re-export the file"
        ) from exc
    if len(table) < n:
        raise InvalidInputError(
            f"{label}: the header declares {n} vertices but only {len(table)} rows follow; "
            "the file is truncated, export it again"
        )
    if table.shape[1] != m:
        raise InvalidInputError(
            f"{label}: vertex rows have {table.shape[1]} values but the header declares {m} "
            "properties; fix or re-export the file"
        )
    return [table[:, j].astype(code) for j, (_, code) in enumerate(vertex.props)]


def _read_with_plyfile(path: Path, label: str) -> PointCloud:
    import plyfile

    try:
        ply = plyfile.PlyData.read(str(path), mmap=True)
        data = ply["vertex"].data
    except (plyfile.PlyParseError, ValueError, KeyError, OSError) as exc:
        raise InvalidInputError(f"{label}: cannot read the PLY file: {exc}") from exc
    names = [nm for nm in data.dtype.names if data.dtype[nm].kind in "biuf"]
    cols = [np.asarray(data[nm]) for nm in names]
    xyz, fields = map_columns(label, names, cols, what="property in the vertex element")
    return build_cloud(label, xyz, fields)


def _code(values: npt.NDArray[Any]) -> str:
    dt = values.dtype
    if dt.kind == "b":
        return "u1"
    if dt.kind in "iu" and dt.itemsize == 8:
        info = np.iinfo(np.int32 if dt.kind == "i" else np.uint32)
        ok = values.size == 0 or (values.min() >= info.min and values.max() <= info.max)
        return f"{dt.kind}4" if ok else "f8"
    if dt.kind == "f" and dt.itemsize < 4:
        return "f4"
    return f"{dt.kind}{dt.itemsize}"


def write_ply(cloud: PointCloud, path: Path, label: str) -> None:
    """Write binary little-endian PLY: double x y z, then one property per field column."""
    cols = flat_columns(cloud.fields)
    for name, _ in cols:
        if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", name):  # pragma: no cover - names are clean
            raise InvalidInputError(f"{label}: field name {name!r} cannot be a PLY property")
    specs = [("x", "f8"), ("y", "f8"), ("z", "f8")] + [(nm, _code(v)) for nm, v in cols]
    data = np.empty(len(cloud), dtype=[(nm, "<" + code) for nm, code in specs])
    data["x"], data["y"], data["z"] = cloud.xyz[:, 0], cloud.xyz[:, 1], cloud.xyz[:, 2]
    for nm, v in cols:
        data[nm] = v
    lines = [
        "ply",
        "format binary_little_endian 1.0",
        "comment written by scaffscan",
        f"element vertex {len(cloud)}",
        *(f"property {_PLY_NAME[code]} {nm}" for nm, code in specs),
        "end_header",
    ]
    with open(path, "wb") as f:
        f.write(("\n".join(lines) + "\n").encode("ascii"))
        data.tofile(f)
