"""The L plan: two runs at 90° sharing the corner standard, a corner building, stations round."""

import numpy as np
import pytest

from scaffscan.errors import InvalidInputError
from scaffscan.model import TUBE_KINDS, ComponentKind
from scaffscan.synth import (
    angled_plan_scaffold,
    angled_plan_stations,
    build_site,
    l_plan_scaffold,
    l_plan_stations,
    o_plan_scaffold,
    tower_plan_scaffold,
    tower_plan_stations,
    u_plan_scaffold,
)


@pytest.mark.parametrize(("front", "side"), [(2, 2), (3, 2), (1, 3)])
def test_runs_share_one_corner_standard(front, side):
    m = l_plan_scaffold(front_bays=front, side_bays=side, bay_length=2.07)
    ups = m.of_kind(ComponentKind.UPRIGHT)
    assert len(ups) == 2 * (front + 1) + 2 * side + 1
    assert len(m.bays) == front + side
    feet = np.array([c.shape.start[:2] for c in ups])
    gaps = np.linalg.norm(feet[:, None] - feet[None], axis=2) + np.eye(len(feet)) * 9
    assert gaps.min() > 0.5  # no upright doubled
    corner = np.array([front * 2.07, 0.3])
    shared = [c for c in ups if np.allclose(c.shape.start[:2], corner, atol=1e-9)]
    assert len(shared) == 1
    assert shared[0].attrs["run"] == 1
    side_bays = [b for b in m.bays if b.id in m.metadata["runs"]["2"]]
    assert sum(shared[0].id in b.uprights for b in side_bays) == 1
    # the side run runs along -y, its outer line on the corner's x
    side_feet = np.array([c.shape.start[:2] for c in ups if c.attrs["run"] == 2])
    assert np.isclose(side_feet[:, 0].max(), corner[0])
    assert side_feet[:, 1].min() == pytest.approx(0.3 - side * 2.07)
    # no tube lies on another (the side run's first transoms and end rails are left out)
    tubes = [c for c in m.components if c.kind in TUBE_KINDS]
    mids = np.array([(c.shape.start + c.shape.end) / 2 for c in tubes])
    d = np.linalg.norm(mids[:, None] - mids[None], axis=2) + np.eye(len(mids)) * 9
    assert d.min() > 0.05
    assert len({c.id for c in m.components}) == len(m.components)


def test_building_and_stations_follow_the_corner():
    m = l_plan_scaffold(front_bays=2, side_bays=2)
    site = build_site(m, clutter=False, people=False, rng=0)
    building = [o for o in site.metadata["background"] if o["name"] == "building"]
    assert len(building) == 1
    assert building[0]["bounds"][1][0] == pytest.approx(m.metadata["plan"]["corner_x"])
    heads = l_plan_stations(site)
    x_end = 2 * 2.07
    front = heads[heads[:, 1] > 5.0]
    side = heads[heads[:, 0] > x_end + 5.0]
    assert len(front) >= 2
    assert len(side) >= 2
    on_lifts = heads[heads[:, 2] > 2.5]
    assert len(on_lifts) == 2  # one on each run's top lift


def test_bad_side_bays_raises():
    with pytest.raises(InvalidInputError, match="side_bays"):
        l_plan_scaffold(side_bays=0)


