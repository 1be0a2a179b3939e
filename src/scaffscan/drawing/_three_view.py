"""What the raster and the DXF readers share about a drawing's three views: their names, the
two world axes each one shows (third-angle projection, docs/drawings.md), lifting a view's 2D
points into 3D, and naming a view from its caption.

Where the two readers differ they keep their own: the view type (an image crop with its masks,
scale and reference pixel, :class:`~scaffscan.drawing._raster_views.ImageView`; segments and
rectangles in metres, :class:`~scaffscan.drawing._dxf_views.DxfView`), finding the views
(connected ink regions, :func:`~scaffscan.drawing._raster_views.find_view_boxes`; entity groups
split at empty bands, :func:`~scaffscan.drawing._dxf_views.find_views`) and naming them from
their layout (three boxes in third-angle placement,
:func:`~scaffscan.drawing._raster_views.third_angle_names`; views aligned on a shared extent,
:func:`~scaffscan.drawing._dxf_views.name_views_by_alignment`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from types import MappingProxyType

import numpy as np

from scaffscan.typing import FloatArray

__all__ = ["VIEW_AXES", "lift_to_3d", "shared_axis", "view_in_caption"]

VIEW_AXES: Mapping[str, tuple[int, int]] = MappingProxyType(
    {"front": (0, 2), "plan": (0, 1), "side": (1, 2)}
)
"""The world axes (x 0, y 1, z 2) a view's 2D coordinates (a, b) show: the front view x and z,
the plan x and y, the side view y and z."""


def lift_to_3d(view: str, pts: FloatArray) -> FloatArray:
    """View 2D points (..., 2) to 3D (..., 3) with NaN in the coordinate the view does not show."""
    out = np.full((*pts.shape[:-1], 3), np.nan)
    i, j = VIEW_AXES[view]
    out[..., i] = pts[..., 0]
    out[..., j] = pts[..., 1]
    return out


def shared_axis(a_view: str, b_view: str) -> int:
    """The world axis two different views both show (front and plan x, front and side z, side
    and plan y)."""
    return sorted(set(VIEW_AXES[a_view]) & set(VIEW_AXES[b_view]))[0]


def view_in_caption(text: str, order: Sequence[str] = tuple(VIEW_AXES)) -> str | None:
    """The view a caption names: the first of ``order`` whose name, upper case, the caption
    ``text`` (upper case) holds, where it holds ``VIEW`` too; else ``None``."""
    if "VIEW" not in text:
        return None
    return next((v for v in order if v.upper() in text), None)
