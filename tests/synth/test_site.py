"""Sheeted bays: sheeting wrapped around a bay hides everything inside it from every scanner."""

from __future__ import annotations

from typing import Any, cast

import numpy as np
import pytest

from scaffscan.cloud import PointCloud
from scaffscan.errors import InvalidInputError
from scaffscan.evaluate import points_per_component
from scaffscan.model import TUBE_DIAMETER, Board, ComponentKind, ScaffoldModel, SemanticClass, Tube
from scaffscan.synth import (
    Site,
    build_site,
    default_path,
    default_stations,
    generate_scaffold,
    scan_slam,
    scan_tls,
)

R = TUBE_DIAMETER / 2
INSIDE = (
    ComponentKind.PLATFORM,
    ComponentKind.TOE_BOARD,
    ComponentKind.GUARDRAIL,
    ComponentKind.LEDGER,
)


@pytest.fixture(scope="module")
def model() -> ScaffoldModel:
    return generate_scaffold(n_bays=3, n_lifts=2, rng=1)  # B1..B3 working, B4 the stair bay


@pytest.fixture(scope="module")
def site(model: ScaffoldModel) -> Site:
    return build_site(model, rng=1, sheeted_bays=["B2"])


@pytest.fixture(scope="module")
def tls(site: Site) -> PointCloud:
    return scan_tls(site, angular_resolution_deg=0.25, rng=1)


@pytest.fixture(scope="module")
def slam(site: Site) -> PointCloud:
    return scan_slam(site, horizontal_resolution_deg=0.8, rng=1)


def _counts(cloud: PointCloud, model: ScaffoldModel, bay: str, lift: int) -> dict[str, int]:
    """Points per kind of the bay's own members at one lift (ledgers of lift 0 included)."""
    n = points_per_component(cloud, model)
    out: dict[str, int] = {}
    for c in model.components:
        if c.bay == bay and c.kind in INSIDE and c.lift in (lift, 0 if lift == 1 else lift):
            out[c.kind.value] = out.get(c.kind.value, 0) + n[c.id]
    return out


def _sheeting(site: Site) -> dict[str, Any]:
    """The one sheeting record of a site's background objects."""
    objects = cast(list[dict[str, Any]], site.metadata["background"])
    (rec,) = [o for o in objects if o["name"] == "sheeting"]
    return rec


def test_sheeting_is_background_and_recorded(model: ScaffoldModel, site: Site) -> None:
    plain = build_site(model, rng=1)
    assert plain.model is model
    assert plain.metadata["sheeted_bays"] == []
    assert "sheeted_bays" not in plain.model.metadata
    mesh = site.mesh
    n_new = len(mesh.faces) - len(plain.mesh.faces)
    assert n_new == 8  # four quads: outer, two sides, roof
    assert np.all(mesh.face_label[-n_new:] == SemanticClass.BACKGROUND)
    assert np.all(mesh.face_component[-n_new:] == -1)
    np.testing.assert_array_equal(mesh.faces[: len(plain.mesh.faces)], plain.mesh.faces)
    assert site.metadata["sheeted_bays"] == ["B2"]
    assert site.model.metadata["sheeted_bays"] == ["B2"]
    assert site.model.components == model.components
    assert site.model.bays == model.bays
    assert "sheeted_bays" not in model.metadata  # the input model is left as it was
    rec = _sheeting(site)
    assert rec["bay"] == "B2"


def test_side_sheets_leave_the_neighbours_outside(model: ScaffoldModel, site: Site) -> None:
    rec = _sheeting(site)
    (x0, y0, z0), (x1, y1, z1) = rec["bounds"]
    k = model.bay("B2").corners
    xa, xb = k[0, 0], k[1, 0]  # the shared columns of B2 (with B1 and with B3)
    # just inside the columns: the shared uprights and transoms are (all but 2 mm) outside...
    assert xa + R - 0.003 < x0 < xa + R
    assert xb - R < x1 < xb - R + 0.003
    # ...and B2's own deck ends are inside
    deck = [c.shape for c in model.of_kind(ComponentKind.PLATFORM) if c.bay == "B2"]
    assert all(isinstance(d, Board) for d in deck)
    assert x0 < min(d.corners[:, 0].min() for d in deck)
    assert x1 > max(d.corners[:, 0].max() for d in deck)
    rails = [c.shape for c in model.of_kind(ComponentKind.GUARDRAIL)]
    top_rail = max(float(t.end[2]) for t in rails if isinstance(t, Tube))
    assert y0 <= 0.0
    assert y1 == pytest.approx(k[2, 1] + 0.15)
    assert z0 <= 0.0
    assert z1 == pytest.approx(top_rail + 0.2)
    # an end bay's side sheet stands outside its end column, beyond the end guardrails
    end = build_site(model, rng=1, sheeted_bays=["B1"], clutter=False, people=False)
    rec = _sheeting(end)
    assert rec["bounds"][0][0] < model.bay("B1").corners[0, 0] - R


