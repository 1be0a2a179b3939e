"""Bird's-eye rasters of a cloud: the channels, one image, and an accumulator for live maps.

A pixel keeps the number of points over it (the study's density channel), their highest and
lowest height (the study's height channel, and the minimum it lacked), and a 64-bit occupancy
word: bit ``k`` is set where some point lies in the slice ``z0 + k * slice_height`` to
``z0 + (k + 1) * slice_height``. The occupancy word is what floors, deck levels and uprights are
read from: it is exact at slice resolution, it merges by bitwise or, so a growing map only ever
adds the new points, and it costs eight bytes a pixel.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
import numpy.typing as npt

from scaffscan._validate import as_points
from scaffscan.bev._grid import BevGrid
from scaffscan.bev._params import BevParams
from scaffscan.errors import InvalidInputError
from scaffscan.geometry import RigidTransform
from scaffscan.typing import ArrayLike

__all__ = ["N_SLICES", "BevAccumulator", "BevImage", "render_bev"]

N_SLICES = 64
"""Slices in a pixel's occupancy word (one bit each)."""

_U64 = npt.NDArray[np.uint64]


def _slice_mask(lo: int, hi: int) -> np.uint64:
    """The word with bits ``lo`` to ``hi - 1`` set (clipped to 0..64)."""
    lo, hi = max(lo, 0), min(hi, N_SLICES)
    if hi <= lo:
        return np.uint64(0)
    width = hi - lo
    ones = (1 << width) - 1
    return np.uint64(ones << lo)


