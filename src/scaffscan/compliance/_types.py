"""The verdict types of design-compliance checking: tolerances, one item per component, the set."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, fields, replace
from enum import StrEnum
from types import MappingProxyType
from typing import Any

import numpy as np

from scaffscan._validate import as_vector, check_positive, check_range
from scaffscan.errors import InvalidInputError
from scaffscan.geometry import RigidTransform
from scaffscan.model import ComponentKind, MatchTolerances
from scaffscan.typing import FloatArray

__all__ = ["Compliance", "ComplianceItem", "ComplianceTolerances", "Verdict"]


class Verdict(StrEnum):
    """What the scan says about one designed (or one extra as-built) component."""

    PRESENT = "present"
    DEVIATES = "deviates"
    MISSING = "missing"
    NOT_OBSERVED = "not_observed"
    EXTRA = "extra"


_FRACTIONS = ("max_place_coverage", "min_surround_coverage", "min_see_through", "tube_overlap")
_ANGLES = ("orientation_deg", "tube_angle_deg", "board_angle_deg", "stair_angle_deg")


@dataclass(frozen=True, kw_only=True)
class ComplianceTolerances:
    """Deviation tolerances, matching gates and evidence thresholds of :func:`check_compliance`.

    Deviation tolerances (a matched component within all of them is ``present``):

    position : float
        Largest distance of a member from its designed place, metres (default 0.05). Measured
        relative to the member's anchor (the uprights it joins, see :func:`check_compliance`);
        an upright's own position is measured at its foot, in plan.
    length : float
        Largest length error of a tube, platform or toe-board, metres (default 0.10).
    diagonal_length : float
        Largest length error of a brace or raker, metres (default 0.3: their ends sit in
        swivel couplers and are measured short by up to 0.25 m on clean scans).
    orientation_deg : float
        Largest angle between the as-built and designed axis (tube) or normal (board), degrees
        (default 2.0).
    board_size : float
        Largest error of a platform's width or a toe-board's height, metres (default 0.10).
    stair_position : float
        Largest distance between the as-built and designed flight's footprint centres, metres
        (default 0.15; a flight's footprint is measured from its treads).
    steps : int
        Largest difference in the number of treads (default 0: one tread more or fewer deviates).

    Matching gates (after anchoring; a pair outside them is never made):

    tube_offset : float
        Largest distance between the axes' midpoints across the designed axis, metres (0.3; an
        upright 6° out of plumb has its midpoint 0.26 m off).
    tube_angle_deg : float
        Largest angle between two tube axes, degrees (15).
    tube_overlap : float
        Smallest overlap along the designed axis, fraction of the shorter tube (0.3).
    board_centre : float
        Largest distance between board centres, metres (0.4).
    board_size_gate : float
        Largest length and width error, fraction of the designed board's own (0.6).
    board_angle_deg : float
        Largest angle between board normals or long sides, degrees (25).
    stair_centre : float
        Largest distance between flight footprint centres, metres (0.6).
    stair_angle_deg : float
        Largest angle between walking directions in plan, degrees (30).
    skip_cost : float
        Cost, in metres of shift, of leaving an upright unpaired when the uprights of each
        façade line are paired in order to find the local shifts (1.5; more than the largest
        change of shift an over-long bay brings, less than a bay).

    Evidence thresholds for an unmatched designed component:

    place_radius : float
        Points within the component's surface plus this distance count at its place, metres
        (0.03).
    max_place_coverage : float
        ``missing`` needs at most this fraction of the place's pieces holding points (0.08);
        above it something is there that was not resolved: ``not_observed``.
    min_surround_coverage : float
        ``missing`` needs at least this fraction of the surroundings' pieces holding points
        (0.4); below it the scan did not see the place: ``not_observed``.
    min_see_through : float
        ``missing`` needs at least this fraction of the place's pieces with scan points behind
        them, towards the building (0.5); below it the place was hidden: ``not_observed``.
    surround_radius : float
        Pieces of other designed components within this distance of the place make its
        surroundings, metres (0.8; the two ledgers of a lift stand 0.73 m apart).

    Examples
    --------
    >>> ComplianceTolerances(position=0.03).position
    0.03
    >>> ComplianceTolerances.from_mapping({"length": 0.2}).length
    0.2
    """

    position: float = 0.05
    length: float = 0.10
    diagonal_length: float = 0.3
    orientation_deg: float = 2.0
    board_size: float = 0.10
    stair_position: float = 0.15
    steps: int = 0
    tube_offset: float = 0.3
    tube_angle_deg: float = 15.0
    tube_overlap: float = 0.3
    board_centre: float = 0.4
    board_size_gate: float = 0.6
    board_angle_deg: float = 25.0
    stair_centre: float = 0.6
    stair_angle_deg: float = 30.0
    skip_cost: float = 1.5
    place_radius: float = 0.03
    max_place_coverage: float = 0.08
    min_surround_coverage: float = 0.4
    surround_radius: float = 0.8
    min_see_through: float = 0.5

    def __post_init__(self) -> None:
        for f in fields(self):
            name = f.name
            value = getattr(self, name)
            if isinstance(value, np.number):
                value = float(value)
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise InvalidInputError(f"tolerance {name} must be a number; got {value!r}")
            if name == "steps":
                if int(value) != value or value < 0:
                    raise InvalidInputError(f"steps must be a whole number >= 0; got {value!r}")
                object.__setattr__(self, name, int(value))
            elif name in _FRACTIONS:
                object.__setattr__(self, name, check_range(value, name=name, low=0.0, high=1.0))
            elif name in _ANGLES:
                v = check_range(value, name=name, low=0.0, high=180.0)
                object.__setattr__(self, name, check_positive(v, name=name))
            else:
                object.__setattr__(self, name, check_positive(value, name=name))

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any]) -> ComplianceTolerances:
        """Tolerances from a mapping such as ``{"position": 0.03}``; unknown keys are refused.

        Raises
        ------
        InvalidInputError
            One line naming the unknown key(s) and the allowed ones.
        """
        if not isinstance(values, Mapping):
            raise InvalidInputError(f"tolerances must be a mapping; got {type(values).__name__}")
        allowed = [f.name for f in fields(cls)]
        unknown = sorted(str(k) for k in values if k not in allowed)
        if unknown:
            raise InvalidInputError(
                f"unknown compliance tolerance {', '.join(unknown)}; allowed: {', '.join(allowed)}"
            )
        return cls(**{str(k): v for k, v in values.items()})

    def to_dict(self) -> dict[str, float]:
        return {k: (int(v) if k == "steps" else float(v)) for k, v in asdict(self).items()}

    def match_gates(self) -> MatchTolerances:
        """The matching gates as :func:`scaffscan.model.match_components` takes them."""
        return MatchTolerances(
            tube_angle_deg=self.tube_angle_deg,
            tube_offset=self.tube_offset,
            tube_overlap=self.tube_overlap,
            board_centre=self.board_centre,
            board_size=self.board_size_gate,
            board_angle_deg=self.board_angle_deg,
            stair_centre=self.stair_centre,
            stair_angle_deg=self.stair_angle_deg,
        )


def _frozen_map(m: Mapping[str, float]) -> Mapping[str, float]:
    return MappingProxyType({str(k): float(v) for k, v in m.items()})


def _json(v: float) -> float | int | None:
    f = float(v)
    if not np.isfinite(f):
        return None
    return int(f) if f.is_integer() and abs(f) < 1e15 else round(f, 6)


@dataclass(frozen=True)
class ComplianceItem:
    """The verdict on one designed component (or one extra as-built component).

    Parameters
    ----------
    design_id : str or None
        The designed component; ``None`` for an ``extra``.
    kind : ComponentKind
        The designed kind (the as-built kind for an ``extra``).
    status : Verdict
    location : ndarray of shape (3,)
        The designed component's centre (the as-built one's for an ``extra``), metres, in the
        frame the models were given in.
    as_built : str or None
        The matched (or extra) as-built component's id.
    deviation : mapping
        ``position`` (m), ``length`` (m, as-built minus design), ``orientation_deg``,
        ``width`` / ``height`` (m, platform width, toe-board height), ``steps`` (treads,
        as-built minus design); empty where nothing was matched.
    tolerance : mapping
        The tolerance that applied to each deviation key.
    exceeded : tuple of str
        The deviation keys beyond their tolerance (non-empty exactly when ``deviates``).
    evidence : mapping
        The numbers behind ``missing`` and ``not_observed``: ``place_coverage``,
        ``see_through``, ``surround_coverage`` (fractions 0..1), ``place_pieces``,
        ``shared_pieces``, ``surround_pieces`` (counts).
    bay, lift : str or None, int or None
    message : str
        One line for the user.
    """

    design_id: str | None
    kind: ComponentKind
    status: Verdict
    location: FloatArray
    as_built: str | None = None
    deviation: Mapping[str, float] = field(default_factory=dict)
    tolerance: Mapping[str, float] = field(default_factory=dict)
    exceeded: tuple[str, ...] = ()
    evidence: Mapping[str, float] = field(default_factory=dict)
    bay: str | None = None
    lift: int | None = None
    message: str = ""

    def __post_init__(self) -> None:
        loc = as_vector(self.location, name="location").copy()
        loc.flags.writeable = False
        object.__setattr__(self, "location", loc)
        object.__setattr__(self, "kind", ComponentKind(self.kind))
        object.__setattr__(self, "status", Verdict(self.status))
        object.__setattr__(self, "deviation", _frozen_map(self.deviation))
        object.__setattr__(self, "tolerance", _frozen_map(self.tolerance))
        object.__setattr__(self, "evidence", _frozen_map(self.evidence))
        object.__setattr__(self, "exceeded", tuple(self.exceeded))
        if bool(self.exceeded) != (self.status is Verdict.DEVIATES):
            raise InvalidInputError(
                f"item {self.design_id}: exceeded must be non-empty exactly when it deviates"
            )

    def to_dict(self) -> dict[str, Any]:
        return {
            "design_id": self.design_id,
            "kind": self.kind.value,
            "status": self.status.value,
            "location": [round(float(v), 6) for v in self.location],
            "as_built": self.as_built,
            "deviation": {k: _json(v) for k, v in self.deviation.items()},
            "tolerance": {k: _json(v) for k, v in self.tolerance.items()},
            "exceeded": list(self.exceeded),
            "evidence": {k: _json(v) for k, v in self.evidence.items()},
            "bay": self.bay,
            "lift": self.lift,
            "message": self.message,
        }

    def transformed(self, transform: RigidTransform) -> ComplianceItem:
        """The item with its location moved by ``transform`` (deviations are frame-free)."""
        return replace(self, location=transform.apply(self.location[None, :])[0])


_COUNTS = ("design", "detected", "matched", "present", "deviates", "missing", "not_observed")


@dataclass(frozen=True)
class Compliance:
    """The result of :func:`check_compliance`: one item per designed component, then extras."""

    items: tuple[ComplianceItem, ...]
    tolerances: ComplianceTolerances
    detected: Mapping[str, int] = field(default_factory=dict)
    """As-built quantity per kind (value of :class:`ComponentKind`)."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "items", tuple(self.items))
        object.__setattr__(
            self, "detected", MappingProxyType({str(k): int(v) for k, v in self.detected.items()})
        )

    def __len__(self) -> int:
        return len(self.items)

    def of_status(self, status: Verdict | str) -> tuple[ComplianceItem, ...]:
        s = Verdict(status)
        return tuple(i for i in self.items if i.status is s)

    @property
    def by_design(self) -> dict[str, ComplianceItem]:
        """Designed component id -> its item."""
        return {i.design_id: i for i in self.items if i.design_id is not None}

    def summary(self) -> list[dict[str, Any]]:
        """Per kind, like the design-compliance study's table.

        Each row: ``kind``, ``design`` (quantity in the design), ``detected`` (as-built
        quantity), ``matched`` (designed items with an as-built match), then the counts of
        ``present``, ``deviates``, ``missing``, ``not_observed`` and ``extra``. Kinds in
        :class:`ComponentKind` order, only those that occur.
        """
        rows = []
        for kind in ComponentKind:
            mine = [i for i in self.items if i.kind is kind]
            det = int(self.detected.get(kind.value, 0))
            if not mine and det == 0:
                continue
            row: dict[str, Any] = {"kind": kind.value}
            row.update(dict.fromkeys(_COUNTS, 0))
            row["extra"] = 0
            row["detected"] = det
            for i in mine:
                if i.status is Verdict.EXTRA:
                    row["extra"] += 1
                    continue
                row["design"] += 1
                row[i.status.value] += 1
                if i.as_built is not None:
                    row["matched"] += 1
            rows.append(row)
        return rows

    def transformed(self, transform: RigidTransform) -> Compliance:
        """Every item's location moved by ``transform``."""
        return replace(self, items=tuple(i.transformed(transform) for i in self.items))

    def to_dict(self) -> dict[str, Any]:
        return {
            "tolerances": self.tolerances.to_dict(),
            "items": [i.to_dict() for i in self.items],
            "summary": self.summary(),
        }
