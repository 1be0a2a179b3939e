"""Levels: horizontal tubes by height, grouped on the grid, told apart as ledgers, rails and decks.

Horizontal tubes are clustered by height; only tubes on an upright line or column make a level,
and a level just above one with more tube length on the grid is its shadow. A level is a ledger
level where a tube crosses at an inner column; a level without one is a rail level when it
lies a rail height above a ledger level (the inner line carrying a horizontal there too: a
free-standing tower's rails), else a ledger level. A ledger level
is a deck (lift 1, 2, ... from below) when rails stand above it or it is high enough; lower
ledger frames without rails are lift 0.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from scaffscan.detect._role_grid import Grid, clusters_1d
from scaffscan.detect._role_params import RoleParams
from scaffscan.detect._role_types import RoleOptions, TubeSet
from scaffscan.typing import BoolArray, FloatArray

__all__ = ["GroupKey", "HorizontalGroup", "Levels", "horizontal_levels"]

GroupKey = tuple[str, int, int]
"""(orient, where, level) of a :class:`HorizontalGroup`."""


@dataclass
class HorizontalGroup:
    """Horizontal tubes on one grid line at one level."""

    orient: str  # "along" (split at columns) or "across" (split at lines)
    where: int  # line index (along) or column index (across)
    level: int
    tubes: list[int] = field(default_factory=list)


@dataclass(frozen=True, eq=False)
class Levels:
    """The levels of the horizontals and what each is.

    ``z`` (m,) holds the levels' heights (increasing, metres); ``is_ledger``, ``deck`` (m,) which
    are ledger levels and decks; ``lift`` (m,) the lift of each (a rail level: that of the deck
    below it). ``groups`` maps (orient, where, level) to the horizontals on the grid there, shadow
    levels left out. ``ground_z`` and ``mid_rail_top`` (the top of the mid rails' height range
    above a deck) name a rail level's rail, metres.
    """

    z: FloatArray
    is_ledger: BoolArray
    deck: BoolArray
    lift: np.ndarray
    groups: dict[GroupKey, HorizontalGroup]
    ground_z: float
    mid_rail_top: float

    @property
    def deck_z(self) -> FloatArray:
        """The decks' heights (d,), increasing, metres."""
        return self.z[self.deck]

    def rail_of(self, lev: int) -> str:
        """``"mid"`` or ``"top"``: the rail of rail level ``lev`` by its height above the deck."""
        level_z = self.z
        below = level_z[self.deck & (level_z < level_z[lev])]
        off = level_z[lev] - below.max() if len(below) else level_z[lev] - self.ground_z
        return "mid" if off < self.mid_rail_top else "top"


def horizontal_levels(
    ts: TubeSet,
    grid: Grid,
    runs_along: BoolArray,
    runs_across: BoolArray,
    opts: RoleOptions,
    params: RoleParams,
) -> Levels:
    """The levels of the horizontals running along (``runs_along`` (n,)) and across the façade."""
    hz_idx = np.nonzero(runs_along | runs_across)[0]
    zs = ts.mid[hz_idx, 2]
    level_of = np.full(len(ts.fits), -1, dtype=np.int64)
    lv_labels, level_z = clusters_1d(zs, opts.level_gap)
    level_of[hz_idx] = lv_labels
    groups = _grid_groups(grid, grid.plan(ts.mid), hz_idx, runs_along, level_of)
    # a level counts only where tubes lie on the grid; one just above a stronger level (a deck's
    # edge or a toe-board fitted as a tube) is a shadow of it, not a lift of its own
    shadow = _shadow_levels(groups, level_z, ts.length, params.shadow_gap)
    groups = {key: g for key, g in groups.items() if not shadow[key[2]]}
    n_levels = len(level_z)
    on_grid = np.zeros(n_levels, dtype=bool)
    for _o, _w, lev in groups:
        on_grid[lev] = True
    is_ledger = _ledger_levels(groups, level_z, on_grid, grid, opts.mid_rail, opts.top_rail)
    deck, lift_of_level = _decks_and_lifts(
        is_ledger, on_grid, level_z, ground_z=opts.ground_z, min_deck_height=opts.min_deck_height
    )
    return Levels(level_z, is_ledger, deck, lift_of_level, groups, opts.ground_z, opts.mid_rail[1])


