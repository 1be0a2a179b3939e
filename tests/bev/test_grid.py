"""The pixel <-> metre transform: inverse of itself, a point lands in the pixel holding it."""

import numpy as np
import pytest

from scaffscan.bev import BevGrid
from scaffscan.errors import InvalidInputError
from scaffscan.geometry import RigidTransform


def test_to_pixel_and_to_metres_are_inverse():
    rng = np.random.default_rng(11)
    g = BevGrid(x0=-3.2, y1=7.5, resolution=0.05, shape=(300, 200))
    xy = rng.uniform([-3.2, -7.5], [6.8, 7.5], (500, 2))
    assert np.allclose(g.to_metres(g.to_pixel(xy)), xy, atol=1e-9)


def test_a_point_lies_in_the_pixel_its_coordinates_floor_to():
    rng = np.random.default_rng(12)
    g = BevGrid(x0=0.0, y1=10.0, resolution=0.1, shape=(100, 100))
    xy = rng.uniform(0.0, 10.0, (200, 2))
    col, row = np.floor(g.to_pixel(xy)).T
    centre = g.to_metres(np.column_stack([col + 0.5, row + 0.5]))
    assert np.abs(centre - xy).max() <= 0.05 + 1e-9  # half a pixel each way
    assert (row >= 0).all()
    assert (row < 100).all()
    # rows count down from the top: a larger y is a smaller row
    assert g.to_pixel([[1.0, 9.0]])[0, 1] < g.to_pixel([[1.0, 2.0]])[0, 1]


def test_pixel_to_input_applies_the_carried_transform():
    t = RigidTransform.from_yaw_deg(30.0, translation=(100.0, -50.0, 2.0))
    g = BevGrid(x0=0.0, y1=4.0, resolution=0.05, shape=(80, 80), to_input=t)
    rc = np.array([[10.0, 20.0]])
    local = np.column_stack([g.to_metres(rc), [0.5]])
    assert np.allclose(g.pixel_to_input(rc, 0.5), t.apply(local))


def test_bad_resolution_is_refused():
    with pytest.raises(InvalidInputError, match="resolution"):
        BevGrid(x0=0.0, y1=0.0, resolution=0.0, shape=(1, 1))
