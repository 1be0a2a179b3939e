"""report.json: schema-validated reading and writing."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from scaffscan.errors import InvalidInputError
from scaffscan.io import read_report, write_report
from scaffscan.model import Component, InputInfo, Report, ScaffoldModel, Tube


def _report() -> Report:
    model = ScaffoldModel([Component("U1", "upright", Tube([0, 0, 0], [0, 0, 2]))])
    return Report(model=model, input=InputInfo("scan.las", "las", 1000))


def test_round_trip(tmp_path: Path) -> None:
    p = tmp_path / "r.json"
    write_report(_report(), p)
    assert p.read_text().startswith('{\n  "schema": "scaffscan.report/1"')
    back = read_report(p)
    assert back.to_dict() == _report().to_dict()


def test_schema_error_names_file_and_path(tmp_path: Path) -> None:
    p = tmp_path / "r.json"
    doc = _report().to_dict()
    doc["components"][0]["kind"] = "ladder"
    p.write_text(json.dumps(doc))
    with pytest.raises(InvalidInputError, match=r"r\.json: does not match .* at components/0/kind"):
        read_report(p)


def test_not_json(tmp_path: Path) -> None:
    p = tmp_path / "r.json"
    p.write_text("{oops")
    with pytest.raises(InvalidInputError, match=r"r\.json: not valid JSON: line 1 column 2"):
        read_report(p)


def test_missing(tmp_path: Path) -> None:
    with pytest.raises(InvalidInputError, match=r"none\.json: no such file"):
        read_report(tmp_path / "none.json")


def test_invalid_report_is_not_written(tmp_path: Path) -> None:
    bad = Report(model=ScaffoldModel(), input=InputInfo("scan.las", "las", -5))
    p = tmp_path / "r.json"
    with pytest.raises(InvalidInputError, match=r"r\.json: the report does not match .* input"):
        write_report(bad, p)
    assert list(tmp_path.iterdir()) == []
