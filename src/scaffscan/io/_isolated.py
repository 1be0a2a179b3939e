"""Decompress untrusted LAZ data where a crash of the decoder cannot take the reader down.

Two ways, one for each library:

* :func:`forked_chunks` runs a decoder (lazrs) in a forked process that writes the
  points into shared memory made before the fork, chunk by chunk, in two slots: the decoder
  decodes one while the reader converts the other. A signal death (lazrs 0.8.2 segfaults on some
  damaged layered chunks), a Rust abort, or a chunk that takes longer than :data:`STALL_S` comes
  back as a :class:`~scaffscan.io._common.LibraryFailure` naming the file; the decoder's own
  errors come back with their message. A decoder that ended its request cleanly waits for the
  next one (a fork and a fresh child's copy-on-write faults cost tens of milliseconds on a
  loaded machine, more than decoding a small file); one that crashed, stalled or was left
  mid-request is killed, and the next request forks a new one. A reading process holding more
  than :data:`KEEP_BELOW_BYTES` when it forks keeps no decoder (an idle decoder would pin the
  memory the reader frees later).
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
import gc
import json
import mmap
import os
import pickle
import select
import signal
import struct
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import NoReturn

from scaffscan.errors import InvalidInputError
from scaffscan.io._common import LibraryFailure, one_line

__all__ = [
    "CAN_FORK",
    "KEEP_BELOW_BYTES",
    "SLOT_BYTES",
    "STALL_S",
    "forked_chunks",
    "laszip_decompressed",
    "stop_decoders",
]

CAN_FORK = hasattr(os, "fork")
"""Whether :func:`forked_chunks` can run (POSIX); elsewhere the caller decodes in-process."""
STALL_S = 60.0
"""Seconds the decoder process may take over one chunk (500 000 points take ~0.1 s) before it
is stopped and the read refused."""
SLOT_BYTES = 16 << 20
"""Bytes of each of a decoder's two slots: a chunk of decoded points is at most this."""
KEEP_BELOW_BYTES = 1 << 30
"""A decoder forked from a reader of more resident memory than this decodes one request only."""

Produce = Callable[[Callable[[], memoryview], Callable[[int], None]], None]
"""The decoding work, run in the decoder process: ``produce(next_slot, filled)`` asks for a
free slot of shared memory, decodes into it, says how many bytes it filled, and goes on until
the data is done. It is pickled to the decoder (a module-level function, or a
``functools.partial`` of one)."""

# reader -> decoder: a request (its pickled producer follows) or a slot given back
_ASK = struct.Struct("<cQ")
_REQUEST, _TOKEN = b"R", b"T"
# decoder -> reader: kind, slot or error class, fallback, byte count (an error's text follows)
_MESSAGE = struct.Struct("<cBBQ")
_DATA, _ERROR, _DONE = b"D", b"E", b"F"
_REFUSED, _FAILED, _OTHER = 0, 1, 2


class _Decoder:
    """A forked process that runs producers, one request after another."""

    def __init__(self) -> None:
        self.owner = os.getpid()
        self.keep = _resident_bytes() < KEEP_BELOW_BYTES
        self.shared = mmap.mmap(-1, 2 * SLOT_BYTES)
        asks_r, self.asks_w = os.pipe()
        self.msgs_r, msgs_w = os.pipe()
        sys.stdout.flush()
        sys.stderr.flush()
        self.pid = os.fork()
        if self.pid == 0:  # pragma: no cover - the decoder; coverage does not follow a fork
            os.close(self.asks_w)
            os.close(self.msgs_r)
            _serve(self.shared, asks_r, msgs_w)
        os.close(asks_r)
        os.close(msgs_w)
        self.alive = True
        _DECODERS.add(self)

    def ask(self, kind: bytes, payload: bytes = b"", value: int = 0) -> None:
        _write(self.asks_w, _ASK.pack(kind, len(payload) if kind == _REQUEST else value) + payload)

    def stop(self) -> None:
        """Kill and reap the decoder (it may be dead already); close the pipes."""
        if not self.alive:
            return
        self.alive = False
        _DECODERS.discard(self)
        for fd in (self.asks_w, self.msgs_r):
            with contextlib.suppress(OSError):
                os.close(fd)
        with contextlib.suppress(ProcessLookupError):
            os.kill(self.pid, signal.SIGKILL)
        with contextlib.suppress(ChildProcessError):  # reaped already (SIGCHLD ignored)
            os.waitpid(self.pid, 0)


_DECODERS: set[_Decoder] = set()
_IDLE: list[_Decoder] = []
_LOCK = threading.Lock()


def stop_decoders() -> None:
    """Stop the idle decoders (each read forks a new one when none is idle)."""
    with _LOCK:
        idle = list(_IDLE)
        _IDLE.clear()
    for h in idle:
        h.stop()


