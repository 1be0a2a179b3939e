"""The format registry: suffix -> format name -> readers and writer; the public entry points.

A format has one writer and one or more readers, tried in order. The next reader is tried only
when a library failed on the file (:class:`~scaffscan.io._common.LibraryFailure`: its own
error or a native panic), never when scaffscan's own checks refused it: a header that
disagrees with the file's size is damage no other library would read right. This is the one
place fallbacks are chosen:

* LAS / LAZ: laspy with lazrs, then laspy with LASzip (old point-wise LAZ with no chunk table
  makes lazrs panic);
* E57: pye57, then the ``e57`` wheel (16-bit integer colours, which pye57 cannot represent).

The reader contract (``docs/formats.md``): for any bytes, :func:`read_cloud` returns a
:class:`~scaffscan.cloud.PointCloud` or raises an :class:`~scaffscan.errors.InvalidInputError`
whose one-line message names the file and the problem; every count in a header is checked
against the file's size before anything is allocated or looped over; a ``BaseException`` from
a binding becomes that error (``KeyboardInterrupt`` and ``SystemExit`` pass).
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Callable
from functools import partial
from pathlib import Path

import numpy as np

from scaffscan.cloud import PointCloud
from scaffscan.errors import InvalidInputError, ScaffscanError, UnsupportedFormatError
from scaffscan.io._common import (
    PASS_THROUGH,
    LibraryFailure,
    atomic_path,
    check_readable,
    label_of,
    one_line,
)
from scaffscan.io._e57 import read_e57, read_e57_rust, write_e57
from scaffscan.io._las import read_las, write_las
from scaffscan.io._pcd import read_pcd, write_pcd
from scaffscan.io._ply import read_ply, write_ply
from scaffscan.io._text import read_text, write_text
from scaffscan.typing import ArrayLike

__all__ = ["SUPPORTED_FORMATS", "cloud_format", "read_cloud", "write_cloud"]

Reader = Callable[[Path, str, int], PointCloud]
Writer = Callable[[PointCloud, Path, str], None]
_LAS_READERS: tuple[tuple[str, Reader], ...] = (
    ("laspy+lazrs", partial(read_las, backend="lazrs")),
    ("laspy+laszip", partial(read_las, backend="laszip")),
)

# format -> ((reader name, reader), ... in the order tried), writer
_FORMATS: dict[str, tuple[tuple[tuple[str, Reader], ...], Writer]] = {
    "las": (_LAS_READERS, partial(write_las, compress=False)),
    "laz": (_LAS_READERS, partial(write_las, compress=True)),
    "ply": ((("ply", read_ply),), write_ply),
    "pcd": ((("pcd", read_pcd),), write_pcd),
    "e57": ((("pye57", read_e57), ("e57", read_e57_rust)), write_e57),
    "xyz": ((("text", partial(read_text, fmt="xyz")),), partial(write_text, fmt="xyz")),
    "pts": ((("text", partial(read_text, fmt="pts")),), partial(write_text, fmt="pts")),
    "csv": ((("text", partial(read_text, fmt="csv")),), partial(write_text, fmt="csv")),
    "txt": ((("text", partial(read_text, fmt="txt")),), partial(write_text, fmt="txt")),
}
_SUFFIXES: dict[str, str] = {f".{name}": name for name in _FORMATS}

SUPPORTED_FORMATS: tuple[str, ...] = tuple(_FORMATS)
"""Format names read and written by :func:`read_cloud` and :func:`write_cloud`."""


def cloud_format(path: str | os.PathLike[str]) -> str:
    """The format name of a point-cloud file from its suffix (case-insensitive).

    Parameters
    ----------
    path : str or path-like
        The file; it need not exist.

    Returns
    -------
    str
        One of :data:`SUPPORTED_FORMATS`.

    Raises
    ------
    UnsupportedFormatError
        For any other suffix; the message lists the supported ones.

    Examples
    --------
    >>> cloud_format("site/SCAN_01.LAZ")
    'laz'
    """
    suffix = Path(path).suffix.lower()
    try:
        return _SUFFIXES[suffix]
    except KeyError:
        known = ", ".join(_SUFFIXES)
        got = f"suffix {suffix!r}" if suffix else "no suffix"
        raise UnsupportedFormatError(
            f"{label_of(path)}: {got} is not a point-cloud format scaffscan reads; supported "
            f"suffixes: {known}. Convert the file or rename it to its real format"
        ) from None


def _resolve(path: str | os.PathLike[str], format: str | None) -> str:
    if format is None:
        return cloud_format(path)
    name = str(format).lower().lstrip(".")
    if name not in _FORMATS:
        raise UnsupportedFormatError(
            f"{label_of(path)}: format {format!r} is not one of {', '.join(SUPPORTED_FORMATS)}"
        )
    return name


def read_cloud(path: str | os.PathLike[str], *, format: str | None = None) -> PointCloud:
    """Read a point cloud from LAS/LAZ, PLY, PCD, E57 or a text file.

    Parameters
    ----------
    path : str or path-like
        The file. Its suffix picks the format unless ``format`` is given.
    format : str, optional
        One of :data:`SUPPORTED_FORMATS`, to override the suffix.

    Returns
    -------
    PointCloud
        xyz of shape (n, 3), float64 metres as stored (site-grid coordinates kept exact), and
        the fields the file holds under scaffscan's names (``intensity``, ``rgb`` (n, 3) uint8,
        ``normal`` (n, 3), ``gps_time``, ``classification``, ``station``, ...; see each format's
        module). A valid file with no points gives an empty cloud.

    Raises
    ------
    InvalidInputError
        The file is missing, a folder, empty, truncated, has a header that disagrees with its
        size, NaN / Inf coordinates, or is otherwise damaged. The message starts with the file
        name and says what to do.
    UnsupportedFormatError
        The suffix (or ``format``) is not supported.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "two.xyz"
    >>> write_cloud(PointCloud([[835000.1234, 817000.4567, 1.0], [0, 0, 0]]), p)
    >>> read_cloud(p).xyz[0].round(4).tolist()
    [835000.1234, 817000.4567, 1.0]
    """
    label = label_of(path)
    p = Path(path)
    size = check_readable(p, label)
    fmt = _resolve(path, format)
    first: LibraryFailure | None = None
    tried: list[str] = []
    for name, reader in _FORMATS[fmt][0]:
        try:
            return _contained(reader, p, label, size, fmt)
        except LibraryFailure as exc:
            first = first or exc
            tried.append(f"{name}: {one_line(exc).removeprefix(label + ': ')}")
            if not exc.fallback:
                break
    if first is None:  # pragma: no cover - every format has a reader
        raise UnsupportedFormatError(f"{label}: no reader for {fmt}")
    if len(tried) > 1:
        others = "; ".join(tried[1:])
        raise InvalidInputError(f"{first} (also tried {others})") from first
    raise first


def _contained(reader: Reader, path: Path, label: str, size: int, fmt: str) -> PointCloud:
    """Run one reader under the contract: scaffscan's errors pass, anything else a library
    raises (a native panic too) becomes a :class:`LibraryFailure` naming the file."""
    try:
        # a damaged file's values overflow the field's dtype (an intensity of 1e308 in float32):
        # they become inf as in any cast; a library's warnings (numpy's loadtxt on blank lines,
        # plyfile on an empty row) are not the user's business: nothing reaches the terminal
        with np.errstate(over="ignore", invalid="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return reader(path, label, size)
    except ScaffscanError:
        raise
    except PASS_THROUGH:
        raise
    except MemoryError as exc:
        raise InvalidInputError(
            f"{label}: not enough memory to read the file; crop or downsample it first"
        ) from exc
    except RecursionError as exc:
        raise InvalidInputError(
            f"{label}: the {fmt.upper()} file nests too deep to read; it is damaged"
        ) from exc
    except BaseException as exc:  # a library's error never reaches the user raw
        raise LibraryFailure(
            f"{label}: cannot read the {fmt.upper()} file ({one_line(exc)}); the file is "
            "damaged or not really in that format, export it again"
        ) from exc


def write_cloud(
    cloud: PointCloud,
    path: str | os.PathLike[str],
    *,
    format: str | None = None,
    stations: ArrayLike | None = None,
) -> None:
    """Write a point cloud; the file appears only when it is complete.

    The data goes to a temporary file in the same folder, moved onto ``path`` at the end, so a
    failed write leaves neither a partial file nor the temporary one.

    Parameters
    ----------
    cloud : PointCloud
        The cloud; which fields a format keeps is described in its module (LAS, PLY, PCD and the
        text formats keep them all; E57 keeps intensity, rgb and station; PTS intensity and rgb).
    path : str or path-like
        The target file; its folder must exist. An existing file is replaced.
    format : str, optional
        One of :data:`SUPPORTED_FORMATS`, to override the suffix.
    stations : array_like of shape (k, 3), optional
        Where the scanner stood, row i for the points whose ``station`` is i (same frame and
        units): E57 stores each as its scan's pose translation, the scan's points in that
        scanner's frame, as E57 defines a pose; the other formats have no place for it (write
        a stations file beside, :func:`scaffscan.io.write_stations`).

    Raises
    ------
    InvalidInputError
        ``cloud`` is not a PointCloud, the folder does not exist, or writing fails.
    UnsupportedFormatError
        The suffix (or ``format``) is not supported.
    """
    label = label_of(path)
    p = Path(path)
    if not isinstance(cloud, PointCloud):
        raise InvalidInputError(f"{label}: expected a PointCloud to write; got {type(cloud)!r}")
    fmt = _resolve(path, format)
    if p.is_dir():
        raise InvalidInputError(f"{label}: is a folder; give a file path to write the cloud to")
    if not p.parent.is_dir():
        raise InvalidInputError(
            f"{label}: the folder {str(p.parent)!r} does not exist; create it first"
        )
    writer = _FORMATS[fmt][1]
    if stations is not None and fmt == "e57":
        writer = partial(write_e57, stations=stations)
    try:
        with atomic_path(p) as tmp:
            writer(cloud, tmp, label)
    except ScaffscanError:
        raise
    except OSError as exc:
        raise InvalidInputError(
            f"{label}: cannot write the file ({exc.strerror or one_line(exc)}); check the folder's "
            "permissions and free space"
        ) from exc
    except Exception as exc:
        raise InvalidInputError(
            f"{label}: writing the {fmt.upper()} file failed ({one_line(exc)}); check the "
            "folder's free space and permissions"
        ) from exc
