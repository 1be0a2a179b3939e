"""find_surfaces and sheeting_components: a sheet's outline, whole, and the face it hangs on."""

from __future__ import annotations

import numpy as np
import pytest

from scaffscan.cloud import PointCloud
from scaffscan.detect import SurfaceParams, find_surfaces, mask_surfaces, sheeting_components
from scaffscan.model import Component, ComponentKind, Tube


def sheet_points(
    x0: float, x1: float, y: float, z0: float, z1: float, n: int, gen: np.random.Generator
) -> np.ndarray:
    return np.column_stack(
        [gen.uniform(x0, x1, n), y + gen.normal(0, 0.002, n), gen.uniform(z0, z1, n)]
    )


def tube_points(a: list[float], b: list[float], n: int, gen: np.random.Generator) -> np.ndarray:
    pa, pb = np.array(a, dtype=float), np.array(b, dtype=float)
    d = (pb - pa) / np.linalg.norm(pb - pa)
    p = np.cross(d, [0, 0, 1.0] if abs(d[2]) < 0.9 else [1.0, 0, 0])
    p /= np.linalg.norm(p)
    q = np.cross(d, p)
    f = gen.uniform(0, 1, n)
    ang = gen.uniform(0, 2 * np.pi, n)
    r = 0.024
    return pa + f[:, None] * (pb - pa) + r * (np.cos(ang)[:, None] * p + np.sin(ang)[:, None] * q)


def uprights(xs: list[float]) -> list[Component]:
    out = []
    for i, (x, y, side) in enumerate(
        (x, y, s) for x in xs for y, s in ((0.3, "inner"), (1.03, "outer"))
    ):
        out.append(
            Component(f"U{i + 1}", "upright", Tube([x, y, 0.15], [x, y, 4.0]), attrs={"side": side})
        )
    return out


@pytest.mark.parametrize("seed", [1, 2])
def test_a_sheet_behind_rails_is_found_whole(seed: int) -> None:
    # a tarp 0.15 m outside the outer line, with the ledgers and guardrails of two lifts just
    # inside it: the planar cells along each member's row are spoilt, only the band between
    # the base ledger and the first deck is whole; the sheet is still found whole
    gen = np.random.default_rng(seed)
    x0, x1 = float(gen.uniform(0, 1)), float(gen.uniform(4, 6))
    top = float(gen.uniform(5.1, 5.5))
    parts = [sheet_points(x0, x1, 1.18, 0.0, top, 60000, gen)]
    for z in (0.5, 2.0, 2.5, 3.0, 4.0, 4.5, 5.0):
        parts.append(tube_points([x0 - 1, 1.06, z], [x1 + 1, 1.06, z], 3000, gen))
    xyz = np.vstack(parts)
    [sheet] = find_surfaces(PointCloud(xyz))
    k = sheet.outline
    assert abs(float(k[:, 0].min()) - x0) < 0.05
    assert abs(float(k[:, 0].max()) - x1) < 0.05
    assert abs(float(k[:, 2].min())) < 0.05
    assert abs(float(k[:, 2].max()) - top) < 0.05
    assert np.allclose(np.abs(sheet.normal), [0, 1, 0], atol=0.02)
    on = np.zeros(len(xyz), dtype=bool)
    on[sheet.points] = True
    assert on[:60000].mean() > 0.95  # the sheet's points
    assert on[60000:].mean() < 0.01  # not the rails'
    assert np.array_equal(mask_surfaces(PointCloud(xyz)), on)


def test_sheeting_components_face_reach_and_height() -> None:
    gen = np.random.default_rng(3)
    outer = sheet_points(0.5, 4.0, 1.18, 0.0, 4.0, 30000, gen)  # on the outer face
    far = sheet_points(0.0, 4.0, 6.0, 0.0, 3.0, 30000, gen)  # a hoarding across the site
    end = np.column_stack([np.full(20000, -0.15) + gen.normal(0, 0.002, 20000),
                           gen.uniform(0.0, 1.1, 20000), gen.uniform(0.0, 4.0, 20000)])  # fmt: skip
    surfaces = find_surfaces(PointCloud(np.vstack([outer, far, end])))
    assert len(surfaces) == 3
    sheets = sheeting_components(surfaces, uprights([0.0, 2.07, 4.14]))
    faces = sorted(c.attrs["face"] for c in sheets)
    assert faces == ["end", "outer"]
    for c in sheets:
        assert c.kind is ComponentKind.SHEETING
        assert c.n_points > 10000
        assert c.attrs["height"] == pytest.approx(4.0, abs=0.05)
    low = SurfaceParams(sheet_min_height=4.5)
    assert sheeting_components(surfaces, uprights([0.0, 2.07, 4.14]), params=low) == []


def test_without_uprights_every_tall_surface_is_sheeting() -> None:
    gen = np.random.default_rng(4)
    surfaces = find_surfaces(PointCloud(sheet_points(0, 6, 1.2, 0, 5, 40000, gen)))
    [c] = sheeting_components(surfaces, [])
    assert c.attrs["face"] == ""
    assert c.attrs["width"] == pytest.approx(6.0, abs=0.05)


def test_a_face_standing_well_above_the_scaffold_is_a_building_not_sheeting() -> None:
    # the uprights reach 4.0 m; a sheet on the inner face up to 4.2 m is sheeting, a face
    # just behind the inner line up to 6.5 m is a building's (one the wall mask left: at an
    # angle to the levelled frame), masked but not reported; on the outer face it is sheeting
    gen = np.random.default_rng(5)
    for z1, want in ((4.2, ["inner"]), (6.5, [])):
        surfaces = find_surfaces(PointCloud(sheet_points(0.0, 4.14, 0.0, 0.0, z1, 40000, gen)))
        assert len(surfaces) == 1
        sheets = sheeting_components(surfaces, uprights([0.0, 2.07, 4.14]))
        assert [c.attrs["face"] for c in sheets] == want
    assert len(sheeting_components(surfaces, uprights([0.0, 2.07, 4.14]),
                                   params=SurfaceParams(sheet_above=3.0))) == 1  # fmt: skip
    outer = find_surfaces(PointCloud(sheet_points(0.0, 4.14, 1.18, 0.0, 6.5, 40000, gen)))
    assert [c.attrs["face"] for c in sheeting_components(outer, uprights([0.0, 2.07, 4.14]))] == [
        "outer"
    ]
