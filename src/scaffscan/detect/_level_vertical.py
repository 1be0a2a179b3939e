"""The vertical of a scan: the dominant plane normals near the input's axes, judged by the long
runs of linear structure (uprights) along them and the extent of the planes across them, and
signed so the ground (or, without one, the uprights' feet) is at the bottom."""

from __future__ import annotations

import numpy as np

from scaffscan.detect._features import Features
from scaffscan.detect._level_geometry import _across
from scaffscan.detect._level_params import LevelParams
from scaffscan.errors import InvalidInputError
from scaffscan.typing import BoolArray, FloatArray

__all__ = ["_find_vertical", "_layers", "_plane_area"]


def _dominant_axis(
    vectors: FloatArray, seed: FloatArray, max_deg: float, prm: LevelParams
) -> FloatArray | None:
    """Principal direction of the sign-free unit ``vectors`` within ``max_deg`` of ``seed``."""
    a = seed
    for _ in range(3):
        sel = np.abs(vectors @ a) > np.cos(np.radians(max_deg))
        if sel.sum() < prm.min_points:
            return None
        _w, vec = np.linalg.eigh(vectors[sel].T @ vectors[sel])
        a = vec[:, 2] * np.sign(vec[:, 2] @ a or 1.0)
        max_deg = min(max_deg, prm.refine_deg)
    return np.asarray(a)


def _layers(t: FloatArray, prm: LevelParams) -> FloatArray:
    """Centres of the histogram bins of ``t`` holding a large share of it (big planes)."""
    if len(t) < prm.min_points:
        return np.zeros(0)
    lo, hi = float(t.min()), float(t.max())
    bins = max(int((hi - lo) / prm.level_bin), 1)
    hist, edges = np.histogram(t, bins=bins, range=(lo, hi))
    big = hist >= max(prm.layer_share * hist.max(), prm.layer_min_points)
    return np.asarray((edges[:-1][big] + edges[1:][big]) / 2)


def _long_runs(
    p: FloatArray, direction: FloatArray, a: FloatArray, voxel: float, prm: LevelParams
) -> tuple[float, FloatArray, FloatArray, FloatArray]:
    """Total length (m) of runs of linear points along ``a`` longer than ``prm.long_run``, the
    low and high ends (coordinates along ``a``, m) of each such run and its mean point (k, 3).

    A run is the extent along ``a`` of the points in a cell across it (``prm.run_cell``, at
    least the voxel) when they are no sparser than one per ``max(prm.run_spacing, 2 voxel)``
    metres.
    """
    sel = np.abs(direction @ a) > np.cos(np.radians(prm.near_deg))
    if sel.sum() < 5:
        return 0.0, np.zeros(0), np.zeros(0), np.zeros((0, 3))
    q = p[sel]
    b, c = _across(a)
    t = q @ a
    cell = np.floor(np.c_[q @ b, q @ c] / max(prm.run_cell, voxel)).astype(np.int64)
    _, inv = np.unique(cell, axis=0, return_inverse=True)
    inv = inv.ravel()
    m = inv.max() + 1
    lo = np.full(m, np.inf)
    hi = np.full(m, -np.inf)
    np.minimum.at(lo, inv, t)
    np.maximum.at(hi, inv, t)
    cnt = np.bincount(inv, minlength=m)
    ext = hi - lo
    ok = (ext >= prm.long_run) & (cnt >= ext / max(prm.run_spacing, 2 * voxel))
    mid = np.c_[[np.bincount(inv, weights=q[:, i], minlength=m) for i in range(3)]].T
    mid /= np.maximum(cnt, 1)[:, None]
    return float(ext[ok].sum()), np.asarray(lo[ok]), np.asarray(hi[ok]), np.asarray(mid[ok])


def _plane_area(p: FloatArray, a: FloatArray, voxel: float, prm: LevelParams) -> int:
    """Interior cells of the planes ``p`` (points whose normal is near ``a``) seen across ``a``.

    The points are binned on square cells (``max(plane_cell, plane_cell_voxels voxel)``) in the
    plane across ``a``; a cell counts when it and its four neighbours are occupied. Extended
    planes (decks, the ground, a wall) have many such cells; the flat-looking strips of tube
    surfaces, a few cm wide, have none.
    """
    if len(p) < prm.min_points:
        return 0
    b, c = _across(a)
    cell = max(prm.plane_cell, prm.plane_cell_voxels * voxel)
    g = np.floor(np.c_[p @ b, p @ c] / cell).astype(np.int64)
    g -= g.min(axis=0) - 1
    shape = (int(g[:, 0].max()) + 2, int(g[:, 1].max()) + 2)
    if shape[0] * shape[1] > 20_000_000:
        return len(p)  # a huge plane
    occ = np.zeros(shape, dtype=bool)
    occ[g[:, 0], g[:, 1]] = True
    inner = occ[1:-1, 1:-1] & occ[:-2, 1:-1] & occ[2:, 1:-1] & occ[1:-1, :-2] & occ[1:-1, 2:]
    return int(inner.sum())


