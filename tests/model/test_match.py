"""Matching: one to one, optimal, within the stated tolerances, with the deviations injected."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from scaffscan.errors import InvalidInputError
from scaffscan.model import (
    Board,
    Component,
    MatchTolerances,
    ScaffoldModel,
    Stair,
    Tube,
    match_components,
)
from scaffscan.synth import generate_scaffold, place, placement


@pytest.fixture(scope="module")
def truth() -> ScaffoldModel:
    return generate_scaffold(n_bays=4, n_lifts=2, stair=True)


def _shift_tube(c: Component, offset) -> Component:
    t = c.shape
    assert isinstance(t, Tube)
    return replace(c, id="d" + c.id, shape=replace(t, start=t.start + offset, end=t.end + offset))


def _perpendicular(direction: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    v = rng.normal(size=3)
    v -= (v @ direction) * direction
    return v / np.linalg.norm(v)


def _upright(x: float, cid: str = "U", kind: str = "upright") -> Component:
    return Component(cid, kind, Tube([x, 0, 0], [x, 0, 2]))


def test_identical_models_pair_everything_with_zero_deviation(truth: ScaffoldModel) -> None:
    m = match_components(truth, truth)
    assert len(m.pairs) == len(truth)
    assert m.unmatched_detected == m.unmatched_truth == ()
    assert all(p.detected == p.truth for p in m.pairs)
    for p in m.pairs:
        # angles come from arccos: exact to about 1e-6 degrees
        assert max(abs(v) for k, v in p.deviations.items() if k != "overlap") < 1e-5


def test_a_perpendicular_shift_is_the_position_error(truth: ScaffoldModel) -> None:
    rng = np.random.default_rng(3)
    tubes = [c for c in truth if c.is_tube]
    moved = [_shift_tube(c, 0.004 * _perpendicular(c.shape.direction, rng)) for c in tubes]
    m = match_components(ScaffoldModel(moved), truth)
    assert len(m.pairs) == len(tubes)
    assert all(p.detected == "d" + p.truth for p in m.pairs)
    pos = np.array([p.deviations["position"] for p in m.pairs])
    np.testing.assert_allclose(pos, 0.004, atol=1e-9)
    assert max(abs(p.deviations["length"]) for p in m.pairs) < 1e-9
    assert max(p.deviations["angle_deg"] for p in m.pairs) < 1e-6


def test_angle_length_and_diameter_errors_are_measured() -> None:
    truth = ScaffoldModel([Component("L1", "ledger", Tube([0, 0, 2], [2, 0, 2]))])
    a = np.radians(4.0)
    d = np.array([np.cos(a), 0, np.sin(a)])
    det_tube = Tube(np.array([1, 0, 2]) - 0.95 * d, np.array([1, 0, 2]) + 0.95 * d, diameter=0.0503)
    m = match_components(ScaffoldModel([Component("x", "ledger", det_tube)]), truth)
    dev = m.pairs[0].deviations
    assert dev["angle_deg"] == pytest.approx(4.0)
    assert dev["length"] == pytest.approx(-0.1)
    assert dev["diameter"] == pytest.approx(0.002)
    assert dev["position"] == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize(
    ("offset", "matched"), [(0.049, True), (0.051, False)], ids=["inside", "outside"]
)
def test_the_offset_tolerance_is_respected(offset: float, matched: bool) -> None:
    truth = ScaffoldModel([_upright(0.0)])
    det = ScaffoldModel([_upright(offset, "d")])
    assert bool(match_components(det, truth).pairs) is matched
    wide = MatchTolerances(tube_offset=0.06)
    assert match_components(det, truth, tolerances=wide).pairs


@pytest.mark.parametrize(("angle", "matched"), [(9.5, True), (10.5, False)])
def test_the_angle_tolerance_is_respected(angle: float, matched: bool) -> None:
    truth = ScaffoldModel([_upright(0.0)])
    a = np.radians(angle)
    d = np.array([np.sin(a), 0.0, np.cos(a)])
    tube = Tube(np.array([0, 0, 1.0]) - d, np.array([0, 0, 1.0]) + d)
    det = ScaffoldModel([Component("d", "upright", tube)])
    assert bool(match_components(det, truth).pairs) is matched


@pytest.mark.parametrize(("shift", "matched"), [(0.9, True), (1.1, False)])
def test_the_overlap_tolerance_is_respected(shift: float, matched: bool) -> None:
    # a 2 m upright slid along its axis: overlap (2 - shift) / 2; the midpoint offset stays 0
    truth = ScaffoldModel([_upright(0.0)])
    det = ScaffoldModel([Component("d", "upright", Tube([0, 0, shift], [0, 0, 2 + shift]))])
    assert bool(match_components(det, truth).pairs) is matched


def test_a_short_fragment_inside_a_tube_matches() -> None:
    truth = ScaffoldModel([_upright(0.0)])
    det = ScaffoldModel([Component("d", "upright", Tube([0.003, 0, 0.2], [0.003, 0, 0.8]))])
    p = match_components(det, truth).pairs[0]
    assert p.deviations["overlap"] == pytest.approx(1.0)
    assert p.deviations["length"] == pytest.approx(-1.4)


def test_matching_is_one_to_one_and_takes_the_closer_duplicate(truth: ScaffoldModel) -> None:
    ups = truth.of_kind("upright")
    near = [_shift_tube(c, [0.002, 0, 0]) for c in ups]
    far = [replace(_shift_tube(c, [0.03, 0, 0]), id="f" + c.id) for c in ups]
    m = match_components(ScaffoldModel(far + near), ScaffoldModel(ups))
    assert len(m.pairs) == len(ups)
    assert len({p.detected for p in m.pairs}) == len({p.truth for p in m.pairs}) == len(ups)
    assert all(p.detected == "d" + p.truth for p in m.pairs)
    assert sorted(m.unmatched_detected) == sorted(c.id for c in far)


def test_the_assignment_makes_as_many_pairs_as_the_tolerances_allow() -> None:
    # d1 is closest to A but is the only one that reaches B: a greedy choice would lose B
    truth = ScaffoldModel([_upright(0.0, "A"), _upright(0.06, "B")])
    det = ScaffoldModel([_upright(0.02, "d1"), _upright(-0.01, "d2")])
    m = match_components(det, truth)
    assert {(p.detected, p.truth) for p in m.pairs} == {("d1", "B"), ("d2", "A")}


def test_tubes_of_any_kind_pair_but_keep_their_kinds(truth: ScaffoldModel) -> None:
    ledgers = truth.of_kind("ledger")[:5]
    det = [replace(c, kind="guardrail") for c in ledgers]
    m = match_components(ScaffoldModel(det), truth)
    assert len(m.pairs) == 5
    assert not any(p.same_kind for p in m.pairs)
    assert {p.truth_kind.value for p in m.pairs} == {"ledger"}


def test_boards_pair_by_centre_size_and_orientation(truth: ScaffoldModel) -> None:
    p1 = truth.of_kind("platform")[0]
    b = p1.shape
    assert isinstance(b, Board)
    moved = replace(p1, id="dp", shape=replace(b, corners=b.corners + [0.05, 0.0, 0.0]))
    dev = match_components(ScaffoldModel([moved]), truth).pairs[0].deviations
    assert dev["centre"] == pytest.approx(0.05)
    assert dev["length"] == pytest.approx(0.0, abs=1e-12)
    # too far, too small, or turned 90 degrees in plan: no pair
    far = replace(moved, shape=replace(b, corners=b.corners + [0.3, 0.0, 0.0]))
    c = b.corners
    half = Board(np.array([c[0], c[0] + (c[1] - c[0]) * 0.4, c[3] + (c[2] - c[3]) * 0.4, c[3]]))
    centre = b.centre
    rot = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    turned = Board((c - centre) @ rot.T + centre)
    for shape in (far.shape, half, turned):
        assert not match_components(ScaffoldModel([replace(p1, shape=shape)]), truth).pairs


def test_stairs_pair_by_centre_and_direction(truth: ScaffoldModel) -> None:
    s1, _ = truth.of_kind("stair")
    st = s1.shape
    assert isinstance(st, Stair)
    more = replace(s1, id="ds", shape=replace(st, n_steps=st.n_steps + 1))
    k = st.corners
    reversed_ = replace(s1, id="dr", shape=replace(st, corners=k[[3, 2, 1, 0]]))
    m = match_components(ScaffoldModel([more, reversed_]), ScaffoldModel([s1]))
    assert [(p.detected, p.deviations["steps"]) for p in m.pairs] == [("ds", 1.0)]
    assert m.unmatched_detected == ("dr",)


def test_matching_does_not_depend_on_the_frame(truth: ScaffoldModel) -> None:
    from scaffscan.cloud import PointCloud

    rng = np.random.default_rng(5)
    tubes = [c for c in truth if c.is_tube]
    det = ScaffoldModel([_shift_tube(c, rng.normal(0, 0.01, 3)) for c in tubes])
    local = match_components(det, truth)
    T = placement(yaw_deg=37.0, tilt_deg=2.0, offset=(835000.0, 817000.0, 35.0))
    empty = PointCloud(np.zeros((1, 3)))
    _, det2 = place(empty, det, T)
    _, truth2 = place(empty, truth, T)
    placed = match_components(det2, truth2)
    assert [(p.detected, p.truth) for p in placed.pairs] == [
        (p.detected, p.truth) for p in local.pairs
    ]
    a = np.array([p.deviations["position"] for p in local.pairs])
    b = np.array([p.deviations["position"] for p in placed.pairs])
    np.testing.assert_allclose(a, b, atol=1e-6)


def test_bad_inputs_are_refused(truth: ScaffoldModel) -> None:
    with pytest.raises(InvalidInputError, match="ScaffoldModel"):
        match_components(list(truth), truth)  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError, match="tube_offset"):
        MatchTolerances(tube_offset=-1.0)
    with pytest.raises(InvalidInputError, match="tube_overlap"):
        MatchTolerances(tube_overlap=1.5)
    with pytest.raises(TypeError):
        MatchTolerances(10.0)  # type: ignore[misc]
