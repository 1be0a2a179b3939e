"""Tube extraction: linear candidates, direction-aware clustering, merging, iterative slicing."""

from __future__ import annotations

import dataclasses
import itertools
from collections.abc import Iterator
from dataclasses import dataclass
from typing import TypeVar

import numpy as np
import numpy.typing as npt

from scaffscan._validate import check_positive
from scaffscan.cloud import PointCloud
from scaffscan.detect._features import point_features
from scaffscan.detect._types import TubeFit
from scaffscan.errors import InvalidInputError
from scaffscan.geometry import Circle2D, fit_circle, perpendicular_frame
from scaffscan.model import TUBE_DIAMETER, Tube
from scaffscan.typing import BoolArray, FloatArray, RngLike

__all__ = ["detect_tubes"]

IntArray = npt.NDArray[np.int64]
_T = TypeVar("_T", "_Line", "_Fit")

_COARSE = 0.03
"""Voxel of the sample whose neighbourhoods decide what is linear, metres."""
_MIN_LINEARITY = 0.6
_GROW_DEG = 12.0
_GROW_OFFSET = 0.025
_MERGE_DEG = 4.0
_MERGE_OFFSET = 0.03
_MERGE_GAP = 1.0
_SLICE = 0.05
_MAX_ITER = 8
_CONVERGED_DEG = 0.1
_SETTLED = 2e-4
"""A line whose axis moved and whose radius changed by less than this (metres) in a round of
slicing, turning by less than ``_CONVERGED_DEG``, keeps its fit."""
_NODE_TOL = 0.03
_NOISY = 0.006
_SHELL = 0.08
"""Width of the shell around a noisy fit's gate that must be mostly empty, metres."""
_MAX_SHELL = 0.5
_MAX_SHELL_STRIP = 1.0
"""The shell of a strip (noisy scans) may hold as many points as its gate: an outer ledger's
smear runs beside the toe-board's and the deck edge's, which fill its shell."""
_STRIP_RMS = 3.0
"""A strip's spread about its centre line may be up to this many noise widths (plus 3 mm)."""
_STRIP_WIDTH = 0.015
"""A strip's spread may always be this much (metres): two passes' lines a drift apart."""
_NOISY_VOXEL = 0.045
"""Voxel of the second, coarser sample linear fragments are looked for on noisy scans, metres."""
_BAND_PAD = 0.005
"""A strip's band: its points lie within the radius plus this (metres) across the ray."""
_NOISE_SAMPLE = 30_000
"""Points the quick noise estimate of :func:`detect_tubes` looks at (every k-th)."""
"""Scans whose range noise is above this (metres) get fixed-radius axis fits."""


