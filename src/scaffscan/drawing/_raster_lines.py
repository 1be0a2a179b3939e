"""A sheet's straight lines: the deskew angle, the lines of a mask (probabilistic Hough, refined
by least squares, along the view's axes where within a degree and a half of them), a tube's two
edges paired into its centreline, and the centrelines merged into a view's segments."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
import numpy.typing as npt

from scaffscan.drawing._params import RasterParams
from scaffscan.drawing._raster_masks import BoolImage, UInt8Image
from scaffscan.model import TUBE_DIAMETER
from scaffscan.typing import FloatArray

__all__ = [
    "Seg",
    "centrelines",
    "deskew",
    "line_weight",
    "merge_segs",
    "orientation",
]


def _skew_deg(gray: UInt8Image, params: RasterParams) -> float:
    """Dominant angle of the long straight lines off the image axes, degrees (image coordinates,
    v down): Hough segments, each refined by least squares on its dark pixels."""
    edges = cv2.Canny(gray, 50, 150)
    lines = cv2.HoughLinesP(edges, 1, np.pi / 360, 150, minLineLength=300, maxLineGap=4)
    if lines is None:
        return 0.0
    seg = np.asarray(lines).reshape(-1, 4).astype(np.float64)
    d = seg[:, 2:] - seg[:, :2]
    ang = np.degrees(np.arctan2(d[:, 1], d[:, 0]))
    ang = (ang + 45.0) % 90.0 - 45.0
    length = np.hypot(d[:, 0], d[:, 1])
    keep = np.flatnonzero(np.abs(ang) < params.skew_max_deg)
    if len(keep) == 0:
        return 0.0
    keep = keep[np.argsort(-length[keep])][:60]
    dark = gray < params.ink_below
    h, w = gray.shape
    est, wts = [], []
    for i in keep:
        x0, y0, x1, y1 = seg[i]
        u0, u1 = int(max(min(x0, x1) - 3, 0)), int(min(max(x0, x1) + 4, w))
        v0, v1 = int(max(min(y0, y1) - 3, 0)), int(min(max(y0, y1) + 4, h))
        vv, uu = np.nonzero(dark[v0:v1, u0:u1])
        p = np.stack([uu + u0, vv + v0], axis=1).astype(np.float64)
        dd = np.array([x1 - x0, y1 - y0]) / length[i]
        nn = np.array([-dd[1], dd[0]])
        near = np.abs((p - seg[i, :2]) @ nn) <= 2.5
        if near.sum() < 50:
            continue
        q = p[near] - p[near].mean(axis=0)
        _, _, vt = np.linalg.svd(q, full_matrices=False)
        a = float(np.degrees(np.arctan2(vt[0, 1], vt[0, 0])))
        est.append((a + 45.0) % 90.0 - 45.0)
        wts.append(length[i])
    if not est:
        return 0.0
    a_, w_ = np.asarray(est), np.asarray(wts)

    def median(a: FloatArray, w: FloatArray) -> float:
        order = np.argsort(a)
        cw = np.cumsum(w[order])
        return float(a[order][np.searchsorted(cw, cw[-1] / 2)])

    # the lines share one angle, the densest 0.5° window of the estimates: a fused
    # cross-hatch gives many segments at whatever angles its texture allows, over degrees,
    # and can pull the median off it
    near = np.abs(a_[:, None] - a_[None, :]) <= 0.25
    inwin = near[int(np.argmax(near.astype(np.float64) @ w_))]
    med = median(a_, w_)
    if a_[inwin].min() <= med <= a_[inwin].max():
        return med
    return median(a_[inwin], w_[inwin])


def deskew(img: UInt8Image, params: RasterParams) -> tuple[UInt8Image, float]:
    """A sheet (H, W, 3) rotated back by its skew (:func:`_skew_deg`, twice: the second pass
    refines the first), and the total skew, degrees."""
    total = 0.0
    out: UInt8Image = img
    for _ in range(2):
        skew = _skew_deg(np.asarray(cv2.cvtColor(out, cv2.COLOR_BGR2GRAY), dtype=np.uint8), params)
        if abs(skew) < 0.01:
            break
        total += skew
        h, wd = img.shape[:2]
        rot = cv2.getRotationMatrix2D((wd / 2, h / 2), total, 1.0)
        out = np.asarray(
            cv2.warpAffine(img, rot, (wd, h), flags=cv2.INTER_LINEAR, borderValue=(255, 255, 255)),
            dtype=np.uint8,
        )
    return out, total


@dataclass
class _Line:
    """A straight line of a mask, image coordinates: its direction angle and offset, and the
    runs (t0, t1) along it where it is drawn."""

    theta: float  # direction angle in [0, pi) (image coordinates, v down)
    rho: float  # offset along the normal (-sin, cos)
    runs: list[tuple[float, float]]

    @property
    def d(self) -> FloatArray:
        return np.array([np.cos(self.theta), np.sin(self.theta)])

    @property
    def n(self) -> FloatArray:
        return np.array([-np.sin(self.theta), np.cos(self.theta)])


def _runs(t: FloatArray, gap: float = 6.0, min_len: float = 10.0) -> list[tuple[float, float]]:
    """The runs (t0, t1) of positions ``t`` (n,) along a line: pieces with no gap over ``gap``
    pixels, at least ``min_len`` long."""
    if len(t) == 0:
        return []
    t = np.sort(t)
    cuts = np.flatnonzero(np.diff(t) > gap) + 1
    out = []
    for g in np.split(t, cuts):
        if g[-1] - g[0] >= min_len:
            out.append((float(g[0]), float(g[-1])))
    return out


def _canon(theta: float, rho: float) -> tuple[float, float]:
    """A line's (angle, offset) with its angle in (-2°, 178°] (the offset's sign to match)."""
    theta = theta % (2 * np.pi)
    if theta >= np.pi:
        theta -= np.pi
        rho = -rho
    if theta > np.pi - np.radians(2):
        theta -= np.pi
        rho = -rho
    return theta, rho


def _snapped(theta: float, rho: float, at: FloatArray, snap_deg: float) -> tuple[float, float]:
    """A line (``theta``, ``rho``: :class:`_Line`'s) through the point ``at`` (u, v) within
    ``snap_deg`` (:attr:`RasterParams.axis_snap_deg`) of an image axis, as drawn: along that
    axis through ``at``; any other as it is."""
    for axis in (0.0, np.pi / 2):
        if abs(theta - axis) <= np.radians(snap_deg):
            return axis, float(-np.sin(axis) * at[0] + np.cos(axis) * at[1])
    return theta, rho


def _find_lines(mask: BoolImage, weight: float, params: RasterParams) -> list[_Line]:
    """The straight lines of a mask of thin lines (H, W): Hough segments clustered by angle
    and offset, each refined by least squares on the pixels near it, with its runs.

    A line within :attr:`RasterParams.axis_snap_deg` of an axis is drawn along it (the view is
    deskewed; its residual skew is hundredths of a degree), so it is sought and refined along it:
    a tube edge seen in pieces (the ledger's top edge under a deck's hatched edge) gives short
    Hough segments a fraction of a degree off, whose least-squares line, swept across the
    view, picks up the tube's other edge a tube width away and settles between the two (a
    deck-level line read as pieces drifting down a pixel a metre, in two lanes)."""
    snap_deg, same_deg = params.axis_snap_deg, params.same_line_deg
    m8 = mask.astype(np.uint8) * 255
    edges = cv2.Canny(m8, 50, 150)
    hl = cv2.HoughLinesP(edges, 1, np.pi / 720, 14, minLineLength=14, maxLineGap=3)
    if hl is None:
        return []
    vv, uu = np.nonzero(mask)
    pts = np.stack([uu, vv], axis=1).astype(np.float64)
    segs = np.asarray(hl).reshape(-1, 4).astype(np.float64)
    length = np.hypot(segs[:, 2] - segs[:, 0], segs[:, 3] - segs[:, 1])
    clusters: list[list[float]] = []  # theta, rho
    for i in np.argsort(-length):
        x0, y0, x1, y1 = segs[i]
        th = float(np.arctan2(y1 - y0, x1 - x0))
        rho = -np.sin(th) * x0 + np.cos(th) * y0
        th, rho = _canon(th, rho)
        th, rho = _snapped(th, rho, np.array([(x0 + x1) / 2, (y0 + y1) / 2]), snap_deg)
        for c in clusters:
            if abs(c[0] - th) < np.radians(same_deg) and abs(c[1] - rho) < max(2.5, weight):
                break
        else:
            clusters.append([th, rho])
    out: list[_Line] = []
    for th, rho in clusters:
        for tol in (max(2.0, weight / 2 + 1.0), max(1.5, weight / 2 + 0.5)):
            d = np.array([np.cos(th), np.sin(th)])
            n = np.array([-np.sin(th), np.cos(th)])
            near = np.abs(pts @ n - rho) <= tol
            sel = pts[near]
            if len(sel) < 10:
                break
            t = sel @ d
            runs = _runs(t)
            if not runs:
                break
            inrun = np.zeros(len(t), bool)
            for a, b in runs:
                inrun |= (t >= a) & (t <= b)
            sel = sel[inrun]
            c = sel.mean(axis=0)
            _, _, vt = np.linalg.svd(sel - c, full_matrices=False)
            dd = vt[0]
            th2 = float(np.arctan2(dd[1], dd[0]))
            th, rho = _canon(th2, float(-np.sin(th2) * c[0] + np.cos(th2) * c[1]))
            th, rho = _snapped(th, rho, c, snap_deg)
        else:
            d = np.array([np.cos(th), np.sin(th)])
            n = np.array([-np.sin(th), np.cos(th)])
            near = np.abs(pts @ n - rho) <= max(1.5, weight / 2 + 0.5)
            runs = _runs(pts[near] @ d)
            if runs:
                out.append(_Line(th, rho, runs))
    # one drawn line fitted twice (a part of it refitted a fraction of a degree off) is one:
    # the one seen longer, the other within two pixels of it all along its own runs (where it
    # is seen, not at the image's origin: there two lines 0.4° apart differ by their distance
    # from it times that angle, and the refit would pair with the line as a tube's two edges)
    out.sort(key=lambda ln: -sum(b - a for a, b in ln.runs))
    uniq: list[_Line] = []
    for ln in out:
        ends = [ln.rho * ln.n + t * ln.d for t in (ln.runs[0][0], ln.runs[-1][1])]
        for u in uniq:
            if abs(u.theta - ln.theta) < np.radians(same_deg) and all(
                abs(e @ u.n - u.rho) < max(2.0, weight) for e in ends
            ):
                break
        else:
            uniq.append(ln)
    return uniq


def _run_lengths(mask: BoolImage) -> npt.NDArray[np.int64]:
    """For every pixel of ``mask`` (row-major order of ``np.nonzero``), the length of the
    horizontal run of set pixels it is in."""
    m = np.pad(mask, ((0, 0), (1, 1))).astype(np.int8)
    d = np.diff(m, axis=1)
    starts = np.flatnonzero(d.ravel() == 1)
    ends = np.flatnonzero(d.ravel() == -1)
    lengths = ends - starts
    return np.repeat(lengths, lengths)


def line_weight(mask: BoolImage) -> float:
    """Line weight of a mask of thin lines, pixels: the median over its pixels of the shorter of
    the horizontal and vertical runs through them."""
    if not mask.any():
        return 1.0
    h = _run_lengths(mask)
    v_t = _run_lengths(mask.T)
    # both in row-major order of their own arrays: put v into mask's order
    vv, uu = np.nonzero(mask)
    order = np.lexsort((vv, uu))  # column-major == row-major of the transpose
    v = np.empty_like(v_t)
    v[order] = v_t
    return float(np.median(np.minimum(h, v)))


@dataclass
class Seg:
    """A tube's centreline in a view: its ends and its orientation (:func:`orientation`)."""

    p: FloatArray  # (2,) view metres (a, b)
    q: FloatArray
    orient: str  # "h", "v", "i"