@pytest.mark.parametrize(("front", "side"), [(3, 2), (4, 1)])
def test_u_plan_has_a_run_round_each_corner(front, side):
    m = u_plan_scaffold(front_bays=front, side_bays=side)
    ups = m.of_kind(ComponentKind.UPRIGHT)
    assert len(ups) == 2 * (front + 1) + 2 * (2 * side + 1)
    assert len(m.bays) == front + 2 * side
    assert sorted(m.metadata["runs"]) == ["1", "2", "3"]
    feet = np.array([c.shape.start[:2] for c in ups])
    gaps = np.linalg.norm(feet[:, None] - feet[None], axis=2) + np.eye(len(feet)) * 9
    assert gaps.min() > 0.5  # no upright doubled
    # the left run's outer line on x = 0, its last column on the front's inner line, its
    # corner standard the front run's first inner upright
    left = [c for c in ups if c.attrs["run"] == 3]
    lf = np.array([c.shape.start[:2] for c in left])
    assert lf[:, 0].min() == pytest.approx(0.0, abs=1e-9)
    assert lf[:, 0].max() == pytest.approx(0.73)
    assert lf[:, 1].min() == pytest.approx(0.3 - side * 2.07)
    left_bays = [b for b in m.bays if b.id in m.metadata["runs"]["3"]]
    first = next(c for c in ups if np.allclose(c.shape.start[:2], [0.0, 0.3], atol=1e-9))
    assert first.attrs["run"] == 1
    assert sum(first.id in b.uprights for b in left_bays) == 1
    tubes = [c for c in m.components if c.kind in TUBE_KINDS]
    mids = np.array([(c.shape.start + c.shape.end) / 2 for c in tubes])
    d = np.linalg.norm(mids[:, None] - mids[None], axis=2) + np.eye(len(mids)) * 9
    assert d.min() > 0.05
    site = build_site(m, clutter=False, people=False, rng=0)
    building = next(o for o in site.metadata["background"] if o["name"] == "building")
    assert building["bounds"][0][0] == pytest.approx(m.metadata["plan"]["left_x"])
    heads = l_plan_stations(site)
    assert len(heads[heads[:, 0] < -5.0]) >= 2  # stations beyond the left run too
    assert len(heads[heads[:, 2] > 2.5]) == 3  # one on each run's top lift


@pytest.mark.parametrize(("front", "side"), [(3, 2), (2, 3)])
def test_a_closed_plan_has_a_run_on_every_face(front, side):
    m = o_plan_scaffold(front_bays=front, side_bays=side)
    ups = m.of_kind(ComponentKind.UPRIGHT)
    # front and back runs whole; each side run's two corner standards are the others'
    assert len(ups) == 4 * (front + 1) + 2 * (2 * side)
    assert len(m.bays) == 2 * front + 2 * side
    assert sorted(m.metadata["runs"]) == ["1", "2", "3", "4"]
    feet = np.array([c.shape.start[:2] for c in ups])
    gaps = np.linalg.norm(feet[:, None] - feet[None], axis=2) + np.eye(len(feet)) * 9
    assert gaps.min() > 0.5  # no upright doubled
    # the back run: the front run turned by 180 degrees, its inner line where the side runs end
    back_y = m.metadata["plan"]["back_y"]
    bf = np.array([c.shape.start[:2] for c in ups if c.attrs["run"] == 4])
    assert bf[:, 1].max() == pytest.approx(back_y - 0.3)
    assert bf[:, 1].min() == pytest.approx(back_y - 0.3 - 0.73)
    for run in ("2", "3"):  # each side run has two corner standards, one of each end run
        bays = [b for b in m.bays if b.id in m.metadata["runs"][run]]
        mine = {u for b in bays for u in b.uprights}
        others = {c.id: c.attrs["run"] for c in ups if c.attrs["run"] in (1, 4)}
        assert sorted(others[u] for u in mine if u in others) == [1, 4]
    tubes = [c for c in m.components if c.kind in TUBE_KINDS]
    mids = np.array([(c.shape.start + c.shape.end) / 2 for c in tubes])
    d = np.linalg.norm(mids[:, None] - mids[None], axis=2) + np.eye(len(mids)) * 9
    assert d.min() > 0.05  # no tube on another at the four corners
    assert len({c.id for c in m.components}) == len(m.components)
    assert not m.of_kind(ComponentKind.RAKER) or all(
        c.attrs["run"] in (1, 4) for c in m.of_kind(ComponentKind.RAKER)
    )  # the side runs have no open end
    site = build_site(m, clutter=False, people=False, rng=0)
    building = next(o for o in site.metadata["background"] if o["name"] == "building")
    assert building["bounds"][0][1] == pytest.approx(back_y)
    heads = l_plan_stations(site)
    assert len(heads[heads[:, 1] < back_y - 5.0]) >= 2  # stations beyond the back run
    assert len(heads[heads[:, 2] > 2.5]) == 4  # one on each run's top lift


