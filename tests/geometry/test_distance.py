"""segment_distance against a brute-force sampling of the segment."""

import numpy as np
import pytest

from scaffscan.geometry import segment_distance


def test_segment_distance_matches_a_dense_sampling() -> None:
    rng = np.random.default_rng(3)
    a, b = rng.normal(size=3), rng.normal(size=3)
    pts = rng.normal(size=(50, 3)) * 2
    dense = a + np.linspace(0, 1, 20001)[:, None] * (b - a)
    brute = np.min(np.linalg.norm(pts[:, None] - dense[None], axis=2), axis=1)
    np.testing.assert_allclose(segment_distance(pts, a, b), brute, atol=1e-3)
    assert segment_distance(pts[:1], a, a)[0] == pytest.approx(np.linalg.norm(pts[0] - a))
