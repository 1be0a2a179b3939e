"""A later inspection of a simulated scaffold: components removed, added, moved and changed, the
whole seen in another scan's frame, with detection's scatter; the truth of every change kept."""

from __future__ import annotations

import itertools
from dataclasses import dataclass, replace

import numpy as np

from scaffscan.errors import InvalidInputError
from scaffscan.geometry import RigidTransform
from scaffscan.model import Board, Component, ComponentKind, ScaffoldModel, Stair, Tube
from scaffscan.typing import RngLike

__all__ = ["AlteredScaffold", "alter_scaffold", "jitter_model"]

_REMOVABLE = (ComponentKind.GUARDRAIL, ComponentKind.TOE_BOARD, ComponentKind.PLATFORM)
"""Kinds taken away between the inspections (a rail, a toe-board, a deck struck)."""

_MOVABLE = (ComponentKind.LEDGER, ComponentKind.TRANSOM)
"""Kinds moved (a ledger re-set higher or lower, a transom slid along its ledgers)."""

_CHANGEABLE = (ComponentKind.GUARDRAIL,)
"""Kinds replaced in place by another size of tube."""


@dataclass(frozen=True)
class AlteredScaffold:
    """The later model (in its own frame) and the truth of each change, by old id
    (``added``: the new ids); ``transform`` takes the old frame to the new one."""

    model: ScaffoldModel
    removed: tuple[str, ...]
    added: tuple[str, ...]
    moved: tuple[tuple[str, float], ...]
    changed: tuple[str, ...]
    transform: RigidTransform


def jitter_model(model: ScaffoldModel, *, sigma: float, rng: RngLike = None) -> ScaffoldModel:
    """Every tube end and board or flight corner moved by Gaussian noise of ``sigma`` metres
    (per axis), as two detections of one component differ; bays kept."""
    g = np.random.default_rng(rng)

    def shake(c: Component) -> Component:
        s = c.shape
        if isinstance(s, Tube):
            return replace(
                c,
                shape=replace(
                    s, start=s.start + g.normal(0, sigma, 3), end=s.end + g.normal(0, sigma, 3)
                ),
            )
        if isinstance(s, Board | Stair):
            # one rigid shift per board keeps it a rectangle
            return replace(c, shape=replace(s, corners=s.corners + g.normal(0, sigma, 3)))
        return c

    return replace(model, components=tuple(shake(c) for c in model.components))


def _pick(
    model: ScaffoldModel,
    kinds: tuple[ComponentKind, ...],
    n: int,
    used: set[str],
    g: np.random.Generator,
) -> list[Component]:
    pool = [c for c in model.components if c.kind in kinds and c.id not in used]
    if n > len(pool):
        raise InvalidInputError(
            f"cannot take {n} components of kinds {[str(k) for k in kinds]}; {len(pool)} left"
        )
    idx = g.choice(len(pool), size=n, replace=False)
    return [pool[int(i)] for i in idx]


def _new_braces(model: ScaffoldModel, n: int, g: np.random.Generator) -> list[Component]:
    """``n`` diagonal braces in bay faces and lifts that have none (centres 1 m or more from
    every brace and raker)."""
    existing = [
        c.centre for c in model.components if c.kind in (ComponentKind.BRACE, ComponentKind.RAKER)
    ]
    cands: list[tuple[np.ndarray, np.ndarray]] = []
    for b in model.bays:
        if b.stair is not None:
            continue
        levels = [float(b.corners[:, 2].min()), *(lf.z for lf in b.lifts)]
        for z0, z1 in itertools.pairwise(levels):
            for a, c in ((0, 1), (3, 2)):
                s = np.array([*b.corners[a, :2], z0])
                e = np.array([*b.corners[c, :2], z1])
                mid = (s + e) / 2
                if all(np.linalg.norm(mid - x) >= 1.0 for x in existing):
                    cands.append((s, e))
    if n > len(cands):
        raise InvalidInputError(f"cannot add {n} braces; {len(cands)} free bay faces")
    idx = g.choice(len(cands), size=n, replace=False)
    return [
        Component(f"BRN{k + 1}", ComponentKind.BRACE, Tube(*cands[int(i)]))
        for k, i in enumerate(idx)
    ]


def _moved(
    c: Component, g: np.random.Generator, low: float, high: float
) -> tuple[Component, float]:
    s = c.shape
    assert isinstance(s, Tube)
    d = float(g.uniform(low, high)) * float(g.choice([-1.0, 1.0]))
    if c.kind == ComponentKind.LEDGER:
        shift = np.array([0.0, 0.0, d])
    else:  # a transom slides along the ledgers: horizontal, across its own axis
        u = s.direction
        shift = np.array([-u[1], u[0], 0.0]) / max(np.hypot(u[0], u[1]), 1e-9) * d
    return replace(c, shape=replace(s, start=s.start + shift, end=s.end + shift)), abs(d)


def alter_scaffold(
    model: ScaffoldModel,
    *,
    n_removed: int = 3,
    n_added: int = 3,
    n_moved: int = 3,
    n_changed: int = 1,
    move_range: tuple[float, float] = (0.06, 0.3),
    diameter_change: float = 0.012,
    yaw_deg: float | None = None,
    rng: RngLike = None,
) -> AlteredScaffold:
    """The same scaffold at a later inspection, with known changes, in a new scan's frame.

    Guardrails, toe-boards and platforms are removed; diagonal braces added in bay faces that had
    none; ledgers raised or lowered and transoms slid by ``move_range`` metres; guardrails
    replaced in place by tubes ``diameter_change`` metres thicker. The result is turned by
    ``yaw_deg`` (random where ``None``) and shifted a few metres (random). Add detection scatter
    with :func:`jitter_model`.

    Examples
    --------
    >>> from scaffscan.synth import generate_scaffold
    >>> a = alter_scaffold(generate_scaffold(n_bays=4, n_lifts=2), rng=0)
    >>> len(a.removed), len(a.added), len(a.moved), len(a.changed)
    (3, 3, 3, 1)
    """
    g = np.random.default_rng(rng)
    lo, hi = move_range
    used: set[str] = set()
    removed = _pick(model, _REMOVABLE, n_removed, used, g)
    used |= {c.id for c in removed}
    moved = _pick(model, _MOVABLE, n_moved, used, g)
    used |= {c.id for c in moved}
    changed = _pick(model, _CHANGEABLE, n_changed, used, g)
    moves = {c.id: _moved(c, g, lo, hi) for c in moved}
    thick = {
        c.id: replace(c, shape=replace(c.shape, diameter=c.shape.diameter + diameter_change))
        for c in changed
        if isinstance(c.shape, Tube)
    }
    out: list[Component] = []
    gone = {c.id for c in removed}
    for c in model.components:
        if c.id in gone:
            continue
        out.append(moves[c.id][0] if c.id in moves else thick.get(c.id, c))
    added = _new_braces(model, n_added, g)
    later = replace(model, components=(*out, *added))
    yaw = float(g.uniform(-180, 180)) if yaw_deg is None else float(yaw_deg)
    T = RigidTransform.from_yaw_deg(
        yaw, translation=[*g.uniform(-5, 5, 2), float(g.uniform(-0.5, 0.5))]
    )
    return AlteredScaffold(
        model=later.transformed(T),
        removed=tuple(sorted(gone)),
        added=tuple(c.id for c in added),
        moved=tuple((k, v[1]) for k, v in moves.items()),
        changed=tuple(thick),
        transform=T,
    )
