"""Least-squares fits of lines, planes and circles; failures are values, not exceptions."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from scaffscan._validate import as_points
from scaffscan.typing import ArrayLike, FloatArray

__all__ = ["Circle2D", "FitFailure", "Line", "Plane", "fit_circle", "fit_line", "fit_plane"]


@dataclass(frozen=True)
class FitFailure:
    """A fit that did not succeed; falsy, with the reason.

    Examples
    --------
    >>> bool(FitFailure("fewer than 2 points"))
    False
    """

    reason: str

    def __bool__(self) -> bool:
        return False


@dataclass(frozen=True, eq=False)
class Line:
    """A 3D line: ``point`` (3,) on it, unit ``direction`` (3,), ``rms`` residual in metres."""

    point: FloatArray
    direction: FloatArray
    rms: float

    def distance(self, points: ArrayLike) -> FloatArray:
        """Perpendicular distances (n,) of points (n, 3) to the line, metres."""
        d = as_points(points) - self.point
        out: FloatArray = np.linalg.norm(d - np.outer(d @ self.direction, self.direction), axis=1)
        return out

    def project(self, points: ArrayLike) -> FloatArray:
        """Signed positions (n,) of the points' projections along ``direction`` from ``point``."""
        return (as_points(points) - self.point) @ self.direction


@dataclass(frozen=True, eq=False)
class Plane:
    """``normal · p = offset``, unit ``normal`` (3,) with non-negative z where possible."""

    normal: FloatArray
    offset: float
    rms: float

    def distance(self, points: ArrayLike) -> FloatArray:
        """Signed distances (n,) of points (n, 3) to the plane, metres."""
        return as_points(points) @ self.normal - self.offset

    @property
    def tilt_deg(self) -> float:
        """Angle between the normal and +z, degrees."""
        return float(np.degrees(np.arccos(np.clip(abs(self.normal[2]), 0.0, 1.0))))


@dataclass(frozen=True, eq=False)
class Circle2D:
    """A circle in a plane: ``centre`` (2,), ``radius`` and ``rms`` residual, metres."""

    centre: FloatArray
    radius: float
    rms: float


def fit_line(points: ArrayLike) -> Line | FitFailure:
    """Total-least-squares line through points of shape (n, 3), n >= 2.

    Examples
    --------
    >>> line = fit_line([[0, 0, 0], [0, 0, 1], [0, 0, 2]])
    >>> abs(line.direction).round(6).tolist(), round(line.rms, 9)
    ([0.0, 0.0, 1.0], 0.0)
    """
    p = as_points(points)
    if len(p) < 2:
        return FitFailure(f"a line needs at least 2 points; got {len(p)}")
    c = p.mean(axis=0)
    _, s, vt = np.linalg.svd(p - c, full_matrices=False)
    if s[0] <= 1e-12:
        return FitFailure("all points coincide")
    rms = float(np.sqrt((s[1:] ** 2).sum() / len(p)))
    return Line(point=c, direction=vt[0], rms=rms)


def fit_plane(points: ArrayLike) -> Plane | FitFailure:
    """Total-least-squares plane through points of shape (n, 3), n >= 3, not collinear."""
    p = as_points(points)
    if len(p) < 3:
        return FitFailure(f"a plane needs at least 3 points; got {len(p)}")
    c = p.mean(axis=0)
    _, s, vt = np.linalg.svd(p - c, full_matrices=False)
    if s[1] <= 1e-9 * max(s[0], 1e-300):
        return FitFailure("points are collinear or coincide")
    n = vt[2]
    if n[2] < 0 or (n[2] == 0 and (n[1] < 0 or (n[1] == 0 and n[0] < 0))):
        n = -n
    return Plane(normal=n, offset=float(n @ c), rms=float(s[2] / np.sqrt(len(p))))


_COLLINEAR = 1e-9
"""Points whose smaller principal spread is below this fraction of the larger are collinear
(unitless; far below any arc a scanner sees: a 48 mm tube's 10° arc spreads 1e-2)."""


def fit_circle(points: ArrayLike) -> Circle2D | FitFailure:
    """Algebraic (Kasa) circle fit refined by Gauss-Newton, points (n, 2), n >= 3.

    Works on arcs: a scanner sees a tube from one side only.

    Examples
    --------
    >>> t = np.linspace(0, np.pi / 2, 20)
    >>> c = fit_circle(np.c_[3 + 0.024 * np.cos(t), -1 + 0.024 * np.sin(t)])
    >>> c.centre.round(6).tolist(), round(c.radius, 6)
    ([3.0, -1.0], 0.024)
    """
    p = as_points(points, dim=2)
    if len(p) < 3:
        return FitFailure(f"a circle needs at least 3 points; got {len(p)}")
    mu = p.mean(axis=0)
    q = p - mu
    scale = float(np.abs(q).max())
    if scale == 0.0:
        return FitFailure("all points coincide")
    q = q / scale
    spread = np.linalg.svd(q, compute_uv=False)
    if spread[-1] <= _COLLINEAR * spread[0]:
        # the least-squares circle of collinear points depends on the LAPACK build: refuse it
        return FitFailure("points are collinear")
    a = np.c_[q, np.ones(len(q))]
    b = (q**2).sum(axis=1)
    sol, *_ = np.linalg.lstsq(a, b, rcond=None)
    cx, cy = sol[0] / 2, sol[1] / 2
    r2 = sol[2] + cx * cx + cy * cy
    if not np.isfinite(r2) or r2 <= 0:
        return FitFailure("points are collinear")
    cen = np.array([cx, cy])
    r = float(np.sqrt(r2))
    for _ in range(20):  # geometric refinement
        d = q - cen
        dist = np.linalg.norm(d, axis=1)
        if (dist == 0).any():
            break
        j = np.c_[-d / dist[:, None], -np.ones(len(q))]
        res = dist - r
        step, *_ = np.linalg.lstsq(j, -res, rcond=None)
        cen = cen + step[:2]
        r = r + float(step[2])
        if np.abs(step).max() < 1e-12:
            break
    if not (np.isfinite(cen).all() and np.isfinite(r)) or r <= 0 or r > 1e6:
        return FitFailure("points are collinear")
    res = np.linalg.norm(q - cen, axis=1) - r
    return Circle2D(
        centre=cen * scale + mu,
        radius=r * scale,
        rms=float(np.sqrt(np.mean(res**2)) * scale),
    )
