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
