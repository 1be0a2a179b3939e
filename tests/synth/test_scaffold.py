"""The parametric system scaffold: counts, geometry and the spec, from first principles."""

from __future__ import annotations

import itertools
import json

import numpy as np
import pytest

from scaffscan.errors import InvalidInputError
from scaffscan.model import TUBE_DIAMETER, Board, ComponentKind, Report, Stair, Tube
from scaffscan.synth import STANDARD_BAY_SIZES, generate_scaffold, stair_stringers, stair_treads

R = TUBE_DIAMETER / 2


def _expected_counts(n_bays: int, n_lifts: int, stair: bool, base: bool = True) -> dict[str, int]:
    s = 1 if stair else 0
    columns = n_bays + 1 + s
    levels = n_lifts + (1 if base else 0)
    return {
        "upright": 2 * columns,
        "base_plate": 2 * columns,
        "ledger": 2 * (n_bays + s) * levels,
        "transom": columns * levels,
        # top and mid rail on the outer side of every bay, and across both ends, every lift
        "guardrail": n_lifts * (2 * (n_bays + s) + 2 * 2),
        "platform": n_bays * n_lifts,
        # outer side of every working deck, and the run's ends that are working bays
        "toe_board": n_lifts * (n_bays + (2 - s)),
        "brace": len(range(1, n_bays + s + 1, 3)) * n_lifts,
        "raker": 2,
        **({"stair": n_lifts} if stair else {}),
    }


@pytest.mark.parametrize(
    ("n_bays", "n_lifts", "stair"), [(1, 1, False), (3, 2, True), (6, 3, True), (5, 4, False)]
)
def test_counts_per_kind(n_bays: int, n_lifts: int, stair: bool) -> None:
    m = generate_scaffold(n_bays=n_bays, n_lifts=n_lifts, stair=stair)
    assert m.counts() == _expected_counts(n_bays, n_lifts, stair)
    assert len(m.bays) == n_bays + (1 if stair else 0)


def test_counts_without_base_ledgers_braces_rakers() -> None:
    m = generate_scaffold(n_bays=2, n_lifts=2, base_ledger_height=None, braces=(), rakers=())
    want = _expected_counts(2, 2, True, base=False)
    del want["brace"], want["raker"]
    assert m.counts() == want


def test_ids_are_readable_and_placed() -> None:
    m = generate_scaffold(n_bays=3, n_lifts=2)
    prefix = {
        "upright": "U",
        "base_plate": "BP",
        "ledger": "L",
        "transom": "T",
        "guardrail": "G",
        "brace": "BR",
        "raker": "R",
        "platform": "P",
        "toe_board": "TB",
        "stair": "S",
    }
    bay_ids = {b.id for b in m.bays}
    assert len(m)
    for c in m:
        assert c.id.startswith(prefix[c.kind.value])
        assert c.id[len(prefix[c.kind.value]) :].isdigit()
        if c.kind in ("ledger", "guardrail", "platform", "toe_board", "brace", "stair"):
            assert c.bay in bay_ids
            assert c.lift is not None
    assert [b.id for b in m.bays] == ["B1", "B2", "B3", "B4"]


def test_frame_uprights_and_base_plates() -> None:
    m = generate_scaffold(n_bays=2, n_lifts=2, bay_width=1.09, wall_gap=0.25)
    top = 2 * 2.0 + 1.0
    assert m.of_kind("upright")
    for u in m.of_kind("upright"):
        t = u.shape
        assert isinstance(t, Tube)
        assert t.tilt_deg == 0.0
        assert t.start[2] == pytest.approx(0.15)
        assert top < t.end[2] < top + 0.1
        want_y = 0.25 if u.attrs["side"] == "inner" else 0.25 + 1.09
        assert t.start[1] == pytest.approx(want_y)
    plates = {bp.attrs["upright"]: bp for bp in m.of_kind("base_plate")}
    assert len(plates) == len(m.of_kind("upright"))
    for uid, bp in plates.items():
        b = bp.shape
        assert isinstance(b, Board)
        assert b.length == pytest.approx(0.15)
        assert b.thickness == pytest.approx(0.006)
        assert b.tilt_deg == 0.0
        np.testing.assert_allclose(b.centre[:2], m[uid].shape.centre[:2])  # type: ignore[union-attr]


