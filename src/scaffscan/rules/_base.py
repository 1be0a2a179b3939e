"""The rule registry, the defect vocabulary and the scene every rule reads.

A rule is a small class registered by id; a rule pack (data) gives it its limit. Rules read a
:class:`Scene`: the model in a levelled frame (z up, metres) with each bay's sides, lifts and
deck levels worked out once, and the evidence (``Lift.coverage``) that tells *missing* from
*not observed*.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar, Literal, cast

import numpy as np

from scaffscan.model import (
    Bay,
    Board,
    Component,
    ComponentKind,
    Finding,
    ScaffoldModel,
    Severity,
    Tube,
)
from scaffscan.rules._limit import Limit
from scaffscan.rules._params import CheckParams
from scaffscan.typing import FloatArray

__all__ = [
    "DEFECTS",
    "RULES",
    "Dimension",
    "Rule",
    "Scene",
    "Side",
    "about",
    "finding",
    "register",
]

DEFECTS: Mapping[str, str] = {
    "missing_platform": "a working level of a bay has no platform",
    "tilted_platform": "a platform slopes more than the limit",
    "platform_gap": "a gap between planks, or between the deck and the wall, is wider than allowed",
    "narrow_platform": "a platform is narrower than the minimum width",
    "oversized_bay": "a bay (or a horizontal member) is longer, wider or taller than allowed",
    "missing_guardrail": "an open side has no top rail or no mid rail",
    "guardrail_height": "a rail is outside the allowed height, or the gaps in the side "
    "protection are too wide",
    "missing_toe_board": "an open side of a working platform has no toe-board",
    "toe_board_height": "a toe-board is lower than the minimum height",
    "upright_out_of_plumb": "an upright leans more than the limit",
    "long_base_jack": "a base jack is extended more than the limit (ground sloping under it)",
    "scaffold_lean": "the scaffold leans as a whole (its uprights together) more than the limit",
    "missing_brace": "a run of bays has no brace in a lift",
    "uneven_stair": "a stair flight's risers are not uniform (a tread is missing)",
    "no_access": "no stair reaches a working level",
    "not_observed": "a check could not be made: the scan did not cover the place",
}
"""The fixed vocabulary of ``Finding.defect``, with what each code means."""

Dimension = Literal["none", "length", "angle", "count"]
Side = Literal["outer", "inner", "end"]


@dataclass(frozen=True, eq=False)
class BaySides:
    """A bay's plan edges: ``(a, b)`` plan points (2,) per edge and what each edge is."""

    edges: tuple[tuple[FloatArray, FloatArray], ...]
    kinds: tuple[Side, ...]
    open: tuple[bool, ...]

    def open_sides(self) -> Iterator[tuple[Side, FloatArray, FloatArray]]:
        for (a, b), kind, is_open in zip(self.edges, self.kinds, self.open, strict=True):
            if is_open:
                yield kind, a, b


