import numpy as np
import pytest

from scaffscan.cloud import PointCloud
from scaffscan.errors import InvalidInputError
from scaffscan.model import Component, ScaffoldModel, Tube
from scaffscan.synth import place, placement


def test_placement_moves_cloud_and_truth_together_at_site_grid():
    rng = np.random.default_rng(4)
    local = rng.uniform(0, 10, (500, 3))
    cloud = PointCloud(local, fields={"normal": np.tile([0.0, 0.0, 1.0], (500, 1))})
    model = ScaffoldModel([Component("U1", "upright", Tube([1, 1, 0.15], [1, 1, 4.15]))])
    T = placement(yaw_deg=123.0, tilt_deg=1.5, tilt_azimuth_deg=30.0, offset=(835000, 817000, 5))
    moved, truth = place(cloud, model, T)
    # the delivered cloud is exactly the local one moved: millimetres survive site-grid offsets
    np.testing.assert_allclose(T.inverse().apply(moved.xyz), local, atol=1e-7)
    # the truth upright is tilted by the whole-cloud tilt, as the scan is
    assert truth["U1"].shape.tilt_deg == pytest.approx(1.5, abs=1e-9)
    assert truth["U1"].shape.length == pytest.approx(4.0)
    # normals rotate with the cloud
    n = moved["normal"][0].astype(float)
    assert np.degrees(np.arccos(n[2])) == pytest.approx(1.5, abs=1e-3)


def test_placement_rejects_absurd_tilt():
    with pytest.raises(InvalidInputError, match="tilt_deg"):
        placement(tilt_deg=80.0)