def test_ledgers_transoms_match_bays_with_per_bay_lengths() -> None:
    lengths = [2.07, 1.57, 3.07]
    m = generate_scaffold(n_bays=3, n_lifts=2, bay_length=lengths, stair=False)
    assert [round(b.length, 9) for b in m.bays] == lengths
    assert m.of_kind("ledger")
    assert m.of_kind("transom")
    for c in m.of_kind("ledger"):
        t = c.shape
        assert isinstance(t, Tube)
        assert t.direction[0] == pytest.approx(1.0)
        assert t.length == pytest.approx(m.bay(c.bay).length)  # type: ignore[arg-type]
    for c in m.of_kind("transom"):
        assert c.shape.length == pytest.approx(0.73)  # type: ignore[union-attr]
        assert abs(c.shape.direction[1]) == pytest.approx(1.0)  # type: ignore[union-attr]
    ledger_z = sorted({round(float(c.shape.start[2]), 6) for c in m.of_kind("ledger")})  # type: ignore[union-attr]
    assert ledger_z == pytest.approx([0.5, 2.0 - R, 4.0 - R])


def test_platforms_at_lift_levels_with_planks_inside() -> None:
    m = generate_scaffold(n_bays=2, n_lifts=3, bay_width=1.09, stair=False)
    assert m.bays
    for bay in m.bays:
        assert [lf.lift for lf in bay.lifts] == [1, 2, 3]
        for lf in bay.lifts:
            assert lf.z == pytest.approx(2.0 * lf.lift)
            p = m[lf.platform]  # type: ignore[index]
            assert (p.bay, p.lift) == (bay.id, lf.lift)
            b = p.shape
            assert isinstance(b, Board)
            np.testing.assert_allclose(b.corners[:, 2], lf.z)  # top face on the deck level
            assert len(b.planks) == 3 == p.attrs["planks"]
            lo, hi = b.corners.min(axis=0), b.corners.max(axis=0)
            ys = []
            for plank in b.planks:
                assert plank.width == pytest.approx(0.32)
                assert np.all(plank.corners >= lo - 1e-9)
                assert np.all(plank.corners <= hi + 1e-9)
                ys.append((plank.corners[:, 1].min(), plank.corners[:, 1].max()))
            ys.sort()
            gaps = [b0 - a1 for (_, a1), (b0, _) in itertools.pairwise(ys)]
            assert gaps
            assert all(0.005 <= g <= 0.02 for g in gaps)
            # the deck stays between the uprights' faces
            assert lo[0] >= bay.corners[0, 0] + R - 1e-9
            assert lo[1] >= bay.corners[0, 1] + R


@pytest.mark.parametrize(
    ("bay_width", "plank_width", "n"), [(0.73, 0.32, 2), (1.09, 0.32, 3), (1.09, 0.225, 4)]
)
def test_planks_fill_the_width(bay_width: float, plank_width: float, n: int) -> None:
    m = generate_scaffold(
        n_bays=1, n_lifts=1, stair=False, bay_width=bay_width, plank_width=plank_width
    )
    assert len(m.of_kind("platform")[0].shape.planks) == n  # type: ignore[union-attr]


