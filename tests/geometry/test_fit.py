import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from scaffscan.errors import InvalidInputError
from scaffscan.geometry import RigidTransform, fit_circle, fit_line, fit_plane


def test_line_recovered_from_noisy_points():
    rng = np.random.default_rng(7)
    d = np.array([1.0, 2.0, 0.5]) / np.linalg.norm([1.0, 2.0, 0.5])
    t = rng.uniform(-2, 2, 500)
    p = np.array([835000.0, 817000.0, 3.0]) + np.outer(t, d) + rng.normal(0, 0.002, (500, 3))
    line = fit_line(p)
    assert line
    assert abs(abs(line.direction @ d) - 1) < 1e-5
    assert line.distance(p).mean() < 0.004
    assert line.rms == pytest.approx(0.002 * np.sqrt(2), rel=0.15)


def test_plane_normal_points_up_and_tilt():
    rng = np.random.default_rng(3)
    xy = rng.uniform(0, 2, (400, 2))
    z = 2.0 + np.tan(np.radians(5.0)) * xy[:, 0]
    plane = fit_plane(np.c_[xy, z])
    assert plane
    assert plane.normal[2] > 0
    assert plane.tilt_deg == pytest.approx(5.0, abs=1e-6)


def test_failures_are_values():
    assert not fit_line([[1, 1, 1]])
    assert not fit_line([[1, 1, 1], [1, 1, 1]])
    assert not fit_plane([[0, 0, 0], [1, 0, 0], [2, 0, 0], [3, 0, 0]])
    assert not fit_circle([[0, 0], [1, 1], [2, 2]])
    assert "at least" in fit_circle([[0, 0], [1, 1]]).reason


def test_misuse_raises():
    with pytest.raises(InvalidInputError, match=r"shape \(n, 3\)"):
        fit_line([[0, 0], [1, 1]])
    with pytest.raises(InvalidInputError, match="NaN"):
        fit_plane([[0, 0, 0], [1, 0, np.nan], [0, 1, 0]])


@settings(max_examples=40, deadline=None)
@given(
    st.floats(0.01, 0.5),
    st.floats(0.3, 2 * np.pi),
    st.floats(-1000, 1000),
    st.floats(-1000, 1000),
)
def test_circle_on_an_arc(radius, span, cx, cy):
    rng = np.random.default_rng(0)
    t = rng.uniform(0, span, 60)
    p = np.c_[cx + radius * np.cos(t), cy + radius * np.sin(t)]
    c = fit_circle(p)
    assert c
    assert c.radius == pytest.approx(radius, rel=1e-6)
    np.testing.assert_allclose(c.centre, [cx, cy], atol=1e-6 * max(1.0, radius))


def test_half_tube_seen_from_one_side_gives_diameter():
    rng = np.random.default_rng(11)
    t = rng.uniform(-np.pi / 2, np.pi / 2, 80)
    r = 0.04830 / 2
    p = np.c_[r * np.cos(t), r * np.sin(t)] + rng.normal(0, 0.0005, (80, 2))
    c = fit_circle(p)
    assert c
    assert abs(2 * c.radius - 0.0483) < 0.003


@settings(max_examples=30, deadline=None)
@given(st.floats(-180, 180), st.tuples(st.floats(-50, 50), st.floats(-50, 50), st.floats(-5, 5)))
def test_line_fit_is_equivariant_under_rigid_transforms(yaw, t):
    rng = np.random.default_rng(5)
    p = np.outer(rng.uniform(0, 3, 50), [0.2, 0.3, 1.0]) + rng.normal(0, 1e-3, (50, 3))
    T = RigidTransform.from_axis_angle_deg([0.3, 0.1, 1.0], yaw, translation=t)
    a, b = fit_line(p), fit_line(T.apply(p))
    assert a
    assert b
    assert abs(abs(T.apply_vectors([a.direction])[0] @ b.direction) - 1) < 1e-9
    assert b.distance(T.apply([a.point]))[0] < 1e-9
