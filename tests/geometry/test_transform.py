import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from scaffscan.errors import InvalidInputError
from scaffscan.geometry import RigidTransform, rotation_matrix

angles = st.floats(-360, 360, allow_nan=False)
coords = st.floats(-1e6, 1e6, allow_nan=False)


def _transform(axis, angle, t):
    if np.linalg.norm(axis) < 1e-3:
        axis = (0.0, 0.0, 1.0)
    return RigidTransform.from_axis_angle_deg(axis, angle, translation=t)


@settings(max_examples=50, deadline=None)
@given(
    st.tuples(coords, coords, coords),
    st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1)),
    angles,
)
def test_transform_composed_with_inverse_is_identity(t, axis, angle):
    T = _transform(axis, angle, t)
    np.testing.assert_allclose((T.inverse() @ T).matrix, np.eye(4), atol=1e-6)
    p = np.array([[835000.123, 817000.456, 12.345]])
    np.testing.assert_allclose(T.inverse().apply(T.apply(p)), p, atol=1e-6)


def test_composition_order():
    a = RigidTransform.from_yaw_deg(90)
    b = RigidTransform(translation=[1.0, 0.0, 0.0])
    p = np.array([[0.0, 0.0, 0.0]])
    np.testing.assert_allclose((a @ b).apply(p), a.apply(b.apply(p)), atol=1e-12)
    np.testing.assert_allclose((a @ b).apply(p), [[0.0, 1.0, 0.0]], atol=1e-12)


def test_site_grid_precision_is_kept():
    T = RigidTransform.from_yaw_deg(37.0, translation=[835000.0, 817000.0, 0.0])
    p = np.random.default_rng(1).uniform(-20, 20, (1000, 3))
    back = T.inverse().apply(T.apply(p))
    assert np.abs(back - p).max() < 1e-6  # far below a millimetre


def test_angle_deg_and_matrix_round_trip():
    T = RigidTransform.from_axis_angle_deg([1, 1, 0], 12.5, translation=[1, 2, 3])
    assert T.angle_deg == pytest.approx(12.5)
    np.testing.assert_allclose(RigidTransform.from_matrix(T.matrix).matrix, T.matrix, atol=1e-12)


def test_bad_rotations_raise():
    with pytest.raises(InvalidInputError, match="orthonormal"):
        RigidTransform(rotation=np.diag([1.0, 1.0, -1.0]))
    with pytest.raises(InvalidInputError, match="non-zero"):
        rotation_matrix([0, 0, 0], 10)
    with pytest.raises(InvalidInputError, match="homogeneous"):
        RigidTransform.from_matrix(np.ones((3, 3)))
