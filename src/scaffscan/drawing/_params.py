"""The drawing readers' tunables: one frozen, documented object per reader, every field's
default the value the reader was tuned with (docs/drawings.md).

:class:`DxfParams` holds the DXF reader's tolerances (drawn coordinates, metres);
:class:`RasterParams` the raster reader's thresholds (grey levels, pixels, metres and
degrees, each field saying which). The tube classification both CAD readers share keeps its
thresholds in :mod:`scaffscan.drawing._classify`.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["DxfParams", "RasterParams"]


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


@dataclass(frozen=True)
class RasterParams:
    """The thresholds of :func:`~scaffscan.drawing.read_raster_design`: grey levels (0-255),
    pixels (px), fractions, degrees or metres (in the design, as each field says)."""

    # --- masks: colour sheets -------------------------------------------------------------
    colour_fraction: float = 0.02
    """A sheet is in colour where its colourful pixels (:attr:`saturation`) are more than this
    fraction of its ink pixels (:attr:`ink_below`)."""
    saturation: int = 80
    """Grey levels between a pixel's brightest and darkest channels above which it is
    colourful."""
    ink_below: int = 200
    """Grey level below which a pixel is ink, not paper: its darkest channel (the colour test,
    the sharpness sample) or its grey (the deskew's line fits)."""
    sharp_fraction: float = 0.95
    """Fraction of a colour sheet's ink pixels in a pure palette colour above which its lines
    are taken as drawn (no blur, no JPEG, no rotation blending them): no faded lines sought."""
    palette_tol: int = 24
    """Grey levels in every channel within which a pixel shows a palette colour."""
    blue_floor: int = 25
    """Grey levels of blue over green and red above which a pixel may be tube ink; the least
    tube threshold."""
    blue_line_fraction: float = 0.5
    """The tube threshold: this fraction of the lines' peak blueness (blurred lines stay about
    as thin as drawn)."""
    blue_line_percentile: int = 90
    """The percentile of the blue pixels' blueness taken as the lines' peak."""
    tube_blue: int = 60
    """Grey level of the blue channel above which a blue pixel is tube ink (no dark mix)."""
    platform_excess: tuple[int, int] = (120, 90)
    """Grey levels of red and of green over blue above which a pixel is platform fill."""
    toe_excess: int = 70
    """Grey levels of green over blue and red above which a pixel is toe-board fill."""
    hatch_fraction: float = 0.5
    """A colour board fill's piece covering less than this fraction of its box is a hatch in
    the board's colour (made solid, :attr:`hatch_close`)."""
    hatch_close: int = 9
    """Pixels over which a hatch's lines are closed into one fill (the hatch's pitch and
    more)."""
    outline_weight: float = 2.5
    """A colour board drawn with lines no thicker than this (pixels) is an outline: the paper
    inside it is filled in (its board's colour along at least :attr:`outline_share` of its
    border, at most :attr:`outline_max_area` of the view)."""
    outline_share: float = 0.3
    """See :attr:`outline_weight`."""
    outline_max_area: float = 0.25
    """See :attr:`outline_weight`."""
    outline_toe_width: float = 0.06
    """A piece of paper between a toe-board's and a deck's outlines at most this wide
    (metres) is the toe-board's, a wider one the deck's."""
    stair_excess: tuple[int, int] = (90, 90)
    """Grey levels of red over green and over blue above which a pixel is stair ink."""
    bluer_below: int = 160
    """Grey level of the darkest channel below which a line bluer than both its sides is a
    tube line (white between two red lines is bluer than they are)."""
    base_grey: tuple[int, int, int] = (30, 190, 70)
    """A base plate's grey: saturation below the first, brightest channel below the second,
    darkest channel above the third (grey levels)."""
    black_below: tuple[int, int] = (150, 60)
    """Black ink: brightest channel below the first, saturation below the second."""
    # --- masks: monochrome sheets ---------------------------------------------------------
    mono_ink_below: int = 170
    """Grey level below which a sharp monochrome sheet's pixel is ink."""
    hatch_pitch: int = 8
    """Pixels along a row between a hatch's parallel diagonals (the renderer's pitch)."""
    dash_size: tuple[int, int] = (12, 30)
    """A piece of line at most this long (px) and this large (px²) on its own is a
    stringer's dash."""
    # --- text and dimensions --------------------------------------------------------------
    text_height: tuple[int, int] = (16, 70)
    """The height range (px) of a line of text's blob."""
    text_aspect: float = 1.4
    """A line of text is at least this many times as long as it is high."""
    text_max_length: int = 900
    """Pixels beyond which a blob is no line of text."""
    dimension_min_px: int = 20
    """A dimension's extension lines lie at least this far apart (px)."""
    dimension_agreement: float = 0.02
    """A dimension's mm per pixel within this fraction of the median agrees with the others."""
    title_agreement: float = 0.01
    """The title block's stated scale within this fraction of the dimensions' is confirmed."""
    caption_distance: int = 400
    """A caption lies at most this far (px) from its view's box: under it, above it or
    beside it."""
    caption_under_bonus: int = 30
    """Pixels taken off a caption's distance to the view it lies under (the usual place):
    a caption halfway between two views is the one's above it."""
    # --- views ------------------------------------------------------------------------------
    view_pad: int = 6
    """Pixels of margin a view's crop keeps round its drawing."""
    view_join_px: int = 31
    """Drawing pixels this close (px, a square kernel) are one view."""
    view_min_px: int = 80
    """A view is at least this wide and high (px)."""
    view_min_ink: int = 300
    """A view has at least this many drawing pixels."""
    dimension_band: float = 0.6
    """A region with at least this fraction of its ink in a 5 px band is a dimension, no
    view."""
    chain_band: float = 0.7
    """A region with at least this fraction of its ink in three 5 px bands is a chain of
    dimensions (an overall one under it), no view."""
    mono_view_min_px: int = 120
    """On a monochrome sheet, a connected black piece this wide and high (px) is drawing."""
    frame_band: int = 8
    """Pixels from its box's edges within which a border's or a title block's outline lies."""
    frame_fraction: float = 0.9
    """A monochrome piece with at least this fraction of its ink in its box's edge band
    (:attr:`frame_band`) is a frame, no drawing."""
    mono_platform_length: float = 0.4
    """On a monochrome sheet, a solid fill this long (metres) and not stacked (treads) is a
    platform seen on edge."""
    align_tol: float = 0.03
    """Views are aligned on their shared centrelines within this (metres)."""
    align_reach: float = 0.25
    """The plan's x is first shifted by up to this (metres) onto the front view's uprights
    (where its own origin lies off: no base plate fill in plan)."""
    fill_cover: float = 0.8
    """A gap between collinear segments is bridged where a fill lies along this fraction of
    it."""
    bridge_reach: float = 0.5
    """On a blurred monochrome sheet, a horizontal tube's end reaches an upright line this
    close (metres)."""
    filled_weight: float = 0.6
    """Tubes are drawn as filled bars where their ink's line weight is at least this fraction
    of a tube's drawn width."""
    paired_ink: float = 0.3
    """Tubes are drawn as single centre lines where less than this fraction of their ink has
    ink a tube's width across it (outlines: nearly all)."""
    # --- lines ------------------------------------------------------------------------------
    skew_max_deg: float = 3.0
    """Lines within this of the image axes (degrees) give the deskew angle."""
    axis_snap_deg: float = 1.5
    """Angle (degrees) within which a deskewed view's line is drawn along its axes: an
    upright's, a ledger's or a guardrail's edge. Past the 1° within which
    :attr:`axis_deg` reads a segment as axis-parallel: a horizontal edge refitted from a Hough
    seed through the ticks where stringers cross it settled 1.03° off and paired with nothing
    (5x3 seed 8 colour PNG: the top deck's transom edge in the side view, seven transoms
    lost); no member leans that little (a brace or raker within 5° of an axis is none)."""
    same_line_deg: float = 0.8
    """Hough segments (and refitted lines) within this (degrees) and 2 px are one line."""
    edge_parallel_deg: float = 0.6
    """Lines within this (degrees) of each other may be a tube's two edges."""
    edge_spacing: tuple[float, float] = (0.75, 1.25)
    """Two lines are a tube's edges where they lie this many tube widths apart."""
    axis_deg: float = 1.0
    """A segment within this (degrees) of a view axis is horizontal or vertical."""
    stringer_width: float = 0.04
    """A stair stringer's drawn width (metres): its two edge lines' spacing."""
    view_tol_px: int = 3
    """A view's tolerance (px): segments this close are one lane, positions one node."""
    merge_gap: float = 0.5
    """Collinear segments this close (metres) along their line are one."""
    min_tube_gap: float = 0.6
    """Two tubes never lie side by side closer than this fraction of a tube's diameter."""
    # --- 3D -------------------------------------------------------------------------------
    ring_min: float = 0.55
    """Diagonal-to-axis ink ratio above which a tube is seen end on
    (:func:`~scaffscan.drawing._raster_tubes.ring_ratio`)."""
    ring_closed: float = 0.65
    """On a blurred monochrome sheet, the darkness a ring keeps all the way round, as a
    fraction of its tube lines' (:func:`~scaffscan.drawing._raster_tubes.ring_closure`)."""
    upright_overlap: float = 0.3
    """A front and a side vertical are one upright where they share this height (metres)."""
    member_overlap: float = 0.1
    """Two views' horizontals are one member where they share this length (metres)."""
    edge_cover: float = 0.8
    """A tube seen along its length shows both edges along this fraction of it."""
    min_lean_deg: float = 5.0
    """A brace or raker leans at least this (degrees) off both axes."""
    node_tol: float = 0.03
    """A brace's line passes within this (metres) of its nodes; a base plate's centre lies
    within it of its upright."""
    lift_rise: float = 1.2
    """Where the views cannot show which face a member lies on (filled bars), a level this
    far (metres) or more above the frame level below is a frame level too."""
    top_rail_height: float = 0.75
    """A guardrail more than this (metres) above the deck below is the top rail."""
    base_plate_size: tuple[float, float] = (0.04, 0.6)
    """A base plate's sides lie between these (metres)."""
    min_board_length: float = 0.1
    """A platform's or toe-board's fill is at least this long (metres)."""
    board_share: float = 0.5
    """A fill matches another view's where they share more than this fraction of its length."""
    tread_alike: float = 0.3
    """Treads are alike: width and height within this fraction of the median."""
