"""An L-shaped scaffold round a corner: the part not modelled is reported, never called safe."""

import pytest

from scaffscan.pipeline import inspect, simulate
from scaffscan.report import verdict

pytestmark = pytest.mark.slow


def _report(plan, seed):
    s = simulate(
        n_bays=2, side_bays=2, n_lifts=1, plan=plan, clutter=False, resolution_deg=0.3, rng=seed
    )
    return s, inspect(s.cloud, stations=s.truth.metadata["stations"])


def test_l_plan_unmodelled_run_is_reported():
    scan, report = _report("L", 1)
    assert len(scan.truth.bays) == 4
    notes = [n for n in report.extra["notes"] if "outside every bay" in n]
    assert len(notes) == 1
    assert "not modelled" in notes[0]
    assert report.extra["status"]["judged"]["unmodelled_uprights"] >= 2
    assert verdict(report).verdict != "safe"


def test_straight_run_has_no_such_note():
    _, report = _report("straight", 5)
    assert not [n for n in report.extra["notes"] if "outside every bay" in n]
    assert "unmodelled_uprights" not in report.extra["status"]["judged"]
