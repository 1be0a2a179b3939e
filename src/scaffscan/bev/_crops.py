"""A unit's bird's-eye crops, one a lift: the classifier's input.

A crop is the unit's bay resampled on its own axes (its longer side across the crop), with a
margin all round, ``CROP_SHAPE`` pixels, and ``N_CHANNELS`` channels read off the raster for
one lift (deck level ``z``, the level below ``below``):

0. the deck window ``z - deck_below .. z + deck_above`` holds points (0/1, gaps closed as the
   geometric judgement closes them);
1. the stair band between the two decks: the share of its slices holding points;
2. the guard-rail band above the deck (to 1.2 m over it): the share of its slices with points;
3. the point density over all heights (the study's first channel), log-scaled to the crop's
   own 99th percentile (so SLAM and TLS densities compare);
4. the highest point (the study's height channel), ``(max_z - z + 2) / 4`` clipped to 0..1;
5. the lowest point, the same scale;
6. the crop pixel lies on the raster (a partial map's edge is not an empty place).

Channels 0 to 5 are 0 where the raster holds no point.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from scaffscan.bev._params import BevParams
from scaffscan.bev._raster import N_SLICES, BevImage, _slice_mask

__all__ = ["CROP_MARGIN", "CROP_SHAPE", "N_CHANNELS", "lift_crops"]

CROP_SHAPE = (24, 48)
"""Rows (across the bay) and columns (along it) of a crop."""
CROP_MARGIN = 0.2
"""Margin around the bay in a crop, metres."""
N_CHANNELS = 7
"""Channels of a crop (see the module docstring)."""
_RAIL_REACH = 1.2
"""The guard-rail band reaches this far above the deck, metres."""

FloatOut = npt.NDArray[np.float32]


def _axes(corners: npt.NDArray[np.float64]) -> tuple[npt.NDArray[np.float64], ...]:
    """The bay's origin corner and its two side vectors, the longer one first."""
    o = corners[0]
    a, b = corners[1] - o, corners[3] - o
    if np.hypot(*a) < np.hypot(*b):
        a, b = b, a
    return o, a, b


def _sample_pixels(
    image: BevImage, corners: npt.NDArray[np.float64]
) -> tuple[npt.NDArray[np.intp], npt.NDArray[np.bool_]]:
    """Raster pixel index (flat) of each crop pixel and whether it lies on the raster."""
    o, a, b = _axes(corners)
    la, lb = float(np.hypot(*a)), float(np.hypot(*b))
    rows, cols = CROP_SHAPE
    m = CROP_MARGIN
    s = (-m + (np.arange(cols) + 0.5) * (la + 2 * m) / cols) / max(la, 1e-9)
    t = (-m + (np.arange(rows) + 0.5) * (lb + 2 * m) / rows) / max(lb, 1e-9)
    tt, ss = np.meshgrid(t, s, indexing="ij")
    xy = o + ss.reshape(-1, 1) * a + tt.reshape(-1, 1) * b
    px = np.floor(image.grid.to_pixel(xy)).astype(np.intp)
    gr, gc = image.grid.shape
    on = (px[:, 0] >= 0) & (px[:, 0] < gc) & (px[:, 1] >= 0) & (px[:, 1] < gr)
    flat = np.where(on, px[:, 1] * gc + px[:, 0], 0)
    return flat.astype(np.intp), on


def _band_share(words: npt.NDArray[np.uint64], image: BevImage, lo: float, hi: float) -> FloatOut:
    k_lo, k_hi = image.slices(lo, hi)
    k_lo, k_hi = max(k_lo, 0), min(k_hi, N_SLICES)
    if k_hi <= k_lo or hi <= lo:
        return np.zeros(words.shape, np.float32)
    n = np.bitwise_count(words & _slice_mask(k_lo, k_hi)).astype(np.float32)
    return np.asarray(n / (k_hi - k_lo), np.float32)


def lift_crops(
    image: BevImage,
    corners: npt.ArrayLike,
    lifts: Sequence[tuple[float, float]],
    *,
    closed: npt.NDArray[np.uint64] | None = None,
    params: BevParams | None = None,
) -> FloatOut:
    """The crops of one unit, one a lift: an array (n_lifts, N_CHANNELS, *CROP_SHAPE).

    Parameters
    ----------
    image : BevImage
    corners : array_like of shape (4, 2)
        The unit's corners in plan, raster frame, metres, in order around it.
    lifts : sequence of (z, below)
        Each lift's deck level and the level below it (the ground for the first), metres.
    closed : ndarray of uint64, optional
        The occupancy with gaps closed (as the geometric judgement uses it); default the
        raster's own.
    params : BevParams, optional
        ``deck_below`` and ``deck_above`` set the deck window.
    """
    p = params or BevParams()
    c = np.asarray(corners, dtype=np.float64)
    flat, on = _sample_pixels(image, c)
    occ = (image.occupancy if closed is None else closed).reshape(-1)[flat]
    raw = image.occupancy.reshape(-1)[flat]
    count = image.count.reshape(-1)[flat].astype(np.float32)
    count[~on] = 0.0
    has = (count > 0) & on
    occ = np.where(on, occ, np.uint64(0))
    raw = np.where(on, raw, np.uint64(0))
    dens = np.zeros_like(count)
    if has.any():
        top = float(np.percentile(count[has], 99))
        dens = np.clip(np.log1p(count) / np.log1p(max(top, 1.0)), 0.0, 1.0).astype(np.float32)
    max_z = image.max_z.reshape(-1)[flat]
    min_z = image.min_z.reshape(-1)[flat]
    out = np.zeros((len(lifts), N_CHANNELS, CROP_SHAPE[0] * CROP_SHAPE[1]), np.float32)
    for i, (z, below) in enumerate(lifts):
        window = _slice_mask(*image.slices(z - p.deck_below, z + p.deck_above))
        out[i, 0] = (occ & window) != 0
        lo = below + p.deck_above + image.slice_height
        out[i, 1] = _band_share(raw, image, lo, z - p.deck_below - image.slice_height)
        out[i, 2] = _band_share(raw, image, z + p.deck_above, z + _RAIL_REACH)
        out[i, 3] = dens
        for ch, arr in ((4, max_z), (5, min_z)):
            v = np.clip((np.nan_to_num(arr, nan=z - 2.0) - z + 2.0) / 4.0, 0.0, 1.0)
            out[i, ch] = np.where(has, v, 0.0)
        out[i, 6] = on
    return out.reshape(len(lifts), N_CHANNELS, *CROP_SHAPE)
