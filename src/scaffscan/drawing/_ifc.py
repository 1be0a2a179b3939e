"""A scaffold design from an IFC model: members, slabs and plates, stairs (docs/drawings.md)."""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from scaffscan.drawing._classify import tubes_to_components
from scaffscan.drawing._model import (
    DesignResult,
    Problems,
    assemble_design,
    checked_file,
    to_design_frame,
)
from scaffscan.errors import InvalidInputError, MissingDependencyError
from scaffscan.model import TUBE_DIAMETER, Board, ComponentKind, Stair
from scaffscan.typing import FloatArray

__all__ = ["read_ifc_design"]

_TUBE_NAMES = {
    k.value: k
    for k in (
        ComponentKind.UPRIGHT,
        ComponentKind.LEDGER,
        ComponentKind.TRANSOM,
        ComponentKind.GUARDRAIL,
        ComponentKind.BRACE,
        ComponentKind.RAKER,
    )
}


def read_ifc_design(path: str | os.PathLike[str], *, recover: bool = False) -> DesignResult:
    """Read a scaffold design from an IFC file (IFC2X3 or IFC4).

    ``IfcMember`` s become tubes (their axis from the placement and the extrusion of their
    swept solid; the kind from ``ObjectType`` where it names one, else from the direction and
    height), ``IfcSlab`` s platforms, ``IfcPlate`` s toe-boards or (``ObjectType``
    ``base_plate``) base plates, ``IfcStairFlight`` s stairs (``NumberOfTreads`` or
    ``NumberOfRisers - 1`` steps, the footprint from the ``FootPrint`` curve in the flight's
    placement, its climb ``NumberOfRisers * RiserHeight``). Lengths in the file's length unit
    (millimetres or metres, any SI prefix) come out in metres, in the design frame.

    Parameters
    ----------
    path : path-like
    recover : bool
        Skip the elements that cannot be read and list them in ``problems``; by default the
        first one is an :class:`~scaffscan.errors.InvalidInputError` naming the file.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from scaffscan.synth import generate_scaffold, write_design_ifc
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "d.ifc"
    >>> write_design_ifc(generate_scaffold(n_bays=2, n_lifts=1, stair=False), p)
    >>> read_ifc_design(p).model.counts()["ledger"]
    8
    """
    try:
        import ifcopenshell
        import ifcopenshell.util.placement
        import ifcopenshell.util.unit
    except ImportError as exc:  # pragma: no cover - ifcopenshell is a dependency
        raise MissingDependencyError("reading IFC needs ifcopenshell") from exc
    label, p = checked_file(path)
    problems = Problems(label, recover)
    try:
        f = ifcopenshell.open(str(p))
    except Exception as exc:  # ifcopenshell raises its own and plain errors on bad files
        raise InvalidInputError(
            f"{label}: not a readable IFC file ({exc}); export it again"
        ) from exc
    try:
        scale = float(ifcopenshell.util.unit.calculate_unit_scale(f))
    except Exception:  # no unit assignment: IFC's default unit is the metre
        scale = 1.0
    members = f.by_type("IfcMember")
    if not members:
        raise InvalidInputError(
            f"{label}: the IFC model has no IfcMember elements (the scaffold's tubes); "
            "export the scaffold's members as IfcMember"
        )

    def matrix(el: Any) -> FloatArray:
        m = np.array(ifcopenshell.util.placement.get_local_placement(el.ObjectPlacement))
        m[:3, 3] *= scale
        return m

    axes, kinds, diams = [], [], []
    for el in members:
        try:
            a, d = _member_axis(el, matrix(el), scale)
        except (AttributeError, TypeError, ValueError, IndexError) as exc:
            problems.add(f"IfcMember {el.Name or el.GlobalId}: no swept-solid axis ({exc})")
            continue
        axes.append(a)
        kinds.append(_TUBE_NAMES.get(str(el.ObjectType or "").strip().lower()))
        diams.append(d)
    boards: list[tuple[ComponentKind, Board]] = []
    for el in [*f.by_type("IfcSlab"), *f.by_type("IfcPlate")]:
        kind = ComponentKind.PLATFORM
        if el.is_a("IfcPlate"):
            name = str(el.ObjectType or "").strip().lower()
            kind = ComponentKind.BASE_PLATE if name == "base_plate" else ComponentKind.TOE_BOARD
        try:
            boards.append((kind, _board(el, matrix(el), scale)))
        except (AttributeError, TypeError, ValueError, IndexError, InvalidInputError) as exc:
            problems.add(f"{el.is_a()} {el.Name or el.GlobalId}: no rectangle solid ({exc})")
    stairs = []
    for el in f.by_type("IfcStairFlight"):
        try:
            stairs.append(_flight(el, matrix(el), scale))
        except (AttributeError, TypeError, ValueError, IndexError, InvalidInputError) as exc:
            problems.add(f"IfcStairFlight {el.Name or el.GlobalId}: unreadable ({exc})")
    if not axes:
        raise InvalidInputError(f"{label}: no IfcMember could be read as a tube")
    comps = tubes_to_components(axes, kinds=kinds, diameters=diams, boards=boards, stairs=stairs)
    model = assemble_design(
        to_design_frame(comps), metadata={"source_file": label, "format": "ifc", "schema": f.schema}
    )
    return DesignResult(model=model, problems=tuple(problems.items))


