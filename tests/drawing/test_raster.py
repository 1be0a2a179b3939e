"""Raster design sheets read back into the design they were drawn from (issue 5)."""

import zlib

import cv2
import numpy as np
import pytest

from scaffscan._sheet_colours import STAIR_BGR, TUBE_BGR
from scaffscan.drawing import design_origin, read_raster_design
from scaffscan.drawing._raster_masks import sheet_masks
from scaffscan.errors import InvalidInputError
from scaffscan.evaluate import match_components
from scaffscan.geometry import RigidTransform
from scaffscan.model import TUBE_KINDS
from scaffscan.synth import generate_scaffold, render_sheet, write_sheet

KINDS = ("platform", "toe_board", "stair", "base_plate")


def _scanned_mono(
    n_bays: int, n_lifts: int, *, rng: int, skew_deg: float, stair: bool = True
) -> tuple[dict, dict]:
    """A design (with a stair unless told) and its sheet options as a scanned monochrome print
    (the benchmark's degradation: JPEG 70, 1 px blur, a half-degree skew)."""
    design = {"n_bays": n_bays, "n_lifts": n_lifts, "stair": stair, "rng": rng}
    sheet = {"colour": False, "jpeg_quality": 70, "blur_px": 1.0, "skew_deg": skew_deg, "rng": rng}
    return design, sheet


CASES = {
    "stair_2x2": ({"n_bays": 2, "n_lifts": 2, "stair": True, "rng": 1}, {}),
    "plain_3x1": ({"n_bays": 3, "n_lifts": 1, "stair": False, "rng": 2}, {}),
    "jpeg_2x2": (
        {"n_bays": 2, "n_lifts": 2, "stair": True, "rng": 1},
        {"line_px": 2, "jpeg_quality": 70},
    ),
    "blur_2x2": (
        {"n_bays": 2, "n_lifts": 2, "stair": True, "rng": 1},
        {"line_px": 2, "blur_px": 1.0},
    ),
    "skew_3x1": (
        {"n_bays": 3, "n_lifts": 1, "stair": False, "rng": 2},
        {"line_px": 2, "skew_deg": 0.5},
    ),
    # all three at once on thin lines, as from a scanned print (the benchmark's degraded sheet)
    "scanned_2x2": (
        {"n_bays": 2, "n_lifts": 2, "stair": True, "rng": 1},
        {"jpeg_quality": 70, "blur_px": 1.0, "skew_deg": 0.5},
    ),
    # monochrome and scanned (the benchmark's degraded monochrome design): lines grey and
    # spread, the cross-hatch fused into an even grey, the 45° hatch faint
    "scanned_mono_5x3": _scanned_mono(5, 3, rng=8, skew_deg=-0.5),
    # small scanned monochrome sheets: the side view's end guardrails meet the uprights in a
    # T of blurred lines (no ring: no ledger there), the deck's lines fade into its edge
    "scanned_mono_2x2": _scanned_mono(2, 2, rng=11, skew_deg=-0.5),
    "scanned_mono_3x1": _scanned_mono(3, 1, rng=12, skew_deg=-0.5),
    # written as JPEG on top (as a scan is saved): the plan's fused cross-hatch gives Hough
    # segments at many angles, the lines one (the skew read from them, not from the texture)
    "scanned_mono_3x1_jpeg": _scanned_mono(3, 1, rng=12, skew_deg=-0.5),
    # deck-level lines of the front view broken or starting late where a deck's edge and a
    # stair head blur into them, two bays' deck edges fused across the upright between them,
    # pieces of the side view's upright outlines a degree or two off vertical (no rakers)
    "scanned_mono_5x3_s15": _scanned_mono(5, 3, rng=15, skew_deg=0.5),
    # a raker's edge fitted twice, its lower part 0.4° off the whole line and a pixel from it,
    # paired with it as a tube's other edge by their offsets at the image's origin (there 9 px
    # apart): a second raker an edge off the first at each end upright
    "scanned_mono_2x2_s1": _scanned_mono(2, 2, rng=1, skew_deg=0.5),
    # the ledgers' top edge under the decks' hatched edges seen in pieces, fitted half a degree
    # off and settled between the ledgers' two edges: the deck-level line in two lanes, its
    # middle bay lost (four ledgers missing)
    "scanned_mono_3x1_s2": _scanned_mono(3, 1, rng=2, skew_deg=0.5, stair=False),
    # a scanned colour sheet saved as JPEG on top (as a scan is saved): the plan's transom
    # line a pixel from the front view's upright, whose top the top guardrail crosses under
    # its cap; a ring sought a pixel off that crossing's centre has its diagonals on the
    # upright's outline (an end guardrail read where there is none)
    "scanned_2x2_jpeg": (
        {"n_bays": 2, "n_lifts": 2, "stair": True, "rng": 1},
        {"jpeg_quality": 70, "blur_px": 1.0, "skew_deg": 0.5, "rng": 1},
    ),
    # monochrome: platforms 45° hatched, toe-boards cross-hatched, stringers dashed, all black
    "mono_2x2": ({"n_bays": 2, "n_lifts": 2, "stair": True, "rng": 1}, {"colour": False}),
    "mono_4x3": ({"n_bays": 4, "n_lifts": 3, "stair": False, "rng": 4}, {"colour": False}),
}
DEGRADED = ["jpeg_2x2", "blur_2x2", "skew_3x1"]
JPEG = {"scanned_mono_3x1_jpeg", "scanned_2x2_jpeg"}  # written as .jpg (the others as .png)