@dataclass(frozen=True, eq=False)
class Scene:
    """What the rules read: a levelled model and the facts derived from it once.

    Parameters
    ----------
    model : ScaffoldModel
        In a levelled frame (z up), metres.
    outward : (2,) array
        Plan unit vector away from the building; a bay's side furthest along it is its outer
        side.
    wall : float or None
        The building face's offset along ``outward`` (the face is ``{p : p . outward = wall}``),
        where known; the platform-to-wall gap needs it.
    ground_z : float
        Ground level, metres.
    min_coverage : float
        A place whose ``frame`` coverage (``Lift.coverage``) is below this was not observed:
        an absent component there is *not observed*, not *missing*. Models without coverage
        (truth, design) count as fully observed.
    length_tolerance, angle_tolerance_deg : float
        A measured value within this of its limit is not reported (the measurement cannot tell).
    params : CheckParams
        The checks' own geometry tolerances and evidence thresholds (the defaults unless given).
    neighbours : tuple of Bay
        Bays of other runs of the scaffold (in the same frame), not judged here: an end of this
        run's bay lying along one of their sides (both its ends within ``shared_corner`` of
        that side) opens onto that run's deck at a corner and is not open.
    unmodelled : (m, 2) array
        Plan positions of uprights seen outside every bay (a part of the scaffold that was not
        modelled), in the same frame; empty where there are none (:meth:`goes_on`).
    vertical : (3,) array
        Gravity in the model's frame (unit, up; default +z): what an upright's plumb, the
        scaffold's lean and a platform's slope are measured against. A model levelled on its
        own leaning uprights has z along them; the rest of the checks (heights above a deck,
        along the frame) are measured in the model's own frame.

    Derived once: ``sides`` (each bay's edges: outer, inner, end, and which are open), ``order``
    (bay ids along the façade) and ``horizontals`` (the level guardrails, ledgers and transoms,
    with their top heights (n,) and plan centres (n, 2)) and ``toe_boards`` (their boards, bottom
    heights (n,) and plan segments along their length (n, 2, 2)).
    """

    model: ScaffoldModel
    outward: FloatArray
    wall: float | None
    ground_z: float
    min_coverage: float
    length_tolerance: float
    angle_tolerance_deg: float
    params: CheckParams = field(default_factory=CheckParams)
    neighbours: tuple[Bay, ...] = ()
    unmodelled: FloatArray = field(default_factory=lambda: np.zeros((0, 2)))
    vertical: FloatArray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))
    sides: Mapping[str, BaySides] = field(init=False)
    order: tuple[str, ...] = field(init=False)
    horizontals: tuple[tuple[Component, ...], FloatArray, FloatArray] = field(init=False)
    toe_boards: tuple[tuple[Board, ...], FloatArray, FloatArray] = field(init=False)

    def __post_init__(self) -> None:
        out = np.asarray(self.outward, dtype=np.float64)
        object.__setattr__(self, "outward", out / np.linalg.norm(out))
        up = np.asarray(self.vertical, dtype=np.float64)
        up = up / np.linalg.norm(up)
        object.__setattr__(self, "vertical", up if up[2] >= 0 else -up)
        object.__setattr__(self, "sides", {b.id: self._sides(b) for b in self.model.bays})
        order = sorted(self.model.bays, key=lambda b: float(b.centre[:2] @ self.along()))
        object.__setattr__(self, "order", tuple(b.id for b in order))
        kinds = (ComponentKind.GUARDRAIL, ComponentKind.LEDGER, ComponentKind.TRANSOM)
        flat = tuple(
            c
            for c in self.model.of_kind(*kinds)
            if isinstance(c.shape, Tube) and c.shape.tilt_deg >= self.params.horizontal_tilt_deg
        )
        tubes = [cast(Tube, c.shape) for c in flat]
        top = np.array([float(t.centre[2] + t.diameter / 2) for t in tubes])
        mid = np.array([t.centre[:2] for t in tubes]).reshape(-1, 2)
        object.__setattr__(self, "horizontals", (flat, top, mid))
        boards, bottom, seg = [], [], []
        for c in self.model.of_kind(ComponentKind.TOE_BOARD):
            board = cast(Board, c.shape)
            p = board.corners[:, :2]
            centre = p.mean(axis=0)
            w, v = np.linalg.eigh(np.cov((p - centre).T) + 1e-12 * np.eye(2))
            u = v[:, int(np.argmax(w))]
            s = (p - centre) @ u
            boards.append(board)
            bottom.append(float(board.corners[:, 2].min()))
            seg.append([centre + s.min() * u, centre + s.max() * u])
        object.__setattr__(
            self, "toe_boards", (tuple(boards), np.array(bottom), np.array(seg).reshape(-1, 2, 2))
        )

    # ------------------------------------------------------------------ geometry of bays
    def _sides(self, bay: Bay) -> BaySides:
        c = bay.corners[:, :2]
        edges = tuple((c[k], c[(k + 1) % 4]) for k in range(4))
        mids = np.array([(a + b) / 2 for a, b in edges]) @ self.outward
        kinds: list[Side] = ["end"] * 4
        kinds[int(np.argmax(mids))] = "outer"
        kinds[int(np.argmin(mids))] = "inner"
        others = [o.corners[:, :2] for o in self.model.bays if o.id != bay.id]
        near = self.params.shared_corner
        is_open = []
        for (a, b), kind in zip(edges, kinds, strict=True):
            shared = any(
                np.linalg.norm(oc - a, axis=1).min() < near
                and np.linalg.norm(oc - b, axis=1).min() < near
                for oc in others
            ) or any(_along_side(n.corners[:, :2], a, b, near) for n in self.neighbours)
            is_open.append(kind != "inner" and not shared)
        return BaySides(edges, tuple(kinds), tuple(is_open))

    def goes_on(self, bay: Bay, a: FloatArray, b: FloatArray) -> bool:
        """Whether an upright seen outside every bay (``unmodelled``) stands beyond the bay's
        side ``a``-``b`` (plan points (2,)): outside the bay, within
        ``params.unmodelled_reach`` of the side and across from it (its foot projects onto the
        side, ``shared_corner`` beyond its ends at most). The scaffold goes on there, in a
        part that was not modelled."""
        if not len(self.unmodelled):
            return False
        a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
        length = float(np.linalg.norm(b - a))
        if length == 0.0:
            return False
        u = (b - a) / length
        n = np.array([u[1], -u[0]])
        if (bay.centre[:2] - a) @ n > 0:
            n = -n  # away from the bay
        w = self.unmodelled - a
        off, t = w @ n, w @ u
        near = self.params.shared_corner
        hit = (off > -near) & (off <= self.params.unmodelled_reach)
        hit &= (t >= -near) & (t <= length + near)
        return bool(hit.any())

    def spans_unmodelled(self, bay: Bay) -> bool:
        """Whether an upright seen outside every bay (``unmodelled``) stands within the bay's
        plan outline, more than ``shared_corner`` from each of its corners: the bay spans a
        standard it does not list, so its outline (its length, its deck, its sides) is in
        doubt."""
        if not len(self.unmodelled):
            return False
        c = bay.corners[:, :2]
        near = self.params.shared_corner
        clear = np.linalg.norm(self.unmodelled[:, None, :] - c[None], axis=2).min(axis=1) > near
        inside = np.ones(len(self.unmodelled), dtype=bool)
        for k in range(4):  # within every edge's half-plane towards the centre, ``near`` grown
            a, b = c[k], c[(k + 1) % 4]
            u = (b - a) / max(float(np.linalg.norm(b - a)), 1e-9)
            n = np.array([-u[1], u[0]])
            if (bay.centre[:2] - a) @ n < 0:
                n = -n
            inside &= (self.unmodelled - a) @ n >= -near
        return bool((clear & inside).any())

    def along(self) -> FloatArray:
        """Plan unit vector along the façade: ``outward`` turned clockwise (+x for +y out)."""
        return np.array([self.outward[1], -self.outward[0]])

    def from_vertical_deg(self, direction: FloatArray) -> float:
        """The angle between a direction (a tube's axis, a board's normal) and ``vertical``,
        sign-free, degrees."""
        d = np.asarray(direction, dtype=np.float64)
        c = abs(float(d @ self.vertical)) / float(np.linalg.norm(d))
        return float(np.degrees(np.arccos(min(1.0, c))))

    def to_gravity(self) -> FloatArray:
        """The rotation (3, 3) taking ``vertical`` onto +z, about the horizontal axis across
        both (the identity where they agree): plan directions keep their sense."""
        up = self.vertical
        axis = np.cross(up, [0.0, 0.0, 1.0])
        s = float(np.linalg.norm(axis))
        if s < 1e-12:
            return np.eye(3)
        k = axis / s
        c = float(up[2])
        kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
        out: FloatArray = np.eye(3) + s * kx + (1 - c) * (kx @ kx)
        return out

    def bay_size(self, bay: Bay) -> tuple[float, float]:
        """(length along the façade, width across it), metres."""
        c = bay.corners[:, :2]
        e1, e2 = c[1] - c[0], c[3] - c[0]
        l1, l2 = float(np.linalg.norm(e1)), float(np.linalg.norm(e2))
        if abs(e1 @ self.along()) / l1 >= abs(e2 @ self.along()) / l2:
            return l1, l2
        return l2, l1

    def deck_z(self, bay: Bay, lift: int) -> float:
        """Top of the deck at a lift: the platform's, else the lift level."""
        lf = next(x for x in bay.lifts if x.lift == lift)
        if lf.platform is not None and lf.platform in self.model:
            shape = self.model[lf.platform].shape
            if isinstance(shape, Board):
                return float(shape.corners[:, 2].mean())
        return float(lf.z)

    def observed(self, bay: Bay, lift: int) -> bool:
        """Whether the scan saw the frame of this bay at this lift (see ``min_coverage``).

        A bay placed where sheeting hid its uprights (``model.metadata["placed_bays"]``, see
        :func:`scaffscan.detect.complete_bays`) is observed only where points show most of
        its frame (``CheckParams.placed_seen``: see-through netting), never from glimpses
        past the sheet's edge."""
        lf = next(x for x in bay.lifts if x.lift == lift)
        if "frame" not in lf.coverage:
            return True
        if "" in bay.uprights and bay.id in self.model.metadata.get("placed_bays", ()):
            return lf.coverage["frame"] >= max(self.min_coverage, self.params.placed_seen)
        return lf.coverage["frame"] >= self.min_coverage

    def coverage(self, bay: Bay, lift: int, zone: str = "frame") -> float | None:
        lf = next(x for x in bay.lifts if x.lift == lift)
        return lf.coverage.get(zone)

    def bay_of_point(self, point: FloatArray, *, margin: float = 0.1) -> Bay | None:
        """The bay whose plan rectangle (grown by ``margin``) holds ``point`` (nearest centre)."""
        best: tuple[float, Bay] | None = None
        for b in self.model.bays:
            c = b.corners[:, :2]
            o, e1, e2 = c[0], c[1] - c[0], c[3] - c[0]
            rel = point[:2] - o
            s = rel @ e1 / (e1 @ e1)
            t = rel @ e2 / (e2 @ e2)
            m1 = margin / np.linalg.norm(e1)
            m2 = margin / np.linalg.norm(e2)
            if -m1 <= s <= 1 + m1 and -m2 <= t <= 1 + m2:
                d = float(np.linalg.norm(point[:2] - b.centre[:2]))
                if best is None or d < best[0]:
                    best = (d, b)
        return None if best is None else best[1]

    def lift_of_height(self, bay: Bay, z: float) -> int | None:
        """The lift whose storey (from the deck below to its own deck) holds height ``z``."""
        margin = self.params.storey_margin
        below = -np.inf
        for lf in sorted(bay.lifts, key=lambda x: x.z):
            if below - margin <= z <= lf.z + margin:
                return lf.lift
            below = lf.z
        return None

    def of_kind(self, *kinds: ComponentKind | str) -> tuple[Component, ...]:
        return self.model.of_kind(*kinds)


