"""Features on shapes of known geometry: a line is linear, a plane planar, a pole vertical;
heights above a known ground; distances to a known vertical line."""

import numpy as np
import pytest

from scaffscan.segment import SegmentParams, covariance_features, feature_names, voxelize
from scaffscan.segment._features import (
    _SCALE_FEATURES,
    height_above_ground,
    line_distance,
    voxel_features,
)

COL = {name: i for i, name in enumerate(_SCALE_FEATURES)}
X = np.array([1.0, 0.0])


def _noisy(points, sigma, seed):
    return points + np.random.default_rng(seed).normal(0, sigma, points.shape)


def test_a_horizontal_line_is_linear_and_runs_along_the_facade():
    t = np.linspace(0, 3, 600)
    line = _noisy(np.column_stack([t, 0 * t, 0 * t + 1.0]), 0.002, 1)
    f = covariance_features(line, 0.15, X)[100:500]
    assert f[:, COL["linearity"]].min() > 0.95
    assert f[:, COL["planarity"]].max() < 0.05
    assert f[:, COL["verticality"]].max() < 0.05
    assert f[:, COL["line_along"]].min() > 0.99
    assert f[:, COL["line_across"]].max() < 0.05


def test_a_pole_is_vertical():
    t = np.linspace(0, 3, 600)
    pole = _noisy(np.column_stack([0 * t, 0 * t, t]), 0.002, 2)
    f = covariance_features(pole, 0.15, X)[100:500]
    assert f[:, COL["verticality"]].min() > 0.99
    assert f[:, COL["linearity"]].min() > 0.95


@pytest.mark.parametrize("normal", ["z", "y"])
def test_a_plane_is_planar_with_its_normal(normal):
    g = np.random.default_rng(3)
    u, v = g.uniform(0, 2, (2, 4000))
    plane = np.column_stack([u, v, 0.002 * g.standard_normal(4000)])
    if normal == "y":
        plane = plane[:, [0, 2, 1]]
    f = covariance_features(plane, 0.15, X)
    inner = (u > 0.3) & (u < 1.7) & (v > 0.3) & (v < 1.7)
    assert np.median(f[inner, COL["planarity"]]) > 0.6
    assert np.median(f[inner, COL["linearity"]]) < 0.4
    assert f[inner, COL["scattering"]].max() < 0.01
    if normal == "z":
        assert f[inner, COL["normal_z"]].min() > 0.99
    else:
        assert f[inner, COL["normal_across"]].min() > 0.99
        assert f[inner, COL["normal_z"]].max() < 0.05


def test_voxels_keep_every_point():
    g = np.random.default_rng(4)
    xyz = g.uniform(0, 1, (5000, 3)) + [835000.0, 817000.0, 35.0]
    v = voxelize(xyz, 0.05)
    assert v.counts.sum() == 5000
    assert len(v.inverse) == 5000
    err = np.abs(v.centres[v.inverse] + v.origin - xyz).max()
    assert err < 0.05 * np.sqrt(3)


def test_height_above_a_tilted_ground():
    g = np.random.default_rng(5)
    xy = g.uniform(0, 20, (20000, 2))
    ground = np.column_stack([xy, 0.05 * xy[:, 0]])  # a 5 % slope
    box = np.column_stack([g.uniform(9, 10, (500, 2)), g.uniform(1.0, 2.0, 500)])
    box[:, 2] += 0.05 * box[:, 0]
    h = height_above_ground(np.concatenate([ground, box]), 1.0)
    assert np.abs(h[:20000]).max() < 0.12
    assert np.abs(h[20000:] - (box[:, 2] - 0.05 * box[:, 0])).max() < 0.12


def test_distance_to_a_vertical_line():
    p = SegmentParams()
    t = np.linspace(0, 2, 200)
    pole = np.column_stack([0 * t + 5.0, 0 * t + 5.0, t])
    probe = np.array([[6.0, 5.0, 1.0], [5.0, 8.0, 1.0], [50.0, 5.0, 1.0]])
    pts = np.concatenate([pole, probe])
    vertical = np.r_[np.ones(200, bool), np.zeros(3, bool)]
    d = line_distance(pts, vertical, p)[200:]
    assert d[:2] == pytest.approx([1.0, 3.0], abs=0.1)
    assert d[2] == p.max_line_distance


def test_feature_matrix_has_its_named_columns():
    p = SegmentParams()
    g = np.random.default_rng(6)
    xyz = g.uniform(0, 3, (3000, 3))
    f = voxel_features(voxelize(xyz, p.voxel), p)
    assert f.shape[1] == len(feature_names(p)) == 3 * len(_SCALE_FEATURES) + 3
    assert np.isfinite(f).all()


def test_params_refuse_radii_smaller_than_the_voxel():
    from scaffscan.errors import InvalidInputError

    with pytest.raises(InvalidInputError, match="radius"):
        SegmentParams(voxel=0.05, radii=(0.04, 0.2))
    with pytest.raises(InvalidInputError, match="increasing"):
        SegmentParams(radii=(0.2, 0.1))


def test_features_of_some_voxels_equal_those_of_all():
    p = SegmentParams()
    g = np.random.default_rng(7)
    t = g.uniform(0, 2, 2000)
    xyz = np.concatenate([g.uniform(0, 3, (3000, 3)), np.column_stack([t * 0 + 1, t * 0 + 1, t])])
    vox = voxelize(xyz, p.voxel)
    rows = np.sort(g.choice(len(vox.counts), 300, replace=False))
    np.testing.assert_allclose(
        voxel_features(vox, p, rows), voxel_features(vox, p)[rows], atol=1e-5
    )