@pytest.mark.parametrize("n_lifts", [1, 2])
def test_a_free_tower_stands_apart_railed_on_every_side(n_lifts):
    m = tower_plan_scaffold(front_bays=3, n_lifts=n_lifts)
    assert sorted(m.metadata["runs"]) == ["1", "2"]
    (tower,) = [b for b in m.bays if b.id in m.metadata["runs"]["2"]]
    mine = [c for c in m.components if c.attrs.get("run") == 2]
    ups = [c for c in mine if c.kind is ComponentKind.UPRIGHT]
    assert len(ups) == 4
    assert set(tower.uprights) == {c.id for c in ups}
    # apart from the run: 1.5 m past its last column, 1 m farther out; no member joins them
    run_feet = np.array(
        [c.shape.start[:2] for c in m.of_kind(ComponentKind.UPRIGHT) if c.attrs["run"] == 1]
    )
    feet = np.array([c.shape.start[:2] for c in ups])
    assert feet[:, 0].min() == pytest.approx(3 * 2.07 + 1.5)
    assert feet[:, 1].min() == pytest.approx(0.3 + 1.0)
    assert np.linalg.norm(run_feet[:, None] - feet[None], axis=2).min() > 1.4
    # top and mid rails and a toe-board on each of its four sides, on every lift
    rails = [c for c in mine if c.kind is ComponentKind.GUARDRAIL]
    sides = {(c.attrs["side"], c.lift) for c in rails}
    assert {s for s, _ in sides} == {"inner", "outer", "end"}
    assert len(rails) == 4 * 2 * n_lifts
    toes = [c for c in mine if c.kind is ComponentKind.TOE_BOARD]
    assert len(toes) == 4 * n_lifts
    assert not [c for c in mine if c.kind is ComponentKind.RAKER]
    assert len({c.id for c in m.components}) == len(m.components)
    site = build_site(m, clutter=False, people=False, rng=0)
    heads = tower_plan_stations(site)
    deck = heads[(heads[:, 2] > 2.5) & (heads[:, 0] > feet[:, 0].min())]
    assert len(deck) == 1  # one on the tower's top deck
    with pytest.raises(InvalidInputError, match="tower_plan_scaffold"):
        tower_plan_stations(build_site(l_plan_scaffold(), clutter=False, people=False, rng=0))


@pytest.mark.parametrize("angle", [30.0, 45.0, 60.0])
def test_angled_runs_share_one_standard_round_an_obtuse_corner(angle):
    m = angled_plan_scaffold(front_bays=3, side_bays=2, angle_deg=angle)
    ups = m.of_kind(ComponentKind.UPRIGHT)
    assert len(ups) == 2 * 4 + 2 * 3 - 1  # the side run's first inner upright is the front's
    feet = np.array([c.shape.start[:2] for c in ups])
    gaps = np.linalg.norm(feet[:, None] - feet[None], axis=2) + np.eye(len(feet)) * 9
    # the nearest two: the runs' outer corner standards, a wedge 2 w sin(a / 2) apart
    assert gaps.min() == pytest.approx(2 * 0.73 * np.sin(np.radians(angle) / 2))
    side = [b for b in m.bays if b.id in m.metadata["runs"]["2"]]
    front = [b for b in m.bays if b.id in m.metadata["runs"]["1"]]
    shared = set(side[0].uprights) & set(front[-1].uprights)
    assert len(shared) == 1
    # the side run turns by the angle, away from the scaffold
    d = side[0].corners[1, :2] - side[0].corners[0, :2]
    assert np.degrees(np.arctan2(-d[1], d[0])) == pytest.approx(angle)
    assert len(m.of_kind(ComponentKind.BASE_PLATE)) == len(ups)
    site = build_site(m, clutter=False, people=False, rng=0)
    (building,) = [o for o in site.metadata["background"] if o["name"] == "building"]
    assert building["angle_deg"] == angle
    heads = angled_plan_stations(site)
    assert len(heads[heads[:, 2] > 2.5]) == 2  # one on each run's top lift
    assert len(heads) >= 6
    with pytest.raises(InvalidInputError, match="angle_deg"):
        angled_plan_scaffold(angle_deg=90.0)
