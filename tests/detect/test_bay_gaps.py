"""bay_gaps: a place along a run between two bays found where no bay stands is found, with its
bays either side, its length and its centre; a complete run has none."""

from __future__ import annotations

import numpy as np
import pytest

from scaffscan.detect import detect_bays
from scaffscan.detect._bay_grid import bay_gaps
from scaffscan.geometry import RigidTransform, rotation_matrix
from scaffscan.model import Component, Tube

LENGTHS = (1.57, 2.07, 2.57, 3.07)


def _run(rng: np.random.Generator, n_bays: int) -> tuple[list[Component], np.ndarray]:
    """Uprights of one run (bay lengths from the system's), jittered 3 mm, turned to a random
    yaw and moved; returns them and the column positions along the run (before the move)."""
    xs = np.r_[0.0, np.cumsum(rng.choice(LENGTHS, n_bays))]
    turn = RigidTransform(
        rotation=rotation_matrix([0, 0, 1], float(rng.uniform(0, 360))),
        translation=np.r_[rng.uniform(-50, 50, 2), 0.0],
    )
    ups = []
    for i, x in enumerate(xs):
        for j, y in enumerate((0.3, 1.03)):
            foot = np.array([x, y, 0.15]) + np.r_[rng.normal(0, 0.003, 2), 0.0]
            a, b = turn.apply(np.stack([foot, foot + [0, 0, 4.0]]))
            ups.append(Component(f"U{2 * i + j}", "upright", Tube(a, b)))
    return ups, xs


@pytest.mark.parametrize("seed", range(6))
def test_a_missing_bay_is_a_gap_of_its_length(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(3, 7))
    ups, xs = _run(rng, n)
    found, _ = detect_bays(ups)
    assert len(found) == n
    assert bay_gaps(found) == ()
    k = int(rng.integers(1, n - 1))  # a middle bay the detector did not make
    kept = [b for i, b in enumerate(found) if i != k]
    gaps = bay_gaps(kept)
    assert len(gaps) == 1
    g = gaps[0]
    assert (g.before, g.after) == (found[k - 1].id, found[k + 1].id)
    assert abs(g.length - found[k].length) < 0.01
    assert np.abs(np.diff(xs) - found[k].length).min() < 0.015  # a true bay's length
    assert np.linalg.norm(g.centre - found[k].centre[:2]) < 0.02


def test_two_bays_apart_by_less_than_the_least_gap_are_one_run():
    ups, _ = _run(np.random.default_rng(9), 3)
    found, _ = detect_bays(ups)
    assert bay_gaps(found, min_gap=0.3) == ()
    assert bay_gaps(found[:1]) == ()
