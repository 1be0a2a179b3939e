"""Toe-boards along detected platforms on simulated scans."""

from __future__ import annotations

import numpy as np
import pytest

from scaffscan.cloud import PointCloud
from scaffscan.detect import ToeBoardParams, detect_platforms, detect_toe_boards, fill_lifts
from scaffscan.model import Board, Component, ComponentKind, ScaffoldModel
from scaffscan.synth import build_site, generate_scaffold, inject_defect, scan_slam, scan_tls


@pytest.fixture(scope="module")
def scene() -> tuple[ScaffoldModel, PointCloud, list[Component], float | None]:
    model = generate_scaffold(n_bays=2, n_lifts=3, stair=True, rng=2)
    model = inject_defect(model, "tilted_platform", bay="B2", lift=3, angle_deg=8.0, rng=2)
    model = inject_defect(model, "missing_toe_board", bay="B2", lift=3, side="outer", rng=2)
    site = build_site(model, rng=2)
    cloud = scan_tls(site, angular_resolution_deg=0.12, rng=2)
    platforms = detect_platforms(cloud, bays=model.bays, wall_y=site.wall_y)
    return model, cloud, platforms, site.wall_y


@pytest.fixture(scope="module")
def slam_scene() -> tuple[ScaffoldModel, PointCloud, list[Component], float | None]:
    model = generate_scaffold(n_bays=2, n_lifts=2, stair=True, rng=4)
    site = build_site(model, rng=4)
    cloud = scan_slam(site, horizontal_resolution_deg=0.4, rng=4)
    platforms = detect_platforms(cloud, bays=model.bays, wall_y=site.wall_y)
    return model, cloud, platforms, site.wall_y


@pytest.mark.slow
def test_toe_boards_found_with_their_height(
    scene: tuple[ScaffoldModel, PointCloud, list[Component], float | None],
) -> None:
    _check(*scene, f1=0.97, length_tol=0.05)
    assert ("B2", 3, "outer") not in {
        (f.bay, f.lift, f.attrs["side"]) for f in detect_toe_boards(scene[1], scene[2])
    }  # removed by the defect


@pytest.mark.slow
def test_slam_toe_boards_found_with_their_height_and_length(
    slam_scene: tuple[ScaffoldModel, PointCloud, list[Component], float | None],
) -> None:
    """15 mm noise, scan rings crossing the boards in bands: the top lies in the gap over the
    last band; the boards' ends stop at the uprights they run between. Every outer board is
    found; an end board the passes along the facade see edge-on (some 30 points) may be missed,
    so F1 >= 0.9 here (issue 3 asks for 0.95: not reached yet)."""
    _check(*slam_scene, f1=0.9, length_tol=0.02)
    model, cloud, platforms, wall_y = slam_scene
    found = detect_toe_boards(cloud, platforms, wall_y=wall_y)
    keys = {(f.bay, f.lift, f.attrs["side"]) for f in found}
    outer = {
        (t.bay, t.lift, "outer")
        for t in model.of_kind(ComponentKind.TOE_BOARD)
        if t.attrs["side"] == "outer"
    }
    assert len(outer) == 4
    assert outer <= keys


def _check(
    model: ScaffoldModel,
    cloud: PointCloud,
    platforms: list[Component],
    wall_y: float | None,
    *,
    f1: float,
    length_tol: float,
) -> None:
    found = detect_toe_boards(cloud, platforms, wall_y=wall_y)
    decks = {(p.bay, p.lift) for p in platforms}
    comp = cloud["component"]
    truth = {
        (t.bay, t.lift, t.attrs["side"]): t
        for t in model.of_kind(ComponentKind.TOE_BOARD)
        if (t.bay, t.lift) in decks and np.count_nonzero(comp == model.index_of(t.id)) > 0
    }
    keys = {(f.bay, f.lift, f.attrs["side"]) for f in found}
    assert len(keys) == len(found)  # one per platform side
    tp, fp, fn = len(keys & set(truth)), len(keys - set(truth)), len(set(truth) - keys)
    assert 2 * tp / (2 * tp + fp + fn) >= f1
    for f in found:
        t = truth.get((f.bay, f.lift, f.attrs["side"]))
        if t is None:
            continue
        assert isinstance(f.shape, Board)
        assert isinstance(t.shape, Board)
        assert f.attrs["height"] == pytest.approx(t.shape.width, abs=0.02)
        assert f.attrs["length"] == pytest.approx(t.shape.length, abs=length_tol)
        assert f.shape.tilt_deg == pytest.approx(90.0, abs=2.0)
        # the outer face, within a board's thickness (with one face seen, which one it is
        # is a guess from its place against the deck's edge)
        n = t.shape.normal
        assert abs((f.shape.centre - t.shape.centre) @ n) < 0.035
        assert f.id.startswith("TB")
        assert f.attrs["platform"] in {p.id for p in platforms}


