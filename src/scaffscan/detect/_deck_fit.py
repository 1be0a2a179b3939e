"""One deck from the points of one search cell: its plane, its faces, its rectangle, its planks.

An MSAC plane is fitted (tilted planes allowed, so a deck tilted by a loose plank bearer is
reported with its tilt), first tight, widened where the points are noisier; a second parallel
face 1.5–10 cm away is looked for (the plank top against its underside gives the thickness);
the main run of the points along both axes keeps the deck and rejects tube tops; the rectangle
is aligned with the bay (or the minimum-area rectangle of the points without one); the planks
come from the gaps in the point profile across them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from scaffscan.detect._deck_outline import _DeckAxes, _main_run, _min_rect
from scaffscan.detect._deck_plane import _msac
from scaffscan.detect._planks import _planks
from scaffscan.detect._platform_params import PlatformParams
from scaffscan.model import Board
from scaffscan.typing import BoolArray, FloatArray, IntArray

__all__ = ["_Deck", "_fit_deck"]


@dataclass(frozen=True)
class _Deck:
    board: Board
    n_points: int
    tilt_deg: float
    faces: str
    rms: float
    max_gap: float | None
    points: FloatArray


@dataclass(frozen=True)
class _Faces:
    """The points on a deck's faces: ``q`` (k, 3), their offsets ``qd`` from the plane, their
    face ``qf`` (index into ``offsets``, the faces' offsets: ``[0.0]`` or ``[0.0, other]``)."""

    q: FloatArray
    qd: FloatArray
    qf: IntArray
    offsets: list[float]


def _noise(d: FloatArray, band: float, fallback: float | None = None) -> float:
    """Robust noise (MAD sigma, metres) of the offsets ``d`` within ``band`` of the plane."""
    near = np.abs(d) < band
    if fallback is not None and not near.any():
        return fallback
    return 1.4826 * float(np.median(np.abs(d[near])))


def _fit_plane(
    p: FloatArray, thr: float, min_nz: float, rng: np.random.Generator, prm: PlatformParams
) -> tuple[FloatArray, FloatArray, float] | None:
    """The deck's plane, the points' offsets (m,) from it and their noise; ``None``: no plane.

    A tight fit first (one face of the planks), widened where the points are noisier.
    """
    tight = min(thr, prm.tight_threshold)
    plane = _msac(p, tight, min_nz, rng, prm)
    if plane is None:
        plane = _msac(p, thr, min_nz, rng, prm)
    if plane is None:
        return None
    d = p @ plane[:3] - plane[3]
    sigma = _noise(d, prm.noise_band * tight, fallback=tight)
    if sigma > prm.wide_share * tight and thr > tight:
        wide = _msac(p, float(np.clip(prm.wide_sigmas * sigma, tight, thr)), min_nz, rng, prm)
        if wide is not None:
            plane = wide
            d = p @ plane[:3] - plane[3]
            sigma = _noise(d, prm.noise_band * float(np.clip(prm.wide_sigmas * sigma, tight, thr)))
    return plane, d, sigma


def _second_face(
    d: FloatArray,
    uv: FloatArray,
    near: BoolArray,
    thr: float,
    n_main: int,
    sigma: float,
    prm: PlatformParams,
) -> float | None:
    """Offset of a second face parallel to the main one, 1.5 to 10 cm away, or ``None``."""
    step = prm.face_bin
    k = np.round(d[near] / step).astype(np.int64)
    if len(k) == 0:
        return None
    vals, counts = np.unique(k, return_counts=True)
    gap = max(prm.min_face_gap, prm.face_gap_tols * thr, prm.face_gap_sigmas * sigma)
    far = np.abs(vals) * step >= gap
    if not far.any():
        return None
    j = int(np.argmax(np.where(far, counts, 0)))
    peak = vals[j] * step
    sel = near & (np.abs(d - peak) < thr)
    if sel.sum() < max(prm.min_face_points, prm.min_face_share * n_main):
        return None
    # it must spread over the deck, not lie along a strip (the top of a ledger beside it)
    main = near & (np.abs(d) < thr)
    for axis in (uv[:, 0], uv[:, 1]):
        lo, hi = np.percentile(axis[main], [5, 95])
        lo2, hi2 = np.percentile(axis[sel], [5, 95])
        if hi2 - lo2 < min(prm.min_face_spread, prm.face_spread_share * (hi - lo)):
            return None
    return float(np.median(d[sel]))


def _faces(
    p: FloatArray,
    nrm: FloatArray,
    n: FloatArray,
    d: FloatArray,
    *,
    t: float,
    sigma: float,
    prm: PlatformParams,
) -> _Faces:
    """The points within ``t`` of the plane (normal ``n``, offsets ``d``) or of a second face."""
    inl = np.abs(d) < t
    aligned = np.abs(nrm @ n) > np.cos(np.radians(prm.face_align_deg))
    e1 = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = e1 - (e1 @ n) * n
    e1 /= np.linalg.norm(e1)
    uv = np.stack([p @ e1, p @ np.cross(n, e1)], axis=1)
    near = aligned & (np.abs(d) < prm.face_window)
    other = _second_face(d, uv, near, t, int(inl.sum()), sigma, prm)
    faces = [0.0] if other is None else [0.0, other]
    face_of = np.full(len(p), -1)
    for i, f in enumerate(faces):
        face_of[(np.abs(d - f) < t) & (face_of < 0)] = i
    sel = face_of >= 0
    return _Faces(p[sel], d[sel], face_of[sel], faces)


def _outline(
    fc: _Faces, n: FloatArray, axis_u: FloatArray | None, max_hole: float, prm: PlatformParams
) -> tuple[_DeckAxes, BoolArray, FloatArray, FloatArray] | None:
    """The rectangle's axes, the face points in the deck's main run and their coordinates
    ``a``, ``b`` along the axes; ``None`` where fewer than 3 points are left."""
    if axis_u is None:
        d2 = _min_rect(fc.q[:, :2])
        axis_u = np.array([d2[0], d2[1], 0.0])
    u = axis_u - (axis_u @ n) * n
    u = u / np.linalg.norm(u)
    v = np.cross(n, u)
    a, b = fc.q @ u, fc.q @ v
    run = {
        "bin_size": prm.run_bin,
        "max_hole": max_hole,
        "split_hole": prm.max_hole,
        "min_share": prm.min_run_share,
    }
    keep = _main_run(a, **run)
    keep[keep] &= _main_run(b[keep], **run)
    if keep.sum() < 3:
        return None
    return _DeckAxes(n, u, v), keep, a[keep], b[keep]


def _fit_deck(
    p: FloatArray,
    nrm: FloatArray,
    *,
    axis_u: FloatArray | None,
    level: float | None,
    thr: float,
    min_nz: float,
    nominal_thickness: float,
    max_hole: float,
    rng: np.random.Generator,
    prm: PlatformParams,
) -> _Deck | None:
    """The deck in points ``p`` (m, 3) with normals ``nrm`` (m, 3); ``None`` if no plane.

    ``axis_u`` is the plan direction the rectangle is aligned with (the minimum-area rectangle's
    long side where ``None``); ``level`` the deck level expected (the top face), which tells an
    underside seen alone from a top face.
    """
    fit = _fit_plane(p, thr, min_nz, rng, prm)
    if fit is None:
        return None
    plane, d, sigma = fit
    n, off = plane[:3], float(plane[3])
    t = float(np.clip(prm.inlier_sigmas * sigma, prm.min_inlier, thr))
    fc = _faces(p, nrm, n, d, t=t, sigma=sigma, prm=prm)
    outline = _outline(fc, n, axis_u, max_hole, prm)
    if outline is None:
        return None
    axes, keep, a, b = outline
    q, qd, qf, faces = fc.q[keep], fc.qd[keep], fc.qf[keep], fc.offsets
    a0, a1, b0, b1 = float(a.min()), float(a.max()), float(b.min()), float(b.max())
    if a1 - a0 < 1e-3 or b1 - b0 < 1e-3:
        return None

    top = off + max(faces)
    thickness = abs(faces[-1] - faces[0]) if len(faces) == 2 else nominal_thickness
    label = "both" if len(faces) == 2 else "top"
    corners = axes.rect(top, a0, a1, b0, b1)
    underside = level is not None and level - corners[:, 2].max() > prm.underside_share * thickness
    if len(faces) == 1 and underside:
        top += thickness  # only the underside is seen
        corners = axes.rect(top, a0, a1, b0, b1)
        label = "bottom"

    # planks: gaps in the profile across them, on the better-sampled face
    face = int(np.argmax(np.bincount(qf, minlength=len(faces))))
    on = qf == face
    planks, max_gap = _planks(
        axes, (a0, a1, b0, b1), a[on], b[on], top=top, thickness=thickness, sigma=sigma, prm=prm
    )
    res = qd - np.asarray(faces)[qf]
    return _Deck(
        board=Board(corners, thickness, planks=planks),
        n_points=len(q),
        tilt_deg=float(np.degrees(np.arccos(np.clip(n[2], -1.0, 1.0)))),
        faces=label,
        rms=float(np.sqrt(np.mean(res**2))),
        max_gap=max_gap,
        points=q,
    )
