"""Large vertical surfaces (sheeting) are masked; the scaffold's own parts are not."""

import numpy as np
import pytest

from scaffscan.cloud import PointCloud
from scaffscan.detect import SurfaceParams, find_surfaces, level_cloud, mask_surfaces
from scaffscan.model import SemanticClass
from scaffscan.pipeline import simulate


def _scaffold_part(scan):
    lev = level_cloud(scan.cloud, rng=0)
    return lev.cloud.select(lev.masks["scaffold"])


@pytest.fixture(scope="module")
def sheeted():
    scan = simulate(
        n_bays=3, n_lifts=2, resolution_deg=0.2, sheeted_bays=("B2",), clutter=False, rng=5
    )
    return _scaffold_part(scan)


def test_sheeting_is_masked_and_the_scaffold_kept(sheeted) -> None:
    m = mask_surfaces(sheeted)
    label = sheeted["label"]
    background = label == SemanticClass.BACKGROUND
    assert background.sum() > 5000  # the sheets are there to be found
    assert m[background].mean() > 0.8
    scaffold = ~background
    assert m[scaffold].mean() < 0.01


@pytest.mark.parametrize("scanner", ["tls", pytest.param("slam", marks=pytest.mark.slow)])
def test_a_scaffold_without_sheeting_loses_nothing(scanner) -> None:
    opts = {"resolution_deg": 0.2} if scanner == "tls" else {"resolution_deg": 0.8}
    scan = simulate(n_bays=3, n_lifts=2, scanner=scanner, rng=7, **opts)
    part = _scaffold_part(scan)
    m = mask_surfaces(part)
    assert int(m[part["label"] != SemanticClass.BACKGROUND].sum()) == 0


def test_strips_and_crossing_stringers_are_no_surface() -> None:
    rng = np.random.default_rng(3)
    n = 20000
    # a 0.15 m toe-board strip 3 m long, and two 0.2 m stringers crossing in one plane
    toe = np.column_stack([rng.uniform(0, 3, n), np.full(n, 1.0), rng.uniform(2.0, 2.15, n)])
    t = rng.uniform(0, 1, n)
    a = np.column_stack([2.5 * t, np.full(n, 0.4), 2.0 * t + rng.uniform(0, 0.2, n)])
    b = np.column_stack([2.5 * t, np.full(n, 0.4), 2.0 * (1 - t) + rng.uniform(0, 0.2, n)])
    cloud = PointCloud(np.vstack([toe, a, b]))
    assert int(mask_surfaces(cloud).sum()) == 0


def test_bad_options_are_refused() -> None:
    with pytest.raises(ValueError, match="cell"):
        mask_surfaces(PointCloud(np.zeros((3, 3))), cell=0.0)


def test_surface_params_are_used() -> None:
    rng = np.random.default_rng(0)
    n = 20000
    sheet = PointCloud(
        np.column_stack([rng.uniform(0, 2, n), np.full(n, 1.2), rng.uniform(0, 2, n)])
    )
    assert mask_surfaces(sheet).mean() > 0.95
    assert np.array_equal(mask_surfaces(sheet, params=SurfaceParams()), mask_surfaces(sheet))
    # a 0.2 m cell of a sheet spreads some 6 cm: asked for 10 cm, no cell is planar
    assert not mask_surfaces(sheet, params=SurfaceParams(spread=0.1)).any()
    with pytest.raises(ValueError, match="fill"):
        SurfaceParams(fill=-0.5)


def _sheet(x0, x1, z0, z1, n, rng, *, y=1.18):
    return np.column_stack(
        [rng.uniform(x0, x1, n), y + rng.normal(0, 0.002, n), rng.uniform(z0, z1, n)]
    )


def _rail(x0, x1, y, z, n, rng):
    ang = rng.uniform(0, 2 * np.pi, n)
    return np.column_stack(
        [rng.uniform(x0, x1, n), y + 0.024 * np.cos(ang), z + 0.024 * np.sin(ang)]
    )


