"""The internal thresholds of compliance checking, in one frozen object.

:class:`ComplianceTolerances` holds what a user tunes (deviation tolerances, matching gates,
the evidence thresholds a verdict is read against); :class:`EvidenceParams` holds how
:func:`check_compliance` anchors the design, samples a component's place and weighs the scan
points there. Its defaults are the values the benchmarks were measured with.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

from scaffscan._validate import check_positive
from scaffscan.errors import InvalidInputError

__all__ = ["EvidenceParams"]


@dataclass(frozen=True, kw_only=True)
class EvidenceParams:
    """How :func:`check_compliance` anchors, samples and weighs evidence (lengths in metres).

    Every field is a number > 0 (``int`` where it counts something); ``behind_tilts_deg`` is a
    tuple of angles. The defaults are the values the benchmarks were measured with.

    Examples
    --------
    >>> EvidenceParams().piece
    0.05
    >>> EvidenceParams(tie=0.002).tie
    0.002
    """

    # ------------------------------------------------------------------ anchoring
    facade_ratio: float = 2.0
    """The uprights' feet give the façade direction (their principal axis) where its variance
    is more than this many times the other's; else the first bay's side does, else x."""
    row_gap: float = 0.2
    """Designed uprights are split into façade lines where their cross-façade positions differ
    by more than this, metres."""
    row_gate: float = 0.25
    """An as-built upright joins the façade line whose median cross-façade position is within
    this of its own, metres."""
    shift_weight: float = 0.1
    """Cost per metre of a pair's own along-façade shift when uprights are paired in order (a
    tenth of a change of shift: the pairing prefers small shifts, but not over the bay's)."""
    max_step: int = 3
    """When uprights are paired in order, a pair's predecessor lies at most this many uprights
    back on either side (at most two left unpaired between two pairs)."""
    upright_tilt_deg: float = 30.0
    """A tube more than this off vertical has no plan position at a height: it is no upright
    to anchor on, degrees."""

    # ------------------------------------------------------------------ deviations and parts
    vertical_deg: float = 45.0
    """A designed tube within this of vertical is measured at its designed foot: an upright's
    position in plan, degrees."""
    part_offset: float = 0.08
    """A spare as-built tube within this of a designed tube's axis (both ends) can be a piece
    of it, metres."""
    part_inside: float = 0.5
    """At least this fraction of a spare tube lies within the designed tube's length for it to
    be a piece of it."""
    part_board_offset: float = 0.1
    """A spare board's centre within this of a designed board's plane (and inside its
    rectangle) makes it a part of it, metres."""
    jack: float = 0.2
    """An as-built upright may run this far below its designed foot (the base jack), metres."""
    upright_bridge: int = 10
    """Gaps of up to this many pieces (0.5 m) are bridged along an upright, where decks and
    toe-boards hide it at every lift."""
    bridge: int = 1
    """Gaps of up to this many pieces are bridged along other tubes (their ends are at joints)
    and along a board's rows and columns."""
    board_row: float = 0.12
    """A row or column of a board's inner cells holding points in this fraction of them shows the
    board going on (a deck seen at a grazing angle from the ground holds a point in 15 to 45 %
    of its cells; where a deck is not, the scan sees through and the cells hold none)."""
    board_edge: float = 0.1
    """Cells this close to a board's sides are left out of its rows and columns (the ledgers and
    transoms under its edges), metres."""

    # ------------------------------------------------------------------ place pieces
    piece: float = 0.05
    """Length of a place piece along a tube, and cell size over a board, metres (also the step
    along a see-through ray, and how near a re-cast ray's hit must be to a piece)."""
    end_clear: float = 0.10
    """Pieces this close to a tube's ends (joints, couplers) are left out, and so are a tube's
    pieces this close to another designed tube's axis (a node inside it), metres."""
    board_inset: float = 0.05
    """A board's pieces keep this far inside its edges, metres."""
    stair_radius: float = 0.12
    """A flight's points lie within this of its footprint, either side, metres."""
    platform_deg: float = 45.0
    """A board whose normal is within this of vertical is a platform (its corners on its top
    face, its slab below them); else a toe-board (its slab a thickness either side), degrees."""
    slab_margin: float = 0.01
    """A board's slab reaches this beyond its half-thickness (a platform) or its thickness (a
    toe-board), metres."""

    # ------------------------------------------------------------------ whose points
    tie: float = 0.005
    """A scan point this much nearer a neighbour's surface than a component's is still as near
    both, metres (a few times the noise of a terrestrial scan)."""
    shared: float = 0.03
    """Place pieces this close to another designed component's pieces are not counted, metres."""
    shared_k: int = 16
    """Nearest pieces looked at per piece to find those within ``shared``."""
    min_own: float = 0.3
    """A place with fewer than this fraction of its pieces its own is ``not_observed``; so is a
    place with less than this fraction in sight of a station (and only a place with at least
    it is judged on its pieces in sight)."""
    around: int = 8
    """Nearest scan points looked at per place piece."""
    beside: float = 0.15
    """Designed components with pieces this close to a place are beside it (and could hide it),
    metres."""
    beside_reach: float = 0.3
    """Their pieces this close to the place show how well the scan saw beside it, metres."""
    min_own_share: float = 0.3
    """A matched tube beside a board needs at least this share of the scan points at its place to
    be its own (nearer its surface than the board's), else it is not confirmed. On
    benchmarks/bench_compliance.py: at most 0.11 where a tube was removed, at least 0.31 on the
    present tubes beside boards (SLAM; 0.39 terrestrial)."""
    min_share_pieces: int = 3
    """The own share is measured only on a place with at least this many pieces holding points."""
    noise_ties: float = 2.0
    """On a noisy scan a point must be nearer a tube than a board by this many times the scan's
    noise, and at least ``tie``, to be decisively the tube's."""
    open_face_step_deg: float = 22.5
    """A tube's surface is sampled this often around its axis for its open face, degrees."""
    open_face_cos: float = 0.5
    """A tube's open face faces the scanners: its normal's cosine with the outward direction in
    plan is at least this (within 60°)."""
    open_face_points: int = 2
    """An open face shows the tube with at least this many scan points at one of its samples."""

    # ------------------------------------------------------------------ surroundings
    column_clear: float = 0.1
    """Surround pieces within this distance of a bay's end columns are left out: the columns and
    the members on them are shared with the neighbour bay and seen from it, metres."""
    bay_margin: float = 0.1
    """A bay's footprint grown by this across the façade holds its surround pieces, and grown by
    this both ways holds the centres of the members that belong to it, metres."""

    # ------------------------------------------------------------------ seen through
    behind: float = 1.5
    """How far behind a place (towards the building) points count as seen through it, metres."""
    behind_start: float = 0.08
    """The rays behind a place start this far from it (clear of the component itself), metres."""
    behind_radius: float = 0.04
    """Scan points within this of a ray behind a place count, metres."""
    behind_tilts_deg: tuple[float, ...] = (0.0, 10.0, 25.0)
    """The rays behind a place rise at these angles (the scanners stand outside and below),
    degrees."""
    scan_margin: float = 0.2
    """The scan is cropped to the design's pieces grown by the rays' reach and this, metres."""
    wall_above: float = 0.5
    """Points more than this above the lowest piece can be the building's wall, metres."""
    wall_near: float = 0.1
    """The wall is looked for from this far beyond the scaffold's last line of pieces, metres."""
    wall_far: float = 0.6
    """The wall is looked for up to this far beyond the scaffold's last line of pieces, metres."""
    wall_ratio: int = 2
    """The building side holds more than this many times the points of the other side; where
    neither does, both sides are looked behind."""

    # ------------------------------------------------------------------ scanner stations
    sight_rays: int = 20000
    """At most about this many rays per component and station are re-cast on the design (a
    coarser grid, weighted, beyond it)."""
    sight_hits: float = 2.0
    """A place piece is in sight of a station whose grid puts at least this many rays on it that
    the scan shows reached it."""
    sight_min_points: int = 50
    """A station with fewer points than this reached nothing (it is passed over where its points
    are checked against the rays), and its angular step is not measured."""
    sight_step_deg: float = 0.1
    """The angular step taken for a station whose step cannot be measured, degrees."""
    min_step_deg: float = 0.005
    """The smallest angular step a measured one is taken as, degrees."""
    step_sample: int = 20000
    """At most this many of a station's ray directions measure its angular step."""
    sight_reach: float = 1.0
    """Rays are cast this far beyond a component's farthest piece and radius, metres."""
    sight_match: float = 0.75
    """A station's point lies in a re-cast ray's direction within this fraction of a step."""
    sight_short: float = 0.03
    """A station's return no nearer than this short of a re-cast ray's hit shows the beam got
    there, metres."""
    sight_sections: int = 16
    """Facets around each tube of the design's mesh the rays are re-cast on."""

    # ------------------------------------------------------------------ scan noise
    noise_window: float = 0.04
    """Scan points this close to an as-built upright's surface measure the scan's noise, metres."""
    noise_sample: int = 500_000
    """At most about this many scan points are looked at to measure the noise."""
    noise_min_length: float = 1.0
    """Only as-built uprights at least this long measure the noise, metres."""
    noise_end_clear: float = 0.2
    """The noise is measured this far clear of an upright's ends, metres."""
    noise_min_points: int = 50
    """With fewer points near the uprights than this the noise reads 0."""

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "behind_tilts_deg":
                if not isinstance(value, tuple) or not value:
                    raise InvalidInputError(
                        f"behind_tilts_deg must be a non-empty tuple of angles; got {value!r}"
                    )
                for v in value:
                    check_positive(v, name=f.name, allow_zero=True)
                continue
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise InvalidInputError(f"{f.name} must be a number; got {value!r}")
            if f.type == "int" and not isinstance(value, int):
                raise InvalidInputError(f"{f.name} must be a whole number; got {value!r}")
            check_positive(value, name=f.name)