def centrelines(
    mask: BoolImage,
    width_px: float,
    weight: float,
    params: RasterParams,
    *,
    borders: BoolImage | None = None,
) -> list[tuple[FloatArray, FloatArray]]:
    """Pixel centrelines (p, q) of tube outlines: parallel edge pairs a tube width apart
    (``width_px``; :attr:`RasterParams.edge_spacing`), lines ``weight`` pixels thick.

    ``borders`` (H, W), optional: the borders of fills where no outline shows, each a stand-in
    for a tube edge (a fill is drawn to the tube's edge, and under blur an outline along a
    fill's border can fade into it); they pair with outlines only, never with one another.
    """
    lines = _find_lines(mask, weight, params)
    n_lines = len(lines)
    if borders is not None and borders.any():
        lines += _find_lines(borders, 1.0, params)
    near, far = params.edge_spacing
    out: list[tuple[FloatArray, FloatArray]] = []
    for i, a in enumerate(lines[:n_lines]):
        for b in lines[i + 1 :]:
            if abs(a.theta - b.theta) > np.radians(params.edge_parallel_deg):
                continue
            th = (a.theta + b.theta) / 2
            rho = (a.rho + b.rho) / 2
            d = np.array([np.cos(th), np.sin(th)])
            n = np.array([-np.sin(th), np.cos(th)])
            for s0, s1 in a.runs:
                for t0, t1 in b.runs:
                    lo, hi = max(s0, t0), min(s1, t1)
                    if hi - lo < max(10.0, 0.8 * width_px):
                        continue
                    # the edges a tube width apart where they run together, not at the
                    # image's origin: two lines a fraction of a degree apart in angle differ
                    # there in offset by their distance from it times that angle (a line's
                    # lower part refitted at 0.4° off, a pixel from the whole line, paired
                    # with it as a tube's other edge: a raker one edge off the true one)
                    gaps = [abs((a.rho * a.n + t * a.d) @ b.n - b.rho) for t in (lo, hi)]
                    if all(near * width_px <= g <= far * width_px for g in gaps):
                        out.append((rho * n + lo * d, rho * n + hi * d))
    return out


