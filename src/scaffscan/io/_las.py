"""LAS and LAZ (versions 1.0-1.4, point formats 0-10) through laspy; LAZ through lazrs, or the
LASzip library (the ``laszip`` wheel, in a child process) when lazrs fails on the compressed
data. The format registry makes that choice: old LASzip point-wise files, with no chunk table,
make lazrs panic. Both libraries can segfault on damaged data, so neither decodes in the reading
process: lazrs runs in a forked decoder process that writes the points, chunk by chunk, into
shared memory (``_isolated.forked_chunks``); its crash is a refusal of the file (after LASzip is
tried), never the end of the reading process.

Before laspy sees the file, its header is checked against the file's size: the header size and
the offset to the points must lie in the file, and the VLR and EVLR chains are walked inside the
bytes that hold them, so a count no file could hold (a billion VLRs in a 1 kB file) is never
looped over. A VLR count larger than the chain that fits is read as the chain that fits (the
points are intact); counts of points are checked before anything is
allocated. For LAZ the chunk table and each layered chunk's layer sizes are checked against the
compressed bytes before lazrs reads a point (in its decoder): lazrs allocates from them, and aborts
when they are garbage.

Reading is chunked into preallocated arrays, so peak memory is about the size of the arrays
returned. Coordinates are laspy's scaled values, float64, exact to the file's scale.

Field map (LAS dimension -> scaffscan field): ``intensity``, ``red/green/blue`` -> ``rgb``
(16-bit colour is scaled to 0..255 unless every value is already <= 255), ``gps_time``,
``classification``, ``point_source_id``, ``return_number``; every extra-bytes dimension by its
cleaned name (array dimensions become 2-D fields). An extra-bytes dimension whose cleaned name is
one of those standard fields replaces the standard value: scaffscan writes such a copy when a
value does not fit the standard dimension (a float intensity, say).

Writing uses LAS 1.4 point format 6 (7 with ``rgb``), scale 0.1 mm and offsets at the floor of the
minimum, standard dimensions where the values fit and extra bytes for everything else. A
``scaffscan`` VLR lists the fields written, so the file reads back with the same fields.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import struct
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING, Any, BinaryIO, Literal

import laspy
import numpy as np
import numpy.typing as npt

from scaffscan.cloud import FIELDS, PointCloud
from scaffscan.errors import InvalidInputError
from scaffscan.io._common import (
    LibraryFailure,
    build_cloud,
    check_fits,
    clean_name,
    library_errors,
    quiet_stderr,
    unique_names,
)
from scaffscan.io._isolated import CAN_FORK, SLOT_BYTES, forked_chunks, laszip_decompressed

if TYPE_CHECKING:
    from _typeshed import WriteableBuffer

__all__ = ["check_las_header", "read_las", "write_las"]

Backend = Literal["lazrs", "laszip"]
_HEADER_MIN = 227  # a LAS 1.0-1.2 header; 1.3 adds 8 bytes, 1.4 another 140
_VLR_HEAD = 54
_EVLR_HEAD = 60

_CHUNK = 500_000  # points per chunk: ~16 MB of raw records, fast and small
_VLR_USER = "scaffscan"
_VLR_RECORD = 1
# scaffscan field -> (LAS dimension, dtype it is stored in, largest value that fits in PF 6/7)
_STANDARD: dict[str, tuple[str, str, float]] = {
    "intensity": ("intensity", "u2", 65535),
    "gps_time": ("gps_time", "f8", math.inf),
    "classification": ("classification", "u1", 255),
    "point_source_id": ("point_source_id", "u2", 65535),
    "return_number": ("return_number", "u1", 15),
}
_LAS_DIMS = set(laspy.PointFormat(7).dimension_names) | set(laspy.PointFormat(10).dimension_names)
# A LAZ point takes at least this many bytes; a header claiming more points is corrupt.
_MIN_LAZ_POINT_BYTES = 1 / 64


def check_las_header(f: BinaryIO, size: int, label: str) -> dict[int, bytes]:
    """Check a LAS header's offsets and counts against the file's size, before laspy reads it.

    Reads only the header, the VLR headers and the EVLR headers; never loops more often than
    the bytes that would hold the records allow. For LAZ, the LASzip VLR and the chunk table's
    place and count are checked too (the table's entries and the layer sizes are checked by
    the lazrs decoder, just before it decodes the points).

    Parameters
    ----------
    f : binary file
        The open file; left at position 0.
    size : int
        The file's size in bytes.
    label : str
        The file name for messages.

    Returns
    -------
    dict of int to bytes
        Byte patches ``{offset: new bytes}`` that set a VLR / EVLR count to the number of
        records that really fit (empty when the header is consistent).

    Raises
    ------
    InvalidInputError
        Not a LAS file, or a header size or point offset outside the file.
    """
    return _check_header(f, size, label).patches


@dataclass(frozen=True)
class _Layout:
    """Where a checked file's parts are: what :func:`check_las_header` found."""

    patches: dict[int, bytes]
    offset: int
    """Byte offset of the points."""
    record: bytes | None = None
    """The LASzip VLR's data (compressed points only; None when there is none)."""
    table: int | None = None
    """Byte offset of the LAZ chunk table (chunked compressors only)."""


