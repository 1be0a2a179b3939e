"""DXF design drawings read back into the design: generate, draw, read, compare with truth."""

from __future__ import annotations

import ezdxf
import numpy as np
import pytest

from scaffscan.drawing import DesignResult, design_origin, read_dxf_design
from scaffscan.errors import InvalidInputError
from scaffscan.evaluate import match_components
from scaffscan.geometry import RigidTransform
from scaffscan.model import ModelSource, ScaffoldModel
from scaffscan.synth import generate_scaffold, inject_defect, write_design_dxf

CASES = {
    "2x1-stair": {"n_bays": 2, "n_lifts": 1, "stair": True},
    "3x2-stair": {"n_bays": 3, "n_lifts": 2, "stair": True},
    "4x3-start": {
        "n_bays": 4,
        "n_lifts": 3,
        "stair": True,
        "stair_position": "start",
        "bay_length": [2.07, 2.57, 1.57, 3.07],
    },
    "6x2-plain": {"n_bays": 6, "n_lifts": 2, "stair": False, "bay_width": 1.09},
    "5x3-low": {"n_bays": 5, "n_lifts": 3, "lift_height": 1.5, "base_ledger_height": None},
    "3x2-jitter": {"n_bays": 3, "n_lifts": 2, "jitter": 0.01, "rng": 3},
    # the design-compliance study's small case: one working bay, one lift, a stair of 7 steps
    "1x1-7steps": {"n_bays": 1, "n_lifts": 1, "stair": True, "rise": 0.25},
}
VARIANTS = {
    "2d": {},
    "exploded": {"exploded": True},
    "drawn": {"drawn_tubes": True},
    "3d": {"three_d": True},
}


def design_errors(design: ScaffoldModel, truth: ScaffoldModel) -> dict[str, object]:
    """Counts, leftovers and the largest errors of a design read back against its truth."""
    truth = truth.transformed(RigidTransform(translation=-design_origin(truth)))
    m = match_components(design, truth)
    tubes = [p for p in m.pairs if p.family == "tube"]
    boards = [p for p in m.pairs if p.family == "board"]
    stairs = [p for p in m.pairs if p.family == "stair"]
    return {
        "counts": design.counts(),
        "truth_counts": truth.counts(),
        "extra": m.unmatched_detected,
        "missed": m.unmatched_truth,
        "wrong_kind": [(p.detected, p.truth) for p in m.pairs if not p.same_kind],
        "position": max((p.deviations["position"] for p in tubes), default=0.0),
        "length": max((abs(p.deviations["length"]) for p in tubes), default=0.0),
        "angle_deg": max((p.deviations["angle_deg"] for p in tubes), default=0.0),
        "board": max(
            (
                max(p.deviations["centre"], abs(p.deviations["length"]), abs(p.deviations["width"]))
                for p in boards
            ),
            default=0.0,
        ),
        "steps": [p.deviations["steps"] for p in stairs],
    }


def assert_design_matches(e: dict[str, object], *, position: float, length: float) -> None:
    assert e["counts"] == e["truth_counts"]
    assert e["extra"] == ()
    assert e["missed"] == ()
    assert e["wrong_kind"] == []
    assert e["position"] < position
    assert e["length"] < length
    assert e["board"] < 0.010
    assert all(s == 0 for s in e["steps"])  # type: ignore[attr-defined]


@pytest.fixture(scope="module")
def models() -> dict[str, ScaffoldModel]:
    return {name: generate_scaffold(**kw) for name, kw in CASES.items()}


@pytest.mark.parametrize("variant", list(VARIANTS))
@pytest.mark.parametrize(  # the largest design's four round trips: seconds each
    "case", [pytest.param(c, marks=pytest.mark.slow) if c == "5x3-low" else c for c in CASES]
)
def test_round_trip_finds_every_component(models, tmp_path, case, variant):
    model = models[case]
    path = tmp_path / f"{case}-{variant}.dxf"
    write_design_dxf(model, path, **VARIANTS[variant])
    res = read_dxf_design(path)
    assert isinstance(res, DesignResult)
    assert res.problems == ()
    assert res.model.source is ModelSource.DESIGN
    tol_pos, tol_len = (0.001, 0.001) if variant == "3d" else (0.005, 0.002)
    e = design_errors(res.model, model)
    assert_design_matches(e, position=tol_pos, length=tol_len)


