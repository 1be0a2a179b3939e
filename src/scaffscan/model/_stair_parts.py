"""The standard parts of a stair flight: stringer section, tread thickness, where they lie.

A :class:`~scaffscan.model.Stair` is a footprint with a number of steps; its solid parts (two
stringers along the long sides, one tread per step) follow from it. The scaffold mesher, the
generator and the drawing renderer place them the same way.
"""

from __future__ import annotations

import numpy as np

from scaffscan.model._component import Stair
from scaffscan.typing import FloatArray

__all__ = ["STRINGER_SECTION", "TREAD_THICKNESS", "stair_stringers", "stair_treads"]

TREAD_THICKNESS = 0.04
"""Thickness of a tread, metres."""
STRINGER_SECTION = (0.04, 0.2)
"""Stringer width (across the flight) and depth (in the flight's vertical plane), metres."""


def stair_treads(stair: Stair) -> FloatArray:
    """Centres of the top faces of a flight's treads, shape (n_steps, 3), metres.

    Tread ``k`` (1-based, from the foot) lies ``k * going`` from the foot edge along the walking
    direction and ``k * rise`` above the foot, midway across the footprint. Computed from the
    shape, so it follows the model through rigid transforms.

    Examples
    --------
    >>> s = Stair([[0, 0, 0], [0, 1, 0], [1, 1, 0.6], [1, 0, 0.6]], n_steps=2, rise=0.2, going=1/3)
    >>> stair_treads(s).round(3).tolist()
    [[0.333, 0.5, 0.2], [0.667, 0.5, 0.4]]
    """
    c = stair.corners
    foot = (c[0] + c[1]) / 2
    k = np.arange(1, stair.n_steps + 1, dtype=np.float64)[:, None]
    up = np.array([0.0, 0.0, 1.0])
    return np.asarray(foot + k * stair.going * stair.direction + k * stair.rise * up)


def stair_stringers(stair: Stair, *, width: float = STRINGER_SECTION[0]) -> FloatArray:
    """Centre lines of a flight's two stringers, shape (2, 2, 3): ``[side][foot, head]``, metres.

    They run along the footprint's long sides, ``width / 2`` inside them, from the foot edge to
    the head edge through the treads' nosing line (the straight line from the foot to the head).

    Examples
    --------
    >>> s = Stair([[0, 0, 0], [0, 1, 0], [1, 1, 0.6], [1, 0, 0.6]], n_steps=2, rise=0.2, going=1/3)
    >>> stair_stringers(s, width=0.04)[:, 0].round(3).tolist()
    [[0.0, 0.02, 0.0], [0.0, 0.98, 0.0]]
    """
    c = stair.corners
    across = c[1] - c[0]
    across = across / np.linalg.norm(across) * (width / 2)
    return np.asarray(np.stack([[c[0] + across, c[3] + across], [c[1] - across, c[2] - across]]))
