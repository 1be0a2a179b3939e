"""Uprights seen outside every bay (a part of the scaffold not modelled): an open side they
stand beyond, or a bay whose outline holds one, is not judged missing anything."""

from dataclasses import replace

import numpy as np
import pytest

from scaffscan.model import ScaffoldModel
from scaffscan.rules import check_rules, load_rules
from scaffscan.synth import generate_scaffold, inject_defect

from .conftest import without_first_end

_END = ("missing_guardrail", "missing_toe_board")


def _first_end(model: ScaffoldModel) -> tuple[float, float, float]:
    b1 = next(b for b in model.bays if b.id == "B1")
    x0 = float(b1.corners[:, 0].min())
    return x0, float(b1.corners[:, 1].min()), float(b1.corners[:, 1].max())


@pytest.mark.parametrize("seed", [3, 11, 29])
def test_an_open_end_with_uprights_seen_beyond_it_is_not_observed(seed):
    rng = np.random.default_rng(seed)
    model = without_first_end(generate_scaffold(n_bays=3, n_lifts=2, stair=False, rng=seed))
    x0, y0, y1 = _first_end(model)
    pack = load_rules("en")
    bare = check_rules(model, pack)
    missing = [f for f in bare.findings if f.bay == "B1" and f.defect in _END]
    assert missing  # the end is open: its protection is missing
    # the uprights of a bay the grid missed, a bay length beyond the end (scattered by 2 cm)
    gap = rng.uniform(1.5, 3.0)
    beyond = np.array([[x0 - gap, y0], [x0 - gap, y1]]) + rng.normal(0, 0.02, (2, 2))
    got = check_rules(model, pack, unmodelled=beyond)
    assert not [f for f in got.findings if f.defect in _END]
    unseen = [f for f in got.findings if f.bay == "B1" and f.defect == "not_observed"]
    assert len(unseen) == len(missing)  # each missing rail and board said, not judged
    assert all("not modelled" in f.message for f in unseen)
    assert all(abs(f.location[0] - x0) < 0.05 for f in unseen)  # on that end
    assert next(b for b in got.bays if b.bay == "B1").status.value != "safe"


def test_uprights_beyond_reach_or_behind_the_building_change_nothing():
    model = without_first_end(generate_scaffold(n_bays=3, n_lifts=1, stair=False, rng=5))
    x0, y0, y1 = _first_end(model)
    pack = load_rules("en")
    want = [(f.defect, f.bay, f.lift) for f in check_rules(model, pack).findings]
    far = np.array([[x0 - 4.0, y0], [x0 - 4.0, y1]])  # past the longest bay
    inner = np.array([[x0 + 1.0, y0 - 1.5]])  # behind the inner (building) side
    for where in (far, inner):
        got = check_rules(model, pack, unmodelled=where)
        assert [(f.defect, f.bay, f.lift) for f in got.findings] == want


@pytest.mark.parametrize("seed", [2, 17])
def test_a_bay_spanning_an_upright_no_bay_holds_is_not_judged_missing(seed):
    rng = np.random.default_rng(seed)
    model = inject_defect(
        generate_scaffold(n_bays=3, n_lifts=2, stair=False, rng=seed), "missing_platform", rng=seed
    )
    pack = load_rules("en")
    bare = check_rules(model, pack)
    (gone,) = [f for f in bare.findings if f.defect == "missing_platform"]
    bay = next(b for b in model.bays if b.id == gone.bay)
    c = bay.corners[:, :2]
    inside = (c[0] + c[1]) / 2 + rng.normal(0, 0.02, 2)  # on an edge, between its corners
    got = check_rules(model, pack, unmodelled=inside[None])
    assert not [f for f in got.findings if f.defect == "missing_platform"]
    (doubt,) = [
        f
        for f in got.findings
        if f.bay == bay.id and f.lift == gone.lift and f.defect == "not_observed"
        and "outline is in doubt" in f.message
    ]  # fmt: skip
    assert doubt.measured is None
    at_corner = c[0] + rng.normal(0, 0.02, 2)  # a listed corner's place: no doubt
    again = check_rules(model, pack, unmodelled=at_corner[None])
    assert [f.defect for f in again.findings] == [f.defect for f in bare.findings]


def test_unmodelled_must_be_finite_plan_points():
    from scaffscan.errors import InvalidInputError

    with pytest.raises(InvalidInputError, match="unmodelled"):
        check_rules(
            generate_scaffold(n_bays=1, n_lifts=1), load_rules("en"), unmodelled=[[np.nan, 0]]
        )


def test_a_member_too_long_that_runs_past_an_upright_no_bay_holds_is_not_judged():
    from scaffscan.model import Component, Tube

    model = generate_scaffold(n_bays=3, n_lifts=1, stair=False, rng=4)
    ledgers = [c for c in model.components if c.kind == "ledger"]
    # two ledgers end to end along one line: taken for one member 2 bays long
    a, b = next(
        (p, q)
        for p in ledgers
        for q in ledgers
        if np.linalg.norm(p.shape.end - q.shape.start) < 1e-6
        and abs(float(p.shape.direction @ q.shape.direction)) > 0.999
    )
    joint = a.shape.end
    long = Component("L99", "ledger", Tube(a.shape.start, b.shape.end, a.shape.diameter))
    kept = tuple(c for c in model.components if c.id not in (a.id, b.id))
    model = replace(model, components=(*kept, long))
    pack = load_rules("en")
    bare = [f for f in check_rules(model, pack).findings if "L99" in f.components]
    assert [f.defect for f in bare] == ["oversized_bay"]
    got = check_rules(model, pack, unmodelled=joint[None, :2] + [0.03, -0.04])
    (f,) = [f for f in got.findings if "L99" in f.components]
    assert f.defect == "not_observed"
    assert "two members taken for one" in f.message
