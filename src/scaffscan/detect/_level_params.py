"""The tunables of levelling and cleaning: one frozen, documented object for :func:`level_cloud`."""

from __future__ import annotations

from dataclasses import dataclass

from scaffscan.detect._param_check import check_param_fields

__all__ = ["LevelParams"]


@dataclass(frozen=True, kw_only=True)
class LevelParams:
    """Thresholds of :func:`scaffscan.detect.level_cloud`, one documented field each.

    Lengths are metres, angles degrees (``_deg``); the defaults are those the benchmarks were
    measured with. Grid-size caps that only guard memory on huge sites stay in the code.

    Examples
    --------
    >>> LevelParams().tall
    2.5
    >>> LevelParams(long_run=2.0).min_runs
    8.0
    """

    # ---------------------------------------------------------------- the frame sample
    origin_sample: int = 100_000
    """About this many input points (every k-th) give the local origin (their median)."""
    max_sample: int = 1_000_000
    """Points (every k-th after the voxel step) the frame sample and the fits are drawn from."""
    coarse_voxel: float = 0.05
    """Voxel of the sample the frame is estimated from, metres (at least the thinning voxel)."""
    max_coarse: int = 80_000
    """The frame sample's voxel grows by ``coarse_growth`` until it holds at most this many
    points."""
    coarse_growth: float = 1.5
    """See ``max_coarse``: the factor the frame sample's voxel grows by."""
    neighbours: int = 16
    """Neighbours of the PCA features (normals, directions, shape) of the frame sample."""
    min_planarity: float = 0.5
    """A sample point is on a plane where its neighbourhood's planarity exceeds this..."""
    min_linearity: float = 0.7
    """...and on linear structure (a tube, a scan line) where its linearity exceeds this."""
    near_deg: float = 10.0
    """A normal or direction within this of an axis counts as along it, degrees."""
    min_points: int = 10
    """Fewest points (or vectors) a histogram, a direction or a cluster grouping is taken
    from; with fewer, each step falls back (all points, no wall side, no direction)."""

    # ---------------------------------------------------------------- the vertical
    axis_search_deg: float = 25.0
    """The dominant plane normal near each input axis is looked for within this, degrees."""
    linear_search_deg: float = 45.0
    """Without planes, the dominant linear direction is looked for within this of the input's
    z, degrees."""
    refine_deg: float = 10.0
    """After its first estimate a dominant direction is refined on the vectors within this of
    it, degrees."""
    level_bin: float = 0.05
    """Bin of the histograms of plane heights (large planes, the sign of the vertical, the
    ground level), metres."""
    layer_share: float = 0.2
    """A height bin is a large plane where it holds this share of the largest bin..."""
    layer_min_points: int = 50
    """...and at least this many points."""
    layer_band: float = 0.1
    """Points within this of a large plane's height lie on it, metres."""
    long_run: float = 1.5
    """A vertical run of linear structure at least this long counts as an upright, metres."""
    min_runs_factor: int = 4
    """The total length of long runs (``min_runs``, a few uprights: this many ``long_run``)
    that may overrule the planes' vertical; a run or two along a wall's normal on a coarse
    sample (transoms, a ladder) may not."""
    run_cell: float = 0.1
    """A run is the extent of the linear points in one cell across it, this wide (metres; at
    least the voxel)..."""
    run_spacing: float = 0.25
    """...when they are no sparser than one per this (metres; or two voxels)."""
    plane_cell: float = 0.1
    """Cell of the grid that measures a plane's extent, metres; at least ``plane_cell_voxels``
    voxels."""
    plane_cell_voxels: float = 1.5
    """See ``plane_cell``."""
    min_area: int = 20
    """Interior plane cells (see ``_plane_area``) that make a candidate's planes extended."""
    min_support_share: float = 0.25
    """A candidate vertical needs this share of the best-supported one's plane points."""
    own_axis_share: float = 0.5
    """The input's own z axis is kept where it has this share of the best candidate's long
    runs."""
    runs_share: float = 0.5
    """The upright evidence outranks plane size where the candidate with the largest planes
    has under this share of the most long runs; the vertical is then among those with at least
    this share."""
    sign_margin: float = 0.15
    """The vertical is signed by the points further than this (metres) above and below its
    dominant plane (with the levels ``sign_reach`` takes with it): fewer above means upside
    down."""
    sign_reach: float = 1.0
    """Large plane levels within this of the dominant one (metres) are taken with it when the
    vertical is signed: the steps of stepped ground (see ``sign_margin``)."""
    ground_side: float = 0.01
    """A candidate's dominant plane is a ground where at most this share of the points off it
    (further than ``sign_margin``) lie on its thinner side: everything stands on the ground,
    while decks have uprights below them and, on an L or a U, the other runs stand past each
    wall's plane. A ground wins over the long runs (the ledgers of a run round the corner run
    as long as the uprights)."""
    base_near: float = 0.1
    """The uprights' common base is the lowest low end of a run that another is within this
    of, metres."""
    plan_margin: float = 0.1
    """The uprights' plan box is widened by this, metres."""
    no_ground: float = 0.3
    """A lowest large level this far (metres) above the uprights' base is not the ground."""

    # ---------------------------------------------------------------- the ground
    ground_band: float = 0.15
    """The ground plane is fitted to the sample points within this of its level, metres."""
    min_ground_points: int = 500
    """Fewest ground points for the ground plane to refine the vertical."""
    ground_peak_share: float = 0.5
    """The ground level is the lowest height bin holding this share of the largest one."""
    trim_first: float = 0.05
    """The trimmed ground plane fit first keeps the points within this of the median height,
    metres..."""
    trim_sigmas: float = 3.0
    """...then those within this many rms of the plane..."""
    trim_min: float = 0.005
    """...but never less than this, metres."""
    ground_cell: float = 1.0
    """Plan cell of the ground height grid, metres."""
    ground_reach: float = 0.3
    """The ground height grid is built from the sample points within this of the plane,
    metres."""
    ground_layer_tols: float = 2
    """A cell's height is the mean of its lowest layer: within this many ground tolerances of
    its lowest point."""
    min_ground_cell_points: int = 10
    """Fewest points of a cell's lowest layer for it to have its own height (else 0)."""

    # ---------------------------------------------------------------- gravity: which vertical
    agree_deg: float = 1.0
    """Two verticals (the input's z, the uprights' common direction, the decks' normal, the
    ground's normal) agree where they are within this of each other, degrees. ``auto`` levels
    on the structure only where the structure and the ground agree with each other and
    disagree with the input by more than this."""
    lean_deg: float = 0.5
    """Where the vertical is kept, the structure is said to lean (``leaning_structure``) where
    its vertical is more than this off the input's and off the ground's (or no ground is seen),
    degrees: below ``agree_deg`` the cloud is not relevelled, but a frame leaning so far is
    past the default pack's ``scaffold_lean`` limit (0.5 degrees) and its record says so."""
    ground_refine_deg: float = 0.3
    """Where the structure is chosen and the ground's normal is within this of it, the ground
    (the finer estimate: a plane over metres of points) gives the vertical, degrees."""
    max_lean_deg: float = 5.0
    """Without ground to tell a tilted cloud from a leaning scaffold, the structure overrules
    the input's z only where it disagrees by more than this (no scaffold stands leaning so
    far), degrees."""
    plumb_search_deg: float = 20.0
    """The uprights, the decks and the ground are looked for within this of the first
    vertical, degrees."""
    ground_fit_cell: float = 0.5
    """Plan cell of the ground plane fit: each cell gives the mean of its lowest layer of
    upward-facing points, metres..."""
    ground_fit_layer: float = 0.1
    """...the points within this of the cell's lowest one, metres..."""
    ground_fit_band: float = 0.05
    """...and the plane (RANSAC over the cells, then a trimmed fit) holds the cells within
    this of it, metres; on stepped ground the largest terrace wins."""
    ground_fit_tries: int = 200
    """RANSAC draws of three cells for the ground plane."""
    min_ground_cells: int = 20
    """Fewest cells on the ground plane for the ground to be measured."""
    structure_voxel: float = 0.04
    """The uprights and decks are measured on the sample off the ground thinned to this voxel
    (metres; at least a quarter of the frame sample's)..."""
    max_structure: int = 80_000
    """...grown by ``coarse_growth`` until it holds at most this many points."""
    min_upright_runs: int = 3
    """Fewest upright runs (``long_run`` long) for the uprights' common direction."""
    feet_band: float = 0.3
    """Linear points within this of the ground plane (scan lines, feet) are not uprights,
    metres."""
    deck_min_height: float = 1.0
    """Decks are the upward-facing planes more than this above the ground (or the uprights'
    base) and within the uprights' plan (widened by ``plan_margin``), metres..."""
    min_deck_points: int = 100
    """...at least this many points of them."""

    # ---------------------------------------------------------------- the wall and the façade
    min_wall_points: int = 50
    """Fewest vertical plane points for a wall to be looked for."""
    yaw_bins: int = 180
    """Bins of the histogram of plan directions over 180°."""
    face_probe: float = 1.5
    """The wall's normal points to the side holding more points within this of its face
    (metres), along the face's seen extent: the run in front of it; the building behind is
    opaque."""
    face_cross_deg: float = 45.0
    """A building face this far or more (degrees) from the wall's normal is a side face: the
    building is on the side of it where the wall's face is..."""
    face_side_share: float = 0.9
    """...where this share of the wall's face points lie on one side of it."""
    face_behind: float = 1.0
    """A face parallel to the wall and this far behind it is the building's far face (a U seen
    from a side face), metres."""
    wall_angle_deg: float = 5
    """Normals within this of the dominant vertical normal are the wall's, degrees."""
    wall_bin: float = 0.05
    """Bin of the histogram of the vertical planes' offsets along their normal, metres."""
    wall_band: float = 0.1
    """Points within this of the wall's offset are on it, metres."""
    min_wall_face: int = 200
    """Fewest points on the wall for a wall to be seen (on a frame sample's voxel up to
    ``wall_face_voxel``; on coarser voxels, as many as the same face area holds)..."""
    wall_face_voxel: float = 0.17
    """See ``min_wall_face``: the frame sample's voxel it is counted on, metres (the sample
    of a large site, a building scaffolded all round, is coarser)."""
    min_wall_share: float = 0.05
    """...and at least this share of the vertical plane points."""
    wall_offset_bin: float = 0.02
    """Bin of the histogram of the wall's y once its normal is +y, metres..."""
    wall_offset_band: float = 0.05
    """...and the points within this of its peak give the face's y (their median), metres."""
    wall_min_height: float = 0.3
    """The wall face is fitted to the points more than this above the ground, metres..."""
    wall_fit_bands: tuple[float, float] = (0.05, 0.03)
    """...within these of the face (two rounds, metres)..."""
    min_wall_fit_points: int = 50
    """...while at least this many are."""

    # ---------------------------------------------------------------- the masks
    ground_sigmas: float = 3.5
    """The ground band is this many rms of the ground plane..."""
    ground_tol_min: float = 0.02
    """...at least this, metres..."""
    ground_tol_max: float = 0.1
    """...and at most this, metres."""
    wall_sigmas: float = 3.5
    """The wall band is this many noise widths of the wall face..."""
    wall_tol_pad: float = 0.02
    """...plus this, metres..."""
    wall_tol_min: float = 0.06
    """...at least this, metres..."""
    wall_tol_max: float = 0.15
    """...and at most this, metres."""
    feet_clearance: float = 0.02
    """Structure standing on the ground has points more than this above the ground band,
    metres..."""
    feet_top: float = 0.35
    """...and below this above the ground, metres..."""
    feet_cell: float = 0.05
    """...in a plan cell this wide (metres) that, with its eight neighbours, leaves the ground
    band..."""
    feet_min_points: int = 2
    """...where it holds at least this many of them."""
    min_cluster_points: int = 4
    """A cluster of fewer points is noise."""
    tall: float = 2.5
    """A cluster reaching this height (metres above the ground) is never clutter."""
    footprint_cell: float = 0.25
    """Plan cell of the scaffold's footprint, metres."""
    footprint_grow: int = 2
    """The footprint is widened by this many cells."""
    clutter_foot: float = 0.3
    """A clutter cluster stands on the ground: its lowest point is below this, metres..."""
    clutter_inside_share: float = 0.5
    """...and less than this share of its points lie in the footprint."""
    link_sample: int = 20_000
    """Points whose nearest-neighbour spacing gives the linking distance."""
    link_percentile: float = 90
    """The spacing is this percentile of their nearest-neighbour distances..."""
    link_factor: float = 3.0
    """...and the linking distance (the cluster cells' edge) this many times it..."""
    link_min: float = 0.1
    """...at least this, metres..."""
    link_max: float = 0.3
    """...and at most this, metres."""

    def __post_init__(self) -> None:
        check_param_fields(self)

    def min_face(self, voxel: float) -> float:
        """Fewest points at one offset for a wall (or a building face) on ``voxel`` cubes."""
        return self.min_wall_face * min(1.0, (self.wall_face_voxel / voxel) ** 2)

    @property
    def min_runs(self) -> float:
        """Total length of long runs that may overrule the planes' vertical, metres."""
        return self.min_runs_factor * self.long_run