def _check_header(f: BinaryIO, size: int, label: str) -> _Layout:
    f.seek(0)
    head = f.read(375)
    if head[:4] != b"LASF":
        raise InvalidInputError(
            f"{label}: not a LAS file (it does not start with 'LASF'); check the file or its suffix"
        )
    if len(head) < _HEADER_MIN:
        raise InvalidInputError(
            f"{label}: {size} bytes is shorter than a LAS header ({_HEADER_MIN} bytes); "
            "the file is truncated, export it again"
        )
    minor = head[25]
    header_size, offset, n_vlrs = struct.unpack_from("<HII", head, 94)
    if header_size < _HEADER_MIN or header_size > size:
        raise InvalidInputError(
            f"{label}: the LAS header says it is {header_size} bytes long (at least "
            f"{_HEADER_MIN}, at most the file's {size}); the header is corrupt, export it again"
        )
    if offset < header_size or offset > size:
        raise InvalidInputError(
            f"{label}: the LAS header puts the points at byte {offset} but the header is "
            f"{header_size} bytes and the file {size}; the file is truncated or corrupt"
        )
    patches: dict[int, bytes] = {}
    fit = _records_that_fit(f, header_size, offset, n_vlrs, head=_VLR_HEAD, at=20, fmt="<H")
    if fit < n_vlrs:
        patches[100] = struct.pack("<I", fit)
    record = table = None
    if head[104] & 0x80:  # compressed points: the LAZ chunk table sizes lazrs' allocations
        record, table = _check_chunk_table(f, label, header_size, offset, min(n_vlrs, fit), size)
    if minor >= 4 and header_size >= 247:
        start, n_evlrs = struct.unpack_from("<QI", head, 235)
        fit = _records_that_fit(f, start, size, n_evlrs, head=_EVLR_HEAD, at=20, fmt="<Q")
        if start < offset:  # EVLRs come after the points
            fit = 0
        if fit < n_evlrs:
            patches[243] = struct.pack("<I", fit)
    f.seek(0)
    return _Layout(patches, offset, record, table)


