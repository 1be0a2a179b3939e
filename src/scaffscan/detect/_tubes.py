"""Tube detection, the driver: :func:`detect_tubes` and its steps, top to bottom.

The method, step by step (the numbers are the defaults of the :class:`TubeParams` fields; the
steps live in ``_tube_fragments`` (1-2), ``_tube_fits`` (3-4), ``_tube_nodes`` (5, 10),
``_tube_projection`` (6), ``_tube_fixed`` and ``_tube_noisy`` (7), ``_tube_sparse`` (8-9)):

1. On a 3 cm voxel sample, points whose 16-neighbourhood is linear (linearity >= 0.6) are
   candidates; a neighbour graph joins two candidates when their directions agree within
   12° and each lies within 2.5 cm of the other's line; its connected components are the
   fragments.
2. Fragments are merged when collinear (within 4°, ends within 3 cm of the other's line)
   and the gap between them is at most 1 m, so tubes broken by occlusion or couplers come
   out whole. Collinear members meeting at a node (a ledger of bay 1 and of bay 2 at their
   upright) also merge here, and are split again in step 5.
3. Every point of the full cloud within the gate radius of a fragment's line is gathered
   (points near nodes that features called planar included), and the centreline is found by
   iterative slicing: 5 cm slices along the current axis (10 cm on noisy scans), a circle
   fitted to each slice's points projected on the plane normal to the axis (arcs are
   fine: a scanner sees a half cylinder), slices kept where the diameter is plausible and
   the rms low, a robust line fitted through the kept centres; repeated until the axis turns
   by less than 0.1°.
4. ``diameter`` is the median of the kept slice diameters; the ends come from the extent of
   the cylinder's inlier points between the first and the last kept slice; ``straightness``
   is the largest distance of a kept slice centre from the axis; ``rms`` the radial
   residual of the inliers. Fits with too few kept slices, a diameter out of range or a
   residual well above the scan's noise (estimated over all fits) are dropped: board
   edges, people, clutter.
5. A horizontal or sloping tube crossed in its interior by an upright (within the two radii
   plus 3 cm) is split there, and an end that stops at an upright is carried to the
   upright's axis: members come out node to node, as system scaffolds are built (and as the
   truth models them).
6. Projection (after steps 1-4): along each dominant axis of the fits so far (up to three
   perpendicular ones), the points are binned (5 mm) on the plane normal to it and filtered
   by a ring of the scan's tube radius minus its interior; peaks are candidate axes, cut
   into runs where the ring has points (gaps over 0.3 m split) and fitted as in 3 with a
   tight gate, a trimmed circle fit per slice and, for level tubes, the points above the
   tube's top (a deck) left out. Each candidate is also fitted with a gate 5 mm (or 3 x the
   noise) past the scan's tube radius, which leaves out the ends of a deck's planks that
   flank a transom under the deck a few millimetres from it; such a fit counts for a level
   member whose axis passes within 2 cm of two upright axes, where no wide-gate fit of the
   scan's radius holds its points, and whose points, where they are mostly on its sides,
   bend as a tube's cross-section does (the end faces of two bays' planks meeting over a
   removed transom fit a circle between them, but run straight: :func:`_bends`). Fits must
   show an arc of at least 90 degrees, and every fit's radius must be within 3.5 mm (or
   0.6 x the median residual) of the scan's length-weighted median radius (wide refits of
   merged axes off it are dropped before they can hide their parts).
7. Noisy scans (radial noise on the tubes, estimated from fixed-radius fits of the
   fragments, above 6 mm: SLAM): fragments are also looked for on a 4.5 cm sample (the
   range noise smears a tube's cross-section along the ray into a ribbon several cm wide,
   planar rather than linear on the 3 cm sample of a dense scan), and steps 3-6 are
   replaced by a batched robust (Huber) Gauss-Newton fit of the axis minimising
   ``|distance - r|`` with ``r`` fixed to the nominal 48.3 mm tube; cross-sections flat as a
   strip (one beam's line, smeared along the ray) are fitted as the strip's centre line
   (which lies on the scanner's side of the axis, up to a radius off), from the points within
   the radius plus 5 mm of it across the ray (the smears of a toe-board above an outer
   ledger and of the deck's edge beside it run parallel to the tube's and do not pull it
   off). A fit must hold most of its gathered points as inliers, have an empty shell
   (8 cm past its gate: a board's edge does not; a strip's shell may be as full as its
   gate, since those boards fill it) and a residual near the noise (a strip's spread up to
   3 x the noise plus 3 mm, at least 1.5 cm); the ends drop isolated points past a gap.
   Collinear fits (within 3°, or 10° for pieces under 0.6 m) whose ends (a short piece's
   middle) lie within ``max(2 cm, 2 x noise)`` of the longer one's axis and that overlap or
   are apart by up to 0.5 m are joined (twice over): one beam pass sees a tube in pieces.
   Vertical pieces that follow each other up a column (within 5°, axes within 5 cm at the
   gap, apart by up to 0.5 m: a deck's thickness) but whose joined directions put them too
   far off each other's axis are fitted again as one tube over their points, kept where that
   fit reaches the lowest foot and the highest head (within 10 cm) and holds 80 % of each
   piece's points: an upright comes out whole across a deck, not across an unseen stretch.
   A fit under 1 m within 12° of level is then made level about its middle (a transom seen
   by a few beam passes holds too few points to set its slope). Last, level strips along
   the façade (x) are moved back by the radius along their ray, away from the sensor: its
   place across the façade is where the strips' rays meet in the (y, z) plane (a mobile
   scanner walks along the façade), and only strips whose ray passes within 0.5 m of it
   move (a fixed side, -y, costs F1 on terrestrial scans whose station on a lift sees
   tubes from inside). Level members flush in a deck
   (a transom in the gap between the planks' ends, inside the deck's smear) are looked
   for between every two uprights at their shared node heights: the column over the gap
   is empty where the member was removed and filled by its bottom or crown where it is
   there, told apart by the band's curvature or, where that is unclear, by the sensor's
   height (:func:`_flush_noisy`); a level fit more than 4° askew to the corridor holds it
   only in doubt (its points count as free there, and a member found replaces it).
   ``diameter`` is then the nominal one.
8. Scans that are not noisy, after step 6, with the stations (``stations`` and a ``station``
   field): uprights seen by a few scan lines (vertical fragments no fit holds) are fitted with
   the nominal radius from the scanners' side: a narrow arc fits a circle on either side of it
   almost as well, and the axis lies behind it, away from each point's scanner (robust
   Gauss-Newton over the plan offset and tilt; kept where the points lie on the circle within
   the noise, the shell is empty and most points face their scanner). Then linear fragments
   (of the first and the second
   look) that no fit holds, at least 0.5 m long, are fitted as in 7; strips among them
   (a tube seen as one or two lines of points, no arc for a circle: an inner ledger seen by
   a mobile scanner over the outer one's top) are kept where they are level, run from one
   upright axis to another (within the radius plus 2 cm of both), hold few points of other
   fits or of level surfaces (planks) and have a mostly empty shell.
9. Scans that are not noisy, last: level members seen by a few scan lines (20 to 80 points
   on a transom, too few for the slices' circles) are looked for between every two upright
   fits, where the axis is known up to its height and its offset: circles of the scan's
   radius fitted to the unheld points of the corridor, seen as an arc, not a straight line,
   apart from the heights of the surfaces beside, or, flush in a deck, at a node height
   both uprights share (see :func:`_sparse_members`).
10. A fit shorter than 1.5 m must come within 10 cm (plus its radius) of a longer fit's
   axis (be joined to the frame at a node); on scans that are not noisy a vertical one may
   instead continue another vertical fit (an upright broken into pieces) or, from 1 m long,
   meet any other fit.

Speed: points are looked up through a grid of sorted cell keys (no per-line pass over the
cloud), circles are fitted for all slices at once, and a line whose axis has settled
(turns by less than 0.1 degrees, moves and changes radius by less than 0.2 mm in a round)
is not sliced again.
"""

