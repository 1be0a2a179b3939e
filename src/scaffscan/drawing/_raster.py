"""Raster design sheets to a 3D design (docs/drawings.md): views, lines, dimensions, 3D tubes.

The method of the design-compliance study, without its hand step and its board bias:

1. Deskew: the dominant angle of the long lines (probabilistic Hough), rotated back.
2. Views: the connected drawing regions (colour, or in monochrome the large black components,
   frames left out); which is which from their captions (read by OCR; under, above or beside
   a view), else from the third- or first-angle layout, else (one view per image) the order
   the images are given in, front, side, plan (said in the warnings).
3. Dimensions: each number (OCR; vertical ones read either way up) matched to the dimension
   line under, over or through it (right of, left of or through a vertical one) and to its two
   extension lines; the scale is the annotated length over the pixel length (over the
   dimensions that agree; one that disagrees or has no line a warning; the title block's
   scale a check).
4. Per view: segmentation by colour (tube, platform, toe-board, stair, base plate), Canny +
   probabilistic Hough, each line refined by least squares on its pixels (along the view's axes
   where within a degree of them), the two edges of a tube paired into one centreline
   (parallel, a tube width apart where they run together), endpoints from the pixel runs;
   boards as the rectangles of their fills, edge to edge (the tube line over a fill's border is
   counted in, so no edge-versus-centreline bias).
5. 3D: endpoints matched across two views (front and plan share x, front and side z, side and
   plan y) and validated in the third (a tube seen end-on is a ring there, one seen along its
   length two edge lines); redundant candidates removed by structural priors: members are split
   at and end on the upright grid's nodes, guardrails and braces lie on the outer face, decks on
   the transoms' tops.

The steps' modules: :mod:`~scaffscan.drawing._raster_lines` (1, the lines of 4),
:mod:`~scaffscan.drawing._raster_masks` (the segmentation of 2 and 4),
:mod:`~scaffscan.drawing._raster_views` (2, 4), :mod:`~scaffscan.drawing._raster_text` (3),
:mod:`~scaffscan.drawing._raster_3d` with :mod:`~scaffscan.drawing._raster_tubes` and
:mod:`~scaffscan.drawing._raster_boards` (5); their thresholds in
:class:`~scaffscan.drawing.RasterParams`. This one loads the images and drives them.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import cv2
import numpy as np
import numpy.typing as npt

from scaffscan.drawing._model import DesignResult, assemble_design, checked_file, design_origin
from scaffscan.drawing._params import RasterParams
from scaffscan.drawing._raster_3d import build_components
from scaffscan.drawing._raster_lines import deskew
from scaffscan.drawing._raster_masks import UInt8Image, crop_masks, sheet_masks
from scaffscan.drawing._raster_text import find_texts, sheet_scale
from scaffscan.drawing._raster_views import (
    ImageView,
    align_views,
    find_view_boxes,
    finish_view,
    name_views,
    read_view,
)
from scaffscan.errors import InvalidInputError
from scaffscan.geometry import RigidTransform
from scaffscan.model import ScaffoldModel

__all__ = ["read_raster_design"]


def _load_image(item: Any, k: int) -> tuple[str, UInt8Image]:
    """The ``k``-th image (a path or a BGR or grey uint8 array) as a BGR uint8 image (H, W, 3),
    with its name for messages."""
    if isinstance(item, np.ndarray):
        name = f"image {k + 1}"
        img: Any = item
    else:
        name, _ = checked_file(item)
        img = cv2.imread(name, cv2.IMREAD_COLOR)
        if img is None:
            raise InvalidInputError(f"{name}: not an image OpenCV can read (PNG, JPEG, TIFF)")
    if img.ndim == 2:
        img = cv2.cvtColor(img, cv2.COLOR_GRAY2BGR)
    if img.ndim != 3 or img.shape[2] != 3 or img.dtype != np.uint8:
        raise InvalidInputError(f"{name}: expected an 8-bit colour or grey image")
    return name, np.ascontiguousarray(img)


def read_raster_design(
    paths: str | os.PathLike[str] | npt.NDArray[np.uint8] | Sequence[Any],
    *,
    recover: bool = False,
    params: RasterParams | None = None,
) -> DesignResult:
    """Read a design from raster drawings: one sheet with front, side and plan views, or up to
    three images with one view each (docs/drawings.md).

    Parameters
    ----------
    paths : path, image array, or sequence of them
        PNG/JPEG files (or BGR uint8 arrays (H, W, 3)).
    recover : bool
        Keep going past what cannot be read (an unidentified view, an unreadable dimension) and
        list it in ``DesignResult.problems``; by default the first problem raises.
    params : RasterParams, optional
        The reader's thresholds; the defaults by default.

    Returns
    -------
    DesignResult
        The design (``source`` design, in the design frame: metres, origin at the minimum
        corner, x along the façade, y away from the building, z up).

    Raises
    ------
    InvalidInputError
        An image that is not a drawing, a view that cannot be identified, a dimension that
        cannot be read (strict mode), naming the file.
    """
    items: list[Any] = [paths] if isinstance(paths, str | os.PathLike | np.ndarray) else list(paths)
    if not 1 <= len(items) <= 3:
        raise InvalidInputError(f"expected one sheet or up to three view images; got {len(items)}")
    params = RasterParams() if params is None else params
    problems = _Problems(recover)
    views: dict[str, ImageView] = {}
    scales: list[float] = []
    files: list[str] = []
    skews: list[float] = []
    told: dict[str, str] = {}
    for k, item in enumerate(items):
        name, scale, skew = _read_image(item, k, len(items), views, told, problems, params)
        if scale is not None:
            scales.append(scale)
        files.append(name)
        skews.append(float(f"{skew:.2f}"))
    if not scales:
        raise InvalidInputError(
            f"{', '.join(files)}: no dimension could be read; the scale is unknown"
        )
    s = float(np.median(scales)) / 1000.0
    for v in views.values():
        v.s = s
        read_view(v, params)
    _share_sheet_frame(views)
    for v in views.values():
        finish_view(v, params)
    align_views(views, params)
    components = build_components(views, problems.items, params)
    if not recover and problems.items:
        raise InvalidInputError(f"{files[0]}: {problems.items[0]}")
    if not components:
        found = ", ".join(sorted(views)) or "none"
        raise InvalidInputError(
            f"{', '.join(files)}: no scaffold component could be read (views found: {found}); "
            "a design needs the front, side and plan views with their tubes drawn, captioned "
            "FRONT VIEW, SIDE VIEW, PLAN VIEW or given one image per view in that order"
        )
    if components:
        shift = RigidTransform(translation=-design_origin(ScaffoldModel(tuple(components))))
        components = [c.transformed(shift) for c in components]
    model = assemble_design(
        components,
        metadata={
            "reader": "scaffscan.drawing.read_raster_design",
            "files": files,
            "mm_per_px": s * 1000,
            "skew_deg": skews,
            "views": sorted(views),
            "views_told_by": dict(sorted(told.items())),
        },
    )
    return DesignResult(model, tuple(problems.items), tuple(problems.warnings))


@dataclass
class _Problems:
    """What could not be read, one sentence each naming the file; strict (not ``recover``):
    the first one raises."""

    recover: bool
    items: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)

    def __call__(self, message: str) -> None:
        if not self.recover:
            raise InvalidInputError(message)
        self.items.append(message)

    def warn(self, message: str) -> None:
        """What was read past without changing the design: kept in either mode."""
        self.warnings.append(message)


def _read_image(
    item: Any,
    k: int,
    n_images: int,
    views: dict[str, ImageView],
    told: dict[str, str],
    problem: _Problems,
    params: RasterParams,
) -> tuple[str, float | None, float]:
    """Read the ``k``-th of ``n_images`` images: deskewed, segmented, its views found and
    named (added to ``views``, the first of each name; how each was told in ``told``), its
    scale from its dimensions. Returns its name, its scale (mm per pixel, ``None`` without a
    readable dimension) and its skew (degrees)."""
    name, img = _load_image(item, k)
    img, skew = deskew(img, params)
    m = sheet_masks(img, params)
    boxes = find_view_boxes(m, params)
    if not boxes:
        raise InvalidInputError(
            f"{name}: no drawing found (no tube lines or fills of a scaffold design sheet)"
        )
    geo = np.zeros(m.black.shape, bool)
    for u0, v0, u1, v1 in boxes:
        geo[v0:v1, u0:u1] = True
    texts = find_texts(img, m.black, geo, params)
    scale = sheet_scale(name, img, texts, geo, problem, params, warn=problem.warn)
    names, how = name_views(name, boxes, texts, problem, params, index=k, n_images=n_images)
    for told_name, by in how.items():
        if by != "caption" and told_name not in views:
            problem.warn(f"{name}: no caption; the {told_name} view told by the {by}")
    for box, vname in zip(boxes, names, strict=True):
        if vname is None or vname in views:
            if vname is not None:
                problem(f"{name}: a second {vname} view ignored")
            continue
        pad = params.view_pad
        b = (
            max(box[0] - pad, 0),
            max(box[1] - pad, 0),
            min(box[2] + pad, img.shape[1]),
            min(box[3] + pad, img.shape[0]),
        )
        views[vname] = ImageView(vname, b, crop_masks(m, b), 0.0, image=k)
        told[vname] = how.get(vname, "caption")
    return name, scale, skew


def _share_sheet_frame(views: dict[str, ImageView]) -> None:
    """Views on one sheet: the third-angle layout aligns the plan's x and the side view's z
    with the front view's exactly (their reference pixels from the front view's)."""
    fr = views.get("front")
    if fr is None:
        return
    for other, axis in (("plan", 0), ("side", 1)):
        o = views.get(other)
        if o is None or o.image != fr.image:
            continue
        if axis == 0:
            o.u_ref = fr.u_ref + fr.box[0] - o.box[0]
        else:
            o.v_ref = fr.v_ref + fr.box[1] - o.box[1]
