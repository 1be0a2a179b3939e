"""`scaffscan inspect --design`, end to end: the compliance section, the table, bad designs."""

import json

import jsonschema
import numpy as np
import pytest

from scaffscan import pipeline
from scaffscan.geometry import RigidTransform
from scaffscan.io import write_report
from scaffscan.model import Report, report_schema
from scaffscan.synth import generate_scaffold, inject_defect


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    """A 2-bay, 1-lift scaffold built without one platform, scanned at site-grid coordinates;
    the design (the scaffold before the platform was taken away) as design.json."""
    folder = tmp_path_factory.mktemp("compliance_site")
    scan = pipeline.simulate(
        n_bays=2,
        n_lifts=1,
        stair=False,
        defects=("missing_platform",),
        resolution_deg=0.15,
        yaw_deg=35.0,
        offset=(835000.0, 817000.0, 12.0),
        rng=4,
    )
    cloud_path, _ = pipeline.write_synthetic(scan, folder / "site.laz")
    design_path = folder / "design.json"
    write_report(Report(scan.design), design_path)
    return scan, cloud_path, design_path


def _design_file(model, path):
    write_report(Report(model), path)
    return path


@pytest.mark.slow
def test_inspect_with_design_writes_the_compliance_section(site, tmp_path, run_cli):
    scan, cloud_path, design_path = site
    out = tmp_path / "out"
    code, text = run_cli(
        ["inspect", str(cloud_path), "--design", str(design_path), "--out", str(out)]
    )
    assert code == 0
    doc = json.loads((out / "report.json").read_text())
    jsonschema.validate(doc, report_schema())
    comp = doc["compliance"]
    assert "design compliance" in text
    assert "not observed" in text
    # the removed platform is missing, and the design's other platform is present
    removed = scan.truth.metadata["defects"][0]["components"]
    by_id = {it["design_id"]: it for it in comp["items"] if it["design_id"]}
    assert by_id[removed[0]]["status"] == "missing"
    assert by_id[removed[0]]["as_built"] is None
    platforms = [it for it in comp["items"] if it["kind"] == "platform" and it["design_id"]]
    assert sorted(it["status"] for it in platforms) == ["missing", "present"]
    # one item per designed component; the transform takes the design onto the truth
    assert len(by_id) == len(scan.design)
    T = RigidTransform.from_matrix(comp["transform"])
    up = scan.design.of_kind("upright")[0]
    truth_up = scan.truth[up.id]
    assert np.linalg.norm(T.apply(up.shape.axis)[0] - truth_up.shape.axis[0]) < 0.02
    assert comp["n_inliers"] == comp["n_design_uprights"] == len(scan.design.of_kind("upright"))
    assert not comp["mirrored"]
    rows = {r["kind"]: r for r in comp["summary"]}
    assert rows["platform"]["design"] == 2
    assert rows["platform"]["missing"] == 1
    # a removed component is never called present, and every present item has an as-built one
    assert all(it["as_built"] for it in comp["items"] if it["status"] in ("present", "deviates"))


@pytest.mark.slow
def test_a_design_of_another_scaffold_is_refused(site, tmp_path, capsys, run_cli, error_line):
    _, cloud_path, _ = site
    other = generate_scaffold(n_bays=1, n_lifts=3, bay_length=1.57, bay_width=1.09, rng=2)
    other = other.transformed(RigidTransform(translation=[40.0, 0.0, 0.0]))
    from dataclasses import replace

    other = replace(other, source="design")
    design = _design_file(other, tmp_path / "other.json")
    out = tmp_path / "out"
    code, _ = run_cli(["inspect", str(cloud_path), "--design", str(design), "--out", str(out)])
    assert code == 2
    line = error_line(capsys)
    assert "other.json" in line
    assert "does not fit" in line
    assert not out.exists()


@pytest.mark.slow
def test_a_design_in_millimetres_is_named_and_can_be_read_with_design_units(
    site, tmp_path, capsys, run_cli, error_line
):
    scan, cloud_path, _ = site
    mm = scan.design.scaled(1000.0)
    design = _design_file(mm, tmp_path / "mm.json")
    out = tmp_path / "out"
    code, _ = run_cli(["inspect", str(cloud_path), "--design", str(design), "--out", str(out)])
    assert code == 2
    line = error_line(capsys)
    assert "mm.json" in line
    assert "--design-units mm" in line
    assert not out.exists()
    argv = ["inspect", str(cloud_path), "--design", str(design), "--design-units", "mm"]
    code, _ = run_cli([*argv, "--no-rules", "--out", str(out)])
    assert code == 0
    doc = json.loads((out / "report.json").read_text())
    assert doc["compliance"]["n_inliers"] == len(scan.design.of_kind("upright"))


