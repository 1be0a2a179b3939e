"""Station blind spots: the round patch of a deck that a scanner standing on it cannot see.

A terrestrial scanner sees nothing in a cone below its head (about 30° half-angle: a 300°
vertical field of view, as the FARO Focus and the Leica RTC360 have), so a station whose head
stands ``h`` above a deck leaves a disc of radius ``h * tan(30°)`` (0.87 m at 1.5 m) on the deck,
and on the toe-board beside it, without a point from that station. Where no other station sees
the disc, the deck and the toe-board have a round hole that is no gap: what lies there is not
observed, and the scanner standing there is itself evidence of a deck.

The stations come from ``--stations`` (or E57 scan poses), in the detectors' levelled frame; a
station stands on a lift where its head lies ``head_range`` above the lift's level.
"""

from __future__ import annotations

import numpy as np

from scaffscan._validate import as_points
from scaffscan.typing import ArrayLike, BoolArray, FloatArray

__all__ = ["blind_discs", "check_stations", "in_blind"]


def check_stations(stations: ArrayLike | None) -> FloatArray | None:
    """The station heads (k, 3) in metres, or ``None``; anything else raises."""
    if stations is None:
        return None
    return as_points(stations, min_count=1, name="stations")


def blind_discs(
    stations: FloatArray | None,
    level: float,
    *,
    half_angle_deg: float,
    margin: float,
    head_range: tuple[float, float],
) -> FloatArray:
    """The blind discs ``(x, y, r)`` (k, 3) at height ``level`` of the stations standing there.

    A station stands on the level where its head lies between ``head_range[0]`` and
    ``head_range[1]`` metres above it; its disc has radius ``(head - level) * tan(half_angle)``
    plus ``margin`` (the tripod's legs, the beam's width, the sample spacing at the rim).

    Examples
    --------
    >>> d = blind_discs(np.array([[1.0, 0.6, 3.5]]), 2.0, half_angle_deg=30.0, margin=0.0,
    ...                 head_range=(0.8, 2.5))
    >>> np.round(d, 3).tolist()
    [[1.0, 0.6, 0.866]]
    """
    if stations is None or len(stations) == 0:
        return np.zeros((0, 3))
    h = stations[:, 2] - float(level)
    on = (h >= head_range[0]) & (h <= head_range[1])
    r = h[on] * np.tan(np.radians(half_angle_deg)) + margin
    return np.column_stack([stations[on, :2], r])


def in_blind(xy: FloatArray, discs: FloatArray) -> BoolArray:
    """Whether each plan point (n, 2) lies in one of the discs ``(x, y, r)`` (k, 3)."""
    out = np.zeros(len(xy), dtype=bool)
    for x, y, r in discs:
        out |= (xy[:, 0] - x) ** 2 + (xy[:, 1] - y) ** 2 <= r * r
    return out
