"""Registration of a survey of station scans, each in its scanner's frame: the coarse search
of every pair, verified and refined by point-to-plane ICP, then the poses of all stations
refined together over every overlapping pair (the pose graph), so that errors do not add up
along a chain."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from scaffscan.cloud import PointCloud
from scaffscan.errors import InvalidInputError
from scaffscan.geometry import RigidTransform
from scaffscan.register._coarse import PlanImages, candidates, grid_size, plan_images
from scaffscan.register._station_params import StationParams
from scaffscan.register._station_prep import (
    Station,
    icp_pair,
    match,
    prepare_station,
    see_through,
    small_motion,
)
from scaffscan.typing import FloatArray

__all__ = ["PairFit", "Registration", "UnplacedStation", "register_stations"]

MIN_STATION_POINTS = 1000
"""A station scan with fewer points than this cannot be registered (nothing to match)."""

MAX_NEAREST = 10.0
"""A scan in its scanner's frame has points within this of the origin (the ground or the deck
under the tripod), metres; a scan with none is in another frame."""


@dataclass(frozen=True)
class PairFit:
    """How two station scans fit together after registration.

    Attributes
    ----------
    a, b : int
        The two stations (their order in the survey), ``a < b``.
    overlap : float
        The larger of the fractions of one scan's sampled points lying on the other (within
        ``overlap_distance``, normals agreeing), in [0, 1].
    rmse : float
        RMS point-to-plane residual of those points, metres (inf where none).
    conflict : float
        The fraction of both scans' off-plane points, each in the other's view, lying where
        the other scanner saw through (a wrong fit puts many there), in [0, 1].
    used : bool
        The pair is an edge of the pose graph (it overlaps enough, with a small residual).
    """

    a: int
    b: int
    overlap: float
    rmse: float
    conflict: float
    used: bool

    def to_dict(self) -> dict[str, object]:
        return {
            "a": self.a,
            "b": self.b,
            "overlap": round(self.overlap, 4),
            "rmse": None if not np.isfinite(self.rmse) else round(self.rmse, 6),
            "conflict": round(self.conflict, 4),
            "used": self.used,
        }


@dataclass(frozen=True)
class UnplacedStation:
    """A station the registration could not place; falsy. ``reason`` is one line."""

    station: int
    reason: str

    def __bool__(self) -> bool:
        return False


@dataclass(frozen=True, eq=False)
class Registration:
    """The poses of a survey's stations; truthy when every station is placed.

    Attributes
    ----------
    poses : tuple of RigidTransform or None
        Station ``i``'s frame to the reference station's frame; None where unplaced.
    reference : int
        The station whose frame is the survey's (the first placed station).
    pairs : tuple of PairFit
        Every pair of stations tried, with its overlap and residual at the final poses.
    unplaced : tuple of UnplacedStation
        The stations left out, each with its reason.
    params : StationParams
    """

    poses: tuple[RigidTransform | None, ...]
    reference: int
    pairs: tuple[PairFit, ...]
    unplaced: tuple[UnplacedStation, ...] = ()
    params: StationParams = field(default_factory=StationParams)

    def __bool__(self) -> bool:
        return not self.unplaced

    def merge(self, scans: Sequence[PointCloud]) -> PointCloud:
        """Every point of the placed ``scans`` once, station by station in survey order, each
        station's points in their input order, moved into the survey's frame, with the field
        ``station`` (the index in ``scans``).

        Raises
        ------
        InvalidInputError
            ``scans`` is not the survey registered (another count), or a station is
            unplaced.
        """
        if len(scans) != len(self.poses):
            raise InvalidInputError(
                f"merge needs the {len(self.poses)} scans registered; got {len(scans)}"
            )
        if self.unplaced:
            raise InvalidInputError(self.unplaced[0].reason)
        parts = []
        for i, (cloud, pose) in enumerate(zip(scans, self.poses, strict=True)):
            assert pose is not None  # no unplaced station, checked above
            moved = cloud.transformed(pose)
            parts.append(moved.with_fields(station=np.full(len(cloud), i, dtype=np.int16)))
        return PointCloud.concat(parts)

    def to_dict(self, names: Sequence[str] | None = None) -> dict[str, Any]:
        """The poses (4 x 4 row-major matrices and the scanner positions), the pairs and the
        unplaced stations, for ``poses.json``; ``names`` (one a station) adds ``file``."""
        stations: list[dict[str, Any]] = []
        for i, pose in enumerate(self.poses):
            named = {} if names is None else {"file": names[i]}
            if pose is None:
                stations.append({"station": i, **named, "placed": False})
                continue
            yaw = float(np.degrees(np.arctan2(pose.rotation[1, 0], pose.rotation[0, 0])))
            stations.append(
                {
                    "station": i,
                    **named,
                    "placed": True,
                    "matrix": [[float(v) for v in row] for row in pose.matrix],
                    "position": [float(v) for v in pose.translation],
                    "yaw_deg": yaw,
                }
            )
        return {
            "reference": self.reference,
            "stations": stations,
            "pairs": [p.to_dict() for p in self.pairs],
            "unplaced": [{"station": u.station, "reason": u.reason} for u in self.unplaced],
        }


def register_stations(
    scans: Sequence[PointCloud | FloatArray],
    *,
    params: StationParams | None = None,
    progress: Callable[[float], None] | None = None,
) -> Registration:
    """Register station scans of one site, each in its scanner's frame, with no initial pose.

    The scanners are taken as levelled (z up, as a compensator leaves them); the heading and
    the position of each are unknown. Each scan is thinned (``fine_voxel``) and given normals;
    its heading relative to the scaffold's axes is the peak of its horizontal normals modulo
    90°. For every pair, the plan correlation of the two scans' vertical structure under each
    quarter turn gives candidate poses (see :mod:`scaffscan.register._coarse`); each is verified
    by a short ICP, the best refined by point-to-plane ICP in 6 degrees of freedom. Pairs that
    overlap (``min_overlap``, ``max_rmse``) are the edges of a pose graph: a spanning tree of
    the best overlaps gives the first poses, and a joint point-to-plane refinement of every
    station over every edge the final ones (the reference station fixed).

    Parameters
    ----------
    scans : sequence of PointCloud or ndarray of shape (n, 3)
        Two or more scans, each in its scanner's frame (the scanner at the origin, as
        scanners write their scans; the lines of sight and the normals' sides come from it),
        metres.
    params : StationParams, optional
    progress : callable, optional
        Called with the fraction of the work done, in (0, 1].

    Returns
    -------
    Registration
        Falsy where a station could not be placed; ``unplaced`` says which and why.

    Raises
    ------
    InvalidInputError
        Fewer than two scans, a scan of the wrong shape or with NaN, fewer than
        :data:`MIN_STATION_POINTS` points in a scan, or a scan with no point within
        :data:`MAX_NEAREST` of its origin (not in its scanner's frame).
    """
    prm = StationParams() if params is None else params
    if not isinstance(prm, StationParams):
        raise InvalidInputError(f"params must be a StationParams; got {type(prm).__name__}")
    xyzs = [_scan_points(s, i) for i, s in enumerate(scans)]
    if len(xyzs) < 2:
        raise InvalidInputError(f"registration needs at least two station scans; got {len(xyzs)}")
    tell = progress if progress is not None else (lambda f: None)
    n = len(xyzs)
    stations = [prepare_station(x, prm, prm.sample_seed + i) for i, x in enumerate(xyzs)]
    tell(0.25)
    size = grid_size(stations, prm)
    images = [plan_images(st, size, prm) for st in stations]
    tell(0.3)
    fits: dict[tuple[int, int], Fit] = {}
    n_pairs = n * (n - 1) // 2
    done = 0
    for a in range(n):
        for b in range(a + 1, n):
            fits[(a, b)] = _fit_pair(stations[a], stations[b], images[a], images[b], size, prm)
            done += 1
            tell(0.3 + 0.5 * done / n_pairs)
    edges = {
        k: v
        for k, v in fits.items()
        if v[1] >= prm.min_overlap and v[2] <= prm.max_rmse and v[3] <= prm.max_conflict
    }
    for _ in range(prm.graph_rounds):
        reference, poses, unplaced = _spanning_tree(n, edges, fits, prm)
        placed = [i for i in range(n) if poses[i] is not None]
        used = [(a, b) for (a, b) in edges if a in placed and b in placed]
        used = [e for e in used if _agrees(poses, e, edges[e][0], prm)]
        final = _joint_refine(stations, poses, used, reference, prm)
        # an edge that conflicts at the joint poses was a wrong fit: drop it and start again
        wrong = []
        for a, b in used:
            pa, pb = final[a], final[b]
            if pa is not None and pb is not None:
                rel = pa.inverse() @ pb
                if _conflict(stations[a], stations[b], rel, prm) > prm.max_conflict:
                    wrong.append((a, b))
        if not wrong:
            break
        for e in wrong:
            edges.pop(e)
    tell(0.95)
    pairs = []
    for (a, b), (_, ov, rms, con) in sorted(fits.items()):
        pa, pb = final[a], final[b]
        if pa is not None and pb is not None:
            ov, rms = _overlap(stations[a], stations[b], pa.inverse() @ pb, prm)
            con = _conflict(stations[a], stations[b], pa.inverse() @ pb, prm)
        pairs.append(PairFit(a, b, ov, rms, con, (a, b) in used))
    tell(1.0)
    return Registration(tuple(final), reference, tuple(pairs), tuple(unplaced), prm)


def _scan_points(scan: PointCloud | FloatArray, i: int) -> FloatArray:
    xyz = scan.xyz if isinstance(scan, PointCloud) else np.asarray(scan, dtype=np.float64)
    if xyz.ndim != 2 or xyz.shape[1] != 3:
        raise InvalidInputError(f"station {i}: points must have shape (n, 3); got {xyz.shape}")
    if not np.isfinite(xyz).all():
        raise InvalidInputError(f"station {i}: holds NaN or Inf coordinates; drop them first")
    if len(xyz) < MIN_STATION_POINTS:
        raise InvalidInputError(
            f"station {i}: holds {len(xyz)} points; a station scan needs at least "
            f"{MIN_STATION_POINTS} to be registered"
        )
    nearest = float(np.sqrt((xyz**2).sum(axis=1).min()))
    if nearest > MAX_NEAREST:
        raise InvalidInputError(
            f"station {i}: its nearest point lies {nearest:.0f} m from the origin; give each "
            "scan in its scanner's frame (the scanner at the origin, as it writes them)"
        )
    return np.ascontiguousarray(xyz, dtype=np.float64)


Fit = tuple[RigidTransform, float, float, float]
"""A pair's transform (b -> a), overlap, RMS residual (metres) and conflict fraction."""


def _fit_pair(
    sa: Station, sb: Station, ia: PlanImages, ib: PlanImages, size: int, prm: StationParams
) -> Fit:
    """Station ``sb``'s frame to ``sa``'s: of the candidates verified by a short ICP, the one
    with the fewest points where the other scanner saw through, refined; its overlap, residual
    and conflict (0, inf and 1 where no candidate holds)."""
    best: tuple[float, RigidTransform] | None = None
    for _, T0 in candidates(ia, ib, size, prm):
        T, _, rms = icp_pair(
            sb, sa, T0, n_points=prm.verify_points, gates=prm.verify_gates, params=prm,
            use_normals=True,
        )  # fmt: skip
        if not np.isfinite(rms):
            continue
        c = _conflict(sa, sb, T, prm)
        if best is None or c < best[0]:
            best = (c, T)
    if best is None:
        return RigidTransform(), 0.0, float("inf"), 1.0
    T, _, _ = icp_pair(
        sb, sa, best[1], n_points=prm.fine_points, gates=prm.fine_gates, params=prm,
        use_normals=True,
    )  # fmt: skip
    ov, rms = _overlap(sa, sb, T, prm)
    return T, ov, rms, _conflict(sa, sb, T, prm)


def _conflict(sa: Station, sb: Station, T: RigidTransform, prm: StationParams) -> float:
    """The fraction of both stations' off-plane points (``verify_points`` of each), in the
    other's view under ``T`` (b -> a), that lie where the other scanner saw through (1 where
    fewer than ``min_matches`` are in view)."""
    through, known = 0, 0
    for src, dst, M in ((sb, sa, T), (sa, sb, T.inverse())):
        rows = src.distinct[: prm.verify_points]
        p = src.xyz[rows] @ M.rotation.T + M.translation
        t, k = see_through(p, src.normal[rows] @ M.rotation.T, dst, prm)
        through += t
        known += k
    return through / known if known >= prm.min_matches else 1.0


def _overlap(
    sa: Station, sb: Station, T: RigidTransform, prm: StationParams
) -> tuple[float, float]:
    """The overlap of stations ``a`` and ``b`` under ``T`` (b -> a) and its RMS residual."""
    best, sq, cnt = 0.0, 0.0, 0
    for src, dst, M in ((sb, sa, T), (sa, sb, T.inverse())):
        rows = src.sample[: prm.fine_points]
        p = src.xyz[rows] @ M.rotation.T + M.translation
        pn = src.normal[rows] @ M.rotation.T
        i, j = match(p, pn, dst, prm.overlap_distance, prm)
        best = max(best, len(i) / max(len(rows), 1))
        e = np.einsum("ni,ni->n", dst.normal[j], p[i] - dst.xyz[j])
        sq += float((e**2).sum())
        cnt += len(i)
    return best, (float(np.sqrt(sq / cnt)) if cnt else float("inf"))


def _agrees(
    poses: list[RigidTransform | None],
    edge: tuple[int, int],
    T: RigidTransform,
    prm: StationParams,
) -> bool:
    """Whether the edge's transform ``T`` (b -> a) agrees with the first poses: station b's
    scanner within ``max_disagreement`` metres, and its rotation within
    ``max_disagreement_deg``."""
    pa, pb = poses[edge[0]], poses[edge[1]]
    if pa is None or pb is None:
        return False
    diff = (pa @ T).inverse() @ pb
    return (
        float(np.linalg.norm(diff.translation)) <= prm.max_disagreement
        and diff.angle_deg <= prm.max_disagreement_deg
    )


def _spanning_tree(
    n: int,
    edges: dict[tuple[int, int], Fit],
    fits: dict[tuple[int, int], Fit],
    prm: StationParams,
) -> tuple[int, list[RigidTransform | None], list[UnplacedStation]]:
    """First poses from the maximum spanning tree of the overlaps, grown from the first
    station of the largest connected group; the stations outside it, with their reasons."""
    nbr: dict[int, list[tuple[float, int, RigidTransform]]] = {i: [] for i in range(n)}
    for (a, b), (T, ov, _, _) in edges.items():
        nbr[a].append((ov, b, T))  # T: b -> a
        nbr[b].append((ov, a, T.inverse()))
    seen: set[int] = set()
    groups = []
    for s in range(n):
        if s in seen:
            continue
        stack, group = [s], []
        seen.add(s)
        while stack:
            u = stack.pop()
            group.append(u)
            for _, v, _ in nbr[u]:
                if v not in seen:
                    seen.add(v)
                    stack.append(v)
        groups.append(sorted(group))
    main = max(groups, key=lambda g: (len(g), -g[0]))
    reference = main[0]
    poses: list[RigidTransform | None] = [None] * n
    poses[reference] = RigidTransform()
    frontier = [(ov, reference, v, T) for ov, v, T in nbr[reference]]
    while frontier:
        frontier.sort(key=lambda f: f[0])
        _, u, v, T = frontier.pop()
        if poses[v] is not None:
            continue
        pu = poses[u]
        assert pu is not None
        poses[v] = pu @ T  # v -> u -> reference
        frontier.extend((ov, v, w, Tw) for ov, w, Tw in nbr[v] if poses[w] is None)
    unplaced = []
    for i in range(n):
        if poses[i] is not None:
            continue
        best = max(
            ((fits[(min(i, j), max(i, j))][1], j) for j in range(n) if j != i),
            default=(0.0, -1),
        )
        if not nbr[i]:
            why = (
                f"station {i} overlaps no other station (best {100 * best[0]:.0f} % with "
                f"station {best[1]}, {100 * prm.min_overlap:.0f} % needed); scan it again from "
                "a place that sees part of another station's view, or leave it out"
            )
        else:
            why = (
                f"station {i} overlaps only stations ({', '.join(str(v) for _, v, _ in nbr[i])})"
                f" that overlap none of station {reference}'s group; add a station that links "
                "the two groups"
            )
        unplaced.append(UnplacedStation(i, why))
    return reference, poses, unplaced


def _joint_refine(
    stations: list[Station],
    poses: list[RigidTransform | None],
    edges: list[tuple[int, int]],
    reference: int,
    prm: StationParams,
) -> list[RigidTransform | None]:
    """Refine every placed station's pose together, point-to-plane over every edge in both
    directions, the reference fixed."""
    placed = [i for i, p in enumerate(poses) if p is not None]
    if len(placed) < 2 or not edges:
        return list(poses)
    slot = {s: k for k, s in enumerate(x for x in placed if x != reference)}
    P: dict[int, RigidTransform] = {i: p for i, p in enumerate(poses) if p is not None}
    centre = np.mean([P[i].translation for i in placed], axis=0)
    m = 6 * len(slot)
    for gate in prm.graph_gates:
        H = np.zeros((m, m))
        g = np.zeros(m)
        for a, b in edges:
            for src, dst in ((a, b), (b, a)):
                Ps, Pd = P[src], P[dst]
                st, dt = stations[src], stations[dst]
                rows = st.sample[: prm.fine_points]
                M = Pd.inverse() @ Ps
                p = st.xyz[rows] @ M.rotation.T + M.translation
                pn = st.normal[rows] @ M.rotation.T
                i, j = match(p, pn, dt, gate, prm)
                if len(i) < prm.min_matches:
                    continue
                pw = Pd.apply(p[i]) - centre
                qw = Pd.apply(dt.xyz[j]) - centre
                nw = dt.normal[j] @ Pd.rotation.T
                e = np.einsum("ni,ni->n", nw, pw - qw)
                Js = np.hstack([np.cross(pw, nw), nw])
                Jd = -np.hstack([np.cross(qw, nw), nw])
                for u, Ju in ((src, Js), (dst, Jd)):
                    if u not in slot:
                        continue
                    su = slice(6 * slot[u], 6 * slot[u] + 6)
                    g[su] += Ju.T @ e
                    for v, Jv in ((src, Js), (dst, Jd)):
                        if v in slot:
                            sv = slice(6 * slot[v], 6 * slot[v] + 6)
                            H[su, sv] += Ju.T @ Jv
        H += np.eye(m) * 1e-9 * max(float(np.trace(H)), 1.0)
        xi = -np.linalg.solve(H, g)
        for s, k in slot.items():
            step = small_motion(np.asarray(xi[6 * k : 6 * k + 6], dtype=np.float64))
            about = RigidTransform(
                rotation=step.rotation,
                translation=step.translation + centre - step.rotation @ centre,
            )
            P[s] = about @ P[s]
        if float(np.abs(xi).max()) < prm.converged:
            break
    return [P.get(i) for i in range(len(poses))]
