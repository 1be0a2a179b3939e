"""The façade's direction: the normal of the building wall (the dominant vertical plane), refined
by a line fit of its face, else the dominant horizontal direction of the ledgers."""

from __future__ import annotations

import numpy as np

from scaffscan.detect._features import Features
from scaffscan.detect._level_geometry import _yaw_matrix
from scaffscan.detect._level_params import LevelParams
from scaffscan.typing import BoolArray, FloatArray

__all__ = ["Face", "_facade_yaw", "_other_faces", "_refine_wall"]

Face = tuple[FloatArray, float]
"""A building face other than the wall in plan: its outward normal ``n`` (2,) and offset
``d``; the building is where ``n . xy < d``."""


def _angle_peak(ang: FloatArray, prm: LevelParams) -> float:
    """Centre of the fullest 3-bin window of the histogram of plan angles ``ang`` in [0, pi)."""
    hist, edges = np.histogram(ang, bins=prm.yaw_bins, range=(0, np.pi))
    sm = hist + np.roll(hist, 1) + np.roll(hist, -1)
    peak: float = edges[np.argmax(sm)] + 0.5 * (edges[1] - edges[0])
    return peak


def _wall_normal(
    p: FloatArray, normal: FloatArray, vert: BoolArray, prm: LevelParams, voxel: float
) -> tuple[float, float] | None:
    """The plan angle (radians) of the wall's normal, pointing away from it, and the face's
    offset along it (metres); ``None``: no wall.

    The normal is the peak direction of the vertical planes' normals; the wall is the large
    plane (many points at one offset) along it; the normal points to the side holding more
    points within ``prm.face_probe`` of the face along its seen extent (the run standing in
    front of it), else to the side most points off the wall lie on.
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
    if on.sum() < max(prm.min_face(voxel), prm.min_wall_share * len(t)):
        return None
    tt = p[:, :2] @ n2 - w
    # the side the run stands on: the more points within face_probe of the face, along its
    # seen extent (behind it the building is opaque; a U's other faces and runs, off the
    # extent, stand on the building's side of a side face's plane)
    along = p[vert, :2][close][on] @ np.array([-n2[1], n2[0]])
    lo, hi = np.percentile(along, [2.0, 98.0])
    s_all = p[:, :2] @ np.array([-n2[1], n2[0]])
    near = (s_all >= lo) & (s_all <= hi) & (np.abs(tt) > prm.wall_band)
    near &= np.abs(tt) < prm.face_probe
    front, back = int((near & (tt > 0)).sum()), int((near & (tt < 0)).sum())
    if front + back >= prm.min_points and front != back:
        flip = back > front
    else:  # the wall's own points say nothing of its side
        off = tt[np.abs(tt) > prm.wall_band]
        flip = bool(np.median(off if len(off) >= prm.min_points else tt) < 0)
    if flip:
        n2, w = -n2, -w
    return float(np.arctan2(n2[1], n2[0])), float(w)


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
    p: FloatArray,
    normal: FloatArray,
    direction: FloatArray,
    f: Features,
    prm: LevelParams,
    voxel: float,
) -> tuple[float, float | None]:
    """Yaw (radians) that turns the façade onto +x, and the wall's y after it (None: no wall);
    ``p`` is the frame sample on ``voxel`` cubes."""
    upright = np.abs(normal[:, 2]) < np.sin(np.radians(prm.near_deg))
    vert = (f.planarity > prm.min_planarity) & upright
    found = _wall_normal(p, normal, vert, prm, voxel) if vert.sum() >= prm.min_wall_points else None
    theta = _ledger_normal(f, direction, prm) if found is None else found[0]
    # rotate so that the wall normal theta lands on +y
    yaw = np.pi / 2 - theta
    wall_y: float | None = None
    if found is not None:
        r = _yaw_matrix(yaw)
        wall_y = float(_wall_offset(p @ r.T, (normal @ r.T), vert, prm, near=found[1]))
    return yaw, wall_y


def _wall_offset(
    p: FloatArray,
    normal: FloatArray,
    vert: BoolArray,
    prm: LevelParams,
    *,
    near: float | None = None,
) -> float:
    """y of the wall's face once the wall normal is +y: the largest y-facing plane (within
    ``prm.wall_band`` of ``near``, the face whose side was told, where given: a building's
    parallel faces, its front and back, are as large)."""
    sel = vert & (np.abs(normal[:, 1]) > np.cos(np.radians(prm.wall_angle_deg)))
    if near is not None and (sel & (np.abs(p[:, 1] - near) < prm.wall_band)).any():
        sel &= np.abs(p[:, 1] - near) < prm.wall_band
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


def _other_faces(p: FloatArray, normal: FloatArray, prm: LevelParams, voxel: float) -> list[Face]:
    """The building's faces other than the wall, in the local frame (the wall at y = 0, the
    building at y < 0): ``p`` (n, 3) the frame sample on ``voxel`` cubes, ``normal`` (n, 3)
    its normals.

    A building seen round its corners (an L, a U) has a face per side; each is a large vertical
    plane (``prm.min_wall_face`` points at one offset along a peak direction of the vertical
    planes' normals) whose points lie mostly behind the wall's plane, either across the wall
    (``prm.face_cross_deg`` or more from its normal) with the wall's face on one side of it
    (``prm.face_side_share``): a side face, the building on the wall's side; or parallel to the
    wall and at least ``prm.face_behind`` behind it: the far face, the building between. A sheet
    or a fence in front of the wall is neither.
    """
    vert = (np.abs(normal[:, 2]) < np.sin(np.radians(prm.near_deg))) & (
        np.linalg.norm(normal[:, :2], axis=1) > 0
    )
    q, nq = p[vert, :2], normal[vert, :2]
    if len(q) < prm.min_wall_points:
        return []
    cos_wall = np.cos(np.radians(prm.wall_angle_deg))
    on_wall = (np.abs(q[:, 1]) < prm.wall_band) & (np.abs(nq[:, 1]) > cos_wall)
    if on_wall.sum() < prm.min_points:
        return []
    wall_x = q[on_wall, 0]
    ang = np.mod(np.arctan2(nq[:, 1], nq[:, 0]), np.pi)
    hist, edges = np.histogram(ang, bins=prm.yaw_bins, range=(0, np.pi))
    sm = hist + np.roll(hist, 1) + np.roll(hist, -1)
    centres = edges[:-1] + 0.5 * (edges[1] - edges[0])
    faces: list[Face] = []
    least = prm.min_face(voxel)
    for j in np.flatnonzero(sm >= least):
        if sm[j] < sm[j - 1] or sm[j] < sm[(j + 1) % len(sm)]:
            continue  # not a peak
        d = np.angle(np.exp(2j * (ang - centres[j]))) / 2
        close = np.abs(d) < np.radians(prm.wall_angle_deg)
        nrm = centres[j] + float(np.median(d[close]))
        n2 = np.array([np.cos(nrm), np.sin(nrm)])
        t = q[close] @ n2
        h, e = np.histogram(t, bins=max(int(np.ptp(t) / prm.wall_bin), 1))
        for k in np.flatnonzero(h > 0):
            w = 0.5 * (e[k] + e[k + 1])
            on = np.abs(t - w) < prm.wall_band
            # one face per plane: the fullest bin within the band of it
            if on.sum() < least or h[k] < h[max(k - 2, 0) : k + 3].max():
                continue
            pts = q[close][on]
            if np.median(pts[:, 1]) > -prm.wall_band:
                continue  # the wall itself, or something in front of its plane
            face = _face_side(n2, w, pts, wall_x, prm)
            if face is not None and not any(_same_face(face, f, prm) for f in faces):
                faces.append(face)
    return faces


def _same_face(a: Face, b: Face, prm: LevelParams) -> bool:
    """Whether two faces are one: normals within ``prm.wall_angle_deg``, offsets within
    ``prm.wall_band``."""
    cos = float(a[0] @ b[0])
    return cos > np.cos(np.radians(prm.wall_angle_deg)) and abs(a[1] - b[1]) < prm.wall_band


def _face_side(
    n2: FloatArray, w: float, pts: FloatArray, wall_x: FloatArray, prm: LevelParams
) -> Face | None:
    """The face ``n2 . xy = w`` (its points ``pts``) with its normal turned out of the
    building, or ``None`` where its side cannot be told (see :func:`_other_faces`)."""
    if abs(n2[1]) < np.cos(np.radians(prm.face_cross_deg)):
        # across the wall: the building is on the side of the wall's face points
        s = wall_x * n2[0] - w  # the wall's face points' side (its y is about 0)
        inside = float(np.mean(s < 0))
        if max(inside, 1 - inside) < prm.face_side_share:
            return None
        out = n2 if inside >= 0.5 else -n2
    else:
        # parallel to the wall: behind it by at least face_behind, the building between
        y_f = float(np.median(pts[:, 1]))
        if y_f > -prm.face_behind:
            return None
        out = -n2 if n2[1] > 0 else n2
    return out, float(np.median(pts @ out))
