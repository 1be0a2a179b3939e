"""Rule packs: the built-in packs load with their values in SI, and a bad pack gives one line."""

import math
import tomllib
from importlib import resources

import jsonschema
import pytest

from scaffscan.errors import InvalidInputError
from scaffscan.model import Severity, report_schema
from scaffscan.rules import DEFAULT_PACK, PACKS, RULES, Limit, RulePack, load_rules, parse_rules

# values quoted in the issue and the packs' sources, converted by hand to metres
KNOWN = {
    ("osha", "top_rail_height"): (0.9652, 1.143),  # 38-45 in
    ("osha", "toe_board_height"): (0.0889, None),  # 3.5 in
    ("osha", "platform_width"): (0.4572, None),  # 18 in
    ("osha", "deck_gap"): (None, 0.0254),  # 1 in
    ("osha", "wall_gap"): (None, 0.3556),  # 14 in
    ("osha", "stair_rise"): (None, 0.00635),  # 1/4 in
    ("hk", "top_rail_height"): (0.9, 1.15),  # 900-1150 mm
    ("hk", "mid_rail_height"): (0.45, 0.6),  # 450-600 mm
    ("hk", "toe_board_height"): (0.2, None),  # 200 mm
    ("hk", "platform_width"): (0.4, None),  # 400 mm
    ("kr", "toe_board_height"): (0.1, None),  # 10 cm
    ("kr", "platform_width"): (0.4, None),  # 40 cm
    ("kr", "deck_gap"): (None, 0.03),  # 3 cm
    ("kr", "top_rail_height"): (0.9, None),  # 90 cm
    ("kr", "side_gap"): (None, 0.6),  # 60 cm
    ("kr", "bay_length"): (None, 1.85),  # 1.85 m
    ("kr", "lift_height"): (None, 2.0),
    ("en", "toe_board_height"): (0.15, None),  # 150 mm
    ("en", "top_rail_height"): (1.0, None),
    ("en", "deck_gap"): (None, 0.025),  # 25 mm
    ("en", "side_gap"): (None, 0.47),  # 470 mm
    ("en", "platform_width"): (0.6, None),
}
_TO_SI = {"m": 1.0, "cm": 0.01, "mm": 0.001, "in": 0.0254, "ft": 0.3048, "deg": 1.0, "bays": 1.0}


def _raw(pack_id):
    ref = resources.files("scaffscan.rules").joinpath(f"packs/{pack_id}.toml")
    return tomllib.loads(ref.read_text(encoding="utf-8"))


@pytest.mark.parametrize("pack_id", list(PACKS))
def test_every_built_in_pack_loads_with_its_values_in_si(pack_id):
    pack = load_rules(pack_id)
    assert isinstance(pack, RulePack)
    assert pack.id == pack_id
    assert pack.origin == f"{pack_id} (built-in pack)"
    assert pack.name
    assert pack.jurisdiction
    assert pack.source
    raw = _raw(pack_id)["rules"]
    enabled = {r for r, e in raw.items() if e.get("enabled", True)}
    assert set(pack.limits) == enabled
    assert pack.limits
    for rule_id, lim in pack.limits.items():
        assert lim.rule == rule_id
        assert lim.clause.strip()
        assert isinstance(lim.verified, bool)
        cls = RULES[rule_id]
        for key in cls.needs:
            assert getattr(lim, key) is not None, (pack_id, rule_id, key)
        entry = raw[rule_id]
        for key in ("min", "max", "value"):
            if key not in entry:
                assert getattr(lim, key) is None
                continue
            si = getattr(lim, key)
            assert math.isclose(si, entry[key] * _TO_SI[entry["unit"]], rel_tol=1e-12)
            if cls.dimension == "length":
                assert 0.001 <= si <= 5.0, (pack_id, rule_id, si)  # metres, not mm or inches
            elif cls.dimension == "angle":
                assert 0.0 < si <= 10.0
            else:
                assert si >= 1
        if lim.min is not None and lim.max is not None:
            assert lim.min <= lim.max
        assert list(lim.sizes) == sorted(lim.sizes)


@pytest.mark.parametrize(("pack_id", "rule_id"), list(KNOWN))
def test_known_values_convert_to_metres(pack_id, rule_id):
    lim = load_rules(pack_id).limits[rule_id]
    low, high = KNOWN[pack_id, rule_id]
    for got, want in ((lim.min, low), (lim.max, high)):
        if want is None:
            assert got is None
        else:
            assert got == pytest.approx(want, abs=1e-9)


