"""The tunables of deck detection: one frozen, documented object for :func:`detect_platforms`."""

from __future__ import annotations

from dataclasses import dataclass

from scaffscan.detect._param_check import check_param_fields

__all__ = ["PlatformParams"]


@dataclass(frozen=True, kw_only=True)
class PlatformParams:
    """Thresholds of :func:`scaffscan.detect.detect_platforms` and :func:`deck_coverage`.

    The options a caller sets per scan (``max_tilt_deg``, ``distance_threshold``, the smallest
    platform) stay arguments of those functions; these are the inner thresholds, one documented
    field each. Lengths are metres, angles degrees (``_deg``); the defaults are those the
    benchmarks were measured with.

    Examples
    --------
    >>> PlatformParams().same_deck
    0.1
    >>> PlatformParams(inset=(0.02, 0.04)).inset
    (0.02, 0.04)
    """

    # ---------------------------------------------------------------- search cells
    inset: tuple[float, float] = (0.015, 0.03)
    """How far inside the bay's upright lines the deck search starts, along and across the bay,
    metres (clears the tops of the transoms, flush with the deck, and of the ledgers); also the
    rectangle a bay deck's coverage is measured on."""
    above: float = 0.08
    """The search window of a lift reaches this far above its level, metres."""
    below: float = 0.12
    """...and this far below it, metres, plus the drop of a deck tilted by ``max_tilt_deg``
    across the bay."""
    point_tilt_margin_deg: float = 10.0
    """A candidate point's normal may lean this much further than ``max_tilt_deg`` from the
    vertical, degrees (normals of a noisy deck scatter)."""
    normal_neighbours: int = 10
    """Neighbours of the PCA normals estimated where none are given."""
    same_deck: float = 0.1
    """Decks of one bay whose centres are closer in height than this are one deck, metres."""

    # ---------------------------------------------------------------- the plane (MSAC)
    tight_threshold: float = 0.012
    """Inlier distance of the first, tight plane fit (one face of the planks), metres; the
    caller's ``distance_threshold`` where smaller."""
    msac_sample: int = 2500
    """Points MSAC scores its hypotheses on (a random subset of larger cells)."""
    msac_trials: int = 300
    """Plane hypotheses (random point triples) MSAC draws."""
    msac_refits: int = 3
    """Least-squares refits of the best hypothesis on its inliers."""
    flat_tilt_deg: float = 2.0
    """A plane tilted by more than this, degrees, must be tilted in both halves of its inliers;
    otherwise the best plane within this of horizontal is taken (see ``_msac``)."""
    min_half_points: int = 10
    """Fewest inliers in each half of a tilted plane for the tilt to hold."""
    min_half_spread: float = 0.05
    """Each half's second principal spread (per square root of its points) must reach this,
    metres; below it the half is a line (a tube's top), no plane."""
    half_angle_deg: float = 2.0
    """Each half's own normal lies within this (degrees), or ``half_angle_share`` of the tilt
    if larger, of the plane's normal."""
    half_angle_share: float = 0.3
    """See ``half_angle_deg``: the share of the plane's tilt a half's normal may differ by."""
    noise_band: float = 3
    """The noise of a fit is measured on the points within this many inlier distances of it."""
    wide_share: float = 0.5
    """A tight fit whose noise exceeds this share of its inlier distance is fitted again with
    a wider one (``wide_sigmas`` noise widths, at most ``distance_threshold``)."""
    wide_sigmas: float = 3
    """See ``wide_share``: the widened inlier distance in noise widths (sigma)."""
    inlier_sigmas: float = 2.5
    """A point lies on a face within this many noise widths (sigma) of it..."""
    min_inlier: float = 0.006
    """...but never less than this, metres (and never more than ``distance_threshold``)."""

    # ---------------------------------------------------------------- the second face
    face_align_deg: float = 20.0
    """Points whose normal is within this (degrees) of the plane's may make a second face."""
    face_window: float = 0.11
    """A second face is looked for within this of the first, metres (a plank is 1.5 to 10 cm
    thick)."""
    face_bin: float = 0.005
    """Bin of the histogram of offsets from the first face, metres."""
    min_face_gap: float = 0.015
    """A second face lies at least this far from the first, metres, and at least
    ``face_gap_tols`` inlier distances and ``face_gap_sigmas`` noise widths."""
    face_gap_tols: float = 2.0
    """See ``min_face_gap``."""
    face_gap_sigmas: float = 4.0
    """See ``min_face_gap``."""
    min_face_points: int = 15
    """Fewest points on a second face..."""
    min_face_share: float = 0.01
    """...and at least this share of the first face's."""
    min_face_spread: float = 0.2
    """A second face spreads over the deck: at least this (metres) along both of its axes
    between its 5th and 95th percentiles, or ``face_spread_share`` of the first face's; a strip
    (the top of a ledger beside the deck) does not."""
    face_spread_share: float = 0.4
    """See ``min_face_spread``."""

    underside_share: float = 0.5
    """A deck seen by one face only is its underside where the lift's level lies more than this
    share of the thickness above that face."""

    # ---------------------------------------------------------------- outline and coverage
    run_bin: float = 0.025
    """Bin of the row and column profiles that keep the deck's main run, metres."""
    max_hole: float = 0.25
    """A deck found without bays keeps the run of occupied bins with holes up to this, metres;
    with bays every run holding ``min_run_share`` of the points is kept (holes this size part
    the runs)."""
    max_hole_bay: float = float("inf")
    """The largest hole within a bay's deck, metres; infinite: every run holding
    ``min_run_share`` of the points (isolated strays are dropped, shadows inside a deck are
    not)."""
    min_run_share: float = 0.05
    """See ``max_hole_bay``: the share of the points a kept run holds."""
    cover_bin: float = 0.10
    """Cell of the coverage grid, metres: a cell counts as covered where it or one of its eight
    neighbours holds a point (a sparse but complete scan covers a deck; a tube's top does not)."""

    # ---------------------------------------------------------------- planks and gaps
    gap_max_sigma: float = 0.008
    """Gaps between planks are looked for only where the face's noise is below this, metres."""
    plank_bin: float = 0.002
    """Bin of the point profile across the planks, metres."""
    min_bin_points: float = 4.0
    """Gaps are looked for only where the profile holds this many points per bin on average."""
    min_gap_bins: int = 2
    """A gap spans at least this many empty bins."""
    gap_edge: float = 0.05
    """A gap lies at least this far inside the deck's edges, metres."""
    max_gap: float = 0.3
    """A gap is at most this wide, metres (wider is a missing plank's place, not a gap)."""
    rim_bins: int = 5
    """The bins on each side of a gap that must be well sampled..."""
    rim_share: float = 0.5
    """...at least this share of the typical bin's count: a ragged edge of sparse sampling is
    no gap."""

    # ---------------------------------------------------------------- decks without bays
    level_bin: float = 0.1
    """Bin of the Z histogram that gives the candidate deck levels, metres."""
    busy_factor: float = 3.0
    """A level bin holds a deck where it has this many times the median bin's points (and at
    least ``min_points``)."""
    level_margin: float = 0.05
    """A level's slab reaches this far past its bins, metres."""
    cluster_eps: float = 0.1
    """DBSCAN's linking distance in plan that separates the decks of one level, metres."""
    cluster_min_samples: int = 5
    """DBSCAN's core-point neighbour count."""
    free_min_coverage: float = 0.75
    """Without a bay to bound it a deck must cover this share of its own rectangle (the tops
    of a bay's guardrails make an L that covers half of it)."""

    # ---------------------------------------------------------------- station blind spots
    blind_half_angle_deg: float = 30.0
    """The cone below a scanner's head in which it sees nothing, half-angle from the vertical,
    degrees (a 300° vertical field of view, as the FARO Focus and the Leica RTC360 have)."""
    blind_margin: float = 0.1
    """A station's blind disc on its deck reaches this much past the cone, metres (the tripod's
    legs, the beam's width, the spacing of the first returns at the rim)."""
    station_head: tuple[float, float] = (0.8, 2.5)
    """A station stands on a lift's deck where its head lies this far above the lift's level,
    metres (a tripod's head is 1.2 to 1.8 m up)."""
    station_inset: float = 0.25
    """A station is evidence of the deck of the bay it stands in only where its head lies this
    far inside the bay's upright lines along the bay, metres (a tripod astride a transom stands
    on two decks, or on one beside a stair bay)..."""
    station_min_points: int = 10
    """...and where at least this many points lie on the lift's level in the bay (never a deck
    from nothing)."""

    # ---------------------------------------------------------------- confidence
    full_coverage: float = 0.6
    """A platform covering this share of its bay's deck or more has full coverage confidence."""
    full_points: float = 200.0
    """A platform with this many points or more has full point-count confidence."""
    min_confidence: float = 0.05
    """The lowest confidence a platform is reported with."""

    def __post_init__(self) -> None:
        check_param_fields(self)
