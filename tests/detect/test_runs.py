"""Runs of a scaffold: split from the tubes of an L, a run and a tower at an angle, one straight
run; merged back with the corner counted once."""

import numpy as np
import pytest

from scaffscan.detect import TubeFit
from scaffscan.detect._runs import Run, RunParams, find_runs, merge_runs
from scaffscan.geometry import RigidTransform
from scaffscan.model import Bay, Component, ComponentKind, Tube
from scaffscan.synth import generate_scaffold, l_plan_scaffold

TUBE_JITTER = 0.005
"""Seeded noise on every tube end, metres (a fit of a real scan is a few millimetres off)."""


def _fits(model, rng, transform=None):
    """The model's tubes as fits, each end moved by up to TUBE_JITTER, optionally moved."""
    out = []
    for c in model.components:
        if not isinstance(c.shape, Tube):
            continue
        t = c.shape if transform is None else c.shape.transformed(transform)
        a = t.start + rng.uniform(-TUBE_JITTER, TUBE_JITTER, 3)
        b = t.end + rng.uniform(-TUBE_JITTER, TUBE_JITTER, 3)
        out.append((c, TubeFit(Tube(a, b), np.zeros(0, np.int64), 0.001, 10, 10)))
    return out


def _columns_of(model, run_id=None):
    return {
        tuple(np.round(c.shape.centre[:2], 1))
        for c in model.of_kind(ComponentKind.UPRIGHT)
        if run_id is None or c.attrs.get("run") == run_id
    }


@pytest.mark.parametrize("yaw", [0.0, 30.0, 127.0])
def test_l_plan_splits_into_its_two_runs(yaw):
    rng = np.random.default_rng(3)
    truth = l_plan_scaffold(front_bays=3, side_bays=2, n_lifts=2)
    turn = RigidTransform.from_yaw_deg(yaw, translation=[4.0, -2.0, 0.0])
    pairs = _fits(truth, rng, turn)
    runs = find_runs([f for _, f in pairs])
    assert len(runs) == 2
    front, side = runs  # the longer first
    # square to each other, whatever the yaw
    d = (front.direction_deg - side.direction_deg) % 180.0
    assert abs(d - 90.0) < 1.0
    assert (
        abs((front.direction_deg - yaw) % 180.0) < 1.0
        or abs((front.direction_deg - yaw) % 180.0 - 180.0) < 1.0
    )
    # each run's columns are its own uprights, the corner standard in both
    assert len(front.columns) == 2 * 4
    assert len(side.columns) == 2 * 3
    shared = [p for p in front.columns if np.linalg.norm(side.columns - p, axis=1).min() < 0.05]
    assert len(shared) == 1
    # every tube of the scaffold goes to some run, each upright to its own run's
    held = {i for r in runs for i in r.tubes}
    assert held == set(range(len(pairs)))
    for k, (c, _) in enumerate(pairs):
        if c.kind is ComponentKind.UPRIGHT:
            owners = {r.id for r in runs if k in r.tubes}
            assert c.attrs["run"] in owners
    # in its own frame a run lies along +x, its outer line on +y of its inner one
    for r in runs:
        assert r.lines[1] - r.lines[0] == pytest.approx(0.73, abs=0.02)
        s = r.to_run.apply(np.c_[r.columns, np.zeros(len(r.columns))])
        assert np.ptp(s[:, 1]) == pytest.approx(0.73, abs=0.02)


def test_a_straight_run_is_one_run_in_the_levelled_frame():
    rng = np.random.default_rng(5)
    truth = generate_scaffold(n_bays=4, n_lifts=2, stair=False)
    runs = find_runs([f for _, f in _fits(truth, rng)], wall_y=0.0)
    assert len(runs) == 1
    assert runs[0].is_main


def test_a_tower_at_45_degrees_beside_a_run_is_a_run_of_its_own():
    rng = np.random.default_rng(11)
    run = generate_scaffold(n_bays=3, n_lifts=2, stair=False)
    tower = generate_scaffold(n_bays=1, n_lifts=2, stair=False)
    away = RigidTransform.from_yaw_deg(45.0, translation=[10.0, 4.0, 0.0])
    fits = [f for _, f in _fits(run, rng)] + [f for _, f in _fits(tower, rng, away)]
    runs = find_runs(fits)
    assert len(runs) == 2
    assert sorted(len(r.columns) for r in runs) == [4, 8]
    tw = next(r for r in runs if len(r.columns) == 4)
    assert abs(np.angle(np.exp(2j * np.radians(tw.direction_deg - 45.0)))) < np.radians(2.0)


def test_too_few_uprights_is_no_run():
    a = TubeFit(Tube(np.zeros(3), np.array([0.0, 0.0, 2.0])), np.zeros(0, np.int64), 0.0, 1, 1)
    assert find_runs([a]) == []


def _tube(cid, kind, a, b, run_bay=None):
    return Component(cid, kind, Tube(np.array(a, float), np.array(b, float)), bay=run_bay)


def test_merge_counts_the_corner_once():
    ident = RigidTransform()
    # two runs already in the levelled frame: run 2 repeats the corner upright and lays a
    # transom along run 1's inner ledger
    r1 = Run(1, ident, 0.0, np.zeros((0, 2)), (), (0.0, 4.14), (0.3, 1.03), 0.0)
    r2 = Run(2, ident, 90.0, np.zeros((0, 2)), (), (-1.77, 0.3), (3.41, 4.14), None)
    up1 = _tube("U1", ComponentKind.UPRIGHT, [4.14, 0.3, 0.0], [4.14, 0.3, 2.0])
    led = _tube("L1", ComponentKind.LEDGER, [2.07, 0.3, 1.0], [4.14, 0.3, 1.0], "B1")
    up2 = _tube("U1", ComponentKind.UPRIGHT, [4.141, 0.302, 0.0], [4.14, 0.3, 2.0])
    up3 = _tube("U2", ComponentKind.UPRIGHT, [3.41, 0.3, 0.0], [3.41, 0.3, 2.0])
    tr = _tube("T1", ComponentKind.TRANSOM, [3.41, 0.3, 1.0], [4.14, 0.3, 1.0])
    far = _tube("L1", ComponentKind.LEDGER, [3.41, 0.3, 1.0], [3.41, -1.77, 1.0], "B1")
    corners = np.array([[3.41, 0.3, 0.0], [3.41, -1.77, 0.0], [4.14, -1.77, 0.0], [4.14, 0.3, 0]])
    bay1 = Bay("B1", corners - [1.0, 0, 0], uprights=("U1",))
    bay2 = Bay("B1", corners, uprights=("U1", "U2"))
    comps, bays, runs = merge_runs(
        [(r1, [up1, led], [bay1]), (r2, [up2, up3, tr, far], [bay2])], params=RunParams()
    )
    ids = sorted(c.id for c in comps)
    assert ids == ["L1", "L2", "U1", "U2"]  # the repeated upright and the transom left out
    assert [b.id for b in bays] == ["B1", "B2"]
    assert bays[1].uprights == ("U1", "U2")  # the corner standard is run 1's upright
    assert runs == {"1": ["B1"], "2": ["B2"]}
    by_id = {c.id: c for c in comps}
    assert by_id["L2"].bay == "B2"
    assert by_id["L2"].attrs["run"] == 2
