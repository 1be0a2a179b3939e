"""Safety rules: rule packs kept as data, rules as small registered classes, coded findings.

A :class:`RulePack` (one per jurisdiction, TOML in ``scaffscan/rules/packs/``, or your own file)
gives each rule its limit, clause and source (what the law allows; :class:`CheckParams` holds
the checks' own geometry tolerances); :func:`check_rules` runs every rule of the pack over
a levelled model, collects every :class:`~scaffscan.model.Finding` (``defect`` from
:data:`DEFECTS`) and judges each bay and lift ``safe``, ``unsafe`` or ``not_observed``. A place the
scan did not cover is never ``safe``, and an absent component there is ``not_observed``, not
missing.

>>> pack = load_rules("kr")
>>> pack.limits["toe_board_height"].min, pack.limits["toe_board_height"].unit
(0.1, 'cm')
>>> "not_observed" in DEFECTS and "missing_platform" in DEFECTS
True
"""

from scaffscan.rules import _checks  # noqa: F401  (registers the rules)
from scaffscan.rules._base import DEFECTS, RULES, Rule, Scene, register
from scaffscan.rules._limit import Limit
from scaffscan.rules._pack import DEFAULT_PACK, PACKS, RulePack, load_rules, parse_rules
from scaffscan.rules._params import CheckParams
from scaffscan.rules._run import Assessment, BayStatus, LiftStatus, Status, check_rules

__all__ = [
    "DEFAULT_PACK",
    "DEFECTS",
    "PACKS",
    "RULES",
    "Assessment",
    "BayStatus",
    "CheckParams",
    "LiftStatus",
    "Limit",
    "Rule",
    "RulePack",
    "Scene",
    "Status",
    "check_rules",
    "load_rules",
    "parse_rules",
    "register",
]
