"""FreeCAD ``.FCStd`` without FreeCAD: a zip of ``Document.xml`` and one BREP shape a component.

The solids are those of the IFC export (swept-disk tubes, board boxes, stair treads and
stringers), built in millimetres (FreeCAD's unit) and turned into OpenCASCADE BREP text by
ifcopenshell's geometry kernel, in the report's frame (site-grid coordinates stay). Each
component is a ``Part::Feature`` named and labelled by its id, its description (``Label2``) the
kind, status and bay; they are grouped by kind (``App::DocumentObjectGroup`` "upright", ...)
and, inside, by bay ("upright B1", ...).
"""

from __future__ import annotations

import os
import re
import xml.etree.ElementTree as ET
import zipfile
from collections import defaultdict
from dataclasses import replace
from pathlib import Path
from typing import Any

from scaffscan.export._ifc import build_ifc
from scaffscan.model import Component, Report, ScaffoldModel
from scaffscan.report import atomic_output, component_statuses

__all__ = ["write_fcstd"]

_MM = 1000.0
_LENGTH_ATTRS = ("tread_size", "stringer_section")


def _to_mm(model: ScaffoldModel) -> ScaffoldModel:
    """The model in millimetres, stair part sizes (attributes in metres) included."""
    mm = model.scaled(_MM)

    def attrs(c: Component) -> Component:
        extra = {k: [float(v) * _MM for v in c.attrs[k]] for k in _LENGTH_ATTRS if k in c.attrs}
        return replace(c, attrs={**c.attrs, **extra}) if extra else c

    return mm.with_components(attrs(c) for c in mm.components)


def _name(text: str, taken: set[str]) -> str:
    """A FreeCAD object name: letters, digits and underscores, not starting with a digit."""
    base = re.sub(r"[^A-Za-z0-9_]", "_", text) or "Object"
    if base[0].isdigit():
        base = f"_{base}"
    name, i = base, 1
    while name in taken:
        i += 1
        name = f"{base}{i:03d}"
    taken.add(name)
    return name


def _prop(parent: ET.Element, name: str, kind: str) -> ET.Element:
    return ET.SubElement(parent, "Property", name=name, type=kind)


def _string(parent: ET.Element, name: str, value: str) -> None:
    ET.SubElement(_prop(parent, name, "App::PropertyString"), "String", value=value)


def _placement(parent: ET.Element) -> None:
    ET.SubElement(
        _prop(parent, "Placement", "App::PropertyPlacement"),
        "PropertyPlacement",
        Px="0", Py="0", Pz="0", Q0="0", Q1="0", Q2="0", Q3="1", A="0", Ox="0", Oy="0", Oz="1",
    )  # fmt: skip


def _breps(report: Report) -> dict[str, str]:
    """Component id -> BREP text (millimetres, the report's frame)."""
    import ifcopenshell.geom

    f = build_ifc(replace(report, model=_to_mm(report.model)), millimetres=True)
    settings = ifcopenshell.geom.settings()  # type: ignore[no-untyped-call]
    settings.set("iterator-output", ifcopenshell.geom.settings.SERIALIZED)
    settings.set("use-world-coords", True)
    settings.set("convert-back-units", True)
    out: dict[str, str] = {}
    for el in f.by_type("IfcElement"):
        shape: Any = ifcopenshell.geom.create_shape(settings, el)
        out[str(el.Name)] = str(shape.geometry.brep_data)
    return out


def _document(objects: list[dict[str, Any]]) -> bytes:
    doc = ET.Element("Document", SchemaVersion="4", ProgramVersion="0.21", FileVersion="1")
    props = ET.SubElement(doc, "Properties", Count="1", TransientCount="0")
    _string(props, "Label", "scaffold")
    objs = ET.SubElement(doc, "Objects", Count=str(len(objects)), Dependencies="1")
    for o in objects:
        deps = ET.SubElement(objs, "ObjectDeps", Name=o["name"], Count=str(len(o["children"])))
        for child in o["children"]:
            ET.SubElement(deps, "Dep", Name=child)
    for i, o in enumerate(objects, start=1):
        ET.SubElement(objs, "Object", type=o["type"], name=o["name"], id=str(i))
    data = ET.SubElement(doc, "ObjectData", Count=str(len(objects)))
    for o in objects:
        obj = ET.SubElement(data, "Object", name=o["name"])
        n = 4 if o["type"] == "Part::Feature" else 3
        props = ET.SubElement(obj, "Properties", Count=str(n), TransientCount="0")
        _string(props, "Label", o["label"])
        _string(props, "Label2", o["label2"])
        if o["type"] == "Part::Feature":
            _placement(props)
            ET.SubElement(_prop(props, "Shape", "Part::PropertyPartShape"), "Part", file=o["file"])
        else:
            links = ET.SubElement(
                _prop(props, "Group", "App::PropertyLinkList"),
                "LinkList",
                count=str(len(o["children"])),
            )
            for child in o["children"]:
                ET.SubElement(links, "Link", value=child)
    ET.indent(doc)
    text: bytes = ET.tostring(doc, encoding="utf-8", xml_declaration=True)
    return text


def write_fcstd(report: Report, path: str | os.PathLike[str]) -> Path:
    """Write ``report``'s as-built model as a FreeCAD document (``.FCStd``), atomically."""
    breps = _breps(report)
    taken: set[str] = set()
    parts: list[dict[str, Any]] = []
    groups: dict[str, dict[str, list[str]]] = defaultdict(lambda: defaultdict(list))
    for c, status in zip(report.model.components, component_statuses(report), strict=True):
        name = _name(c.id, taken)
        where = f", bay {c.bay}" if c.bay else ""
        parts.append(
            {
                "type": "Part::Feature",
                "name": name,
                "label": c.id,
                "label2": f"{c.kind.value}, {status}{where}",
                "file": f"{name}.brp",
                "brep": breps[c.id],
                "children": [],
            }
        )
        groups[c.kind.value][c.bay or "no bay"].append(name)
    group_objs: list[dict[str, Any]] = []
    for kind, by_bay in groups.items():
        subs = []
        for bay, members in by_bay.items():
            sub_name = _name(f"{kind}_{bay}", taken)
            subs.append(sub_name)
            group_objs.append(
                {
                    "type": "App::DocumentObjectGroup",
                    "name": sub_name,
                    "label": f"{kind} {bay}",
                    "label2": f"{len(members)} {kind}",
                    "children": members,
                }
            )
        group_objs.append(
            {
                "type": "App::DocumentObjectGroup",
                "name": _name(kind, taken),
                "label": kind,
                "label2": f"every {kind}",
                "children": subs,
            }
        )
    objects = group_objs + parts
    target = Path(path)
    with atomic_output(target) as tmp, zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("Document.xml", _document(objects))
        for p in parts:
            z.writestr(p["file"], p["brep"])
    return target
