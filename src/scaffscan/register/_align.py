"""Design-to-scan alignment: upright pair search, then ICP on the members' axes."""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from scipy.spatial import cKDTree as KDTree

from scaffscan._validate import as_points, check_positive, check_range
from scaffscan.errors import InvalidInputError
from scaffscan.geometry import RigidTransform
from scaffscan.model import (
    Board,
    ComponentKind,
    ScaffoldModel,
    Stair,
    Tube,
)
from scaffscan.typing import FloatArray, IntArray

__all__ = ["Alignment", "AlignmentFailure", "align_design", "mirror_model"]

# design spacing / scan spacing for a design drawn in another unit than metres
_UNIT_RATIOS: tuple[tuple[float, str | None], ...] = (
    (1000.0, "mm"),
    (100.0, "cm"),
    (10.0, None),
    (1.0 / 0.3048, "ft"),
    (1.0 / 0.0254, "in"),
)
_MAX_CANDIDATES = 60_000  # scored transforms; beyond, a seeded random sample (RANSAC)
_N_PRESCORE = 40  # distinct candidates pre-ranked by a coarse member agreement
_N_REFINE = 6  # and the best of them refined by ICP
_DESIGN_STEP = 0.05  # axis sample spacing on the design, metres
_SCAN_STEP = 0.025  # and on the as-built (denser: nearest samples lie across the axis)
_GATES = (0.2, 0.2, 0.15, 0.12, 0.1, 0.08, 0.06, 0.05, 0.05, 0.05, 0.05, 0.05)
_COARSE_EVERY = 4  # ICP iterations with a wide gate use every 4th design sample
_FINE_GATE = 0.08
_DISTINCT_SHIFT = 0.3  # candidates this far apart (m) or ...
_DISTINCT_DEG = 2.0  # ... this many degrees are clearly different transforms
_AGREE_TIE = 0.01  # member agreement this close (fraction of samples) is a tie
_MIRROR_MARGIN = 0.03  # the mirror must agree this much better to be taken


@dataclass(frozen=True)
class Alignment:
    """A design aligned to an as-built model; truthy.

    Attributes
    ----------
    transform : RigidTransform
        Design frame (mirrored first, see :func:`mirror_model`, when ``mirrored``) to the
        as-built model's frame.
    rmse : float
        RMS plan distance of the inlier uprights after refinement, metres.
    member_rmse : float
        RMS distance of the design's member axes from the as-built ones (ICP residual), metres.
    n_inliers, n_design, n_scan : int
        Design uprights within the inlier distance of a scan upright; design uprights; scan
        upright positions used.
    mirrored : bool
        The design fitted only as its mirror image (x -> -x).
    ambiguous : bool
        A clearly different transform (e.g. one bay along a regular grid) fitted as well.
    warnings : tuple of str
        One-line, user-facing.
    """

    transform: RigidTransform
    rmse: float
    member_rmse: float
    n_inliers: int
    n_design: int
    n_scan: int
    mirrored: bool = False
    ambiguous: bool = False
    warnings: tuple[str, ...] = ()

    def __bool__(self) -> bool:
        return True

    def to_dict(self) -> dict[str, Any]:
        """The report.json form: ``transform`` as a 4 x 4 list and the numbers."""
        return {
            "transform": self.transform.matrix.tolist(),
            "rmse": float(self.rmse),
            "member_rmse": float(self.member_rmse),
            "n_inliers": int(self.n_inliers),
            "n_design_uprights": int(self.n_design),
            "n_scan_uprights": int(self.n_scan),
            "mirrored": bool(self.mirrored),
            "ambiguous": bool(self.ambiguous),
            "warnings": list(self.warnings),
        }


@dataclass(frozen=True)
class AlignmentFailure:
    """A design that could not be aligned; falsy (an expected failure is a value).

    ``reason`` is ``"too_few_uprights"``, ``"no_overlap"`` or ``"units"``; ``message`` is one line
    saying what to check. For ``"units"``, ``scale`` is the ratio of the design's upright spacing
    to the scan's (about 1000 for a design in mm, 3.28 for one in feet; below 1 when the design is
    the smaller) and ``units`` the unit the design seems to be in (``"mm"``, ``"cm"``, ``"ft"``,
    ``"in"``; ``None`` where no unit of the CLI's explains the ratio).
    """

    reason: str
    message: str
    n_inliers: int
    n_design: int
    n_scan: int
    scale: float | None = None
    units: str | None = None

    def __bool__(self) -> bool:
        return False

    def to_dict(self) -> dict[str, Any]:
        return {
            "reason": self.reason,
            "message": self.message,
            "n_inliers": int(self.n_inliers),
            "n_design_uprights": int(self.n_design),
            "n_scan_uprights": int(self.n_scan),
            "scale": self.scale,
            "units": self.units,
        }


