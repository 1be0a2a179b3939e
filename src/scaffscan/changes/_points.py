"""A scan's own points as evidence for a component one model has and the other has not.

Two detections of one scaffold differ: a base plate or a ledger found in one scan and not in
the other. Before such a component is called ``removed`` or ``added``, the scan whose model
lacks it is read again at its place, as a surveyor would:

- **shown**: the points lie on its surface within the scan's noise (on a tube's mantle along
  its centreline, on a board's face, on a base plate's top face above the local ground): it
  is there, the detector missed it;
- **seen empty**: the scanner's beams passed through its place (points behind it on the line
  from a known station), or, for a base plate, the bare ground shows in its footprint;
- neither (occluded, too few points, noise too large to tell a 6 mm plate from the ground):
  the scan does not show the place.

The component is cut into pieces (every ``ChangeParams.piece`` along a tube, a grid over a
board). A point counts for it only where it lies nearer its surface than any surface of the
model that describes the scan (a deck's underside on a ledger below it is the deck's); a
piece inside another component is not read, and only a piece more than
``ChangeParams.shared`` clear of every other component is tested for beams through it.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from scaffscan.changes._params import ChangeParams
from scaffscan.cloud import PointCloud
from scaffscan.errors import InvalidInputError
from scaffscan.model import Board, Component, ComponentKind, ScaffoldModel, Stair, Tube
from scaffscan.typing import BoolArray, FloatArray

__all__ = [
    "ModelPieces",
    "PointEvidence",
    "ScanPoints",
    "find_moved",
    "point_evidence",
    "refit_tube",
]

_Owner = Callable[[FloatArray], FloatArray]
"""How far each point (n, 3) lies from the nearest surface of the scan's own model."""

_REACH = 6.0
"""The points kept around the model's box, metres: the rays behind a place reach this far."""
_PLATE_RING = (0.15, 0.3)
"""The annulus around a base plate's centre whose points give the local ground, inner and
outer radius in plan, metres (the detector's, :class:`scaffscan.detect.BasePlateParams`)."""
_PLATE_THICKNESS = 0.006
"""A base plate's top face stands this far above the ground, metres."""
_SHELL = 0.03
"""The shell just outside a tube's mantle that must be clear of points for a tube found
shifted (:func:`find_moved`), metres."""
_MAX_SHELL = 0.2
"""The largest fraction of a shifted tube's pieces with points in that shell."""
_REFIT = 0.02
"""Points within this of a tube's mantle (or twice the surface tolerance, if more) refit its
axis, metres."""
_REFIT_POINTS = 20
"""Fewest points for a refit."""
_MAD_TO_SIGMA = 1.4826
"""The median absolute deviation of normal noise times this is its standard deviation."""
_NOISE_WINDOW = 0.03
"""Points within this of an upright's mantle measure the scan's noise, metres."""


