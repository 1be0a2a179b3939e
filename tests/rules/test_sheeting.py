"""What sheeting hides is not observed, never missing; a bay placed behind it is not judged."""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import pytest

from scaffscan.detect import ZONES
from scaffscan.model import Board, Component, ComponentKind, Lift, ScaffoldModel
from scaffscan.rules import check_rules, load_rules
from scaffscan.synth import generate_scaffold, inject_defect

EN = load_rules("en")


def _sheet(model: ScaffoldModel, bay: str, *, cid: str = "SH1") -> Component:
    """A tarp on the outer face of ``bay``, 0.15 m outside it, ground to 6 m."""
    k = model.bay(bay).corners
    y = float(k[:, 1].max()) + 0.15
    x0, x1 = float(k[:, 0].min()), float(k[:, 0].max())
    corners = [[x0, y, 0.0], [x1, y, 0.0], [x1, y, 6.0], [x0, y, 6.0]]
    return Component(cid, ComponentKind.SHEETING, Board(corners, thickness=0.0))


def _defect_at(model: ScaffoldModel) -> dict[str, Any]:
    (rec,) = model.metadata["defects"]
    return dict(rec)


@pytest.mark.parametrize(("defect", "seed"), [("missing_toe_board", 3), ("missing_guardrail", 4)])
def test_a_missing_side_part_behind_sheeting_is_not_observed(defect: str, seed: int) -> None:
    model = inject_defect(generate_scaffold(n_bays=4, n_lifts=2, rng=seed), defect, rng=seed,
                          side="outer")  # fmt: skip
    rec = _defect_at(model)
    plain = check_rules(model, EN)
    hits = [f for f in plain.findings if f.defect == defect]
    assert hits
    assert all(f.bay == rec["bay"] for f in hits)
    # a sheet on that bay's outer face: the part is hidden, so not observed, not missing
    sheeted = replace(model, components=(*model.components, _sheet(model, rec["bay"])))
    got = check_rules(sheeted, EN)
    assert not [f for f in got.findings if f.defect == defect]
    assert [
        f for f in got.findings
        if f.defect == "not_observed" and f.bay == rec["bay"] and f.lift == rec["lift"]
    ]  # fmt: skip
    status = {b.bay: b.status.value for b in got.bays}
    assert status[rec["bay"]] == "not_observed"
    # a sheet on another bay changes nothing
    other = next(b.id for b in model.bays if b.id != rec["bay"] and b.stair is None)
    elsewhere = replace(model, components=(*model.components, _sheet(model, other)))
    assert [f.defect for f in check_rules(elsewhere, EN).findings] == [
        f.defect for f in plain.findings
    ]


def _covered(model: ScaffoldModel, value: float, deck: float = 0.05) -> ScaffoldModel:
    """The model with every zone of every lift seen to ``value``, the deck to ``deck`` (an
    empty deck level shows few points)."""
    cov = {**dict.fromkeys(ZONES, value), "deck": deck}
    bays = tuple(
        replace(b, lifts=tuple(Lift(lf.lift, lf.z, lf.platform, cov) for lf in b.lifts))
        for b in model.bays
    )
    return replace(model, bays=bays)


def test_a_placed_bay_is_judged_only_where_most_of_its_frame_was_seen() -> None:
    model = inject_defect(generate_scaffold(n_bays=3, n_lifts=1, rng=1), "missing_platform",
                          bay="B2", lift=1)  # fmt: skip
    hidden = tuple(replace(b, uprights=("", *b.uprights[1:])) if b.id == "B2" else b
                   for b in model.bays)  # fmt: skip
    glimpse = _covered(replace(model, bays=hidden), 0.6)  # a glimpse past a sheet's edge
    assert "missing_platform" in {f.defect for f in check_rules(glimpse, EN).findings}
    placed = replace(glimpse, metadata={**glimpse.metadata, "placed_bays": ["B2"]})
    got = check_rules(placed, EN)
    assert "missing_platform" not in {f.defect for f in got.findings}
    assert {b.bay: b.status.value for b in got.bays}["B2"] == "not_observed"
    seen = _covered(placed, 0.95)  # netting: most of it seen through, the gap judged
    assert "missing_platform" in {f.defect for f in check_rules(seen, EN).findings}


def test_the_status_counts_bays_judged_and_not() -> None:
    model = _covered(generate_scaffold(n_bays=3, n_lifts=1, rng=1), 0.6, deck=0.6)
    hidden = tuple(replace(b, uprights=("", *b.uprights[1:])) if b.id == "B2" else b
                   for b in model.bays)  # fmt: skip
    placed = replace(model, bays=hidden, metadata={"placed_bays": ["B2"]})
    d = check_rules(placed, EN).status_dict()
    unjudged = [b["bay"] for b in d["bays"] if b["status"] == "not_observed"]
    assert "B2" in unjudged
    assert d["judged"] == {
        "bays": 4,
        "judged": 4 - len(unjudged),
        "not_judged": len(unjudged),
        "not_judged_bays": unjudged,
    }
    assert sum(d["summary"].values()) == 4