def test_guardrails_and_toe_boards_above_each_deck() -> None:
    m = generate_scaffold(n_bays=3, n_lifts=2)
    y_out = 0.3 + 0.73
    assert m.bays
    for bay in m.bays:
        for lf in bay.lifts:
            rails = [g for g in m.of_kind("guardrail") if g.bay == bay.id and g.lift == lf.lift]
            outer = {g.attrs["rail"]: g.shape for g in rails if g.attrs["side"] == "outer"}
            assert outer["top"].start[2] - lf.z == pytest.approx(1.0)  # type: ignore[union-attr]
            assert outer["mid"].start[2] - lf.z == pytest.approx(0.5)  # type: ignore[union-attr]
            assert outer["top"].start[1] == pytest.approx(y_out)  # type: ignore[union-attr]
    ends = [g for g in m.of_kind("guardrail") if g.attrs["side"] == "end"]
    assert {g.bay for g in ends} == {"B1", "B4"}
    assert m.of_kind("toe_board")
    for tb in m.of_kind("toe_board"):
        b = tb.shape
        assert isinstance(b, Board)
        deck = m.bay(tb.bay).lifts[tb.lift - 1].z  # type: ignore[arg-type,operator]
        assert b.tilt_deg == pytest.approx(90.0)
        assert b.corners[:, 2].min() == pytest.approx(deck)
        assert b.corners[:, 2].max() - deck == pytest.approx(0.15)
        assert b.thickness == pytest.approx(0.03)
    # no toe-board closes the deck off from the stair bay at the end
    assert {tb.bay for tb in m.of_kind("toe_board") if tb.attrs["side"] == "end"} == {"B1"}


def test_braces_and_rakers() -> None:
    m = generate_scaffold(n_bays=5, n_lifts=2, stair=False, braces=(2, 5), rakers=(1, 3, 6))
    assert sorted({c.bay for c in m.of_kind("brace")}) == ["B2", "B5"]
    y_out = 1.03
    for c in m.of_kind("brace"):
        t = c.shape
        assert isinstance(t, Tube)
        assert t.start[1] == pytest.approx(y_out)
        assert t.end[1] == pytest.approx(y_out)
        assert 20 < t.tilt_deg < 70
    assert m.of_kind("raker")
    for c in m.of_kind("raker"):
        t = c.shape
        assert isinstance(t, Tube)
        assert min(t.start[2], t.end[2]) == 0.0
        assert max(t.start[1], t.end[1]) > y_out + 1.0  # outside the footprint
    assert sorted(c.attrs["column"] for c in m.of_kind("raker")) == [1, 3, 6]


@pytest.mark.parametrize("position", ["start", "end"])
def test_stair_bay_flights(position: str) -> None:
    m = generate_scaffold(n_bays=2, n_lifts=3, stair_position=position)  # type: ignore[arg-type]
    stair_bays = [b for b in m.bays if b.stair is not None]
    assert len(stair_bays) == 1
    sb = stair_bays[0]
    assert sb.id == ("B1" if position == "start" else "B3")
    assert all(lf.platform is None for lf in sb.lifts)
    assert sb.length == pytest.approx(2.57)
    flights = m.of_kind("stair")
    assert [f.lift for f in flights] == [1, 2, 3]
    assert {f.bay for f in flights} == {sb.id}
    assert sb.stair == flights[0].id
    lo, hi = sb.corners.min(axis=0), sb.corners.max(axis=0)
    dirs = []
    for f in flights:
        s = f.shape
        assert isinstance(s, Stair)
        assert s.rise * (s.n_steps + 1) == pytest.approx(2.0)
        assert s.n_steps == 9
        assert s.rise == pytest.approx(0.2)
        assert s.going == pytest.approx(0.25)
        run = np.linalg.norm((s.corners[3] - s.corners[0])[:2])
        assert s.going * (s.n_steps + 1) == pytest.approx(run)
        assert s.corners[0, 2] == pytest.approx(2.0 * (f.lift - 1))  # type: ignore[operator]
        assert s.corners[3, 2] == pytest.approx(2.0 * f.lift)  # type: ignore[operator]
        assert np.all(s.corners[:, :2] > lo[:2])
        assert np.all(s.corners[:, :2] < hi[:2])
        treads = stair_treads(s)
        assert treads.shape == (9, 3)
        np.testing.assert_allclose(np.diff(treads[:, 2]), 0.2)
        np.testing.assert_allclose(np.linalg.norm(np.diff(treads[:, :2], axis=0), axis=1), 0.25)
        assert stair_stringers(s).shape == (2, 2, 3)
        assert f.attrs["tread_size"][1] < s.going
        dirs.append(float(s.direction[0]))
    assert dirs[0] == -dirs[1] == dirs[2]  # flights alternate
    # the first flight climbs towards the working bays
    assert dirs[0] == (1.0 if position == "start" else -1.0)