def _along_side(corners: FloatArray, a: FloatArray, b: FloatArray, near: float) -> bool:
    """Whether the segment ``a``-``b`` lies along a side of the quadrilateral ``corners``
    (4, 2): both its ends within ``near`` of one side's segment."""
    for k in range(4):
        p, q = corners[k], corners[(k + 1) % 4]
        d = q - p
        dd = float(d @ d)
        if dd < 1e-12:
            continue
        ok = True
        for x in (a, b):
            t = float(np.clip((x - p) @ d / dd, 0.0, 1.0))
            if float(np.linalg.norm(x - (p + t * d))) >= near:
                ok = False
                break
        if ok:
            return True
    return False


class Rule:
    """A check; subclasses set the class attributes and implement :meth:`check`.

    ``dimension`` says what its pack values measure (``"none"`` for a presence check that only
    cites a clause); ``needs`` the keys a pack must give (``min``, ``max``, ``value``) and
    ``accepts`` the optional ones; ``defects`` the codes it may emit; ``severity`` its default.
    """

    id: ClassVar[str]
    title: ClassVar[str]
    dimension: ClassVar[Dimension] = "none"
    needs: ClassVar[frozenset[str]] = frozenset()
    accepts: ClassVar[frozenset[str]] = frozenset()
    defects: ClassVar[tuple[str, ...]]
    severity: ClassVar[Severity] = Severity.MAJOR

    def check(self, scene: Scene, limit: Limit) -> Iterator[Finding]:
        raise NotImplementedError


