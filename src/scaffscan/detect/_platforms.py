"""Platforms (decks) from near-horizontal planar points: one per bay and lift, with its planks.

Method (after the design-compliance study, §3.2.2, extended): points whose normals are within
``max_tilt_deg + 10°`` of the vertical are kept; with bays, each bay's footprint (inset clear of
the ledgers and transoms) and each lift's level give a search cell, without them a Z histogram
(10 cm bins) of those points gives candidate levels and DBSCAN in plan separates the platforms at
one level. In each cell an MSAC plane is fitted (tilted planes allowed, so a deck tilted by a
loose plank bearer is reported with its tilt), a second parallel face 1.5–10 cm away is looked
for (the plank top against its underside gives the thickness), row and column coverage on a
2.5 cm grid keeps the main run of the deck and rejects tube tops (a ledger's top is a strip a few
centimetres wide), and the rectangle is aligned with the bay (or the minimum-area rectangle of
the convex hull without bays). Gaps between planks come from the point profile across the deck.
A bay's deck is reported once: where two of its lifts are closer than their search windows (a
level taken from a deck edge), the planks found from both are one platform, at the lift whose
level they lie nearest.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from scaffscan._validate import as_points, check_positive, check_range
from scaffscan.cloud import PointCloud
from scaffscan.errors import InvalidInputError
from scaffscan.model import Bay, Board, Component, ComponentKind
from scaffscan.typing import BoolArray, FloatArray, IntArray, RngLike

__all__ = ["deck_coverage", "detect_platforms", "fill_lifts"]

NOMINAL_DECK_THICKNESS = 0.05
"""Deck thickness assumed where only one face of the planks is seen, metres."""

_INSET = (0.015, 0.03)
"""How far inside the bay's upright lines the deck search starts, along and across the bay
(clears the tops of the transoms, flush with the deck, and of the ledgers)."""
_ABOVE = 0.08
_BELOW = 0.12
_COVER_BIN = 0.10
_RUN_BIN = 0.025
_MAX_HOLE = 0.25
_MAX_HOLE_BAY = float("inf")
_FREE_MIN_COVERAGE = 0.75
_SAME_DECK = 0.1
"""Decks of one bay whose centres are closer in height than this are one deck, metres."""
_GAP_MAX_SIGMA = 0.008
"""Gaps between planks are looked for only where the face's noise is below this, metres."""


# --------------------------------------------------------------------------- shared helpers
def _estimate_normals(xyz: FloatArray, *, k: int = 10) -> FloatArray:
    """Unit normals (n, 3) of points (n, 3) from the PCA of ``k`` neighbours, +z up."""
    if len(xyz) < 3:
        out = np.zeros((len(xyz), 3))
        out[:, 2] = 1.0
        return out
    from scaffscan.detect._features import point_features

    return np.asarray(point_features(xyz, k=min(k, len(xyz))).normal)


def _check_normals(normals: Any, n: int) -> FloatArray:
    nrm = as_points(normals, name="normals")
    if len(nrm) != n:
        raise InvalidInputError(
            f"normals must have one row per point ({n}); got {len(nrm)}; pass the normals of "
            "this cloud or None to estimate them"
        )
    return nrm


def _normals_for(xyz: FloatArray, normals: FloatArray | None, mask: BoolArray) -> FloatArray:
    """Normals of ``xyz[mask]``: the given ones, or estimated on that subset."""
    if normals is not None:
        return np.asarray(normals[mask])
    return _estimate_normals(xyz[mask])


@dataclass(frozen=True)
class _Frame:
    """A bay's plan frame: ``origin`` (corner 0), unit ``u`` (corners 0 to 1), ``v`` (0 to 3)."""

    origin: FloatArray
    u: FloatArray
    v: FloatArray
    length: float
    width: float

    @classmethod
    def of(cls, bay: Bay) -> _Frame:
        c = bay.corners
        e1 = np.array([*(c[1, :2] - c[0, :2]), 0.0])
        e2 = np.array([*(c[3, :2] - c[0, :2]), 0.0])
        u = e1 / np.linalg.norm(e1)
        v = e2 - (e2 @ u) * u
        v = v / np.linalg.norm(v)
        return cls(np.array([c[0, 0], c[0, 1], 0.0]), u, v, bay.length, float(e2 @ v))

    def local(self, xyz: FloatArray) -> tuple[FloatArray, FloatArray]:
        d = xyz - self.origin
        return d @ self.u, d @ self.v

    def inside(self, xyz: FloatArray, inset: tuple[float, float]) -> BoolArray:
        a, b = self.local(xyz)
        iu, iv = inset
        out: BoolArray = (a > iu) & (a < self.length - iu) & (b > iv) & (b < self.width - iv)
        return out


