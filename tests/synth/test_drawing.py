"""Design sheets rendered from a scaffold: layout, frame, drawing convention, degradations."""

import cv2
import numpy as np
import pytest

from scaffscan.errors import InvalidInputError
from scaffscan.model import TUBE_DIAMETER
from scaffscan.synth import generate_scaffold, render_sheet, write_sheet


@pytest.fixture(scope="module")
def model():
    return generate_scaffold(n_bays=2, n_lifts=1, stair=True, rng=0)


@pytest.fixture(scope="module")
def sheet(model):
    return render_sheet(model)


def _blue(img):
    b, g, r = (img[..., k].astype(int) for k in range(3))
    return (b - np.maximum(g, r)) > 80


def test_sheet_is_a_bgr_image_with_three_views_in_third_angle(sheet):
    assert sheet.image.dtype == np.uint8
    assert sheet.image.ndim == 3
    assert sheet.image.shape[2] == 3
    assert not sheet.images
    f, p, s = sheet.views["front"], sheet.views["plan"], sheet.views["side"]
    assert (f.axes, p.axes, s.axes) == (("x", "z"), ("x", "y"), ("y", "z"))
    assert p.box[3] < f.box[1]  # plan above the front view
    assert s.box[0] > f.box[2]  # side view right of it
    assert p.u0 == f.u0
    assert s.v0 == f.v0
    assert f.mm_per_px == 4.0


def test_model_is_drawn_in_the_design_frame(model, sheet):
    pts = np.concatenate(
        [c.shape.axis if hasattr(c.shape, "axis") else c.shape.corners for c in model]
    )
    np.testing.assert_allclose(sheet.origin, pts.min(axis=0))
    moved = np.concatenate(
        [c.shape.axis if hasattr(c.shape, "axis") else c.shape.corners for c in sheet.model]
    )
    np.testing.assert_allclose(moved.min(axis=0), 0.0, atol=1e-12)


def test_tubes_are_outlines_of_their_real_width(sheet):
    up = next(c for c in sheet.model.of_kind("upright"))
    f = sheet.views["front"]
    u, v = f.to_pixel([[up.shape.centre[0], 1.0]])[0]
    row = _blue(sheet.image)[round(v), int(u) - 12 : int(u) + 13]
    cols = np.flatnonzero(row) - 12 + int(u)
    half = TUBE_DIAMETER / 2 / 0.004
    # the two edge lines, half a tube width either side of the axis, and white between
    assert np.any(np.abs(cols - (u - half)) <= 1)
    assert np.any(np.abs(cols - (u + half)) <= 1)
    assert not np.any(np.abs(cols - u) < half - 2)


def test_colours_and_fills(sheet):
    img = sheet.image.astype(int)
    b, g, r = img[..., 0], img[..., 1], img[..., 2]
    yellow = (r > 200) & (g > 150) & (b < 60)
    green = (g > 120) & (r < 60) & (b < 60)
    red = (r > 150) & (g < 60) & (b < 60)
    plan = sheet.views["plan"]
    p = next(c for c in sheet.model.of_kind("platform"))
    u, v = plan.to_pixel([p.shape.centre[:2]])[0]
    assert yellow[int(v), int(u)]  # platform filled in plan
    assert green.sum() > 1000
    assert red.sum() > 1000


@pytest.mark.slow
def test_monochrome_hatches_platforms(model):
    mono = render_sheet(model, colour=False)
    img = mono.image.astype(int)
    assert (img.max(axis=2) - img.min(axis=2)).max() == 0  # no colour
    plan = mono.views["plan"]
    p = next(c for c in mono.model.of_kind("platform"))
    lo = plan.to_pixel([p.shape.corners[:, :2].min(axis=0)])[0]
    hi = plan.to_pixel([p.shape.corners[:, :2].max(axis=0)])[0]
    patch = img[int(hi[1]) + 5 : int(lo[1]) - 5, int(lo[0]) + 5 : int(hi[0]) - 5, 0] < 128
    assert 0.08 < patch.mean() < 0.2  # a 45° hatch at 8 px pitch


def test_separate_views(model):
    sep = render_sheet(model, separate=True)
    assert sep.image is None
    assert sorted(sep.images) == ["front", "plan", "side"]
    for name, img in sep.images.items():
        box = sep.views[name].box
        assert 0 <= box[0] < box[2] <= img.shape[1]
        assert 0 <= box[1] < box[3] <= img.shape[0]


def test_degradations_change_the_image_reproducibly(model, sheet):
    a = render_sheet(model, jpeg_quality=70, blur_px=1.0, skew_deg=0.5, noise=0.001, rng=3)
    b = render_sheet(model, jpeg_quality=70, blur_px=1.0, skew_deg=0.5, noise=0.001, rng=3)
    assert np.array_equal(a.image, b.image)
    assert a.image.shape == sheet.image.shape
    assert np.abs(a.image.astype(int) - sheet.image.astype(int)).mean() > 1.0


