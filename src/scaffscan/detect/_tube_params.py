"""The tunables of tube detection: one frozen, documented object for :func:`detect_tubes`."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from scaffscan.errors import InvalidInputError

__all__ = ["TubeParams"]


@dataclass(frozen=True, kw_only=True)
class TubeParams:
    """Thresholds of :func:`scaffscan.detect.detect_tubes`, one documented field each.

    Lengths are metres, angles degrees (``_deg``); a ``..._noise`` field multiplies the scan's
    noise estimate (metres) and goes with a ``..._min`` floor. The defaults are those the
    benchmarks were measured with; the step numbers refer to the Notes of ``detect_tubes``.

    Examples
    --------
    >>> TubeParams().noisy
    0.006
    >>> TubeParams(noisy=0.008).gate_pad(0.004)
    0.014
    """

    # ---------------------------------------------------------------- fragments (steps 1-2)
    coarse_voxel: float = 0.03
    """Voxel of the sample whose neighbourhoods decide what is linear, metres."""
    neighbours: int = 16
    """Neighbours of a sample point whose spread calls it linear or planar; a sample of fewer
    points holds no fragment."""
    min_linearity: float = 0.6
    """Least linearity of a sample point's neighbourhood for it to be a fragment's candidate."""
    graph_neighbours: int = 12
    """Nearest candidates each candidate may join when fragments grow."""
    graph_reach: float = 0.1
    """Farthest candidate a candidate may join, metres (on the 3 cm sample; scales with the
    voxel)."""
    grow_deg: float = 12.0
    """Two candidates join when their directions agree within this, degrees..."""
    grow_offset: float = 0.025
    """...and each lies within this (metres, scaling with the voxel) of the other's line."""
    fragment_min_points: int = 4
    """Fewest candidates of a fragment (and of a sample that holds any)."""
    fragment_min_length: float = 0.08
    """Shortest fragment, metres (on the 3 cm sample; scales with the voxel)."""
    flat_planarity: float = 0.6
    """Least planarity of a 3 cm voxel's neighbourhood on a flat surface (a deck, a toe-board),
    whose points the second look leaves out."""
    flat_level: float = 0.1
    """Most verticality of a flat level surface's neighbourhood (its normal is vertical)."""
    flat_upright: float = 0.9
    """Least verticality of a flat upright surface's (toe-boards, plank ends)."""
    merge_deg: float = 4.0
    """Fragments within this (degrees) of each other may merge: occlusions, couplers."""
    merge_offset: float = 0.03
    """...when the shorter one's ends lie within this (metres) of the longer one's line..."""
    merge_gap: float = 1.0
    """...and the gap between them along it is at most this, metres."""
    remerge_deg: float = 2.0
    """The refined axes merge again (fragments seen from different sides) within this, degrees,
    ..."""
    remerge_offset: float = 0.012
    """...with their ends within this of the other's axis, metres (the noise, if larger, on
    noisy scans)."""

    # ---------------------------------------------------------------- noise and the noisy path
    noisy: float = 0.006
    """Scans whose range noise is above this (metres) get fixed-radius axis fits (step 7)."""
    noise_sample: int = 30_000
    """Points the quick noise estimate of :func:`detect_tubes` looks at (every k-th)."""
    noise_recheck: float = 0.6
    """A quick estimate above this fraction of ``noisy`` is made again on all points: near the
    threshold, and for the noisy fits, which use its value."""
    noise_line_length: float = 0.3
    """Fragments longer than this (metres) are fitted for the noise estimate."""
    noise_min_lines: int = 3
    """Fewest such fragments (and fits of 30 points) for an estimate; else ``noise_fallback``."""
    noise_fallback: float = 0.002
    """The noise (metres) of a scan with too few long fragments to tell: a dense, clean scan."""
    noise_guess: float = 0.01
    """First guess of the noise (metres) whose gate the estimate's first fits use."""
    noise_iters: int = 6
    """Gauss-Newton rounds of the estimate's fixed-radius fits."""
    noise_min_points: int = 30
    """Fewest points near its axis for a fragment's fit to count in the estimate."""
    noise_min: float = 0.0005
    """Least noise the estimate returns, metres."""

    # ---------------------------------------------------------------- slicing fits (steps 3-4)
    end_reach: float = 0.05
    """Points are gathered, sliced and fitted this far (metres) past a line's ends."""
    gate_wide: float = 0.05
    """The first gather of a line reaches this far past the largest plausible radius, metres."""
    gate_pad_min: float = 0.012
    """Least gate past a fit's radius (metres) once the radius is known: :meth:`gate_pad`."""
    gate_pad_noise: float = 3.5
    """The gate past the radius in noise widths, where more than ``gate_pad_min``."""
    slice_length: float = 0.05
    """Slices along a line's axis, metres (longer on sparse scans, twice as long on noisy)."""
    slice_points: float = 16.0
    """Points a slice should hold: slices lengthen to hold them, up to four times
    ``slice_length``."""
    density_reach: float = 0.01
    """Points within the largest radius plus this (metres) of an axis set its density."""
    long_slice_noise: float = 0.005
    """A first round's slice residual above this (metres) doubles the slices (noisy scans)."""
    max_rounds: int = 8
    """Most rounds of slicing (2 at least: the slices are laid out in the second)."""
    converged_deg: float = 0.1
    """A line whose axis turns by less than this (degrees) in a round..."""
    settled: float = 2e-4
    """...and whose axis moved and whose radius changed by less than this (metres), keeps its
    fit."""
    slice_min_points: int = 6
    """Fewest points of a slice whose circle counts."""
    slice_noise_fallback: float = 0.003
    """The noise (metres) the first round assumes where no slice's circle is plausible."""
    slice_radius_lo: float = 0.9
    """A slice's circle counts from this fraction of the smallest plausible radius..."""
    slice_radius_hi: float = 1.1
    """...up to this multiple of the largest."""
    slice_rms_noise: float = 3.0
    """Most residual of a slice's circle in noise widths..."""
    slice_rms_min: float = 0.004
    """...or this (metres), where more."""
    trim_rms: float = 2.5
    """From the second round, a slice's points off its circle by more than this many times its
    residual are left out (a deck or a coupler touching the tube is not the tube)..."""
    trim_noise: float = 2.0
    """...but never those within this many noise widths..."""
    trim_min: float = 0.003
    """...or this (metres) of it."""
    level_tube_deg: float = 10.0
    """Tubes within this (degrees) of level have a top: what is above it is a deck on them; a
    tight projection member between two uprights is level within it too."""
    deck_cap_min: float = 0.003
    """Points higher over a level tube's axis than its radius less the noise, or less this
    (metres) where more, are the deck's."""
    inlier_noise: float = 2.5
    """A fit's inliers are within this many noise widths of its surface..."""
    inlier_min: float = 0.006
    """...or this (metres), where more: :meth:`inlier_tol`."""
    consistent_noise: float = 1.5
    """A slice is consistent when its radius is within this many noise widths of the fit's..."""
    consistent_min: float = 0.004
    """...or this (metres), where more."""
    min_slices: int = 3
    """Fewest consistent slices of a fit."""
    min_fit_points: int = 20
    """Fewest inliers of a fit (and of a piece split off it, and of a cloud with tubes)."""
    arc_bins: int = 3
    """Fewest of the twelve 30-degree sectors about a fit's axis its inliers must fill: an arc
    of 90 degrees (a tube, not a board's edge)..."""
    arc_bin_points: int = 2
    """...a sector filled when it holds this many inliers..."""
    arc_bin_share: float = 0.02
    """...or this fraction of them, where more."""
    slice_nonempty: int = 3
    """A slice holding this many points is seen..."""
    valid_share: float = 0.5
    """...and at least this fraction of the seen slices between a fit's ends must be
    consistent."""
    fit_rms_noise: float = 2.5
    """Most residual of a fit in noise widths..."""
    fit_rms_min: float = 0.005
    """...or this (metres), where more: board edges, people, clutter fit worse."""
    dedupe_share: float = 0.5
    """A fit more than this fraction of whose points another fit holds is the same tube."""
    radius_min_fits: int = 5
    """Fewest fits that set the scan's tube radius (a scaffold uses one tube size)."""
    radius_tol: float = 0.0035
    """A fit's radius is within this (metres) of the scan's..."""
    radius_tol_noise: float = 0.6
    """...or within this many times the median residual, where more (noisy scans)."""

    # ---------------------------------------------------------------- projection (step 6)
    axis_deg: float = 3.0
    """Fits within this (degrees) of a dominant axis lie along it."""
    axis_perp_deg: float = 5.0
    """A further dominant axis is within this (degrees) of square to those found."""
    axis_min_length: float = 1.0
    """Least length of tubes (metres) along a dominant axis."""
    proj_cell: float = 0.005
    """Cells of the projected counts on the plane normal to a dominant axis, metres."""
    ring_blur_min: float = 0.003
    """Blur of the ring kernel (metres), or ``ring_blur_noise`` noise widths where more."""
    ring_blur_noise: float = 0.8
    """Blur of the ring kernel in noise widths."""
    ring_band_min: float = 0.006
    """A candidate's ring holds the points within this (metres) of its radius, or within
    ``ring_band_noise`` noise widths where more."""
    ring_band_noise: float = 2.0
    """Half-width of a candidate's ring band in noise widths."""
    peak_min_score: float = 10.0
    """Least ring response of a candidate axis..."""
    peak_density: float = 0.1
    """...or this fraction of the points a typical fit holds over ``min_length``, where more."""
    proj_max_peaks: int = 400
    """Most candidate axes along one dominant axis (the strongest)."""
    run_min_points: int = 10
    """Fewest ring points of a candidate, and of a run along it."""
    proj_gap: float = 0.3
    """Gaps along a candidate longer than this (metres) split its runs."""
    proj_pad: float = 0.005
    """Gate of the tight projection fits past the scan's tube radius, metres (or
    ``proj_pad_noise`` noise widths where more)."""
    proj_pad_noise: float = 3.0
    """The tight gate past the radius in noise widths."""
    node_axis: float = 0.02
    """A tight projection member's axis passes this close (metres) to the uprights it joins."""
    proj_slack: float = 0.03
    """Candidates are tried for tight fits whose axis passes within ``node_axis`` plus this
    (metres) of two uprights (the fits are checked again)."""
    tight_held: float = 0.5
    """A tight fit more than this fraction of whose points a good wide fit holds is dropped."""

    # ---------------------------------------------------------------- nodes (steps 5, 10)
    vertical_deg: float = 5.0
    """Fits within this (degrees) of vertical are uprights (split horizontals, nodes)."""
    upright_length: float = 1.0
    """Shortest upright fit (metres) between whose pairs members are looked for."""
    level_deg: float = 3.0
    """Fits within this (degrees) of level set the scaffold's grid and its node heights..."""
    level_length: float = 1.0
    """...when this long (metres) at least."""
    grid_deg: float = 3.0
    """Two uprights a member joins lie along or square to a level fit within this, degrees."""
    pair_overlap: float = 0.3
    """Least height (metres) two uprights a member joins share."""
    pair_clear: float = 0.1
    """No third upright within this (metres, in plan) of the segment between the two."""
    node_meet: float = 0.03
    """A level fit meets an upright's axis (a node) within the radius plus this, metres..."""
    node_reach: float = 0.15
    """...inside its extent or up to this (metres) past its end."""
    node_height_tol: float = 0.01
    """Node heights within this (metres) are one: shared by two uprights, or a lift's."""
    height_sep: float = 0.04
    """Heights searched for a member between two uprights are this far apart (metres)."""
    corridor_pad: float = 0.1
    """The corridor between two uprights reaches this far (metres) in x past its ends."""
    node_tol: float = 0.03
    """A horizontal crossed by an upright within the two radii plus this (metres) is split
    there; an end within as much of it is carried to its axis."""
    split_slack: float = 0.05
    """...inside the upright's extent or up to this (metres) past its ends."""
    node_slack: float = 0.1
    """A member between uprights crosses their axes inside its ends and theirs, or up to this
    (metres) past them."""
    frame_length: float = 1.5
    """A fit this long (metres) stands on its own; a shorter one must meet the frame..."""
    frame_reach: float = 0.10
    """...coming within this (metres, plus its radius) of a longer fit's axis."""
    piece_deg: float = 3.0
    """A short vertical fit continuing another vertical one (an upright broken by occlusion)
    runs within this (degrees) of it..."""
    piece_offset: float = 0.03
    """...with both ends within this (metres) of its axis..."""
    piece_overlap: float = 0.1
    """...overlapping it by less than this, metres."""
    piece_meets_length: float = 1.0
    """A vertical fit this long (metres) may meet any fit, short ones too (an end upright
    whose transom is all it meets)."""

    # ---------------------------------------------------------------- fixed-radius fits (step 7)
    shell: float = 0.08
    """Width of the shell around a noisy fit's gate that must be mostly empty, metres."""
    max_shell: float = 0.5
    """Most points in a fit's shell, as a fraction of those in its gate: a board's edge has
    the board there."""
    max_shell_strip: float = 1.0
    """The shell of a strip (noisy scans) may hold as many points as its gate: an outer
    ledger's smear runs beside the toe-board's and the deck edge's, which fill its shell."""
    strip_rms: float = 3.0
    """A strip's spread about its centre line may be up to this many noise widths (plus
    ``strip_rms_pad``)."""
    strip_rms_pad: float = 0.003
    """Spread a strip may have beyond its noise widths, metres."""
    strip_width: float = 0.015
    """A strip's spread may always be this much (metres): two passes' lines a drift apart."""
    band_pad: float = 0.005
    """A strip's band: its points lie within the radius plus this (metres) across the ray."""
    noise_floor: float = 0.002
    """Least noise (metres) the fixed-radius fits' residual tests assume."""
    huber_noise: float = 1.5
    """Scale of the Huber weights of the fixed-radius fits in noise widths..."""
    huber_min: float = 0.002
    """...or this (metres), where more."""
    flat_ratio: float = 0.25
    """A cross-section whose smaller spread is under this fraction of its larger one is a
    strip (one beam's line smeared along the ray)."""
    fixed_iters: int = 12
    """Most Gauss-Newton rounds of the fixed-radius fits."""
    fixed_inlier_share: float = 0.6
    """Least fraction of the points in a fixed-radius fit's gate that are inliers."""
    fixed_rms_noise: float = 1.5
    """Most residual of a fixed-radius fit in noise widths (plus ``fixed_rms_pad``)."""
    fixed_rms_pad: float = 0.002
    """Residual a fixed-radius fit may have beyond its noise widths, metres."""
    fixed_slice: float = 0.1
    """Slices (metres) of a fixed-radius fit's point-backed length (its valid slices)."""
    run_gap_min: float = 0.1
    """A fixed-radius fit's ends drop isolated points past a gap of this (metres)..."""
    run_gap_points: float = 6.0
    """...or of this many points' spacing, where more."""
    end_group_share: float = 0.15
    """A group past a gap at an end is dropped while it holds less than this fraction of the
    points..."""
    end_group_max: int = 25
    """...and fewer than this many..."""
    end_group_min: int = 3
    """...(and always with fewer than this many)."""

    # ---------------------------------------------------------------- strips (step 8)
    strip_long: float = 0.5
    """Shortest strip fit (metres) the scans that are not noisy take from leftover fragments."""
    strip_node: float = 0.02
    """A strip's line passes within the radius plus this (metres) of two upright axes."""
    strip_held: float = 0.5
    """Leftover fragments are those less than this fraction of whose points a fit holds."""
    strip_owned: float = 0.3
    """Most fraction of a strip fit's points that other fits hold..."""
    strip_level: float = 0.2
    """...and that lie on flat level surfaces (a plank seen at a grazing angle is a strip)."""

    # ---------------------------------------------------------------- sparse members (step 9)
    sparse_span: tuple[float, float] = (0.5, 3.2)
    """Plan distances (metres) between two uprights a level member may join: a transom to a
    bay."""
    sparse_min: int = 15
    """Fewest points on the surface of a sparse member's fit."""
    sparse_arc_deg: float = 75.0
    """Least arc (degrees) of the cross-section its points cover: a plank's face or edge has
    none."""
    sparse_cover: float = 0.6
    """Least fraction of tenths of the span between the uprights that hold one of its points."""
    sparse_inside: float = 0.15
    """Most points (as a fraction of the surface points) inside the tube: a solid is not a
    tube."""
    sparse_end: float = 0.08
    """Points this close (metres, in plan) to an upright's axis are the node's, not the
    member's."""
    sparse_axis: float = 0.015
    """A sparse member's axis passes within this (metres) of the plane through the two upright
    axes: a system scaffold's members meet at the uprights' nodes."""
    sparse_wide: float = 0.05
    """The corridor reaches this far (metres) past the tube's surface, to see the surfaces
    beside."""
    sparse_line: float = 0.6
    """Most of a sparse member's surface points (a fraction) one straight line may hold:
    within ``line_tol``, a line holds 40 degrees of the tube's arc, a board's face all of its
    points."""
    line_tol: float = 0.0015
    """A point within this (metres, or the noise where more) of a straight line is on it."""
    sparse_bin: float = 0.004
    """Height bins (metres) in which a point past the tube's surface marks a surface."""
    surface_tol_min: float = 0.003
    """A point within this (metres) of a member's surface is on it, or within
    ``surface_tol_noise`` noise widths where more: :meth:`surface_tol`."""
    surface_tol_noise: float = 2.5
    """Half-width of a member's surface band in noise widths."""
    sparse_peak_bin: float = 0.02
    """Bins (metres) of the histogram of the corridor's heights whose peaks are tried."""
    sparse_fit_reach: float = 0.04
    """A peak's circle is fitted to the points within this (metres) of its height."""
    peak_sep: float = 0.06
    """Peaks of the corridor's heights are this far apart (metres) at least."""
    pinned_reach: float = 0.01
    """A pinned (flush) member's circle is fitted to the points within its radius plus this
    (metres) of the node height."""
    pinned_tol_min: float = 0.002
    """A point is on a pinned circle within this (metres), or within ``pinned_tol_noise``
    noise widths where more."""
    pinned_tol_noise: float = 1.5
    """The pinned circle's band in noise widths."""
    flush_pin: float = 0.003
    """A flush member's axis lies within this (metres) of the node both uprights share (the
    plane through their axes at the node's height)."""
    flush_arc_deg: float = 45.0
    """Least arc (degrees) of a flush member's cross-section: its crown or its bottom between
    the planks (its place pinned, its points bending as the circle does)."""
    bend_width: float = 0.6
    """The bend test reads the points within this many radii of the middle of the sector most
    of them are in (a sector of 74 degrees)."""
    section_side_deg: float = 37.0
    """A level fit whose surface points lie mostly on its side (the sector's middle within this
    of level, degrees) and do not bend is a plank's end face, not a tube."""

    # ---------------------------------------------------------------- the noisy path (step 7)
    noisy_voxel: float = 0.045
    """Voxel of the second, coarser sample linear fragments are looked for on noisy scans,
    metres."""
    join_rounds: int = 2
    """Rounds of joining collinear noisy fits (pieces whose joint passes near the longer axis
    after a first join)."""
    join_offset: float = 0.02
    """A piece's ends (a short piece's middle) lie within this (metres) of the longer one's
    axis, or within ``join_offset_noise`` noise widths where more."""
    join_offset_noise: float = 2.0
    """The join's offset in noise widths."""
    join_deg: float = 3.0
    """Collinear noisy fits are within this of each other, degrees."""
    join_deg_short: float = 10.0
    """Pieces shorter than ``join_short`` may turn by up to this (degrees) from the longer
    one."""
    join_short: float = 0.6
    """Pieces shorter than this (metres) may turn by up to ``join_deg_short`` degrees from the
    longer one; their midpoint (not their ends) must lie near its axis."""
    join_gap: float = 0.5
    """Collinear noisy fits whose ends are at most this far apart (metres) along the axis are
    one tube (a beam pass seen in pieces)."""
    join_spread: float = 0.5
    """Where the joined pieces' middles spread along the axis by more than this (metres), the
    line through them sets the direction."""
    rejoin_deg: float = 5.0
    """Vertical noisy fits following each other up a column within this (degrees) of each
    other may be one upright fitted again as one (a joined piece's direction can be a degree or
    more off)..."""
    rejoin_offset: float = 0.05
    """...where their axes lie within this (metres) of each other at the gap between them (and
    the gap is at most ``join_gap``)..."""
    rejoin_end: float = 0.1
    """...and the fit of their points as one tube reaches within this (metres) of the lowest
    piece's foot and of the highest piece's head..."""
    rejoin_hold: float = 0.8
    """...and holds at least this share of each piece's points as inliers."""
    levelled_short: float = 1.0
    """A noisy fit shorter than this (metres)..."""
    levelled_deg: float = 12.0
    """...within this (degrees) of level is made level about its middle: a transom seen by a
    few beam passes holds too few points to set its slope."""
    sensor_level: float = 0.15
    """Strips whose direction has a vertical part under this are level..."""
    sensor_along: float = 0.94
    """...and along the façade (x) when its x part is over this; their rays place the sensor."""
    sensor_min_strips: int = 5
    """Fewest level strips along the façade that place the sensor."""
    sensor_agree: float = 0.5
    """Least fraction of those strips whose ray passes within ``sensor_near`` of the place."""
    sensor_near: float = 0.5
    """A level strip's ray passes this close (metres, across the façade) to the sensor's
    estimated place for its line to be moved back."""
    behind_min_dist: float = 0.5
    """A strip this close (metres) to the sensor's place is not moved back."""
    sensor_clear: float = 1.0
    """Least distance (metres) from the sensor place to every strip whose ray agrees with it,
    for that place to be a sensor's: level strips in one plane (ground clutter lying flat,
    seen edge-on from far off) have rays that run together and meet among the strips
    themselves, while a scanner sees its tubes from metres away (measured: 4.15 to 5.5 m on
    slam-basic, whose path is 4 m in front of the face; on tls-noise15 12 of the 21 agreeing
    strips lie within 1 m of the place, the nearest 0.09 m)."""
    flush_level: float = 0.1
    """Fits whose direction has a vertical part under this are level for the flush search."""
    flush_column: float = 0.5
    """Half-width of the column over or under a noisy flush member's axis, in radii (12 mm):
    inside the gap of a diameter (48 mm) between the ends of the planks that flank a transom,
    clear of their end faces (measured: truth axes within 7 mm of the plane through the
    uprights' axes; the smear along the ray runs along a transom's axis and leaves the gap's
    edges sharp)."""
    flush_column_reach: float = 0.08
    """The column's points within this (metres) of the node height are its evidence."""
    flush_band: float = 0.01
    """Half-height (metres) of the band about the column's densest height: a deck's bottom
    under the 1.05 cm range noise of the SLAM sites spreads over about +-1 cm (measured)."""
    flush_reach: float = 0.07
    """How far (metres) from the node height the column is searched: noisy fits of the ledgers
    set the node 0.5 cm above to 3.9 cm below the truth axis (measured on three SLAM sites),
    and the crown or bottom lies a radius farther."""
    flush_node: float = 0.045
    """Most (metres) the member's axis may lie from the node height (the bias above,
    3.9 cm)."""
    flush_conc: float = 0.6
    """Least fraction of the column's points (within ``flush_column_reach`` of the node) in the
    band: a surface crossing the corridor upright (a stair's stringer, a board) spreads over
    the heights (measured: 0.65 to 0.96 on transoms, 0.1 to 0.58 on toe-board heights)."""
    flush_half: float = 0.2
    """Least fraction of the band's points on either side of the axis: a tube's bottom or crown
    fills the column's width, a line of points beside the axis does not (measured 0.25 to 0.5
    on transoms)."""
    flush_held: float = 0.1
    """A corridor is searched only where no level fit runs along it this close (metres) to the
    node: a member found already, or pieces of it (a ledger's strips, 6 to 10 cm off its
    axis)..."""
    held_deg: float = 10.0
    """...within this (degrees) of the corridor's direction."""
    flush_askew_deg: float = 4.0
    """A level fit holding a corridor that turns from its direction by more than this (degrees)
    holds it only in doubt: the corridor is searched with that fit's points as free ones, and
    a member found there replaces it (measured on a SLAM scan's end transom under a deck: a
    0.6 m fit of its bottom and the planks' underside beside it, 5.6 degrees askew and 5 cm
    off its axis at the middle)."""
    flush_sensor: float = 0.3
    """A band this close (metres) in height to the sensor's path is not taken: whether it is
    the member's bottom (seen from below) or its crown (from above) is unknown."""
    flush_sag: float = 0.85
    """The curvature of the band is read across the column out to this many radii from the
    plane (2 cm): the tube's bottom rises 0.47 of a radius there, its crown falls as much;
    inside the gap of a diameter between the planks' ends, clear of their end faces by
    4 mm."""
    flush_sag_t: float = 2.0
    """Least t-statistic (the fitted rise over its standard error) for the band's curvature to
    decide bottom or crown by itself (measured: +2.5 to +3.6 on bottoms seen from below, -4.4
    on a crown seen from above, -11 on ledgers' crowns seen from a lift station; -0.6 to +1.9
    on members whose faces blur, and +0.9 on a transom a terrestrial scan saw from above and
    below)."""
    face_reach: float = 0.03
    """The curvature is read from the points within this (metres) of the band's height."""
    flush_end: float = 0.5
    """A level fit may stop this far (metres) short of an upright in its line and still set a
    node on it for the flush search: near a node the coupler, the transom's end and the smears
    of the deck and the toe-board crowd a noisy ledger's points and its fit's ends drop them
    (measured on the SLAM sites: ledgers and guardrails 0.1 to 0.44 m short of an upright they
    meet; every ledger fit of slam-defects' second lift stops 0.18 to 0.44 m short, which left
    that lift no node height). Denser scans keep ``node_reach``."""
    flush_lift: float = 0.015
    """A band whose face is unclear takes the face that sets its axis within this (metres) of a
    flush member's axis of the same lift whose face was clear (where the other face does not):
    a lift's members are level, and its bottom and crown are a diameter (4.8 cm) apart
    (measured on slam-defects: two transoms' bottoms 0.6 cm from the clear ledgers' axes, their
    crowns 4.2 cm)."""

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            parts = value if isinstance(value, tuple) else (value,)
            whole = f.type == "int"
            for v in parts:
                ok_type = isinstance(v, int) if whole else isinstance(v, int | float)
                if isinstance(v, bool) or not ok_type or not math.isfinite(v) or v < 0:
                    kind = "a whole number" if whole else "a finite number"
                    raise InvalidInputError(f"TubeParams.{f.name} must be {kind} >= 0; got {v!r}")
        if self.max_rounds < 2:
            raise InvalidInputError(
                f"TubeParams.max_rounds must be 2 or more; got {self.max_rounds}"
            )
        if len(self.sparse_span) != 2 or not self.sparse_span[0] < self.sparse_span[1]:
            raise InvalidInputError(
                f"TubeParams.sparse_span must be (low, high), low < high; got {self.sparse_span}"
            )

    def gate_pad(self, noise: float) -> float:
        """The gate past a fit's radius (metres) on a scan of ``noise`` (metres):
        ``max(gate_pad_min, gate_pad_noise * noise)``."""
        return max(self.gate_pad_min, self.gate_pad_noise * noise)

    def surface_tol(self, noise: float) -> float:
        """Half-width (metres) of a member's surface band on a scan of ``noise`` (metres):
        ``max(surface_tol_min, surface_tol_noise * noise)``."""
        return max(self.surface_tol_min, self.surface_tol_noise * noise)

    def inlier_tol(self, noise: float) -> float:
        """Half-width (metres) of a fit's inlier band on a scan of ``noise`` (metres):
        ``max(inlier_min, inlier_noise * noise)``."""
        return max(self.inlier_min, self.inlier_noise * noise)
