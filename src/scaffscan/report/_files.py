"""Writing output files safely: the folder checked first, a temporary name, then a rename.

Every writer of :mod:`scaffscan.report` and :mod:`scaffscan.export` goes through
:func:`atomic_output`, so a failure leaves nothing half-written and a bad target is one line
naming the file, the problem and the fix.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path

from scaffscan.errors import InvalidInputError
from scaffscan.io._common import atomic_path

__all__ = ["atomic_output", "check_output", "write_text_atomic"]


def check_output(path: str | os.PathLike[str]) -> Path:
    """Check that ``path`` can be written: not a folder, its folder there and writable."""
    p = Path(path)
    if p.is_dir():
        raise InvalidInputError(f"{p}: is a folder; give a file path to write")
    parent = p.parent
    if parent.exists() and not parent.is_dir():
        raise InvalidInputError(f"{p}: {parent} is a file, not a folder; pick another folder")
    if not parent.is_dir():
        raise InvalidInputError(f"{p}: the folder {parent} does not exist; create it first")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise InvalidInputError(f"{p}: the folder {parent} is not writable; pick another folder")
    return p


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path beside ``path`` (same suffix); it replaces ``path`` only when the
    block succeeds. An ``OSError`` becomes a one-line :class:`InvalidInputError`."""
    p = check_output(path)
    try:
        with atomic_path(p) as tmp:
            yield tmp
    except OSError as exc:
        raise InvalidInputError(f"{p}: cannot write ({exc.strerror or exc})") from exc


def write_text_atomic(path: str | os.PathLike[str], text: str) -> None:
    """Write UTF-8 ``text`` to ``path`` through :func:`atomic_output`."""
    with atomic_output(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
