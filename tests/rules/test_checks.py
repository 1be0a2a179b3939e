"""The rules on truth models: a clean scaffold gives nothing, each injected defect its finding."""

from dataclasses import replace

import numpy as np
import pytest

from scaffscan.model import Board, ComponentKind, Severity
from scaffscan.rules import DEFECTS, RULES, check_rules, load_rules, parse_rules
from scaffscan.synth import generate_scaffold, inject_defect

PACKS = {p: load_rules(p) for p in ("en", "osha", "hk", "kr")}
# (seed, working bays, lifts): the seed picks the defect's target and the upright jitter
SCAFFOLDS = [(1, 2, 1), (2, 4, 2), (3, 6, 3)]
JITTER = 0.003  # construction tolerance of the upright grid, metres


def _scaffold(seed, n_bays, n_lifts):
    return generate_scaffold(n_bays=n_bays, n_lifts=n_lifts, jitter=JITTER, rng=seed)


def _check_common(model, assessment):
    """What every finding must have: a known code, a clause, a place in or near its bay."""
    pack = assessment.pack
    top = max(lf.z for b in model.bays for lf in b.lifts) + 1.5
    for f in assessment.findings:
        assert f.defect in DEFECTS
        assert f.defect in RULES[f.rule].defects
        assert f.rule in pack.limits
        assert f.clause == pack.limits[f.rule].clause
        assert f.clause
        assert f.message
        assert f.location.shape == (3,)
        assert np.isfinite(f.location).all()
        assert -0.5 <= f.location[2] <= top
        if f.bay is not None:
            assert f.bay in f.bays
            bay = model.bay(f.bay)
            lo, hi = bay.corners[:, :2].min(axis=0), bay.corners[:, :2].max(axis=0)
            margin = 0.5  # rails and toe-boards sit on the bay's edge; a leaning upright's middle
            assert np.all(f.location[:2] >= lo - margin), (f, lo)
            assert np.all(f.location[:2] <= hi + margin), (f, hi)
        if f.lift is not None:
            assert f.lift in {lf.lift for b in model.bays for lf in b.lifts}
        if f.limit is not None:
            assert f.unit


@pytest.mark.parametrize(("seed", "n_bays", "n_lifts"), SCAFFOLDS)
@pytest.mark.parametrize("pack_id", ["en", "osha"])
def test_a_clean_scaffold_has_no_finding(seed, n_bays, n_lifts, pack_id):
    model = _scaffold(seed, n_bays, n_lifts)
    a = check_rules(model, PACKS[pack_id])
    assert a.findings == ()
    assert all(b.status.value == "safe" for b in a.bays)


CASES = {
    "missing_platform": ("missing_platform", {}, "missing_platform"),
    "tilted_platform": ("tilted_platform", {}, "tilted_platform"),
    "oversized_bay": ("oversized_bay", {}, "oversized_bay"),
    "toe_board_outer": ("missing_toe_board", {"side": "outer"}, "missing_toe_board"),
    "toe_board_end": ("missing_toe_board", {"side": "end"}, "missing_toe_board"),
    "top_rail_outer": ("missing_guardrail", {"rail": "top", "side": "outer"}, "missing_guardrail"),
    "top_rail_end": ("missing_guardrail", {"rail": "top", "side": "end"}, "missing_guardrail"),
    "mid_rail_outer": ("missing_guardrail", {"rail": "mid", "side": "outer"}, "missing_guardrail"),
    "mid_rail_end": ("missing_guardrail", {"rail": "mid", "side": "end"}, "missing_guardrail"),
    "both_rails_outer": (
        "missing_guardrail",
        {"rail": "both", "side": "outer"},
        "missing_guardrail",
    ),
    "both_rails_end": ("missing_guardrail", {"rail": "both", "side": "end"}, "missing_guardrail"),
    "missing_brace": ("missing_brace", {}, "missing_brace"),
    "upright_out_of_plumb": ("upright_out_of_plumb", {}, "upright_out_of_plumb"),
}


