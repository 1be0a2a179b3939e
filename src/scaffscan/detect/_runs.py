"""Runs of a scaffold that is not one straight façade: an L, a U or a closed plan round a
building, a tower beside a run.

The per-bay detectors (:func:`assign_roles`, :func:`detect_bays`, the platforms and toe-boards)
model one straight run in a frame with x along it and +y away from the building. This step
splits the tubes into runs so that each run is detected in its own such frame, and merges what
they found into one model:

1. **Columns.** Tubes within ``RunParams.vertical_deg`` of the vertical and at least
   ``RunParams.min_upright_length`` long are grouped in plan (``RunParams.column_merge``).
2. **Directions.** The plan directions of the horizontal tubes, modulo 180°, weighted by length:
   every peak with ``RunParams.min_direction_share`` of the largest one's length.
3. **Candidate runs.** Along each direction the columns' offsets across it are clustered into
   upright lines; two lines ``RunParams.width_range`` apart are a run where at least two of their
   columns pair up (a column on each line at one place along it, ``RunParams.pair_tolerance``):
   its columns are those pairs (a corner standard pairs in both runs; a column standing on one
   run's line but paired only across the other run is that other run's).
4. **Choice.** Candidates with more bays first (then the longer, then the narrower); one is
   kept where its plan rectangle overlaps the rectangles kept before by less than
   ``RunParams.max_overlap`` of its area and it brings ``RunParams.min_new_columns`` columns
   no kept run holds. A scene with one run keeps one.
5. **Frames.** The run along the levelled frame's x with its lines on the +y side of the wall
   keeps that frame (a straight scaffold is detected exactly as before); any other run's frame
   turns its direction onto +x with +y towards its outer line (the line further from the
   building face, where one is seen behind the inner line, else the line carrying more
   horizontal tube length: the guardrails stand on the outer side), its wall at y = 0 where one
   is seen.

:func:`merge_runs` brings each run's components and bays back to the levelled frame, keeps one
copy of what two runs both found at a corner (the shared standard, the inner ledger of one run
that is the first transom line of the next), and numbers components and bays across runs.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from scaffscan.detect._param_check import check_param_fields
from scaffscan.detect._role_grid import clusters_1d, plan_groups
from scaffscan.detect._types import TubeFit
from scaffscan.geometry import RigidTransform
from scaffscan.model import Bay, Board, Component, ComponentKind, Tube
from scaffscan.typing import FloatArray

__all__ = ["Run", "RunParams", "find_runs", "merge_runs"]


@dataclass(frozen=True, kw_only=True)
class RunParams:
    """The thresholds of :func:`find_runs` and :func:`merge_runs`, metres unless named
    otherwise.

    Examples
    --------
    >>> RunParams().width_range
    (0.4, 1.6)
    """

    vertical_deg: float = 10.0
    """A tube within this of the vertical is an upright, degrees."""
    horizontal_deg: float = 6.0
    """A tube within this of the horizontal is a horizontal, degrees."""
    min_upright_length: float = 1.0
    """Uprights shorter than this (a post, a person, a fragment) make no column."""
    min_horizontal_length: float = 0.3
    """Horizontals shorter than this say no direction."""
    column_merge: float = 0.12
    """Uprights whose plan positions lie within this are one column."""
    direction_bin_deg: float = 1.0
    """Bin of the direction histogram, degrees."""
    direction_window_deg: float = 3.0
    """A direction peak is refined over the directions within this of it, degrees."""
    direction_apart_deg: float = 10.0
    """Direction peaks closer than this are one, degrees."""
    min_direction_share: float = 0.15
    """A direction carries at least this share of the strongest direction's tube length."""
    line_gap: float = 0.08
    """Columns whose offsets across a direction lie within this are on one upright line."""
    width_range: tuple[float, float] = (0.4, 1.6)
    """A run's two upright lines lie this far apart (a bay's width)."""
    pair_tolerance: float = 0.12
    """Two columns, one on each line, pair up where they lie this close along the run."""
    max_overlap: float = 0.1
    """A run may overlap the runs kept before it by this share of its plan area."""
    min_new_columns: int = 3
    """A run brings at least this many columns no kept run holds (a corner shares one)."""
    along_margin: float = 0.25
    """A tube belongs to a run whose rectangle, grown by this along the run, holds its middle."""
    inner_margin: float = 0.25
    """... grown by this past the inner line (towards the building)..."""
    outer_margin: float = 1.5
    """... and by this past the outer line (guardrails, toe-boards, rakers)."""
    main_deg: float = 5.0
    """A run within this of the levelled frame's x keeps that frame, degrees."""
    wall_search: float = 1.5
    """A run's wall is looked for this far behind its inner line."""
    wall_bin: float = 0.02
    """Bins of the wall search, metres."""
    min_wall_points: int = 200
    """The wall's bin holds at least this many points of the wall mask."""
    same_upright: float = 0.1
    """Uprights of two runs this close in plan are one (a corner standard)."""
    same_line: float = 0.04
    """A horizontal of a later run whose axis lies this close to an earlier run's member..."""
    same_share: float = 0.7
    """... over this share of its length is that member (counted once)."""
    same_board: float = 0.1
    """Boards of two runs whose centres lie this close in plan and height are one."""

    def __post_init__(self) -> None:
        check_param_fields(self)