def _truth(model):
    return model.transformed(RigidTransform(translation=-design_origin(model)))


class _Sheets(dict):
    """Case name -> (truth in the design frame, result, None, sheet), each case rendered,
    written and read on first use, then kept: a run that selects a few cases
    (``-k stair_2x2``) reads only those."""

    def __init__(self, folder):
        super().__init__()
        self.folder = folder

    def __missing__(self, name):
        spec, opts = CASES[name]
        model = generate_scaffold(**spec)
        sheet = render_sheet(model, **opts)
        (path,) = write_sheet(sheet, self.folder / f"{name}.{'jpg' if name in JPEG else 'png'}")
        try:
            res = read_raster_design(path)
        except InvalidInputError as exc:  # one sheet's strict read failing fails its own tests
            res = exc
        self[name] = (_truth(model), res, None, sheet)
        return self[name]


@pytest.fixture(scope="module")
def read(tmp_path_factory):
    """Each case rendered, written and read once, when a test first asks for it: (truth in
    the design frame, result, None, sheet).

    Read times are measured by ``benchmarks/bench_design.py``, not here (shared machines)."""
    return _Sheets(tmp_path_factory.mktemp("sheets"))


def _errors(truth, design):
    m = match_components(design, truth)
    tubes = [p for p in m.pairs if p.family == "tube"]
    boards = [p for p in m.pairs if p.family == "board"]
    return m, tubes, boards


@pytest.mark.slow  # each sheet read back takes seconds
@pytest.mark.parametrize("case", list(CASES))
def test_every_component_found_once(read, case):
    truth, res, _, _ = read[case]
    if isinstance(res, Exception):
        raise res
    d = res.model
    assert res.problems == ()
    n_tubes = sum(1 for c in truth if c.kind in TUBE_KINDS)
    assert sum(1 for c in d if c.kind in TUBE_KINDS) == n_tubes
    for kind in KINDS:
        assert len(d.of_kind(kind)) == len(truth.of_kind(kind)), kind
    m, tubes, _ = _errors(truth, d)
    assert m.unmatched_detected == ()
    assert m.unmatched_truth == ()
    assert all(p.same_kind for p in tubes)  # roles: upright, ledger, transom, guardrail, ...
    steps = sorted(c.shape.n_steps for c in d.of_kind("stair"))
    assert steps == sorted(c.shape.n_steps for c in truth.of_kind("stair"))


@pytest.mark.slow
@pytest.mark.parametrize("case", ["stair_2x2", "plain_3x1", "mono_2x2", "mono_4x3"])
def test_clean_sheet_accuracy(read, case):
    truth, res, _, _ = read[case]
    _, tubes, boards = _errors(truth, res.model)
    dev = {k: np.mean([abs(p.deviations[k]) for p in tubes]) for k in ("length", "position")}
    assert dev["length"] <= 0.002
    assert dev["position"] <= 0.005
    assert max(p.deviations["angle_deg"] for p in tubes) <= 0.1
    for k in ("centre", "length", "width"):
        assert max(abs(p.deviations[k]) for p in boards) <= 0.010, k  # no edge/centreline bias


@pytest.mark.slow
@pytest.mark.parametrize("case", DEGRADED)
def test_degraded_sheet_accuracy(read, case):
    truth, res, _, _ = read[case]
    _, tubes, boards = _errors(truth, res.model)
    assert np.mean([abs(p.deviations["length"]) for p in tubes]) <= 0.005
    assert np.mean([abs(p.deviations["position"]) for p in tubes]) <= 0.005
    assert max(abs(p.deviations["centre"]) for p in boards) <= 0.02


