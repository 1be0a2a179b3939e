"""Platforms on simulated scans: found per bay and lift, sizes, tilt, gaps, missing decks."""

from __future__ import annotations

import numpy as np
import pytest

from scaffscan.cloud import PointCloud
from scaffscan.detect import (
    LevelParams,
    PlatformParams,
    deck_coverage,
    detect_platforms,
    fill_lifts,
)
from scaffscan.errors import InvalidInputError
from scaffscan.model import Board, ComponentKind, ScaffoldModel
from scaffscan.synth import build_site, generate_scaffold, inject_defect, scan_slam, scan_tls


def _scene(seed: int, *, slam: bool = False) -> tuple[ScaffoldModel, PointCloud, float | None]:
    model = generate_scaffold(n_bays=3, n_lifts=2, stair=True, rng=seed)
    model = inject_defect(model, "tilted_platform", bay="B2", lift=2, angle_deg=9.0, rng=seed)
    model = inject_defect(model, "missing_platform", bay="B3", lift=1, rng=seed)
    site = build_site(model, rng=seed)
    if slam:
        cloud = scan_slam(site, horizontal_resolution_deg=0.4, rng=seed)
    else:
        cloud = scan_tls(site, angular_resolution_deg=0.12, rng=seed)
    return model, cloud, site.wall_y


@pytest.fixture(scope="module")
def tls() -> tuple[ScaffoldModel, PointCloud, float | None]:
    return _scene(4)


def _match(model: ScaffoldModel, cloud: PointCloud, found: list) -> tuple[int, int, int, dict]:  # type: ignore[type-arg]
    truth = {(p.bay, p.lift): p for p in model.of_kind(ComponentKind.PLATFORM)}
    comp = cloud["component"]
    seen = {k for k, p in truth.items() if np.count_nonzero(comp == model.index_of(p.id)) > 0}
    pairs = {(f.bay, f.lift): f for f in found}
    tp = len(seen & set(pairs))
    fp = len(set(pairs) - set(truth))
    fn = len(seen - set(pairs))
    return tp, fp, fn, {k: (pairs[k], truth[k]) for k in seen & set(pairs)}


def test_every_platform_found_none_invented(
    tls: tuple[ScaffoldModel, PointCloud, float | None],
) -> None:
    model, cloud, wall_y = tls
    found = detect_platforms(cloud, bays=model.bays, wall_y=wall_y)
    tp, fp, fn, pairs = _match(model, cloud, found)
    assert fp == 0
    assert fn == 0
    assert 2 * tp / (2 * tp + fp + fn) >= 0.98
    assert [f.id for f in found] == [f"P{i + 1}" for i in range(len(found))]
    assert all(f.kind is ComponentKind.PLATFORM and f.n_points > 0 for f in found)
    # the stair bay (no decks, but treads and tube tops) gives nothing
    stair_bay = next(b.id for b in model.bays if b.stair is not None)
    assert not [f for f in found if f.bay == stair_bay]
    # sizes
    dl = [abs(f.shape.length - t.shape.length) for f, t in pairs.values()]
    dw = [abs(f.shape.width - t.shape.width) for f, t in pairs.values()]
    assert np.mean(dl) <= 0.03
    assert np.mean(dw) <= 0.03
    dz = [abs(f.shape.corners[:, 2].max() - t.shape.corners[:, 2].max()) for f, t in pairs.values()]
    assert max(dz) < 0.02
    for f, _ in pairs.values():
        assert f.attrs["wall_gap"] == pytest.approx(0.34, abs=0.02)
        assert 0.5 <= f.attrs["coverage"] <= 1.0


def test_tilted_platform_reported_with_its_tilt(
    tls: tuple[ScaffoldModel, PointCloud, float | None],
) -> None:
    model, cloud, _ = tls
    found = detect_platforms(cloud, bays=model.bays)
    (f,) = [f for f in found if (f.bay, f.lift) == ("B2", 2)]
    truth = next(p for p in model.of_kind("platform") if (p.bay, p.lift) == ("B2", 2))
    assert isinstance(truth.shape, Board)
    assert truth.shape.tilt_deg > 8.0
    assert f.attrs["tilt_deg"] == pytest.approx(truth.shape.tilt_deg, abs=1.0)
    assert f.shape.tilt_deg == pytest.approx(truth.shape.tilt_deg, abs=1.0)
    level = [f for f in found if (f.bay, f.lift) != ("B2", 2)]
    assert max(p.attrs["tilt_deg"] for p in level) < 1.0


@pytest.mark.slow
def test_missing_platform_not_reported_and_its_deck_uncovered(
    tls: tuple[ScaffoldModel, PointCloud, float | None],
) -> None:
    model, cloud, _ = tls
    found = detect_platforms(cloud, bays=model.bays)
    assert ("B3", 1) not in {(f.bay, f.lift) for f in found}
    cover = deck_coverage(cloud, model.bays)
    assert set(cover) == {(b.id, lf.lift) for b in model.bays for lf in b.lifts}
    assert cover["B3", 1] < 0.1
    assert cover["B1", 1] > 0.8
    assert cover["B1", 2] > 0.8


def test_planks_and_gap_where_the_deck_is_well_seen(
    tls: tuple[ScaffoldModel, PointCloud, float | None],
) -> None:
    model, cloud, _ = tls
    gap = model.metadata["spec"]["plank_gap"]
    found = detect_platforms(cloud, bays=model.bays)
    resolved = [f for f in found if f.attrs["max_gap"] is not None]
    assert len(resolved) >= 2
    for f in resolved:
        assert f.attrs["max_gap"] == pytest.approx(gap, abs=0.005)
        assert isinstance(f.shape, Board)
        assert len(f.shape.planks) == 2
        assert sum(p.width for p in f.shape.planks) + f.attrs["max_gap"] == pytest.approx(
            f.shape.width, abs=0.01
        )