class ScanPoints:
    """The points of one scan in its report's frame (metres), where its scanner stood, and the
    scan's noise measured on the report's uprights.

    Parameters
    ----------
    xyz : ndarray of shape (n, 3)
        The scan, in the frame of the report's model, metres.
    model : ScaffoldModel
        That report's as-built model: the points are kept within ``_REACH`` of it, and its
        uprights measure the noise.
    stations : ndarray of shape (k, 3), optional
        Where the scanner stood, same frame; ``None`` where not known (a SLAM map).
    station : ndarray of shape (n,), optional
        Which station saw each point (row of ``stations``); ``None`` where the file does not
        say.
    """

    def __init__(
        self,
        xyz: FloatArray,
        model: ScaffoldModel,
        *,
        stations: FloatArray | None = None,
        station: np.ndarray | None = None,
    ) -> None:
        xyz = np.asarray(xyz, dtype=np.float64)
        if xyz.ndim != 2 or xyz.shape[1] != 3:
            raise InvalidInputError(f"scan points must have shape (n, 3); got {xyz.shape}")
        keep = np.ones(len(xyz), dtype=bool)
        if len(model):
            lo, hi = _box(model)
            keep = np.asarray(((xyz >= lo - _REACH) & (xyz <= hi + _REACH)).all(axis=1))
        self.xyz = xyz[keep]
        self.tree = cKDTree(self.xyz if len(self.xyz) else np.zeros((1, 3)) + np.inf)
        heads = None if stations is None else np.asarray(stations, dtype=np.float64).reshape(-1, 3)
        self.stations = heads if heads is not None and len(heads) else None
        tag = None if station is None else np.asarray(station)[keep]
        self.tagged = (
            tag is not None
            and self.stations is not None
            and len(tag) == len(self.xyz)
            and bool(len(tag))
            and int(tag.max()) < len(self.stations)
            and int(tag.min()) >= 0
        )
        self.by_station: list[cKDTree] = []
        if self.stations is not None:
            if self.tagged and tag is not None:
                for i in range(len(self.stations)):
                    own = self.xyz[tag == i]
                    self.by_station.append(cKDTree(own if len(own) else np.zeros((1, 3)) + np.inf))
            else:
                self.by_station = [self.tree] * len(self.stations)
        self.noise = _noise(self, model)

    @classmethod
    def from_cloud(
        cls,
        cloud: PointCloud,
        model: ScaffoldModel,
        *,
        scale: float = 1.0,
        stations: FloatArray | None = None,
    ) -> ScanPoints:
        """From a cloud in the report's frame; ``scale`` takes its unit to metres (the
        stations are in the same unit); its ``station`` field, where there is one, says which
        station saw each point."""
        tag = np.asarray(cloud["station"]) if "station" in cloud else None
        heads = None if stations is None else np.asarray(stations, dtype=np.float64) * scale
        return cls(cloud.xyz * scale, model, stations=heads, station=tag)

    @property
    def basis(self) -> str:
        """``"points+stations"`` (surfaces and beams), ``"points"`` (surfaces only)."""
        return "points+stations" if self.stations is not None else "points"


@dataclass(frozen=True)
class PointEvidence:
    """What a scan's points say about one component's place.

    ``verdict`` is ``"present"`` (the points show it), ``"absent"`` (the scan saw the place
    empty) or ``"unseen"`` (neither); ``shown`` and ``through`` are the fractions of its free
    pieces on whose surface the scan has points and through which a beam passed (``None``
    where not measured: no stations, or a base plate, judged by its footprint); ``n_free``
    the pieces that count.
    """

    verdict: str
    shown: float
    through: float | None
    n_free: int
    why: str

    def to_dict(self) -> dict[str, float | str]:
        out: dict[str, float | str] = {
            "points": self.verdict,
            "shown": round(self.shown, 3),
            "n_free": self.n_free,
            "points_why": self.why,
        }
        if self.through is not None:
            out["through"] = round(self.through, 3)
        return out


def _box(model: ScaffoldModel) -> tuple[FloatArray, FloatArray]:
    pts = np.concatenate([_outline(c) for c in model.components])
    return pts.min(axis=0), pts.max(axis=0)


def _outline(c: Component) -> FloatArray:
    s = c.shape
    if isinstance(s, Tube):
        return np.array([s.start, s.end])
    return np.asarray(s.corners, dtype=np.float64)


def _noise(scan: ScanPoints, model: ScaffoldModel) -> float:
    """Radial noise on the uprights: 1.4826 x the median distance from their mantles of the
    points within ``_NOISE_WINDOW`` of them, metres (0 where none)."""
    res: list[FloatArray] = []
    for c in model.components:
        s = c.shape
        if c.kind != ComponentKind.UPRIGHT or not isinstance(s, Tube) or s.length < 1.0:
            continue
        r = s.diameter / 2
        xs = s.start + np.outer(np.linspace(0.2, 0.8, 7), s.end - s.start)
        idx = scan.tree.query_ball_point(xs, r + _NOISE_WINDOW)
        near = np.unique(np.concatenate([np.asarray(i, dtype=np.int64) for i in idx]))
        if not len(near):
            continue
        d = _axis_distance(scan.xyz[near], s) - r
        res.append(d[np.abs(d) <= _NOISE_WINDOW])
    if not res:
        return 0.0
    d = np.concatenate(res)
    return float(_MAD_TO_SIGMA * np.median(np.abs(d - np.median(d)))) if len(d) else 0.0