@pytest.mark.parametrize("seed", [1, 2])
def test_two_sheets_in_one_plane_are_two_surfaces(seed) -> None:
    rng = np.random.default_rng(seed)
    a1 = float(rng.uniform(1.5, 3.5))
    b0 = a1 + float(rng.uniform(0.3, 3.0))
    b1 = b0 + float(rng.uniform(1.0, 3.0))
    xyz = np.vstack([_sheet(0.0, a1, 0.0, 4.0, 40000, rng), _sheet(b0, b1, 0.0, 3.0, 30000, rng)])
    found = sorted(find_surfaces(PointCloud(xyz)), key=lambda s: float(s.outline[0, 0]))
    assert len(found) == 2
    for sf, (x0, x1, top) in zip(found, [(0.0, a1, 4.0), (b0, b1, 3.0)], strict=True):
        k = sf.outline
        assert abs(float(k[:, 0].min()) - x0) < 0.05
        assert abs(float(k[:, 0].max()) - x1) < 0.05
        assert abs(float(k[:, 2].max()) - top) < 0.05
    assert len(found[0].points) + len(found[1].points) >= 0.95 * len(xyz)


@pytest.mark.parametrize("seed", [3, 4])
def test_netting_seen_through_is_found_whole(seed) -> None:
    # debris netting (threads 11 mm wide every 30 mm: 40 % open) 0.83 m wide, 0.15 m outside
    # rails, ledgers and a toe-board seen through it: only the bands between them hold
    # planar cells, none a square metre
    rng = np.random.default_rng(seed)
    x0 = float(rng.uniform(0.0, 0.5))
    x1 = x0 + 0.83
    pts = _sheet(x0, x1, 2.0, 5.2, 120000, rng)
    pitch, thread = 0.03, 0.011
    on_thread = (np.mod(pts[:, 0], pitch) < thread) | (np.mod(pts[:, 2], pitch) < thread)
    net = pts[on_thread]
    behind = [_rail(x0 - 0.5, x1 + 0.5, 1.06, z, 4000, rng) for z in (2.0, 2.5, 3.0, 4.0, 4.5, 5.0)]
    toe = np.column_stack(
        [rng.uniform(x0 - 0.5, x1 + 0.5, 4000), np.full(4000, 0.97), rng.uniform(2.0, 2.15, 4000)]
    )
    xyz = np.vstack([net, *behind, toe])
    [sf] = find_surfaces(PointCloud(xyz))
    k = sf.outline
    assert abs(float(k[:, 0].min()) - x0) < 0.05
    assert abs(float(k[:, 0].max()) - x1) < 0.05
    assert abs(float(k[:, 2].min()) - 2.0) < 0.1
    assert abs(float(k[:, 2].max()) - 5.2) < 0.05
    on = np.zeros(len(xyz), dtype=bool)
    on[sf.points] = True
    assert on[: len(net)].mean() > 0.9
    assert on[len(net) :].mean() < 0.02  # not the members behind it


def test_a_narrow_sheet_is_a_surface_and_a_narrower_one_is_not() -> None:
    rng = np.random.default_rng(5)
    [sf] = find_surfaces(PointCloud(_sheet(0.0, 0.5, 0.0, 4.0, 20000, rng)))
    assert abs(sf.width - 0.5) < 0.05
    assert not find_surfaces(PointCloud(_sheet(0.0, 0.3, 0.0, 4.0, 20000, rng)))


def test_toe_boards_of_two_lifts_in_one_plane_are_no_surface() -> None:
    # the toe-boards of three lifts and the uprights they stand against: no sheet
    rng = np.random.default_rng(6)
    parts = [
        np.column_stack(
            [
                rng.uniform(0, 2.07, 8000),
                np.full(8000, 1.0) + rng.normal(0, 0.002, 8000),
                rng.uniform(z, z + 0.15, 8000),
            ]
        )
        for z in (2.0, 4.0, 6.0)
    ]
    for x in (0.0, 2.07):
        ang = rng.uniform(0, 2 * np.pi, 6000)
        parts.append(
            np.column_stack(
                [x + 0.024 * np.cos(ang), 1.03 + 0.024 * np.sin(ang), rng.uniform(0.1, 7.0, 6000)]
            )
        )
    assert int(mask_surfaces(PointCloud(np.vstack(parts))).sum()) == 0