def detect_tubes(
    cloud: PointCloud,
    *,
    diameter_range: tuple[float, float] = (0.035, 0.065),
    min_length: float = 0.25,
    projection: bool = True,
    rng: RngLike = None,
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
    rng : seed or Generator
        Reserved; the result does not depend on it today.

    Returns
    -------
    list of TubeFit
        Sorted by start (z, then x, then y). ``tube.start`` is the lower end (for horizontal
        tubes: the end with the smaller x, then y). ``point_index`` indexes ``cloud``.

    Notes
    -----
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
       height (:func:`_flush_noisy`). ``diameter`` is then the nominal one.
    8. Scans that are not noisy, after step 6: linear fragments (of the first and the second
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
    lo_d, hi_d = (float(v) for v in diameter_range)
    check_positive(lo_d, name="diameter_range[0]")
    if not hi_d > lo_d:
        raise InvalidInputError(
            f"diameter_range must be (low, high), low < high; got {diameter_range}"
        )
    min_length = check_positive(min_length, name="min_length")
    del rng
    n = len(cloud)
    if n < 20:
        return []
    origin = np.floor(np.median(cloud.xyz, axis=0))
    pts = cloud.xyz - origin
    lines = _fragments(pts)
    if not lines:
        return []
    lines = _merge(lines)
    r_nom = float(np.clip(TUBE_DIAMETER / 2, lo_d / 2, hi_d / 2))
    # a quick estimate on every k-th point decides clear cases; near the threshold (and for the
    # noisy fits, which use its value) the estimate on all points
    step = max(1, n // _NOISE_SAMPLE)
    noise = _tube_noise(pts[::step], lines, r_nom) if step > 1 else _NOISY
    if noise > 0.6 * _NOISY:
        noise = _tube_noise(pts, lines, r_nom)
    noise0 = noise
    if noise > _NOISY:
        fits = _detect_noisy(pts, lines, lo_d / 2, hi_d / 2, noise, projection=projection)
        return _finish(pts, fits, origin, min_length, common=False)
    fits = _fit_all(pts, lines, lo_d / 2, hi_d / 2)
    # second look at what is left once the found tubes and the flat, level surfaces (decks) are
    # taken out: ledgers and transoms right under a deck are not linear while the deck is there
    rest = np.ones(n, dtype=bool)
    for f in fits:
        rest[f.index] = False
    level, sheer = _flat_surfaces(pts)
    rest &= ~level
    more = _fragments(pts, subset=np.flatnonzero(rest))
    if more:
        more = _merge(more)
        fits += _fit_all(pts, more, lo_d / 2, hi_d / 2)
    fits = _dedupe(fits)
    # third look: axis-parallel members by projection along the dominant axes (members whose
    # neighbourhoods are planar next to a deck, sparse or noisy scans)
    if projection and fits:
        noise = float(np.median([f.rms for f in fits]))
        up_axis = np.array([0.0, 0.0, 1.0])
        lines_p = _projection_lines(pts, fits, lo_d / 2, hi_d / 2, noise, min_length)
        if lines_p:
            gate_p = hi_d / 2 + max(0.012, 3.5 * noise)
            wide = _fit_all(pts, lines_p, lo_d / 2, hi_d / 2, gate0=gate_p, up=up_axis)
            # and with a gate tight about the scan's tube radius: the ends of the deck's planks
            # flank a transom under a deck within millimetres and pull the wide fit off; such a
            # fit must join two uprights, and is preferred to a wide fit of the same points
            r_typ = float(np.median([f.radius for f in fits]))
            pad_p = max(_PROJ_PAD, 3.0 * noise)
            # only level candidates near two upright axes (the fits are checked again below)
            lines_t = _between_uprights(lines_p, fits, tol=_NODE_AXIS + 0.03)
            r_scan, tol = _scan_radius(fits)
            tight = _fit_all(
                pts,
                lines_t,
                lo_d / 2,
                hi_d / 2,
                gate0=r_typ + pad_p,
                up=up_axis,
                pad=pad_p,
                dedupe=False,
            )
            tight = _dedupe(_between_uprights(tight, fits))
            # the end faces of two bays' planks that meet over a node (a transom removed under
            # a deck) fit a circle between them; a tube's points bend, a face runs straight
            tight = [f for f in tight if not _straight_section(pts, f, noise)]
            # a wide fit off the scan's radius is dropped at the end anyway: here already, so
            # it does not hide a tight fit of the same points; a good wide fit is preferred
            wide = [f for f in wide if abs(f.radius - r_scan) <= tol]
            owned = np.zeros(len(pts), dtype=bool)
            for f in wide:
                owned[f.index] = True
            tight = [f for f in tight if owned[f.index].mean() <= 0.5]
            fits = _dedupe(fits + wide + tight, radius=(r_scan, tol))
    # second round: merge the refined axes (fragments seen from different sides, occlusions)
    axes = [_Line(f.point, f.direction, f.t0, f.t1, f.index) for f in fits]
    if axes:
        noise = float(np.median([f.rms for f in fits]))
        refit = _fit_all(
            pts,
            _merge(axes, max_deg=2.0, max_offset=0.012),
            lo_d / 2,
            hi_d / 2,
            gate0=hi_d / 2 + max(0.012, 3.5 * noise),
            up=np.array([0.0, 0.0, 1.0]) if projection else None,
        )
        # a merged group that fails keeps its parts; so does one whose wider gate took in what
        # flanks the tube (plank ends beside a transom) and whose radius is off the scan's
        r_scan, tol = _scan_radius(fits)
        refit = [f for f in refit if abs(f.radius - r_scan) <= tol]
        fits = _dedupe(refit + fits, radius=(r_scan, tol))
    if projection:  # level members between uprights: +z is up
        fits += _strips(pts, lines + more, fits, r_nom, noise0, level, up=np.array([0.0, 0.0, 1.0]))
        r_scan, _tol = _scan_radius(fits)
        if r_scan > 0:
            noise = float(np.median([f.rms for f in fits]))
            fits += _sparse_members(pts, fits, r_scan, noise, sheer=sheer)
    return _finish(pts, fits, origin, min_length, common=True)


_STRIP_LONG = 0.5
"""Shortest strip fit (metres) the scans that are not noisy take from leftover fragments."""
_STRIP_NODE = 0.02
"""A strip's line passes within the radius plus this (metres) of two upright axes."""


def _strips(
    pts: FloatArray,
    lines: list[_Line],
    fits: list[_Fit],
    r: float,
    noise: float,
    level: npt.NDArray[np.bool_],
    *,
    up: FloatArray,
) -> list[_Fit]:
    """Tubes seen as a strip (one scan line or two along the tube, no arc to fit a circle to) on
    a scan that is not noisy: fixed-radius strip fits (see :func:`_fit_fixed`) of the linear
    ``lines`` whose points no fit holds, at least 0.5 m long, holding little of any fit's points
    and few points of flat level surfaces (``level`` (n,): a plank seen at a grazing angle is a
    strip too); only level members running from one upright to another (the strip's line
    passes within the radius plus 2 cm of two upright axes: it lies on the tube's surface).

    A mobile scanner with little range noise sees an inner ledger over the outer one's top as
    a line of points; the circle fits of the slices find nothing there. A board's edge is a strip
    too, but its shell (the board) is full, and such fits are dropped.
    """
    if not lines:
        return []
    owned = np.zeros(len(pts), dtype=bool)
    for f in fits:
        owned[f.index] = True
    left = [ln for ln in lines if owned[ln.members].mean() < 0.5 and ln.t1 - ln.t0 >= _STRIP_LONG]
    if not left:
        return []
    new = _fit_fixed(pts, left, r, max(noise, 0.002), up=up, strips_only=True)
    r_scan, _ = _scan_radius(fits)
    out = []
    for f in _between_uprights(new, fits, tol=r + _STRIP_NODE):
        if f.length < _STRIP_LONG or owned[f.index].mean() > 0.3 or level[f.index].mean() > 0.2:
            continue
        out.append(dataclasses.replace(f, radius=r_scan) if r_scan > 0 else f)
    return out


_SPARSE_SPAN = (0.5, 3.2)
"""Plan distances (metres) between two uprights a level member may join: a transom to a bay."""
_SPARSE_MIN = 15
"""Fewest points on the surface of a sparse member's fit."""
_SPARSE_ARC_DEG = 75.0
"""Least arc (degrees) of the cross-section its points cover: a plank's face or edge has none."""
_SPARSE_COVER = 0.6
"""Least fraction of tenths of the span between the uprights that hold one of its points."""
_SPARSE_INSIDE = 0.15
"""Most points (as a fraction of the surface points) inside the tube: a solid is not a tube."""
_SPARSE_END = 0.08
"""Points this close (metres, in plan) to an upright's axis are the node's, not the member's."""
_SPARSE_AXIS = 0.015
"""A sparse member's axis passes within this (metres) of the plane through the two upright
axes: a system scaffold's members meet at the uprights' nodes."""
_SPARSE_WIDE = 0.05
"""The corridor reaches this far (metres) past the tube's surface, to see the surfaces beside."""
_SPARSE_LINE = 0.6
"""Most of a sparse member's surface points (a fraction) one straight line may hold: within
1.5 mm, a line holds 40 degrees of the tube's arc, a board's face all of its points."""
_SPARSE_BIN = 0.004
"""Height bins (metres) in which a point past the tube's surface marks a surface."""


def _sparse_members(
    pts: FloatArray,
    fits: list[_Fit],
    r: float,
    noise: float,
    *,
    sheer: npt.NDArray[np.bool_],
) -> list[_Fit]:
    """Level members seen by a few scan lines, between two uprights, on a scan that is not noisy.

    A transom under a deck seen from afar holds 20 to 80 points on its 0.73 m: one or two scan
    lines winding round it, a couple of points per 5 cm slice, too few for the slices' circles
    or for a linear neighbourhood, and no line of points for a strip. Its axis, though, is
    known up to two numbers: it runs level between two uprights (+z is up). For every pair of
    upright fits (vertical within 5 degrees, 1 m or longer) 0.5 to 3.2 m apart in plan, along
    or square to a level fit of 1 m or more (within 3 degrees: the scaffold's grid) and with no
    upright between them, the points no fit holds are taken in the corridor between the two
    axes (8 cm off each node, within the radius plus 5 cm of the plane through both axes,
    within both uprights' heights) and projected along the corridor. Points past the tube's
    surface (the radius plus 1.5 cm plus the inlier band from the plane) or on a flat upright
    surface (``sheer`` (n,): toe-boards, plank ends) mark a surface at their height: the points
    within 4 to 8 mm of those heights are left out (a deck's top or bottom, a board beside).
    Every height the rest's histogram (2 cm bins) peaks at gets a circle of the scan's radius
    ``r`` fitted to the points within 4 cm (robust Gauss-Newton from an algebraic start), its
    centre within 1.5 cm of the plane. The fit is a member when at least 15 points lie on its
    surface (within ``max(3 mm, 2.5 noise)``), covering an arc of 75 degrees or more and six
    tenths of the span, with few points inside it (a solid), its points bending as the
    circle does (:func:`_bends`: a plank's end face beside a removed member runs straight), and
    no straight line holds 60 % of them within 1.5 mm (a board's face tangent to the circle,
    an edge seen end-on: on a tube's arc such a line holds 40 degrees). It runs from one
    upright's axis to the other.

    A member flush in a deck (its crown at the planks' top, seen from a station on the lift)
    lies at a surface's height and is left out above; its axis, though, is pinned: at a node
    height both uprights share (a level fit meets each of them within 1 cm of it, or it is a
    lift: a node of two uprights or more, :func:`_lift_heights`), in the plane through their
    axes. There the circle's centre is the one within 3 mm of the node that most of the
    corridor's points (surface points past the tube left out) lie on, and it is a member on
    the tests above with an arc of 45 degrees (its crown, or its bottom between the planks'
    ends), the straight-line test replaced by the bend test (a crown seen from above is
    nearly straight; the plank's top beside it is straight).

    What this leaves: a tube flush in a deck's planks (a steel deck's hooks), whose only
    visible part is its bottom a few millimetres below the planks' bottom, is not reported.
    """
    ups = _uprights(fits)
    owned = np.zeros(len(pts), dtype=bool)
    for f in _common_radius(fits):  # a fit off the scan's radius is dropped at the end
        owned[f.index] = True
    free, fx = _free_by_x(pts, owned)
    tol_in = max(0.003, 2.5 * noise)
    nodes = _node_heights(ups, fits, r)
    lifts = _lift_heights(nodes)
    out: list[_Fit] = []
    for i, j, a, u, span, z0, z1 in _upright_pairs(ups, fits):
        cand, q, t, side = _corridor(pts, free, fx, a, u, span)
        m = ((t > _SPARSE_END) & (t < span - _SPARSE_END) & (np.abs(side) < r + _SPARSE_WIDE)
             & (q[:, 2] > z0) & (q[:, 2] < z1))  # fmt: skip
        if m.sum() < _SPARSE_MIN:
            continue
        cand, t, side, z = cand[m], t[m], side[m], q[m, 2]
        # heights where points reach past the tube's surface (beside the plane through the
        # axes), or lie on an upright flat surface, are a surface's (a deck's top or bottom, a
        # plank's end, a toe-board): not the member's evidence
        wide = (np.abs(side) > r + _SPARSE_AXIS + tol_in) | sheer[cand]
        zb = np.floor((z - z.min()) / _SPARSE_BIN).astype(np.int64)
        busy = np.zeros(int(zb.max()) + 3, dtype=bool)
        busy[zb[wide] + 1] = True
        busy = busy[2:] | busy[1:-1] | busy[:-2]
        use = ~wide & ~busy[zb]
        found: list[float] = []
        if use.sum() >= _SPARSE_MIN:
            cu, tu, su, zu = cand[use], t[use], side[use], z[use]
            for zc in _peaks(zu, bin_=0.02, least=_SPARSE_MIN):
                near = np.abs(zu - zc) < 0.04
                c = _fixed_circle(np.column_stack([su[near], zu[near]]), r)
                if c is None or abs(c[0]) > _SPARSE_AXIS:
                    continue
                hit = _arc_member(cu, tu, su, zu, c, a, u, span, r, tol_in, noise)
                if hit is not None:
                    out.append(hit)
                    found.append(float(c[1]))
        # a member flush in a deck (planks on both sides up to its top or its bottom): its
        # surface is at the deck's height, but its axis is pinned to a node height both
        # uprights share, or a lift's; its crown or bottom must show between the planks
        for zc in _shared(nodes[i], nodes[j]) + [z_ for z_ in lifts if z0 < z_ < z1]:
            if any(abs(zc - o) < 0.04 for o in found):
                continue
            found.append(zc)  # each height once
            near = ~wide & (np.abs(z - zc) < r + 0.01)
            if near.sum() < _SPARSE_MIN:
                continue
            c = _pinned_circle(np.column_stack([side[near], z[near]]), np.array([0.0, zc]), r,
                               max(0.002, 1.5 * noise))  # fmt: skip
            if c is None:
                continue
            hit = _arc_member(
                cand[near], t[near], side[near], z[near], c, a, u, span, r, tol_in, noise,
                crown=True,
            )  # fmt: skip
            if hit is not None:
                out.append(hit)
    return _dedupe(out)


def _uprights(fits: list[_Fit]) -> list[_Fit]:
    """The fits within 5 degrees of vertical, 1 m or longer (+z is up)."""
    cos_v = np.cos(np.radians(5.0))
    return [f for f in fits if abs(f.direction[2]) > cos_v and f.length >= 1.0]


def _upright_pairs(
    ups: list[_Fit], fits: list[_Fit]
) -> Iterator[tuple[int, int, FloatArray, FloatArray, float, float, float]]:
    """Pairs of upright fits ``ups`` a level member may join: 0.5 to 3.2 m apart in plan, along
    or square to a level fit of ``fits`` 1 m or longer (within 3 degrees: the scaffold's grid),
    no upright between them, sharing 0.3 m of height at least. Yields ``(i, j, a, u, span, z0,
    z1)``: the indices, the plan point (2,) of the first axis, the unit plan direction (2,) to
    the second, their plan distance and the heights both span (metres)."""
    sin_h = np.sin(np.radians(3.0))
    grid = [f.direction for f in fits if abs(f.direction[2]) < sin_h and f.length >= 1.0]
    if len(ups) < 2 or not grid:
        return
    dirs = np.array(grid)[:, :2]
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    ends_z = np.array([f.point[2] + np.array([f.t0, f.t1]) * f.direction[2] for f in ups])
    lo_z, hi_z = ends_z.min(axis=1), ends_z.max(axis=1)
    for i, j in itertools.combinations(range(len(ups)), 2):
        z0, z1 = max(lo_z[i], lo_z[j]), min(hi_z[i], hi_z[j])
        if z1 - z0 < 0.3:
            continue
        zm = 0.5 * (z0 + z1)
        a, b = _xy_at(ups[i], zm), _xy_at(ups[j], zm)
        span = float(np.linalg.norm(b - a))
        if not _SPARSE_SPAN[0] <= span <= _SPARSE_SPAN[1]:
            continue
        u = (b - a) / span
        along = np.abs(dirs @ u)  # along a long level fit, or square to it
        if along.max() < np.cos(np.radians(3.0)) and along.min() > np.sin(np.radians(3.0)):
            continue
        if any(_between(_xy_at(g, zm), a, u, span, 0.1) for k, g in enumerate(ups)
               if k not in (i, j)):  # fmt: skip
            continue
        yield i, j, a, u, span, float(z0), float(z1)


_FLUSH_PIN = 0.003
"""A flush member's axis lies within this (metres) of the node both uprights share (the
plane through their axes at the node's height)."""
_FLUSH_ARC_DEG = 45.0
"""Least arc (degrees) of a flush member's cross-section: its crown or its bottom between the
planks (its place pinned, its points bending as the circle does)."""


def _arc_member(
    cand: IntArray,
    t: FloatArray,
    side: FloatArray,
    z: FloatArray,
    c: FloatArray,
    a: FloatArray,
    u: FloatArray,
    span: float,
    r: float,
    tol_in: float,
    noise: float,
    *,
    crown: bool = False,
) -> _Fit | None:
    """The level member of radius ``r`` whose cross-section centre is ``c`` (side, z) in the
    corridor from plan point ``a`` along ``u`` (``span`` metres), if its points show it: see
    :func:`_sparse_members` (with ``crown``, the bend test without the straight-line one)."""
    d = np.hypot(side - c[0], z - c[1])
    on = (d < r + tol_in) & (d > r - tol_in)
    if on.sum() < _SPARSE_MIN:
        return None
    inside = d < r - tol_in
    ang = np.degrees(np.arctan2(z[on] - c[1], side[on] - c[0]))
    cover = np.unique(np.floor(t[on] / span * 10)).size / 10
    least = _FLUSH_ARC_DEG if crown else _SPARSE_ARC_DEG
    if (_arc_deg(ang) < least or cover < _SPARSE_COVER
            or inside.sum() > _SPARSE_INSIDE * on.sum()):  # fmt: skip
        return None
    # an arc, not a straight line: a board's face or a plank's end tangent to the circle, an
    # edge seen end-on as one spot
    if not _bends(np.column_stack([side[on] - c[0], z[on] - c[1]]), r):
        return None
    xy = np.column_stack([side[on], z[on]])
    if not crown and _on_a_line(xy, max(0.0015, noise)) > _SPARSE_LINE:
        return None
    n3 = np.array([-u[1], u[0], 0.0])
    point = np.array([a[0], a[1], c[1]]) + c[0] * n3
    return _level_member(point, u, r, span, d[on] - r, cand[on], t[on], cover)


def _free_by_x(pts: FloatArray, owned: BoolArray) -> tuple[IntArray, FloatArray]:
    """The indices of the points no fit owns, sorted by x, and their x (m,), for
    :func:`_corridor`'s range lookups."""
    free = np.flatnonzero(~owned)
    free = free[np.argsort(pts[free, 0], kind="stable")]
    return free, np.asarray(pts[free, 0])


def _corridor(
    pts: FloatArray,
    free: IntArray,
    fx: FloatArray,
    a: FloatArray,
    u: FloatArray,
    span: float,
) -> tuple[IntArray, FloatArray, FloatArray, FloatArray]:
    """The free points (:func:`_free_by_x`) within 10 cm in x of the plan segment from ``a``
    (2,) along ``u`` (2,) over ``span`` between two uprights: their indices, positions (m, 3),
    and their distance along it and across it (m,), metres."""
    b = a + span * u
    k0, k1 = np.searchsorted(fx, [min(a[0], b[0]) - 0.1, max(a[0], b[0]) + 0.1])
    cand = free[k0:k1]
    q = pts[cand]
    t = (q[:, :2] - a) @ u
    side = (q[:, :2] - a) @ np.array([-u[1], u[0]])
    return cand, q, np.asarray(t), np.asarray(side)


def _level_member(
    point: FloatArray,
    u: FloatArray,
    r: float,
    span: float,
    res: FloatArray,
    index: IntArray,
    t_index: FloatArray,
    cover: float,
) -> _Fit:
    """A level member found between two uprights: its axis from ``point`` (3,) along the plan
    direction ``u`` (2,) over ``span`` metres, radius ``r``, fit residuals ``res`` (m,), the
    indices of its points and their positions along it, covering ``cover`` of the span."""
    return _Fit(
        point=point,
        direction=np.array([u[0], u[1], 0.0]),
        radius=r,
        t0=0.0,
        t1=span,
        rms=float(np.sqrt(np.mean(res**2))),
        straightness=0.0,
        index=index.astype(np.int64),
        t_index=t_index,
        n_slices=10,
        n_valid=max(1, round(cover * 10)),
    )


def _sector(xy: FloatArray) -> float:
    """Middle (radians) of the 74-degree sector (every 5 degrees) holding most of the points
    ``xy`` (m, 2; from a circle's centre): 5-degree bins of their angles summed over the
    window about each middle."""
    deg = np.degrees(np.arctan2(xy[:, 1], xy[:, 0]))
    # bin k holds the angles nearest 5 k degrees; the window: middles within 36.87 degrees
    hist = np.bincount(np.round(np.mod(deg, 360.0) / 5.0).astype(np.int64) % 72, minlength=72)
    half = int(np.degrees(np.arcsin(0.6)) // 5.0)
    count = sum(np.roll(hist, k) for k in range(-half, half + 1))
    return float(np.radians(5.0 * int(np.argmax(count))))


def _bends(xy: FloatArray, r: float) -> bool:
    """Whether the points ``xy`` (m, 2; metres from a circle's centre) bend as a tube of radius
    ``r`` does: those in the 74-degree sector most of them are in (:func:`_sector`; within
    0.6 r of its middle), turned so that it points up, fit ``h = a + b s + k s^2`` with ``k``
    towards the centre nearer the circle's ``1 / (2 r)`` than straight (0), and known well
    enough to tell the two apart (standard error under a third of ``1 / (2 r)``); 15 points at
    least. A board's face or a plank's end tangent to the circle runs straight."""
    if len(xy) < _SPARSE_MIN:
        return False
    best = _sector(xy)
    c, s_ = np.cos(best), np.sin(best)
    h = xy @ np.array([c, s_])  # along the sector's middle (out from the centre)
    x = xy @ np.array([-s_, c])  # across it
    sel = (np.abs(x) < 0.6 * r) & (h > 0)
    m = int(sel.sum())
    if m < _SPARSE_MIN:
        return False
    A = np.column_stack([np.ones(m), x[sel], x[sel] ** 2])
    coef, *_ = np.linalg.lstsq(A, h[sel], rcond=None)
    res = h[sel] - A @ coef
    cov = np.linalg.pinv(A.T @ A) * float(res @ res) / max(1, m - 3)
    k, se = -float(coef[2]), float(np.sqrt(max(cov[2, 2], 1e-18)))
    kc = 1.0 / (2.0 * r)
    return k >= 0.5 * kc and se <= kc / 3.0


def _pinned_circle(xy: FloatArray, pin: FloatArray, r: float, tol: float) -> FloatArray | None:
    """Centre (2,) of a circle of radius ``r`` near ``pin`` through the points ``xy`` (m, 2):
    of the centres within ``_FLUSH_PIN`` of the pin (0.5 mm steps), the one most points lie on
    (within ``tol`` of the circle; the nearest to the pin among equals); None with fewer than
    ``_SPARSE_MIN`` on it. A free fit would be drawn to the planks beside."""
    g = np.arange(-_FLUSH_PIN, _FLUSH_PIN + 1e-9, 0.0005)
    off = np.stack(np.meshgrid(g, g, indexing="ij"), axis=-1).reshape(-1, 2)
    off = off[np.linalg.norm(off, axis=1) <= _FLUSH_PIN + 1e-9]
    d = np.linalg.norm(xy[None, :, :] - (pin + off)[:, None, :], axis=2)
    votes = (np.abs(d - r) < tol).sum(axis=1)
    best = int(np.lexsort((np.linalg.norm(off, axis=1), -votes))[0])
    if votes[best] < _SPARSE_MIN:
        return None
    return np.asarray(pin + off[best])


def _node_heights(
    ups: list[_Fit], fits: list[_Fit], r: float, *, reach: float = 0.15
) -> list[list[float]]:
    """Per upright fit, the heights (metres) of the level fits (1 m or longer, within 3
    degrees of level) whose axis meets its axis (within the radius plus 3 cm in plan, inside
    the fit's extent or up to ``reach`` metres past its end): the scaffold's nodes on it."""
    sin_h = np.sin(np.radians(3.0))
    levels = [f for f in fits if abs(f.direction[2]) < sin_h and f.length >= 1.0]
    out: list[list[float]] = []
    for g in ups:
        zs = []
        for f in levels:
            p = _xy_at(g, float(f.point[2]))
            d2 = f.direction[:2] / np.linalg.norm(f.direction[:2])
            v = p - f.point[:2]
            tt = float(v @ d2)
            off = abs(float(v @ np.array([-d2[1], d2[0]])))
            if off < r + 0.03 and f.t0 - reach < tt < f.t1 + reach:
                zs.append(float(f.point[2] + tt * f.direction[2]))
        out.append(zs)
    return out


def _lift_heights(nodes: list[list[float]], tol: float = 0.01) -> list[float]:
    """Heights (metres) that are nodes of two uprights or more (within ``tol``): the lifts,
    level across the scaffold, where a member may meet uprights none of whose level fits at
    that height was found."""
    allz = sorted(z for zs in nodes for z in zs)
    out: list[float] = []
    k = 0
    while k < len(allz):
        m = k
        while m + 1 < len(allz) and allz[m + 1] - allz[k] < tol:
            m += 1
        owners = sum(any(abs(z - allz[k]) < tol for z in zs) for zs in nodes)
        if owners >= 2:
            out.append(float(np.mean(allz[k : m + 1])))
        k = m + 1
    return out


def _shared(a: list[float], b: list[float], tol: float = 0.01) -> list[float]:
    """Heights (metres) of ``a`` and ``b`` within ``tol`` of each other (each pair's mean),
    4 cm apart at least."""
    out: list[float] = []
    for za in sorted(a):
        for zb in b:
            zc = 0.5 * (za + zb)
            if abs(za - zb) < tol and all(abs(zc - o) >= 0.04 for o in out):
                out.append(zc)
    return out


def _xy_at(f: _Fit, z: float) -> FloatArray:
    """Plan position (2,) of a near-vertical fit's axis at height ``z``."""
    p = f.point + (z - f.point[2]) / f.direction[2] * f.direction
    return np.asarray(p[:2])


def _between(p: FloatArray, a: FloatArray, u: FloatArray, span: float, tol: float) -> bool:
    """Whether plan point ``p`` lies within ``tol`` of the segment from ``a`` along ``u``,
    inside its ends."""
    v = p - a
    t = float(v @ u)
    return tol < t < span - tol and abs(float(v @ np.array([-u[1], u[0]]))) < tol


def _peaks(z: FloatArray, *, bin_: float, least: int) -> list[float]:
    """Heights (metres) where a histogram of ``z`` peaks with at least ``least`` points in the
    bin and its two neighbours, from the highest count down, 6 cm apart at least."""
    lo = float(z.min())
    h = np.bincount(np.floor((z - lo) / bin_).astype(np.int64))
    s = np.convolve(h, np.ones(3), mode="same")
    out: list[float] = []
    for k in np.argsort(-s, kind="stable"):
        if s[k] < least:
            break
        zc = lo + (k + 0.5) * bin_
        if all(abs(zc - o) >= 0.06 for o in out):
            out.append(zc)
    return out


def _fixed_circle(
    xy: FloatArray, r: float, iters: int = 15, *, start: FloatArray | None = None
) -> FloatArray | None:
    """Centre (2,) of a circle of radius ``r`` through the points ``xy`` (m, 2): Gauss-Newton
    with Huber weights on ``|p - c| - r`` from ``start`` or else from
    :func:`scaffscan.geometry.fit_circle`'s centre (from the points' centroid where that fit
    fails or is off ``r`` by more than ``r``: a line, a corner); None with fewer than five
    points."""
    if len(xy) < 5:
        return None
    if start is not None:
        c = np.asarray(start, dtype=np.float64)
    else:
        free = fit_circle(xy)
        near_r = isinstance(free, Circle2D) and abs(free.radius - r) <= r
        c = free.centre if near_r and isinstance(free, Circle2D) else xy.mean(axis=0)
    for _ in range(iters):
        v = c - xy
        dist = np.maximum(np.linalg.norm(v, axis=1), 1e-9)
        res = dist - r
        w = np.minimum(1.0, 0.003 / np.maximum(np.abs(res), 1e-12))
        J = v / dist[:, None]
        step, *_ = np.linalg.lstsq(J * w[:, None] ** 0.5, -res * w**0.5, rcond=None)
        c = c + step
        if np.linalg.norm(step) < 1e-5:
            break
    return np.asarray(c) if np.all(np.isfinite(c)) else None


def _on_a_line(xy: FloatArray, tol: float, most: int = 40) -> float:
    """The largest fraction of the points ``xy`` (m, 2) within ``tol`` (metres) of one straight
    line through two of them (every pair of up to ``most`` of them, evenly picked)."""
    m = len(xy)
    if m < 3:
        return 1.0
    sub = xy[np.linspace(0, m - 1, min(m, most)).astype(np.int64)]
    i, j = np.triu_indices(len(sub), 1)
    d = sub[j] - sub[i]
    norm = np.linalg.norm(d, axis=1)
    ok = norm > 1e-9
    n = np.column_stack([-d[ok, 1], d[ok, 0]]) / norm[ok, None]
    if not len(n):
        return 1.0
    dist = np.abs(np.einsum("kj,knj->kn", n, xy[None, :, :] - sub[i[ok]][:, None, :]))
    return float((dist < tol).mean(axis=1).max())


def _straight_section(pts: FloatArray, f: _Fit, noise: float) -> bool:
    """Whether a level fit's points on its surface (within ``max(3 mm, 2.5 noise)``), across
    its axis, are mostly on one side of it (the sector most of them are in, :func:`_sector`,
    within 37 degrees of level) and do not bend there as a tube does (:func:`_bends`): a
    plank's end face beside the node (or two facing ends), not a tube. A tube under or over a
    deck shows its bottom or its crown."""
    e1, e2 = _frames(f.direction[None, :])
    q = pts[f.index] - f.point
    xy = np.column_stack([q @ e1[0], q @ e2[0]])
    xy = xy[np.abs(np.linalg.norm(xy, axis=1) - f.radius) < max(0.003, 2.5 * noise)]
    if len(xy) < _SPARSE_MIN:
        return False
    mid = _sector(xy)
    rise = abs(np.cos(mid) * e1[0, 2] + np.sin(mid) * e2[0, 2])  # the middle's vertical part
    return bool(rise < np.sin(np.radians(37.0))) and not _bends(xy, f.radius)


def _arc_deg(ang: FloatArray) -> float:
    """Arc (degrees) covered by angles ``ang`` (degrees): 360 less the widest empty gap."""
    a = np.sort(np.mod(ang, 360.0))
    gaps = np.diff(np.r_[a, a[0] + 360.0])
    return float(360.0 - gaps.max())


def _detect_noisy(
    pts: FloatArray,
    lines: list[_Line],
    r_lo: float,
    r_hi: float,
    noise: float,
    *,
    projection: bool,
) -> list[_Fit]:
    """Steps 1-2 and the fixed-radius axis fit of noisy scans (SLAM), with a second look."""
    up = np.array([0.0, 0.0, 1.0]) if projection else None
    r = float(np.clip(TUBE_DIAMETER / 2, r_lo, r_hi))
    # range noise smears a tube's cross-section along the ray into a ribbon that is planar on
    # the 3 cm sample (on dense scans): linear structure is also looked for on a coarser one
    lines = _merge(lines + _fragments(pts, voxel=_NOISY_VOXEL))
    # moving every strip back by the radius towards a fixed side (``away`` = -y, the levelled
    # frame's scanner side) cut the SLAM axis error but cost F1 on TLS with 15 mm noise (its
    # lift station sees tubes from inside): off; level strips along the facade are moved back
    # at the end instead, away from the sensor place their rays agree on (_behind_strips)
    away: FloatArray | None = None
    fits = _fit_fixed(pts, lines, r, noise, up=up, away=away)
    rest = np.ones(len(pts), dtype=bool)
    for f in fits:
        rest[f.index] = False
    rest &= ~_flat_surfaces(pts)[0]
    more = _fragments(pts, subset=np.flatnonzero(rest))
    if more:
        fits = _dedupe(fits + _fit_fixed(pts, _merge(more), r, noise, up=up, away=away))
    axes = [_Line(f.point, f.direction, f.t0, f.t1, f.index) for f in fits]
    if axes:
        merged = _merge(axes, max_deg=2.0, max_offset=max(0.012, noise))
        fits = _dedupe(_fit_fixed(pts, merged, r, noise, up=up, away=away) + fits)
    for _ in range(2):  # again: pieces whose joint now passes near the longer axis
        fits = _join_collinear(pts, fits, max_offset=max(0.02, 2.0 * noise))
    if up is not None:
        fits = [_levelled(pts, f, up) for f in fits]
        place = _sensor_place(fits)
        fits = _behind_strips(fits, r, place)
        fits += _flush_noisy(pts, fits, r, sensor_z=_sensor_z(place))
    return fits


_SENSOR_NEAR = 0.5
"""A level strip's ray passes this close (metres, across the façade) to the sensor's estimated
place for its line to be moved back."""


def _sensor_place(
    fits: list[_Fit],
) -> tuple[FloatArray, list[int], FloatArray, FloatArray] | None:
    """The mobile sensor's place across the façade (y, z), where the rays of the level strips
    along the façade (x) meet (see :func:`_behind_strips`): the place (2,), the strips' indices
    in ``fits``, their middles (m, 2) and their rays' distances from the place (m,), metres;
    None with fewer than 5 such strips, rays nearly parallel or most of them more than 0.5 m
    from it."""
    idx: list[int] = []
    rays: list[FloatArray] = []
    for k, f in enumerate(fits):
        if f.ray is not None and abs(f.direction[2]) < 0.15 and abs(f.direction[0]) > 0.94:
            idx.append(k)
            rays.append(f.ray[1:])
    if len(idx) < 5:
        return None
    c = np.array([(fits[k].point + 0.5 * (fits[k].t0 + fits[k].t1) * fits[k].direction)[1:]
                  for k in idx])  # fmt: skip
    e = np.array(rays)
    e /= np.maximum(np.linalg.norm(e, axis=1, keepdims=True), 1e-12)
    n = np.stack([-e[:, 1], e[:, 0]], axis=1)  # normals of the rays in (y, z)
    w = np.array([fits[k].length for k in idx])
    sensor = c.mean(axis=0)
    for _ in range(5):
        a = (w[:, None, None] * n[:, :, None] * n[:, None, :]).sum(0)
        ev = np.linalg.eigvalsh(a)
        if ev[0] < 1e-3 * ev[1]:
            return None
        b = (w[:, None] * n * (n * c).sum(1, keepdims=True)).sum(0)
        sensor = np.linalg.solve(a, b)
        res = np.abs(((sensor - c) * n).sum(1))
        w = np.array([fits[k].length for k in idx]) / (1.0 + (res / _SENSOR_NEAR) ** 2)
    res = np.abs(((sensor - c) * n).sum(1))
    if (res <= _SENSOR_NEAR).mean() < 0.5:
        return None
    return np.asarray(sensor), idx, c, res


def _behind_strips(
    fits: list[_Fit],
    r: float,
    place: tuple[FloatArray, list[int], FloatArray, FloatArray] | None,
) -> list[_Fit]:
    """Level strips along the façade (x) moved back by ``r`` along their ray, away from the
    sensor: a strip is the tube's visible side, the axis lies a radius behind it.

    The sensor's place across the façade (y, z) is where the strips' rays meet
    (``place``, from :func:`_sensor_place`): a mobile scanner walks along the façade, so in the
    (y, z) plane every ray of a level tube along x points to its path. It is the robust
    least-squares meeting point of those rays (at least 5, not all parallel, most passing
    within 0.5 m of it); a strip is moved only where its ray passes within 0.5 m of it too
    (strips a second scanner saw from elsewhere, such as a terrestrial station on a lift, keep
    their line).
    """
    if place is None:
        return fits
    sensor, idx, c, res = place
    out = list(fits)
    for j, k in enumerate(idx):
        to_sensor = sensor - c[j]
        dist = float(np.linalg.norm(to_sensor))
        if res[j] > _SENSOR_NEAR or dist < 0.5:
            continue
        f = fits[k]
        assert f.ray is not None
        sign = 1.0 if float(f.ray[1:] @ to_sensor) > 0 else -1.0
        out[k] = dataclasses.replace(f, point=f.point - sign * r * f.ray)
    return out


_FLUSH_COLUMN = 0.5
"""Half-width of the column over or under a noisy flush member's axis, in radii (12 mm): inside
the gap of a diameter (48 mm) between the ends of the planks that flank a transom, clear of
their end faces (measured: truth axes within 7 mm of the plane through the uprights' axes; the
smear along the ray runs along a transom's axis and leaves the gap's edges sharp)."""
_FLUSH_BAND = 0.01
"""Half-height (metres) of the band about the column's densest height: a deck's bottom under
the 1.05 cm range noise of the SLAM sites spreads over about +-1 cm (measured)."""
_FLUSH_REACH = 0.07
"""How far (metres) from the node height the column is searched: noisy fits of the ledgers set
the node 0.5 cm above to 3.9 cm below the truth axis (measured on three SLAM sites), and the
crown or bottom lies a radius farther."""
_FLUSH_NODE = 0.045
"""Most (metres) the member's axis may lie from the node height (the bias above, 3.9 cm)."""
_FLUSH_CONC = 0.6
"""Least fraction of the column's points (within 8 cm of the node) in the band: a surface
crossing the corridor upright (a stair's stringer, a board) spreads over the heights
(measured: 0.65 to 0.96 on transoms, 0.1 to 0.58 on toe-board heights)."""
_FLUSH_HALF = 0.2
"""Least fraction of the band's points on either side of the axis: a tube's bottom or crown
fills the column's width, a line of points beside the axis does not (measured 0.25 to 0.5 on
transoms)."""
_FLUSH_HELD = 0.1
"""A corridor is searched only where no level fit runs along it this close (metres) to the
node: a member found already, or pieces of it (a ledger's strips, 6 to 10 cm off its axis)."""
_FLUSH_SENSOR = 0.3
"""A band this close (metres) in height to the sensor's path is not taken: whether it is the
member's bottom (seen from below) or its crown (from above) is unknown."""
_FLUSH_SAG = 0.85
"""The curvature of the band is read across the column out to this many radii from the plane
(2 cm): the tube's bottom rises 0.47 of a radius there, its crown falls as much; inside the gap of
a diameter between the planks' ends, clear of their end faces by 4 mm."""
_FLUSH_SAG_T = 2.0
"""Least t-statistic (the fitted rise over its standard error) for the band's curvature to
decide bottom or crown by itself (measured: +2.5 to +3.6 on bottoms seen from below, -4.4 on a
crown seen from above, -11 on ledgers' crowns seen from a lift station; -0.6 to +1.9 on members
whose faces blur, and +0.9 on a transom a terrestrial scan saw from above and below)."""
_SENSOR_CLEAR = 1.0
"""Least distance (metres) from the sensor place to every strip whose ray agrees with it, for
that place to be a sensor's: level strips in one plane (ground clutter lying flat, seen edge-on
from far off) have rays that run together and meet among the strips themselves, while a scanner
sees its tubes from metres away (measured: 4.15 to 5.5 m on slam-basic, whose path is 4 m in
front of the face; on tls-noise15 12 of the 21 agreeing strips lie within 1 m of the place, the
nearest 0.09 m)."""


_FLUSH_END = 0.5
"""A level fit may stop this far (metres) short of an upright in its line and still set a node
on it for the flush search: near a node the coupler, the transom's end and the smears of the
deck and the toe-board crowd a noisy ledger's points and its fit's ends drop them (measured on
the SLAM sites: ledgers and guardrails 0.1 to 0.44 m short of an upright they meet; every ledger
fit of slam-defects' second lift stops 0.18 to 0.44 m short, which left that lift no node
height). Denser scans keep 0.15 m (:func:`_node_heights`)."""
_FLUSH_LIFT = 0.015
"""A band whose face is unclear takes the face that sets its axis within this (metres) of a
flush member's axis of the same lift whose face was clear (where the other face does not): a
lift's members are level, and its bottom and crown are a diameter (4.8 cm) apart (measured on
slam-defects: two transoms' bottoms 0.6 cm from the clear ledgers' axes, their crowns 4.2 cm)."""


def _sensor_z(place: tuple[FloatArray, list[int], FloatArray, FloatArray] | None) -> float | None:
    """The height (metres) of the sensor's path from :func:`_sensor_place`, or None where there is
    no place or it lies among the strips that define it (within ``_SENSOR_CLEAR`` of one)."""
    if place is None:
        return None
    sensor, _, c, res = place
    near = res <= _SENSOR_NEAR
    if np.linalg.norm(c[near] - sensor, axis=1).min() < _SENSOR_CLEAR:
        return None
    return float(sensor[1])


def _flush_noisy(
    pts: FloatArray, fits: list[_Fit], r: float, *, sensor_z: float | None
) -> list[_Fit]:
    """Level members flush in a deck between two uprights on a noisy (SLAM) scan.

    A transom under a deck lies in the gap between the ends of the planks of the two bays it
    carries (its top at their top), so its points are inside the deck's smear: no linear
    fragment, and the shell of any fit is full. Its place, though, is known up to its height:
    between two uprights (pairs as in :func:`_sparse_members`), in the plane through their
    axes, at a node height both share or a lift's (:func:`_node_heights`,
    :func:`_lift_heights`), where no level fit runs along the corridor already (within
    10 cm). The free points (no fit holds them) of the column within half a radius of that
    plane, 8 cm off each node, are the evidence: where the member was removed the column over
    the gap is empty (measured: at most 7 points, a tenth or two of the span, on three SLAM
    sites' lifts scanned without their transoms), with it the tube's bottom (seen from
    below) or crown fills it. The densest 2 cm of the column within 7 cm of the node height
    is the band; it is a member when the band holds at least 15 points over six tenths of the
    span or more, 60 % of the column's points (within 8 cm), a fifth at least on either side
    of the plane, and the axis a radius over the band (its bottom) or under it (its crown) lies
    within 4.5 cm of the node. Which face the band is, is read from its curvature across the
    column (:func:`_face`: a bottom rises away from the plane, a crown falls); where that is
    not clear, from the sensor's path at ``sensor_z`` (a band above it is a bottom seen from
    below), and the two must not disagree; with neither, it is the face that puts the axis
    within 1.5 cm of a member of the same lift whose face was clear (a lift's members are
    level), where the other face does not, else the band is not taken. It runs from one
    upright's axis to the other. The nodes here come from level fits that stop up to 0.5 m
    short of an upright in their line (``_FLUSH_END``): a noisy ledger's fit often does.
    """
    ups = _uprights(fits)
    owned = np.zeros(len(pts), dtype=bool)
    for f in fits:
        owned[f.index] = True
    free, fx = _free_by_x(pts, owned)
    nodes = _node_heights(ups, fits, r, reach=_FLUSH_END)
    lifts = _lift_heights(nodes)
    level = [f for f in fits if abs(f.direction[2]) < 0.1]
    out: list[_Fit] = []
    unclear: list[tuple[float, float, _Fit]] = []  # (node, band) heights and the bottom's fit
    for i, j, a, u, span, z0, z1 in _upright_pairs(ups, fits):
        cand, q, t, side = _corridor(pts, free, fx, a, u, span)
        wide = (t > _SPARSE_END) & (t < span - _SPARSE_END) & (np.abs(side) < _FLUSH_SAG * r)
        w_side, w_z = side[wide], q[wide, 2]
        col = wide & (np.abs(side) < _FLUSH_COLUMN * r)
        cand, t, side, z = cand[col], t[col], side[col], q[col, 2]
        done: list[float] = []
        for zc in _shared(nodes[i], nodes[j]) + [z_ for z_ in lifts if z0 < z_ < z1]:
            if any(abs(zc - o) < 0.04 for o in done):
                continue
            done.append(zc)  # each height once
            mid = np.array([*(a + 0.5 * span * u), zc])
            if any(_held(f, mid, u, span) for f in level):
                continue
            near = np.abs(z - zc) < 0.08
            m = (np.abs(z - zc) < _FLUSH_REACH) & near
            if m.sum() < _SPARSE_MIN:
                continue
            # the densest 2 cm of the column (5 mm steps), then the median height there
            lo = zc - _FLUSH_REACH
            h = np.bincount(((z[m] - lo) / 0.005).astype(np.int64),
                            minlength=int(2 * _FLUSH_REACH / 0.005) + 1)  # fmt: skip
            w = np.convolve(h, np.ones(4), mode="valid")
            zb = lo + 0.005 * int(np.argmax(w)) + _FLUSH_BAND
            zb = float(np.median(z[m][np.abs(z[m] - zb) < _FLUSH_BAND]))
            band = np.abs(z - zb) < _FLUSH_BAND
            n_band = int(band.sum())
            cover = np.unique(np.floor(t[band] / span * 10)).size / 10
            halves = min(int((side[band] < 0).sum()), int((side[band] >= 0).sum()))
            if n_band < max(_SPARSE_MIN, _FLUSH_CONC * near.sum()) or cover < _SPARSE_COVER:
                continue
            if halves < _FLUSH_HALF * n_band:
                continue
            face = _face(w_side, w_z - zb, r)
            if sensor_z is not None and abs(zb - sensor_z) >= _FLUSH_SENSOR:
                seen = 1 if zb > sensor_z else -1  # its bottom seen from below the band
                if face == -seen:
                    continue  # the shape and the sensor disagree
                face = seen
            point = np.array([a[0], a[1], zb + (face or 1) * r])
            hit = _level_member(point, u, r, span, z[band] - zb, cand[band], t[band], cover)
            if face == 0:
                unclear.append((zc, zb, hit))
            elif abs(zb + face * r - zc) <= _FLUSH_NODE:
                out.append(hit)
    # a lift's members are level: a band whose face is unclear is the face that sets its axis
    # at the height of a member of the same lift whose face was clear, where the other does not
    clear = [float(f.point[2]) for f in out]
    for zc, zb, hit in unclear:
        faces = [
            fc for fc in (1, -1)
            if abs(zb + fc * r - zc) <= _FLUSH_NODE
            and any(abs(zb + fc * r - o) < _FLUSH_LIFT for o in clear)
        ]  # fmt: skip
        if len(faces) == 1:
            out.append(
                dataclasses.replace(hit, point=np.array([*hit.point[:2], zb + faces[0] * r]))
            )
    return _dedupe(out)


def _face(side: FloatArray, dz: FloatArray, r: float) -> int:
    """Which face of a level tube a band of points across its column shows: +1 its bottom (the
    points rise away from the axis's plane), -1 its crown (they fall), 0 where the curvature is
    not clear (``_FLUSH_SAG_T``). ``side`` (m,) are the points' offsets from the plane through the
    axis, ``dz`` (m,) their heights over the band's, ``r`` the radius (metres); the points within
    3 cm of the band are read, as ``dz = c0 + c1 * (r - sqrt(r**2 - side**2)) / r`` (the tube's
    bottom: ``c1 = r``)."""
    m = np.abs(dz) < 0.03
    if m.sum() < 2 * _SPARSE_MIN:
        return 0
    x = (r - np.sqrt(np.clip(r**2 - side[m] ** 2, 0.0, None))) / r
    xc = x - x.mean()
    sxx = float(xc @ xc)
    if sxx <= 0.0:
        return 0
    c1 = float(xc @ dz[m]) / sxx
    res = dz[m] - dz[m].mean() - c1 * xc
    se = float(np.sqrt(res.var() / sxx))
    if se <= 0.0 or abs(c1) < _FLUSH_SAG_T * se:
        return 0
    return 1 if c1 > 0 else -1


def _held(f: _Fit, p: FloatArray, u: FloatArray, span: float) -> bool:
    """Whether the level fit ``f`` runs along plan direction ``u`` (within 10 degrees) with its
    axis within ``_FLUSH_HELD`` of point ``p`` (3,), overlapping the ``span`` about it."""
    d2 = f.direction[:2]
    if abs(float(d2 @ u)) < np.cos(np.radians(10.0)) * float(np.linalg.norm(d2)):
        return False
    w = p - f.point
    tt = float(w @ f.direction)
    off = float(np.linalg.norm(w - tt * f.direction))
    half = 0.5 * span * abs(float(d2 @ u))
    return off < _FLUSH_HELD and max(f.t0, tt - half) < min(f.t1, tt + half)


_LEVEL_SHORT = 1.0
_LEVEL_DEG = 12.0


def _levelled(pts: FloatArray, f: _Fit, up: FloatArray) -> _Fit:
    """A short noisy fit (under 1 m) within 12 degrees of level, made level about its middle.

    A transom or a piece of a ledger seen by a few beam passes holds too few points to set its
    slope (measured up to 12 degrees off on 0.3 to 0.7 m pieces); scaffold horizontals are
    level in the levelled frame, braces climb at 30 degrees or more.
    """
    if f.length >= _LEVEL_SHORT:
        return f
    dz = float(f.direction @ up)
    if abs(dz) > np.sin(np.radians(_LEVEL_DEG)) or abs(dz) < 1e-9:
        return f
    d = f.direction - dz * up
    d /= np.linalg.norm(d)
    mid = f.point + 0.5 * (f.t0 + f.t1) * f.direction
    t = (pts[f.index] - mid) @ d
    ray = None
    if f.ray is not None:
        e = f.ray - (f.ray @ d) * d
        ray = e / np.linalg.norm(e) if float(np.linalg.norm(e)) > 0.5 else None
    return _Fit(
        point=mid,
        direction=d,
        radius=f.radius,
        t0=float(t.min()),
        t1=float(t.max()),
        rms=f.rms,
        straightness=f.straightness,
        index=f.index,
        t_index=t,
        n_slices=f.n_slices,
        n_valid=f.n_valid,
        ray=ray,
    )


_JOIN_DEG = 3.0
_JOIN_DEG_SHORT = 10.0
_JOIN_SHORT = 0.6
"""Pieces shorter than this (metres) may turn by up to ``_JOIN_DEG_SHORT`` degrees from the
longer one; their midpoint (not their ends) must lie near its axis."""
_JOIN_GAP = 0.5
"""Collinear noisy fits (within 3 degrees) whose ends are at most this far apart (metres)
along the axis are one tube (a beam pass seen in pieces)."""


def _join_collinear(pts: FloatArray, fits: list[_Fit], *, max_offset: float) -> list[_Fit]:
    """Join noisy fits that are pieces of one tube: collinear within 3 degrees, each one's ends
    within ``max_offset`` (metres) of the other's axis, overlapping or apart by up to 0.5 m.

    A joined fit's axis is the length-weighted mean of its pieces', its points their union,
    its ends the pieces' outermost ends on the new axis.
    """
    m = len(fits)
    if m < 2:
        return fits
    c = np.array([f.point for f in fits])
    d = np.array([f.direction for f in fits])
    a = c + np.array([f.t0 for f in fits])[:, None] * d
    b = c + np.array([f.t1 for f in fits])[:, None] * d
    ln_all = np.array([f.length for f in fits])
    i, j = np.triu_indices(m, 1)
    # i the longer of each pair: the shorter piece's ends are measured from its axis (a short
    # piece's own direction is poor on a noisy scan)
    sw = ln_all[j] > ln_all[i]
    i, j = np.where(sw, j, i), np.where(sw, i, j)
    par = np.abs((d[i] * d[j]).sum(1)) >= np.cos(np.radians(_JOIN_DEG_SHORT))

    def off(p: FloatArray, k: IntArray) -> FloatArray:
        w = p - c[k]
        return np.asarray(np.linalg.norm(w - (w * d[k]).sum(1)[:, None] * d[k], axis=1))

    short = ln_all[j] < _JOIN_SHORT
    near = np.where(short, off(0.5 * (a[j] + b[j]), i), np.maximum(off(a[j], i), off(b[j], i)))
    tilt = np.degrees(np.arccos(np.clip(np.abs((d[i] * d[j]).sum(1)), 0.0, 1.0)))
    par &= (tilt <= _JOIN_DEG) | short
    ta = np.sort(np.stack([((a[j] - c[i]) * d[i]).sum(1), ((b[j] - c[i]) * d[i]).sum(1)]), 0)
    t0i = np.array([f.t0 for f in fits])[i]
    t1i = np.array([f.t1 for f in fits])[i]
    gap = np.maximum(ta[0] - t1i, t0i - ta[1])
    ok = par & (near <= max_offset) & (gap <= _JOIN_GAP)
    if not ok.any():
        return fits
    out: list[_Fit] = []
    for part in _components(m, i[ok], j[ok]):
        if len(part) == 1:
            out.append(fits[part[0]])
            continue
        ps = [fits[k] for k in part]
        ref = ps[int(np.argmax([f.length for f in ps]))].direction
        ln = np.array([f.length for f in ps])
        dirs = np.array([f.direction * np.sign(f.direction @ ref) for f in ps])
        wd = np.where(ln >= _JOIN_SHORT, ln, 1e-3 * ln)  # a short piece's direction is poor
        dk = (dirs * wd[:, None]).sum(0)
        dk /= np.linalg.norm(dk)
        mids = np.array([f.point + 0.5 * (f.t0 + f.t1) * f.direction for f in ps])
        ck = (mids * ln[:, None]).sum(0) / ln.sum()
        # the direction through the pieces' middles (each about its own length) where they
        # spread along the axis: steadier than any one piece's
        tm = (mids - ck) @ dk
        if float(np.sqrt((ln * tm**2).sum() / ln.sum())) > 0.5:
            _, _, vt = np.linalg.svd((mids - ck) * np.sqrt(ln)[:, None], full_matrices=False)
            if abs(float(vt[0] @ dk)) > np.cos(np.radians(_JOIN_DEG)):
                dk = vt[0] * np.sign(float(vt[0] @ dk))
        ends = np.concatenate([a[part], b[part]]) - ck
        te = ends @ dk
        t0, t1 = float(te.min()), float(te.max())
        idx = np.unique(np.concatenate([f.index for f in ps]))
        ti = (pts[idx] - ck) @ dk
        n_sl = max(1, int(np.ceil((t1 - t0) / 0.1)))
        occ = np.unique(np.clip(((ti - t0) / 0.1).astype(np.int64), 0, n_sl - 1))
        ray_j = ps[int(np.argmax(ln))].ray  # the longest piece's, made normal to the axis
        if ray_j is not None:
            e = ray_j - (ray_j @ dk) * dk
            ray_j = e / np.linalg.norm(e) if float(np.linalg.norm(e)) > 0.5 else None
        out.append(
            _Fit(
                ray=ray_j,
                point=ck,
                direction=dk,
                radius=ps[0].radius,
                t0=t0,
                t1=t1,
                rms=float(np.sqrt((ln * np.array([f.rms for f in ps]) ** 2).sum() / ln.sum())),
                straightness=0.0,
                index=idx,
                t_index=ti,
                n_slices=n_sl,
                n_valid=len(occ),
            )
        )
    return out


def _finish(
    pts: FloatArray, fits: list[_Fit], origin: FloatArray, min_length: float, *, common: bool
) -> list[TubeFit]:
    fits = [f for f in fits if f.length >= min_length]
    if common:
        fits = _common_radius(fits)
    fits = _split_at_uprights(pts, fits, min_length)
    fits = _joined(fits, pieces=common)
    out = [f.to_tubefit(origin) for f in fits]
    out.sort(
        key=lambda t: (
            round(float(t.tube.start[2]), 3),
            float(t.tube.start[0]),
            float(t.tube.start[1]),
        )
    )
    return out


# ------------------------------------------------------------------------ fragments


@dataclass
class _Line:
    point: FloatArray  # (3,)
    direction: FloatArray  # (3,)
    t0: float
    t1: float
    members: IntArray  # coarse points


def _line_of(p: FloatArray, members: IntArray) -> _Line:
    q = p[members]
    c = q.mean(axis=0)
    _, _, vt = np.linalg.svd(q - c, full_matrices=False)
    d = vt[0]
    t = (q - c) @ d
    return _Line(c, d, float(t.min()), float(t.max()), members)


def _coarse(pts: FloatArray, voxel: float = _COARSE) -> IntArray:
    g = np.floor((pts - pts.min(axis=0)) / voxel).astype(np.int64)
    dims = g.max(axis=0) + 1
    key = (g[:, 0] * dims[1] + g[:, 1]) * dims[2] + g[:, 2]
    _, first = np.unique(key, return_index=True)
    return first.astype(np.int64)


def _flat_surfaces(pts: FloatArray) -> tuple[npt.NDArray[np.bool_], npt.NDArray[np.bool_]]:
    """Points (n,) on flat level surfaces (decks, treads: planar with a vertical normal) and on
    flat upright ones (toe-boards, plank ends: planar with a level normal).

    Judged on the 3 cm sample and spread to every point of the same 3 cm voxel.
    """
    g = np.floor((pts - pts.min(axis=0)) / _COARSE).astype(np.int64)
    dims = g.max(axis=0) + 1
    key = (g[:, 0] * dims[1] + g[:, 1]) * dims[2] + g[:, 2]
    _ukey, first, inv = np.unique(key, return_index=True, return_inverse=True)
    f = point_features(pts[first], k=16, presorted=True)
    level = (f.planarity > 0.6) & (f.verticality < 0.1)
    upright = (f.planarity > 0.6) & (f.verticality > 0.9)
    return np.asarray(level[inv.ravel()]), np.asarray(upright[inv.ravel()])


def _fragments(
    pts: FloatArray, subset: IntArray | None = None, *, voxel: float = _COARSE
) -> list[_Line]:
    """Linear fragments of ``pts`` (or of its ``subset``) judged on a ``voxel`` sample (metres);
    offsets in the growing rule scale with the voxel."""
    from pykdtree.kdtree import KDTree
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    scale = voxel / _COARSE
    if subset is None:
        first = _coarse(pts, voxel)
    else:
        if len(subset) < 16:
            return []
        first = subset[_coarse(pts[subset], voxel)]
    cp = pts[first]
    if len(cp) < 16:
        return []
    f = point_features(cp, k=16, presorted=True)
    cand = np.flatnonzero(f.linearity >= _MIN_LINEARITY)
    if len(cand) < 4:
        return []
    p = cp[cand]
    d = f.direction[cand]
    k = min(12, len(p))
    _dist, idx = KDTree(p.astype(np.float32)).query(
        p.astype(np.float32), k=k, distance_upper_bound=0.1 * scale
    )
    idx = np.asarray(idx, dtype=np.int64)
    i = np.repeat(np.arange(len(p)), k)
    j = idx.ravel()
    ok = (j < len(p)) & (j != i)
    i, j = i[ok], j[ok]
    cos = np.abs((d[i] * d[j]).sum(axis=1))
    r = p[j] - p[i]
    off_i = np.linalg.norm(r - (r * d[i]).sum(1, keepdims=True) * d[i], axis=1)
    off_j = np.linalg.norm(r - (r * d[j]).sum(1, keepdims=True) * d[j], axis=1)
    grow = _GROW_OFFSET * scale
    keep = (cos > np.cos(np.radians(_GROW_DEG))) & (off_i < grow) & (off_j < grow)
    graph = coo_matrix((np.ones(int(keep.sum())), (i[keep], j[keep])), shape=(len(p), len(p)))
    _, lab = connected_components(graph, directed=False)
    counts = np.bincount(lab)
    order = np.argsort(lab, kind="stable")
    bounds = np.concatenate([[0], np.cumsum(counts)])
    lines = []
    for c in np.flatnonzero(counts >= 4):
        members = order[bounds[c] : bounds[c + 1]]
        ln = _line_of(p, members)
        if ln.t1 - ln.t0 >= 0.08 * scale:
            ln.members = first[cand[members]]  # indices into pts
            lines.append(ln)
    return lines


def _components(m: int, i: IntArray, j: IntArray) -> list[list[int]]:
    """Connected components of ``m`` nodes joined by edges ``(i, j)``: members ascending, the
    components in the order of their first member."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    graph = coo_matrix((np.ones(len(i)), (i, j)), shape=(m, m))
    _, lab = connected_components(graph, directed=False)
    order = np.argsort(lab, kind="stable")
    bounds = np.flatnonzero(np.diff(lab[order])) + 1
    parts = np.split(order, bounds)
    parts.sort(key=lambda q: int(q[0]))
    return [q.tolist() for q in parts]


def _merge(
    lines: list[_Line], *, max_deg: float = _MERGE_DEG, max_offset: float = _MERGE_OFFSET
) -> list[_Line]:
    """Union collinear fragments with small gaps (vectorised pairwise test)."""
    m = len(lines)
    c = np.array([ln.point for ln in lines])
    d = np.array([ln.direction for ln in lines])
    e0 = c + d * np.array([ln.t0 for ln in lines])[:, None]
    e1 = c + d * np.array([ln.t1 for ln in lines])[:, None]
    length = np.array([ln.t1 - ln.t0 for ln in lines])
    cos = np.abs(d @ d.T)
    ia, ib = np.nonzero(np.triu(cos > np.cos(np.radians(max_deg)), 1))
    # the longer of each pair is the reference line; the other's ends must lie near it
    swap = length[ia] < length[ib]
    la, lb = np.where(swap, ib, ia), np.where(swap, ia, ib)
    cl, dl = c[la], d[la]

    def along(x: FloatArray) -> FloatArray:
        return _dot(x - cl, dl)

    def off(x: FloatArray) -> FloatArray:
        r = x - cl
        return np.asarray(np.linalg.norm(r - _dot(r, dl)[:, None] * dl, axis=1))

    near = np.maximum(off(e0[lb]), off(e1[lb])) <= max_offset
    a0, a1 = along(e0[la]), along(e1[la])
    b0, b1 = along(e0[lb]), along(e1[lb])
    ta0, ta1 = np.minimum(a0, a1), np.maximum(a0, a1)
    tb0, tb1 = np.minimum(b0, b1), np.maximum(b0, b1)
    gap = np.maximum(tb0 - ta1, ta0 - tb1)
    join = near & (gap <= _MERGE_GAP)
    groups = _components(m, ia[join], ib[join])
    out = []
    for members in groups:
        if len(members) == 1:
            out.append(lines[members[0]])
            continue
        big = max(members, key=lambda i: length[i])
        pts_idx = np.concatenate([lines[i].members for i in members])
        ln = lines[big]
        # keep the longest fragment's direction; extent over all members
        ends = np.concatenate([[e0[i], e1[i]] for i in members])
        t = (ends - ln.point) @ ln.direction
        out.append(_Line(ln.point, ln.direction, float(t.min()), float(t.max()), pts_idx))
    return out


# ------------------------------------------------------------------------ projection

_PROJ_CELL = 0.005
_PROJ_GAP = 0.3
_PROJ_PAD = 0.005
_NODE_AXIS = 0.02
"""A projection member's axis passes this close (metres) to the uprights it joins."""
"""Gate of the projection fits past the scan's tube radius, metres (at least; 3 x noise)."""


def _dominant_axes(fits: list[_Fit]) -> list[FloatArray]:
    """Up to three perpendicular directions along which most tube length lies."""
    d = np.array([f.direction for f in fits])
    w = np.array([f.length for f in fits])
    axes: list[FloatArray] = []
    for _ in range(3):
        ok = np.ones(len(d), dtype=bool)
        for a in axes:
            ok &= np.abs(d @ a) < np.sin(np.radians(5))
        if not ok.any():
            break
        if len(axes) == 2:
            c = np.cross(axes[0], axes[1])
            cand = c / np.linalg.norm(c)
        else:
            cos = np.abs(d[ok] @ d[ok].T) > np.cos(np.radians(3))
            score = cos @ w[ok]
            cand = d[ok][int(np.argmax(score))]
        near = ok & (np.abs(d @ cand) > np.cos(np.radians(3)))
        if w[near].sum() < 1.0:
            break
        s = np.sign(d[near] @ cand)[:, None]
        m = (d[near] * s * w[near, None]).sum(axis=0)
        a = m / np.linalg.norm(m)
        if axes:  # orthogonalise
            for b in axes:
                a = a - (a @ b) * b
            a /= np.linalg.norm(a)
        axes.append(a)
    return axes


def _ring_kernel(r: float, s: float, cell: float) -> FloatArray:
    """A ring of radius ``r`` blurred by ``s`` minus an equal-weight disc inside it."""
    h = int(np.ceil((r + 3 * s) / cell))
    g = np.arange(-h, h + 1) * cell
    rad = np.hypot(g[:, None], g[None, :])
    ring = np.exp(-0.5 * ((rad - r) / s) ** 2)
    inner = rad < r - 2.5 * s
    k = ring.copy()
    if inner.sum() >= 4:
        k[inner] -= ring.sum() / inner.sum()
    return np.asarray(k, dtype=np.float64)


def _convolve_same(img: FloatArray, kernel: FloatArray) -> FloatArray:
    """``img`` (h, w) convolved with ``kernel`` by FFT, cropped to the shape of ``img``.

    What ``scipy.signal.fftconvolve(img, kernel, mode="same")`` computes, without importing
    ``scipy.signal`` (a second on a cold start).
    """
    from scipy import fft

    s1 = np.array(img.shape)
    full = s1 + np.array(kernel.shape) - 1
    fshape = [fft.next_fast_len(int(k), True) for k in full]
    spec = fft.rfft2(img, fshape) * fft.rfft2(kernel, fshape)
    ret = fft.irfft2(spec, fshape)
    st = (full - s1) // 2
    return np.asarray(ret[st[0] : st[0] + s1[0], st[1] : st[1] + s1[1]], dtype=np.float64)


def _projection_lines(
    pts: FloatArray,
    fits: list[_Fit],
    r_lo: float,
    r_hi: float,
    noise: float,
    min_length: float,
) -> list[_Line]:
    """Candidate lines along the dominant axes from ring-shaped peaks of projected counts.

    The points are projected on the plane normal to each axis; a tube along it is a ring of its
    radius there, however sparse or noisy each cross-section is. Peaks of the counts filtered by
    a ring kernel (minus its interior, so surfaces score low) become lines, cut into runs along
    the axis where the ring has points (gaps longer than 0.3 m split).
    """
    from scipy.ndimage import maximum_filter

    r = float(np.median([f.radius for f in fits]))
    r = float(np.clip(r, r_lo, r_hi))
    s = max(0.003, 0.8 * noise)
    band = max(0.006, 2.0 * noise)
    cell = _PROJ_CELL
    dens = float(np.median([len(f.index) / max(f.length, 1e-3) for f in fits]))
    min_score = max(10.0, 0.1 * dens * min_length)
    lines: list[_Line] = []
    for a in _dominant_axes(fits):
        ref = np.array([0.0, 0.0, 1.0]) if abs(a[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
        u = np.cross(a, ref)
        u /= np.linalg.norm(u)
        v = np.cross(a, u)
        pu, pv, pt = pts @ u, pts @ v, pts @ a
        u0, v0 = pu.min() - 0.1, pv.min() - 0.1
        iu = ((pu - u0) / cell).astype(np.int64)
        iv = ((pv - v0) / cell).astype(np.int64)
        nu, nv = int(iu.max()) + 10, int(iv.max()) + 10
        if nu * nv > 4e7:
            continue
        img = np.bincount(iu * nv + iv, minlength=nu * nv).reshape(nu, nv).astype(np.float64)
        resp = _convolve_same(img, _ring_kernel(r, s, cell))
        win = max(3, round(2 * r / cell))
        peak = (resp == maximum_filter(resp, size=win)) & (resp >= min_score)
        pi_, pj = np.nonzero(peak)
        if len(pi_) == 0:
            continue
        order = np.argsort(-resp[pi_, pj])[:400]
        cu = u0 + (pi_[order] + 0.5) * cell
        cv = v0 + (pj[order] + 0.5) * cell
        # points in each candidate's ring band: a 2D grid lookup
        lines += _runs_along(pts, pu, pv, pt, cu, cv, a, u, v, r, band, min_length)
    return lines


def _runs_along(
    pts: FloatArray,
    pu: FloatArray,
    pv: FloatArray,
    pt: FloatArray,
    cu: FloatArray,
    cv: FloatArray,
    a: FloatArray,
    u: FloatArray,
    v: FloatArray,
    r: float,
    band: float,
    min_length: float,
) -> list[_Line]:
    reach = r + band
    # candidates against the points binned in squares of the reach (sorted keys, ranges)
    u0, v0 = float(pu.min()), float(pv.min())
    iu = np.floor((pu - u0) / reach).astype(np.int64)
    iv = np.floor((pv - v0) / reach).astype(np.int64)
    nv = int(iv.max()) + 1
    nu = int(iu.max()) + 1
    pkey = iu * nv + iv
    porder = np.argsort(pkey, kind="stable")
    ukey, ustart, ucount = np.unique(pkey[porder], return_index=True, return_counts=True)
    gu = np.floor((cu - reach - u0) / reach).astype(np.int64)[:, None] + np.repeat([0, 1, 2], 3)
    gv = np.floor((cv - reach - v0) / reach).astype(np.int64)[:, None] + np.tile([0, 1, 2], 3)
    ok = (gu >= 0) & (gu < nu) & (gv >= 0) & (gv < nv)
    ckey = (gu * nv + gv)[ok]
    cown = np.repeat(np.arange(len(cu)), 9)[ok.ravel()]
    pos = np.minimum(np.searchsorted(ukey, ckey), len(ukey) - 1)
    hit = ukey[pos] == ckey
    cown, pos = cown[hit], pos[hit]
    cnt = ucount[pos]
    if cnt.sum() == 0:
        return []
    pidx = porder[_ranges(ustart[pos], ustart[pos] + cnt)]
    cand = np.repeat(cown, cnt)
    rad = np.hypot(pu[pidx] - cu[cand], pv[pidx] - cv[cand])
    inb = np.abs(rad - r) < band
    cand, pidx = cand[inb], pidx[inb]
    out: list[_Line] = []
    order = np.lexsort((pidx, pt[pidx], cand))
    cand, pidx = cand[order], pidx[order]
    bounds = np.flatnonzero(np.diff(cand)) + 1
    starts = np.r_[0, bounds]
    ends = np.r_[bounds, len(cand)]
    for s0, e0 in zip(starts, ends, strict=True):
        if e0 - s0 < 10:
            continue
        t = pt[pidx[s0:e0]]
        cut = np.flatnonzero(np.diff(t) > _PROJ_GAP) + 1
        for ra, rb in zip(np.r_[0, cut], np.r_[cut, len(t)], strict=True):
            if rb - ra < 10 or t[rb - 1] - t[ra] < min_length:
                continue
            c = int(cand[s0])
            t0, t1 = float(t[ra]), float(t[rb - 1])
            p0 = cu[c] * u + cv[c] * v
            out.append(_Line(p0, a.copy(), t0, t1, pidx[s0 + ra : s0 + rb]))
    return out


# ------------------------------------------------------------------------ slicing


@dataclass
class _Fit:
    point: FloatArray
    direction: FloatArray
    radius: float
    t0: float
    t1: float
    rms: float
    straightness: float
    index: IntArray
    t_index: FloatArray
    n_slices: int
    n_valid: int
    ray: FloatArray | None = None
    """For a strip (noisy scans): the unit (3,) normal to the axis along which its cross-section
    is smeared (the ray, either sign); None for other fits."""

    @property
    def length(self) -> float:
        return self.t1 - self.t0

    def to_tubefit(self, origin: FloatArray) -> TubeFit:
        a = self.point + self.t0 * self.direction + origin
        b = self.point + self.t1 * self.direction + origin
        dz = b[2] - a[2]
        swap = dz < -1e-6 * self.length or (
            abs(dz) <= 1e-6 * self.length and (b[0], b[1]) < (a[0], a[1])
        )
        if swap:
            a, b = b, a
        tube = Tube(start=a, end=b, diameter=2 * self.radius, straightness=self.straightness)
        return TubeFit(
            tube=tube,
            point_index=np.sort(self.index).astype(np.int64),
            rms=self.rms,
            n_slices=self.n_slices,
            n_valid_slices=self.n_valid,
        )


def _frames(d: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Two unit vectors (m, 3) completing each direction (m, 3) to an orthonormal frame."""
    return perpendicular_frame(d)


def _gather(pts: FloatArray, lines: list[_Line], radius: float) -> tuple[IntArray, IntArray]:
    """(line, point) pairs with the point within ``radius`` of the line's segment (+5 cm).

    Precisely: within ``1.15 radius`` of one of the points spaced ``radius`` along the segment
    (from 5 cm before its start to 5 cm past its end). Both arrays (k,) are sorted by line, then
    point. The points are binned once in cubes of the reach; each sample's 27 surrounding cubes
    are looked up (sorted keys and ``searchsorted``), so no point is visited for a far line.
    """
    m = len(lines)
    n = len(pts)
    empty = np.zeros(0, dtype=np.int64)
    if m == 0 or n == 0:
        return empty, empty
    reach = radius * 1.15
    step = radius
    t_first = np.array([ln.t0 - 0.05 for ln in lines])
    n_samp = np.array(
        [len(np.arange(ln.t0 - 0.05, ln.t1 + 0.05 + step, step)) for ln in lines], dtype=np.int64
    )
    c = np.array([ln.point for ln in lines], dtype=np.float64)
    d = np.array([ln.direction for ln in lines], dtype=np.float64)
    owner = np.repeat(np.arange(m), n_samp)
    k = np.arange(len(owner)) - np.repeat(np.cumsum(n_samp) - n_samp, n_samp)
    samp = c[owner] + (t_first[owner] + k * step)[:, None] * d[owner]
    # the cube index of every point, sorted
    lo = pts.min(axis=0)
    g = np.floor((pts - lo) / reach).astype(np.int64)
    dims = g.max(axis=0) + 1
    pkey = (g[:, 0] * dims[1] + g[:, 1]) * dims[2] + g[:, 2]
    order = np.argsort(pkey, kind="stable")
    ukey, ustart, ucount = np.unique(pkey[order], return_index=True, return_counts=True)
    # the cubes around each sample: its box of half-width ``reach`` spans 3 cubes per axis
    sg = np.floor((samp - reach - lo) / reach).astype(np.int64)
    off3 = np.stack(np.meshgrid([0, 1, 2], [0, 1, 2], [0, 1, 2], indexing="ij"), -1).reshape(-1, 3)
    cg = (sg[:, None, :] + off3[None]).reshape(-1, 3)
    inside = ((cg >= 0) & (cg < dims)).all(axis=1)
    ckey = ((cg[:, 0] * dims[1] + cg[:, 1]) * dims[2] + cg[:, 2])[inside]
    cown = np.repeat(owner, 27)[inside]
    n_cells = int(dims.prod())
    pair = np.unique(cown * n_cells + ckey)
    cown, ckey = pair // n_cells, pair % n_cells
    pos = np.minimum(np.searchsorted(ukey, ckey), len(ukey) - 1)
    hit = ukey[pos] == ckey
    cown, pos = cown[hit], pos[hit]
    cnt = ucount[pos]
    total = int(cnt.sum())
    if total == 0:
        return empty, empty
    first = np.repeat(ustart[pos] - (np.cumsum(cnt) - cnt), cnt)
    pidx = order[first + np.arange(total)]
    gidx = np.repeat(cown, cnt)
    # exact test: distance to the nearest sample (the one nearest along the line)
    q = pts[pidx] - c[gidx]
    dg = d[gidx]
    t = q[:, 0] * dg[:, 0] + q[:, 1] * dg[:, 1] + q[:, 2] * dg[:, 2]
    ks = np.clip(np.round((t - t_first[gidx]) / step), 0, n_samp[gidx] - 1)
    ts = t_first[gidx] + ks * step
    r = q - ts[:, None] * dg
    ok = (r * r).sum(axis=1) <= reach * reach
    key = np.sort(gidx[ok] * n + pidx[ok])
    return key // n, key % n


def _solve3(
    a00: FloatArray,
    a01: FloatArray,
    a02: FloatArray,
    a11: FloatArray,
    a12: FloatArray,
    a22: FloatArray,
    b0: FloatArray,
    b1: FloatArray,
    b2: FloatArray,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Solutions (m,) x 3 of symmetric 3 x 3 systems (m of them) by the adjugate.

    A system whose determinant is exactly zero gets the zero solution.
    """
    c00 = a11 * a22 - a12 * a12
    c01 = a02 * a12 - a01 * a22
    c02 = a01 * a12 - a02 * a11
    c11 = a00 * a22 - a02 * a02
    c12 = a01 * a02 - a00 * a12
    c22 = a00 * a11 - a01 * a01
    det = a00 * c00 + a01 * c01 + a02 * c02
    inv = np.divide(1.0, det, out=np.zeros_like(det), where=det != 0)
    return (
        (c00 * b0 + c01 * b1 + c02 * b2) * inv,
        (c01 * b0 + c11 * b1 + c12 * b2) * inv,
        (c02 * b0 + c12 * b1 + c22 * b2) * inv,
    )


def _circles(
    x: FloatArray, y: FloatArray, grp: IntArray, m: int, iters: int = 6
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Batched circle fits: centre (m, 2), radius, rms and point count (m,), per group id.

    An algebraic (Kasa) fit, then up to ``iters`` Gauss-Newton steps on the geometric residual;
    the steps stop early once no group of six points or more moves by more than 1e-10 m.
    """
    cnt = np.bincount(grp, minlength=m).astype(np.float64)
    c = np.maximum(cnt, 1)
    mx = np.bincount(grp, x, m) / c
    my = np.bincount(grp, y, m) / c
    u = x - mx[grp]
    v = y - my[grp]
    z = u * u + v * v

    def s(w: FloatArray) -> FloatArray:
        return np.asarray(np.bincount(grp, w, m), dtype=np.float64)

    eps = 1e-12
    s0, s1, s2 = _solve3(
        s(u * u) + eps, s(u * v), s(u), s(v * v) + eps, s(v), cnt + eps,
        -s(z * u), -s(z * v), -s(z),
    )  # fmt: skip
    cx, cy = -s0 / 2, -s1 / 2
    r = np.sqrt(np.maximum(cx * cx + cy * cy - s2, 1e-12))
    big = cnt >= 6
    for _ in range(iters):
        du = u - cx[grp]
        dv = v - cy[grp]
        dist = np.maximum(np.hypot(du, dv), 1e-12)
        j0, j1 = -du / dist, -dv / dist
        res = dist - r[grp]
        sj0, sj1 = s(j0), s(j1)
        e0, e1, e2 = _solve3(
            s(j0 * j0) + eps, s(j0 * j1), -sj0, s(j1 * j1) + eps, -sj1, cnt + eps,
            s(j0 * res), s(j1 * res), -s(res),
        )  # fmt: skip
        cx, cy, r = cx - e0, cy - e1, r - e2
        if not big.any() or np.abs(np.stack([e0[big], e1[big], e2[big]])).max() < 1e-10:
            break
    du = u - cx[grp]
    dv = v - cy[grp]
    res = np.hypot(du, dv) - r[grp]
    rms = np.sqrt(np.bincount(grp, res * res, m) / c)
    centre = np.stack([cx + mx, cy + my], axis=1)
    return centre, r, rms, cnt


def _ranges(start: IntArray, end: IntArray) -> IntArray:
    """The concatenated ranges ``start[i]:end[i]`` (k,)."""
    n = end - start
    total = int(n.sum())
    out = np.repeat(start - (np.cumsum(n) - n), n) + np.arange(total, dtype=np.int64)
    return np.asarray(out, dtype=np.int64)


def _dot(a: FloatArray, b: FloatArray) -> FloatArray:
    """Row-wise dot products (k,) of two (k, 3) arrays."""
    return np.asarray(a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1] + a[:, 2] * b[:, 2])


def _fit_all(
    pts: FloatArray,
    lines: list[_Line],
    r_lo: float,
    r_hi: float,
    *,
    gate0: float | None = None,
    up: FloatArray | None = None,
    min_arc_bins: int = 3,
    pad: float | None = None,
    dedupe: bool = True,
) -> list[_Fit]:
    """Iterative slicing (step 3 of :func:`detect_tubes`) of every line at once.

    A line whose axis turned by less than 0.1 degrees in a round (or could not be fitted) keeps
    its axis and last round's slices from then on; the others go on, for eight rounds at most.
    ``pad``: the gate past each line's radius estimate after the first round (default
    ``max(12 mm, 3.5 x noise)``); ``dedupe=False`` returns every fit (duplicates included).
    """
    gate0 = r_hi + 0.05 if gate0 is None else gate0
    gi, pi = _gather(pts, lines, gate0)
    m = len(lines)
    if m == 0 or len(gi) == 0:
        return []
    c = np.array([ln.point for ln in lines])
    d = np.array([ln.direction for ln in lines])
    t_lo = np.array([ln.t0 for ln in lines]) - 0.05
    t_hi = np.array([ln.t1 for ln in lines]) + 0.05
    gate = np.full(m, gate0)
    r_est = np.full(m, (r_lo + r_hi) / 2)
    noise = 0.0
    slice_len = np.full(m, _SLICE)
    rel = pts[pi]
    g_start = np.searchsorted(gi, np.arange(m), side="left")  # gi is sorted (from _gather)
    g_end = np.searchsorted(gi, np.arange(m), side="right")
    active = np.ones(m, dtype=bool)
    # each line's slices of its last round, laid out by the slice counts of round 1 (fixed on)
    n_sl = np.ones(m, dtype=np.int64)
    off = np.zeros(m + 1, dtype=np.int64)
    cen = np.zeros((0, 2))
    rr = rms = cnt = np.zeros(0)
    valid = np.zeros(0, dtype=bool)
    for it in range(_MAX_ITER):
        act = np.flatnonzero(active)
        ma = len(act)
        if ma == m:
            rows = np.arange(len(gi))
            la = gi
        else:
            rows = _ranges(g_start[act], g_end[act])
            la = np.repeat(np.arange(ma), g_end[act] - g_start[act])
        ca, da = c[act], d[act]
        u, v = _frames(da)
        q = rel[rows] - ca[la]
        t = _dot(q, da[la])
        x = _dot(q, u[la])
        y = _dot(q, v[la])
        rad = np.hypot(x, y)
        inside = (rad < gate[act][la]) & (t >= t_lo[act][la]) & (t <= t_hi[act][la])
        if up is not None:  # level tubes: what is above the tube's top is the deck on it
            w = up[None, :] - (da @ up)[:, None] * da
            wn = np.linalg.norm(w, axis=1)
            level = wn > np.cos(np.radians(10))
            w = w / np.maximum(wn, 1e-9)[:, None]
            h = _dot(q, w[la])
            cap = r_est[act] - max(0.003, noise)
            inside &= ~(level[la] & (h > cap[la]))
        if it == 0:
            # slices long enough to hold ~16 points each on sparse scans
            near_axis = inside & (rad < r_hi + 0.01)
            dens = np.bincount(la[near_axis], minlength=m) / np.maximum(t_hi - t_lo, 0.05)
            slice_len = np.clip(16.0 / np.maximum(dens, 1e-3), _SLICE, 4 * _SLICE)
        if it <= 1:
            n_sl = np.maximum(np.ceil((t_hi - t_lo) / slice_len).astype(np.int64), 1)
            off = np.concatenate([[0], np.cumsum(n_sl)])
        n_sa = n_sl[act]
        off_a = np.concatenate([[0], np.cumsum(n_sa)])
        sl_len = slice_len[act]
        sl = np.clip(np.floor((t - t_lo[act][la]) / sl_len[la]).astype(np.int64), 0, n_sa[la] - 1)
        sk = off_a[la] + sl
        sel = np.flatnonzero(inside)
        n_all = int(off_a[-1])
        cen_a, rr_a, rms_a, cnt_a = _circles(x[sel], y[sel], sk[sel], n_all)
        if it >= 1:  # trimmed refit: a deck or a coupler touching the tube is not the tube
            ks = sk[sel]
            dr = np.hypot(x[sel] - cen_a[ks, 0], y[sel] - cen_a[ks, 1]) - rr_a[ks]
            keep = np.abs(dr) < np.maximum(2.5 * rms_a[ks], max(0.003, 2.0 * noise))
            sel = sel[keep]
            cen_a, rr_a, rms_a, cnt_a = _circles(x[sel], y[sel], sk[sel], n_all)
        owner = np.repeat(np.arange(ma), n_sa)
        if it == 0:
            ok0 = (cnt_a >= 6) & (rr_a > r_lo) & (rr_a < r_hi)
            noise = float(np.median(rms_a[ok0])) if ok0.any() else 0.003
            if noise > 0.005:
                slice_len = np.maximum(slice_len, 2 * _SLICE)
                sl_len = slice_len[act]  # (the slice centres of this round use it too)
        rms_max = max(3.0 * noise, 0.004)
        valid_a = (cnt_a >= 6) & (rr_a > r_lo * 0.9) & (rr_a < r_hi * 1.1) & (rms_a < rms_max)
        # 3D centres of the slices
        tmid = t_lo[act][owner] + (np.arange(n_all) - off_a[owner] + 0.5) * sl_len[owner]
        c3 = (
            ca[owner]
            + tmid[:, None] * da[owner]
            + cen_a[:, :1] * u[owner]
            + cen_a[:, 1:] * v[owner]
        )
        nc, nd, ok_line = _robust_lines(c3, owner, valid_a, ma, da)
        turn = np.degrees(np.arccos(np.clip(np.abs((nd * da).sum(1)), -1, 1)))
        # radius estimate and gate for the next round
        r_new = _group_median(rr_a, owner, valid_a, ma, r_est[act])
        dr_est = np.abs(r_new - r_est[act])
        r_est[act] = r_new
        pad_k = max(0.012, 3.5 * noise) if pad is None else pad
        gate[act] = np.where(ok_line, r_new + pad_k, gate[act])
        nd = nd * np.where((nd * da).sum(1, keepdims=True) < 0, -1.0, 1.0)
        # re-centre the axis parameters so t keeps meaning
        shift = ((nc - ca) * nd).sum(1)
        disp = np.linalg.norm(nc - ca - shift[:, None] * nd, axis=1)
        moved = act[ok_line]
        t_lo[moved] -= shift[ok_line]
        t_hi[moved] -= shift[ok_line]
        c[moved] = nc[ok_line]
        d[moved] = nd[ok_line]
        if it >= 1:
            if it == 1:
                n_tot = int(off[-1])
                cen, rr, rms = np.zeros((n_tot, 2)), np.zeros(n_tot), np.zeros(n_tot)
                cnt, valid = np.zeros(n_tot), np.zeros(n_tot, dtype=bool)
            dst = np.repeat(off[act] - off_a[:-1], n_sa) + np.arange(n_all)
            cen[dst], rr[dst], rms[dst], cnt[dst], valid[dst] = cen_a, rr_a, rms_a, cnt_a, valid_a
            settled = ((turn < _CONVERGED_DEG) & (disp < _SETTLED) | ~ok_line) & (dr_est < _SETTLED)
            active[act[settled]] = False
            if not active.any():
                break
    # final pass: inliers, ends, residuals
    u, v = _frames(d)
    q = rel - c[gi]
    t = _dot(q, d[gi])
    xq = _dot(q, u[gi])
    yq = _dot(q, v[gi])
    rad = np.hypot(xq, yq)
    owner = np.repeat(np.arange(m), n_sl)
    tol = max(0.006, 2.5 * noise)
    inl = (np.abs(rad - r_est[gi]) < tol) & (t >= t_lo[gi]) & (t <= t_hi[gi])
    sl = np.clip(np.floor((t - t_lo[gi]) / slice_len[gi]).astype(np.int64), 0, n_sl[gi] - 1)
    sk = off[gi] + sl
    fits: list[_Fit] = []
    consistent = valid & (np.abs(rr - r_est[owner]) < max(0.004, 1.5 * noise))
    ang = np.arctan2(yq, xq)
    abin = np.clip(((ang + np.pi) / (2 * np.pi) * 12).astype(np.int64), 0, 11)
    n_cons = np.bincount(owner[consistent], minlength=m)
    for g in np.flatnonzero(n_cons >= 3):
        rows_g = slice(off[g], off[g + 1])
        vs = np.flatnonzero(consistent[rows_g])
        a, b = vs[0], vs[-1]
        span = np.arange(g_start[g], g_end[g])
        sel = span[inl[span] & (sk[span] >= off[g] + a) & (sk[span] <= off[g] + b)]
        if len(sel) < 20:
            continue
        # the inliers cover an arc of at least 90 degrees (a tube, not a board's edge)
        arc = np.bincount(abin[sel], minlength=12)
        if int((arc >= max(2, 0.02 * len(sel))).sum()) < min_arc_bins:
            continue
        tt = t[sel]
        t0, t1 = float(tt.min()), float(tt.max())
        nonempty = int((cnt[rows_g][a : b + 1] >= 3).sum())
        n_valid = int(consistent[rows_g][a : b + 1].sum())
        res = rad[sel] - r_est[g]
        rms_g = float(np.sqrt(np.mean(res**2)))
        if n_valid < 0.5 * max(nonempty, 1):
            continue
        if rms_g > max(2.5 * noise, 0.005):
            continue
        if not (r_lo <= r_est[g] <= r_hi):
            continue
        # straightness: centres of the consistent slices from the axis
        ci = off[g] + vs
        tm = t_lo[g] + (vs + 0.5) * slice_len[g]
        cc = c[g] + tm[:, None] * d[g] + cen[ci, :1] * u[g] + cen[ci, 1:] * v[g]
        rel_c = cc - c[g]
        dev = np.linalg.norm(rel_c - np.outer(rel_c @ d[g], d[g]), axis=1)
        fits.append(
            _Fit(
                point=c[g].copy(),
                direction=d[g].copy(),
                radius=float(r_est[g]),
                t0=t0,
                t1=t1,
                rms=rms_g,
                straightness=float(dev.max()),
                index=pi[sel],
                t_index=tt,
                n_slices=int(b - a + 1),
                n_valid=n_valid,
            )
        )
    return _dedupe(fits) if dedupe else fits


def _group_median(
    val: FloatArray, owner: IntArray, valid: npt.NDArray[np.bool_], m: int, default: FloatArray
) -> FloatArray:
    out = default.copy()
    idx = np.flatnonzero(valid)
    if len(idx) == 0:
        return out
    o = owner[idx]
    order = np.lexsort((val[idx], o))
    o_s, v_s = o[order], val[idx][order]
    starts = np.searchsorted(o_s, np.arange(m), side="left")
    ends = np.searchsorted(o_s, np.arange(m), side="right")
    has = ends > starts
    mid_lo = (starts + (ends - starts - 1) // 2)[has]
    mid_hi = (starts + (ends - starts) // 2)[has]
    out[has] = (v_s[mid_lo] + v_s[mid_hi]) / 2
    return out


def _robust_lines(
    c3: FloatArray, owner: IntArray, valid: npt.NDArray[np.bool_], m: int, d_prev: FloatArray
) -> tuple[FloatArray, FloatArray, npt.NDArray[np.bool_]]:
    """Per group: a line through the valid slice centres, refitted without outliers."""
    w = valid.astype(np.float64)
    c = np.zeros((m, 3))
    d = d_prev.copy()
    for _ in range(3):
        sw = np.bincount(owner, w, m)
        ok = sw >= 3
        sws = np.maximum(sw, 1)
        c = np.stack([np.bincount(owner, w * c3[:, k], m) / sws for k in range(3)], axis=1)
        q = c3 - c[owner]
        cov = np.empty((m, 3, 3))
        for a in range(3):
            for b in range(a, 3):
                cov[:, a, b] = cov[:, b, a] = np.bincount(owner, w * q[:, a] * q[:, b], m)
        cov[~ok] = np.eye(3)
        _, vec = np.linalg.eigh(cov)
        d = np.where(ok[:, None], vec[:, :, 2], d_prev)
        r = q - (q * d[owner]).sum(1, keepdims=True) * d[owner]
        dist = np.linalg.norm(r, axis=1)
        med = _group_median(dist, owner, valid, m, np.zeros(m))
        w = (valid & (dist <= np.maximum(3.0 * 1.4826 * med, 0.004)[owner])).astype(np.float64)
    sw = np.bincount(owner, w, m)
    return c, d, sw >= 3


def _dedupe(fits: list[_Fit], *, radius: tuple[float, float] | None = None) -> list[_Fit]:
    """Drop a fit whose points are mostly another's (the same tube found twice).

    The fit with more points wins; with ``radius`` (the scan's tube radius and its tolerance,
    metres, from :func:`_scan_radius`), a fit of that radius wins over one off it first (a wide
    fit that took in a toe-board's foot above a ledger is dropped at the end for its radius, and
    must not hide a good fit of the same tube).
    """
    if radius is None:
        fits = sorted(fits, key=lambda f: -len(f.index))
    else:
        r_scan, tol = radius
        fits = sorted(fits, key=lambda f: (abs(f.radius - r_scan) > tol, -len(f.index)))
    if not fits:
        return fits
    owned = np.zeros(int(max(f.index.max() for f in fits)) + 1, dtype=bool)
    kept: list[_Fit] = []
    for f in fits:
        if owned[f.index].mean() > 0.5:
            continue
        kept.append(f)
        owned[f.index] = True
    return kept


def _common_radius(fits: list[_Fit]) -> list[_Fit]:
    """Drop fits whose radius is off the scan's tube radius (a scaffold uses one tube size).

    The scan's radius is the length-weighted median over the fits; the tolerance is 3.5 mm, or
    half the median residual on noisy scans.
    """
    if len(fits) < 5:
        return fits
    r_scan, tol = _scan_radius(fits)
    return [f for f in fits if abs(f.radius - r_scan) <= tol]


def _scan_radius(fits: list[_Fit]) -> tuple[float, float]:
    """The scan's tube radius (length-weighted median over ``fits``) and the tolerance about
    it (3.5 mm, or 0.6 x the median residual), metres; no tolerance (inf) under five fits."""
    if len(fits) < 5:
        return 0.0, float("inf")
    r = np.array([f.radius for f in fits])
    w = np.array([f.length for f in fits])
    o = np.argsort(r)
    cw = np.cumsum(w[o])
    r_scan = float(r[o][np.searchsorted(cw, cw[-1] / 2)])
    noise = float(np.median([f.rms for f in fits]))
    return r_scan, max(0.0035, 0.6 * noise)


# ------------------------------------------------------------------------ nodes

_LONG = 1.5
_JOIN = 0.10


def _joined(fits: list[_Fit], *, pieces: bool = True) -> list[_Fit]:
    """Drop short fits not joined to the frame (no point within 10 cm of a long tube's axis).

    A fit of 1.5 m or more stands on its own; a shorter one must meet a longer one at a node
    (a person's leg, a tread's nosing or a loose pole does not), or, if vertical, continue
    another vertical fit (a piece of an upright broken by occlusion: within 3 degrees, both of
    its ends within 3 cm of the other's axis, overlapping it by less than 10 cm). A vertical fit
    of 1 m or more may also meet a short fit (an end upright whose transom is all it meets).
    These two vertical rules apply with ``pieces`` only (not on noisy scans, whose pieces of
    uprights are too far off the axis to count).
    """
    long = [f for f in fits if f.length >= _LONG]
    if not long:
        return fits
    cos_v = np.cos(np.radians(5))
    vert = [f for f in fits if abs(f.direction[2]) > cos_v]
    out = []
    for f in fits:
        if f.length >= _LONG:
            out.append(f)
            continue
        upright = pieces and abs(f.direction[2]) > cos_v
        if upright and any(
            g is not f and _collinear(f, g, max_deg=3.0, max_offset=0.03) for g in vert
        ):
            out.append(f)
            continue
        pool = fits if upright and f.length >= 1.0 else long
        if _meets(f, [g for g in pool if g is not f]):
            out.append(f)
    return out


def _between_uprights(new: list[_T], fits: list[_Fit], *, tol: float = 0.02) -> list[_T]:
    """The ``new`` lines or fits that are level (within 10 degrees) and cross the axes of two
    vertical ``fits``.

    A level member found by projection with the tight gate must run from one upright to
    another (a ledger, a transom, a guardrail): its axis passes within ``tol`` (metres) of two
    upright axes between its ends (10 cm slack) and within their height. The edges of a deck's
    planks next to a transom, and the planks themselves, fit such a tube but stop short of the
    nodes or lie beside them; other directions are left to the wide-gate fits.
    """
    cos_v = np.cos(np.radians(5))
    ups = [g for g in fits if abs(g.direction[2]) > cos_v]
    out = []
    for f in new:
        if abs(f.direction[2]) > np.sin(np.radians(10)):
            continue
        hits = 0
        for u in ups:
            s, t, dist = _closest(f.point, f.direction, u.point, u.direction)
            if dist < tol and f.t0 - 0.1 <= s <= f.t1 + 0.1 and u.t0 - 0.1 <= t <= u.t1 + 0.1:
                hits += 1
                if hits >= 2:
                    out.append(f)
                    break
    return out


def _meets(f: _Fit, others: list[_Fit]) -> bool:
    """Whether a point of ``f``'s axis (every 5 cm) comes within 10 cm (plus its radius) of one
    of the ``others``' axis segments."""
    if not others:
        return False
    a = np.array([g.point + g.t0 * g.direction for g in others])
    b = np.array([g.point + g.t1 * g.direction for g in others])
    ab = b - a
    ll = np.maximum((ab * ab).sum(1), 1e-12)
    t = np.linspace(f.t0, f.t1, max(2, int(np.ceil(f.length / 0.05)) + 1))
    p = f.point + t[:, None] * f.direction  # (k, 3)
    w = p[:, None, :] - a[None]
    s = np.clip((w * ab[None]).sum(2) / ll[None], 0.0, 1.0)
    dist = np.linalg.norm(w - s[..., None] * ab[None], axis=2)
    return bool(float(dist.min()) <= _JOIN + f.radius)


def _collinear(f: _Fit, g: _Fit, *, max_deg: float, max_offset: float) -> bool:
    """Whether ``f`` lies on ``g``'s axis: directions within ``max_deg``, ``f``'s ends within
    ``max_offset`` (metres) of ``g``'s line."""
    if abs(float(f.direction @ g.direction)) < np.cos(np.radians(max_deg)):
        return False
    ends = f.point + np.array([f.t0, f.t1])[:, None] * f.direction - g.point
    along = ends @ g.direction
    perp = ends - along[:, None] * g.direction
    if np.linalg.norm(perp, axis=1).max() > max_offset:
        return False
    # pieces of one tube follow each other; a second fit over the same stretch is no support
    overlap = min(along.max(), g.t1) - max(along.min(), g.t0)
    return bool(overlap < 0.1)


def _closest(
    p1: FloatArray, d1: FloatArray, p2: FloatArray, d2: FloatArray
) -> tuple[float, float, float]:
    """Parameters (s, t) of the closest points of two lines and their distance."""
    w = p1 - p2
    b = float(d1 @ d2)
    den = 1 - b * b
    if den < 1e-9:
        return 0.0, 0.0, float("inf")
    dd, e = float(d1 @ w), float(d2 @ w)
    s = (b * e - dd) / den
    t = (e - b * dd) / den
    dist = float(np.linalg.norm(w + s * d1 - t * d2))
    return s, t, dist


def _split_at_uprights(pts: FloatArray, fits: list[_Fit], min_length: float) -> list[_Fit]:
    ups = [f for f in fits if abs(f.direction[2]) > np.cos(np.radians(5))]
    out = [f for f in fits if abs(f.direction[2]) > np.cos(np.radians(5))]
    for f in fits:
        if abs(f.direction[2]) > np.cos(np.radians(5)):
            continue
        cuts: list[float] = []
        t0, t1 = f.t0, f.t1
        for u in ups:
            s, t, dist = _closest(f.point, f.direction, u.point, u.direction)
            if dist > f.radius + u.radius + _NODE_TOL or not (u.t0 - 0.05 <= t <= u.t1 + 0.05):
                continue
            reach = f.radius + u.radius + _NODE_TOL
            if abs(s - f.t0) < reach:
                t0 = s
            elif abs(s - f.t1) < reach:
                t1 = s
            elif f.t0 < s < f.t1:
                cuts.append(s)
        bounds = [t0, *sorted(cuts), t1]
        for a, b in itertools.pairwise(bounds):
            sel = (f.t_index >= a - 0.01) & (f.t_index <= b + 0.01)
            if b - a < min_length or sel.sum() < min(20, len(f.index)):
                continue
            out.append(
                _Fit(
                    point=f.point,
                    direction=f.direction,
                    radius=f.radius,
                    t0=float(a),
                    t1=float(b),
                    rms=f.rms,
                    straightness=f.straightness,
                    index=f.index[sel],
                    t_index=f.t_index[sel],
                    n_slices=max(1, round(f.n_slices * (b - a) / max(f.length, 1e-9))),
                    n_valid=max(1, round(f.n_valid * (b - a) / max(f.length, 1e-9))),
                )
            )
    return out


# ------------------------------------------------------------------------ noisy scans


def _tube_noise(pts: FloatArray, lines: list[_Line], r: float) -> float:
    """Radial noise of the scan on its tubes, metres, from fixed-radius fits of ``lines``.

    The lines longer than 30 cm are fitted with a 1 cm noise guess, then again with the noise
    found: the median over lines of 1.4826 x the median absolute radial residual of the points
    near each axis.
    """
    long = [ln for ln in lines if ln.t1 - ln.t0 > 0.3]
    if len(long) < 3:
        return 0.002
    noise = 0.01
    for _ in range(2):
        c, d, t_lo, t_hi, gi, pi, flat, _ray = _refine_fixed(pts, long, r, noise, up=None, iters=6)
        u, v = _frames(d)
        q = pts[pi] - c[gi]
        t = (q * d[gi]).sum(1)
        rho = np.hypot((q * u[gi]).sum(1), (q * v[gi]).sum(1))
        ok = (t >= t_lo[gi]) & (t <= t_hi[gi]) & (rho < r + max(0.012, 3.5 * noise))
        res = np.where(flat[gi], rho, np.abs(rho - r))  # strips: the spread about their line
        mad = _group_median(res, gi, ok, len(long), np.full(len(long), np.nan))
        cnt = np.bincount(gi[ok], minlength=len(long))
        good = (cnt >= 30) & np.isfinite(mad)
        if (good & ~flat).sum() >= 3:
            good &= ~flat
        if good.sum() < 3:
            return 0.002
        noise = float(max(1.4826 * np.median(mad[good]), 0.0005))
    return noise


def _runs(t: FloatArray, gap: float) -> tuple[float, float, npt.NDArray[np.bool_]]:
    """The main run of sorted-able values ``t``: ends where isolated points past a gap are cut.

    From each end, a group of points separated from the rest by more than ``gap`` is dropped
    while it holds less than 15 % of the points (and fewer than 25). Returns (t0, t1, kept).
    """
    order = np.argsort(t)
    ts = t[order]
    n = len(ts)
    cut = np.flatnonzero(np.diff(ts) > gap) + 1
    lo, hi = 0, n
    small = max(3, min(25, int(0.15 * n)))
    for c in cut:  # from the low end
        if c - lo < small:
            lo = int(c)
        else:
            break
    for c in cut[::-1]:
        if hi - c < small and c > lo:
            hi = int(c)
        else:
            break
    keep = np.zeros(n, dtype=bool)
    keep[order[lo:hi]] = True
    return float(ts[lo]), float(ts[hi - 1]), keep


def _fit_fixed(
    pts: FloatArray,
    lines: list[_Line],
    r: float,
    noise: float,
    *,
    up: FloatArray | None = None,
    away: FloatArray | None = None,
    iters: int = 12,
    strips_only: bool = False,
) -> list[_Fit]:
    """Cylinder axes of radius ``r`` for noisy scans: robust (Huber) fits of |distance - r|.

    Every line is refined at once: the four axis parameters (offset and tilt in the plane normal
    to the axis, about the middle of the segment) by iteratively reweighted Gauss-Newton on the
    radial residuals of the points within ``r + 3.5 noise`` of the axis; the radius is fixed.
    A fit is kept when its inliers (``|distance - r| < 2.5 noise``) are most of the gathered
    points, spread over a cross-section that is not flat (a board edge), with a residual
    close to the noise. Ends from the inliers' extent, isolated points past a gap ignored.
    With ``away`` (unit (3,), the direction away from the scanner: -y in the levelled frame), a
    strip's centre line (the visible surface) is moved back by ``r`` (see :func:`_strip_shift`).
    """
    if not lines:
        return []
    gate = r + max(0.012, 3.5 * noise)
    m = len(lines)
    c, d, t_lo, t_hi, gi, pi, flat, ray = _refine_fixed(pts, lines, r, noise, up=up, iters=iters)
    rel = pts[pi]
    # final pass
    u, v = _frames(d)
    q = rel - c[gi]
    t = (q * d[gi]).sum(1)
    x = (q * u[gi]).sum(1)
    y = (q * v[gi]).sum(1)
    rho = np.hypot(x, y)
    inside = (rho < gate) & (t >= t_lo[gi]) & (t <= t_hi[gi])
    if up is not None:
        inside &= ~_above_top(q, d, gi, up, r - noise)
    if flat.any():
        across = np.cross(d, ray)
        across /= np.maximum(np.linalg.norm(across, axis=1, keepdims=True), 1e-12)
        h = (q * across[gi]).sum(1)
        inside &= ~flat[gi] | (np.abs(h) < r + _BAND_PAD)
    e = np.where(flat[gi], 0.0, rho - r)
    inl = inside & (np.abs(e) < max(2.5 * noise, 0.006))
    shell_m = (rho >= gate) & (rho < gate + _SHELL) & (t >= t_lo[gi]) & (t <= t_hi[gi])
    if up is not None:
        shell_m &= ~_above_top(q, d, gi, up, r - noise)
    g_start = np.searchsorted(gi, np.arange(m), side="left")
    g_end = np.searchsorted(gi, np.arange(m), side="right")
    fits: list[_Fit] = []
    for k in range(m):
        span = np.arange(g_start[k], g_end[k])
        sel = span[inl[span]]
        if len(sel) < 20:
            continue
        if strips_only and not flat[k]:
            continue
        ins = span[inside[span]]
        if len(sel) < 0.6 * len(ins):
            continue
        # a tube stands free of other surfaces (but at its nodes): a board's edge does not
        shell = span[shell_m[span]]
        strip_shell = _MAX_SHELL if strips_only else _MAX_SHELL_STRIP
        if len(shell) > (strip_shell if flat[k] else _MAX_SHELL) * len(ins):
            continue
        ck, dk, tk = c[k].copy(), d[k].copy(), t
        if flat[k]:  # the strip's spread about its centre line
            rms_k = float(np.sqrt(np.mean(rho[sel] ** 2)))
            if rms_k > max(_STRIP_RMS * max(noise, 0.002) + 0.003, _STRIP_WIDTH):
                continue
            if away is not None and abs(float(dk[2])) < 0.7:  # level and sloping tubes
                ck = ck + _strip_shift(x[sel], y[sel], u[k], v[k], dk, away, r)
        else:
            rms_k = float(np.sqrt(np.mean(e[sel] ** 2)))
            if rms_k > 1.5 * max(noise, 0.002) + 0.002:
                continue
        dens = len(sel) / max(float(tk[sel].max() - tk[sel].min()), 0.05)
        t0, t1, keep = _runs(tk[sel], max(0.1, 6.0 / dens))
        sel = sel[keep]
        n_sl = max(1, int(np.ceil((t1 - t0) / 0.1)))
        occ = np.unique(np.clip(((tk[sel] - t0) / 0.1).astype(np.int64), 0, n_sl - 1))
        ray_k = None
        if flat[k]:
            er = ray[k] - (ray[k] @ dk) * dk
            if float(np.linalg.norm(er)) > 0.5:
                ray_k = er / np.linalg.norm(er)
        fits.append(
            _Fit(
                point=ck,
                direction=dk,
                radius=r,
                t0=t0,
                t1=t1,
                rms=rms_k,
                straightness=0.0,
                index=pi[sel],
                t_index=tk[sel],
                n_slices=n_sl,
                n_valid=len(occ),
                ray=ray_k,
            )
        )
    return _dedupe(fits)


def _strip_shift(
    x: FloatArray,
    y: FloatArray,
    u: FloatArray,
    v: FloatArray,
    d: FloatArray,
    away: FloatArray,
    r: float,
) -> FloatArray:
    """Offset (3,) from a strip's centre line to the axis of the tube it lies on, metres.

    A strip (one beam pass) lies on the scanner's side of its tube: the axis is ``r`` behind it.
    ``away`` projected on the cross-section plane (``x``, ``y`` are the strip's points along the
    unit vectors ``u``, ``v`` normal to ``d``) gives the side; the principal axis of the strip's
    cross-section closest to it (the ray) the direction, where it agrees within 45 degrees.
    No offset where the cross-section plane is near normal to ``away``.
    """
    g = away - (away @ d) * d
    gn = float(np.linalg.norm(g))
    if gn < 0.5:
        return np.zeros(3)
    g2 = np.array([g @ u, g @ v]) / gn
    cov = np.cov(np.stack([x, y])) if len(x) > 2 else np.eye(2)
    _, vecs = np.linalg.eigh(cov)
    cos = vecs.T @ g2
    i = int(np.argmax(np.abs(cos)))
    e = vecs[:, i] * np.sign(cos[i]) if abs(cos[i]) > np.cos(np.radians(45)) else g2
    return np.asarray(r * (e[0] * u + e[1] * v), dtype=np.float64)


def _refine_fixed(
    pts: FloatArray,
    lines: list[_Line],
    r: float,
    noise: float,
    *,
    up: FloatArray | None,
    iters: int,
) -> tuple[
    FloatArray,
    FloatArray,
    FloatArray,
    FloatArray,
    IntArray,
    IntArray,
    npt.NDArray[np.bool_],
    FloatArray,
]:
    """Refined axes (point (m, 3) at the middle, direction (m, 3), t range), the gathered
    (line, point) pairs of the fixed-radius robust fit (see :func:`_fit_fixed`), which lines are
    strips and, per line, the ray (3,) along which a strip's cross-section is smeared (zeros
    for lines that are not strips).

    A strip's cross-section is the tube's visible arc smeared along the ray by the range noise;
    its points are gathered within ``r`` plus a few millimetres of the centre line across the
    ray (the band), so a board lying parallel beside the tube (a toe-board above an outer
    ledger, a deck's edge below it: their own smears run along the same ray) does not pull the
    line off the tube.
    """
    gate = r + max(0.012, 3.5 * noise)
    gi, pi = _gather(pts, lines, gate + _SHELL)
    m = len(lines)
    c = np.array([ln.point for ln in lines], dtype=np.float64)
    d = np.array([ln.direction for ln in lines], dtype=np.float64)
    t_lo = np.array([ln.t0 for ln in lines]) - 0.05
    t_hi = np.array([ln.t1 for ln in lines]) + 0.05
    rel = pts[pi]
    scale = max(1.5 * noise, 0.002)

    def s(w: FloatArray) -> FloatArray:
        return np.bincount(gi, w, m).astype(np.float64)

    inside = np.zeros(len(gi), dtype=bool)
    flat = np.zeros(m, dtype=bool)
    ray = np.zeros((m, 3))
    for it in range(iters):
        u, v = _frames(d)
        tmid = (t_lo + t_hi) / 2
        p0 = c + tmid[:, None] * d
        q = rel - p0[gi]
        t = (q * d[gi]).sum(1)
        x = (q * u[gi]).sum(1)
        y = (q * v[gi]).sum(1)
        rho = np.maximum(np.hypot(x, y), 1e-9)
        half = (t_hi - t_lo) / 2
        inside = (rho < gate) & (np.abs(t) <= half[gi])
        if up is not None:
            inside &= ~_above_top(q, d, gi, up, r - noise)
        e = rho - r
        a_ = np.abs(e) / scale
        w = np.where(a_ <= 1.0, 1.0, 1.0 / np.maximum(a_, 1e-9)) * inside
        tn = t / np.maximum(half[gi], 0.05)  # tilt in units of the half length
        jx, jy = -x / rho, -y / rho
        j = [jx, jy, jx * tn, jy * tn]
        a = np.empty((m, 4, 4))
        for i1 in range(4):
            for i2 in range(i1, 4):
                a[:, i1, i2] = a[:, i2, i1] = s(w * j[i1] * j[i2])
        g = np.stack([s(w * j[i1] * e) for i1 in range(4)], axis=1)
        a += np.eye(4) * 1e-9
        if it == 0:
            # a cross-section flat as a strip (one beam's line, noise along the ray) holds no
            # radius: those lines are fitted as the strip's centre line instead
            sw = np.maximum(s(inside * 1.0), 1.0)
            mx, my = s(inside * x) / sw, s(inside * y) / sw
            cxx = s(inside * x * x) / sw - mx * mx
            cyy = s(inside * y * y) / sw - my * my
            cxy = s(inside * x * y) / sw - mx * my
            tr, det = cxx + cyy, cxx * cyy - cxy * cxy
            disc = np.sqrt(np.maximum(tr * tr / 4 - det, 0.0))
            flat = (tr / 2 - disc) < 0.25 * (tr / 2 + disc)
            theta = 0.5 * np.arctan2(2 * cxy, cxx - cyy)
            ray = np.cos(theta)[:, None] * u + np.sin(theta)[:, None] * v
            ray[~flat] = 0.0
        if flat.any():
            across = np.cross(d, ray)
            across /= np.maximum(np.linalg.norm(across, axis=1, keepdims=True), 1e-12)
            h = (q * across[gi]).sum(1)
            inside &= ~flat[gi] | (np.abs(h) < r + _BAND_PAD)
        step = -np.linalg.solve(a, g[:, :, None])[:, :, 0]
        step = np.clip(step, -0.02, 0.02)
        if flat.any():
            step[flat] = _line_step(x, y, tn, inside, gi, flat, m)
        hl = np.maximum(half, 0.05)[:, None]
        p0 = p0 + step[:, :1] * u + step[:, 1:2] * v
        nd = d + (step[:, 2:3] * u + step[:, 3:4] * v) / hl
        nd /= np.linalg.norm(nd, axis=1, keepdims=True)
        c, d = p0, nd
        t_lo, t_hi = -half, half
        if np.abs(step).max() < 1e-5:
            break
    return c, d, t_lo, t_hi, gi, pi, flat, ray


def _line_step(
    x: FloatArray,
    y: FloatArray,
    tn: FloatArray,
    inside: npt.NDArray[np.bool_],
    gi: IntArray,
    flat: npt.NDArray[np.bool_],
    m: int,
) -> FloatArray:
    """Steps (n_flat, 4) moving flat lines to the least-squares line of their inside points.

    Offsets and tilts solve ``x = a + alpha tn`` and ``y = b + beta tn`` per line.
    """
    w = inside & flat[gi]

    def s(v: FloatArray) -> FloatArray:
        return np.bincount(gi, v * w, m).astype(np.float64)

    n0, n1, n2 = s(np.ones_like(x)), s(tn), s(tn * tn)
    den = np.where(np.abs(n0 * n2 - n1 * n1) > 1e-12, n0 * n2 - n1 * n1, 1.0)
    out = np.zeros((m, 4))
    for k, val in enumerate((x, y)):
        s0, s1 = s(val), s(val * tn)
        out[:, k] = (n2 * s0 - n1 * s1) / den
        out[:, k + 2] = (n0 * s1 - n1 * s0) / den
    return np.clip(out[flat], -0.05, 0.05)


def _above_top(
    q: FloatArray, d: FloatArray, gi: IntArray, up: FloatArray, cap: float
) -> npt.NDArray[np.bool_]:
    """Points above the top of level tubes (a deck resting on them), per gathered point."""
    w = up[None, :] - (d @ up)[:, None] * d
    wn = np.linalg.norm(w, axis=1)
    level = wn > np.cos(np.radians(10))
    w = w / np.maximum(wn, 1e-9)[:, None]
    h = (q * w[gi]).sum(1)
    return np.asarray(level[gi] & (h > cap))
