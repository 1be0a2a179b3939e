"""The tunables of stair detection: one frozen, documented object for :func:`detect_stairs`."""

from __future__ import annotations

from dataclasses import dataclass

from scaffscan.detect._param_check import check_param_fields

__all__ = ["StairParams"]


@dataclass(frozen=True, kw_only=True)
class StairParams:
    """Thresholds of :func:`scaffscan.detect.detect_stairs`, one documented field each.

    Lengths are metres; a ``..._share`` is a fraction (of the bay's width, of a going, of a
    count). The defaults are those the benchmarks were measured with.

    Examples
    --------
    >>> StairParams().max_rise
    0.35
    """

    # ---------------------------------------------------------------- the search
    inset: float = 0.03
    """How far inside the bay's upright lines the treads are looked for, metres."""
    level_gap: float = 0.05
    """Heights this close to a level (the ground, a lift) hold no tread, metres."""
    deck_clearance: float = 0.08
    """Points this close in height to a platform found in the bay are its deck's, metres."""
    band: tuple[float, float] = (0.25, 0.75)
    """The middle of the bay across (shares of its width), between the stringers: their noisy
    fragments would pass for treads."""
    min_points: int = 10
    """Fewest points in the bay, and between two levels, to look for a flight."""

    # ---------------------------------------------------------------- the comb
    min_rise: float = 0.09
    """The lowest riser tried, metres..."""
    max_rise: float = 0.35
    """...and the highest, metres."""
    centre_share: float = 0.25
    """A comb's phase more than this share of a riser above a multiple of it is read as a
    tread's centre below the tread's top."""
    window_share: float = 0.35
    """A tread's window is this share of a riser either side of its centre..."""
    max_window: float = 0.08
    """...at most this, metres."""
    min_tread_points: int = 3
    """Fewest points in a window that hold a tread (and that give its extent)."""
    ref_percentile: float = 75
    """A well-seen tread holds this percentile of the windows' counts..."""
    min_share: float = 0.05
    """...and a tread seen holds at least this share of it (hidden ones are few)."""
    min_span: float = 0.4
    """A tread's points span this share of the band across."""
    empty: int = 2
    """A tread window with at most this many points holds nothing (``empty_treads``)."""

    # ---------------------------------------------------------------- the flight's line
    min_going: float = 0.08
    """The treads' line advances at least this per tread, metres."""
    line_tol: float = 0.03
    """A tread lies on the flight's line within this, metres..."""
    line_tol_share: float = 0.3
    """...or this share of a going where more."""
    min_tread_span: float = 0.25
    """The treads span at least this share of a going along the flight (a person or a post
    does not)."""
    going_search: tuple[float, float] = (0.6, 1.4)
    """The goings tried for the treads' edges, as shares of the line's going..."""
    going_step: float = 0.0005
    """...in steps of this, metres."""
    edge_bin: float = 0.03
    """Width of the windows in which the treads' front and back edges gather, metres."""
    edge_separation: float = 0.4
    """The back edges' window lies at least this share of a going from the front edges'."""
    edge_tol: float = 0.03
    """An edge lies on its fitted line within this, metres..."""
    edge_tol_share: float = 0.15
    """...or this share of a going where more."""

    # ---------------------------------------------------------------- across the bay
    tread_reach: float = 0.2
    """A tread's points lie within this of its midpoint along the bay, metres."""
    slab_span: tuple[float, float] = (0.15, 0.85)
    """The stringers are looked for on this part of the flight (shares from foot to head)..."""
    slab_half_height: float = 0.15
    """...within this of the pitch line in height, metres..."""
    slab_step: float = 0.05
    """...in pieces of this share of the flight along it..."""
    n_slab_steps: int = 14
    """...this many of them."""
    column: float = 0.01
    """Width of the columns across the bay the slab's points are binned in, metres."""
    min_stringer_cover: float = 0.5
    """A stringer's column holds points along at least this share of the pieces..."""
    strong_share: float = 0.8
    """...the columns with this share of the best cover are its candidates..."""
    edge_drop: float = 0.5
    """...and its outer face is where the count falls below this share of its peak."""

    # ---------------------------------------------------------------- evidence
    min_flight_points: int = 60
    """A flight is reported only with at least this many points on it: a handful of points
    that fall on a comb (a person's shoulders, a toe-board's edge, clutter) make no stair."""
    min_treads_share: float = 0.5
    """...and with at least this share of its treads made out (and ``min_treads``): a flight
    seen only in part is a place in doubt (``stair_doubts``), not a stair."""

    # ---------------------------------------------------------------- confidence
    min_confidence: float = 0.05
    """The lowest confidence a flight is reported with."""

    def __post_init__(self) -> None:
        check_param_fields(self)
