"""The design-compliance benchmark (benchmarks/bench_compliance.py): its suite and its scorer.

No scanning: the scorer is given hand-made ``compliance`` sections for designs and changes from
the simulator, so the counts it must give are known.
"""

from __future__ import annotations

import numpy as np
import pytest

from scaffscan.geometry import RigidTransform
from scaffscan.model import ScaffoldModel
from scaffscan.register import mirror_model
from scaffscan.synth import generate_scaffold, inject_defect, placement


@pytest.fixture(scope="module")
def bench(load_bench):
    return load_bench("bench_compliance")


@pytest.fixture(scope="module")
def suite(load_bench):
    return load_bench("compliance_sites")


# ---------------------------------------------------------------- the suite


def test_the_suite_covers_what_issue_6_asks(suite) -> None:
    sites = suite.SITES
    assert len({s.name for s in sites}) == len(sites)
    designs = {(s.n_bays, s.n_lifts, s.stair, s.bay_length) for s in sites}
    assert len(designs) >= 8
    assert {s.n_bays for s in sites} >= {1, 2, 8}
    assert {s.n_lifts for s in sites} >= {1, 4}
    assert {s.stair for s in sites} == {True, False}
    study = [s for s in sites if s.n_bays == 1 and s.n_lifts == 1 and s.stair]
    assert study
    assert any(c.defect == "extra_stair_step" for s in study for c in s.changes)
    changes = {c.defect for s in sites for c in s.changes}
    assert changes >= {
        "missing_member",
        "missing_platform",
        "missing_toe_board",
        "extra_stair_step",
        "missing_stair_step",
        "moved_upright",
        "oversized_bay",
    }
    kinds = {c.options.get("kind") for s in sites for c in s.changes}
    assert kinds >= {"ledger", "transom", "guardrail", "brace"}
    assert {s.scanner for s in sites} == {"tls", "slam"}
    assert {f for s in sites for f in s.formats} == {"json", "dxf", "sheet"}
    assert {f for s in sites for f in s.bad} == {"other", "mm", "mirrored"}
    assert any(s.sheeted_bays for s in sites)
    assert any(s.offset[0] > 1e5 and s.yaw_deg % 90 for s in sites)
    assert any(s.tilt_deg > 0 for s in sites)
    assert all(0.12 <= s.resolution_deg <= 0.2 for s in sites if s.scanner == "tls" and not s.big)
    (big,) = [s for s in sites if s.big]
    assert not big.quick
    assert len(big.clean()) >= 300
    quick = [s for s in sites if s.quick]
    assert {s.scanner for s in quick} == {"tls", "slam"}
    assert any(s.bad for s in quick)
    assert any(s.sheeted_bays for s in quick)


def test_every_site_can_be_erected_and_its_changes_are_scored(suite, bench) -> None:
    assert suite.SITES
    for site in suite.SITES:
        clean = site.clean()
        erected = site.erected(clean)
        expected = bench.expectations(clean, erected)
        assert [e["defect"] for e in expected] == [c.defect for c in site.changes], site.name
        for e in expected:
            assert e["expect"] in ("missing", "deviates"), (site.name, e)
            assert e["ids"], (site.name, e)
            assert all(i in clean for i in e["ids"])
        hidden = bench.sheeted_ids(clean, site.sheeted_bays)
        assert not hidden & {i for e in expected for i in e["ids"]}, site.name


def test_bad_designs_differ_as_intended(suite) -> None:
    site = suite.BY_NAME["c-3x2-tls"]
    clean = site.clean()
    mm = clean.scaled(1000.0)
    np.testing.assert_allclose(mm["U1"].shape.end, clean["U1"].shape.end * 1000)
    back = mirror_model(mirror_model(clean))
    np.testing.assert_allclose(back["L1"].shape.start, clean["L1"].shape.start)
    m = mirror_model(clean)
    assert m["L1"].shape.start[0] == pytest.approx(-clean["L1"].shape.start[0])
    other = suite.other_scaffold(site)
    xs = {round(float(c.shape.start[0]), 3) for c in other.of_kind("upright")}
    assert not xs & {round(float(c.shape.start[0]), 3) for c in clean.of_kind("upright")} - {0.0}