@dataclass(frozen=True, eq=False)
class Run:
    """One straight run of a scaffold.

    ``to_run`` maps the levelled frame to the run's own (x along the run, +y away from the
    building, the wall at y = 0 where ``wall`` is not ``None``); ``direction_deg`` is its
    direction in the levelled frame's plan, degrees; ``columns`` (k, 2) its columns' plan
    positions in the levelled frame; ``tubes`` the indices of the tubes it is detected from;
    ``span`` its extent along x and ``lines`` its inner and outer lines' y, in its frame.
    """

    id: int
    to_run: RigidTransform
    direction_deg: float
    columns: FloatArray
    tubes: tuple[int, ...]
    span: tuple[float, float]
    lines: tuple[float, float]
    wall: float | None

    @property
    def is_main(self) -> bool:
        """Whether the run keeps the levelled frame."""
        return bool(
            np.allclose(self.to_run.rotation, np.eye(3)) and np.allclose(self.to_run.translation, 0)
        )


@dataclass(frozen=True)
class _Candidate:
    theta: float
    cols: tuple[int, ...]
    span: tuple[float, float]
    lines: tuple[float, float]
    n_bays: int

    @property
    def width(self) -> float:
        return abs(self.lines[1] - self.lines[0])

    def corners(self) -> FloatArray:
        u = np.array([np.cos(self.theta), np.sin(self.theta)])
        n = np.array([-u[1], u[0]])
        return np.array(
            [
                s * u + o * n
                for s, o in (
                    (self.span[0], self.lines[0]),
                    (self.span[1], self.lines[0]),
                    (self.span[1], self.lines[1]),
                    (self.span[0], self.lines[1]),
                )
            ]
        )


def find_runs(
    tubes: Sequence[TubeFit],
    *,
    wall: FloatArray | None = None,
    wall_y: float | None = None,
    params: RunParams | None = None,
) -> list[Run]:
    """Split a scaffold's tubes into straight runs, each with its own frame.

    Parameters
    ----------
    tubes : sequence of TubeFit
        From :func:`detect_tubes`, in the levelled frame (z up, metres).
    wall : ndarray of shape (m, 3), optional
        Points of the building's faces (the levelled cloud's wall mask): a run's wall is the
        plane parallel to it behind its inner line that holds most of them.
    wall_y : float, optional
        The levelled frame's wall (y = 0 after :func:`level_cloud`), where one was seen.
    params : RunParams, optional
        The thresholds; the defaults are the tuned ones.

    Returns
    -------
    list of Run
        Longest first; one run for a straight scaffold, none where no two upright lines pair.

    Examples
    --------
    >>> from scaffscan.model import Tube
    >>> def fit(a, b):
    ...     return TubeFit(Tube(np.array(a, float), np.array(b, float)), np.zeros(0, np.int64),
    ...                    0.001, 10, 10)
    >>> ups = [fit([x, y, 0], [x, y, 2]) for x in (0, 2, 4) for y in (0.3, 1.0)]
    >>> leds = [fit([x, y, 1], [x + 2, y, 1]) for x in (0, 2) for y in (0.3, 1.0)]
    >>> [len(r.columns) for r in find_runs(ups + leds)]
    [6]
    """
    prm = RunParams() if params is None else params
    cols, col_of = _columns(tubes, prm)
    if len(cols) < 4:
        return []
    thetas = _directions(tubes, prm)
    cands = [c for th in thetas for c in _candidates(cols, th, prm)]
    cands.sort(key=lambda c: (-c.n_bays, -(c.span[1] - c.span[0]), c.width))
    kept: list[_Candidate] = []
    held: set[int] = set()
    for c in cands:
        if len(set(c.cols) - held) < prm.min_new_columns:
            continue
        area = (c.span[1] - c.span[0]) * c.width
        over = sum(_overlap(c.corners(), k.corners()) for k in kept)
        if area <= 0 or over > prm.max_overlap * area:
            continue
        kept.append(c)
        held |= set(c.cols)
    runs = [_run(k + 1, c, cols, tubes, wall, wall_y, prm) for k, c in enumerate(kept)]
    col_runs: dict[int, list[int]] = {}
    for k, c in enumerate(kept):
        for j in c.cols:
            col_runs.setdefault(j, []).append(k)
    members: list[list[int]] = [[] for _ in runs]
    for i, tf in enumerate(tubes):
        j = int(col_of[i])
        if j >= 0 and j in col_runs:
            for k in col_runs[j]:
                members[k].append(i)
            continue
        for k, r in enumerate(runs):
            if _holds(r, tf.tube, prm):
                members[k].append(i)
    return [replace(r, tubes=tuple(m)) for r, m in zip(runs, members, strict=True)]


