import numpy as np
import pytest

from scaffscan.cloud import PointCloud, nearest_spacing, voxel_downsample
from scaffscan.errors import InvalidInputError, MissingFieldError
from scaffscan.geometry import RigidTransform


def _cloud(n=100, seed=0):
    rng = np.random.default_rng(seed)
    xyz = rng.uniform(0, 5, (n, 3)) + [835000.0, 817000.0, 0.0]
    return PointCloud(
        xyz,
        fields={
            "intensity": rng.uniform(0, 1000, n),
            "normal": np.tile([0.0, 0.0, 1.0], (n, 1)),
            "label": rng.integers(0, 7, n),
            "deviation": rng.normal(size=n),
        },
    )


def test_fields_are_cast_to_their_standard_dtype():
    c = _cloud()
    assert c.xyz.dtype == np.float64
    assert c["intensity"].dtype == np.float32
    assert c["label"].dtype == np.uint8
    assert c["deviation"].dtype == np.float64  # custom field keeps its dtype


def test_cloud_is_immutable():
    c = _cloud()
    with pytest.raises(ValueError, match="read-only"):
        c.xyz[0, 0] = 1.0
    with pytest.raises(ValueError, match="read-only"):
        c["label"][0] = 3
    with pytest.raises(TypeError):
        c.fields["x2"] = np.zeros(len(c))  # type: ignore[index]


def test_construction_copies_and_never_freezes_callers_array():
    xyz = np.zeros((3, 3))
    lab = np.zeros(3, dtype=np.uint8)
    c = PointCloud(xyz, fields={"label": lab})
    xyz[0, 0] = 9.0
    lab[0] = 9
    assert c.xyz[0, 0] == 0.0
    assert c["label"][0] == 0
    c2 = c.with_fields(station=np.ones(3, dtype=np.int16))
    assert "station" in c2
    assert "station" not in c
    arr = np.ones(3)
    c.with_fields(extra=arr)
    arr[0] = 5.0  # the caller's array stays writeable


def test_select_transform_concat_keep_fields():
    c = _cloud()
    sub = c.select(c["label"] == 2)
    assert len(sub) == int((c["label"] == 2).sum())
    T = RigidTransform.from_yaw_deg(90)
    moved = c.transformed(T)
    np.testing.assert_allclose(moved["normal"], c["normal"], atol=1e-6)
    np.testing.assert_allclose(T.inverse().apply(moved.xyz), c.xyz, atol=1e-6)
    both = PointCloud.concat([c, c.without_fields("deviation")])
    assert len(both) == 2 * len(c)
    assert "deviation" not in both
    assert "intensity" in both


def test_bad_input_messages():
    with pytest.raises(InvalidInputError, match=r"shape \(n, 3\)"):
        PointCloud(np.zeros((4, 2)))
    with pytest.raises(InvalidInputError, match="NaN or Inf"):
        PointCloud([[0, 0, np.inf]])
    with pytest.raises(InvalidInputError, match="one row per point"):
        PointCloud(np.zeros((4, 3)), fields={"intensity": np.zeros(3)})
    with pytest.raises(InvalidInputError, match=r"shape \(4, 3\)"):
        PointCloud(np.zeros((4, 3)), fields={"rgb": np.zeros(4)})
    with pytest.raises(InvalidInputError, match="field name"):
        PointCloud(np.zeros((4, 3)), fields={"X": np.zeros(4)})
    with pytest.raises(MissingFieldError, match="no field 'rgb'"):
        _cloud()["rgb"]


def test_empty_cloud():
    c = PointCloud(np.empty((0, 3)))
    assert len(c) == 0
    assert np.isnan(c.bounds).all()
    assert np.isnan(nearest_spacing(c))


def test_voxel_downsample_and_spacing_on_a_grid():
    g = np.stack(np.meshgrid(*[np.arange(10) * 0.05] * 3, indexing="ij"), -1).reshape(-1, 3)
    c = PointCloud(g + [835000.0, 817000.0, 0.0])
    assert nearest_spacing(c) == pytest.approx(0.05, abs=1e-6)
    assert len(voxel_downsample(c, voxel=0.099)) == 125
    with pytest.raises(InvalidInputError, match="voxel"):
        voxel_downsample(c, voxel=0)


def test_integer_fields_refuse_values_that_would_wrap():
    with pytest.raises(InvalidInputError, match=r"'label' holds values 0\.\.300"):
        PointCloud(np.zeros((2, 3)), fields={"label": [0, 300]})
    with pytest.raises(InvalidInputError, match="whole numbers"):
        PointCloud(np.zeros((2, 3)), fields={"station": [0.5, 1.0]})
    assert PointCloud(np.zeros((2, 3)), fields={"component": [-1, 7]})["component"].tolist() == [
        -1,
        7,
    ]