def orientation(p: FloatArray, q: FloatArray, axis_deg: float) -> str:
    """A segment's orientation in a view: ``"h"`` horizontal, ``"v"`` vertical (within
    ``axis_deg`` degrees), else ``"i"`` inclined."""
    d = q - p
    ang = abs(np.degrees(np.arctan2(d[1], d[0]))) % 180
    if ang < axis_deg or ang > 180.0 - axis_deg:
        return "h"
    if abs(ang - 90) < axis_deg:
        return "v"
    return "i"


def merge_segs(segs: list[Seg], tol: float, gap: float, *, min_gap: float) -> list[Seg]:
    """Collinear, overlapping or touching segments (view metres) as one: inclined ones in
    lanes of one angle and offset (``tol``), axis-parallel ones in lanes of one offset, pieces
    of a lane ``gap`` or less apart joined; of two tubes side by side closer than ``min_gap``
    of a tube's diameter, the longer (:func:`_alongside` for the inclined)."""
    incl = _merge_inclined(segs, tol, gap)
    axis_parallel = _merge_axis_parallel(segs, tol, gap)
    # two tubes never lie side by side closer than a tube's width: of two overlapping lanes
    # that close (an edge paired with a stray line), the longer one is the tube
    axis_parallel.sort(key=lambda e: -(e[4] - e[3]))
    kept: list[tuple[str, int, float, float, float, Seg]] = []
    for e in axis_parallel:
        clash = any(
            k[0] == e[0] and abs(k[2] - e[2]) < min_gap * TUBE_DIAMETER
            and abs(k[2] - e[2]) > 1e-9
            and min(k[4], e[4]) - max(k[3], e[3]) > 0
            for k in kept
        )  # fmt: skip
        if not clash:
            kept.append(e)
    return _alongside(incl, min_gap) + [e[5] for e in kept]


