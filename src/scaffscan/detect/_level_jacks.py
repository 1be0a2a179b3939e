"""The ground under each upright's foot, and how far its base jack reaches down to it.

On sloped or stepped ground a plumb, level scaffold stands on base jacks of different
extensions; the frame makes no finding, but each jack's extension is worth reporting (a long
one is a finding of its own where the rule pack sets a limit).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, cast

import numpy as np

from scaffscan.detect._types import Levelled
from scaffscan.model import Component, Tube

__all__ = ["BaseJack", "base_jacks"]

PLATE_THICKNESS = 0.006
"""A base plate's thickness, metres: the jack reaches from the plate's top to the foot."""


@dataclass(frozen=True)
class BaseJack:
    """An upright's foot over the ground (local levelled frame, metres).

    ``foot_z`` is the low end of the upright's tube, ``ground_z`` the ground under it (the
    median of the ground points within ``radius`` in plan, else the ground plane),
    ``extension`` the jack between the plate's top and the foot, ``source`` "points" or
    "plane".
    """

    upright: str
    foot: tuple[float, float]
    foot_z: float
    ground_z: float
    extension: float
    source: str

    def to_dict(self) -> dict[str, Any]:
        return {
            "upright": self.upright,
            "foot_z": round(self.foot_z, 4),
            "ground_z": round(self.ground_z, 4),
            "extension": round(self.extension, 4),
            "ground_from": self.source,
        }


def base_jacks(
    lev: Levelled,
    uprights: list[Component] | tuple[Component, ...],
    *,
    radius: float = 0.5,
    reach: float = 1.5,
    min_points: int = 10,
) -> tuple[BaseJack, ...]:
    """The base jack of every upright whose foot is within ``reach`` metres of the ground.

    Parameters
    ----------
    lev : Levelled
        The levelled scan (its ``ground`` mask and ``ground_plane``).
    uprights : sequence of Component
        Uprights (tubes) in the local frame; stacked ones (their foot high above the ground)
        have no jack and are left out.
    radius : float
        Ground points within this plan distance of a foot give its ground level, metres...
    reach : float
        ...and a foot more than this above it has no jack, metres.
    min_points : int
        Fewest ground points for their median; with fewer the ground plane is used (none: the
        foot is left out: no ground seen, no extension claimed).
    """
    ground = lev.cloud.xyz[lev.masks["ground"]] if "ground" in lev.masks else np.zeros((0, 3))
    out: list[BaseJack] = []
    for c in uprights:
        tube = cast(Tube, c.shape)
        low = tube.start if tube.start[2] < tube.end[2] else tube.end
        near = ground[np.linalg.norm(ground[:, :2] - low[:2], axis=1) < radius]
        if len(near) >= min_points:
            gz, source = float(np.median(near[:, 2])), "points"
        elif lev.ground_plane is not None:
            nx, ny, nz, d = lev.ground_plane
            gz, source = (d - nx * float(low[0]) - ny * float(low[1])) / nz, "plane"
        else:
            continue
        height = float(low[2]) - gz
        if height > reach or height < -radius:
            continue
        out.append(
            BaseJack(
                upright=c.id,
                foot=(float(low[0]), float(low[1])),
                foot_z=float(low[2]),
                ground_z=gz,
                extension=max(0.0, height - PLATE_THICKNESS),
                source=source,
            )
        )
    return tuple(out)
