"""The tunables of registration: the alignment's search and ICP, the upright detection's tests.

Every threshold :func:`align_design` and :func:`upright_positions` use beyond their keyword
arguments is a documented field here, its default the value the stage was tuned with.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

from scaffscan._validate import check_positive
from scaffscan.errors import InvalidInputError

__all__ = ["AlignParams", "UprightParams"]


@dataclass(frozen=True, kw_only=True)
class AlignParams:
    """Search, refinement and ranking thresholds of :func:`align_design`.

    The distances of the upright search are in plan; ``inlier_distance`` and the inlier counts
    stay keyword arguments of :func:`align_design`.

    Examples
    --------
    >>> AlignParams().n_refine
    6
    >>> AlignParams(mirror_margin=0.1).mirror_margin
    0.1
    """

    foot_merge: float = 0.05
    """Upright feet closer than this in plan are one upright (drawn or detected in pieces, one
    per lift), metres; the lowest foot is kept."""
    min_uprights: int = 3
    """Uprights the design and the scan each need for a pair search (two give one yaw only)."""
    unit_tolerance: float = 0.1
    """Largest ``|log(ratio / unit ratio)|`` of the design's to the scan's upright spacing for the
    design to seem drawn in that unit (about 10 %)."""
    unit_ratio_high: float = 5.0
    """A spacing ratio explained by a unit at or above this fails at once as ``"units"``: no
    scaffold is 5 times its design."""
    unit_ratio_low: float = 0.2
    """And at or below this (a design 5 times too small)."""
    min_pair_length: float = 0.5
    """Design upright pairs shorter than this give no candidate (their direction is poorly
    known), metres; ignored where no pair is this long."""
    pair_length_tol: float = 2.0
    """A scan pair is matched to a design pair whose length is within this many inlier
    distances (both ends may be off by one)."""
    yaw_bin_deg: float = 0.5
    """Candidates within one bin of this yaw (degrees) ..."""
    shift_bin: float = 0.05
    """... and of this translation (metres, in x and in y) are one candidate."""
    max_candidates: int = 60_000
    """Distinct candidates scored; beyond, a seeded random sample of this many (RANSAC)."""
    sample_seed: int = 0
    """Seed of that random sample, so that an alignment repeats exactly."""
    ranked_per_refined: int = 50
    """The pair search hands on this many best candidates per refined one (``n_refine``)."""
    floor_fraction: float = 0.15
    """Candidates with fewer inliers than the best minus this fraction of its inliers ..."""
    floor_min: int = 2
    """... or minus this many, whichever is more, are not refined."""
    n_prescore: int = 40
    """Clearly distinct candidates kept for the pre-ranking by member agreement."""
    n_refine: int = 6
    """Candidates refined by ICP (the best of the pre-ranking)."""
    prescore_gate: float = 0.1
    """The pre-ranking's agreement: the fraction of the design's coarse samples with an
    as-built sample within this distance, metres."""
    upright_refinements: int = 3
    """Least-squares refits of yaw and shift on the inlier uprights before ICP."""
    design_step: float = 0.05
    """Spacing of the samples along the design's member axes, metres."""
    scan_step: float = 0.025
    """Spacing of the samples on the as-built members, metres (denser: the nearest sample then
    lies across the axis)."""
    gates: tuple[float, ...] = (0.2, 0.2, 0.15, 0.12, 0.1, 0.08, 0.06, 0.05, 0.05, 0.05, 0.05, 0.05)
    """ICP's matching distance, iteration by iteration, metres; the last one also measures the
    member agreement and the members' RMS residual."""
    fine_gate: float = 0.08
    """ICP iterations with a gate above this use every ``coarse_every``-th design sample, metres."""
    coarse_every: int = 4
    """Design sample stride of the coarse ICP iterations and of the pre-ranking."""
    min_matches: int = 6
    """ICP gives up (infinite residual) with fewer matched samples than this."""
    converge_from: int = 7
    """ICP may stop early only from this iteration on (0-based: after the wide gates)."""
    converged: float = 1e-6
    """An ICP update whose largest component (radians or metres) is below this has converged."""
    distinct_shift: float = 0.3
    """Transforms that move a corner of the design's box more than this apart (metres) ..."""
    distinct_deg: float = 2.0
    """... or turn it more than this apart (degrees) are clearly different."""
    agreement_tie: float = 0.01
    """Member agreements within this (a fraction of the samples) are a tie: a clearly
    different fit that ties the best makes the alignment ambiguous."""
    mirror_margin: float = 0.03
    """With as many inliers, the mirrored design is taken only where its member agreement is
    better by more than this (a fraction of the samples)."""

    def __post_init__(self) -> None:
        _check_positive_fields(self, allow_zero=("sample_seed",))


@dataclass(frozen=True, kw_only=True)
class UprightParams:
    """The tube tests of :func:`upright_positions` beyond its keyword arguments.

    Examples
    --------
    >>> UprightParams().fixed_radius_iterations
    15
    """

    min_cluster_points: int = 2
    """DBSCAN ``min_samples`` of the in-slice clustering: two points within ``cluster_eps``
    start a cluster."""
    noise_widths: float = 4.0
    """A cross-section may be wider than a tube's diameter (twice the largest radius) by this
    many ``max_rms``: the noise on both sides."""
    min_roundness: float = 0.15
    """Points whose spread across (the minor standard deviation) is below this fraction of
    their spread along are a straight run (a wall or board face), no tube."""
    fixed_radius_iterations: int = 15
    """Gauss-Newton steps of the centre fit with the radius fixed at the tube's."""
    fixed_radius_converged: float = 1e-7
    """That fit stops where its step is below this, metres."""
    vote_radius: float = 0.015
    """An upright's position is the mean of its slices' centres within this distance of their
    median, metres ..."""
    vote_rms_factor: float = 2.0
    """... or within this many ``max_rms`` where that is more."""

    def __post_init__(self) -> None:
        _check_positive_fields(self)


def _check_positive_fields(
    params: AlignParams | UprightParams, *, allow_zero: tuple[str, ...] = ()
) -> None:
    """Raise ``InvalidInputError`` where a field (or an item of a tuple field) is no finite
    number > 0 (>= 0 for the names in ``allow_zero``), or a tuple field is empty."""
    for f in fields(params):
        value = getattr(params, f.name)
        values = value if isinstance(value, tuple) else (value,)
        if not values:
            raise InvalidInputError(f"{f.name} must hold at least one value; got ()")
        for v in values:
            check_positive(v, name=f.name, allow_zero=f.name in allow_zero)