def _check_chunk_table(
    f: BinaryIO, label: str, header_size: int, offset: int, n_vlrs: int, size: int
) -> tuple[bytes | None, int | None]:
    """Refuse a LAZ file whose LASzip VLR no library knows, or whose chunk table lies outside
    the compressed points or counts more chunks than they hold; return the LASzip VLR's data
    and the table's offset (None for a point-wise compressor, or when a part is missing:
    laspy and the decompressor report that).

    lazrs sizes its allocations from the chunk count, from each chunk's byte count and, for the
    layered compression of LAS 1.4 (point formats 6-10), from the byte count of each layer in a
    chunk's header; it aborts the process (Rust's out-of-memory abort, not an exception) when
    they are garbage. So: the count is at most the compressed bytes (a chunk takes at least
    one), and, in the lazrs decoder (:func:`_check_chunk_entries`: the entries are arithmetic
    coded), the chunks add up to at most those bytes and each chunk's layers to at most the
    chunk.
    """
    record = _laszip_record(f, header_size, n_vlrs)
    if record is None:
        return None, None  # no LASzip VLR: laspy says so
    _check_laszip_vlr(label, record)
    if struct.unpack_from("<H", record, 0)[0] not in (2, 3):
        return record, None  # point-wise: no chunk table
    f.seek(offset)
    raw = f.read(8)
    if len(raw) < 8:
        return record, None  # the decompressor reports the truncation
    table = struct.unpack("<q", raw)[0]
    if table == -1:  # written to a stream: the table's offset is in the last 8 bytes
        f.seek(max(size - 8, 0))
        table = struct.unpack("<q", f.read(8).rjust(8, b"\0"))[0]
    if not offset + 8 <= table <= size - 8:
        raise InvalidInputError(
            f"{label}: the LAZ chunk table is said to start at byte {table}, outside the "
            f"compressed points (bytes {offset + 8}..{size - 8}); the file is damaged, export it "
            "again"
        )
    f.seek(table)
    _version, n_chunks = struct.unpack("<II", f.read(8))
    room = table - offset - 8
    if n_chunks > room:
        raise InvalidInputError(
            f"{label}: the LAZ chunk table declares {n_chunks} chunks but only {room} bytes of "
            "compressed points precede it; the file is damaged, export it again"
        )
    return record, table


def _check_chunk_entries(f: BinaryIO, label: str, offset: int, record: bytes, table: int) -> None:
    """Refuse a chunk table whose entries add up to more than the compressed bytes, or a
    layered chunk whose layers do not fit in it. lazrs decodes the entries: run it where a
    crash is contained (the lazrs decoder)."""
    import lazrs

    room = table - offset - 8
    f.seek(offset)
    with library_errors(label, "LAZ chunk table", fallback=False):
        entries = [(int(c), int(b)) for c, b in lazrs.read_chunk_table(f, lazrs.LazVlr(record))]
    total = sum(b for _, b in entries)
    if total > room:
        raise InvalidInputError(
            f"{label}: the LAZ chunk table's chunks add up to {total} bytes but only {room} "
            "bytes of compressed points are in the file; it is damaged, export it again"
        )
    if struct.unpack_from("<H", record, 0)[0] == 3:
        _check_layers(f, label, record, offset + 8, table, entries)


# LASzip compressors: 1 point-wise, 2 point-wise chunked, 3 layered chunked (0 is "none")
_COMPRESSORS = (1, 2, 3)
# LASzip item types: 0 BYTE, 6 POINT10, 7 GPSTIME11, 8 RGB12, 9 WAVEPACKET13, 10 POINT14,
# 11 RGB14, 12 RGBNIR14, 13 WAVEPACKET14, 14 BYTE14 (1-5 were never written)
_ITEM_TYPES = frozenset({0, *range(6, 15)})
_MAX_ITEM_VERSION = 4
# the versions of each LAS 1.0-1.3 item type lazrs and LASzip read (1 and 2; lazrs writes 2)
_ITEM_VERSIONS = {0: (1, 2), 6: (1, 2), 7: (1, 2), 8: (1, 2), 9: (1, 2)}
# bytes of each fixed-size item (BYTE and BYTE14 are the extra bytes: any size)
_ITEM_SIZES = {6: 20, 7: 8, 8: 6, 9: 29, 10: 30, 11: 6, 12: 8, 13: 29}