def test_unknown_bay_raises_and_names_the_bays(model: ScaffoldModel) -> None:
    with pytest.raises(InvalidInputError, match=r"'B9'.*B1, B2, B3, B4"):
        build_site(model, rng=1, sheeted_bays=["B2", "B9"])
    with pytest.raises(InvalidInputError, match="sequence of bay ids"):
        build_site(model, rng=1, sheeted_bays="B2")


def test_tls_sees_nothing_inside_the_sheeted_bay(
    model: ScaffoldModel, site: Site, tls: PointCloud
) -> None:
    for lift in (1, 2):
        hidden = _counts(tls, model, "B2", lift)
        assert set(hidden) == {"platform", "toe_board", "guardrail", "ledger"}
        assert hidden["platform"] == 0
        assert hidden["toe_board"] == 0
        # at most a few returns on the ledger and rail ends inside the shared columns' nodes
        assert hidden["guardrail"] + hidden["ledger"] <= 10, hidden
        for bay in ("B1", "B3"):
            seen = _counts(tls, model, bay, lift)
            assert seen
            assert all(v > 0 for v in seen.values()), (bay, lift, seen)
    # the sheeting itself is scanned: background points on the outer sheet in front of B2
    k = model.bay("B2").corners
    on_sheet = (
        (np.abs(tls.xyz[:, 1] - (k[2, 1] + 0.15)) < 0.01)
        & (tls.xyz[:, 0] > k[0, 0] + 0.1)
        & (tls.xyz[:, 0] < k[1, 0] - 0.1)
        & (tls.xyz[:, 2] > 0.1)
    )
    assert on_sheet.sum() > 1000
    assert np.all(tls["label"][on_sheet] == SemanticClass.BACKGROUND)
    assert np.all(tls["component"][on_sheet] == -1)


def test_lift_station_never_stands_in_a_sheeted_bay(model: ScaffoldModel, site: Site) -> None:
    def in_bay(p: np.ndarray, bay: str) -> bool:
        k = model.bay(bay).corners
        return bool(k[0, 0] < p[0] < k[1, 0] and k[0, 1] < p[1] < k[2, 1])

    # unsheeted, the lift station stands in B3 (nearest the middle); sheeted, it moves out
    plain = default_stations(build_site(model, rng=1, clutter=False, people=False))
    assert len(plain) == 3
    assert in_bay(plain[-1], "B3")
    moved = default_stations(build_site(model, rng=1, sheeted_bays=["B3"]))
    assert len(moved) == 3
    assert not in_bay(moved[-1], "B3")
    assert in_bay(moved[-1], "B2")
    assert moved[-1][2] == pytest.approx(plain[-1][2])
    fixture = default_stations(site)
    assert len(fixture) == 3
    assert not in_bay(fixture[-1], "B2")
    # every working bay sheeted: no lift station at all
    closed = build_site(model, rng=1, sheeted_bays=["B1", "B2", "B3"], clutter=False)
    assert len(default_stations(closed)) == 2


@pytest.mark.slow
def test_slam_sees_no_deck_of_the_sheeted_bay(
    model: ScaffoldModel, site: Site, slam: PointCloud
) -> None:
    path = default_path(site)
    assert np.all(path[:, 1] > model.bay("B2").corners[2, 1] + 0.15 + 1.0)  # walks outside
    for lift in (1, 2):
        hidden = _counts(slam, model, "B2", lift)
        assert hidden["platform"] == 0
        assert hidden["toe_board"] == 0
        assert hidden["guardrail"] + hidden["ledger"] <= 40, hidden
        for bay in ("B1", "B3"):
            assert _counts(slam, model, bay, lift)["platform"] > 100


def test_simulate_passes_sheeted_bays_to_the_truth() -> None:
    from scaffscan.pipeline import simulate

    scan = simulate(
        n_bays=2, n_lifts=1, stair=False, sheeted_bays=["B1"], resolution_deg=1.0, rng=1
    )
    assert scan.truth.metadata["sheeted_bays"] == ["B1"]
    n = points_per_component(scan.cloud, scan.truth)
    decks = {c.bay: n[c.id] for c in scan.truth.of_kind(ComponentKind.PLATFORM)}
    assert decks["B1"] == 0
    assert decks["B2"] > 0
    with pytest.raises(InvalidInputError, match="'B7'"):
        simulate(n_bays=2, n_lifts=1, sheeted_bays=["B7"], rng=1)
