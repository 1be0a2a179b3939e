"""PDF design drawings read back into the design: vector (exactly, from the drawing operators)
and scanned (rendered and read as a raster sheet); bad PDFs."""

from __future__ import annotations

import pytest

from scaffscan.drawing import PDF_PARAMS, design_origin, read_design_file, read_pdf_design
from scaffscan.errors import InvalidInputError
from scaffscan.evaluate import match_components
from scaffscan.geometry import RigidTransform
from scaffscan.synth import (
    generate_scaffold,
    render_sheet,
    write_design_pdf,
    write_scanned_pdf,
)

CASES = {
    "2x2-stair": {"n_bays": 2, "n_lifts": 2, "stair": True, "rng": 5},
    "4x3-start": {
        "n_bays": 4,
        "n_lifts": 3,
        "stair": True,
        "stair_position": "start",
        "bay_length": [2.07, 2.57, 1.57, 3.07],
        "rng": 3,
    },
    "6x1-plain": {"n_bays": 6, "n_lifts": 1, "stair": False, "bay_width": 1.09, "rng": 7},
}
POSITION_TOL = 0.0005
"""Vector PDF: every tube and board within half a millimetre of the truth (the issue's
target); the coordinates are exact to 0.001 pt (18 µm at 1:50)."""


def _errors(design, truth):
    truth = truth.transformed(RigidTransform(translation=-design_origin(truth)))
    m = match_components(design, truth)
    assert m.pairs, "nothing matched"
    worst = {}
    for p in m.pairs:
        for key in ("position", "length", "centre", "width"):
            if key in p.deviations:
                worst[key] = max(worst.get(key, 0.0), abs(p.deviations[key]))
    return m, worst


@pytest.mark.parametrize("case", list(CASES))
@pytest.mark.parametrize("scale", [50, 100])
def test_vector_pdf_reads_every_component_to_half_a_millimetre(tmp_path, case, scale):
    truth = generate_scaffold(**CASES[case])
    path = write_design_pdf(truth, tmp_path / "design.pdf", scale=scale)
    res = read_pdf_design(path)
    assert res.problems == ()
    assert res.model.counts() == truth.counts()
    m, worst = _errors(res.model, truth)
    assert m.unmatched_detected == ()
    assert m.unmatched_truth == ()
    assert all(p.same_kind for p in m.pairs)
    assert max(worst.values()) <= POSITION_TOL, worst
    assert res.model.metadata["format"] == "pdf"
    assert res.model.metadata["pdf_scale"] == f"1:{scale}"


def test_vector_pdf_reads_as_its_dxf_twin(tmp_path):
    """A jittered design (members 1 cm off their grid): the three views' interpretation is the
    DXF reader's (within 2 mm of the truth there), the PDF's extraction exact to 0.05 mm."""
    from scaffscan.drawing import read_dxf_design
    from scaffscan.synth import write_design_dxf

    truth = generate_scaffold(n_bays=4, n_lifts=3, stair=True, jitter=0.01, rng=3)
    pdf = read_pdf_design(write_design_pdf(truth, tmp_path / "j.pdf"))
    write_design_dxf(truth, tmp_path / "j.dxf", exploded=True, drawn_tubes=True)
    # with the PDF's tolerances: at the DXF's own (repeat_tol 0.1 mm) a raker drawn over
    # another on this sheet is read twice
    dxf = read_dxf_design(tmp_path / "j.dxf", params=PDF_PARAMS)
    assert pdf.model.counts() == dxf.model.counts() == truth.counts()
    m = match_components(pdf.model, dxf.model)
    assert m.unmatched_detected == ()
    assert m.unmatched_truth == ()
    assert (
        max(p.deviations.get("position", p.deviations.get("centre", 0.0)) for p in m.pairs) <= 5e-5
    )
    _, worst = _errors(pdf.model, truth)
    assert worst["position"] <= 0.002


def test_vector_pdf_through_the_registry(tmp_path):
    truth = generate_scaffold(n_bays=2, n_lifts=1, stair=False, rng=2)
    path = write_design_pdf(truth, tmp_path / "d.pdf")
    assert read_design_file(path).model.counts() == truth.counts()


def test_default_params_merge_near_copies_of_a_tube():
    # a tube drawn twice (a raker over another) rounds differently in a PDF: one tube
    assert PDF_PARAMS.repeat_tol >= 0.001


@pytest.mark.slow  # a raster sheet read back
def test_scanned_pdf_is_read_as_a_raster_sheet(tmp_path):
    truth = generate_scaffold(n_bays=2, n_lifts=2, stair=True, rng=5)
    sheet = render_sheet(truth)
    path = write_scanned_pdf(sheet.image, tmp_path / "scan.pdf", dpi=200, jpeg_quality=90)
    res = read_pdf_design(path)
    assert res.model.counts() == truth.counts()
    assert res.model.metadata["format"] == "pdf-scanned"
    assert res.model.metadata["pdf_render_dpi"] == pytest.approx(200, abs=1)
    _, worst = _errors(res.model, truth)
    assert worst["position"] <= 0.01  # the raster reader's accuracy at 4 mm/px


def test_bad_pdfs_are_one_clear_error(tmp_path):
    junk = tmp_path / "junk.pdf"
    junk.write_bytes(b"%PDF-1.4 this is no pdf")
    with pytest.raises(InvalidInputError, match=r"junk\.pdf"):
        read_pdf_design(junk)
    empty = tmp_path / "empty.pdf"
    empty.write_bytes(b"")
    with pytest.raises(InvalidInputError, match=r"empty\.pdf.*empty"):
        read_pdf_design(empty)
    # a page with text only: no drawing
    from scaffscan.synth._pdf import _pdf_bytes

    text = tmp_path / "text.pdf"
    text.write_bytes(_pdf_bytes(b"BT /F1 12 Tf 72 720 Td (HELLO) Tj ET", 595, 842))
    with pytest.raises(InvalidInputError, match=r"text\.pdf.*no drawing"):
        read_pdf_design(text)
