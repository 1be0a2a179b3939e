"""Length units: the one table of metres per unit, for every input that may not be in metres
(clouds, designs, drawings, rule packs)."""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType

__all__ = ["LENGTH_UNITS"]

LENGTH_UNITS: Mapping[str, float] = MappingProxyType(
    {"m": 1.0, "cm": 0.01, "mm": 0.001, "ft": 0.3048, "in": 0.0254}
)
"""Metres per unit, by the unit's short name."""
