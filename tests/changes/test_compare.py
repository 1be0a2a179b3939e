"""Change detection on model pairs with known changes: generate a scaffold, alter it (removed,
added, moved >= 6 cm, changed), move it into another frame, scatter both by a few mm as two
detections differ, and recover every change with no false one."""

from __future__ import annotations

from collections import defaultdict
from dataclasses import replace

import numpy as np
import pytest

from scaffscan.changes import ChangeParams, Changes, compare_reports
from scaffscan.errors import InvalidInputError
from scaffscan.geometry import RigidTransform
from scaffscan.model import Component, Finding, Report, ScaffoldModel, Severity, Tube
from scaffscan.register import AlignmentFailure
from scaffscan.synth import alter_scaffold, generate_scaffold, jitter_model

NOISE = 0.003
"""Detection's scatter between two scans of one component (per axis, metres)."""


def _by_change(ch: Changes) -> dict[str, set[str]]:
    got: dict[str, set[str]] = defaultdict(set)
    for c in ch.changes:
        got[c.change].add(str(c.old_id or c.new_id))
    return got


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_every_change_recovered_and_none_false(seed: int) -> None:
    m = generate_scaffold(n_bays=4, n_lifts=2, rng=seed)
    alt = alter_scaffold(m, rng=seed)
    old = jitter_model(m, sigma=NOISE, rng=100 + seed)
    new = jitter_model(alt.model, sigma=NOISE, rng=200 + seed)
    ch = compare_reports(Report(old), Report(new))
    assert isinstance(ch, Changes)
    got = _by_change(ch)
    assert got["removed"] == set(alt.removed)
    assert got["added"] == set(alt.added)
    assert got["moved"] == {k for k, _ in alt.moved}
    assert got["changed"] == set(alt.changed)
    assert not got["not_observed"]
    n_changed = len(alt.removed) + len(alt.moved) + len(alt.changed)
    assert ch.n_unchanged == len(m) - n_changed


def test_moved_distance_and_location_in_the_new_frame() -> None:
    m = generate_scaffold(n_bays=3, n_lifts=2, rng=4)
    alt = alter_scaffold(m, n_removed=0, n_added=0, n_moved=2, n_changed=0, rng=4)
    ch = compare_reports(Report(jitter_model(m, sigma=NOISE, rng=1)), Report(alt.model))
    assert isinstance(ch, Changes)
    truth = dict(alt.moved)
    moved = [c for c in ch.changes if c.change == "moved"]
    assert {c.old_id for c in moved} == set(truth)
    for c in moved:
        assert c.deviation["distance"] == pytest.approx(truth[str(c.old_id)], abs=0.01)
        # located at the moved component in the new frame
        assert np.allclose(c.location, alt.model[str(c.new_id)].centre, atol=1e-9)
        assert c.bay is not None


@pytest.mark.parametrize("seed", [5, 6])
def test_unchanged_scaffold_gives_no_change(seed: int) -> None:
    m = generate_scaffold(n_bays=5, n_lifts=3, rng=seed)
    T = RigidTransform.from_yaw_deg(137.0, translation=[4.0, -7.0, 0.2])
    old = jitter_model(m, sigma=NOISE, rng=seed)
    new = jitter_model(m.transformed(T), sigma=NOISE, rng=seed + 50)
    ch = compare_reports(Report(old), Report(new))
    assert isinstance(ch, Changes)
    assert ch.changes == ()
    assert ch.n_unchanged == len(m)
    assert np.allclose(np.asarray(ch.alignment["transform"]), T.matrix, atol=0.02)


def _removed_in(m: ScaffoldModel, kind: str) -> tuple[ScaffoldModel, Component]:
    gone = next(c for c in m.components if c.kind == kind and c.bay is not None)
    return replace(m, components=tuple(c for c in m.components if c.id != gone.id)), gone


