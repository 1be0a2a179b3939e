"""Where a terrestrial scanner stood, estimated from its own points: the inner edge of the
ground it saw and the rows of its angular grid on that ground."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from scaffscan._validate import as_points
from scaffscan.geometry import FitFailure
from scaffscan.typing import ArrayLike, FloatArray

__all__ = ["ScannerParams", "locate_scanner"]


@dataclass(frozen=True)
class ScannerParams:
    """What :func:`locate_scanner` looks for.

    Attributes
    ----------
    ground_band : float
        The ground is the scan's points within this of its lowest (1st percentile) height, m.
    search_radius : float
        The scanner's plan position is looked for within this of the densest ground cell, m.
    search_step : float
        Spacing of the plan positions tried before the fine fit, m.
    bin_deg : float
        Azimuth bins in which the nearest ground point is taken, degrees.
    min_bins : int
        The inner edge must span at least this many bins (an arc, not a spot).
    max_spread : float
        The inner edge's radius may vary by at most this fraction (median absolute deviation
        over its median): a circle round the scanner, not a shadow's edge.
    min_edge : float
        The inner edge lies at least this far from the scanner, m (closer, the point is inside
        the ground and no edge at all).
    rows_band : float
        The grid's rows are counted on the ground from the inner edge out to this far, m.
    max_height : float
        The highest a scanner is looked for over the ground it saw, m; the rows tell heights
        apart only up to sqrt(r0 r1) (r0 the inner edge's radius, r1 the band's outer one), so
        a scanner higher than 0.8 of that (one on a scaffold's lift) is not located.
    search_points : int
        At most this many ground points (a fixed sample) are looked at in the search; the fit
        and the rows take them all.
    """

    ground_band: float = 0.3
    search_radius: float = 10.0
    search_step: float = 0.2
    bin_deg: float = 1.0
    min_bins: int = 20
    max_spread: float = 0.004
    min_edge: float = 0.3
    rows_band: float = 3.0
    max_height: float = 30.0
    search_points: int = 5_000


def _edge(g: FloatArray, c: FloatArray, bin_rad: float) -> tuple[FloatArray, np.ndarray]:
    """The nearest ground point's radius in each azimuth bin round ``c`` (bins with a point, in
    bin order), and the indices of those points in ``g`` (the lowest index among equals)."""
    d = g[:, :2] - c
    rho = np.hypot(d[:, 0], d[:, 1])
    k0 = int(np.floor(-np.pi / bin_rad))
    b = np.floor(np.arctan2(d[:, 1], d[:, 0]) / bin_rad).astype(np.int64) - k0
    near = np.full(int(b.max()) + 1, np.inf)
    np.minimum.at(near, b, rho)
    cand = np.flatnonzero(rho == near[b])
    _, first = np.unique(b[cand], return_index=True)
    idx = cand[first]
    return rho[idx], idx


def _row_median(v: FloatArray, n: np.ndarray) -> FloatArray:
    """The median of the first ``n[i]`` values of each row of ``v`` (m, k), sorted ascending
    (rows with ``n`` 0 give nan): as ``np.median`` of those values."""
    rows = np.arange(len(v))
    lo = v[rows, np.maximum((n - 1) // 2, 0)]
    hi = v[rows, np.maximum(n // 2, 0)]
    out: FloatArray = np.where(n % 2 == 1, lo, (lo + hi) / 2)
    return np.where(n > 0, out, np.nan)


def _scores(
    sample: FloatArray, centres: FloatArray, bin_rad: float, p: ScannerParams
) -> FloatArray:
    """:func:`_score` of the inner edge of ``sample`` (n, 2) round each of ``centres`` (m, 2),
    in batches: the nearest point's radius per azimuth bin, its median and median absolute
    deviation per centre."""
    k0 = int(np.floor(-np.pi / bin_rad))
    nb = int(np.floor(np.pi / bin_rad)) - k0 + 1
    out = np.full(len(centres), np.inf)
    batch = max(1, 1_000_000 // max(len(sample), 1))
    for s in range(0, len(centres), batch):
        c = centres[s : s + batch]
        dx = sample[None, :, 0] - c[:, 0, None]
        dy = sample[None, :, 1] - c[:, 1, None]
        rho = np.hypot(dx, dy)
        b = np.floor(np.arctan2(dy, dx) / bin_rad).astype(np.int64) - k0
        near = np.full((len(c), nb), np.inf)
        flat = (np.arange(len(c))[:, None] * nb + b).ravel()
        np.minimum.at(near.reshape(-1), flat, rho.ravel())
        near.sort(axis=1)
        n = np.isfinite(near).sum(axis=1)
        med = _row_median(near, n)
        dev = np.abs(near - med[:, None])
        dev[~np.isfinite(near)] = np.inf
        dev.sort(axis=1)
        spread = _row_median(dev, n) / med
        ok = (n >= p.min_bins) & (med >= p.min_edge)
        out[s : s + batch] = np.where(ok, spread, np.inf)
    return out


def _cell_keys(cells: np.ndarray, lo: np.ndarray, span: int) -> np.ndarray:
    """One int64 per plan cell (n, 2), ordered as the rows are lexicographically."""
    out: np.ndarray = (cells[:, 0] - lo[0]) * span + (cells[:, 1] - lo[1])
    return out


def _dense_sample(xy: FloatArray, inverse: np.ndarray, counts: np.ndarray, n: int) -> FloatArray:
    """At most ``n`` of the ground points ``xy`` (a fixed sample), each drawn with a weight of
    its 10 cm cell's count: the near ground, the inner edge's, kept dense."""
    w = counts[inverse].astype(np.float64)
    pick = np.random.default_rng(1).choice(len(xy), min(n, len(xy)), replace=False, p=w / w.sum())
    return xy[pick]


def _score(rho: FloatArray, p: ScannerParams) -> float:
    """How far the inner edge is from a circle: relative spread (inf where no edge)."""
    if len(rho) < p.min_bins:
        return float("inf")
    med = float(np.median(rho))
    if med < p.min_edge:
        return float("inf")
    return float(np.median(np.abs(rho - med))) / med


def _circle(xy: FloatArray) -> tuple[FloatArray, float]:
    """Least-squares circle (centre, radius) through the points ``xy`` (n, 2)."""
    a = np.column_stack([2 * xy, np.ones(len(xy))])
    b = (xy**2).sum(axis=1)
    sol = np.linalg.lstsq(a, b, rcond=None)[0]
    centre = sol[:2]
    return centre, float(np.sqrt(max(sol[2] + centre @ centre, 0.0)))


def _height(
    rho: FloatArray, az: FloatArray, r0: float, step: float, p: ScannerParams
) -> float | None:
    """The scanner's height over the ground from its rows there: ``rho`` and ``az`` (n,) of the
    ground points round the foot, ``r0`` the lowest row's radius, ``step`` the angular step.

    In each 2-degree sector whose ground is seen beyond the band, the rows closer than a radius
    r number (atan(h/r0) - atan(h/r)) / step + 1/2 on average over r; their count (the points
    over the columns) at 60 radii out to ``rows_band`` beyond the edge, the median over the
    sectors, is fitted for h (least squares, to 1 mm)."""
    r1 = r0 + p.rows_band
    sector = np.radians(2.0)
    s_all = np.floor(az / sector).astype(np.int64)
    radii = np.linspace(r0 + 0.1, r1, 60)
    per = []
    for s in np.unique(s_all[(rho >= r0 - 0.002) & (rho < r1)]):
        mine = s_all == s
        if not ((rho[mine] >= r1) & (rho[mine] < r1 + 0.3)).any():
            continue  # not seen beyond the band: a shadow may cut it
        near = np.sort(rho[mine & (rho >= r0 - 0.002)])
        per.append(np.searchsorted(near, radii) * step / sector)
    if len(per) < 5:
        return None
    rows = np.median(np.array(per), axis=0) - 0.5
    # the count is the same for h and r0 r / h: heights up to sqrt(r0 r1) are told apart, and
    # only those well below it are trusted (a scanner on a lift, high over the ground, is not)
    top = min(p.max_height, 0.8 * float(np.sqrt(r0 * r1)))
    hs = np.arange(0.05, top, 0.001)
    model = (np.arctan(hs[:, None] / r0) - np.arctan(hs[:, None] / radii[None, :])) / step
    cost = ((model - rows[None, :]) ** 2).sum(axis=1)
    k = int(np.argmin(cost))
    if k in (0, len(hs) - 1):
        return None
    return float(hs[k])


def locate_scanner(
    xyz: ArrayLike, *, params: ScannerParams | None = None
) -> FloatArray | FitFailure:
    """Where the terrestrial scanner whose points ``xyz`` (n, 3) are stood (3,), or why not.

    The scan's points are in a frame with z up (a levelled scanner; a tilt of a degree or two
    does not matter). The scanner sweeps a regular grid of azimuths and elevations, equal
    steps in both, as phase-shift and time-of-flight scanners do, and sees no lower than an
    elevation (its window, or the blind cone under its head). So on flat ground round it, the
    nearest points it saw lie on a circle round the foot of the scanner (the lowest row), and
    the rows beyond are concentric circles whose spacing says its height:

    1. the ground: the points within ``ground_band`` of the lowest;
    2. the plan position: the centre round which the nearest ground point in each azimuth bin
       lies at one radius (searched on a grid round the densest ground cell, then a circle
       fitted to those nearest points, twice);
    3. the angular step: the median azimuth step between the points of the lowest row;
    4. the height: the rows counted per azimuth sector from the inner edge out to radii up to
       ``rows_band`` beyond it (the median over the sectors seen in full, so that a shadow
       does not count), fitted for h: (atan(h/r0) - atan(h/r)) / step rows lie within r.

    The search looks at a sample of the ground drawn towards its dense part (``search_points``
    points).

    Limits (measured by ``benchmarks/bench_scanner_position.py``): the height assumes level,
    flat, open ground (on the compliance sites, tilted by up to 1.5° and shadowed by the
    scaffold, the height error is some 10 cm and the plan error up to 17 cm); a scanner on a
    lift, higher over the ground than 0.8 sqrt(r0 r1), may be given the lower of the two
    heights the rows allow instead of being refused. So the estimate is not used on its own by
    :func:`scaffscan.pipeline.inspect_file`. One whose ground is hidden or not flat, or one
    without a circular inner edge, is not located: a
    :class:`~scaffscan.geometry.FitFailure` says why.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> step = np.radians(0.2)
    >>> az = np.arange(np.radians(30), np.radians(150), step)
    >>> el = -np.arange(np.radians(8), np.radians(22), step)
    >>> a, e = (g.ravel() for g in np.meshgrid(az, el))
    >>> r = 1.6 / np.tan(-e)  # a flat ground 1.6 m under the head at (4, 2)
    >>> pts = np.column_stack([4 + r * np.cos(a), 2 + r * np.sin(a), np.zeros(len(a))])
    >>> np.round(locate_scanner(pts), 1).tolist()
    [4.0, 2.0, 1.6]
    """
    p = params if params is not None else ScannerParams()
    pts = as_points(xyz, min_count=10, name="xyz")
    origin = np.floor(np.median(pts, axis=0))  # site-grid coordinates: work near the origin
    pts = pts - origin
    z0 = float(np.percentile(pts[:, 2], 1))
    g = pts[pts[:, 2] < z0 + p.ground_band]
    if len(g) < 500:
        return FitFailure(f"{len(g)} ground points; at least 500 are needed")
    bin_rad = np.radians(p.bin_deg)
    cells = np.floor(g[:, :2] / 0.1).astype(np.int64)
    lo = cells.min(axis=0)
    span = int(cells[:, 1].max() - lo[1]) + 1
    _, first, inverse, counts = np.unique(
        _cell_keys(cells, lo, span), return_index=True, return_inverse=True, return_counts=True
    )
    densest = (cells[first[int(np.argmax(counts))]] + 0.5) * 0.1
    sample = _dense_sample(g[:, :2], inverse.reshape(-1), counts, p.search_points)
    best, best_score = densest, float("inf")
    # coarse to fine: the whole search area, then round the best at a fifth of the step,
    # twice; only where no ground point lies within a step (the ground under a scanner is
    # empty out to its inner edge)
    for radius, step in (
        (p.search_radius, p.search_step),
        (p.search_step, p.search_step / 5),
        (p.search_step / 5, p.search_step / 25),
    ):
        offsets = np.arange(-radius, radius + 1e-9, step)
        grid = (best + np.stack(np.meshgrid(offsets, offsets), axis=-1).reshape(-1, 2)).copy()
        mine = np.floor(grid / step).astype(np.int64)
        lo_s, hi_s = mine.min(axis=0), mine.max(axis=0)
        span_s = int(hi_s[1] - lo_s[1]) + 1
        # the ground's cells among the grid's: a box round it, then the exact cell
        box = ((g[:, :2] >= (lo_s - 1) * step) & (g[:, :2] < (hi_s + 2) * step)).all(axis=1)
        taken = np.floor(g[box, :2] / step).astype(np.int64)
        taken = taken[((taken >= lo_s) & (taken <= hi_s)).all(axis=1)]
        occupied = np.isin(_cell_keys(mine, lo_s, span_s), _cell_keys(taken, lo_s, span_s))
        free = grid[~occupied]
        if len(free):
            sc = _scores(sample, free, bin_rad, p)
            k = int(np.argmin(sc))
            if sc[k] < best_score:
                best, best_score = free[k], float(sc[k])
    if best is None or not np.isfinite(best_score):
        return FitFailure("no circular inner edge in the ground: the scanner is not over it")
    centre = np.asarray(best, dtype=np.float64)
    for _ in range(6):
        rho, idx = _edge(g, centre, bin_rad)
        med = float(np.median(rho))
        keep = np.abs(rho - med) < max(3 * float(np.median(np.abs(rho - med))), 0.005)
        if keep.sum() < p.min_bins:
            return FitFailure("the ground's inner edge spans too few azimuths")
        centre, r0 = _circle(g[idx[keep], :2])
    rho, idx = _edge(g, centre, bin_rad)
    spread = _score(rho, p)
    if spread > p.max_spread:
        return FitFailure(
            f"the ground's inner edge is no circle round one place ({spread:.3f} relative "
            f"spread, at most {p.max_spread}); the ground is not flat or not seen round it"
        )
    zg = float(np.median(g[idx, 2]))
    d = g[:, :2] - centre
    rho_all = np.hypot(d[:, 0], d[:, 1])
    az_all = np.arctan2(d[:, 1], d[:, 0])
    first = np.sort(az_all[np.abs(rho_all - r0) < 0.005])  # the lowest row, range noise and all
    gaps = np.diff(first)
    gaps = gaps[gaps > 1e-5]  # the rows above share its azimuths
    if len(gaps) < 20:
        return FitFailure("too few points on the lowest row to measure the angular step")
    step = float(np.percentile(gaps, 25))  # a point missed doubles a gap, never halves one
    step = float(np.median(gaps[(gaps > 0.5 * step) & (gaps < 1.5 * step)]))
    h = _height(rho_all, az_all, r0, step, p)
    if h is None:
        return FitFailure("the rows on the ground round the scanner give no height")
    out: FloatArray = np.array([centre[0], centre[1], zg + h]) + origin
    return out