def test_stair_fits_by_shortening_going_or_refuses() -> None:
    m = generate_scaffold(n_bays=1, n_lifts=1, lift_height=2.6)
    s = m.of_kind("stair")[0].shape
    assert isinstance(s, Stair)
    assert s.rise * (s.n_steps + 1) == pytest.approx(2.6)
    assert s.going * (s.n_steps + 1) < 2.57 - TUBE_DIAMETER
    with pytest.raises(InvalidInputError, match="stair_bay_length"):
        generate_scaffold(n_bays=1, n_lifts=1, lift_height=2.6, going=0.25)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"n_bays": 0}, "n_bays"),
        ({"n_bays": 51}, "n_bays"),
        ({"n_lifts": 21}, "n_lifts"),
        ({"n_bays": 2.5}, "integer"),
        ({"bay_length": 2.0}, "standard ledger size"),
        ({"bay_length": [2.07, 2.07]}, "one value per working bay"),
        ({"bay_width": -0.73}, "bay_width"),
        ({"lift_height": 0.0}, "lift_height"),
        ({"braces": [99]}, "braces"),
        ({"stair_position": "middle"}, "stair_position"),
    ],
)
def test_validation(kwargs: dict[str, object], match: str) -> None:
    with pytest.raises(InvalidInputError, match=match):
        generate_scaffold(**kwargs)  # type: ignore[arg-type]


def test_special_sizes_when_asked() -> None:
    m = generate_scaffold(n_bays=1, n_lifts=1, bay_length=2.0, standard_sizes=False, stair=False)
    assert m.bays[0].length == pytest.approx(2.0)
    assert 3.07 in STANDARD_BAY_SIZES


def test_spec_rebuilds_the_model_and_is_json() -> None:
    m = generate_scaffold(n_bays=3, n_lifts=2, bay_length=[2.07, 2.57, 1.09])
    spec = m.metadata["spec"]
    again = generate_scaffold(**json.loads(json.dumps(spec)))
    assert [c.id for c in again] == [c.id for c in m]
    for a, b in zip(again, m, strict=True):
        pa = a.shape.axis if isinstance(a.shape, Tube) else a.shape.corners
        pb = b.shape.axis if isinstance(b.shape, Tube) else b.shape.corners
        np.testing.assert_array_equal(pa, pb)
    json.dumps(Report(model=m).to_dict())


def test_jitter_is_seeded() -> None:
    a = generate_scaffold(n_bays=2, n_lifts=1, jitter=0.005, rng=7)
    b = generate_scaffold(n_bays=2, n_lifts=1, jitter=0.005, rng=7)
    c = generate_scaffold(n_bays=2, n_lifts=1, jitter=0.005, rng=8)
    ua, ub, uc = (np.array([u.shape.start for u in m.of_kind("upright")]) for m in (a, b, c))  # type: ignore[union-attr]
    np.testing.assert_array_equal(ua, ub)
    assert not np.array_equal(ua, uc)
    nominal = np.array(
        [u.shape.start for u in generate_scaffold(n_bays=2, n_lifts=1).of_kind("upright")]  # type: ignore[union-attr]
    )
    assert 0 < np.abs(ua - nominal).max() < 0.05
    assert generate_scaffold(n_bays=2, n_lifts=1, rng=1).counts() == a.counts()
    assert all(c.kind is not ComponentKind.UPRIGHT or c.shape.tilt_deg == 0 for c in a)  # type: ignore[union-attr]
