"""The one check of the detection stages' parameter objects: every field a number >= 0."""

from __future__ import annotations

import math
from dataclasses import fields
from typing import Any, TypeVar

from scaffscan.errors import InvalidInputError

__all__ = ["check_param_fields", "check_params_type"]

P = TypeVar("P")


def check_param_fields(params: Any) -> None:
    """Raise ``InvalidInputError`` unless every field of the dataclass ``params`` is >= 0.

    A field annotated ``int`` must hold a whole number; a tuple field is checked item by item.
    ``inf`` is allowed (a limit switched off); ``nan``, booleans and other types are not.
    """
    name = type(params).__name__
    for f in fields(params):
        value = getattr(params, f.name)
        parts = value if isinstance(value, tuple) else (value,)
        whole = f.type in ("int", "tuple[int, int]")
        for v in parts:
            ok_type = isinstance(v, int) if whole else isinstance(v, int | float)
            if isinstance(v, bool) or not ok_type or math.isnan(v) or v < 0:
                kind = "a whole number" if whole else "a number"
                raise InvalidInputError(f"{name}.{f.name} must be {kind} >= 0; got {v!r}")


def check_params_type(params: object, cls: type[P]) -> P:
    """``params`` if it is a ``cls`` (a new default ``cls()`` for ``None``); else raise."""
    if params is None:
        return cls()
    if not isinstance(params, cls):
        raise InvalidInputError(f"params must be a {cls.__name__}; got {type(params).__name__}")
    return params
