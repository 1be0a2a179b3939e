"""`scaffscan rules` and the rule options of `scaffscan inspect`, end to end."""

import json
import re

import jsonschema
import numpy as np
import pytest

from scaffscan import pipeline
from scaffscan.cli import main
from scaffscan.io import read_cloud, read_report, write_cloud
from scaffscan.model import report_schema
from scaffscan.rules import PACKS, RULES

CUSTOM = """\
[pack]
id = "site"
name = "Site rules for the tests"
jurisdiction = "test site"
source = "the tests"

[rules.toe_board_height]
clause = "SITE-7"
min = 300
unit = "mm"
verified = false
note = "twice what the simulator builds, so every toe-board fails"

[rules.platform_present]
clause = "SITE-1"
"""


@pytest.fixture(scope="module")
def site(synth_site):
    """``scaffscan synth --bays 2 --lifts 1 --resolution 0.15 --site-grid --yaw 20 --tilt 1.0
    --seed 8``, written once for this file and test_inspect.py (conftest.py)."""
    return synth_site


@pytest.fixture(scope="module")
def default_run(inspected_site):
    """The scan inspected with the default pack: (report.json path, stdout); shared with
    test_inspect.py (conftest.py)."""
    return inspected_site


@pytest.fixture(scope="module")
def custom_run(site, run_cli):
    """The scan inspected with a custom pack file: (pack path, report.json path)."""
    pack = site.parent / "mypack.toml"
    pack.write_text(CUSTOM, encoding="utf-8")
    out = site.parent / "custom"
    code, _ = run_cli(["inspect", str(site), "--out", str(out), "--rules", str(pack)])
    assert code == 0
    return pack, out / "report.json"


def test_rules_lists_the_built_in_packs(run_cli):
    code, text = run_cli(["rules"])
    assert code == 0
    for pid, what in PACKS.items():
        assert re.search(rf"\b{pid}\b", text)
        assert what.split(":")[0] in text


def test_rules_osha_prints_its_clauses_and_values(run_cli):
    code, text = run_cli(["rules", "osha"])
    assert code == 0
    assert "1926.451(g)(4)(ii)" in text  # top rail clause
    assert ">= 38 in, <= 45 in" in text
    assert ">= 3.5 in" in text  # toe-board
    for rule in ("top_rail_height", "toe_board_height", "platform_present", "bracing"):
        assert rule in text
    assert "not applied by this pack" in text
    assert "mid_rail_height" in text


def test_rules_with_a_bad_pack_file_is_one_line_and_exit_2(tmp_path, capsys, error_line):
    bad = tmp_path / "bad.toml"
    bad.write_text(CUSTOM.replace("min = 300", "mni = 300"), encoding="utf-8")
    assert main(["rules", str(bad)]) == 2
    line = error_line(capsys)
    assert str(bad) in line
    assert "toe_board_height" in line
    assert "'mni'" in line
    assert "did you mean 'min'" in line
    assert capsys.readouterr().out == ""


def test_rules_with_an_unknown_pack_id(capsys, error_line):
    assert main(["rules", "osah"]) == 2
    line = error_line(capsys)
    assert "'osah'" in line
    assert "osha" in line


def _no_work(*args, **kwargs):
    raise AssertionError("the scan was read although the rule pack is bad")


@pytest.mark.parametrize("rules", ["nosuch", "bad.toml"])
def test_inspect_refuses_a_bad_pack_before_any_work(
    site, tmp_path, capsys, monkeypatch, rules, error_line
):
    if rules == "bad.toml":
        (tmp_path / rules).write_text(CUSTOM.replace('unit = "mm"', ""), encoding="utf-8")
        rules = str(tmp_path / rules)
    monkeypatch.setattr(pipeline._inspect_file, "read_cloud", _no_work)
    monkeypatch.setattr(pipeline._inspect, "level_cloud", _no_work)
    out = tmp_path / "out"
    assert main(["inspect", str(site), "--out", str(out), "--rules", rules]) == 2
    line = error_line(capsys)
    assert rules in line
    if rules == "nosuch":
        assert all(p in line for p in PACKS)
    else:
        assert "toe_board_height" in line
        assert "no unit" in line
    assert not out.exists()