def _check_laszip_vlr(label: str, record: bytes) -> None:
    """Refuse a LASzip VLR that names a compressor, an item type or an item version that
    neither lazrs nor LASzip knows, or no items: either library refuses it, and trying both
    costs a second Python start for the LASzip child."""
    problem = ""
    if len(record) < 34:
        problem = f"is {len(record)} bytes long, shorter than its 34-byte head"
    else:
        compressor = struct.unpack_from("<H", record, 0)[0]
        n_items = struct.unpack_from("<H", record, 32)[0]
        if compressor not in _COMPRESSORS:
            problem = f"names compressor {compressor} (LASzip knows 1, 2 and 3)"
        elif n_items == 0 or len(record) < 34 + 6 * n_items:
            problem = f"lists {n_items} items in {len(record)} bytes"
        else:
            for k in range(n_items):
                kind, size, version = struct.unpack_from("<HHH", record, 34 + 6 * k)
                low, high = _ITEM_VERSIONS.get(kind, (0, _MAX_ITEM_VERSION))
                if kind not in _ITEM_TYPES or not low <= version <= high:
                    problem = f"names item {k} of type {kind}, version {version}, unknown to LASzip"
                    break
                if size != _ITEM_SIZES.get(kind, size) or size == 0:
                    problem = (
                        f"gives item {k} (type {kind}) {size} bytes; that item is "
                        f"{_ITEM_SIZES.get(kind, 'at least 1')}"
                    )
                    break
    if problem:
        raise InvalidInputError(
            f"{label}: the LASzip VLR {problem}; the compression header is damaged, export the "
            "file again"
        )


# layers in a layered (LAS 1.4) chunk's header, by LASzip item type; BYTE14 has one per byte
_LAYERS = {10: 9, 11: 1, 12: 2, 13: 1}
_BYTE14 = 14


def _laszip_record(f: BinaryIO, header_size: int, n_vlrs: int) -> bytes | None:
    pos = header_size
    for _ in range(n_vlrs):
        f.seek(pos)
        vlr = f.read(_VLR_HEAD)
        length = struct.unpack_from("<H", vlr, 20)[0]
        if vlr[2:16] == b"laszip encoded" and struct.unpack_from("<H", vlr, 18)[0] == 22204:
            return f.read(length)
        pos += _VLR_HEAD + length
    return None


def _check_layers(
    f: BinaryIO,
    label: str,
    record: bytes,
    start: int,
    table: int,
    entries: list[tuple[int, int]],
) -> None:
    """Each layered chunk: the first point raw, a u32 count, a u32 size per layer, the layers.

    The layers of a chunk must fit in its byte count and before the chunk table; with no
    entries in the table (a damaged count of 0), the first chunk must fit before the table:
    lazrs allocates each layer's size and reads it, which takes seconds for a garbage size.
    """
    n_items = struct.unpack_from("<H", record, 32)[0]
    items = [struct.unpack_from("<HHH", record, 34 + 6 * k) for k in range(n_items)]
    if len(record) < 34 + 6 * n_items or any(
        t not in _LAYERS and t != _BYTE14 for t, _, _ in items
    ):
        return  # not a layered item set lazrs knows: it refuses the VLR itself
    n_layers = sum(size if t == _BYTE14 else _LAYERS[t] for t, size, _ in items)
    first = sum(size for _, size, _ in items)
    pos = start
    for k, (_, nbytes) in enumerate(entries or [(0, table - start)]):
        f.seek(pos + first + 4)
        raw = f.read(4 * n_layers)
        if len(raw) < 4 * n_layers:
            return  # the decompressor reports the truncation
        need = first + 4 + 4 * n_layers + sum(struct.unpack(f"<{n_layers}I", raw))
        holds = min(nbytes, table - pos)
        if need > holds:
            raise InvalidInputError(
                f"{label}: LAZ chunk {k} declares layers of {need} bytes in all but holds "
                f"{holds}; the file is damaged, export it again"
            )
        pos += nbytes