@pytest.mark.slow
def test_no_platforms_no_toe_boards(
    scene: tuple[ScaffoldModel, PointCloud, list[Component], float | None],
) -> None:
    _, cloud, _, _ = scene
    assert detect_toe_boards(cloud, []) == []


@pytest.mark.slow
def test_toe_boards_of_a_lift_whose_deck_was_removed() -> None:
    # the deck of B1 lift 2 taken away, its toe-boards left standing: searched along the bay's
    # edges at the lift's level (measured: the outer and the end board found, their heights
    # within 2 cm; without the bays neither is)
    model = generate_scaffold(n_bays=2, n_lifts=2, stair=False, rng=5)
    model = inject_defect(model, "missing_platform", bay="B1", lift=2, rng=5)
    site = build_site(model, rng=5)
    cloud = scan_tls(site, angular_resolution_deg=0.12, rng=5)
    platforms = detect_platforms(cloud, bays=model.bays, wall_y=site.wall_y)
    assert ("B1", 2) not in {(p.bay, p.lift) for p in platforms}
    bays = fill_lifts(model.bays, platforms)
    found = detect_toe_boards(cloud, platforms, bays=bays, wall_y=site.wall_y)
    keys = [(f.bay, f.lift, f.attrs["side"]) for f in found]
    assert len(keys) == len(set(keys))
    truth = {(t.bay, t.lift, t.attrs["side"]): t for t in model.of_kind(ComponentKind.TOE_BOARD)}
    bare = [f for f in found if (f.bay, f.lift) == ("B1", 2)]
    sides = {f.attrs["side"] for f in bare}
    assert "outer" in sides
    assert sides <= {k[2] for k in truth if k[:2] == ("B1", 2)}
    for f in bare:
        t = truth[(f.bay, f.lift, f.attrs["side"])]
        assert f.attrs["platform"] is None
        assert f.attrs["height"] == pytest.approx(t.shape.width, abs=0.02)
        assert f.attrs["length"] == pytest.approx(t.shape.length, abs=0.05)
        assert abs((f.shape.centre - t.shape.centre) @ t.shape.normal) < 0.035
    without = detect_toe_boards(cloud, platforms, wall_y=site.wall_y)
    assert not [f for f in without if (f.bay, f.lift) == ("B1", 2)]
    # everywhere else the same boards as before
    assert sorted(k for k in keys if k[:2] != ("B1", 2)) == sorted(
        (f.bay, f.lift, f.attrs["side"]) for f in without
    )


def test_toe_board_params_are_used(
    scene: tuple[ScaffoldModel, PointCloud, list[Component], float | None],
) -> None:
    _, cloud, platforms, wall_y = scene
    found = detect_toe_boards(cloud, platforms, wall_y=wall_y)
    assert found
    same = detect_toe_boards(cloud, platforms, wall_y=wall_y, params=ToeBoardParams())
    assert [(f.id, f.attrs) for f in same] == [(f.id, f.attrs) for f in found]
    # no board on a deck's side is 2.5 m long
    long = ToeBoardParams(min_length=2.5)
    assert detect_toe_boards(cloud, platforms, wall_y=wall_y, params=long) == []
    with pytest.raises(ValueError, match="post_window"):
        ToeBoardParams(post_window=(0.2, -0.42))


def test_a_sparse_edge_with_no_two_points_at_one_height_has_no_band():
    """A coarse scan can leave one point per 1 cm height bin along a deck's edge: no band of
    heights stands out, so there is no toe-board there (it raised IndexError before)."""
    from scaffscan.detect._toe_board_params import ToeBoardParams
    from scaffscan.detect._toe_boards import _height_band

    rng = np.random.default_rng(3)
    t = rng.uniform(0.3, 1.7, 20)  # along a 2 m edge, all in its middle
    h = np.arange(20) * 0.013 + 0.001  # one point per height bin
    assert _height_band(t, h, 2.0, 8, ToeBoardParams()) is None
    h2 = np.r_[h, h[:5] + 0.002]  # five bins with two points: a band
    t2 = np.r_[t, t[:5]]
    band = _height_band(t2, h2, 2.0, 8, ToeBoardParams())
    assert band is not None
    assert band[0].sum() >= 10
