"""Growing maps a live monitor reads: a folder of map snapshots, or a ROS bag of PointCloud2.

A snapshot folder receives the whole map so far, again and again, as PCD, PLY or LAS files;
a name starting with a dot is still being written and is not read. A bag holds
``sensor_msgs/PointCloud2`` messages (ROS 1 ``.bag``, ROS 2 ``.db3`` / ``.mcap``), read with
``rosbags``; their points are decoded with a numpy dtype built from the message's fields,
offsets and ``point_step``.
"""

from __future__ import annotations

import os
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from scaffscan.errors import InvalidInputError, MissingDependencyError
from scaffscan.typing import FloatArray

__all__ = [
    "BAG_SUFFIXES",
    "SNAPSHOT_SUFFIXES",
    "BagCloud",
    "decode_pointcloud2",
    "is_bag",
    "latest_snapshot",
    "read_bag_clouds",
]

SNAPSHOT_SUFFIXES: tuple[str, ...] = (".pcd", ".ply", ".las", ".laz")
"""Map snapshots a folder may receive."""

BAG_SUFFIXES: tuple[str, ...] = (".bag", ".db3", ".mcap")
"""ROS bags: ROS 1, ROS 2 sqlite3 and MCAP storage (or a ROS 2 bag folder)."""

# sensor_msgs/PointField datatypes -> numpy kinds
_DATATYPES = {1: "i1", 2: "u1", 3: "i2", 4: "u2", 5: "i4", 6: "u4", 7: "f4", 8: "f8"}


def is_bag(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` is a ROS bag (by suffix, or a ROS 2 bag folder with metadata.yaml)."""
    p = Path(path)
    return p.suffix.lower() in BAG_SUFFIXES or (p.is_dir() and (p / "metadata.yaml").is_file())


def latest_snapshot(folder: str | os.PathLike[str]) -> Path | None:
    """The newest finished snapshot in ``folder`` (by modification time, then name), or
    ``None``; files whose names start with a dot are still being written."""
    best: tuple[float, str, Path] | None = None
    with os.scandir(folder) as it:
        for e in it:
            if e.name.startswith(".") or not e.is_file():
                continue
            if os.path.splitext(e.name)[1].lower() not in SNAPSHOT_SUFFIXES:
                continue
            key = (e.stat().st_mtime, e.name, Path(e.path))
            if best is None or key[:2] > best[:2]:
                best = key
    return None if best is None else best[2]


def decode_pointcloud2(
    fields: Sequence[Any],
    data: bytes | np.ndarray,
    *,
    point_step: int,
    n_points: int,
    is_bigendian: bool = False,
    label: str = "PointCloud2",
) -> FloatArray:
    """The finite x, y, z (n, 3) float64 of a ``sensor_msgs/PointCloud2`` payload.

    Parameters
    ----------
    fields : sequence
        The message's ``fields``: objects with ``name``, ``offset``, ``datatype`` (1..8) and
        ``count``.
    data : bytes or ndarray of uint8
        The payload, ``n_points * point_step`` bytes at least (rows padded by ``row_step`` are
        not supported: the message must be dense in memory, as maps are).
    point_step : int
        Bytes a point.
    n_points : int
        ``width * height``.

    Examples
    --------
    >>> from types import SimpleNamespace as F
    >>> fs = [F(name=n, offset=4 * i, datatype=7, count=1) for i, n in enumerate("xyz")]
    >>> raw = np.array([[1, 2, 3, 0], [4, 5, 6, 0]], "<f4").tobytes()
    >>> decode_pointcloud2(fs, raw, point_step=16, n_points=2).tolist()
    [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]
    """
    by_name = {f.name: f for f in fields}
    missing = [n for n in "xyz" if n not in by_name]
    if missing:
        names = ", ".join(by_name) or "none"
        raise InvalidInputError(
            f"{label}: the message has no {'/'.join(missing)} field (fields: {names}); "
            "a map must carry x, y and z"
        )
    end = ">" if is_bigendian else "<"
    formats: list[str] = []
    offsets: list[int] = []
    for n in "xyz":
        f = by_name[n]
        if f.datatype not in _DATATYPES:
            raise InvalidInputError(f"{label}: field {n} has unknown datatype {f.datatype}")
        formats.append(end + _DATATYPES[f.datatype])
        offsets.append(int(f.offset))
    dtype = np.dtype(
        {"names": ["x", "y", "z"], "formats": formats, "offsets": offsets, "itemsize": point_step}
    )
    if dtype.itemsize != point_step or max(offsets) >= point_step:
        raise InvalidInputError(f"{label}: fields lie beyond point_step {point_step}")
    buf = np.frombuffer(data if isinstance(data, bytes) else np.ascontiguousarray(data), np.uint8)
    need = n_points * point_step
    if len(buf) < need:
        raise InvalidInputError(
            f"{label}: {n_points} points of {point_step} bytes need {need} bytes; the message "
            f"holds {len(buf)} (a truncated message)"
        )
    rec = buf[:need].view(dtype)
    xyz = np.column_stack([rec["x"], rec["y"], rec["z"]]).astype(np.float64)
    return xyz[np.isfinite(xyz).all(axis=1)]


@dataclass(frozen=True)
class BagCloud:
    """One PointCloud2 message of a bag: its time (seconds), topic and points (n, 3)."""

    t: float
    topic: str
    xyz: FloatArray


def read_bag_clouds(
    path: str | os.PathLike[str], *, topic: str | None = None
) -> Iterator[BagCloud]:
    """The PointCloud2 messages of a ROS 1 / ROS 2 bag, in time order.

    Raises
    ------
    MissingDependencyError
        Without ``rosbags``.
    InvalidInputError
        When the bag cannot be read, or holds no PointCloud2 message (on ``topic``).
    """
    try:
        from rosbags.highlevel import AnyReader
        from rosbags.typesys import Stores, get_typestore
    except ImportError:  # pragma: no cover - rosbags is a dependency
        raise MissingDependencyError(
            "reading ROS bags needs rosbags: pip install rosbags"
        ) from None
    p = Path(path)
    if not p.exists():
        raise InvalidInputError(f"{p}: no such bag")
    try:
        reader = AnyReader([p], default_typestore=get_typestore(Stores.ROS2_HUMBLE))
        reader.open()
    except Exception as exc:  # rosbags raises its own types for every damage
        raise InvalidInputError(f"{p}: not a readable ROS bag ({exc})") from None
    try:
        conns = [
            c
            for c in reader.connections
            if c.msgtype in ("sensor_msgs/msg/PointCloud2", "sensor_msgs/PointCloud2")
            and (topic is None or c.topic == topic)
        ]
        if not conns:
            have = ", ".join(sorted({f"{c.topic} ({c.msgtype})" for c in reader.connections}))
            where = f" on topic {topic}" if topic else ""
            raise InvalidInputError(
                f"{p}: no sensor_msgs/PointCloud2 messages{where}; the bag holds "
                f"{have or 'no topics'}; record the map topic (e.g. LIO-SAM's "
                "/lio_sam/mapping/map_global)"
            )
        for conn, stamp, raw in reader.messages(connections=conns):
            msg: Any = reader.deserialize(raw, conn.msgtype)
            xyz = decode_pointcloud2(
                msg.fields,
                msg.data,
                point_step=int(msg.point_step),
                n_points=int(msg.width) * int(msg.height),
                is_bigendian=bool(msg.is_bigendian),
                label=f"{p}: {conn.topic}",
            )
            yield BagCloud(t=stamp * 1e-9, topic=conn.topic, xyz=xyz)
    finally:
        reader.close()
