"""The scanner simulator: generate a known scene, scan it, recover what was put in."""

from __future__ import annotations

import numpy as np
import pytest

from scaffscan.errors import InvalidInputError
from scaffscan.model import Board, Component, ComponentKind, SemanticClass, Tube, semantic_class
from scaffscan.synth import default_path, default_stations, scan_slam, scan_tls
from scaffscan.synth._testscene import box_mesh, ground_and_wall, scene_site, small_site

SIGMA = 0.002
R = 0.0483 / 2
FACET = R * (1 - np.cos(np.pi / 32))  # the 32-sided mesh lies inside the true cylinder


# ------------------------------------------------------------------ helpers
def _box_distance(p: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Distance of points (n, 3) to the surface of the box [lo, hi]."""
    outside = np.linalg.norm(np.maximum(np.maximum(lo - p, p - hi), 0.0), axis=1)
    inside = np.minimum(p - lo, hi - p).min(axis=1)
    return np.where(inside > 0, inside, outside)


def _tube_residual(p: np.ndarray, tube: Tube) -> tuple[np.ndarray, np.ndarray]:
    """Radial distance from the axis minus the radius, and position along the axis (metres)."""
    u = tube.direction
    rel = p - tube.start
    along = rel @ u
    radial = np.linalg.norm(rel - along[:, None] * u, axis=1)
    return radial - tube.diameter / 2, along


@pytest.fixture(scope="module")
def site():
    return small_site()


@pytest.fixture(scope="module")
def tls(site):
    return scan_tls(site, angular_resolution_deg=0.15, range_noise=SIGMA, rng=1)


# ---------------------------------------------------------------- TLS truth
def test_fields_and_dtypes(tls):
    assert set(tls.field_names) == {"label", "component", "station", "intensity"}
    assert tls["label"].dtype == np.uint8
    assert tls["component"].dtype == np.int32
    assert tls["station"].dtype == np.int16
    assert tls["intensity"].dtype == np.float32
    assert len(tls) > 100_000


@pytest.mark.slow
def test_every_point_lies_on_the_surface_it_is_labelled_with(site, tls):
    comps = site.model.components
    comp = tls["component"]
    tol = 5 * SIGMA + FACET + 1e-4
    n_tube = n_board = 0
    for i, c in enumerate(comps):
        p = tls.xyz[comp == i]
        if isinstance(c.shape, Tube):
            res, along = _tube_residual(p, c.shape)
            side = (along > 0.01) & (along < c.shape.length - 0.01)  # leave the end caps out
            assert np.abs(res[side]).max() <= tol, c.id
            # caps lie within the radius
            assert (res[~side] <= tol).all(), c.id
            n_tube += len(p)
        else:
            assert isinstance(c.shape, Board)
            lo, hi = c.shape.corners.min(axis=0), c.shape.corners.max(axis=0)
            lo = lo - [0, 0, c.shape.thickness]
            assert _box_distance(p, lo, hi).max() <= 5 * SIGMA + 1e-4, c.id
            n_board += len(p)
    assert n_tube > 1000
    assert n_board > 1000
    bg = tls.xyz[comp == -1]
    boxes = [(m.bounds[0], m.bounds[1]) for m in ground_and_wall()]
    d = np.min([_box_distance(bg, lo, hi) for lo, hi in boxes], axis=0)
    assert d.max() <= 5 * SIGMA + 1e-4


def test_labels_match_the_components_hit(site, tls):
    comp, label = tls["component"], tls["label"]
    assert (label[comp == -1] == SemanticClass.BACKGROUND).all()
    want = np.array([semantic_class(c.kind) for c in site.model.components], dtype=np.uint8)
    assert (label[comp >= 0] == want[comp[comp >= 0]]).all()
    seen = set(np.unique(label).tolist())
    assert {SemanticClass.VERTICAL, SemanticClass.HORIZONTAL, SemanticClass.PLATFORM} <= seen


def test_intensity_is_plausible(tls):
    ints = tls["intensity"]
    assert ints.min() >= 0
    assert ints.max() <= 65535
    ground = (tls["label"] == 0) & (np.abs(tls.xyz[:, 2]) < 0.01) & (tls["station"] == 0)
    head = default_stations(small_site(), lift_station=False)[0]
    r = np.linalg.norm(tls.xyz[ground] - head, axis=1)
    assert np.corrcoef(r, ints[ground])[0, 1] < -0.5


# ---------------------------------------------------------------- occlusion
def _hidden_tube_scene(*, wall: bool):
    comps = [
        Component("front", ComponentKind.UPRIGHT, Tube([0, 1.0, 0], [0, 1.0, 3])),
        Component("hidden", ComponentKind.UPRIGHT, Tube([1, -1.5, 0], [1, -1.5, 3])),
    ]
    background = ground_and_wall() if wall else ground_and_wall()[:1]
    return scene_site(comps, background=background, wall_y=0.0 if wall else None)


@pytest.mark.slow
def test_a_tube_behind_the_wall_gets_no_points():
    stations = [[-5, 7, 1.5], [0, 8, 1.5], [6, 7, 1.5], [1, 3, 6.0]]
    walled = scan_tls(
        _hidden_tube_scene(wall=True), stations=stations, angular_resolution_deg=0.1, rng=0
    )
    counts = np.bincount(walled["component"] + 1, minlength=3)
    assert counts[1] > 100  # the front tube is seen
    assert counts[2] == 0  # the hidden one is not
    open_ = scan_tls(
        _hidden_tube_scene(wall=False), stations=stations, angular_resolution_deg=0.1, rng=0
    )
    assert np.count_nonzero(open_["component"] == 1) > 100


@pytest.mark.slow
def test_one_station_sees_only_the_near_half_of_a_tube():
    x0, y0 = 0.0, 1.0
    site = _hidden_tube_scene(wall=True)
    cloud = scan_tls(
        site, stations=[[0.0, 6.0, 1.5]], angular_resolution_deg=0.04, range_noise=0.0, rng=0
    )
    p = cloud.xyz[cloud["component"] == 0]
    p = p[(p[:, 2] > 0.05) & (p[:, 2] < 2.95)]
    assert len(p) > 500
    # angle around the axis, measured from the direction towards the station (+y)
    ang = np.degrees(np.arctan2(p[:, 0] - x0, p[:, 1] - y0))
    spread = ang.max() - ang.min()
    assert 120 < spread <= 180
    assert np.abs(ang).max() <= 90


# ---------------------------------------------------------- density, noise
def test_point_count_scales_with_inverse_square_resolution(site):
    stations = default_stations(site, lift_station=False)
    coarse = scan_tls(site, stations=stations, angular_resolution_deg=0.4, rng=0)
    fine = scan_tls(site, stations=stations, angular_resolution_deg=0.2, rng=0)
    assert len(fine) / len(coarse) == pytest.approx(4.0, rel=0.1)


def test_range_noise_is_recovered_from_plane_residuals():
    site = scene_site([], background=ground_and_wall())
    head = np.array([0.0, 6.0, 1.5])
    cloud = scan_tls(site, stations=[head], angular_resolution_deg=0.3, range_noise=0.004, rng=3)
    p = cloud.xyz
    wall = (np.abs(p[:, 1]) < 0.05) & (p[:, 2] > 0.3) & (np.abs(p[:, 0]) < 8)
    d = p[wall] - head
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    err = p[wall, 1] / d[:, 1]  # the range error along the ray that puts the point off y = 0
    assert wall.sum() > 5000
    assert np.std(err) == pytest.approx(0.004, rel=0.2)
    assert abs(np.mean(err)) < 0.0005


def test_noise_free_points_are_exact():
    site = scene_site([], background=ground_and_wall())
    cloud = scan_tls(site, stations=[[0.0, 6.0, 1.5]], angular_resolution_deg=1.0, range_noise=0)
    d = np.min([_box_distance(cloud.xyz, m.bounds[0], m.bounds[1]) for m in ground_and_wall()], 0)
    assert d.max() < 1e-4


def test_min_range_and_max_range_are_respected(site):
    head = np.array([1.0, 7.0, 1.5])
    cloud = scan_tls(
        site, stations=[head], angular_resolution_deg=0.5, max_range=8.0, min_range=2.0, rng=0
    )
    r = np.linalg.norm(cloud.xyz - head, axis=1)
    assert r.min() >= 2.0 - 5 * SIGMA
    assert r.max() <= 8.0 + 5 * SIGMA


def test_mixed_pixels_appear_on_edges_only_when_asked(site):
    stations = default_stations(site, lift_station=False)
    clean = scan_tls(site, stations=stations, angular_resolution_deg=0.3, rng=5)
    mixed = scan_tls(
        site, stations=stations, angular_resolution_deg=0.3, mixed_pixel_fraction=1.0, rng=5
    )
    assert len(mixed) == len(clean)
    moved = np.linalg.norm(mixed.xyz - clean.xyz, axis=1) > 1e-9
    assert 0 < moved.mean() < 0.2


# ----------------------------------------------------------------- stations
def test_default_stations(site):
    st = default_stations(site)
    front, lift = st[:-1], st[-1]
    assert 2 <= len(front) <= 4
    assert (front[:, 1] >= 1.03 + 6 - 1e-9).all()
    assert (front[:, 1] <= 1.03 + 10).all()
    np.testing.assert_allclose(front[:, 2], 1.5, atol=1e-6)
    assert front[0, 0] < 0 < 2 * 2.07 < front[-1, 0]
    # on a deck: above a platform, head 1.5 m over it
    assert lift[2] == pytest.approx(2.0 + 1.5)
    assert 0.35 < lift[1] < 0.98
    assert len(default_stations(site, lift_station=False)) == len(front)


def test_the_lift_station_sees_the_deck_tops(site):
    front = scan_tls(site, lift_station=False, angular_resolution_deg=0.3, rng=0)
    both = scan_tls(site, angular_resolution_deg=0.3, rng=0)

    def deck_tops(c):
        p = c.xyz[c["label"] == SemanticClass.PLATFORM]
        return np.count_nonzero(np.abs(p[:, 2] - 2.0) < 0.01)

    assert deck_tops(both) > 10 * max(deck_tops(front), 1)


def test_progress_is_reported_up_to_one(site):
    seen: list[float] = []
    scan_tls(site, angular_resolution_deg=0.5, rng=0, progress=seen.append)
    assert seen
    assert np.all(np.diff(seen) > 0)
    assert seen[-1] == pytest.approx(1.0)


def test_determinism_with_a_seed(site):
    a = scan_tls(site, angular_resolution_deg=0.5, rng=42)
    b = scan_tls(site, angular_resolution_deg=0.5, rng=42)
    c = scan_tls(site, angular_resolution_deg=0.5, rng=43)
    np.testing.assert_array_equal(a.xyz, b.xyz)
    for name in a.field_names:
        np.testing.assert_array_equal(a[name], b[name])
    assert not np.array_equal(a.xyz, c.xyz)
    s1 = scan_slam(site, horizontal_resolution_deg=2.0, speed=2.0, rng=7)
    s2 = scan_slam(site, horizontal_resolution_deg=2.0, speed=2.0, rng=7)
    np.testing.assert_array_equal(s1.xyz, s2.xyz)
    np.testing.assert_array_equal(s1["gps_time"], s2["gps_time"])


# --------------------------------------------------------------------- SLAM
def _room_site():
    """Ground, the wall at y = 0 and a side block whose face is the plane x = 12."""
    background = [*ground_and_wall(), box_mesh([12.0, 0.0, 0.0], [13.0, 10.0, 4.0])]
    return scene_site([], background=background)


def _plane_offsets(cloud, sel):
    """Mean x of the side face, y of the wall, z of the ground, per pass: (n_pass, 3)."""
    p = cloud.xyz
    side = (np.abs(p[:, 0] - 12) < 0.1) & (p[:, 1] > 1) & (p[:, 2] > 0.3)
    wall = (np.abs(p[:, 1]) < 0.1) & (p[:, 2] > 0.3) & (p[:, 0] < 11)
    ground = (np.abs(p[:, 2]) < 0.1) & (p[:, 1] > 1) & (p[:, 0] < 11)
    out = []
    for k in sel:
        own = cloud["station"] == k
        out.append([p[side & own, 0].mean(), p[wall & own, 1].mean(), p[ground & own, 2].mean()])
    return np.array(out)


SLAM_OPTS = {
    "path": [[0.0, 4.0, 1.2], [10.0, 4.0, 1.2]],
    "tilt_deg": 0.0,
    "horizontal_resolution_deg": 0.8,
    "speed": 2.0,
    "range_noise": 0.002,
    "drift_deg": 0.0,
}


def test_slam_passes_with_drift_give_doubled_surfaces():
    site = _room_site()
    drifted = scan_slam(site, drift=0.05, rng=11, **SLAM_OPTS)
    off = _plane_offsets(drifted, [0, 1])
    shift = off[1] - off[0]
    assert np.linalg.norm(shift) == pytest.approx(0.05, rel=0.15)
    still = scan_slam(site, drift=0.0, rng=11, **SLAM_OPTS)
    off = _plane_offsets(still, [0, 1])
    assert np.linalg.norm(off[1] - off[0]) < 0.003
    np.testing.assert_allclose(off[0], [12.0, 0.0, 0.0], atol=0.002)


def test_slam_fields_passes_and_time(site):
    cloud = scan_slam(site, n_passes=3, horizontal_resolution_deg=2.0, speed=2.0, rng=0)
    assert set(cloud.field_names) == {"label", "component", "station", "intensity", "gps_time"}
    assert cloud["gps_time"].dtype == np.float64
    assert sorted(np.unique(cloud["station"]).tolist()) == [0, 1, 2]
    t, k = cloud["gps_time"], cloud["station"]
    for a in range(2):
        assert t[k == a].max() < t[k == a + 1].min()
    assert np.all(np.diff(t) >= 0)
    assert np.count_nonzero(cloud["component"] >= 0) > 1000


def test_slam_first_pass_lies_on_the_truth(site):
    cloud = scan_slam(site, n_passes=1, horizontal_resolution_deg=1.0, speed=1.0, rng=0)
    sigma = 0.015
    n_checked = 0
    for i, c in enumerate(site.model.components):
        if not isinstance(c.shape, Tube):
            continue
        res, along = _tube_residual(cloud.xyz[cloud["component"] == i], c.shape)
        side = (along > 0.05) & (along < c.shape.length - 0.05)
        if side.any():
            assert np.abs(res[side]).max() <= 5 * sigma + FACET, c.id
            n_checked += 1
    assert n_checked


def test_default_path_walks_in_front_of_the_scaffold(site):
    path = default_path(site)
    assert path.shape == (2, 3)
    np.testing.assert_allclose(path[:, 1], 1.03 + 4.0, atol=0.1)
    np.testing.assert_allclose(path[:, 2], 1.2, atol=1e-6)
    assert path[0, 0] < 0 < 2 * 2.07 < path[1, 0]


def test_the_tilted_sensor_reaches_the_top_of_the_scaffold(site):
    cloud = scan_slam(site, n_passes=1, horizontal_resolution_deg=1.0, speed=1.0, rng=0)
    tubes = cloud.xyz[cloud["component"] >= 0]
    assert tubes[:, 2].max() > 3.0


# ------------------------------------------------------------ bad parameters
@pytest.mark.parametrize(
    "kwargs",
    [
        {"angular_resolution_deg": 0},
        {"angular_resolution_deg": -0.1},
        {"angular_resolution_deg": float("nan")},
        {"angular_resolution_deg": 90},
        {"stations": [[0, 1], [2, 3]]},
        {"stations": np.empty((0, 3))},
        {"stations": [[0, 1, float("inf")]]},
        {"range_noise": -0.001},
        {"max_range": 0.5, "min_range": 0.6},
        {"min_range": -1},
        {"mixed_pixel_fraction": 1.5},
        {"progress": 3},
    ],
)
def test_scan_tls_rejects_bad_parameters(site, kwargs):
    with pytest.raises(InvalidInputError):
        scan_tls(site, **kwargs)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"n_passes": 0},
        {"n_passes": 1.5},
        {"n_beams": 0},
        {"vertical_fov_deg": (10, -10)},
        {"vertical_fov_deg": (-100, 10)},
        {"vertical_fov_deg": 5},
        {"horizontal_resolution_deg": 0},
        {"rotation_hz": 0},
        {"speed": -1},
        {"path": [[0, 0, 1]]},
        {"path": [[0, 0, 1], [0, 0, 1]]},
        {"drift": -0.1},
        {"drift_deg": float("inf")},
        {"tilt_deg": 120},
        {"max_range": 0.1},
    ],
)
def test_scan_slam_rejects_bad_parameters(site, kwargs):
    with pytest.raises(InvalidInputError):
        scan_slam(site, **kwargs)


def test_a_site_is_required():
    with pytest.raises(InvalidInputError):
        scan_tls("site.ply")  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError):
        scan_slam(None)  # type: ignore[arg-type]


def test_too_many_rays_are_refused(site):
    with pytest.raises(InvalidInputError, match="rays"):
        scan_tls(site, angular_resolution_deg=0.0002)


# ------------------------------------------------------------------ the generator's sites
def test_on_a_generated_site():
    # the public names, imported here: a lost export fails this test (it is not skipped)
    from scaffscan.synth import build_site, generate_scaffold

    site = build_site(generate_scaffold(n_bays=3, n_lifts=2, rng=0), rng=0)
    stations = default_stations(site)
    assert len(stations) >= 3
    decks = [c.shape for c in site.model.of_kind("platform")]
    assert any(
        abs(stations[-1, 2] - 1.5 - d.centre[2]) < 0.05
        and np.all(d.corners.min(axis=0)[:2] <= stations[-1, :2])
        and np.all(stations[-1, :2] <= d.corners.max(axis=0)[:2])
        for d in decks
    )
    cloud = scan_tls(site, angular_resolution_deg=0.35, range_noise=SIGMA, rng=0)
    comps = site.model.components
    comp = cloud["component"]
    hit = np.unique(comp[comp >= 0])
    assert len(hit) > len(comps) // 2
    facet = R * (1 - np.cos(np.pi / 16))
    n_checked = 0
    for i in hit:
        c = comps[i]
        if isinstance(c.shape, Tube) and not c.shape.straightness:
            res, along = _tube_residual(cloud.xyz[comp == i], c.shape)
            side = (along > 0.02) & (along < c.shape.length - 0.02)
            if side.any():
                assert np.abs(res[side]).max() <= 5 * SIGMA + facet, c.id
                n_checked += 1
    assert n_checked > 20
    slam = scan_slam(site, n_passes=1, horizontal_resolution_deg=1.0, speed=1.5, rng=0)
    assert np.count_nonzero(slam["component"] >= 0) > 100
