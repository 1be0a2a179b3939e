"""Helpers shared by the format modules: path checks, messages, names, atomic writes, and the
containment of a library's failures (its errors and its native panics)."""

from __future__ import annotations

import contextlib
import os
import re
import sys
import tempfile
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from scaffscan.cloud import FIELDS, PointCloud
from scaffscan.errors import InvalidInputError, ScaffscanError

__all__ = [
    "PASS_THROUGH",
    "LibraryFailure",
    "PlanarCloudError",
    "atomic_path",
    "build_cloud",
    "check_fits",
    "check_readable",
    "clean_name",
    "flat_columns",
    "group_columns",
    "label_of",
    "library_errors",
    "map_columns",
    "one_line",
    "quiet_stderr",
    "to_uint8",
    "unique_names",
]

_BAD_CHARS = re.compile(r"[^a-z0-9_]")
_RESERVED = {"x", "y", "z"}


PASS_THROUGH: tuple[type[BaseException], ...] = (KeyboardInterrupt, SystemExit, GeneratorExit)
"""What a reader never turns into an :class:`InvalidInputError`: the user's Ctrl-C and exits."""


class LibraryFailure(InvalidInputError):
    """A reading library failed on the file: its own error, or a native panic (pyo3's
    ``PanicException`` is a ``BaseException``, so ``except Exception`` misses it).

    The format registry catches it to try the format's next reader (``fallback``), and raises
    the first one's message when none reads the file.
    """

    def __init__(self, message: str, *, fallback: bool = True) -> None:
        super().__init__(message)
        self.fallback = fallback


class PlanarCloudError(InvalidInputError):
    """A file with x and y coordinates but no z: refused by :func:`read_cloud` (every 3-D stage
    needs z), described by ``scaffscan info`` in 2-D.

    Attributes
    ----------
    xy : ndarray of shape (n, 2)
        The coordinates, float64.
    fields : dict of str to ndarray
        The other columns, under scaffscan's names.
    """

    def __init__(
        self, message: str, xy: npt.NDArray[np.float64], fields: Mapping[str, npt.NDArray[Any]]
    ) -> None:
        super().__init__(message)
        self.xy = xy
        self.fields = dict(fields)


def one_line(exc: BaseException) -> str:
    """The first line of an exception's text, or its type's name when it has none."""
    text = str(exc).strip()
    return text.splitlines()[0].strip() if text else type(exc).__name__


@contextlib.contextmanager
def library_errors(label: str, what: str, *, fallback: bool = True) -> Iterator[None]:
    """Turn whatever a library raises in the block into a :class:`LibraryFailure` naming
    ``label`` and ``what`` it was reading (scaffscan's own errors and :data:`PASS_THROUGH`
    pass; a ``MemoryError`` becomes a plain :class:`InvalidInputError`)."""
    try:
        yield
    except ScaffscanError:
        raise
    except PASS_THROUGH:
        raise
    except MemoryError as exc:
        raise InvalidInputError(
            f"{label}: not enough memory to read the file; crop or downsample it first"
        ) from exc
    except BaseException as exc:  # native panics are BaseExceptions
        raise LibraryFailure(
            f"{label}: cannot read the {what} ({one_line(exc)}); the file is damaged or not "
            "really in that format, export it again",
            fallback=fallback,
        ) from exc


def label_of(path: str | os.PathLike[str]) -> str:
    """The file name as the user gave it, for the start of every message."""
    return os.fspath(path)


def check_readable(path: Path, label: str) -> int:
    """Check that ``path`` is an existing, non-empty regular file; return its size in bytes."""
    if not path.exists():
        raise InvalidInputError(f"{label}: no such file; check the path and the working folder")
    if path.is_dir():
        raise InvalidInputError(f"{label}: is a folder, not a point-cloud file; give a file path")
    try:
        size = path.stat().st_size
    except OSError as exc:
        raise InvalidInputError(f"{label}: cannot read the file ({exc.strerror})") from exc
    if size == 0:
        raise InvalidInputError(
            f"{label}: the file is empty (0 bytes); the export or copy did not finish, redo it"
        )
    if not os.access(path, os.R_OK):
        raise InvalidInputError(f"{label}: permission denied; make the file readable")
    return size


def read_utf8(path: Path, label: str, *, what: str, fix: str) -> str:
    """The text of a small UTF-8 file, or a one-line error naming it: a folder (``what``: the
    kind of file expected), missing or unreadable, not UTF-8 (``fix``: how to save it)."""
    if path.is_dir():
        raise InvalidInputError(f"{label}: is a folder, not {what}; give a file path")
    check_readable(path, label)
    try:
        return path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise InvalidInputError(f"{label}: not a UTF-8 text file; {fix}") from None


