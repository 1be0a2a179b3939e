"""Decompress untrusted LAZ data where a crash of the decoder cannot take the reader down.

Two ways, one for each library:

* :func:`forked_chunks` runs a decoder (lazrs) in a forked child that writes the points into
  shared memory made before the fork, chunk by chunk, in two slots: the child decodes one while
  the parent converts the other. A signal death (lazrs 0.8.2 segfaults on some damaged layered
  chunks), a Rust abort, or a chunk that takes longer than :data:`STALL_S` comes back as a
  :class:`~scaffscan.io._common.LibraryFailure` naming the file; the decoder's own errors come
  back with their message. The cost is a fork (a few milliseconds; page tables are copied, not
  memory) and two chunk-sized slots of shared memory.
* :func:`laszip_decompressed` runs the LASzip library (the ``laszip`` wheel) in a fresh
  interpreter that imports only laspy and writes the points as an uncompressed LAS in a
  temporary folder; the caller reads that file as any LAS. LASzip segfaults on some damaged
  files too (variable-size chunks with the chunk table's offset left at -1 and no table at the
  end, for one). The child holds the points in memory once (the size of the uncompressed
  records): a fallback, not the fast path.
"""

from __future__ import annotations

import contextlib
import faulthandler
import json
import mmap
import os
import select
import signal
import struct
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import NoReturn

from scaffscan.errors import InvalidInputError
from scaffscan.io._common import LibraryFailure, one_line

__all__ = ["CAN_FORK", "STALL_S", "forked_chunks", "laszip_decompressed"]

CAN_FORK = hasattr(os, "fork")
"""Whether :func:`forked_chunks` can run (POSIX); elsewhere the caller decodes in-process."""
STALL_S = 60.0
"""Seconds the decoding child may take over one chunk (500 000 points take ~0.1 s) before it is
stopped and the read refused."""

Produce = Callable[[Callable[[], memoryview], Callable[[int], None]], None]
"""A decoder run in the child: ``produce(next_slot, filled)`` asks for a free slot of shared
memory, decodes into it, says how many bytes it filled, and goes on until the data is done."""

# child -> parent: kind, slot or error class, fallback, byte count (an error's text follows)
_MESSAGE = struct.Struct("<cBBQ")
_DATA, _ERROR, _DONE = b"D", b"E", b"F"
_REFUSED, _FAILED, _OTHER = 0, 1, 2


@contextlib.contextmanager
def forked_chunks(
    produce: Produce, *, slot_bytes: int, n_chunks: int, label: str, library: str
) -> Iterator[Iterator[memoryview]]:
    """Run ``produce`` in a forked child; yield an iterator over the chunks it decodes.

    Parameters
    ----------
    produce : callable
        The decoder (see :data:`Produce`); it runs in the child only.
    slot_bytes : int
        Bytes of one chunk at most (each of the two slots).
    n_chunks : int
        Chunks the decoder fills (0 when it only checks the data).
    label : str
        The file name for messages.
    library : str
        The decoder's name for messages (``"lazrs"``).

    Each chunk is a read-only view of the slot the child filled; it is valid until the next
    one is asked for. The child is killed and reaped on leaving the block, however it is left.

    Raises
    ------
    InvalidInputError
        The decoder refused the data with one (scaffscan's checks run in the child).
    LibraryFailure
        The decoder failed on the data (its error; ``fallback`` as it said), crashed (a
        signal, ``fallback`` true), or stalled past :data:`STALL_S`.
    """
    shared = mmap.mmap(-1, max(2 * slot_bytes, mmap.PAGESIZE))
    tokens_r, tokens_w = os.pipe()
    msgs_r, msgs_w = os.pipe()
    sys.stdout.flush()
    sys.stderr.flush()
    pid = os.fork()
    if pid == 0:  # pragma: no cover - the child; coverage does not follow a fork
        os.close(tokens_w)
        os.close(msgs_r)
        _child(produce, shared, slot_bytes, tokens_r, msgs_w)
    os.close(tokens_r)
    os.close(msgs_w)
    state = {"reaped": False}
    try:
        os.write(tokens_w, bytes(range(min(2, n_chunks))))
        yield _chunks(pid, state, shared, slot_bytes, n_chunks, tokens_w, msgs_r, label, library)
    finally:
        os.close(tokens_w)
        os.close(msgs_r)
        if not state["reaped"]:
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)
            with contextlib.suppress(ChildProcessError):  # reaped already (SIGCHLD ignored)
                os.waitpid(pid, 0)


