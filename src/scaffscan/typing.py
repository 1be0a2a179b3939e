"""Type aliases shared by every layer."""

from __future__ import annotations

from typing import TypeAlias

import numpy as np
import numpy.typing as npt

__all__ = ["ArrayLike", "BoolArray", "FloatArray", "IntArray", "RngLike"]

ArrayLike: TypeAlias = npt.ArrayLike
FloatArray: TypeAlias = npt.NDArray[np.float64]
IntArray: TypeAlias = npt.NDArray[np.int64]
BoolArray: TypeAlias = npt.NDArray[np.bool_]
RngLike: TypeAlias = int | np.random.Generator | None
"""A seed, a generator, or ``None`` for fresh entropy; turned into a generator by
``np.random.default_rng(rng)``."""
