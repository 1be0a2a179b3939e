"""The tunables of role assignment: every threshold :func:`assign_roles` does not take itself.

:func:`assign_roles` takes the caller's options (tilts, ground, tolerances of the grid, rail
heights, coverage) as keyword arguments; the thresholds below are the ones that were written into
its body. They live in one frozen object, :class:`RoleParams`, passed down to every step.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from scaffscan._validate import check_positive, check_range
from scaffscan.errors import InvalidInputError

__all__ = ["RoleParams"]

_COUNTS = ("frame_min_uprights",)
_SHARES = ("node_margin_share", "reference_share", "part_share")
_ANGLES = (
    "frame_refine_deg",
    "along_deg",
    "upright_piece_deg",
    "skew_deg",
    "level_piece_deg",
    "merge_deg",
)


@dataclass(frozen=True, kw_only=True)
class RoleParams:
    """Thresholds of :func:`assign_roles` and :func:`facade_frame`; the defaults are the tuned ones.

    Lengths in metres, angles in degrees, shares as fractions in (0, 1]. Each field's docstring
    says what it decides.

    Examples
    --------
    >>> RoleParams().line_gap
    0.3
    >>> RoleParams(noisy_rms=0.01).noisy_rms
    0.01
    """

    # --- the façade frame (facade_frame)
    frame_min_uprights: int = 3
    """Uprights needed before their plan positions' principal axis may give the façade
    direction, count (fewer: the horizontals' mean direction is used)."""
    frame_elongation: float = 2.0
    """The uprights' plan spread must be this many times longer one way than the other (ratio
    of singular values) for its principal axis to be the façade direction."""
    frame_refine_deg: float = 15.0
    """Horizontals within this angle of the first guess or square to it refine the façade
    direction, degrees (a brace seen flat or a stray fit further off does not)."""

    # --- the grid of upright lines and columns
    line_gap: float = 0.3
    """Column bases closer than this across (lines) or along (columns) the façade are on one
    upright line or column, metres."""
    foot_on_ground: float = 0.5
    """A column's base is its lowest tube's own low end where that lies within this height of the
    ground (a tilted upright leans about its foot), else the axis extended to the ground, metres."""
    along_deg: float = 20.0
    """A horizontal within this plan angle of the façade direction runs along it (ledgers,
    guardrails), or of the across direction runs across it (transoms, end rails), degrees."""

    # --- an upright seen in pieces
    upright_piece_deg: float = 5.0
    """Vertical pieces of one column within this angle of the group's longest piece may be one
    standard, degrees."""
    upright_piece_offset: float = 0.05
    """Both ends of such a piece lie within this distance of the longest piece's axis, metres."""
    upright_piece_gap: float = 1.0
    """Such a piece overlaps the group along its axis or is at most this far from it, metres."""

    # --- levels of horizontals
    shadow_gap: float = 0.35
    """A level closer than this to one with more tube length on the grid is its shadow (a deck
    edge or a toe-board fitted as a tube), not a level of its own, metres."""

    # --- per-bay members
    node_margin: float = 0.1
    """Along a bay, this much next to each upright does not count as showing the member (a
    member fitted a little past its node shows nothing in the next bay), metres ..."""
    node_margin_share: float = 0.2
    """... but at most this share of the bay's span (a short bay keeps a middle to look at)."""
    coverage_bin: float = 0.05
    """Bin width along a member over which points count its coverage, metres."""
    reference_share: float = 0.5
    """Tubes whose overlap with a bay is at least this share of the largest one show most of it:
    among them the one nearest the grid line and level is the member's reference tube."""
    part_share: float = 0.2
    """A tube overlapping this share of a bay's span may be the member's reference instead, when
    it is more than ``beside`` nearer the grid line and level (a ledger seen in part below a
    toe-board's edge that shows all of the bay)."""
    beside: float = 0.035
    """A level tube whose middle lies further than this from the reference tube's axis is beside
    the member, not part of it; and the distance by which a part-showing tube must be nearer the
    line to be the reference, metres."""
    skew_deg: float = 2.0
    """A member whose reference tube turns off its grid line in plan by more than this has its
    ends put on the line, degrees."""
    noisy_rms: float = 0.006
    """A reference tube with a residual above this is a noisy fit (a mobile scan's strip lies
    centimetres off the axis, towards the scanner): its member's ends go on the grid line,
    metres."""

    # --- inclined tubes
    brace_deck_drop: float = 0.05
    """A brace belongs to the lowest deck its middle lies at most this far above, metres (the
    deck whose frame it braces)."""
    level_piece_length: float = 1.0
    """An inclined tube shorter than this may be a piece of a level member, and a level member's
    line runs this far past its ends to catch such pieces, metres."""
    level_piece_deg: float = 20.0
    """Such a piece climbs at most this steeply, degrees (a brace and its pieces climb at 30° to
    60°)."""
    level_piece_offset: float = 0.06
    """Such a piece has its middle within this distance of a level tube's axis line, metres."""
    merge_deg: float = 5.0
    """Fragments of one brace or raker lie within this angle of the longest, degrees."""
    merge_offset: float = 0.05
    """Both ends of such a fragment lie within this distance of the longest one's axis, metres."""

    # --- confidence
    confidence_points: float = 30.0
    """Points at which a component's point evidence reaches 1 - 1/e, count."""
    confidence_rms: float = 0.01
    """Fit residual at which a component's fit evidence falls to one half, metres."""
    confidence_coverage: float = 0.8
    """Share of a bay shown from which a member's coverage evidence is full."""

    def __post_init__(self) -> None:
        for f in fields(self):
            name = f.name
            value = getattr(self, name)
            if isinstance(value, np.number):
                value = value.item()
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise InvalidInputError(f"role parameter {name} must be a number; got {value!r}")
            if name in _COUNTS:
                if int(value) != value or value < 1:
                    raise InvalidInputError(f"{name} must be a whole number >= 1; got {value!r}")
                object.__setattr__(self, name, int(value))
            elif name in _SHARES:
                v = check_range(value, name=name, low=0.0, high=1.0)
                object.__setattr__(self, name, check_positive(v, name=name))
            elif name in _ANGLES:
                v = check_range(value, name=name, low=0.0, high=90.0)
                object.__setattr__(self, name, check_positive(v, name=name))
            else:
                object.__setattr__(self, name, check_positive(value, name=name))
