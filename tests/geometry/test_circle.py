"""Batched and fixed-radius circle fits: generate, perturb, recover."""

from __future__ import annotations

import numpy as np
import pytest

from scaffscan.geometry import fit_circle
from scaffscan.geometry._circle import (
    arc_coverage_deg,
    fit_circles,
    fixed_radius_circle,
    pinned_circle,
)


def test_fit_circles_recovers_each_group_as_fit_circle_does() -> None:
    rng = np.random.default_rng(7)
    centres = np.array([[0.0, 0.0], [1.0, -2.0], [5.0, 3.0]])
    radii = np.array([0.024, 0.5, 2.0])
    xs, ys, grp = [], [], []
    for g, (c, r) in enumerate(zip(centres, radii, strict=True)):
        phi = rng.uniform(0.0, np.pi, 40)  # a half circle: a scanner's view
        rr = r + rng.normal(0.0, 0.0005, 40)
        xs.append(c[0] + rr * np.cos(phi))
        ys.append(c[1] + rr * np.sin(phi))
        grp.append(np.full(40, g))
    x, y, g = np.concatenate(xs), np.concatenate(ys), np.concatenate(grp)
    centre, r, rms, cnt = fit_circles(x, y, g, 4)  # group 3 has no points
    assert cnt.tolist() == [40.0, 40.0, 40.0, 0.0]
    assert np.allclose(centre[:3], centres, atol=0.002)
    assert np.allclose(r[:3], radii, atol=0.002)
    assert (rms[:3] < 0.001).all()
    for k in range(3):
        one = fit_circle(np.column_stack([x[g == k], y[g == k]]))
        assert np.allclose(centre[k], one.centre, atol=1e-6)


def test_a_fixed_radius_circle_ignores_an_outlier() -> None:
    rng = np.random.default_rng(8)
    phi = rng.uniform(0.0, np.pi, 30)
    xy = np.column_stack([0.3 + 0.024 * np.cos(phi), -0.1 + 0.024 * np.sin(phi)])
    xy = np.vstack([xy, [[0.3, -0.05]]])  # a point of something beside the tube
    c = fixed_radius_circle(xy, 0.024)
    assert c is not None
    assert np.linalg.norm(c - [0.3, -0.1]) < 0.002
    assert fixed_radius_circle(xy[:4], 0.024) is None  # fewer than five points


def test_a_pinned_circle_stays_near_its_pin() -> None:
    phi = np.linspace(0.0, np.pi, 20)
    arc = np.column_stack([0.02 * np.cos(phi), 0.02 * np.sin(phi)])
    c = pinned_circle(arc + [0.002, 0.0], np.zeros(2), 0.02, 0.0002, reach=0.003, least=15)
    assert c is not None
    assert np.allclose(c, [0.002, 0.0], atol=1e-9)
    # a circle 1 cm off: the centre found stays within the reach of the pin
    far = arc + [0.01, 0.0]
    c = pinned_circle(far, np.zeros(2), 0.02, 0.006, reach=0.003, least=5)
    assert c is not None
    assert np.linalg.norm(c) <= 0.003 + 1e-9
    assert pinned_circle(far, np.zeros(2), 0.02, 0.0002, reach=0.003, least=15) is None


@pytest.mark.parametrize(("angles", "arc"), [([10.0, 20.0, 30.0], 20.0), ([350.0, 10.0], 20.0)])
def test_arc_coverage_wraps_round(angles: list[float], arc: float) -> None:
    assert arc_coverage_deg(np.array(angles)) == pytest.approx(arc)
