"""The command line, end to end, as a user runs it."""

import json
import subprocess
import sys

import jsonschema
import numpy as np
import pytest

from scaffscan.cli import main
from scaffscan.io import read_cloud, read_report
from scaffscan.model import SemanticClass, report_schema


def _one_error_line(capsys):
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert err[0].startswith("scaffscan: error: ")
    assert "Traceback" not in err[0]
    return err[0]


@pytest.fixture(scope="module")
def small_site(tmp_path_factory):
    out = tmp_path_factory.mktemp("synth") / "site.las"
    code = main(
        [
            "synth",
            "--bays", "2",
            "--lifts", "1",
            "--defect", "missing_platform",
            "--resolution", "0.25",
            "--site-grid",
            "--yaw", "30",
            "--seed", "3",
            "--out", str(out),
        ]
    )  # fmt: skip
    assert code == 0
    return out


def test_synth_writes_cloud_and_truth_in_the_report_schema(small_site):
    truth_path = small_site.with_name("site.truth.json")
    doc = json.loads(truth_path.read_text())
    jsonschema.validate(doc, report_schema())
    assert doc["source"] == "truth"
    assert doc["input"]["n_points"] == len(read_cloud(small_site))
    report = read_report(truth_path)
    assert [d["defect"] for d in report.model.metadata["defects"]] == ["missing_platform"]
    cloud = read_cloud(small_site)
    assert {"label", "component", "station"} <= set(cloud.field_names)
    # the cloud sits at site-grid coordinates and the truth with it
    assert cloud.xyz[:, 0].mean() > 830000
    ups = report.model.of_kind("upright")
    assert all(abs(u.shape.start[0] - 835000) < 100 for u in ups)
    # every scaffold point carries a component index that exists in the truth
    comp = cloud["component"]
    assert comp.max() < len(report.model)
    hit = comp >= 0
    kinds = [report.model.components[i].semantic for i in comp[hit]]
    assert np.array_equal(np.array(kinds, dtype=np.uint8), cloud["label"][hit])
    assert (cloud["label"][~hit] == SemanticClass.BACKGROUND).all()