@pytest.mark.parametrize(("seed", "n_bays", "n_lifts"), SCAFFOLDS)
@pytest.mark.parametrize("case", list(CASES))
def test_an_injected_defect_gives_exactly_its_finding(case, seed, n_bays, n_lifts):
    name, params, code = CASES[case]
    model = inject_defect(_scaffold(seed, n_bays, n_lifts), name, rng=seed + 10, **params)
    rec = model.metadata["defects"][-1]
    for pack_id in ("en", "osha"):
        pack = PACKS[pack_id]
        a = check_rules(model, pack)
        _check_common(model, a)
        assert [f.defect for f in a.findings] == [code], (pack_id, rec, a.findings)
        (f,) = a.findings
        assert rec["bay"] in f.bays
        if rec["lift"] is not None:
            assert f.lift == rec["lift"]
        if name in ("missing_platform", "tilted_platform", "missing_toe_board"):
            assert f.bay == rec["bay"]
        if name == "missing_guardrail":
            assert f.bay == rec["bay"]
            kept = set(f.components)  # the rails still there on that side
            assert not kept & set(rec["components"])
            assert len(kept) == (0 if params["rail"] == "both" else 1)
        if name == "tilted_platform":
            assert f.components == tuple(rec["components"])
            assert f.measured == pytest.approx(rec["params"]["angle_deg"], abs=0.01)
            assert f.limit == pack.limits["platform_tilt"].max
            assert f.severity is Severity.CRITICAL
        elif name == "oversized_bay":
            assert f.bay == rec["bay"]
            assert f.measured == pytest.approx(rec["value"], abs=0.01)
            assert f.limit == pack.limits["bay_length"].max
            assert set(f.components) <= set(rec["components"])
        elif name == "upright_out_of_plumb":
            (uid,) = rec["components"]
            assert f.components == (uid,)
            assert f.measured == pytest.approx(rec["params"]["tilt_deg"], abs=0.01)
            assert f.limit == pack.limits["upright_plumb"].max
            owners = {b.id for b in model.bays if uid in b.uprights}
            assert set(f.bays) == owners
        elif name == "missing_brace":
            every = pack.limits["bracing"].value
            assert f.measured == len(f.bays) >= every
            assert f.limit == every
            # the unbraced run is consecutive bays around the removed brace's bay
            idx = sorted(int(b[1:]) for b in f.bays)
            assert idx == list(range(idx[0], idx[-1] + 1))
        else:
            assert f.measured is None
            assert f.limit is None


@pytest.mark.parametrize(("seed", "n_bays", "n_lifts"), SCAFFOLDS[:2])
def test_hk_asks_for_taller_toe_boards_than_the_simulator_builds(seed, n_bays, n_lifts):
    model = _scaffold(seed, n_bays, n_lifts)
    hk = check_rules(model, PACKS["hk"])
    _check_common(model, hk)
    toe_boards = model.of_kind(ComponentKind.TOE_BOARD)
    assert toe_boards
    assert [f.defect for f in hk.findings] == ["toe_board_height"] * len(toe_boards)
    assert {f.components[0] for f in hk.findings} == {c.id for c in toe_boards}
    for f in hk.findings:
        assert f.measured == pytest.approx(0.15, abs=1e-6)
        assert f.limit == pytest.approx(0.2)
        assert f.bay == model[f.components[0]].bay
    assert all(b.status.value == "unsafe" for b in hk.bays if b.bay != model.bays[-1].id)
    assert check_rules(model, PACKS["en"]).findings == ()  # EN's 150 mm is met


@pytest.mark.parametrize(("seed", "n_bays", "n_lifts"), SCAFFOLDS[:2])
def test_kr_allows_shorter_bays_than_the_simulator_builds(seed, n_bays, n_lifts):
    model = _scaffold(seed, n_bays, n_lifts)
    kr = check_rules(model, PACKS["kr"])
    _check_common(model, kr)
    assert model.bays
    assert [f.defect for f in kr.findings] == ["oversized_bay"] * len(model.bays)
    for f, bay in zip(kr.findings, model.bays, strict=True):
        assert f.bay == bay.id
        assert f.rule == "bay_length"
        length = 2.57 if bay.stair is not None else 2.07
        assert f.measured == pytest.approx(length, abs=0.01)
        assert f.limit == pytest.approx(1.85)
    # with 1.83 m bays and a 1.83 m stair bay KR has nothing to say
    short = generate_scaffold(
        n_bays=n_bays,
        n_lifts=n_lifts,
        bay_length=1.83,
        stair_bay_length=1.83,
        standard_sizes=False,
    )
    assert check_rules(short, PACKS["kr"]).findings == ()


def _moved(board, dz=0.0, dy=0.0):
    shift = np.array([0.0, dy, dz])
    return replace(board, corners=board.corners + shift)


