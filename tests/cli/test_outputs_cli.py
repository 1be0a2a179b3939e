"""`scaffscan inspect --formats` and `scaffscan export`: the files people open, written whole
or not at all, bad targets refused in one line with exit code 2."""

import json
import os
import zipfile

import numpy as np
import pytest

from scaffscan.io import read_cloud, read_report
from scaffscan.pipeline import ALL_FORMATS, FILE_NAMES


@pytest.fixture(scope="module")
def all_outputs(synth_site, tmp_path_factory, run_cli):
    out = tmp_path_factory.mktemp("outputs") / "out"
    code, text = run_cli(
        ["inspect", str(synth_site), "--out", str(out), "--formats", "all", "--json"]
    )
    assert code == 0
    return out, json.loads(text)


@pytest.mark.slow
def test_inspect_writes_every_format_and_a_json_summary(all_outputs, synth_site):
    out, summary = all_outputs
    names = sorted(p.name for p in out.iterdir())
    assert names == sorted(["report.json", *FILE_NAMES.values()])
    assert set(summary["outputs"]) == set(ALL_FORMATS)
    report = read_report(out / "report.json")
    assert summary["verdict"] in ("safe", "unsafe", "incomplete")
    assert summary["components"] == report.model.counts()
    assert summary["findings"] == len(report.findings)
    # the labelled cloud holds every input point, in input order
    scan, labelled = read_cloud(synth_site), read_cloud(out / "labelled.laz")
    assert len(labelled) == len(scan)
    assert np.abs(labelled.xyz - scan.xyz).max() < 1e-3
    # points the simulator put on the scaffold mostly carry an as-built component, the site's
    # other points (ground, wall, clutter) almost never
    on = np.asarray(scan["component"]) >= 0
    got = np.asarray(labelled["component"]) >= 0
    assert got[on].mean() > 0.8
    assert got[~on].mean() < 0.02
    with zipfile.ZipFile(out / "report.bcf") as z:
        assert sum(n.endswith("markup.bcf") for n in z.namelist()) == len(report.findings)


@pytest.mark.slow
@pytest.mark.parametrize("fmt", ["html", "ifc", "fcstd", "glb", "dxf", "bcf", "las"])
def test_export_converts_a_report_later(all_outputs, synth_site, tmp_path, run_cli, fmt):
    out, _ = all_outputs
    target = tmp_path / f"again.{ {'las': 'laz'}.get(fmt, fmt) }"
    argv = ["export", str(out / "report.json"), "--to", fmt, "--out", str(target), "--json"]
    code, text = run_cli([*argv, "--cloud", str(synth_site)] if fmt == "las" else argv)
    assert code == 0
    assert json.loads(text)["out"] == str(target)
    assert target.stat().st_size > 0
    if fmt in ("ifc", "dxf"):  # text formats: many lines
        assert target.read_bytes().count(b"\n") > 10
    assert [p.name for p in tmp_path.iterdir()] == [target.name]


@pytest.fixture
def small_scan(tmp_path):
    """A tiny cloud file: the bad-output checks refuse before the scan is read."""
    from scaffscan.cloud import PointCloud
    from scaffscan.io import write_cloud

    path = tmp_path / "scan.las"
    write_cloud(PointCloud(np.random.default_rng(0).uniform(0, 5, (200, 3))), path)
    return path


@pytest.fixture
def small_report(scene, tmp_path):
    """The shared scene's model and findings as a report.json (no scan behind it)."""
    from scaffscan.io import write_report
    from scaffscan.model import Report

    path = tmp_path / "small.json"
    write_report(Report(scene.report.model, findings=scene.report.findings), path)
    return path