def check_fits(
    label: str, *, what: str, declared: int, row_bytes: int, available: int, unit: str = "points"
) -> None:
    """Raise, before allocating, when ``declared`` rows of ``row_bytes`` exceed ``available``."""
    if declared < 0:
        raise InvalidInputError(f"{label}: {what} declares {declared} {unit}; it is corrupt")
    need = declared * row_bytes
    if need > available:
        whole = available // row_bytes if row_bytes else 0
        raise InvalidInputError(
            f"{label}: {what} declares {declared} {unit} ({need} bytes) but the file holds "
            f"only {available} bytes of data ({whole} complete {unit}); the file is truncated "
            "or its header is wrong, export it again"
        )


def clean_name(raw: str) -> str:
    """A field name from a file's column / dimension name: lower case, ``[a-z0-9_]`` only.

    Examples
    --------
    >>> clean_name("Scan Angle (deg)"), clean_name("3dist"), clean_name("X")
    ('scan_angle__deg_', 'f_3dist', 'x_')
    """
    name = _BAD_CHARS.sub("_", raw.strip().lower()) or "field"
    if name[0].isdigit():
        name = "f_" + name
    if name in _RESERVED:
        name += "_"
    return name


def unique_names(names: Sequence[str], taken: set[str] | None = None) -> list[str]:
    """Make names unique by appending ``_2``, ``_3`` ... to repeats (and to ``taken`` names)."""
    seen = set(taken or ())
    out = []
    for name in names:
        new, k = name, 2
        while new in seen:
            new, k = f"{name}_{k}", k + 1
        seen.add(new)
        out.append(new)
    return out


def group_columns(names: Sequence[str]) -> list[tuple[str, list[int]]]:
    """Group columns ``foo_0, foo_1, ... foo_k`` (k >= 1, in order) into one field ``foo``.

    Returns ``(field name, column indices)`` pairs in column order; other columns stand alone.
    This is how scaffscan writes 2-D fields to formats without array columns.

    Examples
    --------
    >>> group_columns(["a", "h_0", "h_1", "b_1"])
    [('a', [0]), ('h', [1, 2]), ('b_1', [3])]
    """
    out: list[tuple[str, list[int]]] = []
    i = 0
    while i < len(names):
        m = re.fullmatch(r"(.+)_0", names[i])
        if m:
            base, j = m.group(1), i + 1
            while j < len(names) and names[j] == f"{base}_{j - i}":
                j += 1
            if j - i >= 2:
                out.append((base, list(range(i, j))))
                i = j
                continue
        out.append((names[i], [i]))
        i += 1
    return out


def build_cloud(
    label: str,
    xyz: npt.NDArray[np.float64],
    fields: Mapping[str, npt.NDArray[Any]],
    *,
    drop_invalid: bool = False,
) -> PointCloud:
    """Check coordinates for NaN / Inf and make the cloud (arrays are not copied).

    ``drop_invalid`` drops such points silently (organized PCD clouds mark holes with NaN);
    otherwise they raise :class:`InvalidInputError` naming the file and the count.
    """
    finite = np.isfinite(xyz).all(axis=1)
    if not finite.all():
        if not drop_invalid:
            bad = int(np.count_nonzero(~finite))
            raise InvalidInputError(
                f"{label}: {bad} {'point has' if bad == 1 else 'points have'} NaN or Inf "
                "coordinates; drop invalid points in the software that exported the file "
                "and export it again"
            )
        xyz = xyz[finite]
        fields = {k: v[finite] for k, v in fields.items()}
    try:
        return PointCloud(np.ascontiguousarray(xyz), fields, copy=False)
    except InvalidInputError as exc:
        raise InvalidInputError(f"{label}: {exc}") from exc


