"""EvidenceParams: its defaults are check_compliance's, a field changes the outcome, bad values
are refused."""

from __future__ import annotations

import numpy as np
import pytest

from scaffscan.cloud import PointCloud
from scaffscan.compliance import EvidenceParams, Verdict, check_compliance
from scaffscan.errors import InvalidInputError
from scaffscan.model import Component, ScaffoldModel, Tube


def _scene() -> tuple[ScaffoldModel, ScaffoldModel, PointCloud]:
    """A ledger crossed by a transom at its middle (a node: shared pieces), a detected ledger
    beside it, nothing detected of the transom, and points on the detected ledger only."""
    design = ScaffoldModel(
        [
            Component("L1", "ledger", Tube([0, 0, 2], [2, 0, 2])),
            Component("T1", "transom", Tube([1, -0.5, 2], [1, 0.5, 2])),
            Component("L2", "ledger", Tube([0, 0.7, 2], [2, 0.7, 2])),
        ]
    )
    built = ScaffoldModel([Component("d1", "ledger", Tube([0, 0.7, 2], [2, 0.7, 2]))])
    x = np.linspace(0, 2, 400)
    pts = np.c_[x, np.full(400, 0.7 - 0.024), np.full(400, 2.0)]
    return design, built, PointCloud(pts)


def test_the_defaults_are_check_compliances() -> None:
    design, built, cloud = _scene()
    plain = check_compliance(design, built, cloud)
    given = check_compliance(design, built, cloud, params=EvidenceParams())
    assert len(plain.items) == 3
    for a, b in zip(plain.items, given.items, strict=True):
        assert (a.status, a.message, dict(a.evidence)) == (b.status, b.message, dict(b.evidence))


def test_a_changed_field_changes_the_outcome() -> None:
    design, built, cloud = _scene()
    before = check_compliance(design, built, cloud).by_design["L1"]
    assert before.evidence["shared_pieces"] > 0  # the node with the transom
    assert "lies against other components" not in before.message
    # every piece must be its own: the node's pieces leave too few
    strict = check_compliance(design, built, cloud, params=EvidenceParams(min_own=1.0))
    after = strict.by_design["L1"]
    assert after.status is Verdict.NOT_OBSERVED
    assert "lies against other components" in after.message
    # longer pieces: fewer of them
    coarse = check_compliance(design, built, cloud, params=EvidenceParams(piece=0.1))
    assert coarse.by_design["L1"].evidence["place_pieces"] < before.evidence["place_pieces"]


@pytest.mark.parametrize(
    "bad",
    [
        {"piece": 0.0},
        {"tie": -0.001},
        {"max_step": 2.5},
        {"around": True},
        {"behind_tilts_deg": ()},
    ],
)
def test_bad_values_are_refused(bad: dict[str, object]) -> None:
    with pytest.raises(InvalidInputError):
        EvidenceParams(**bad)


def test_params_must_be_evidence_params() -> None:
    design, built, cloud = _scene()
    with pytest.raises(InvalidInputError, match="EvidenceParams"):
        check_compliance(design, built, cloud, params={"tie": 0.01})
