"""Text clouds: ``.xyz``, ``.pts``, ``.csv``, ``.txt`` as CloudCompare and SLAM software write them.

Reading
    * An optional header: the first non-empty line is a header when one of its tokens is not a
      number; its names are used (``X Y Z``, ``//X,Y,Z``, ``Intensity``, ``R G B`` or
      ``Red Green Blue``, ``Nx Ny Nz``; other names kept as fields).
    * Separator: comma, semicolon, or white space (spaces / tabs), taken from the first data line.
    * Without a header the columns are ``x y z`` (3), ``x y z intensity`` (4), ``x y z r g b``
      (6, when the last three are integers 0..255; ``x y z nx ny nz`` when they lie in [-1, 1]),
      ``x y z intensity r g b`` (7, the Leica PTS layout); otherwise ``col3, col4, ...`` (the
      0-based column index).
    * ``.pts``: the first line is the point count; when more rows follow, the count wins (as in
      PDAL). PTS intensity (-2048..2047) is shifted by +2048 to 0..4095.
    * Parsing is numpy's C reader (``np.loadtxt``); a bad row is reported by line number.

Writing
    A header line ``x y z ...`` then one row per point, space separated (comma for ``.csv``);
    xyz with 6 decimals (1 µm even at 835000 m). ``.pts`` is written in the Leica layout
    (count line, ``x y z intensity r g b``), which holds only intensity and rgb.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np
import numpy.typing as npt

from scaffscan.cloud import PointCloud
from scaffscan.errors import InvalidInputError
from scaffscan.io._common import build_cloud, flat_columns, map_columns

__all__ = ["read_text", "write_text"]

_PTS_SHIFT = 2048.0
_MIN_ROW_BYTES = 6
"""The shortest row of three numbers: ``0 0 0`` and its newline."""
_NUMBER = re.compile(rb"^[+-]?(\d+\.?\d*([eE][+-]?\d+)?|\.\d+([eE][+-]?\d+)?|nan|inf)$", re.I)


def _delimiter(line: bytes) -> bytes | None:
    for d in (b",", b";", b"\t"):
        if d in line:
            return None if d == b"\t" else d
    return None


def _split(line: bytes, delim: bytes | None) -> list[bytes]:
    parts = line.strip().split(delim)
    return [p.strip() for p in parts] if delim else parts


def _is_number(token: bytes) -> bool:
    return bool(_NUMBER.match(token))


def _next_line(f: BinaryIO, line_no: int) -> tuple[bytes, int, int]:
    """Next non-empty line: (line, its 1-based number, byte offset of its start)."""
    while True:
        pos = f.tell()
        raw = f.readline()
        if not raw:
            return b"", line_no, pos
        line_no += 1
        if raw.strip() and not raw.lstrip().startswith(b"#"):
            return raw, line_no, pos


def _guess_names(n_cols: int, sample: npt.NDArray[np.float64], *, pts: bool) -> list[str]:
    names = ["x", "y", "z"] + [f"col{k}" for k in range(3, n_cols)]
    tail = sample[:, -3:] if n_cols >= 6 else np.empty((0, 0))
    colour = bool(tail.size and np.all((tail >= 0) & (tail <= 255) & (tail == np.round(tail))))
    if n_cols == 4:
        names[3] = "intensity"
    elif n_cols == 6 and colour:
        names[3:] = ["r", "g", "b"]
    elif n_cols == 6 and tail.size and np.all(np.abs(tail) <= 1.0):
        names[3:] = ["nx", "ny", "nz"]
    elif n_cols == 7 and (colour or pts):
        names[3:] = ["intensity", "r", "g", "b"]
    return names


def read_text(path: Path, label: str, size: int, *, fmt: str) -> PointCloud:
    """Read a text cloud (see the module docstring)."""
    with open(path, "rb") as f:
        line, line_no, pos = _next_line(f, 0)
        count: int | None = None
        if fmt == "pts" and re.fullmatch(rb"\s*\d+\s*", line):
            count = int(line)
            line, line_no, pos = _next_line(f, line_no)
            # numpy allocates max_rows rows up front: a row takes at least "0 0 0" and a newline
            most = (size - pos + 1) // _MIN_ROW_BYTES
            if count > most:
                raise InvalidInputError(
                    f"{label}: the count line says {count} points but the {size - pos} bytes "
                    f"after it hold at most {most} rows; the file is truncated or the count is "
                    "wrong, export it again"
                )
        names: list[str] | None = None
        if line and not all(_is_number(t) for t in _split(line, _delimiter(line))):
            head = line.strip().lstrip(b"/#").strip()
            names = [t.decode("utf-8", "replace") for t in _split(head, _delimiter(head))]
            line, line_no, pos = _next_line(f, line_no)
        if not line or count == 0:  # a header or count line only: a valid, empty cloud
            if names is None and count is None:
                raise InvalidInputError(f"{label}: the file holds no data rows; export it again")
            return PointCloud(np.empty((0, 3)))
        delim = _delimiter(line)
        n_cols = len(_split(line, delim))
        if n_cols < 3:
            raise _bad_row(label, line_no, line, 3)
        if names is not None and len(names) != n_cols:
            raise InvalidInputError(
                f"{label}: the header names {len(names)} columns ({', '.join(names)}) but line "
                f"{line_no} has {n_cols}; fix the header or the separator"
            )
        f.seek(pos)
        try:
            table = np.loadtxt(
                f,
                dtype=np.float64,
                delimiter=None if delim is None else delim.decode(),
                max_rows=count,
                ndmin=2,
                comments="#",
            )
        except ValueError:
            raise _locate_bad_row(f, label, pos, line_no, delim, n_cols) from None
    if count is not None and len(table) < count:
        raise InvalidInputError(
            f"{label}: the count line says {count} points but only {len(table)} rows follow; "
            "the file is truncated, export it again"
        )
    if names is None:
        names = _guess_names(n_cols, table[:1000], pts=fmt == "pts")
    xyz, fields = map_columns(label, names, [table[:, j] for j in range(n_cols)])
    if fmt == "pts" and "intensity" in fields:
        fields["intensity"] = fields["intensity"] + _PTS_SHIFT
    return build_cloud(label, xyz, fields)


def _bad_row(label: str, line_no: int, line: bytes, n_cols: int) -> InvalidInputError:
    text = line.strip().decode("utf-8", "replace")
    if len(text) > 60:
        text = text[:57] + "..."
    return InvalidInputError(
        f"{label}: line {line_no}: expected {n_cols} numeric columns, got {text!r}; "
        "fix or delete that row"
    )


def _locate_bad_row(
    f: BinaryIO, label: str, pos: int, line_no: int, delim: bytes | None, n_cols: int
) -> InvalidInputError:
    """Find the first bad row after numpy refused the block (the slow path, errors only)."""
    f.seek(pos)
    for k, raw in enumerate(f, start=line_no):
        if not raw.strip() or raw.lstrip().startswith(b"#"):
            continue
        tokens = _split(raw.split(b"#")[0], delim)
        if len(tokens) != n_cols or not all(_is_number(t) for t in tokens):
            return _bad_row(label, k, raw, n_cols)
    return InvalidInputError(f"{label}: the rows cannot be read as numbers; fix or re-export it")


def _fmt(values: npt.NDArray[Any]) -> str:
    if values.dtype.kind in "iub":
        return "%d"
    return "%.9g" if values.dtype.itemsize <= 4 else "%.17g"


def write_text(cloud: PointCloud, path: Path, label: str, *, fmt: str) -> None:
    """Write a text cloud (see the module docstring)."""
    xyz = cloud.xyz
    if fmt == "pts":
        cols: list[tuple[str, npt.NDArray[Any]]] = []
        if "intensity" in cloud:
            cols.append(("intensity", cloud["intensity"].astype(np.float64) - _PTS_SHIFT))
        if "rgb" in cloud:
            cols.extend((c, cloud["rgb"][:, k]) for k, c in enumerate("rgb"))
        head = f"{len(cloud)}\n"
        sep = " "
    else:
        cols = flat_columns(cloud.fields, rgb=("r", "g", "b"))
        sep = "," if fmt == "csv" else " "
        head = sep.join(["x", "y", "z", *(nm for nm, _ in cols)]) + "\n"
    row = sep.join(["%.6f"] * 3 + [_fmt(v) for _, v in cols]) + "\n"
    with open(path, "w", encoding="utf-8", newline="\n") as f:
        f.write(head)
        step = 200_000
        for lo in range(0, len(cloud), step):
            parts = [xyz[lo : lo + step, j].tolist() for j in range(3)]
            parts += [v[lo : lo + step].tolist() for _, v in cols]
            f.writelines(row % r for r in zip(*parts, strict=True))
