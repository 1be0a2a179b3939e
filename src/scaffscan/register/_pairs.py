"""Upright positions matched in plan: the exhaustive pair search, inlier scores, refits."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree as KDTree

from scaffscan.geometry import RigidTransform
from scaffscan.register._params import AlignParams
from scaffscan.typing import FloatArray, IntArray

__all__ = [
    "Candidate",
    "pair_search",
    "refine_on_uprights",
    "score_uprights",
    "typical_spacing",
    "yaw_transform",
]

Candidate = tuple[int, float, tuple[float, float, float, float]]
"""A candidate transform: inlier uprights, their RMSE (metres), and (yaw in radians, x, y, z)."""

_SCORE_BATCH = 400_000
"""Design uprights placed per batch when scoring candidates; bounds the memory only."""


def _cos_sin(theta: FloatArray) -> tuple[FloatArray, FloatArray]:
    return np.cos(theta), np.sin(theta)


def typical_spacing(p: FloatArray) -> float:
    """The median distance (metres) of the plan points ``p`` (n, 2) to their nearest others."""
    d, _ = KDTree(p).query(p, k=2)
    return float(np.median(d[:, 1]))


def _kabsch2(p: FloatArray, q: FloatArray) -> tuple[float, FloatArray]:
    """Yaw and translation (2,) taking plan points p (n, 2) onto q (n, 2), least squares."""
    pm, qm = p.mean(axis=0), q.mean(axis=0)
    a, b = p - pm, q - qm
    s = float((a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]).sum())
    c = float((a * b).sum())
    th = float(np.arctan2(s, c))
    co, si = np.cos(th), np.sin(th)
    t = qm - np.array([co * pm[0] - si * pm[1], si * pm[0] + co * pm[1]])
    return th, t


def yaw_transform(theta: float, t: FloatArray, tz: float) -> RigidTransform:
    """The rigid transform of yaw ``theta`` (radians) and translation (t[0], t[1], tz)."""
    return RigidTransform.from_yaw_deg(np.degrees(theta), translation=[t[0], t[1], tz])


def _apply2(T: RigidTransform, p: FloatArray) -> FloatArray:
    return np.asarray(p @ T.rotation[:2, :2].T + T.translation[:2])


def score_uprights(
    T: RigidTransform, d_feet: FloatArray, tree: KDTree, inlier: float
) -> tuple[int, float, IntArray]:
    """Design feet (n, 3) moved by ``T`` against the scan's uprights (``tree``, plan): the
    inliers (within ``inlier`` metres), their RMSE, and each foot's scan upright or -1."""
    q = _apply2(T, d_feet[:, :2])
    dist, idx = tree.query(np.ascontiguousarray(q), k=1)
    ok = dist < inlier
    n = int(ok.sum())
    rmse = float(np.sqrt(np.mean(dist[ok] ** 2))) if n else float("inf")
    return n, rmse, np.where(ok, idx.astype(np.int64), -1)


def pair_search(
    d2: FloatArray,
    s2: FloatArray,
    inlier: float,
    tz: float,
    tree: KDTree,
    params: AlignParams,
) -> list[Candidate]:
    """Candidate transforms from every design pair against every scan pair of the same length,
    scored by inlier uprights (most first, then RMSE)."""
    found = _pair_transforms(d2, s2, inlier, params)
    if found is None:
        return []
    theta, tx, ty = _distinct_transforms(*found, params)
    n_in, rmse = _score_transforms(theta, tx, ty, d2, tree, inlier)
    rank = np.lexsort((rmse, -n_in))[: params.ranked_per_refined * params.n_refine]
    return [
        (int(n_in[r]), float(rmse[r]), (float(theta[r]), float(tx[r]), float(ty[r]), tz))
        for r in rank
    ]


