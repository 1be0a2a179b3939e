import numpy as np
import pytest

from scaffscan.detect import CoverageParams, observe_bays
from scaffscan.synth import build_site, generate_scaffold, inject_defect, scan_tls


@pytest.fixture(scope="module")
def scanned():
    model = generate_scaffold(n_bays=3, n_lifts=2, stair=False, rng=5)
    model = inject_defect(model, "missing_platform", rng=5, bay="B2", lift=1)
    site = build_site(model, clutter=False, people=False, rng=5)
    cloud = scan_tls(site, angular_resolution_deg=0.12, rng=5)
    return site.model, cloud


@pytest.mark.slow
def test_a_missing_deck_has_no_deck_coverage_but_its_frame_is_seen(scanned):
    model, cloud = scanned
    bays = {b.id: b for b in observe_bays(cloud, model.bays)}
    missing = bays["B2"].lifts[0].coverage
    present = bays["B1"].lifts[0].coverage
    assert missing["deck"] < 0.05
    # a lower deck is seen from below, between its ledgers and transoms; the top one from above
    assert present["deck"] > 0.15
    assert bays["B1"].lifts[1].coverage["deck"] > 0.6
    assert missing["frame"] > 0.5  # the ledgers and transoms around it were seen
    assert present["guardrail"] > 0.8
    assert present["toe_board"] > 0.8


def test_a_place_no_point_reaches_is_not_covered(scanned):
    model, cloud = scanned
    hidden = model.bays[2]
    lo, hi = hidden.corners[:, :2].min(axis=0) - 0.5, hidden.corners[:, :2].max(axis=0) + 0.5
    inside = ((cloud.xyz[:, :2] >= lo) & (cloud.xyz[:, :2] <= hi)).all(axis=1)
    blind = cloud.select(~(inside & (cloud.xyz[:, 2] > 3.0)))
    cov = observe_bays(blind, [hidden])[0].lifts[1].coverage
    assert max(cov.values()) == 0.0
    assert np.isfinite(list(cov.values())).all()


def test_coverage_params_are_used(scanned):
    model, cloud = scanned
    base = observe_bays(cloud, model.bays)[0].lifts[0].coverage
    same = observe_bays(cloud, model.bays, params=CoverageParams())[0].lifts[0].coverage
    assert same == base
    assert base["guardrail"] > 0.8
    # no point lies exactly on the outer edge's line: the rail zones hold nothing
    thin = CoverageParams(rail_half_width=0.0)
    cov = observe_bays(cloud, model.bays, params=thin)[0].lifts[0].coverage
    assert cov["guardrail"] == cov["top_rail"] == cov["toe_board"] == 0.0
    assert cov["frame"] == base["frame"]
    assert CoverageParams(mid_rail_band=(0.3, 0.7)).guardrail_band == (0.3, 1.2)
