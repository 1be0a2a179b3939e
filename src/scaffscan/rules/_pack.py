"""Rule packs: the limits of one jurisdiction, kept as data (TOML) and checked on load.

A pack file has a ``[pack]`` table (``id``, ``name``, ``jurisdiction``, ``source``, optional
``version`` and ``note``) and one ``[rules.<rule id>]`` table per rule it applies::

    [rules.toe_board_height]
    clause = "1926.451(h)(4)(i)"
    min = 3.5
    unit = "in"
    source = "29 CFR 1926.451 General requirements (scaffolds)"
    verified = true
    note = "toeboards shall be capable of ... at least 3 1/2 inches high"

Keys: ``clause`` (required), ``min`` / ``max`` / ``value`` (numbers, as the rule needs), ``unit``
(required with any number: m, cm, mm, in, ft for lengths; deg for angles; bays for counts),
``sizes`` (a list in ``unit``) and ``tolerance`` (in ``unit``) where the rule takes them,
``severity`` (critical, major, minor, info), ``source``, ``verified`` (whether the value was
checked against its source), ``note``, ``enabled`` (false leaves the rule out). A rule the pack
does not name is not run, and the report says so.
"""

from __future__ import annotations

import difflib
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from types import MappingProxyType
from typing import Any

from scaffscan.errors import InvalidInputError
from scaffscan.io import read_toml
from scaffscan.model import Severity
from scaffscan.rules._base import RULES
from scaffscan.rules._limit import PACK_UNITS, Limit

__all__ = ["DEFAULT_PACK", "PACKS", "RulePack", "load_rules", "parse_rules"]

PACKS: Mapping[str, str] = MappingProxyType(
    {
        "en": "Europe: EN 12811-1 scaffolds and EN 13374 edge protection (general)",
        "osha": "United States: OSHA 29 CFR 1926 Subpart L (scaffolds)",
        "hk": "Hong Kong: Cap. 59I and the Code of Practice for Metal Scaffolding Safety",
        "kr": "Korea: MOEL Occupational Safety and Health Standards Rules (KOSHA)",
    }
)
"""The built-in packs by id (``--rules ID``)."""

DEFAULT_PACK = "en"

_PACK_KEYS = frozenset({"id", "name", "jurisdiction", "source", "version", "note"})
_ENTRY_KEYS = frozenset(
    {"clause", "min", "max", "value", "unit", "sizes", "tolerance", "severity", "source"}
    | {"verified", "note", "enabled"}
)
_NUMBERS = ("min", "max", "value")


@dataclass(frozen=True)
class RulePack:
    """A jurisdiction's rule pack: its description and a :class:`Limit` per rule it applies."""

    id: str
    name: str
    jurisdiction: str
    source: str
    origin: str
    limits: Mapping[str, Limit] = field(default_factory=dict)
    version: str = ""
    note: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "limits", MappingProxyType(dict(self.limits)))

    def not_applied(self) -> tuple[str, ...]:
        """Registered rules this pack does not apply."""
        return tuple(r for r in RULES if r not in self.limits)

    def to_dict(self) -> dict[str, Any]:
        """What the report records: the pack, where it came from, and every value used."""
        return {
            "pack": self.id,
            "name": self.name,
            "jurisdiction": self.jurisdiction,
            "source": self.source,
            "version": self.version,
            "origin": self.origin,
            "rules": [lim.to_dict() for lim in self.limits.values()],
            "not_applied": list(self.not_applied()),
        }


def _suggest(word: str, choices: Any) -> str:
    near = difflib.get_close_matches(word, list(choices), n=1)
    return f"; did you mean {near[0]!r}?" if near else ""


def _number(label: str, rule: str, key: str, v: Any) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise InvalidInputError(f"{label}: rule {rule!r}: {key} must be a number; got {v!r}")
    return float(v)


def _text(label: str, where: str, key: str, v: Any) -> str:
    if not isinstance(v, str):
        raise InvalidInputError(f"{label}: {where}: {key} must be a string; got {v!r}")
    return v