def _columns(tubes: Sequence[TubeFit], prm: RunParams) -> tuple[FloatArray, np.ndarray]:
    """Column plan positions (k, 2) and each tube's column (n,), -1 for none."""
    col_of = np.full(len(tubes), -1, dtype=np.int64)
    idx, xy = [], []
    cos_v = np.cos(np.radians(prm.vertical_deg))
    for i, tf in enumerate(tubes):
        d = tf.tube.end - tf.tube.start
        length = float(np.linalg.norm(d))
        if length >= prm.min_upright_length and abs(d[2]) >= cos_v * length:
            idx.append(i)
            xy.append(tf.tube.centre[:2])
    if not idx:
        return np.zeros((0, 2)), col_of
    pts = np.array(xy)
    lab = plan_groups(pts, prm.column_merge)
    _, inv = np.unique(lab, return_inverse=True)
    cols = np.array([pts[inv == k].mean(axis=0) for k in range(int(inv.max()) + 1)])
    col_of[np.array(idx)] = inv
    return cols, col_of


def _directions(tubes: Sequence[TubeFit], prm: RunParams) -> list[float]:
    """The horizontals' dominant plan directions, radians in [0, pi)."""
    sin_h = np.sin(np.radians(prm.horizontal_deg))
    ang, w = [], []
    for tf in tubes:
        d = tf.tube.end - tf.tube.start
        length = float(np.linalg.norm(d))
        if length >= prm.min_horizontal_length and abs(d[2]) <= sin_h * length:
            ang.append(float(np.arctan2(d[1], d[0]) % np.pi))
            w.append(length)
    if not ang:
        return []
    a, wt = np.array(ang), np.array(w)
    nb = round(180.0 / prm.direction_bin_deg)
    hist, _ = np.histogram(a, bins=nb, range=(0.0, np.pi), weights=wt)
    out: list[float] = []
    apart = np.radians(prm.direction_apart_deg)
    window = np.radians(prm.direction_window_deg)
    top = None
    for _ in range(8):
        j = int(np.argmax(hist))
        if hist[j] <= 0 or (top is not None and hist[j] < prm.min_direction_share * top):
            break
        centre = (j + 0.5) * np.pi / nb
        dev = np.angle(np.exp(2j * (a - centre))) / 2
        near = np.abs(dev) <= window
        theta = float((centre + np.average(dev[near], weights=wt[near])) % np.pi)
        weight = float(wt[np.abs(np.angle(np.exp(2j * (a - theta))) / 2) <= window].sum())
        top = weight if top is None else top
        if weight >= prm.min_direction_share * top:
            out.append(theta)
        centres = (np.arange(nb) + 0.5) * np.pi / nb
        far = np.abs(np.angle(np.exp(2j * (centres - theta))) / 2)
        hist[far < apart] = 0.0
    return out


