"""Scaffold units found on a bird's-eye raster alone (no inspection ran, or a partial map):
uprights are the pixel columns filled from the ground up, a bay is four of them on the
scaffold's grid, and columns a sheet or the map's cut hides are inferred where the grid and the
points along its rows allow (see :func:`detect_units`)."""

from __future__ import annotations

from collections.abc import Sequence
from itertools import pairwise
from typing import Any

import cv2
import numpy as np
import numpy.typing as npt

from scaffscan.bev._params import BevParams
from scaffscan.bev._raster import N_SLICES, BevImage
from scaffscan.bev._units import Unit, _band, _ground
from scaffscan.typing import FloatArray

__all__ = ["detect_units", "find_uprights"]


def _highest_bit(words: npt.NDArray[np.uint64]) -> npt.NDArray[np.int64]:
    top = np.full(words.shape, -1, dtype=np.int64)
    for k in range(N_SLICES):
        top[((words >> np.uint64(k)) & np.uint64(1)) == 1] = k
    return top


def _lowest_bit(words: npt.NDArray[np.uint64]) -> npt.NDArray[np.int64]:
    low = (words & (~words + np.uint64(1))).astype(np.float64)  # exact powers of two
    out = np.full(words.shape, -1, dtype=np.int64)
    has = words != 0
    out[has] = np.log2(low[has]).astype(np.int64)
    return out


def find_uprights(image: BevImage, *, params: BevParams | None = None) -> FloatArray:
    """Upright positions in plan (k, 2), metres, raster frame: small blobs of pixels whose
    points fill ``upright_min_height`` and ``upright_fill`` of their height span."""
    p = params or BevParams()
    need = int(np.ceil(p.upright_min_height / image.slice_height))
    # only what stands above the ground counts: a person on clutter is not an upright
    reach = image.z0 + N_SLICES * image.slice_height
    above = image.occupancy & _band(image, _ground(image) + 0.3, reach)
    filled = np.bitwise_count(above).astype(np.int64)
    cand = np.flatnonzero(filled >= need)
    if len(cand) == 0:
        return np.zeros((0, 2))
    words = above.reshape(-1)[cand]
    span = _highest_bit(words) - _lowest_bit(words) + 1
    keep = cand[filled.reshape(-1)[cand] >= p.upright_fill * span]
    # work on the candidates' bounding box (the rest of the raster holds none)
    rows_k, cols_k = np.divmod(keep, image.grid.shape[1])
    if len(keep) == 0:
        return np.zeros((0, 2))
    r0, c0 = max(int(rows_k.min()) - 3, 0), max(int(cols_k.min()) - 3, 0)
    r1 = min(int(rows_k.max()) + 4, image.grid.shape[0])
    c1 = min(int(cols_k.max()) + 4, image.grid.shape[1])
    mask = np.zeros((r1 - r0, c1 - c0), dtype=np.uint8)
    mask[rows_k - r0, cols_k - c0] = 1
    biggest = p.upright_max_size / image.grid.resolution + 1
    # a wall or a stack sampled sparsely breaks into small blobs: blobs that join into a large
    # one when grown by a pixel are not uprights
    grow = 1
    grown = cv2.dilate(mask, np.ones((2 * grow + 1, 2 * grow + 1), np.uint8))
    _, glab, gstats, _ = cv2.connectedComponentsWithStats(grown, connectivity=8)
    wide = (
        np.maximum(gstats[:, cv2.CC_STAT_WIDTH], gstats[:, cv2.CC_STAT_HEIGHT]) > biggest + 2 * grow
    )
    wide[0] = True
    mask[wide[np.asarray(glab, dtype=np.intp)]] = 0
    n, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
    weight = image.count[r0:r1, c0:c1].astype(np.float64)
    out = []
    for i in range(1, n):
        x, y, w, h = (int(stats[i, k]) for k in range(4))
        if max(w, h) > biggest:
            continue
        sub = labels[y : y + h, x : x + w] == i
        rr, cc = np.nonzero(sub)
        ww = np.maximum(weight[y : y + h, x : x + w][sub], 1.0)
        out.append(
            [
                c0 + x + np.average(cc + 0.5, weights=ww),
                r0 + y + np.average(rr + 0.5, weights=ww),
            ]
        )
    if not out:
        return np.zeros((0, 2))
    return image.grid.to_metres(np.asarray(out))