def _grid_groups(
    grid: Grid,
    mid_st: FloatArray,
    hz_idx: np.ndarray,
    runs_along: BoolArray,
    level_of: np.ndarray,
) -> dict[GroupKey, HorizontalGroup]:
    """The horizontals ``hz_idx`` on an upright line (along) or column (across), by level."""
    groups: dict[GroupKey, HorizontalGroup] = {}
    for i in hz_idx.tolist():
        if runs_along[i]:
            line = grid.nearest(grid.line_t, float(mid_st[i, 1]))
            if line is None:
                continue
            key = ("along", line, int(level_of[i]))
        else:
            col = grid.nearest(grid.col_s, float(mid_st[i, 0]))
            if col is None:
                continue
            key = ("across", col, int(level_of[i]))
        groups.setdefault(key, HorizontalGroup(*key)).tubes.append(int(i))
    return groups


def _shadow_levels(
    groups: dict[GroupKey, HorizontalGroup],
    level_z: FloatArray,
    length: FloatArray,
    shadow_gap: float,
) -> BoolArray:
    """Which levels (m,) lie within ``shadow_gap`` of one with more tube length on the grid."""
    n_levels = len(level_z)
    strength = np.zeros(n_levels)
    for (_o, _w, lev), grp in groups.items():
        strength[lev] += float(length[grp.tubes].sum())
    shadow = np.zeros(n_levels, dtype=bool)
    for k in np.nonzero(strength > 0)[0].tolist():
        near_lv = (np.abs(level_z - level_z[k]) < shadow_gap) & (strength > strength[k])
        shadow[k] = bool(near_lv.any())
    return shadow


def _ledger_levels(
    groups: dict[GroupKey, HorizontalGroup],
    level_z: FloatArray,
    on_grid: BoolArray,
    grid: Grid,
    mid_rail: tuple[float, float],
    top_rail: tuple[float, float],
) -> BoolArray:
    """Which levels (m,) are ledger levels.

    A tube crosses between the lines at an inner column (end guardrails only stand at the end
    columns); a level without one is a rail level when it lies a rail height above a ledger
    level (those below judged first), else a ledger level when the inner line carries a
    horizontal (guardrails run on the outer side only, but a free-standing tower's on its inner
    side too) or it lies no rail height above one.
    """
    n_levels = len(level_z)
    inner_along = np.zeros(n_levels, dtype=bool)
    inner_col_across = np.zeros(n_levels, dtype=bool)
    for orient, where, lev in groups:
        if orient == "along" and where == 0 and grid.n_lines > 1:
            inner_along[lev] = True
        if orient == "across" and 0 < where < grid.n_cols - 1:
            inner_col_across[lev] = True
    is_ledger = inner_along | inner_col_across
    # a free-standing tower has rails on its inner side too: a level whose only evidence is
    # the inner line (no transom at an inner column) a rail height above a ledger level is
    # a rail level (levels judged from below)
    for k in np.argsort(level_z).tolist():
        if not on_grid[k] or inner_col_across[k]:
            continue
        below = level_z[is_ledger & (level_z < level_z[k])]
        off = level_z[k] - below.max() if len(below) else np.inf
        is_ledger[k] = not (mid_rail[0] <= off <= top_rail[1])
    return is_ledger


def _decks_and_lifts(
    is_ledger: BoolArray,
    on_grid: BoolArray,
    level_z: FloatArray,
    *,
    ground_z: float,
    min_deck_height: float,
) -> tuple[BoolArray, np.ndarray]:
    """Which levels (m,) are decks, and each level's lift.

    A ledger level is a deck (lift 1, 2, ... from below) when rails stand above it or it is at
    least ``min_deck_height`` above the ground; other ledger levels are lift 0, and a rail level
    has the lift of the deck below it (0 without one).
    """
    n_levels = len(level_z)
    rails_above = np.zeros(n_levels, dtype=bool)
    for k in np.nonzero(~is_ledger & on_grid)[0].tolist():
        below = np.nonzero(is_ledger & (level_z < level_z[k]))[0]
        if len(below):
            rails_above[below[np.argmax(level_z[below])]] = True
    deck = is_ledger & (rails_above | (level_z - ground_z >= min_deck_height))
    lift_of_level = np.zeros(n_levels, dtype=np.int64)
    lift_of_level[deck] = np.arange(1, int(deck.sum()) + 1)
    for k in np.nonzero(~is_ledger)[0].tolist():
        below = np.nonzero(deck & (level_z < level_z[k]))[0]
        lift_of_level[k] = lift_of_level[below[np.argmax(level_z[below])]] if len(below) else 0
    return deck, lift_of_level
