"""check_compliance on truth-versus-perturbed models with clouds sampled from the as-built."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from scaffscan.cloud import PointCloud
from scaffscan.compliance import (
    Compliance,
    ComplianceTolerances,
    Verdict,
    check_compliance,
)
from scaffscan.errors import InvalidInputError
from scaffscan.geometry import RigidTransform
from scaffscan.model import Board, Component, ComponentKind, ScaffoldModel, Stair, Tube
from scaffscan.synth import generate_scaffold, inject_defect
from scaffscan.typing import FloatArray


@pytest.fixture(scope="module")
def design() -> ScaffoldModel:
    return generate_scaffold(n_bays=3, n_lifts=2, stair=True, rng=1)


def _as_built(
    model: ScaffoldModel, rng: np.random.Generator, jitter: float = 0.004
) -> ScaffoldModel:
    """The model with detector-like ids (d1, d2, ...) and a few mm of jitter on every point."""
    comps = []
    for k, c in enumerate(model):
        s = c.shape
        if isinstance(s, Tube):
            a, b = s.axis + rng.normal(0, jitter, (2, 3))
            new: Tube | Board | Stair = replace(s, start=a, end=b)
        elif isinstance(s, Board):
            new = replace(s, corners=s.corners + rng.normal(0, jitter, 3), planks=())
        else:
            new = replace(s, corners=s.corners + rng.normal(0, jitter, 3))
        comps.append(replace(c, id=f"d{k}", shape=new))
    return replace(model, components=tuple(comps), bays=())


def _without(design: ScaffoldModel, built: ScaffoldModel, cid: str) -> ScaffoldModel:
    """``built`` (made by :func:`_as_built`, one component per designed one, in order) without
    the counterpart of the designed component ``cid``."""
    k = design.index_of(cid)
    return ScaffoldModel([c for i, c in enumerate(built) if i != k])


def _cloud(model: ScaffoldModel, rng: np.random.Generator, *, wall: bool = True) -> PointCloud:
    """Points on every component's surface (tubes: around the axis; boards, stairs: a grid),
    and the building wall behind the scaffold (the plane y = 0 of the simulator's frame)."""
    parts = []
    if wall:
        ends = np.concatenate(
            [c.shape.axis if isinstance(c.shape, Tube) else c.shape.corners for c in model]
        )
        lo, hi = ends.min(axis=0), ends.max(axis=0)
        n = int((hi[0] - lo[0] + 1) * (hi[2] + 1) / 0.03**2)
        xs = rng.uniform(lo[0] - 0.5, hi[0] + 0.5, n)
        zs = rng.uniform(0.0, hi[2] + 1.0, n)
        parts.append(np.c_[xs, np.zeros(n), zs])
    for c in model:
        s = c.shape
        if isinstance(s, Tube):
            n = max(int(s.length / 0.01), 2)
            t = rng.uniform(0, 1, n)
            phi = rng.uniform(0, 2 * np.pi, n)
            d = s.direction
            e1 = np.cross(d, [0.0, 0.0, 1.0] if abs(d[2]) < 0.9 else [1.0, 0.0, 0.0])
            e1 /= np.linalg.norm(e1)
            e2 = np.cross(d, e1)
            r = s.diameter / 2
            parts.append(
                s.start
                + t[:, None] * (s.end - s.start)
                + r * (np.cos(phi)[:, None] * e1 + np.sin(phi)[:, None] * e2)
            )
        else:
            o, a, b = s.corners[0], s.corners[1] - s.corners[0], s.corners[3] - s.corners[0]
            n = max(int(np.linalg.norm(a) * np.linalg.norm(b) / 0.02**2), 4)
            u, v = rng.uniform(0, 1, (2, n))
            parts.append(o + u[:, None] * a + v[:, None] * b)
    xyz = np.concatenate(parts)
    return PointCloud(xyz + rng.normal(0, 0.002, xyz.shape))


def _statuses(result: Compliance) -> dict[str, Verdict]:
    return {i.design_id: i.status for i in result.items if i.design_id is not None}


def test_identical_scaffold_is_all_present(design: ScaffoldModel) -> None:
    rng = np.random.default_rng(3)
    built = _as_built(design, rng)
    result = check_compliance(design, built, _cloud(built, rng))
    assert len(result.items) == len(design)
    assert all(i.status is Verdict.PRESENT for i in result.items)
    item = result.by_design["L5"]
    assert item.as_built == "d" + str(design.index_of("L5"))
    assert item.deviation["position"] < 0.02
    assert set(item.tolerance) == {"position", "length", "orientation_deg"}
    rows = {r["kind"]: r for r in result.summary()}
    assert rows["ledger"] == {
        "kind": "ledger",
        "design": 24,
        "detected": 24,
        "matched": 24,
        "present": 24,
        "deviates": 0,
        "missing": 0,
        "not_observed": 0,
        "extra": 0,
    }


def test_removed_components_are_missing_where_the_surroundings_were_seen(
    design: ScaffoldModel,
) -> None:
    rng = np.random.default_rng(4)
    built = _as_built(design, rng)
    gone = {"L5", "P2", "TB7", "G8", "BR3", "T1"}
    kept = ScaffoldModel([c for c, d in zip(built, design, strict=True) if d.id not in gone])
    result = check_compliance(design, kept, _cloud(kept, rng))
    status = _statuses(result)
    for cid in gone:
        item = result.by_design[cid]
        assert status[cid] is Verdict.MISSING, item.message
        assert item.evidence["place_coverage"] <= 0.08
        assert item.evidence["surround_coverage"] >= 0.4
        assert item.as_built is None
    assert sum(s is Verdict.MISSING for s in status.values()) == len(gone)
    assert not result.of_status(Verdict.EXTRA)


def test_a_removed_upright_is_missing_though_its_members_still_meet_there(
    design: ScaffoldModel,
) -> None:
    # the ledgers and transoms that met the upright are left in place (as the simulator's
    # missing_member leaves them), their ends standing in the upright's place at every node;
    # those joints are left out of the place as a tube's own ends are (measured: without
    # that, 14 % of c-5x3-tls's U6 held points and it was not_observed)
    rng = np.random.default_rng(5)
    built = _as_built(design, rng)
    up = [c for c in design if c.kind is ComponentKind.UPRIGHT]
    gone = sorted(up, key=lambda c: float(c.shape.start[0]))[len(up) // 2].id
    kept = ScaffoldModel([c for c, d in zip(built, design, strict=True) if d.id != gone])
    result = check_compliance(design, kept, _cloud(kept, rng))
    item = result.by_design[gone]
    assert item.status is Verdict.MISSING, item.message
    assert item.evidence["shared_pieces"] > 0
    assert item.evidence["place_coverage"] <= 0.08
    assert sum(i.status is Verdict.MISSING for i in result.items) == 1


def test_without_anything_behind_a_removed_toe_board_is_not_observed(
    design: ScaffoldModel,
) -> None:
    # a free-standing scaffold: nothing behind the place shows the line of sight was open
    rng = np.random.default_rng(4)
    built = _as_built(design, rng)
    kept = ScaffoldModel([c for c, d in zip(built, design, strict=True) if d.id != "TB7"])
    item = check_compliance(design, kept, _cloud(kept, rng, wall=False)).by_design["TB7"]
    assert item.status is Verdict.NOT_OBSERVED
    assert item.evidence["see_through"] < 0.5
    assert "saw through" in item.message


def test_points_without_a_component_are_not_observed_not_missing(design: ScaffoldModel) -> None:
    rng = np.random.default_rng(5)
    built = _as_built(design, rng)
    cloud = _cloud(built, rng)  # the points of L12 stay: something is there, unresolved
    keep = [c for c, d in zip(built, design, strict=True) if d.id != "L12"]
    item = check_compliance(design, ScaffoldModel(keep), cloud).by_design["L12"]
    assert item.status is Verdict.NOT_OBSERVED
    assert item.evidence["place_coverage"] > 0.9


def test_an_unseen_bay_is_not_observed(design: ScaffoldModel) -> None:
    rng = np.random.default_rng(6)
    built = _as_built(design, rng)
    cloud = _cloud(built, rng)
    # nothing of bay B2 (x 2.07..4.14) was scanned or detected: as if wrapped in sheeting
    x = cloud.xyz[:, 0]
    cloud = cloud.select((x < 2.1) | (x > 4.11))
    b2 = {c.id for c in design if c.bay == "B2"}
    assert b2
    keep = [c for c, d in zip(built, design, strict=True) if d.id not in b2]
    result = check_compliance(design, ScaffoldModel(keep), cloud)
    for cid in b2:
        assert result.by_design[cid].status is Verdict.NOT_OBSERVED, cid
    assert not result.of_status(Verdict.MISSING)


def test_longer_bay_stretches_its_members_and_moves_nothing_else(design: ScaffoldModel) -> None:
    rng = np.random.default_rng(7)
    erected = inject_defect(design, "oversized_bay", bay="B2", length=3.8, rng=1)
    stretched = set(erected.metadata["defects"][0]["components"])
    assert stretched
    built = _as_built(erected, rng)
    result = check_compliance(design, built, _cloud(built, rng))
    assert not result.of_status(Verdict.MISSING)
    assert not result.of_status(Verdict.EXTRA)
    for cid in stretched:
        item = result.by_design[cid]
        assert item.status is Verdict.DEVIATES, cid
        assert "length" in item.exceeded
        assert item.deviation["length"] == pytest.approx(1.73, abs=0.05)
    # members beyond the long bay are where their anchors say: present
    for cid in ("L5", "L6", "G3", "P3", "TB3", "S1"):
        assert result.by_design[cid].status is Verdict.PRESENT, cid
    # the uprights beyond show the shift
    beyond = result.by_design["U7"]
    assert beyond.status is Verdict.DEVIATES
    assert beyond.deviation["position"] == pytest.approx(1.73, abs=0.02)


def test_moved_upright_and_its_ledgers_deviate(design: ScaffoldModel) -> None:
    rng = np.random.default_rng(8)
    move = np.array([0.3, 0.0, 0.0])
    x0 = design["U5"].shape.start[:2]
    comps = []
    for c in design:
        s = c.shape
        if c.id == "U5":
            s = replace(s, start=s.start + move, end=s.end + move)
        elif isinstance(s, Tube) and c.kind in (ComponentKind.LEDGER, ComponentKind.TRANSOM):
            ends = [p + move if np.linalg.norm(p[:2] - x0) < 0.05 else p for p in s.axis]
            s = replace(s, start=ends[0], end=ends[1])
        comps.append(replace(c, shape=s))
    erected = replace(design, components=tuple(comps))
    built = _as_built(erected, rng)
    result = check_compliance(design, built, _cloud(built, rng))
    up = result.by_design["U5"]
    assert up.status is Verdict.DEVIATES
    assert up.exceeded == ("position",)
    assert up.deviation["position"] == pytest.approx(0.3, abs=0.02)
    for cid, sign in (("L3", 1), ("L11", 1), ("L5", -1), ("L13", -1)):
        item = result.by_design[cid]
        assert item.status is Verdict.DEVIATES, cid
        assert item.exceeded == ("length",)
        assert item.deviation["length"] == pytest.approx(sign * 0.3, abs=0.02)
    assert result.by_design["U6"].status is Verdict.PRESENT
    assert not result.of_status(Verdict.MISSING)
    assert not result.of_status(Verdict.EXTRA)


@pytest.mark.parametrize(
    ("defect", "kind", "key"),
    [
        ("upright_out_of_plumb", ComponentKind.UPRIGHT, "orientation_deg"),
        ("tilted_platform", ComponentKind.PLATFORM, "orientation_deg"),
        ("extra_stair_step", ComponentKind.STAIR, "steps"),
        ("missing_stair_step", ComponentKind.STAIR, "steps"),
    ],
)
def test_injected_deviation_has_the_right_kind(
    design: ScaffoldModel, defect: str, kind: ComponentKind, key: str
) -> None:
    rng = np.random.default_rng(9)
    erected = inject_defect(design, defect, rng=2)
    target = erected.metadata["defects"][0]["components"][0]
    built = _as_built(erected, rng)
    result = check_compliance(design, built, _cloud(built, rng))
    item = result.by_design[target]
    assert item.kind is kind
    assert item.status is Verdict.DEVIATES
    assert key in item.exceeded, item.message
    if key == "steps":
        assert abs(item.deviation["steps"]) == 1
    others = [i for i in result.items if i.design_id != target]
    assert all(i.status is Verdict.PRESENT for i in others), [
        i.message for i in others if i.status is not Verdict.PRESENT
    ]


def test_unknown_as_built_component_is_extra(design: ScaffoldModel) -> None:
    rng = np.random.default_rng(10)
    built = _as_built(design, rng)
    odd = replace(built.components[0], id="odd", shape=Tube([20, 5, 0], [20, 5, 2]))
    built = built.with_components([*built.components, odd])
    result = check_compliance(design, built, _cloud(built, rng))
    extra = result.of_status(Verdict.EXTRA)
    assert [(i.as_built, i.design_id) for i in extra] == [("odd", None)]
    assert np.allclose(extra[0].location, [20, 5, 1])
    assert result.items[-1] is extra[0]
    assert {r["kind"]: r["extra"] for r in result.summary()}["upright"] == 1


def test_tolerances_from_mapping_and_errors() -> None:
    tol = ComplianceTolerances.from_mapping({"position": 0.03, "steps": 1})
    assert tol.position == 0.03
    assert tol.steps == 1
    assert ComplianceTolerances.from_mapping(tol.to_dict()) == tol
    with pytest.raises(InvalidInputError, match=r"unknown compliance tolerance posn; allowed: "):
        ComplianceTolerances.from_mapping({"posn": 0.03})
    with pytest.raises(InvalidInputError, match="position"):
        ComplianceTolerances(position=-1)
    with pytest.raises(InvalidInputError, match="steps"):
        ComplianceTolerances(steps=0.5)  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError, match="tolerances must be a ComplianceTolerances"):
        check_compliance(
            ScaffoldModel(),
            ScaffoldModel(),
            PointCloud(np.zeros((0, 3))),
            tolerances={},  # type: ignore[arg-type]
        )


@pytest.mark.slow
def test_tighter_tolerance_turns_present_into_deviates(design: ScaffoldModel) -> None:
    rng = np.random.default_rng(11)
    built = _as_built(design, rng, jitter=0.01)
    cloud = _cloud(built, rng)
    loose = check_compliance(design, built, cloud)
    tight = check_compliance(design, built, cloud, tolerances=ComplianceTolerances(position=0.001))
    assert len(tight.of_status(Verdict.DEVIATES)) > len(loose.of_status(Verdict.DEVIATES))
    item = next(i for i in tight.items if i.status is Verdict.DEVIATES)
    assert "position" in item.exceeded
    assert item.tolerance["position"] == 0.001


def test_to_dict_and_transformed(design: ScaffoldModel) -> None:
    rng = np.random.default_rng(12)
    built = _as_built(design, rng)
    result = check_compliance(design, built, _cloud(built, rng))
    d = result.to_dict()
    assert set(d) == {"tolerances", "items", "summary"}
    assert set(d["items"][0]) == {
        "design_id",
        "kind",
        "status",
        "location",
        "as_built",
        "deviation",
        "tolerance",
        "exceeded",
        "evidence",
        "bay",
        "lift",
        "message",
    }
    T = RigidTransform.from_matrix(
        [[0, -1, 0, 100.0], [1, 0, 0, 50.0], [0, 0, 1, 2.0], [0, 0, 0, 1]]
    )
    moved = result.transformed(T)
    assert np.allclose(moved.items[0].location, T.apply(result.items[0].location[None])[0])
    assert moved.items[0].deviation == result.items[0].deviation


def _shortened(c, by: float):
    """The component with its far end pulled back by ``by`` metres along its length."""
    s = c.shape
    if isinstance(s, Tube):
        return replace(c, shape=replace(s, end=s.end - by * s.direction))
    k = np.array(s.corners)
    e1 = k[1] - k[0]
    e1 /= np.linalg.norm(e1)
    k[1] -= by * e1
    k[2] -= by * e1
    return replace(c, shape=replace(s, corners=k, planks=()))


@pytest.mark.slow
@pytest.mark.parametrize("cid", ["P2", "U3"])
def test_a_component_resolved_in_part_is_measured_by_its_points(
    design: ScaffoldModel, cid: str
) -> None:
    rng = np.random.default_rng(13)
    built = _as_built(design, rng, jitter=0.0)
    k = design.index_of(cid)
    cloud = _cloud(built, rng)  # the points show the whole component
    short = built.with_components(
        [_shortened(c, 0.6) if i == k else c for i, c in enumerate(built.components)]
    )
    item = check_compliance(design, short, cloud).by_design[cid]
    assert item.status is Verdict.PRESENT, item.message
    assert abs(item.deviation["length"]) < 0.06
    # built short for real: the points end where the component ends
    item = check_compliance(design, short, _cloud(short, rng)).by_design[cid]
    assert item.status is Verdict.DEVIATES, item.message
    assert "length" in item.exceeded
    assert item.deviation["length"] == pytest.approx(-0.6, abs=0.06)


def test_a_tube_detected_in_two_pieces_is_one_present_component(design: ScaffoldModel) -> None:
    rng = np.random.default_rng(14)
    built = _as_built(design, rng, jitter=0.0)
    k = design.index_of("L5")
    s = built.components[k].shape
    mid = s.start + 0.45 * (s.end - s.start)
    first = replace(built.components[k], shape=replace(s, end=mid))
    second = replace(
        built.components[k], id="d_piece", shape=replace(s, start=mid + 0.1 * s.direction)
    )
    split = built.with_components(
        [*built.components[:k], first, *built.components[k + 1 :], second]
    )
    result = check_compliance(design, split, _cloud(built, rng))
    item = result.by_design["L5"]
    assert item.status is Verdict.PRESENT, item.message
    assert abs(item.deviation["length"]) < 0.06
    assert "d_piece" in item.message
    assert not result.of_status(Verdict.EXTRA)


@pytest.mark.slow
def test_a_removed_ledger_beside_an_unseen_deck_is_not_observed(design: ScaffoldModel) -> None:
    rng = np.random.default_rng(15)
    built = _as_built(design, rng, jitter=0.0)
    deck = next(c for c in design.of_kind("platform"))
    k = design.index_of(deck.id)
    lo, hi = deck.shape.corners.min(axis=0), deck.shape.corners.max(axis=0)
    # the inner ledger under the deck's edge
    ledger = next(
        c
        for c in design.of_kind("ledger")
        if abs(c.shape.start[2] - lo[2]) < 0.1
        and min(abs(c.shape.start[1] - lo[1]), abs(c.shape.start[1] - hi[1])) < 0.06
        and lo[0] - 0.1 <= c.centre[0] <= hi[0] + 0.1
    )
    gone = design.index_of(ledger.id)
    kept = ScaffoldModel([c for i, c in enumerate(built) if i != gone])
    seen = _cloud(kept, rng)
    item = check_compliance(design, kept, seen).by_design[ledger.id]
    assert item.status is Verdict.MISSING, item.message  # the deck's points are the deck's
    # the deck beside it not seen (nor detected): it could hide the ledger
    unseen = ScaffoldModel([c for i, c in enumerate(kept) if c.id != built.components[k].id])
    xyz = seen.xyz
    inside = ((xyz >= lo - [0.0, 0.0, 0.1]) & (xyz <= hi + [0.0, 0.0, 0.02])).all(axis=1)
    item = check_compliance(design, unseen, seen.select(~inside)).by_design[ledger.id]
    assert item.status is Verdict.NOT_OBSERVED, item.message
    assert item.evidence["neighbour_coverage"] < 0.4


@pytest.mark.slow
def test_a_detected_ledger_without_its_own_points_is_judged_by_its_place(
    design: ScaffoldModel,
) -> None:
    # a detector took the deck's edge for the ledger: the points at its place are the deck's,
    # so it is not confirmed; its place is then judged as with no match, and here it is empty
    # (none of its own points, seen through, surroundings seen): missing, not present
    rng = np.random.default_rng(16)
    built = _as_built(design, rng, jitter=0.0)
    deck = next(c for c in design.of_kind("platform"))
    lo, hi = deck.shape.corners.min(axis=0), deck.shape.corners.max(axis=0)
    ledger = next(
        c
        for c in design.of_kind("ledger")
        if abs(c.shape.start[2] - lo[2]) < 0.1
        and min(abs(c.shape.start[1] - lo[1]), abs(c.shape.start[1] - hi[1])) < 0.06
        and lo[0] - 0.1 <= c.centre[0] <= hi[0] + 0.1
    )
    gone = design.index_of(ledger.id)
    without = ScaffoldModel([c for i, c in enumerate(built) if i != gone])
    item = check_compliance(design, built, _cloud(without, rng)).by_design[ledger.id]
    assert item.status is Verdict.MISSING, item.message
    assert item.evidence["own_share"] < 0.3
    assert item.evidence["place_coverage"] <= 0.08
    assert item.as_built is None
    assert built.components[gone].id in item.message
    # with its own points it is present
    item = check_compliance(design, built, _cloud(built, rng)).by_design[ledger.id]
    assert item.status is Verdict.PRESENT, item.message
    assert item.evidence["own_share"] >= 0.3  # the evidence it was confirmed with


def test_a_deck_seen_only_from_below_is_not_missing(design: ScaffoldModel) -> None:
    # a scanner on the ground sees a deck's underside, a thickness below its corners' face
    rng = np.random.default_rng(17)
    built = _as_built(design, rng, jitter=0.0)
    k = design.index_of("P2")
    deck = design["P2"].shape
    rest = ScaffoldModel([c for i, c in enumerate(built) if i != k])
    under = _cloud(ScaffoldModel([design["P2"]]), rng, wall=False).xyz - [0, 0, deck.thickness]
    cloud = PointCloud(np.concatenate([_cloud(rest, rng).xyz, under]))
    item = check_compliance(design, rest, cloud).by_design["P2"]
    assert item.status is Verdict.NOT_OBSERVED, item.message
    assert item.evidence["place_coverage"] > 0.9


def test_a_moved_upright_leaves_the_decks_beside_it_in_place(design: ScaffoldModel) -> None:
    rng = np.random.default_rng(18)
    move = np.array([0.3, 0.0, 0.0])
    comps = [
        replace(c, shape=replace(c.shape, start=c.shape.start + move, end=c.shape.end + move))
        if c.id == "U5"
        else c
        for c in design
    ]
    erected = replace(design, components=tuple(comps))
    built = _as_built(erected, rng, jitter=0.0)
    result = check_compliance(design, built, _cloud(built, rng))
    assert result.by_design["U5"].status is Verdict.DEVIATES
    for cid in ("P2", "P3"):  # the decks either side of U5 did not move
        item = result.by_design[cid]
        assert item.status is Verdict.PRESENT, item.message
        assert item.deviation["position"] < 0.02


def test_an_upright_hidden_at_a_deck_is_not_short(design: ScaffoldModel) -> None:
    # detected below the deck only; its points go on above the deck's shadow
    rng = np.random.default_rng(19)
    built = _as_built(design, rng, jitter=0.0)
    k = design.index_of("U3")
    s = built.components[k].shape
    lower = built.with_components(
        [
            replace(c, shape=replace(s, end=np.array([*s.end[:2], 1.8]))) if i == k else c
            for i, c in enumerate(built.components)
        ]
    )
    xyz = _cloud(built, rng).xyz
    shadow = (np.hypot(xyz[:, 0] - s.start[0], xyz[:, 1] - s.start[1]) < 0.05) & (
        (xyz[:, 2] > 1.85) & (xyz[:, 2] < 2.2)
    )
    item = check_compliance(design, lower, PointCloud(xyz[~shadow])).by_design["U3"]
    assert item.status is Verdict.PRESENT, item.message
    assert abs(item.deviation["length"]) < 0.06


def test_a_short_part_seen_sparsely_is_not_judged(design: ScaffoldModel) -> None:
    rng = np.random.default_rng(20)
    built = _as_built(design, rng, jitter=0.0)
    k = design.index_of("P2")
    short = built.with_components(
        [_shortened(c, 0.6) if i == k else c for i, c in enumerate(built.components)]
    )
    rest = ScaffoldModel([c for i, c in enumerate(short) if i != k])
    deck = _cloud(ScaffoldModel([short.components[k]]), rng, wall=False).xyz
    sparse = deck[rng.random(len(deck)) < 0.01]  # a deck barely seen
    cloud = PointCloud(np.concatenate([_cloud(rest, rng).xyz, sparse]))
    item = check_compliance(design, short, cloud).by_design["P2"]
    assert item.status is Verdict.NOT_OBSERVED, item.message
    assert "seen only in part" in item.message
    assert item.evidence["seen_part"] < 0.4
    assert item.deviation["length"] == pytest.approx(-0.6, abs=0.06)


def _end_faces(decks: list[Board], rng: np.random.Generator, spacing: float = 0.008) -> FloatArray:
    """Points (n, 3) on the two short end faces of each deck's slab (its planks' ends), with
    2 mm of noise: where a deck ends at a transom's side the scanner sees them only where
    the transom is not."""
    out = []
    for b in decks:
        lo, hi = b.corners.min(axis=0), b.corners.max(axis=0)
        n = int((hi[1] - lo[1]) / spacing) * int(b.thickness / spacing)
        for x in (lo[0], hi[0]):
            y = rng.uniform(lo[1], hi[1], n)
            z = rng.uniform(hi[2] - b.thickness, hi[2], n)
            out.append(np.c_[np.full(n, x), y, z])
    xyz = np.concatenate(out)
    return np.asarray(xyz + rng.normal(0, 0.002, xyz.shape))


@pytest.mark.slow
def test_a_removed_transom_between_plank_ends_is_missing(design: ScaffoldModel) -> None:
    # the decks either side end at the transom's sides (P2 to x 4.116, P3 from 4.164; T8 at
    # 4.14, 24 mm radius): the planks' end faces touch where the transom stood, and the
    # points on them are as near its surface as the deck's. A present transom would hide
    # them, so they show it gone (measured: c-8x1-mixed T17 read 100 % covered by them)
    rng = np.random.default_rng(21)
    built = _as_built(design, rng, jitter=0.0)
    kept = _without(design, built, "T8")
    decks = [c.shape for c in design.of_kind("platform") if c.id in ("P2", "P3")]
    faces = _end_faces([d for d in decks if isinstance(d, Board)], rng)
    cloud = PointCloud(np.concatenate([_cloud(kept, rng).xyz, faces]))
    item = check_compliance(design, kept, cloud).by_design["T8"]
    assert item.status is Verdict.MISSING, item.message
    assert item.evidence["place_coverage"] <= 0.08
    # the transom there but not resolved: its own surface holds points, not missing
    there = PointCloud(np.concatenate([_cloud(built, rng).xyz, faces]))
    item = check_compliance(design, kept, there).by_design["T8"]
    assert item.status is Verdict.NOT_OBSERVED, item.message
    assert item.evidence["place_coverage"] > 0.5
    # a design whose deck runs over the transom's axis: flush inside the slab, the points
    # there cannot tell the two apart, and the tie stays the transom's
    p3 = design["P3"]
    assert isinstance(p3.shape, Board)
    over = p3.shape.corners.copy()
    over[over[:, 0] < 4.2, 0] = 4.13
    covered = replace(design, components=tuple(
        replace(c, shape=replace(p3.shape, corners=over)) if c.id == "P3" else c
        for c in design
    ))  # fmt: skip
    item = check_compliance(covered, kept, cloud).by_design["T8"]
    assert item.status is Verdict.NOT_OBSERVED, item.message


def test_a_transom_between_plank_ends_seen_with_slam_noise_holds_its_place(
    design: ScaffoldModel,
) -> None:
    # with 13 mm of noise the plank ends' face rule must not take a present transom's own
    # points: those nearer the transom than the decks (within the noise) still hold it
    # (measured: c-slam-4x2 T14, 130 points, read 10 % covered before, 80 % now)
    rng = np.random.default_rng(28)
    built = _as_built(design, rng, jitter=0.0)
    kept = _without(design, built, "T8")
    decks = [c.shape for c in design.of_kind("platform") if c.id in ("P2", "P3")]
    faces = _end_faces([d for d in decks if isinstance(d, Board)], rng)
    xyz = np.concatenate([_cloud(built, rng).xyz, faces])
    there = PointCloud(xyz + rng.normal(0, 0.013, xyz.shape))
    item = check_compliance(design, kept, there).by_design["T8"]
    assert item.status is Verdict.NOT_OBSERVED, item.message
    assert item.evidence["place_coverage"] > 0.5


@pytest.mark.slow
def test_a_removed_toe_board_over_a_ledger_seen_with_slam_noise_is_missing(
    design: ScaffoldModel,
) -> None:
    # a handheld scan's 13 mm range noise smears the crown of the ledger under the toe-board
    # up to its foot; a piece of the board's place stands for its own cell, so those points
    # are not the board's (measured: c-slam-3x2-long TB1 read 100 % covered by L10's crown)
    rng = np.random.default_rng(22)
    built = _as_built(design, rng, jitter=0.0)
    kept = _without(design, built, "TB2")
    ledger = design["L12"].shape
    assert isinstance(ledger, Tube)
    n = 4000
    t = rng.uniform(0, 1, n)
    phi = rng.uniform(0.2, np.pi - 0.2, n)  # its upper half, from the front
    crown = ledger.start + t[:, None] * (ledger.end - ledger.start)
    crown += ledger.diameter / 2 * np.c_[np.zeros(n), np.cos(phi), np.sin(phi)]
    crown += rng.normal(0, 0.013, crown.shape)
    cloud = PointCloud(np.concatenate([_cloud(kept, rng).xyz, crown]))
    item = check_compliance(design, kept, cloud).by_design["TB2"]
    assert item.status is Verdict.MISSING, item.message
    assert item.evidence["place_coverage"] <= 0.08
    # the toe-board there but not resolved: its face holds points
    there = PointCloud(np.concatenate([_cloud(built, rng).xyz, crown]))
    item = check_compliance(design, kept, there).by_design["TB2"]
    assert item.status is Verdict.NOT_OBSERVED, item.message


@pytest.mark.slow
def test_a_board_behind_a_removed_tube_does_not_hide_it(design: ScaffoldModel) -> None:
    # the outer ledger L12 removed, the deck P2 and toe-board TB2 behind it (towards the wall,
    # y = 0) not seen: the scanners stand outside, so boards behind the place hide nothing in
    # front of them and the ledger is missing; the inner ledger L11 removed beside the same
    # unseen deck, which stands between it and the scanners, is not observed
    rng = np.random.default_rng(23)
    built = _as_built(design, rng, jitter=0.0)
    boards = {design.index_of(i) for i in ("P2", "TB2")}
    unseen = ScaffoldModel([c for i, c in enumerate(built) if i not in boards])
    for gone, verdict in (("L12", Verdict.MISSING), ("L11", Verdict.NOT_OBSERVED)):
        k = design.index_of(gone)
        kept = ScaffoldModel([c for c in unseen if c.id != built.components[k].id])
        item = check_compliance(design, kept, _cloud(kept, rng)).by_design[gone]
        assert item.status is verdict, item.message
        assert item.evidence["place_coverage"] <= 0.08


@pytest.mark.slow
def test_a_removed_ledger_under_a_toe_board_seen_with_slam_noise_is_missing(
    design: ScaffoldModel,
) -> None:
    # a handheld scan's 13 mm noise smears the toe-board's foot and the deck's edge into the
    # place of the outer ledger under them: within the noise they are as near the ledger as the
    # boards. The ledger's outer face, clear of the boards, would hold its own points: with it
    # empty the ledger is missing (measured: c-slam-4x2 L12, removed, read 75 % covered)
    rng = np.random.default_rng(24)
    built = _as_built(design, rng, jitter=0.0)
    without = _without(design, built, "L12")

    def noisy(model: ScaffoldModel) -> PointCloud:
        xyz = _cloud(model, rng).xyz
        return PointCloud(xyz + rng.normal(0, 0.013, xyz.shape))

    # the detector took the deck's edge and the toe-board's foot for the ledger
    item = check_compliance(design, built, noisy(without)).by_design["L12"]
    assert item.status is Verdict.MISSING, item.message
    assert item.evidence["place_coverage"] <= 0.08
    # the ledger there, with the same noise: confirmed by its own points
    there = noisy(built)
    item = check_compliance(design, built, there).by_design["L12"]
    assert item.status is Verdict.PRESENT, item.message
    # there but not detected: its outer face holds its points, so it is not missing
    item = check_compliance(design, without, there).by_design["L12"]
    assert item.status is Verdict.NOT_OBSERVED, item.message
    assert item.evidence["place_coverage"] > 0.5


@pytest.mark.parametrize("sigma", [0.0015, 0.013])
def test_scan_noise_is_measured_on_the_uprights(sigma: float) -> None:
    # terrestrial (1.5 mm) and handheld (13 mm) radial noise about an upright's surface
    from scaffscan.compliance import EvidenceParams
    from scaffscan.compliance._scan import Scan, scan_noise

    rng = np.random.default_rng(25)
    ups = [Tube([x, 0.0, 0.0], [x, 0.0, 4.0], diameter=0.0483) for x in (0.0, 2.0)]
    model = ScaffoldModel([Component(f"U{k}", "upright", t) for k, t in enumerate(ups)])
    n = 20000
    xyz = []
    for t in ups:
        z, phi = rng.uniform(0, 4, n), rng.uniform(0, np.pi, n)  # the half seen from the front
        rho = 0.02415 + rng.normal(0, sigma, n)
        xyz.append(np.c_[t.start[0] + rho * np.cos(phi), rho * np.sin(phi), z])
    scan = Scan(np.concatenate(xyz), np.full(3, -1.0), np.full(3, 5.0))
    p = EvidenceParams()
    assert scan_noise(model, scan, p) == pytest.approx(sigma, rel=0.15)
    assert scan_noise(ScaffoldModel([]), scan, p) == 0.0  # no upright: no measure


@pytest.mark.slow
def test_a_place_no_station_could_see_is_not_observed(design: ScaffoldModel) -> None:
    # a station on the ground in front (1.5 m up, 8 m out): every ray to the inner ledger at
    # the first lift passes through the deck, flush with the ledger's underside; without the
    # stations the empty place, seen through, looks like a removed ledger (measured:
    # c-5x3-tls L15 and c-4x2-long L15, present with 1 scan point, read missing)
    rng = np.random.default_rng(26)
    built = _as_built(design, rng, jitter=0.0)
    front = np.array([[3.0, 8.0, 1.5]])
    for gone, hidden in (("L11", True), ("L12", False)):
        kept = _without(design, built, gone)
        cloud = _cloud(kept, rng)
        assert check_compliance(design, kept, cloud).by_design[gone].status is Verdict.MISSING
        item = check_compliance(design, kept, cloud, stations=front).by_design[gone]
        if hidden:
            assert item.status is Verdict.NOT_OBSERVED, item.message
            assert item.evidence["in_sight"] < 0.3
            assert "in sight of a scanner station" in item.message
        else:  # the outer ledger, in plain view
            assert item.status is Verdict.MISSING, item.message
            assert item.evidence["in_sight"] == 1.0
        # the station's own points: every point scanned from another station, this one's
        # beam left nothing on its rays (stopped short), so it says nothing of the place
        other = cloud.with_fields(station=np.full(len(cloud), 1, dtype=np.int16))
        item = check_compliance(design, kept, other, stations=front).by_design[gone]
        assert item.status is Verdict.NOT_OBSERVED, item.message
        mine = cloud.with_fields(station=np.zeros(len(cloud), dtype=np.int16))
        item = check_compliance(design, kept, mine, stations=front).by_design[gone]
        assert item.status is (Verdict.NOT_OBSERVED if hidden else Verdict.MISSING)
    with pytest.raises(InvalidInputError, match="stations"):
        check_compliance(design, built, _cloud(built, rng), stations=[[0.0, 1.0]])


@pytest.mark.slow
def test_a_beam_stopped_short_of_a_place_says_nothing_of_it(design: ScaffoldModel) -> None:
    # a person beside the scanner, inside its minimum range, stops its beams without a return
    # (c-2x1-nostair T5, 0 points, read missing without the stations): the station's points in
    # the directions of the removed outer ledger are gone, so nothing shows the place empty
    from scaffscan.compliance import EvidenceParams
    from scaffscan.compliance._sight import angular_step

    rng = np.random.default_rng(27)
    built = _as_built(design, rng, jitter=0.0)
    head = np.array([3.0, 8.0, 1.5])
    kept = _without(design, built, "L12")
    cloud = _cloud(kept, rng)
    ledger = design["L12"].shape
    assert isinstance(ledger, Tube)
    along = ledger.start + np.linspace(0, 1, 200)[:, None] * (ledger.end - ledger.start)
    to_place = (along - head) / np.linalg.norm(along - head, axis=1, keepdims=True)
    rays = (cloud.xyz - head) / np.linalg.norm(cloud.xyz - head, axis=1, keepdims=True)
    blocked = (rays @ to_place.T).max(axis=1) > np.cos(np.radians(1.0))
    item = check_compliance(design, kept, cloud.select(~blocked), stations=head[None]).by_design[
        "L12"
    ]
    assert item.status is Verdict.NOT_OBSERVED, item.message
    assert item.evidence["in_sight"] < 0.3
    # the same station, its beams through the empty place: missing
    item = check_compliance(design, kept, cloud, stations=head[None]).by_design["L12"]
    assert item.status is Verdict.MISSING, item.message
    # the angular step of a scan on a 0.1 degree grid
    az, el = np.meshgrid(np.radians(np.arange(0, 40, 0.1)), np.radians(np.arange(-10, 30, 0.1)))
    grid = np.stack([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)], -1)
    step = np.degrees(angular_step(grid.reshape(-1, 3), EvidenceParams()))
    assert step == pytest.approx(0.1 * np.cos(np.radians(10)), rel=0.15)