def _clusters(values: FloatArray, gap: float) -> list[npt.NDArray[np.intp]]:
    order = np.argsort(values)
    v = values[order]
    cuts = np.flatnonzero(np.diff(v) > gap) + 1
    return [np.asarray(order[g], dtype=np.intp) for g in np.split(np.arange(len(v)), cuts)]


def _grid_axis(points: FloatArray, reach: float) -> float:
    """The scaffold grid's direction in plan, radians (mod 90 degrees): the commonest
    direction between near uprights, folded four times round the circle (a bay's sides and
    its diagonals' 45 degrees apart do not mix), refined by the mean within 5 degrees of it."""
    d = points[None, :, :] - points[:, None, :]
    dist = np.hypot(d[..., 0], d[..., 1])
    near = (dist > 0.2) & (dist < reach)
    if not near.any():
        return 0.0
    phi = np.mod(np.arctan2(d[..., 1][near], d[..., 0][near]), np.pi / 2)  # 0 .. 90 degrees
    hist, edges = np.histogram(phi, bins=90, range=(0.0, np.pi / 2))
    # circular (period 90 degrees) smoothing over three bins
    smooth = hist + np.roll(hist, 1) + np.roll(hist, -1)
    peak = (edges[int(np.argmax(smooth))] + np.pi / 360) * 4
    gap = np.angle(np.exp(1j * (4 * phi - peak)))
    close = np.abs(gap) < np.radians(20)
    return float((peak + gap[close].mean()) / 4)


def detect_units(image: BevImage, *, params: BevParams | None = None) -> tuple[Unit, ...]:
    """Units found on the raster alone (a partial map, a live map, no inspection).

    The uprights (:func:`find_uprights`) are put on the scaffold's grid: its direction from
    the directions between near uprights, its lines from clustering the uprights across and
    along it; a unit is a cell of the grid between lines ``bay_min`` to ``bay_max`` apart with
    at least three of its four corner uprights seen (one corner unseen leaves it
    ``not_observed``). Columns whose uprights the map does not show as poles are inferred along
    the run (:func:`_inferred_columns`: a gap a whole number of bays long whose rows hold
    points, a run's end where the map goes on), and the cells beside them are units whatever
    their corners; a corner counts as seen where its pixel column stands an upright's height
    (an upright inside sheeting). One straight or rectangular grid a site: an L-shaped run at
    another angle is not split out.
    """
    p = params or BevParams()
    ups = find_uprights(image, params=p)
    if len(ups) < 3:
        return ()
    theta = _grid_axis(ups, p.bay_max)
    c, s = np.cos(theta), np.sin(theta)
    rot = np.array([[c, s], [-s, c]])
    uv = ups @ rot.T
    tol = p.bay_min / 2
    # rows: lines along the scaffold holding two uprights at least (a lone pole is not a row)
    # with a neighbour row a bay's width away; columns only from the uprights on those rows
    # (wall fragments or poles off the grid must not split a bay)
    lines = [g for g in _clusters(uv[:, 1], tol) if len(g) >= 2]
    line_of = np.full(len(uv), -1)
    for i, g in enumerate(lines):
        line_of[g] = i

    def support(g: npt.NDArray[np.intp]) -> int:
        """Uprights of a line with a partner across a bay's width on another line (the
        other upright of their frame): clutter and wall fragments have none."""
        du = np.abs(uv[g, 0][:, None] - uv[:, 0][None, :])
        dv = np.abs(uv[g, 1][:, None] - uv[:, 1][None, :])
        other = (line_of[None, :] >= 0) & (line_of[None, :] != line_of[g][:, None])
        ok = other & (du < tol) & (dv >= p.bay_min) & (dv <= p.bay_max)
        return int(ok.any(axis=1).sum())

    kept: list[npt.NDArray[np.intp]] = []
    for g in sorted((g for g in lines if support(g) >= 2), key=lambda g: uv[g, 1].mean()):
        # two lines closer than a bay: the better supported one is the scaffold's
        if kept and uv[g, 1].mean() - uv[kept[-1], 1].mean() < p.bay_min:
            if support(g) > support(kept[-1]):
                kept[-1] = g
            continue
        kept.append(g)
    at = [float(uv[g, 1].mean()) for g in kept]
    paired = [
        i
        for i in range(len(at))
        if (i > 0 and at[i] - at[i - 1] <= p.bay_max)
        or (i + 1 < len(at) and at[i + 1] - at[i] <= p.bay_max)
    ]
    rows = [at[i] for i in paired]
    if len(rows) < 2:
        return ()
    on_rows = np.concatenate([kept[i] for i in paired])
    # a column crosses two rows at least: a lone blob on a row (clutter beside the run) must
    # not split a bay
    cols = [float(uv[on_rows[g], 0].mean()) for g in _clusters(uv[on_rows, 0], tol) if len(g) >= 2]
    near = p.bay_min / 2
    frame = _Frame(image, rot, p)
    # bays hidden in part are inferred along the run: the grid's axis of the longer bay sides
    # (a bay is longer than it is wide)
    inferred_rows, inferred = [False] * len(rows), [False] * len(cols)
    if _usual_gap(rows, p) > _usual_gap(cols, p):
        across = _Frame(image, rot, p, swap=True)
        rows, inferred_rows = _inferred_columns(rows, cols, across, p)
    else:
        cols, inferred = _inferred_columns(cols, rows, frame, p)

    def seen(u: float, v: float) -> bool:
        if (np.hypot(uv[:, 0] - u, uv[:, 1] - v) < near).any():
            return True
        return frame.tall_at(u, v)

    units: list[Unit] = []
    for j in range(len(rows) - 1):
        if not p.bay_min <= rows[j + 1] - rows[j] <= p.bay_max:
            continue
        for i in range(len(cols) - 1):
            if not p.bay_min <= cols[i + 1] - cols[i] <= p.bay_max:
                continue
            quad = [(cols[i], rows[j]), (cols[i + 1], rows[j]), (cols[i + 1], rows[j + 1])]
            quad.append((cols[i], rows[j + 1]))
            n_seen = sum(seen(u, v) for u, v in quad)
            placed = inferred[i] or inferred[i + 1] or inferred_rows[j] or inferred_rows[j + 1]
            if n_seen < 3 and not placed:
                continue
            corners = np.asarray(quad) @ rot
            units.append(
                Unit(
                    f"U{len(units) + 1}",
                    corners,
                    n_corners_seen=n_seen,
                    source="image, grid inferred" if placed else "image",
                )
            )
    return tuple(units)


