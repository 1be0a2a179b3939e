"""Uprights the scan shows outside every bay: the part of a scaffold that was not modelled.

The detectors model one straight run. Where the scaffold turns a corner (or a tower stands
beside it), the other run's uprights are cut away as wall, clutter or left without a bay.
This step looks at every point above the ground for free-standing vertical columns (points
filling a tube-thin plan cell over a tall height, with no such cell in a ring around it, which
tells them from a wall or a person) that stand clear of every bay's corners, so that the
report can say where a part of the scaffold was not modelled. It changes no bay.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from scaffscan.detect._param_check import check_param_fields
from scaffscan.model import Bay
from scaffscan.typing import BoolArray, FloatArray

__all__ = ["UnplacedParams", "UnplacedUprights", "unplaced_uprights"]


@dataclass(frozen=True, kw_only=True)
class UnplacedParams:
    """The thresholds of :func:`unplaced_uprights`, metres unless named otherwise.

    Examples
    --------
    >>> UnplacedParams().cell
    0.1
    """

    cell: float = 0.1
    """Plan cell size of the column search."""
    z_bin: float = 0.1
    """Height bins a column's points fill."""
    min_height: float = 2.0
    """A column fills bins over at least this height (a person is shorter; an upright of one
    lift with its guardrails is taller)..."""
    min_fill: float = 0.5
    """...at least this fraction of the bins over its span."""
    ring: tuple[int, int] = (2, 2)
    """A column has no other column cell this many cells away (Chebyshev, inclusive): a wall or
    a person is many columns side by side; an upright stands alone."""
    clear_of_bays: float = 0.35
    """A column within this of a bay's corner in plan belongs to that bay."""
    merge: float = 0.2
    """Column cells within this of each other are one upright."""
    edge_margin: float = 0.15
    """A column inside a bay farther than this from each of its edges is the bay's (a person
    on its deck); one nearer an edge but at no corner is an upright no bay holds (the bay is
    really two)."""
    wall_band: float = 0.2
    """A column within this of the wall plane (its window jambs, its ends) is the wall's."""

    def __post_init__(self) -> None:
        check_param_fields(self)


@dataclass(frozen=True)
class UnplacedUprights:
    """Uprights seen outside every bay.

    ``xy`` (k, 2): their plan positions in the levelled frame, metres; ``height`` (k,): the
    height each column's points span, metres; ``direction_deg``: the direction they run along,
    from the dominant directions of the links between them (see :func:`unplaced_uprights`),
    degrees from the levelled frame's x axis (the modelled run's) in [0, 180); ``None`` for
    fewer than three uprights.
    """

    xy: FloatArray
    height: FloatArray
    direction_deg: float | None

    def __len__(self) -> int:
        return len(self.xy)


