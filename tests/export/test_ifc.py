"""IFC4 reads back with ifcopenshell: the same components, tubes (and nothing else) as
IfcMember with their role, positions within 1 mm, metres, groups per bay and lift, findings and
compliance verdicts as property sets."""

import numpy as np
import pytest

from scaffscan.errors import InvalidInputError
from scaffscan.export import IFC_CLASS, ifc_guid, write_ifc
from scaffscan.model import TUBE_KINDS, Board, Tube


@pytest.fixture(scope="module")
def ifc(scene, tmp_path_factory):
    import ifcopenshell

    path = write_ifc(scene.report, tmp_path_factory.mktemp("ifc") / "report.ifc")
    return ifcopenshell.open(str(path))


def _by_name(f):
    return {e.Name: e for e in f.by_type("IfcElement")}


def test_the_units_are_metres(ifc):
    units = [u for u in ifc.by_type("IfcSIUnit") if u.UnitType == "LENGTHUNIT"]
    assert len(units) == 1
    assert units[0].Name == "METRE"
    assert units[0].Prefix is None


def test_every_component_with_its_class_and_only_tubes_are_members(scene, ifc):
    elements = _by_name(ifc)
    model = scene.report.model
    assert set(elements) == {c.id for c in model.components}
    for c in model.components:
        e = elements[c.id]
        assert e.is_a() == IFC_CLASS[c.kind][0]
        assert (e.is_a() == "IfcMember") == (c.kind in TUBE_KINDS)
        assert e.GlobalId == ifc_guid(scene.report.input.path, c.id)
        role = e.ObjectType if e.PredefinedType == "USERDEFINED" else e.PredefinedType
        expected = {"upright": "POST", "brace": "BRACE", "raker": "STRUT"}.get(c.kind.value)
        assert role == (expected or c.kind.value)


def _world(e, local):
    import ifcopenshell.util.placement as up

    m = up.get_local_placement(e.ObjectPlacement)
    return np.asarray(local, dtype=float) @ m[:3, :3].T + m[:3, 3]


def test_positions_read_back_within_a_millimetre(scene, ifc):
    elements = _by_name(ifc)
    n_checked = 0
    for c in scene.report.model.components:
        e = elements[c.id]
        item = e.Representation.Representations[0].Items[0]
        s = c.shape
        if isinstance(s, Tube):
            assert item.is_a("IfcSweptDiskSolid")
            ends = _world(e, item.Directrix.Points.CoordList)
            assert np.abs(ends - s.axis).max() < 1e-3
            assert abs(2 * item.Radius - s.diameter) < 1e-3
        elif isinstance(s, Board):
            verts = _world(e, item.Coordinates.CoordList)
            assert np.abs(verts[:4] - s.corners).max() < 1e-3
            assert abs(np.linalg.norm(verts[4] - verts[0]) - s.thickness) < 1e-3
        else:
            verts = _world(e, item.Coordinates.CoordList)
            lo, hi = verts.min(axis=0), verts.max(axis=0)
            assert np.all(lo[:2] <= s.corners[:, :2].min(axis=0) + 1e-3)
            assert np.all(hi[:2] >= s.corners[:, :2].max(axis=0) - 1e-3)
        n_checked += 1
    assert n_checked == len(scene.report.model)


def test_findings_and_compliance_are_property_sets(scene, ifc):
    import ifcopenshell.util.element as ue

    f0 = scene.report.findings[0]
    e = _by_name(ifc)[f0.components[0]]
    psets = ue.get_psets(e)
    p = psets["Scaffscan_Finding_1"]
    assert (p["Defect"], p["Severity"], p["Measured"], p["Limit"]) == (
        f0.defect, f0.severity.value, f0.measured, f0.limit,
    )  # fmt: skip
    assert psets["Scaffscan_Component"]["Status"] == "finding"
    up = scene.report.extra["compliance"]["items"][0]["as_built"]
    assert ue.get_psets(_by_name(ifc)[up])["Scaffscan_Compliance"]["Status"] == "present"
    # the finding that names no component sits on its bay's lift group
    groups = {g.Name: g for g in ifc.by_type("IfcGroup")}
    f1 = scene.report.findings[1]
    holder = groups.get(f"bay {f1.bay} lift {f1.lift}") or groups[f"bay {f1.bay}"]
    assert ue.get_psets(holder)["Scaffscan_Finding_2"]["Defect"] == f1.defect


def test_components_are_grouped_per_bay(scene, ifc):
    groups = {g.Name: g for g in ifc.by_type("IfcGroup")}
    assert any(c.bay for c in scene.report.model.components)
    for b in scene.report.model.bays:
        members = {c.id for c in scene.report.model.components if c.bay == b.id}
        g = groups[f"bay {b.id}"]
        got = {o.Name for rel in g.IsGroupedBy for o in rel.RelatedObjects}
        assert got == members


def test_a_missing_folder_is_refused_and_nothing_written(scene, tmp_path):
    with pytest.raises(InvalidInputError, match="does not exist"):
        write_ifc(scene.report, tmp_path / "no" / "r.ifc")
    assert list(tmp_path.iterdir()) == []