def _limit(label: str, rule_id: str, entry: Any) -> Limit | None:
    if rule_id not in RULES:
        raise InvalidInputError(
            f"{label}: rule {rule_id!r} is not known{_suggest(rule_id, RULES)} "
            f"(known rules: {', '.join(RULES)})"
        )
    if not isinstance(entry, Mapping):
        raise InvalidInputError(f"{label}: rule {rule_id!r} must be a table ([rules.{rule_id}])")
    cls = RULES[rule_id]
    where = f"rule {rule_id!r}"
    for key in entry:
        if key not in _ENTRY_KEYS:
            raise InvalidInputError(
                f"{label}: {where}: key {key!r} is not known{_suggest(key, _ENTRY_KEYS)} "
                f"(keys: {', '.join(sorted(_ENTRY_KEYS))})"
            )
    enabled = entry.get("enabled", True)
    if not isinstance(enabled, bool):
        raise InvalidInputError(f"{label}: {where}: enabled must be true or false")
    if "clause" not in entry:
        raise InvalidInputError(
            f"{label}: {where} has no clause; every rule must cite the clause it applies"
        )
    allowed = cls.needs | cls.accepts
    for key in ("min", "max", "value", "sizes", "tolerance"):
        if key in entry and key not in allowed:
            takes = ", ".join(sorted(allowed)) or "no values, only a clause"
            raise InvalidInputError(f"{label}: {where} does not take {key!r}; it takes {takes}")
    missing = [k for k in sorted(cls.needs) if k not in entry]
    if missing and enabled:
        raise InvalidInputError(f"{label}: {where} needs {' and '.join(missing)}")
    has_number = any(k in entry for k in (*_NUMBERS, "sizes", "tolerance"))
    unit = entry.get("unit")
    scale = 1.0
    if has_number:
        if unit is None:
            raise InvalidInputError(
                f"{label}: {where}: its values have no unit; add unit = "
                f"{next(iter(PACK_UNITS[cls.dimension]))!r} (or another "
                f"{cls.dimension} unit: {', '.join(PACK_UNITS[cls.dimension])})"
            )
        units = PACK_UNITS.get(cls.dimension, {})
        if unit not in units:
            raise InvalidInputError(
                f"{label}: {where}: unit {unit!r} is not a {cls.dimension} unit; use one of "
                f"{', '.join(units) or 'none (the rule takes no values)'}"
            )
        scale = units[unit]
    elif unit is not None:
        unit = _text(label, where, "unit", unit)
        if not any(unit in u for u in PACK_UNITS.values()):
            raise InvalidInputError(f"{label}: {where}: unit {unit!r} is not known")
    nums = {k: _number(label, rule_id, k, entry[k]) * scale for k in _NUMBERS if k in entry}
    if "min" in nums and "max" in nums and nums["min"] > nums["max"]:
        raise InvalidInputError(f"{label}: {where}: min is larger than max")
    sizes: tuple[float, ...] = ()
    if "sizes" in entry:
        raw = entry["sizes"]
        if not isinstance(raw, list) or not raw:
            raise InvalidInputError(f"{label}: {where}: sizes must be a non-empty list of numbers")
        sizes = tuple(sorted(_number(label, rule_id, "sizes", v) * scale for v in raw))
    tol = None
    if "tolerance" in entry:
        tol = _number(label, rule_id, "tolerance", entry["tolerance"]) * scale
    sev = entry.get("severity")
    if sev is not None:
        try:
            sev = Severity(sev)
        except ValueError:
            raise InvalidInputError(
                f"{label}: {where}: severity {sev!r} is not one of "
                f"{', '.join(s.value for s in Severity)}"
            ) from None
    verified = entry.get("verified", False)
    if not isinstance(verified, bool):
        raise InvalidInputError(f"{label}: {where}: verified must be true or false")
    if not enabled:
        return None
    return Limit(
        rule=rule_id,
        clause=_text(label, where, "clause", entry["clause"]),
        unit=unit,
        min=nums.get("min"),
        max=nums.get("max"),
        value=nums.get("value"),
        sizes=sizes,
        tolerance=tol,
        severity=sev,
        source=_text(label, where, "source", entry.get("source", "")),
        verified=verified,
        note=_text(label, where, "note", entry.get("note", "")),
    )


