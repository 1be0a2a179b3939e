"""The tunables of toe-board detection: one frozen, documented object for
:func:`detect_toe_boards`."""

from __future__ import annotations

from dataclasses import dataclass

from scaffscan.detect._param_check import check_param_fields

__all__ = ["ToeBoardParams"]


@dataclass(frozen=True, kw_only=True)
class ToeBoardParams:
    """Thresholds of :func:`scaffscan.detect.detect_toe_boards`, one documented field each.

    The search reach, the heights, the coverage and point counts a caller sets per scan stay
    arguments of ``detect_toe_boards``; these are the inner thresholds. Lengths are metres,
    heights are above the deck.

    Examples
    --------
    >>> ToeBoardParams().post_window
    (0.2, 0.42)
    """

    # ---------------------------------------------------------------- the search
    box_margin: float = 0.05
    """A deck's points are cut from the cloud in its box widened by the reach and this."""
    min_clearance: float = 0.01
    """A board's points start this far above the deck, metres (the deck's own points lie
    below)."""
    end_reach: float = 0.12
    """How far from a deck's corner, along its edge, a board's points and the upright at a
    board's end are looked for, metres."""
    post_window: tuple[float, float] = (0.20, 0.42)
    """Heights above the deck where only the uprights stand on a deck's edge (over the
    toe-board, under the mid rail), metres."""

    # ---------------------------------------------------------------- the faces
    face_bin: float = 0.005
    """Bin of the histogram of the points' offsets from the edge, metres."""
    face_window: float = 0.04
    """The widest band of a face: its first points lie within this of the histogram's peak,
    and its tolerance is at most this, metres."""
    tol_sigmas: float = 2.5
    """A face's tolerance is this many noise widths of its points..."""
    min_tol: float = 0.008
    """...at least this, metres."""
    min_face_gap: float = 0.015
    """A second face lies at least this (and ``face_gap_tols`` tolerances) from the first,
    metres..."""
    face_gap_tols: float = 2
    """See ``min_face_gap``."""
    max_face_gap: float = 0.06
    """...and at most this, metres (a board is 2 to 5 cm thick)."""
    min_face_points: int = 10
    """Fewest points on a second face..."""
    min_face_share: float = 0.1
    """...and at least this share of the first face's..."""
    min_face_coverage: float = 0.3
    """...covering at least this share of the edge's 5 cm columns."""
    inner_face_share: float = 0.5
    """A face seen alone more than this share of ``nominal_thickness`` inside the edge is the
    board's inner face: the outer one is put a nominal thickness out."""

    # ---------------------------------------------------------------- the band
    mid_span: tuple[float, float] = (0.1, 0.9)
    """The board's middle along the edge, as shares of its length: clear of the uprights at
    the ends."""
    min_mid_points: int = 8
    """Fewest points in the middle (or half ``min_points`` where more)."""
    height_bin: float = 0.01
    """Bin of the height profile whose main band is the board, metres."""
    band_share: float = 0.05
    """A height bin is occupied where it holds more than this share of the fullest one."""
    max_band_hole: int = 5
    """Empty height bins within a band (scan lines leave holes)."""
    bare_foot: float = 0.03
    """On a lift with no deck found, a board's points reach down to within this of the lift's
    level (its ledgers' tops), metres: nothing hides its foot, and a band higher up is only part
    of a board, whose height would be read short."""
    stands_clear: float = 0.06
    """A board whose lowest point is this far over the deck stands clear of it (the ledger under
    the edge hides a board's bottom few centimetres from a scanner below), metres."""
    min_length: float = 0.1
    """The shortest board, metres."""
    cover_bin: float = 0.05
    """Column along the edge of the coverage a board must reach, metres."""

    # ---------------------------------------------------------------- the top (SLAM rings)
    min_ring_points: int = 50
    """Fewest points for a board's top to be read from the bands a SLAM scanner's rings
    leave on it."""
    ring_bin: float = 0.005
    """Bin of the height profile of those bands, metres."""
    ring_share: float = 0.1
    """A ring bin is occupied where it holds this share of the fullest one."""
    min_rings: int = 3
    """Fewest bands for the rings to be read as regular."""
    ring_regularity: float = 0.35
    """The bands are regular where their spacing varies by at most this share of its median."""

    # ---------------------------------------------------------------- the ends
    past_corner: float = 0.05
    """Without an upright seen, a board ends no further than this past the deck's corner,
    metres (the next bay's board runs on in line)."""
    inline: float = 0.06
    """An upright's points lie within this of the board's outer face, in line with it,
    metres..."""
    min_post_points: int = 5
    """...and at least this many show it."""

    # ---------------------------------------------------------------- one board, once
    same_board_offset: float = 0.05
    """Two boards' bottom edges are the same board within this, across and in height,
    metres..."""
    same_board_overlap: float = 0.5
    """...over at least this share of the shorter."""

    # ---------------------------------------------------------------- confidence
    full_points: float = 100.0
    """A board with this many points or more has full point-count confidence."""
    min_confidence: float = 0.05
    """The lowest confidence a board is reported with."""

    # ---------------------------------------------------------------- station blind spots
    blind_half_angle_deg: float = 30.0
    """The cone below a scanner's head in which it sees nothing, half-angle from the vertical,
    degrees (as :attr:`PlatformParams.blind_half_angle_deg`)."""
    blind_margin: float = 0.1
    """A station's blind disc reaches this much past the cone, metres."""
    station_head: tuple[float, float] = (0.8, 2.5)
    """A station stands on a deck where its head lies this far above the deck's top, metres."""
    min_seen_share: float = 0.5
    """Where part of an edge lies in a blind spot, the board's points still cover at least
    this share of the whole edge (and ``min_coverage`` of the part seen): a board is not made
    of its hidden part."""

    def __post_init__(self) -> None:
        check_param_fields(self)
