"""Compare a scaffold model with the truth: one-to-one matching, detection scores, errors.

:func:`match_components` (from :mod:`scaffscan.model`) pairs two models' components (it knows
nothing of detection, so design compliance uses it too); :func:`evaluate` turns a matching into
precision, recall and F1 per kind, role accuracy and geometric errors; :func:`render_table` and
:func:`render_error_table` show them.
"""

from scaffscan.evaluate._metrics import (
    GROUPS,
    SCORE_KEYS,
    ErrorStat,
    Evaluation,
    KindScore,
    StairScore,
    evaluate,
    points_per_component,
)
from scaffscan.evaluate._table import render_error_table, render_table
from scaffscan.model import MatchedPair, Matching, MatchTolerances, match_components

__all__ = [
    "GROUPS",
    "SCORE_KEYS",
    "ErrorStat",
    "Evaluation",
    "KindScore",
    "MatchTolerances",
    "MatchedPair",
    "Matching",
    "StairScore",
    "evaluate",
    "match_components",
    "points_per_component",
    "render_error_table",
    "render_table",
]
