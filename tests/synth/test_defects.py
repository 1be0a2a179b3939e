"""Each defect changes exactly what it says, is recorded, composes and is seeded."""

from __future__ import annotations

import numpy as np
import pytest

from scaffscan.errors import InvalidInputError
from scaffscan.model import Board, ScaffoldModel, Stair, Tube
from scaffscan.synth import DEFECTS, generate_scaffold, inject_defect


@pytest.fixture(scope="module")
def model() -> ScaffoldModel:
    return generate_scaffold(n_bays=4, n_lifts=2)


def _ids(m: ScaffoldModel) -> set[str]:
    return {c.id for c in m}


def _record(m: ScaffoldModel) -> dict[str, object]:
    rec = m.metadata["defects"][-1]
    assert isinstance(rec, dict)
    return rec


def test_defect_names_are_fixed() -> None:
    assert DEFECTS == (
        "missing_platform",
        "tilted_platform",
        "oversized_bay",
        "missing_toe_board",
        "missing_guardrail",
        "missing_brace",
        "upright_out_of_plumb",
        "extra_stair_step",
        "missing_stair_step",
        "missing_member",
        "moved_upright",
    )


def test_unknown_defect_and_option(model: ScaffoldModel) -> None:
    with pytest.raises(InvalidInputError, match="missing_platform, tilted_platform"):
        inject_defect(model, "rusty_tube")
    with pytest.raises(InvalidInputError, match="angle_deg, hinge"):
        inject_defect(model, "tilted_platform", tilt=3)
    with pytest.raises(InvalidInputError, match="no brace in bay B2"):
        inject_defect(model, "missing_brace", bay="B2")
    with pytest.raises(InvalidInputError, match="no stair flight"):
        inject_defect(generate_scaffold(n_bays=1, n_lifts=1, stair=False), "extra_stair_step")


def test_missing_platform(model: ScaffoldModel) -> None:
    m = inject_defect(model, "missing_platform", bay="B2", lift=2, rng=0)
    pid = model.bay("B2").lifts[1].platform
    assert _ids(model) - _ids(m) == {pid}
    assert m.bay("B2").lifts[1].platform is None
    assert m.bay("B2").lifts[0].platform == model.bay("B2").lifts[0].platform
    assert len(m.of_kind("platform")) == len(model.of_kind("platform")) - 1
    rec = _record(m)
    assert rec == {
        "defect": "missing_platform",
        "bay": "B2",
        "lift": 2,
        "components": [pid],
        "value": None,
        "unit": None,
        "params": {},
    }
    assert model.bay("B2").lifts[1].platform == pid  # the input is untouched


def test_tilted_platform(model: ScaffoldModel) -> None:
    m = inject_defect(model, "tilted_platform", bay="B1", lift=1, angle_deg=10.0, hinge="outer")
    pid = model.bay("B1").lifts[0].platform
    assert pid is not None
    before, after = model[pid].shape, m[pid].shape
    assert isinstance(before, Board)
    assert isinstance(after, Board)
    assert after.tilt_deg == pytest.approx(10.0)
    # the outer long edge stays, the inner one drops; the planks go with the platform
    np.testing.assert_allclose(after.corners[2:], before.corners[2:], atol=1e-12)
    assert np.all(after.corners[:2, 2] < before.corners[:2, 2] - 0.05)
    assert all(p.tilt_deg == pytest.approx(10.0) for p in after.planks)
    assert after.length == pytest.approx(before.length)
    assert m[pid].attrs["defect"] == "tilted_platform"
    assert _record(m)["value"] == pytest.approx(10.0)
    changed = [c.id for c in m if c != model[c.id]]
    assert changed == [pid]
    random = inject_defect(model, "tilted_platform", rng=3)
    assert 5.0 <= _record(random)["value"] <= 15.0  # type: ignore[operator]


def test_oversized_bay_stretches_one_bay_and_moves_the_rest(model: ScaffoldModel) -> None:
    m = inject_defect(model, "oversized_bay", bay="B2", length=3.6)
    assert m.bay("B2").length == pytest.approx(3.6)
    delta = 3.6 - 2.07
    assert m.bay("B1").length == pytest.approx(2.07)
    assert m.bay("B3").length == pytest.approx(2.07)
    np.testing.assert_allclose(m.bay("B4").corners[:, 0], model.bay("B4").corners[:, 0] + delta)
    assert m.of_kind("ledger")
    assert m.of_kind("base_plate")
    for c in m.of_kind("ledger"):
        assert c.shape.length == pytest.approx(m.bay(c.bay).length)  # type: ignore[union-attr, arg-type]
    for c in m.of_kind("base_plate"):
        assert c.shape.length == pytest.approx(0.15)  # type: ignore[union-attr]
    p = m[m.bay("B2").lifts[0].platform]  # type: ignore[index]
    assert p.shape.length > 3.5  # type: ignore[union-attr]
    rec = _record(m)
    assert rec["value"] == 3.6
    assert rec["bay"] == "B2"
    kinds = {m[i].kind.value for i in rec["components"]}  # type: ignore[attr-defined]
    assert kinds == {"ledger", "guardrail", "platform", "toe_board"}
    assert m.metadata["spec"]["bay_length"][1] == 3.6
    assert model.metadata["spec"]["bay_length"][1] == 2.07
    # the stair bay moved but did not change
    s0, s1 = model.of_kind("stair")[0].shape, m.of_kind("stair")[0].shape
    assert isinstance(s0, Stair)
    assert isinstance(s1, Stair)
    np.testing.assert_allclose(s1.corners[:, 0], s0.corners[:, 0] + delta)
    with pytest.raises(InvalidInputError, match="length"):
        inject_defect(model, "oversized_bay", bay="B2", length=1.0)
    with pytest.raises(InvalidInputError, match="working bay"):
        inject_defect(model, "oversized_bay", bay="B5")  # the stair bay
    assert 3.5 <= _record(inject_defect(model, "oversized_bay", rng=1))["value"] <= 4.2  # type: ignore[operator]


