"""`scaffscan inspect` and `scaffscan evaluate` end to end, and what they do with bad input."""

import json

import jsonschema
import numpy as np
import pytest

from scaffscan.cli import main
from scaffscan.cloud import PointCloud
from scaffscan.detect import ZONES
from scaffscan.io import read_cloud, read_report, write_cloud
from scaffscan.model import report_schema


@pytest.fixture(scope="module")
def site(synth_site):
    """``scaffscan synth --bays 2 --lifts 1 --resolution 0.15 --site-grid --yaw 20 --tilt 1.0
    --seed 8``, written once for this file and test_rules_cli.py (conftest.py)."""
    return synth_site


@pytest.fixture(scope="module")
def inspected(inspected_site):
    """``scaffscan inspect site.laz``: its report.json (conftest.py, shared with
    test_rules_cli.py)."""
    return inspected_site[0]


@pytest.mark.slow
def test_inspect_writes_a_valid_report_in_the_input_frame(site, inspected):
    doc = json.loads(inspected.read_text())
    jsonschema.validate(doc, report_schema())
    assert doc["source"] == "as_built"
    assert doc["input"]["n_points"] == len(read_cloud(site))
    model = read_report(inspected).model
    ups = model.of_kind("upright")
    assert len(ups) >= 4
    assert all(abs(u.shape.start[0] - 835000) < 100 for u in ups)  # site-grid frame kept
    assert all(u.n_points > 0 for u in model)  # nothing without points
    assert model.bays
    assert any(bay.lifts for bay in model.bays)
    for bay in model.bays:
        for lift in bay.lifts:
            assert {"frame", "frame_outer", "deck", "toe_board"} <= set(lift.coverage) <= set(ZONES)


@pytest.mark.slow
def test_evaluate_prints_scores_and_json(site, inspected, capsys):
    truth = site.with_name("site.truth.json")
    assert main(["evaluate", str(inspected), str(truth)]) == 0
    assert "upright" in capsys.readouterr().out
    assert main(["evaluate", str(inspected), str(truth), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    # a coarse 0.15° scan keeps this test quick; the accuracy targets are measured at realistic
    # resolutions by benchmarks/bench_inspect.py
    assert doc["scores"]["upright"]["recall"] >= 0.85
    assert doc["scores"]["platform"]["f1"] >= 0.9


@pytest.mark.slow
def test_a_cloud_in_millimetres_is_named_and_units_fix_it(site, tmp_path, capsys, error_line):
    cloud = read_cloud(site)
    local = cloud.xyz - np.floor(cloud.xyz.min(axis=0))
    mm = tmp_path / "mm.laz"
    write_cloud(PointCloud(local * 1000.0), mm)
    assert main(["inspect", str(mm), "--out", str(tmp_path / "a")]) == 2
    line = error_line(capsys)
    assert "mm.laz" in line
    assert "--units mm" in line
    assert not (tmp_path / "a").exists()
    assert main(["inspect", str(mm), "--out", str(tmp_path / "b"), "--units", "mm"]) == 0
    assert read_report(tmp_path / "b" / "report.json").model.of_kind("upright")


@pytest.mark.parametrize("case", ["no-scaffold", "too-few-points", "single-tube"])
def test_no_scaffold_gives_a_valid_empty_report_and_a_note(tmp_path, capsys, case):
    rng = np.random.default_rng(3)
    if case == "no-scaffold":  # flat ground and a wall, nothing else
        g = np.c_[rng.uniform(0, 20, 60000), rng.uniform(0, 10, 60000), rng.normal(0, 0.002, 60000)]
        w = np.c_[rng.uniform(0, 20, 30000), rng.normal(0, 0.002, 30000), rng.uniform(0, 8, 30000)]
        xyz = np.r_[g, w]
    elif case == "too-few-points":
        xyz = rng.uniform(0, 5, (200, 3))
    else:  # one 48.3 mm tube standing on the ground, seen from one side
        t = rng.uniform(-np.pi / 2, np.pi / 2, 20000)
        z = rng.uniform(0, 3, 20000)
        tube = np.c_[5 + 0.02415 * np.cos(t), 5 + 0.02415 * np.sin(t), z]
        g = np.c_[rng.uniform(0, 10, 40000), rng.uniform(0, 10, 40000), rng.normal(0, 0.002, 40000)]
        xyz = np.r_[tube, g]
    path = tmp_path / "scan.ply"
    write_cloud(PointCloud(xyz), path)
    assert main(["inspect", str(path), "--out", str(tmp_path / "out")]) == 0
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert "note:" in err
    doc = json.loads((tmp_path / "out" / "report.json").read_text())
    jsonschema.validate(doc, report_schema())
    assert doc["notes"]
    assert not doc["bays"]
    assert not [c for c in doc["components"] if c["kind"] in ("platform", "stair")]


def test_inspect_bad_paths(tmp_path, capsys, error_line):
    assert main(["inspect", str(tmp_path / "none.las"), "--out", str(tmp_path / "o")]) == 2
    assert "none.las" in error_line(capsys)
    f = tmp_path / "file"
    f.write_text("x")
    good = tmp_path / "g.xyz"
    write_cloud(PointCloud(np.random.default_rng(0).uniform(0, 5, (2000, 3))), good)
    assert main(["inspect", str(good), "--out", str(f)]) == 2
    assert "not a folder" in error_line(capsys)


def test_inspect_bad_level_is_one_line(tmp_path, capsys, error_line):
    good = tmp_path / "g.xyz"
    write_cloud(PointCloud(np.random.default_rng(0).uniform(0, 5, (2000, 3))), good)
    out = tmp_path / "o"
    assert main(["inspect", str(good), "--out", str(out), "--level", "sideways"]) == 2
    assert "sideways" in error_line(capsys)
    assert not out.exists()


@pytest.mark.slow
def test_inspect_records_the_level(inspected):
    level = json.loads(inspected.read_text())["frame"]["level"]
    assert level["mode"] == "auto"
    assert level["reference"] in ("input", "structure", "ground")
    assert level["why"]
    # the site was delivered tilted 1.0 degree: the uprights and the ground show it
    assert level["angles_deg"]["uprights"] == pytest.approx(1.0, abs=0.2)
    assert level["angles_deg"]["ground"] == pytest.approx(1.0, abs=0.1)
