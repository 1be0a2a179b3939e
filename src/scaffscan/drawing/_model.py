"""What every design reader returns, and the one place a design's bays and lifts are built."""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from scaffscan.errors import InvalidInputError
from scaffscan.geometry import RigidTransform
from scaffscan.model import (
    Bay,
    Component,
    ComponentKind,
    Lift,
    ModelSource,
    ScaffoldModel,
    Stair,
    Tube,
)
from scaffscan.typing import FloatArray

__all__ = [
    "ID_PREFIX",
    "DesignResult",
    "Problems",
    "assemble_design",
    "checked_file",
    "cluster_centres",
    "design_origin",
    "to_design_frame",
]

ID_PREFIX = {
    ComponentKind.UPRIGHT: "U",
    ComponentKind.BASE_PLATE: "BP",
    ComponentKind.LEDGER: "L",
    ComponentKind.TRANSOM: "T",
    ComponentKind.GUARDRAIL: "G",
    ComponentKind.BRACE: "BR",
    ComponentKind.RAKER: "R",
    ComponentKind.PLATFORM: "P",
    ComponentKind.TOE_BOARD: "TB",
    ComponentKind.STAIR: "S",
}
"""The id prefix of each kind (``U1``, ``BP1``, ...), in the order the CAD readers list the
kinds (:func:`scaffscan.drawing._classify.tubes_to_components`)."""


class Problems:
    """Collects what could not be read; in strict mode the first one is raised, naming the file."""

    def __init__(self, label: str, recover: bool) -> None:
        self.label = label
        self.recover = recover
        self.items: list[str] = []

    def add(self, message: str) -> None:
        text = f"{self.label}: {message}"
        if not self.recover:
            raise InvalidInputError(text)
        self.items.append(text)


def checked_file(path: str | os.PathLike[str]) -> tuple[str, Path]:
    """``(label, path)`` of an existing, non-empty file; else an error naming it."""
    label = os.fspath(path)
    p = Path(path)
    if not p.exists():
        raise InvalidInputError(f"{label}: no such file; check the path")
    if not p.is_file():
        raise InvalidInputError(f"{label}: is a folder, not a file; give the drawing's path")
    if p.stat().st_size == 0:
        raise InvalidInputError(f"{label}: the file is empty (0 bytes); export it again")
    return label, p


@dataclass(frozen=True, eq=False)
class DesignResult:
    """A design read from drawings: the model and, when read with ``recover``, what could not be
    read (one sentence each, naming the file); empty when everything was read. ``warnings``:
    what was read past without changing the design (a dimension among others that agree which
    disagrees or has no line, with its pixel position; views told by their layout or the files'
    order rather than a caption), in strict mode too."""

    model: ScaffoldModel
    problems: tuple[str, ...] = ()
    warnings: tuple[str, ...] = ()


def cluster_centres(values: Sequence[float] | FloatArray, tol: float) -> list[float]:
    """Centres (means) of the clusters of 1-D values (n,) whose sorted neighbours are within
    ``tol`` of each other, in increasing order: grid lines and levels from coordinates."""
    if len(values) == 0:
        return []
    v = np.sort(np.asarray(values, dtype=np.float64))
    cuts = np.flatnonzero(np.diff(v) > tol) + 1
    return [float(g.mean()) for g in np.split(v, cuts)]


def _centre(c: Component) -> FloatArray:
    s = c.shape
    return np.asarray(s.corners.mean(axis=0) if isinstance(s, Stair) else s.centre)


