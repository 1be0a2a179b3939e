"""The bird's-eye PNG: the raster's channels with the units drawn on, written atomically."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Sequence
from pathlib import Path

import cv2
import numpy as np
import numpy.typing as npt

from scaffscan.bev._raster import BevImage
from scaffscan.bev._units import Unit, UnitStatus
from scaffscan.errors import InvalidInputError

__all__ = ["STATUS_COLOURS", "draw_bev", "write_atomic", "write_png"]

STATUS_COLOURS: dict[str | None, tuple[int, int, int]] = {
    UnitStatus.SAFE.value: (40, 200, 60),
    UnitStatus.UNSAFE.value: (235, 40, 40),
    UnitStatus.NOT_OBSERVED.value: (170, 170, 170),
    None: (90, 150, 255),
}
"""RGB of a unit's outline by status (``None``: not judged)."""


def draw_bev(image: BevImage, units: Sequence[Unit] = ()) -> npt.NDArray[np.uint8]:
    """The raster as RGB (rows, cols, 3) (see :meth:`BevImage.to_rgb`) with each unit's
    outline in its status colour and its id beside it."""
    rgb = np.ascontiguousarray(image.to_rgb())
    for u in units:
        px = image.grid.to_pixel(u.corners)
        pts = np.round(px).astype(np.int32).reshape(-1, 1, 2)
        colour = STATUS_COLOURS[None if u.status is None else u.status.value]
        cv2.polylines(rgb, [pts], isClosed=True, color=colour, thickness=2)
        c = np.round(px.mean(axis=0)).astype(int)
        cv2.putText(
            rgb, u.id, (int(c[0]) - 8, int(c[1]) + 4), cv2.FONT_HERSHEY_SIMPLEX, 0.35, colour, 1
        )
    return rgb


def write_atomic(path: str | os.PathLike[str], data: bytes) -> Path:
    """Write ``data`` to ``path`` through a temporary file in the same folder and a rename, so
    a reader never sees half a file."""
    target = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", dir=target.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return target


def write_png(path: str | os.PathLike[str], rgb: npt.NDArray[np.uint8]) -> Path:
    """Write an RGB image (rows, cols, 3) as PNG, atomically."""
    if rgb.ndim != 3 or rgb.shape[2] != 3 or min(rgb.shape[:2]) == 0:
        raise InvalidInputError(f"an RGB image must have shape (rows, cols, 3); got {rgb.shape}")
    ok, buf = cv2.imencode(".png", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
    if not ok:  # pragma: no cover - opencv failure
        raise InvalidInputError(f"{path}: the image could not be encoded as PNG")
    return write_atomic(path, buf.tobytes())