def _axis2(pl: Any, scale: float) -> FloatArray:
    """The 4x4 matrix of an IfcAxis2Placement3D (or None: identity), translation in metres."""
    m = np.eye(4)
    if pl is None:
        return m
    m[:3, 3] = np.array(pl.Location.Coordinates, dtype=np.float64)[:3] * scale
    z = np.array(pl.Axis.DirectionRatios if pl.Axis else (0, 0, 1), dtype=np.float64)
    x = np.array(pl.RefDirection.DirectionRatios if pl.RefDirection else (1, 0, 0), dtype=float)
    z = z / np.linalg.norm(z)
    x = x - (x @ z) * z
    x = x / np.linalg.norm(x)
    m[:3, 0], m[:3, 1], m[:3, 2] = x, np.cross(z, x), z
    return m


def _solid(el: Any) -> Any:
    for rep in el.Representation.Representations:
        for item in rep.Items:
            if item.is_a("IfcExtrudedAreaSolid"):
                return item
    raise ValueError("no IfcExtrudedAreaSolid in its representation")


def _member_axis(el: Any, m: FloatArray, scale: float) -> tuple[FloatArray, float]:
    solid = _solid(el)
    pos = m @ _axis2(solid.Position, scale)
    d = np.array(solid.ExtrudedDirection.DirectionRatios, dtype=np.float64)
    d = d / np.linalg.norm(d) * float(solid.Depth) * scale
    prof = solid.SweptArea
    centre = np.zeros(3)
    if getattr(prof, "Position", None) is not None:
        centre[:2] = np.array(prof.Position.Location.Coordinates, dtype=np.float64)[:2] * scale
    start = pos[:3, :3] @ centre + pos[:3, 3]
    end = start + pos[:3, :3] @ d
    radius = getattr(prof, "Radius", None)
    diameter = 2 * float(radius) * scale if radius else TUBE_DIAMETER
    return np.stack([start, end]), diameter


def _board(el: Any, m: FloatArray, scale: float) -> Board:
    solid = _solid(el)
    pos = m @ _axis2(solid.Position, scale)
    prof = solid.SweptArea
    if not prof.is_a("IfcRectangleProfileDef"):
        raise ValueError(f"its profile is a {prof.is_a()}, not a rectangle")
    c2 = np.zeros(2)
    if prof.Position is not None:
        c2 = np.array(prof.Position.Location.Coordinates, dtype=np.float64)[:2] * scale
    hx, hy = float(prof.XDim) * scale / 2, float(prof.YDim) * scale / 2
    local = np.array(
        [
            [c2[0] - hx, c2[1] - hy, 0.0, 1.0],
            [c2[0] + hx, c2[1] - hy, 0.0, 1.0],
            [c2[0] + hx, c2[1] + hy, 0.0, 1.0],
            [c2[0] - hx, c2[1] + hy, 0.0, 1.0],
        ]
    )
    corners = (pos @ local.T).T[:, :3]
    return Board(corners, thickness=float(solid.Depth) * scale)


def _flight(el: Any, m: FloatArray, scale: float) -> Stair:
    n_risers = el.NumberOfRisers
    n_treads = el.NumberOfTreads
    if n_treads is None and n_risers is None:
        raise ValueError("neither NumberOfTreads nor NumberOfRisers is set")
    n_steps = int(n_treads) if n_treads is not None else int(n_risers) - 1
    n_risers = int(n_risers) if n_risers is not None else n_steps + 1
    rise = float(el.RiserHeight) * scale
    going = float(el.TreadLength) * scale if el.TreadLength is not None else 0.0
    curve = None
    for rep in el.Representation.Representations:
        if rep.RepresentationIdentifier == "FootPrint":
            curve = next((i for i in rep.Items if i.is_a("IfcPolyline")), None)
    if curve is None:
        raise ValueError("no FootPrint polyline")
    pts = np.array([p.Coordinates[:2] for p in curve.Points], dtype=np.float64) * scale
    if len(pts) == 5 and np.allclose(pts[0], pts[-1]):
        pts = pts[:4]
    if len(pts) != 4:
        raise ValueError(f"the footprint has {len(pts)} corners, not 4")
    climb = n_risers * rise
    # corners 0, 1 are the foot (local x smaller), 3 and 2 the head above them
    z = np.where(pts[:, 0] > pts[:, 0].mean(), climb, 0.0)
    local = np.c_[pts, z, np.ones(4)]
    corners = (m @ local.T).T[:, :3]
    rise_per = climb / (n_steps + 1)
    return Stair(corners, n_steps=n_steps, rise=rise_per, going=going)
