"""Labelled clouds: every input point, in input order, with what the inspection made of it.

Fields written (LAS/LAZ and PLY alike; CloudCompare shows each as a scalar field):

- ``classification``: ASPRS ``1`` (unclassified) for a point of no component, else
  ``64 + SemanticClass`` (user-definable range of LAS 1.4): 65 vertical (uprights, base
  plates), 66 horizontal (ledgers, transoms, guardrails), 67 platform (and toe-boards), 68
  stair, 69 raker, 70 bracing (:data:`CLASSIFICATION`);
- ``label``: the :class:`~scaffscan.model.SemanticClass` itself (0 background .. 6 bracing);
- ``component``: the index into the report's ``components`` (-1 none);
- ``status``: :data:`scaffscan.report.STATUS_CODES` of that component (0 none, 1 ok,
  2 finding).

A point takes the component whose surface is nearest within reach
(:func:`scaffscan.report.label_points`). Fields of the input named ``classification``,
``label``, ``component`` or ``status`` are replaced (a simulated scan's truth labels, say).
LAS keeps positions to 0.1 mm (scale 0.0001, offset near the points).
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import numpy.typing as npt

from scaffscan.cloud import PointCloud
from scaffscan.errors import InvalidInputError
from scaffscan.io import write_cloud
from scaffscan.model import Report, SemanticClass
from scaffscan.report import (
    STATUS_CODES,
    LabelParams,
    check_output,
    component_statuses,
    label_points,
    semantic_labels,
)
from scaffscan.typing import RngLike

__all__ = ["CLASSIFICATION", "label_cloud", "write_labelled"]

CLASSIFICATION: Mapping[SemanticClass, int] = {
    s: (1 if s is SemanticClass.BACKGROUND else 64 + int(s)) for s in SemanticClass
}
"""LAS ``classification`` code of each semantic class."""

_FORMATS = (".las", ".laz", ".ply")


def label_cloud(
    report: Report,
    cloud: PointCloud,
    *,
    params: LabelParams | None = None,
    rng: RngLike = 0,
) -> PointCloud:
    """``cloud`` with ``classification``, ``label``, ``component`` and ``status`` per point.

    Parameters
    ----------
    report : Report
        The inspection of ``cloud`` (same frame, metres).
    cloud : PointCloud
        The scan, every point; order and positions are kept.

    Returns
    -------
    PointCloud
        Same points and order, the four fields set (see the module docstring).
    """
    if not isinstance(cloud, PointCloud):
        raise InvalidInputError(f"expected a PointCloud; got {type(cloud).__name__}")
    model = report.model
    comp = label_points(model, cloud.xyz, params=params, rng=rng)
    sem = semantic_labels(model, comp)
    lut = np.zeros(256, dtype=np.uint8)
    for s, code in CLASSIFICATION.items():
        lut[int(s)] = code
    codes = np.array([STATUS_CODES[s] for s in component_statuses(report)] + [0], dtype=np.uint8)
    status: npt.NDArray[np.uint8] = codes[np.where(comp >= 0, comp, len(model))]
    base = cloud.without_fields(
        *(n for n in ("classification", "label", "component", "status") if n in cloud)
    )
    return base.with_fields(classification=lut[sem], label=sem, component=comp, status=status)


def write_labelled(
    report: Report,
    cloud: PointCloud,
    path: str | os.PathLike[str],
    *,
    params: LabelParams | None = None,
    rng: RngLike = 0,
) -> Path:
    """Write :func:`label_cloud` to ``path`` (``.las``, ``.laz`` or ``.ply``), atomically."""
    target = check_output(path)
    if target.suffix.lower() not in _FORMATS:
        raise InvalidInputError(
            f"{target}: a labelled cloud is written as {', '.join(_FORMATS)}; "
            f"got {target.suffix or 'no suffix'}"
        )
    write_cloud(label_cloud(report, cloud, params=params, rng=rng), target)
    return target