@pytest.mark.parametrize("dz", [0.05, 0.15])
def test_a_second_level_beside_a_deck_finds_it_once(
    tls: tuple[ScaffoldModel, PointCloud, float | None], dz: float
) -> None:
    # a lift taken from a deck edge or toe-board, a few cm above lift 1, would find its planks
    # again: the deck is one platform, at lift 1
    from dataclasses import replace

    from scaffscan.model import Lift

    model, cloud, wall_y = tls
    bays = [replace(b, lifts=(*b.lifts, Lift(lift=3, z=b.lifts[0].z + dz))) for b in model.bays]
    found = detect_platforms(cloud, bays=bays, wall_y=wall_y)
    tp, fp, fn, _ = _match(model, cloud, found)
    assert (fp, fn) == (0, 0)
    assert len(found) == tp


def test_fill_lifts_names_the_platform_found(
    tls: tuple[ScaffoldModel, PointCloud, float | None],
) -> None:
    model, cloud, _ = tls
    found = detect_platforms(cloud, bays=model.bays)
    bays = fill_lifts(model.bays, found)
    by_cell = {(f.bay, f.lift): f.id for f in found}
    for b in bays:
        for lf in b.lifts:
            assert lf.platform == by_cell.get((b.id, lf.lift))
    assert next(b for b in bays if b.id == "B3").lifts[0].platform is None


@pytest.mark.slow
def test_slam_scan() -> None:
    model, cloud, _ = _scene(5, slam=True)
    found = detect_platforms(cloud, bays=model.bays)
    tp, fp, fn, pairs = _match(model, cloud, found)
    assert 2 * tp / (2 * tp + fp + fn) >= 0.95
    assert np.mean([abs(f.shape.length - t.shape.length) for f, t in pairs.values()]) <= 0.03


def test_bad_input() -> None:
    model = generate_scaffold(n_bays=1, n_lifts=1, stair=False)
    cloud = PointCloud(np.zeros((5, 3)))
    with pytest.raises(InvalidInputError):
        detect_platforms(cloud, bays=model.bays, normals=np.zeros((4, 3)))
    with pytest.raises(InvalidInputError):
        detect_platforms(np.zeros((5, 3)))  # type: ignore[arg-type]
    assert detect_platforms(cloud, bays=model.bays) == []


def _planked_decks() -> PointCloud:
    """Two 2.4 x 0.83 m decks of four 0.2 m planks with 1 cm gaps: the top face at z = 2 and,
    5 cm below, the underside (2 mm noise); beside it, 4 m along x, the same deck tilted by
    5.7° (without bays, the levels come from a Z histogram: a lone flat deck fills one bin)."""
    g = np.random.default_rng(0)
    parts = []
    for k in range(4):
        y0, n = k * 0.21, 6000
        for z, m in ((2.0, n), (1.95, n // 3)):
            xy = np.c_[g.uniform(0, 2.4, m), g.uniform(y0, y0 + 0.2, m)]
            parts.append(np.c_[xy, z + g.normal(0, 0.002, m)])
    flat = np.vstack(parts)
    tilted = flat + [4.0, 0.0, 0.0]
    tilted[:, 2] += 0.1 * flat[:, 0]
    return PointCloud(np.vstack([flat, tilted]))


def test_platform_params_are_used() -> None:
    decks = _planked_decks()
    found = detect_platforms(decks, rng=1)
    assert [f.attrs["n_planks"] for f in found] == [4, 4]
    assert [f.attrs["faces"] for f in found] == ["both", "both"]
    same = detect_platforms(decks, rng=1, params=PlatformParams())
    assert [f.attrs for f in same] == [f.attrs for f in found]
    assert all(
        np.array_equal(a.shape.corners, b.shape.corners) for a, b in zip(same, found, strict=True)
    )
    # gaps are looked for only below this noise: none at all, no planks
    blind = detect_platforms(decks, rng=1, params=PlatformParams(gap_max_sigma=0.0))
    assert [f.attrs["max_gap"] for f in blind] == [None, None]
    assert [f.attrs["n_planks"] for f in blind] == [None, None]
    # no second face within 1 cm: the underside is not seen, the thickness is assumed
    one = detect_platforms(decks, rng=1, params=PlatformParams(face_window=0.01))
    assert [f.attrs["faces"] for f in one] == ["top", "top"]
    assert all(f.attrs["thickness_assumed"] for f in one)


def test_platform_params_in_the_bays(
    tls: tuple[ScaffoldModel, PointCloud, float | None],
) -> None:
    model, cloud, _ = tls
    cover = deck_coverage(cloud, model.bays)
    coarse = deck_coverage(cloud, model.bays, params=PlatformParams(cover_bin=0.4))
    assert set(coarse) == set(cover)
    assert coarse != cover


def test_platform_params_are_checked() -> None:
    with pytest.raises(InvalidInputError, match="max_hole"):
        PlatformParams(max_hole=-1.0)
    with pytest.raises(InvalidInputError, match="msac_trials"):
        PlatformParams(msac_trials=2.5)  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError, match="inset"):
        PlatformParams(inset=(0.01, float("nan")))
    with pytest.raises(InvalidInputError, match="PlatformParams"):
        detect_platforms(_planked_decks(), params=LevelParams())  # type: ignore[arg-type]
