"""Bays, lifts and the ScaffoldModel that holds truth, as-built and design alike."""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass, field, replace
from enum import StrEnum
from types import MappingProxyType
from typing import Any

import numpy as np

from scaffscan._validate import as_points
from scaffscan.errors import InvalidInputError, MissingFieldError
from scaffscan.geometry import RigidTransform
from scaffscan.model._component import Board, Component, ComponentKind, Stair, Tube
from scaffscan.typing import FloatArray

__all__ = ["Bay", "Lift", "ModelSource", "ScaffoldModel"]


class ModelSource(StrEnum):
    """Where a model came from."""

    TRUTH = "truth"
    AS_BUILT = "as_built"
    DESIGN = "design"


@dataclass(frozen=True)
class Lift:
    """One lift of a bay: its index (1 = lowest working level), deck level ``z`` in metres, and
    the id of the platform on it (``None`` where there is none).

    ``coverage`` says how well the scan saw the places where this lift's components would be:
    zone name (``"deck"``, ``"guardrail"``, ``"toe_board"`` …) to the fraction of the zone's
    cells that hold scan points, 0..1. Empty for a design or truth model. A zone with low
    coverage and no component is *not observed*, not *missing*.
    """

    lift: int
    z: float
    platform: str | None = None
    coverage: Mapping[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "coverage", MappingProxyType({k: float(v) for k, v in self.coverage.items()})
        )


@dataclass(frozen=True, eq=False)
class Bay:
    """A bay: the plan rectangle between four uprights and its lifts.

    Parameters
    ----------
    id : str
    corners : array_like of shape (4, 3)
        The four upright base positions, in order around the bay, metres.
    lifts : sequence of Lift
        Lowest first.
    uprights : sequence of str
        Ids of the four uprights, in the order of ``corners`` (empty where unknown).
    stair : str or None
        Id of the stair the bay holds, where it is a stair bay.
    scaffold : str or None
        The scaffold it belongs to on a site of several (``"S1"``, ...), where the site was
        split into scaffolds (a tiled inspection); ``None`` otherwise.
    """

    id: str
    corners: FloatArray
    lifts: tuple[Lift, ...] = ()
    uprights: tuple[str, ...] = ()
    stair: str | None = None
    scaffold: str | None = None

    def __post_init__(self) -> None:
        c = as_points(self.corners, name=f"bay {self.id} corners").copy()
        if c.shape != (4, 3):
            raise InvalidInputError(f"bay {self.id} corners must have shape (4, 3); got {c.shape}")
        c.flags.writeable = False
        object.__setattr__(self, "corners", c)
        object.__setattr__(self, "lifts", tuple(self.lifts))
        object.__setattr__(self, "uprights", tuple(self.uprights))

    @property
    def length(self) -> float:
        """Length along the first side (corners 0 to 1), metres."""
        return float(np.linalg.norm(self.corners[1, :2] - self.corners[0, :2]))

    @property
    def width(self) -> float:
        """Width along the second side (corners 0 to 3), metres."""
        return float(np.linalg.norm(self.corners[3, :2] - self.corners[0, :2]))

    @property
    def centre(self) -> FloatArray:
        return np.asarray(self.corners.mean(axis=0))

    def transformed(self, transform: RigidTransform) -> Bay:
        moved = tuple(
            replace(lf, z=float(transform.apply([[*self.centre[:2], lf.z]])[0, 2]))
            for lf in self.lifts
        )
        return replace(self, corners=transform.apply(self.corners), lifts=moved)


