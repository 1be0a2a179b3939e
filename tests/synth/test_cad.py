"""The vector design drawings: DXF sheets (2D views, 3D) and IFC, in the convention's terms."""

from __future__ import annotations

from collections import Counter

import ezdxf
import numpy as np
import pytest

from scaffscan.errors import InvalidInputError
from scaffscan.synth import generate_scaffold, write_design_dxf, write_design_ifc

MODEL = generate_scaffold(n_bays=3, n_lifts=2, stair=True)


def _entities(path):
    doc = ezdxf.readfile(path)
    return doc, Counter((e.dxftype(), e.dxf.layer) for e in doc.modelspace())


def test_2d_sheet_has_the_views_layers_and_units(tmp_path):
    path = tmp_path / "s.dxf"
    write_design_dxf(MODEL, path)
    doc, n = _entities(path)
    assert doc.header["$INSUNITS"] == 4
    captions = {e.dxf.text for e in doc.modelspace().query("TEXT[layer=='TEXT']")}
    assert captions == {"FRONT VIEW", "SIDE VIEW", "PLAN VIEW"}
    for layer in ("PLATFORM", "TOE_BOARD", "BASE_PLATE", "STAIR"):
        assert n["LWPOLYLINE", layer] > 0, layer
    assert n["LINE", "TUBE"] > 0
    # 4 bay lengths, the overall length, 2 lift heights, the bay width
    assert n["DIMENSION", "DIM"] == 8
    dims = list(doc.modelspace().query("DIMENSION"))
    lengths = sorted(
        round(
            abs(d.dxf.defpoint3[0] - d.dxf.defpoint2[0])
            + abs(d.dxf.defpoint3[1] - d.dxf.defpoint2[1])
        )
        for d in dims
    )
    assert lengths == [730, 2000, 2000, 2070, 2070, 2070, 2570, 8780]
    # the front view in the design frame: x from 0, z from 0 (the rakers' feet)
    tube = np.array(
        [[*e.dxf.start, *e.dxf.end] for e in doc.modelspace().query("LINE[layer=='TUBE']")]
    ).reshape(-1, 2, 3)
    front = tube[(tube[:, :, 0].max(axis=1) < 9000) & (tube[:, :, 1].max(axis=1) < 6000)]
    assert front[:, :, 0].min() == pytest.approx(75.0)  # the first upright, beside its base plate
    assert front[:, :, 1].min() == pytest.approx(0.0)


@pytest.mark.slow
def test_variants(tmp_path):
    plain, exploded, drawn, solid = (tmp_path / f"{k}.dxf" for k in ("p", "e", "d", "3"))
    write_design_dxf(MODEL, plain)
    write_design_dxf(MODEL, exploded, exploded=True)
    write_design_dxf(MODEL, drawn, drawn_tubes=True)
    write_design_dxf(MODEL, solid, three_d=True)
    _, n_plain = _entities(plain)
    _, n_exp = _entities(exploded)
    _, n_drawn = _entities(drawn)
    _, n_3d = _entities(solid)
    assert n_exp["DIMENSION", "DIM"] == 0
    assert n_exp["TEXT", "DIM"] == n_plain["DIMENSION", "DIM"]
    assert n_exp["LINE", "DIM"] == 3 * n_plain["DIMENSION", "DIM"]
    assert n_drawn["LINE", "TUBE"] == 2 * n_plain["LINE", "TUBE"]
    counts = MODEL.counts()
    assert n_3d["LINE", "TUBE"] == sum(
        counts[k] for k in ("upright", "ledger", "transom", "guardrail", "brace", "raker")
    )
    assert n_3d["3DFACE", "PLATFORM"] == counts["platform"]
    assert n_3d["3DFACE", "TOE_BOARD"] == counts["toe_board"]
    stairs = MODEL.of_kind("stair")
    assert n_3d["3DFACE", "STAIR"] == sum(1 + s.shape.n_steps for s in stairs)


def test_ifc_counts(tmp_path):
    import ifcopenshell

    path = tmp_path / "s.ifc"
    write_design_ifc(MODEL, path)
    f = ifcopenshell.open(str(path))
    counts = MODEL.counts()
    n_tubes = sum(
        counts[k] for k in ("upright", "ledger", "transom", "guardrail", "brace", "raker")
    )
    assert len(f.by_type("IfcMember")) == n_tubes
    assert len(f.by_type("IfcSlab")) == counts["platform"]
    assert len(f.by_type("IfcPlate")) == counts["toe_board"] + counts["base_plate"]
    assert len(f.by_type("IfcStairFlight")) == counts["stair"]


def test_writes_are_atomic_and_inputs_checked(tmp_path):
    with pytest.raises(InvalidInputError, match="folder does not exist"):
        write_design_dxf(MODEL, tmp_path / "no" / "s.dxf")
    with pytest.raises(InvalidInputError, match="ScaffoldModel"):
        write_design_ifc("model", tmp_path / "s.ifc")  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError, match="length_unit"):
        write_design_ifc(MODEL, tmp_path / "s.ifc", length_unit="ft")
    path = tmp_path / "s.dxf"
    path.write_text("old")
    write_design_dxf(MODEL, path)
    assert path.read_text() != "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.dxf"]  # no temporary file left
