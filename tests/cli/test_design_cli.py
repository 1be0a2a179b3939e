"""`scaffscan design`: a DXF or IFC design read into design.json; bad input."""

import json

import jsonschema
import numpy as np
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


# --- drawings in other offices' styles (issue 17) ---------------------------------------------


def _counts(doc):
    kinds = {}
    for c in doc["components"]:
        kinds[c["kind"]] = kinds.get(c["kind"], 0) + 1
    return kinds


@pytest.fixture(scope="module")
def styled(tmp_path_factory):
    """One design drawn one view per PNG, captions above the views at their top left."""
    from scaffscan.synth import Style, render_sheet, write_sheet

    d = tmp_path_factory.mktemp("styled")
    model = generate_scaffold(n_bays=2, n_lifts=2, stair=True, rng=5)
    above = write_sheet(
        render_sheet(model, style=Style(caption="above", separate=True)), d / "above.png"
    )
    bare = write_sheet(
        render_sheet(model, style=Style(caption="absent", separate=True)), d / "bare.png"
    )
    return d, model, [str(p) for p in above], [str(p) for p in bare]


@pytest.mark.slow
def test_views_captioned_above_them_given_front_side_plan(styled, capsys):
    d, model, above, _ = styled
    out = d / "above.json"
    assert main(["design", *above, "--out", str(out)]) == 0
    assert _counts(json.loads(out.read_text())) == model.counts()


@pytest.mark.slow
def test_views_without_captions_are_told_by_the_files_order(styled, capsys):
    d, model, _, bare = styled
    out = d / "bare.json"
    assert main(["design", *bare, "--out", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert _counts(doc) == model.counts()
    err = capsys.readouterr().err
    assert err.count("scaffscan: warning:") == 3
    assert "file order" in err
    assert any("file order" in n for n in doc["notes"])
    # given in another order, the views are taken as given: a side view read as the front
    # cannot make the same design
    out2 = d / "swapped.json"
    rc = main(["design", bare[1], bare[0], bare[2], "--out", str(out2)])
    assert rc == 2 or _counts(json.loads(out2.read_text())) != model.counts()


@pytest.mark.slow
def test_a_stray_and_a_wrong_dimension_are_warnings_with_their_pixel(tmp_path, capsys):
    """Among dimensions that agree, a number with no line (a note's "1880") and a dimension
    whose number disagrees with its line ("1090" written over a bay's "2070") are warnings
    naming their pixel; the design is read from the others."""
    import cv2

    from scaffscan.synth import render_sheet

    rng = np.random.default_rng(17)
    model = generate_scaffold(n_bays=3, n_lifts=2, stair=False, rng=4)
    sheet = render_sheet(model)
    img = sheet.image.copy()
    f = sheet.views["front"]
    # the first bay's dimension text: centred over its line, 90 px under the view
    cols = sorted({round(float(c.shape.centre[0]), 3) for c in sheet.model.of_kind("upright")})
    u_mid = float(f.to_pixel([[(cols[0] + cols[1]) / 2, 0.0]])[0, 0])
    v_txt = f.box[3] + 70
    img[v_txt - 14 : v_txt + 14, int(u_mid) - 50 : int(u_mid) + 50] = 255
    cv2.putText(img, "1090", (int(u_mid) - 40, v_txt + 10), cv2.FONT_HERSHEY_SIMPLEX, 0.9,
                (0, 0, 0), 2, cv2.LINE_AA)  # fmt: skip
    # a number far from any line, placed at random on the free band right of the title
    u_free = int(rng.integers(120, 300))
    v_free = img.shape[0] - 60
    cv2.putText(img, "1880", (u_free, v_free), cv2.FONT_HERSHEY_SIMPLEX, 0.9, (0, 0, 0), 2,
                cv2.LINE_AA)  # fmt: skip
    path = tmp_path / "sheet.png"
    cv2.imwrite(str(path), img)
    out = tmp_path / "d.json"
    assert main(["design", str(path), "--out", str(out)]) == 0
    assert _counts(json.loads(out.read_text())) == model.counts()
    warnings = [ln for ln in capsys.readouterr().err.splitlines() if "warning" in ln]
    assert any("'1090'" in w and "pixel" in w for w in warnings), warnings
    assert any("'1880'" in w and "no dimension line" in w for w in warnings), warnings


@pytest.mark.slow
def test_no_component_read_is_exit_2_never_an_empty_design(styled, tmp_path, capsys):
    """The front view given three times: nothing can be matched into 3D. Even with
    --recover this is one error line naming the file and the fix, and nothing is written."""
    _, _, above, _ = styled
    out = tmp_path / "empty.json"
    capsys.readouterr()
    assert main(["design", above[0], above[0], above[0], "--out", str(out), "--recover"]) == 2
    line = _one_error(capsys)
    assert "above_front.png" in line
    assert "no scaffold component" in line
    assert not out.exists()


def test_design_reads_a_vector_pdf(tmp_path, capsys):
    from scaffscan.synth import write_design_pdf

    model = generate_scaffold(n_bays=2, n_lifts=1, rng=3)
    pdf = write_design_pdf(model, tmp_path / "drawing.pdf")
    out = tmp_path / "design.json"
    assert main(["design", str(pdf), "--out", str(out)]) == 0
    doc = json.loads(out.read_text())
    jsonschema.validate(doc, report_schema())
    assert _counts(doc) == model.counts()
    bad = tmp_path / "bad.pdf"
    bad.write_bytes(b"%PDF-1.4\nnot really")
    capsys.readouterr()
    assert main(["design", str(bad), "--out", str(tmp_path / "b.json")]) == 2
    assert "bad.pdf" in _one_error(capsys)
    assert not (tmp_path / "b.json").exists()