_RUN_ALONG = 0.6
"""A gap in the grid's columns is filled with bays where points over this share of its length
lie along a row line (ledgers, guard rails, decks, sheeting): a run hidden in part, not two runs
with open ground between."""
_END_REACH = 0.3
"""A bay beyond a run's last column is inferred where the map shows scaffold (points at some
height along both row lines) this far past the column, metres: a map that ends inside a bay,
or bays whose uprights sheeting hides (a coupler or a base plate reaches 0.1 m past it)."""
_MAX_END_BAYS = 8
"""Bays inferred past either end of a run at most."""


def _goes_on(
    frame: _Frame, rows: Sequence[float], end: float, sign: float, bay: float, p: BevParams
) -> bool:
    """Whether points lie along every row line (or just inside it) from the column ``end``
    ``_END_REACH`` on, in the direction ``sign``."""
    lo, hi = min(rows), max(rows)
    inset = min(p.inset, (hi - lo) / 4)
    start = end + sign * 2 * frame.step
    for v, inward in ((lo, inset), (hi, -inset)):
        reach = 0.0
        for line in (v, v + inward):
            run = frame.along(line, start, start + sign * bay)
            first_gap = np.flatnonzero(~run)
            reach = max(reach, (first_gap[0] if len(first_gap) else len(run)) * frame.step)
        if reach < _END_REACH:
            return False
    return True


def _next_column(
    frame: _Frame,
    rows: Sequence[float],
    end: float,
    sign: float,
    bay: float,
    p: BevParams,
) -> float:
    """The distance from the column ``end`` to the next one in the direction ``sign``: the
    middle of the first run of steps (``bay_min`` to ``bay_max`` on) where every row's node
    stands tall (an upright in sheeting), else the run's common bay length."""
    steps = np.arange(p.bay_min, p.bay_max + 1e-9, frame.image.grid.resolution)
    hit = np.array([all(frame.tall_at(end + sign * d, v) for v in rows) for d in steps])
    if not hit.any():
        return bay
    i = int(np.argmax(hit))
    j = i + int(np.argmax(~hit[i:])) if not hit[i:].all() else len(hit)
    return float(steps[i:j].mean())


