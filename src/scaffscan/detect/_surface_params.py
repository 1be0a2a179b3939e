"""The tunables of surface masking: one frozen, documented object for :func:`mask_surfaces`."""

from __future__ import annotations

from dataclasses import dataclass

from scaffscan.detect._param_check import check_param_fields

__all__ = ["SurfaceParams"]


@dataclass(frozen=True, kw_only=True)
class SurfaceParams:
    """Thresholds of :func:`scaffscan.detect.mask_surfaces`, one documented field each.

    The cell size and the smallest surface stay arguments of ``mask_surfaces``; lengths are
    metres.

    Examples
    --------
    >>> SurfaceParams().max_nz
    0.3
    """

    min_cell_points: int = 12
    """Fewest points of a planar cell (and of a cloud worth searching)."""
    flat: float = 0.4
    """A planar cell's smallest spread is at most this fraction of its middle one..."""
    spread: float = 0.035
    """...and its middle spread (standard deviation) is at least this, metres: more than a
    tube's cross-section (48 mm wide: at most about 17 mm, plus noise) shows."""
    max_nz: float = 0.3
    """A vertical surface's normal (a cell's and the whole surface's) has at most this vertical
    component."""
    coplanar_cos: float = 0.9
    """Neighbouring planar cells join where their normals' dot product exceeds this..."""
    coplanar_offset: float = 0.25
    """...and one's mean lies within this fraction of a cell of the other's plane."""
    fill: float = 0.5
    """A surface's cells cover at least this fraction of the rectangle its extent spans: a
    sheet is solid, two stair stringers crossing in one plane are not."""
    band_cells: int = 4
    """Fewest coplanar planar cells worth a plane..."""
    band_width: float = 0.3
    """...and the smallest extent of their points both ways in the plane, metres (a toe-board
    is 0.15 m tall). A group smaller than the smallest surface still counts (debris netting:
    the bands between the rails and ledgers seen through it); the connected piece of the plane
    it grows into must be a surface."""
    tol_sigmas: float = 2.5
    """Points within this many rms of a surface's plane are on it..."""
    min_tol: float = 0.01
    """...or within this, metres, where more."""
    sheet_reach: float = 0.6
    """A surface is the scaffold's sheeting (reported as a ``sheeting`` component) where it
    passes within this plan distance of a member with a tube role, metres; others (a cabin, a
    hoarding across the site) are only masked."""
    sheet_min_height: float = 1.0
    """...and stands at least this tall, metres (a stack of boards' side is no sheeting)..."""
    sheet_above: float = 1.0
    """...and, off the outer face, reaches no more than this above the uprights' highest end,
    metres: sheeting hangs on the scaffold (up to a little above its top rails); a surface on
    the wall side or across an end standing higher is a building's face (one the wall mask
    did not take: a face at an angle to the levelled frame's), only masked."""

    def __post_init__(self) -> None:
        check_param_fields(self)
