"""IFC designs read back into the design: generate, write, read, compare with truth."""

from __future__ import annotations

import ifcopenshell
import pytest

from scaffscan.drawing import design_origin, read_ifc_design
from scaffscan.errors import InvalidInputError
from scaffscan.evaluate import match_components
from scaffscan.geometry import RigidTransform
from scaffscan.model import ComponentKind
from scaffscan.synth import generate_scaffold, write_design_ifc

CASES = {
    "2x1-stair": {"n_bays": 2, "n_lifts": 1, "stair": True},
    "3x2-stair": {"n_bays": 3, "n_lifts": 2, "stair": True},
    "4x3-start": {"n_bays": 4, "n_lifts": 3, "stair": True, "stair_position": "start"},
    "6x2-plain": {"n_bays": 6, "n_lifts": 2, "stair": False},
    "3x2-jitter": {"n_bays": 3, "n_lifts": 2, "jitter": 0.01, "rng": 3},
    "1x1-7steps": {"n_bays": 1, "n_lifts": 1, "stair": True, "rise": 0.25},
}


def _check(design, model, *, tol=0.001):
    truth = model.transformed(RigidTransform(translation=-design_origin(model)))
    assert design.counts() == truth.counts()
    m = match_components(design, truth)
    assert m.unmatched_detected == ()
    assert m.unmatched_truth == ()
    assert m.pairs
    assert all(p.same_kind for p in m.pairs)
    for p in m.pairs:
        d = p.deviations
        if p.family == "tube":
            assert d["position"] < tol, p
            assert abs(d["length"]) < tol, p
        elif p.family == "board":
            assert max(d["centre"], abs(d["length"]), abs(d["width"])) < 0.010, p
        else:
            assert d["steps"] == 0, p
            assert d["centre"] < tol, p


@pytest.mark.parametrize("unit", ["mm", "m"])
@pytest.mark.parametrize("case", list(CASES))
def test_round_trip(tmp_path, case, unit):
    model = generate_scaffold(**CASES[case])
    path = tmp_path / f"{case}.ifc"
    write_design_ifc(model, path, length_unit=unit)
    res = read_ifc_design(path)
    assert res.problems == ()
    assert res.model.metadata["format"] == "ifc"
    _check(res.model, model)


def test_the_file_follows_the_convention(tmp_path):
    model = generate_scaffold(n_bays=1, n_lifts=1, stair=True, rise=0.25)
    path = tmp_path / "s.ifc"
    write_design_ifc(model, path)
    f = ifcopenshell.open(str(path))
    assert f.schema == "IFC4"
    (unit,) = f.by_type("IfcSIUnit")
    assert (unit.UnitType, unit.Prefix, unit.Name) == ("LENGTHUNIT", "MILLI", "METRE")
    for t in ("IfcProject", "IfcSite", "IfcBuilding", "IfcBuildingStorey", "IfcStair"):
        assert len(f.by_type(t)) == 1, t
    kinds = {m.ObjectType for m in f.by_type("IfcMember")}
    assert kinds == {"upright", "ledger", "transom", "guardrail", "brace", "raker"}
    (flight,) = f.by_type("IfcStairFlight")
    assert (flight.NumberOfRisers, flight.NumberOfTreads) == (8, 7)
    assert flight.RiserHeight == pytest.approx(250.0)
    plates = {p.ObjectType for p in f.by_type("IfcPlate")}
    assert plates == {"toe_board", "base_plate"}
    assert {s.PredefinedType for s in f.by_type("IfcSlab")} == {"FLOOR"}
    solid = f.by_type("IfcMember")[0].Representation.Representations[0].Items[0]
    assert solid.SweptArea.is_a("IfcCircleHollowProfileDef")
    assert solid.SweptArea.Radius == pytest.approx(24.15)


def test_members_without_a_kind_are_classified_by_direction(tmp_path):
    model = generate_scaffold(n_bays=3, n_lifts=2, stair=True)
    path = tmp_path / "s.ifc"
    write_design_ifc(model, path)
    f = ifcopenshell.open(str(path))
    for m in f.by_type("IfcMember"):
        m.ObjectType = None
    f.write(str(path))
    design = read_ifc_design(path).model
    _check(design, model)
    assert design.counts()[ComponentKind.GUARDRAIL.value] == model.counts()["guardrail"]


def test_bad_files_are_clear_errors(tmp_path):
    corrupt = tmp_path / "corrupt.ifc"
    corrupt.write_text("ISO-10303-21;\nHEADER;\nthis is not STEP\n")
    with pytest.raises(InvalidInputError, match=r"corrupt\.ifc: not a readable IFC"):
        read_ifc_design(corrupt)
    empty = tmp_path / "empty.ifc"
    empty.write_bytes(b"")
    with pytest.raises(InvalidInputError, match="empty"):
        read_ifc_design(empty)
    f = ifcopenshell.file(schema="IFC4")
    f.createIfcProject(ifcopenshell.guid.new(), None, "nothing", None, None, None, None, None, None)
    bare = tmp_path / "bare.ifc"
    f.write(str(bare))
    with pytest.raises(InvalidInputError, match=r"bare\.ifc: the IFC model has no IfcMember"):
        read_ifc_design(bare)


def test_an_unreadable_member_is_a_problem_with_recover(tmp_path):
    model = generate_scaffold(n_bays=2, n_lifts=1, stair=False)
    path = tmp_path / "s.ifc"
    write_design_ifc(model, path)
    f = ifcopenshell.open(str(path))
    member = f.by_type("IfcMember")[0]
    member.Representation = None
    f.write(str(path))
    with pytest.raises(InvalidInputError, match=r"s\.ifc: IfcMember U1"):
        read_ifc_design(path)
    res = read_ifc_design(path, recover=True)
    assert len(res.problems) == 1
    assert len(res.model.of_kind("upright")) + 1 == len(model.of_kind("upright"))
