"""``scaffscan inspect --previous``: the changes since an earlier report go into report.json,
judged with both scans' points (the earlier report names its scan, the stations file beside
it), and a bad previous report fails before the scan is read, nothing written."""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import pytest

Run = Callable[[Sequence[str]], tuple[int, str]]


@pytest.mark.slow
def test_a_second_inspection_lists_no_change(
    run_cli: Run, synth_site: Path, inspected_site: tuple[Path, str], tmp_path: Path
) -> None:
    previous, _ = inspected_site
    out = tmp_path / "again"
    code, text = run_cli(
        ["inspect", str(synth_site), "--out", str(out), "--previous", str(previous)]
    )
    assert code == 0
    assert "changes since" in text
    doc = json.loads((out / "report.json").read_text())
    ch = doc["changes"]
    assert ch["previous"] == str(previous)
    assert ch["counts"] == {k: 0 for k in ("added", "removed", "moved", "changed", "not_observed")}
    assert ch["n_unchanged"] == len(doc["components"])
    assert (ch["evidence"]["old"], ch["evidence"]["new"]) == ("points+stations", "points+stations")


def test_a_missing_previous_report_is_one_line(
    run_cli: Run, synth_site: Path, tmp_path: Path, capsys: Any, error_line: Any
) -> None:
    out = tmp_path / "out"
    code, _ = run_cli(
        ["inspect", str(synth_site), "--out", str(out), "--previous", str(tmp_path / "no.json")]
    )
    assert code == 2
    assert "no.json" in error_line(capsys)
    assert not out.exists()
