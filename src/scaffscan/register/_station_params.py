"""The tunables of station registration: sampling, the coarse search, ICP and the pose graph."""

from __future__ import annotations

from dataclasses import dataclass, fields

from scaffscan._validate import check_positive
from scaffscan.errors import InvalidInputError

__all__ = ["StationParams"]


@dataclass(frozen=True, kw_only=True)
class StationParams:
    """Every threshold of :func:`register_stations`, its default the value it was tuned with.

    Distances in metres, angles in degrees.

    Examples
    --------
    >>> StationParams().fine_voxel
    0.05
    >>> StationParams(min_overlap=0.2).min_overlap
    0.2
    """

    fine_voxel: float = 0.05
    """Each scan is thinned to one point per voxel of this edge (the first point in it, so the
    points stay on the surfaces) for every later step."""
    normal_neighbours: int = 12
    """Neighbours of a thinned point whose covariance gives its normal."""
    max_curvature: float = 0.08
    """Points whose smallest covariance eigenvalue is more than this fraction of the sum (an
    edge, a corner, a thin tube's side seen across) get no normal and are not matched."""
    yaw_bin_deg: float = 0.5
    """Bin of the histogram of horizontal normal directions (modulo 90°) that gives each scan's
    heading relative to the scaffold's axes."""
    max_vertical_normal: float = 0.5
    """Normals with ``|n_z|`` above this (decks, the ground) do not vote on the heading."""
    coarse_radius: float = 25.0
    """The coarse search sees the points within this plan distance of the scanner."""
    coarse_cell: float = 0.15
    """Edge of the plan cells (and of the columns' height cells) of the coarse search."""
    plane_neighbours: int = 16
    """Neighbours (among the points thinned to ``coarse_cell``) that tell whether a point lies on
    a large plane (a wall, the ground, a deck) ..."""
    plane_flatness: float = 0.02
    """... where their smallest covariance eigenvalue is below this fraction of the sum ..."""
    line_spread: float = 0.05
    """... and the middle one is not below this (then they lie along a line: a tube)."""
    column_cap: int = 20
    """A plan cell weighs the number of occupied height cells above it less one (the ground
    alone weighs nothing), capped at this (a wall does not outweigh the uprights)."""
    peaks_per_heading: int = 8
    """Distinct peaks of each heading's plan correlation tried ..."""
    peak_separation: float = 1.0
    """... at least this far apart, metres ..."""
    peak_floor: float = 0.5
    """... and at least this fraction of the pair's best peak."""
    range_cell_deg: float = 0.2
    """Cell of each scan's grid of directions holding its nearest return, degrees ..."""
    free_space_margin: float = 0.1
    """... a point of another scan nearer than that return by more than this, metres ..."""
    free_space_slope: float = 0.01
    """... plus this fraction of its range, lies where the scanner saw through: a conflict."""
    free_space_incidence: float = 0.3
    """Only points whose surface faces the other scanner at least this much (the cosine of the
    angle between the ray and the normal) are tested: at grazing incidence a cell of the grid
    spans metres of range."""
    free_space_range: float = 30.0
    """Only points within this range of the other scanner are tested, metres."""
    max_conflict: float = 0.12
    """Two scans overlap only where at most this fraction of their off-plane points, each in
    the other's view, lies where the other saw through. Among a pair's candidates the one
    with the fewest such points is kept: a scaffold repeats bay after bay and lift after lift,
    but the view through its ends, its stairs and what stands around does not."""
    z_bin: float = 0.05
    """Bin of the height histograms correlated for the vertical offset of a candidate."""
    max_dz: float = 30.0
    """Largest vertical offset between two scanners tried."""
    verify_points: int = 1500
    """Points of the moving scan matched when a candidate is verified by ICP."""
    verify_gates: tuple[float, ...] = (0.5, 0.25, 0.1, 0.05)
    """Matching distance of each verification ICP iteration; the last one also scores it."""
    fine_points: int = 10000
    """Points of each scan matched in every pair of the fine ICP and the pose graph."""
    fine_gates: tuple[float, ...] = (0.05, 0.04, 0.03, 0.025, 0.02, 0.02, 0.02, 0.02)
    """Matching distance of each fine pairwise ICP iteration."""
    graph_gates: tuple[float, ...] = (0.03, 0.02, 0.02, 0.02, 0.02, 0.02)
    """Matching distance of each iteration of the joint refinement over the pose graph."""
    match_reach: float = 0.08
    """A point is matched to its nearest neighbour in the other scan within this distance
    (or the gate, where more), and kept where it lies within the gate of that neighbour's
    tangent plane: sparse far returns still match. About 1.5 ``fine_voxel``."""
    min_normal_dot: float = 0.8
    """Matched points must have normals this parallel (cosine) in the fine steps."""
    overlap_distance: float = 0.02
    """A point overlaps the other scan where it lies within this of the other's surface (see
    ``match_reach``) after the fine fit, normals agreeing."""
    min_overlap: float = 0.1
    """Two scans overlap (an edge of the pose graph) where at least this fraction of one's
    points overlaps the other."""
    max_rmse: float = 0.01
    """... and the point-to-plane RMS residual of their overlap is at most this."""
    max_disagreement: float = 0.1
    """An edge whose transform puts a scanner more than this from where the spanning tree of
    the best overlaps puts it (metres) ..."""
    max_disagreement_deg: float = 0.5
    """... or turns it more than this (degrees) is a wrong fit, left out of the refinement."""
    graph_rounds: int = 3
    """Edges that conflict (``max_conflict``) at the jointly refined poses are dropped and the
    graph solved again, at most this many times."""
    min_matches: int = 50
    """ICP gives up with fewer matched points than this."""
    converged: float = 1e-7
    """A refinement stops early where its largest update (radians or metres) is below this."""
    sample_seed: int = 0
    """Seed of the point samples, so that a registration repeats exactly."""

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            values = value if isinstance(value, tuple) else (value,)
            if not values:
                raise InvalidInputError(f"{f.name} must hold at least one value; got ()")
            for v in values:
                check_positive(v, name=f.name, allow_zero=f.name == "sample_seed")
        for name in ("min_normal_dot", "min_overlap", "max_conflict"):
            if not 0 < getattr(self, name) < 1:
                raise InvalidInputError(f"{name} must be in (0, 1); got {getattr(self, name)!r}")
