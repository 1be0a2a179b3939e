"""Reading a cloud in chunks of points, so that a pass over a large file holds one chunk.

LAS and LAZ files are read with laspy's ``chunk_iterator`` (a LAZ file is decompressed chunk by
chunk); any other format is read whole by :func:`scaffscan.io.read_cloud` and handed out in
slices (those formats hold no index to read a part of the file by).
"""

from __future__ import annotations

import os
from collections.abc import Iterator, Sequence
from pathlib import Path

import laspy
import numpy as np

from scaffscan.cloud import PointCloud
from scaffscan.errors import InvalidInputError
from scaffscan.io._registry import cloud_format, read_cloud

__all__ = ["CHUNK_POINTS", "read_chunks"]

CHUNK_POINTS = 2_000_000
"""Points per chunk by default: about 50 MB of coordinates and a field or two."""

_LAS_NAMES = {"point_source_id": "point_source_id", "intensity": "intensity"}
"""scaffscan field -> LAS standard dimension, for the fields a chunk can carry."""


def read_chunks(
    path: str | os.PathLike[str],
    *,
    chunk_points: int = CHUNK_POINTS,
    fields: Sequence[str] = ("station",),
) -> Iterator[PointCloud]:
    """The points of a cloud file, ``chunk_points`` at a time, in file order.

    Parameters
    ----------
    path : path
        A cloud file of any format :func:`scaffscan.io.read_cloud` reads.
    chunk_points : int
        Points per chunk (the last one may hold fewer); at least 1.
    fields : sequence of str
        The fields each chunk carries, where the file has them (``station``, an extra-bytes
        dimension of the files scaffscan writes; ``intensity``; ``point_source_id``); the
        others are left out, so that a chunk is its coordinates and these.

    Yields
    ------
    PointCloud
        The next chunk, coordinates in the file's units (float64, scale and offset applied).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from scaffscan.io import write_cloud
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "c.laz"
    >>> write_cloud(PointCloud(np.arange(30.0).reshape(10, 3)), p)
    >>> [len(c) for c in read_chunks(p, chunk_points=4)]
    [4, 4, 2]
    """
    n = int(chunk_points)
    if n < 1:
        raise InvalidInputError(f"chunk_points must be at least 1; got {chunk_points!r}")
    p = Path(path)
    fmt = cloud_format(p)
    if fmt not in ("las", "laz"):
        whole = read_cloud(p)
        keep = {k: whole[k] for k in fields if k in whole}
        for start in range(0, len(whole), n):
            sl = slice(start, start + n)
            yield PointCloud(whole.xyz[sl], {k: v[sl] for k, v in keep.items()}, copy=False)
        return
    try:
        reader = laspy.open(p)
    except Exception as exc:  # laspy's own errors: one line naming the file
        raise InvalidInputError(f"{p}: not a readable {fmt.upper()} file ({exc})") from exc
    with reader:
        dims = set(reader.header.point_format.dimension_names)
        names = {k: _LAS_NAMES.get(k, k) for k in fields if _LAS_NAMES.get(k, k) in dims}
        try:
            for chunk in reader.chunk_iterator(n):
                xyz = np.column_stack(
                    [np.asarray(chunk.x), np.asarray(chunk.y), np.asarray(chunk.z)]
                ).astype(np.float64, copy=False)
                got = {k: np.asarray(chunk[d]) for k, d in names.items()}
                yield PointCloud(xyz, got, copy=False)
        except BaseException as exc:  # lazrs panics are BaseExceptions
            if isinstance(exc, GeneratorExit | KeyboardInterrupt | SystemExit):
                raise
            raise InvalidInputError(
                f"{p}: the points could not be read in chunks ({type(exc).__name__}: {exc}); "
                "the file is damaged, or an old point-wise LAZ: inspect it without --tile (the "
                "whole-file reader also tries LASzip)"
            ) from exc