@pytest.mark.parametrize(
    "defect",
    [
        "missing_platform",
        "missing_toe_board",
        "missing_brace",
        "upright_out_of_plumb",
        "extra_stair_step",
        "missing_stair_step",
    ],
)
def test_a_design_with_a_defect_is_read_as_drawn(models, tmp_path, defect):
    """What the drawing shows, no more: a missing board or brace stays missing, an out-of-plumb
    upright stays out of plumb (and no plumb one is invented at its foot)."""
    model = inject_defect(models["3x2-stair"], defect, rng=1)
    path = tmp_path / f"{defect}.dxf"
    write_design_dxf(model, path)
    e = design_errors(read_dxf_design(path).model, model)
    assert_design_matches(e, position=0.005, length=0.002)


def test_the_small_case_has_the_studys_counts(models, tmp_path):
    path = tmp_path / "small.dxf"
    write_design_dxf(models["1x1-7steps"], path)
    m = read_dxf_design(path).model
    (stair,) = m.of_kind("stair")
    assert stair.shape.n_steps == 7
    assert len(m.of_kind("platform")) == 1
    assert [b.stair is not None for b in m.bays] == [False, True]
    assert [lf.lift for lf in m.bays[0].lifts] == [1]


def test_the_design_is_in_the_design_frame(models, tmp_path):
    path = tmp_path / "d.dxf"
    write_design_dxf(models["3x2-stair"], path)
    m = read_dxf_design(path).model
    assert np.allclose(design_origin(m), 0.0, atol=1e-9)
    assert m.metadata["dxf"] == "2d"
    assert sorted(m.metadata["views"]) == ["front", "plan", "side"]
    assert m.metadata["dimension_scale"] == 1.0
    lengths = sorted({round(b.length, 3) for b in m.bays})
    assert lengths == [2.07, 2.57]


def _strip(src, dst, keep):
    doc = ezdxf.readfile(src)
    msp = doc.modelspace()
    for e in list(msp):
        if not keep(e):
            msp.delete_entity(e)
    doc.saveas(dst)


def test_views_are_found_by_layout_without_captions(models, tmp_path):
    src = tmp_path / "a.dxf"
    write_design_dxf(models["2x1-stair"], src)
    dst = tmp_path / "b.dxf"
    _strip(src, dst, lambda e: e.dxf.layer != "TEXT")
    e = design_errors(read_dxf_design(dst).model, models["2x1-stair"])
    assert_design_matches(e, position=0.005, length=0.002)


def test_missing_side_view_is_an_error_or_a_partial_design(models, tmp_path):
    model = models["2x1-stair"]
    src = tmp_path / "a.dxf"
    write_design_dxf(model, src)
    xmax = max(c.shape.axis[:, 0].max() for c in model if c.is_tube) * 1000 + 1000
    dst = tmp_path / "noside.dxf"

    def keep(e):
        if e.dxf.layer in ("DIM",):
            return True
        if e.dxftype() == "TEXT":
            return "SIDE" not in e.dxf.text
        if e.dxftype() == "LINE":
            return min(e.dxf.start[0], e.dxf.end[0]) < xmax
        if e.dxftype() == "LWPOLYLINE":
            return min(p[0] for p in e.get_points()) < xmax
        return True

    _strip(src, dst, keep)
    with pytest.raises(InvalidInputError, match=r"noside\.dxf: no SIDE VIEW found"):
        read_dxf_design(dst)
    res = read_dxf_design(dst, recover=True)
    assert any("no SIDE VIEW found" in p for p in res.problems)
    counts = res.model.counts()
    truth = model.counts()
    assert "upright" not in counts
    assert "transom" not in counts
    # what the front and plan views show is still read, and nothing false is added
    for kind in ("ledger", "platform", "toe_board", "stair", "base_plate", "brace"):
        assert counts[kind] == truth[kind], kind
    m = match_components(
        res.model, model.transformed(RigidTransform(translation=-design_origin(model)))
    )
    assert m.unmatched_detected == ()


