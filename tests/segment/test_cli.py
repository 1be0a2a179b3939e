"""`scaffscan segment` and `scaffscan train-segmenter`: every input point written back in order
with its class, bad input refused in one line with exit code 2 and nothing written."""

import contextlib
import io
import json

import numpy as np
import pytest

from scaffscan.cli import main
from scaffscan.cloud import PointCloud
from scaffscan.io import read_cloud, write_cloud
from scaffscan.pipeline import classification_codes


def _run(argv):
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = main(list(argv))
    return code, buf.getvalue()


def _one_error_line(capsys):
    err = [ln for ln in capsys.readouterr().err.strip().splitlines() if ln.strip()]
    assert len(err) == 1, err
    assert err[0].startswith("scaffscan: error: ")
    return err[0]


@pytest.fixture(scope="module")
def small_scan(tmp_path_factory):
    """A 2-bay, 1-lift TLS scan at 0.4 degrees (seed 31), as LAS with its truth labels."""
    from scaffscan.pipeline import simulate

    scan = simulate(n_bays=2, n_lifts=1, resolution_deg=0.4, rng=31)
    path = tmp_path_factory.mktemp("scan") / "scan.las"
    write_cloud(PointCloud(scan.cloud.xyz, {"label": scan.cloud["label"]}), path)
    return path


@pytest.mark.slow
def test_segment_round_trip(small_scan, tmp_path):
    out = tmp_path / "labelled.las"
    code, text = _run(["segment", str(small_scan), "--out", str(out), "--json"])
    assert code == 0
    summary = json.loads(text)
    scan, labelled = read_cloud(small_scan), read_cloud(out)
    assert summary["n_points"] == len(scan) == len(labelled)
    assert np.abs(labelled.xyz - scan.xyz).max() < 1e-3  # same points, same order
    sem = np.asarray(labelled["semantic"])
    assert sem.dtype == np.uint8
    assert np.array_equal(np.asarray(labelled["classification"]), classification_codes(sem))
    assert np.array_equal(np.asarray(labelled["label"]), np.asarray(scan["label"]))
    assert sum(summary["counts"].values()) == len(scan)
    agree = (sem == np.asarray(scan["label"])).mean()
    assert agree > 0.9


def test_codes_of_the_classification_field():
    codes = classification_codes(np.arange(7, dtype=np.uint8))
    assert codes.tolist() == [1, 65, 66, 67, 68, 69, 70]


@pytest.mark.parametrize(
    "case", ["missing scan", "not a cloud", "out is a folder", "no such folder", "bad suffix"]
)
def test_bad_input_is_one_line_and_writes_nothing(case, tmp_path, capsys):
    scan = tmp_path / "scan.las"
    write_cloud(PointCloud(np.random.default_rng(0).uniform(0, 1, (50, 3))), scan)
    out = tmp_path / "labelled.las"
    if case == "missing scan":
        scan = tmp_path / "none.las"
    elif case == "not a cloud":
        scan = tmp_path / "junk.las"
        scan.write_bytes(b"not a las file at all" * 10)
    elif case == "out is a folder":
        out = tmp_path / "folder"
        out.mkdir()
    elif case == "no such folder":
        out = tmp_path / "absent" / "labelled.las"
    else:
        out = tmp_path / "labelled.txt"
    before = sorted(p.name for p in tmp_path.iterdir())
    code, _ = _run(["segment", str(scan), "--out", str(out)])
    assert code == 2
    line = _one_error_line(capsys)
    assert "Traceback" not in line
    assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_damaged_weights_are_refused(tmp_path, capsys):
    scan = tmp_path / "scan.las"
    write_cloud(PointCloud(np.random.default_rng(0).uniform(0, 1, (50, 3))), scan)
    weights = tmp_path / "w.segmenter"
    weights.write_bytes(b"{}\n")
    code, _ = _run(["segment", str(scan), "--out", str(tmp_path / "o.las"), "--weights",
                    str(weights)])  # fmt: skip
    assert code == 2
    assert "not a scaffscan segmenter" in _one_error_line(capsys)
    assert not (tmp_path / "o.las").exists()


def test_train_segmenter_checks_its_output_before_training(tmp_path, capsys):
    code, _ = _run(["train-segmenter", "--seed", "0", "--out", str(tmp_path)])
    assert code == 2
    assert "is a folder" in _one_error_line(capsys)