def _msac(p: FloatArray, thr: float, min_nz: float, rng: np.random.Generator) -> FloatArray | None:
    """MSAC plane through points (m, 3): ``[nx, ny, nz, d]`` with ``n · p = d``, ``nz >= min_nz``.

    A tilted plane (over 2°) must be tilted in both halves of its inliers (split across the
    tilt): otherwise it is fused from flat pieces at different heights (a ledger's top and a
    stair tread) and the best plane within 2° of horizontal is returned instead.
    """
    plane = _msac_once(p, thr, min_nz, rng)
    if plane is None or plane[2] >= _COS_2DEG or _tilt_holds(p, plane, thr):
        return plane
    return _msac_once(p, thr, max(min_nz, _COS_2DEG), rng)


_COS_2DEG = float(np.cos(np.radians(2.0)))


def _tilt_holds(p: FloatArray, plane: FloatArray, thr: float) -> bool:
    n = plane[:3]
    q = p[np.abs(p @ n - plane[3]) < thr]
    h = np.array([n[0], n[1], 0.0])
    h /= np.linalg.norm(h)
    s = q @ h
    tilt = float(np.degrees(np.arccos(np.clip(n[2], -1.0, 1.0))))
    for half in (s < np.median(s), s >= np.median(s)):
        r = q[half]
        if len(r) < 10:
            return False
        _, sv, vt = np.linalg.svd(r - r.mean(axis=0), full_matrices=False)
        if sv[1] / np.sqrt(len(r)) < 0.05:  # a line: a tube's top, no plane
            return False
        m = vt[2] * (1.0 if vt[2, 2] >= 0 else -1.0)
        if np.degrees(np.arccos(np.clip(m @ n, -1.0, 1.0))) > max(2.0, 0.3 * tilt):
            return False
    return True


def _msac_once(
    p: FloatArray, thr: float, min_nz: float, rng: np.random.Generator
) -> FloatArray | None:
    m = len(p)
    if m < 3:
        return None
    sub = p if m <= 2500 else p[rng.choice(m, 2500, replace=False)]
    idx = rng.integers(0, len(sub), size=(300, 3))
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
    for _ in range(3):  # least-squares refinement on the inliers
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


def _main_run(values: FloatArray, *, bin_size: float, max_hole: float) -> BoolArray:
    """Mask of the values in the most populated run of occupied bins (holes up to ``max_hole``).

    With ``max_hole`` infinite, every run holding at least 5 % of the values is kept (and what
    lies between them): isolated strays are dropped, shadows inside a deck are not.
    """
    if len(values) == 0:
        return np.zeros(0, dtype=bool)
    lo = float(values.min())
    k = np.floor((values - lo) / bin_size).astype(np.int64)
    counts = np.bincount(k)
    occ = np.flatnonzero(counts)
    if np.isinf(max_hole):
        gaps = np.diff(occ) * bin_size > _MAX_HOLE + bin_size
        run_id = np.concatenate([[0], np.cumsum(gaps)])
        per_run = np.bincount(run_id, weights=counts[occ])
        big = np.flatnonzero(per_run >= 0.05 * len(values))
        sel = np.isin(run_id, big)
        first, last = occ[sel][[0, -1]]
    else:
        gaps = np.diff(occ) * bin_size > max_hole + bin_size
        run_id = np.concatenate([[0], np.cumsum(gaps)])
        per_run = np.bincount(run_id, weights=counts[occ])
        best = int(np.argmax(per_run))
        first, last = occ[run_id == best][[0, -1]]
    out: BoolArray = (k >= first) & (k <= last)
    return out


