"""The shared types of tube detection: a fragment's line and a fit's axis, radius and points."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TypeVar

import numpy as np

from scaffscan.detect._types import TubeFit
from scaffscan.model import Tube
from scaffscan.typing import FloatArray, IntArray

__all__ = ["_T", "_Fit", "_Line"]


_T = TypeVar("_T", "_Line", "_Fit")
"""A line or a fit: what :func:`_between_uprights` filters."""


@dataclass
class _Line:
    """A candidate axis: a fragment's line, or a fit's axis to be fitted again."""

    point: FloatArray  # (3,)
    direction: FloatArray  # (3,)
    t0: float
    t1: float
    """Its extent along ``direction`` from ``point``, ``t0`` to ``t1``, metres."""
    members: IntArray  # coarse points


@dataclass
class _Fit:
    """A tube found: its axis from ``point`` (3,) along the unit ``direction`` (3,) over
    ``t0`` to ``t1`` (metres), ``radius``, residual ``rms`` and ``straightness`` (metres), the
    indices ``index`` (k,) of its points and their positions ``t_index`` (k,) along the axis,
    and its slices (``n_valid`` of ``n_slices`` consistent). In the frame of the detection
    (the cloud less its origin); :meth:`to_tubefit` turns it into the public type."""

    point: FloatArray
    direction: FloatArray
    radius: float
    t0: float
    t1: float
    rms: float
    straightness: float
    index: IntArray
    t_index: FloatArray
    n_slices: int
    n_valid: int
    ray: FloatArray | None = None
    """For a strip (noisy scans): the unit (3,) normal to the axis along which its cross-section
    is smeared (the ray, either sign); None for other fits."""

    @property
    def length(self) -> float:
        """The axis' extent, metres."""
        return self.t1 - self.t0

    def to_tubefit(self, origin: FloatArray) -> TubeFit:
        """The public :class:`TubeFit`, ``origin`` (3,) added back; ``start`` the lower end
        (for a level tube the smaller x, then y)."""
        a = self.point + self.t0 * self.direction + origin
        b = self.point + self.t1 * self.direction + origin
        dz = b[2] - a[2]
        swap = dz < -1e-6 * self.length or (
            abs(dz) <= 1e-6 * self.length and (b[0], b[1]) < (a[0], a[1])
        )
        if swap:
            a, b = b, a
        tube = Tube(start=a, end=b, diameter=2 * self.radius, straightness=self.straightness)
        return TubeFit(
            tube=tube,
            point_index=np.sort(self.index).astype(np.int64),
            rms=self.rms,
            n_slices=self.n_slices,
            n_valid_slices=self.n_valid,
        )