def test_info_json(small_site, capsys):
    assert main(["info", str(small_site), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["n_points"] == len(read_cloud(small_site))
    assert len(info["bounds"]) == 2
    assert {"label", "component", "intensity"} <= set(info["fields"])
    assert 0 < info["density"]["median_spacing"] < 0.5


def test_info_table(small_site, capsys):
    assert main(["info", str(small_site)]) == 0
    out = capsys.readouterr().out
    assert "points" in out
    assert "fields" in out


@pytest.mark.parametrize(
    ("make", "needle"),
    [
        (lambda p: p / "missing.las", "missing.las"),
        (lambda p: p, None),
        (lambda p: (p / "scan.foo").write_text("1 2 3\n") and p / "scan.foo", "scan.foo"),
        (lambda p: (p / "bad.xyz").write_text("1 2 3\n4 five 6\n") and p / "bad.xyz", "bad.xyz"),
        (lambda p: (p / "nan.xyz").write_text("1 2 3\nnan 2 3\n") and p / "nan.xyz", "nan.xyz"),
    ],
    ids=["missing", "directory", "unknown-suffix", "malformed-row", "nan"],
)
def test_info_bad_input_is_one_line_and_exit_2(tmp_path, capsys, make, needle):
    path = make(tmp_path)
    assert main(["info", str(path)]) == 2
    line = _one_error_line(capsys)
    assert (needle or str(path)) in line


def test_synth_bad_defect_writes_nothing(tmp_path, capsys):
    out = tmp_path / "x.las"
    code = main(["synth", "--defect", "missing_scaffold", "--out", str(out)])
    assert code == 2
    assert "missing_scaffold" in _one_error_line(capsys)
    assert list(tmp_path.iterdir()) == []


def test_synth_unknown_suffix_writes_nothing(tmp_path, capsys):
    out = tmp_path / "x.dwg"
    code = main(["synth", "--bays", "1", "--lifts", "1", "--resolution", "0.5", "--out", str(out)])
    assert code == 2
    assert "x.dwg" in _one_error_line(capsys)
    assert list(tmp_path.iterdir()) == []


def test_synth_l_plan_writes_both_runs(tmp_path, capsys):
    out = tmp_path / "l.ply"
    argv = ["synth", "--plan", "L", "--bays", "1", "--side-bays", "1", "--lifts", "1"]
    code = main([*argv, "--resolution", "0.6", "--no-clutter", "--out", str(out)])
    assert code == 0
    truth = read_report(tmp_path / "l.truth.json").model
    assert len(truth.bays) == 2
    assert {c.attrs.get("run") for c in truth.components} == {1, 2}


def test_synth_closed_plan_writes_four_runs(tmp_path, capsys):
    out = tmp_path / "o.ply"
    argv = ["synth", "--plan", "O", "--bays", "1", "--side-bays", "1", "--lifts", "1"]
    code = main([*argv, "--resolution", "0.6", "--no-clutter", "--out", str(out)])
    assert code == 0
    truth = read_report(tmp_path / "o.truth.json").model
    assert len(truth.bays) == 4
    assert {c.attrs.get("run") for c in truth.components} == {1, 2, 3, 4}


def test_synth_l_plan_with_slam_writes_nothing(tmp_path, capsys):
    out = tmp_path / "l.las"
    code = main(["synth", "--plan", "L", "--scanner", "slam", "--out", str(out)])
    assert code == 2
    assert "tls" in _one_error_line(capsys)
    assert list(tmp_path.iterdir()) == []


def test_console_script_runs_without_traceback(tmp_path):
    bad = tmp_path / "empty.ply"
    bad.write_bytes(b"")
    proc = subprocess.run(
        [sys.executable, "-m", "scaffscan", "info", str(bad)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert "empty.ply" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1


def test_help_everywhere(capsys):
    for argv in (["--help"], ["demo", "--help"], ["info", "--help"], ["synth", "--help"]):
        with pytest.raises(SystemExit) as exc:
            main(argv)
        assert exc.value.code == 0
    assert "synth" in capsys.readouterr().out


def _truncated_las(p):
    good = p / "good.las"
    assert main(["synth", "--bays", "1", "--lifts", "1", "--resolution", "0.5",
                 "--no-clutter", "--seed", "1", "--out", str(good)]) == 0  # fmt: skip
    data = good.read_bytes()
    bad = p / "cut.las"
    bad.write_bytes(data[: len(data) // 2])
    return bad


def _lying_ply(p):
    bad = p / "lie.ply"
    header = b"ply\nformat binary_little_endian 1.0\nelement vertex 100000000000\n"
    header += b"property double x\nproperty double y\nproperty double z\nend_header\n"
    bad.write_bytes(header + b"\0" * 48)
    return bad


def _truncated_pcd(p):
    bad = p / "cut.pcd"
    header = (
        "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1000\n"
        "HEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 1000\nDATA binary\n"
    )
    bad.write_bytes(header.encode() + np.zeros(100 * 3, np.float32).tobytes())
    return bad


def _empty_cloud(p):
    bad = p / "none.xyz"
    bad.write_text("x y z\n")
    return bad


def _inf_ply(p):
    bad = p / "inf.ply"
    bad.write_text(
        "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
        "property float z\nend_header\n0 0 0\n1 inf 2\n"
    )
    return bad


@pytest.mark.parametrize(
    "make",
    [_truncated_las, _lying_ply, _truncated_pcd, _empty_cloud, _inf_ply],
    ids=["truncated-las", "lying-ply-header", "truncated-pcd", "empty-cloud", "inf"],
)
def test_damaged_files_are_one_line_and_exit_2(tmp_path, capsys, make):
    bad = make(tmp_path)
    capsys.readouterr()
    assert main(["info", str(bad)]) == 2
    assert bad.name in _one_error_line(capsys)
