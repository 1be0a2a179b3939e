"""IFC4 through ifcopenshell's API: the as-built scaffold for BIM tools.

Tubes (uprights, ledgers, transoms, guardrails, braces, rakers), and nothing else, are
``IfcMember`` with their role (``PredefinedType`` POST, BRACE, STRUT or USERDEFINED with the
role as ``ObjectType``), swept-disk solids of their diameter along their axis; platforms are
``IfcSlab``, toe-boards and base plates ``IfcPlate`` (boxes of their thickness), stairs
``IfcStair`` (treads and stringers). Every element is contained in the ``IfcSite``, placed at
the scene origin (``Scaffscan_Export.Origin``, metres) with its geometry relative to it, and
grouped per bay and per lift (``IfcGroup``). Each carries ``Scaffscan_Component`` (id, kind,
status, bay, lift, points), one ``Scaffscan_Finding_<n>`` per finding that names it, and
``Scaffscan_Compliance`` where a design was checked. Lengths are metres
(``unit.add_si_unit``). GlobalIds are stable (:func:`~scaffscan.export.ifc_guid`).
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from scaffscan.export._common import ExportScene, component_mesh, scene_of
from scaffscan.model import BOARD_KINDS, Board, Component, ComponentKind, Finding, Report, Tube
from scaffscan.report import atomic_output

__all__ = ["IFC_CLASS", "build_ifc", "write_ifc"]

IFC_CLASS: Mapping[ComponentKind, tuple[str, str]] = {
    ComponentKind.UPRIGHT: ("IfcMember", "POST"),
    ComponentKind.LEDGER: ("IfcMember", "USERDEFINED"),
    ComponentKind.TRANSOM: ("IfcMember", "USERDEFINED"),
    ComponentKind.GUARDRAIL: ("IfcMember", "USERDEFINED"),
    ComponentKind.BRACE: ("IfcMember", "BRACE"),
    ComponentKind.RAKER: ("IfcMember", "STRUT"),
    ComponentKind.PLATFORM: ("IfcSlab", "USERDEFINED"),
    ComponentKind.TOE_BOARD: ("IfcPlate", "USERDEFINED"),
    ComponentKind.BASE_PLATE: ("IfcPlate", "USERDEFINED"),
    ComponentKind.STAIR: ("IfcStair", "USERDEFINED"),
}
"""The IFC class and ``PredefinedType`` of each kind (USERDEFINED ones name the kind in
``ObjectType``)."""


def _board_box(b: Board) -> tuple[list[list[float]], list[list[int]]]:
    """A board's box: the four corners of its top face, then the same lowered by thickness."""
    top = np.asarray(b.corners)
    n = np.cross(top[1] - top[0], top[3] - top[0])
    n = n / max(float(np.linalg.norm(n)), 1e-12)
    if n[2] < 0:
        n = -n
    bottom = top - n * b.thickness
    verts = np.vstack([top, bottom]).tolist()
    faces = [[0, 1, 2, 3], [7, 6, 5, 4], [0, 4, 5, 1], [1, 5, 6, 2], [2, 6, 7, 3], [3, 7, 4, 0]]
    return verts, faces


def _finding_props(f: Finding) -> dict[str, Any]:
    props: dict[str, Any] = {
        "Rule": f.rule,
        "Defect": f.defect,
        "Severity": f.severity.value,
        "Message": f.message,
    }
    for name, value in (
        ("Clause", f.clause),
        ("Bay", f.bay),
        ("Lift", f.lift),
        ("Measured", f.measured),
        ("Limit", f.limit),
        ("Unit", f.unit),
    ):
        if value is not None:
            props[name] = value
    return props


