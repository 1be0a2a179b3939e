"""The façade's direction: the normal of the building wall (the dominant vertical plane), refined
by a line fit of its face, else the dominant horizontal direction of the ledgers."""

from __future__ import annotations

import numpy as np

from scaffscan.detect._features import Features
from scaffscan.detect._level_geometry import _yaw_matrix
from scaffscan.detect._level_params import LevelParams
from scaffscan.typing import BoolArray, FloatArray

__all__ = ["_facade_yaw", "_refine_wall"]


def _angle_peak(ang: FloatArray, prm: LevelParams) -> float:
    """Centre of the fullest 3-bin window of the histogram of plan angles ``ang`` in [0, pi)."""
    hist, edges = np.histogram(ang, bins=prm.yaw_bins, range=(0, np.pi))
    sm = hist + np.roll(hist, 1) + np.roll(hist, -1)
    peak: float = edges[np.argmax(sm)] + 0.5 * (edges[1] - edges[0])
    return peak


def _wall_normal(
    p: FloatArray, normal: FloatArray, vert: BoolArray, prm: LevelParams
) -> float | None:
    """The plan angle (radians) of the wall's normal, pointing away from it; ``None``: no wall.

    The normal is the peak direction of the vertical planes' normals; the wall is the large
    plane (many points at one offset) along it; the normal points to the side most points off
    the wall lie on.
    """
    ang = np.mod(np.arctan2(normal[vert, 1], normal[vert, 0]), np.pi)
    peak = _angle_peak(ang, prm) % np.pi
    d = np.angle(np.exp(2j * (ang - peak))) / 2
    close = np.abs(d) < np.radians(prm.wall_angle_deg)
    nrm = peak + float(np.median(d[close]))
    n2 = np.array([np.cos(nrm), np.sin(nrm)])
    # the wall: a large plane (many points at one offset along the normal)
    t = p[vert, :2] @ n2
    tc = t[close]
    hist2, e2 = np.histogram(tc, bins=max(int(np.ptp(tc) / prm.wall_bin), 1))
    j = int(np.argmax(hist2))
    w = (e2[j] + e2[j + 1]) / 2
    on = np.abs(tc - w) < prm.wall_band
    if on.sum() < max(prm.min_wall_face, prm.min_wall_share * len(t)):
        return None
    tt = p[:, :2] @ n2 - w
    off = tt[np.abs(tt) > prm.wall_band]  # the wall's own points say nothing of its side
    if np.median(off if len(off) >= prm.min_points else tt) < 0:
        n2, w = -n2, -w
    return float(np.arctan2(n2[1], n2[0]))


def _ledger_normal(f: Features, direction: FloatArray, prm: LevelParams) -> float:
    """Without a wall, the plan angle (radians) across the dominant horizontal linear direction
    (the ledgers), the one nearest the input's +y."""
    flat = np.abs(direction[:, 2]) < np.sin(np.radians(prm.near_deg))
    lin = (f.linearity > prm.min_linearity) & flat
    if lin.sum() >= prm.min_points:
        ang = np.mod(np.arctan2(direction[lin, 1], direction[lin, 0]), np.pi)
        along = _angle_peak(ang, prm)
    else:
        along = 0.0
    # the normal nearest the input's +y
    cands = [along + np.pi / 2, along - np.pi / 2]
    return min(cands, key=lambda a: abs(np.angle(np.exp(1j * (a - np.pi / 2)))))


def _facade_yaw(
    p: FloatArray, normal: FloatArray, direction: FloatArray, f: Features, prm: LevelParams
) -> tuple[float, float | None]:
    """Yaw (radians) that turns the façade onto +x, and the wall's y after it (None: no wall)."""
    upright = np.abs(normal[:, 2]) < np.sin(np.radians(prm.near_deg))
    vert = (f.planarity > prm.min_planarity) & upright
    theta: float | None = None
    if vert.sum() >= prm.min_wall_points:
        theta = _wall_normal(p, normal, vert, prm)
    wall_seen = theta is not None
    if theta is None:
        theta = _ledger_normal(f, direction, prm)
    # rotate so that the wall normal theta lands on +y
    yaw = np.pi / 2 - theta
    wall_y: float | None = None
    if wall_seen:
        r = _yaw_matrix(yaw)
        wall_y = float(_wall_offset(p @ r.T, (normal @ r.T), vert, prm))
    return yaw, wall_y


def _wall_offset(p: FloatArray, normal: FloatArray, vert: BoolArray, prm: LevelParams) -> float:
    """y of the wall's face once the wall normal is +y: the largest y-facing plane."""
    sel = vert & (np.abs(normal[:, 1]) > np.cos(np.radians(prm.wall_angle_deg)))
    y = p[sel, 1]
    hist, e = np.histogram(y, bins=max(int(np.ptp(y) / prm.wall_offset_bin), 1))
    j = int(np.argmax(hist))
    w = (e[j] + e[j + 1]) / 2
    return float(np.median(y[np.abs(y - w) < prm.wall_offset_band]))


def _refine_wall(
    p: FloatArray, wall_y: float, ground: float, prm: LevelParams
) -> tuple[float, float, float]:
    """Yaw correction (radians), face y and noise (m) from a line fit of the wall face in plan.

    ``p`` is the sample with the wall normal near +y; the face is the band of points within a
    few cm (``prm.wall_fit_bands``) of ``wall_y`` and more than ``prm.wall_min_height`` above
    ``ground``.
    """
    dyaw, y0, sigma = 0.0, wall_y, 0.0
    up = p[:, 2] > ground + prm.wall_min_height
    qx, qy = p[:, 0][up], p[:, 1][up]
    for band in prm.wall_fit_bands:
        c, s = np.cos(dyaw), np.sin(dyaw)
        on = np.abs(s * qx + c * qy - y0) < band
        if on.sum() < prm.min_wall_fit_points:
            break
        x, y = qx[on], qy[on]
        x = x - x.mean()
        y = y - y.mean()
        sxx, sxy, syy = x @ x, x @ y, y @ y
        # the direction of the largest spread, along the face
        dyaw = -0.5 * float(np.arctan2(2 * sxy, sxx - syy))
        c, s = np.cos(dyaw), np.sin(dyaw)
        yy = s * qx[on] + c * qy[on]
        y0 = float(np.median(yy))
        sigma = float(1.4826 * np.median(np.abs(yy - y0)))
    return dyaw, y0, sigma