class _Frame:
    """Plan occupancy above the ground, read along the scaffold grid's axes (u along the
    rows, v across them; ``swap``: the other way round)."""

    def __init__(
        self, image: BevImage, rot: FloatArray, p: BevParams, *, swap: bool = False
    ) -> None:
        self.image, self.rot, self.swap = image, rot, swap
        reach = image.z0 + N_SLICES * image.slice_height
        # read at the pixels asked for only (a live raster is large; few lines are read)
        self.word = _band(image, _ground(image) + 0.3, reach)
        self.need = int(np.ceil(p.upright_min_height / image.slice_height))
        self.step = image.grid.resolution / 2

    def _pixels(self, uv: FloatArray) -> tuple[npt.NDArray[np.intp], npt.NDArray[np.intp], Any]:
        if self.swap:  # read across the rows: (v, u)
            uv = uv[:, ::-1]
        px = np.floor(self.image.grid.to_pixel(uv @ self.rot)).astype(np.intp)
        rows, cols = self.image.grid.shape
        ok = (px[:, 0] >= 0) & (px[:, 0] < cols) & (px[:, 1] >= 0) & (px[:, 1] < rows)
        return px[:, 1], px[:, 0], ok

    def along(self, v: float, u0: float, u1: float) -> npt.NDArray[np.bool_]:
        """Whether each step of ``step`` metres from ``u0`` to ``u1`` on the line ``v``
        holds points above the ground within a pixel (off-raster steps hold none)."""
        n = max(int(abs(u1 - u0) / self.step), 1)
        u = u0 + (np.arange(n) + 0.5) * (u1 - u0) / n
        r, c, ok = self._pixels(np.column_stack([u, np.full(n, v)]))
        rows, cols = self.image.grid.shape
        out = np.zeros(n, bool)
        if rows == 0 or cols == 0:
            return out
        occ = self.image.occupancy
        for dr in (-1, 0, 1):
            for dc in (-1, 0, 1):
                rr, cc = np.clip(r + dr, 0, rows - 1), np.clip(c + dc, 0, cols - 1)
                out |= ok & ((occ[rr, cc] & self.word) != 0)
        return out

    def tall_at(self, u: float, v: float) -> bool:
        """Whether a pixel within two of the node ``(u, v)`` holds points up an upright's
        height above the ground (an upright inside sheeting or against clutter, whose blob is
        not a pole's)."""
        r, c, ok = self._pixels(np.array([[u, v]]))
        if not ok[0]:
            return False
        rr, cc = int(r[0]), int(c[0])
        patch = self.image.occupancy[max(rr - 2, 0) : rr + 3, max(cc - 2, 0) : cc + 3]
        return bool((np.bitwise_count(patch & self.word) >= self.need).any())


def _usual_gap(lines: Sequence[float], p: BevParams) -> float:
    """The median spacing of grid lines that are a bay apart, metres (0 where none is)."""
    gaps = np.diff(lines)
    usual = gaps[(gaps >= p.bay_min) & (gaps <= p.bay_max)]
    return float(np.median(usual)) if len(usual) else 0.0


def _inferred_columns(
    cols: list[float],
    rows: Sequence[float],
    frame: _Frame,
    p: BevParams,
) -> tuple[list[float], list[bool]]:
    """The grid's columns with those the map implies but shows no upright of: in a gap of
    about ``k`` bays (the run's common bay length) whose row lines hold points over
    ``_RUN_ALONG`` of it (uprights hidden by sheeting or a shadow), and one bay past either end
    where the map shows the scaffold going on (``_END_REACH``: a map cut inside a bay). Each
    column comes with whether it was inferred."""
    if len(cols) < 2 or len(rows) < 2:
        return cols, [False] * len(cols)
    bay = _usual_gap(cols, p)
    if bay == 0.0:
        return cols, [False] * len(cols)
    out: list[tuple[float, bool]] = [(cols[0], False)]
    for a, b in pairwise(cols):
        k = round((b - a) / bay)
        if b - a > p.bay_max and k >= 2 and abs((b - a) / k - bay) < 0.25 * bay:
            cover = max(float(frame.along(v, a, b).mean()) for v in rows)
            if cover >= _RUN_ALONG:
                out.extend((a + (b - a) * i / k, True) for i in range(1, k))
        out.append((b, False))
    for sign in (-1.0, 1.0):
        for _ in range(_MAX_END_BAYS):
            end = out[0][0] if sign < 0 else out[-1][0]
            if not _goes_on(frame, rows, end, sign, bay, p):
                break
            at = end + sign * _next_column(frame, rows, end, sign, bay, p)
            if sign < 0:
                out.insert(0, (at, True))
            else:
                out.append((at, True))
    return [c for c, _ in out], [f for _, f in out]
