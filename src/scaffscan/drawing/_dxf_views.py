"""A 2D DXF's views: finding them (entity groups split at empty bands, named by their captions or
their alignment) and reading each into tube centrelines and board and stair rectangles in its
own coordinates (metres)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from scaffscan.drawing._dxf_entities import BOARD_LAYERS, Entities
from scaffscan.drawing._model import Problems, cluster_centres
from scaffscan.drawing._params import DxfParams
from scaffscan.drawing._three_view import view_in_caption
from scaffscan.errors import InvalidInputError
from scaffscan.model import TUBE_DIAMETER
from scaffscan.typing import FloatArray, IntArray

__all__ = [
    "GEOMETRY_LAYERS",
    "DxfView",
    "axis_rect",
    "build_view",
    "find_views",
    "name_views_by_alignment",
]

GEOMETRY_LAYERS = ("TUBE", "STAIR", *BOARD_LAYERS)
"""The layers a view's geometry is drawn on (texts and dimensions are not)."""


def _boxes(ents: Entities) -> tuple[FloatArray, list[tuple[str, str, int]]]:
    """2D bounding boxes (n, 4: x0, y0, x1, y1) of the geometry entities and their keys."""
    boxes, keys = [], []
    for layer in GEOMETRY_LAYERS:
        for i, s in enumerate(ents.lines.get(layer, [])):
            boxes.append([*s[:, :2].min(axis=0), *s[:, :2].max(axis=0)])
            keys.append(("line", layer, i))
        for i, s in enumerate(ents.polys.get(layer, [])):
            boxes.append([*s[:, :2].min(axis=0), *s[:, :2].max(axis=0)])
            keys.append(("poly", layer, i))
    return np.array(boxes, dtype=np.float64).reshape(-1, 4), keys


def _split_at_gaps(idx: IntArray, lo: FloatArray, hi: FloatArray, gap: float) -> list[IntArray]:
    """Split the items ``idx`` where the union of the intervals [lo, hi] has a gap > ``gap``."""
    order = np.argsort(lo[idx], kind="stable")
    groups: list[list[int]] = []
    end = -np.inf
    for k in idx[order]:
        if lo[k] > end + gap:
            groups.append([])
        groups[-1].append(int(k))
        end = max(end, hi[k])
    return [np.array(g, dtype=np.int64) for g in groups]


def _xy_cut(boxes: FloatArray, gap: float) -> list[IntArray]:
    """Groups of boxes separated by empty bands wider than ``gap``, recursively in x and y."""
    todo = [np.arange(len(boxes))]
    done = []
    while todo:
        idx = todo.pop()
        parts = _split_at_gaps(idx, boxes[:, 0], boxes[:, 2], gap)
        if len(parts) == 1:
            parts = _split_at_gaps(idx, boxes[:, 1], boxes[:, 3], gap)
            if len(parts) == 1:
                done.append(idx)
                continue
        todo.extend(parts)
    return done


def find_views(
    ents: Entities, problems: Problems, params: DxfParams
) -> dict[str, tuple[FloatArray, list[tuple[str, str, int]]]]:
    """View name -> (its bounding box (4,), the keys of its entities): the groups of geometry
    entities split at empty bands (:attr:`DxfParams.view_gap`), named by their captions, else
    by their alignment (:func:`name_views_by_alignment`)."""
    boxes, keys = _boxes(ents)
    if len(boxes) == 0:
        raise InvalidInputError(
            f"{problems.label}: no drawing geometry on layers {', '.join(GEOMETRY_LAYERS)}; "
            "not a scaffold design drawing (docs/drawings.md)"
        )
    groups = _xy_cut(boxes, params.view_gap)
    groups = [g for g in groups if len(g) >= params.min_view_entities]
    extents = [np.array([*boxes[g, :2].min(axis=0), *boxes[g, 2:].max(axis=0)]) for g in groups]
    named: dict[str, int] = {}
    for _, text, ins, _ in ents.texts:
        name = view_in_caption(text.strip().upper())
        if name is None or name in named:
            continue
        best, best_d = None, np.inf
        for k, ext in enumerate(extents):
            if k in named.values():
                continue
            reach = params.caption_reach
            if (
                not ext[0] - reach <= ins[0] <= ext[2] + reach
                or ins[1] > ext[1] + params.caption_rise
            ):
                continue
            d = ext[1] - ins[1]
            if d < best_d:
                best, best_d = k, d
        if best is not None:
            named[name] = best
    if len(named) < len(extents) and len(extents) <= 3:
        name_views_by_alignment(extents, named, params.layout_tol)
    if not named:
        raise InvalidInputError(
            f"{problems.label}: no views recognised (no FRONT VIEW / PLAN VIEW / SIDE VIEW "
            "captions on layer TEXT and no front-plan-side layout); not a scaffold design "
            "drawing (docs/drawings.md)"
        )
    return {v: (extents[k], [keys[i] for i in groups[k]]) for v, k in named.items()}