def _axis_distance(pts: FloatArray, t: Tube) -> FloatArray:
    w = pts - t.start
    u = t.direction
    return np.asarray(np.linalg.norm(w - np.outer(w @ u, u), axis=1))


def _tube_pieces(t: Tube, step: float) -> FloatArray:
    n = max(int(t.length // step), 1)
    s = (np.arange(n) + 0.5) * (t.length / n)
    return np.asarray(t.start + np.outer(s, t.direction))


def _board_pieces(b: Board | Stair, step: float) -> FloatArray:
    k = np.asarray(b.corners, dtype=np.float64)
    u, v = k[1] - k[0], k[3] - k[0]
    nu = max(int(np.linalg.norm(u) // step), 1)
    nv = max(int(np.linalg.norm(v) // step), 1)
    s, t = np.meshgrid((np.arange(nu) + 0.5) / nu, (np.arange(nv) + 0.5) / nv, indexing="ij")
    return np.asarray(k[0] + np.outer(s.ravel(), u) + np.outer(t.ravel(), v))


def _pieces(c: Component, step: float) -> tuple[FloatArray, float]:
    """The pieces (m, 3) of a component and its half-size across them (a tube's radius, a
    board's half thickness), metres."""
    s = c.shape
    if isinstance(s, Tube):
        return _tube_pieces(s, step), s.diameter / 2
    if isinstance(s, Board):
        return _board_pieces(s, step), s.thickness / 2
    return _board_pieces(s, step), 0.02


class ModelPieces:
    """The pieces of every component of one model, in one kd-tree: what a scan point near a
    component of the other model may belong to instead.

    Parameters
    ----------
    components : sequence of Component
    step : float
        The pieces' spacing, metres (half ``ChangeParams.piece``: finer than the pieces read).
    """

    def __init__(self, components: Sequence[Component], step: float) -> None:
        pts, rad, who = [], [], []
        for c in components:
            q, r = _pieces(c, step)
            pts.append(q)
            rad.append(np.full(len(q), r))
            who.extend([c.id] * len(q))
        self.pts = np.concatenate(pts) if pts else np.zeros((0, 3))
        self.radius = np.concatenate(rad) if rad else np.zeros(0)
        self.who = np.asarray(who, dtype=object)
        self.tree = cKDTree(self.pts if len(self.pts) else np.zeros((1, 3)) + np.inf)
        self.step = step

    def surface_distance(self, xyz: FloatArray, *, skip: str | None = None) -> FloatArray:
        """For each point (n, 3), how far the nearest component's surface lies (its nearest
        piece's distance less that piece's half-size; ``skip``: a component left out), metres;
        ``inf`` where none."""
        if not len(self.pts) or not len(xyz):
            return np.full(len(xyz), np.inf)
        k = min(8, len(self.pts))
        dist, idx = self.tree.query(xyz, k=k)
        dist, idx = dist.reshape(len(xyz), k), idx.reshape(len(xyz), k)
        gap = dist - self.radius[np.minimum(idx, len(self.pts) - 1)]
        if skip is not None:
            gap = np.where(self.who[np.minimum(idx, len(self.pts) - 1)] == skip, np.inf, gap)
        return np.asarray(gap.min(axis=1))


def _shown_tube(
    scan: ScanPoints, t: Tube, pts: FloatArray, tol: float, step: float, own: _Owner
) -> BoolArray:
    """Pieces whose slab across the axis holds a point on the mantle within ``tol``, nearer
    it by ``tol`` than any other component's surface."""
    r = t.diameter / 2
    u = t.direction
    hits = scan.tree.query_ball_point(pts, np.hypot(r + tol, step / 2))
    out = np.zeros(len(pts), dtype=bool)
    for i, h in enumerate(hits):
        if not h:
            continue
        q = scan.xyz[h]
        w = q - pts[i]
        along = w @ u
        gap = np.abs(np.linalg.norm(w - np.outer(along, u), axis=1) - r)
        on = gap <= tol
        if on.any():
            out[i] = bool((gap[on] + tol < own(q[on])).any())
    return out


def _shown_board(
    scan: ScanPoints, b: Board | Stair, pts: FloatArray, tol: float, step: float, own: _Owner
) -> BoolArray:
    """Pieces with a point on the board's faces within ``tol`` (the corners lie on one face,
    the other is its thickness away: a deck seen from below shows its underside), nearer them
    by ``tol`` than any other component's surface (a transom's top under a deck is the
    transom's)."""
    k = np.asarray(b.corners, dtype=np.float64)
    n = np.cross(k[1] - k[0], k[3] - k[0])
    n = n / max(float(np.linalg.norm(n)), 1e-12)
    half = b.thickness if isinstance(b, Board) else 0.04
    hits = scan.tree.query_ball_point(pts, float(np.hypot(half + tol, step / 2)))
    out = np.zeros(len(pts), dtype=bool)
    for i, h in enumerate(hits):
        if not h:
            continue
        q = scan.xyz[h]
        gap = np.maximum(np.abs((q - pts[i]) @ n) - half, 0.0)
        on = gap <= tol
        if on.any():
            out[i] = bool((gap[on] + tol < own(q[on])).any())
    return out


def _through(scan: ScanPoints, pts: FloatArray, radius: float, p: ChangeParams) -> BoolArray:
    """Pieces through whose place a station's beam passed: a point of that station lies
    behind the piece on the line from the station, farther than ``radius`` plus the noise
    beyond it, and the line from the station to it passes the piece within
    ``through_fraction`` of ``radius``."""
    out = np.zeros(len(pts), dtype=bool)
    if scan.stations is None or not len(pts):
        return out
    beyond = np.arange(radius + p.surface_tolerance(scan.noise) + 0.02, p.behind, p.piece)
    for head, tree in zip(scan.stations, scan.by_station, strict=True):
        ray = pts - head
        dist = np.linalg.norm(ray, axis=1)
        ok = dist > 0.3
        ray = ray / np.maximum(dist, 1e-9)[:, None]
        for d in beyond:
            todo = ok & ~out
            if not todo.any():
                break
            q = pts[todo] + d * ray[todo]
            # a point within rho of q: the line to it passes the piece within f * radius
            rho = p.through_fraction * radius * (dist[todo] + d) / dist[todo]
            got, _ = tree.query(q, k=1, distance_upper_bound=float(rho.max()))
            hit = np.asarray(got <= rho)
            idx = np.flatnonzero(todo)
            out[idx[hit]] = True
    return out


def _plate(scan: ScanPoints, c: Component, up: FloatArray, p: ChangeParams) -> PointEvidence:
    """A base plate by its footprint: the points in its square (its upright's mantle left
    out) stand ``_PLATE_THICKNESS`` above the local ground (the annulus around it) or lie on
    it; told apart only where the noise, over the footprint's points, is small enough."""
    b = c.shape
    if not isinstance(b, Board):
        raise InvalidInputError(f"{c.id}: a base plate must be a Board; got {type(b).__name__}")
    centre = np.asarray(b.centre)
    h = scan.tree.query_ball_point(centre, _PLATE_RING[1])
    q = scan.xyz[np.asarray(h, dtype=np.int64)] - centre
    height = q @ up
    plan = np.linalg.norm(q - np.outer(height, up), axis=1)
    low = np.abs(height) <= p.plate_band
    ring = low & (plan >= _PLATE_RING[0])
    k = np.asarray(b.corners, dtype=np.float64)
    inside = np.ones(len(q), dtype=bool)
    for side in (k[1] - k[0], k[3] - k[0]):
        inside &= np.abs(q @ side) <= 0.5 * float(side @ side)  # within the square, this way
    foot = low & inside & (plan >= p.plate_stem)
    n_ring, n_foot = int(ring.sum()), int(foot.sum())
    if n_ring < p.min_plate_points or n_foot < p.min_plate_points:
        return PointEvidence("unseen", 0.0, None, n_foot, "plate_too_few_points")
    ground = float(np.median(height[ring]))
    rise = height[foot] - ground
    mid = float(np.median(rise))
    sigma = max(scan.noise, 1e-4)
    error = _MAD_TO_SIGMA * sigma / np.sqrt(n_foot) + _MAD_TO_SIGMA * sigma / np.sqrt(n_ring)
    shown = float(np.mean(rise >= _PLATE_THICKNESS / 2))
    if error > _PLATE_THICKNESS / 4:
        return PointEvidence("unseen", shown, None, n_foot, "plate_noise")
    if mid >= _PLATE_THICKNESS / 2:
        return PointEvidence("present", shown, None, n_foot, "plate_top")
    return PointEvidence("absent", shown, None, n_foot, "plate_bare_ground")


def point_evidence(
    scan: ScanPoints,
    c: Component,
    others: ModelPieces,
    p: ChangeParams,
    *,
    up: FloatArray | None = None,
    skip: str | None = None,
) -> PointEvidence:
    """What ``scan`` shows at ``c``'s place (see the module doc).

    Parameters
    ----------
    scan : ScanPoints
        The scan read, in the frame ``c`` is given in.
    c : Component
        The component looked for.
    others : ModelPieces
        The components of the scan's own model: a point nearer one of them than ``c`` is
        theirs, and a piece within ``ChangeParams.shared`` of one is not free.
    p : ChangeParams
    up : ndarray of shape (3,), optional
        The vertical in that frame (default +z).
    skip : str, optional
        A component of ``others`` left out (``c`` itself, where the scan's own model has it).
    """
    vertical = np.array([0.0, 0.0, 1.0]) if up is None else np.asarray(up, dtype=np.float64)
    if c.kind == ComponentKind.BASE_PLATE and isinstance(c.shape, Board):
        return _plate(scan, c, vertical, p)
    pts, radius = _pieces(c, p.piece)
    gap = others.surface_distance(pts, skip=skip) - radius
    readable = gap > -radius  # the piece's axis is not inside another component
    n = int(readable.sum())
    if n < p.min_free:
        return PointEvidence("unseen", 0.0, None, n, "inside_other_components")
    pts, gap = pts[readable], gap[readable]
    tol = p.surface_tolerance(scan.noise)
    s = c.shape

    def own(q: FloatArray) -> FloatArray:
        return others.surface_distance(q, skip=skip)

    if isinstance(s, Tube):
        on = _shown_tube(scan, s, pts, tol, p.piece, own)
    else:
        on = _shown_board(scan, s, pts, tol, p.piece, own)
    shown = float(on.mean())
    if shown >= p.min_shown:
        return PointEvidence("present", shown, None, n, "points_on_surface")
    if scan.stations is None:
        why = "no_stations" if shown <= p.max_shown else "partly_shown"
        return PointEvidence("unseen", shown, None, n, why)
    free = (gap > p.shared) & ~on
    through = float(_through(scan, pts[free], radius, p).sum()) / n
    if shown > p.max_shown and shown >= p.through_ratio * through:
        # what the beams reached of its place is its surface: a deck seen from the ground
        # holds points in a third of its cells, a ledger under a deck on its lower half
        return PointEvidence("present", shown, through, n, "points_where_seen")
    if through >= p.min_through and through >= p.through_ratio * shown:
        return PointEvidence("absent", shown, through, n, "beams_through")
    return PointEvidence("unseen", shown, through, n, "occluded")


def _shell(
    scan: ScanPoints, t: Tube, pts: FloatArray, tol: float, step: float, own: _Owner
) -> BoolArray:
    """Pieces with points just outside the mantle (``2 tol`` to ``2 tol + _SHELL`` from it),
    none of another component: a surface the tube only touches (the ground, a wall, a board)
    shows points on its mantle too, and goes on beyond it, where air surrounds a tube."""
    r = t.diameter / 2
    u = t.direction
    hits = scan.tree.query_ball_point(pts, np.hypot(r + 2 * tol + _SHELL, step / 2))
    out = np.zeros(len(pts), dtype=bool)
    for i, h in enumerate(hits):
        if not h:
            continue
        q = scan.xyz[h]
        w = q - pts[i]
        along = w @ u
        gap = np.linalg.norm(w - np.outer(along, u), axis=1) - r
        ring = (gap > 2 * tol) & (gap <= 2 * tol + _SHELL) & (np.abs(along) <= step / 2)
        if ring.any():
            out[i] = bool((own(q[ring]) > tol).any())
    return out


def find_moved(
    scan: ScanPoints,
    c: Component,
    others: ModelPieces,
    before: ModelPieces,
    p: ChangeParams,
) -> tuple[FloatArray, PointEvidence] | None:
    """Where the scan's points show the tube ``c`` shifted across its axis by
    ``move_tolerance`` to ``max_move`` (a ledger re-set higher, a transom slid), its points
    not the scan's own model's: the shift (3,) and the evidence at the shifted place; ``None``
    where none is shown. A place where the earlier model (``before``, ``c`` left out) had a
    tube is not one: those points are that tube's.

    Every point near the axis votes for the axes it could lie on (a circle of the tube's
    radius around it, across the axis); the best-voted places, counted by the pieces along
    the axis that vote, are read as :func:`point_evidence` reads a place; of those its points
    show, the one with the fewest points just outside its mantle (``_SHELL``: a tube has air
    around it, the ground or a wall it would only touch goes on) wins.
    """
    s = c.shape
    if not isinstance(s, Tube) or not len(scan.xyz):
        return None
    r, u, tol = s.diameter / 2, s.direction, p.surface_tolerance(scan.noise)
    pts, _ = _pieces(c, p.piece)
    near = scan.tree.query_ball_point(pts, p.max_move + r + tol)
    idx = np.unique(np.concatenate([np.asarray(h, dtype=np.int64) for h in near]))
    if len(idx) < p.min_free:
        return None
    q = scan.xyz[idx]
    q = q[others.surface_distance(q) > tol]  # points of the scan's own components are theirs
    w = q - s.start
    along = w @ u
    q, w, along = (
        q[(along >= 0) & (along <= s.length)],
        w[(along >= 0) & (along <= s.length)],
        (along[(along >= 0) & (along <= s.length)]),
    )
    if len(q) < p.min_free:
        return None
    e1 = np.cross(u, [0.0, 0.0, 1.0] if abs(u[2]) < 0.9 else [1.0, 0.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(u, e1)
    xy = np.stack([w @ e1, w @ e2], axis=1)
    # across the axis a tube's points lie on an arc no wider than its diameter; a point with
    # others just beyond that width is on something larger (a wall, the ground, a deck)
    flat = cKDTree(xy)
    r1 = 2 * r + 3 * tol
    beyond = flat.query_ball_point(xy, r1 + _SHELL, return_length=True) - flat.query_ball_point(
        xy, r1, return_length=True
    )
    xy, along = xy[beyond == 0], along[beyond == 0]
    if len(xy) < p.min_free:
        return None
    ang = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    centres = xy[:, None, :] + r * np.stack([np.cos(ang), np.sin(ang)], axis=1)[None]
    cell = max(tol, 0.005)
    key = np.floor(centres / cell).astype(np.int64).reshape(-1, 2)
    piece = np.repeat((along // p.piece).astype(np.int64), len(ang))
    votes = np.unique(np.stack([key[:, 0], key[:, 1], piece], axis=1), axis=0)
    bins, count = np.unique(votes[:, :2], axis=0, return_counts=True)
    order = np.argsort(-count)
    best: tuple[FloatArray, PointEvidence] | None = None
    best_score = -np.inf
    for b in bins[order[:8]]:
        off2 = (b + 0.5) * cell
        shift = off2[0] * e1 + off2[1] * e2
        d = float(np.linalg.norm(shift))
        if d < p.move_tolerance or d > p.max_move:
            continue
        moved = Component(
            id=c.id, kind=c.kind, shape=Tube(start=s.start + shift, end=s.end + shift,
                                             diameter=s.diameter)
        )  # fmt: skip
        if (before.surface_distance(_pieces(moved, p.piece)[0], skip=c.id) < r).mean() > 0.5:
            continue  # the earlier model had a tube there
        e = point_evidence(scan, moved, others, p)
        if e.verdict != "present":
            continue
        ms = moved.shape
        if not isinstance(ms, Tube):
            continue
        mp, _ = _pieces(moved, p.piece)
        shell = float(_shell(scan, ms, mp, tol, p.piece, others.surface_distance).mean())
        score = e.shown - shell
        if shell <= _MAX_SHELL and (best is None or score > best_score):
            best, best_score = (shift, e), score
    return best


def refit_tube(
    scan: ScanPoints, t: Tube, others: ModelPieces, p: ChangeParams, *, skip: str | None = None
) -> Tube | None:
    """The tube's axis refitted on the scan's points, its radius and direction kept: the
    points within ``_REFIT`` of its mantle along its length (none of another component), the
    axis moved across itself to the least-squares circle centre (Gauss-Newton), ``None``
    where fewer than ``_REFIT_POINTS`` points or half its pieces hold none."""
    r, u = t.diameter / 2, t.direction
    window = max(_REFIT, 2 * p.surface_tolerance(scan.noise))
    pts, _ = _pieces(Component(id="_", kind=ComponentKind.LEDGER, shape=t), p.piece)
    near = scan.tree.query_ball_point(pts, np.hypot(r + window, p.piece / 2))
    idx = np.unique(np.concatenate([np.asarray(h, dtype=np.int64) for h in near]))
    if len(idx) < _REFIT_POINTS:
        return None
    q = scan.xyz[idx]
    w = q - t.start
    along = w @ u
    keep = (along >= 0) & (along <= t.length)
    q, w, along = q[keep], w[keep], along[keep]
    keep = others.surface_distance(q, skip=skip) > p.surface_tolerance(scan.noise)
    w, along = w[keep], along[keep]
    e1 = np.cross(u, [0.0, 0.0, 1.0] if abs(u[2]) < 0.9 else [1.0, 0.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(u, e1)
    xy = np.stack([w @ e1, w @ e2], axis=1)
    c = np.zeros(2)
    use = np.zeros(len(xy), dtype=bool)
    for _ in range(10):
        d = xy - c
        rho = np.maximum(np.linalg.norm(d, axis=1), 1e-9)
        use = np.abs(rho - r) <= window
        if use.sum() < _REFIT_POINTS:
            return None
        jac = -d[use] / rho[use, None]
        step, *_ = np.linalg.lstsq(jac, -(rho[use] - r), rcond=None)
        c = c + step
        if float(np.linalg.norm(step)) < 1e-4:
            break
    pieces = np.unique((along[use] // p.piece).astype(np.int64))
    if len(pieces) < 0.5 * len(pts):
        return None
    shift = c[0] * e1 + c[1] * e2
    return Tube(start=t.start + shift, end=t.end + shift, diameter=t.diameter)
