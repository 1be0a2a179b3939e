"""The shared vocabulary of per-point field names (as PDAL's dimension names)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["FIELDS", "FieldSpec"]


@dataclass(frozen=True)
class FieldSpec:
    """How a standard field is stored: dtype and number of columns (1 for a scalar)."""

    dtype: np.dtype[np.generic]
    width: int
    doc: str


FIELDS: dict[str, FieldSpec] = {
    "intensity": FieldSpec(np.dtype(np.float32), 1, "return strength as the source stored it"),
    "rgb": FieldSpec(np.dtype(np.uint8), 3, "colour, 0..255 per channel"),
    "normal": FieldSpec(np.dtype(np.float32), 3, "unit surface normal"),
    "label": FieldSpec(
        np.dtype(np.uint8), 1, "semantic class code (scaffscan.model.SemanticClass)"
    ),
    "component": FieldSpec(np.dtype(np.int32), 1, "index of the component hit, -1 for none"),
    "station": FieldSpec(np.dtype(np.int16), 1, "scanner station or SLAM pass index"),
    "gps_time": FieldSpec(np.dtype(np.float64), 1, "acquisition time, seconds"),
}
"""Standard fields. Other names are allowed and kept with the dtype they arrive in."""