class _Writer:
    def __init__(self, scene: ExportScene, *, millimetres: bool = False) -> None:
        import ifcopenshell
        import ifcopenshell.api
        from ifcopenshell.util.shape_builder import ShapeBuilder

        self.scene = scene
        self.api = ifcopenshell.api
        self.f = ifcopenshell.file(schema="IFC4")
        f, run = self.f, ifcopenshell.api.run
        self.project = run("root.create_entity", f, ifc_class="IfcProject", name="scaffscan")
        prefix = "MILLI" if millimetres else None
        length = run("unit.add_si_unit", f, unit_type="LENGTHUNIT", prefix=prefix)
        self.is_si = not millimetres
        run("unit.assign_unit", f, units=[length])
        model = run("context.add_context", f, context_type="Model")
        self.body = run(
            "context.add_context",
            f,
            context_type="Model",
            context_identifier="Body",
            target_view="MODEL_VIEW",
            parent=model,
        )
        self.site = run("root.create_entity", f, ifc_class="IfcSite", name="scaffold site")
        run("aggregate.assign_object", f, products=[self.site], relating_object=self.project)
        self.builder = ShapeBuilder(f)
        self.placement = np.eye(4)
        self.placement[:3, 3] = scene.origin

    def run(self, usecase: str, **kw: Any) -> Any:
        return self.api.run(usecase, self.f, **kw)

    def element(self, i: int, c: Component, guid: str, status: str) -> Any:
        cls, predefined = IFC_CLASS[c.kind]
        el = self.run("root.create_entity", ifc_class=cls, predefined_type=predefined, name=c.id)
        el.GlobalId = guid
        if predefined == "USERDEFINED":
            el.ObjectType = c.kind.value
        self.run(
            "geometry.edit_object_placement",
            product=el,
            matrix=self.placement.copy(),
            is_si=self.is_si,
        )
        o = self.scene.origin
        s = c.shape
        if isinstance(s, Tube):
            curve = self.builder.polyline([tuple(s.start - o), tuple(s.end - o)])
            solid = self.builder.create_swept_disk_solid(curve, s.diameter / 2)
            rep = self.builder.get_representation(self.body, [solid])
        elif c.kind in BOARD_KINDS and isinstance(s, Board):
            verts, faces = _board_box(s)
            rel = (np.asarray(verts) - o).tolist()
            rep = self.run(
                "geometry.add_mesh_representation",
                context=self.body,
                unit_scale=1.0,  # the coordinates are already in the file's unit
                vertices=[rel],
                faces=[faces],
            )
        else:
            v, t = component_mesh(self.scene, i)
            rep = self.run(
                "geometry.add_mesh_representation",
                context=self.body,
                unit_scale=1.0,  # the coordinates are already in the file's unit
                vertices=[(v - o).tolist()],
                faces=[t.tolist()],
            )
        self.run("geometry.assign_representation", product=el, representation=rep)
        props: dict[str, Any] = {"Id": c.id, "Kind": c.kind.value, "Status": status}
        props["NPoints"] = int(c.n_points)
        props["Confidence"] = float(c.confidence)
        if c.bay is not None:
            props["Bay"] = c.bay
        if c.lift is not None:
            props["Lift"] = int(c.lift)
        if isinstance(s, Tube):
            props.update(Diameter=float(s.diameter), Length=float(s.length))
        self.pset(el, "Scaffscan_Component", props)
        return el

    def pset(self, product: Any, name: str, props: Mapping[str, Any]) -> None:
        pset = self.run("pset.add_pset", product=product, name=name)
        self.run("pset.edit_pset", pset=pset, properties=dict(props))

    def group(self, name: str, members: list[Any]) -> Any:
        g = self.run("group.add_group", name=name)
        if members:
            self.run("group.assign_group", products=members, group=g)
        return g


def build_ifc(report: Report, *, millimetres: bool = False) -> Any:
    """The IFC4 ``ifcopenshell.file`` of ``report`` (see the module docstring); with
    ``millimetres`` the file's length unit is the millimetre and ``report`` must already be in
    millimetres (the FreeCAD export's way)."""
    scene = scene_of(report)
    w = _Writer(scene, millimetres=millimetres)
    model = report.model
    rows = zip(model.components, scene.guids, scene.statuses, strict=True)
    elements = [w.element(i, c, g, s) for i, (c, g, s) in enumerate(rows)]
    by_id = {c.id: el for c, el in zip(model.components, elements, strict=True)}
    if elements:
        w.run("spatial.assign_container", products=elements, relating_structure=w.site)
    w.pset(w.site, "Scaffscan_Export", {"Origin": ", ".join(f"{x:.3f}" for x in scene.origin)})
    bay_groups: dict[str, Any] = {}
    lift_groups: dict[tuple[str, int], Any] = {}
    for b in model.bays:
        members = [by_id[c.id] for c in model.components if c.bay == b.id]
        bay_groups[b.id] = w.group(f"bay {b.id}", members)
        lifts = sorted({c.lift for c in model.components if c.bay == b.id and c.lift is not None})
        for lf in lifts:
            inside = [by_id[c.id] for c in model.components if c.bay == b.id and c.lift == lf]
            lift_groups[(b.id, lf)] = w.group(f"bay {b.id} lift {lf}", inside)
    for i, f in enumerate(report.findings):
        targets = [by_id[cid] for cid in f.components if cid in by_id]
        if not targets and f.bay is not None:
            key = (f.bay, f.lift) if f.lift is not None else None
            g = lift_groups.get(key) if key is not None else None
            g = g or bay_groups.get(f.bay)
            targets = [g] if g is not None else []
        for t in targets:
            w.pset(t, f"Scaffscan_Finding_{i + 1}", _finding_props(f))
    comp = report.extra.get("compliance")
    if isinstance(comp, Mapping):
        for it in comp.get("items", []):
            target = by_id.get(str(it.get("as_built")))
            if target is None:
                continue
            props = {"DesignId": it.get("design_id") or "", "Status": it.get("status", "")}
            for k, v in (it.get("deviation") or {}).items():
                props[f"Deviation_{k}"] = float(v)
            w.pset(target, "Scaffscan_Compliance", props)
    return w.f


def write_ifc(report: Report, path: str | os.PathLike[str]) -> Path:
    """Write ``report`` as IFC4 (metres) to ``path``, atomically; returns the path."""
    f = build_ifc(report)
    target = Path(path)
    with atomic_output(target) as tmp:
        f.write(str(tmp))
    return target