def _chunks(
    pid: int,
    state: dict[str, bool],
    shared: mmap.mmap,
    slot_bytes: int,
    n_chunks: int,
    tokens_w: int,
    msgs_r: int,
    label: str,
    library: str,
) -> Iterator[memoryview]:
    view = memoryview(shared).toreadonly()
    for k in range(n_chunks + 1):
        kind, a, b, count = _MESSAGE.unpack(
            _receive(msgs_r, _MESSAGE.size, pid, state, label, library)
        )
        if kind == _ERROR:
            text = _receive(msgs_r, count, pid, state, label, library).decode("utf-8", "replace")
            if a == _REFUSED:
                raise InvalidInputError(text)
            if a == _FAILED:
                raise LibraryFailure(text, fallback=bool(b))
            raise LibraryFailure(
                f"{label}: cannot decode the points ({library}: {text}); the file is damaged or "
                "not really in that format, export it again"
            )
        if kind == _DONE and k == n_chunks:
            return
        if kind != _DATA or k == n_chunks or a > 1 or count > slot_bytes:
            raise LibraryFailure(
                f"{label}: the {library} child process sent a message out of order; the file "
                "may be damaged, export it again"
            )
        yield view[a * slot_bytes : a * slot_bytes + count]
        if k + 2 < n_chunks:  # the child needs this slot again
            with contextlib.suppress(OSError):  # the child is gone: the next message says how
                os.write(tokens_w, bytes([a]))


def _receive(fd: int, n: int, pid: int, state: dict[str, bool], label: str, library: str) -> bytes:
    """``n`` bytes from the child, within :data:`STALL_S`; its death or stall as a failure."""
    out = b""
    deadline = time.monotonic() + STALL_S
    while len(out) < n:
        left = deadline - time.monotonic()
        if left <= 0 or not select.select([fd], [], [], left)[0]:
            raise LibraryFailure(
                f"{label}: {library} took over {STALL_S:g} s on one chunk of the points and "
                "was stopped; the file is damaged, export it again"
            )
        got = os.read(fd, n - len(out))
        if not got:  # the child ended without a word: it died
            try:
                _, status = os.waitpid(pid, 0)
            except ChildProcessError:  # reaped already (SIGCHLD ignored): how is not known
                status = 3 << 8
            state["reaped"] = True
            if os.WIFSIGNALED(status):
                name = signal.Signals(os.WTERMSIG(status)).name
                how = f"crashed decoding the points ({name})"
            else:
                how = f"stopped decoding the points (exit code {os.waitstatus_to_exitcode(status)})"
            raise LibraryFailure(f"{label}: {library} {how}; the file is damaged, export it again")
        out += got
    return out


