"""The result of comparing two inspections: component changes, finding changes, the alignment."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from scaffscan.changes._params import ChangeParams
from scaffscan.typing import FloatArray

__all__ = ["COMPONENT_CHANGES", "FINDING_CHANGES", "Change", "Changes", "FindingChange"]

COMPONENT_CHANGES = ("added", "removed", "moved", "changed", "not_observed")
"""What became of a component between the old and the new inspection:

- ``added``: in the new model only (detected from the new scan's points);
- ``removed``: in the old model only, and the new scan saw its place;
- ``moved``: in both, its centre shifted by ``ChangeParams.move_tolerance`` or more;
- ``changed``: in both, in place, with another kind (role), length or diameter;
- ``not_observed``: in the old model only, and the new scan could not show its place: it may
  be there, hidden.
"""

FINDING_CHANGES = ("new", "gone", "open")
"""What became of a finding: raised by the new inspection only, by the old one only, by both."""


def _point(p: FloatArray) -> list[float]:
    return [round(float(v), 4) for v in p]


@dataclass(frozen=True)
class Change:
    """One component change, located in the new scan's frame.

    Attributes
    ----------
    change : str
        One of :data:`COMPONENT_CHANGES`.
    kind : str
        The component's kind (the new one for ``changed``).
    old_id, new_id : str or None
        The component's id in the old and the new report (``None`` where it is in one only).
    location : ndarray of shape (3,)
        Its centre in the new frame (the old place, moved into it, for ``removed`` and
        ``not_observed``), metres.
    bay, lift : str, int or None
        The new model's bay and lift holding ``location`` (``None`` outside every bay).
    deviation : mapping of str to float or str
        ``moved``: ``distance`` (metres) and ``angle_deg``; ``changed``: what changed
        (``length``, ``diameter``: new minus old, metres; ``old_kind``); ``removed`` and
        ``not_observed``: the ``evidence`` (whether the new scan saw the place) and its value;
        ``added``: the same evidence read in the old report, and ``before``: ``"absent"``
        (the old scan saw the place empty) or ``"unseen"`` (it did not show the place: the
        component may have been there already).
    """

    change: str
    kind: str
    old_id: str | None
    new_id: str | None
    location: FloatArray
    bay: str | None
    lift: int | None
    deviation: Mapping[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return {
            "change": self.change,
            "kind": self.kind,
            "old_id": self.old_id,
            "new_id": self.new_id,
            "location": _point(self.location),
            "bay": self.bay,
            "lift": self.lift,
            "deviation": {
                k: (round(float(v), 4) if isinstance(v, float | int | np.floating) else v)
                for k, v in self.deviation.items()
            },
        }


@dataclass(frozen=True)
class FindingChange:
    """One finding ``new``, ``gone`` or still ``open``, located in the new scan's frame.

    ``old_index`` and ``new_index`` are the finding's positions in each report's ``findings``
    (``None`` where it is in one only); ``rule``, ``defect``, ``severity``, ``message``,
    ``measured`` and ``limit`` are the new report's (the old one's for ``gone``).
    """

    change: str
    rule: str
    defect: str
    severity: str
    location: FloatArray
    bay: str | None
    lift: int | None
    old_index: int | None
    new_index: int | None
    message: str
    measured: float | None = None
    limit: float | None = None

    def to_dict(self) -> dict[str, Any]:
        return {
            "change": self.change,
            "rule": self.rule,
            "defect": self.defect,
            "severity": self.severity,
            "location": _point(self.location),
            "bay": self.bay,
            "lift": self.lift,
            "old_index": self.old_index,
            "new_index": self.new_index,
            "message": self.message,
            "measured": self.measured,
            "limit": self.limit,
        }


@dataclass(frozen=True)
class Changes:
    """Everything that changed between two inspections.

    ``changes`` lists only the components that changed (an unchanged one is counted in
    ``n_unchanged``); ``alignment`` is the old-to-new alignment's report form
    (:meth:`scaffscan.register.Alignment.to_dict`). ``evidence`` says what decided the
    components one model lacks: ``old`` and ``new``, each ``"points+stations"`` (that scan's
    points and where its scanner stood), ``"points"`` (its points, no stations) or ``"model"``
    (its cloud not at hand: the reports alone); ``n_confirmed``, the components one model
    lacked whose place the other scan's points show (counted in ``n_unchanged``); ``notes``.
    """

    changes: tuple[Change, ...]
    findings: tuple[FindingChange, ...]
    alignment: Mapping[str, Any]
    n_unchanged: int
    params: ChangeParams
    warnings: tuple[str, ...] = ()
    evidence: Mapping[str, Any] = field(default_factory=dict)

    def counts(self) -> dict[str, int]:
        """The number of each component change, in :data:`COMPONENT_CHANGES` order."""
        return {c: sum(ch.change == c for ch in self.changes) for c in COMPONENT_CHANGES}

    def to_dict(self) -> dict[str, Any]:
        """The ``changes.json`` document."""
        return {
            "changes": [c.to_dict() for c in self.changes],
            "findings": [f.to_dict() for f in self.findings],
            "counts": self.counts(),
            "n_unchanged": int(self.n_unchanged),
            "alignment": dict(self.alignment),
            "params": self.params.to_dict(),
            "warnings": list(self.warnings),
            "evidence": dict(self.evidence),
        }
