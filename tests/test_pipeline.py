import numpy as np
import pytest

from scaffscan import pipeline
from scaffscan.errors import InvalidInputError
from scaffscan.io import read_cloud, read_report
from scaffscan.model import ComponentKind


def _small(**kw):
    opts = {"n_bays": 2, "n_lifts": 1, "resolution_deg": 0.3, "rng": 11}
    opts.update(kw)
    return pipeline.simulate(**opts)


@pytest.fixture(scope="module")
def small():
    """``_small()``: 2 bays x 1 lift at 0.3 degrees (seed 11), simulated once for the tests that
    read it."""
    return _small()


def test_simulate_is_deterministic_for_a_seed(small):
    a, b = small, _small()  # a second run with the same seed
    assert len(a.cloud) == len(b.cloud) > 1000
    np.testing.assert_array_equal(a.cloud.xyz, b.cloud.xyz)
    np.testing.assert_array_equal(a.cloud["component"], b.cloud["component"])


def test_simulate_places_cloud_and_truth_in_one_frame(small):
    local = small
    placed = _small(yaw_deg=70.0, tilt_deg=1.0, offset=(835000.0, 817000.0, 12.0))
    T = np.array(placed.truth.metadata["placement"]["matrix"])
    back = (placed.cloud.xyz - T[:3, 3]) @ T[:3, :3]
    np.testing.assert_allclose(back, local.cloud.xyz, atol=1e-6)
    u_local = local.truth.of_kind(ComponentKind.UPRIGHT)[0].shape.start
    u_placed = placed.truth.of_kind(ComponentKind.UPRIGHT)[0].shape.start
    np.testing.assert_allclose((u_placed - T[:3, 3]) @ T[:3, :3], u_local, atol=1e-6)


def test_defects_are_recorded_in_the_truth():
    scan = _small(defects=["missing_toe_board", "missing_brace"])
    assert [d["defect"] for d in scan.truth.metadata["defects"]] == [
        "missing_toe_board",
        "missing_brace",
    ]


@pytest.mark.slow
def test_slam_scan_has_passes_and_times():
    scan = _small(scanner="slam", resolution_deg=0.8)
    assert len(np.unique(scan.cloud["station"])) >= 2
    assert "gps_time" in scan.cloud


def test_unknown_defect_and_scanner_raise():
    with pytest.raises(InvalidInputError, match="unknown defect"):
        _small(defects=["missing_wall"])
    with pytest.raises(InvalidInputError, match="scanner"):
        _small(scanner="radar")


@pytest.mark.slow
def test_demo_writes_reads_back_and_keeps_millimetres(tmp_path):
    res = pipeline.demo(tmp_path, n_bays=2, n_lifts=1)
    assert res.round_trip_error < 0.0005
    assert res.n_points == len(read_cloud(res.cloud_path))
    assert read_report(res.truth_path).model.counts() == res.truth_counts
    assert res.points_per_class["vertical"] > 0
    assert res.points_per_class["platform"] > 0


@pytest.mark.slow
def test_a_removed_outer_rail_is_missing_against_the_design():
    # the wall seen behind the empty place is what shows it empty: the compliance evidence is
    # every levelled point, not only the scaffold's
    from scaffscan.synth import build_site, generate_scaffold, inject_defect, scan_tls

    design = generate_scaffold(n_bays=2, n_lifts=2, stair=False, rng=5)
    erected = inject_defect(design, "missing_guardrail", bay="B2", lift=2, rail="top", side="outer")
    cloud = scan_tls(build_site(erected, rng=5), angular_resolution_deg=0.15, rng=5)
    removed = erected.metadata["defects"][0]["components"]
    assert removed
    report = pipeline.inspect(cloud, design=design, rules=None)
    items = {i["design_id"]: i for i in report.extra["compliance"]["items"]}
    for cid in removed:
        assert items[cid]["status"] == "missing", items[cid]["message"]
