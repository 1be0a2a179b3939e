"""The tunables of the bird's-eye view: one frozen, documented object for rendering and units."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from scaffscan.errors import InvalidInputError

__all__ = ["BevParams"]


@dataclass(frozen=True, kw_only=True)
class BevParams:
    """Thresholds of :func:`render_bev`, :func:`detect_units` and :func:`classify_units`.

    Lengths are metres; fractions are 0..1. The defaults are those ``benchmarks/bench_bev.py``
    was measured with (tuned on its tuning seeds only).

    Examples
    --------
    >>> BevParams().resolution
    0.05
    >>> BevParams(resolution=0.1).slice_height
    0.15
    """

    # ---------------------------------------------------------------- the raster
    resolution: float = 0.05
    """Pixel size, metres (the study's 640 x 640 images held about 0.05 m a pixel)."""
    slice_height: float = 0.15
    """Height of one slice of the occupancy channel (64 slices a pixel), metres: the channel
    reaches 64 slices above the raster's base height (9.6 m by default)."""
    tile: float = 4.0
    """The raster grows by whole tiles of this size, metres, as a live map grows."""
    max_extent: float = 400.0
    """A raster wider than this, metres, is refused (site-grid coordinates passed as local)."""

    # ---------------------------------------------------------------- units from the image
    upright_min_height: float = 2.0
    """A pixel column is an upright's where its points fill at least this height, metres (a
    person is shorter; a one-lift scaffold's uprights reach 3 m)."""
    upright_fill: float = 0.6
    """...and fill this fraction of the slices between its lowest and highest point."""
    upright_max_size: float = 0.25
    """An upright's blob in plan is at most this wide, metres (a person or a wall is wider)."""
    bay_min: float = 0.5
    """Uprights closer than this, metres, are one line of the grid; a bay is at least this."""
    bay_max: float = 3.2
    """A bay side longer than this, metres, is a gap between two runs, not a bay."""

    # ---------------------------------------------------------------- verdicts
    inset: float = 0.12
    """The deck and stair are judged inside the bay rectangle shrunk by this, metres (clears
    ledgers, guard rails and toe-boards)."""
    deck_below: float = 0.2
    """A lift's deck window starts this far below its level, metres."""
    deck_above: float = 0.15
    """...and ends this far above it, metres."""
    cell: float = 0.25
    """A bay's interior is judged in cells of about this size, metres, and its outline in
    segments of this length: a deck is shown where points cover it from end to end, not where
    half of it is dense."""
    cell_fill: float = 0.3
    """A cell holds a deck (or a stair) where this fraction of its pixels holds points."""
    deck_present: float = 0.9
    """A deck is there where its window covers this fraction of the bay's cells."""
    level_present: float = 0.5
    """A height is one of the site's deck levels where some unit's cells are covered over this
    fraction there (lenient: a level missed would go unjudged)."""
    deck_absent: float = 0.35
    """A deck is missing where its window covers less than this fraction of the cells (the
    intermediate transoms of an empty bay cover a quarter of them); between the two the deck
    is not observed."""
    stair_present: float = 0.5
    """A stair serves a lift where the band below it (clear of both decks) covers this
    fraction of the bay's cells."""
    stair_spread: float = 0.5
    """...and where that many of the band's slices each hold points over 3 % of the bay (a
    flight climbs through them all; a person on the deck below fills a few pixels of each)."""
    close_gaps: int = 1
    """Pixels a point also counts for around its own when shares of a bay are measured (a
    sparse scan's lines leave gaps on a deck that are not holes in it)."""
    frame_seen: float = 0.75
    """The map shows a lift of a bay where this fraction of the segments of the bay's outline
    hold points at the lift's deck window (its ledgers and transoms): without that, a missing
    deck is ``not_observed``."""
    edge: float = 0.1
    """Width of the outline band the frame is looked for in, metres."""
    max_lift_gap: float = 2.6
    """No working level of a scaffold lies further than this above the ground or the level
    below, metres: a larger gap in a unit holds a lift whose deck the map does not show (it is
    looked for at the frame's ledgers; without them it is ``not_observed``)."""
    guard_reach: float = 1.6
    """Uprights rise at most this far above the top working level (its guard rails), metres;
    higher, there is a lift above."""
    same_level: float = 0.3
    """Lift levels closer than this, metres, are one level."""

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            whole = f.type == "int"
            ok = isinstance(v, int) if whole else isinstance(v, int | float)
            if (
                isinstance(v, bool)
                or not ok
                or not math.isfinite(v)
                or v < 0
                or (v == 0 and not whole)
            ):
                kind = "a whole number >= 0" if whole else "a number > 0"
                raise InvalidInputError(f"BevParams.{f.name} must be {kind}; got {v!r}")