def _candidates(cols: FloatArray, theta: float, prm: RunParams) -> list[_Candidate]:
    """Runs along ``theta``: pairs of upright lines a bay's width apart whose columns pair."""
    u = np.array([np.cos(theta), np.sin(theta)])
    n = np.array([-u[1], u[0]])
    s, o = cols @ u, cols @ n
    lab, med = clusters_1d(o, prm.line_gap)
    out: list[_Candidate] = []
    lo, hi = prm.width_range
    for i in range(len(med)):
        for j in range(i + 1, len(med)):
            width = abs(float(med[j] - med[i]))
            if not lo <= width <= hi:
                continue
            a, b = np.flatnonzero(lab == i), np.flatnonzero(lab == j)
            pairs = [
                (int(p), int(b[np.argmin(np.abs(s[b] - s[p]))]))
                for p in a
                if np.abs(s[b] - s[p]).min() <= prm.pair_tolerance
            ]
            if len(pairs) < 2:
                continue
            at = np.array([s[p] for p, _ in pairs])
            pos, _ = clusters_1d(at, prm.pair_tolerance)
            if pos.max() < 1:
                continue
            members = tuple(sorted({c for pq in pairs for c in pq}))
            out.append(
                _Candidate(
                    theta=theta,
                    cols=members,
                    span=(float(at.min()), float(at.max())),
                    lines=(float(med[i]), float(med[j])),
                    n_bays=int(pos.max()),
                )
            )
    return out


def _overlap(p: FloatArray, q: FloatArray) -> float:
    """Area of the intersection of two convex plan quadrilaterals (4, 2), m²."""
    poly = [tuple(v) for v in p]
    for k in range(len(q)):
        a, b = q[k], q[(k + 1) % len(q)]
        edge = b - a
        centre = q.mean(axis=0)
        sign = np.sign(edge[0] * (centre[1] - a[1]) - edge[1] * (centre[0] - a[0]))
        nxt: list[tuple[float, float]] = []
        for m in range(len(poly)):
            c, d = np.array(poly[m]), np.array(poly[(m + 1) % len(poly)])
            fc = sign * (edge[0] * (c[1] - a[1]) - edge[1] * (c[0] - a[0]))
            fd = sign * (edge[0] * (d[1] - a[1]) - edge[1] * (d[0] - a[0]))
            if fc >= 0:
                nxt.append((float(c[0]), float(c[1])))
            if fc * fd < 0:
                t = fc / (fc - fd)
                x = c + t * (d - c)
                nxt.append((float(x[0]), float(x[1])))
        poly = nxt
        if not poly:
            return 0.0
    xy = np.array(poly)
    x, y = xy[:, 0], xy[:, 1]
    return 0.5 * abs(float(x @ np.roll(y, -1) - y @ np.roll(x, -1)))


def _run(
    k: int,
    c: _Candidate,
    cols: FloatArray,
    tubes: Sequence[TubeFit],
    wall: FloatArray | None,
    wall_y: float | None,
    prm: RunParams,
) -> Run:
    """The run of candidate ``c`` in its own frame."""
    theta = c.theta
    mine = cols[list(c.cols)]
    # the levelled frame itself where the run lies along x on the +y side of its wall
    along_x = abs(np.angle(np.exp(2j * theta)) / 2) <= np.radians(prm.main_deg)
    if along_x:
        n_y = np.cos(theta)  # the normal's y component sign after turning theta onto x
        y_lines = sorted(v * np.sign(n_y) for v in c.lines)
        if wall_y is None or y_lines[0] > wall_y:
            ident = RigidTransform()
            s = mine[:, 0]
            return Run(
                k,
                ident,
                float(np.degrees(theta)),
                mine,
                (),
                (float(s.min()), float(s.max())),
                (float(y_lines[0]), float(y_lines[1])),
                wall_y,
            )
    u = np.array([np.cos(theta), np.sin(theta)])
    n = np.array([-u[1], u[0]])
    inner, outer = _inner_outer(c, u, n, tubes, wall, prm)
    if outer < inner:  # +y must point to the outer line
        u, n = -u, -n
        inner, outer = -inner, -outer
    wall_o = _wall_offset(mine, u, n, inner, wall, prm)
    shift = 0.0 if wall_o is None else wall_o
    rot = np.array([[u[0], u[1], 0.0], [n[0], n[1], 0.0], [0.0, 0.0, 1.0]])
    to_run = RigidTransform(rotation=rot, translation=np.array([0.0, -shift, 0.0]))
    s = mine @ u
    return Run(
        k,
        to_run,
        float(np.degrees(np.arctan2(u[1], u[0]))),
        mine,
        (),
        (float(s.min()), float(s.max())),
        (inner - shift, outer - shift),
        None if wall_o is None else 0.0,
    )