def unplaced_uprights(
    xyz: FloatArray,
    bays: Sequence[Bay],
    *,
    above_ground: BoolArray | None = None,
    wall_y: float | None = None,
    params: UnplacedParams | None = None,
) -> UnplacedUprights:
    """Free-standing vertical columns of points that no bay holds.

    Parameters
    ----------
    xyz : ndarray of shape (n, 3)
        The levelled cloud, metres (z up).
    bays : sequence of Bay
        The bays found, in the same frame.
    above_ground : ndarray of bool, shape (n,), optional
        The points to search (default all): those off the ground.
    wall_y : float, optional
        The wall plane ``y = wall_y`` of the levelled frame, where there is one.
    params : UnplacedParams, optional

    Returns
    -------
    UnplacedUprights

    Notes
    -----
    The direction: the uprights' major plan axis (their spread's first principal direction)
    says roughly where the run goes; the links between uprights 0.4 to 3.5 m apart (a bay's
    length) within 10° of it, averaged, say it exactly (a bay's diagonal is 19° or more off).
    """
    prm = params or UnplacedParams()
    p = np.asarray(xyz, dtype=float)
    if above_ground is not None:
        p = p[np.asarray(above_ground, dtype=bool)]
    empty = UnplacedUprights(np.zeros((0, 2)), np.zeros(0), None)
    if len(p) == 0:
        return empty
    ij = np.floor(p[:, :2] / prm.cell).astype(np.int64)
    kz = np.floor(p[:, 2] / prm.z_bin).astype(np.int64)
    r0, r1 = prm.ring
    lo = ij.min(axis=0) - r1 - 1  # a margin, so that no ring cell's key wraps round
    ij -= lo
    w = int(ij[:, 1].max()) + r1 + 2
    key = ij[:, 0] * w + ij[:, 1]
    # distinct (cell, z bin) pairs, then per cell the bins filled and the span
    # (cell, bin) as one integer: a 1-d unique, in the same (cell, bin) order, is far faster
    kz0 = int(kz.min())
    nz = int(kz.max()) - kz0 + 1
    pair = np.unique(key * nz + (kz - kz0))
    pair_cell, pair_bin = pair // nz, pair % nz + kz0
    cells, start, count = np.unique(pair_cell, return_index=True, return_counts=True)
    zmin = pair_bin[start]
    zmax = pair_bin[start + count - 1]
    span = (zmax - zmin + 1) * prm.z_bin
    tall = (count * prm.z_bin >= prm.min_height) & (count / (zmax - zmin + 1) >= prm.min_fill)
    col = cells[tall]
    if len(col) == 0:
        return empty
    ci = np.c_[col // w, col % w]
    tall_set = set(map(int, col))
    keep = []
    for a, b in ci:
        alone = True
        for da in range(-r1, r1 + 1):
            for db in range(-r1, r1 + 1):
                if max(abs(da), abs(db)) < r0:
                    continue
                if int((a + da) * w + (b + db)) in tall_set:
                    alone = False
                    break
            if not alone:
                break
        keep.append(alone)
    keep_arr = np.asarray(keep, dtype=bool)
    xy = (ci[keep_arr] + lo + 0.5) * prm.cell
    heights = span[tall][keep_arr]
    if wall_y is not None:
        off = np.abs(xy[:, 1] - wall_y) > prm.wall_band
        xy, heights = xy[off], heights[off]
    if len(bays):
        corners = np.concatenate([np.asarray(b.corners)[:, :2] for b in bays])
        d = np.linalg.norm(xy[:, None, :] - corners[None, :, :], axis=2).min(axis=1)
        out = (d > prm.clear_of_bays) & ~_inside_any(xy, bays, prm.edge_margin)
        xy, heights = xy[out], heights[out]
    xy, heights = _merged(xy, heights, prm.merge)
    return UnplacedUprights(xy, heights, _direction_deg(xy))


def _inside_any(xy: FloatArray, bays: Sequence[Bay], margin: float) -> BoolArray:
    """Whether each plan point (k, 2) lies inside some bay's plan quadrilateral, farther than
    ``margin`` from each of its edges (a person on a deck: part of a modelled bay)."""
    inside = np.zeros(len(xy), dtype=bool)
    for b in bays:
        c = np.asarray(b.corners, dtype=float)[:, :2]
        e = np.roll(c, -1, axis=0) - c
        r = xy[:, None, :] - c[None]
        # signed distances to the edge lines (the same sign for every edge inside)
        cross = (e[None, :, 0] * r[..., 1] - e[None, :, 1] * r[..., 0]) / np.linalg.norm(e, axis=1)
        inside |= (cross > margin).all(axis=1) | (cross < -margin).all(axis=1)
    return inside


def _merged(xy: FloatArray, h: FloatArray, merge: float) -> tuple[FloatArray, FloatArray]:
    """Cells within ``merge`` of each other as one upright (their mean, the tallest span)."""
    n = len(xy)
    label = np.arange(n)
    for i in range(n):
        for j in range(i + 1, n):
            if np.linalg.norm(xy[i] - xy[j]) <= merge:
                label[label == label[j]] = label[i]
    groups = np.unique(label)
    return (
        np.array([xy[label == g].mean(axis=0) for g in groups]).reshape(-1, 2),
        np.array([h[label == g].max() for g in groups]),
    )


def _direction_deg(xy: FloatArray, *, max_link: float = 3.5, min_link: float = 0.4) -> float | None:
    """The direction the uprights run along, degrees in [0, 180): the links between uprights
    ``min_link`` to ``max_link`` apart (a run's width and its bays' length) within 10° of the
    uprights' major plan axis, averaged. ``None`` for fewer than three uprights or no link."""
    if len(xy) < 3:
        return None
    c = xy - xy.mean(axis=0)
    _w, vec = np.linalg.eigh(c.T @ c)
    axis = float(np.degrees(np.arctan2(vec[1, -1], vec[0, -1])))
    i, j = np.triu_indices(len(xy), 1)
    v = xy[j] - xy[i]
    dist = np.linalg.norm(v, axis=1)
    ang = np.degrees(np.arctan2(v[:, 1], v[:, 0]))
    off = (ang - axis + 90.0) % 180.0 - 90.0  # signed, mod 180
    ok = (dist >= min_link) & (dist <= max_link) & (np.abs(off) <= 10.0)
    if not ok.any():
        return None
    return float((axis + np.mean(off[ok])) % 180.0)