@pytest.mark.parametrize(
    ("extra", "words"),
    [
        (["--tolerance", "postion=0.05"], "postion"),
        (["--tolerance", "position"], "NAME=VALUE"),
        (["--tolerance", "position=abc"], "NAME=VALUE"),
    ],
)
def test_bad_tolerances_fail_before_the_scan_is_read(
    site, tmp_path, capsys, extra, words, run_cli, error_line
):
    _, cloud_path, design_path = site
    out = tmp_path / "out"
    argv = ["inspect", str(cloud_path), "--design", str(design_path), *extra, "--out", str(out)]
    code, _ = run_cli(argv)
    assert code == 2
    assert words in error_line(capsys)
    assert not out.exists()


def test_tolerance_without_design_is_refused(site, tmp_path, capsys, run_cli, error_line):
    _, cloud_path, _ = site
    argv = ["inspect", str(cloud_path), "--tolerance", "position=0.05", "--out", str(tmp_path)]
    assert run_cli(argv)[0] == 2
    assert "--design" in error_line(capsys)


def test_two_designs_of_different_scaffolds_are_refused(
    site, tmp_path, capsys, run_cli, error_line
):
    scan, cloud_path, design_path = site
    other = inject_defect(scan.design, "oversized_bay", rng=1, length=3.0)
    second = _design_file(other, tmp_path / "second.json")
    out = tmp_path / "out"
    argv = ["inspect", str(cloud_path), "--design", str(design_path), str(second)]
    code, _ = run_cli([*argv, "--out", str(out)])
    assert code == 2
    line = error_line(capsys)
    assert "different scaffolds" in line
    assert "second.json" in line
    assert not out.exists()


@pytest.mark.slow
def test_stations_decide_what_the_scan_could_see(tmp_path, run_cli):
    # the simulator writes where its stations stood beside the cloud; given them, the removed
    # guardrail (in sight) stays missing; given stations 50 m under the ground, whose beams
    # left no point on any ray to it, it is not in sight and not called missing
    scan = pipeline.simulate(
        n_bays=2, n_lifts=1, stair=False, defects=("missing_guardrail",),
        resolution_deg=0.15, yaw_deg=-20.0, offset=(835000.0, 817000.0, 12.0), rng=5,
    )  # fmt: skip
    cloud_path, _ = pipeline.write_synthetic(scan, tmp_path / "site.laz")
    design_path = _design_file(scan.design, tmp_path / "design.json")
    heads = np.loadtxt(pipeline.stations_path_for(cloud_path))
    np.testing.assert_allclose(heads, scan.truth.metadata["stations"], atol=1e-4)
    removed = scan.truth.metadata["defects"][0]["components"][0]
    for name, rows in (("true", heads), ("below", heads - [0, 0, 50])):
        path = tmp_path / f"{name}.txt"
        np.savetxt(path, rows)
        out = tmp_path / name
        argv = ["inspect", str(cloud_path), "--design", str(design_path), "--no-rules"]
        code, _ = run_cli([*argv, "--stations", str(path), "--out", str(out)])
        assert code == 0
        doc = json.loads((out / "report.json").read_text())
        jsonschema.validate(doc, report_schema())
        comp = doc["compliance"]
        assert comp["n_stations"] == len(heads)
        item = {it["design_id"]: it for it in comp["items"] if it["design_id"]}[removed]
        if name == "true":
            assert item["status"] == "missing"
            assert item["evidence"]["in_sight"] > 0.9
        else:
            assert item["status"] == "not_observed"
            assert item["evidence"]["in_sight"] < 0.3


@pytest.mark.parametrize(
    ("text", "with_design", "words"),
    [
        ("1 2\n", True, "line 1 is not three numbers"),
        (None, True, "no such file"),
        ("# no station\n", False, "holds no station"),  # stations need no design
    ],
)
def test_bad_stations_fail_before_the_scan_is_read(
    site, tmp_path, capsys, text, with_design, words, run_cli, error_line
):
    _, cloud_path, design_path = site
    path = tmp_path / "st.txt"
    if text is not None:
        path.write_text(text)
    out = tmp_path / "out"
    argv = ["inspect", str(cloud_path), "--stations", str(path), "--out", str(out)]
    if with_design:
        argv += ["--design", str(design_path)]
    assert run_cli(argv)[0] == 2
    line = error_line(capsys)
    assert "st.txt" in line
    assert words in line
    assert not out.exists()