def test_a_guardrail_at_0_8_m_is_too_low_for_osha():
    model = _scaffold(4, 3, 2)
    deck = model.bay("B2").lifts[1].z
    rails = [
        c
        for c in model.of_kind(ComponentKind.GUARDRAIL)
        if c.bay == "B2" and c.lift == 2 and c.attrs["rail"] == "top" and c.attrs["side"] == "outer"
    ]
    assert len(rails) == 1
    rail = rails[0]
    t = rail.shape
    dz = deck + 0.8 - t.diameter / 2 - t.start[2]  # top edge of the tube 0.8 m above the deck
    low = replace(rail, shape=replace(t, start=t.start + [0, 0, dz], end=t.end + [0, 0, dz]))
    model = model.with_components(low if c.id == rail.id else c for c in model.components)
    a = check_rules(model, PACKS["osha"])
    _check_common(model, a)
    assert [(f.defect, f.bay, f.lift) for f in a.findings] == [("guardrail_height", "B2", 2)]
    (f,) = a.findings
    assert f.rule == "top_rail_height"
    assert f.components == (rail.id,)
    assert f.measured == pytest.approx(0.8, abs=1e-6)
    assert f.limit == pytest.approx(0.9652)
    assert f.location[2] == pytest.approx(deck + 0.8, abs=0.01)
    assert "38 in" in f.message


def test_a_40_mm_gap_between_planks_is_a_platform_gap():
    model = _scaffold(5, 3, 1)
    p = next(c for c in model.of_kind(ComponentKind.PLATFORM) if c.bay == "B2")
    board = p.shape
    assert len(board.planks) >= 2
    # move the outer plank 30 mm further out: the 10 mm gap becomes 40 mm
    planks = (*board.planks[:-1], _moved(board.planks[-1], dy=0.03))
    wide = replace(p, shape=Board(board.corners, board.thickness, planks=planks))
    model = model.with_components(wide if c.id == p.id else c for c in model.components)
    for pack_id, limit in (("en", 0.025), ("osha", 0.0254), ("kr", 0.03)):
        a = check_rules(model, PACKS[pack_id])
        _check_common(model, a)
        gaps = [f for f in a.findings if f.defect == "platform_gap"]
        assert [(f.bay, f.lift, f.components) for f in gaps] == [("B2", 1, (p.id,))]
        assert gaps[0].measured == pytest.approx(0.04, abs=1e-6)
        assert gaps[0].limit == pytest.approx(limit)
    assert check_rules(_scaffold(5, 3, 1), PACKS["en"]).findings == ()  # 10 mm gaps pass


def _with_coverage(model, bay_id, lift, frame, deck=None):
    deck = frame if deck is None else deck
    bays = tuple(
        replace(
            b,
            lifts=tuple(
                replace(lf, coverage={"frame": frame, "deck": deck})
                if b.id == bay_id and lf.lift == lift
                else replace(lf, coverage={"frame": 0.95, "deck": 0.9})
                for lf in b.lifts
            ),
        )
        for b in model.bays
    )
    return replace(model, bays=bays)


@pytest.mark.parametrize(("seed", "n_bays", "n_lifts"), SCAFFOLDS)
def test_an_unseen_place_is_not_observed_never_missing_or_safe(seed, n_bays, n_lifts):
    model = inject_defect(_scaffold(seed, n_bays, n_lifts), "missing_platform", rng=seed)
    rec = model.metadata["defects"][-1]
    bay, lift = rec["bay"], rec["lift"]
    unseen = _with_coverage(model, bay, lift, 0.05)
    a = check_rules(unseen, PACKS["en"])
    _check_common(unseen, a)
    assert [(f.defect, f.bay, f.lift) for f in a.findings] == [("not_observed", bay, lift)]
    f = a.findings[0]
    assert f.rule == "platform_present"
    assert f.measured == pytest.approx(0.05)
    assert f.limit == pytest.approx(0.3)
    status = {b.bay: b for b in a.bays}
    assert status[bay].status.value == "not_observed"
    assert {lf.lift: lf.status.value for lf in status[bay].lifts}[lift] == "not_observed"
    assert all(s.status.value == "safe" for b, s in status.items() if b != bay)
    # the same place seen, and no point at deck level: the platform is missing
    seen = _with_coverage(model, bay, lift, 0.8, deck=0.02)
    b = check_rules(seen, PACKS["en"])
    assert [(f.defect, f.bay, f.lift) for f in b.findings] == [("missing_platform", bay, lift)]
    assert {s.bay: s.status.value for s in b.bays}[bay] == "unsafe"
    # seen, with points all over the deck level but no platform resolved: not observed
    crowded = _with_coverage(model, bay, lift, 0.8, deck=0.8)
    d = check_rules(crowded, PACKS["en"])
    assert [(f.defect, f.bay, f.lift) for f in d.findings] == [("not_observed", bay, lift)]
    assert d.findings[0].measured == pytest.approx(0.8)
    assert {s.bay: s.status.value for s in d.bays}[bay] == "not_observed"
    # an unseen bay with nothing wrong in the model is still not safe
    clean = _with_coverage(_scaffold(seed, n_bays, n_lifts), bay, lift, 0.05)
    c = check_rules(clean, PACKS["en"])
    assert c.findings == ()
    assert {s.bay: s.status.value for s in c.bays}[bay] == "not_observed"


