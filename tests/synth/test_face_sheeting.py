"""Sheets hung on a face: edges anywhere, opaque or see-through netting, drawn at random."""

from __future__ import annotations

import numpy as np
import pytest

from scaffscan.errors import InvalidInputError
from scaffscan.geometry import RayCaster
from scaffscan.model import ScaffoldModel
from scaffscan.synth import Sheeting, build_site, draw_sheeting, generate_scaffold
from scaffscan.synth._site import SHEET_OUTSIDE, face_sheeting_mesh


@pytest.fixture(scope="module")
def model() -> ScaffoldModel:
    return generate_scaffold(n_bays=4, n_lifts=2, rng=2)


def _through(model: ScaffoldModel, sheet: Sheeting, rng: int) -> float:
    """Fraction of rays, shot at the sheet from the front at random angles, that pass it."""
    mesh, _ = face_sheeting_mesh(model, [sheet])
    caster = RayCaster(mesh)
    gen = np.random.default_rng(rng)
    n = 20000
    x = gen.uniform(sheet.x[0] + 0.1, sheet.x[1] - 0.1, n)
    z = gen.uniform(0.5, 3.5, n)
    y = max(float(b.corners[:, 1].max()) for b in model.bays) + SHEET_OUTSIDE
    head = np.array([(sheet.x[0] + sheet.x[1]) / 2, y + 7.0, 1.5])
    d = np.column_stack([x, np.full(n, y), z]) - head
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    _dist, face = caster.cast(head, d, max_range=60.0)
    return float(np.mean(face < 0))


@pytest.mark.parametrize("open_fraction", [0.0, 0.25, 0.5])
def test_netting_lets_its_open_fraction_through(model: ScaffoldModel, open_fraction: float) -> None:
    got = _through(model, Sheeting(x=(1.0, 5.0), open_fraction=open_fraction), rng=3)
    assert got == pytest.approx(open_fraction, abs=0.04)


def test_face_sheets_are_background_and_recorded(model: ScaffoldModel) -> None:
    plain = build_site(model, rng=1)
    sheets = (Sheeting(x=(2.07, 6.21)), Sheeting(x=(0.0, 1.0), face="start", open_fraction=0.3))
    site = build_site(model, rng=1, sheeting=sheets)
    n_new = len(site.mesh.faces) - len(plain.mesh.faces)
    assert n_new > 2
    assert np.all(site.mesh.face_label[-n_new:] == 0)
    assert np.all(site.mesh.face_component[-n_new:] == -1)
    np.testing.assert_array_equal(site.mesh.faces[: len(plain.mesh.faces)], plain.mesh.faces)
    recs = site.model.metadata["sheeting"]
    assert [r["face"] for r in recs] == ["outer", "start"]
    outer = np.array(recs[0]["outline"])
    y_out = max(float(b.corners[:, 1].max()) for b in model.bays) + SHEET_OUTSIDE
    assert np.allclose(outer[:, 1], y_out)
    assert outer[:, 0].min() == pytest.approx(2.07)
    assert outer[:, 0].max() == pytest.approx(6.21)
    assert "sheeting" not in plain.model.metadata  # no sheets: the site as it always was


def test_draw_sheeting_is_reproducible_and_puts_edges_on_upright_lines(
    model: ScaffoldModel,
) -> None:
    cols = {round(float(x), 6) for b in model.bays for x in b.corners[:, 0]}
    assert draw_sheeting(model, rng=5) == draw_sheeting(model, rng=5)
    on_line, off_line, netting = 0, 0, 0
    for seed in range(40):
        for sh in draw_sheeting(model, rng=seed):
            assert sh.x[1] - sh.x[0] >= 0.5
            for e in sh.x:
                if round(e, 6) in cols:
                    on_line += 1
                else:
                    off_line += 1
            netting += sh.open_fraction > 0
    assert on_line > 10
    assert off_line > 10
    assert netting > 5
    assert all(sh.open_fraction == 0 for sh in draw_sheeting(model, rng=1, netting=0.0))


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"x": (3.0, 1.0)}, "x0 < x1"),
        ({"x": (0.0, 1.0), "z": (2.0, 1.0)}, "top above bottom"),
        ({"x": (0.0, 1.0), "face": "roof"}, "face"),
        ({"x": (0.0, 1.0), "open_fraction": 1.0}, "open_fraction"),
    ],
)
def test_bad_sheets_are_refused(kw: dict[str, object], match: str) -> None:
    with pytest.raises(InvalidInputError, match=match):
        Sheeting(**kw)  # type: ignore[arg-type]
