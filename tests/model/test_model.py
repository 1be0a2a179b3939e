import json

import jsonschema
import numpy as np
import pytest

from scaffscan.errors import InvalidInputError, MissingFieldError
from scaffscan.geometry import RigidTransform
from scaffscan.model import (
    Bay,
    Board,
    Component,
    ComponentKind,
    Finding,
    InputInfo,
    Lift,
    Report,
    ScaffoldModel,
    SemanticClass,
    Severity,
    Stair,
    Tube,
    report_schema,
    semantic_class,
)


def _model():
    deck = [[0, 0.3, 2.0], [2.07, 0.3, 2.0], [2.07, 1.03, 2.0], [0, 1.03, 2.0]]
    plank = [[0, 0.3, 2.0], [2.07, 0.3, 2.0], [2.07, 0.62, 2.0], [0, 0.62, 2.0]]
    comps = [
        Component("U1", "upright", Tube([0, 0.3, 0.15], [0, 0.3, 3.0]), n_points=120),
        Component("L1", "ledger", Tube([0, 0.3, 2.0], [2.07, 0.3, 2.0]), bay="B1", lift=1),
        Component(
            "P1", "platform", Board(deck, thickness=0.05, planks=(Board(plank),)), bay="B1", lift=1
        ),
        Component(
            "TB1",
            "toe_board",
            Board([[0, 1.03, 2], [2, 1.03, 2], [2, 1.03, 2.15], [0, 1.03, 2.15]]),
        ),
        Component(
            "S1",
            "stair",
            Stair([[3, 0.3, 0], [3.7, 0.3, 0], [3.7, 2.3, 2], [3, 2.3, 2]], 9, 0.2, 0.25),
        ),
    ]
    bays = [
        Bay(
            "B1", [[0, 0.3, 0], [2.07, 0.3, 0], [2.07, 1.03, 0], [0, 1.03, 0]], [Lift(1, 2.0, "P1")]
        )
    ]
    return ScaffoldModel(comps, bays, source="truth", metadata={"seed": 3})


def test_shapes_and_derived_values():
    m = _model()
    assert m["U1"].shape.length == pytest.approx(2.85)
    assert m["U1"].shape.tilt_deg == 0.0
    assert m["L1"].shape.tilt_deg == pytest.approx(90.0)
    p = m["P1"].shape
    assert (p.length, p.width) == pytest.approx((2.07, 0.73))
    assert p.tilt_deg == pytest.approx(0.0)
    assert m["TB1"].shape.tilt_deg == pytest.approx(90.0)
    assert m["TB1"].shape.width == pytest.approx(0.15)
    np.testing.assert_allclose(m["S1"].shape.direction, [0, 1, 0])
    assert m.counts() == {"upright": 1, "ledger": 1, "platform": 1, "toe_board": 1, "stair": 1}
    assert semantic_class(ComponentKind.TOE_BOARD) is SemanticClass.PLATFORM
    assert m.index_of("P1") == 2


def test_report_round_trip_and_schema():
    m = _model()
    f = Finding(
        rule="platform.present",
        defect="missing_platform",
        severity=Severity.CRITICAL,
        location=[1, 0.6, 2],
        bay="B1",
        lift=1,
        measured=0,
        limit=1,
        unit="count",
        message="no platform",
    )
    rep = Report(m, findings=(f,), input=InputInfo("site.las", "las", 1000))
    doc = json.loads(json.dumps(rep.to_dict()))
    jsonschema.validate(doc, report_schema())
    assert doc["schema"] == "scaffscan.report/1"
    assert doc["components"][0]["axis"] == [[0, 0.3, 0.15], [0, 0.3, 3.0]]
    back = Report.from_dict(doc)
    assert back.model.counts() == m.counts()
    assert back.findings[0].message == f.message
    assert back.findings[0].severity is Severity.CRITICAL
    np.testing.assert_allclose(back.findings[0].location, f.location)
    assert back.model["P1"].shape.planks[0].width == pytest.approx(0.32)
    assert back.model.bays[0].lifts[0].platform == "P1"
    assert back.input == rep.input


def test_schema_rejects_a_tube_without_axis():
    doc = Report(_model()).to_dict()
    del doc["components"][0]["axis"]
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(doc, report_schema())


def test_transform_moves_every_component_and_bay():
    m = _model()
    T = RigidTransform.from_yaw_deg(30, translation=[835000, 817000, 10])
    moved = m.transformed(T)
    np.testing.assert_allclose(moved["U1"].shape.start, T.apply([m["U1"].shape.start])[0])
    assert moved["P1"].shape.length == pytest.approx(2.07)
    assert moved.bays[0].lifts[0].z == pytest.approx(12.0)
    np.testing.assert_allclose(
        moved["P1"].shape.planks[0].corners, T.apply(m["P1"].shape.planks[0].corners)
    )


def test_model_misuse():
    t = Tube([0, 0, 0], [0, 0, 1])
    with pytest.raises(InvalidInputError, match="unique"):
        ScaffoldModel([Component("A", "upright", t), Component("A", "upright", t)])
    with pytest.raises(InvalidInputError, match="unknown component kind"):
        Component("A", "scaffold_pole", t)
    with pytest.raises(InvalidInputError, match="needs a Board"):
        Component("A", "platform", t)
    with pytest.raises(InvalidInputError, match="must differ"):
        Tube([1, 1, 1], [1, 1, 1])
    with pytest.raises(MissingFieldError, match="no component 'B'"):
        ScaffoldModel([Component("A", "upright", t)])["B"]


@pytest.mark.parametrize("size", [None, [0.0, 0.22], [0.6, 0.22], [0.6, 0.22, 0.04]])
def test_a_detected_stair_meshes_whatever_tread_size_it_carries(size):
    """Detection writes ``tread_size`` [width, depth] (width 0 when the ends were not seen), the
    simulator [width, depth, thickness]: both mesh, treads and stringers inside the footprint."""
    from scaffscan.model import Component, ScaffoldModel, Stair, mesh_scaffold

    corners = [[0, 0, 0], [0.7, 0, 0], [0.7, 2.0, 2.0], [0, 2.0, 2.0]]
    attrs = {} if size is None else {"tread_size": size}
    stair = Component("S1", "stair", Stair(corners, n_steps=9, rise=0.2, going=0.22), attrs=attrs)
    mesh = mesh_scaffold(ScaffoldModel((stair,)))
    assert len(mesh.faces) > 0
    lo, hi = mesh.vertices.min(axis=0), mesh.vertices.max(axis=0)
    assert lo[0] >= -0.05
    assert hi[0] <= 0.75
    want = 0.6 if size and size[0] > 0 else None
    if want is not None:
        # the widest tread spans the given width, centred across the flight
        assert hi[0] - lo[0] >= want - 1e-6
