"""FreeCAD .FCStd without FreeCAD: Document.xml names every component as a Part::Feature,
grouped by kind and bay, and each one's BREP shape lies where the component is, in millimetres,
within 1 mm. Where FreeCAD's command-line interpreter is installed it opens the file."""

import re
import shutil
import subprocess
import xml.etree.ElementTree as ET
import zipfile

import numpy as np
import pytest

from scaffscan.export import write_fcstd
from scaffscan.model import Board, Tube

_NUM = r"[-+]?\d+(?:\.\d*)?(?:[eE][-+]?\d+)?"


@pytest.fixture(scope="module")
def fcstd(scene, tmp_path_factory):
    return write_fcstd(scene.report, tmp_path_factory.mktemp("fcstd") / "report.FCStd")


def _vertices(brep: str) -> np.ndarray:
    """The points of the BREP's vertices (``Ve``: tolerance, then x y z)."""
    lines = brep.splitlines()
    pts = [
        [float(v) for v in lines[i + 2].split()] for i, ln in enumerate(lines) if ln.strip() == "Ve"
    ]
    assert pts, "no vertex in the shape"
    assert all(
        re.fullmatch(rf"{_NUM} {_NUM} {_NUM}", lines[i + 2].strip())
        for i, ln in enumerate(lines)
        if ln.strip() == "Ve"
    )
    return np.array(pts)


def test_every_component_is_a_part_with_its_shape(scene, fcstd):
    z = zipfile.ZipFile(fcstd)
    doc = ET.fromstring(z.read("Document.xml"))
    objects = {o.get("name"): o.get("type") for o in doc.find("Objects").iter("Object")}
    data = {o.get("name"): o for o in doc.find("ObjectData").iter("Object")}
    labels = {}
    for name, o in data.items():
        props = {p.get("name"): p for p in o.iter("Property")}
        labels[props["Label"].find("String").get("value")] = (name, props)
    for c in scene.report.model.components:
        name, props = labels[c.id]
        assert objects[name] == "Part::Feature"
        part = props["Shape"].find("Part").get("file")
        assert part in z.namelist()
        assert c.kind.value in props["Label2"].find("String").get("value")


def test_parts_are_grouped_by_kind_then_bay(scene, fcstd):
    doc = ET.fromstring(zipfile.ZipFile(fcstd).read("Document.xml"))
    data = {o.get("name"): o for o in doc.find("ObjectData").iter("Object")}

    def label(o):
        return (
            next(p for p in o.iter("Property") if p.get("name") == "Label")
            .find("String")
            .get("value")
        )

    def children(o):
        links = [p for p in o.iter("Property") if p.get("name") == "Group"]
        return [x.get("value") for x in links[0].iter("Link")] if links else []

    kinds = {c.kind.value for c in scene.report.model.components}
    top = {label(o): o for o in data.values() if label(o) in kinds}
    assert set(top) == kinds
    for kind, group in top.items():
        members = {label(data[m]) for sub in children(group) for m in children(data[sub])}
        assert members == {c.id for c in scene.report.model.components if c.kind.value == kind}
        for sub in children(group):
            bay = label(data[sub]).removeprefix(f"{kind} ")
            for m in children(data[sub]):
                c = scene.report.model[label(data[m])]
                assert (c.bay or "no bay") == bay


def test_shapes_lie_where_the_components_are_in_millimetres(scene, fcstd):
    z = zipfile.ZipFile(fcstd)
    for c in scene.report.model.components:
        v = _vertices(z.read(f"{c.id}.brp").decode()) / 1000.0  # back to metres
        s = c.shape
        if isinstance(s, Tube):
            # the vertices lie on the end circles: one tube radius from an axis end
            d = np.min(np.linalg.norm(v[:, None, :] - s.axis[None], axis=2), axis=1)
            assert np.abs(d - s.diameter / 2).max() < 1e-3, c.id
        elif isinstance(s, Board):
            d = np.min(np.linalg.norm(s.corners[:, None, :] - v[None], axis=2), axis=1)
            assert d.max() < 1e-3, c.id  # each top corner is a vertex of the box
        else:
            lo, hi = v.min(axis=0), v.max(axis=0)
            assert np.all(lo[:2] <= s.corners[:, :2].min(axis=0) + 1e-3)
            assert np.all(hi[:2] >= s.corners[:, :2].max(axis=0) - 1e-3)


_FREECAD = shutil.which("freecadcmd") or shutil.which("FreeCADCmd")


@pytest.mark.slow
@pytest.mark.skipif(_FREECAD is None, reason="FreeCAD is not installed (optional, 1.4 GB)")
def test_freecad_opens_it(scene, fcstd, tmp_path):
    script = tmp_path / "open.py"
    script.write_text(
        "import FreeCAD\n"
        f"d = FreeCAD.openDocument({str(fcstd)!r})\n"
        "parts = [o for o in d.Objects if o.TypeId == 'Part::Feature' and o.Shape.isValid()]\n"
        "print('PARTS', len(parts))\n"
    )
    out = subprocess.run(
        [_FREECAD, str(script)], capture_output=True, text=True, timeout=300, check=False
    )
    assert f"PARTS {len(scene.report.model)}" in out.stdout + out.stderr