def _forget_decoders() -> None:
    """In a forked child (of the user's, or a new decoder): the parent's decoders are not its
    own; close its copies of their pipes so they see the parent's end when it comes."""
    for h in list(_DECODERS):
        for fd in (h.asks_w, h.msgs_r):
            with contextlib.suppress(OSError):
                os.close(fd)
        h.alive = False
    _DECODERS.clear()
    _IDLE.clear()
    global _LOCK
    _LOCK = threading.Lock()


if CAN_FORK:
    os.register_at_fork(after_in_child=_forget_decoders)


def _resident_bytes() -> int:
    try:
        with open("/proc/self/statm", "rb") as f:
            return int(f.read().split()[1]) * mmap.PAGESIZE
    except (OSError, ValueError, IndexError):  # not Linux: the peak, an upper bound
        import resource

        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        return int(peak) * (1 if sys.platform == "darwin" else 1024)


@contextlib.contextmanager
def forked_chunks(
    produce: Produce, *, slot_bytes: int, n_chunks: int, label: str, library: str
) -> Iterator[Iterator[memoryview]]:
    """Run ``produce`` in a forked decoder; yield an iterator over the chunks it decodes.

    Parameters
    ----------
    produce : callable
        The decoding work (see :data:`Produce`); it runs in the decoder process only.
    slot_bytes : int
        Bytes of one chunk at most; at most :data:`SLOT_BYTES`.
    n_chunks : int
        Chunks the decoder fills (0 when it only checks the data).
    label : str
        The file name for messages.
    library : str
        The decoder's name for messages (``"lazrs"``).

    Each chunk is a read-only view of the slot the decoder filled; it is valid until the next
    one is asked for. Leaving the block before the work is done kills the decoder process.

    Raises
    ------
    InvalidInputError
        The decoder refused the data with one (scaffscan's checks run in the decoder).
    LibraryFailure
        The decoder failed on the data (its error; ``fallback`` as it said), crashed (a
        signal, ``fallback`` true), or stalled past :data:`STALL_S`.
    """
    if slot_bytes > SLOT_BYTES:
        raise ValueError(f"slot_bytes {slot_bytes} is over SLOT_BYTES ({SLOT_BYTES})")
    payload = pickle.dumps(produce)
    with _LOCK:
        decoder = _IDLE.pop() if _IDLE else None
    if decoder is None or not decoder.alive or decoder.owner != os.getpid():
        decoder = _Decoder()
    run = _Run(decoder, slot_bytes, n_chunks, label, library)
    try:
        decoder.ask(_REQUEST, payload)
        yield run.chunks()
    finally:  # the decoder serves again if it ended the request (its error included) cleanly
        if run.clean and decoder.keep and decoder.alive:
            with _LOCK:
                _IDLE.append(decoder)
        else:
            decoder.stop()


class _Run:
    """One request's side of the reader: the chunks, and whether the decoder may serve again
    (it ended the request with its last word and holds no slot given back after an error)."""

    def __init__(
        self, decoder: _Decoder, slot_bytes: int, n_chunks: int, label: str, library: str
    ) -> None:
        self.decoder, self.slot_bytes, self.n_chunks = decoder, slot_bytes, n_chunks
        self.label, self.library = label, library
        self.clean = False

    def chunks(self) -> Iterator[memoryview]:
        h, label, library = self.decoder, self.label, self.library
        view = memoryview(h.shared).toreadonly()
        for k in range(self.n_chunks + 1):
            kind, a, b, count = _MESSAGE.unpack(self._receive(_MESSAGE.size))
            if kind == _ERROR:
                text = self._receive(count).decode("utf-8", "replace")
                self.clean = True  # a slot given back now waits unread: the decoder skips it
                if a == _REFUSED:
                    raise InvalidInputError(text)
                if a == _FAILED:
                    raise LibraryFailure(text, fallback=bool(b))
                raise LibraryFailure(
                    f"{label}: cannot decode the points ({library}: {text}); the file is "
                    "damaged or not really in that format, export it again"
                )
            if kind == _DONE and k == self.n_chunks:
                self.clean = True
                return
            if kind != _DATA or k == self.n_chunks or a > 1 or count > self.slot_bytes:
                raise LibraryFailure(
                    f"{label}: the {library} decoder process sent a message out of order; the "
                    "file may be damaged, export it again"
                )
            yield view[a * SLOT_BYTES : a * SLOT_BYTES + count]
            if k + 2 < self.n_chunks:  # the decoder needs this slot again
                with contextlib.suppress(OSError):  # it is gone: the next message says how
                    h.ask(_TOKEN, value=a)

    def _receive(self, n: int) -> bytes:
        """``n`` bytes from the decoder within :data:`STALL_S`; its death or stall as a
        failure (the decoder is stopped)."""
        h, out = self.decoder, b""
        deadline = time.monotonic() + STALL_S
        while len(out) < n:
            left = deadline - time.monotonic()
            if left <= 0 or not select.select([h.msgs_r], [], [], left)[0]:
                h.stop()
                raise LibraryFailure(
                    f"{self.label}: {self.library} took over {STALL_S:g} s on one chunk of the "
                    "points and was stopped; the file is damaged, export it again"
                )
            got = os.read(h.msgs_r, n - len(out))
            if not got:  # the decoder ended without a word: it died
                raise LibraryFailure(f"{self.label}: {self.library} {_death(h)}; the file is "
                                     "damaged, export it again")  # fmt: skip
            out += got
        return out


