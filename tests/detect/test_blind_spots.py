"""Station blind spots: decks and toe-boards across the disc a scanner on the deck cannot see."""

from __future__ import annotations

import numpy as np
import pytest

from scaffscan.cloud import PointCloud
from scaffscan.detect import (
    PlatformParams,
    detect_platforms,
    detect_toe_boards,
    fill_lifts,
    infer_stations,
)
from scaffscan.detect._blind_spots import blind_discs, in_blind
from scaffscan.errors import InvalidInputError
from scaffscan.model import Bay, ComponentKind, Lift
from scaffscan.synth import build_site, default_stations, generate_scaffold, scan_tls

HALF_ANGLE = np.radians(30.0)


def _deck_cloud(length: float, head: np.ndarray | None, *, cut: tuple[float, float] | None = None,
                seed: int = 0) -> tuple[Bay, PointCloud]:  # fmt: skip
    """A bay's deck, points on a 1 cm grid with 2 mm noise, less the blind disc of ``head``
    (a 30° cone from 1.5 m) and, with ``cut``, a strip along the bay taken away (a hole seen
    through)."""
    rng = np.random.default_rng(seed)
    bay = Bay("B1", [[0, 0, 0], [length, 0, 0], [length, 0.73, 0], [0, 0.73, 0]],
              lifts=[Lift(1, 2.0)])  # fmt: skip
    a, b = np.meshgrid(np.arange(0.02, length - 0.02, 0.01), np.arange(0.02, 0.71, 0.01))
    xyz = np.column_stack([a.ravel(), b.ravel(), np.full(a.size, 2.0)])
    xyz += rng.normal(0.0, 0.002, xyz.shape)
    keep = np.ones(len(xyz), dtype=bool)
    if head is not None:
        r = (head[2] - 2.0) * np.tan(HALF_ANGLE)
        keep &= np.hypot(xyz[:, 0] - head[0], xyz[:, 1] - head[1]) > r
    if cut is not None:
        keep &= ~((xyz[:, 0] > cut[0]) & (xyz[:, 0] < cut[1]))
    return bay, PointCloud(xyz[keep])


def _normals(cloud: PointCloud) -> np.ndarray:
    return np.tile([0.0, 0.0, 1.0], (len(cloud), 1))


def _extent(p) -> tuple[float, float]:  # type: ignore[no-untyped-def]
    c = np.asarray(p.shape.corners)
    return float(c[:, 0].min()), float(c[:, 0].max())


def test_blind_discs_of_the_stations_standing_on_a_level() -> None:
    heads = np.array([[1.0, 0.4, 3.5], [5.0, 0.4, 5.5], [9.0, 8.0, 1.5]])
    d = blind_discs(heads, 2.0, half_angle_deg=30.0, margin=0.1, head_range=(0.8, 2.5))
    assert d.shape == (1, 3)  # the one on lift 2 and the one on the ground stand elsewhere
    assert d[0, 2] == pytest.approx(1.5 * np.tan(HALF_ANGLE) + 0.1)
    inside = in_blind(np.array([[1.5, 0.4], [2.1, 0.4]]), d)
    assert inside.tolist() == [True, False]


@pytest.mark.parametrize("x_head", [1.9, 0.25])
def test_a_deck_runs_on_across_the_blind_spot_at_its_end(x_head: float) -> None:
    head = np.array([x_head, 0.36, 3.5])
    bay, cloud = _deck_cloud(2.07, head, seed=1)
    plain = detect_platforms(cloud, bays=[bay], normals=_normals(cloud))
    # without the station the hole cuts the deck short
    assert not plain or _extent(plain[0])[1] - _extent(plain[0])[0] < 1.6
    found = detect_platforms(cloud, bays=[bay], normals=_normals(cloud), stations=[head])
    assert len(found) == 1
    lo, hi = _extent(found[0])
    assert lo == pytest.approx(0.02, abs=0.03)
    assert hi == pytest.approx(2.05, abs=0.03)
    assert found[0].attrs["unseen"] > 0.2
    assert found[0].attrs["coverage"] < 0.8  # what the points cover stays what they cover


def test_a_short_bay_under_a_station_keeps_its_deck() -> None:
    head = np.array([0.78, 0.36, 3.5])
    bay, blind = _deck_cloud(1.57, head, seed=2)
    assert len(blind) == 0  # the blind disc covers the whole deck
    # nothing at all on the lift's level: no deck from nothing, even under a station
    assert detect_platforms(blind, bays=[bay], stations=[head]) == []
    # the underside seen from below at one end only (5 cm apart, as from the ground)
    a, b = np.meshgrid(np.arange(0.03, 0.3, 0.05), np.arange(0.03, 0.71, 0.05))
    under = np.column_stack([a.ravel(), b.ravel(), np.full(a.size, 1.95)])
    cloud = PointCloud(under + np.random.default_rng(2).normal(0.0, 0.002, under.shape))
    assert detect_platforms(cloud, bays=[bay], normals=_normals(cloud)) == []
    found = detect_platforms(cloud, bays=[bay], normals=_normals(cloud), stations=[head])
    assert len(found) == 1
    lo, hi = _extent(found[0])
    assert hi - lo == pytest.approx(1.53, abs=0.04)
    assert found[0].attrs["unseen"] > 0.5
    assert found[0].shape.centre[2] == pytest.approx(2.0, abs=0.01)  # the top, above the underside