def test_missing_toe_board(model: ScaffoldModel) -> None:
    m = inject_defect(model, "missing_toe_board", bay="B1", lift=2, side="end")
    gone = _ids(model) - _ids(m)
    assert len(gone) == 1
    (tb,) = gone
    assert model[tb].attrs["side"] == "end"
    assert model[tb].lift == 2
    assert _record(m)["components"] == [tb]


@pytest.mark.parametrize(("rail", "n"), [("top", 1), ("mid", 1), ("both", 2)])
def test_missing_guardrail(model: ScaffoldModel, rail: str, n: int) -> None:
    m = inject_defect(model, "missing_guardrail", bay="B3", lift=1, rail=rail, side="outer")
    gone = [model[i] for i in _ids(model) - _ids(m)]
    assert len(gone) == n
    assert all(g.kind.value == "guardrail" and g.bay == "B3" and g.lift == 1 for g in gone)
    assert all(g.attrs["side"] == "outer" for g in gone)
    assert {g.attrs["rail"] for g in gone} == ({"top", "mid"} if rail == "both" else {rail})
    assert sorted(_record(m)["components"]) == sorted(g.id for g in gone)  # type: ignore[type-var]


def test_missing_brace(model: ScaffoldModel) -> None:
    m = inject_defect(model, "missing_brace", rng=5)
    gone = _ids(model) - _ids(m)
    assert len(gone) == 1
    assert model[gone.pop()].kind.value == "brace"


def test_upright_out_of_plumb(model: ScaffoldModel) -> None:
    m = inject_defect(model, "upright_out_of_plumb", rng=2)
    rec = _record(m)
    (uid,) = rec["components"]  # type: ignore[misc]
    before, after = model[uid].shape, m[uid].shape
    assert isinstance(before, Tube)
    assert isinstance(after, Tube)
    assert after.tilt_deg >= 2.0
    assert rec["value"] == pytest.approx(after.tilt_deg)
    np.testing.assert_array_equal(after.start, before.start)
    assert after.length == pytest.approx(before.length)
    assert after.end[1] >= before.end[1] - 1e-9  # leans away from the wall or along it
    assert uid in m.bay(rec["bay"]).uprights  # type: ignore[arg-type]
    assert [c.id for c in m if c != model[c.id]] == [uid]
    exact = inject_defect(model, "upright_out_of_plumb", upright="U3", tilt_deg=3.0, azimuth_deg=90)
    t = exact["U3"].shape
    assert isinstance(t, Tube)
    assert t.tilt_deg == pytest.approx(3.0)
    assert t.direction[1] > 0
    assert t.direction[0] == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize(
    ("defect", "change"), [("extra_stair_step", 1), ("missing_stair_step", -1)]
)
def test_stair_steps(model: ScaffoldModel, defect: str, change: int) -> None:
    m = inject_defect(model, defect, lift=2)
    rec = _record(m)
    (sid,) = rec["components"]  # type: ignore[misc]
    before, after = model[sid].shape, m[sid].shape
    assert isinstance(before, Stair)
    assert isinstance(after, Stair)
    assert after.n_steps == before.n_steps + change
    assert rec["value"] == after.n_steps
    assert rec["lift"] == 2
    np.testing.assert_array_equal(after.corners, before.corners)
    climb = after.corners[3, 2] - after.corners[0, 2]
    run = np.linalg.norm((after.corners[3] - after.corners[0])[:2])
    assert after.rise * (after.n_steps + 1) == pytest.approx(climb)
    assert after.going * (after.n_steps + 1) == pytest.approx(run)


def test_defects_compose_and_are_seeded(model: ScaffoldModel) -> None:
    def run(seed: int) -> ScaffoldModel:
        m, rng = model, np.random.default_rng(seed)
        for name in DEFECTS:
            m = inject_defect(m, name, rng=rng)
        return m

    a, b, c = run(11), run(11), run(12)
    assert [r["defect"] for r in a.metadata["defects"]] == list(DEFECTS)
    assert a.metadata["defects"] == b.metadata["defects"]
    assert a.metadata["defects"] != c.metadata["defects"]
    assert model.metadata["defects"] == []
    # the components changed in place carry the defect (none of them was removed later)
    for rec in a.metadata["defects"]:
        if rec["defect"] in ("tilted_platform", "extra_stair_step", "moved_upright"):
            assert all(i in a for i in rec["components"])