# ---------------------------------------------------------------------------------------------
# mirror


def _flip(points: FloatArray) -> FloatArray:
    return np.asarray(points * np.array([-1.0, 1.0, 1.0]))


def _mirror_shape(shape: Tube | Board | Stair) -> Tube | Board | Stair:
    if isinstance(shape, Tube):
        return replace(shape, start=_flip(shape.start[None])[0], end=_flip(shape.end[None])[0])
    if isinstance(shape, Board):
        planks = tuple(p for p in (_mirror_shape(p) for p in shape.planks) if isinstance(p, Board))
        return replace(shape, corners=_flip(shape.corners), planks=planks)
    return replace(shape, corners=_flip(shape.corners))


def mirror_model(model: ScaffoldModel) -> ScaffoldModel:
    """The mirror image x -> -x of a model: every component, bay and lift, ids kept.

    A reflection is no rigid motion; a drawing drawn from the other side of the scaffold (or a
    scaffold built mirrored) fits the scan only after it.

    Examples
    --------
    >>> from scaffscan.model import Component
    >>> m = ScaffoldModel([Component("U1", "upright", Tube([2, 1, 0], [2, 1, 3]))])
    >>> mirror_model(m)["U1"].shape.start.tolist()
    [-2.0, 1.0, 0.0]
    """
    comps = tuple(replace(c, shape=_mirror_shape(c.shape)) for c in model.components)
    bays = tuple(replace(b, corners=_flip(b.corners)) for b in model.bays)
    return replace(model, components=comps, bays=bays)


# ---------------------------------------------------------------------------------------------
# samples


@dataclass(frozen=True, eq=False)
class _Samples:
    """Points along the members (n, 3), their unit directions (n, 3) (zero: a point sample)
    and normals (n, 3) (non-zero: a plane sample)."""

    xyz: FloatArray
    direction: FloatArray
    normal: FloatArray


def _line_samples(a: FloatArray, b: FloatArray, step: float) -> tuple[FloatArray, FloatArray]:
    d = b - a
    length = float(np.linalg.norm(d))
    n = max(2, int(np.ceil(length / step)) + 1)
    t = np.linspace(0.0, 1.0, n)[:, None]
    u = d / length if length > 0 else np.zeros(3)
    return a + t * d, np.tile(u, (n, 1))


def _samples(model: ScaffoldModel, step: float) -> _Samples:
    xyz: list[FloatArray] = []
    dirs: list[FloatArray] = []
    nrm: list[FloatArray] = []
    for c in model.components:
        shape = c.shape
        if isinstance(shape, Tube):
            p, d = _line_samples(shape.start, shape.end, step)
            xyz.append(p)
            dirs.append(d)
            nrm.append(np.zeros_like(p))
        elif isinstance(shape, Stair):
            k = shape.corners
            for a, b in ((k[0], k[3]), (k[1], k[2])):  # the stringers, foot to head
                p, d = _line_samples(a, b, step)
                xyz.append(p)
                dirs.append(d)
                nrm.append(np.zeros_like(p))
        elif isinstance(shape, Board) and c.kind != ComponentKind.BASE_PLATE:
            k = shape.corners
            e1, e2 = k[1] - k[0], k[3] - k[0]
            n1 = max(2, int(np.ceil(np.linalg.norm(e1) / (2 * step))) + 1)
            n2 = max(2, int(np.ceil(np.linalg.norm(e2) / (2 * step))) + 1)
            u, v = np.meshgrid(np.linspace(0.05, 0.95, n1), np.linspace(0.05, 0.95, n2))
            p = k[0] + u.reshape(-1, 1) * e1 + v.reshape(-1, 1) * e2
            xyz.append(p)
            dirs.append(np.zeros_like(p))
            nrm.append(np.tile(shape.normal, (len(p), 1)))
    if not xyz:
        return _Samples(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 3)))
    return _Samples(np.concatenate(xyz), np.concatenate(dirs), np.concatenate(nrm))