def test_a_hole_seen_through_is_not_bridged() -> None:
    head = np.array([1.9, 0.36, 3.5])
    bay, cloud = _deck_cloud(2.07, head, cut=(0.0, 0.45), seed=3)
    found = detect_platforms(cloud, bays=[bay], normals=_normals(cloud), stations=[head])
    assert len(found) == 1
    lo, hi = _extent(found[0])
    assert lo > 0.4  # the planks taken away at the start stay away
    assert hi == pytest.approx(2.05, abs=0.03)  # the blind end runs on


def test_a_station_elsewhere_changes_nothing() -> None:
    bay, cloud = _deck_cloud(2.07, np.array([1.9, 0.36, 3.5]), seed=4)
    far = [[1.9, 0.36, 7.5], [1.9, 8.0, 1.5]]  # two lifts up; on the ground in front
    a = detect_platforms(cloud, bays=[bay], normals=_normals(cloud))
    b = detect_platforms(cloud, bays=[bay], normals=_normals(cloud), stations=far)
    assert [_extent(p) for p in a] == [_extent(p) for p in b]


def test_bad_stations_are_refused() -> None:
    bay, cloud = _deck_cloud(2.07, None)
    with pytest.raises(InvalidInputError, match="stations"):
        detect_platforms(cloud, bays=[bay], stations=[[1.0, 2.0]])
    with pytest.raises(InvalidInputError, match="station_head"):
        PlatformParams(station_head=(-1.0, 2.0))


@pytest.mark.slow
def test_decks_and_toe_boards_of_a_scan_with_a_station_on_a_short_bay() -> None:
    model = generate_scaffold(n_bays=3, n_lifts=1, bay_length=[2.07, 1.57, 2.07], stair=False,
                              rng=5)  # fmt: skip
    site = build_site(model, rng=5, clutter=False, people=False)
    deck = next(p for p in model.of_kind(ComponentKind.PLATFORM) if p.bay == "B2")
    c = np.asarray(deck.shape.corners)
    head = np.array([c[:, 0].mean(), c[:, 1].mean(), c[:, 2].mean() + 1.5])
    stations = np.vstack([default_stations(site, plan="front"), head])
    cloud = scan_tls(site, stations=stations, angular_resolution_deg=0.2, rng=5)
    blind = (
        (cloud["station"] == len(stations) - 1)
        & (np.hypot(cloud.xyz[:, 0] - head[0], cloud.xyz[:, 1] - head[1]) < 0.8)
        & (np.abs(cloud.xyz[:, 2] - c[0, 2]) < 0.05)
    )
    assert not blind.any()  # the simulator's blind cone
    found = detect_platforms(cloud, bays=model.bays, wall_y=site.wall_y, stations=stations)
    truth = {p.bay: p for p in model.of_kind(ComponentKind.PLATFORM)}
    assert {p.bay for p in found} == set(truth)
    for p in found:
        t0, t1 = _extent(truth[p.bay])
        lo, hi = _extent(p)
        assert lo == pytest.approx(t0, abs=0.05)
        assert hi == pytest.approx(t1, abs=0.05)
    bays = fill_lifts(model.bays, found)
    boards = detect_toe_boards(cloud, found, bays=bays, wall_y=site.wall_y, stations=stations)
    tb = {b.bay: b for b in model.of_kind(ComponentKind.TOE_BOARD) if b.attrs.get("side") != "end"}
    outer = {b.bay: b for b in boards if b.attrs["side"] == "outer"}
    assert set(outer) == set(tb)
    for bay, b in outer.items():
        lo, hi = _extent(b)
        t0, t1 = _extent(tb[bay])
        assert hi - lo == pytest.approx(t1 - t0, abs=0.1)
    # where the stations are not given, the one on the deck is inferred from its own points
    inferred = infer_stations(cloud, model.bays)
    assert inferred.shape == (1, 3)
    assert np.hypot(*(inferred[0, :2] - head[:2])) < 0.03
    assert inferred[0, 2] == pytest.approx(head[2], abs=0.06)
    front = scan_tls(site, stations=stations[:-1], angular_resolution_deg=0.2, rng=5)
    assert len(infer_stations(front, model.bays)) == 0  # no one stood on a deck
    assert len(infer_stations(cloud.without_fields("station"), model.bays)) == 0
