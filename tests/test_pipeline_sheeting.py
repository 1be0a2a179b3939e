"""inspect on scans of sheeted scaffolds: the issue's tarp, and a scan that is all sheeting."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from scaffscan.io import read_report, write_report
from scaffscan.model import ComponentKind, Report, Tube
from scaffscan.pipeline import inspect
from scaffscan.synth import Sheeting, build_site, default_stations, generate_scaffold, scan_tls


def _scan(n_bays: int, sheets: list[Sheeting], seed: int, res: float) -> tuple[Report, object]:
    model = generate_scaffold(n_bays=n_bays, n_lifts=2, rng=seed)
    site = build_site(model, rng=seed, sheeting=sheets)
    heads = default_stations(site, lift_station=False)  # from the ground, in front only
    cloud = scan_tls(site, stations=heads, angular_resolution_deg=res, rng=seed)
    return inspect(cloud, rng=0), site


@pytest.mark.slow
def test_a_tarp_over_two_middle_bays_leaves_every_bay_in_the_report(tmp_path: Path) -> None:
    # the case: 4 working bays and the stair bay, a tarp over B2 and B3 from upright
    # line to upright line, scanned from the ground in front only
    model = generate_scaffold(n_bays=4, n_lifts=2, rng=3)
    x0 = float(model.bay("B2").corners[:, 0].min())
    x1 = float(model.bay("B3").corners[:, 0].max())
    report, site = _scan(4, [Sheeting(x=(x0, x1))], 3, 0.12)
    truth = site.model  # type: ignore[attr-defined]
    got = sorted(
        (float(b.corners[:, 0].min()), float(b.corners[:, 0].max())) for b in report.model.bays
    )
    want = sorted((float(b.corners[:, 0].min()), float(b.corners[:, 0].max())) for b in truth.bays)
    assert len(got) == len(want)
    assert np.abs(np.array(got) - np.array(want)).max() < 0.1
    status = {b["bay"]: b["status"] for b in report.extra["status"]["bays"]}
    for bay in report.model.bays:
        mid = float(bay.centre[0])
        if x0 + 0.2 < mid < x1 - 0.2:
            assert status[bay.id] == "not_observed"
    assert not [f for f in report.findings if f.severity.value == "critical"]
    longest = max(c.shape.length for c in truth.of_kind("ledger", "guardrail", "transom"))
    assert all(
        c.shape.length <= longest + 0.05
        for c in report.model.of_kind("ledger", "guardrail", "transom")
        if isinstance(c.shape, Tube)
    )
    [sheet] = report.model.of_kind(ComponentKind.SHEETING)
    k = sheet.shape.corners  # type: ignore[union-attr]
    assert abs(float(k[:, 0].min()) - x0) < 0.1
    assert abs(float(k[:, 0].max()) - x1) < 0.1
    assert any("not observed" in n and "SH1" in n for n in report.extra["notes"])
    write_report(report, tmp_path / "report.json")  # valid against the schema
    back = read_report(tmp_path / "report.json")
    assert [c.id for c in back.model.of_kind("sheeting")] == ["SH1"]


@pytest.mark.slow
def test_a_scan_that_is_all_sheeting_is_never_an_empty_safe(tmp_path: Path) -> None:
    model = generate_scaffold(n_bays=3, n_lifts=2, rng=7)
    xs = [float(x) for b in model.bays for x in b.corners[:, 0]]
    ys = [float(y) for b in model.bays for y in b.corners[:, 1]]
    sheets = [
        Sheeting(x=(min(xs) - 0.3, max(xs) + 0.3)),
        Sheeting(x=(0.0, max(ys) + 0.3), face="start"),
        Sheeting(x=(0.0, max(ys) + 0.3), face="end"),
    ]
    report, site = _scan(3, sheets, 7, 0.15)
    status = report.extra["status"]
    assert status["summary"]["safe"] == 0
    # every bay is placed behind the sheets, at its place, and none is judged
    truth = site.model  # type: ignore[attr-defined]
    assert len(report.model.bays) == len(truth.bays)
    for tb in truth.bays:
        d = [np.abs(b.centre[:2] - tb.centre[:2]) for b in report.model.bays]
        assert any(x <= 0.25 * tb.length and y <= 0.2 for x, y in d)
    assert status["summary"]["not_observed"] == len(truth.bays)
    assert any("placed behind" in n for n in report.extra["notes"])
    assert status["judged"]["hidden_by"]
    assert report.model.of_kind(ComponentKind.SHEETING)
    assert any("sheeting" in n for n in report.extra["notes"])
    write_report(report, tmp_path / "report.json")
