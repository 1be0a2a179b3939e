"""The scaffscan exception family.

Every error scaffscan raises on purpose derives from :class:`ScaffscanError`, and also from the
builtin it resembles, so ``except ValueError`` keeps working for callers who do not know scaffscan.
A message says what was expected, what arrived, and how to fix it; the CLI prints it as one line
and exits with code 2.
"""

from __future__ import annotations

__all__ = [
    "DesignMismatchError",
    "InvalidInputError",
    "MissingDependencyError",
    "MissingFieldError",
    "NotFittedError",
    "ScaffscanError",
    "UnsupportedFormatError",
]


class ScaffscanError(Exception):
    """Base of every error scaffscan raises on purpose."""


class InvalidInputError(ScaffscanError, ValueError):
    """Wrong shape, range or value; a corrupt or inconsistent file."""


class UnsupportedFormatError(ScaffscanError, ValueError):
    """A file format or a variant of one that scaffscan does not read or write."""


class MissingFieldError(ScaffscanError, KeyError):
    """A per-point field or a required key that is not there."""

    def __str__(self) -> str:  # KeyError quotes its message; print it plainly.
        return str(self.args[0]) if self.args else ""


class MissingDependencyError(ScaffscanError, ImportError):
    """An optional library needed for this operation is not installed."""


class NotFittedError(ScaffscanError, ValueError, AttributeError):
    """A learned estimator (a segmenter) used before ``fit`` or before its weights were loaded."""


class DesignMismatchError(InvalidInputError):
    """A design that cannot be aligned to the scan: another scaffold, other units, no overlap.

    Raised instead of forcing an alignment and reporting every designed component missing.
    """