def _feet(model: ScaffoldModel) -> FloatArray:
    """The lowest foot (3,) of the uprights at each plan position (within 5 cm), (k, 3): an
    upright drawn or detected in pieces, one per lift, counts once."""
    ups = [c.shape for c in model.components if c.kind == ComponentKind.UPRIGHT]
    feet = [s.start if s.start[2] <= s.end[2] else s.end for s in ups if isinstance(s, Tube)]
    f = np.asarray(feet, dtype=np.float64).reshape(-1, 3)
    if len(f) < 2:
        return f
    f = f[np.argsort(f[:, 2], kind="stable")]
    pairs = KDTree(f[:, :2]).query_pairs(0.05, output_type="ndarray")
    drop = np.zeros(len(f), dtype=bool)
    for i, j in sorted(map(tuple, pairs)):  # keep the lower (earlier) of each close pair
        if not drop[i]:
            drop[j] = True
    return np.asarray(f[~drop])


def _ground(model: ScaffoldModel, feet: FloatArray) -> float:
    """The design's ground: its lowest geometry (base plates stand on it), else the feet."""
    zs = [float(feet[:, 2].min())] if len(feet) else []
    for c in model.components:
        s = c.shape
        if isinstance(s, Tube):
            zs.append(float(min(s.start[2], s.end[2])))
        else:
            zs.append(float(s.corners[:, 2].min()))
    return min(zs) if zs else 0.0


# ---------------------------------------------------------------------------------------------
# helpers


def _rot2(theta: FloatArray) -> tuple[FloatArray, FloatArray]:
    return np.cos(theta), np.sin(theta)


def _typical_spacing(p: FloatArray) -> float:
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


def _yaw_transform(theta: float, t: FloatArray, tz: float) -> RigidTransform:
    return RigidTransform.from_yaw_deg(np.degrees(theta), translation=[t[0], t[1], tz])


def _apply2(T: RigidTransform, p: FloatArray) -> FloatArray:
    return np.asarray(p @ T.rotation[:2, :2].T + T.translation[:2])


def _score(
    T: RigidTransform, d_feet: FloatArray, tree: KDTree, inlier: float
) -> tuple[int, float, IntArray]:
    q = _apply2(T, d_feet[:, :2])
    dist, idx = tree.query(np.ascontiguousarray(q), k=1)
    ok = dist < inlier
    n = int(ok.sum())
    rmse = float(np.sqrt(np.mean(dist[ok] ** 2))) if n else float("inf")
    return n, rmse, np.where(ok, idx.astype(np.int64), -1)


def _apart(a: RigidTransform, b: RigidTransform, corners: FloatArray) -> bool:
    """Clearly different transforms: the design's corners move > 0.3 m, or > 2 degrees."""
    shift = float(np.linalg.norm(a.apply(corners) - b.apply(corners), axis=1).max())
    return shift > _DISTINCT_SHIFT or (a.inverse() @ b).angle_deg > _DISTINCT_DEG


def _bbox_corners(p: FloatArray) -> FloatArray:
    lo, hi = p.min(axis=0), p.max(axis=0)
    g = np.array(np.meshgrid([0, 1], [0, 1], [0, 1], indexing="ij")).reshape(3, -1).T
    return np.asarray(lo + g * (hi - lo))


# ---------------------------------------------------------------------------------------------
# pair search


