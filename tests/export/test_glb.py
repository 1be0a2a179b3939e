"""GLB reads back with trimesh: a node per component named by its id, coloured by status,
positions within 1 mm once the origin in the scene's extras is added back, the cloud as points."""

import numpy as np
import pytest

from scaffscan.export import STATUS_RGBA, write_glb
from scaffscan.model import mesh_scaffold
from scaffscan.report import component_statuses


@pytest.fixture(scope="module")
def glb(scene, tmp_path_factory):
    import trimesh

    path = write_glb(
        scene.report, tmp_path_factory.mktemp("glb") / "r.glb", cloud=scene.cloud, max_points=4000
    )
    return trimesh.load(str(path))


def test_a_node_per_component_and_the_cloud(scene, glb):
    ids = [c.id for c in scene.report.model.components]
    assert set(glb.geometry) == {*ids, "cloud"}
    assert len(glb.geometry["cloud"].vertices) == 4000


def test_positions_within_a_millimetre_and_colours_by_status(scene, glb):
    origin = np.array(glb.metadata["origin"])
    assert glb.metadata["verdict"] == "unsafe"
    model = scene.report.model
    mesh = mesh_scaffold(model, tube_sections=16)
    for i, (c, st) in enumerate(
        zip(model.components, component_statuses(scene.report), strict=True)
    ):
        g = glb.geometry[c.id]
        want = mesh.vertices[np.unique(mesh.faces[mesh.face_component == i])]
        got = np.asarray(g.vertices) + origin
        assert np.abs(got.min(axis=0) - want.min(axis=0)).max() < 1e-3
        assert np.abs(got.max(axis=0) - want.max(axis=0)).max() < 1e-3
        colours = np.unique(g.visual.face_colors, axis=0)
        assert colours.tolist() == [list(STATUS_RGBA[st])]
        assert g.metadata["id"] == c.id
        assert g.metadata["status"] == st


def test_cloud_points_lie_on_input_points(scene, glb):
    origin = np.array(glb.metadata["origin"])
    pts = np.asarray(glb.geometry["cloud"].vertices) + origin
    from scipy.spatial import cKDTree

    d, _ = cKDTree(scene.cloud.xyz).query(pts)
    assert d.max() < 1e-3