def name_views_by_alignment(extents: list[FloatArray], named: dict[str, int], tol: float) -> None:
    """Name the views from their placement: plan above front with the same x extent, side to
    the right of front with the same z extent (extents within ``tol``, metres); ``named``
    (view name -> index into ``extents``) is completed in place."""
    free = [k for k in range(len(extents)) if k not in named.values()]

    def same(a: FloatArray, b: FloatArray, i: int) -> bool:
        return bool(abs(a[i] - b[i]) < tol and abs(a[i + 2] - b[i + 2]) < tol)

    if "front" not in named:
        for k in free:
            e = extents[k]
            above = [j for j in range(len(extents)) if j != k and same(extents[j], e, 0)
                     and extents[j][1] > e[3]]  # fmt: skip
            right = [j for j in range(len(extents)) if j != k and same(extents[j], e, 1)
                     and extents[j][0] > e[2]]  # fmt: skip
            if above or right:
                named["front"] = k
                break
    if "front" not in named:
        return
    f = extents[named["front"]]
    for k in range(len(extents)):
        if k in named.values():
            continue
        e = extents[k]
        if "plan" not in named and same(e, f, 0) and e[1] > f[3]:
            named["plan"] = k
        elif "side" not in named and same(e, f, 1) and e[0] > f[2]:
            named["side"] = k


@dataclass
class DxfView:
    """One view's entities in its own 2D coordinates (metres, origin at its minimum corner)."""

    segs: FloatArray  # (n, 2, 2) tube centrelines
    diam: FloatArray  # (n,) their diameters
    rects: dict[str, FloatArray]  # layer -> (k, 2, 2) [lo, hi]
    stair_lines: FloatArray  # (m, 2, 2)
    stair_rects: FloatArray  # (r, 2, 2)
    stair_polys: list[FloatArray]


def _dedupe_segments(segs: FloatArray, tol: float) -> FloatArray:
    """``segs`` (n, 2, 2) without repeats (both ends within ``tol`` on a grid, either order), in
    their first order, each with its ends in x (then y) order."""
    if len(segs) == 0:
        return segs.reshape(0, 2, 2)
    a, b = segs[:, 0], segs[:, 1]
    flip = (a[:, 0] > b[:, 0] + 1e-9) | ((abs(a[:, 0] - b[:, 0]) <= 1e-9) & (a[:, 1] > b[:, 1]))
    canon = np.where(flip[:, None, None], segs[:, ::-1], segs)
    key = np.round(canon.reshape(-1, 4) / tol).astype(np.int64)
    _, first = np.unique(key, axis=0, return_index=True)
    return np.asarray(canon[np.sort(first)])


