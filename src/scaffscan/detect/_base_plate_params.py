"""The tunables of base-plate detection: one frozen, documented object for
:func:`detect_base_plates`."""

from __future__ import annotations

from dataclasses import dataclass

from scaffscan.detect._param_check import check_param_fields

__all__ = ["BasePlateParams"]


@dataclass(frozen=True, kw_only=True)
class BasePlateParams:
    """Thresholds of :func:`scaffscan.detect.detect_base_plates`, one documented field each.

    The plate's size is the standard's (``PLATE_SIZE``), not a threshold; lengths are metres.

    Examples
    --------
    >>> BasePlateParams().ring
    (0.15, 0.3)
    """

    ground_band: float = 0.3
    """The points within this of the ground in height (plus ``max_foot_height`` for the
    stems) are searched, metres."""
    ring: tuple[float, float] = (0.15, 0.3)
    """The annulus around an upright's foot, inner and outer radius in plan, whose points give
    the local ground, metres; its outer radius also bounds the search in plan."""
    min_ring_points: int = 5
    """Fewest points in the annulus: with fewer the ground around the foot was not seen, and
    there is no evidence either way."""
    noise_sigmas: float = 2
    """A plate's or stem's points stand this many noise widths of the local ground above it
    (at least half the plate's thickness)."""
    full_points_factor: float = 4
    """A plate shown by this many times ``min_points`` points or more has full confidence."""

    def __post_init__(self) -> None:
        check_param_fields(self)
