"""Stair flights on simulated scans: exact step counts, with and without step defects."""

from __future__ import annotations

import numpy as np
import pytest

from scaffscan.cloud import PointCloud
from scaffscan.detect import StairParams, detect_platforms, detect_stairs, fill_stairs
from scaffscan.model import Component, ComponentKind, ScaffoldModel, Stair
from scaffscan.pipeline import inspect
from scaffscan.synth import build_site, generate_scaffold, inject_defect, scan_slam, scan_tls


def _check(model: ScaffoldModel, seed: int) -> None:
    site = build_site(model, rng=seed)
    cloud = scan_tls(site, angular_resolution_deg=0.12, rng=seed)
    found = detect_stairs(cloud, bays=model.bays)
    _compare(model, found, going_tol=0.01, corner_tol=0.06)
    bays = fill_stairs(model.bays, found)
    first = {s.bay: s.id for s in sorted(found, key=lambda s: s.lift or 0, reverse=True)}
    for b in bays:
        assert b.stair == first.get(b.id)


def _compare(
    model: ScaffoldModel, found: list[Component], *, going_tol: float, corner_tol: float
) -> None:
    truth = {(s.bay, s.lift): s for s in model.of_kind(ComponentKind.STAIR)}
    assert truth
    assert {(s.bay, s.lift) for s in found} == set(truth)
    for s in found:
        t = truth[s.bay, s.lift]
        assert isinstance(s.shape, Stair)
        assert isinstance(t.shape, Stair)
        assert s.shape.n_steps == t.shape.n_steps
        assert s.shape.rise == pytest.approx(t.shape.rise, abs=0.005)
        assert s.shape.going == pytest.approx(t.shape.going, abs=going_tol)
        assert float(s.shape.direction @ t.shape.direction) > 0.99
        assert np.abs(s.shape.corners - t.shape.corners).max() < corner_tol
        assert s.attrs["n_treads_seen"] >= 3


