"""What the detection stages hand to each other."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from scaffscan.cloud import PointCloud
from scaffscan.detect._level_reference import LevelRecord
from scaffscan.geometry import RigidTransform
from scaffscan.model import Tube

__all__ = ["Levelled", "TubeFit"]


@dataclass(frozen=True, eq=False)
class Levelled:
    """A cloud moved into the local levelled frame every detector works in.

    ``cloud`` has +z up (the vertical estimated from the uprights or the ground), the ground near
    z = 0 and its origin near the scaffold, so coordinates are small; ``to_input`` maps this frame
    back to the input cloud's frame (reports are written in that frame). ``ground_z`` is the ground
    level found in the local frame and ``masks`` names boolean (n,) arrays over ``cloud``, e.g.
    ``"ground"``, ``"wall"``, ``"noise"``, ``"clutter"``, ``"scaffold"`` (what detectors look at).
    """

    cloud: PointCloud
    to_input: RigidTransform
    ground_z: float
    masks: dict[str, npt.NDArray[np.bool_]]
    level: LevelRecord | None = None
    """Which vertical the cloud was levelled on, the angles measured and why."""
    ground_plane: tuple[float, float, float, float] | None = None
    """The ground ``(nx, ny, nz, d)``: ``n . p = d`` in the local frame (``None``: none seen);
    sloped where the ground slopes under a plumb scaffold."""


@dataclass(frozen=True, eq=False)
class TubeFit:
    """A tube found in the cloud: its axis and diameter, and the evidence for it.

    ``point_index`` indexes the cloud given to the tube detector (the points on the tube);
    ``rms`` is the radial residual of those points from the fitted cylinder (metres);
    ``n_slices`` / ``n_valid_slices`` count the slices along the axis and those whose circle fit
    was plausible.
    """

    tube: Tube
    point_index: npt.NDArray[np.int64]
    rms: float
    n_slices: int
    n_valid_slices: int

    @property
    def n_points(self) -> int:
        return len(self.point_index)
