"""scaffscan inspect: the stations a scan's file carries, named on the terminal and in
report.json; several station scans registered first, or refused when none can be placed."""

from __future__ import annotations

import json

import numpy as np
import pytest

from scaffscan import pipeline
from scaffscan.io import write_cloud


@pytest.fixture(scope="module")
def e57_site(tmp_path_factory):
    out = tmp_path_factory.mktemp("e57") / "site.e57"
    scan = pipeline.simulate(n_bays=2, n_lifts=1, resolution_deg=0.25, clutter=False, rng=4)
    pipeline.write_synthetic(scan, out)
    return out, np.array(scan.truth.metadata["stations"])


@pytest.mark.slow
def test_e57_poses_used_and_said(e57_site, tmp_path, run_cli):
    path, heads = e57_site
    code, text = run_cli(["inspect", str(path), "--no-rules", "--out", str(tmp_path / "a")])
    assert code == 0
    assert f"stations: {len(heads)} from the E57 scan poses of {path}" in text
    doc = json.loads((tmp_path / "a" / "report.json").read_text())
    meta = doc["metadata"]["stations"]
    assert meta["source"] == "e57 poses"
    np.testing.assert_allclose(meta["positions"], heads, atol=1e-4)
    # a stations file comes first
    given = pipeline.stations_path_for(path)
    argv = ["inspect", str(path), "--no-rules", "--stations", str(given), "--json"]
    code, text = run_cli([*argv, "--out", str(tmp_path / "b")])
    assert code == 0
    summary = json.loads(text)
    assert summary["stations"]["source"] == "stations file"
    assert summary["stations"]["file"] == str(given)


def test_stations_and_trajectory_together_are_refused(tmp_path, run_cli, capsys, error_line):
    scan = tmp_path / "a.xyz"
    scan.write_text("0 0 0\n1 0 0\n0 1 0\n")
    st = tmp_path / "st.txt"
    st.write_text("0 0 1.5\n")
    argv = ["inspect", str(scan), "--stations", str(st), "--trajectory", str(st)]
    assert run_cli([*argv, "--out", str(tmp_path / "o")])[0] == 2
    assert "not both" in error_line(capsys)
    assert not (tmp_path / "o").exists()


@pytest.mark.slow
def test_station_scans_none_placed_is_refused(tmp_path, run_cli, capsys, error_line, boxes):
    paths = []
    for i in range(2):
        paths.append(tmp_path / f"st{i}.laz")
        write_cloud(boxes(10 + i), paths[-1])
    out = tmp_path / "out"
    code, _ = run_cli(["inspect", *map(str, paths), "--out", str(out)])
    assert code == 2
    line = error_line(capsys)
    assert "no station could be placed" in line
    assert "st1.laz" in line
    assert not out.exists()


@pytest.mark.slow
def test_station_scans_are_registered_then_inspected(tmp_path, run_cli):
    from scaffscan.synth import build_site, generate_scaffold, scan_survey

    rng = np.random.default_rng(7)
    site = build_site(generate_scaffold(n_bays=3, n_lifts=2, rng=rng), rng=rng)
    survey = scan_survey(site, n_stations=3, angular_resolution_deg=0.25, rng=rng)
    paths = []
    for i, scan in enumerate(survey.scans):
        paths.append(str(tmp_path / f"st{i}.laz"))
        write_cloud(scan, paths[-1])
    out = tmp_path / "out"
    code, text = run_cli(["inspect", *paths, "--out", str(out)])
    assert code == 0
    assert "st0.laz and 2 more station scans" in text
    assert "stations: 3 from the registration of the station scans" in text
    doc = json.loads((out / "report.json").read_text())
    meta = doc["metadata"]["stations"]
    assert meta["source"] == "registration"
    truth = [p.translation for p in survey.relative_poses(0)]
    np.testing.assert_allclose(meta["positions"], truth, atol=0.01)  # metres
    assert len(doc["bays"]) == len(site.model.bays)  # the stair bay too
