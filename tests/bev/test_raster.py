"""Bird's-eye rasters of known boxes: positions, heights and occupancy recovered, the live
accumulator equal to one render, the PNG written."""

import cv2
import numpy as np
import pytest

from scaffscan.bev import BevAccumulator, BevParams, draw_bev, render_bev, write_png
from scaffscan.errors import InvalidInputError
from scaffscan.geometry import RigidTransform


def _boxes(rng, n=6):
    """``n`` boxes in plan 0.2-0.5 m wide, 0.3-3 m tall, 1.5 m apart at least: points through
    their volume and on their top and bottom faces, 5 mm noise in plan."""
    centres, sizes, pts = [], [], []
    while len(centres) < n:
        c = rng.uniform([-8, -6], [8, 6])
        if any(np.hypot(*(c - q)) < 1.5 for q in centres):
            continue
        w = rng.uniform(0.2, 0.5, 2)
        z0, h = rng.uniform(0.0, 1.0), rng.uniform(0.3, 3.0)
        lo = [c[0] - w[0] / 2, c[1] - w[1] / 2, z0]
        p = rng.uniform(lo, [c[0] + w[0] / 2, c[1] + w[1] / 2, z0 + h], (6000, 3))
        p[:1000, 2], p[1000:2000, 2] = z0, z0 + h  # the top and bottom faces
        centres.append(c)
        sizes.append((w, z0, h))
        pts.append(p)
    xyz = np.vstack(pts)
    xyz[:, :2] += rng.normal(0, 0.005, (len(xyz), 2))
    return np.asarray(centres), sizes, xyz


def test_box_positions_are_recovered_through_the_transform_within_a_pixel():
    rng = np.random.default_rng(21)
    centres, _, xyz = _boxes(rng)
    img = render_bev(xyz)
    mask = (img.count > 0).astype(np.uint8)
    n, _, _, cent = cv2.connectedComponentsWithStats(mask, connectivity=8)
    assert n - 1 == len(centres)
    found = img.grid.to_metres(cent[1:] + 0.5)  # centroids of pixel indices -> pixel centres
    for c in centres:
        d = np.hypot(*(found - c).T).min()
        assert d <= img.grid.resolution, (c, d)


def test_heights_and_occupancy_of_each_box():
    rng = np.random.default_rng(22)
    centres, sizes, xyz = _boxes(rng)
    img = render_bev(xyz, z0=0.0)
    for c, (_w, z0, h) in zip(centres, sizes, strict=True):
        col, row = np.floor(img.grid.to_pixel([c])[0]).astype(int)
        assert img.max_z[row, col] == pytest.approx(z0 + h, abs=0.05)
        assert img.min_z[row, col] == pytest.approx(z0, abs=0.05)
        # the occupancy word: every slice inside the box is set, none well above or below
        assert img.occupied(z0 + 0.2, z0 + h - 0.2)[row, col]
        assert img.filled(z0 + 0.2, z0 + h - 0.2)[row, col] >= (h - 0.4) / 0.15 - 1
        assert not img.occupied(z0 + h + 0.2, z0 + h + 2.0)[row, col]
    empty = img.count == 0
    assert np.isnan(img.max_z[empty]).all()
    assert (img.occupancy[empty] == 0).all()


def test_floors_give_each_bands_highest_point():
    # two decks stacked in one place, at 2.0 and 4.0 m, and the ground
    rng = np.random.default_rng(23)
    deck = lambda z: np.column_stack([rng.uniform(0, 1, (2000, 2)), np.full(2000, z)])  # noqa: E731
    img = render_bev(np.vstack([deck(0.0), deck(2.0), deck(4.0)]), z0=-0.3)
    fl = img.floors([2.0, 4.0])
    assert fl.shape[0] == 3
    has = img.count > 0
    for band, z in enumerate([0.0, 2.0, 4.0]):
        assert np.nanmedian(fl[band][has]) == pytest.approx(z, abs=0.16)


def test_accumulator_in_batches_equals_one_render():
    rng = np.random.default_rng(24)
    _, _, xyz = _boxes(rng, n=8)
    xyz = xyz[rng.permutation(len(xyz))]
    one = render_bev(xyz, z0=0.0)
    acc = BevAccumulator(z0=0.0)
    for part in np.array_split(xyz, 7):  # the raster grows as the batches spread out
        acc.add(part)
    many = acc.image()
    for name in ("x0", "y1", "resolution", "shape"):
        assert getattr(many.grid, name) == getattr(one.grid, name)
    assert many.n_points == len(xyz)
    for name in ("count", "occupancy"):
        assert np.array_equal(getattr(many, name), getattr(one, name))
    assert np.allclose(many.max_z, one.max_z, equal_nan=True)
    assert np.allclose(many.min_z, one.min_z, equal_nan=True)


def test_images_carry_the_transform_and_are_read_only():
    t = RigidTransform.from_yaw_deg(40.0, translation=(5.0, 5.0, 0.0))
    img = render_bev([[0, 0, 0], [1, 1, 1]], to_input=t)
    assert img.grid.to_input is t
    with pytest.raises(ValueError, match="read-only"):
        img.count[0, 0] = 3


def test_a_map_in_site_grid_coordinates_is_refused_with_the_fix():
    with pytest.raises(InvalidInputError, match="site-grid"):
        render_bev([[0, 0, 0], [835000.0, 817000.0, 0.0]])


def test_z_range_cuts_the_heights():
    img = render_bev([[0, 0, 0.5], [0, 0, 3.0], [2, 2, 1.0]], z_range=(0.0, 2.3))
    assert img.n_points == 2
    assert np.nanmax(img.max_z) <= 2.3


def test_png_is_written_and_reads_back(tmp_path):
    rng = np.random.default_rng(25)
    _, _, xyz = _boxes(rng, n=3)
    img = render_bev(xyz, params=BevParams(resolution=0.1))
    rgb = draw_bev(img)
    path = write_png(tmp_path / "bev.png", rgb)
    back = cv2.imread(str(path))
    assert back.shape == (*img.grid.shape, 3)
    assert (back[img.count == 0] == 0).all()
    assert (back[img.count > 0].max(axis=1) > 0).all()
    assert not list(tmp_path.glob(".*"))  # no temporary file left
