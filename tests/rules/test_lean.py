"""A scaffold that leans as a whole, one upright leaning within it, and long base jacks: the
frame rules on truth models with a known lean."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from scaffscan.model import Severity
from scaffscan.rules import check_rules, load_rules
from scaffscan.synth import generate_scaffold, inject_defect, lean_scaffold, set_on_ground

EN = load_rules("en")
FRAME = ("upright_out_of_plumb", "scaffold_lean", "tilted_platform", "long_base_jack")


def _scaffold(seed: int):
    return generate_scaffold(n_bays=4, n_lifts=2, jitter=0.003, rng=seed)


def _frame(assessment, code):
    return [f for f in assessment.findings if f.defect == code]


@pytest.mark.parametrize(
    ("seed", "lean", "azimuth"), [(1, 1.0, 90.0), (2, 1.7, 0.0), (3, 3.0, 200.0)]
)
def test_a_frame_leaning_as_a_whole_is_one_critical_finding(seed, lean, azimuth) -> None:
    model = lean_scaffold(_scaffold(seed), lean_deg=lean, azimuth_deg=azimuth)
    a = check_rules(model, EN)
    leans = _frame(a, "scaffold_lean")
    assert len(leans) == 1
    f = leans[0]
    assert f.severity is Severity.CRITICAL
    assert f.measured == pytest.approx(lean, abs=0.01)
    assert f.limit == EN.limits["scaffold_lean"].max
    assert set(f.components) == {c.id for c in model.of_kind("upright")}
    # not one finding per upright: each is plumb within the frame
    assert _frame(a, "upright_out_of_plumb") == []


def test_an_upright_leaning_within_a_leaning_frame_is_found_at_it() -> None:
    rng = np.random.default_rng(4)
    base = inject_defect(
        _scaffold(4), "upright_out_of_plumb", tilt_deg=2.0, azimuth_deg=0.0, rng=rng
    )
    uid = base.metadata["defects"][-1]["components"][0]
    model = lean_scaffold(base, lean_deg=1.5, azimuth_deg=90.0)
    a = check_rules(model, EN)
    assert len(_frame(a, "scaffold_lean")) == 1
    plumb = _frame(a, "upright_out_of_plumb")
    assert [f.components for f in plumb] == [(uid,)]
    # its own lean, from the frame's direction: 2 degrees along x on a frame leaning 1.5 across
    assert plumb[0].measured == pytest.approx(2.0, abs=0.05)
    assert "from the frame" in plumb[0].message


def test_a_plumb_frame_with_one_leaning_upright_does_not_lean() -> None:
    model = inject_defect(_scaffold(5), "upright_out_of_plumb", tilt_deg=4.0, rng=5)
    a = check_rules(model, EN)
    assert _frame(a, "scaffold_lean") == []
    plumb = _frame(a, "upright_out_of_plumb")
    assert len(plumb) == 1
    assert plumb[0].measured == pytest.approx(4.0, abs=1e-6)  # against gravity


def test_a_lean_within_the_tolerance_is_not_reported() -> None:
    model = lean_scaffold(_scaffold(6), lean_deg=0.5, azimuth_deg=45.0)
    a = check_rules(model, EN)
    assert _frame(a, "scaffold_lean") == []
    assert _frame(a, "upright_out_of_plumb") == []


def test_sloped_ground_makes_no_frame_finding() -> None:
    model = set_on_ground(_scaffold(7), slope_along_deg=8.0, slope_across_deg=-4.0)
    a = check_rules(model, EN)
    assert not [f for f in a.findings if f.defect in FRAME]


def test_long_base_jacks_are_found_per_upright() -> None:
    model = _scaffold(8)
    rng = np.random.default_rng(8)
    ext = {c.id: float(rng.uniform(0.1, 0.8)) for c in model.of_kind("upright")}
    model = model.with_components(
        replace(c, attrs={**c.attrs, "jack_extension": ext[c.id]}) if c.id in ext else c
        for c in model.components
    )
    a = check_rules(model, EN)
    top = EN.limits["base_jack"].max
    found = {f.components[0]: f.measured for f in _frame(a, "long_base_jack")}
    assert found == {k: pytest.approx(v) for k, v in ext.items() if v > top + 0.01}
    assert found  # the draw has long ones


def _gravity_in_frame(lean: float, azimuth: float) -> np.ndarray:
    """Gravity seen from the frame of a scaffold leaning ``lean`` degrees towards ``azimuth``
    whose z is its uprights: tilted the other way."""
    a, t = np.radians(azimuth), np.radians(lean)
    return np.array([-np.sin(t) * np.cos(a), -np.sin(t) * np.sin(a), np.cos(t)])


@pytest.mark.parametrize(("seed", "lean", "azimuth"), [(5, 3.0, 90.0), (6, 2.5, 0.0)])
def test_a_model_levelled_on_its_leaning_uprights_is_judged_against_the_vertical_given(
    seed, lean, azimuth
) -> None:
    # the model in its own frame (z along its uprights, decks level) with gravity given: the
    # lean and the decks' slope measured against gravity, the rest (toe-boards, guardrails)
    # as on the plumb scaffold
    model = _scaffold(seed)
    up = _gravity_in_frame(lean, azimuth)
    plumb = check_rules(model, EN)
    got = check_rules(model, EN, vertical=up)
    leans = _frame(got, "scaffold_lean")
    assert len(leans) == 1
    assert leans[0].measured == pytest.approx(lean, abs=0.01)
    assert _frame(got, "upright_out_of_plumb") == []
    slopes = _frame(got, "tilted_platform")
    assert len(slopes) == len(model.of_kind("platform"))
    assert all(f.measured == pytest.approx(lean, abs=0.01) for f in slopes)
    others = {(f.defect, f.bay, f.lift) for f in got.findings if f.defect not in FRAME}
    assert others == {(f.defect, f.bay, f.lift) for f in plumb.findings if f.defect not in FRAME}
    # default: the model's z is gravity, the frame plumb
    assert not [f for f in plumb.findings if f.defect in FRAME]


def test_the_gap_to_a_plumb_wall_is_measured_level_in_a_leaning_frame() -> None:
    # decks 0.34 m off the wall at the uprights' feet (OSHA: at most 14 in, 0.356 m); a frame
    # leaning 3 degrees away from the wall holds its decks at 2 m 0.45 m off it, at 4 m 0.55
    osha = load_rules("osha")
    model = _scaffold(5)
    assert not [
        f for f in check_rules(model, osha, wall=0.0).findings if f.defect == "platform_gap"
    ]
    got = check_rules(model, osha, wall=0.0, vertical=_gravity_in_frame(3.0, 90.0))
    gaps = {f.components[0]: f.measured for f in got.findings if f.defect == "platform_gap"}
    decks = {c.id: float(c.shape.centre[2]) for c in model.of_kind("platform")}
    assert set(gaps) == set(decks)
    for cid, gap in gaps.items():
        assert gap == pytest.approx(0.34 + decks[cid] * np.tan(np.radians(3.0)), abs=0.02)