def test_no_units_is_refused_unless_given(models, tmp_path):
    src = tmp_path / "a.dxf"
    write_design_dxf(models["2x1-stair"], src)
    doc = ezdxf.readfile(src)
    del doc.header["$INSUNITS"]
    dst = tmp_path / "nounits.dxf"
    doc.saveas(dst)
    with pytest.raises(InvalidInputError, match=r"nounits\.dxf: .*no drawing units.*pass units"):
        read_dxf_design(dst)
    with pytest.raises(InvalidInputError, match=r"nounits\.dxf"):
        read_dxf_design(dst, recover=True)
    e = design_errors(read_dxf_design(dst, units="mm").model, models["2x1-stair"])
    assert_design_matches(e, position=0.005, length=0.002)
    # the wrong unit scales everything: a clear difference, not a silent pass
    wrong = read_dxf_design(dst, units="cm").model
    assert wrong.bays[0].length == pytest.approx(20.7, abs=0.01)
    with pytest.raises(InvalidInputError, match="units must be one of"):
        read_dxf_design(dst, units="furlong")


def test_a_dimension_that_disagrees_is_reported(models, tmp_path):
    src = tmp_path / "a.dxf"
    write_design_dxf(models["2x1-stair"], src, exploded=True)
    doc = ezdxf.readfile(src)
    texts = [e for e in doc.modelspace() if e.dxftype() == "TEXT" and e.dxf.layer == "DIM"]
    assert {t.dxf.text for t in texts} >= {"2070", "2000", "730"}
    texts[0].dxf.text = "2100"
    dst = tmp_path / "baddim.dxf"
    doc.saveas(dst)
    with pytest.raises(InvalidInputError, match="dimension reads 2100 mm"):
        read_dxf_design(dst)
    res = read_dxf_design(dst, recover=True)
    assert len(res.problems) == 1
    e = design_errors(res.model, models["2x1-stair"])
    assert_design_matches(e, position=0.005, length=0.002)


def test_a_drawing_at_scale_is_read_at_full_size(models, tmp_path):
    """A 1:50 sheet whose dimensions say the true lengths comes out at full size."""
    src = tmp_path / "a.dxf"
    write_design_dxf(models["2x1-stair"], src)
    doc = ezdxf.readfile(src)
    msp = doc.modelspace()
    for e in msp:
        if e.dxftype() == "DIMENSION":
            p2, p3 = np.array(e.dxf.defpoint2), np.array(e.dxf.defpoint3)
            e.dxf.text = f"{np.linalg.norm(p3 - p2):.0f}"
    for e in list(msp):
        if e.dxftype() in ("LINE", "LWPOLYLINE", "TEXT", "DIMENSION"):
            e.scale_uniform(1 / 50)
    dst = tmp_path / "scaled.dxf"
    doc.saveas(dst)
    res = read_dxf_design(dst)
    assert res.model.metadata["dimension_scale"] == pytest.approx(50.0)
    e = design_errors(res.model, models["2x1-stair"])
    assert_design_matches(e, position=0.005, length=0.002)


def test_bad_files_are_clear_errors(tmp_path):
    corrupt = tmp_path / "corrupt.dxf"
    corrupt.write_text("0\nSECTION\n2\nENTITIES\nthis is not a group code\n")
    with pytest.raises(InvalidInputError, match=r"corrupt\.dxf: not a readable DXF"):
        read_dxf_design(corrupt)
    with pytest.raises(InvalidInputError, match=r"corrupt\.dxf"):
        read_dxf_design(corrupt, recover=True)
    empty = tmp_path / "empty.dxf"
    empty.write_bytes(b"")
    with pytest.raises(InvalidInputError, match="empty"):
        read_dxf_design(empty)
    with pytest.raises(InvalidInputError, match="no such file"):
        read_dxf_design(tmp_path / "missing.dxf")
    # a DXF, but not a scaffold design: nothing on the design layers
    doc = ezdxf.new()
    doc.header["$INSUNITS"] = 4
    doc.modelspace().add_line((0, 0), (1000, 1000))
    doc.modelspace().add_circle((0, 0), 500)
    other = tmp_path / "other.dxf"
    doc.saveas(other)
    with pytest.raises(InvalidInputError, match=r"other\.dxf: no drawing geometry"):
        read_dxf_design(other)
    # tubes, but in no arrangement of views
    doc = ezdxf.new()
    doc.header["$INSUNITS"] = 4
    for k in range(4):
        doc.modelspace().add_line((k * 100, 0), (k * 100, 1000), dxfattribs={"layer": "TUBE"})
    noview = tmp_path / "noview.dxf"
    doc.saveas(noview)
    with pytest.raises(InvalidInputError, match=r"noview\.dxf: no views recognised"):
        read_dxf_design(noview)