def _pair_transforms(
    d2: FloatArray, s2: FloatArray, inlier: float, params: AlignParams
) -> tuple[FloatArray, FloatArray, FloatArray] | None:
    """Yaw (radians) and plan translation of every design pair of ``d2`` (n, 2) put on every
    ordered scan pair of ``s2`` (m, 2) of about its length; ``None`` where no lengths match."""
    nd, ns = len(d2), len(s2)
    i, j = np.triu_indices(nd, 1)
    vd = d2[j] - d2[i]
    ld = np.linalg.norm(vd, axis=1)
    good = ld >= params.min_pair_length
    if good.sum() >= 1:
        i, j, vd, ld = i[good], j[good], vd[good], ld[good]
    a, b = np.nonzero(~np.eye(ns, dtype=bool))  # ordered scan pairs
    vs = s2[b] - s2[a]
    ls = np.linalg.norm(vs, axis=1)
    order = np.argsort(ls, kind="stable")
    ls_sorted = ls[order]
    tol = params.pair_length_tol * inlier
    lo = np.searchsorted(ls_sorted, ld - tol, side="left")
    hi = np.searchsorted(ls_sorted, ld + tol, side="right")
    cnt = hi - lo
    total = int(cnt.sum())
    if total == 0:
        return None
    dp = np.repeat(np.arange(len(ld)), cnt)
    offs = np.arange(total) - np.repeat(np.cumsum(cnt) - cnt, cnt)
    sp = order[np.repeat(lo, cnt) + offs]
    theta = np.arctan2(vs[sp, 1], vs[sp, 0]) - np.arctan2(vd[dp, 1], vd[dp, 0])
    theta = np.mod(theta + np.pi, 2 * np.pi) - np.pi
    co, si = _cos_sin(theta)
    md = (d2[i[dp]] + d2[j[dp]]) / 2.0
    ms = (s2[a[sp]] + s2[b[sp]]) / 2.0
    tx = ms[:, 0] - (co * md[:, 0] - si * md[:, 1])
    ty = ms[:, 1] - (si * md[:, 0] + co * md[:, 1])
    return theta, tx, ty


def _distinct_transforms(
    theta: FloatArray, tx: FloatArray, ty: FloatArray, params: AlignParams
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """One transform per bin of yaw and translation, in their first order; a seeded random
    sample of them where they are too many (RANSAC)."""
    key = np.c_[
        np.round(np.degrees(theta) / params.yaw_bin_deg).astype(np.int64)
        % round(360.0 / params.yaw_bin_deg),
        np.round(tx / params.shift_bin).astype(np.int64),
        np.round(ty / params.shift_bin).astype(np.int64),
    ]
    _, first = np.unique(key, axis=0, return_index=True)
    if len(first) > params.max_candidates:  # RANSAC: a seeded sample of the distinct transforms
        rng = np.random.default_rng(params.sample_seed)
        first = rng.choice(first, params.max_candidates, replace=False)
    first = np.sort(first)
    return theta[first], tx[first], ty[first]


def _score_transforms(
    theta: FloatArray, tx: FloatArray, ty: FloatArray, d2: FloatArray, tree: KDTree, inlier: float
) -> tuple[IntArray, FloatArray]:
    """Inlier design uprights (within ``inlier`` of a scan upright) of every transform, and
    their RMSE (metres; 0 where none)."""
    nd = len(d2)
    co, si = _cos_sin(theta)
    nc = len(theta)
    n_in = np.zeros(nc, dtype=np.int64)
    sq = np.zeros(nc)
    chunk = max(1, _SCORE_BATCH // max(nd, 1))
    for s in range(0, nc, chunk):
        e = min(nc, s + chunk)
        c_, s_ = co[s:e, None], si[s:e, None]
        qx = c_ * d2[None, :, 0] - s_ * d2[None, :, 1] + tx[s:e, None]
        qy = s_ * d2[None, :, 0] + c_ * d2[None, :, 1] + ty[s:e, None]
        q = np.ascontiguousarray(np.c_[qx.ravel(), qy.ravel()])
        dist, _ = tree.query(q, k=1)
        dist = dist.reshape(e - s, nd)
        ok = dist < inlier
        n_in[s:e] = ok.sum(axis=1)
        sq[s:e] = np.where(ok, dist**2, 0.0).sum(axis=1)
    return n_in, np.sqrt(sq / np.maximum(n_in, 1))


def refine_on_uprights(
    T: RigidTransform,
    d_feet: FloatArray,
    s2: FloatArray,
    tree: KDTree,
    inlier: float,
    params: AlignParams,
) -> RigidTransform:
    """``T`` refitted (yaw and plan shift, least squares) on its inlier uprights, a few times."""
    tz = float(T.translation[2])
    for _ in range(params.upright_refinements):
        _, _, idx = score_uprights(T, d_feet, tree, inlier)
        ok = idx >= 0
        if ok.sum() < 2:
            break
        th, t = _kabsch2(d_feet[ok, :2], s2[idx[ok]])
        T = yaw_transform(th, t, tz)
    return T
