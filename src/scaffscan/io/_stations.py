"""Read and write scanner station positions: a text file of x, y, z per line."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from scaffscan._validate import as_points
from scaffscan.errors import InvalidInputError
from scaffscan.io._common import atomic_path, label_of, read_utf8
from scaffscan.typing import ArrayLike, FloatArray

__all__ = ["read_stations", "write_stations"]


def read_stations(path: str | os.PathLike[str]) -> FloatArray:
    """Scanner positions (k, 3) from a text file: one station per line, ``x y z`` or
    ``x,y,z`` in the scan's frame and units; blank lines and lines from ``#`` are skipped.

    Raises
    ------
    InvalidInputError
        The file is missing, unreadable, not UTF-8, holds no station, or a line is not three
        finite numbers; the message names the file and the line.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "stations.txt"
    >>> _ = p.write_text("# x y z\\n10.0, 8.5, 1.5\\n14 8.5 1.5\\n")
    >>> read_stations(p).tolist()
    [[10.0, 8.5, 1.5], [14.0, 8.5, 1.5]]
    """
    p = Path(path)
    label = label_of(p)
    text = read_utf8(p, label, what="a stations file", fix="write the stations as lines of x y z")
    rows: list[list[float]] = []
    for n, line in enumerate(text.splitlines(), start=1):
        body = line.split("#", 1)[0].replace(",", " ").split()
        if not body:
            continue
        try:
            row = [float(v) for v in body]
        except ValueError:
            row = []
        if len(row) != 3 or not np.isfinite(row).all():
            raise InvalidInputError(
                f"{label}: line {n} is not three numbers x y z ({line.strip()[:40]!r}); "
                "write one station per line"
            )
        rows.append(row)
    if not rows:
        raise InvalidInputError(f"{label}: holds no station; write one x y z per line")
    return np.array(rows, dtype=np.float64)


def write_stations(stations: ArrayLike, path: str | os.PathLike[str]) -> Path:
    """Write scanner positions (k, 3) as ``x y z`` lines (0.1 mm) under a ``#`` header, atomically;
    returns the path. :func:`read_stations` reads it back.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = write_stations([[1, 2, 1.5]], pathlib.Path(tempfile.mkdtemp()) / "st.txt")
    >>> read_stations(p).tolist()
    [[1.0, 2.0, 1.5]]
    """
    heads = as_points(stations, min_count=1, name="stations")
    out = Path(path)
    text = "# scanner stations: x y z, the scan's frame and units\n" + "".join(
        f"{x:.4f} {y:.4f} {z:.4f}\n" for x, y, z in heads
    )
    with atomic_path(out) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return out
