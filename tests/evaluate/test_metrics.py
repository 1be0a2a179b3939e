"""Metrics recover exactly the counts and errors injected into a copy of the truth."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest
from rich.console import Console

from scaffscan.cloud import PointCloud
from scaffscan.errors import InvalidInputError
from scaffscan.evaluate import (
    SCORE_KEYS,
    evaluate,
    points_per_component,
    render_error_table,
    render_table,
)
from scaffscan.model import Board, Component, ScaffoldModel, Stair, Tube
from scaffscan.synth import build_site, generate_scaffold, scan_tls


@pytest.fixture(scope="module")
def truth() -> ScaffoldModel:
    return generate_scaffold(n_bays=4, n_lifts=2, stair=True)


@pytest.fixture(scope="module")
def coarse_scan(truth: ScaffoldModel) -> PointCloud:
    # coarse on purpose: some members behind others get no or few points
    site = build_site(truth, rng=1)
    return scan_tls(site, angular_resolution_deg=0.3, rng=1)


def _renamed(c: Component, **changes) -> Component:
    return replace(c, id="d" + c.id, **changes)


def _moved_tube(c: Component, offset) -> Component:
    t = c.shape
    assert isinstance(t, Tube)
    return _renamed(c, shape=replace(t, start=t.start + offset, end=t.end + offset))


def test_truth_against_itself_scores_one_everywhere(truth: ScaffoldModel) -> None:
    ev = evaluate(truth, truth)
    assert SCORE_KEYS
    for key in SCORE_KEYS:
        s = ev.scores[key]
        assert (s.tp, s.fp, s.fn) == (s.truth, 0, 0)
        if s.truth:
            assert s.f1 == 1.0
    assert ev.scores["tube"].truth == sum(
        len(truth.of_kind(k))
        for k in ("upright", "ledger", "transom", "guardrail", "brace", "raker")
    )
    assert ev.scores["horizontal"].truth == len(truth.of_kind("ledger", "transom", "guardrail"))
    assert ev.role_accuracy == 1.0
    assert ev.stairs.found == ev.stairs.truth == 2
    assert ev.stairs.steps_exact_fraction == 1.0
    assert ev.errors["tube"]["position"].max < 1e-9


def test_dropped_uprights_lower_recall_only(truth: ScaffoldModel) -> None:
    rng = np.random.default_rng(11)
    ups = truth.of_kind("upright")
    drop = {ups[i].id for i in rng.choice(len(ups), 3, replace=False)}
    det = truth.with_components(c for c in truth if c.id not in drop)
    s = evaluate(det, truth).scores["upright"]
    assert (s.truth, s.detected, s.tp, s.fp, s.fn) == (12, 9, 9, 0, 3)
    assert s.recall == pytest.approx(9 / 12)
    assert s.precision == 1.0
    assert s.f1 == pytest.approx(2 * 9 / (2 * 9 + 3))


def test_a_shift_of_every_tube_is_the_mean_axis_error(truth: ScaffoldModel) -> None:
    rng = np.random.default_rng(12)
    comps = []
    for c in truth:
        if c.is_tube:
            d = c.shape.direction
            v = rng.normal(size=3)
            v -= (v @ d) * d
            c = _moved_tube(c, 0.004 * v / np.linalg.norm(v))
        comps.append(c)
    ev = evaluate(ScaffoldModel(comps), truth)
    pos = ev.errors["tube"]["position"]
    assert pos.n == ev.scores["tube"].truth
    assert pos.mean == pytest.approx(0.004, abs=1e-9)
    assert pos.max == pytest.approx(0.004, abs=1e-9)
    assert ev.errors["upright"]["length"].max < 1e-9
    assert ev.scores["tube"].f1 == 1.0


def test_false_tubes_and_changed_roles_are_counted(truth: ScaffoldModel) -> None:
    rng = np.random.default_rng(13)
    ledgers = truth.of_kind("ledger")
    renamed = {ledgers[i].id for i in rng.choice(len(ledgers), 5, replace=False)}
    comps = [replace(c, kind="guardrail") if c.id in renamed else c for c in truth.components]
    # four tubes where there is none: 3 m out from the wall
    for i in range(4):
        comps.append(Component(f"F{i}", "ledger", Tube([i, 3.0, 1.0], [i + 2.0, 3.0, 1.0])))
    ev = evaluate(ScaffoldModel(comps), truth)
    n_ledger = len(ledgers)
    s = ev.scores["ledger"]
    assert (s.tp, s.fp, s.fn) == (n_ledger - 5, 4, 5)
    g = ev.scores["guardrail"]
    assert (g.tp, g.fp, g.fn) == (g.truth, 5, 0)
    h = ev.scores["horizontal"]
    assert (h.tp, h.fp, h.fn) == (h.truth, 4, 0)
    assert ev.scores["tube"].fp == 4
    n_tubes = ev.scores["tube"].truth
    assert ev.role_pairs == n_tubes
    assert ev.role_accuracy == pytest.approx((n_tubes - 5) / n_tubes)
    assert ev.role_confusion["ledger"] == {"ledger": n_ledger - 5, "guardrail": 5}
    assert set(ev.matching.unmatched_detected) == {"F0", "F1", "F2", "F3"}


def test_board_errors_are_recovered(truth: ScaffoldModel) -> None:
    comps = []
    for c in truth:
        b = c.shape
        if c.kind.value == "platform":
            assert isinstance(b, Board)
            k = b.corners.copy()
            k[[2, 3], 1] += 0.02  # 2 cm wider on the outer side; the centre moves 1 cm
            c = _renamed(c, shape=Board(k + [0.0, 0.0, 0.0]))
        elif c.kind.value == "toe_board":
            assert isinstance(b, Board)
            k = b.corners.copy()
            k[[2, 3], 2] -= 0.03  # 3 cm lower top edge
            c = _renamed(c, shape=Board(k))
        comps.append(c)
    ev = evaluate(ScaffoldModel(comps), truth)
    e = ev.errors["platform"]
    assert e["width"].mean == pytest.approx(0.02)
    assert e["centre"].mean == pytest.approx(0.01)
    assert e["length"].max == pytest.approx(0.0, abs=1e-9)
    assert e["tilt_deg"].max == pytest.approx(0.0, abs=1e-6)
    t = ev.errors["toe_board"]
    assert t["height"].bias == pytest.approx(-0.03)
    assert t["top"].bias == pytest.approx(-0.03)
    assert ev.scores["platform"].f1 == ev.scores["toe_board"].f1 == 1.0


def test_stair_step_counts_and_missing_flights(truth: ScaffoldModel) -> None:
    s1, s2 = truth.of_kind("stair")
    st = s1.shape
    assert isinstance(st, Stair)
    changed = _renamed(s1, shape=replace(st, n_steps=st.n_steps - 1))
    det = ScaffoldModel([c for c in truth if c.kind.value != "stair"] + [changed, s2])
    ev = evaluate(det, truth)
    assert (ev.stairs.truth, ev.stairs.found, ev.stairs.steps_exact) == (2, 2, 1)
    assert ev.stairs.steps_exact_fraction == 0.5
    assert ev.errors["stair"]["steps"].bias == pytest.approx(-0.5)
    ev2 = evaluate(ScaffoldModel([c for c in truth if c.id != s2.id]), truth)
    assert ev2.stairs.found == 1
    assert ev2.scores["stair"].recall == 0.5


def test_points_per_component_counts_the_component_field(
    truth: ScaffoldModel, coarse_scan: PointCloud
) -> None:
    counts = points_per_component(coarse_scan, truth)
    assert list(counts) == [c.id for c in truth]
    comp = coarse_scan["component"]
    assert sum(counts.values()) == int(np.count_nonzero(comp >= 0))
    assert counts["U1"] == int(np.count_nonzero(comp == truth.index_of("U1")))
    with pytest.raises(InvalidInputError, match="simulated from"):
        points_per_component(coarse_scan, ScaffoldModel(truth.components[:10]))


def test_unobservable_truth_is_excluded_and_reported(
    truth: ScaffoldModel, coarse_scan: PointCloud
) -> None:
    counts = points_per_component(coarse_scan, truth)
    unseen = {k for k, v in counts.items() if v < 20}
    assert unseen  # the coarse scan leaves some members unseen
    # a perfect detector of what was seen
    det = truth.with_components(c for c in truth if c.id not in unseen)
    plain = evaluate(det, truth)
    assert plain.scores["tube"].recall < 1.0
    ev = evaluate(det, truth, truth_points=counts, min_points=20)
    assert set(ev.unobservable) == unseen
    assert ev.ignored_detected == ()
    for key in SCORE_KEYS:
        s = ev.scores[key]
        assert s.fn == 0
        assert s.truth == len([c for c in truth if c.kind in _kinds(key) and c.id not in unseen])
    # detecting an unobservable component is neither a true nor a false positive
    ev_all = evaluate(truth, truth, truth_points=counts, min_points=20)
    assert set(ev_all.ignored_detected) == unseen
    assert ev_all.scores["tube"].fp == 0
    assert ev_all.scores["tube"].tp == ev.scores["tube"].tp
    assert ev_all.to_dict()["observability"]["min_points"] == 20


def _kinds(key: str):
    from scaffscan.evaluate import GROUPS

    return GROUPS[key]


def test_the_json_form_and_the_tables(truth: ScaffoldModel) -> None:
    det = truth.with_components(c for c in truth if c.id not in {"U1", "P2"})
    ev = evaluate(det, truth)
    doc = json.loads(json.dumps(ev.to_dict(), allow_nan=False))
    assert doc["scores"]["upright"]["fn"] == 1
    assert doc["scores"]["platform"]["recall"] == pytest.approx(7 / 8)
    assert doc["errors"]["brace"]["position"]["n"] == len(truth.of_kind("brace"))
    assert doc["matching"]["unmatched_truth"] == ["U1", "P2"]
    assert doc["role"]["accuracy"] == 1.0
    assert doc["tolerances"]["tube_offset"] == 0.05
    console = Console(width=160, record=True)
    console.print(render_table(ev))
    console.print(render_error_table(ev))
    text = console.export_text()
    assert "all tubes" in text
    assert "axis position" in text
    assert "role accuracy 1.000" in text


def test_empty_and_undefined_scores_are_nan_not_errors() -> None:
    ev = evaluate(ScaffoldModel(), ScaffoldModel())
    s = ev.scores["upright"]
    assert np.isnan([s.precision, s.recall, s.f1]).all()
    assert json.dumps(ev.to_dict(), allow_nan=False)
    with pytest.raises(InvalidInputError, match="min_points"):
        evaluate(ScaffoldModel(), ScaffoldModel(), min_points=-1)