def _coverage(
    a: FloatArray, b: FloatArray, extent: tuple[float, float, float, float], *, grow: bool = True
) -> float:
    """Fraction of the rectangle ``extent`` = (a0, a1, b0, b1) covered by points ``(a, b)``.

    On a grid of ``_COVER_BIN`` cells, a cell counts as covered where it or one of its eight
    neighbours holds a point: a sparse but complete scan (scan lines crossing a deck's underside
    a few decimetres apart) covers it, a strip (a tube's top) or a patch (a stair tread) does not.
    """
    a0, a1, b0, b1 = extent
    na = max(1, int(np.ceil((a1 - a0) / _COVER_BIN)))
    nb = max(1, int(np.ceil((b1 - b0) / _COVER_BIN)))
    i = np.floor((a - a0) / _COVER_BIN).astype(np.int64)
    j = np.floor((b - b0) / _COVER_BIN).astype(np.int64)
    ok = (i >= 0) & (i < na) & (j >= 0) & (j < nb)
    occ = np.zeros((na + 2, nb + 2), dtype=bool)
    occ[i[ok] + 1, j[ok] + 1] = True
    grown = occ.copy()
    for di in (-1, 0, 1) if grow else ():
        for dj in (-1, 0, 1):
            grown[1:-1, 1:-1] |= occ[1 + di : na + 1 + di, 1 + dj : nb + 1 + dj]
    return float(grown[1:-1, 1:-1].mean())


def _zero_runs(counts: IntArray) -> list[tuple[int, int]]:
    """``(start, stop)`` of each run of zeros in ``counts``."""
    z = np.concatenate([[0], (counts == 0).astype(np.int8), [0]])
    d = np.diff(z)
    return list(zip(np.flatnonzero(d == 1).tolist(), np.flatnonzero(d == -1).tolist(), strict=True))


def _min_rect(uv: FloatArray) -> FloatArray:
    """Unit direction (2,) of the longer side of the minimum-area rectangle around points (m, 2)."""
    try:
        hull = uv[ConvexHull(uv).vertices]
    except (QhullError, ValueError):
        d = uv - uv.mean(axis=0)
        _, _, vt = np.linalg.svd(d, full_matrices=False)
        return np.asarray(vt[0])
    e = np.roll(hull, -1, axis=0) - hull
    ang = np.arctan2(e[:, 1], e[:, 0]) % (np.pi / 2)
    dirs = np.stack([np.cos(ang), np.sin(ang)], axis=1)
    perp = np.stack([-dirs[:, 1], dirs[:, 0]], axis=1)
    a, b = hull @ dirs.T, hull @ perp.T
    wa, wb = np.ptp(a, axis=0), np.ptp(b, axis=0)
    i = int(np.argmin(wa * wb))
    return np.asarray(dirs[i] if wa[i] >= wb[i] else perp[i])


# --------------------------------------------------------------------------- one deck
@dataclass(frozen=True)
class _Deck:
    board: Board
    n_points: int
    tilt_deg: float
    faces: str
    rms: float
    max_gap: float | None
    points: FloatArray


