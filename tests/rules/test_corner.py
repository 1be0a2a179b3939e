"""A run's end that opens onto another run's bay at a corner is not an open end."""

from dataclasses import replace

import numpy as np

from scaffscan.model import Bay
from scaffscan.rules import check_rules, load_rules
from scaffscan.synth import generate_scaffold

from .conftest import without_first_end


def _open_end_findings(assessment, bay="B1"):
    return [
        f
        for f in assessment.findings
        if f.bay == bay and f.defect in ("missing_guardrail", "missing_toe_board")
    ]


def test_an_end_without_protection_is_open():
    model = without_first_end(generate_scaffold(n_bays=2, n_lifts=1, stair=False))
    assert _open_end_findings(check_rules(model, load_rules("en")))


def test_an_end_along_another_runs_bay_is_closed():
    model = without_first_end(generate_scaffold(n_bays=2, n_lifts=1, stair=False))
    b1 = next(b for b in model.bays if b.id == "B1")
    x0 = float(b1.corners[:, 0].min())
    y0, y1 = float(b1.corners[:, 1].min()), float(b1.corners[:, 1].max())
    # a bay of a run square to this one, its inner side along this run's first end and past it
    corners = np.array(
        [
            [x0, y0 - 0.4, 0.0],
            [x0 - 0.73, y0 - 0.4, 0.0],
            [x0 - 0.73, y1 + 1.2, 0.0],
            [x0, y1 + 1.2, 0.0],
        ]
    )
    other = Bay("X1", corners)
    closed = check_rules(model, load_rules("en"), neighbours=[other])
    assert _open_end_findings(closed) == []
    # the far end is still judged open where its protection is taken away too
    far = replace(
        model,
        components=tuple(
            c
            for c in model.components
            if not (c.attrs.get("side") == "end" and c.attrs.get("column") == 3)
        ),
    )
    assert _open_end_findings(check_rules(far, load_rules("en"), neighbours=[other]), "B2")