_LANE_DEG = 0.5
"""Inclined segments within this (degrees) of each other's angle share a lane."""
_MIN_INCLINED = 0.2
"""A merged inclined segment shorter than this (metres) is none."""


def _union(ivs: list[tuple[float, float]], gap: float) -> list[list[float]]:
    """The union of sorted intervals [lo, hi], those ``gap`` or less apart joined."""
    cur = list(ivs[0])
    merged = []
    for lo, hi in ivs[1:]:
        if lo <= cur[1] + gap:
            cur[1] = max(cur[1], hi)
        else:
            merged.append(cur)
            cur = [lo, hi]
    merged.append(cur)
    return merged


def _merge_inclined(segs: list[Seg], tol: float, gap: float) -> list[Seg]:
    """The inclined segments merged in lanes of one angle (:data:`_LANE_DEG`) and offset
    (``tol``), at least :data:`_MIN_INCLINED` long."""
    incl: list[Seg] = []
    lanes_i: list[tuple[float, float, list[tuple[float, float]]]] = []  # angle, offset, ivs
    for s in (s for s in segs if s.orient == "i"):
        d = s.q - s.p
        ang = float(np.arctan2(d[1], d[0])) % np.pi
        dv = np.array([np.cos(ang), np.sin(ang)])
        nv = np.array([-dv[1], dv[0]])
        off = float(nv @ s.p)
        iv = tuple(sorted((float(dv @ s.p), float(dv @ s.q))))
        for k, (a, o, ivs) in enumerate(lanes_i):
            if abs(a - ang) < np.radians(_LANE_DEG) and abs(o - off) < tol:
                ivs.append(iv)  # type: ignore[arg-type]
                lanes_i[k] = (a, o, ivs)
                break
        else:
            lanes_i.append((ang, off, [iv]))  # type: ignore[list-item]
    for ang, off, ivs in lanes_i:
        dv = np.array([np.cos(ang), np.sin(ang)])
        nv = np.array([-dv[1], dv[0]])
        ivs.sort()
        for lo, hi in _union(ivs, gap):
            if hi - lo >= _MIN_INCLINED:
                incl.append(Seg(off * nv + lo * dv, off * nv + hi * dv, "i"))
    return incl