@dataclass(frozen=True, eq=False)
class BevImage:
    """A bird's-eye raster: channels of shape ``grid.shape`` (rows, cols), read-only.

    Attributes
    ----------
    grid : BevGrid
        Pixel <-> metre transform (and raster frame -> input frame).
    z0, slice_height : float
        Base height and slice height of the occupancy word, metres (raster frame).
    count : ndarray of uint32
        Points over each pixel.
    max_z, min_z : ndarray of float32
        Highest and lowest point of each pixel, metres; NaN where empty.
    occupancy : ndarray of uint64
        Bit k set where a point lies in slice k (see the module docstring).
    n_points : int
        Points rendered.
    """

    grid: BevGrid
    z0: float
    slice_height: float
    count: npt.NDArray[np.uint32]
    max_z: npt.NDArray[np.float32]
    min_z: npt.NDArray[np.float32]
    occupancy: _U64
    n_points: int = 0

    @cached_property
    def ground(self) -> float:
        """The ground height, metres: the median lowest point of the occupied pixels (of up to
        200 000 of them, evenly spaced); ``z0`` where none is."""
        low = self.min_z[self.count > 0]
        if not len(low):
            return self.z0
        return float(np.median(low[:: max(len(low) // 200_000, 1)]))

    def slices(self, z_lo: float, z_hi: float) -> tuple[int, int]:
        """The slice range ``[lo, hi)`` whose slices meet the height band ``z_lo..z_hi``."""
        lo = int(np.floor((z_lo - self.z0) / self.slice_height))
        hi = int(np.ceil((z_hi - self.z0) / self.slice_height))
        return lo, hi

    def occupied(self, z_lo: float, z_hi: float) -> npt.NDArray[np.bool_]:
        """Pixels (rows, cols) holding a point in the height band ``z_lo..z_hi`` (at slice
        resolution: the band is widened to whole slices)."""
        hit: npt.NDArray[np.bool_] = (self.occupancy & _slice_mask(*self.slices(z_lo, z_hi))) != 0
        return hit

    def filled(self, z_lo: float, z_hi: float) -> npt.NDArray[np.int64]:
        """Occupied slices of each pixel (rows, cols) within the band ``z_lo..z_hi``."""
        word = self.occupancy & _slice_mask(*self.slices(z_lo, z_hi))
        out: npt.NDArray[np.int64] = np.bitwise_count(word).astype(np.int64)
        return out

    def floors(self, levels: Sequence[float]) -> npt.NDArray[np.float32]:
        """The highest occupied height of each pixel within each floor's band, metres:
        an array (len(levels) + 1, rows, cols), band 0 below the first level, band i from
        level i - 1 to level i, the last above the last level; NaN where the band is empty.
        Levels are deck heights (lifts), lowest first; each band starts ``slice_height``
        below its lower level, so a floor holds its own deck."""
        edges = [-np.inf, *sorted(float(v) for v in levels), np.inf]
        out = np.full((len(edges) - 1, *self.grid.shape), np.nan, dtype=np.float32)
        reach = self.z0 + N_SLICES * self.slice_height
        for i in range(len(edges) - 1):
            lo = max(edges[i] - self.slice_height, self.z0)
            hi = min(edges[i + 1] - self.slice_height, reach)
            word = self.occupancy & _slice_mask(*self.slices(lo, hi))
            top = np.full(self.grid.shape, -1, dtype=np.int64)
            for k in range(N_SLICES):  # the highest set bit of each pixel's band
                top[((word >> np.uint64(k)) & np.uint64(1)) == 1] = k
            has = top >= 0
            out[i][has] = (self.z0 + (top[has] + 1) * self.slice_height).astype(np.float32)
        return out

    def to_rgb(
        self, *, z_range: tuple[float, float] | None = None, max_count: float | None = None
    ) -> npt.NDArray[np.uint8]:
        """An 8-bit RGB image (rows, cols, 3): red the point density (log-scaled to
        ``max_count``, default the 99th percentile), green the highest point and blue the lowest,
        both scaled over ``z_range`` (default ``z0`` to the highest point); black where empty."""
        idx = np.flatnonzero(self.count.reshape(-1))
        rgb = np.zeros((*self.grid.shape, 3), dtype=np.uint8)
        if not len(idx):
            return rgb
        flat = rgb.reshape(-1, 3)
        counts = self.count.reshape(-1)[idx].astype(np.float32)
        top = float(np.max(self.max_z.reshape(-1)[idx])) if z_range is None else z_range[1]
        lo = self.z0 if z_range is None else z_range[0]
        span = max(top - lo, 1e-6)
        if max_count is None:
            cmax = float(np.percentile(counts[:: max(len(counts) // 200_000, 1)], 99))
        else:
            cmax = max_count
        dens = np.log1p(counts) / np.float32(np.log1p(max(cmax, 1.0)))
        flat[idx, 0] = (40 + 215 * np.clip(dens, 0, 1)).astype(np.uint8)
        for ch, arr in ((1, self.max_z), (2, self.min_z)):
            v = np.clip((arr.reshape(-1)[idx] - lo) / span, 0, 1)
            flat[idx, ch] = (40 + 215 * v).astype(np.uint8)
        return rgb


class BevAccumulator:
    """A bird's-eye raster that grows with a live map: :meth:`add` folds new points in,
    :meth:`image` returns a frozen :class:`BevImage` of everything so far.

    The accumulator is the one mutable object of this layer (the live map's state); what it
    returns is immutable. The raster grows by whole tiles (``params.tile``) where new points
    fall outside it; its pixels never move, so results stay comparable between updates.

    Parameters
    ----------
    z0 : float, optional
        Base height of the occupancy word, metres (default: the first batch's 0.5th
        percentile of height, i.e. the ground a SLAM map starts on).
    params : BevParams, optional
    to_input : RigidTransform, optional
        Raster frame -> input frame, carried by the images (identity by default).
    """

    def __init__(
        self,
        *,
        z0: float | None = None,
        params: BevParams | None = None,
        to_input: RigidTransform | None = None,
    ) -> None:
        self.params = params or BevParams()
        self.z0 = z0
        self.to_input = to_input or RigidTransform.identity()
        self.n_points = 0
        self._ij0 = (0, 0)  # tile-aligned pixel index of the raster's (col 0, top row)
        self._shape = (0, 0)
        self._count = np.zeros((0, 0), np.uint32)
        self._max = np.zeros((0, 0), np.float32)
        self._min = np.zeros((0, 0), np.float32)
        self._occ = np.zeros((0, 0), np.uint64)

    # the raster spans columns c0 .. c0 + cols and "row indices" r0 .. r0 + rows, where a
    # point's global column is floor(x / res) and its global row floor(-y / res)
    def _grow(self, gc: npt.NDArray[np.int64], gr: npt.NDArray[np.int64]) -> None:
        res = self.params.resolution
        t = max(round(self.params.tile / res), 1)
        c_lo, c_hi = int(gc.min()) // t * t, (int(gc.max()) // t + 1) * t
        r_lo, r_hi = int(gr.min()) // t * t, (int(gr.max()) // t + 1) * t
        (c0, r0), (rows, cols) = self._ij0, self._shape
        if rows and cols:
            if c_lo >= c0 and r_lo >= r0 and c_hi <= c0 + cols and r_hi <= r0 + rows:
                return
            c_lo, r_lo = min(c_lo, c0), min(r_lo, r0)
            c_hi, r_hi = max(c_hi, c0 + cols), max(r_hi, r0 + rows)
        if max(c_hi - c_lo, r_hi - r_lo) * res > self.params.max_extent:
            raise InvalidInputError(
                f"the map spans {max(c_hi - c_lo, r_hi - r_lo) * res:,.0f} m in plan; a bird's-eye "
                f"raster covers at most {self.params.max_extent:,.0f} m (BevParams.max_extent): "
                "crop the map, or pass it in a local frame, not site-grid coordinates"
            )
        shape = (r_hi - r_lo, c_hi - c_lo)
        new: dict[str, npt.NDArray[Any]] = {
            "_count": np.zeros(shape, np.uint32),
            "_max": np.full(shape, -np.inf, np.float32),
            "_min": np.full(shape, np.inf, np.float32),
            "_occ": np.zeros(shape, np.uint64),
        }
        if rows and cols:
            dr, dc = r0 - r_lo, c0 - c_lo
            for name, arr in new.items():
                arr[dr : dr + rows, dc : dc + cols] = getattr(self, name)
        for name, arr in new.items():
            setattr(self, name, arr)
        self._ij0, self._shape = (c_lo, r_lo), shape

    def add(self, points: ArrayLike) -> BevAccumulator:
        """Fold points (n, 3) of the raster frame, metres, into the raster; returns ``self``."""
        p = as_points(points, name="points")
        if len(p) == 0:
            return self
        if self.z0 is None:
            self.z0 = float(np.percentile(p[:, 2], 0.5)) - 2 * self.params.slice_height
        res = self.params.resolution
        gc = np.floor(p[:, 0] / res).astype(np.int64)
        gr = np.floor(-p[:, 1] / res).astype(np.int64)
        self._grow(gc, gr)
        (c0, r0), (_, cols) = self._ij0, self._shape
        flat = (gr - r0) * cols + (gc - c0)
        z = p[:, 2].astype(np.float32)
        n = self._count.size
        self._count.reshape(-1)[:] += np.bincount(flat, minlength=n).astype(np.uint32)
        np.maximum.at(self._max.reshape(-1), flat, z)
        np.minimum.at(self._min.reshape(-1), flat, z)
        k = np.floor((p[:, 2] - self.z0) / self.params.slice_height).astype(np.int64)
        ok = (k >= 0) & (k < N_SLICES)
        bits = np.left_shift(np.uint64(1), k[ok].astype(np.uint64))
        np.bitwise_or.at(self._occ.reshape(-1), flat[ok], bits)
        self.n_points += len(p)
        return self

    def image(self) -> BevImage:
        """A frozen copy of the raster so far."""
        (c0, r0), shape = self._ij0, self._shape
        res = self.params.resolution
        grid = BevGrid(
            x0=c0 * res, y1=-r0 * res, resolution=res, shape=shape, to_input=self.to_input
        )
        has = self._count > 0
        count = self._count.copy()
        mx = np.where(has, self._max, np.nan).astype(np.float32)
        mn = np.where(has, self._min, np.nan).astype(np.float32)
        occ = self._occ.copy()
        for a in (count, mx, mn, occ):
            a.flags.writeable = False
        return BevImage(
            grid=grid,
            z0=float(self.z0 if self.z0 is not None else 0.0),
            slice_height=self.params.slice_height,
            count=count,
            max_z=mx,
            min_z=mn,
            occupancy=occ,
            n_points=self.n_points,
        )


def render_bev(
    points: ArrayLike,
    *,
    z0: float | None = None,
    z_range: tuple[float, float] | None = None,
    params: BevParams | None = None,
    to_input: RigidTransform | None = None,
) -> BevImage:
    """The bird's-eye raster of a cloud.

    Parameters
    ----------
    points : array_like of shape (n, 3)
        Points in metres, z up (a levelled cloud or a SLAM map).
    z0 : float, optional
        Base height of the occupancy word (default: the 0.5th percentile of height).
    z_range : (float, float), optional
        Only points within this height band are rendered (the study cut heights at 2.3 m).
    params : BevParams, optional
    to_input : RigidTransform, optional
        The points' frame -> the input frame, carried by the image.

    Examples
    --------
    >>> img = render_bev([[0.02, 0.02, 0.0], [0.02, 0.03, 1.0], [1.0, 1.0, 0.5]])
    >>> img.grid.shape, int(img.count.sum())
    ((80, 80), 3)
    """
    p = as_points(points, name="points")
    if z_range is not None:
        lo, hi = float(z_range[0]), float(z_range[1])
        if not hi > lo:
            raise InvalidInputError(f"z_range must be (low, high) with high > low; got {z_range}")
        p = p[(p[:, 2] >= lo) & (p[:, 2] <= hi)]
        z0 = lo if z0 is None else z0
    acc = BevAccumulator(z0=z0, params=params, to_input=to_input)
    return acc.add(p).image()
