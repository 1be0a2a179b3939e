"""CheckParams: the checks' own thresholds, and the order the registered rules run in."""

import ast
import dataclasses
import inspect
import itertools

import pytest

from scaffscan.rules import RULES, CheckParams, check_rules, load_rules
from scaffscan.synth import generate_scaffold, inject_defect

EN = load_rules("en")


def _scaffold():
    return generate_scaffold(n_bays=3, n_lifts=2, jitter=0.003, rng=7)


def _summary(assessment):
    return [(f.rule, f.defect, f.bay, f.lift, f.message) for f in assessment.findings]


def test_the_rules_run_in_the_order_of_their_ideas():
    # platforms, bay sizes, side protection, the frame, stairs and access (findings follow it)
    assert list(RULES) == [
        "platform_present",
        "platform_tilt",
        "platform_width",
        "deck_gap",
        "wall_gap",
        "bay_length",
        "bay_width",
        "lift_height",
        "guardrail_present",
        "top_rail_height",
        "mid_rail_height",
        "side_gap",
        "toe_board_present",
        "toe_board_height",
        "upright_plumb",
        "scaffold_lean",
        "base_jack",
        "bracing",
        "stair_rise",
        "access",
    ]


def test_every_field_is_documented_frozen_and_has_a_default():
    fields = dataclasses.fields(CheckParams)
    # with placed_seen, sheet_offset, the lean's two, unmodelled_reach, rail_evidence_ends
    assert len(fields) == 30
    params = CheckParams()
    for f in fields:
        assert f.default is not dataclasses.MISSING, f.name
    body = ast.parse(inspect.getsource(CheckParams)).body[0].body
    documented = {
        node.target.id
        for node, after in itertools.pairwise(body)
        if isinstance(node, ast.AnnAssign)
        and isinstance(after, ast.Expr)
        and isinstance(after.value, ast.Constant)
        and isinstance(after.value.value, str)
    }
    assert documented == {f.name for f in fields}
    with pytest.raises(dataclasses.FrozenInstanceError):
        params.top_rail_from = 0.5  # type: ignore[misc]
    assert params.evidence("top_rail") == params.evidence("mid_rail") == 0.8
    assert params.evidence("toe_board") == 0.5


@pytest.mark.parametrize(
    "defect", ["missing_guardrail", "missing_toe_board", "upright_out_of_plumb", "missing_brace"]
)
def test_the_default_params_are_the_checks_without_params(defect):
    model = inject_defect(_scaffold(), defect, rng=7)
    plain = check_rules(model, EN)
    given = check_rules(model, EN, params=CheckParams())
    assert plain.findings, defect
    assert _summary(given) == _summary(plain)
    assert given.status_dict() == plain.status_dict()


def test_uprights_shorter_than_min_plumb_length_are_not_checked():
    model = inject_defect(_scaffold(), "upright_out_of_plumb", rng=7, tilt_deg=3.0)
    assert [f.rule for f in check_rules(model, EN).findings] == ["upright_plumb"]
    longest = max(c.shape.length for c in model.of_kind("upright"))
    skip = CheckParams(min_plumb_length=longest + 1.0)
    assert check_rules(model, EN, params=skip).findings == ()


def test_rails_outside_the_rail_band_are_not_rails():
    model = _scaffold()
    assert check_rules(model, EN).findings == ()
    high = check_rules(model, EN, params=CheckParams(rail_band=(2.5, 3.0)))
    assert high.findings
    assert {f.defect for f in high.findings} == {"missing_guardrail"}
