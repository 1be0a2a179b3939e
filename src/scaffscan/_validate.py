"""The one place where public inputs are checked.

Public functions call these helpers once at their edge; inner code trusts its inputs.
"""

from __future__ import annotations

import numpy as np

from scaffscan.errors import InvalidInputError
from scaffscan.typing import ArrayLike, FloatArray

__all__ = ["as_points", "as_vector", "check_positive", "check_range"]


def as_points(
    points: ArrayLike, *, dim: int = 3, min_count: int = 0, name: str = "points"
) -> FloatArray:
    """Return ``points`` as a float64 array of shape (n, dim), finite, with n >= ``min_count``.

    Raises
    ------
    InvalidInputError
        With one message naming ``name``, what was expected and what arrived.

    Examples
    --------
    >>> as_points([[0, 0, 1], [1, 2, 3]]).shape
    (2, 3)
    """
    try:
        arr = np.asarray(points, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"{name} must be numeric; {exc}") from None
    if arr.ndim == 1 and arr.size == 0:
        arr = arr.reshape(0, dim)
    if arr.ndim != 2 or arr.shape[1] != dim:
        raise InvalidInputError(f"{name} must have shape (n, {dim}); got {arr.shape}")
    if arr.shape[0] < min_count:
        raise InvalidInputError(f"{name} needs at least {min_count} rows; got {arr.shape[0]}")
    if not np.isfinite(arr).all():
        bad = int(np.count_nonzero(~np.isfinite(arr).all(axis=1)))
        raise InvalidInputError(
            f"{name} has {bad} rows with NaN or Inf coordinates; drop them before use"
        )
    return arr


def as_vector(value: ArrayLike, *, dim: int = 3, name: str = "vector") -> FloatArray:
    """Return ``value`` as a finite float64 array of shape (dim,)."""
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"{name} must be numeric; {exc}") from None
    if arr.shape != (dim,):
        raise InvalidInputError(f"{name} must have shape ({dim},); got {arr.shape}")
    if not np.isfinite(arr).all():
        raise InvalidInputError(f"{name} must be finite; got {arr.tolist()}")
    return arr


def check_positive(value: float, *, name: str, allow_zero: bool = False) -> float:
    """Return ``value`` as a float after checking it is finite and > 0 (or >= 0)."""
    v = float(value)
    ok = np.isfinite(v) and (v >= 0 if allow_zero else v > 0)
    if not ok:
        bound = ">= 0" if allow_zero else "> 0"
        raise InvalidInputError(f"{name} must be finite and {bound}; got {value!r}")
    return v


def check_range(value: float, *, name: str, low: float, high: float) -> float:
    """Return ``value`` as a float after checking ``low <= value <= high``."""
    v = float(value)
    if not (np.isfinite(v) and low <= v <= high):
        raise InvalidInputError(f"{name} must be in [{low}, {high}]; got {value!r}")
    return v
