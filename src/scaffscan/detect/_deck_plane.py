"""The plane of a deck: MSAC over random point triples, refined by least squares, with a tilt
that must hold in both halves of the inliers (a tilted plane fused from flat pieces at two
heights is refused)."""

from __future__ import annotations

import numpy as np

from scaffscan.detect._platform_params import PlatformParams
from scaffscan.typing import FloatArray

__all__ = ["_msac"]


def _msac(
    p: FloatArray, thr: float, min_nz: float, rng: np.random.Generator, prm: PlatformParams
) -> FloatArray | None:
    """MSAC plane through points (m, 3): ``[nx, ny, nz, d]`` with ``n · p = d``, ``nz >= min_nz``.

    A tilted plane (over ``prm.flat_tilt_deg``, 2°) must be tilted in both halves of its
    inliers (split across the tilt): otherwise it is fused from flat pieces at different heights
    (a ledger's top and a stair tread) and the best plane within that of horizontal is returned
    instead.
    """
    cos_flat = float(np.cos(np.radians(prm.flat_tilt_deg)))
    plane = _msac_once(p, thr, min_nz, rng, prm)
    if plane is None or plane[2] >= cos_flat or _tilt_holds(p, plane, thr, prm):
        return plane
    return _msac_once(p, thr, max(min_nz, cos_flat), rng, prm)


def _tilt_holds(p: FloatArray, plane: FloatArray, thr: float, prm: PlatformParams) -> bool:
    """Whether both halves of the inliers, split across the tilt, are planes tilted alike."""
    n = plane[:3]
    q = p[np.abs(p @ n - plane[3]) < thr]
    h = np.array([n[0], n[1], 0.0])
    h /= np.linalg.norm(h)
    s = q @ h
    tilt = float(np.degrees(np.arccos(np.clip(n[2], -1.0, 1.0))))
    for half in (s < np.median(s), s >= np.median(s)):
        r = q[half]
        if len(r) < prm.min_half_points:
            return False
        _, sv, vt = np.linalg.svd(r - r.mean(axis=0), full_matrices=False)
        if sv[1] / np.sqrt(len(r)) < prm.min_half_spread:  # a line: a tube's top, no plane
            return False
        m = vt[2] * (1.0 if vt[2, 2] >= 0 else -1.0)
        limit = max(prm.half_angle_deg, prm.half_angle_share * tilt)
        if np.degrees(np.arccos(np.clip(m @ n, -1.0, 1.0))) > limit:
            return False
    return True


def _msac_once(
    p: FloatArray, thr: float, min_nz: float, rng: np.random.Generator, prm: PlatformParams
) -> FloatArray | None:
    """One MSAC run: the best of ``prm.msac_trials`` triples, refined on its inliers."""
    m = len(p)
    if m < 3:
        return None
    n_sub = prm.msac_sample
    sub = p if m <= n_sub else p[rng.choice(m, n_sub, replace=False)]
    idx = rng.integers(0, len(sub), size=(prm.msac_trials, 3))
    a, b, c = sub[idx[:, 0]], sub[idx[:, 1]], sub[idx[:, 2]]
    n = np.cross(b - a, c - a)
    norm = np.linalg.norm(n, axis=1)
    ok = norm > 1e-6
    n = n / np.where(ok, norm, 1.0)[:, None]
    n = n * np.where(n[:, 2:3] < 0, -1.0, 1.0)
    ok &= n[:, 2] >= min_nz
    if not ok.any():
        return None
    n, a = n[ok], a[ok]
    off = (n * a).sum(axis=1)
    d = np.abs(sub @ n.T - off)
    cost = (np.minimum(d, thr) ** 2).sum(axis=0)
    best = int(np.argmin(cost))
    plane = np.array([*n[best], off[best]])
    return _refine_plane(p, plane, thr, min_nz, prm.msac_refits)


def _refine_plane(
    p: FloatArray, plane: FloatArray, thr: float, min_nz: float, n_refits: int
) -> FloatArray | None:
    """Least-squares refinement of ``plane`` on its inliers, ``n_refits`` times."""
    for _ in range(n_refits):
        inl = np.abs(p @ plane[:3] - plane[3]) < thr
        if inl.sum() < 3:
            return None
        q = p[inl]
        cen = q.mean(axis=0)
        _, s, vt = np.linalg.svd(q - cen, full_matrices=False)
        if s[1] < 1e-9:
            return None
        nn = vt[2] * (1.0 if vt[2, 2] >= 0 else -1.0)
        if nn[2] < min_nz:
            return None
        plane = np.array([*nn, nn @ cen])
    return plane