from __future__ import annotations

import numpy as np

from scaffscan._validate import as_points, check_positive
from scaffscan.cloud import PointCloud
from scaffscan.detect._tube_base import _Fit, _Line
from scaffscan.detect._tube_fits import _common_radius, _dedupe, _fit_all, _scan_radius
from scaffscan.detect._tube_fixed import _tube_noise
from scaffscan.detect._tube_fragments import _flat_surfaces, _fragments, _merge
from scaffscan.detect._tube_nodes import _between_uprights, _joined, _split_at_uprights
from scaffscan.detect._tube_noisy import _detect_noisy
from scaffscan.detect._tube_params import TubeParams
from scaffscan.detect._tube_projection import _projection_lines
from scaffscan.detect._tube_sparse import (
    _sparse_members,
    _sparse_uprights,
    _straight_section,
    _strips,
)
from scaffscan.detect._types import TubeFit
from scaffscan.errors import InvalidInputError
from scaffscan.model import TUBE_DIAMETER
from scaffscan.typing import ArrayLike, BoolArray, FloatArray, RngLike

__all__ = ["detect_tubes"]


def detect_tubes(
    cloud: PointCloud,
    *,
    diameter_range: tuple[float, float] = (0.035, 0.065),
    min_length: float = 0.25,
    projection: bool = True,
    stations: ArrayLike | None = None,
    rng: RngLike = None,
    params: TubeParams | None = None,
) -> list[TubeFit]:
    """Find the tubes in a scaffold cloud: axis, diameter, straightness and their points.

    Parameters
    ----------
    cloud : PointCloud
        Scaffold points, best the ``scaffold`` mask of :func:`level_cloud` (ground, wall and
        clutter removed); any frame and orientation, 1 cm spacing or so.
    diameter_range : (float, float)
        Plausible outer diameters, metres; a fit outside is not a tube.
    min_length : float
        Shortest tube reported, metres (the length of its valid, point-backed part).
    projection : bool
        Also look for members along the scan's dominant axes by projection (see Notes, 6) and
        for strips (Notes, 8); assumes +z is up (the :func:`level_cloud` frame) for the deck
        rule, and on noisy scans x along the façade to move strips back (Notes, 7).
    stations : array_like of shape (k, 3), optional
        The scanner centres in the cloud's frame, row ``i`` where the points whose ``station``
        field is ``i`` were scanned from: with them (and the field), uprights seen by a few
        scan lines, a narrow arc facing the scanner, are fitted too (see Notes, 8).
    rng : seed or Generator
        Reserved; the result does not depend on it today.
    params : TubeParams, optional
        The thresholds of every step (default ``TubeParams()``, the values the benchmarks were
        measured with).

    Returns
    -------
    list of TubeFit
        Sorted by start (z, then x, then y). ``tube.start`` is the lower end (for horizontal
        tubes: the end with the smaller x, then y). ``point_index`` indexes ``cloud``.

    Notes
    -----
    The method is set out step by step, with the thresholds' defaults, in the docstring of
    ``scaffscan.detect._tubes`` (this function's module): 1-2, linear fragments on a 3 cm
    sample, merged when collinear; 3-4, iterative slicing, a circle per slice and a robust
    line through their centres; 5, horizontals split at the uprights; 6, members along the
    dominant axes by projection; 7, on noisy scans (SLAM), fixed-radius axis fits instead of
    3-6; 8-9, on scans that are not noisy, strips and members seen by a few scan lines; 10,
    short fits must meet the frame.

    Examples
    --------
    >>> from scaffscan.cloud import PointCloud
    >>> detect_tubes(PointCloud(np.zeros((10, 3))))
    []
    """
    lo_d, hi_d = _checked_diameters(diameter_range)
    min_length = check_positive(min_length, name="min_length")
    del rng
    p = _checked_params(params)
    if len(cloud) < p.min_fit_points:
        return []
    origin = np.floor(np.median(cloud.xyz, axis=0))
    pts = cloud.xyz - origin
    lines = _fragments(pts, params=p)
    if not lines:
        return []
    lines = _merge(lines, params=p)
    r_lo, r_hi = lo_d / 2, hi_d / 2
    r_nom = float(np.clip(TUBE_DIAMETER / 2, r_lo, r_hi))
    noise = _scan_noise(pts, lines, r_nom, params=p)
    if noise > p.noisy:
        fits = _detect_noisy(pts, lines, r_lo, r_hi, noise, projection=projection, params=p)
        return _finish(pts, fits, origin, min_length, common=False, params=p)
    level, sheer = _flat_surfaces(pts, params=p)
    fits, more = _slicing_fits(pts, lines, r_lo, r_hi, level, params=p)
    if projection and fits:
        fits = _projection_fits(pts, fits, r_lo, r_hi, min_length, params=p)
    fits = _merged_refits(pts, fits, r_lo, r_hi, projection=projection, params=p)
    if projection:  # level members between uprights: +z is up
        heads = _point_heads(cloud, stations, origin)
        fits = _sparse_fits(
            pts, lines + more, fits, r_nom, noise, level, sheer, heads=heads, params=p
        )
    return _finish(pts, fits, origin, min_length, common=True, params=p)


