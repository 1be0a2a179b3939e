"""``report.json`` files: read and write :class:`~scaffscan.model.Report`, validated by schema."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from scaffscan.errors import InvalidInputError, ScaffscanError
from scaffscan.io._common import atomic_path, check_readable, label_of
from scaffscan.model import Report, report_schema

__all__ = ["read_report", "write_report"]


def _first_error(doc: Any) -> str | None:
    import jsonschema

    schema = report_schema()
    validator = jsonschema.validators.validator_for(schema)(schema)
    errors = sorted(validator.iter_errors(doc), key=lambda e: list(map(str, e.absolute_path)))
    if not errors:
        return None
    err = errors[0]
    where = "/".join(str(p) for p in err.absolute_path) or "(top level)"
    return f"at {where}: {err.message}"


def read_report(path: str | os.PathLike[str]) -> Report:
    """Read a ``scaffscan.report/1`` JSON file.

    Parameters
    ----------
    path : str or path-like
        A JSON file written by :func:`write_report` (or any tool following the schema).

    Returns
    -------
    Report

    Raises
    ------
    InvalidInputError
        If the file is missing, not JSON, or does not match the schema; the message names the
        file and the first schema error's path, e.g.
        ``"r.json: does not match scaffscan.report/1 at components/0/kind: ..."``.
    """
    label = label_of(path)
    p = Path(path)
    check_readable(p, label)
    try:
        doc = json.loads(p.read_text(encoding="utf-8"))
    except UnicodeDecodeError as exc:
        raise InvalidInputError(f"{label}: not UTF-8 text ({exc.reason}); not a report") from exc
    except json.JSONDecodeError as exc:
        raise InvalidInputError(
            f"{label}: not valid JSON: line {exc.lineno} column {exc.colno}: {exc.msg}"
        ) from exc
    problem = _first_error(doc)
    if problem is not None:
        raise InvalidInputError(
            f"{label}: does not match the scaffscan.report/1 schema {problem}; "
            "regenerate the report with scaffscan"
        )
    try:
        return Report.from_dict(doc)
    except ScaffscanError as exc:
        raise InvalidInputError(f"{label}: {exc}") from exc
    except (KeyError, TypeError, ValueError) as exc:
        raise InvalidInputError(f"{label}: the report's content is inconsistent: {exc}") from exc


def write_report(report: Report, path: str | os.PathLike[str]) -> None:
    """Validate ``report`` against the schema and write it as JSON (indent 2), atomically.

    Raises
    ------
    InvalidInputError
        If the report does not match the schema (nothing is written) or cannot be written.
    """
    label = label_of(path)
    p = Path(path)
    if not isinstance(report, Report):
        raise InvalidInputError(f"{label}: expected a Report to write; got {type(report).__name__}")
    doc = report.to_dict()
    problem = _first_error(doc)
    if problem is not None:
        raise InvalidInputError(
            f"{label}: the report does not match the scaffscan.report/1 schema {problem}; "
            "nothing was written"
        )
    try:
        text = json.dumps(doc, indent=2, allow_nan=False) + "\n"
    except ValueError as exc:
        raise InvalidInputError(
            f"{label}: the report holds NaN or Inf ({exc}); JSON cannot store them"
        ) from exc
    if p.is_dir():
        raise InvalidInputError(f"{label}: is a folder; give a file path for the report")
    if not p.parent.is_dir():
        raise InvalidInputError(f"{label}: the folder {str(p.parent)!r} does not exist")
    try:
        with atomic_path(p) as tmp:
            tmp.write_text(text, encoding="utf-8")
    except OSError as exc:
        raise InvalidInputError(f"{label}: cannot write the report ({exc.strerror})") from exc
