"""A site ready to scan: the truth model and one labelled triangle mesh of everything in it."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from scaffscan.errors import InvalidInputError
from scaffscan.geometry import SceneMesh
from scaffscan.model import TUBE_DIAMETER, ComponentKind, ScaffoldModel, Tube
from scaffscan.typing import FloatArray

__all__ = ["SceneMesh", "Sheeting", "Site", "draw_sheeting", "face_sheeting_mesh"]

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

NET_PITCH = 0.03
"""Pitch of the threads of see-through netting (both ways), metres: the scanner's rays pass
through the open squares between them."""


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


# ------------------------------------------------------------------------------ face sheeting
@dataclass(frozen=True, kw_only=True)
class Sheeting:
    """One sheet (tarpaulin, debris netting, hoarding) hung on a face of the scaffold.

    Coordinates are the scaffold's local frame (façade along +x, wall at y = 0, ground z = 0).

    Attributes
    ----------
    x : (float, float)
        The sheet's two vertical edges along the façade, metres (any order is refused: x0 < x1);
        an edge may fall mid-bay or exactly on an upright's axis.
    z : (float, float) or None
        Bottom and top edges, metres; ``None``: from just below the ground to ``SHEET_ABOVE``
        above the highest guardrail.
    face : {"outer", "start", "end"}
        The outer face (``SHEET_OUTSIDE`` outside the outer uprights' axes) or an end frame
        (``SHEET_END`` outside the first or the last column; ``x`` then spans y, inner to
        outer, and is clipped to the wall).
    open_fraction : float
        Fraction of rays that pass (debris netting: a grid of threads ``NET_PITCH`` apart whose
        open squares make this fraction of its area), in [0, 0.95]; 0 is an opaque tarpaulin.
    """

    x: tuple[float, float]
    z: tuple[float, float] | None = None
    face: Literal["outer", "start", "end"] = "outer"
    open_fraction: float = 0.0

    def __post_init__(self) -> None:
        x0, x1 = (float(v) for v in self.x)
        if not (math.isfinite(x0) and math.isfinite(x1) and x1 - x0 > 0.05):
            raise InvalidInputError(
                f"Sheeting.x must be two finite edges x0 < x1 at least 5 cm apart; got {self.x!r}"
            )
        if self.z is not None:
            z0, z1 = (float(v) for v in self.z)
            if not (math.isfinite(z0) and math.isfinite(z1) and z1 - z0 > 0.05):
                raise InvalidInputError(
                    f"Sheeting.z must be (bottom, top) with top above bottom; got {self.z!r}"
                )
        if self.face not in ("outer", "start", "end"):
            raise InvalidInputError(
                f"Sheeting.face must be 'outer', 'start' or 'end'; got {self.face!r}"
            )
        if not 0.0 <= float(self.open_fraction) <= 0.95:
            raise InvalidInputError(
                f"Sheeting.open_fraction must be in [0, 0.95]; got {self.open_fraction!r}"
            )

    def to_dict(self) -> dict[str, Any]:
        return {
            "x": [float(v) for v in self.x],
            "z": None if self.z is None else [float(v) for v in self.z],
            "face": self.face,
            "open_fraction": float(self.open_fraction),
        }


def face_sheeting_mesh(
    model: ScaffoldModel, sheets: Sequence[Sheeting]
) -> tuple[SceneMesh, list[dict[str, Any]]]:
    """The panels of ``sheets``: one quad per opaque sheet, a grid of thread strips
    (``NET_PITCH`` apart, their width set by ``open_fraction``) per see-through one.

    Returns
    -------
    SceneMesh
        The panels, background faces (class 0, component -1).
    list of dict
        One background-object record per sheet: ``name`` "sheeting", its ``face``,
        ``open_fraction`` and ``outline``, the four corners (4, 3) in the local frame.
    """
    if not sheets:
        return SceneMesh.concat([]), []
    for i, sh in enumerate(sheets):
        if not isinstance(sh, Sheeting):
            raise InvalidInputError(f"sheeting[{i}] must be a Sheeting; got {type(sh).__name__}")
    corners = np.concatenate([b.corners for b in model.bays]) if model.bays else np.zeros((1, 2))
    x_lo, x_hi = float(corners[:, 0].min()), float(corners[:, 0].max())
    y_hi = float(corners[:, 1].max())
    top = _sheeting_top(model)
    quads: list[FloatArray] = []
    records: list[dict[str, Any]] = []
    for sh in sheets:
        a0, a1 = (float(v) for v in sh.x)
        z0, z1 = (-0.05, top) if sh.z is None else (float(sh.z[0]), float(sh.z[1]))
        if sh.face == "outer":
            y = y_hi + SHEET_OUTSIDE
            p0, p1 = np.array([a0, y]), np.array([a1, y])
        else:
            x = x_lo - SHEET_END if sh.face == "start" else x_hi + SHEET_END
            b0, b1 = max(a0, 0.0), min(a1, y_hi + SHEET_OUTSIDE)
            p0, p1 = np.array([x, b0]), np.array([x, b1])
        outline = np.array([[*p0, z0], [*p1, z0], [*p1, z1], [*p0, z1]], dtype=np.float64)
        quads += _panel_quads(outline, float(sh.open_fraction))
        records.append(
            {
                "name": "sheeting",
                "face": sh.face,
                "open_fraction": float(sh.open_fraction),
                "outline": outline.tolist(),
            }
        )
    return _quads_mesh(quads), records


def _panel_quads(outline: FloatArray, open_fraction: float) -> list[FloatArray]:
    """One quad over ``outline`` (4, 3: bottom two corners, then top two) where opaque; else
    vertical and horizontal thread strips ``NET_PITCH`` apart leaving ``open_fraction`` open."""
    if open_fraction <= 0.0:
        return [outline]
    thread = NET_PITCH * (1.0 - math.sqrt(open_fraction))
    p0, p1 = outline[0], outline[1]
    z0, z1 = float(outline[0, 2]), float(outline[2, 2])
    along = p1 - p0
    length = float(np.linalg.norm(along[:2]))
    u = along / length
    out: list[FloatArray] = []
    for s in np.arange(0.0, length, NET_PITCH):
        a = p0 + u * s
        b = p0 + u * min(s + thread, length)
        out.append(np.stack([a, b, b + [0, 0, z1 - z0], a + [0, 0, z1 - z0]]))
    for z in np.arange(z0, z1, NET_PITCH):
        h = min(z + thread, z1)
        a, b = p0.copy(), p1.copy()
        a[2] = b[2] = z
        out.append(np.stack([a, b, b + [0, 0, h - z], a + [0, 0, h - z]]))
    return out


def _quads_mesh(quads: list[FloatArray]) -> SceneMesh:
    """Quads (each (4, 3), corners in order round) as a background mesh of two triangles each."""
    verts = np.concatenate(quads)
    one = np.array([[0, 1, 2], [0, 2, 3]], dtype=np.int64)
    faces = (one[None] + 4 * np.arange(len(quads))[:, None, None]).reshape(-1, 3)
    return SceneMesh(
        vertices=verts,
        faces=faces,
        face_label=np.zeros(len(faces), np.uint8),
        face_component=np.full(len(faces), -1, np.int32),
    )


def draw_sheeting(
    model: ScaffoldModel,
    *,
    rng: Any = None,
    n_sheets: int | None = None,
    on_uprights: float = 0.5,
    netting: float = 0.3,
) -> tuple[Sheeting, ...]:
    """Random sheets on the outer face of ``model``, as real sites hang them.

    Each sheet's two edges fall exactly on an upright line with probability ``on_uprights``
    (each edge drawn separately), else anywhere along the face; it covers one bay to the whole
    face, from the ground (or a lift) to above the top rail (or a lift); with probability
    ``netting`` it is see-through debris netting (``open_fraction`` 0.2 to 0.5) rather than an
    opaque tarpaulin. Sheets do not overlap.

    Parameters
    ----------
    model : ScaffoldModel
        In the local frame of :func:`generate_scaffold`.
    rng : seed or Generator
    n_sheets : int, optional
        How many sheets; default 1 or 2 at random.
    on_uprights, netting : float
        Probabilities in [0, 1].

    Returns
    -------
    tuple of Sheeting
    """
    gen = np.random.default_rng(rng)
    cols = sorted({round(float(x), 6) for b in model.bays for x in b.corners[:, 0]})
    if len(cols) < 2:
        return ()
    n = int(gen.integers(1, 3)) if n_sheets is None else int(n_sheets)
    lifts = sorted({round(float(lift.z), 6) for b in model.bays for lift in b.lifts})
    out: list[Sheeting] = []
    lo = cols[0]
    span = (cols[-1] - cols[0]) / max(n, 1)
    for k in range(n):
        a, b = lo + k * span, lo + (k + 1) * span  # this sheet's share of the face
        inner = [c for c in cols if a - 1e-6 <= c <= b + 1e-6]
        if gen.random() < on_uprights and len(inner) >= 2:
            x0 = float(inner[int(gen.integers(0, len(inner) - 1))])
        else:
            x0 = float(gen.uniform(a, a + 0.5 * (b - a)))
        later = [c for c in inner if c > x0 + 0.5]
        if gen.random() < on_uprights and later:
            x1 = float(later[int(gen.integers(0, len(later)))])
        else:
            x1 = float(gen.uniform(min(x0 + 0.6, b), max(b, x0 + 0.6)))
        z: tuple[float, float] | None = None
        if lifts and gen.random() < 0.3:  # from a lift up, or from the ground to a lift
            deck = float(lifts[int(gen.integers(0, len(lifts)))])
            z = (deck - 0.05, _sheeting_top(model)) if gen.random() < 0.5 else (-0.05, deck + 1.1)
        open_fraction = float(gen.uniform(0.2, 0.5)) if gen.random() < netting else 0.0
        out.append(Sheeting(x=(x0, x1), z=z, open_fraction=open_fraction))
    return tuple(out)