def test_default_pack_is_built_in_and_packs_differ():
    assert DEFAULT_PACK in PACKS
    assert load_rules().id == DEFAULT_PACK
    toe = {p: load_rules(p).limits["toe_board_height"].min for p in PACKS}
    assert len(set(toe.values())) == len(PACKS)  # each jurisdiction its own value


def test_limit_show_gives_the_value_back_in_the_pack_unit():
    osha = load_rules("osha").limits
    top = osha["top_rail_height"]
    assert (top.show(top.min), top.show(top.max)) == ("38 in", "45 in")
    assert osha["toe_board_height"].show(0.0889) == "3.5 in"
    kr = load_rules("kr").limits
    assert kr["toe_board_height"].show(kr["toe_board_height"].min) == "10 cm"
    assert load_rules("en").limits["toe_board_height"].show(0.15) == "150 mm"
    assert load_rules("en").limits["platform_tilt"].show(2.0) == "2 deg"
    assert load_rules("en").limits["bracing"].show(3.0) == "3 bays"
    assert Limit(rule="access", clause="x").show(3.0) == "3"


def test_to_dict_records_the_values_and_the_rules_not_applied():
    pack = load_rules("en")
    d = pack.to_dict()
    schema = report_schema()
    jsonschema.validate(d, {**schema["properties"]["rules"], "$defs": schema["$defs"]})
    assert d["pack"] == "en"
    assert d["origin"] == "en (built-in pack)"
    listed = [r["rule"] for r in d["rules"]]
    assert set(listed) == set(pack.limits)
    # en has the wall gap switched off and no mid rail, bay width or lift height rule
    assert {"wall_gap", "mid_rail_height", "bay_width", "lift_height"} <= set(d["not_applied"])
    assert not set(listed) & set(d["not_applied"])
    assert set(listed) | set(d["not_applied"]) == set(RULES)
    toe = next(r for r in d["rules"] if r["rule"] == "toe_board_height")
    assert toe["min"] == pytest.approx(0.15)
    assert toe["unit"] == "mm"
    assert load_rules("kr").to_dict()["not_applied"] == list(load_rules("kr").not_applied())


# ------------------------------------------------------------------------------ bad packs
GOOD = """\
[pack]
id = "site"
name = "Site rules"
jurisdiction = "here"
source = "site manager"

[rules.platform_present]
clause = "S1"

[rules.toe_board_height]
clause = "S2"
min = 150
unit = "mm"
severity = "minor"
verified = true

[rules.top_rail_height]
clause = "S3"
min = 0.95
max = 1.2
unit = "m"
"""


def _write(tmp_path, text, name="site.toml"):
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def _error(target):
    with pytest.raises(InvalidInputError) as exc:
        load_rules(target)
    msg = str(exc.value)
    assert "\n" not in msg
    return msg


def test_a_good_custom_pack_loads(tmp_path):
    pack = load_rules(_write(tmp_path, GOOD))
    assert pack.id == "site"
    assert pack.origin.endswith("site.toml")
    toe = pack.limits["toe_board_height"]
    assert toe.min == pytest.approx(0.15)
    assert toe.severity is Severity.MINOR
    assert toe.verified
    top = pack.limits["top_rail_height"]
    assert (top.min, top.max) == (pytest.approx(0.95), pytest.approx(1.2))
    assert pack.limits["platform_present"].verified is False  # default
    assert set(pack.not_applied()) == set(RULES) - set(pack.limits)


