"""BCF 3.0: one topic per finding, valid against buildingSMART's published schemas (the XSDs
of BCF-XML release_3_0, kept unmodified in bcf-3.0/), with a viewpoint looking at the place
and the IFC GUIDs of the finding's components, the same GUIDs as the IFC file."""

import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np
import pytest

from scaffscan.export import ifc_guid, write_bcf, write_ifc

XSD = Path(__file__).parent / "bcf-3.0"


@pytest.fixture(scope="module")
def bcf(scene, tmp_path_factory):
    return zipfile.ZipFile(write_bcf(scene.report, tmp_path_factory.mktemp("bcf") / "r.bcf"))


def _schema(name):
    import xmlschema  # a dev dependency

    return xmlschema.XMLSchema(str(XSD / f"{name}.xsd"))


def test_every_file_is_valid_against_the_bcf_3_schemas(bcf):
    names = bcf.namelist()
    assert "bcf.version" in names
    for name in names:
        if name == "bcf.version":
            kind = "version"
        elif name == "extensions.xml":
            kind = "extensions"
        elif name.endswith("markup.bcf"):
            kind = "markup"
        else:
            assert name.endswith("viewpoint.bcfv")
            kind = "visinfo"
        _schema(kind).validate(bcf.read(name).decode("utf-8"))
    assert ET.fromstring(bcf.read("bcf.version")).get("VersionId") == "3.0"


def test_one_topic_per_finding_with_its_viewpoint(scene, bcf):
    markups = sorted(n for n in bcf.namelist() if n.endswith("markup.bcf"))
    assert len(markups) == len(scene.report.findings)
    key = scene.report.input.path
    seen = set()
    for name in markups:
        topic = ET.fromstring(bcf.read(name)).find("Topic")
        folder = name.split("/")[0]
        assert topic.get("Guid") == folder
        desc = topic.findtext("Description")
        f = next(f for f in scene.report.findings if f.message in desc)
        seen.add(f.rule)
        assert topic.findtext("Priority") == f.severity.value
        assert f.clause in [x.text for x in topic.find("Labels")]
        vp = ET.fromstring(bcf.read(f"{folder}/viewpoint.bcfv"))
        cam = vp.find("PerspectiveCamera")
        eye = np.array([float(cam.find("CameraViewPoint").findtext(a)) for a in "XYZ"])
        look = np.array([float(cam.find("CameraDirection").findtext(a)) for a in "XYZ"])
        # the camera looks at the finding's place: the place lies on its line of sight
        to = f.location - eye
        assert np.linalg.norm(np.cross(to, look / np.linalg.norm(look))) < 1e-6
        assert to @ look > 0
        guids = [c.get("IfcGuid") for c in vp.iter("Component")]
        assert guids == [ifc_guid(key, cid) for cid in f.components]
    assert seen == {f.rule for f in scene.report.findings}


def test_the_guids_name_the_ifc_objects(scene, bcf, tmp_path):
    import ifcopenshell

    ifc = ifcopenshell.open(str(write_ifc(scene.report, tmp_path / "r.ifc")))
    in_ifc = {e.GlobalId for e in ifc.by_type("IfcElement")}
    named = {c.get("IfcGuid") for n in bcf.namelist() if n.endswith(".bcfv")
             for c in ET.fromstring(bcf.read(n)).iter("Component")}  # fmt: skip
    assert named
    assert named <= in_ifc