# ---------------------------------------------------------------- the scorer


@pytest.fixture(scope="module")
def changed() -> tuple[ScaffoldModel, ScaffoldModel]:
    """A 3 x 2 design; erected without L17 and P2, U5 moved 0.3 m, one step more on S1."""
    clean = generate_scaffold(n_bays=3, n_lifts=2, rng=1)
    m = inject_defect(clean, "missing_member", kind="ledger", bay="B1", lift=2, rng=1)
    m = inject_defect(m, "missing_platform", bay="B2", lift=1)
    m = inject_defect(m, "moved_upright", upright="U5", offset=0.3)
    m = inject_defect(m, "extra_stair_step", lift=1)
    return clean, m


def _item(design_id, status, kind="ledger", exceeded=(), **deviation) -> dict:
    return {
        "design_id": design_id,
        "kind": kind,
        "status": status,
        "exceeded": list(exceeded),
        "deviation": deviation,
        "as_built": None if status == "missing" else "x",
        "location": [0.0, 0.0, 0.0],
    }


def _perfect(clean: ScaffoldModel, erected: ScaffoldModel, bench) -> dict[str, dict]:
    """Items a perfect checker would give, by clean id."""
    items = {c.id: _item(c.id, "present", c.kind.value) for c in clean}
    for e in bench.expectations(clean, erected):
        for i in e["ids"]:
            if e["expect"] == "missing":
                items[i] = _item(i, "missing", clean[i].kind.value)
            else:
                items[i] = _item(i, "deviates", clean[i].kind.value, (e["key"],), **{e["key"]: 1})
    return items


def test_expectations_and_touched_ids(changed, bench) -> None:
    clean, erected = changed
    exp = bench.expectations(clean, erected)
    assert [(e["defect"], e["expect"], e["key"], e["ids"]) for e in exp] == [
        ("missing_member", "missing", None, ["L17"]),
        ("missing_platform", "missing", None, [clean.bay("B2").lifts[0].platform]),
        ("moved_upright", "deviates", "position", ["U5"]),
        ("extra_stair_step", "deviates", "steps", ["S1"]),
    ]
    t = bench.touched(clean, erected)
    assert {"L17", "U5", "S1"} <= t
    assert len(t) == len(erected.metadata["defects"][2]["components"]) + 1 + 3  # + plate, L17, P, S
    assert "U1" not in t


def test_a_perfect_report_scores_full_marks(changed, bench) -> None:
    clean, erected = changed
    comp = {"items": list(_perfect(clean, erected, bench).values())}
    s = bench.score_compliance(
        comp,
        expected=bench.expectations(clean, erected),
        clean_ids=[c.id for c in clean],
        touched_ids=bench.touched(clean, erected),
    )
    assert (s["removed"], s["removed_missing"], s["removed_present"]) == (2, 2, 0)
    assert (s["deviations"], s["deviations_reported"]) == (2, 2)
    assert s["false_missing"] == []
    assert s["false_deviates"] == []
    assert s["extras"] == []
    assert s["no_verdict"] == []
    assert s["unchanged"]["statuses"] == {
        "present": len(clean) - len(bench.touched(clean, erected))
    }
    assert all(ch["reported"] for ch in s["changes"])


