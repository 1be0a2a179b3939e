"""upright_positions: slices, circle fits and a vote over slices, on scans with known truth."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from scaffscan.cloud import PointCloud, voxel_downsample
from scaffscan.errors import InvalidInputError
from scaffscan.register import UprightParams, upright_positions
from scaffscan.synth import build_site, generate_scaffold, scan_slam, scan_tls


def _arcs(centres, *, noise, rng, arc=np.pi, z=(0.0, 4.0), radius=0.024, per_cm=25):
    """Points on the scanner-facing arc of vertical tubes, with Gaussian noise (m)."""
    out = []
    for cx, cy in centres:
        n = int((z[1] - z[0]) * 100 * per_cm)
        t = rng.uniform(-arc / 2, arc / 2, n) - np.pi / 2
        r = radius + rng.normal(0, noise, n)
        out.append(np.c_[cx + r * np.cos(t), cy + r * np.sin(t), rng.uniform(*z, n)])
    return np.concatenate(out)


def test_partial_arcs_with_slam_noise():
    rng = np.random.default_rng(0)
    centres = np.array([[0.0, 0.3], [2.07, 0.3], [4.14, 0.3], [0.0, 1.03], [2.07, 1.03]])
    for noise, tol in [(0.002, 0.003), (0.012, 0.02)]:
        up = upright_positions(PointCloud(_arcs(centres, noise=noise, rng=rng)))
        assert len(up) == len(centres)
        d, _ = cKDTree(up).query(centres)
        assert d.max() < tol


def test_horizontal_tubes_boards_and_thick_poles_are_not_uprights():
    rng = np.random.default_rng(1)
    n = 20000
    x = rng.uniform(0, 2, n)  # a ledger cut lengthwise by every slice it meets
    t = rng.uniform(0, 2 * np.pi, n)
    ledger = np.c_[x, 0.3 + 0.024 * np.cos(t), 1.0 + 0.024 * np.sin(t)]
    ledgers = np.concatenate([ledger + [0, 0, dz] for dz in np.arange(0, 3, 0.05)])
    board = np.c_[rng.uniform(0, 2, n), np.full(n, 1.5), rng.uniform(0, 3, n)]
    pole = _arcs([[5.0, 3.0]], noise=0.002, rng=rng, radius=0.1)  # a lamp post, 20 cm across
    up = upright_positions(PointCloud(np.concatenate([ledgers, board, pole])))
    assert up.shape == (0, 2)


def test_an_upright_needs_several_slices():
    rng = np.random.default_rng(2)
    short = _arcs([[1.0, 1.0]], noise=0.002, rng=rng, z=(0.3, 0.9))  # two slices only
    assert len(upright_positions(PointCloud(short))) == 0
    assert len(upright_positions(PointCloud(short), min_slices=2)) == 1


def test_empty_and_bad_options():
    assert upright_positions(PointCloud(np.zeros((0, 3)))).shape == (0, 2)
    cloud = PointCloud(np.zeros((5, 3)))
    with pytest.raises(InvalidInputError, match="slice_thickness"):
        upright_positions(cloud, slice_thickness=0.5, slice_step=0.4)
    with pytest.raises(InvalidInputError, match="radius_range"):
        upright_positions(cloud, radius_range=(0.04, 0.01))


def test_default_params_are_the_defaults_and_a_changed_field_changes_the_outcome():
    rng = np.random.default_rng(3)
    cloud = PointCloud(_arcs([[1.0, 1.0], [3.0, 1.0]], noise=0.002, rng=rng))
    default = upright_positions(cloud)
    assert len(default) == 2
    np.testing.assert_array_equal(upright_positions(cloud, params=UprightParams()), default)
    # a half arc spreads across about 0.44 of its spread along: no tube where 0.5 is asked
    assert upright_positions(cloud, params=UprightParams(min_roundness=0.5)).shape == (0, 2)
    with pytest.raises(InvalidInputError, match="min_roundness"):
        UprightParams(min_roundness=-0.1)


@pytest.fixture(scope="module")
def site():
    truth = generate_scaffold(n_bays=3, n_lifts=2, stair=True, rng=1)
    return truth, build_site(truth, rng=1)


@pytest.mark.slow
@pytest.mark.parametrize(("scanner", "tol"), [("tls", 0.003), ("slam", 0.04)])
def test_every_upright_of_a_scan_and_nothing_else(site, scanner, tol):
    truth, s = site
    if scanner == "tls":
        cloud = scan_tls(s, angular_resolution_deg=0.12, rng=1)
    else:
        cloud = scan_slam(s, horizontal_resolution_deg=0.8, rng=1)
    # the simulator's frame is level (ground z = 0, wall y = 0): crop the ground and the wall
    # off as levelling would mask them, thin to 1 cm
    xyz = cloud.xyz
    cloud = voxel_downsample(cloud.select((xyz[:, 2] > 0.05) & (xyz[:, 1] > 0.05)), voxel=0.01)
    want = np.array([c.shape.start[:2] for c in truth.of_kind("upright")])
    up = upright_positions(cloud, ground_z=0.0)
    assert up.shape == (len(want), 2)
    d, _ = cKDTree(up).query(want)
    assert d.max() < tol