def _point_heads(
    cloud: PointCloud, stations: ArrayLike | None, origin: FloatArray
) -> FloatArray | None:
    """Each point's scanner centre (n, 3), less ``origin``, from the ``station`` field and the
    ``stations`` rows (NaN where the field names no row); None without either."""
    if stations is None or "station" not in cloud.fields:
        return None
    heads = as_points(stations, name="stations")
    sid = np.asarray(cloud["station"]).astype(np.int64)
    known = (sid >= 0) & (sid < len(heads))
    out = np.full((len(cloud), 3), np.nan)
    out[known] = heads[sid[known]] - origin
    return out


def _checked_diameters(diameter_range: tuple[float, float]) -> tuple[float, float]:
    """The plausible diameters ``(low, high)`` (metres), checked: positive, low < high."""
    lo_d, hi_d = (float(v) for v in diameter_range)
    check_positive(lo_d, name="diameter_range[0]")
    if not hi_d > lo_d:
        raise InvalidInputError(
            f"diameter_range must be (low, high), low < high; got {diameter_range}"
        )
    return lo_d, hi_d


def _checked_params(params: TubeParams | None) -> TubeParams:
    """``params``, or the defaults for None; anything else is refused."""
    if params is None:
        return TubeParams()
    if not isinstance(params, TubeParams):
        raise InvalidInputError(f"params must be a TubeParams; got {type(params).__name__}")
    return params


