"""The checks' own thresholds: how the rules read the geometry, as opposed to a pack's limits.

A rule pack says what the law allows (a top rail at least 0.95 m high); :class:`CheckParams`
says how a check finds what to measure (which tubes are the rails of a bay side, how much of a
side must have been seen before a rail is called missing). The defaults are the values the
checks have always used.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["CheckParams"]


@dataclass(frozen=True, kw_only=True)
class CheckParams:
    """Geometry tolerances and evidence thresholds of the rule checks (see :func:`check_rules`).

    Lengths are metres, angles degrees, coverages fractions (0..1) of a zone's cells that hold
    points (``Lift.coverage``).

    Examples
    --------
    >>> CheckParams().top_rail_from
    0.7
    >>> CheckParams(min_plumb_length=2.0).min_plumb_length
    2.0
    """

    # ------------------------------------------------------------------ the scene
    shared_corner: float = 0.2
    """Two bays share a side when both its ends lie within this of the other bay's corners in
    plan, m; a shared side is not open (it needs no guardrail)."""
    horizontal_tilt_deg: float = 80.0
    """A guardrail, ledger or transom tilted at least this far from the vertical is level: a
    candidate rail of a bay side, degrees."""
    sheet_offset: float = 0.35
    """A ``sheeting`` component hides a bay side when it runs along it within this plan
    distance (sheets hang a little outside the uprights), m."""
    unmodelled_reach: float = 3.2
    """An upright seen outside every bay (a part of the scaffold not modelled) within this of a
    bay's open side, beyond it in plan, may carry that side's protection or a brace: a rail,
    toe-board or brace not found there is ``not_observed``, not missing, m (the longest system
    bay, 3.07 m, and a margin)."""
    placed_seen: float = 0.8
    """A bay placed where sheeting hid its uprights is judged at a lift only where the scan saw
    at least this fraction of its frame there (netting lets it be seen), fraction."""
    storey_margin: float = 0.1
    """A height belongs to a lift's storey (from the deck below to its own) within this of its
    ends, m (where a brace is counted)."""

    # ------------------------------------------------------------------ along a bay side
    edge_offset: float = 0.15
    """A rail or toe-board serves a bay side when its axis lies within this of the side in plan,
    m."""
    edge_cover: float = 0.5
    """... and covers at least this fraction of the side's length."""
    edge_parallel_deg: float = 15.0
    """... and runs within this angle of the side in plan, degrees."""
    partial_cover: float = 0.05
    """A rail or toe-board covering at least this fraction of a side shows the part of it that is
    there, where none covers ``edge_cover`` (the rest may be hidden)."""
    rail_band: tuple[float, float] = (0.25, 1.5)
    """Heights above the deck (top of the tube) at which a horizontal tube is a rail, metres."""
    top_rail_from: float = 0.7
    """A lone rail at least this high is a top rail, below it a mid rail, metres."""
    rail_merge: float = 0.1
    """Rails of one side whose heights differ by less than this are the same rail seen twice,
    m."""
    toe_board_deck: float = 0.1
    """A toe-board stands on a deck whose level its bottom edge is within this of, m."""

    # ------------------------------------------------------------------ missing or not observed
    rail_evidence: float = 0.8
    """A top or mid rail zone whose cells hold points over at least this fraction shows
    something standing there: at rail height a brace or a stair's stringers cross half a bay's
    side."""
    rail_evidence_ends: float = 0.7
    """... on an open end this much: an end is short (a bay's width, 14 cells of 5 cm, where one
    cell is 7 %), seen edge-on from the front (a rail there holds 15 to 20 points at 0.25
    degrees from 8 m), no brace crosses it, and an end without its rail shows points only at
    its two uprights (two or three cells)."""
    toe_board_evidence: float = 0.5
    """... and a toe-board zone this much: its narrow band holds only the toe-board (and, on
    noisy scans, seldom all of it)."""
    deck_evidence: float = 0.15
    """A deck level this much covered shows a deck: a deck seen from below through the frame (the
    first lift from the ground) shows a fifth to a quarter of its cells; a bay with no deck shows
    almost none."""
    rest_seen: float = 0.5
    """At least this fraction of the part of a bay side that a component does not cover must
    have been seen for the component to be called missing there."""
    deck_seen: float = 0.8
    """A platform's outline is measured only where the scan saw this much of its bay's deck
    level: a deck seen in part gives a lower bound of its width, and a false gap to the wall."""
    run_seen: float = 0.7
    """An oversized bay is claimed only where its outer edge was seen along this much of every
    lift: a bay that spans a hidden upright looks long."""

    # ------------------------------------------------------------------ frame and stairs
    size_tolerance: float = 0.05
    """A bay's length within this of one of the pack's system ``sizes`` is that size, where the
    pack gives no ``tolerance``, m."""
    min_plumb_length: float = 1.0
    """Uprights shorter than this are not checked for plumb: their angle is not measured well,
    m."""
    lean_min_uprights: int = 4
    """The scaffold's common lean is measured only from at least this many checked uprights
    (``min_plumb_length`` long)..."""
    lean_agree_deg: float = 0.75
    """...those within this of their median lean (degrees) lean together..."""
    lean_share: float = 0.6
    """...and they must be at least this share of the checked uprights; the common lean is
    their mean, its tolerance the angle tolerance over the square root of their number (at
    least ``lean_tolerance_min_deg``)."""
    lean_tolerance_min_deg: float = 0.1
    """See ``lean_share``, degrees."""
    corner_reach: float = 0.3
    """An upright that no bay lists stands in the bays with a corner within this of its foot in
    plan, m."""
    brace_margin: float = 0.2
    """A brace counts for the bay whose plan rectangle, grown by this, holds its centre, m."""
    tread_seen: int = 20
    """Points a tread next to an empty one must show for the empty one to count as gone."""

    def evidence(self, zone: str, *, end: bool = False) -> float:
        """The coverage a ``top_rail``, ``mid_rail`` or ``toe_board`` zone must reach to show
        something standing there (``end``: on an open end)."""
        rail = self.rail_evidence_ends if end else self.rail_evidence
        by_zone = {"top_rail": rail, "mid_rail": rail, "toe_board": self.toe_board_evidence}
        return by_zone[zone]
