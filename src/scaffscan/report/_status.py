"""What a report says at a glance: the verdict, each component's status, the places to look at.

A component's status is ``ok`` (seen, no finding names it), ``finding`` (a finding or a design
deviation names it); a place with no component is ``missing`` (a designed component the scan
saw through) or ``not_observed`` (the scan could not tell). A bay is never called safe without
the rules judging it from points: a report with no rules run, no bay or a bay not observed is
``incomplete``, never ``safe``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from scaffscan.model import Report
from scaffscan.typing import FloatArray

__all__ = [
    "SEVERITY_ORDER",
    "STATUS_CODES",
    "Place",
    "Verdict",
    "component_statuses",
    "places",
    "verdict",
]

STATUS_CODES: Mapping[str, int] = {
    "none": 0,
    "ok": 1,
    "finding": 2,
    "missing": 3,
    "not_observed": 4,
}
"""The ``status`` codes of labelled clouds and of the 3D view: 0 a point of no component."""

SEVERITY_ORDER: Mapping[str, int] = {"critical": 0, "major": 1, "minor": 2, "info": 3}


@dataclass(frozen=True)
class Verdict:
    """The report's verdict: ``safe``, ``unsafe``, ``incomplete`` or ``not_checked`` (no rule
    pack was run), and the bay counts behind it."""

    verdict: str
    n_bays: int
    n_safe: int
    n_unsafe: int
    n_not_observed: int

    @property
    def n_judged(self) -> int:
        """Bays the rules judged from points (safe or unsafe)."""
        return self.n_safe + self.n_unsafe


def verdict(report: Report) -> Verdict:
    """The verdict of ``report``: unsafe if any bay is, safe only if every bay was judged safe
    from points, otherwise incomplete (or not_checked without rules).

    Examples
    --------
    >>> from scaffscan.model import ScaffoldModel
    >>> verdict(Report(ScaffoldModel())).verdict
    'not_checked'
    """
    status = report.extra.get("status")
    n_bays = len(report.model.bays)
    if not isinstance(status, Mapping):
        return Verdict("not_checked", n_bays, 0, 0, 0)
    bays = status.get("bays", [])
    count = {s: sum(1 for b in bays if b.get("status") == s) for s in ("safe", "unsafe")}
    n_not = len(bays) - count["safe"] - count["unsafe"]
    if count["unsafe"]:
        word = "unsafe"
    elif n_not or not bays or _unmodelled(status):
        word = "incomplete"
    else:
        word = "safe"
    return Verdict(word, max(n_bays, len(bays)), count["safe"], count["unsafe"], n_not)


def _unmodelled(status: Mapping[str, Any]) -> bool:
    """Whether uprights were seen that no bay holds, or a run has a gap between two bays (a
    part of the scaffold not modelled)."""
    judged = status.get("judged")
    return isinstance(judged, Mapping) and bool(
        judged.get("unmodelled_uprights") or judged.get("bay_gaps")
    )


def _compliance_items(report: Report) -> list[Mapping[str, Any]]:
    comp = report.extra.get("compliance")
    if not isinstance(comp, Mapping):
        return []
    return [it for it in comp.get("items", []) if isinstance(it, Mapping)]


def component_statuses(report: Report) -> tuple[str, ...]:
    """Each component's status, in ``report.model.components`` order: ``finding`` where a
    finding names it or the design check found it deviating, else ``ok``."""
    flagged: set[str] = set()
    for f in report.findings:
        flagged.update(f.components)
    for it in _compliance_items(report):
        if it.get("status") == "deviates" and it.get("as_built"):
            flagged.add(str(it["as_built"]))
    return tuple("finding" if c.id in flagged else "ok" for c in report.model.components)


@dataclass(frozen=True)
class Place:
    """A place the reader is sent to: a finding or a compliance item that is not ``present``.

    ``key`` is ``F<i>`` (finding i) or ``C<i>`` (compliance item i); ``status`` one of
    :data:`STATUS_CODES`; ``location`` (3,) metres, input frame; ``components`` the as-built
    component ids it names."""

    key: str
    status: str
    location: FloatArray
    title: str
    components: tuple[str, ...]


def places(report: Report) -> tuple[Place, ...]:
    """The findings (as ``finding``, or ``not_observed`` for a not-observed defect) and the
    compliance items that are missing, deviate or were not observed."""
    out: list[Place] = []
    for i, f in enumerate(report.findings):
        status = "not_observed" if f.defect == "not_observed" else "finding"
        out.append(
            Place(f"F{i}", status, np.asarray(f.location), f"{f.defect}: {f.message}", f.components)
        )
    for i, it in enumerate(_compliance_items(report)):
        st = it.get("status")
        if st not in ("missing", "deviates", "not_observed") or it.get("location") is None:
            continue
        comps = (str(it["as_built"]),) if it.get("as_built") else ()
        status = "finding" if st == "deviates" else str(st)
        loc = np.asarray(it["location"], dtype=np.float64)
        out.append(Place(f"C{i}", status, loc, str(it.get("message", st)), comps))
    return tuple(out)
