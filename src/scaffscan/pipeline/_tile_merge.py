"""The merge of a tiled inspection: one scaffold's extraction from its tiles', every component
and bay kept once (from the tile whose core holds its centre), renumbered site-wide, its
references matched across tiles."""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from scaffscan.detect._unplaced import UnplacedUprights
from scaffscan.geometry import RigidTransform
from scaffscan.model import (
    TUBE_KINDS,
    Bay,
    Component,
    Lift,
    ModelSource,
    ScaffoldModel,
    Tube,
)
from scaffscan.pipeline._inspect import Extracted
from scaffscan.pipeline._tile import Tile
from scaffscan.typing import FloatArray

__all__ = ["MATCH_BAY", "MATCH_COMPONENT", "merge_tiles"]

MATCH_COMPONENT = 0.15
"""Two tiles' components of one kind whose centres lie this close are the same one, metres."""
MATCH_BAY = 0.5
"""Two tiles' bays whose centres lie this close are the same bay, metres."""


# ------------------------------------------------------------------------------ merging
def _centre(c: Component) -> FloatArray:
    s = c.shape
    if isinstance(s, Tube):
        return s.centre
    return np.asarray(s.corners.mean(axis=0))


def _prefix(cid: str) -> str:
    m = re.match(r"[A-Za-z]+", cid)
    return m.group(0) if m else "C"


class _Ids:
    """Site-wide ids: one counter per id prefix (``U``, ``L``, ``B``, ...)."""

    def __init__(self) -> None:
        self.n: dict[str, int] = {}

    def next(self, prefix: str) -> str:
        self.n[prefix] = self.n.get(prefix, 0) + 1
        return f"{prefix}{self.n[prefix]}"


def _match(
    xy: FloatArray, kind: str, pool: Sequence[tuple[str, str, FloatArray]], tol: float
) -> str | None:
    """The id in ``pool`` (kind, id, centre) of the nearest of ``kind`` within ``tol``."""
    best, best_d = None, tol
    for k, gid, c in pool:
        if k != kind:
            continue
        d = float(np.linalg.norm(c - xy))
        if d <= best_d:
            best, best_d = gid, d
    return best


def merge_tiles(
    scaffold: str, parts: Sequence[tuple[Tile, Extracted]], ids: _Ids
) -> Extracted | None:
    """One scaffold's extraction from its tiles': every component and bay kept from the tile
    whose core holds its centre, renumbered site-wide (``ids``), its references matched across
    tiles; the merged model in the levelled frame of the tile holding the most bays."""
    parts = [(t, ex) for t, ex in parts if ex is not None]
    if not parts:
        return None
    ref = max(parts, key=lambda p: (len(p[1].local.bays), -p[0].index))[1]
    to_ref = ref.to_input.inverse()
    xaxis = ref.to_input.rotation[:2, 0]
    models = [(t, ex, ex.local.transformed(ex.to_input)) for t, ex in parts]
    # the bays each tile owns, in order along the reference frame's x
    owned_bays = [
        (float(b.centre[:2] @ xaxis), i, b)
        for i, (t, _, m) in enumerate(models)
        for b in m.bays
        if t.owns(b.centre[None, :2])[0]
    ]
    owned_bays.sort(key=lambda x: x[0])
    bay_id: list[dict[str, str]] = [{} for _ in models]
    bay_pool: list[tuple[str, str, FloatArray]] = []
    for _, i, b in owned_bays:
        gid = ids.next("B")
        bay_id[i][b.id] = gid
        bay_pool.append(("bay", gid, b.centre[:2]))
    comp_id: list[dict[str, str]] = [{} for _ in models]
    pool: list[tuple[str, str, FloatArray]] = []
    members: list[tuple[int, Component]] = []
    others: list[tuple[int, Component]] = []
    for i, (t, _, m) in enumerate(models):
        for c in m.components:
            if t.owns(_centre(c)[None, :2])[0]:
                (members if c.kind in TUBE_KINDS else others).append((i, c))
    others.sort(key=lambda x: _PART_ORDER.get(x[1].kind.value, 9))
    for i, c in (*members, *others):
        gid = ids.next(_prefix(c.id))
        comp_id[i][c.id] = gid
        pool.append((c.kind.value, gid, _centre(c)))
    # what a tile sees but does not own: the same component or bay another tile owns
    for i, (_, _, m) in enumerate(models):
        for b in m.bays:
            if b.id not in bay_id[i]:
                got = _match(b.centre[:2], "bay", bay_pool, MATCH_BAY)
                if got is not None:
                    bay_id[i][b.id] = got
        for c in m.components:
            if c.id not in comp_id[i]:
                got = _match(_centre(c), c.kind.value, pool, MATCH_COMPONENT)
                if got is not None:
                    comp_id[i][c.id] = got

    def component(i: int, c: Component) -> Component:
        attrs = dict(c.attrs)
        for key in _ID_ATTRS:
            if isinstance(attrs.get(key), str):
                attrs[key] = comp_id[i].get(attrs[key], "")
        return replace(
            c,
            id=comp_id[i][c.id],
            bay=None if c.bay is None else bay_id[i].get(c.bay),
            attrs=attrs,
            scaffold=scaffold,
        )

    def bay(i: int, b: Bay) -> Bay:
        return replace(
            b,
            id=bay_id[i][b.id],
            uprights=tuple(comp_id[i].get(u, "") for u in b.uprights),
            stair=None if b.stair is None else comp_id[i].get(b.stair),
            lifts=tuple(
                Lift(
                    lf.lift,
                    lf.z,
                    None if lf.platform is None else comp_id[i].get(lf.platform),
                    lf.coverage,
                )
                for lf in b.lifts
            ),
            scaffold=scaffold,
        )

    comps = tuple(component(i, c).transformed(to_ref) for i, c in (*members, *others))
    bays = tuple(bay(i, b).transformed(to_ref) for _, i, b in owned_bays)
    mine_bays = [{b.id for _, j, b in owned_bays if j == i} for i in range(len(models))]
    mine_comps = [{c.id for j, c in (*members, *others) if j == i} for i in range(len(models))]
    placed, doubts, grid_notes, unplaced, jacks = _merged_records(
        models, ref, to_ref, bay_id, comp_id, mine_bays, mine_comps
    )
    runs: dict[str, list[str]] = ref.local.metadata.get("runs") or {}
    one = len(parts) == 1 and bool(runs)  # a scaffold of several runs in one tile keeps them
    meta = {
        **{k: v for k, v in ref.local.metadata.items() if k not in _TILE_ONLY},
        **({"runs": {r: [bay_id[0][b] for b in v] for r, v in runs.items()}} if one else {}),
        "n_tubes_fitted": sum(int(ex.local.metadata.get("n_tubes_fitted", 0)) for _, ex in parts),
        **({"placed_bays": list(placed)} if placed else {}),
        **({"stair_doubts": list(doubts)} if doubts else {}),
    }
    return replace(
        ref,
        local=ScaffoldModel(comps, bays, source=ModelSource.AS_BUILT, metadata=meta),
        tube_rms=np.concatenate([ex.tube_rms for _, ex in parts]),
        runs=ref.runs if one else (),
        grid_notes=grid_notes,
        placed=placed,
        doubts=doubts,
        unplaced=unplaced,
        jacks=jacks,
    )