def _inner_outer(
    c: _Candidate,
    u: FloatArray,
    n: FloatArray,
    tubes: Sequence[TubeFit],
    wall: FloatArray | None,
    prm: RunParams,
) -> tuple[float, float]:
    """The run's inner and outer lines' offsets along ``n``."""
    a, b = c.lines
    if wall is not None and len(wall):
        near = _wall_offset_side(c, u, n, wall, prm)
        if near is not None:
            return (a, b) if near == 0 else (b, a)
    # the outer line carries more horizontal length (the guardrails)
    sin_h = np.sin(np.radians(prm.horizontal_deg))
    load = [0.0, 0.0]
    for tf in tubes:
        d = tf.tube.end - tf.tube.start
        length = float(np.linalg.norm(d))
        if length < prm.min_horizontal_length or abs(d[2]) > sin_h * length:
            continue
        if abs(d[:2] @ n) > 0.1 * length:
            continue
        off = float(tf.tube.centre[:2] @ n)
        for m, line in enumerate((a, b)):
            if abs(off - line) < prm.line_gap:
                load[m] += length
    return (a, b) if load[1] >= load[0] else (b, a)


def _wall_offset_side(
    c: _Candidate, u: FloatArray, n: FloatArray, wall: FloatArray, prm: RunParams
) -> int | None:
    """Which of the candidate's lines (0 or 1) a wall stands behind, if one is seen."""
    s = wall[:, :2] @ u
    o = wall[:, :2] @ n
    inside = (s >= c.span[0]) & (s <= c.span[1])
    a, b = c.lines
    lo, hi = min(a, b), max(a, b)
    below = inside & (o < lo - 0.05) & (o > lo - prm.wall_search)
    above = inside & (o > hi + 0.05) & (o < hi + prm.wall_search)
    nb, na = _peak(o[below], prm), _peak(o[above], prm)
    if nb < prm.min_wall_points and na < prm.min_wall_points:
        return None
    low_side = 0 if a < b else 1
    return low_side if nb >= na else 1 - low_side


def _peak(o: FloatArray, prm: RunParams) -> int:
    if len(o) == 0:
        return 0
    bins = max(int(np.ptp(o) / prm.wall_bin), 1)
    hist, _ = np.histogram(o, bins=bins)
    return int(hist.max())


def _wall_offset(
    cols: FloatArray,
    u: FloatArray,
    n: FloatArray,
    inner: float,
    wall: FloatArray | None,
    prm: RunParams,
) -> float | None:
    """The offset along ``n`` of the wall behind the inner line, where the wall mask shows one."""
    if wall is None or not len(wall):
        return None
    s = wall[:, :2] @ u
    o = wall[:, :2] @ n
    span = cols @ u
    sel = (s >= span.min()) & (s <= span.max()) & (o < inner - 0.05)
    sel &= o > inner - prm.wall_search
    if sel.sum() < prm.min_wall_points:
        return None
    oo = o[sel]
    bins = max(int(np.ptp(oo) / prm.wall_bin), 1)
    hist, e = np.histogram(oo, bins=bins)
    j = int(np.argmax(hist))
    if hist[j] < prm.min_wall_points:
        return None
    w = 0.5 * (e[j] + e[j + 1])
    return float(np.median(oo[np.abs(oo - w) < 2 * prm.wall_bin]))


def _holds(run: Run, tube: Tube, prm: RunParams) -> bool:
    """Whether the tube's middle lies in the run's rectangle, grown by the margins."""
    m = run.to_run.apply(tube.centre[None, :])[0]
    inner, outer = run.lines
    return bool(
        run.span[0] - prm.along_margin <= m[0] <= run.span[1] + prm.along_margin
        and inner - prm.inner_margin <= m[1] <= outer + prm.outer_margin
    )


# ------------------------------------------------------------------------------ merging
_TUBES = (
    ComponentKind.UPRIGHT,
    ComponentKind.LEDGER,
    ComponentKind.TRANSOM,
    ComponentKind.GUARDRAIL,
    ComponentKind.BRACE,
    ComponentKind.RAKER,
)