def test_removed_in_a_bay_not_observed_is_not_observed() -> None:
    m = generate_scaffold(n_bays=4, n_lifts=2, rng=7)
    new, gone = _removed_in(m, "guardrail")
    blind = Finding(
        rule="coverage.bay", defect="not_observed", severity=Severity.MAJOR,
        location=gone.centre, message="bay not observed", bay=gone.bay,
    )  # fmt: skip
    ch = compare_reports(Report(m), Report(new, findings=(blind,)))
    assert isinstance(ch, Changes)
    assert [(c.change, c.old_id) for c in ch.changes] == [("not_observed", gone.id)]
    assert ch.changes[0].deviation["evidence"] == "bay_not_observed"
    # the same removal with the bay seen is a removal
    seen = compare_reports(Report(m), Report(new))
    assert isinstance(seen, Changes)
    assert [(c.change, c.old_id) for c in seen.changes] == [("removed", gone.id)]


@pytest.mark.parametrize(("coverage", "verdict"), [(0.1, "not_observed"), (0.9, "removed")])
def test_lift_coverage_decides(coverage: float, verdict: str) -> None:
    m = generate_scaffold(n_bays=4, n_lifts=2, rng=8)
    # a transom at the first deck, inside the second bay (a bay, a lift to read coverage in)
    gone = next(
        c for c in m.components if c.kind == "transom" and c.centre[0] > 2.5 and c.centre[2] > 1.5
    )
    new = replace(m, components=tuple(c for c in m.components if c.id != gone.id))
    bays = tuple(
        replace(b, lifts=tuple(replace(lf, coverage={"frame": coverage}) for lf in b.lifts))
        for b in new.bays
    )
    ch = compare_reports(Report(m), Report(replace(new, bays=bays)))
    assert isinstance(ch, Changes)
    assert [(c.change, c.old_id) for c in ch.changes] == [(verdict, gone.id)]
    # a seen frame leaves the verdict to the surroundings
    want = "coverage_frame" if verdict == "not_observed" else "surroundings"
    assert ch.changes[0].deviation["evidence"] == want


def test_the_new_reports_missing_finding_decides() -> None:
    """Where the new report's rules call the rail missing, it is removed, whatever its
    surroundings (here: a whole bay's worth absent, so they alone would say not observed)."""
    m = generate_scaffold(n_bays=4, n_lifts=2, rng=15)
    x_max = max(float(c.centre[0]) for c in m.components)
    keep = tuple(c for c in m.components if c.kind == "upright" or c.centre[0] < x_max - 2.5)
    new = replace(m, components=keep)
    rail = next(c for c in m.components if c.kind == "guardrail" and c.centre[0] >= x_max - 2.5)
    bay, lift = rail.bay, rail.lift
    missing = Finding(
        rule="guardrail_present", defect="missing_guardrail", severity=Severity.CRITICAL,
        location=rail.centre, message="no rail", bay=bay, lift=lift,
    )  # fmt: skip
    ch = compare_reports(Report(m), Report(new, findings=(missing,)))
    assert isinstance(ch, Changes)
    verdicts = {c.old_id: c.change for c in ch.changes}
    assert verdicts[rail.id] == "removed"
    rails_there = [
        c.id for c in m.components if c.kind == "guardrail" and (c.bay, c.lift) == (bay, lift)
    ]
    assert all(verdicts[r] == "removed" for r in rails_there)
    assert "not_observed" in verdicts.values()


def test_unseen_surroundings_are_not_observed() -> None:
    """A whole bay's worth of components absent (no coverage, no finding): its surroundings
    were not found again, so nothing there is called removed."""
    m = generate_scaffold(n_bays=4, n_lifts=2, rng=9)
    x_max = max(float(c.centre[0]) for c in m.components)
    keep = tuple(c for c in m.components if c.kind == "upright" or c.centre[0] < x_max - 2.5)
    ch = compare_reports(Report(m), Report(replace(m, components=keep)))
    assert isinstance(ch, Changes)
    kinds = {c.change for c in ch.changes}
    assert kinds == {"not_observed"}
    assert len(ch.changes) == len(m) - len(keep)