def _merge_axis_parallel(
    segs: list[Seg], tol: float, gap: float
) -> list[tuple[str, int, float, float, float, Seg]]:
    """The horizontal and vertical segments merged in lanes of one offset (``tol``, the lane's
    median), each as (orientation, axis, offset, lo, hi, segment)."""
    axis_parallel: list[tuple[str, int, float, float, float, Seg]] = []
    for orient, ax in (("h", 0), ("v", 1)):
        group = [s for s in segs if s.orient == orient]
        group.sort(key=lambda s: (s.p[1 - ax] + s.q[1 - ax]) / 2)
        items: list[list[float]] = []
        for s in group:
            mid = float(s.p[1 - ax] + s.q[1 - ax]) / 2
            lo, hi = sorted((float(s.p[ax]), float(s.q[ax])))
            items.append([mid, lo, hi])
        lanes: list[list[list[float]]] = []
        for it in items:
            for lane in lanes:
                if abs(lane[0][0] - it[0]) < tol:
                    lane.append(it)
                    break
            else:
                lanes.append([it])
        for lane in lanes:
            off = float(np.median([x[0] for x in lane]))
            ivs = sorted((x[1], x[2]) for x in lane)
            for lo, hi in _union(ivs, gap):
                p = np.zeros(2)
                q = np.zeros(2)
                p[ax], q[ax] = lo, hi
                p[1 - ax] = q[1 - ax] = off
                axis_parallel.append((orient, ax, off, lo, hi, Seg(p, q, orient)))
    return axis_parallel


def _alongside(segs: list[Seg], min_gap: float) -> list[Seg]:
    """Of inclined segments (view metres), the longer of any two where the shorter lies
    along it, both its ends within ``min_gap`` (0.6) of a tube's width of the longer's line and
    within its extent: two tubes never lie side by side closer than that (the axis-parallel
    lanes' rule, :func:`merge_segs`). A blurred thick line's edges give line fits a degree off along
    parts of a raker, two of them a tube width apart paired as a second, shorter raker on the
    first, a lane of its own at that angle."""
    kept: list[Seg] = []
    for s in sorted(segs, key=lambda s: -float(np.linalg.norm(s.q - s.p))):
        clash = False
        for k in kept:
            d = k.q - k.p
            length = float(np.linalg.norm(d))
            d = d / length
            n = np.array([-d[1], d[0]])
            ends = np.array([s.p, s.q]) - k.p
            t = ends @ d
            if (
                np.all(np.abs(ends @ n) < min_gap * TUBE_DIAMETER)
                and t.min() >= -TUBE_DIAMETER
                and t.max() <= length + TUBE_DIAMETER
            ):
                clash = True
                break
        if not clash:
            kept.append(s)
    return kept
