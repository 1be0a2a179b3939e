"""Orthonormal frames about directions."""

from __future__ import annotations

import numpy as np

from scaffscan.typing import ArrayLike, FloatArray

__all__ = ["perpendicular_frame"]


def perpendicular_frame(directions: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Two unit vectors (m, 3) completing each unit direction (m, 3) to an orthonormal frame
    (``u = d x ref``, ``v = d x u``; ``ref`` the z axis, or the x axis for a direction within
    about 26° of vertical).

    Examples
    --------
    >>> u, v = perpendicular_frame([[1.0, 0.0, 0.0]])
    >>> u.tolist(), v.tolist()
    ([[0.0, -1.0, 0.0]], [[0.0, 0.0, -1.0]])
    """
    d = np.asarray(directions, dtype=np.float64).reshape(-1, 3)
    ref = np.where(np.abs(d[:, 2:3]) < 0.9, [[0.0, 0.0, 1.0]], [[1.0, 0.0, 0.0]])
    u = np.cross(d, ref)
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    v = np.cross(d, u)
    return u, v