def _merged_records(
    models: Sequence[tuple[Tile, Extracted, ScaffoldModel]],
    ref: Extracted,
    to_ref: RigidTransform,
    bay_id: Sequence[dict[str, str]],
    comp_id: Sequence[dict[str, str]],
    mine_bays: Sequence[set[str]],
    mine_comps: Sequence[set[str]],
) -> tuple[
    tuple[str, ...],
    tuple[dict[str, Any], ...],
    tuple[str, ...],
    UnplacedUprights,
    tuple[dict[str, Any], ...],
]:
    """What the merged extraction says besides its model, from what each tile owns: the bays
    placed behind sheeting, the stair doubts, the bay grid's notes, the uprights outside every
    bay (in the reference tile's frame) and the base jacks, renamed site-wide."""
    placed = tuple(
        bay_id[i][p] for i, (_, ex, _) in enumerate(models) for p in ex.placed if p in mine_bays[i]
    )
    doubts = tuple(
        {**d, "bay": bay_id[i][d["bay"]]}
        for i, (_, ex, _) in enumerate(models)
        for d in ex.doubts
        if d["bay"] in mine_bays[i]
    )
    grid_notes = tuple(
        _renamed(n, bay_id[i])
        for i, (_, ex, _) in enumerate(models)
        for n in ex.grid_notes
        if _tokens(n) & mine_bays[i]
    )
    unplaced_xy, unplaced_h = [], []
    for t, ex, _ in models:
        if not len(ex.unplaced):
            continue
        xy = ex.to_input.apply(np.c_[ex.unplaced.xy, np.zeros(len(ex.unplaced))])
        mine = t.owns(xy[:, :2])
        unplaced_xy.append(to_ref.apply(xy[mine])[:, :2])
        unplaced_h.append(ex.unplaced.height[mine])
    uxy = np.concatenate(unplaced_xy) if unplaced_xy else np.zeros((0, 2))
    unplaced = UnplacedUprights(
        uxy,
        np.concatenate(unplaced_h) if unplaced_h else np.zeros(0),
        ref.unplaced.direction_deg if len(uxy) >= 3 else None,
    )
    jacks = tuple(
        {**j, "upright": comp_id[i][j["upright"]]}
        for i, (_, ex, _) in enumerate(models)
        for j in ex.jacks
        if j["upright"] in mine_comps[i]
    )
    return placed, doubts, grid_notes, unplaced, jacks


_PART_ORDER = {"base_plate": 0, "platform": 1, "toe_board": 2, "stair": 3}
"""The order of the parts in a merged model, as in one tile's: base plates, platforms,
toe-boards, stairs, then sheeting."""
_ID_ATTRS = ("upright", "platform")
"""The attrs that name another component (a base plate's upright, a toe-board's platform)."""
_TILE_ONLY = ("runs", "placed_bays", "stair_doubts", "n_tubes_fitted")
"""Metadata of one tile's model that the merge recomputes."""


def _tokens(text: str) -> set[str]:
    return set(re.findall(r"\b[A-Z]+\d+\b", text))


def _renamed(text: str, names: dict[str, str]) -> str:
    return re.sub(r"\b[A-Z]+\d+\b", lambda m: names.get(m.group(0), m.group(0)), text)
