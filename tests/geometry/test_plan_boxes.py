"""near_plan_boxes: one pass gives every point a per-centre scan would, in the same order."""

from __future__ import annotations

import numpy as np
import pytest

from scaffscan.geometry import near_plan_boxes


@pytest.mark.parametrize("seed", range(5))
def test_a_superset_of_every_box_in_input_order(seed):
    rng = np.random.default_rng(seed)
    xy = rng.uniform(-20, 30, (20_000, 2))
    centres = rng.uniform(-25, 35, (int(rng.integers(1, 40)), 2))
    xy[:50] = centres[rng.integers(0, len(centres), 50)] + 0.3  # points on the boxes' edges
    half = float(rng.uniform(0.05, 1.5))
    idx = near_plan_boxes(xy, centres, half)
    assert np.all(np.diff(idx) > 0)
    sub = xy[idx]
    for c in centres:
        full = xy[(np.abs(xy - c) <= half).all(axis=1)]
        part = sub[(np.abs(sub - c) <= half).all(axis=1)]
        np.testing.assert_array_equal(part, full)
    # a superset, but not the whole cloud: no more than the 3 x 3 cells round each centre
    assert len(idx) <= len(centres) * 9 * (2 * half) ** 2 * len(xy) / 50.0**2 * 1.5 + 60


def test_nothing_to_look_at():
    assert len(near_plan_boxes(np.zeros((0, 2)), np.zeros((1, 2)), 0.5)) == 0
    assert len(near_plan_boxes(np.ones((5, 2)), np.zeros((0, 2)), 0.5)) == 0
    nan = np.array([[np.nan, 0.0], [0.0, 0.0]])
    assert near_plan_boxes(nan, np.zeros((1, 2)), 0.5).tolist() == [1]
