"""What people open: ``report.html`` (one offline file with a 3D view), and what it rests on:
the verdict, each component's status, the places to look at, the points each component shows.

The CAD, BIM and labelled-cloud files are :mod:`scaffscan.export`'s.
"""

from scaffscan.report._files import atomic_output, check_output, write_text_atomic
from scaffscan.report._html import MAX_VIEW_POINTS, render_html, write_html
from scaffscan.report._labels import LabelParams, label_points, semantic_labels
from scaffscan.report._status import (
    SEVERITY_ORDER,
    STATUS_CODES,
    Place,
    Verdict,
    component_statuses,
    places,
    verdict,
)

__all__ = [
    "MAX_VIEW_POINTS",
    "SEVERITY_ORDER",
    "STATUS_CODES",
    "LabelParams",
    "Place",
    "Verdict",
    "atomic_output",
    "check_output",
    "component_statuses",
    "label_points",
    "places",
    "render_html",
    "semantic_labels",
    "verdict",
    "write_html",
    "write_text_atomic",
]