def test_views_in_blocks_are_read(models, tmp_path):
    """Each view a block inserted at its place on the sheet (how CAD programs often hold it)."""
    model = models["3x2-stair"]
    src = tmp_path / "a.dxf"
    write_design_dxf(model, src)
    doc = ezdxf.readfile(src)
    msp = doc.modelspace()
    moved = [e for e in msp if e.dxf.layer not in ("DIM", "TEXT")]
    # the plan view: everything above the front view's top
    top = max(c.shape.axis[:, 2].max() for c in model if c.is_tube) * 1000 + 500
    plan = [e for e in moved if min(_ys(e)) > top]
    assert len(plan) > 20
    block = doc.blocks.new("PLAN")
    dy = 10000.0
    for e in plan:
        copy = e.copy()
        copy.translate(0, -dy, 0)
        copy.dxf.layer = e.dxf.layer
        block.add_entity(copy)
        msp.delete_entity(e)
    msp.add_blockref("PLAN", (0, dy))
    dst = tmp_path / "blocks.dxf"
    doc.saveas(dst)
    e = design_errors(read_dxf_design(dst).model, model)
    assert_design_matches(e, position=0.005, length=0.002)


def _ys(e):
    if e.dxftype() == "LINE":
        return [e.dxf.start[1], e.dxf.end[1]]
    return [p[1] for p in e.get_points()]


def test_a_truncated_file_is_an_error_or_read_with_a_problem(models, tmp_path):
    src = tmp_path / "a.dxf"
    write_design_dxf(models["2x1-stair"], src)
    data = src.read_bytes()
    cut = tmp_path / "cut.dxf"
    end = data.index(b"ENDSEC", data.index(b"ENTITIES")) + len(b"ENDSEC\n")
    cut.write_bytes(data[:end])  # the geometry is whole, what follows it is gone
    with pytest.raises(InvalidInputError, match=r"cut\.dxf: not a readable DXF"):
        read_dxf_design(cut)
    res = read_dxf_design(cut, recover=True)
    assert res.problems == (
        f"{cut}: the file ends without its EOF marker; it is truncated, what it holds was read",
    )
    assert res.model.counts() == models["2x1-stair"].counts()


def test_runs_drawn_as_one_line_are_members_per_bay(models, tmp_path):
    """Ledgers and guardrails drawn as one line along the whole façade (front and plan views)
    come out one member per bay, as the bay grid has them."""
    model = models["3x2-stair"]
    src = tmp_path / "a.dxf"
    write_design_dxf(model, src)
    doc = ezdxf.readfile(src)
    msp = doc.modelspace()
    side = max(c.shape.axis[:, 0].max() for c in model if c.is_tube) * 1000 + 1000
    runs: dict[float, list] = {}
    for e in msp.query("LINE[layer=='TUBE']"):
        (x0, y0, _), (x1, y1, _) = e.dxf.start, e.dxf.end
        if abs(y1 - y0) < 1e-6 and abs(x1 - x0) > 1 and max(x0, x1) < side:
            runs.setdefault(round(y0, 3), []).append(e)
    merged = 0
    for lines in runs.values():
        if len(lines) < 2:
            continue
        xs = [x for e in lines for x in (e.dxf.start[0], e.dxf.end[0])]
        y = lines[0].dxf.start[1]
        for e in lines:
            msp.delete_entity(e)
        msp.add_line((min(xs), y), (max(xs), y), dxfattribs={"layer": "TUBE"})
        merged += 1
    assert merged > 5
    dst = tmp_path / "runs.dxf"
    doc.saveas(dst)
    e = design_errors(read_dxf_design(dst).model, model)
    assert_design_matches(e, position=0.005, length=0.002)