@pytest.mark.slow
def test_scanned_sheet_errors_bounded(read):
    """JPEG, blur and skew on one-pixel lines: every count right (above) and the errors within
    twice the single degradations' (a line faded into a fill is read from the fill's border)."""
    truth, res, _, _ = read["scanned_2x2"]
    _, tubes, boards = _errors(truth, res.model)
    assert np.mean([abs(p.deviations["length"]) for p in tubes]) <= 0.010
    assert np.mean([abs(p.deviations["position"]) for p in tubes]) <= 0.010
    assert max(p.deviations["angle_deg"] for p in tubes) <= 0.1
    assert max(abs(p.deviations["centre"]) for p in boards) <= 0.04


@pytest.mark.slow
@pytest.mark.parametrize("case", [c for c in CASES if c.startswith("scanned_mono")])
def test_scanned_monochrome_sheet_errors_bounded(read, case):
    """A scanned monochrome sheet: every count right (above), read against its own ink and
    paper levels; tubes within the colour scan's bounds, boards within a few centimetres (a
    faded hatch's ends are read from its outline)."""
    truth, res, _, _ = read[case]
    _, tubes, boards = _errors(truth, res.model)
    assert np.mean([abs(p.deviations["length"]) for p in tubes]) <= 0.010
    assert np.mean([abs(p.deviations["position"]) for p in tubes]) <= 0.005
    assert max(p.deviations["angle_deg"] for p in tubes) <= 0.1
    assert max(abs(p.deviations["centre"]) for p in boards) <= 0.05
    assert np.mean([abs(p.deviations["width"]) for p in boards]) <= 0.1


def test_tube_line_inside_a_tread_on_a_jpeg_sheet():
    """A guardrail's lower edge drawn inside a stair tread seen on edge (the side view), the
    sheet blurred and JPEG-compressed: the edge is found as tube ink along the tread. It
    darkens the dark tread too little to be a luminance line, and JPEG smears its blue into
    the tread's red; only its blue in excess of green (zero on the red, on the paper and on
    the pink fringe between them) still rises over both its sides."""
    img = np.full((80, 240, 3), 255, np.uint8)
    img[35:45, 40:200] = STAIR_BGR  # a tread 40 mm thick at 4 mm/px
    for v in (28, 40):  # the guardrail's two edges, a tube's width apart
        img[v, 10:230] = TUBE_BGR
    img[28:41, (10, 229)] = TUBE_BGR
    img = cv2.GaussianBlur(img, (0, 0), 1.0)
    for _ in range(2):  # JPEG 70 rendered, then saved as JPEG
        img = cv2.imdecode(cv2.imencode(".jpg", img, [cv2.IMWRITE_JPEG_QUALITY, 70])[1], 1)
    tube = sheet_masks(img).tube
    assert tube[26:31, 50:190].any(axis=0).mean() == 1.0  # the upper edge, over paper
    assert tube[38:43, 50:190].any(axis=0).mean() >= 0.9  # the lower edge, in the tread


@pytest.mark.slow
def test_design_model(read):
    truth, res, _, _ = read["stair_2x2"]
    d = res.model
    assert d.source.value == "design"
    assert [b.id for b in d.bays] == [b.id for b in truth.bays]
    assert [len(b.lifts) for b in d.bays] == [len(b.lifts) for b in truth.bays]
    assert d.metadata["mm_per_px"] == pytest.approx(4.0, rel=1e-3)


@pytest.mark.slow
def test_separate_view_images(read):
    truth, _, _, _ = read["plain_3x1"]
    model = generate_scaffold(**CASES["plain_3x1"][0])
    sheet = render_sheet(model, separate=True)
    res = read_raster_design([sheet.images[v] for v in ("front", "side", "plan")])
    assert res.problems == ()
    assert res.model.counts() == {k: v for k, v in truth.counts().items()}


def test_not_a_drawing(tmp_path):
    rng = np.random.default_rng(5)
    photo = rng.integers(0, 256, (600, 800, 3), dtype=np.uint8)
    with pytest.raises(InvalidInputError, match="image 1"):
        read_raster_design(photo)
    blank = np.full((600, 800, 3), 255, np.uint8)
    with pytest.raises(InvalidInputError, match="no drawing"):
        read_raster_design(blank)
    junk = tmp_path / "junk.png"
    junk.write_bytes(b"not a png")
    with pytest.raises(InvalidInputError, match=r"junk\.png"):
        read_raster_design(junk)


