"""set_on_ground and lean_scaffold: sloped and stepped ground under a plumb frame, a frame that
leans as a whole; build_site meshes the ground the model records."""

from __future__ import annotations

import numpy as np
import pytest

from scaffscan.errors import InvalidInputError
from scaffscan.synth import (
    build_site,
    generate_scaffold,
    ground_height,
    lean_scaffold,
    set_on_ground,
)


@pytest.fixture(scope="module")
def model():
    return generate_scaffold(n_bays=3, n_lifts=2, jitter=0.01, rng=4)


def test_flat_ground_changes_nothing_but_the_record(model) -> None:
    flat = set_on_ground(model)
    assert flat.metadata["ground"]["offset"] == 0.0
    assert [c.id for c in flat.components] == [c.id for c in model.components]
    for a, b in zip(model.components, flat.components, strict=True):
        pa = a.shape.corners if hasattr(a.shape, "corners") else a.shape.axis
        pb = b.shape.corners if hasattr(b.shape, "corners") else b.shape.axis
        assert np.array_equal(pa, pb), a.id
        assert dict(a.attrs) == dict(b.attrs), a.id


@pytest.mark.parametrize(
    ("along", "across", "step"), [(4.0, 0.0, 0.0), (-7.5, 6.0, 0.0), (2.0, 0.0, 0.4)]
)
def test_plates_lie_on_the_ground_and_jacks_take_up_the_drop(model, along, across, step) -> None:
    rng = np.random.default_rng(7)
    step_x = float(rng.uniform(2.0, 5.0)) if step else None
    m = set_on_ground(
        model, slope_along_deg=along, slope_across_deg=across, step_x=step_x, step_height=step
    )
    g = m.metadata["ground"]
    plates = m.of_kind("base_plate")
    heights = []
    for p in plates:
        board = p.shape
        gz = float(ground_height(g, board.centre[None, :2])[0])
        # the plate's underside on the ground, its top plus the jack at the upright's foot
        assert float(board.corners[:, 2].mean()) - board.thickness == pytest.approx(gz, abs=1e-9)
        foot = m[p.attrs["upright"]].shape.start[2]
        assert float(board.corners[:, 2].mean()) + p.attrs["jack_height"] == pytest.approx(
            foot, abs=1e-9
        )
        heights.append(gz)
    # the highest ground under a plate is z = 0: that jack keeps the generator's extension
    assert max(heights) == pytest.approx(0.0, abs=1e-9)
    # the frame itself is untouched: plumb uprights, level decks
    assert all(u.shape.tilt_deg < 1e-9 for u in m.of_kind("upright"))
    assert all(p.shape.tilt_deg < 1e-9 for p in m.of_kind("platform"))
    # the rise over the plates follows the slope
    xs = np.array([p.shape.centre[0] for p in plates])
    if not step and across == 0.0:
        fit = np.polyfit(xs, heights, 1)[0]
        assert np.degrees(np.arctan(fit)) == pytest.approx(along, abs=1e-6)


def test_the_site_meshes_the_sloped_ground(model) -> None:
    m = set_on_ground(model, slope_along_deg=6.0)
    site = build_site(m, rng=2)
    g = m.metadata["ground"]
    bg = site.mesh.face_component == -1
    v = site.mesh.vertices[np.unique(site.mesh.faces[bg])]
    # the ground's vertices lie on the sloped plane (the wall, clutter and people stand on it)
    far = np.abs(v[:, 0] - v[:, 0].mean()) > 30
    assert far.sum() > 4
    assert np.allclose(v[far, 2], ground_height(g, v[far, :2]), atol=1e-9)
    assert site.metadata["background"][0]["name"] == "ground"


def test_a_flat_site_is_as_before(model) -> None:
    # the sloped-ground path with zero slopes builds exactly the flat site of old
    a = build_site(model, rng=3)
    b = build_site(set_on_ground(model), rng=3)
    assert np.array_equal(a.mesh.vertices, b.mesh.vertices)
    assert np.array_equal(a.mesh.faces, b.mesh.faces)
    assert a.metadata["background"][0] == {"name": "ground", "z": 0.0, "half_size": 40.0}


def test_lean_turns_the_frame_as_a_whole(model) -> None:
    m = lean_scaffold(model, lean_deg=2.5, azimuth_deg=90)
    tilts = [u.shape.tilt_deg for u in m.of_kind("upright")]
    assert np.allclose(tilts, 2.5, atol=1e-9)
    # the tops move away from the wall (+y)
    d = np.array([u.shape.end - u.shape.start for u in m.of_kind("upright")])
    assert (d[:, 1] > 0).all()
    assert np.abs(d[:, 0]).max() < 1e-9
    rec = m.metadata["defects"][-1]
    assert rec["defect"] == "scaffold_lean"
    assert rec["value"] == 2.5
    assert len(rec["components"]) == len(tilts)


def test_bad_ground_is_refused(model) -> None:
    with pytest.raises(InvalidInputError, match="slope_along_deg"):
        set_on_ground(model, slope_along_deg=30)
    with pytest.raises(InvalidInputError, match="step_x"):
        set_on_ground(model, step_height=0.2)
    with pytest.raises(InvalidInputError, match="lean_deg"):
        lean_scaffold(model, lean_deg=-1)
