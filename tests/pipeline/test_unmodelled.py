"""A sparse scan whose bay grid misses an upright: the part not modelled makes no false
critical finding next to it (rails, toe-boards, braces, member lengths), and the verdict
is never safe."""

import pytest

from scaffscan import pipeline
from scaffscan.report import verdict

_FALSE = ("missing_guardrail", "missing_toe_board", "missing_brace", "oversized_bay")


@pytest.mark.slow  # a simulated scan inspected: seconds
@pytest.mark.parametrize(
    ("seed", "step_deg", "defects"), [(8, 0.3, ()), (7, 0.2, ("missing_toe_board",))]
)
def test_a_sparse_scan_with_an_upright_outside_every_bay_has_no_false_critical(
    seed, step_deg, defects
):
    scan = pipeline.simulate(
        n_bays=2, n_lifts=1, resolution_deg=step_deg, defects=list(defects), rng=seed
    )
    report = pipeline.inspect(scan.cloud)
    unmodelled = report.extra["status"]["judged"].get("unmodelled_uprights", 0)
    assert unmodelled  # these scans leave uprights outside every bay (the case under test)
    false = [f for f in report.findings if f.defect in _FALSE and f.defect not in defects]
    assert not false, [f.message for f in false]
    assert verdict(report).verdict != "safe"
