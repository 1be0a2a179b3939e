"""An L-shaped scaffold round a corner: the part not modelled is reported, never called safe."""

import pytest

from scaffscan.errors import InvalidInputError
from scaffscan.io import read_report, write_report
from scaffscan.pipeline import inspect, simulate
from scaffscan.report import verdict


def _report(plan, seed):
    s = simulate(
        n_bays=2, side_bays=2, n_lifts=1, plan=plan, clutter=False, resolution_deg=0.3, rng=seed
    )
    return s, inspect(s.cloud, stations=s.truth.metadata["stations"])


@pytest.mark.slow
def test_l_plan_unmodelled_run_is_reported(tmp_path):
    scan, report = _report("L", 1)
    assert len(scan.truth.bays) == 4
    notes = [n for n in report.extra["notes"] if "outside every bay" in n]
    assert len(notes) == 1
    assert "not modelled" in notes[0]
    assert report.extra["status"]["judged"]["unmodelled_uprights"] >= 2
    assert verdict(report).verdict != "safe"
    write_report(report, tmp_path / "report.json")  # the schema takes the new record
    back = read_report(tmp_path / "report.json")
    assert back.extra["status"]["judged"]["unmodelled_uprights"] >= 2


@pytest.mark.slow
def test_straight_run_has_no_such_note():
    _, report = _report("straight", 5)
    assert not [n for n in report.extra["notes"] if "outside every bay" in n]
    assert "unmodelled_uprights" not in report.extra["status"]["judged"]


@pytest.mark.parametrize(
    ("opts", "match"),
    [
        ({"plan": "U"}, "plan must be"),
        ({"plan": "L", "scanner": "slam"}, "tls"),
        ({"plan": "L", "scan_plan": "front"}, "scan_plan"),
        ({"plan": "L", "bay_length": [2.07, 2.57]}, "one bay_length"),
    ],
)
def test_bad_plan_options_raise(opts, match):
    with pytest.raises(InvalidInputError, match=match):
        simulate(n_bays=2, **opts)