def test_wrong_verdicts_are_counted(changed, bench) -> None:
    clean, erected = changed
    items = _perfect(clean, erected, bench)
    items["L17"] = _item("L17", "present")  # removed, reported present
    p = erected.metadata["defects"][1]["components"][0]
    items[p] = _item(p, "not_observed", "platform")  # removed, not reported missing
    items["U5"] = _item("U5", "deviates", "upright", ("orientation_deg",), orientation_deg=2.0)
    items["S1"]["exceeded"] = ["steps"]
    items["U1"] = _item("U1", "missing", "upright")  # unchanged, reported missing
    items["U1"]["evidence"] = {"place_coverage": 0.0}
    items["L1"] = _item("L1", "deviates", "ledger", ("length",), length=0.2)
    del items["T1"]  # no verdict at all
    extra = {"design_id": None, "kind": "brace", "status": "extra", "as_built": "b9"}
    comp = {"items": [*items.values(), extra]}
    s = bench.score_compliance(
        comp,
        expected=bench.expectations(clean, erected),
        clean_ids=[c.id for c in clean],
        touched_ids=bench.touched(clean, erected),
        points={"U1": 0},
    )
    assert (s["removed"], s["removed_missing"], s["removed_present"]) == (2, 0, 1)
    assert (s["deviations"], s["deviations_reported"]) == (2, 1)  # U5 broke the wrong key
    assert [c["reported"] for c in s["changes"]] == [False, False, False, True]
    # with the scan's points on it (none: the scan did not see it) and the evidence judged
    assert s["false_missing"] == [
        {"id": "U1", "kind": "upright", "points": 0, "evidence": {"place_coverage": 0.0}}
    ]
    assert s["false_deviates"] == [{"id": "L1", "kind": "ledger", "exceeded": ["length"]}]
    assert len(s["extras"]) == 1
    assert s["no_verdict"] == ["T1"]
    assert s["unchanged"]["statuses"]["no_verdict"] == 1
    # a deviation on a component the changes touched (a ledger U5 dragged) is no false verdict
    follower = erected.metadata["defects"][2]["components"][1]
    items = _perfect(clean, erected, bench)
    items[follower] = _item(follower, "deviates", "ledger", ("length",), length=0.3)
    s = bench.score_compliance(
        {"items": list(items.values())},
        expected=bench.expectations(clean, erected),
        clean_ids=[c.id for c in clean],
        touched_ids=bench.touched(clean, erected),
    )
    assert s["false_deviates"] == []


def _scoring(clean, erected, bench) -> dict:
    """The keyword arguments score_compliance takes for the changed scaffold."""
    return {
        "expected": bench.expectations(clean, erected),
        "clean_ids": [c.id for c in clean],
        "touched_ids": bench.touched(clean, erected),
    }


def test_a_changed_component_the_scan_did_not_show_may_be_not_observed(changed, bench) -> None:
    # the moved upright reported not_observed: wrong where the scan showed it, right where it
    # did not (fewer than MIN_POINTS of its points); a removed component is never excused
    clean, erected = changed
    items = _perfect(clean, erected, bench)
    items["U5"] = _item("U5", "not_observed", "upright")
    items["L17"] = _item("L17", "not_observed")
    kw = _scoring(clean, erected, bench)
    s = bench.score_compliance({"items": list(items.values())}, **kw)
    assert (s["deviations"], s["deviations_reported"]) == (2, 1)
    s = bench.score_compliance({"items": list(items.values())}, unseen=["U5", "L17"], **kw)
    assert (s["deviations"], s["deviations_reported"]) == (2, 2)
    assert (s["removed"], s["removed_missing"]) == (2, 1)


def test_a_removed_component_a_scan_of_the_design_would_not_show_is_counted_apart(
    changed, bench
) -> None:
    # L17 removed and reported not_observed: wrong where a scan of the design as drawn shows
    # it (its absence could be shown), right where that scan would not have (unobservable);
    # counted apart then, not in the removed total; present stays wrong either way
    clean, erected = changed
    items = _perfect(clean, erected, bench)
    items["L17"] = _item("L17", "not_observed")
    kw = _scoring(clean, erected, bench)
    s = bench.score_compliance({"items": list(items.values())}, **kw)
    assert (s["removed"], s["removed_missing"], s["removed_unobservable"]) == (2, 1, 0)
    s = bench.score_compliance({"items": list(items.values())}, unobservable=["L17"], **kw)
    assert (s["removed"], s["removed_missing"]) == (1, 1)
    assert (s["removed_unobservable"], s["removed_unobservable_ok"]) == (1, 1)
    items["L17"] = _item("L17", "present")
    s = bench.score_compliance({"items": list(items.values())}, unobservable=["L17"], **kw)
    assert (s["removed_unobservable_ok"], s["removed_present"]) == (0, 1)


