"""A rule's values from a pack (:class:`Limit`), in SI, and the units a pack may write them in.

Both the rule registry (``_base``: a rule checks against a :class:`Limit`) and the pack reader
(``_pack``: it makes them) import this module; it imports neither.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from scaffscan._units import LENGTH_UNITS
from scaffscan.model import Severity

__all__ = ["PACK_UNITS", "Limit"]

_LENGTH_ORDER = ("m", "cm", "mm", "in", "ft")
"""The order in which pack messages list the length units (metric first); a unit of
:data:`~scaffscan._units.LENGTH_UNITS` not named here follows them."""


def _listed(unit: str) -> int:
    """A length unit's place in the messages' order (see ``_LENGTH_ORDER``)."""
    return _LENGTH_ORDER.index(unit) if unit in _LENGTH_ORDER else len(_LENGTH_ORDER)


PACK_UNITS: Mapping[str, Mapping[str, float]] = {
    "length": {u: LENGTH_UNITS[u] for u in sorted(LENGTH_UNITS, key=_listed)},
    "angle": {"deg": 1.0},
    "count": {"bays": 1.0},
}
"""The units a pack may write each dimension's values in, and their size in SI (metres, degrees,
counts); lengths are the one table of :data:`scaffscan._units.LENGTH_UNITS`."""


@dataclass(frozen=True)
class Limit:
    """One rule's values from a pack, in SI (metres, degrees, counts).

    ``unit`` is the unit the pack wrote; :meth:`show` gives a value back in it.
    """

    rule: str
    clause: str
    unit: str | None = None
    min: float | None = None
    max: float | None = None
    value: float | None = None
    sizes: tuple[float, ...] = ()
    tolerance: float | None = None
    severity: Severity | None = None
    source: str = ""
    verified: bool = False
    note: str = ""

    def show(self, si: float) -> str:
        """``si`` (metres, degrees or a count) in the pack's unit, e.g. ``'38 in'``."""
        if self.unit is None:
            return f"{si:g}"
        scale = next(u[self.unit] for u in PACK_UNITS.values() if self.unit in u)
        return f"{si / scale:.3g} {self.unit}"

    def to_dict(self) -> dict[str, Any]:
        return {
            "rule": self.rule,
            "clause": self.clause,
            "unit": self.unit,
            "min": self.min,
            "max": self.max,
            "value": self.value,
            "sizes": list(self.sizes),
            "tolerance": self.tolerance,
            "severity": None if self.severity is None else self.severity.value,
            "source": self.source,
            "verified": self.verified,
            "note": self.note,
        }
