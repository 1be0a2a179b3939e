"""E57 through pye57 (libE57Format), or the ``e57`` wheel (Rust) when pye57 fails: every scan,
moved by its pose, concatenated.

Before either library opens the file its 48-byte header is checked: the signature, the page
size, the physical length equal to the file's size and the XML section inside the file. pye57
reads first; when it fails (16-bit integer colours, written by las2e57, are not representable in
its 8-bit buffers) the format registry tries the ``e57`` wheel, which reads every scan with its
pose applied, colours as 0..1 (scaled here to 0..255) and intensity normalised to 0..1 by the
file's limits. It panics on some damaged files; the panic is contained like any error.

Fields: ``intensity`` and ``rgb`` where every scan has them, ``station`` = scan index. Points whose
``cartesianInvalidState`` is set are dropped. libE57 prints debug text on stderr when it fails;
it is silenced at the file-descriptor level so only scaffscan's one-line message is seen. Writing
gives one scan per ``station`` value (one scan without it) with xyz, intensity and rgb; other
fields are not written. pye57 stores coordinates in single precision, so each scan is written
relative to an origin that its pose translation carries (readers apply it), keeping
sub-millimetre precision at site-grid coordinates: where the scanner positions are given
(``write_cloud(..., stations=...)``), each scan's origin is its scanner's position, so the
pose's translation is where the scanner stood, as E57 defines it; otherwise it is the floor of
the scan's minimum, a point below every point of the scan, which :func:`read_e57_poses`'s
callers never take for a scanner (a scanner stands above the lowest point it saw).
"""

from __future__ import annotations

import os
import re
import struct
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from scaffscan.cloud import PointCloud
from scaffscan.errors import InvalidInputError
from scaffscan.geometry import RigidTransform
from scaffscan.io._common import (
    PASS_THROUGH,
    LibraryFailure,
    build_cloud,
    one_line,
    quiet_stderr,
)

__all__ = [
    "check_e57_header",
    "read_e57",
    "read_e57_poses",
    "read_e57_rust",
    "write_e57",
    "write_e57_stations",
]

_COLOURS = ("colorRed", "colorGreen", "colorBlue")
_SIGNATURE = b"ASTM-E57"
_PAGE = 1024
_RECORD_COUNT = re.compile(r'<points\b[^>]*\brecordCount="(\d+)"')


def _fail(label: str, exc: BaseException) -> LibraryFailure:
    return LibraryFailure(
        f"{label}: cannot read the E57 file: {one_line(exc)}; the file is damaged, export it again"
    )


def check_e57_header(path: Path, label: str, size: int) -> None:
    """Refuse a file whose E57 header disagrees with its size, before a library opens it.

    Raises
    ------
    InvalidInputError
        No ``ASTM-E57`` signature, a page size other than 1024, a physical length other than
        the file's size, or an XML section outside the file.
    """
    with open(path, "rb") as f:
        head = f.read(48)
    if len(head) < 48 or head[:8] != _SIGNATURE:
        raise InvalidInputError(
            f"{label}: not an E57 file (it does not start with 'ASTM-E57'); check the file or "
            "its suffix"
        )
    length, xml_offset, xml_length, page = struct.unpack_from("<QQQQ", head, 16)
    if page != _PAGE or length != size or length % _PAGE:
        raise InvalidInputError(
            f"{label}: the E57 header gives a length of {length} bytes in pages of {page}, but "
            f"the file is {size} bytes in pages of {_PAGE}; it is truncated or damaged, export "
            "it again"
        )
    # the XML's logical bytes take 1020 of every 1024 physical ones (4 bytes of checksum)
    if xml_offset < 48 or xml_offset + xml_length * _PAGE // (_PAGE - 4) > size + _PAGE:
        raise InvalidInputError(
            f"{label}: the E57 header puts {xml_length} bytes of XML at byte {xml_offset}, "
            f"beyond the file's {size} bytes; the file is damaged, export it again"
        )