RULES: dict[str, type[Rule]] = {}
"""Every registered rule class by id, in registration order."""


def register(cls: type[Rule]) -> type[Rule]:
    """Class decorator: add a rule to :data:`RULES`."""
    if cls.id in RULES:
        raise ValueError(f"rule {cls.id!r} is registered twice")
    unknown = set(cls.defects) - set(DEFECTS)
    if unknown:
        raise ValueError(f"rule {cls.id!r} emits unknown defect codes {sorted(unknown)}")
    RULES[cls.id] = cls
    return cls


def finding(
    rule: type[Rule] | Rule,
    pack_limit: Limit,
    /,
    *,
    defect: str,
    location: Any,
    message: str,
    severity: Severity | None = None,
    **fields: Any,
) -> Finding:
    """A finding of ``rule`` citing the pack's clause, at the pack's (or the rule's) severity."""
    if defect not in DEFECTS:
        raise ValueError(f"unknown defect code {defect!r}")
    if severity is None:
        severity = (
            Severity.MAJOR if defect == "not_observed" else pack_limit.severity or rule.severity
        )
    return Finding(
        rule=rule.id,
        defect=defect,
        severity=severity,
        location=np.asarray(location, dtype=np.float64),
        message=message,
        clause=pack_limit.clause,
        **fields,
    )


def about(c: Component) -> dict[str, Any]:
    """The finding fields that say which component it is about: its bay, lift and id."""
    return {"bay": c.bay, "lift": c.lift, "components": (c.id,)}
