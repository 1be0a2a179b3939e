"""Closest points of two lines, collinear fractions, and the batched helpers."""

from __future__ import annotations

import numpy as np
import pytest

from scaffscan.geometry import rotation_matrix
from scaffscan.geometry._batched import concat_ranges, row_dot, solve_sym3
from scaffscan.geometry._lines import closest_line_points, collinear_fraction


def test_closest_points_are_equivariant_under_a_rotation() -> None:
    p1, d1 = np.array([0.0, 0.0, 0.0]), np.array([1.0, 0.0, 0.0])
    p2, d2 = np.array([3.0, -1.0, 2.0]), np.array([0.0, 1.0, 0.0])
    s, t, dist = closest_line_points(p1, d1, p2, d2)
    assert (s, t, dist) == pytest.approx((3.0, 1.0, 2.0))
    rot = rotation_matrix([1.0, 2.0, 3.0], 40.0)
    s2, t2, dist2 = closest_line_points(rot @ p1, rot @ d1, rot @ p2, rot @ d2)
    assert (s2, t2, dist2) == pytest.approx((s, t, dist))
    assert closest_line_points(p1, d1, p2, d1)[2] == np.inf  # parallel


def test_collinear_fraction_of_a_line_and_an_arc() -> None:
    line = np.column_stack([np.linspace(0.0, 1.0, 30), np.zeros(30)])
    assert collinear_fraction(line, 0.001) == 1.0
    phi = np.linspace(0.0, np.pi, 30)
    arc = np.column_stack([np.cos(phi), np.sin(phi)])
    assert collinear_fraction(arc, 0.001) < 0.2


def test_solve_sym3_agrees_with_numpy() -> None:
    rng = np.random.default_rng(9)
    m = rng.normal(size=(5, 3, 3))
    a = m @ m.transpose(0, 2, 1) + np.eye(3)
    b = rng.normal(size=(5, 3))
    x = np.stack(
        solve_sym3(a[:, 0, 0], a[:, 0, 1], a[:, 0, 2], a[:, 1, 1], a[:, 1, 2], a[:, 2, 2],
                   b[:, 0], b[:, 1], b[:, 2]),
        axis=1,
    )  # fmt: skip
    assert np.allclose(x, np.linalg.solve(a, b[:, :, None])[:, :, 0])
    zero = np.zeros(1)
    assert [float(v[0]) for v in solve_sym3(*[zero] * 6, *[np.ones(1)] * 3)] == [0.0] * 3


def test_concat_ranges_and_row_dot() -> None:
    assert concat_ranges(np.array([3, 0, 7]), np.array([5, 0, 9])).tolist() == [3, 4, 7, 8]
    a = np.arange(12.0).reshape(4, 3)
    assert np.array_equal(row_dot(a, a), (a * a).sum(axis=1))