def assemble_design(
    components: Sequence[Component],
    *,
    metadata: dict[str, object] | None = None,
    tolerance: float = 0.05,
) -> ScaffoldModel:
    """A design model from its components: bays between the upright grid lines, their lifts.

    The uprights' plan positions form grid lines along x (columns) and y (the inner and outer
    lines); each pair of neighbouring columns between two neighbouring lines is a bay, ``B1``,
    ``B2``, ... along +x. The lifts are the levels of the ledgers and transoms (``Lift.z`` the
    deck level: a member's top), numbered from 1 up; a level below 1 m with no deck anywhere is
    the base frame, not a lift. A bay has the lifts its edges hold members at; its platform is
    the deck lying in it at that level, its stair the stair standing in it. Platforms, toe-boards
    and guardrails get their ``bay`` and ``lift``.

    Parameters
    ----------
    components : sequence of Component
        In the design frame (docs/drawings.md), metres.
    tolerance : float
        Positions this close are one grid line or level, metres.

    Examples
    --------
    >>> ups = [Component(f"U{i}", "upright", Tube([x, y, 0], [x, y, 3]))
    ...        for i, (x, y) in enumerate([(0, 0), (2, 0), (0, 0.7), (2, 0.7)])]
    >>> led = [Component("L1", "ledger", Tube([0, 0, 2], [2, 0, 2]))]
    >>> m = assemble_design([*ups, *led])
    >>> [(b.id, round(b.length, 2), [lf.z for lf in b.lifts]) for b in m.bays]
    [('B1', 2.0, [2.02415])]
    """
    comps = list(components)
    ups = [c for c in comps if c.kind is ComponentKind.UPRIGHT and isinstance(c.shape, Tube)]
    tubes = [c.shape for c in ups if isinstance(c.shape, Tube)]
    base = np.array([(t.start if t.start[2] <= t.end[2] else t.end)[:2] for t in tubes])
    base = base.reshape(-1, 2)
    xs = cluster_centres(base[:, 0], tolerance)
    ys = cluster_centres(base[:, 1], tolerance)
    frame = [
        (c, c.shape)
        for c in comps
        if c.kind in (ComponentKind.LEDGER, ComponentKind.TRANSOM) and isinstance(c.shape, Tube)
    ]
    decks = [(c, _centre(c)) for c in comps if c.kind is ComponentKind.PLATFORM]
    tops = np.array([float(t.centre[2] + t.diameter / 2) for _, t in frame])
    levels = [
        z
        for z in cluster_centres(tops, tolerance)
        if z >= 1.0 or any(abs(float(ctr[2]) - z) < 0.15 for _, ctr in decks)
    ]
    bays: list[Bay] = []
    owner: dict[str, tuple[str, int]] = {}
    for j in range(len(ys) - 1):
        for i in range(len(xs) - 1):
            x0, x1, y0, y1 = xs[i], xs[i + 1], ys[j], ys[j + 1]
            corners = np.array([[x0, y0, 0.0], [x1, y0, 0.0], [x1, y1, 0.0], [x0, y1, 0.0]])
            ids = []
            for cx, cy, _ in corners:
                hit = np.flatnonzero(np.linalg.norm(base - [cx, cy], axis=1) < 2 * tolerance)
                ids.append(ups[int(hit[0])].id if len(hit) else "")
            bay_id = f"B{len(bays) + 1}"

            box = (x0, x1, y0, y1)

            def inside(p: FloatArray, grow: float = 0.0, box: tuple[float, ...] = box) -> bool:
                return bool(
                    box[0] - grow < p[0] < box[1] + grow and box[2] - grow < p[1] < box[3] + grow
                )

            here = []
            for _, t in frame:
                mid = t.centre
                on_edge = min(abs(mid[0] - x0), abs(mid[0] - x1), abs(mid[1] - y0),
                              abs(mid[1] - y1)) < tolerance  # fmt: skip
                if on_edge and inside(mid, tolerance):
                    here.append(float(mid[2] + t.diameter / 2))
            lifts = []
            for k, z in enumerate(levels, start=1):
                if not any(abs(h - z) < tolerance for h in here):
                    continue
                deck = next(
                    (c.id for c, ctr in decks if inside(ctr) and abs(float(ctr[2]) - z) < 0.15),
                    None,
                )
                if deck is not None:
                    owner[deck] = (bay_id, k)
                lifts.append(Lift(lift=k, z=round(z, 6), platform=deck))
            stair = next(
                (c.id for c in comps if c.kind is ComponentKind.STAIR and inside(_centre(c))),
                None,
            )
            for c in comps:
                if c.kind not in (ComponentKind.TOE_BOARD, ComponentKind.GUARDRAIL):
                    continue
                ctr = _centre(c)
                if c.id in owner or not inside(ctr, 0.3):
                    continue
                if not x0 - tolerance < ctr[0] < x1 + tolerance:
                    continue
                below = [lf for lf in lifts if lf.z <= float(ctr[2]) + 0.05]
                if below:
                    owner[c.id] = (bay_id, below[-1].lift)
            bays.append(Bay(bay_id, corners, tuple(lifts), tuple(ids), stair))
    placed = [
        replace(c, bay=owner[c.id][0], lift=owner[c.id][1]) if c.id in owner else c for c in comps
    ]
    return ScaffoldModel(
        components=tuple(placed),
        bays=tuple(bays),
        source=ModelSource.DESIGN,
        metadata=dict(metadata or {}),
    )


def _min_corner(components: Sequence[Component]) -> FloatArray:
    pts = [c.shape.axis if isinstance(c.shape, Tube) else c.shape.corners for c in components]
    return np.zeros(3) if not pts else np.asarray(np.concatenate(pts).min(axis=0))


def to_design_frame(components: Sequence[Component]) -> list[Component]:
    """``components`` moved into the design frame: the minimum corner of their geometry at 0."""
    lo = _min_corner(components)
    if np.allclose(lo, 0.0, atol=1e-9):
        return list(components)
    shift = RigidTransform(translation=-lo)
    return [c.transformed(shift) for c in components]


def design_origin(model: ScaffoldModel) -> FloatArray:
    """The design frame's origin in ``model``'s frame: the minimum corner (3,) of the components'
    geometry (tube axes' end points, board and stair corners), metres.

    ``model.transformed(RigidTransform(translation=-design_origin(model)))`` puts a model (a
    simulator's truth, say) in the frame its drawings are read into.
    """
    return _min_corner(model.components)