def _scan_noise(pts: FloatArray, lines: list[_Line], r: float, *, params: TubeParams) -> float:
    """The scan's radial noise on its tubes (metres, :func:`_tube_noise`): a quick estimate on
    every k-th point (``params.noise_sample`` of them) decides clear cases; near the threshold
    (and for the noisy fits, which use its value) the estimate on all points."""
    p = params
    step = max(1, len(pts) // p.noise_sample)
    noise = _tube_noise(pts[::step], lines, r, params=p) if step > 1 else p.noisy
    if noise > p.noise_recheck * p.noisy:
        noise = _tube_noise(pts, lines, r, params=p)
    return noise


def _slicing_fits(
    pts: FloatArray,
    lines: list[_Line],
    r_lo: float,
    r_hi: float,
    level: BoolArray,
    *,
    params: TubeParams,
) -> tuple[list[_Fit], list[_Line]]:
    """Steps 3-4 on the merged fragments ``lines``, then a second look at what is left once the
    found tubes and the flat, level surfaces (``level`` (n,): decks) are taken out: ledgers
    and transoms right under a deck are not linear while the deck is there. Returns the fits
    (duplicates dropped) and the second look's merged fragments."""
    p = params
    fits = _fit_all(pts, lines, r_lo, r_hi, params=p)
    rest = np.ones(len(pts), dtype=bool)
    for f in fits:
        rest[f.index] = False
    rest &= ~level
    more = _fragments(pts, subset=np.flatnonzero(rest), params=p)
    if more:
        more = _merge(more, params=p)
        fits += _fit_all(pts, more, r_lo, r_hi, params=p)
    return _dedupe(fits, params=p), more


def _projection_fits(
    pts: FloatArray,
    fits: list[_Fit],
    r_lo: float,
    r_hi: float,
    min_length: float,
    *,
    params: TubeParams,
) -> list[_Fit]:
    """Step 6, a third look: axis-parallel members by projection along the dominant axes
    (members whose neighbourhoods are planar next to a deck, sparse or noisy scans), fitted
    with a wide gate and, for level members between two uprights, a tight one
    (:func:`_tight_fits`); ``fits`` with the new fits, duplicates dropped."""
    p = params
    noise = float(np.median([f.rms for f in fits]))
    lines_p = _projection_lines(pts, fits, r_lo, r_hi, noise, min_length, params=p)
    if not lines_p:
        return fits
    gate_p = r_hi + p.gate_pad(noise)
    up = np.array([0.0, 0.0, 1.0])
    wide = _fit_all(pts, lines_p, r_lo, r_hi, gate0=gate_p, up=up, params=p)
    tight = _tight_fits(pts, lines_p, fits, r_lo, r_hi, noise, params=p)
    # a wide fit off the scan's radius is dropped at the end anyway: here already, so it does
    # not hide a tight fit of the same points; a good wide fit is preferred
    r_scan, tol = _scan_radius(fits, params=p)
    wide = [f for f in wide if abs(f.radius - r_scan) <= tol]
    owned = np.zeros(len(pts), dtype=bool)
    for f in wide:
        owned[f.index] = True
    tight = [f for f in tight if owned[f.index].mean() <= p.tight_held]
    return _dedupe(fits + wide + tight, radius=(r_scan, tol), params=p)


def _tight_fits(
    pts: FloatArray,
    lines_p: list[_Line],
    fits: list[_Fit],
    r_lo: float,
    r_hi: float,
    noise: float,
    *,
    params: TubeParams,
) -> list[_Fit]:
    """The projection candidates ``lines_p`` fitted with a gate tight about the scan's tube
    radius: the ends of the deck's planks flank a transom under a deck within millimetres and
    pull the wide fit off. Such a fit must join two uprights (:func:`_between_uprights`) and
    its points must bend as a tube's do (:func:`_straight_section`)."""
    p = params
    r_typ = float(np.median([f.radius for f in fits]))
    pad_p = max(p.proj_pad, p.proj_pad_noise * noise)
    # only level candidates near two upright axes (the fits are checked again below)
    lines_t = _between_uprights(lines_p, fits, tol=p.node_axis + p.proj_slack, params=p)
    up = np.array([0.0, 0.0, 1.0])
    tight = _fit_all(
        pts, lines_t, r_lo, r_hi, gate0=r_typ + pad_p, up=up, pad=pad_p, dedupe=False, params=p
    )
    tight = _dedupe(_between_uprights(tight, fits, params=p), params=p)
    # the end faces of two bays' planks that meet over a node (a transom removed under a deck)
    # fit a circle between them; a tube's points bend, a face runs straight
    return [f for f in tight if not _straight_section(pts, f, noise, params=p)]


def _merged_refits(
    pts: FloatArray,
    fits: list[_Fit],
    r_lo: float,
    r_hi: float,
    *,
    projection: bool,
    params: TubeParams,
) -> list[_Fit]:
    """A second round: the refined axes merged (fragments seen from different sides,
    occlusions) and fitted again. A merged group that fails keeps its parts; so does one whose
    wider gate took in what flanks the tube (plank ends beside a transom) and whose radius is
    off the scan's."""
    p = params
    axes = [_Line(f.point, f.direction, f.t0, f.t1, f.index) for f in fits]
    if not axes:
        return fits
    noise = float(np.median([f.rms for f in fits]))
    refit = _fit_all(
        pts,
        _merge(axes, max_deg=p.remerge_deg, max_offset=p.remerge_offset, params=p),
        r_lo,
        r_hi,
        gate0=r_hi + p.gate_pad(noise),
        up=np.array([0.0, 0.0, 1.0]) if projection else None,
        params=p,
    )
    r_scan, tol = _scan_radius(fits, params=p)
    refit = [f for f in refit if abs(f.radius - r_scan) <= tol]
    return _dedupe(refit + fits, radius=(r_scan, tol), params=p)


def _sparse_fits(
    pts: FloatArray,
    lines: list[_Line],
    fits: list[_Fit],
    r_nom: float,
    noise: float,
    level: BoolArray,
    sheer: BoolArray,
    *,
    heads: FloatArray | None = None,
    params: TubeParams,
) -> list[_Fit]:
    """Steps 8-9: ``fits`` with the strips among the linear fragments ``lines`` that no fit
    holds, then the level members seen by a few scan lines between two uprights; ``noise`` is
    the scan's (:func:`_scan_noise`), ``level`` and ``sheer`` (n,) the flat level and upright
    surfaces (:func:`_flat_surfaces`)."""
    p = params
    if heads is not None:
        fits = _sparse_uprights(pts, lines, fits, r_nom, noise, level, heads, params=p)
    fits += _strips(pts, lines, fits, r_nom, noise, level, up=np.array([0.0, 0.0, 1.0]), params=p)
    r_scan, _tol = _scan_radius(fits, params=p)
    if r_scan > 0:
        noise_fits = float(np.median([f.rms for f in fits]))
        fits += _sparse_members(pts, fits, r_scan, noise_fits, sheer=sheer, params=p)
    return fits


def _finish(
    pts: FloatArray,
    fits: list[_Fit],
    origin: FloatArray,
    min_length: float,
    *,
    common: bool,
    params: TubeParams,
) -> list[TubeFit]:
    """The fits as :class:`TubeFit` in the cloud's frame (``origin`` added back), sorted: at
    least ``min_length`` long, of the scan's radius (with ``common``), split at the uprights
    and joined to the frame (steps 5 and 10)."""
    fits = [f for f in fits if f.length >= min_length]
    if common:
        fits = _common_radius(fits, params=params)
    fits = _split_at_uprights(pts, fits, min_length, params=params)
    fits = _joined(fits, pieces=common, params=params)
    out = [f.to_tubefit(origin) for f in fits]
    out.sort(
        key=lambda t: (
            round(float(t.tube.start[2]), 3),
            float(t.tube.start[0]),
            float(t.tube.start[1]),
        )
    )
    return out