def _upright_base(lo: FloatArray, prm: LevelParams) -> float | None:
    """The lowest common base of the runs' low ends ``lo``: the lowest one another is near."""
    s = np.sort(lo)
    if len(s) < 2:
        return None
    near = np.flatnonzero(np.diff(s) < prm.base_near)
    return float(s[near[0]]) if len(near) else None


_Candidate = tuple[FloatArray, int, bool]
"""A candidate vertical: its direction, its plane points, whether it is the input's own z."""


def _candidates(
    p: FloatArray, f: Features, voxel: float, prm: LevelParams
) -> tuple[list[_Candidate], list[int], BoolArray]:
    """The candidate verticals, the extent (``_plane_area``) of their planes, and the points
    (n,) on any of their large planes."""
    planar = f.planarity > prm.min_planarity
    linear = f.linearity > prm.min_linearity
    normals = f.normal[planar]
    pp = p[planar]
    cands: list[_Candidate] = []
    areas: list[int] = []
    on_plane = np.zeros(len(p), dtype=bool)
    for i, axis in enumerate(np.eye(3)):
        a = _dominant_axis(normals, axis, prm.axis_search_deg, prm)
        if a is None:
            continue
        close = np.abs(normals @ a) > np.cos(np.radians(prm.near_deg))
        t = p @ a
        tc = pp[close] @ a
        layer = np.zeros(len(tc), dtype=bool)
        for d in _layers(tc, prm):
            on_plane |= np.abs(t - d) < prm.layer_band
            layer |= np.abs(tc - d) < prm.layer_band
        cands.append((a, int(close.sum()), i == 2))
        areas.append(_plane_area(pp[close][layer], a, voxel, prm))
    if not cands:  # no planes at all: the dominant linear direction
        z = np.array([0.0, 0.0, 1.0])
        a0 = _dominant_axis(f.direction[linear], z, prm.linear_search_deg, prm)
        if a0 is None:
            raise InvalidInputError("no planar or linear structure to find the vertical from")
        cands.append((a0, 0, True))
        areas.append(0)
    return cands, areas, on_plane


def _pick(
    cands: list[_Candidate],
    areas: list[int],
    runs: list[float],
    sided: list[float],
    prm: LevelParams,
) -> int:
    """The index of the vertical among the candidates (see :func:`level_cloud`'s Notes).

    ``sided`` is each candidate's share of off-plane points on the thinner side of its
    dominant plane (:func:`_side_share`).
    """
    pick = _pick_by_runs(cands, areas, runs, prm)
    # a ground: an extended plane with (almost) nothing beyond one side of it. A wall has the
    # building behind it, but on an L or a U the other runs stand past its plane, and decks
    # have uprights above and below; the input's own axis wins where it is such a ground,
    # and a ground wins over the runs' choice unless that is the input's own axis
    grounds = [
        j for j in range(len(cands)) if areas[j] >= prm.min_area and sided[j] <= prm.ground_side
    ]
    if not grounds:
        return pick
    own = [j for j in grounds if cands[j][2]]
    if own:
        return own[0]
    return pick if cands[pick][2] else max(grounds, key=lambda j: cands[j][1])


def _pick_by_runs(
    cands: list[_Candidate], areas: list[int], runs: list[float], prm: LevelParams
) -> int:
    """The candidate with the most long runs (uprights) among the well-supported, the input's
    own axis where about as good, overruled where the largest planes have few runs."""
    best_support = max(c[1] for c in cands)
    good = [j for j, c in enumerate(cands) if c[1] >= prm.min_support_share * best_support]
    pick = max(good, key=lambda j: (runs[j], cands[j][1]))
    own = [j for j in good if cands[j][2]]
    if own and runs[own[0]] >= prm.own_axis_share * runs[pick]:
        pick = own[0]  # the input's own z axis where about as good
    # the upright evidence outranks plane size: where the largest planes have few long runs
    # across them (the wall's normal, when no ground is seen and only the decks face up), the
    # vertical is among the directions with about the most runs (the uprights; the ledgers
    # along the façade run as long) that an extended plane is across: the one whose planes
    # (the decks) are the largest
    backed = [j for j in range(len(cands)) if areas[j] >= prm.min_area]
    most = max((runs[j] for j in backed), default=0.0)
    if most >= prm.min_runs and runs[pick] < prm.runs_share * most:
        pick = max((j for j in backed if runs[j] >= prm.runs_share * most), key=lambda j: areas[j])
    return pick