def parse_rules(doc: Mapping[str, Any], *, origin: str) -> RulePack:
    """A :class:`RulePack` from the tables of a pack file; ``origin`` names it in messages.

    Raises
    ------
    InvalidInputError
        One line naming ``origin``, the rule and the problem: an unknown table, rule or key
        (with the nearest known name), a value without a unit, a unit of the wrong kind, a
        rule without its clause or the values it needs.

    Examples
    --------
    >>> pack = parse_rules({"pack": {"id": "site", "name": "Site rules",
    ...     "jurisdiction": "anywhere", "source": "site manager"},
    ...     "rules": {"toe_board_height": {"clause": "4.2", "min": 150, "unit": "mm"}}},
    ...     origin="site.toml")
    >>> pack.limits["toe_board_height"].min
    0.15
    """
    for key in doc:
        if key not in ("pack", "rules"):
            raise InvalidInputError(
                f"{origin}: table [{key}] is not known{_suggest(key, ('pack', 'rules'))}; a pack "
                "has a [pack] table and [rules.<id>] tables"
            )
    head = doc.get("pack")
    if not isinstance(head, Mapping):
        raise InvalidInputError(f"{origin}: no [pack] table; give id, name, jurisdiction, source")
    for key in head:
        if key not in _PACK_KEYS:
            raise InvalidInputError(
                f"{origin}: [pack] key {key!r} is not known{_suggest(key, _PACK_KEYS)} "
                f"(keys: {', '.join(sorted(_PACK_KEYS))})"
            )
    for key in ("id", "name", "jurisdiction", "source"):
        if key not in head:
            raise InvalidInputError(f"{origin}: [pack] has no {key}")
    rules = doc.get("rules", {})
    if not isinstance(rules, Mapping) or not rules:
        raise InvalidInputError(f"{origin}: no [rules.<id>] tables; the pack applies no rule")
    limits = {}
    for rule_id, entry in rules.items():
        lim = _limit(origin, rule_id, entry)
        if lim is not None:
            limits[rule_id] = lim
    return RulePack(
        id=_text(origin, "[pack]", "id", head["id"]),
        name=_text(origin, "[pack]", "name", head["name"]),
        jurisdiction=_text(origin, "[pack]", "jurisdiction", head["jurisdiction"]),
        source=_text(origin, "[pack]", "source", head["source"]),
        version=_text(origin, "[pack]", "version", head.get("version", "")),
        note=_text(origin, "[pack]", "note", head.get("note", "")),
        origin=origin,
        limits=limits,
    )


def load_rules(rules: str | os.PathLike[str] = DEFAULT_PACK) -> RulePack:
    """A built-in pack by id (``"en"``, ``"osha"``, ``"hk"``, ``"kr"``) or a pack file.

    Raises
    ------
    InvalidInputError
        An unknown pack id (the message lists the built-in ones) or a bad pack file.

    Examples
    --------
    >>> pack = load_rules("osha")
    >>> pack.limits["top_rail_height"].show(pack.limits["top_rail_height"].min)
    '38 in'
    """
    text = os.fspath(rules)
    if text in PACKS:
        ref = resources.files("scaffscan.rules").joinpath(f"packs/{text}.toml")
        with resources.as_file(ref) as path:
            return parse_rules(read_toml(path), origin=f"{text} (built-in pack)")
    if not text.endswith(".toml") and not Path(text).exists():
        raise InvalidInputError(
            f"unknown rule pack {text!r}{_suggest(text, PACKS)}; built-in packs: "
            f"{', '.join(PACKS)}, or give the path of a .toml pack file"
        )
    return parse_rules(read_toml(text), origin=text)
