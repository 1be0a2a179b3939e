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

    def __post_init__(self) -> None:
        for name in (
            "move_tolerance",
            "max_move",
            "length_tolerance",
            "diameter_tolerance",
            "finding_distance",
            "surround_radius",
            "inlier_distance",
        ):
            object.__setattr__(self, name, check_positive(getattr(self, name), name=name))
        object.__setattr__(
            self, "angle_deg", check_range(self.angle_deg, name="angle_deg", low=0.0, high=90.0)
        )
        for name in ("min_coverage", "min_surround", "min_fraction", "min_overlap"):
            value = check_range(getattr(self, name), name=name, low=0.0, high=1.0)
            object.__setattr__(self, name, value)
        if self.max_move <= self.move_tolerance:
            raise InvalidInputError(
                f"max_move must exceed move_tolerance; got {self.max_move} <= {self.move_tolerance}"
            )
        object.__setattr__(self, "min_neighbours", int(self.min_neighbours))

    def to_dict(self) -> dict[str, float]:
        return {k: float(v) for k, v in asdict(self).items()}