def _second_face(
    d: FloatArray, uv: FloatArray, near: BoolArray, thr: float, n_main: int, sigma: float
) -> float | None:
    """Offset of a second face parallel to the main one, 1.5 to 10 cm away, or ``None``."""
    k = np.round(d[near] / 0.005).astype(np.int64)
    if len(k) == 0:
        return None
    vals, counts = np.unique(k, return_counts=True)
    far = np.abs(vals) * 0.005 >= max(0.015, 2.0 * thr, 4.0 * sigma)
    if not far.any():
        return None
    j = int(np.argmax(np.where(far, counts, 0)))
    peak = vals[j] * 0.005
    sel = near & (np.abs(d - peak) < thr)
    if sel.sum() < max(15, 0.01 * n_main):
        return None
    # it must spread over the deck, not lie along a strip (the top of a ledger beside it)
    main = near & (np.abs(d) < thr)
    for axis in (uv[:, 0], uv[:, 1]):
        lo, hi = np.percentile(axis[main], [5, 95])
        lo2, hi2 = np.percentile(axis[sel], [5, 95])
        if hi2 - lo2 < min(0.2, 0.4 * (hi - lo)):
            return None
    return float(np.median(d[sel]))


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
) -> _Deck | None:
    """The deck in points ``p`` (m, 3) with normals ``nrm`` (m, 3); ``None`` if no plane.

    ``axis_u`` is the plan direction the rectangle is aligned with (the minimum-area rectangle's
    long side where ``None``); ``level`` the deck level expected (the top face), which tells an
    underside seen alone from a top face.
    """
    # a tight fit first (one face of the planks), widened where the points are noisier
    tight = min(thr, 0.012)
    plane = _msac(p, tight, min_nz, rng)
    if plane is None:
        plane = _msac(p, thr, min_nz, rng)
    if plane is None:
        return None
    d = p @ plane[:3] - plane[3]
    near = np.abs(d) < 3 * tight
    sigma = 1.4826 * float(np.median(np.abs(d[near]))) if near.any() else tight
    if sigma > 0.5 * tight and thr > tight:
        wide = _msac(p, float(np.clip(3 * sigma, tight, thr)), min_nz, rng)
        if wide is not None:
            plane = wide
            d = p @ plane[:3] - plane[3]
            near = np.abs(d) < 3 * float(np.clip(3 * sigma, tight, thr))
            sigma = 1.4826 * float(np.median(np.abs(d[near])))
    n, off = plane[:3], float(plane[3])
    t = float(np.clip(2.5 * sigma, 0.006, thr))
    inl = np.abs(d) < t
    aligned = np.abs(nrm @ n) > np.cos(np.radians(20.0))
    e1 = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = e1 - (e1 @ n) * n
    e1 /= np.linalg.norm(e1)
    uv = np.stack([p @ e1, p @ np.cross(n, e1)], axis=1)
    other = _second_face(d, uv, aligned & (np.abs(d) < 0.11), t, int(inl.sum()), sigma)
    faces = [0.0] if other is None else [0.0, other]
    face_of = np.full(len(p), -1)
    for i, f in enumerate(faces):
        face_of[(np.abs(d - f) < t) & (face_of < 0)] = i
    sel = face_of >= 0
    q, qd, qf = p[sel], d[sel], face_of[sel]

    if axis_u is None:
        d2 = _min_rect(q[:, :2])
        axis_u = np.array([d2[0], d2[1], 0.0])
    u = axis_u - (axis_u @ n) * n
    u = u / np.linalg.norm(u)
    v = np.cross(n, u)
    a, b = q @ u, q @ v
    keep = _main_run(a, bin_size=_RUN_BIN, max_hole=max_hole)
    keep[keep] &= _main_run(b[keep], bin_size=_RUN_BIN, max_hole=max_hole)
    if keep.sum() < 3:
        return None
    q, qd, qf, a, b = q[keep], qd[keep], qf[keep], a[keep], b[keep]
    a0, a1, b0, b1 = float(a.min()), float(a.max()), float(b.min()), float(b.max())
    if a1 - a0 < 1e-3 or b1 - b0 < 1e-3:
        return None

    top = off + max(faces)
    thickness = abs(faces[-1] - faces[0]) if len(faces) == 2 else nominal_thickness
    label = "both" if len(faces) == 2 else "top"

    def rect(t_off: float, lo_a: float, hi_a: float, lo_b: float, hi_b: float) -> FloatArray:
        o = n * t_off
        return np.stack(
            [
                o + lo_a * u + lo_b * v,
                o + hi_a * u + lo_b * v,
                o + hi_a * u + hi_b * v,
                o + lo_a * u + hi_b * v,
            ]
        )

    corners = rect(top, a0, a1, b0, b1)
    if len(faces) == 1 and level is not None and level - corners[:, 2].max() > 0.5 * thickness:
        top += thickness  # only the underside is seen
        corners = rect(top, a0, a1, b0, b1)
        label = "bottom"

    # planks: gaps in the profile across them, on the better-sampled face
    long_is_u = (a1 - a0) >= (b1 - b0)
    across, c0, c1 = (b, b0, b1) if long_is_u else (a, a0, a1)
    face = int(np.argmax(np.bincount(qf, minlength=len(faces))))
    prof = across[qf == face]
    bin_size = 0.002
    n_bins = int(np.ceil((c1 - c0) / bin_size))
    planks: tuple[Board, ...] = ()
    max_gap: float | None = None
    if n_bins > 0 and len(prof) / n_bins >= 4.0 and sigma < _GAP_MAX_SIGMA:
        k = np.clip(((prof - c0) / bin_size).astype(np.int64), 0, n_bins - 1)
        counts = np.bincount(k, minlength=n_bins)
        typical = float(np.median(counts[counts > 0]))
        cuts: list[float] = [c0]
        widths: list[float] = []
        for s, e in _zero_runs(counts):
            lo, hi = c0 + s * bin_size, c0 + e * bin_size
            if e - s < 2 or lo - c0 < 0.05 or c1 - hi < 0.05 or hi - lo > 0.3:
                continue
            rim = np.r_[counts[max(0, s - 5) : s], counts[e : e + 5]]
            if rim.mean() < 0.5 * typical:  # a ragged edge: sparse sampling, not a gap
                continue
            widths.append(hi - lo)
            cuts.extend([lo, hi])
        cuts.append(c1)
        max_gap = max(widths, default=0.0)
        spans = zip(cuts[0::2], cuts[1::2], strict=True)
        planks = tuple(
            Board(rect(top, a0, a1, lo, hi) if long_is_u else rect(top, lo, hi, b0, b1), thickness)
            for lo, hi in spans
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


# --------------------------------------------------------------------------- public
@dataclass(frozen=True)
class _Options:
    min_nz_point: float
    min_nz_plane: float
    thr: float
    nominal_thickness: float
    min_length: float
    min_width: float
    min_coverage: float
    min_points: int


def _options(
    max_tilt_deg: float,
    distance_threshold: float,
    nominal_thickness: float,
    min_length: float,
    min_width: float,
    min_coverage: float,
    min_points: int,
) -> _Options:
    tilt = check_range(max_tilt_deg, name="max_tilt_deg", low=0.0, high=45.0)
    return _Options(
        min_nz_point=float(np.cos(np.radians(tilt + 10.0))),
        min_nz_plane=float(np.cos(np.radians(tilt))),
        thr=check_positive(distance_threshold, name="distance_threshold"),
        nominal_thickness=check_positive(nominal_thickness, name="nominal_thickness"),
        min_length=check_positive(min_length, name="min_length"),
        min_width=check_positive(min_width, name="min_width"),
        min_coverage=check_range(min_coverage, name="min_coverage", low=0.0, high=1.0),
        min_points=int(check_positive(min_points, name="min_points")),
    )


@dataclass(frozen=True)
class _Cell:
    bay: Bay
    lift: int
    level: float
    deck: _Deck | None
    coverage: float


def _bay_cells(
    xyz: FloatArray,
    normals: FloatArray | None,
    bays: Sequence[Bay],
    opt: _Options,
    max_tilt_deg: float,
    rng: np.random.Generator,
) -> list[_Cell]:
    frames = [_Frame.of(b) for b in bays]
    sin_t = float(np.sin(np.radians(max_tilt_deg)))
    windows: list[tuple[int, int, float, float, float]] = []
    cand = np.zeros(len(xyz), dtype=bool)
    inside = []
    for i, (bay, fr) in enumerate(zip(bays, frames, strict=True)):
        ins = fr.inside(xyz, _INSET)
        inside.append(ins)
        drop = min(fr.width, fr.length) * sin_t
        for lf in bay.lifts:
            lo, hi = lf.z - drop - _BELOW, lf.z + _ABOVE
            windows.append((i, lf.lift, lf.z, lo, hi))
            cand |= ins & (xyz[:, 2] > lo) & (xyz[:, 2] < hi)
    idx = np.flatnonzero(cand)
    nrm = _normals_for(xyz, normals, cand)
    horiz = np.abs(nrm[:, 2]) >= opt.min_nz_point
    idx, nrm = idx[horiz], nrm[horiz]
    sub = xyz[idx]
    cells: list[_Cell] = []
    for i, lift, level, lo, hi in windows:
        bay, fr = bays[i], frames[i]
        m = inside[i][idx] & (sub[:, 2] > lo) & (sub[:, 2] < hi)
        deck = None
        cover = 0.0
        if m.sum() >= max(3, opt.min_points):
            deck = _fit_deck(
                sub[m],
                nrm[m],
                axis_u=fr.u,
                level=level,
                thr=opt.thr,
                min_nz=opt.min_nz_plane,
                nominal_thickness=opt.nominal_thickness,
                max_hole=_MAX_HOLE_BAY,
                rng=rng,
            )
        if deck is not None:
            a, b = fr.local(deck.points)
            iu, iv = _INSET
            cover = _coverage(a, b, (iu, fr.length - iu, iv, fr.width - iv))
        cells.append(_Cell(bay, lift, level, deck, cover))
    return cells


def _accept(deck: _Deck | None, cover: float, opt: _Options) -> bool:
    if deck is None:
        return False
    return (
        deck.board.length >= opt.min_length
        and deck.board.width >= opt.min_width
        and deck.n_points >= opt.min_points
        and cover >= opt.min_coverage
    )


def _one_deck_per_surface(cells: list[_Cell]) -> list[_Cell]:
    """The cells whose deck is not one already found in the same bay at another lift.

    Two lifts of a bay closer than their search windows (a level taken from a deck edge or a
    toe-board) find the same planks; the deck is kept once, at the lift whose level it lies
    nearest (then the better covered).
    """

    def key(c: _Cell) -> tuple[float, float]:
        assert c.deck is not None
        return abs(float(c.deck.board.centre[2]) - c.level), -c.coverage

    kept: list[_Cell] = []
    for cell in sorted(cells, key=key):
        assert cell.deck is not None
        z = float(cell.deck.board.centre[2])
        if not any(
            k.bay.id == cell.bay.id
            and k.deck is not None
            and abs(float(k.deck.board.centre[2]) - z) < _SAME_DECK
            for k in kept
        ):
            kept.append(cell)
    return kept


def _component(
    pid: str, deck: _Deck, cover: float, bay: str | None, lift: int | None, wall_y: float | None
) -> Component:
    wall_gap = None
    if wall_y is not None:
        wall_gap = float(deck.board.corners[:, 1].min() - wall_y)
    attrs: dict[str, Any] = {
        "tilt_deg": round(deck.tilt_deg, 4),
        "length": round(deck.board.length, 4),
        "width": round(deck.board.width, 4),
        "thickness": round(deck.board.thickness, 4),
        "thickness_assumed": deck.faces != "both",
        "faces": deck.faces,
        "coverage": round(cover, 4),
        "max_gap": None if deck.max_gap is None else round(deck.max_gap, 4),
        "n_planks": len(deck.board.planks) or None,
        "wall_gap": None if wall_gap is None else round(wall_gap, 4),
        "rms": round(deck.rms, 5),
    }
    confidence = float(np.clip(min(1.0, cover / 0.6) * min(1.0, deck.n_points / 200.0), 0.05, 1.0))
    return Component(
        pid,
        ComponentKind.PLATFORM,
        deck.board,
        n_points=deck.n_points,
        confidence=confidence,
        bay=bay,
        lift=lift,
        attrs=attrs,
    )


def _check_bays(bays: Any) -> tuple[Bay, ...]:
    out = tuple(bays)
    for b in out:
        if not isinstance(b, Bay):
            raise InvalidInputError(f"bays must be Bay objects; got {type(b).__name__}")
    return out


def _check_cloud(cloud: Any) -> FloatArray:
    if not isinstance(cloud, PointCloud):
        raise InvalidInputError(f"cloud must be a PointCloud; got {type(cloud).__name__}")
    return cloud.xyz


def detect_platforms(
    cloud: PointCloud,
    *,
    bays: Sequence[Bay] | None = None,
    normals: Any = None,
    wall_y: float | None = None,
    ground_z: float = 0.0,
    max_tilt_deg: float = 20.0,
    distance_threshold: float = 0.03,
    nominal_thickness: float = NOMINAL_DECK_THICKNESS,
    min_length: float = 0.6,
    min_width: float = 0.3,
    min_coverage: float = 0.5,
    min_points: int = 30,
    min_height: float = 1.0,
    rng: RngLike = 0,
) -> list[Component]:
    """Platforms (decks) in a levelled cloud: one per bay and lift, with planks and tilt.

    Parameters
    ----------
    cloud : PointCloud
        In the local levelled frame (+z up, ground near ``ground_z``), metres.
    bays : sequence of Bay, optional
        Bays with their lifts (deck levels). With them each bay's footprint and each lift's level
        is one search cell and each platform found gets ``bay`` and ``lift``; without them
        levels come from a Z histogram and platforms are separated by DBSCAN in plan (adjacent
        decks at one level, joined over a transom, may then come out as one).
    normals : array_like of shape (n, 3), optional
        Unit normals of ``cloud``; estimated (10-neighbour PCA) on the candidate points if not
        given.
    wall_y : float, optional
        y of the building wall's face (the local frame has the wall parallel to x); gives
        ``attrs["wall_gap"]``.
    ground_z : float
        Ground level; without bays, nothing lower than ``ground_z + min_height`` is a platform.
    max_tilt_deg : float
        Steepest deck reported, degrees (a tilted deck is reported with its tilt).
    distance_threshold : float
        MSAC inlier distance, metres (tightened to 2.5 sigma of the residuals after the fit).
    nominal_thickness : float
        Thickness used where only one face is seen (``attrs["thickness_assumed"]``), metres.
    min_length, min_width : float
        Smallest platform, metres (stair treads and tube tops are narrower).
    min_coverage : float
        Smallest fraction of the bay's deck covered: 10 cm cells with a point in them or next
        to them (so a sparse but complete scan counts; a tread or a tube top does not).
    min_points : int
        Fewest points on a platform.
    min_height : float
        See ``ground_z``.
    rng : seed or Generator
        For the MSAC samples.

    Returns
    -------
    list of Component
        Kind ``platform``, ids ``P1``, ``P2``, ... by lift then along the bay axis; ``Board``
        corners on the top face (a seen underside is moved up by the thickness), ``planks``
        the planks found between gaps (empty where the points are too sparse to see the gaps);
        ``attrs``: ``tilt_deg``, ``length``, ``width``, ``thickness``, ``thickness_assumed``,
        ``faces`` ("top", "bottom", "both"), ``coverage`` (the bay's deck fraction seen),
        ``max_gap`` (widest gap between planks, metres; ``None`` where unresolved),
        ``n_planks``, ``wall_gap`` (inner edge to the wall, metres), ``rms``.

    See Also
    --------
    deck_coverage : the covered fraction of every bay deck, platform found or not.

    Examples
    --------
    >>> from scaffscan.synth import build_site, generate_scaffold, scan_tls
    >>> model = generate_scaffold(n_bays=2, n_lifts=1, stair=False)
    >>> cloud = scan_tls(build_site(model, rng=0), angular_resolution_deg=0.25, rng=0)
    >>> found = detect_platforms(cloud, bays=model.bays)
    >>> [(p.id, p.bay, p.lift) for p in found]
    [('P1', 'B1', 1), ('P2', 'B2', 1)]
    """
    xyz = _check_cloud(cloud)
    nrm = None if normals is None else _check_normals(normals, len(xyz))
    opt = _options(
        max_tilt_deg,
        distance_threshold,
        nominal_thickness,
        min_length,
        min_width,
        min_coverage,
        min_points,
    )
    gen = np.random.default_rng(rng)
    wy = None if wall_y is None else float(wall_y)
    found: list[tuple[tuple[float, ...], _Deck, float, str | None, int | None]] = []
    if bays is not None:
        bays_t = _check_bays(bays)
        cells = [
            cell
            for cell in _bay_cells(xyz, nrm, bays_t, opt, max_tilt_deg, gen)
            if cell.deck is not None and _accept(cell.deck, cell.coverage, opt)
        ]
        for cell in _one_deck_per_surface(cells):
            assert cell.deck is not None
            c = cell.deck.board.centre
            found.append(
                ((cell.lift, c[0], c[1]), cell.deck, cell.coverage, cell.bay.id, cell.lift)
            )
    else:
        for deck, cover in _free_decks(xyz, nrm, opt, float(ground_z) + float(min_height), gen):
            c = deck.board.centre
            found.append(((0, c[2], c[0], c[1]), deck, cover, None, None))
    found.sort(key=lambda f: f[0])
    return [
        _component(f"P{i + 1}", deck, cover, bay, lift, wy)
        for i, (_, deck, cover, bay, lift) in enumerate(found)
    ]


def _free_decks(
    xyz: FloatArray,
    normals: FloatArray | None,
    opt: _Options,
    z_min: float,
    rng: np.random.Generator,
) -> list[tuple[_Deck, float]]:
    """Decks without bays: Z-histogram levels, DBSCAN in plan, one deck per cluster."""
    from dbscan import DBSCAN

    cand = xyz[:, 2] >= z_min
    idx = np.flatnonzero(cand)
    nrm = _normals_for(xyz, normals, cand)
    horiz = np.abs(nrm[:, 2]) >= opt.min_nz_point
    idx, nrm = idx[horiz], nrm[horiz]
    p = xyz[idx]
    if len(p) < opt.min_points:
        return []
    z0 = float(p[:, 2].min())
    k = np.floor((p[:, 2] - z0) / 0.1).astype(np.int64)
    counts = np.bincount(k)
    nz = counts[counts > 0]
    thresh = max(float(opt.min_points), 3.0 * float(np.median(nz)))
    busy = np.flatnonzero(counts >= thresh)
    out: list[tuple[_Deck, float]] = []
    if len(busy) == 0:
        return out
    groups = np.split(busy, np.flatnonzero(np.diff(busy) > 1) + 1)
    for g in groups:
        lo, hi = z0 + g[0] * 0.1 - 0.05, z0 + (g[-1] + 1) * 0.1 + 0.05
        m = (p[:, 2] > lo) & (p[:, 2] < hi)
        pts, nn = p[m], nrm[m]
        labels, _ = DBSCAN(np.ascontiguousarray(pts[:, :2]), eps=0.1, min_samples=5)
        labels = np.asarray(labels)
        for lab in np.unique(labels[labels >= 0]):
            s = labels == lab
            if s.sum() < opt.min_points:
                continue
            deck = _fit_deck(
                pts[s],
                nn[s],
                axis_u=None,
                level=None,
                thr=opt.thr,
                min_nz=opt.min_nz_plane,
                nominal_thickness=opt.nominal_thickness,
                max_hole=_MAX_HOLE,
                rng=rng,
            )
            if deck is None:
                continue
            w = deck.board.corners
            e1 = w[1] - w[0]
            e2 = w[3] - w[0]
            a = (deck.points - w[0]) @ (e1 / np.linalg.norm(e1))
            b = (deck.points - w[0]) @ (e2 / np.linalg.norm(e2))
            extent = (0.0, float(np.linalg.norm(e1)), 0.0, float(np.linalg.norm(e2)))
            cover = _coverage(a, b, extent)
            # without a bay to bound it, a deck must fill its own rectangle well: the tops of a
            # bay's guardrails make an L that covers half of it
            if _accept(deck, cover, opt) and cover >= _FREE_MIN_COVERAGE:
                out.append((deck, cover))
    return out


def deck_coverage(
    cloud: PointCloud,
    bays: Sequence[Bay],
    *,
    normals: Any = None,
    max_tilt_deg: float = 20.0,
    distance_threshold: float = 0.03,
    rng: RngLike = 0,
) -> dict[tuple[str, int], float]:
    """The fraction of each bay's deck, lift by lift, that the cloud shows a deck surface on.

    The deck plane is fitted as in :func:`detect_platforms`; the fraction is that of 10 cm
    columns along the bay times that of 10 cm rows across it holding its points (so a sparse
    but complete scan of an underside still counts as seen). ``0.0`` where no plane is found:
    either the platform is missing or that deck was not seen; 0.05–0.2 is typical of a stair
    tread or a tube top, not a deck.

    Returns
    -------
    dict
        ``{(bay_id, lift): fraction}`` for every bay and lift.
    """
    xyz = _check_cloud(cloud)
    nrm = None if normals is None else _check_normals(normals, len(xyz))
    opt = _options(max_tilt_deg, distance_threshold, NOMINAL_DECK_THICKNESS, 0.6, 0.3, 0.3, 30)
    cells = _bay_cells(xyz, nrm, _check_bays(bays), opt, max_tilt_deg, np.random.default_rng(rng))
    return {(c.bay.id, c.lift): c.coverage for c in cells}


def fill_lifts(bays: Sequence[Bay], platforms: Sequence[Component]) -> tuple[Bay, ...]:
    """Bays whose ``Lift.platform`` names the platform found for that bay and lift (or ``None``).

    Examples
    --------
    >>> from scaffscan.model import Lift
    >>> bay = Bay("B1", [[0, 0, 0], [2, 0, 0], [2, 1, 0], [0, 1, 0]], lifts=[Lift(1, 2.0)])
    >>> deck = Component("P1", "platform", Board([[0, 0, 2], [2, 0, 2], [2, 1, 2], [0, 1, 2]]),
    ...                  bay="B1", lift=1)
    >>> fill_lifts([bay], [deck])[0].lifts[0].platform
    'P1'
    """
    by_cell: dict[tuple[str | None, int | None], str] = {}
    for p in platforms:
        if p.kind is ComponentKind.PLATFORM:
            by_cell.setdefault((p.bay, p.lift), p.id)
    return tuple(
        replace(
            b,
            lifts=tuple(replace(lf, platform=by_cell.get((b.id, lf.lift))) for lf in b.lifts),
        )
        for b in _check_bays(bays)
    )
