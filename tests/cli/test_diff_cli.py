"""``scaffscan diff``: the table, changes.json, and one-line errors with nothing written."""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import pytest

from scaffscan.io import write_report
from scaffscan.model import Component, Report, ScaffoldModel, Tube
from scaffscan.synth import alter_scaffold, generate_scaffold, jitter_model

Run = Callable[[Sequence[str]], tuple[int, str]]


@pytest.fixture
def pair(tmp_path: Path) -> tuple[Path, Path, Any]:
    m = generate_scaffold(n_bays=3, n_lifts=2, rng=21)
    alt = alter_scaffold(m, n_removed=2, n_added=1, n_moved=2, n_changed=1, rng=21)
    old, new = tmp_path / "old.json", tmp_path / "new.json"
    write_report(Report(jitter_model(m, sigma=0.003, rng=1)), old)
    write_report(Report(jitter_model(alt.model, sigma=0.003, rng=2)), new)
    return old, new, alt


def test_diff_prints_and_writes(run_cli: Run, pair: tuple[Path, Path, Any], tmp_path: Path) -> None:
    old, new, alt = pair
    out = tmp_path / "changes.json"
    code, text = run_cli(["diff", str(old), str(new), "--out", str(out)])
    assert code == 0
    assert "2 removed" in text
    assert "2 moved" in text
    for cid in alt.removed:
        assert cid in text
    doc = json.loads(out.read_text())
    got = {(c["change"], c["old_id"] or c["new_id"]) for c in doc["changes"]}
    want = {("removed", i) for i in alt.removed} | {("added", i) for i in alt.added}
    want |= {("moved", i) for i, _ in alt.moved} | {("changed", i) for i in alt.changed}
    assert got == want
    assert set(doc) >= {"changes", "findings"}


def test_diff_counts_stay_on_one_line_whatever_the_paths(
    run_cli: Run, pair: tuple[Path, Path, Any], tmp_path: Path
) -> None:
    old, new, _ = pair
    deep = tmp_path / ("a-long-folder-name-" * 4) / ("another-one-" * 5)
    deep.mkdir(parents=True)
    far_old, far_new = deep / old.name, deep / new.name
    far_old.write_bytes(old.read_bytes())
    far_new.write_bytes(new.read_bytes())
    code, text = run_cli(["diff", str(far_old), str(far_new)])
    assert code == 0
    head = text.splitlines()[0]
    assert str(far_new) in head
    assert "1 added, 2 removed, 2 moved, 1 changed" in head


def test_diff_json(run_cli: Run, pair: tuple[Path, Path, Any]) -> None:
    old, new, alt = pair
    code, text = run_cli(["diff", str(old), str(new), "--json"])
    assert code == 0
    assert json.loads(text)["counts"]["added"] == len(alt.added)


def _no_output(folder: Path) -> bool:
    return not (folder / "changes.json").exists() and not list(folder.glob(".changes.json*"))


def test_missing_file(
    run_cli: Run, error_line: Any, capsys: Any, pair: tuple[Path, Path, Any]
) -> None:
    old, _, _ = pair
    out = old.parent / "changes.json"
    code, _ = run_cli(["diff", str(old), str(old.parent / "nope.json"), "--out", str(out)])
    assert code == 2
    assert "nope.json" in error_line(capsys)
    assert _no_output(old.parent)


def test_not_a_report(
    run_cli: Run, error_line: Any, capsys: Any, pair: tuple[Path, Path, Any]
) -> None:
    old, _, _ = pair
    bad = old.parent / "notes.json"
    bad.write_text('{"hello": 1}')
    code, _ = run_cli(["diff", str(bad), str(old), "--out", str(old.parent / "changes.json")])
    assert code == 2
    assert "notes.json" in error_line(capsys)
    assert _no_output(old.parent)


def test_cannot_align(
    run_cli: Run, error_line: Any, capsys: Any, pair: tuple[Path, Path, Any]
) -> None:
    old, _, _ = pair
    lone = old.parent / "lone.json"
    write_report(
        Report(ScaffoldModel([Component("U1", "upright", Tube([0, 0, 0], [0, 0, 2]))])), lone
    )
    code, _ = run_cli(["diff", str(old), str(lone), "--out", str(old.parent / "changes.json")])
    assert code == 2
    line = error_line(capsys)
    assert "lone.json" in line
    assert "cannot be aligned" in line
    assert _no_output(old.parent)


@pytest.mark.slow
def test_two_simulated_scans_end_to_end(run_cli: Run, tmp_path: Path) -> None:
    """Two tiny scans of one scaffold, the second with its guardrail taken off and delivered
    turned 40 degrees: every truly removed rail is found removed where it was."""
    import numpy as np

    from scaffscan.io import read_report

    base = ["synth", "--bays", "2", "--lifts", "1", "--resolution", "0.15", "--seed", "8"]
    old_scan, new_scan = tmp_path / "old.laz", tmp_path / "new.laz"
    assert run_cli([*base, "--out", str(old_scan)])[0] == 0
    later = ["--yaw", "40", "--defect", "missing_guardrail", "--out", str(new_scan)]
    assert run_cli([*base, *later])[0] == 0
    for scan in (old_scan, new_scan):
        assert run_cli(["inspect", str(scan), "--out", str(tmp_path / scan.stem)])[0] == 0
    out = tmp_path / "changes.json"
    argv = ["diff", str(tmp_path / "old" / "report.json"), str(tmp_path / "new" / "report.json")]
    code, text = run_cli([*argv, "--out", str(out)])
    assert code == 0
    assert "removed" in text
    doc = json.loads(out.read_text())
    old_truth = read_report(tmp_path / "old.truth.json").model
    new_truth = read_report(tmp_path / "new.truth.json").model
    gone = {c.id for c in old_truth.components} - {c.id for c in new_truth.components}
    assert gone  # the defect took the rails away
    T = np.asarray(doc["alignment"]["transform"])
    removed = [np.asarray(c["location"]) for c in doc["changes"] if c["change"] == "removed"]
    for cid in gone:
        at = (T @ [*old_truth[cid].centre, 1.0])[:3]
        assert min(np.linalg.norm(r - at) for r in removed) < 0.15
    assert any(f["change"] == "new" and "guardrail" in f["rule"] for f in doc["findings"])