def merge_runs(
    found: Sequence[tuple[Run, Sequence[Component], Sequence[Bay]]],
    *,
    params: RunParams | None = None,
) -> tuple[list[Component], list[Bay], dict[str, list[str]]]:
    """One model from each run's components and bays (in the run's frame).

    Returns the components and bays in the levelled frame, renumbered across runs (``U1``..,
    ``B1``.. run by run), each component with ``attrs["run"]``, and the bay ids of each run
    (``{"1": ["B1", ...], ...}``). A later run's upright within ``RunParams.same_upright`` of an
    earlier run's is that upright; its horizontals lying along an earlier run's member
    (``same_line``, ``same_share``) and its boards on an earlier run's (``same_board``) are
    left out, so a corner is counted once.
    """
    prm = RunParams() if params is None else params
    comps: list[Component] = []
    bays: list[Bay] = []
    runs: dict[str, list[str]] = {}
    counts: dict[str, int] = {}
    n_bays = 0
    for run, members, run_bays in found:
        back = run.to_run.inverse()
        ids: dict[str, str] = {}
        moved = [c.transformed(back) for c in members]
        keep: list[Component] = []
        for c in moved:
            same = _same(c, comps, prm)
            if same is not None:
                ids[c.id] = same
                continue
            prefix = c.id.rstrip("0123456789")
            counts[prefix] = counts.get(prefix, 0) + 1
            ids[c.id] = f"{prefix}{counts[prefix]}"
            keep.append(c)
        bay_ids: dict[str, str] = {}
        for b in run_bays:
            n_bays += 1
            bay_ids[b.id] = f"B{n_bays}"
        for c in keep:
            comps.append(
                replace(
                    c,
                    id=ids[c.id],
                    bay=None if c.bay is None else bay_ids.get(c.bay, c.bay),
                    attrs={**_renamed(c.attrs, ids), "run": run.id},
                )
            )
        for b in run_bays:
            nb = b.transformed(back)
            lifts = tuple(
                replace(
                    lf,
                    platform=None if lf.platform is None else ids.get(lf.platform, lf.platform),
                )
                for lf in nb.lifts
            )
            bays.append(
                replace(
                    nb,
                    id=bay_ids[b.id],
                    lifts=lifts,
                    uprights=tuple(ids.get(u, u) for u in nb.uprights),
                    stair=None if nb.stair is None else ids.get(nb.stair, nb.stair),
                )
            )
        runs[str(run.id)] = list(bay_ids.values())
    return comps, bays, runs


def _renamed(attrs: Mapping[str, Any], ids: Mapping[str, str]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in attrs.items():
        if k == "tubes":
            out[k] = v
        elif isinstance(v, str):
            out[k] = ids.get(v, v)
        elif isinstance(v, (list, tuple)) and all(isinstance(x, str) for x in v):
            out[k] = type(v)(ids.get(x, x) for x in v)
        else:
            out[k] = v
    return out


def _same(c: Component, earlier: Sequence[Component], prm: RunParams) -> str | None:
    """The id of an earlier run's component that ``c`` duplicates, if any."""
    if c.kind is ComponentKind.UPRIGHT and isinstance(c.shape, Tube):
        p = c.shape.centre[:2]
        for e in earlier:
            if (
                e.kind is ComponentKind.UPRIGHT
                and isinstance(e.shape, Tube)
                and float(np.linalg.norm(e.shape.centre[:2] - p)) < prm.same_upright
            ):
                return e.id
        return None
    if c.kind in _TUBES and isinstance(c.shape, Tube):
        for e in earlier:
            if e.kind in _TUBES and isinstance(e.shape, Tube) and _along(c.shape, e.shape, prm):
                return e.id
        return None
    if isinstance(c.shape, Board):
        centre = c.shape.corners.mean(axis=0)
        for e in earlier:
            if (
                e.kind is c.kind
                and isinstance(e.shape, Board)
                and float(np.linalg.norm(e.shape.corners.mean(axis=0) - centre)) < prm.same_board
            ):
                return e.id
    return None


def _along(t: Tube, e: Tube, prm: RunParams) -> bool:
    """Whether ``t`` lies along ``e`` (within ``same_line``) over ``same_share`` of its length."""
    d = e.end - e.start
    le = float(np.linalg.norm(d))
    lt = float(np.linalg.norm(t.end - t.start))
    if le < 1e-9 or lt < 1e-9:
        return False
    ax = d / le
    for p in (t.start, t.end):
        r = p - e.start
        if float(np.linalg.norm(r - (r @ ax) * ax)) > prm.same_line:
            return False
    a, b = sorted((float((t.start - e.start) @ ax), float((t.end - e.start) @ ax)))
    inside = max(0.0, min(b, le) - max(a, 0.0))
    return inside >= prm.same_share * lt