def _child(
    produce: Produce, shared: mmap.mmap, slot_bytes: int, tokens_r: int, msgs_w: int
) -> NoReturn:  # pragma: no cover - runs in the forked child
    """Run the decoder; tell the parent each filled slot, the end or the error; never return
    (``os._exit``: no atexit handler, no flush of the parent's buffers, no cleanup twice)."""
    code = 0
    try:
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, 1)  # a panic's message and backtrace: the error says it once
        os.dup2(null, 2)
        faulthandler.disable()  # its dump of a crash goes to a copy of fd 2 (pytest's, -X ...)
        view = memoryview(shared)
        current = [0]

        def next_slot() -> memoryview:
            got = os.read(tokens_r, 1)
            if not got:  # the parent stopped reading
                os._exit(0)
            current[0] = got[0]
            return view[got[0] * slot_bytes : (got[0] + 1) * slot_bytes]

        def filled(n: int) -> None:
            _write(msgs_w, _MESSAGE.pack(_DATA, current[0], 0, n))

        try:
            produce(next_slot, filled)
        except LibraryFailure as exc:
            _error(msgs_w, _FAILED, exc.fallback, str(exc))
        except InvalidInputError as exc:
            _error(msgs_w, _REFUSED, False, str(exc))
        except BaseException as exc:  # everything goes back to the parent
            _error(msgs_w, _OTHER, True, one_line(exc))
        else:
            _write(msgs_w, _MESSAGE.pack(_DONE, 0, 0, 0))
    except BaseException:  # the parent sees the exit code
        code = 3
    finally:
        os._exit(code)


def _error(fd: int, kind: int, fallback: bool, text: str) -> None:  # pragma: no cover - child
    data = text.encode("utf-8", "replace")
    _write(fd, _MESSAGE.pack(_ERROR, kind, int(fallback), len(data)) + data)


def _write(fd: int, data: bytes) -> None:  # pragma: no cover - child
    while data:
        data = data[os.write(fd, data) :]


_BASE_TIMEOUT_S = 60.0
"""Seconds the child may take before it is killed, plus the time to decompress the data."""
_READ_RATE = 2e6
"""Bytes of LAZ per second the child is allowed on top of the base time (LASzip reads ~20 MB/s)."""
_CHILD = """
import io, json, sys
import laspy
src, out, patches = sys.argv[1], sys.argv[2], json.loads(sys.argv[3])
try:
    if patches:
        data = bytearray(open(src, "rb").read())
        for at, new in patches.items():
            data[int(at) : int(at) + len(new) // 2] = bytes.fromhex(new)
        source = io.BytesIO(bytes(data))
    else:
        source = open(src, "rb")
    las = laspy.read(source, laz_backend=laspy.LazBackend.Laszip)
    las.write(out, do_compress=False)
except Exception as exc:
    text = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
    print(text)
    sys.exit(1)
"""


@contextlib.contextmanager
def laszip_decompressed(
    path: Path, label: str, size: int, patches: dict[int, bytes]
) -> Iterator[Path]:
    """Yield an uncompressed copy of the LAZ file ``path``, made by LASzip in a child process.

    ``patches`` (``{offset: bytes}``) are applied to the file's bytes first (the corrected
    VLR counts of :func:`~scaffscan.io._las.check_las_header`). The copy is deleted afterwards.

    Raises
    ------
    LibraryFailure
        The child crashed (a signal), ran past its time, or LASzip refused the file.
    """
    timeout = _BASE_TIMEOUT_S + size / _READ_RATE
    hexed = json.dumps({str(k): v.hex() for k, v in patches.items()})
    with tempfile.TemporaryDirectory(prefix="scaffscan-laszip-") as tmp:
        out = Path(tmp) / "points.las"
        try:
            proc = subprocess.run(
                [sys.executable, "-c", _CHILD, os.fspath(path), os.fspath(out), hexed],
                capture_output=True,
                text=True,
                timeout=timeout,
                check=False,
            )
        except subprocess.TimeoutExpired as exc:
            raise LibraryFailure(
                f"{label}: LASzip ran past {timeout:.0f} s on the file and was stopped; the file "
                "is damaged, export it again"
            ) from exc
        if proc.returncode < 0:
            raise LibraryFailure(
                f"{label}: the LASzip library crashed on the file "
                f"({signal.Signals(-proc.returncode).name}); the file is damaged, export it again"
            )
        if proc.returncode != 0 or not out.is_file():
            lines = proc.stdout.strip().splitlines() or proc.stderr.strip().splitlines()
            why = lines[-1].strip() if lines else f"exit code {proc.returncode}"
            raise LibraryFailure(
                f"{label}: cannot read the LAZ points (laszip: {why}); the file is damaged or "
                "not really in that format, export it again"
            )
        yield out