@pytest.mark.slow
def test_unreadable_caption_is_told_by_the_layout(read):
    """A view whose caption is lost is told by the sheet's third-angle layout, in strict mode
    too (issue 17), and the result says so."""
    truth, _, _, sheet = read["stair_2x2"]
    img = sheet.image.copy()
    box = sheet.views["side"].box
    img[box[3] + 200 : box[3] + 300, box[0] - 60 : box[2] + 60] = 255  # the caption wiped
    res = read_raster_design(img)
    assert res.problems == ()
    assert [w for w in res.warnings if "caption" in w] == [
        "image 1: no caption; the side view told by the third-angle layout"
    ]
    assert res.model.metadata["views_told_by"] == {
        "front": "caption",
        "plan": "caption",
        "side": "third-angle layout",
    }
    assert res.model.counts() == truth.counts()


@pytest.mark.slow
def test_one_view_image_without_caption_alone_is_an_error(read):
    """One image of one view, no caption, nothing to tell it by: strict, an error naming the
    fix; there is no layout and no order of files."""
    _, _, _, sheet = read["stair_2x2"]
    img = sheet.image.copy()
    f = sheet.views["front"].box
    img[: f[1] - 5] = 255  # the plan and its caption gone
    img[:, f[2] + 60 :] = 255  # the side view, the title block gone
    img[f[3] + 200 :] = 255  # the front view's caption gone
    with pytest.raises(InvalidInputError, match="caption them FRONT VIEW"):
        read_raster_design(img)


@pytest.mark.slow
def test_monochrome_sheet_reads_as_its_colour_twin(read):
    """The same design drawn in colour and in monochrome reads to the same model."""
    _, colour, _, _ = read["stair_2x2"]
    truth, mono, _, _ = read["mono_2x2"]
    assert mono.model.counts() == colour.model.counts() == truth.counts()
    m = match_components(mono.model, colour.model)
    assert m.unmatched_detected == ()
    assert m.unmatched_truth == ()
    assert max(abs(p.deviations["centre"]) for p in m.pairs if p.family == "board") <= 0.005


# --- other offices' styles (issue 17) ---------------------------------------------------------

STYLES = {
    "caption_above": {"caption": "above"},
    "caption_beside": {"caption": "beside"},
    "caption_absent": {"caption": "absent"},
    "first_angle": {"projection": "first"},
    "first_angle_absent": {"projection": "first", "caption": "absent"},
    "numbers_below": {"dim_text": "below", "dim_end": "tick"},
    "numbers_inside_down": {"dim_text": "inside", "vertical_text": "down", "dim_end": "dot"},
    "office": {
        "title": "office",
        "border": True,
        "grid": True,
        "notes": True,
        "north_arrow": True,
        "font": 3,
    },
    "office_mono": {"title": "office", "border": True, "colour": False},
    "views_above": {"separate": True, "caption": "above"},
    "views_bare": {"separate": True, "caption": "absent"},
}
"""Style choices the reader reads exactly (tubes as filled bars or centre lines and boards as
outlines: :data:`DRAWN`; docs/drawings.md lists those it does not read)."""
TOLD_BY = {
    "caption_absent": "third-angle layout",
    "first_angle_absent": "first-angle layout",
    "views_bare": "file order (front, side, plan)",
}


@pytest.mark.slow  # each sheet read back takes seconds
@pytest.mark.parametrize("name", list(STYLES))
def test_a_sheet_in_another_style_reads_as_the_projects_own(tmp_path, name):
    from scaffscan.synth import Style

    rng = np.random.default_rng(zlib.crc32(name.encode()))
    spec = {"n_bays": int(rng.integers(2, 4)), "n_lifts": 2, "stair": True, "rng": 1}
    truth = _truth(generate_scaffold(**spec))
    sheet = render_sheet(truth, style=Style(**STYLES[name]), rng=1)
    paths = write_sheet(sheet, tmp_path / "sheet.png")
    res = read_raster_design([str(p) for p in paths])
    assert res.problems == ()
    assert res.model.counts() == truth.counts()
    _, tubes, boards = _errors(truth, res.model)
    # one view per image: no sheet frame shared by the views (each aligned on the others'
    # centrelines alone), a few millimetres less exact
    length_tol, position_tol = (0.004, 0.008) if STYLES[name].get("separate") else (0.003, 0.006)
    assert np.mean([abs(p.deviations["length"]) for p in tubes]) <= length_tol
    assert np.mean([abs(p.deviations["position"]) for p in tubes]) <= position_tol
    assert max(abs(p.deviations["centre"]) for p in boards) <= 0.02
    told = res.model.metadata["views_told_by"]
    assert set(told.values()) == {TOLD_BY.get(name, "caption")}