def _pair_search(
    d2: FloatArray, s2: FloatArray, inlier: float, tz: float, tree: KDTree
) -> list[tuple[int, float, tuple[float, float, float, float]]]:
    """Candidate transforms from every design pair against every scan pair of the same length,
    scored by inlier uprights (most first, then RMSE)."""
    nd, ns = len(d2), len(s2)
    i, j = np.triu_indices(nd, 1)
    vd = d2[j] - d2[i]
    ld = np.linalg.norm(vd, axis=1)
    good = ld >= 0.5
    if good.sum() >= 1:
        i, j, vd, ld = i[good], j[good], vd[good], ld[good]
    a, b = np.nonzero(~np.eye(ns, dtype=bool))  # ordered scan pairs
    vs = s2[b] - s2[a]
    ls = np.linalg.norm(vs, axis=1)
    order = np.argsort(ls, kind="stable")
    ls_sorted = ls[order]
    tol = 2.0 * inlier
    lo = np.searchsorted(ls_sorted, ld - tol, side="left")
    hi = np.searchsorted(ls_sorted, ld + tol, side="right")
    cnt = hi - lo
    total = int(cnt.sum())
    if total == 0:
        return []
    dp = np.repeat(np.arange(len(ld)), cnt)
    offs = np.arange(total) - np.repeat(np.cumsum(cnt) - cnt, cnt)
    sp = order[np.repeat(lo, cnt) + offs]
    theta = np.arctan2(vs[sp, 1], vs[sp, 0]) - np.arctan2(vd[dp, 1], vd[dp, 0])
    theta = np.mod(theta + np.pi, 2 * np.pi) - np.pi
    co, si = _rot2(theta)
    md = (d2[i[dp]] + d2[j[dp]]) / 2.0
    ms = (s2[a[sp]] + s2[b[sp]]) / 2.0
    tx = ms[:, 0] - (co * md[:, 0] - si * md[:, 1])
    ty = ms[:, 1] - (si * md[:, 0] + co * md[:, 1])
    key = np.c_[
        np.round(np.degrees(theta) / 0.5).astype(np.int64) % 720,
        np.round(tx / 0.05).astype(np.int64),
        np.round(ty / 0.05).astype(np.int64),
    ]
    _, first = np.unique(key, axis=0, return_index=True)
    if len(first) > _MAX_CANDIDATES:  # RANSAC: a seeded sample of the distinct transforms
        first = np.random.default_rng(0).choice(first, _MAX_CANDIDATES, replace=False)
    first = np.sort(first)
    theta, tx, ty = theta[first], tx[first], ty[first]
    co, si = _rot2(theta)
    nc = len(theta)
    n_in = np.zeros(nc, dtype=np.int64)
    sq = np.zeros(nc)
    chunk = max(1, 400_000 // max(nd, 1))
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
    rmse = np.sqrt(sq / np.maximum(n_in, 1))
    rank = np.lexsort((rmse, -n_in))[: 50 * _N_REFINE]
    return [
        (int(n_in[r]), float(rmse[r]), (float(theta[r]), float(tx[r]), float(ty[r]), tz))
        for r in rank
    ]


# ---------------------------------------------------------------------------------------------
# refinement


@dataclass(frozen=True, eq=False)
class _Fit:
    transform: RigidTransform
    n_inliers: int
    rmse: float
    agreement: float  # fraction of design samples with an as-built sample within the last gate
    member_rmse: float

    def key(self) -> tuple[int, float, float]:
        return (self.n_inliers, self.agreement, -self.rmse)


def _refine_uprights(
    T: RigidTransform, d_feet: FloatArray, s2: FloatArray, tree: KDTree, inlier: float
) -> RigidTransform:
    tz = float(T.translation[2])
    for _ in range(3):
        _, _, idx = _score(T, d_feet, tree, inlier)
        ok = idx >= 0
        if ok.sum() < 2:
            break
        th, t = _kabsch2(d_feet[ok, :2], s2[idx[ok]])
        T = _yaw_transform(th, t, tz)
    return T


@dataclass(frozen=True, eq=False)
class _Target:
    """The as-built samples, centred (kd-tree in centred coordinates), with their projectors:
    I - d d^T for a line sample, n n^T for a plane sample."""

    xyz: FloatArray
    proj: FloatArray
    centre: FloatArray
    tree: KDTree


def _target(samples: _Samples, centre: FloatArray) -> _Target:
    xyz = np.ascontiguousarray(samples.xyz - centre)
    dd, nn = samples.direction, samples.normal
    proj = np.eye(3)[None] - dd[:, :, None] * dd[:, None, :]
    plane = np.abs(nn).sum(axis=1) > 0
    proj[plane] = nn[plane, :, None] * nn[plane, None, :]
    return _Target(xyz, proj, centre, KDTree(xyz))


def _icp(T: RigidTransform, src: _Samples, dst: _Target) -> tuple[RigidTransform, float, float]:
    """Point-to-line / point-to-plane ICP, yaw + translation (both models are levelled).

    Returns the transform, the agreement (fraction of source samples matched within the last
    gate) and the RMS residual of the matched samples, metres.
    """
    if len(src.xyz) == 0 or len(dst.xyz) == 0:
        return T, 0.0, float("inf")
    c = dst.centre
    # work in the target's centred frame: q = R (p - c) ... with p0 = source - nothing
    M = RigidTransform(translation=-c) @ T  # source -> centred target frame
    p0 = src.xyz
    n_src = len(p0)
    coarse = p0[::_COARSE_EVERY]
    for k, gate in enumerate(_GATES):
        pk = coarse if gate > _FINE_GATE else p0
        p = pk @ M.rotation.T + M.translation
        dist, idx = dst.tree.query(np.ascontiguousarray(p), k=1, distance_upper_bound=gate)
        ok = dist < gate
        if ok.sum() < 6:
            return RigidTransform(translation=c) @ M, float(ok.sum() / n_src), float("inf")
        pc = p[ok]
        ii = idx[ok]
        P = dst.proj[ii]
        r = dst.xyz[ii] - pc
        # J = P [e_z x p, e_x, e_y, e_z]
        J = np.empty((len(pc), 3, 4))
        J[:, :, 0] = P[:, :, 0] * (-pc[:, 1:2]) + P[:, :, 1] * pc[:, 0:1]
        J[:, :, 1:] = P
        J2 = J.reshape(-1, 4)
        A = J2.T @ J2
        g = J2.T @ r.reshape(-1)  # P is a symmetric projector: J^T P r = J^T r
        A += np.eye(4) * (1e-9 * max(float(np.trace(A)), 1.0))
        delta = np.linalg.solve(A, g)
        M = RigidTransform.from_yaw_deg(np.degrees(delta[0]), translation=delta[1:4]) @ M
        if k >= 7 and float(np.abs(delta).max()) < 1e-6:
            break
    p = p0 @ M.rotation.T + M.translation
    dist, idx = dst.tree.query(np.ascontiguousarray(p), k=1, distance_upper_bound=_GATES[-1])
    ok = dist < _GATES[-1]
    rms = float("inf")
    if ok.any():
        r = dst.xyz[idx[ok]] - p[ok]
        rp = np.einsum("nij,nj->ni", dst.proj[idx[ok]], r)
        rms = float(np.sqrt(np.mean((rp**2).sum(axis=1))))
    return RigidTransform(translation=c) @ M, float(ok.sum() / n_src), rms


def _align_one(
    design: ScaffoldModel,
    s2: FloatArray,
    tree: KDTree,
    dst: _Target | None,
    *,
    ground_z: float,
    inlier: float,
) -> list[_Fit]:
    """Refined candidate fits of one design (proper or mirrored), best first."""
    d_feet = _feet(design)
    tz = float(ground_z) - _ground(design, d_feet)
    cands = _pair_search(d_feet[:, :2], s2, inlier, tz, tree)
    if not cands:
        return []
    corners = _bbox_corners(d_feet)
    best_n = cands[0][0]
    floor_n = best_n - max(2, int(np.ceil(0.15 * best_n)))
    kept: list[RigidTransform] = []
    n_kept: list[int] = []
    for n, _, (th, tx, ty, tz_) in cands:
        if n < floor_n or len(kept) >= _N_PRESCORE:
            break
        T = _yaw_transform(th, np.array([tx, ty]), tz_)
        if all(_apart(T, k, corners) for k in kept):
            kept.append(T)
            n_kept.append(n)
    src = _samples(design, _DESIGN_STEP)
    if dst is not None and len(kept) > _N_REFINE:
        # pre-rank by inliers, then by the members' coarse agreement before any ICP
        coarse = src.xyz[::_COARSE_EVERY]
        pre = []
        for T in kept:
            q = T.apply(coarse) - dst.centre
            dist, _ = dst.tree.query(np.ascontiguousarray(q), k=1, distance_upper_bound=0.1)
            pre.append(float(np.mean(dist < 0.1)))
        order = sorted(range(len(kept)), key=lambda i: (n_kept[i], pre[i]), reverse=True)
        kept = [kept[i] for i in order[:_N_REFINE]]
    fits: list[_Fit] = []
    for T in kept:
        T = _refine_uprights(T, d_feet, s2, tree, inlier)
        if dst is None:
            fits.append(_Fit(T, *_score(T, d_feet, tree, inlier)[:2], 0.0, float("inf")))
            continue
        T, agree, mrms = _icp(T, src, dst)
        n, rmse, _ = _score(T, d_feet, tree, inlier)
        fits.append(_Fit(T, n, rmse, agree, mrms))
    fits.sort(key=lambda f: f.key(), reverse=True)
    return fits


def _units_check(sd: float, ss: float) -> tuple[float, str | None] | None:
    ratio = sd / ss
    for f, unit in _UNIT_RATIOS:
        for g, name in ((f, unit), (1.0 / f, None)):
            if abs(np.log(ratio / g)) < 0.1:
                return g, name
    return None


def _describe(T: RigidTransform, ref: RigidTransform, centre: FloatArray) -> str:
    a = T.apply(centre[None])[0]
    b = ref.apply(centre[None])[0]
    dx, dy = (a - b)[:2]
    ang = (ref.inverse() @ T).angle_deg
    return f"shifted by ({dx:+.2f}, {dy:+.2f}) m and turned {ang:.1f} deg from the chosen one"


def align_design(
    design: ScaffoldModel,
    as_built: ScaffoldModel,
    *,
    uprights: FloatArray | None = None,
    ground_z: float = 0.0,
    inlier_distance: float = 0.1,
    min_inliers: int = 4,
    min_fraction: float = 0.3,
    allow_mirror: bool = True,
) -> Alignment | AlignmentFailure:
    """Align a design to an as-built model (and the uprights seen in its scan).

    Both are levelled (z up). The design's uprights (their feet, in plan) are matched to the
    scan's: every pair of design uprights against every pair of scan uprights of the same length
    gives a yaw and a translation (the design-compliance study's exhaustive search, through a
    sorted pair-length index, with a seeded random sample when the candidates are very many),
    scored by the design uprights that land within ``inlier_distance`` of a scan upright, ties
    broken by RMSE. The best distinct candidates are refined by ICP on all members (point-to-line
    on tube axes and stair stringers, point-to-plane on boards, with a shrinking gate from 0.2 to
    0.05 m), then ranked by inlier uprights, member agreement (the fraction of the design's axis
    samples with as-built ones within 5 cm) and RMSE. The design's z offset starts at
    ``ground_z`` minus the design's ground (its lowest geometry) and is refined by the ICP.

    Parameters
    ----------
    design : ScaffoldModel
        The design in its own frame, metres.
    as_built : ScaffoldModel
        The detected scaffold (the pipeline's local levelled frame).
    uprights : array_like of shape (k, 2), optional
        Upright plan positions seen in the scan (:func:`upright_positions`), merged with the
        as-built uprights' feet (a position within 10 cm of one of these counts once).
    ground_z : float
        Ground level in the as-built frame, metres.
    inlier_distance : float
        A design upright within this plan distance of a scan upright is an inlier, metres.
    min_inliers : int
    min_fraction : float
        The best fit must have at least ``min_inliers`` inliers and ``min_fraction`` of the
        design's uprights; otherwise the design does not fit (``AlignmentFailure``).
    allow_mirror : bool
        Also try the design's mirror image (x -> -x); it is taken only where it fits clearly
        better (more inlier uprights, or a clearly better member agreement).

    Returns
    -------
    Alignment or AlignmentFailure
        A falsy ``AlignmentFailure`` where the design has too few uprights, seems to be in other
        units, or fits nowhere.

    Examples
    --------
    >>> from scaffscan.model import Component, Tube
    >>> pos = [(0, 0), (2, 0), (4, 0), (0, 1), (2, 1), (4.5, 1)]
    >>> up = [Component(f"U{i}", "upright", Tube([*p, 0], [*p, 4])) for i, p in enumerate(pos)]
    >>> design = ScaffoldModel(up)
    >>> T = RigidTransform.from_yaw_deg(30, translation=[5.0, -2.0, 0.0])
    >>> a = align_design(design, design.transformed(T))
    >>> a.n_inliers, np.allclose(a.transform.matrix, T.matrix, atol=1e-6)
    (6, True)
    """
    inl = check_positive(inlier_distance, name="inlier_distance")
    frac = check_range(min_fraction, name="min_fraction", low=0.0, high=1.0)
    if int(min_inliers) < 1:
        raise InvalidInputError(f"min_inliers must be >= 1; got {min_inliers}")
    gz = float(ground_z)
    if not np.isfinite(gz):
        raise InvalidInputError(f"ground_z must be finite; got {ground_z!r}")
    d_feet = _feet(design)
    s_list = _feet(as_built)[:, :2]
    if uprights is not None:
        given = as_points(uprights, dim=2, name="uprights")
        if len(given) and len(s_list):
            dist, _ = KDTree(np.ascontiguousarray(given)).query(np.ascontiguousarray(s_list), k=1)
            s_list = s_list[dist > inl]
        s_list = np.concatenate([given, s_list]) if len(s_list) else given
    s2 = np.ascontiguousarray(s_list, dtype=np.float64)
    nd, ns = len(d_feet), len(s2)
    if nd < 3 or ns < 3:
        which = "design" if nd < 3 else "scan"
        return AlignmentFailure(
            reason="too_few_uprights",
            message=(
                f"cannot align the design: the {which} has {min(nd, ns)} uprights (at least 3 "
                "needed); check that the design holds uprights and that the scan shows the "
                "scaffold's uprights"
            ),
            n_inliers=0,
            n_design=nd,
            n_scan=ns,
        )
    sd, ss = _typical_spacing(d_feet[:, :2]), _typical_spacing(s2)
    units = _units_check(sd, ss) if ss > 0 and sd > 0 else None
    if units is not None and (units[0] >= 5.0 or units[0] <= 0.2):
        return _units_failure(units, sd, ss, nd, ns)

    tree = KDTree(s2)
    ab = _samples(as_built, _SCAN_STEP)
    dst = _target(ab, ab.xyz.mean(axis=0)) if len(ab.xyz) else None
    fits = _align_one(design, s2, tree, dst, ground_z=gz, inlier=inl)
    mirrored = False
    if allow_mirror:
        mdesign = mirror_model(design)
        mfits = _align_one(mdesign, s2, tree, dst, ground_z=gz, inlier=inl)
        if mfits and (
            not fits
            or mfits[0].n_inliers > fits[0].n_inliers
            or (
                mfits[0].n_inliers == fits[0].n_inliers
                and mfits[0].agreement > fits[0].agreement + _MIRROR_MARGIN
            )
        ):
            fits, mirrored = mfits, True
    need = max(int(min_inliers), int(np.ceil(frac * nd)))
    best_n = fits[0].n_inliers if fits else 0
    if best_n < need:
        if units is not None:
            return _units_failure(units, sd, ss, nd, ns)
        return AlignmentFailure(
            reason="no_overlap",
            message=(
                f"the design does not fit the scan: at best {best_n} of {nd} design uprights "
                f"land within {inl * 100:.0f} cm of a scan upright (at least {need} needed); "
                "check that the design is of this scaffold and in metres"
            ),
            n_inliers=best_n,
            n_design=nd,
            n_scan=ns,
        )
    best = fits[0]
    warnings: list[str] = []
    if mirrored:
        warnings.append(
            "the design fits only mirrored (x -> -x): the drawing may be drawn from the other "
            "side, or the scaffold was built mirrored"
        )
    corners = _bbox_corners(_feet(mirror_model(design) if mirrored else design))
    ambiguous = False
    for alt in fits[1:]:
        if (
            alt.n_inliers >= best.n_inliers
            and alt.agreement >= best.agreement - _AGREE_TIE
            and _apart(alt.transform, best.transform, corners)
        ):
            ambiguous = True
            where = _describe(alt.transform, best.transform, corners.mean(axis=0))
            warnings.append(
                f"the alignment is ambiguous: the design fits as well {where} (a regular grid "
                "seen only in part); check the design's position"
            )
            break
    return Alignment(
        transform=best.transform,
        rmse=best.rmse,
        member_rmse=best.member_rmse,
        n_inliers=best.n_inliers,
        n_design=nd,
        n_scan=ns,
        mirrored=mirrored,
        ambiguous=ambiguous,
        warnings=tuple(warnings),
    )


def _units_failure(
    units: tuple[float, str | None], sd: float, ss: float, nd: int, ns: int
) -> AlignmentFailure:
    scale, unit = units
    if scale > 1 and unit is not None:
        hint = f"the design seems to be in {unit}: pass --design-units {unit}"
    elif scale > 1:
        hint = f"the design seems to be {scale:.0f}x too large: check its units"
    else:
        hint = (
            f"the design seems {1 / scale:.4g}x too small: check its units and the scan's (--units)"
        )
    return AlignmentFailure(
        reason="units",
        message=(
            f"the design's uprights stand {sd:.3g} apart, the scan's {ss:.3g} m (ratio "
            f"{sd / ss:.4g}); {hint}"
        ),
        n_inliers=0,
        n_design=nd,
        n_scan=ns,
        scale=float(scale),
        units=unit,
    )
