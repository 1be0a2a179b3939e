"""Change since the last inspection: two report.json files in, the changes (and changes.json)
out."""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

from scaffscan.changes import ChangeParams, Changes, compare_reports
from scaffscan.errors import InvalidInputError
from scaffscan.io import read_report
from scaffscan.register import AlignmentFailure

__all__ = ["diff", "write_changes"]


def write_changes(changes: Changes, path: str | os.PathLike[str]) -> Path:
    """Write ``changes.json`` (:meth:`Changes.to_dict`, indent 2) atomically: a failed write
    leaves nothing behind."""
    out = Path(path)
    if out.is_dir():
        raise InvalidInputError(f"{out}: is a folder; pass --out a file name such as changes.json")
    if not out.parent.is_dir():
        raise InvalidInputError(f"{out}: its folder {out.parent} does not exist; create it first")
    doc = json.dumps(changes.to_dict(), indent=2, allow_nan=False) + "\n"
    fd, tmp = tempfile.mkstemp(dir=out.parent, prefix=f".{out.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(doc)
        os.replace(tmp, out)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return out


def diff(
    old_report: str | os.PathLike[str],
    new_report: str | os.PathLike[str],
    *,
    out: str | os.PathLike[str] | None = None,
    params: ChangeParams | None = None,
) -> Changes:
    """What changed between two inspections of one scaffold (see :mod:`scaffscan.changes`).

    Parameters
    ----------
    old_report, new_report : str or path-like
        The earlier and the later ``report.json`` (``scaffscan inspect``).
    out : str or path-like, optional
        Where to write ``changes.json``; nothing is written when anything fails.
    params : ChangeParams, optional

    Returns
    -------
    Changes
        Every change located in the new report's frame.

    Raises
    ------
    InvalidInputError
        A file missing or not a report (the message names it), or two models that cannot be
        aligned (the message names the new report and says why).
    """
    old = read_report(old_report)
    new = read_report(new_report)
    result = compare_reports(old, new, params=params)
    if isinstance(result, AlignmentFailure):
        raise InvalidInputError(
            f"{Path(new_report).name}: cannot be aligned with {Path(old_report).name}: "
            f"{result.message}; check that both reports are of the same scaffold"
        )
    if out is not None:
        write_changes(result, out)
    return result
