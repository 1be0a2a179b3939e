"""The pixel <-> metre transform a bird's-eye image carries."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from scaffscan._validate import as_points
from scaffscan.errors import InvalidInputError
from scaffscan.geometry import RigidTransform
from scaffscan.typing import ArrayLike, FloatArray

__all__ = ["BevGrid"]


@dataclass(frozen=True)
class BevGrid:
    """Where a bird's-eye image lies: pixel ``(row, col)`` covers the square from
    ``x = x0 + col * resolution`` to ``x0 + (col + 1) * resolution`` and from
    ``y = y1 - (row + 1) * resolution`` to ``y1 - row * resolution`` (row 0 at the top, +y up
    the image, as a plan is drawn), in the raster's frame; ``to_input`` takes that frame to the
    input cloud's (identity unless the cloud was levelled first).

    Parameters
    ----------
    x0, y1 : float
        The top-left corner of pixel (0, 0), metres.
    resolution : float
        Pixel size, metres.
    shape : tuple of int
        ``(rows, cols)``.
    to_input : RigidTransform
        Raster frame -> input frame.

    Examples
    --------
    >>> g = BevGrid(x0=-1.0, y1=2.0, resolution=0.5, shape=(4, 6))
    >>> g.to_pixel([[0.1, 0.9]]).tolist()
    [[2.2, 2.2]]
    >>> g.to_metres([[2.5, 2.5]]).tolist()  # the centre of pixel (row 2, col 2)
    [[0.25, 0.75]]
    """

    x0: float
    y1: float
    resolution: float
    shape: tuple[int, int]
    to_input: RigidTransform = field(default_factory=RigidTransform.identity)

    def __post_init__(self) -> None:
        if not (np.isfinite(self.resolution) and self.resolution > 0):
            raise InvalidInputError(f"resolution must be > 0 metres; got {self.resolution!r}")
        rows, cols = (int(v) for v in self.shape)
        if rows < 0 or cols < 0:
            raise InvalidInputError(f"shape must be two counts >= 0; got {self.shape!r}")
        object.__setattr__(self, "shape", (rows, cols))
        object.__setattr__(self, "x0", float(self.x0))
        object.__setattr__(self, "y1", float(self.y1))
        object.__setattr__(self, "resolution", float(self.resolution))

    def to_pixel(self, xy: ArrayLike) -> FloatArray:
        """Continuous pixel coordinates ``(col, row)`` (n, 2) of plan points ``xy`` (n, 2)
        in the raster frame, metres; ``floor`` gives the pixel holding the point."""
        p = as_points(xy, dim=2, name="xy")
        return np.column_stack(
            [(p[:, 0] - self.x0) / self.resolution, (self.y1 - p[:, 1]) / self.resolution]
        )

    def to_metres(self, col_row: ArrayLike) -> FloatArray:
        """Plan points (n, 2) in the raster frame, metres, of continuous pixel coordinates
        ``(col, row)`` (n, 2); the inverse of :meth:`to_pixel` (a pixel's centre is
        ``(col + 0.5, row + 0.5)``)."""
        p = as_points(col_row, dim=2, name="col_row")
        return np.column_stack(
            [self.x0 + p[:, 0] * self.resolution, self.y1 - p[:, 1] * self.resolution]
        )

    def pixel_to_input(self, col_row: ArrayLike, z: ArrayLike = 0.0) -> FloatArray:
        """Points (n, 3) in the input frame, metres, of pixel coordinates (n, 2) at height(s)
        ``z`` of the raster frame."""
        xy = self.to_metres(col_row)
        zz = np.broadcast_to(np.asarray(z, dtype=np.float64), (len(xy),))
        return self.to_input.apply(np.column_stack([xy, zz]))
