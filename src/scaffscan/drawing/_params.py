"""The drawing readers' tunables: one frozen, documented object per reader, every field's
default the value the reader was tuned with (docs/drawings.md).

:class:`DxfParams` holds the DXF reader's tolerances (drawn coordinates, metres);
:class:`RasterParams` the raster reader's thresholds (grey levels, pixels, metres and
degrees, each field saying which). The tube classification both CAD readers share keeps its
thresholds in :mod:`scaffscan.drawing._classify`.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["DxfParams"]


@dataclass(frozen=True)
class DxfParams:
    """The tolerances of :func:`~scaffscan.drawing.read_dxf_design`, metres at full size
    unless stated."""

    match_tol: float = 0.003
    """Two drawn coordinates this close are the same: views' shared coordinates, a line's
    ends against its partner edge's, a projection against a drawn line."""
    point_length: float = 0.02
    """A projection shorter than this is a point (a tube seen end on)."""
    view_gap: float = 0.6
    """Empty space wider than this between drawn entities separates two views."""
    min_view_entities: int = 3
    """A group of fewer geometry entities than this is no view (a stray line, a symbol)."""
    caption_reach: float = 1.0
    """A caption names a view whose horizontal extent, widened by this on each side, holds its
    insertion point."""
    caption_rise: float = 0.01
    """A caption lies below its view: its insertion point at most this above the view's
    bottom edge."""
    layout_tol: float = 0.05
    """Two views with extents this close along their shared axis are aligned (plan above front,
    side right of it) when no caption names them."""
    edge_spacing: tuple[float, float] = (0.035, 0.065)
    """The distances between two parallel lines with the same extent that are a tube's two
    edges (tube diameters 35-65 mm)."""
    edge_angle_deg: float = 0.5
    """Lines within this of each other's direction (degrees) are compared as edge pairs."""
    paired_fraction: float = 0.8
    """Tube lines are read as edge pairs where at least this fraction of them pairs up; else
    as centrelines."""
    min_piece: float = 0.3
    """A horizontal line is cut where an upright's line crosses it at least this far inside its
    ends (no shorter piece is cut off)."""
    crossing_deg: float = 1.0
    """Lines within this of the view's axes (degrees) are horizontal or vertical when lines
    are cut at crossings."""
    node_tol: float = 0.01
    """A member's end this close (in plan) to an upright's foot position is at its node."""
    grid_tol: float = 0.02
    """Upright feet this close are one grid line; a guardrail this close to the outer line or
    an end column is on it."""
    fit_margin: float = 1e-4
    """Of two candidates from one drawn line, the one fitting the third view better by more
    than this wins."""
    repeat_tol: float = 1e-4
    """3D segments with both ends this close (in either order) are one."""
    stair_min_extent: float = 0.1
    """A stair pitch line rises and runs, and a stair footprint spans, at least this."""
    flight_rise: float = 0.05
    """A 3DFACE on layer STAIR rising more than this is a flight; else a tread."""
    unit_scale_snap: float = 0.002
    """A dimension scale within this fraction of 1 is 1 (a drawing at full size)."""
    dimension_abs: float = 0.001
    """A dimension disagrees with its definition points where the two differ by more than
    this or :attr:`dimension_rel` of the value, whichever is larger."""
    dimension_rel: float = 0.002
    """See :attr:`dimension_abs`: the fraction of the dimension's value."""
    vertical_cos: float = 0.996
    """The tubes whose direction's vertical component is above this fraction of their length
    are the uprights whose middle is the grid's centre (toe-boards face away from it)."""
