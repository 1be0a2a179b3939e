"""Meshing the scaffold and building its site: labels, coverage, bounds, size and speed."""

from __future__ import annotations

import numpy as np
import pytest

from scaffscan.errors import InvalidInputError
from scaffscan.model import Board, ScaffoldModel, SemanticClass, Tube, semantic_class
from scaffscan.synth import (
    DEFECTS,
    Site,
    build_site,
    generate_scaffold,
    inject_defect,
    mesh_scaffold,
)


@pytest.fixture(scope="module")
def model() -> ScaffoldModel:
    return generate_scaffold(n_bays=3, n_lifts=2)


@pytest.fixture(scope="module")
def site(model: ScaffoldModel) -> Site:
    return build_site(model, rng=4)


def _points(m: ScaffoldModel) -> np.ndarray:
    pts = []
    for c in m:
        s = c.shape
        pts.append(s.axis if isinstance(s, Tube) else s.corners)
    return np.concatenate(pts)


def test_labels_and_components_agree_with_the_model(model: ScaffoldModel, site: Site) -> None:
    mesh = site.mesh
    assert site.model is model
    assert mesh.vertices.dtype == np.float64
    assert mesh.faces.dtype == np.int64
    assert mesh.faces.max() < len(mesh.vertices)
    scaffold = mesh.face_component >= 0
    assert set(np.unique(mesh.face_component[scaffold])) == set(range(len(model)))
    kinds = np.array([int(semantic_class(c.kind)) for c in model])
    np.testing.assert_array_equal(mesh.face_label[scaffold], kinds[mesh.face_component[scaffold]])
    assert np.all(mesh.face_label[~scaffold] == SemanticClass.BACKGROUND)
    assert np.all(mesh.face_component[~scaffold] == -1)
    assert (~scaffold).any()
    labels = set(np.unique(mesh.face_label[scaffold]).tolist())
    assert labels == {1, 2, 3, 4, 5, 6}


def test_each_component_sits_where_the_model_says(model: ScaffoldModel, site: Site) -> None:
    mesh = site.mesh
    assert len(model)
    for i, c in enumerate(model):
        v = mesh.vertices[np.unique(mesh.faces[mesh.face_component == i])]
        s = c.shape
        pts = s.axis if isinstance(s, Tube) else s.corners
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        margin = 0.25 if c.kind.value == "stair" else 0.16  # stringer depth; jack stem height
        assert np.all(v.min(axis=0) >= lo - margin), c.id
        assert np.all(v.max(axis=0) <= hi + margin), c.id


def test_mesh_bounds_contain_the_model(model: ScaffoldModel, site: Site) -> None:
    lo, hi = site.mesh.vertices.min(axis=0), site.mesh.vertices.max(axis=0)
    pts = _points(model)
    assert np.all(pts >= lo)
    assert np.all(pts <= hi)
    assert hi[0] - lo[0] >= 79.0
    assert hi[1] - lo[1] >= 79.0


def test_platforms_are_meshed_plank_by_plank(model: ScaffoldModel) -> None:
    mesh = mesh_scaffold(model, tube_sections=8)
    assert model.of_kind("platform")
    for c in model.of_kind("platform"):
        b = c.shape
        assert isinstance(b, Board)
        faces = mesh.face_component == model.index_of(c.id)
        assert faces.sum() == 12 * len(b.planks)
        v = mesh.vertices[np.unique(mesh.faces[faces])]
        deck = b.corners[0, 2]
        assert v[:, 2].max() == pytest.approx(deck)
        assert v[:, 2].min() == pytest.approx(deck - b.thickness)
        # the gap between planks is real: no vertex in the middle of a gap
        ys = sorted((p.corners[:, 1].min(), p.corners[:, 1].max()) for p in b.planks)
        mid = (ys[0][1] + ys[1][0]) / 2
        assert not np.any(np.abs(v[:, 1] - mid) < 1e-3)


def test_tube_facets_and_toe_boards_inside_the_bay(model: ScaffoldModel) -> None:
    mesh = mesh_scaffold(model, tube_sections=12)
    u = model.index_of("U1")
    assert (mesh.face_component == u).sum() == 4 * 12
    assert model.of_kind("toe_board")
    for c in model.of_kind("toe_board"):
        v = mesh.vertices[np.unique(mesh.faces[mesh.face_component == model.index_of(c.id)])]
        bay = model.bay(c.bay)  # type: ignore[arg-type]
        lo, hi = bay.corners.min(axis=0), bay.corners.max(axis=0)
        assert np.all(v[:, :2] >= lo[:2])
        assert np.all(v[:, :2] <= hi[:2])
    with pytest.raises(InvalidInputError, match="tube_sections"):
        mesh_scaffold(model, tube_sections=2)


def test_background_wall_ground_and_clear_clutter(model: ScaffoldModel, site: Site) -> None:
    assert site.wall_y == 0.0
    mesh = site.mesh
    scaffold_v = mesh.vertices[np.unique(mesh.faces[mesh.face_component >= 0])]
    assert scaffold_v[:, 1].min() > 0.0  # the scaffold stands in front of the wall
    names = [o["name"] for o in site.metadata["background"]]  # type: ignore[attr-defined]
    assert names.count("person") == 2
    assert {"ground", "wall", "tube_stack", "board_stack", "pallet"} <= set(names)
    hi = scaffold_v.max(axis=0)
    for o in site.metadata["background"]:  # type: ignore[attr-defined]
        if o["name"] in ("tube_stack", "pallet"):
            assert o["origin"][1] > hi[1] + 1.0
        if o["name"] == "board_stack":
            assert o["origin"][0] > hi[0] + 1.0
        if o["name"] == "wall":
            assert o["bounds"][1][1] == 0.0
            assert o["bounds"][1][2] > hi[2]
            assert o["windows"] > 0
    bare = build_site(model, wall=False, ground=False, clutter=False, people=False)
    assert bare.wall_y is None
    assert np.all(bare.mesh.face_component >= 0)
    assert len(bare.mesh.faces) == site.metadata["n_scaffold_faces"]


def test_site_is_seeded(model: ScaffoldModel) -> None:
    a, b, c = (build_site(model, rng=s) for s in (1, 1, 2))
    np.testing.assert_array_equal(a.mesh.vertices, b.mesh.vertices)
    assert a.metadata == b.metadata
    assert a.metadata != c.metadata


def test_defective_model_meshes() -> None:
    m = generate_scaffold(n_bays=3, n_lifts=2)
    rng = np.random.default_rng(0)
    for name in DEFECTS:
        m = inject_defect(m, name, rng=rng)
    site = build_site(m, rng=0)
    assert set(np.unique(site.mesh.face_component[site.mesh.face_component >= 0])) == set(
        range(len(m))
    )
    tilted = next(c for c in m if "tilted_platform" in c.attrs.get("defects", ()))
    v = site.mesh.vertices[
        np.unique(site.mesh.faces[site.mesh.face_component == m.index_of(tilted.id)])
    ]
    deck = m.bay(tilted.bay).lifts[tilted.lift - 1].z  # type: ignore[arg-type, operator]
    assert v[:, 2].min() < deck - 0.1


def test_a_six_bay_three_lift_site_is_small() -> None:
    m = generate_scaffold(n_bays=6, n_lifts=3)  # its speed: benchmarks/bench_simulate.py
    site = build_site(m, rng=0)
    assert len(site.mesh.faces) < 1_000_000