def _dominant_level(
    p: FloatArray, f: Features, a: FloatArray, prm: LevelParams
) -> tuple[float, float, BoolArray]:
    """The extent ``(lo, hi)`` along ``a`` of the dominant plane perpendicular to it, and the
    plane points (n,) facing along it.

    The dominant plane is the largest height bin of the planes across ``a`` together with the
    large bins (``prm.layer_share`` of it) within ``prm.sign_reach`` of it: the levels of
    stepped ground.
    """
    planar = f.planarity > prm.min_planarity
    t = p @ a
    sel = planar & (np.abs(f.normal @ a) > np.cos(np.radians(prm.near_deg)))
    tp = t[sel] if sel.sum() >= prm.min_points else t
    hist, edges = np.histogram(tp, bins=max(int(np.ptp(tp) / prm.level_bin), 1))
    mids = (edges[:-1] + edges[1:]) / 2
    peak = mids[np.argmax(hist)]
    # the dominant plane with the large levels near it: stepped ground is one ground, its
    # lower step neither above nor below it
    near = (hist >= prm.layer_share * hist.max()) & (np.abs(mids - peak) <= prm.sign_reach)
    return float(mids[near].min()), float(mids[near].max()), sel


def _sides(p: FloatArray, a: FloatArray, lo: float, hi: float, prm: LevelParams) -> tuple[int, int]:
    """Points further than ``prm.sign_margin`` beyond the level extent ``(lo, hi)`` along
    ``a``: above it, below it."""
    t = p @ a
    return int((t > hi + prm.sign_margin).sum()), int((t < lo - prm.sign_margin).sum())


def _side_share(p: FloatArray, f: Features, a: FloatArray, prm: LevelParams) -> float:
    """The share of the points off the dominant plane across ``a`` that lie on its thinner
    side: 0 for the ground (everything stands on it), well above 0 for decks (uprights above
    and below) and for a wall that other runs stand past (an L, a U)."""
    lo, hi, _ = _dominant_level(p, f, a, prm)
    above, below = _sides(p, a, lo, hi, prm)
    return min(above, below) / max(above + below, 1)


def _sign_up(
    p: FloatArray, f: Features, a: FloatArray, prm: LevelParams
) -> tuple[FloatArray, BoolArray]:
    """``a`` signed so the dominant plane perpendicular to it (:func:`_dominant_level`) is at
    the bottom (unit), and the plane points (n,) facing along it.

    Fewer points beyond its top (by ``prm.sign_margin``) than beyond its bottom means ``a``
    points down.
    """
    lo, hi, sel = _dominant_level(p, f, a, prm)
    above, below = _sides(p, a, lo, hi, prm)
    if above < below:
        a = -a
    return np.asarray(a / np.linalg.norm(a)), sel


def _find_vertical(
    p: FloatArray, f: Features, voxel: float, prm: LevelParams
) -> tuple[FloatArray, float | None, float]:
    """The up direction (3,) of a sample on ``voxel`` cubes (see :func:`level_cloud`), the
    coordinate along it of the uprights' lowest common base (None: no uprights seen) and the
    area (m^2) of their plan's bounding box, widened by ``prm.plan_margin`` (0 where not
    known)."""
    linear = f.linearity > prm.min_linearity
    cands, areas, on_plane = _candidates(p, f, voxel, prm)
    # runs of linear structure off the big planes (scan lines on the ground are linear too)
    lin = linear & ~on_plane
    runs = [_long_runs(p[lin], f.direction[lin], c[0], voxel, prm)[0] for c in cands]
    sided = [_side_share(p, f, c[0], prm) for c in cands]
    a, sel = _sign_up(p, f, cands[_pick(cands, areas, runs, sided, prm)][0], prm)
    _, lo, hi, mid = _long_runs(p[lin], f.direction[lin], a, voxel, prm)
    base, top = _upright_base(lo, prm), _upright_base(-hi, prm)
    plan = 0.0
    if base is not None and top is not None:
        # the decks: large planes across a, within the plan extent of the uprights
        b, c = _across(a)
        box_lo = np.array([(mid @ b).min(), (mid @ c).min()]) - prm.plan_margin
        box_hi = np.array([(mid @ b).max(), (mid @ c).max()]) + prm.plan_margin
        q = np.c_[p[sel] @ b, p[sel] @ c]
        inside = ((q >= box_lo) & (q <= box_hi)).all(axis=1)
        levels = _layers(p[sel][inside] @ a, prm)
        plan = float(np.prod(box_hi - box_lo))
        top = -top
        # no ground at the low end: the uprights rise further below the lowest deck (a lift)
        # than above the highest one (the guardrails); a shorter gap below means upside down
        low = len(levels) > 0 and float(levels.min()) > base + prm.no_ground
        if low and levels.min() - base < top - levels.max():
            a = -a
            base = -top
    return a, base, plan
