"""The 3D design from a sheet's three views: the tubes and their grid
(:mod:`~scaffscan.drawing._raster_tubes`), then the boards and stairs on it
(:mod:`~scaffscan.drawing._raster_boards`), each component with its id by kind."""

from __future__ import annotations

from scaffscan.drawing._model import ID_PREFIX
from scaffscan.drawing._params import RasterParams
from scaffscan.drawing._raster_boards import base_plates, platforms, stairs, toe_boards
from scaffscan.drawing._raster_tubes import Item, assemble_tubes
from scaffscan.drawing._raster_views import ImageView
from scaffscan.model import Component

__all__ = ["build_components"]


def build_components(
    views: dict[str, ImageView], problems: list[str], params: RasterParams
) -> list[Component]:
    """The design's components from its front, side and plan views (aligned, in view metres):
    tubes, base plates, platforms, toe-boards and stairs, with ids by kind (``U1``, ...).
    What cannot be read (a missing view, a platform without a plan fill, ...) is appended to
    ``problems``."""
    fr, sd, pl = views.get("front"), views.get("side"), views.get("plan")
    if fr is None or sd is None or pl is None:
        missing = [k for k in ("front", "side", "plan") if k not in views]
        problems.append(f"views {', '.join(missing)} missing: no 3D design")
        return []
    tol = params.view_tol_px * fr.s
    frame = assemble_tubes(fr, sd, pl, tol, params)
    items = list(frame.items)
    items += base_plates(fr, sd, pl, frame, params)
    items += platforms(fr, sd, pl, frame, tol, problems, params)
    items += toe_boards(fr, sd, pl, frame, params)
    items += stairs(fr, pl, problems, params)
    return _with_ids(items)


def _with_ids(items: list[Item]) -> list[Component]:
    """The components, each with its id: its kind's prefix and its number among that kind's
    (in their order)."""
    counters: dict[str, int] = {}
    out = []
    for kind, shape, attrs in items:
        k = counters.get(ID_PREFIX[kind], 0) + 1
        counters[ID_PREFIX[kind]] = k
        out.append(Component(f"{ID_PREFIX[kind]}{k}", kind, shape, attrs=attrs))
    return out