def _pair_edges(segs: FloatArray, params: DxfParams) -> tuple[FloatArray, FloatArray, int]:
    """Centrelines (k, 2, 2) and diameters (k,) of pairs of parallel edge lines 35-65 mm apart
    (:attr:`DxfParams.edge_spacing`) with the same extent; and how many lines found no
    partner.

    Each line is compared only with the lines of its direction (within 0.5°,
    :attr:`DxfParams.edge_angle_deg`), so memory stays linear in the number of lines."""
    n = len(segs)
    if n < 2:
        return np.zeros((0, 2, 2)), np.zeros(0), n
    d = segs[:, 1] - segs[:, 0]
    length = np.linalg.norm(d, axis=1)
    u = d / length[:, None]
    normal = np.stack([-u[:, 1], u[:, 0]], axis=1)
    theta = np.degrees(np.arctan2(u[:, 1], u[:, 0])) % 180.0
    order = np.argsort(theta, kind="stable")
    ts = theta[order]
    tol, window = params.match_tol, params.edge_angle_deg
    near, far = params.edge_spacing
    pi, pj, pd = [], [], []
    for i in range(n):
        cand = []
        for shift in (-180.0, 0.0, 180.0):
            lo = np.searchsorted(ts, theta[i] + shift - window)
            hi = np.searchsorted(ts, theta[i] + shift + window, side="right")
            cand.append(order[lo:hi])
        js = np.unique(np.concatenate(cand))
        js = js[js > i]
        if len(js) == 0:
            continue
        rel0 = segs[js, 0] - segs[i, 0]
        rel1 = segs[js, 1] - segs[i, 0]
        dist = np.abs(rel0 @ normal[i])
        s0, s1 = rel0 @ u[i], rel1 @ u[i]
        a, b = np.minimum(s0, s1), np.maximum(s0, s1)
        ok = (np.abs(a) < tol) & (np.abs(b - length[i]) < tol) & (dist > near) & (dist < far)
        pi.append(np.full(int(ok.sum()), i))
        pj.append(js[ok])
        pd.append(dist[ok])
    if not pi or sum(len(x) for x in pi) == 0:
        return np.zeros((0, 2, 2)), np.zeros(0), n
    ii, jj, dd = np.concatenate(pi), np.concatenate(pj), np.concatenate(pd)
    typical = float(np.median(dd))
    used = np.zeros(n, dtype=bool)
    cents, diams = [], []
    for k in np.argsort(np.abs(dd - typical), kind="stable"):  # the likeliest pairs first
        i, j = int(ii[k]), int(jj[k])
        if used[i] or used[j]:
            continue
        used[i] = used[j] = True
        other = segs[j] if (segs[j, 0] - segs[i, 0]) @ u[i] < length[i] / 2 else segs[j, ::-1]
        cents.append((segs[i] + other) / 2)
        diams.append(float(dd[k]))
    return np.array(cents).reshape(-1, 2, 2), np.array(diams), int((~used).sum())


def _split_at_crossings(segs: FloatArray, params: DxfParams) -> FloatArray:
    """Horizontal lines of a view cut where a vertical line crosses them inside (members lie on
    the bay grid: a run drawn as one line across several bays is one member per bay); pieces
    shorter than :attr:`DxfParams.min_piece` metres are not cut off. (k, 2, 2)."""
    if len(segs) == 0:
        return segs
    d = segs[:, 1] - segs[:, 0]
    u = d / np.linalg.norm(d, axis=1, keepdims=True)
    tol, min_piece = params.match_tol, params.min_piece
    flat = np.abs(u[:, 1]) < np.sin(np.radians(params.crossing_deg))
    upright = np.abs(u[:, 0]) < np.sin(np.radians(params.crossing_deg))
    if not flat.any() or not upright.any():
        return segs
    vx = segs[upright][:, :, 0].mean(axis=1)
    vlo, vhi = segs[upright][:, :, 1].min(axis=1), segs[upright][:, :, 1].max(axis=1)
    out = [segs[~flat]]
    for seg in segs[flat]:
        a, b = (seg[0], seg[1]) if seg[0, 0] <= seg[1, 0] else (seg[1], seg[0])
        y = (a[1] + b[1]) / 2
        inside = (vx > a[0] + min_piece) & (vx < b[0] - min_piece)
        inside &= (vlo - tol <= y) & (y <= vhi + tol)
        cuts = cluster_centres(list(vx[inside]), tol)
        if not cuts:
            out.append(seg[None])
            continue
        xs = np.array([a[0], *cuts, b[0]])
        ys = a[1] + (xs - a[0]) / (b[0] - a[0]) * (b[1] - a[1])
        pts = np.stack([xs, ys], axis=1)
        out.append(np.stack([pts[:-1], pts[1:]], axis=1))
    return np.concatenate(out)