def _records_that_fit(
    f: BinaryIO, start: int, end: int, declared: int, *, head: int, at: int, fmt: str
) -> int:
    """How many of ``declared`` (E)VLRs (``head`` bytes of header, the length of their data at
    byte ``at`` as ``fmt``) lie whole in bytes ``start:end`` of ``f``; at most
    ``(end - start) / head`` steps."""
    pos, k = start, 0
    width = struct.calcsize(fmt)
    while k < declared and pos + head <= end:
        f.seek(pos + at)
        raw = f.read(width)
        if len(raw) < width:
            break
        pos += head + struct.unpack(fmt, raw)[0]
        if pos > end:
            break
        k += 1
    return k


def read_las(path: Path, label: str, size: int, *, backend: Backend = "lazrs") -> PointCloud:
    """Read a LAS or LAZ file (see the module docstring for the field map).

    ``backend`` decompresses LAZ points: ``"lazrs"`` in a forked decoder writing into shared
    memory (:func:`~scaffscan.io._isolated.forked_chunks`), ``"laszip"`` in a child process
    (both libraries can crash on damaged files). A failure of that library (its error, a
    panic, a crash) raises :class:`~scaffscan.io._common.LibraryFailure`, so the registry can
    try the other.
    """
    with open(path, "rb") as raw:
        layout = _check_header(raw, size, label)
        compressed = _peek(raw, 104, 1)[0] & 0x80 != 0
        if not (compressed and backend == "laszip"):
            stream: BinaryIO = raw
            if layout.patches:
                stream = io.BufferedReader(_Patched(raw, layout.patches))
            what = f"LAZ points ({backend})" if compressed else "LAS file"
            # with no LASzip VLR laspy refuses the file before lazrs runs: no decoder is needed
            child = (path, layout) if compressed and layout.record is not None else None
            # a library's error on compressed points may be that library's limit: the registry
            # tries the other backend; on an uncompressed file no other reader would do better
            try:  # lazrs prints a panic's message and backtrace on fd 2: the error says it once
                with quiet_stderr(), library_errors(label, what, fallback=compressed):
                    return _read_points(stream, label, size, lazrs_child=child)
            except LibraryFailure as exc:
                if exc.__cause__ is not None:  # raised here, not sent by the lazrs decoder
                    exc.fallback = compressed and _laszip_may_help(exc.__cause__)
                raise
    with (
        laszip_decompressed(path, label, size, layout.patches) as plain,
        open(plain, "rb") as copy,
        library_errors(label, "LAZ points (laszip)"),
    ):
        return _read_points(copy, label, plain.stat().st_size)


def _decode_laz(
    next_slot: Callable[[], memoryview],
    filled: Callable[[int], None],
    *,
    path: Path,
    label: str,
    offset: int,
    record: bytes,
    table: int | None,
    n: int,
    item_bytes: int,
    per_chunk: int,
) -> None:
    """The lazrs decoder's work (:data:`~scaffscan.io._isolated.Produce`): check the chunk
    table's entries and the layer sizes, then decode ``n`` points, ``per_chunk`` a slot."""
    import lazrs

    with open(path, "rb") as f:
        if table is not None:
            _check_chunk_entries(f, label, offset, record, table)
        f.seek(offset)
        try:
            with library_errors(label, "LAZ points (lazrs)"):
                selection = lazrs.DecompressionSelection(lazrs.SELECTIVE_DECOMPRESS_ALL)
                decoder = lazrs.LasZipDecompressor(f, record, selection)
                left = n
                while left > 0:
                    m = min(left, per_chunk)
                    slot = next_slot()
                    decoder.decompress_many(slot[: m * item_bytes])
                    filled(m * item_bytes)
                    left -= m
        except LibraryFailure as exc:
            exc.fallback = _laszip_may_help(exc.__cause__)
            raise


