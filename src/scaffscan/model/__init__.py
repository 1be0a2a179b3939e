"""The scaffold model: components, bays, findings and their report.json form.

One :class:`ScaffoldModel` holds simulator truth, the detected as-built scaffold and the design,
so checking detection and checking compliance are the same comparison.
"""

from scaffscan.model._component import (
    BOARD_KINDS,
    TUBE_DIAMETER,
    TUBE_KINDS,
    Board,
    Component,
    ComponentKind,
    SemanticClass,
    Shape,
    Stair,
    Tube,
    semantic_class,
)
from scaffscan.model._finding import Finding, Severity
from scaffscan.model._json import (
    SCHEMA_ID,
    InputInfo,
    Report,
    component_from_dict,
    component_to_dict,
    finding_from_dict,
    finding_to_dict,
    report_schema,
)
from scaffscan.model._match import MatchedPair, Matching, MatchTolerances, match_components
from scaffscan.model._mesh import mesh_scaffold
from scaffscan.model._scaffold import Bay, Lift, ModelSource, ScaffoldModel

__all__ = [
    "BOARD_KINDS",
    "SCHEMA_ID",
    "TUBE_DIAMETER",
    "TUBE_KINDS",
    "Bay",
    "Board",
    "Component",
    "ComponentKind",
    "Finding",
    "InputInfo",
    "Lift",
    "MatchTolerances",
    "MatchedPair",
    "Matching",
    "ModelSource",
    "Report",
    "ScaffoldModel",
    "SemanticClass",
    "Severity",
    "Shape",
    "Stair",
    "Tube",
    "component_from_dict",
    "component_to_dict",
    "finding_from_dict",
    "finding_to_dict",
    "match_components",
    "mesh_scaffold",
    "report_schema",
    "semantic_class",
]
