"""One tile of a tiled inspection: a plan rectangle along a scaffold's long axis, its core
and the overlap past its ends."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from scaffscan.typing import FloatArray

__all__ = ["Tile"]


@dataclass(frozen=True)
class Tile:
    """One tile of a scaffold: a plan rectangle along the scaffold's long axis.

    ``origin`` (2,) and the unit ``direction`` (2,) set the scaffold's axis; ``core`` is the
    interval along it the tile owns (the ends of a scaffold's first and last tiles are open),
    ``reach`` the interval it holds points of, ``across`` the interval across the axis (to the
    left of ``direction``) it holds points of, metres in the input's plan.
    """

    scaffold: str
    index: int
    origin: tuple[float, float]
    direction: tuple[float, float]
    core: tuple[float, float]
    reach: tuple[float, float]
    across: tuple[float, float]

    def _along_across(self, xy: FloatArray) -> tuple[FloatArray, FloatArray]:
        d = xy[:, :2] - np.asarray(self.origin)
        ux, uy = self.direction
        return d[:, 0] * ux + d[:, 1] * uy, d[:, 1] * ux - d[:, 0] * uy

    def holds(self, xyz: FloatArray) -> np.ndarray:
        """Which points (n,) of ``xyz`` (n, 2 or 3) lie in the tile's rectangle."""
        a, b = self._along_across(xyz)
        out: np.ndarray = (
            (a >= self.reach[0])
            & (a <= self.reach[1])
            & (b >= self.across[0])
            & (b <= self.across[1])
        )
        return out

    def owns(self, xy: FloatArray) -> np.ndarray:
        """Which plan positions (n,) of ``xy`` (n, 2 or 3) lie in the tile's core."""
        a, _ = self._along_across(np.atleast_2d(xy))
        out: np.ndarray = (a >= self.core[0]) & (a < self.core[1])
        return out

    def to_dict(self) -> dict[str, Any]:
        def num(v: float) -> float | None:
            return None if not math.isfinite(v) else round(v, 4)

        return {
            "scaffold": self.scaffold,
            "index": self.index,
            "origin": [round(v, 4) for v in self.origin],
            "direction": [round(v, 6) for v in self.direction],
            "core": [num(v) for v in self.core],
            "reach": [round(v, 4) for v in self.reach],
            "across": [round(v, 4) for v in self.across],
        }
