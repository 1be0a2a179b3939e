"""level_cloud: frame recovery, exact round trip, masks that follow the scan (simulator truth)."""

from __future__ import annotations

import numpy as np
import pytest

from scaffscan import pipeline
from scaffscan.cloud import PointCloud
from scaffscan.detect import Levelled, LevelParams, level_cloud, point_features
from scaffscan.detect._level_geometry import _voxel_first
from scaffscan.geometry import RigidTransform
from scaffscan.synth import build_site, generate_scaffold, placement, scan_tls
from scaffscan.synth._testscene import small_site

MASKS = ("ground", "wall", "noise", "clutter", "scaffold")


def _bare(cloud: PointCloud) -> PointCloud:
    return cloud.without_fields(*[f for f in ("label", "component") if f in cloud])


@pytest.fixture(scope="module")
def scan() -> PointCloud:
    model = generate_scaffold(n_bays=2, n_lifts=2, stair=False, rng=1)
    site = build_site(model, rng=1)
    return scan_tls(site, angular_resolution_deg=0.3, rng=1)


@pytest.fixture(scope="module")
def small() -> PointCloud:
    return scan_tls(small_site(), angular_resolution_deg=0.5, rng=0)


@pytest.fixture(scope="module")
def sparse() -> PointCloud:
    """The scan of issue 3: its scaffold mask was empty (the vertical was taken from the wall)."""
    return pipeline.simulate(n_bays=2, n_lifts=1, resolution_deg=0.15, rng=8).cloud


@pytest.fixture(scope="module")
def slam() -> PointCloud:
    """SLAM at 0.4 degrees: 15 mm range noise, two passes with drift, clutter and people."""
    sim = pipeline.simulate(n_bays=1, n_lifts=1, scanner="slam", resolution_deg=0.4, rng=12)
    return sim.cloud


@pytest.fixture(scope="module")
def levelled(scan: PointCloud, sparse: PointCloud, slam: PointCloud) -> dict[str, Levelled]:
    clouds = {"tls_0.3": scan, "tls_0.15": sparse, "slam_0.4": slam}
    return {k: level_cloud(_bare(c), rng=0) for k, c in clouds.items()}


def _truth(levelled: dict[str, Levelled], name: str, cloud: PointCloud) -> np.ndarray:
    return np.asarray(cloud["label"][levelled[name].cloud["input_index"]] > 0)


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


@pytest.mark.slow
@pytest.mark.parametrize(
    ("name", "min_removed"),
    # measured: removed 0.998 (TLS 0.3), 0.997 (TLS 0.15), 0.996 (SLAM); kept >= 0.9998
    [("tls_0.3", 0.99), ("tls_0.15", 0.99), ("slam_0.4", 0.98)],
)
def test_masks_keep_the_scaffold(
    levelled: dict[str, Levelled],
    scan: PointCloud,
    sparse: PointCloud,
    slam: PointCloud,
    name: str,
    min_removed: float,
) -> None:
    cloud = {"tls_0.3": scan, "tls_0.15": sparse, "slam_0.4": slam}[name]
    lev = levelled[name]
    n = len(lev.cloud)
    assert {k: v.shape for k, v in lev.masks.items()} == {k: (n,) for k in MASKS}
    # every point in exactly one class
    total = sum(lev.masks[k].astype(int) for k in MASKS)
    assert (total == 1).all()
    on_scaffold = _truth(levelled, name, cloud)
    sc = lev.masks["scaffold"]
    assert sc.sum() > 0.9 * on_scaffold.sum()
    assert sc[on_scaffold].mean() >= 0.99
    assert (~sc[~on_scaffold]).mean() >= min_removed
    assert lev.ground_z == 0.0
    # the wall is seen in all of them
    assert lev.masks["wall"].any()


@pytest.mark.slow
def test_feet_are_not_ground(levelled: dict[str, Levelled], sparse: PointCloud) -> None:
    # base plates and the feet of the uprights lie in the ground band: they stay scaffold
    lev = levelled["tls_0.15"]
    low = _truth(levelled, "tls_0.15", sparse) & (lev.cloud.xyz[:, 2] < 0.05)
    assert low.sum() > 50
    assert lev.masks["scaffold"][low].mean() >= 0.95


@pytest.mark.slow
def test_clutter_is_removed(levelled: dict[str, Levelled], slam: PointCloud) -> None:
    # background standing in front of the scaffold (material stacks, a person) is clutter
    lev = levelled["slam_0.4"]
    p = lev.cloud.xyz
    bg = ~_truth(levelled, "slam_0.4", slam)
    front = bg & (p[:, 1] > 3.0) & (p[:, 2] > 0.1)
    assert front.sum() > 1000
    assert lev.masks["clutter"][front].mean() >= 0.95


