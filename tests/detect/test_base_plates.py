import numpy as np
import pytest

from scaffscan.detect import BasePlateParams, detect_base_plates
from scaffscan.model import ComponentKind
from scaffscan.synth import build_site, generate_scaffold, ground_height, scan_tls, set_on_ground


@pytest.fixture(scope="module")
def scene():
    model = generate_scaffold(n_bays=2, n_lifts=1, stair=False, rng=2)
    plates = model.of_kind(ComponentKind.BASE_PLATE)
    removed = plates[0]
    model = model.with_components(c for c in model if c.id != removed.id)
    site = build_site(model, clutter=False, people=False, rng=2)
    cloud = scan_tls(site, angular_resolution_deg=0.1, lift_station=False, rng=2)
    return site.model, cloud, removed


def test_plates_found_under_uprights_and_not_invented(scene):
    model, cloud, removed = scene
    uprights = model.of_kind(ComponentKind.UPRIGHT)
    found = detect_base_plates(cloud, uprights)
    truth = model.of_kind(ComponentKind.BASE_PLATE)
    seen = {c.attrs["upright"] for c in found}
    assert removed.attrs["upright"] not in seen  # no plate, no jack: nothing reported
    truth_ups = {t.attrs["upright"] for t in truth}
    assert seen <= truth_ups
    assert len(seen) >= len(truth_ups) - 1  # a far-side plate may hide behind its upright
    assert found
    for c in found:
        t = next(t for t in truth if t.attrs["upright"] == c.attrs["upright"])
        assert np.linalg.norm(c.centre - t.centre) < 0.02
        assert c.n_points > 0


def test_an_upright_standing_high_gets_no_plate(scene):
    model, cloud, _ = scene
    up = model.of_kind(ComponentKind.UPRIGHT)[0]
    assert detect_base_plates(cloud, [up], ground_z=-1.0) == []


def test_base_plate_params_are_used(scene):
    model, cloud, _ = scene
    uprights = model.of_kind(ComponentKind.UPRIGHT)
    found = detect_base_plates(cloud, uprights)
    assert found
    same = detect_base_plates(cloud, uprights, params=BasePlateParams())
    assert [(c.attrs, c.n_points) for c in same] == [(c.attrs, c.n_points) for c in found]
    # no foot has a million ground points around it: no evidence, no plate
    blind = BasePlateParams(min_ring_points=10**6)
    assert detect_base_plates(cloud, uprights, params=blind) == []
    with pytest.raises(ValueError, match="ring"):
        BasePlateParams(ring=(-0.15, 0.3))


@pytest.fixture(scope="module")
def stepped():
    """The plates of a scaffold on ground rising 4 degrees along the façade with a 0.3 m step
    up between its uprights: each lies on the ground under its upright, jacks of different
    lengths taking up the drop."""
    model = generate_scaffold(n_bays=2, n_lifts=1, stair=False, rng=2)
    xs = [float(c.centre[0]) for c in model.of_kind(ComponentKind.BASE_PLATE)]
    model = set_on_ground(
        model, slope_along_deg=4.0, step_x=float(np.median(xs)) + 0.3, step_height=0.3
    )
    site = build_site(model, clutter=False, people=False, rng=2)
    cloud = scan_tls(site, angular_resolution_deg=0.1, lift_station=False, rng=2)
    return site.model, cloud


def test_plates_on_stepped_ground_lie_on_the_ground_under_each_upright(stepped):
    model, cloud = stepped
    uprights = model.of_kind(ComponentKind.UPRIGHT)
    truth = model.of_kind(ComponentKind.BASE_PLATE)
    ground = model.metadata["ground"]
    drops = [t.attrs["jack_height"] for t in truth]
    assert max(drops) - min(drops) > 0.4  # the jacks differ: the ground is not at one height

    def under(xy):
        return ground_height(ground, xy)

    found = detect_base_plates(cloud, uprights, ground_at=under, max_foot_height=1.0)
    truth_ups = {t.attrs["upright"] for t in truth}
    assert len(found) >= len(truth_ups) - 1  # a far-side plate may hide behind its upright
    for c in found:
        t = next(t for t in truth if t.attrs["upright"] == c.attrs["upright"])
        assert np.linalg.norm(c.centre - t.centre) < 0.02  # z too: on its own terrace
    # one ground height for all: the plates on the lower ground are not looked for there
    flat = detect_base_plates(cloud, uprights, ground_z=float(max(under(np.zeros((1, 2))))))
    assert len(flat) < len(found)
