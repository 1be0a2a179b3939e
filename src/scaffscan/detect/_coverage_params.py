"""The tunables of the bays' observation coverage: one frozen, documented object for
:func:`observe_bays`."""

from __future__ import annotations

from dataclasses import dataclass

from scaffscan.detect._param_check import check_param_fields

__all__ = ["CoverageParams"]


@dataclass(frozen=True, kw_only=True)
class CoverageParams:
    """The zones of :func:`scaffscan.detect.observe_bays` (see :data:`ZONES`), one documented
    field each; heights are above the lift's deck level, metres.

    Examples
    --------
    >>> CoverageParams().guardrail_band
    (0.35, 1.2)
    """

    margin: float = 0.3
    """A bay's points are cut from the cloud in its plan box widened by this, metres."""
    shared_corner: float = 0.2
    """An edge across the façade is shared with another bay (not an open end) where both its
    corners lie within this of that bay's corners, metres."""
    frame_band: float = 0.08
    """The frame zones hold the points within this of the deck level, metres..."""
    frame_half_width: float = 0.06
    """...and within this of the edge line in plan, metres."""
    deck_band: float = 0.06
    """The deck zone holds the points within this of the deck level, metres..."""
    deck_inset: float = 0.08
    """...on the bay rectangle shrunk by this, metres."""
    top_rail_band: tuple[float, float] = (0.8, 1.2)
    """Heights of the top-rail zones, metres."""
    mid_rail_band: tuple[float, float] = (0.35, 0.7)
    """Heights of the mid-rail zones, metres."""
    toe_board_band: tuple[float, float] = (0.05, 0.2)
    """Heights of the toe-board zones, metres (above the deck's own points)."""
    rail_half_width: float = 0.08
    """The guardrail, rail and toe-board zones hold the points within this of the edge line in
    plan, metres."""

    def __post_init__(self) -> None:
        check_param_fields(self)

    @property
    def guardrail_band(self) -> tuple[float, float]:
        """Heights of the guardrail zone: from the mid rail's bottom to the top rail's top."""
        return self.mid_rail_band[0], self.top_rail_band[1]

    @property
    def bands(self) -> dict[str, tuple[float, float]]:
        """The rail and toe-board zones by name, in the order they are written."""
        return {
            "top_rail": self.top_rail_band,
            "mid_rail": self.mid_rail_band,
            "toe_board": self.toe_board_band,
        }
