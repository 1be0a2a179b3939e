"""The classical segmenter's parameters: one frozen, documented object."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

from scaffscan.errors import InvalidInputError

__all__ = ["SegmentParams"]


@dataclass(frozen=True, kw_only=True)
class SegmentParams:
    """Everything :class:`~scaffscan.segment.ClassicalSegmenter` computes with, in metres.

    Attributes
    ----------
    voxel : float
        Edge of the voxels the cloud is reduced to before features are computed; every input
        point takes the class of its voxel.
    radii : tuple of float
        Half-widths of the cube neighbourhoods of the multi-scale covariance features, smallest
        first: at radius ``r`` a voxel's neighbourhood is the 3 x 3 x 3 block of cells of edge
        ``2 r / 3`` around the cell it lies in.
    ground_cell : float
        Plan cell of the ground height model (the lowest voxel per cell, median of the 3 x 3
        cells around).
    upright_cell : float
        Plan cell in which vertical line evidence is collected; a cell with at least
        ``upright_min_height`` of vertical, linear voxels is a vertical line.
    upright_min_height : float
        Height of vertical, linear voxels a plan cell needs to count as a vertical line.
    max_line_distance : float
        Distance to the nearest vertical line is clipped at this value.
    max_iter, learning_rate, max_leaf_nodes, l2_regularization : int, float, int, float
        Of scikit-learn's ``HistGradientBoostingClassifier``.
    max_train_voxels : int
        At most this many voxels are drawn from each training scan (background is thinned
        first, then the weights restore the scan's own class mix).
    """

    voxel: float = 0.02
    radii: tuple[float, ...] = (0.06, 0.15, 0.45)
    ground_cell: float = 1.0
    upright_cell: float = 0.1
    upright_min_height: float = 0.6
    max_line_distance: float = 5.0
    max_iter: int = 100
    learning_rate: float = 0.15
    max_leaf_nodes: int = 63
    l2_regularization: float = 1.0
    max_train_voxels: int = 30_000

    def __post_init__(self) -> None:
        floats = {
            "voxel": self.voxel,
            "ground_cell": self.ground_cell,
            "upright_cell": self.upright_cell,
            "upright_min_height": self.upright_min_height,
            "max_line_distance": self.max_line_distance,
            "learning_rate": self.learning_rate,
        }
        for name, value in floats.items():
            if not (isinstance(value, int | float) and float(value) > 0):
                raise InvalidInputError(f"SegmentParams.{name} must be > 0; got {value!r}")
        radii = tuple(float(r) for r in self.radii)
        if not radii or any(r <= 0 for r in radii) or list(radii) != sorted(radii):
            raise InvalidInputError(
                f"SegmentParams.radii must be positive and increasing; got {self.radii!r}"
            )
        if radii[0] * 2 / 3 < self.voxel:
            raise InvalidInputError(
                f"SegmentParams.radii: the smallest radius {radii[0]} gives cells smaller than "
                f"the voxel {self.voxel}; use a radius of at least {1.5 * self.voxel:.3f}"
            )
        for name in ("max_iter", "max_leaf_nodes", "max_train_voxels"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 2:
                raise InvalidInputError(
                    f"SegmentParams.{name} must be an integer >= 2; got {value!r}"
                )
        object.__setattr__(self, "radii", radii)

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["radii"] = list(self.radii)
        return d