def test_changed_kind_in_place() -> None:
    m = generate_scaffold(n_bays=3, n_lifts=2, rng=10)
    g = next(c for c in m.components if c.kind == "guardrail")
    new = replace(
        m, components=tuple(replace(c, kind="ledger") if c.id == g.id else c for c in m.components)
    )
    ch = compare_reports(Report(m), Report(new))
    assert isinstance(ch, Changes)
    assert [(c.change, c.kind, c.deviation.get("old_kind")) for c in ch.changes] == [
        ("changed", "ledger", "guardrail")
    ]


def test_findings_new_gone_open() -> None:
    m = generate_scaffold(n_bays=3, n_lifts=2, rng=11)
    T = RigidTransform.from_yaw_deg(40.0, translation=[2.0, 3.0, 0.0])
    rng = np.random.default_rng(11)

    def f(rule: str, at: np.ndarray) -> Finding:
        return Finding(rule=rule, defect=rule, severity=Severity.MAJOR, location=at, message=rule)

    a, b, c = (m.components[i].centre for i in (10, 30, 50))
    old = (f("toe_board.missing", a), f("guardrail.missing", b))
    shift = rng.normal(0, 0.02, 3)
    new = (
        f("toe_board.missing", T.apply((a + shift)[None])[0]),
        f("brace.missing", T.apply(c[None])[0]),
    )
    ch = compare_reports(Report(m, findings=old), Report(m.transformed(T), findings=new))
    assert isinstance(ch, Changes)
    got = sorted((x.change, x.rule) for x in ch.findings)
    assert got == [
        ("gone", "guardrail.missing"),
        ("new", "brace.missing"),
        ("open", "toe_board.missing"),
    ]
    gone = next(x for x in ch.findings if x.change == "gone")
    assert np.allclose(gone.location, T.apply(b[None])[0], atol=1e-9)


def test_cannot_align_is_a_value() -> None:
    m = generate_scaffold(n_bays=3, n_lifts=2, rng=12)
    lone = ScaffoldModel([Component("U1", "upright", Tube([0, 0, 0], [0, 0, 2]))])
    assert isinstance(compare_reports(Report(m), Report(lone)), AlignmentFailure)


def test_params_are_validated() -> None:
    with pytest.raises(InvalidInputError):
        ChangeParams(move_tolerance=-0.01)
    with pytest.raises(InvalidInputError):
        ChangeParams(max_move=0.03)
    with pytest.raises(InvalidInputError):
        compare_reports(Report(ScaffoldModel()), Report(ScaffoldModel()), params={"x": 1})  # type: ignore[arg-type]


def test_to_dict_has_the_documented_keys() -> None:
    m = generate_scaffold(n_bays=3, n_lifts=2, rng=13)
    alt = alter_scaffold(m, n_removed=1, n_added=1, n_moved=1, n_changed=0, rng=13)
    ch = compare_reports(Report(m), Report(alt.model))
    assert isinstance(ch, Changes)
    doc = ch.to_dict()
    assert len(doc["changes"]) == 3
    keys = {"change", "kind", "old_id", "new_id", "location", "bay", "lift", "deviation"}
    assert all(set(d) == keys for d in doc["changes"])
    assert doc["counts"]["removed"] == 1
    assert doc["counts"]["added"] == 1


def test_added_says_whether_the_old_scan_saw_its_place() -> None:
    m = generate_scaffold(n_bays=4, n_lifts=2, rng=14)
    alt = alter_scaffold(m, n_removed=0, n_added=2, n_moved=0, n_changed=0, yaw_deg=30.0, rng=14)
    ch = compare_reports(Report(m), Report(alt.model))
    assert isinstance(ch, Changes)
    assert {c.new_id: c.deviation["before"] for c in ch.changes} == dict.fromkeys(
        alt.added, "absent"
    )
    # the old report did not observe the bays: the new braces may have been there already
    blind = tuple(
        Finding(
            rule="coverage.bay",
            defect="not_observed",
            severity=Severity.MAJOR,
            location=b.centre,
            message="bay not observed",
            bay=b.id,
        )
        for b in m.bays
    )
    ch = compare_reports(Report(m, findings=blind), Report(alt.model))
    assert isinstance(ch, Changes)
    assert {c.new_id: c.deviation["before"] for c in ch.changes} == dict.fromkeys(
        alt.added, "unseen"
    )
