"""The safety-rule benchmark (benchmarks/bench_rules.py): its suite and its scorer, no scanning."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from scaffscan.model import Finding, ScaffoldModel, Severity, Tube
from scaffscan.synth import generate_scaffold, inject_defect, placement


@pytest.fixture(scope="module")
def bench(load_bench):
    return load_bench("bench_rules")


@pytest.fixture(scope="module")
def suite(load_bench):
    return load_bench("rule_sites")


def test_the_suite_covers_what_issue_4_asks(suite) -> None:
    sites = suite.SITES
    assert len({s.name for s in sites}) == len(sites)
    tls = [s for s in sites if s.scanner == "tls"]
    slam = [s for s in sites if s.scanner == "slam"]
    assert len(tls) >= 12
    assert len(slam) >= 4
    assert suite.RULE_DEFECTS
    for name in suite.RULE_DEFECTS:
        assert sum(s.defects.count(name) for s in tls) >= 3, name
        assert sum(s.defects.count(name) for s in slam) >= 1, name
    assert sum(not s.defects for s in tls) >= 3
    assert sum(not s.defects for s in slam) >= 1
    assert {s.scanner for s in sites if s.sheeted_bays} == {"tls", "slam"}
    assert all(0.1 <= (s.resolution_deg or 0) <= 0.12 for s in tls)
    assert all(s.resolution_deg in (None, 0.3) for s in slam)
    assert all(3 <= s.n_bays <= 5 and 1 <= s.n_lifts <= 3 for s in sites)
    assert any(s.offset[0] > 1e5 and s.yaw_deg % 90 for s in sites)
    assert any(s.tilt_deg > 0 for s in tls)
    assert any(s.tilt_deg > 0 for s in slam)
    assert {s.scanner for s in sites if s.quick} == {"tls", "slam"}


def test_each_site_s_defects_lie_in_different_bays_away_from_its_sheeting(suite) -> None:
    assert suite.SITES
    for site in suite.SITES:
        records = suite.planned_defects(site)
        assert [r["defect"] for r in records] == list(site.defects), site.name
        bays = [r["bay"] for r in records]
        assert len(set(bays)) == len(bays), site.name
        concerned = {b for r in records for b in r["_bays"]}
        assert not concerned & set(site.sheeted_bays), site.name


# ---------------------------------------------------------------- the scorer on a hand truth


@pytest.fixture(scope="module")
def truth() -> ScaffoldModel:
    """3 working bays x 2 lifts, placed at a yaw and tilt: B2 lift 1 has no platform, U5 leans."""
    model = generate_scaffold(n_bays=3, n_lifts=2, rng=1)
    model = inject_defect(model, "missing_platform", bay="B2", lift=1, rng=1)
    model = inject_defect(model, "upright_out_of_plumb", upright="U5", tilt_deg=4.0, rng=1)
    t = placement(yaw_deg=40.0, tilt_deg=1.0, offset=(1000.0, 2000.0, 30.0))
    meta = dict(model.metadata) | {"placement": {"matrix": t.matrix.tolist()}}
    return replace(model.transformed(t), metadata=meta)


def _to_input(truth: ScaffoldModel, local_xyz) -> np.ndarray:
    t = np.array(truth.metadata["placement"]["matrix"])
    p = np.asarray(local_xyz, dtype=np.float64)
    return np.asarray(p @ t[:3, :3].T + t[:3, 3])


def _local(truth: ScaffoldModel, bench) -> ScaffoldModel:
    return truth.transformed(bench.local_frame(truth))


def _finding(defect: str, where, **kw) -> Finding:
    return Finding(rule="test", defect=defect, severity=kw.pop("severity", Severity.CRITICAL),
                   location=where, message="test", **kw)  # fmt: skip


def test_a_finding_at_the_defect_s_bay_and_lift_matches_it(truth, bench) -> None:
    b2 = _local(truth, bench).bay("B2")
    at = _to_input(truth, [*b2.centre[:2], 2.0])
    score = bench.score_site(truth, [_finding("missing_platform", at)])
    platform = score["defects"][0]
    assert platform["defect"] == "missing_platform"
    assert platform["found"]
    assert score["n_true"] == 1
    assert score["n_findings"] == 1
    assert not score["unmatched"]


def test_a_finding_in_the_wrong_bay_lift_or_code_does_not(truth, bench) -> None:
    local = _local(truth, bench)
    b2, b3 = local.bay("B2"), local.bay("B3")
    wrong = [
        _finding("missing_platform", _to_input(truth, [*b3.centre[:2], 2.0])),  # next bay
        _finding("missing_platform", _to_input(truth, [*b2.centre[:2], 4.0])),  # lift 2
        _finding("missing_toe_board", _to_input(truth, [*b2.centre[:2], 2.0])),  # other code
    ]
    score = bench.score_site(truth, wrong)
    assert not score["defects"][0]["found"]
    assert score["n_true"] == 0
    assert len(score["unmatched"]) == 3
    # the toe-board finding sits where the platform is missing: a consequence, counted apart
    assert [u["at_defect"] for u in score["unmatched"]] == [[], [], ["missing_platform"]]
    assert score["n_true_lenient"] == 1


def test_an_upright_finding_matches_near_the_leaning_axis_only(truth, bench) -> None:
    tube = _local(truth, bench)["U5"].shape
    assert isinstance(tube, Tube)
    near = _finding("upright_out_of_plumb", _to_input(truth, tube.centre), severity="major")
    off = _finding("upright_out_of_plumb", _to_input(truth, tube.centre + [0.5, 0, 0]))
    assert bench.score_site(truth, [near])["defects"][1]["found"]
    assert not bench.score_site(truth, [off])["defects"][1]["found"]


def test_a_defect_bay_judged_safe_is_a_violation(truth, bench) -> None:
    # the report's bays: the truth's own (same geometry, other ids), every one judged safe
    bays = [replace(b, id="R" + b.id) for b in truth.bays]
    safe = {"bays": [{"bay": b.id, "status": "safe"} for b in bays]}
    score = bench.score_site(truth, [], report_bays=bays, status=safe)
    # B2 (platform), and B2 and B3 (U5 stands between them)
    assert score["violations"] == 2
    assert score["defects"][1]["verdicts"][0]["report_bays"] == ["RB2"]
    unsafe = {"bays": [{"bay": b.id, "status": "unsafe"} for b in bays]}
    assert bench.score_site(truth, [], report_bays=bays, status=unsafe)["violations"] == 0


def test_a_report_bay_merging_truth_bays_covers_each(truth, bench) -> None:
    # one report bay over B1-B3: its centre lies in B2 only, B3's centre lies in it
    b1, b3 = truth.bay("B1"), truth.bay("B3")
    merged = replace(b1, id="M", corners=np.array([b1.corners[0], b3.corners[1],
                                                    b3.corners[2], b1.corners[3]]))  # fmt: skip
    status = {"bays": [{"bay": "M", "status": "safe"}]}
    score = bench.score_site(truth, [], report_bays=[merged], status=status)
    assert [v["report_bays"] for v in score["defects"][1]["verdicts"]] == [["M"], ["M"]]
    assert score["violations"] == 2


def test_a_sheeted_bay_must_be_not_observed_and_never_missing(truth, bench) -> None:
    sheeted = replace(truth, metadata=dict(truth.metadata) | {"sheeted_bays": ["B1"]})
    bays = [replace(b, id="R" + b.id) for b in truth.bays]
    b1 = _local(truth, bench).bay("B1")
    status = {"bays": [{"bay": b.id, "status": "not_observed" if b.id == "RB1" else "unsafe"}
                       for b in bays]}  # fmt: skip
    hidden = bench.score_site(sheeted, [], report_bays=bays, status=status)["hidden"]
    assert len(hidden) == 1
    assert hidden[0]["ok"]
    assert not hidden[0]["judged_safe"]
    rail = _finding("missing_guardrail", _to_input(sheeted, [*b1.centre[:2], 2.75]))
    hidden = bench.score_site(sheeted, [rail], report_bays=bays, status=status)["hidden"]
    assert not hidden[0]["ok"]
    assert len(hidden[0]["missing_findings"]) == 1
    status["bays"][0]["status"] = "safe"
    hidden = bench.score_site(sheeted, [], report_bays=bays, status=status)["hidden"]
    assert hidden[0]["judged_safe"]
    assert not hidden[0]["ok"]


def test_critical_findings_are_counted(bench) -> None:
    clean = generate_scaffold(n_bays=2, n_lifts=1, rng=2)
    score = bench.score_site(clean, [_finding("missing_toe_board", [1.0, 0.5, 2.0])])
    assert score["clean"]
    assert score["critical"] == 1
    assert score["n_true"] == 0
    assert score["n_findings"] == 1