@contextlib.contextmanager
def atomic_path(path: Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; move it onto ``path`` only if the block succeeds.

    The temporary name keeps the suffix, so libraries that look at it behave the same.
    """
    fd, tmp_name = tempfile.mkstemp(
        dir=path.parent, prefix=f".{path.name}.", suffix=f".tmp{path.suffix}"
    )
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        yield tmp
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; a written file gets the usual mode
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise


@contextlib.contextmanager
def quiet_stderr() -> Iterator[None]:
    """Silence file descriptor 2 at the OS level (libE57 prints debug text there on errors)."""
    sys.stderr.flush()
    try:
        saved = os.dup(2)
    except OSError:  # no fd 2 (e.g. some embedded interpreters): nothing to silence
        yield
        return
    try:
        with open(os.devnull, "wb") as devnull:
            os.dup2(devnull.fileno(), 2)
            try:
                yield
            finally:
                os.dup2(saved, 2)
    finally:
        os.close(saved)


_NORMAL_SETS = (("nx", "ny", "nz"), ("normal_x", "normal_y", "normal_z"))
_RGB_SETS = (("red", "green", "blue"), ("r", "g", "b"))
_INTENSITY = ("intensity", "scalar_intensity")


def to_uint8(channel: npt.NDArray[Any]) -> npt.NDArray[np.uint8]:
    """A colour channel as 0..255: bytes as they are (signed ``char`` reinterpreted), 16-bit
    values (any above 255) scaled by 1/257, other numbers rounded and clipped (NaN -> 0)."""
    if channel.dtype.itemsize == 1 and channel.dtype.kind in "iub":
        return channel.view(np.uint8) if channel.dtype.kind == "i" else channel.astype(np.uint8)
    v = np.nan_to_num(channel.astype(np.float64), nan=0.0, posinf=255.0, neginf=0.0)
    if v.size and v.max() > 255:
        v = v / 257.0
    return np.clip(np.rint(v), 0, 255).astype(np.uint8)


def map_columns(
    label: str,
    names: Sequence[str],
    columns: Sequence[npt.NDArray[Any]],
    *,
    what: str = "column",
) -> tuple[npt.NDArray[np.float64], dict[str, npt.NDArray[Any]]]:
    """Turn named columns into float64 xyz (n, 3) and scaffscan fields.

    Names are matched case-insensitively: ``x y z``; ``nx ny nz`` or ``normal_x ...`` ->
    ``normal``; ``red green blue`` or ``r g b`` -> ``rgb``; ``intensity`` or
    ``scalar_intensity`` -> ``intensity``; other names are cleaned (a CloudCompare ``scalar_``
    prefix dropped) and columns ``foo_0, foo_1, ...`` become one 2-D field ``foo`` (``foo_array``
    when ``foo`` is a standard field of another width).

    Raises
    ------
    PlanarCloudError
        x and y but no z column (the columns come with it, for a 2-D description).
    InvalidInputError
        No x or no y column.
    """
    low = [s.strip().lower() for s in names]
    index = {s: i for i, s in reversed(list(enumerate(low)))}
    axes = "xyz" if "z" in index or not {"x", "y"} <= set(index) else "xy"
    if not set(axes) <= set(index):
        have = ", ".join(names) or "none"
        missing = ", ".join(a for a in "xyz" if a not in index)
        raise InvalidInputError(
            f"{label}: no {missing} {what} (it has: {have}); scaffscan needs x, y and z "
            "coordinates, export them with the cloud"
        )
    n = len(columns[index["x"]])
    xyz = np.empty((n, len(axes)), dtype=np.float64)
    for j, a in enumerate(axes):
        xyz[:, j] = columns[index[a]]
    used = {index[a] for a in axes}
    fields: dict[str, npt.NDArray[Any]] = {}
    for sets, name in ((_NORMAL_SETS, "normal"), (_RGB_SETS, "rgb")):
        for trio in sets:
            if set(trio) <= set(index):
                cols = [columns[index[t]] for t in trio]
                if name == "rgb":
                    fields[name] = np.stack([to_uint8(c) for c in cols], axis=1)
                else:
                    fields[name] = np.stack(cols, axis=1).astype(np.float32)
                used.update(index[t] for t in trio)
                break
    for alias in _INTENSITY:
        if alias in index and "intensity" not in fields:
            fields["intensity"] = columns[index[alias]]
            used.add(index[alias])
    rest = [i for i in range(len(low)) if i not in used]
    rest_names = [clean_name(low[i].removeprefix("scalar_") or low[i]) for i in rest]
    rest_names = unique_names(rest_names, set(fields))
    for base, idx in group_columns(rest_names):
        cols = [columns[rest[i]] for i in idx]
        values = cols[0] if len(cols) == 1 else np.stack(cols, axis=1)
        fields[_fitting_name(base, values, fields)] = values
    if axes == "xy":
        have = ", ".join(names)
        raise PlanarCloudError(
            f"{label}: no z {what} (it has: {have}); scaffscan's 3-D stages need x, y and z "
            "coordinates, export them with the cloud ('scaffscan info' describes it in 2-D)",
            xyz,
            fields,
        )
    return xyz, fields


def _fitting_name(
    base: str, values: npt.NDArray[Any], taken: Mapping[str, npt.NDArray[Any]]
) -> str:
    """``base``, or ``base_array`` / ``base_value`` when ``base`` is a standard field of another
    width (a PCD ``intensity`` with ``COUNT 4`` is a per-point field of shape (n, 4), kept)."""
    spec = FIELDS.get(base)
    width = 1 if values.ndim == 1 else values.shape[1]
    if spec is None or spec.width == width:
        return base
    return unique_names([f"{base}_array" if width > 1 else f"{base}_value"], set(taken))[0]


def flat_columns(
    fields: Mapping[str, npt.NDArray[Any]],
    *,
    normal: Sequence[str] = ("nx", "ny", "nz"),
    rgb: Sequence[str] = ("red", "green", "blue"),
) -> list[tuple[str, npt.NDArray[Any]]]:
    """Fields as single columns for writers without array columns: ``normal`` and ``rgb`` by
    the given names, other 2-D fields as ``foo_0, foo_1, ...`` (which :func:`map_columns`
    groups back)."""
    out: list[tuple[str, npt.NDArray[Any]]] = []
    for name, values in fields.items():
        if values.ndim == 1:
            out.append((name, values))
            continue
        names = (
            normal
            if name == "normal"
            else rgb
            if name == "rgb"
            else [f"{name}_{k}" for k in range(values.shape[1])]
        )
        out.extend((c, values[:, k]) for k, c in enumerate(names))
    return out
