"""A 3D design from a 2D DXF's views: tubes matched across two views and checked in the third,
candidates the structure rules out dropped, boards from their three projections, stairs from
the front view's pitch lines and the plan's footprints.

Two projections of one tube share a coordinate (front and plan the x, front and side the z,
side and plan the y) at both ends; the candidate is checked in the third view (its projection
drawn there end to end, or, where it projects to a point, that point on a drawn line), and what
is still ambiguous is settled by the structure: uprights stand on the ground and make the grid,
every member ends at an upright node, guardrails run on the outer line and across the ends.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.spatial import cKDTree

from scaffscan.drawing._classify import (
    GROUND_REACH,
    HORIZONTAL_SIN,
    LEVEL_TOL,
    LIFT_TOL,
    PLUMB_COS,
    UPRIGHT_COS,
    ledger_levels,
)
from scaffscan.drawing._dxf_entities import BOARD_LAYERS
from scaffscan.drawing._dxf_views import DxfView, axis_rect
from scaffscan.drawing._model import Problems, cluster_centres
from scaffscan.drawing._params import DxfParams
from scaffscan.drawing._three_view import VIEW_AXES, lift_to_3d, shared_axis
from scaffscan.model import Board, ComponentKind, Stair
from scaffscan.typing import BoolArray, FloatArray, IntArray

__all__ = ["boards_2d", "check_explained", "stairs_2d", "structural_filter", "tubes_2d"]

_ALONG_X_COS = 0.9
"""Without uprights: a tube whose direction's x component is above this runs along the
façade."""
_IN_FACADE_SIN = 0.02
"""... or, not plumb (:data:`_NOT_PLUMB_COS`), one whose y component is below this lies in a
façade plane (a brace)."""
_NOT_PLUMB_COS = 0.99
"""A direction whose vertical component is below this is not plumb (see :data:`_IN_FACADE_SIN`)."""


def _match_pair(
    a_view: str, a: FloatArray, b_view: str, b: FloatArray, params: DxfParams
) -> tuple[FloatArray, IntArray, IntArray]:
    """3D segments (k, 2, 3) from pairs of segments of two views whose shared coordinate
    agrees at both ends (in either order) and spans more than a point; with the indices of
    the two source segments (k,) each."""
    empty = np.zeros(0, dtype=np.int64)
    if len(a) == 0 or len(b) == 0:
        return np.zeros((0, 2, 3)), empty, empty
    shared = shared_axis(a_view, b_view)
    ia = VIEW_AXES[a_view].index(shared)
    ib = VIEW_AXES[b_view].index(shared)
    tol = params.match_tol
    a0, a1 = a[:, 0, ia], a[:, 1, ia]
    b0, b1 = b[:, 0, ib], b[:, 1, ib]
    span = np.abs(a1 - a0) > params.point_length
    same = (np.abs(a0[:, None] - b0[None]) < tol) & (np.abs(a1[:, None] - b1[None]) < tol)
    swap = (np.abs(a0[:, None] - b1[None]) < tol) & (np.abs(a1[:, None] - b0[None]) < tol)
    out, src_a, src_b = [], [], []
    for flip, mask in ((False, same), (True, swap)):
        i, j = np.nonzero(mask & span[:, None])
        if len(i) == 0:
            continue
        pa = lift_to_3d(a_view, a[i])
        pb = lift_to_3d(b_view, b[j][:, ::-1] if flip else b[j])
        seg = np.where(np.isnan(pa), pb, np.where(np.isnan(pb), pa, (pa + pb) / 2))
        out.append(seg)
        src_a.append(i)
        src_b.append(j)
    if not out:
        return np.zeros((0, 2, 3)), empty, empty
    return (
        np.concatenate(out),
        np.concatenate(src_a).astype(np.int64),
        np.concatenate(src_b).astype(np.int64),
    )


def _dedupe_3d(segs: FloatArray, tol: float) -> FloatArray:
    """``segs`` without repeats (the same two end points, to ``tol``: 0.1 mm, in either
    order)."""
    if len(segs) == 0:
        return segs
    key_a = np.round(segs[:, 0] / tol).astype(np.int64)
    key_b = np.round(segs[:, 1] / tol).astype(np.int64)
    seen: set[tuple[tuple[int, ...], tuple[int, ...]]] = set()
    keep = []
    for k, (p, q) in enumerate(zip(map(tuple, key_a), map(tuple, key_b), strict=True)):
        key = (p, q) if p <= q else (q, p)
        if key not in seen:
            seen.add(key)
            keep.append(k)
    return segs[keep]


def _shown(
    view: str, segs3: FloatArray, drawn: FloatArray, params: DxfParams
) -> tuple[BoolArray, FloatArray]:
    """Whether each 3D segment's projection is drawn in ``view``: end to end where it is a
    segment there; where it is a point, as the end of a drawn line (members meet at nodes).
    Returns (ok (k,), the misfit (k,): the larger end distance to the best drawn segment, or
    the point's distance to the nearest line end, metres)."""
    i, j = VIEW_AXES[view]
    proj = segs3[:, :, [i, j]]
    k = len(segs3)
    if len(drawn) == 0:
        return np.zeros(k, dtype=bool), np.zeros(k)
    span = np.linalg.norm(proj[:, 1] - proj[:, 0], axis=1) > params.point_length
    fit = _segment_fit(proj, drawn)
    tree = cKDTree(drawn.reshape(-1, 2))
    gap = np.full(k, np.inf)
    for end in (proj[:, 0], proj[:, 1], proj.mean(axis=1)):
        gap = np.minimum(gap, tree.query(end, k=1)[0])
    gap = np.where(span, fit, gap)
    return gap < params.match_tol, gap


def _segment_fit(segs: FloatArray, drawn: FloatArray) -> FloatArray:
    """For each segment (k, 2, 2), the larger of its two end distances to the nearest drawn
    segment (m, 2, 2) taken end to end in either direction (per coordinate: the largest
    coordinate difference), metres."""
    if len(drawn) == 0 or len(segs) == 0:
        return np.full(len(segs), np.inf)
    both = np.concatenate([drawn.reshape(-1, 4), drawn[:, ::-1].reshape(-1, 4)])
    dist, _ = cKDTree(both).query(segs.reshape(-1, 4), k=1, p=np.inf)
    return np.asarray(dist, dtype=np.float64)


def _best_per_source(
    src: IntArray, gap: FloatArray, segs: FloatArray, params: DxfParams
) -> BoolArray:
    """For the candidates made from one source line, keep only those that fit the third view
    best (a smaller end-on gap by more than 0.1 mm, :attr:`DxfParams.fit_margin`, loses):
    one line, one tube per node."""
    keep = np.ones(len(src), dtype=bool)
    for s in np.unique(src):
        idx = np.flatnonzero(src == s)
        if len(idx) < 2:
            continue
        # candidates from one line differ in the coordinate the line does not show; two that
        # lie within the match tolerance of each other compete, the better fit wins
        for a in idx:
            for b in idx:
                if a == b or not keep[a]:
                    continue
                close = np.abs(segs[a] - segs[b]).max() < 2 * params.match_tol
                if close and gap[b] + params.fit_margin < gap[a]:
                    keep[a] = False
    return keep


def tubes_2d(views: dict[str, DxfView], params: DxfParams) -> FloatArray:
    """3D tube axes (k, 2, 3) from the views' centrelines: two-view matches checked in the
    third view (where there is one)."""
    cands = []
    pairs = (("front", "plan", "side"), ("front", "side", "plan"), ("side", "plan", "front"))
    for a, b, third in pairs:
        if a not in views or b not in views:
            continue
        segs, src_a, src_b = _match_pair(a, views[a].segs, b, views[b].segs, params)
        if third in views and len(segs):
            ok, gap = _shown(third, segs, views[third].segs, params)
            segs, src_a, src_b, gap = segs[ok], src_a[ok], src_b[ok], gap[ok]
            keep = _best_per_source(src_a, gap, segs, params)
            keep &= _best_per_source(src_b, gap, segs, params)
            segs = segs[keep]
        cands.append(segs)
    if not cands:
        return np.zeros((0, 2, 3))
    return _dedupe_3d(np.concatenate(cands), params.repeat_tol)


def structural_filter(segs: FloatArray, decks: Sequence[float], params: DxfParams) -> FloatArray:
    """Drop candidates the structure rules out: uprights stand on the ground; members end at
    an upright node; guardrails (members above a lift level with no deck) run on the outer
    line along the façade and across the ends only."""
    if len(segs) == 0:
        return segs
    d = segs[:, 1] - segs[:, 0]
    u = d / np.linalg.norm(d, axis=1, keepdims=True)
    low = segs[:, :, 2].min(axis=1)
    vertical = (np.abs(u[:, 2]) > PLUMB_COS) | (
        (np.abs(u[:, 2]) > UPRIGHT_COS) & (low > GROUND_REACH)
    )
    if not vertical.any():
        return _outer_only(segs, u, decks, params)
    horizontal = np.abs(u[:, 2]) < HORIZONTAL_SIN
    tol, grid = params.match_tol, params.grid_tol
    first = float(segs[horizontal][:, :, 2].min()) if horizontal.any() else np.inf
    keep = np.ones(len(segs), dtype=bool)
    keep[vertical & (low >= first - tol)] = False  # an upright stands below every member
    keep &= ~_phantom_uprights(segs, vertical & keep, params)
    ups = segs[vertical & keep]
    foot_first = ups[:, 0, 2] <= ups[:, 1, 2]
    nodes = np.where(foot_first[:, None], ups[:, 0, :2], ups[:, 1, :2])
    zlo, zhi = ups[:, :, 2].min(axis=1), ups[:, :, 2].max(axis=1)
    xs = cluster_centres(list(nodes[:, 0]), grid)
    ys = cluster_centres(list(nodes[:, 1]), grid)
    levels = cluster_centres(list(segs[horizontal][:, :, 2].mean(axis=1)), LEVEL_TOL)
    lifts = ledger_levels(levels, decks)
    for k in np.flatnonzero(~vertical):
        s = segs[k]
        at_node = []
        for p in s:
            hit = (
                (np.linalg.norm(nodes - p[:2], axis=1) < params.node_tol)
                & (zlo - tol <= p[2])
                & (p[2] <= zhi + tol)
            )
            at_node.append(bool(hit.any()))
        if not any(at_node):
            keep[k] = False
            continue
        inclined = not horizontal[k]
        if inclined and not all(at_node) and s[:, 2].min() > float(zlo.min()):
            keep[k] = False  # a brace ends at nodes at both ends; only a raker has a free foot
            continue
        if horizontal[k]:
            z = float(s[:, 2].mean())
            if any(abs(z - lv) < LIFT_TOL for lv in lifts):
                continue
            if abs(u[k, 0]) >= abs(u[k, 1]):  # along the façade: outer line only
                if abs(float(s[:, 1].mean()) - max(ys)) > grid:
                    keep[k] = False
            elif (
                min(abs(float(s[:, 0].mean()) - xs[0]), abs(float(s[:, 0].mean()) - xs[-1])) > grid
            ):
                keep[k] = False  # across: the end columns only
    return segs[keep]


def _phantom_uprights(segs: FloatArray, ups: BoolArray, params: DxfParams) -> BoolArray:
    """Uprights that share their foot with another upright and show nothing of their own in
    any view (every projection is another tube's too) while the other does: where an upright
    is out of plumb, the plumb one its foot and the grid suggest is not there. (k,) bool."""
    out = np.zeros(len(segs), dtype=bool)
    idx = np.flatnonzero(ups)
    if len(idx) < 2:
        return out
    foot = np.where((segs[idx, 0, 2] <= segs[idx, 1, 2])[:, None], segs[idx, 0], segs[idx, 1])
    own = np.zeros(len(idx), dtype=bool)
    m = len(segs)
    tol = params.match_tol
    for view in VIEW_AXES:
        i, j = VIEW_AXES[view]
        proj = segs[:, :, [i, j]]
        span = np.linalg.norm(proj[idx, 1] - proj[idx, 0], axis=1) > params.point_length
        tree = cKDTree(np.concatenate([proj.reshape(-1, 4), proj[:, ::-1].reshape(-1, 4)]))
        dist, hit = tree.query(proj[idx].reshape(-1, 4), k=3, p=np.inf)
        other = np.where((hit % m) == idx[:, None], np.inf, dist).min(axis=1)
        own |= span & (other >= tol)
    for n in range(len(idx)):
        same = np.flatnonzero(np.linalg.norm(foot - foot[n], axis=1) < tol)
        if len(same) > 1 and not own[n] and own[same].any():
            out[idx[n]] = True
    return out


def _outer_only(
    segs: FloatArray, u: FloatArray, decks: Sequence[float], params: DxfParams
) -> FloatArray:
    """Without uprights (no side view): members along the façade above a lift level, and
    braces in a façade plane, on the outer line only (the largest y of those members)."""
    along_x = (np.abs(u[:, 0]) > _ALONG_X_COS) | (
        (np.abs(u[:, 1]) < _IN_FACADE_SIN) & (np.abs(u[:, 2]) < _NOT_PLUMB_COS)
    )
    if not along_x.any():
        return segs
    y = segs[:, :, 1].mean(axis=1)
    outer = float(y[along_x].max())
    horizontal = np.abs(u[:, 2]) < HORIZONTAL_SIN
    levels = cluster_centres(list(segs[horizontal][:, :, 2].mean(axis=1)), LEVEL_TOL)
    lifts = ledger_levels(levels, decks)
    z = segs[:, :, 2].mean(axis=1)
    at_lift = np.array([any(abs(v - lv) < LIFT_TOL for lv in lifts) for v in z], dtype=bool)
    drop = along_x & ~(horizontal & at_lift) & (np.abs(y - outer) > params.grid_tol)
    return np.asarray(segs[~drop])


def boards_2d(
    views: dict[str, DxfView], centre: FloatArray | None, params: DxfParams
) -> list[tuple[ComponentKind, Board]]:
    """Boxes whose front, plan and side projections are drawn on their layer, as boards; a
    toe-board's face is the side away from ``centre`` (the upright grid's middle, (2,))."""
    out: list[tuple[ComponentKind, Board]] = []
    tol = params.match_tol
    for layer, kind in BOARD_LAYERS.items():
        boxes = []
        f = views["front"].rects.get(layer) if "front" in views else None
        p = views["plan"].rects.get(layer) if "plan" in views else None
        s = views["side"].rects.get(layer) if "side" in views else None
        if f is not None and p is not None and len(f) and len(p):
            for fr in f:
                for pr in p:
                    if np.all(np.abs(fr[:, 0] - pr[:, 0]) < tol):
                        box = np.stack([fr[:, 0], pr[:, 1], fr[:, 1]], axis=1)  # (2, 3) lo/hi
                        if s is not None and not _box_in(s, box[:, [1, 2]], tol):
                            continue
                        boxes.append(box)
        elif f is not None and s is not None and len(f) and len(s):
            for fr in f:
                for sr in s:
                    if np.all(np.abs(fr[:, 1] - sr[:, 1]) < tol):
                        boxes.append(np.stack([fr[:, 0], sr[:, 0], fr[:, 1]], axis=1))
        for box in _unique_boxes(boxes, tol):
            out.append((kind, _board_from_box(kind, box, centre)))
    return out


def _box_in(rects: FloatArray, want: FloatArray, tol: float) -> bool:
    """Whether one of the rectangles (k, 2, 2) is ``want`` (2, 2) to within ``tol``."""
    return bool((np.abs(rects - want[None]).reshape(len(rects), -1) < tol).all(axis=1).any())


def _unique_boxes(boxes: list[FloatArray], tol: float) -> list[FloatArray]:
    """``boxes`` (each (2, 3) lo/hi) without repeats on a grid of ``tol``, in their order."""
    seen: set[tuple[int, ...]] = set()
    out = []
    for b in boxes:
        key = tuple(np.round(b.ravel() / tol).astype(int))
        if key not in seen:
            seen.add(key)
            out.append(b)
    return out


def _board_from_box(kind: ComponentKind, box: FloatArray, centre: FloatArray | None) -> Board:
    """The board of a box (2, 3) lo/hi: a deck or base plate its top face, a toe-board its
    outer face (away from ``centre``)."""
    (x0, y0, z0), (x1, y1, z1) = box
    size = box[1] - box[0]
    if kind is ComponentKind.TOE_BOARD:
        axis = int(np.argmin(size[:2]))  # the thickness runs across the board, in plan
        mid = (box[0] + box[1]) / 2
        c = centre if centre is not None else mid[:2]
        face = box[0, axis] if mid[axis] < c[axis] else box[1, axis]  # the outer face
        if axis == 1:
            corners = [[x0, face, z0], [x1, face, z0], [x1, face, z1], [x0, face, z1]]
        else:
            corners = [[face, y0, z0], [face, y1, z0], [face, y1, z1], [face, y0, z1]]
        return Board(np.array(corners), thickness=float(size[axis]))
    corners = [[x0, y0, z1], [x1, y0, z1], [x1, y1, z1], [x0, y1, z1]]
    return Board(np.array(corners), thickness=float(size[2]))


def stairs_2d(views: dict[str, DxfView], problems: Problems, params: DxfParams) -> list[Stair]:
    """The flights: the front view's pitch lines on ``STAIR``, each with its plan footprint
    and the treads drawn within it (front view, else side view)."""
    if "front" not in views:
        return []
    fv = views["front"]
    least, tol = params.stair_min_extent, params.match_tol
    pitch = [
        s
        for s in fv.stair_lines
        if abs(s[1, 0] - s[0, 0]) > least and abs(s[1, 1] - s[0, 1]) > least
    ]
    plan = views.get("plan")
    prints = []
    if plan is not None:
        prints = [r for r in (axis_rect(np.c_[p, np.zeros(len(p))]) for p in plan.stair_polys)
                  if r is not None and np.all(r[1] - r[0] > least)]  # fmt: skip
    out = []
    for s in pitch:
        foot, head = (s[0], s[1]) if s[0, 1] < s[1, 1] else (s[1], s[0])
        xr = np.sort([foot[0], head[0]])
        fp = next((r for r in prints if np.all(np.abs(r[:, 0] - xr) < tol)), None)
        if fp is None:
            problems.add(
                f"a stair flight at x {xr[0]:.3f}-{xr[1]:.3f} m has no footprint in the plan view"
            )
            continue
        ya, yb = fp[:, 1]
        zf, zh = float(foot[1]), float(head[1])
        ctr = fv.stair_rects.mean(axis=1) if len(fv.stair_rects) else np.zeros((0, 2))
        inside = (
            (ctr[:, 0] > xr[0] + tol)
            & (ctr[:, 0] < xr[1] - tol)
            & (ctr[:, 1] > zf + tol)
            & (ctr[:, 1] < zh - tol)
        )
        n = int(inside.sum())
        if n == 0 and "side" in views and len(views["side"].stair_rects):
            sc = views["side"].stair_rects.mean(axis=1)
            n = int(((sc[:, 1] > zf + tol) & (sc[:, 1] < zh - tol)).sum())
        if n == 0:
            problems.add(f"a stair flight at x {xr[0]:.3f}-{xr[1]:.3f} m shows no treads")
            continue
        corners = np.array(
            [[foot[0], ya, zf], [foot[0], yb, zf], [head[0], yb, zh], [head[0], ya, zh]]
        )
        run = abs(float(head[0] - foot[0]))
        out.append(Stair(corners, n_steps=n, rise=(zh - zf) / (n + 1), going=run / (n + 1)))
    return out


def check_explained(
    views: dict[str, DxfView], segs: FloatArray, problems: Problems, params: DxfParams
) -> None:
    """A problem for each view whose tube lines are not all projections of a found tube."""
    for name, v in views.items():
        if len(v.segs) == 0:
            continue
        i, j = VIEW_AXES[name]
        proj = segs[:, :, [i, j]] if len(segs) else np.zeros((0, 2, 2))
        ok = _segment_fit(v.segs, proj) < params.match_tol
        if not ok.all():
            problems.add(
                f"{name.upper()} VIEW: {int((~ok).sum())} of {len(ok)} tube lines match no "
                "line in the other views and were not read"
            )
