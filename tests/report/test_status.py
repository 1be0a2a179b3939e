"""The verdict, component statuses and places: never safe without every bay judged safe."""

from dataclasses import replace

import pytest

from scaffscan.errors import ScaffscanError
from scaffscan.io import read_report, write_report
from scaffscan.model import Report, ScaffoldModel
from scaffscan.report import component_statuses, places, verdict


def _with_status(report, statuses):
    bays = [
        {"bay": f"B{i}", "status": s, "findings": [], "lifts": []} for i, s in enumerate(statuses)
    ]
    return replace(report, extra={**report.extra, "status": {"bays": bays}})


@pytest.mark.parametrize(
    ("statuses", "word"),
    [
        (["safe", "safe"], "safe"),
        (["safe", "unsafe"], "unsafe"),
        (["safe", "not_observed"], "incomplete"),
        (["unsafe", "not_observed"], "unsafe"),
        ([], "incomplete"),
    ],
)
def test_the_verdict_is_safe_only_when_every_bay_was_judged_safe(scene, statuses, word):
    v = verdict(_with_status(scene.report, statuses))
    assert v.verdict == word
    assert v.n_safe == statuses.count("safe")
    assert v.n_unsafe == statuses.count("unsafe")
    assert v.n_not_observed == statuses.count("not_observed")


@pytest.mark.parametrize(
    ("statuses", "word"), [(["safe", "safe"], "incomplete"), (["unsafe"], "unsafe")]
)
def test_uprights_outside_every_bay_are_never_safe(scene, statuses, word):
    r = _with_status(scene.report, statuses)
    status = {**r.extra["status"], "judged": {"unmodelled_uprights": 4}}
    r = replace(r, extra={**r.extra, "status": status})
    assert verdict(r).verdict == word


@pytest.mark.parametrize(
    ("statuses", "word"), [(["safe", "safe"], "incomplete"), (["unsafe"], "unsafe")]
)
def test_a_gap_between_bays_is_never_safe(scene, statuses, word):
    r = _with_status(scene.report, statuses)
    status = {**r.extra["status"], "judged": {"bay_gaps": 1}}
    r = replace(r, extra={**r.extra, "status": status})
    assert verdict(r).verdict == word


def test_a_gap_count_is_in_the_schema(scene, tmp_path):
    r = _with_status(scene.report, ["safe"])
    summary = {"safe": 1, "unsafe": 0, "not_observed": 0}
    extra = {"status": {**r.extra["status"], "summary": summary}}  # the fixture's are partial
    r = replace(r, extra={**extra, "status": {**extra["status"], "judged": {"bay_gaps": 2}}})
    write_report(r, tmp_path / "report.json")
    assert read_report(tmp_path / "report.json").extra["status"]["judged"]["bay_gaps"] == 2
    bad = replace(r, extra={**r.extra, "status": {**r.extra["status"], "judged": {"bay_gaps": 0}}})
    with pytest.raises(ScaffscanError):
        write_report(bad, tmp_path / "bad.json")


def test_without_rules_nothing_is_judged():
    assert verdict(Report(ScaffoldModel())).verdict == "not_checked"


def test_a_component_a_finding_names_is_flagged_and_the_rest_ok(scene):
    st = component_statuses(scene.report)
    flagged = {c.id for c, s in zip(scene.report.model.components, st, strict=True) if s != "ok"}
    assert flagged == {scene.report.findings[0].components[0]}


def test_places_are_the_findings_and_the_compliance_items_not_present(scene):
    ps = places(scene.report)
    assert [p.key for p in ps] == ["F0", "F1", "C1"]
    assert [p.status for p in ps] == ["finding", "finding", "missing"]
    assert ps[0].components == scene.report.findings[0].components