BAD = {
    # name: (old text, new text, the rule it names or None, words the message must hold)
    "rule id typo": (
        "[rules.toe_board_height]",
        "[rules.toe_bord_height]",
        "toe_bord_height",
        ["not known", "did you mean 'toe_board_height'"],
    ),
    "key typo": ("min = 150", "mni = 150", "toe_board_height", ["'mni'", "did you mean 'min'"]),
    "no unit": ('min = 150\nunit = "mm"', "min = 150", "toe_board_height", ["no unit"]),
    "wrong kind of unit": (
        'unit = "mm"',
        'unit = "deg"',
        "toe_board_height",
        ["'deg'", "not a length unit"],
    ),
    "min above max": ("max = 1.2", "max = 0.9", "top_rail_height", ["min is larger than max"]),
    "no clause": ('clause = "S2"\n', "", "toe_board_height", ["no clause"]),
    "missing value": ('min = 150\nunit = "mm"\n', "", "toe_board_height", ["needs min"]),
    "bad severity": (
        'severity = "minor"',
        'severity = "high"',
        "toe_board_height",
        ["severity 'high'", "critical"],
    ),
    "verified not a bool": (
        "verified = true",
        'verified = "yes"',
        "toe_board_height",
        ["verified must be true or false"],
    ),
    "value the rule does not take": (
        '[rules.platform_present]\nclause = "S1"',
        '[rules.platform_present]\nclause = "S1"\nmin = 1\nunit = "m"',
        "platform_present",
        ["does not take 'min'"],
    ),
    "number as text": ("min = 150", 'min = "150"', "toe_board_height", ["must be a number"]),
    "unknown table": ("[pack]", "[packs]\n[pack]", None, ["[packs]", "did you mean 'pack'"]),
    "missing pack key": ('jurisdiction = "here"\n', "", None, ["[pack] has no jurisdiction"]),
    "unknown pack key": ('source = "site manager"', 'sauce = "x"', None, ["'sauce'"]),
    "syntax": ('min = 150\nunit = "mm"', 'min = 150\nunit = "mm', None, ["not valid TOML"]),
}


@pytest.mark.parametrize("case", list(BAD))
def test_a_bad_pack_gives_one_line_naming_the_file_the_rule_and_the_problem(tmp_path, case):
    old, new, rule, words = BAD[case]
    assert old in GOOD
    path = _write(tmp_path, GOOD.replace(old, new, 1))
    msg = _error(path)
    assert msg.startswith(str(path)), msg
    if rule is not None:
        assert f"rule {rule!r}" in msg, msg
    for w in words:
        assert w in msg, msg


def test_a_toml_syntax_error_names_the_line(tmp_path):
    text = GOOD.replace('unit = "mm"', 'unit = "mm', 1)
    line = text.splitlines().index('unit = "mm') + 1
    msg = _error(_write(tmp_path, text))
    assert f"line {line}" in msg, msg


def test_a_pack_without_rules_or_with_a_rule_that_is_not_a_table(tmp_path):
    head = GOOD.split("[rules.")[0]
    msg = _error(_write(tmp_path, head, "empty.toml"))
    assert "empty.toml" in msg
    assert "no [rules.<id>] tables" in msg
    msg = _error(_write(tmp_path, head + "[rules]\naccess = 3\n", "flat.toml"))
    assert "flat.toml" in msg
    assert "rule 'access' must be a table" in msg


def test_an_unknown_pack_id_lists_the_built_in_packs():
    msg = _error("osah")
    assert "'osah'" in msg
    assert "did you mean 'osha'" in msg
    assert all(p in msg for p in PACKS)


def test_a_folder_or_a_missing_file_is_named(tmp_path):
    folder = tmp_path / "packs.toml"
    folder.mkdir()
    msg = _error(folder)
    assert msg.startswith(str(folder))
    assert "folder" in msg
    missing = tmp_path / "nosuch.toml"
    msg = _error(missing)
    assert msg.startswith(str(missing))
    assert "no such file" in msg


def test_enabled_false_leaves_the_rule_out(tmp_path):
    text = GOOD.replace('clause = "S2"', 'clause = "S2"\nenabled = false', 1)
    pack = load_rules(_write(tmp_path, text))
    assert "toe_board_height" not in pack.limits
    assert "toe_board_height" in pack.not_applied()
    assert "toe_board_height" in pack.to_dict()["not_applied"]
    # a switched-off rule need not carry its values, but enabled must be a bool
    off = GOOD.replace('min = 150\nunit = "mm"', "enabled = false", 1)
    assert "toe_board_height" not in load_rules(_write(tmp_path, off, "off.toml")).limits
    msg = _error(_write(tmp_path, GOOD.replace("verified = true", 'enabled = "no"'), "e.toml"))
    assert "rule 'toe_board_height'" in msg
    assert "enabled must be true or false" in msg


def test_parse_rules_names_its_origin():
    doc = tomllib.loads(GOOD.replace("mni", "min"))
    assert parse_rules(doc, origin="mine").origin == "mine"
    doc["rules"]["toe_board_height"]["mni"] = 1
    with pytest.raises(InvalidInputError, match=r"^mine: rule 'toe_board_height'"):
        parse_rules(doc, origin="mine")
