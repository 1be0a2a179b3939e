"""Planks and the gaps between them, from the point profile across a deck."""

from __future__ import annotations

import numpy as np

from scaffscan.detect._deck_outline import _DeckAxes
from scaffscan.detect._platform_params import PlatformParams
from scaffscan.model import Board
from scaffscan.typing import FloatArray, IntArray

__all__ = ["_planks", "_zero_runs"]


def _zero_runs(counts: IntArray) -> list[tuple[int, int]]:
    """``(start, stop)`` of each run of zeros in ``counts``."""
    z = np.concatenate([[0], (counts == 0).astype(np.int8), [0]])
    d = np.diff(z)
    return list(zip(np.flatnonzero(d == 1).tolist(), np.flatnonzero(d == -1).tolist(), strict=True))


def _gap_cuts(
    prof: FloatArray, c0: float, c1: float, n_bins: int, prm: PlatformParams
) -> tuple[list[float], float]:
    """The planks' edges across the deck, ``[c0, lo1, hi1, ..., c1]``, and the widest gap.

    ``prof`` holds the points' coordinates across the planks, between ``c0`` and ``c1``; a gap
    is a run of empty bins, inside the deck, not too wide, with well-sampled bins either side.
    """
    bin_size = prm.plank_bin
    k = np.clip(((prof - c0) / bin_size).astype(np.int64), 0, n_bins - 1)
    counts = np.bincount(k, minlength=n_bins)
    typical = float(np.median(counts[counts > 0]))
    cuts: list[float] = [c0]
    widths: list[float] = []
    edge, rim_n = prm.gap_edge, prm.rim_bins
    for s, e in _zero_runs(counts):
        lo, hi = c0 + s * bin_size, c0 + e * bin_size
        if e - s < prm.min_gap_bins or lo - c0 < edge or c1 - hi < edge or hi - lo > prm.max_gap:
            continue
        rim = np.r_[counts[max(0, s - rim_n) : s], counts[e : e + rim_n]]
        if rim.mean() < prm.rim_share * typical:  # a ragged edge: sparse sampling, not a gap
            continue
        widths.append(hi - lo)
        cuts.extend([lo, hi])
    cuts.append(c1)
    return cuts, max(widths, default=0.0)


def _planks(
    axes: _DeckAxes,
    extent: tuple[float, float, float, float],
    a: FloatArray,
    b: FloatArray,
    *,
    top: float,
    thickness: float,
    sigma: float,
    prm: PlatformParams,
) -> tuple[tuple[Board, ...], float | None]:
    """The planks of a deck and its widest gap (``((), None)`` where the gaps cannot be seen).

    ``extent`` = (a0, a1, b0, b1) is the deck's rectangle along ``axes.u`` and ``axes.v``;
    ``a``, ``b`` the coordinates along them of the better-sampled face's points (the planks run
    along the rectangle's longer side); ``sigma`` the face's noise, metres.
    """
    a0, a1, b0, b1 = extent
    long_is_u = (a1 - a0) >= (b1 - b0)
    across, c0, c1 = (b, b0, b1) if long_is_u else (a, a0, a1)
    n_bins = int(np.ceil((c1 - c0) / prm.plank_bin))
    if not (
        n_bins > 0 and len(across) / n_bins >= prm.min_bin_points and sigma < prm.gap_max_sigma
    ):
        return (), None
    cuts, max_gap = _gap_cuts(across, c0, c1, n_bins, prm)
    spans = zip(cuts[0::2], cuts[1::2], strict=True)
    planks = tuple(
        Board(
            axes.rect(top, a0, a1, lo, hi) if long_is_u else axes.rect(top, lo, hi, b0, b1),
            thickness,
        )
        for lo, hi in spans
    )
    return planks, max_gap