DRAWN = {
    # name: style choices, mean tube length and position error, largest board centre error
    "tubes_filled": ({"tube": "filled"}, 0.006, 0.003, 0.07),
    "tubes_centre": ({"tube": "centre"}, 0.007, 0.003, 0.01),
    "boards_outline": ({"board": "outline"}, 0.003, 0.003, 0.07),
    "filled_outline": ({"tube": "filled", "board": "outline"}, 0.006, 0.003, 0.07),
}
"""Tubes drawn as filled bars or single centre lines, boards as outlines only: read as their
outlines, the tolerances each allows (a bar hides where a tube ends on another and the discs of
the tubes seen end on; a deck's outline in the front view is hidden under the ledger's)."""


@pytest.mark.slow  # each sheet read back takes seconds
@pytest.mark.parametrize("name", list(DRAWN))
def test_tubes_and_boards_drawn_otherwise_are_read(tmp_path, name):
    from scaffscan.synth import Style

    choices, length_tol, position_tol, board_tol = DRAWN[name]
    rng = np.random.default_rng(zlib.crc32(name.encode()))
    spec = {"n_bays": int(rng.integers(2, 4)), "n_lifts": 2, "stair": True, "rng": 3}
    truth = _truth(generate_scaffold(**spec))
    sheet = render_sheet(truth, style=Style(**choices), rng=1)
    paths = write_sheet(sheet, tmp_path / "sheet.png")
    res = read_raster_design([str(p) for p in paths])
    assert res.problems == ()
    assert res.model.counts() == truth.counts()
    m, tubes, boards = _errors(truth, res.model)
    assert m.unmatched_detected == ()
    assert m.unmatched_truth == ()
    assert np.mean([abs(p.deviations["length"]) for p in tubes]) <= length_tol
    assert np.mean([abs(p.deviations["position"]) for p in tubes]) <= position_tol
    assert max(abs(p.deviations["centre"]) for p in boards) <= board_tol


@pytest.mark.parametrize("tube", ["outline", "filled", "centre"])
def test_how_tubes_are_drawn_is_told_from_their_ink(tube):
    from scaffscan.drawing._params import RasterParams
    from scaffscan.drawing._raster_views import tube_drawing
    from scaffscan.model import TUBE_DIAMETER
    from scaffscan.synth import Style

    model = generate_scaffold(n_bays=2, n_lifts=1, stair=False, rng=6)
    sheet = render_sheet(model, style=Style(tube=tube))
    masks = sheet_masks(sheet.image)
    assert tube_drawing(masks.tube, TUBE_DIAMETER / 0.004, RasterParams()) == tube


def test_views_told_by_layout_in_either_projection():
    from scaffscan.drawing._raster_views import layout_names

    rng = np.random.default_rng(3)
    for _ in range(20):
        w_f, h_f, w_s, h_p = (int(x) for x in rng.integers(200, 900, 4))
        g = int(rng.integers(60, 300))
        front = (1000, 1000, 1000 + w_f, 1000 + h_f)
        third = [front, (1000, 1000 - g - h_p, 1000 + w_f, 1000 - g),
                 (1000 + w_f + g, 1000, 1000 + w_f + g + w_s, 1000 + h_f)]  # fmt: skip
        first = [front, (1000, 1000 + h_f + g, 1000 + w_f, 1000 + h_f + g + h_p),
                 (1000 - g - w_s, 1000, 1000 - g, 1000 + h_f)]  # fmt: skip
        for boxes, angle in ((third, "third-angle"), (first, "first-angle")):
            order = rng.permutation(3)
            names, told = layout_names([boxes[i] for i in order])
            assert [names[list(order).index(i)] for i in range(3)] == ["front", "plan", "side"]
            assert told == angle


def test_a_caption_goes_to_the_view_nearest_it():
    from scaffscan.drawing._params import RasterParams
    from scaffscan.drawing._raster_text import Text
    from scaffscan.drawing._raster_views import _captions

    plan = (100, 100, 900, 400)
    front = (100, 540, 900, 1400)
    # the plan's caption under it, halfway to the front view: the plan's (under wins a tie)
    under = Text("PLAN VIEW", 0.9, (400, 455, 600, 485), False)
    # the front view's caption above it at its top left
    above = Text("FRONT VIEW", 0.9, (100, 500, 300, 530), False)
    assert _captions([plan, front], [under, above], RasterParams()) == ["plan", "front"]
    far = Text("SIDE VIEW", 0.9, (3000, 3000, 3200, 3030), False)
    assert _captions([plan, front], [far], RasterParams()) == [None, None]
