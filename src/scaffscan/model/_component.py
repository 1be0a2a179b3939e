"""Scaffold components and their shapes: tubes, boards and stairs."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from enum import IntEnum, StrEnum
from types import MappingProxyType
from typing import Any

import numpy as np

from scaffscan._validate import as_points, check_positive
from scaffscan.errors import InvalidInputError
from scaffscan.geometry import RigidTransform
from scaffscan.typing import FloatArray

__all__ = [
    "BOARD_KINDS",
    "TUBE_DIAMETER",
    "TUBE_KINDS",
    "Board",
    "Component",
    "ComponentKind",
    "SemanticClass",
    "Shape",
    "Stair",
    "Tube",
    "semantic_class",
]

TUBE_DIAMETER = 0.0483
"""Outer diameter of a standard scaffold tube (EN 39, BS 1139), metres."""


class ComponentKind(StrEnum):
    """What a component is, in the trade's words."""

    UPRIGHT = "upright"
    LEDGER = "ledger"
    TRANSOM = "transom"
    GUARDRAIL = "guardrail"
    BRACE = "brace"
    RAKER = "raker"
    PLATFORM = "platform"
    TOE_BOARD = "toe_board"
    STAIR = "stair"
    BASE_PLATE = "base_plate"
    SHEETING = "sheeting"
    """Sheeting, debris netting or hoarding hung on a face: a vertical ``Board`` (its outline,
    thickness 0) that hides what stands behind it; no scaffold member."""


TUBE_KINDS = frozenset(
    {
        ComponentKind.UPRIGHT,
        ComponentKind.LEDGER,
        ComponentKind.TRANSOM,
        ComponentKind.GUARDRAIL,
        ComponentKind.BRACE,
        ComponentKind.RAKER,
    }
)
BOARD_KINDS = frozenset({ComponentKind.PLATFORM, ComponentKind.TOE_BOARD, ComponentKind.BASE_PLATE})


class SemanticClass(IntEnum):
    """Per-point semantic classes, the seven of the integrated-monitoring pipeline."""

    BACKGROUND = 0
    VERTICAL = 1
    HORIZONTAL = 2
    PLATFORM = 3
    STAIR = 4
    RAKER = 5
    BRACING = 6


_SEMANTIC = {
    ComponentKind.UPRIGHT: SemanticClass.VERTICAL,
    ComponentKind.BASE_PLATE: SemanticClass.VERTICAL,
    ComponentKind.LEDGER: SemanticClass.HORIZONTAL,
    ComponentKind.TRANSOM: SemanticClass.HORIZONTAL,
    ComponentKind.GUARDRAIL: SemanticClass.HORIZONTAL,
    ComponentKind.BRACE: SemanticClass.BRACING,
    ComponentKind.RAKER: SemanticClass.RAKER,
    ComponentKind.PLATFORM: SemanticClass.PLATFORM,
    ComponentKind.TOE_BOARD: SemanticClass.PLATFORM,
    ComponentKind.STAIR: SemanticClass.STAIR,
    ComponentKind.SHEETING: SemanticClass.BACKGROUND,
}


def semantic_class(kind: ComponentKind) -> SemanticClass:
    """The semantic class a component's points carry (toe-boards count as platform).

    Examples
    --------
    >>> semantic_class(ComponentKind.GUARDRAIL).name
    'HORIZONTAL'
    """
    return _SEMANTIC[ComponentKind(kind)]


def _frozen_points(a: Any, *, shape: tuple[int, ...], name: str) -> FloatArray:
    arr = as_points(np.asarray(a, dtype=np.float64).reshape(-1, 3), name=name)
    if arr.shape != shape:
        raise InvalidInputError(f"{name} must have shape {shape}; got {arr.shape}")
    arr = arr.copy()
    arr.flags.writeable = False
    return arr