@pytest.mark.parametrize("kind", ["ledger", "transom", "guardrail", "brace", "upright"])
def test_missing_member_removes_one_tube_of_the_kind(model: ScaffoldModel, kind: str) -> None:
    m = inject_defect(model, "missing_member", kind=kind, rng=4)
    gone = _ids(model) - _ids(m)
    assert len(gone) == 1
    (cid,) = gone
    assert model[cid].kind.value == kind
    assert len(m) == len(model) - 1
    rec = _record(m)
    assert rec["components"] == [cid]
    assert rec["params"] == {"kind": kind}
    assert rec["value"] is None
    assert rec["bay"] is not None
    assert [c for c in m if c != model[c.id]] == []  # nothing else changes


def test_missing_member_default_and_restrictions(model: ScaffoldModel) -> None:
    kinds = set()
    for seed in range(12):
        m = inject_defect(model, "missing_member", rng=seed)
        (cid,) = _ids(model) - _ids(m)
        kinds.add(model[cid].kind.value)
    assert kinds == {"ledger", "transom", "brace"}
    b2 = model.bay("B2")
    cols = {model[u].attrs["column"] for u in b2.uprights}
    for seed in range(6):
        t = inject_defect(model, "missing_member", kind="transom", bay="B2", lift=1, rng=seed)
        (cid,) = _ids(model) - _ids(t)
        assert model[cid].attrs["column"] in cols
        assert model[cid].lift == 1
        u = inject_defect(model, "missing_member", kind="upright", bay="B2", lift=1, rng=seed)
        (uid,) = _ids(model) - _ids(u)
        assert uid in b2.uprights
        assert _record(u)["lift"] is None
    g = inject_defect(model, "missing_member", kind="guardrail", bay="B3", lift=2, rng=0)
    (gid,) = _ids(model) - _ids(g)
    assert (model[gid].bay, model[gid].lift) == ("B3", 2)
    assert _record(g)["bay"] == "B3"
    with pytest.raises(InvalidInputError, match="kind must be one of"):
        inject_defect(model, "missing_member", kind="platform")
    with pytest.raises(InvalidInputError, match="no brace in bay B2"):
        inject_defect(model, "missing_member", kind="brace", bay="B2")


def test_moved_upright_drags_the_ends_that_join_it(model: ScaffoldModel) -> None:
    # U5, U6: column 3, between B2 and B3 (both 2.07 m long)
    m = inject_defect(model, "moved_upright", upright="U5", offset=0.3)
    rec = _record(m)
    assert rec["value"] == pytest.approx(0.3)
    assert rec["unit"] == "m"
    assert rec["components"][0] == "U5"  # type: ignore[index]
    before, after = model["U5"].shape, m["U5"].shape
    assert isinstance(before, Tube)
    assert isinstance(after, Tube)
    np.testing.assert_allclose(after.start - before.start, [0.3, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(after.end - before.end, [0.3, 0.0, 0.0], atol=1e-12)
    followers = set(rec["components"][1:])  # type: ignore[index]
    kinds = {m[i].kind.value for i in followers}
    assert {"ledger", "transom"} <= kinds
    n_levels = 3  # the base ledger frame and two lifts
    ledgers = [m[i] for i in followers if m[i].kind.value == "ledger"]
    assert len(ledgers) == 2 * n_levels  # one each side, inner line only
    for c in ledgers:
        old, new = model[c.id].shape, c.shape
        assert isinstance(old, Tube)
        assert isinstance(new, Tube)
        grow = 0.3 if c.bay == "B2" else -0.3
        assert new.length == pytest.approx(old.length + grow)
    changed = {c.id for c in m if c != model[c.id]}
    plate = next(c.id for c in model.of_kind("base_plate") if c.attrs["upright"] == "U5")
    assert changed == {"U5", plate} | followers
    assert all(model[i].kind.value not in ("platform", "toe_board", "stair") for i in changed)
    assert m.bay("B2").corners[1, 0] == pytest.approx(model.bay("B2").corners[1, 0] + 0.3)
    assert m.bay("B3").corners[0, 0] == pytest.approx(model.bay("B3").corners[0, 0] + 0.3)


def test_moved_upright_default_offset_and_limits(model: ScaffoldModel) -> None:
    for seed in range(8):
        rec = _record(inject_defect(model, "moved_upright", bay="B2", rng=seed))
        assert 0.2 <= abs(rec["value"]) <= 0.4  # type: ignore[arg-type]
        assert rec["components"][0] in model.bay("B2").uprights  # type: ignore[index]
    with pytest.raises(InvalidInputError, match="offset"):
        inject_defect(model, "moved_upright", upright="U5", offset=1.5)
    with pytest.raises(InvalidInputError, match="not an upright"):
        inject_defect(model, "moved_upright", upright="L1")
