"""Large vertical surfaces (sheeting) are masked; the scaffold's own parts are not."""

import numpy as np
import pytest

from scaffscan.cloud import PointCloud
from scaffscan.detect import SurfaceParams, level_cloud, mask_surfaces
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
