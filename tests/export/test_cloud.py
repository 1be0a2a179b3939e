"""Labelled clouds read back with laspy / plyfile: every input point in input order within
1 mm, the documented classification codes, the component of each point as the truth made it,
and its status."""

import numpy as np
import pytest

from scaffscan.errors import InvalidInputError
from scaffscan.export import CLASSIFICATION, label_cloud, write_labelled
from scaffscan.io import read_cloud
from scaffscan.model import SemanticClass, semantic_class
from scaffscan.report import STATUS_CODES, component_statuses


def test_classification_codes_are_the_documented_ones():
    assert CLASSIFICATION[SemanticClass.BACKGROUND] == 1
    assert [CLASSIFICATION[s] for s in SemanticClass if s] == list(range(65, 71))


@pytest.mark.parametrize("suffix", [".las", ".laz", ".ply"])
def test_every_point_in_order_with_its_labels(scene, tmp_path, suffix):
    path = write_labelled(scene.report, scene.cloud, tmp_path / f"labelled{suffix}")
    model = scene.report.model
    if suffix == ".ply":
        from plyfile import PlyData

        v = PlyData.read(str(path))["vertex"].data
        xyz = np.column_stack([v["x"], v["y"], v["z"]])
        cls, comp, status = v["classification"], v["component"], v["status"]
    else:
        import laspy

        las = laspy.read(str(path))
        xyz = np.column_stack([las.x, las.y, las.z])
        cls = np.asarray(las.classification)
        comp, status = np.asarray(las["component"]), np.asarray(las["status"])
        assert {"component", "status"} <= set(las.point_format.extra_dimension_names)
    assert len(xyz) == len(scene.cloud)
    assert np.abs(xyz - scene.cloud.xyz).max() < 1e-3
    truth = scene.truth_component
    assert (comp[truth < 0] == -1).all()
    assert (comp[truth >= 0] == truth[truth >= 0]).mean() > 0.97
    # classification and status follow the component of each point
    want_cls = np.array([CLASSIFICATION[semantic_class(c.kind)] for c in model.components] + [1])[
        np.where(comp >= 0, comp, len(model))
    ]
    assert (cls == want_cls).all()
    codes = np.array([STATUS_CODES[s] for s in component_statuses(scene.report)] + [0])
    assert (status == codes[np.where(comp >= 0, comp, len(model))]).all()
    assert (status == STATUS_CODES["finding"]).any()
    # and scaffscan reads it back with the same fields
    back = read_cloud(path)
    assert {"classification", "component", "status", "intensity"} <= set(back.field_names)


def test_truth_labels_of_the_input_are_replaced(scene):
    lab = label_cloud(scene.report, scene.cloud.with_fields(component=np.full(len(scene.cloud), 7)))
    assert (lab["component"][scene.truth_component < 0] == -1).all()


def test_a_file_where_the_folder_should_be_is_refused(scene, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(InvalidInputError, match="is a file, not a folder"):
        write_labelled(scene.report, scene.cloud, blocker / "labelled.laz")
    with pytest.raises(InvalidInputError, match="labelled cloud is written as"):
        write_labelled(scene.report, scene.cloud, tmp_path / "labelled.e57")
    assert [p.name for p in tmp_path.iterdir()] == ["file"]