def test_unseen_toe_board_and_guardrail_are_not_observed():
    model = _scaffold(6, 3, 1)
    model = inject_defect(model, "missing_toe_board", rng=1, bay="B2", side="outer")
    model = inject_defect(model, "missing_guardrail", rng=1, bay="B2", rail="both", side="outer")
    seen = check_rules(_with_coverage(model, "B2", 1, 0.9), PACKS["en"])
    assert sorted(f.defect for f in seen.findings) == ["missing_guardrail", "missing_toe_board"]
    unseen = check_rules(_with_coverage(model, "B2", 1, 0.1), PACKS["en"])
    assert [f.defect for f in unseen.findings] == ["not_observed", "not_observed"]
    assert {f.rule for f in unseen.findings} == {"guardrail_present", "toe_board_present"}
    assert all(f.bay == "B2" and f.lift == 1 for f in unseen.findings)


def test_every_defect_a_rule_emits_is_in_the_vocabulary():
    assert len(RULES) == 20  # the registry is filled (importing scaffscan.rules registers them)
    for rule_id, cls in RULES.items():
        assert cls.id == rule_id
        assert cls.defects
        assert set(cls.defects) <= set(DEFECTS)
        assert cls.title


@pytest.mark.parametrize(
    ("name", "param", "below", "above", "rule"),
    [
        ("upright_out_of_plumb", "tilt_deg", 1.2, 2.0, "upright_plumb"),  # en: 1° (+0.3° tol)
        ("tilted_platform", "angle_deg", 2.2, 2.5, "platform_tilt"),  # en: 2° (+0.3° tol)
    ],
)
def test_a_measured_angle_is_judged_against_the_pack_limit(name, param, below, above, rule):
    base = _scaffold(7, 3, 2)
    limit = PACKS["en"].limits[rule].max
    for angle, flagged in ((below, False), (above, True)):
        model = inject_defect(base, name, rng=7, **{param: angle})
        a = check_rules(model, PACKS["en"])
        assert [f.rule for f in a.findings] == ([rule] if flagged else []), angle
        if flagged:
            assert a.findings[0].measured == pytest.approx(angle, abs=0.01)
            assert a.findings[0].limit == limit
    # a stricter pack of one rule flags the smaller angle too
    head = {"id": "t", "name": "t", "jurisdiction": "t", "source": "t"}
    strict = parse_rules(
        {"pack": head, "rules": {rule: {"clause": "X", "max": below / 2, "unit": "deg"}}},
        origin="strict.toml",
    )
    model = inject_defect(base, name, rng=7, **{param: below})
    assert [f.rule for f in check_rules(model, strict).findings] == [rule]


def test_a_side_the_scan_barely_saw_is_not_observed_even_where_the_bay_was_seen():
    model = inject_defect(_scaffold(8, 3, 1), "missing_toe_board", rng=1, bay="B2", side="outer")

    def side_cover(outer):
        bays = tuple(
            replace(
                b,
                lifts=tuple(
                    replace(lf, coverage={"frame": 0.9, "frame_outer": outer, "frame_ends": 0.9})
                    for lf in b.lifts
                ),
            )
            for b in model.bays
        )
        return check_rules(replace(model, bays=bays), PACKS["en"])

    seen = side_cover(0.9)
    assert [(f.defect, f.bay, f.lift) for f in seen.findings] == [("missing_toe_board", "B2", 1)]
    hidden = side_cover(0.2)
    assert [(f.defect, f.bay, f.lift) for f in hidden.findings] == [("not_observed", "B2", 1)]
    assert hidden.findings[0].rule == "toe_board_present"
    assert "outer side" in hidden.findings[0].message
    assert {b.bay: b.status.value for b in hidden.bays}["B2"] == "not_observed"