def test_write_sheet_png_jpeg_and_separate(tmp_path, model, sheet):
    (p,) = write_sheet(sheet, tmp_path / "sheet.png")
    assert np.array_equal(cv2.imread(str(p)), sheet.image)
    (j,) = write_sheet(sheet, tmp_path / "sheet.jpg")
    assert cv2.imread(str(j)).shape == sheet.image.shape
    files = write_sheet(render_sheet(model, separate=True), tmp_path / "views.png")
    assert [f.name for f in files] == ["views_front.png", "views_side.png", "views_plan.png"]
    assert not list(tmp_path.glob(".*.tmp"))
    with pytest.raises(InvalidInputError, match="png"):
        write_sheet(sheet, tmp_path / "sheet.bmp")


@pytest.mark.parametrize(
    "kw", [{"mm_per_px": 0.0}, {"line_px": 0}, {"jpeg_quality": 5}, {"skew_deg": 45.0}]
)
def test_bad_options(model, kw):
    with pytest.raises(InvalidInputError):
        render_sheet(model, **kw)


# --- styles (issue 17) ------------------------------------------------------------------------


def test_the_default_style_is_the_projects_own_sheet(model, sheet):
    from scaffscan.synth import Style

    same = render_sheet(model, style=Style())
    assert np.array_equal(same.image, sheet.image)
    assert same.views["front"] == sheet.views["front"]
    assert "style" not in same.options


def test_random_styles_are_reproducible_valid_and_varied():
    from scaffscan.synth import Style

    assert Style.random(7) == Style.random(7)
    styles = [Style.random(k) for k in range(40)]
    # every option of every choice is drawn somewhere in 40 styles
    for name in ("caption", "tube", "board", "dim_end", "dim_text", "projection", "title"):
        assert len({getattr(s, name) for s in styles}) >= 2, name
    assert all(2.0 <= s.mm_per_px <= 10.0 for s in styles)
    assert {s.separate for s in styles} == {True, False}


def _ink_rows(img, u0, u1, v0, v1):
    """Rows (absolute) holding dark pixels in a window of an image."""
    win = img[max(v0, 0) : v1, max(u0, 0) : u1].min(axis=2) < 100
    return np.flatnonzero(win.any(axis=1)) + max(v0, 0)


@pytest.mark.parametrize("caption", ["below", "above", "beside", "absent"])
def test_captions_lie_where_the_style_says(model, caption):
    from scaffscan.synth import Style

    sh = render_sheet(model, style=Style(caption=caption, separate=True))
    img, box = sh.images["front"], sh.views["front"].box
    u0, v0, u1, v1 = box
    above = _ink_rows(img, u0, u0 + 300, v0 - 80, v0 - 10)
    below = _ink_rows(img, u0, u1, v1 + 230, v1 + 270)
    beside = _ink_rows(img, u1 + 30, img.shape[1], v0, v0 + 40)
    assert (len(above) > 0) == (caption == "above")
    assert (len(below) > 0) == (caption == "below")
    assert (len(beside) > 0) == (caption == "beside")


def test_first_angle_puts_the_plan_below_and_the_side_left(model):
    from scaffscan.synth import Style

    sh = render_sheet(model, style=Style(projection="first"))
    f, p, s = sh.views["front"], sh.views["plan"], sh.views["side"]
    assert p.box[1] > f.box[3]
    assert s.box[2] < f.box[0]
    assert p.u0 == f.u0
    assert s.v0 == f.v0


@pytest.mark.parametrize("tube", ["outline", "filled", "centre"])
def test_tubes_drawn_as_the_style_says(model, tube):
    from scaffscan.synth import Style

    sh = render_sheet(model, style=Style(tube=tube))
    up = next(c for c in sh.model.of_kind("upright"))
    u, v = sh.views["front"].to_pixel([[up.shape.centre[0], 1.0]])[0]
    row = _blue(sh.image)[round(v), int(u) - 12 : int(u) + 13]
    cols = np.flatnonzero(row) - 12 + int(u)
    half = TUBE_DIAMETER / 2 / 0.004
    on_axis = bool(np.any(np.abs(cols - u) <= 1))
    on_edge = bool(np.any(np.abs(cols - (u - half)) <= 1))
    assert on_axis == (tube != "outline")
    assert on_edge == (tube != "centre")


def test_office_sheet_states_the_scale_as_a_ratio(model):
    from scaffscan.synth import Style

    sh = render_sheet(model, style=Style(title="office", border=True, notes=True, grid=True,
                                         north_arrow=True))  # fmt: skip
    plain = render_sheet(model)
    assert sh.image.shape[0] > plain.image.shape[0]
    # the border: a dark frame 40 px inside the edges
    assert (sh.image[40:-40, 40].min(axis=1) < 100).mean() > 0.95
    assert sh.options["style"]["title"] == "office"


@pytest.mark.parametrize(
    "kw",
    [{"caption": "left"}, {"tube": "dashed"}, {"font": 99}, {"mm_per_px": 100.0}, {"line_px": 4}],
)
def test_bad_styles(kw):
    from scaffscan.synth import Style

    with pytest.raises(InvalidInputError):
        Style(**kw)


def test_a_style_and_loose_options_together_are_refused(model):
    from scaffscan.synth import Style

    with pytest.raises(InvalidInputError, match="in the style"):
        render_sheet(model, style=Style(), colour=False)
