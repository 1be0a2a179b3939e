"""An L-shaped scaffold round a corner: both runs modelled, each in its own frame, the corner
counted once and not reported open."""

import numpy as np
import pytest

from scaffscan.errors import InvalidInputError
from scaffscan.evaluate import evaluate, points_per_component
from scaffscan.io import read_report, write_report
from scaffscan.pipeline import inspect, simulate


def _report(plan, seed):
    s = simulate(
        n_bays=2, side_bays=2, n_lifts=1, plan=plan, clutter=False, resolution_deg=0.3, rng=seed
    )
    return s, inspect(s.cloud, stations=s.truth.metadata["stations"])


CORNER_REACH = 1.0
"""Open-side findings this close to the corner standard in plan are at the corner, metres."""


@pytest.mark.slow
def test_l_plan_is_modelled_run_by_run(tmp_path):
    scan, report = _report("L", 1)
    truth = scan.truth
    assert len(truth.bays) == 4
    # every bay of both runs, each within 5 cm of its true place
    centres = np.array([b.centre[:2] for b in report.model.bays])
    for b in truth.bays:
        assert np.linalg.norm(centres - b.centre[:2], axis=1).min() < 0.05, b.id
    runs = report.model.metadata["runs"]
    assert sorted(len(v) for v in runs.values()) == [2, 2]
    assert {c.attrs.get("run") for c in report.model.components} == {1, 2}
    ev = evaluate(report.model, truth, truth_points=points_per_component(scan.cloud, truth))
    assert ev.scores["tube"].f1 >= 0.95
    assert ev.role_accuracy >= 0.95
    assert ev.scores["platform"].f1 >= 0.95
    # the corner standard once, no open end reported where the runs meet
    ups = [
        {u for b in truth.bays if b.id in ids for u in b.uprights}
        for ids in truth.metadata["runs"].values()
    ]
    corner = truth[next(iter(set.intersection(*ups)))].centre[:2]
    near = [
        c for c in report.model.of_kind("upright") if np.linalg.norm(c.centre[:2] - corner) < 0.1
    ]
    assert len(near) == 1
    at_corner = [
        f
        for f in report.findings
        if f.defect in ("missing_guardrail", "missing_toe_board")
        and np.linalg.norm(f.location[:2] - corner) < CORNER_REACH
    ]
    assert at_corner == []
    assert not [n for n in report.extra["notes"] if "outside every bay" in n]
    write_report(report, tmp_path / "report.json")  # the schema takes the runs
    back = read_report(tmp_path / "report.json")
    assert back.model.metadata["runs"] == runs


@pytest.mark.slow
def test_straight_run_has_no_such_note():
    _, report = _report("straight", 5)
    assert not [n for n in report.extra["notes"] if "outside every bay" in n]
    assert "unmodelled_uprights" not in report.extra["status"]["judged"]
    assert "bay_gaps" not in report.extra["status"]["judged"]
    assert not [n for n in report.extra["notes"] if "no bay was modelled between" in n]


@pytest.mark.slow
def test_a_straight_run_seen_at_a_coarse_step_keeps_every_bay():
    # 2 bays and a stair bay at 0.25 degrees, two stations 8 m out and one on the lift whose
    # view along the run a person on the deck blocks: the standards at 2.07 m hold about 110
    # and 150 points each (a narrow arc) and were missed, the first two bays one long bay with
    # a note of 2 uprights outside it; fitted from the stations' side, every bay is there
    scan = simulate(n_bays=2, n_lifts=1, plan="straight", clutter=True, resolution_deg=0.25, rng=5)
    report = inspect(scan.cloud, stations=scan.truth.metadata["stations"])
    centres = np.array([b.centre[:2] for b in report.model.bays])
    assert len(centres) == len(scan.truth.bays) == 3
    for b in scan.truth.bays:
        assert np.linalg.norm(centres - b.centre[:2], axis=1).min() < 0.05, b.id
    assert not [n for n in report.extra["notes"] if "outside every bay" in n]
    assert len(report.model.of_kind("upright")) == 8
    # the first end's rails hold 15 and 19 points, too few to resolve, but points stand along
    # 79 % of the end at mid-rail height: not observed, not missing (no defect was injected)
    assert not [f for f in report.findings if f.defect.startswith("missing")]


@pytest.mark.slow
def test_a_free_tower_beside_a_run_is_a_run_of_its_own():
    # a one-bay tower 1.5 m past the run's end and 1 m farther out, railed on all four sides:
    # its own run, its one lift (its inner rails are rails, not two more lifts), no open side
    scan = simulate(n_bays=2, n_lifts=1, plan="T", clutter=False, resolution_deg=0.3, rng=3)
    truth = scan.truth
    report = inspect(scan.cloud, stations=truth.metadata["stations"])
    runs = report.model.metadata["runs"]
    assert sorted(len(v) for v in runs.values()) == [1, 2]
    (tower_id,) = next(v for v in runs.values() if len(v) == 1)
    tower = report.model.bays[[b.id for b in report.model.bays].index(tower_id)]
    (true_tower,) = [b for b in truth.bays if b.id in truth.metadata["runs"]["2"]]
    assert np.linalg.norm(tower.centre[:2] - true_tower.centre[:2]) < 0.05
    assert [lf.lift for lf in tower.lifts] == [1]
    assert tower.lifts[0].platform is not None
    assert not [f for f in report.findings if f.defect.startswith("missing")]
    assert not [n for n in report.extra["notes"] if "outside every bay" in n]


@pytest.mark.slow
def test_runs_at_45_degrees_round_an_obtuse_corner_are_each_modelled():
    # the building's second face at 45 degrees to the levelled frame was left by the wall mask
    # and read as two sheets (the second run's bays placed behind them, not observed); a face
    # standing 2.5 m above the scaffold is the building's, and both runs come out whole
    scan = simulate(
        n_bays=3, side_bays=2, side_angle_deg=45.0, n_lifts=1, plan="A", clutter=True,
        resolution_deg=0.25, rng=41,
    )  # fmt: skip
    truth = scan.truth
    report = inspect(scan.cloud, stations=truth.metadata["stations"])
    assert not report.model.of_kind("sheeting")
    assert sorted(len(v) for v in report.model.metadata["runs"].values()) == [2, 3]
    centres = np.array([b.centre[:2] for b in report.model.bays])
    assert len(centres) == len(truth.bays)
    for b in truth.bays:
        assert np.linalg.norm(centres - b.centre[:2], axis=1).min() < 0.05, b.id
    assert not [f for f in report.findings if f.defect.startswith("missing")]
    ev = evaluate(report.model, truth, truth_points=points_per_component(scan.cloud, truth))
    assert ev.scores["tube"].f1 >= 0.98


@pytest.mark.parametrize(
    ("opts", "match"),
    [
        ({"plan": "ring"}, "plan must be"),
        ({"plan": "L", "scanner": "slam"}, "tls"),
        ({"plan": "L", "scan_plan": "front"}, "scan_plan"),
        ({"plan": "L", "bay_length": [2.07, 2.57]}, "one bay_length"),
    ],
)
def test_bad_plan_options_raise(opts, match):
    with pytest.raises(InvalidInputError, match=match):
        simulate(n_bays=2, **opts)
