"""Scanning plans: stations in front, at the ends, on every working lift, blind below."""

from __future__ import annotations

import numpy as np
import pytest

from scaffscan.errors import InvalidInputError
from scaffscan.model import ComponentKind, SemanticClass
from scaffscan.pipeline import simulate
from scaffscan.synth import SCAN_PLANS, build_site, default_stations, generate_scaffold, scan_tls


@pytest.fixture(scope="module")
def site():  # type: ignore[no-untyped-def]
    model = generate_scaffold(n_bays=4, n_lifts=2, bay_length=[2.07, 1.57, 3.07, 2.07], rng=3)
    return build_site(model, rng=3)


def test_front_is_the_front_stations_alone(site) -> None:  # type: ignore[no-untyped-def]
    np.testing.assert_array_equal(
        default_stations(site, plan="front"), default_stations(site, lift_station=False)
    )
    assert "front+ends+lifts" in SCAN_PLANS


def test_end_stations_stand_beyond_the_end_frames(site) -> None:  # type: ignore[no-untyped-def]
    front = default_stations(site, plan="front")
    both = default_stations(site, plan="front+ends")
    assert len(both) == len(front) + 2
    np.testing.assert_array_equal(both[: len(front)], front)
    ends = both[len(front) :]
    xs = [float(c.shape.start[0]) for c in site.model.of_kind(ComponentKind.UPRIGHT)]
    x0, x1 = min(xs), max(xs)
    assert ends[0, 0] < x0 - 3.0
    assert ends[1, 0] > x1 + 3.0
    np.testing.assert_allclose(ends[:, 2], 1.5, atol=0.01)


def test_lift_stations_stand_on_every_working_lift(site) -> None:  # type: ignore[no-untyped-def]
    plan = default_stations(site, plan="front+ends+lifts", rng=7)
    lifts = plan[len(default_stations(site, plan="front+ends")) :]
    decks = [np.asarray(c.shape.corners) for c in site.model.of_kind(ComponentKind.PLATFORM)]
    levels = sorted({round(float(k[:, 2].mean()), 2) for k in decks})
    assert sorted({round(float(h[2]) - 1.5, 2) for h in lifts}) == levels
    for h in lifts:  # each head 1.5 m over a deck it stands on
        under = [float(k[:, 2].mean()) for k in decks if k[:, 0].min() <= h[0] <= k[:, 0].max()
                 and k[:, 1].min() <= h[1] <= k[:, 1].max() and k[:, 2].mean() < h[2]]  # fmt: skip
        assert under
        assert h[2] - max(under) == pytest.approx(1.5, abs=1e-6)
    again = default_stations(site, plan="front+ends+lifts", rng=7)
    other = default_stations(site, plan="front+ends+lifts", rng=8)
    np.testing.assert_array_equal(plan, again)
    assert not np.array_equal(plan, other)


def test_a_station_on_a_deck_leaves_a_round_hole_in_it(site) -> None:  # type: ignore[no-untyped-def]
    head = default_stations(site, plan="front+lifts", rng=1)[-1]
    cloud = scan_tls(site, stations=[head], angular_resolution_deg=0.4, rng=0)
    deck = cloud.xyz[(cloud["label"] == SemanticClass.PLATFORM)
                     & (np.abs(cloud.xyz[:, 2] - (head[2] - 1.5)) < 0.02)]  # fmt: skip
    r = np.hypot(deck[:, 0] - head[0], deck[:, 1] - head[1])
    hole = 1.5 * np.tan(np.radians(30.0))
    assert r.min() > hole - 0.02
    assert (r < hole + 0.3).sum() > 10  # the dense ring round it
    # a narrower blind cone makes a smaller hole
    wide = scan_tls(site, stations=[head], angular_resolution_deg=0.4, min_elevation_deg=-75.0,
                    rng=0)  # fmt: skip
    p = wide.xyz[(wide["label"] == SemanticClass.PLATFORM)
                 & (np.abs(wide.xyz[:, 2] - (head[2] - 1.5)) < 0.02)]  # fmt: skip
    assert np.hypot(p[:, 0] - head[0], p[:, 1] - head[1]).min() < hole - 0.3


def test_bad_plans_are_refused(site) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(InvalidInputError, match="plan must be one of"):
        default_stations(site, plan="lifts")
    with pytest.raises(InvalidInputError, match="min_elevation_deg"):
        scan_tls(site, min_elevation_deg=10.0)
    with pytest.raises(InvalidInputError, match="scan_plan"):
        simulate(scanner="slam", scan_plan="front")