def read_e57(path: Path, label: str, size: int) -> PointCloud:
    """Read all scans of an E57 file through pye57 (see the module docstring)."""
    import pye57

    check_e57_header(path, label, size)
    parts: list[dict[str, npt.NDArray[Any]]] = []
    try:
        with quiet_stderr():
            e57 = pye57.E57(str(path))
            try:
                for i in range(e57.scan_count):
                    have = set(e57.get_header(i).point_fields)
                    scan = e57.read_scan(
                        i,
                        intensity="intensity" in have,
                        colors=set(_COLOURS) <= have,
                        transform=True,
                        ignore_missing_fields=True,
                    )
                    scan["station"] = np.full(len(scan["cartesianX"]), i, dtype=np.int16)
                    parts.append(scan)
            finally:
                e57.close()
    except InvalidInputError:
        raise
    except PASS_THROUGH:
        raise
    except BaseException as exc:  # a native error is contained
        raise _fail(label, exc) from exc
    if not parts:
        return PointCloud(np.empty((0, 3)))
    xyz = np.concatenate(
        [np.stack([p["cartesianX"], p["cartesianY"], p["cartesianZ"]], axis=1) for p in parts]
    ).astype(np.float64)
    fields: dict[str, npt.NDArray[Any]] = {"station": np.concatenate([p["station"] for p in parts])}
    if all("intensity" in p for p in parts):
        fields["intensity"] = np.concatenate([p["intensity"] for p in parts])
    if all(_COLOURS[0] in p for p in parts):
        fields["rgb"] = np.concatenate(
            [np.stack([p[c] for c in _COLOURS], axis=1) for p in parts]
        ).astype(np.uint8)
    return build_cloud(label, xyz, fields)


def read_e57_rust(path: Path, label: str, size: int) -> PointCloud:
    """Read all scans of an E57 file through the ``e57`` wheel (see the module docstring).

    ``station`` is the scan index when the scans' record counts add up to the points read.
    """
    import e57

    check_e57_header(path, label, size)
    try:
        with quiet_stderr():  # a Rust panic prints its backtrace on fd 2
            data = e57.read_points(str(path))
            xml = e57.raw_xml(str(path))
            xyz = np.asarray(data.points, dtype=np.float64).reshape(-1, 3)
            color = np.asarray(data.color, dtype=np.float64)
            intensity = np.asarray(data.intensity, dtype=np.float64)
    except PASS_THROUGH:
        raise
    except BaseException as exc:  # pyo3 panics are BaseExceptions
        raise _fail(label, exc) from exc
    n = len(xyz)
    fields: dict[str, npt.NDArray[Any]] = {}
    counts = [int(c) for c in _RECORD_COUNT.findall(xml)]
    if counts and sum(counts) == n:
        fields["station"] = np.repeat(np.arange(len(counts), dtype=np.int16), counts)
    if n and intensity.size == n:
        fields["intensity"] = intensity.reshape(n).astype(np.float32)
    if n and color.shape == (n, 3):
        fields["rgb"] = np.clip(np.rint(color * 255.0), 0, 255).astype(np.uint8)
    return build_cloud(label, xyz, fields)