@dataclass(frozen=True, eq=False)
class ScaffoldModel:
    """A scaffold: components and bays, from one source (truth, as-built or design).

    Examples
    --------
    >>> from scaffscan.model import Tube
    >>> m = ScaffoldModel([Component("U1", "upright", Tube([0, 0, 0], [0, 0, 2]))])
    >>> len(m), m["U1"].kind.value, [c.id for c in m.of_kind("upright")]
    (1, 'upright', ['U1'])
    """

    components: tuple[Component, ...] = ()
    bays: tuple[Bay, ...] = ()
    source: ModelSource = ModelSource.TRUTH
    metadata: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        comps = tuple(self.components)
        ids = [c.id for c in comps]
        if len(set(ids)) != len(ids):
            dup = sorted({i for i in ids if ids.count(i) > 1})
            raise InvalidInputError(f"component ids must be unique; repeated: {', '.join(dup)}")
        bay_ids = [b.id for b in self.bays]
        if len(set(bay_ids)) != len(bay_ids):
            raise InvalidInputError("bay ids must be unique")
        object.__setattr__(self, "components", comps)
        object.__setattr__(self, "bays", tuple(self.bays))
        object.__setattr__(self, "source", ModelSource(self.source))
        object.__setattr__(self, "metadata", MappingProxyType(dict(self.metadata)))
        object.__setattr__(self, "_index", {c.id: i for i, c in enumerate(comps)})

    def __len__(self) -> int:
        return len(self.components)

    def __iter__(self) -> Iterator[Component]:
        return iter(self.components)

    def __contains__(self, component_id: object) -> bool:
        return component_id in self._index  # type: ignore[attr-defined]

    def __getitem__(self, component_id: str) -> Component:
        try:
            return self.components[self._index[component_id]]  # type: ignore[attr-defined]
        except KeyError:
            raise MissingFieldError(f"the model has no component {component_id!r}") from None

    def index_of(self, component_id: str) -> int:
        """Position of a component in ``components`` (the per-point ``component`` field value)."""
        self[component_id]
        return int(self._index[component_id])  # type: ignore[attr-defined]

    def of_kind(self, *kinds: ComponentKind | str) -> tuple[Component, ...]:
        want = {ComponentKind(k) for k in kinds}
        return tuple(c for c in self.components if c.kind in want)

    def bay(self, bay_id: str) -> Bay:
        for b in self.bays:
            if b.id == bay_id:
                return b
        raise MissingFieldError(f"the model has no bay {bay_id!r}")

    def counts(self) -> dict[str, int]:
        """Number of components per kind (kinds with none are left out)."""
        out: dict[str, int] = {}
        for c in self.components:
            out[c.kind.value] = out.get(c.kind.value, 0) + 1
        return out

    def with_components(self, components: Iterable[Component]) -> ScaffoldModel:
        return replace(self, components=tuple(components))

    def transformed(self, transform: RigidTransform) -> ScaffoldModel:
        """Every component and bay moved by a rigid transform."""
        return replace(
            self,
            components=tuple(c.transformed(transform) for c in self.components),
            bays=tuple(b.transformed(transform) for b in self.bays),
        )

    def scaled(self, factor: float) -> ScaffoldModel:
        """Every length multiplied by ``factor`` (a change of units: 1000 from m to mm).

        Examples
        --------
        >>> from scaffscan.model import Tube
        >>> m = ScaffoldModel([Component("U1", "upright", Tube([1, 2, 0], [1, 2, 2]))])
        >>> u = m.scaled(1000.0)["U1"].shape
        >>> u.end.tolist(), round(u.diameter, 1)
        ([1000.0, 2000.0, 2000.0], 48.3)
        """
        k = float(factor)
        if not np.isfinite(k) or k <= 0:
            raise InvalidInputError(f"scale factor must be a positive number; got {factor!r}")

        def shape(s: Tube | Board | Stair) -> Tube | Board | Stair:
            if isinstance(s, Tube):
                st = None if s.straightness is None else s.straightness * k
                return replace(
                    s, start=s.start * k, end=s.end * k, diameter=s.diameter * k, straightness=st
                )
            if isinstance(s, Board):
                planks = tuple(
                    replace(q, corners=q.corners * k, thickness=q.thickness * k) for q in s.planks
                )
                return replace(s, corners=s.corners * k, thickness=s.thickness * k, planks=planks)
            return replace(s, corners=s.corners * k, rise=s.rise * k, going=s.going * k)

        bays = tuple(
            replace(
                b, corners=b.corners * k, lifts=tuple(replace(lf, z=lf.z * k) for lf in b.lifts)
            )
            for b in self.bays
        )
        return replace(
            self,
            components=tuple(replace(c, shape=shape(c.shape)) for c in self.components),
            bays=bays,
        )