def test_a_file_where_the_output_folder_should_be(
    small_scan, tmp_path, capsys, run_cli, error_line
):
    blocker = tmp_path / "taken"
    blocker.write_text("x")
    code, _ = run_cli(
        ["inspect", str(small_scan), "--out", str(blocker / "sub"), "--formats", "all"]
    )
    assert code == 2
    assert "is a file, not a folder" in error_line(capsys)
    code, _ = run_cli(["inspect", str(small_scan), "--out", str(blocker)])
    assert code == 2
    assert "is not a folder" in error_line(capsys)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["scan.las", "taken"]


def test_an_output_folder_that_is_not_writable(
    small_scan, tmp_path, capsys, run_cli, error_line, monkeypatch
):
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    if os.geteuid() == 0:  # root writes anywhere: the OS's answer for a user is simulated
        import scaffscan.pipeline._outputs as outputs

        real = os.access
        monkeypatch.setattr(
            outputs.os, "access", lambda p, mode: False if p == locked else real(p, mode)
        )
    try:
        code, _ = run_cli(["inspect", str(small_scan), "--out", str(locked / "out")])
        assert code == 2
        assert "is not writable" in error_line(capsys)
        assert list(locked.iterdir()) == []
    finally:
        locked.chmod(0o700)


def test_an_unknown_format_is_refused_before_any_work(
    small_scan, tmp_path, capsys, run_cli, error_line
):
    code, _ = run_cli(
        ["inspect", str(small_scan), "--out", str(tmp_path / "o"), "--formats", "html,stl"]
    )
    assert code == 2
    assert "unknown format 'stl'" in error_line(capsys)
    assert [p.name for p in tmp_path.iterdir()] == ["scan.las"]


def test_export_refuses_a_missing_folder_and_a_las_without_the_scan(
    small_report, tmp_path, capsys, run_cli, error_line
):
    report_json = small_report
    code, _ = run_cli(
        ["export", str(report_json), "--to", "ifc", "--out", str(tmp_path / "no" / "r.ifc")]
    )
    assert code == 2
    assert "does not exist" in error_line(capsys)
    moved = tmp_path / "report.json"
    doc = json.loads(report_json.read_text())
    doc["input"] = {"path": str(tmp_path / "gone.laz"), "format": "laz", "n_points": 5000}
    moved.write_text(json.dumps(doc))
    code, _ = run_cli(["export", str(moved), "--to", "las", "--out", str(tmp_path / "l.laz")])
    assert code == 2
    assert "pass --cloud" in error_line(capsys)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report.json", "small.json"]


def test_no_progress_when_not_a_terminal(small_report, tmp_path, capsys, run_cli):
    report_json = small_report
    code, text = run_cli(
        ["export", str(report_json), "--to", "dxf", "--out", str(tmp_path / "r.dxf")]
    )
    assert code == 0
    assert capsys.readouterr().err == ""
    assert text.startswith("wrote ")


def test_on_a_terminal_the_stages_are_said_with_their_times(monkeypatch, capsys):
    """The progress helper on a (pretend) terminal: a line per stage as it ends, in order."""
    from scaffscan.cli import _commands

    monkeypatch.setattr(type(_commands._err), "is_terminal", property(lambda self: True))
    with _commands._progress("work", stages=((0.5, "first half"), (1.0, "second half"))) as tick:
        tick(0.2)
        tick(0.5)
        tick(1.0)
    err = capsys.readouterr().err
    assert err.index("first half (") < err.index("second half (")
    with _commands._progress("work", quiet=True, stages=((1.0, "never said"),)) as tick:
        tick(1.0)
    assert "never said" not in capsys.readouterr().err


def test_formats_parse_all_aliases_and_refuse_the_unknown():
    from scaffscan.errors import InvalidInputError
    from scaffscan.pipeline import parse_formats

    assert parse_formats("all") == ALL_FORMATS
    assert set(ALL_FORMATS) == {"html", "ifc", "fcstd", "glb", "dxf", "las", "bcf"}
    assert parse_formats(" IFC, laz,gltf,ifc ") == ("ifc", "las", "glb")
    with pytest.raises(InvalidInputError, match="unknown format 'step'"):
        parse_formats("html,step")