def _xml_section(path: Path, label: str) -> bytes:
    """The E57 file's XML section, its pages' checksums left out."""
    size = path.stat().st_size
    check_e57_header(path, label, size)
    with open(path, "rb") as f:
        head = f.read(48)
        _, offset, length, _ = struct.unpack_from("<QQQQ", head, 16)
        out = bytearray()
        pos = offset
        while len(out) < length:
            f.seek(pos)
            page_end = (pos // _PAGE + 1) * _PAGE - 4  # the last 4 bytes of a page: checksum
            chunk = f.read(min(page_end - pos, length - len(out)))
            if not chunk:
                break
            out += chunk
            pos = page_end + 4
    return bytes(out)


def _local(tag: str) -> str:
    return tag.rsplit("}", 1)[-1]


def _child(node: ET.Element, name: str) -> ET.Element | None:
    return next((c for c in node if _local(c.tag) == name), None)


def _numbers(node: ET.Element | None, names: str) -> list[float] | None:
    if node is None:
        return None
    out = []
    for n in names:
        c = _child(node, n)
        if c is None:
            return None
        try:  # an empty element holds the default, 0
            out.append(float(c.text) if c.text and c.text.strip() else 0.0)
        except ValueError:
            return None
    return out


def read_e57_poses(path: str | os.PathLike[str]) -> list[RigidTransform | None]:
    """Each scan's pose in an E57 file, in scan order: its frame to the file's (rotation from
    the unit quaternion, translation in metres); ``None`` for a scan without a pose.

    Only the XML section is read (the header checked against the file's size first), never the
    points. E57 defines a scan's frame as the scanner's, so a pose's translation is where the
    scanner stood, where the writer followed the standard (scaffscan does where it knows the
    positions; see the module docstring).

    Raises
    ------
    InvalidInputError
        Not an E57 file, a header that disagrees with the file's size, or XML that does not
        parse.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from scaffscan.cloud import PointCloud
    >>> from scaffscan.geometry import RigidTransform
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "two.e57"
    >>> scans = [PointCloud(np.random.default_rng(0).normal(size=(50, 3))) for _ in range(2)]
    >>> poses = [RigidTransform(translation=t) for t in ([10.0, 2.0, 1.5], [4.0, 0.0, 1.0])]
    >>> _ = write_e57_stations(scans, poses, p)
    >>> [pose.translation.tolist() for pose in read_e57_poses(p)]
    [[10.0, 2.0, 1.5], [4.0, 0.0, 1.0]]
    """
    from scipy.spatial.transform import Rotation

    from scaffscan.io._common import label_of

    p = Path(path)
    label = label_of(p)
    if not p.is_file():
        raise InvalidInputError(f"{label}: no such file; check the path")
    try:
        root = ET.fromstring(_xml_section(p, label).rstrip(b"\0 \n"))
    except ET.ParseError as exc:
        raise InvalidInputError(
            f"{label}: the E57 file's XML does not parse ({exc}); the file is damaged, export "
            "it again"
        ) from exc
    data3d = _child(root, "data3D")
    out: list[RigidTransform | None] = []
    for scan in [] if data3d is None else list(data3d):
        pose = _child(scan, "pose")
        t = _numbers(None if pose is None else _child(pose, "translation"), "xyz")
        q = _numbers(None if pose is None else _child(pose, "rotation"), "wxyz")
        if t is None or not np.isfinite(t).all():
            out.append(None)
            continue
        w, x, y, z = q if q is not None and np.isfinite(q).all() else (1.0, 0.0, 0.0, 0.0)
        rot = Rotation.from_quat([x, y, z, w]).as_matrix() if any((w, x, y, z)) else np.eye(3)
        out.append(RigidTransform(rotation=rot, translation=np.asarray(t, dtype=np.float64)))
    return out


def write_e57(
    cloud: PointCloud, path: Path, label: str, *, stations: npt.ArrayLike | None = None
) -> None:
    """Write xyz, intensity and rgb, one scan per station; ``stations`` (k, 3), row i the
    scanner of the points whose ``station`` is i, become the poses' translations (see the
    module docstring)."""
    import pye57

    if "station" in cloud and len(cloud):
        station = cloud["station"]
        values = np.unique(station)
        groups = [np.flatnonzero(station == s) for s in values]
    else:
        values = np.zeros(1, dtype=np.int64)
        groups = [np.arange(len(cloud))] if len(cloud) else []
    heads = None if stations is None else np.asarray(stations, dtype=np.float64).reshape(-1, 3)
    if heads is not None and (values.min() < 0 or values.max() >= len(heads)):
        raise InvalidInputError(
            f"{label}: {len(heads)} scanner positions given for station values "
            f"{int(values.min())}..{int(values.max())}; give one position a station"
        )
    path.unlink(missing_ok=True)  # libE57 will not write over the temporary file
    with quiet_stderr():
        e57 = pye57.E57(str(path), mode="w")
        try:
            for k, idx in enumerate(groups):
                # pye57 stores coordinates in single precision: write them relative to the
                # scanner (or, unknown, the scan's lowest corner) and put that in the pose
                if heads is not None:
                    origin = heads[int(values[k])]
                else:
                    origin = np.floor(cloud.xyz[idx].min(axis=0))
                xyz = cloud.xyz[idx] - origin
                data: dict[str, npt.NDArray[Any]] = {
                    "cartesianX": np.ascontiguousarray(xyz[:, 0]),
                    "cartesianY": np.ascontiguousarray(xyz[:, 1]),
                    "cartesianZ": np.ascontiguousarray(xyz[:, 2]),
                }
                if "intensity" in cloud:
                    data["intensity"] = np.ascontiguousarray(cloud["intensity"][idx])
                if "rgb" in cloud:
                    rgb = cloud["rgb"][idx]
                    for j, c in enumerate(_COLOURS):
                        data[c] = np.ascontiguousarray(rgb[:, j])
                e57.write_scan_raw(
                    data,
                    name=f"station {k}",
                    rotation=np.array([1.0, 0.0, 0.0, 0.0]),
                    translation=origin,
                )
        finally:
            e57.close()


def write_e57_stations(
    scans: Sequence[PointCloud], poses: Sequence[RigidTransform], path: str | os.PathLike[str]
) -> Path:
    """Write station scans as one E57 file, one scan each in its own frame with its pose, so
    that readers (scaffscan's included) apply the poses and get the registered cloud.

    Each scan keeps xyz (in its scanner's frame: pye57 stores single precision, about 4 µm at
    60 m), intensity and rgb where it has them; its pose (rotation as a unit quaternion, and
    translation) takes it to the survey's frame. Written atomically.

    Raises
    ------
    InvalidInputError
        Scans and poses of different counts, an empty scan, or a write that fails.
    """
    import pye57
    from scipy.spatial.transform import Rotation

    from scaffscan.io._common import atomic_path, label_of

    out = Path(path)
    label = label_of(out)
    if len(scans) != len(poses) or not scans:
        raise InvalidInputError(
            f"{label}: needs one pose a scan; got {len(scans)} scans and {len(poses)} poses"
        )
    if not out.parent.is_dir():
        raise InvalidInputError(f"{label}: the folder {str(out.parent)!r} does not exist")
    with atomic_path(out) as tmp:
        tmp.unlink(missing_ok=True)  # libE57 will not write over the temporary file
        with quiet_stderr():
            e57 = pye57.E57(str(tmp), mode="w")
            try:
                for k, (scan, pose) in enumerate(zip(scans, poses, strict=True)):
                    if not len(scan):
                        raise InvalidInputError(f"{label}: station {k} holds no point")
                    data: dict[str, npt.NDArray[Any]] = {
                        "cartesianX": np.ascontiguousarray(scan.xyz[:, 0]),
                        "cartesianY": np.ascontiguousarray(scan.xyz[:, 1]),
                        "cartesianZ": np.ascontiguousarray(scan.xyz[:, 2]),
                    }
                    if "intensity" in scan:
                        data["intensity"] = np.ascontiguousarray(scan["intensity"])
                    if "rgb" in scan:
                        for j, c in enumerate(_COLOURS):
                            data[c] = np.ascontiguousarray(scan["rgb"][:, j])
                    x, y, z, w = Rotation.from_matrix(pose.rotation).as_quat()
                    e57.write_scan_raw(
                        data,
                        name=f"station {k}",
                        rotation=np.array([w, x, y, z]),
                        translation=np.asarray(pose.translation, dtype=np.float64),
                    )
            finally:
                e57.close()
    return out
