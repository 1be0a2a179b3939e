"""A site ready to scan: the truth model and one labelled triangle mesh of everything in it."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from scaffscan.errors import InvalidInputError
from scaffscan.geometry import SceneMesh
from scaffscan.model import TUBE_DIAMETER, ComponentKind, ScaffoldModel, Tube
from scaffscan.typing import FloatArray

__all__ = ["SceneMesh", "Site"]

SHEET_OUTSIDE = 0.15
"""Distance of a sheeted bay's outer sheet outside its outer uprights' axes, metres."""

SHEET_ABOVE = 0.2
"""Height of the sheeting's top above the highest guardrail, metres."""

SHEET_SHARED = TUBE_DIAMETER / 2 - 0.002
"""Offset of a side sheet from a column shared with a neighbour bay, into the sheeted bay,
metres: just inside the upright's surface, so the sheet encloses the bay's own deck ends but
leaves the shared upright and transoms (and the neighbour's members) outside."""

SHEET_END = 0.05
"""Offset of a side sheet outside an end column (no neighbour), metres: clear of the end
guardrails and toe-boards, which belong to the sheeted bay."""

_SHEET_OVERLAP = 0.01  # panels overlap at their joints, so no ray slips through a seam


@dataclass(frozen=True)
class Site:
    """What the scanner simulator scans.

    ``model`` is the ground truth in the local frame; ``mesh`` holds the scaffold and the
    background (ground, wall, material stacks, people). ``wall_y`` is the y of the building
    wall's face (the scaffold stands at y > wall_y); ``metadata`` records how it was made.
    """

    model: ScaffoldModel
    mesh: SceneMesh
    wall_y: float | None = None
    metadata: dict[str, object] = field(default_factory=dict)


def sheeted_bay_ids(model: ScaffoldModel, sheeted_bays: Sequence[str]) -> tuple[str, ...]:
    """``sheeted_bays`` checked against the model's bay ids, duplicates dropped, in order."""
    if isinstance(sheeted_bays, str):
        raise InvalidInputError(
            f"sheeted_bays must be a sequence of bay ids such as ['B2']; got the string "
            f"{sheeted_bays!r}"
        )
    valid = [b.id for b in model.bays]
    out: list[str] = []
    for bay in sheeted_bays:
        if not isinstance(bay, str) or bay not in valid:
            raise InvalidInputError(
                f"sheeted_bays: the model has no bay {bay!r}; its bays are {', '.join(valid)}"
            )
        if bay not in out:
            out.append(bay)
    return tuple(out)


def sheeting_mesh(
    model: ScaffoldModel, bay_ids: Sequence[str], *, wall_y: float | None
) -> tuple[SceneMesh, list[dict[str, Any]]]:
    """Opaque sheeting (debris netting, tarpaulin) wrapped around each of ``bay_ids``.

    Per bay: an outer sheet ``SHEET_OUTSIDE`` outside the outer uprights, two side sheets in the
    planes x = const through the bay's columns (``SHEET_SHARED`` inside a column shared with a
    neighbour bay, ``SHEET_END`` outside an end column) from the wall plane to the outer sheet,
    and a roof sheet over the bay at the sheeting's top, from just below the ground to
    ``SHEET_ABOVE`` above the highest guardrail. The wall closes the fourth side (without a wall
    that side stays open). Panels are single quads (two triangles each), overlapping 1 cm at
    their joints; faces are background (class 0, component -1).

    Returns
    -------
    SceneMesh
        The panels.
    list of dict
        One background-object record per bay: ``name`` "sheeting", ``bay``, ``bounds``.
    """
    if not bay_ids:
        return SceneMesh.concat([]), []
    top = _sheeting_top(model)
    columns = sorted({round(float(x), 6) for b in model.bays for x in b.corners[:, 0]})
    lo_col, hi_col = columns[0], columns[-1]
    y0 = (0.0 if wall_y is None else float(wall_y)) - _SHEET_OVERLAP
    z0 = -0.05
    quads: list[FloatArray] = []
    records: list[dict[str, Any]] = []
    for bay_id in bay_ids:
        k = model.bay(bay_id).corners  # (x_j, inner), (x_j+1, inner), (x_j+1, outer), (x_j, outer)
        left = (float(k[0, 0]), float(k[3, 0]))
        right = (float(k[1, 0]), float(k[2, 0]))
        end_l, end_r = min(left) <= lo_col + 1e-6, max(right) >= hi_col - 1e-6
        xl = min(left) - SHEET_END if end_l else max(left) + SHEET_SHARED
        xr = max(right) + SHEET_END if end_r else min(right) - SHEET_SHARED
        y_out = float(max(k[2, 1], k[3, 1])) + SHEET_OUTSIDE
        e = _SHEET_OVERLAP
        quads += [
            _quad([xl - e, y_out, z0], [xr + e, y_out, z0], [xr + e, y_out, top]),  # outer
            _quad([xl, y0, z0], [xl, y_out + e, z0], [xl, y_out + e, top]),  # side at xl
            _quad([xr, y0, z0], [xr, y_out + e, z0], [xr, y_out + e, top]),  # side at xr
            _quad([xl - e, y0, top], [xr + e, y0, top], [xr + e, y_out + e, top]),  # roof
        ]
        records.append(
            {"name": "sheeting", "bay": bay_id, "bounds": [[xl, y0, z0], [xr, y_out, top]]}
        )
    verts = np.concatenate(quads)
    n = len(quads)
    one = np.array([[0, 1, 2], [0, 2, 3]], dtype=np.int64)
    faces = (one[None] + 4 * np.arange(n)[:, None, None]).reshape(-1, 3)
    mesh = SceneMesh(
        vertices=verts,
        faces=faces,
        face_label=np.zeros(len(faces), np.uint8),
        face_component=np.full(len(faces), -1, np.int32),
    )
    return mesh, records


def _quad(a: Any, b: Any, c: Any) -> FloatArray:
    """The rectangle a, b, c, a + (c - b): shape (4, 3)."""
    pa, pb, pc = (np.asarray(p, dtype=np.float64) for p in (a, b, c))
    return np.stack([pa, pb, pc, pa + (pc - pb)])


def _sheeting_top(model: ScaffoldModel) -> float:
    """``SHEET_ABOVE`` above the highest guardrail (the highest tube without any)."""
    rails = [c.shape for c in model.of_kind(ComponentKind.GUARDRAIL)]
    tubes = [s for s in rails if isinstance(s, Tube)] or [
        c.shape for c in model.components if isinstance(c.shape, Tube)
    ]
    if not tubes:
        return 2.0 + SHEET_ABOVE
    return max(float(max(t.start[2], t.end[2])) for t in tubes) + SHEET_ABOVE
