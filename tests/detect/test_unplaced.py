"""Uprights outside every bay: free-standing columns found, walls and bay corners left out."""

import numpy as np
import pytest

from scaffscan.detect._unplaced import unplaced_uprights
from scaffscan.model import Bay


def _column(rng, x, y, height=3.0, n=400):
    a = rng.uniform(0, 2 * np.pi, n)
    z = rng.uniform(0.2, height, n)
    r = 0.024 + rng.normal(0, 0.002, n)
    return np.c_[x + r * np.cos(a), y + r * np.sin(a), z]


def _wall(rng, n=20000):
    return np.c_[rng.uniform(-5, 10, n), rng.normal(0, 0.003, n), rng.uniform(0, 5, n)]


def test_free_columns_found_the_wall_and_bayed_ones_not():
    rng = np.random.default_rng(7)
    truth = np.array([[2.0, 1.5], [2.0, 2.23], [4.07, 1.5], [4.07, 2.23]])
    pts = np.concatenate([*(_column(rng, x, y) for x, y in truth), _wall(rng)])
    bay = Bay("B1", [[2.0, 1.5, 0], [4.07, 1.5, 0], [4.07, 2.23, 0], [2.0, 2.23, 0]])
    free = unplaced_uprights(pts, [], wall_y=0.0)
    assert len(free) == 4
    d = np.linalg.norm(free.xy[:, None] - truth[None], axis=2).min(axis=1)
    assert d.max() < 0.08
    assert len(unplaced_uprights(pts, [bay], wall_y=0.0)) == 0
    # one bay of two: only the far pair is outside every bay
    far = np.concatenate([pts, _column(rng, 6.14, 1.5), _column(rng, 6.14, 2.23)])
    assert len(unplaced_uprights(far, [bay], wall_y=0.0)) == 2


def test_a_column_inside_a_bay_is_the_bays():
    rng = np.random.default_rng(5)
    bay = Bay("B1", [[2.0, 1.5, 0], [4.07, 1.5, 0], [4.07, 2.23, 0], [2.0, 2.23, 0]])
    pts = np.concatenate([_column(rng, 3.0, 1.9), _column(rng, 7.0, 1.9), _wall(rng)])
    free = unplaced_uprights(pts, [bay], wall_y=0.0)
    assert len(free) == 1
    assert np.allclose(free.xy[0], [7.0, 1.9], atol=0.08)


def test_an_upright_mid_edge_of_a_bay_is_at_no_corner():
    rng = np.random.default_rng(9)
    merged = Bay("B1", [[0.0, 1.5, 0], [4.14, 1.5, 0], [4.14, 2.23, 0], [0.0, 2.23, 0]])
    pts = np.concatenate([_column(rng, 2.07, 1.5), _column(rng, 2.07, 2.23), _wall(rng)])
    assert len(unplaced_uprights(pts, [merged], wall_y=0.0)) == 2


def test_short_or_sparse_columns_are_no_uprights():
    rng = np.random.default_rng(3)
    pts = np.concatenate([_column(rng, 1.0, 1.0, height=1.0), _wall(rng)])
    assert len(unplaced_uprights(pts, [], wall_y=0.0)) == 0


@pytest.mark.parametrize("turn_deg", [90.0, 45.0, 30.0])
def test_the_run_direction_of_a_second_run(turn_deg):
    rng = np.random.default_rng(int(turn_deg))
    t = np.radians(turn_deg)
    along, across = np.array([np.cos(t), np.sin(t)]), np.array([-np.sin(t), np.cos(t)])
    base = np.array([12.0, 3.0])
    feet = [base + k * 2.07 * along + s * 0.73 * across for k in range(3) for s in (0, 1)]
    pts = np.concatenate([*(_column(rng, x, y) for x, y in feet), _wall(rng)])
    free = unplaced_uprights(pts, [], wall_y=0.0)
    assert len(free) == 6
    assert free.direction_deg == pytest.approx(turn_deg, abs=3.0)
