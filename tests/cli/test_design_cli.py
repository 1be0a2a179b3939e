"""`scaffscan design`: a DXF or IFC design read into design.json; bad input."""

import json

import jsonschema
import pytest

from scaffscan.cli import main
from scaffscan.model import report_schema
from scaffscan.synth import generate_scaffold, write_design_dxf, write_design_ifc


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("design")
    model = generate_scaffold(n_bays=2, n_lifts=1, rng=3)
    write_design_dxf(model, d / "design.dxf")
    write_design_ifc(model, d / "design.ifc")
    return d, model


@pytest.mark.parametrize("name", ["design.dxf", "design.ifc"])
def test_design_writes_a_valid_design_json_with_every_component(files, name, capsys):
    d, model = files
    out = d / f"{name}.json"
    assert main(["design", str(d / name), "--out", str(out)]) == 0
    doc = json.loads(out.read_text())
    jsonschema.validate(doc, report_schema())
    assert doc["source"] == "design"
    kinds = {}
    for c in doc["components"]:
        kinds[c["kind"]] = kinds.get(c["kind"], 0) + 1
    assert kinds == model.counts()
    assert "wrote" in capsys.readouterr().out
    # read back as a design
    again = d / f"{name}.again.json"
    assert main(["design", str(out), "--out", str(again)]) == 0


def _one_error(capsys):
    err = [ln for ln in capsys.readouterr().err.strip().splitlines() if ln.strip()]
    assert len(err) == 1, err
    assert err[0].startswith("scaffscan: error: ")
    return err[0]


def test_bad_designs_give_one_line_and_exit_2(files, tmp_path, capsys):
    d, _ = files
    assert main(["design", str(tmp_path / "none.dxf"), "--out", str(tmp_path / "o.json")]) == 2
    assert "none.dxf" in _one_error(capsys)
    odd = tmp_path / "design.step"
    odd.write_text("ISO-10303-21;")
    assert main(["design", str(odd), "--out", str(tmp_path / "o.json")]) == 2
    assert "unknown design format" in _one_error(capsys)
    broken = tmp_path / "broken.dxf"
    broken.write_text("0\nSECTION\n2\nENTITIES\n0\nLINE\n")
    assert main(["design", str(broken), "--out", str(tmp_path / "o.json")]) == 2
    assert "broken.dxf" in _one_error(capsys)
    assert not (tmp_path / "o.json").exists()  # nothing half-written
    both = [str(d / "design.dxf"), str(d / "design.ifc")]
    assert main(["design", *both, "--out", str(tmp_path / "o.json")]) == 2
    _one_error(capsys)


@pytest.mark.slow
def test_design_reads_a_rendered_sheet(tmp_path, capsys):
    from scaffscan.synth import render_sheet, write_sheet

    model = generate_scaffold(n_bays=2, n_lifts=1, rng=5)
    (sheet,) = write_sheet(render_sheet(model, rng=5), tmp_path / "sheet.png")
    out = tmp_path / "design.json"
    assert main(["design", str(sheet), "--out", str(out)]) == 0
    doc = json.loads(out.read_text())
    kinds = {}
    for c in doc["components"]:
        kinds[c["kind"]] = kinds.get(c["kind"], 0) + 1
    assert kinds == model.counts()
    blank = tmp_path / "blank.png"
    import cv2
    import numpy as np

    cv2.imwrite(str(blank), np.full((400, 600, 3), 255, np.uint8))
    capsys.readouterr()
    assert main(["design", str(blank), "--out", str(tmp_path / "b.json")]) == 2
    assert "blank.png" in _one_error(capsys)
    assert not (tmp_path / "b.json").exists()