@pytest.mark.parametrize(
    ("seed", "n_bays", "n_lifts", "defect"),
    [
        pytest.param(1, 2, 2, None, marks=pytest.mark.slow),
        pytest.param(2, 2, 3, "extra_stair_step", marks=pytest.mark.slow),
        (3, 2, 1, "missing_stair_step"),  # one lift: the fast tier's stair scan
    ],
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


def test_flights_on_a_noisy_scan_with_rails_across_the_treads() -> None:
    """15 mm range noise on a TLS scan: the upper flight's lowest treads are seen too poorly to
    count, and the end frame's top rail crosses one tread's window at the far end of the bay, so
    that tread's midpoint lies far off the flight; a least-squares start for the treads' line
    followed it and the flight was lost."""
    model = generate_scaffold(n_bays=1, n_lifts=2, stair=True, rng=5)
    cloud = scan_tls(build_site(model, rng=5), angular_resolution_deg=0.2, range_noise=0.015, rng=5)
    found = detect_stairs(cloud, bays=model.bays)
    _compare(model, found, going_tol=0.01, corner_tol=0.06)


@pytest.mark.slow
def test_stair_bay_beside_the_stringers_at_a_landing() -> None:
    """Where the lower flight's stringers meet the upper flight's at the landing they stack up
    into a short vertical near an upright line; taken for an upright whose foot was hidden, it
    stood inside the stair bay, the bay was not found and neither were its flights."""
    model = generate_scaffold(n_bays=2, n_lifts=2, stair=True, rng=0)
    cloud = scan_tls(build_site(model, rng=0), angular_resolution_deg=0.14, rng=0)
    report = inspect(cloud.without_fields("label", "component"), rules=None)
    assert len(report.model.bays) == len(model.bays)
    assert len(report.model.of_kind("upright")) == len(model.of_kind("upright"))
    steps = {(s.bay, s.lift, s.shape.n_steps) for s in report.model.of_kind("stair")}  # type: ignore[union-attr]
    assert steps == {(s.bay, s.lift, s.shape.n_steps) for s in model.of_kind("stair")}  # type: ignore[union-attr]


def test_no_stair_bay_no_stairs() -> None:
    model = generate_scaffold(n_bays=2, n_lifts=1, stair=False, rng=0)
    cloud = scan_tls(build_site(model, rng=0), angular_resolution_deg=0.3, rng=0)
    platforms = detect_platforms(cloud, bays=model.bays)
    assert detect_stairs(cloud, bays=model.bays, platforms=platforms) == []


@pytest.fixture(scope="module")
def slam_scene() -> tuple[ScaffoldModel, PointCloud]:
    """A 15 mm-noise SLAM scan of two bays and a stair bay, two lifts, one flight with an extra
    tread (the stringers' noisy fragments once counted as treads here)."""
    model = generate_scaffold(n_bays=2, n_lifts=2, stair=True, rng=7)
    model = inject_defect(model, "extra_stair_step", lift=2, rng=7)
    cloud = scan_slam(build_site(model, rng=7), horizontal_resolution_deg=0.4, rng=7)
    return model, cloud


@pytest.mark.slow
def test_slam_flights_with_exact_step_count(slam_scene: tuple[ScaffoldModel, PointCloud]) -> None:
    model, cloud = slam_scene
    steps = sorted(s.shape.n_steps for s in model.of_kind("stair"))  # type: ignore[union-attr]
    assert steps == [9, 10]  # the extra step is in
    found = detect_stairs(cloud, bays=model.bays)
    _compare(model, found, going_tol=0.01, corner_tol=0.06)


@pytest.mark.slow
def test_slam_stringers_alone_are_no_flight(slam_scene: tuple[ScaffoldModel, PointCloud]) -> None:
    """Without the treads' points (only the stringers and the rest of the scaffold) no flight
    is reported."""
    model, cloud = slam_scene
    comp = cloud["component"]
    kinds = np.array([c.kind.value for c in model.components] + ["none"])
    stair = kinds[np.where(comp >= 0, comp, len(kinds) - 1)] == "stair"
    bay = model.bay(model.of_kind("stair")[0].bay or "")
    from scaffscan.synth import stair_stringers

    # keep the stringers' points: those near the flights' two stringer lines in plan
    v = bay.corners[3, :2] - bay.corners[0, :2]
    v = v / np.linalg.norm(v)
    near_side = np.zeros(len(cloud), dtype=bool)
    for s in model.of_kind("stair"):
        assert isinstance(s.shape, Stair)
        for line in stair_stringers(s.shape):
            off = (cloud.xyz[:, :2] - line[0, :2]) @ v
            near_side |= np.abs(off) < 0.06
    assert detect_stairs(cloud.select(~stair | near_side), bays=model.bays) == []


def test_stair_params_are_used(slam_scene: tuple[ScaffoldModel, PointCloud]) -> None:
    model, cloud = slam_scene
    found = detect_stairs(cloud, bays=model.bays)
    steps = sorted(s.shape.n_steps for s in found)  # type: ignore[union-attr]
    assert steps == [9, 10]
    same = detect_stairs(cloud, bays=model.bays, params=StairParams())
    assert [s.attrs for s in same] == [s.attrs for s in found]
    # risers of 0.3 to 0.35 m only: the 0.2 m risers are never tried, the counts come out wrong
    tall = detect_stairs(cloud, bays=model.bays, params=StairParams(min_rise=0.3))
    assert sorted(s.shape.n_steps for s in tall) != steps  # type: ignore[union-attr]
    with pytest.raises(ValueError, match="min_tread_points"):
        StairParams(min_tread_points=-3)


# ----------------------------------------------------------------- nothing invented
@pytest.mark.slow
def test_a_handful_of_points_makes_no_stair_but_a_doubt() -> None:
    from scaffscan.detect import stair_doubts

    model = generate_scaffold(n_bays=2, n_lifts=1, stair=True, rng=3)
    cloud = scan_tls(build_site(model, rng=3), angular_resolution_deg=0.2, rng=3)
    truth = model.of_kind(ComponentKind.STAIR)[0]
    assert [(s.bay, s.lift) for s in detect_stairs(cloud, bays=model.bays)] == [
        (truth.bay, truth.lift)
    ]
    # the stair's points thinned to 15 (seeded): no component from so little
    on = np.flatnonzero(cloud["component"] == model.components.index(truth))
    gone = np.random.default_rng(0).permutation(on)[15:]
    thin = cloud.select(np.setdiff1d(np.arange(len(cloud)), gone))
    assert detect_stairs(thin, bays=model.bays) == []
    # a flight found but below the evidence asked for is a doubt, not a stair
    strict = StairParams(min_flight_points=10**6)
    assert detect_stairs(cloud, bays=model.bays, params=strict) == []
    doubts = stair_doubts(cloud, bays=model.bays, params=strict)
    assert [(d["bay"], d["lift"]) for d in doubts] == [(truth.bay, truth.lift)]
    assert doubts[0]["n_steps"] == truth.shape.n_steps  # type: ignore[union-attr]
    assert stair_doubts(cloud, bays=model.bays) == []


@pytest.mark.slow
@pytest.mark.parametrize("seed", [21, 22])
def test_no_stair_where_the_scaffold_has_none(seed: int) -> None:
    model = generate_scaffold(n_bays=3, n_lifts=2, stair=False, rng=seed)
    model = inject_defect(model, "missing_toe_board", rng=seed)
    site = build_site(model, rng=seed, clutter=True, people=True)  # stacks, a pallet, people
    cloud = scan_tls(site, angular_resolution_deg=0.2, rng=seed)
    platforms = detect_platforms(cloud, bays=model.bays, wall_y=site.wall_y)
    assert detect_stairs(cloud, bays=model.bays, platforms=platforms) == []