@pytest.mark.parametrize(("zone", "defect", "kind"), [
    ("top_rail", "missing_guardrail", {"rail": "top"}),
    ("toe_board", "missing_toe_board", {"side": "outer"}),
])  # fmt: skip
def test_points_where_a_rail_or_toe_board_would_be_are_not_proof_it_is_missing(zone, defect, kind):
    params = {"rail": "top", "side": "outer"} if defect == "missing_guardrail" else kind
    model = inject_defect(_scaffold(2, 4, 2), defect, rng=2, **params)
    rec = model.metadata["defects"][-1]
    bay, lift = rec["bay"], rec["lift"]

    def covered(value):
        cov = {"frame": 0.9, "frame_outer": 0.9, "deck": 0.9, zone: value}
        bays = tuple(
            replace(
                b,
                lifts=tuple(
                    replace(lf, coverage=cov if (b.id, lf.lift) == (bay, lift) else {"frame": 0.9})
                    for lf in b.lifts
                ),
            )
            for b in model.bays
        )
        return check_rules(replace(model, bays=bays), PACKS["en"])

    empty = covered(0.05)  # nothing stands there: missing
    assert [(f.defect, f.bay, f.lift) for f in empty.findings] == [(defect, bay, lift)]
    crowded = covered(0.9)  # points all along, nothing resolved: not observed, never safe
    assert [(f.defect, f.bay, f.lift) for f in crowded.findings] == [("not_observed", bay, lift)]
    assert {s.bay: s.status.value for s in crowded.bays}[bay] == "not_observed"


def _stair_model(attrs):
    model = _scaffold(1, 2, 1)
    stairs = model.of_kind(ComponentKind.STAIR)
    assert stairs
    s = stairs[0]
    changed = replace(s, attrs={**s.attrs, **attrs})
    return model.with_components(changed if c.id == s.id else c for c in model.components)


def test_a_gone_tread_between_seen_ones_is_uneven_an_unclear_one_not_observed():
    n = 9
    counts = [60] * n
    counts[4] = 0  # tread 5: nothing at all in its window, its neighbours well seen
    gone = _stair_model({"missing_treads": [5], "empty_treads": [5], "tread_points": counts})
    a = check_rules(gone, PACKS["osha"])
    assert [f.defect for f in a.findings] == ["uneven_stair"]
    f = a.findings[0]
    assert f.measured == pytest.approx(2 * f.limit - 2 * 0.00635, abs=0.02)  # 2 rises vs rise + tol
    # a few points there, off the comb's line: not made out, so not observed, never uneven
    counts[4] = 40
    unclear = _stair_model({"missing_treads": [5], "empty_treads": [], "tread_points": counts})
    assert [f.defect for f in check_rules(unclear, PACKS["osha"]).findings] == ["not_observed"]
    # the foot tread unseen (hidden by the flight below): not observed
    counts = [0] + [60] * (n - 1)
    foot = _stair_model({"missing_treads": [1], "empty_treads": [1], "tread_points": counts})
    assert [f.defect for f in check_rules(foot, PACKS["osha"]).findings] == ["not_observed"]


def test_a_narrow_platform_on_a_deck_seen_in_part_is_not_observed():
    model = _scaffold(2, 3, 1)
    p = model.of_kind(ComponentKind.PLATFORM)[0]
    c = p.shape.corners.copy()
    c[2:, 1] = c[0, 1] + 0.4  # 0.4 m wide: narrower than EN's 0.6 m
    narrow = model.with_components(
        replace(x, shape=Board(c, x.shape.thickness)) if x.id == p.id else x
        for x in model.components
    )

    def deck_seen(value):
        bays = tuple(
            replace(b, lifts=tuple(replace(lf, coverage={"frame": 0.9, "deck": value})
                                   for lf in b.lifts))
            for b in narrow.bays
        )  # fmt: skip
        return check_rules(replace(narrow, bays=bays), PACKS["en"]).findings

    assert [(f.defect, f.bay) for f in deck_seen(0.95)] == [("narrow_platform", p.bay)]
    assert [(f.defect, f.bay) for f in deck_seen(0.4)] == [("not_observed", p.bay)]