@dataclass(frozen=True, eq=False)
class Tube:
    """A tube: its axis from ``start`` to ``end`` (3,), outer ``diameter``, metres.

    ``straightness`` is the largest deviation of the tube's centre from the straight axis
    (metres), ``None`` where not measured.

    Examples
    --------
    >>> t = Tube(start=[0, 0, 0], end=[0, 0, 2.0])
    >>> t.length, t.tilt_deg, t.diameter
    (2.0, 0.0, 0.0483)
    """

    start: FloatArray
    end: FloatArray
    diameter: float = TUBE_DIAMETER
    straightness: float | None = None

    def __post_init__(self) -> None:
        s = _frozen_points(self.start, shape=(1, 3), name="tube start")[0]
        e = _frozen_points(self.end, shape=(1, 3), name="tube end")[0]
        if float(np.linalg.norm(e - s)) < 1e-9:
            raise InvalidInputError("tube start and end must differ")
        object.__setattr__(self, "start", s)
        object.__setattr__(self, "end", e)
        object.__setattr__(self, "diameter", check_positive(self.diameter, name="diameter"))

    @property
    def axis(self) -> FloatArray:
        """``[start, end]`` of shape (2, 3)."""
        return np.stack([self.start, self.end])

    @property
    def length(self) -> float:
        return float(np.linalg.norm(self.end - self.start))

    @property
    def direction(self) -> FloatArray:
        """Unit vector from start to end."""
        d = self.end - self.start
        return np.asarray(d / np.linalg.norm(d))

    @property
    def centre(self) -> FloatArray:
        return np.asarray((self.start + self.end) / 2)

    @property
    def tilt_deg(self) -> float:
        """Angle between the axis and the vertical, degrees (0 for an upright)."""
        return float(np.degrees(np.arccos(np.clip(abs(self.direction[2]), 0.0, 1.0))))

    def transformed(self, transform: RigidTransform) -> Tube:
        s, e = transform.apply(self.axis)
        return replace(self, start=s, end=e)


@dataclass(frozen=True, eq=False)
class Board:
    """A board: an oriented rectangle ``corners`` (4, 3) in order around it, and ``thickness``.

    The corners lie on the board's top face for a platform or base plate and on its outer face
    for a toe-board. ``planks`` lists the boards a platform is made of (empty otherwise).

    Examples
    --------
    >>> b = Board(corners=[[0, 0, 2], [2.07, 0, 2], [2.07, 0.73, 2], [0, 0.73, 2]])
    >>> round(b.length, 3), round(b.width, 3), b.tilt_deg
    (2.07, 0.73, 0.0)
    """

    corners: FloatArray
    thickness: float = 0.04
    planks: tuple[Board, ...] = ()

    def __post_init__(self) -> None:
        c = _frozen_points(self.corners, shape=(4, 3), name="board corners")
        e1, e2 = c[1] - c[0], c[3] - c[0]
        if np.linalg.norm(e1) < 1e-6 or np.linalg.norm(e2) < 1e-6:
            raise InvalidInputError("board corners must span a rectangle with non-zero sides")
        object.__setattr__(self, "corners", c)
        object.__setattr__(
            self, "thickness", check_positive(self.thickness, name="thickness", allow_zero=True)
        )
        object.__setattr__(self, "planks", tuple(self.planks))

    @property
    def centre(self) -> FloatArray:
        return np.asarray(self.corners.mean(axis=0))

    @property
    def length(self) -> float:
        """The longer side, metres."""
        a, b = self._sides()
        return max(a, b)

    @property
    def width(self) -> float:
        """The shorter side, metres."""
        a, b = self._sides()
        return min(a, b)

    def _sides(self) -> tuple[float, float]:
        c = self.corners
        return float(np.linalg.norm(c[1] - c[0])), float(np.linalg.norm(c[3] - c[0]))

    @property
    def normal(self) -> FloatArray:
        """Unit normal of the rectangle, pointing up (or +x/+y for a vertical board)."""
        c = self.corners
        n = np.cross(c[1] - c[0], c[3] - c[0])
        n = n / np.linalg.norm(n)
        if n[2] < -1e-12 or (abs(n[2]) <= 1e-12 and (n[0] < 0 or (n[0] == 0 and n[1] < 0))):
            n = -n
        return np.asarray(n)

    @property
    def tilt_deg(self) -> float:
        """Angle between the board's plane and the horizontal, degrees (90 for a toe-board)."""
        return float(np.degrees(np.arccos(np.clip(abs(self.normal[2]), 0.0, 1.0))))

    def transformed(self, transform: RigidTransform) -> Board:
        return replace(
            self,
            corners=transform.apply(self.corners),
            planks=tuple(p.transformed(transform) for p in self.planks),
        )


