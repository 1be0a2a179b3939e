"""Change since the last inspection: two as-built models aligned, their components and findings
compared, what is absent judged ``removed`` or ``not_observed`` with the new report's evidence.

:func:`compare_reports` gives :class:`Changes`; :class:`ChangeParams` holds its tolerances.
Given the two scans' points (:class:`ScanPoints`), a component one model lacks is looked for
in the other scan first (:class:`PointEvidence`): a detector's miss is no change.
"""

from scaffscan.changes._compare import compare_reports
from scaffscan.changes._params import ChangeParams
from scaffscan.changes._points import PointEvidence, ScanPoints
from scaffscan.changes._types import (
    COMPONENT_CHANGES,
    FINDING_CHANGES,
    Change,
    Changes,
    FindingChange,
)

__all__ = [
    "COMPONENT_CHANGES",
    "FINDING_CHANGES",
    "Change",
    "ChangeParams",
    "Changes",
    "FindingChange",
    "PointEvidence",
    "ScanPoints",
    "compare_reports",
]
