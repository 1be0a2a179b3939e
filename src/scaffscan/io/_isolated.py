"""Decompress a LAZ file with the LASzip library in a child process.

The LASzip library (the ``laszip`` wheel) segfaults on some damaged LAZ files (variable-size
chunks with the chunk table's offset left at -1 and no table at the end, for one), and a
segfault cannot be caught in-process. :func:`laszip_decompressed` runs it in a fresh interpreter
that imports only laspy and writes the points as an uncompressed LAS in a temporary folder; the
caller reads that file as any LAS. A crash, a timeout or an error of the child comes back as a
:class:`~scaffscan.io._common.LibraryFailure` naming the file. The child holds the points in
memory once (the size of the uncompressed records): a fallback, not the fast path.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path

from scaffscan.io._common import LibraryFailure

__all__ = ["laszip_decompressed"]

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
