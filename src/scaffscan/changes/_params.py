"""The thresholds of change detection between two as-built models, in one frozen object."""

from __future__ import annotations

from dataclasses import asdict, dataclass

from scaffscan._validate import check_positive, check_range
from scaffscan.errors import InvalidInputError

__all__ = ["ChangeParams"]


@dataclass(frozen=True, kw_only=True)
class ChangeParams:
    """How far a component may shift, and its size change, before it counts as a change.

    Detection repeats to a few millimetres on a scaffold scanned twice; every tolerance here is
    at least ten times that, so noise alone gives no change.

    Parameters
    ----------
    move_tolerance : float
        A component whose centre (a tube's midpoint, a board's or a flight's centre) shifted by
        this much or more is ``moved``, metres (default 0.05).
    max_move : float
        The farthest a component may move and still be the same one; farther, it is ``removed``
        at its old place and ``added`` at its new one, metres (default 0.4: less than a
        bay's width and the rails' spacing, so that a neighbour is never taken for it).
    min_overlap : float
        Two tubes are one only where they cover the same stretch of axis for at least this
        fraction of the shorter (default 0.5).
    angle_deg : float
        Largest angle between the two axes (tubes) or long sides (boards) of one component,
        degrees (default 10).
    length_tolerance : float
        A tube's length, a board's length or width, changed by this much or more is
        ``changed``, metres (default 0.05); compared only between models that know their
        components' ends (truth, design), never between two as-built models.
    diameter_tolerance : float
        A tube's diameter changed by this much or more is ``changed``, metres (default 0.008:
        scaffold tube sizes step by about 12 mm; a scan's fitted diameter scatters by a few).
    finding_distance : float
        Two findings of the same rule and defect this near (their locations in the new frame)
        are one finding still ``open``, metres (default 0.5).
    min_coverage : float
        A lift whose frame zone (``Lift.coverage["frame"]``: the bay edges at deck level) was
        seen less than this fraction did not show its places: an old component absent there is
        ``not_observed`` (default 0.5).
    surround_radius : float
        Where the new report has no coverage for a place, the old components within this of it
        are its surroundings, metres (default 1.5).
    min_surround : float
        An old component absent from the new model is ``removed`` only where at least this
        fraction of its surroundings were found again (default 0.5)...
    min_neighbours : int
        ... and at least this many of them (default 3); else ``not_observed``.
    inlier_distance : float
        Upright plan distance of the alignment's inliers, metres (default 0.1; see
        :func:`scaffscan.register.align_design`).
    min_fraction : float
        The alignment must place at least this fraction of the old uprights on new ones
        (default 0.3).
    piece : float
        Where the scan clouds are at hand, a component one model lacks is read in that scan's
        points piece by piece: a piece every this much along a tube, a grid of this step over
        a board, metres (default 0.05; see :mod:`scaffscan.changes._points`).
    shared : float
        A piece within this of a component of the model that describes the scan (plus both
        half-sizes) cannot tell the two apart and is no evidence, metres (default 0.03).
    min_free : int
        Fewest pieces clear of every other component for the points to be read (default 3);
        fewer: the place is not shown.
    min_shown : float
        The component is there (not a change: its detector missed it) where at least this
        fraction of its free pieces hold a point on its surface (default 0.3; a tube present
        and in view holds points on nearly every piece, half its pieces where half is hidden).
    max_shown : float
        With stations, it is there too where more than this fraction hold one (default 0.1)
        and ``through_ratio`` times the fraction a beam passed through: the scan reached that
        much of its place and found its surface. Without stations, a place where more than
        this fraction hold one is shown in part, never read as empty by the reports' evidence.
    min_through : float
        It is seen gone only where a station's beam passed through at least this fraction of
        its pieces (default 0.3: a point of that station behind the piece, on a line passing it
        within ``through_fraction`` of its radius) ...
    through_ratio : float
        ... and this many times the fraction its points show (default 3: a tube there would
        stop the beams); else ``not_observed`` (see ``max_shown`` for the other way round).
    through_fraction : float
        A beam through a tube's place passes its axis within this fraction of its radius
        (default 0.7: it would have hit the tube), a board's within this of its half
        thickness plus the noise.
    behind : float
        The farthest behind a piece a point is looked for on the line from a station, metres
        (default 5).
    surface_sigmas : float
        A point is on a surface within this many noise widths (the scan's noise measured on its
        uprights; default 3) ...
    min_surface : float
        ... and never less than this, metres (default 0.006).
    plate_band : float
        A base plate's footprint and the ground around it: the points within this of its
        height, metres (default 0.05).
    plate_stem : float
        The points within this of a base plate's centre in plan are its jack's or upright's,
        not its top face, metres (default 0.03: an upright's radius and a few mm).
    min_plate_points : int
        Fewest points in a base plate's footprint and in the ground around it for its place to
        be read (default 5).

    Examples
    --------
    >>> ChangeParams(move_tolerance=0.03).move_tolerance
    0.03
    """

    move_tolerance: float = 0.05
    max_move: float = 0.4
    min_overlap: float = 0.5
    angle_deg: float = 10.0
    length_tolerance: float = 0.05
    diameter_tolerance: float = 0.008
    finding_distance: float = 0.5
    min_coverage: float = 0.5
    surround_radius: float = 1.5
    min_surround: float = 0.5
    min_neighbours: int = 3
    inlier_distance: float = 0.1
    min_fraction: float = 0.3
    piece: float = 0.05
    shared: float = 0.03
    min_free: int = 3
    min_shown: float = 0.3
    max_shown: float = 0.1
    min_through: float = 0.3
    through_ratio: float = 3.0
    through_fraction: float = 0.7
    behind: float = 5.0
    surface_sigmas: float = 3.0
    min_surface: float = 0.006
    plate_band: float = 0.05
    plate_stem: float = 0.03
    min_plate_points: int = 5

    def __post_init__(self) -> None:
        for name in (
            "move_tolerance",
            "max_move",
            "length_tolerance",
            "diameter_tolerance",
            "finding_distance",
            "surround_radius",
            "inlier_distance",
            "piece",
            "shared",
            "behind",
            "surface_sigmas",
            "min_surface",
            "plate_band",
            "plate_stem",
            "through_ratio",
        ):
            object.__setattr__(self, name, check_positive(getattr(self, name), name=name))
        object.__setattr__(
            self, "angle_deg", check_range(self.angle_deg, name="angle_deg", low=0.0, high=90.0)
        )
        for name in (
            "min_coverage",
            "min_surround",
            "min_fraction",
            "min_overlap",
            "min_shown",
            "max_shown",
            "min_through",
            "through_fraction",
        ):
            value = check_range(getattr(self, name), name=name, low=0.0, high=1.0)
            object.__setattr__(self, name, value)
        if self.max_move <= self.move_tolerance:
            raise InvalidInputError(
                f"max_move must exceed move_tolerance; got {self.max_move} <= {self.move_tolerance}"
            )
        if self.max_shown >= self.min_shown:
            raise InvalidInputError(
                f"max_shown must be below min_shown; got {self.max_shown} >= {self.min_shown}"
            )
        for name in ("min_neighbours", "min_free", "min_plate_points"):
            object.__setattr__(self, name, int(getattr(self, name)))

    def surface_tolerance(self, noise: float) -> float:
        """How far from a surface a point still lies on it, for a scan of ``noise`` (metres):
        ``max(min_surface, surface_sigmas * noise)``."""
        return max(self.min_surface, self.surface_sigmas * float(noise))

    def to_dict(self) -> dict[str, float]:
        return {k: float(v) for k, v in asdict(self).items()}
