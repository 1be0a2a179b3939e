"""Stair flights on simulated scans: exact step counts, with and without step defects."""

from __future__ import annotations

import numpy as np
import pytest

from scaffscan.detect import detect_platforms, detect_stairs, fill_stairs
from scaffscan.model import ComponentKind, ScaffoldModel, Stair
from scaffscan.synth import build_site, generate_scaffold, inject_defect, scan_tls


def _check(model: ScaffoldModel, seed: int) -> None:
    site = build_site(model, rng=seed)
    cloud = scan_tls(site, angular_resolution_deg=0.12, rng=seed)
    platforms = detect_platforms(cloud, bays=model.bays)
    found = detect_stairs(cloud, bays=model.bays, platforms=platforms)
    truth = {(s.bay, s.lift): s for s in model.of_kind(ComponentKind.STAIR)}
    assert {(s.bay, s.lift) for s in found} == set(truth)
    for s in found:
        t = truth[s.bay, s.lift]
        assert isinstance(s.shape, Stair)
        assert isinstance(t.shape, Stair)
        assert s.shape.n_steps == t.shape.n_steps
        assert s.shape.rise == pytest.approx(t.shape.rise, abs=0.005)
        assert s.shape.going == pytest.approx(t.shape.going, abs=0.02)
        assert float(s.shape.direction @ t.shape.direction) > 0.99
        assert np.abs(s.shape.corners - t.shape.corners).max() < 0.15
        assert s.attrs["n_treads_seen"] >= 3
    bays = fill_stairs(model.bays, found)
    first = {s.bay: s.id for s in sorted(found, key=lambda s: s.lift or 0, reverse=True)}
    for b in bays:
        assert b.stair == first.get(b.id)


@pytest.mark.parametrize(
    ("seed", "n_bays", "n_lifts", "defect"),
    [(1, 2, 2, None), (2, 2, 3, "extra_stair_step"), (3, 2, 1, "missing_stair_step")],
)
def test_flights_with_exact_step_count(
    seed: int, n_bays: int, n_lifts: int, defect: str | None
) -> None:
    model = generate_scaffold(n_bays=n_bays, n_lifts=n_lifts, stair=True, rng=seed)
    if defect is not None:
        before = {s.id: s.shape.n_steps for s in model.of_kind("stair")}  # type: ignore[union-attr]
        model = inject_defect(model, defect, rng=seed)
        after = {s.id: s.shape.n_steps for s in model.of_kind("stair")}  # type: ignore[union-attr]
        assert before != after
    _check(model, seed)


def test_no_stair_bay_no_stairs() -> None:
    model = generate_scaffold(n_bays=2, n_lifts=1, stair=False, rng=0)
    cloud = scan_tls(build_site(model, rng=0), angular_resolution_deg=0.3, rng=0)
    platforms = detect_platforms(cloud, bays=model.bays)
    assert detect_stairs(cloud, bays=model.bays, platforms=platforms) == []