def axis_rect(poly: FloatArray) -> FloatArray | None:
    """[lo, hi] (2, 2) of an axis-aligned closed outline, ``None`` if it is not one."""
    p = poly[:, :2]
    lo, hi = p.min(axis=0), p.max(axis=0)
    on_edge = ((np.abs(p[:, 0] - lo[0]) < 1e-6) | (np.abs(p[:, 0] - hi[0]) < 1e-6)) & (
        (np.abs(p[:, 1] - lo[1]) < 1e-6) | (np.abs(p[:, 1] - hi[1]) < 1e-6)
    )
    if len(p) != 4 or not on_edge.all():
        return None
    return np.stack([lo, hi])


def build_view(
    ents: Entities,
    keys: list[tuple[str, str, int]],
    problems: Problems,
    name: str,
    params: DxfParams,
) -> tuple[DxfView, FloatArray]:
    """The view ``name`` from its entities ``keys``: tube centrelines (edge pairs where the
    tubes are drawn as outlines), cut at crossings; board and stair rectangles; in the view's
    own coordinates, with its origin in sheet coordinates (2,)."""
    lines: dict[str, list[FloatArray]] = {}
    polys: dict[str, list[FloatArray]] = {}
    for kind, layer, i in keys:
        if kind == "line":
            lines.setdefault(layer, []).append(ents.lines[layer][i][:, :2])
        else:
            polys.setdefault(layer, []).append(ents.polys[layer][i])
    tol = params.match_tol
    raw = _dedupe_segments(np.array(lines.get("TUBE", [])).reshape(-1, 2, 2), tol)
    cents, diams, loose = _pair_edges(raw, params)
    if len(raw) and len(cents) * 2 >= params.paired_fraction * len(raw):
        segs = _dedupe_segments(cents, tol)
        diam = np.full(len(segs), float(np.median(diams)))
        if loose:
            problems.add(f"{name.upper()} VIEW: {loose} tube edge lines have no partner edge")
    else:
        segs, diam = raw, np.full(len(raw), TUBE_DIAMETER)
    segs = _dedupe_segments(_split_at_crossings(segs, params), tol)
    diam = np.full(len(segs), float(diam[0]) if len(diam) else TUBE_DIAMETER)
    rects: dict[str, FloatArray] = {}
    for layer in BOARD_LAYERS:
        rs = [r for r in (axis_rect(p) for p in polys.get(layer, [])) if r is not None]
        rects[layer] = np.unique(np.round(np.array(rs).reshape(-1, 2, 2), 6), axis=0)
    st_lines = np.array(lines.get("STAIR", [])).reshape(-1, 2, 2)
    st_polys = list(polys.get("STAIR", []))
    st_rects = np.array([r for r in (axis_rect(p) for p in st_polys) if r is not None]).reshape(
        -1, 2, 2
    )
    allpts = [segs.reshape(-1, 2), st_lines.reshape(-1, 2), st_rects.reshape(-1, 2)]
    allpts += [r.reshape(-1, 2) for r in rects.values()]
    allpts += [p[:, :2] for p in st_polys]
    origin = np.concatenate(allpts).min(axis=0)
    view = DxfView(
        segs=segs - origin,
        diam=diam,
        rects={k: v - origin for k, v in rects.items()},
        stair_lines=st_lines - origin,
        stair_rects=st_rects - origin,
        stair_polys=[p[:, :2] - origin for p in st_polys],
    )
    return view, origin
