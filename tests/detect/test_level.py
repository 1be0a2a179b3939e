"""level_cloud: frame recovery, exact round trip, conservative masks (simulator truth)."""

from __future__ import annotations

import numpy as np
import pytest

from scaffscan.cloud import PointCloud
from scaffscan.detect import level_cloud, point_features
from scaffscan.geometry import RigidTransform
from scaffscan.synth import build_site, generate_scaffold, placement, scan_tls


@pytest.fixture(scope="module")
def scan() -> PointCloud:
    model = generate_scaffold(n_bays=2, n_lifts=2, stair=False, rng=1)
    site = build_site(model, rng=1)
    return scan_tls(site, angular_resolution_deg=0.3, rng=1)


def _frame_error(scan: PointCloud, placed: PointCloud) -> tuple[float, np.ndarray]:
    lev = level_cloud(placed)
    back = lev.to_input.apply(lev.cloud.xyz)
    roundtrip = float(np.abs(back - placed.xyz[lev.cloud["input_index"]]).max())
    # the local frame equals the simulator's up to a shift along x
    diff = lev.cloud.xyz - scan.xyz[lev.cloud["input_index"]]
    return roundtrip, diff


@pytest.mark.parametrize(
    "transform",
    [
        RigidTransform.identity(),
        placement(yaw_deg=30, tilt_deg=2.0, tilt_azimuth_deg=40, offset=(835000, 817000, 0)),
        placement(yaw_deg=-100, tilt_deg=8.0, offset=(835000, 817000, 50)),
        # y-up: the scan delivered with its vertical along +y
        RigidTransform.from_axis_angle_deg([1, 0, 0], -90, translation=(500, 20, 3)),
    ],
)
def test_level_recovers_the_frame(scan: PointCloud, transform: RigidTransform) -> None:
    roundtrip, diff = _frame_error(scan, scan.transformed(transform))
    assert roundtrip < 1e-6
    # y (away from the wall, wall at y = 0) and z (ground at 0) are the simulator's
    assert np.abs(diff[:, 1:]).max() < 0.01
    assert diff[:, 0].std() < 0.005  # x: a constant shift only


def test_masks_keep_the_scaffold(scan: PointCloud) -> None:
    lev = level_cloud(scan)
    n = len(lev.cloud)
    assert {k: v.shape for k, v in lev.masks.items()} == {
        k: (n,) for k in ("ground", "wall", "noise", "clutter", "scaffold")
    }
    on_scaffold = lev.cloud["label"] > 0
    kept = lev.masks["scaffold"][on_scaffold].mean()
    removed = (~lev.masks["scaffold"][~on_scaffold]).mean()
    assert kept >= 0.99
    assert removed >= 0.99  # measured 0.999 on this scene
    assert lev.ground_z == 0.0


def test_voxel_thins(scan: PointCloud) -> None:
    a = level_cloud(scan, voxel=0.01)
    b = level_cloud(scan, voxel=0.05)
    assert len(b.cloud) < len(a.cloud) <= len(scan)


def test_point_features_shapes() -> None:
    rng = np.random.default_rng(0)
    plane = np.c_[rng.uniform(0, 1, (500, 2)), rng.normal(0, 1e-4, 500)]
    t = np.linspace(0, 2, 200)
    line = np.c_[t, 0 * t + 5, 0 * t + 5]
    f = point_features(np.r_[plane, line], k=12)
    assert np.median(f.scattering[:500]) < 0.01
    assert np.median(np.abs(f.normal[:500, 2])) > 0.99
    assert f.linearity[520:680].min() > 0.99
    assert np.abs(f.direction[600, 0]) > 0.999
    assert np.allclose(f.linearity + f.planarity + f.scattering, 1.0)