@pytest.mark.slow
def test_placed_scan_gives_the_same_masks(
    sparse: PointCloud, levelled: dict[str, Levelled]
) -> None:
    t = placement(yaw_deg=37, tilt_deg=10.0, tilt_azimuth_deg=20, offset=(835000, 817000, 35))
    placed = level_cloud(_bare(sparse).transformed(t), rng=0)
    ref = levelled["tls_0.15"]
    # the voxel grids differ; compare the points both kept
    common, ia, ib = np.intersect1d(
        ref.cloud["input_index"], placed.cloud["input_index"], return_indices=True
    )
    assert len(common) > 0.3 * len(ref.cloud)
    for k in MASKS:
        agree = (ref.masks[k][ia] == placed.masks[k][ib]).mean()
        assert agree >= 0.999, (k, agree)
    # the same local frame up to a shift along x
    d = ref.cloud.xyz[ia] - placed.cloud.xyz[ib]
    assert np.abs(d[:, 1:]).max() < 0.01
    assert d[:, 0].std() < 0.005
    on = np.asarray(sparse["label"][placed.cloud["input_index"]] > 0)
    assert placed.masks["scaffold"][on].mean() >= 0.99


def test_isolated_specks_are_noise(small: PointCloud) -> None:
    rng = np.random.default_rng(3)
    # specks well above the scaffold, metres apart
    lo, hi = small.xyz.min(axis=0), small.xyz.max(axis=0)
    specks = np.c_[
        rng.uniform(lo[0], hi[0], 60), rng.uniform(2, 12, 60), rng.uniform(hi[2] + 3, hi[2] + 9, 60)
    ]
    xyz = np.r_[small.xyz, specks]
    lev = level_cloud(PointCloud(xyz), rng=0)
    is_speck = lev.cloud["input_index"] >= len(small)
    assert is_speck.sum() == 60
    assert lev.masks["noise"][is_speck].all()
    assert lev.masks["noise"].sum() < 200


def test_contract(small: PointCloud) -> None:
    lev = level_cloud(small.with_fields(input_index=np.arange(len(small)) + 7), rng=0)
    idx = lev.cloud["input_index"]
    assert idx.dtype == np.int64
    assert len(np.unique(idx)) == len(idx)
    # the input's own input_index field is replaced, the other fields follow the points
    assert idx.max() < len(small)
    assert (lev.cloud["label"] == small["label"][idx]).all()
    back = lev.to_input.apply(lev.cloud.xyz)
    assert np.abs(back - small.xyz[idx]).max() < 1e-6


def test_voxel_first_matches_unique() -> None:
    rng = np.random.default_rng(0)
    p = rng.uniform(-3, 3, (20000, 3)) + [835000.0, 817000.0, 30.0]
    for voxel in (0.01, 0.3, 1e-7):  # the last overflows the packed key: the np.unique path
        g = np.floor((p - p.min(axis=0)) / voxel).astype(np.int64)
        _, first = np.unique(g, axis=0, return_index=True)
        assert sorted(_voxel_first(p, voxel).tolist()) == sorted(first.tolist())


@pytest.mark.slow
def test_voxel_thins(scan: PointCloud, levelled: dict[str, Levelled]) -> None:
    a = levelled["tls_0.3"]  # voxel 0.01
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


@pytest.fixture(scope="module")
def no_ground() -> PointCloud:
    """A scan with the ground cut away (a roof, a crop): only the decks face up."""
    model = generate_scaffold(n_bays=2, n_lifts=2, stair=False, rng=1)
    site = build_site(model, ground=False, rng=1)
    return scan_tls(site, angular_resolution_deg=0.2, rng=1)


def test_no_ground_takes_the_uprights_as_vertical(no_ground: PointCloud) -> None:
    # measured: kept 1.000, removed 0.996, z 0.44 degrees off, z = 0 at truth z -0.016 m
    lev = level_cloud(_bare(no_ground), rng=0)
    on = np.asarray(no_ground["label"][lev.cloud["input_index"]] > 0)
    assert lev.masks["scaffold"][on].mean() >= 0.99
    assert not lev.masks["ground"].any()
    # the local +z in the simulator's frame (the input is the simulator's frame)
    z_in = lev.to_input.rotation @ np.array([0.0, 0.0, 1.0])
    assert np.degrees(np.arccos(np.clip(z_in[2], -1.0, 1.0))) < 1.0
    # z = 0 at the lowest base of the uprights (the base plates stand at the truth's z = 0)
    diff = lev.cloud.xyz - no_ground.xyz[lev.cloud["input_index"]]
    assert abs(float(np.median(diff[on, 2]))) < 0.05
    assert np.abs(diff[on, 2]).max() < 0.1
    # the façade along x, the wall at y = 0 and +y away from it
    assert np.abs(diff[on, 1]).max() < 0.05


def test_level_params_are_used(small: PointCloud) -> None:
    base = level_cloud(small, rng=0)
    same = level_cloud(small, rng=0, params=LevelParams())
    assert np.array_equal(same.cloud.xyz, base.cloud.xyz)
    for name in MASKS:
        assert np.array_equal(same.masks[name], base.masks[name])
    assert base.masks["scaffold"].any()
    # every cluster smaller than a million points is noise: nothing is left for the detectors
    specks = level_cloud(small, rng=0, params=LevelParams(min_cluster_points=10**6))
    assert not specks.masks["scaffold"].any()
    assert specks.masks["noise"].sum() > base.masks["noise"].sum()


def test_level_params_are_checked() -> None:
    with pytest.raises(ValueError, match="tall"):
        LevelParams(tall=-2.5)
    assert LevelParams(long_run=2.0).min_runs == 8.0