def test_a_long_bay_whose_ledgers_were_seen_in_part_is_not_observed_not_oversized():
    model = inject_defect(_scaffold(3, 4, 2), "oversized_bay", rng=3, length=3.8)
    bay = model.metadata["defects"][-1]["bay"]

    def outer_seen(value):
        bays = tuple(
            replace(b, lifts=tuple(
                replace(lf, coverage={"frame": 0.9, "frame_outer": value if b.id == bay else 0.9})
                for lf in b.lifts))
            for b in model.bays
        )  # fmt: skip
        return [
            (f.defect, f.bay) for f in check_rules(replace(model, bays=bays), PACKS["en"]).findings
        ]

    assert outer_seen(0.95) == [("oversized_bay", bay)]
    assert outer_seen(0.5) == [("not_observed", bay)]  # an upright between may be hidden


@pytest.mark.parametrize("seed", [5, 11])
def test_a_stair_seen_too_little_to_report_makes_its_bay_not_observed_not_missing(seed):
    truth = generate_scaffold(n_bays=3, n_lifts=2, jitter=JITTER, rng=seed)
    stairs = [c for c in truth.components if c.kind == ComponentKind.STAIR]
    assert stairs
    gone = {c.id for c in stairs}
    bay = stairs[0].bay
    # the detector found no flight (too few treads seen): no stair, the bay without one
    unseen = replace(
        truth,
        components=tuple(c for c in truth.components if c.id not in gone),
        bays=tuple(replace(b, stair=None) for b in truth.bays),
    )
    blind = check_rules(unseen, PACKS["en"])
    assert {f.defect for f in blind.findings if f.bay == bay} >= {"missing_platform"}
    assert "no_access" in {f.defect for f in blind.findings}
    # with the place in doubt noted, nothing a stair bay does not need is called missing
    doubts = [
        {"bay": c.bay, "lift": c.lift, "n_points": 300, "n_treads_seen": 3, "n_steps": 9}
        for c in stairs
    ]
    doubted = replace(unseen, metadata={**unseen.metadata, "stair_doubts": doubts})
    a = check_rules(doubted, PACKS["en"])
    in_bay = [f for f in a.findings if f.bay == bay]
    assert in_bay
    assert {f.defect for f in in_bay} == {"not_observed"}
    assert all("treads made out" in f.message for f in in_bay)
    access = [f for f in a.findings if f.rule == "access"]
    assert access
    assert {f.defect for f in access} == {"not_observed"}
    assert {s.bay: s.status.value for s in a.bays}[bay] == "not_observed"
    # the other bays keep their checks: a toe-board taken away elsewhere is still missing
    other = next(b.id for b in truth.bays if b.id != bay)
    hurt = inject_defect(doubted, "missing_toe_board", rng=1, bay=other, side="outer")
    assert ("missing_toe_board", other) in {
        (f.defect, f.bay) for f in check_rules(hurt, PACKS["en"]).findings
    }


@pytest.mark.parametrize(
    ("side", "want"), [("end", "not_observed"), ("outer", "missing_guardrail")]
)
def test_points_along_most_of_a_short_open_end_show_a_rail_there(side, want):
    # 11 of an end's 14 cells (79 %) hold points at top-rail height, no rail resolved: an end
    # without its rail shows points at its two uprights only, so something stands there (not
    # observed); on the long outer side a brace crossing the band can fill that much (missing)
    model = inject_defect(_scaffold(2, 4, 2), "missing_guardrail", rng=2, rail="top", side=side)
    rec = model.metadata["defects"][-1]
    bay, lift = rec["bay"], rec["lift"]
    zone = "top_rail" if side == "outer" else "top_rail_ends"
    cov = {"frame": 0.9, "frame_outer": 0.9, "frame_ends": 0.9, "deck": 0.9, zone: 11 / 14}
    bays = tuple(
        replace(
            b,
            lifts=tuple(
                replace(lf, coverage=cov if (b.id, lf.lift) == (bay, lift) else {"frame": 0.9})
                for lf in b.lifts
            ),
        )
        for b in model.bays
    )
    report = check_rules(replace(model, bays=bays), PACKS["en"])
    assert [(f.defect, f.bay, f.lift) for f in report.findings] == [(want, bay, lift)]
