"""Read TOML data files (rule packs) with one-line errors that name the file."""

from __future__ import annotations

import os
import tomllib
from pathlib import Path
from typing import Any

from scaffscan.errors import InvalidInputError
from scaffscan.io._common import label_of, read_utf8

__all__ = ["read_toml"]


def read_toml(path: str | os.PathLike[str]) -> dict[str, Any]:
    """The tables of a TOML file as nested dicts.

    Raises
    ------
    InvalidInputError
        The file is missing, unreadable, not UTF-8 or not valid TOML; the message names the
        file and, for a syntax error, the line.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "pack.toml"
    >>> _ = p.write_text('[pack]\\nid = "mine"\\n')
    >>> read_toml(p)
    {'pack': {'id': 'mine'}}
    """
    p = Path(path)
    label = label_of(p)
    text = read_utf8(p, label, what="a TOML file", fix="save it as UTF-8 TOML")
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InvalidInputError(f"{label}: not valid TOML: {exc}; fix the line it names") from None