@pytest.mark.slow
def test_inspect_with_the_default_pack_writes_findings_rules_and_status(default_run):
    path, text = default_run
    doc = json.loads(path.read_text())
    jsonschema.validate(doc, report_schema())
    assert {"findings", "rules", "status"} <= set(doc)
    assert doc["rules"]["pack"] == "en"
    assert doc["rules"]["origin"] == "en (built-in pack)"
    assert set(doc["rules"]["not_applied"]) == set(RULES) - {
        r["rule"] for r in doc["rules"]["rules"]
    }
    bays = [b["id"] for b in doc["bays"]]
    assert bays
    assert [b["bay"] for b in doc["status"]["bays"]] == bays
    summary = doc["status"]["summary"]
    assert sum(summary.values()) == len(bays)
    for b in doc["status"]["bays"]:
        for i in b["findings"] + [i for lf in b["lifts"] for i in lf["findings"]]:
            assert 0 <= i < len(doc["findings"])
    clauses = {r["rule"]: r["clause"] for r in doc["rules"]["rules"]}
    for f in doc["findings"]:
        assert f["clause"] == clauses[f["rule"]]  # only applied rules, each citing its clause
    # the simulated site has no defect: nothing critical may be reported
    assert not [f for f in doc["findings"] if f["severity"] == "critical"]
    # what it printed agrees with what it wrote
    head = f"safety findings against {doc['rules']['name']}: "
    if doc["findings"]:
        assert head + str(len(doc["findings"])) in text
        assert all(f["defect"] in text for f in doc["findings"])
    else:
        assert head + "none" in text
    m = re.search(r"bays: (\d+) safe, (\d+) unsafe, (\d+) not observed", text)
    assert m, text
    assert [int(g) for g in m.groups()] == [
        summary["safe"],
        summary["unsafe"],
        summary["not_observed"],
    ]


@pytest.mark.slow
def test_inspect_with_a_custom_pack_uses_it_and_records_it(custom_run):
    pack, path = custom_run
    doc = json.loads(path.read_text())
    jsonschema.validate(doc, report_schema())
    rules = doc["rules"]
    assert rules["pack"] == "site"
    assert rules["origin"] == str(pack)
    assert sorted(r["rule"] for r in rules["rules"]) == ["platform_present", "toe_board_height"]
    toe = next(r for r in rules["rules"] if r["rule"] == "toe_board_height")
    assert toe["min"] == pytest.approx(0.3)
    assert toe["unit"] == "mm"
    assert toe["clause"] == "SITE-7"
    assert set(rules["not_applied"]) == set(RULES) - {"toe_board_height", "platform_present"}
    # only the pack's rules ran, and its 300 mm fails every detected (150 mm) toe-board
    assert {f["rule"] for f in doc["findings"]} <= {"toe_board_height", "platform_present"}
    model = read_report(path).model
    toe_boards = {c.id: c for c in model.of_kind("toe_board")}
    assert toe_boards
    found = [f for f in doc["findings"] if f["defect"] == "toe_board_height"]
    assert sorted(f["components"][0] for f in found) == sorted(toe_boards)
    for f in found:
        assert f["clause"] == "SITE-7"
        assert f["limit"] == pytest.approx(0.3)
        assert 0.1 <= f["measured"] <= 0.2
        # the finding is in the scan's frame, at its toe-board
        centre = toe_boards[f["components"][0]].shape.centre
        assert np.linalg.norm(np.asarray(f["location"]) - centre) < 0.5


@pytest.mark.slow
def test_no_rules_writes_a_report_without_rules_or_status(site, tmp_path, run_cli):
    # a thinned copy of the scan keeps this quick; it is far above the minimum point count, so
    # the whole pipeline runs, and without --no-rules it would record the pack and the status
    cloud = read_cloud(site)
    thin = tmp_path / "thin.laz"
    write_cloud(cloud.select(np.arange(len(cloud)) % 30 == 0), thin)
    assert len(read_cloud(thin)) > 20 * pipeline.MIN_POINTS
    code, text = run_cli(["inspect", str(thin), "--out", str(tmp_path / "out"), "--no-rules"])
    assert code == 0
    doc = json.loads((tmp_path / "out" / "report.json").read_text())
    jsonschema.validate(doc, report_schema())
    assert "n_tubes_fitted" in doc["metadata"]  # the full pipeline ran, not the early exit
    assert "rules" not in doc
    assert "status" not in doc
    assert doc["findings"] == []
    assert "findings" not in text
    assert "bays:" not in text