def test_ids_are_translated_for_read_designs(changed, bench) -> None:
    clean, erected = changed
    items = [
        {**it, "design_id": "d" + it["design_id"]}
        for it in _perfect(clean, erected, bench).values()
    ]
    id_map = {"d" + c.id: c.id for c in clean if c.id != "U2"}
    s = bench.score_compliance(
        {"items": items},
        expected=bench.expectations(clean, erected),
        clean_ids=[c.id for c in clean],
        touched_ids=bench.touched(clean, erected),
        id_map=id_map,
    )
    assert s["removed_missing"] == 2
    assert s["unmapped_design_ids"] == ["dU2"]
    assert s["no_verdict"] == ["U2"]


def test_a_sheeted_bay_must_be_all_not_observed(bench) -> None:
    clean = generate_scaffold(n_bays=3, n_lifts=1, rng=2)
    hidden = bench.sheeted_ids(clean, ["B2"])
    assert hidden
    assert all(clean[i].bay == "B2" for i in hidden)
    items = {c.id: _item(c.id, "not_observed" if c.id in hidden else "present") for c in clean}
    kw = {"expected": [], "clean_ids": [c.id for c in clean], "sheeted": hidden}
    s = bench.score_compliance({"items": list(items.values())}, **kw)
    assert s["hidden"] == {"n": len(hidden), "statuses": {"not_observed": len(hidden)}, "ok": True}
    assert s["unchanged"]["n"] == len(clean) - len(hidden)
    one = sorted(hidden)[0]
    items[one] = _item(one, "missing")
    s = bench.score_compliance({"items": list(items.values())}, **kw)
    assert not s["hidden"]["ok"]
    assert s["hidden"]["statuses"]["missing"] == 1
    assert s["false_missing"] == []  # judged as the hidden bay, not as a false verdict


def test_the_study_case_is_read_from_the_stair_change(changed, bench) -> None:
    clean, erected = changed
    items = _perfect(clean, erected, bench)
    s = bench.score_compliance(
        {"items": list(items.values())},
        expected=bench.expectations(clean, erected),
        clean_ids=[c.id for c in clean],
    )
    study = bench.study_case(s)
    assert study["reported"]
    assert study["built_steps"] == clean["S1"].shape.n_steps + 1
    assert study["steps_deviation"] == 1


def test_alignment_error(suite, bench) -> None:
    site = suite.BY_NAME["c-3x2-tls"]
    clean = site.clean()
    truth = bench.true_transform(site, clean, "json")
    np.testing.assert_allclose(truth, site.placement().matrix)
    box = bench.design_box(clean, "json")
    assert box.shape == (8, 3)
    e = bench.alignment_error(truth.tolist(), truth, box, mirrored=False)
    assert e["corner_m"] == pytest.approx(0.0, abs=1e-9)
    assert e["rotation_deg"] == pytest.approx(0.0, abs=1e-6)
    shifted = RigidTransform(translation=[0.006, 0.008, 0.0]).matrix @ truth
    e = bench.alignment_error(shifted.tolist(), truth, box, mirrored=False)
    assert e["corner_m"] == pytest.approx(0.01)
    assert e["rotation_deg"] == pytest.approx(0.0, abs=1e-6)
    # a 0.1 degree yaw about the first corner moves the far corners by about length * 0.00175
    turn = RigidTransform.from_axis_angle_deg([0, 0, 1], 0.1).matrix
    about = np.eye(4)
    about[:3, 3] = box[0]
    rotated = truth @ about @ turn @ np.linalg.inv(about)
    e = bench.alignment_error(rotated.tolist(), truth, box, mirrored=False)
    assert e["rotation_deg"] == pytest.approx(0.1, abs=1e-6)
    span = float(np.linalg.norm((box - box[0])[:, :2], axis=1).max())
    assert e["corner_m"] == pytest.approx(span * np.radians(0.1), rel=1e-3)
    # drawings: the design frame's origin is the minimum corner
    dxf = bench.true_transform(site, clean, "dxf")
    dbox = bench.design_box(clean, "dxf")
    np.testing.assert_allclose(dbox.min(axis=0), 0.0, atol=1e-12)
    h = np.c_[dbox, np.ones(8)]
    np.testing.assert_allclose((h @ dxf.T)[:, :3], (np.c_[box, np.ones(8)] @ truth.T)[:, :3])
    # a mirrored design: its box is the mirror image, the transform applies after the mirror
    mbox = bench.design_box(clean, "mirrored")
    e = bench.alignment_error(truth.tolist(), truth, mbox, mirrored=True)
    assert e["corner_m"] == pytest.approx(0.0, abs=1e-9)
    assert placement(yaw_deg=site.yaw_deg).matrix.shape == (4, 4)