@dataclass(frozen=True, eq=False)
class Stair:
    """A stair flight: footprint ``corners`` (4, 3), ``n_steps`` treads, ``rise`` and ``going``.

    ``corners[0]`` and ``corners[1]`` are the foot of the flight, ``corners[3]`` and
    ``corners[2]`` its head, so ``corners[3] - corners[0]`` is the walking direction in plan.
    ``rise`` is the height between consecutive treads and ``going`` their horizontal spacing,
    metres.
    """

    corners: FloatArray
    n_steps: int
    rise: float
    going: float

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "corners", _frozen_points(self.corners, shape=(4, 3), name="stair corners")
        )
        if int(self.n_steps) != self.n_steps or self.n_steps < 0:
            raise InvalidInputError(f"n_steps must be a non-negative integer; got {self.n_steps}")
        object.__setattr__(self, "n_steps", int(self.n_steps))
        object.__setattr__(self, "rise", check_positive(self.rise, name="rise", allow_zero=True))
        object.__setattr__(self, "going", check_positive(self.going, name="going", allow_zero=True))

    @property
    def centre(self) -> FloatArray:
        return np.asarray(self.corners.mean(axis=0))

    @property
    def direction(self) -> FloatArray:
        """Unit walking direction in plan (z = 0), foot to head."""
        d = self.corners[3] - self.corners[0]
        d = np.array([d[0], d[1], 0.0])
        return np.asarray(d / np.linalg.norm(d))

    def transformed(self, transform: RigidTransform) -> Stair:
        return replace(self, corners=transform.apply(self.corners))


Shape = Tube | Board | Stair

_SHAPE_OF = {**dict.fromkeys(TUBE_KINDS, Tube), **dict.fromkeys(BOARD_KINDS, Board)}
_SHAPE_OF[ComponentKind.STAIR] = Stair
_SHAPE_OF[ComponentKind.SHEETING] = Board


@dataclass(frozen=True, eq=False)
class Component:
    """One scaffold component with the evidence for it.

    Parameters
    ----------
    id : str
        Unique within its model, e.g. ``"U3"``, ``"L12"``, ``"P1-2"``.
    kind : ComponentKind
    shape : Tube, Board or Stair
        Must match the kind: tubes for upright to raker, boards for platform, toe-board, base
        plate and sheeting (its outline), a stair for a stair.
    n_points : int
        Points that support it (0 for a design or a truth component).
    confidence : float
        In [0, 1]; 1 for design and truth.
    bay, lift : str or None, int or None
        The bay and lift it belongs to, where it belongs to one.
    attrs : mapping
        JSON-serialisable extras (e.g. ``{"side": "front"}``, ``{"defect": "missing_platform"}``).
    scaffold : str or None
        The scaffold it belongs to on a site of several (``"S1"``, ...), where the site was
        split into scaffolds (a tiled inspection); ``None`` otherwise.
    """

    id: str
    kind: ComponentKind
    shape: Shape
    n_points: int = 0
    confidence: float = 1.0
    bay: str | None = None
    lift: int | None = None
    attrs: Mapping[str, Any] = field(default_factory=dict)
    scaffold: str | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.id, str) or not self.id:
            raise InvalidInputError(f"component id must be a non-empty string; got {self.id!r}")
        try:
            kind = ComponentKind(self.kind)
        except ValueError:
            names = ", ".join(k.value for k in ComponentKind)
            raise InvalidInputError(
                f"unknown component kind {self.kind!r}; expected one of {names}"
            ) from None
        want = _SHAPE_OF[kind]
        if not isinstance(self.shape, want):
            raise InvalidInputError(
                f"component {self.id}: a {kind.value} needs a {want.__name__} shape; "
                f"got {type(self.shape).__name__}"
            )
        if self.n_points < 0:
            raise InvalidInputError(f"component {self.id}: n_points must be >= 0")
        if not 0.0 <= self.confidence <= 1.0:
            raise InvalidInputError(f"component {self.id}: confidence must be in [0, 1]")
        object.__setattr__(self, "kind", kind)
        object.__setattr__(self, "n_points", int(self.n_points))
        object.__setattr__(self, "confidence", float(self.confidence))
        object.__setattr__(self, "attrs", MappingProxyType(dict(self.attrs)))

    @property
    def is_tube(self) -> bool:
        return self.kind in TUBE_KINDS

    @property
    def centre(self) -> FloatArray:
        return self.shape.centre

    @property
    def semantic(self) -> SemanticClass:
        return semantic_class(self.kind)

    def transformed(self, transform: RigidTransform) -> Component:
        return replace(self, shape=self.shape.transformed(transform))