def _death(h: _Decoder) -> str:
    """How the decoder ended (it is reaped here)."""
    h.alive = False
    _DECODERS.discard(h)
    for fd in (h.asks_w, h.msgs_r):
        with contextlib.suppress(OSError):
            os.close(fd)
    try:
        _, status = os.waitpid(h.pid, 0)
    except ChildProcessError:  # reaped already (SIGCHLD ignored): how is not known
        return "stopped decoding the points"
    if os.WIFSIGNALED(status):
        return f"crashed decoding the points ({signal.Signals(os.WTERMSIG(status)).name})"
    return f"stopped decoding the points (exit code {os.waitstatus_to_exitcode(status)})"


def _serve(shared: mmap.mmap, asks_r: int, msgs_w: int) -> NoReturn:  # pragma: no cover
    """The decoder: run each request's producer; tell the reader each filled slot, the end or
    the error; never return (``os._exit``: no atexit handler, no flush of the reader's
    buffers, no cleanup twice). Slots given back after an error are skipped."""
    code = 0
    try:
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, 1)  # a panic's message and backtrace: the error says it once
        os.dup2(null, 2)
        faulthandler.disable()  # its dump of a crash goes to a copy of fd 2 (pytest's, -X ...)
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the reader's to handle
        # the reader's files, pipes and sockets are not the decoder's: holding them would keep
        # a pipe's reader from its end of file (a process watching the reader for a crash)
        keep = sorted({asks_r, msgs_w})
        os.closerange(3, keep[0])
        os.closerange(keep[0] + 1, keep[1])
        os.closerange(keep[1] + 1, _max_fd())
        gc.freeze()  # the reader's objects stay as they are: none is collected (and closed) here
        view = memoryview(shared)
        current = [0]

        def ask() -> tuple[bytes, int]:
            raw = _read_exactly(asks_r, _ASK.size)
            if raw is None:  # the reader is gone
                os._exit(0)
            kind, value = _ASK.unpack(raw)
            return kind, value

        def next_slot() -> memoryview:
            kind, value = ask()
            if kind != _TOKEN or value > 1:
                os._exit(4)
            current[0] = value
            return view[value * SLOT_BYTES : (value + 1) * SLOT_BYTES]

        def filled(n: int) -> None:
            _write(msgs_w, _MESSAGE.pack(_DATA, current[0], 0, n))

        while True:
            kind, size = ask()
            if kind == _TOKEN:  # given back after the request ended in an error
                continue
            raw = _read_exactly(asks_r, size)
            if kind != _REQUEST or raw is None:
                os._exit(4)
            free = [0, 1]  # both slots are free at the start of a request

            def first_slots(free: list[int] = free) -> memoryview:
                if free:
                    current[0] = free.pop(0)
                    return view[current[0] * SLOT_BYTES : (current[0] + 1) * SLOT_BYTES]
                return next_slot()

            try:
                produce = pickle.loads(raw)
                produce(first_slots, filled)
            except LibraryFailure as exc:
                _error(msgs_w, _FAILED, exc.fallback, str(exc))
            except InvalidInputError as exc:
                _error(msgs_w, _REFUSED, False, str(exc))
            except BaseException as exc:  # everything goes back to the reader
                _error(msgs_w, _OTHER, True, one_line(exc))
            else:
                _write(msgs_w, _MESSAGE.pack(_DONE, 0, 0, 0))
    except BaseException:  # the reader sees the exit code
        code = 3
    finally:
        os._exit(code)


def _max_fd() -> int:  # pragma: no cover - decoder
    try:
        return max(int(os.sysconf("SC_OPEN_MAX")), 256)
    except (ValueError, OSError):
        return 65536


def _read_exactly(fd: int, n: int) -> bytes | None:  # pragma: no cover - decoder
    out = b""
    while len(out) < n:
        got = os.read(fd, n - len(out))
        if not got:
            return None
        out += got
    return out


def _error(fd: int, kind: int, fallback: bool, text: str) -> None:  # pragma: no cover - decoder
    data = text.encode("utf-8", "replace")
    _write(fd, _MESSAGE.pack(_ERROR, kind, int(fallback), len(data)) + data)


def _write(fd: int, data: bytes) -> None:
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