def test_targets_from_rows(bench) -> None:
    def row(site, scanner, corner, deg, **score):
        base = {
            "removed": 2,
            "removed_missing": 2,
            "removed_present": 0,
            "deviations": 1,
            "deviations_reported": 1,
            "hidden": {"n": 0, "statuses": {}, "ok": False},
            "unchanged": {"n": 10, "statuses": {"present": 10}},
            "false_missing": [],
            "false_deviates": [],
            "extras": [],
        }
        return {
            "site": site,
            "scanner": scanner,
            "format": "json",
            "ok": True,
            "bad": False,
            "alignment": {"corner_m": corner, "rotation_deg": deg},
            "score": base | score,
            "inspect_seconds": 10.0,
        }

    rows = [
        row("a", "tls", 0.004, 0.02),
        row("b", "slam", 0.05, 0.5, removed_present=1),
        {
            "site": "b",
            "scanner": "slam",
            "format": "other",
            "ok": True,
            "bad": True,
            "passed": True,
        },
    ]
    t = {x["target"]: x for x in bench.check_targets(rows, big_run=False)}
    assert t["TLS alignment: box-corner error (m, max)"]["met"]  # SLAM is not held to it
    assert (
        t["removed components reported missing (where the scan could show them)"]["value"] == "4/4"
    )
    assert not t["removed components reported present"]["met"]
    assert t["another scaffold's design refused"]["met"]
    assert t["no run failed"]["met"]
    rows.append({"site": "c", "scanner": "tls", "format": "-", "ok": False, "error": "boom"})
    t = {x["target"]: x for x in bench.check_targets(rows, big_run=True)}
    assert not t["no run failed"]["met"]
    assert not t["10M points vs a 300-component design: inspect (s)"]["met"]  # none ran


def test_own_shares_are_collected_for_present_and_removed_tubes(changed, bench) -> None:
    clean, erected = changed
    items = _perfect(clean, erected, bench)
    expected = bench.expectations(clean, erected)
    removed = next(i for e in expected if e["expect"] == "missing" for i in e["ids"])
    touched = bench.touched(clean, erected)
    kept = next(c.id for c in clean.of_kind("ledger") if c.id not in touched)
    items[kept]["evidence"] = {"own_share": 0.8}
    items[removed] = {**_item(removed, "not_observed"), "evidence": {"own_share": 0.1}}
    s = bench.score_compliance(
        {"items": list(items.values())},
        expected=expected,
        clean_ids=[c.id for c in clean],
        touched_ids=touched,
    )
    assert s["own_share_present"] == [0.8]
    assert s["own_share_removed"] == [0.1]
    assert s["own_share_refused"] == []
    row = {"ok": True, "bad": False, "score": s, "scanner": "tls", "site": "x"}
    figures = bench.info_figures([row])
    assert figures["own share of present tubes beside boards, TLS (min / 5th percentile)"] == (
        "0.80 / 0.80 (n=1)"
    )
    assert figures["own share of tubes detected where one was removed (max)"] == 0.1