@contextlib.contextmanager
def _lazrs_chunks(
    path: Path, layout: _Layout, label: str, header: Any, n: int
) -> Iterator[Iterator[Any]]:
    """The points of a LAZ file as laspy point records of at most ``_CHUNK`` points, decoded by
    lazrs in a forked decoder (:func:`~scaffscan.io._isolated.forked_chunks`), which first
    checks the chunk table's entries and the layer sizes (lazrs decodes them too)."""
    import lazrs  # noqa: F401 - imported here, before a fork: a child never imports

    record, pf = layout.record, header.point_format
    if record is None:  # pragma: no cover - the caller checks
        raise InvalidInputError(f"{label}: the LAZ file has no LASzip VLR")
    n_items = struct.unpack_from("<H", record, 32)[0]
    item_bytes = sum(struct.unpack_from("<H", record, 36 + 6 * k)[0] for k in range(n_items))
    if item_bytes != pf.size:
        raise InvalidInputError(
            f"{label}: the LASzip VLR's items make points of {item_bytes} bytes but the header "
            f"says {pf.size}; the file is damaged, export it again"
        )
    per_chunk = max(1, min(n, _CHUNK, SLOT_BYTES // max(item_bytes, 1)))
    produce = partial(
        _decode_laz,
        path=path.absolute(),  # the decoder may have been forked in another working folder
        label=label,
        offset=layout.offset,
        record=record,
        table=layout.table,
        n=n,
        item_bytes=item_bytes,
        per_chunk=per_chunk,
    )
    n_chunks = -(-n // per_chunk) if n else 0
    scales, offsets = header.scales, header.offsets
    with forked_chunks(
        produce, slot_bytes=per_chunk * item_bytes, n_chunks=n_chunks, label=label, library="lazrs"
    ) as views:
        yield (
            laspy.ScaleAwarePointRecord(
                laspy.PackedPointRecord.from_buffer(v, pf).array, pf, scales, offsets
            )
            for v in views
        )


def _laszip_may_help(cause: BaseException | None) -> bool:
    """Whether LASzip may read what lazrs failed on: after a panic (lazrs's own limits, such
    as point-wise LAZ) or an error lazrs raised on the compressed data; not after the data ran
    out (I/O errors: the points are cut short, and LASzip would run out of them too), nor after
    an error of laspy's own parsing of the header and VLRs (a missing LASzip VLR, an
    undecodable VLR, a record size that does not match): the LASzip path parses them with the
    same laspy code and fails the same way, after a second Python start."""
    if cause is None or not isinstance(cause, Exception):
        return True
    import lazrs

    if not isinstance(cause, lazrs.LazrsError):
        return False
    text = str(cause)
    return not ("IoError" in text or "failed to fill whole buffer" in text)


def _peek(f: BinaryIO, offset: int, n: int) -> bytes:
    f.seek(offset)
    out = f.read(n)
    f.seek(0)
    return out


def _apply(buf: bytearray, pos: int, patches: dict[int, bytes]) -> bytearray:
    for at, new in patches.items():
        lo, hi = max(at, pos), min(at + len(new), pos + len(buf))
        if lo < hi:
            buf[lo - pos : hi - pos] = new[lo - at : hi - at]
    return buf


class _Patched(io.RawIOBase):
    """A read-only view of an open file with a few bytes replaced (the corrected counts)."""

    def __init__(self, f: BinaryIO, patches: dict[int, bytes]) -> None:
        self._f = f
        self._patches = patches

    def readable(self) -> bool:
        return True

    def seekable(self) -> bool:
        return True

    def seek(self, offset: int, whence: int = 0) -> int:
        return self._f.seek(offset, whence)

    def tell(self) -> int:
        return self._f.tell()

    def readinto(self, b: WriteableBuffer) -> int:
        view = memoryview(b).cast("B")
        pos = self._f.tell()
        data = self._f.read(len(view))
        n = len(data)
        view[:n] = _apply(bytearray(data), pos, self._patches)
        return n


def _read_points(
    stream: BinaryIO, label: str, size: int, *, lazrs_child: tuple[Path, _Layout] | None = None
) -> PointCloud:
    """The points of an open LAS / LAZ; a LAZ's decoded by lazrs in a forked decoder when
    ``lazrs_child`` (the path and its checked layout) is given and the platform can fork."""
    with (
        laspy.open(stream, closefd=False, laz_backend=laspy.LazBackend.Lazrs) as reader,
        contextlib.ExitStack() as stack,
    ):
        header = reader.header
        n = int(header.point_count)
        scales = np.asarray(header.scales, dtype=np.float64)
        if not (np.isfinite(scales).all() and (scales != 0).all()):
            axes = ", ".join(a for a, s in zip("xyz", scales, strict=True) if not s or s != s)
            raise InvalidInputError(
                f"{label}: the header's {axes} scale is {scales.tolist()}; every coordinate "
                "would read the same. The file is corrupt: export it again"
            )
        pf = header.point_format
        available = size - int(header.offset_to_point_data)
        if header.are_points_compressed:
            if n * _MIN_LAZ_POINT_BYTES > max(available, 0):
                raise InvalidInputError(
                    f"{label}: the header declares {n} points but only {available} bytes of "
                    "compressed data follow; the header is corrupt or the file is truncated"
                )
        else:
            check_fits(
                label, what="the LAS header", declared=n, row_bytes=pf.size, available=available
            )
        dims = set(pf.dimension_names)
        wanted = _fields_written(header)
        std = [f for f, (d, _, _) in _STANDARD.items() if d in dims]
        has_rgb = {"red", "green", "blue"} <= dims
        extra = list(pf.extra_dimension_names)
        extra_names = unique_names([clean_name(e) for e in extra], {"rgb"})
        std = [f for f in std if f not in extra_names]  # an extra-bytes copy replaces it
        if wanted is not None:
            std = [f for f in std if f in wanted]
            has_rgb = has_rgb and "rgb" in wanted

        xyz = np.empty((n, 3), dtype=np.float64)
        out: dict[str, npt.NDArray[Any]] = {}
        rgb16 = np.empty((n, 3), dtype=np.uint16) if has_rgb else None
        chunks: Iterator[Any] = reader.chunk_iterator(_CHUNK)
        if lazrs_child is not None and header.are_points_compressed:
            path, layout = lazrs_child
            if CAN_FORK:
                chunks = stack.enter_context(_lazrs_chunks(path, layout, label, header, n))
            elif layout.record is not None and layout.table is not None:
                # no fork (Windows): checked and decoded in this process
                _check_chunk_entries(stream, label, layout.offset, layout.record, layout.table)
                stream.seek(layout.offset)  # where laspy left it, for lazrs to start from
        pos = 0
        for chunk in chunks:
            m = len(chunk)
            if pos + m > n:
                break
            sl = slice(pos, pos + m)
            xyz[sl, 0] = chunk.x
            xyz[sl, 1] = chunk.y
            xyz[sl, 2] = chunk.z
            for f in std:
                if f not in out:  # in the cloud's own dtype, so no second copy is made later
                    spec = FIELDS.get(f)
                    out[f] = np.empty(n, dtype=_STANDARD[f][1] if spec is None else spec.dtype)
                out[f][sl] = chunk[_STANDARD[f][0]]
            if rgb16 is not None:
                rgb16[sl, 0] = chunk.red
                rgb16[sl, 1] = chunk.green
                rgb16[sl, 2] = chunk.blue
            for dim, name in zip(extra, extra_names, strict=True):
                a = np.asarray(chunk[dim])
                if name not in out:
                    out[name] = np.empty((n, *a.shape[1:]), dtype=a.dtype)
                out[name][sl] = a
            pos += m
        if pos != n:
            raise InvalidInputError(
                f"{label}: the header declares {n} points but {pos} could be read; "
                "the file is truncated, export it again"
            )
    if n == 0:  # no chunk came: give the fields their empty arrays
        out = {f: np.empty(0, dtype=_STANDARD[f][1]) for f in std}
    if rgb16 is not None:
        out["rgb"] = _rgb_to_8bit(rgb16)
    return build_cloud(label, xyz, out)


def _fields_written(header: Any) -> set[str] | None:
    for vlr in header.vlrs:
        if getattr(vlr, "user_id", "") == _VLR_USER and vlr.record_id == _VLR_RECORD:
            try:
                names = json.loads(bytes(vlr.record_data).decode("utf-8"))["fields"]
            except (ValueError, KeyError, TypeError):
                return None
            return {str(s) for s in names}
    return None


def _rgb_to_8bit(rgb16: npt.NDArray[np.uint16]) -> npt.NDArray[np.uint8]:
    if rgb16.size == 0 or int(rgb16.max()) <= 255:  # 8-bit values stored in 16 bits
        return rgb16.astype(np.uint8)
    return ((rgb16.astype(np.uint32) + 128) // 257).astype(np.uint8)


def _fits(values: npt.NDArray[Any], dtype: str, high: float) -> bool:
    if dtype == "f8" or values.size == 0:
        return values.ndim == 1
    if values.ndim != 1:
        return False
    v = values.astype(np.float64)
    return bool(np.all((v >= 0) & (v <= high) & (v == np.round(v))))


def _extra_type(values: npt.NDArray[Any]) -> str:
    dt = values.dtype
    code = "u1" if dt.kind == "b" else f"{dt.kind}{dt.itemsize}"
    return code if values.ndim == 1 else f"{values.shape[1]}{code}"


def write_las(cloud: PointCloud, path: Path, label: str, *, compress: bool) -> None:
    """Write LAS 1.4 PF 6 / 7 (LAZ when ``compress``); see the module docstring."""
    fields = dict(cloud.fields)
    header = laspy.LasHeader(point_format=7 if "rgb" in fields else 6, version="1.4")
    xyz = cloud.xyz
    lo = np.floor(xyz.min(axis=0)) if len(xyz) else np.zeros(3)
    extent = float((xyz.max(axis=0) - lo).max()) if len(xyz) else 0.0
    scale = 1e-4
    while extent / scale >= 2**31 - 1:  # keep the integers in int32: coarser only when needed
        scale *= 10
    header.offsets = lo
    header.scales = np.full(3, scale)
    extras: list[tuple[str, npt.NDArray[Any]]] = []
    for name, values in fields.items():
        if name == "rgb":
            continue
        std = _STANDARD.get(name)
        if std is not None and _fits(values, std[1], std[2]):
            continue
        # a standard name that does not fit, or one laspy uses itself (``red``, ``user_data``),
        # is stored as extra bytes under a capitalised name; reading cleans it back to ``name``
        dim = name.capitalize() if std is not None or name in _LAS_DIMS else name
        if len(dim) > 32:
            raise InvalidInputError(
                f"{label}: field name {name!r} is longer than the 32 characters LAS allows; "
                "rename it with PointCloud.with_fields before writing"
            )
        extras.append((dim, values))
        header.add_extra_dim(laspy.ExtraBytesParams(name=dim, type=_extra_type(values)))
    record = json.dumps({"fields": list(fields)}).encode("utf-8")
    header.vlrs.append(
        laspy.VLR(
            user_id=_VLR_USER, record_id=_VLR_RECORD, description="fields", record_data=record
        )
    )
    las = laspy.LasData(header)
    las.points = laspy.ScaleAwarePointRecord.zeros(len(xyz), header=header)
    las.x, las.y, las.z = xyz[:, 0], xyz[:, 1], xyz[:, 2]
    extra_dims = {d for d, _ in extras}
    for name, values in fields.items():
        std = _STANDARD.get(name)
        if std is not None and name.capitalize() not in extra_dims:
            las[std[0]] = values.astype(std[1])
    if "rgb" in fields:
        rgb16 = fields["rgb"].astype(np.uint16) * np.uint16(257)
        las.red, las.green, las.blue = rgb16[:, 0], rgb16[:, 1], rgb16[:, 2]
    for dim, values in extras:
        las[dim] = values.astype(np.uint8) if values.dtype.kind == "b" else values
    las.write(path, do_compress=compress)
