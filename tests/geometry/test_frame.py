"""perpendicular_frame: orthonormal frames about any direction, vertical ones included."""

import numpy as np

from scaffscan.geometry import perpendicular_frame


def test_frames_are_orthonormal_for_any_direction():
    rng = np.random.default_rng(0)
    d = rng.normal(size=(500, 3))
    d = np.concatenate([d, [[0, 0, 1.0], [0, 0, -1.0], [1e-9, 0, 1.0]]])
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    u, v = perpendicular_frame(d)
    for a, b in ((u, v), (u, d), (v, d)):
        np.testing.assert_allclose((a * b).sum(axis=1), 0.0, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(u, axis=1), 1.0)
    np.testing.assert_allclose(np.linalg.norm(v, axis=1), 1.0)
    # right-handed: d = u x v
    np.testing.assert_allclose(np.cross(u, v), d, atol=1e-12)
