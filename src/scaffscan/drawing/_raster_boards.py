"""A design's boards and stairs from a sheet's three views: base plates (plan squares under an
upright x front fills), platforms (front fills x side fills at one level, confirmed in plan, on
the transoms' tops), toe-boards (thin plan fills x front or side fills, on their outer face),
stair flights (the front view's treads, the plan's width)."""

from __future__ import annotations

import cv2
import numpy as np

from scaffscan.drawing._params import RasterParams
from scaffscan.drawing._raster_tubes import Item, TubeFrame, as_floats, overlap, snap
from scaffscan.drawing._raster_views import ImageView, fill_rects
from scaffscan.model import Board, ComponentKind, Stair

__all__ = ["base_plates", "platforms", "stairs", "toe_boards"]

Rect = tuple[float, float, float, float]
_BASE_PLATE_THICKNESS = 0.006
"""A base plate's thickness (metres): a sheet shows no more than its top."""
PLATFORM_THICKNESS = 0.05
"""A platform's thickness (metres) where no view shows its edge (a plank's)."""


def base_plates(
    fr: ImageView, sd: ImageView, pl: ImageView, frame: TubeFrame, params: RasterParams
) -> list[Item]:
    """Base plates: plan squares (4-60 cm, :attr:`RasterParams.base_plate_size`) under an
    upright x front fills, at the front fills' top."""
    ups = frame.uprights
    near = params.node_tol
    least, most = params.base_plate_size
    plan_b = [pl.rect(r) for r in pl.fills["base"]]
    if not pl.masks.colour:
        plan_b = _mono_plan_bases(fr, sd, pl, ups, near)
    items: list[Item] = []
    for a0, b0, a1, b1 in plan_b:
        foot = [
            u for u in ups if abs(u[0] - (a0 + a1) / 2) < near and abs(u[1] - (b0 + b1) / 2) < near
        ]
        if not foot or not least < a1 - a0 < most or not least < b1 - b0 < most:
            continue  # a base plate lies under an upright
        tops = [
            fb1
            for fa0, _, fa1, fb1 in (fr.rect(r) for r in fr.fills["base"])
            if overlap((a0, a1), (fa0, fa1))[1] - overlap((a0, a1), (fa0, fa1))[0] > 0
        ]
        if tops:
            z = max(tops)
            corners = [[a0, b0, z], [a1, b0, z], [a1, b1, z], [a0, b1, z]]
            plate = Board(as_floats(corners), thickness=_BASE_PLATE_THICKNESS)
            items.append((ComponentKind.BASE_PLATE, plate, {}))
    return items


def platforms(
    fr: ImageView,
    sd: ImageView,
    pl: ImageView,
    frame: TubeFrame,
    tol: float,
    problems: list[str],
    params: RasterParams,
) -> list[Item]:
    """Platforms: front fills (x, the top on the transoms' tops) x side fills (y) at the same
    level, each confirmed by a plan fill; a front fill with none is a problem."""
    side_p = [sd.rect(r) for r in sd.fills["platform"]]
    items: list[Item] = []
    if not any(r[2] - r[0] >= params.min_board_length for r in map(fr.rect, fr.fills["platform"])):
        return _hidden_platforms(fr, pl, frame, tol, params)
    for fa0, fb0, fa1, fb1, inplan in _platform_pieces(fr, pl, problems, params):
        level = [r for r in side_p if abs(r[3] - fb1) <= tol]
        if level:
            b0, b1 = min(r[0] for r in level), max(r[2] for r in level)
        else:
            b0, b1 = inplan[0][1], inplan[0][3]
        z = snap(fb1, frame.decks, tol)
        corners = [[fa0, b0, z], [fa1, b0, z], [fa1, b1, z], [fa0, b1, z]]
        items.append((ComponentKind.PLATFORM, Board(as_floats(corners), thickness=fb1 - fb0), {}))
    return items


def _hidden_platforms(
    fr: ImageView, pl: ImageView, frame: TubeFrame, tol: float, params: RasterParams
) -> list[Item]:
    """Platforms where the front view shows no deck edge (hidden under the ledgers' filled
    bars or outlines): each plan fill at every deck with a toe-board standing on it in the
    front view (a front toe-board fill's foot at the deck), or, with no toe-board drawn,
    at every deck above the lowest frame level; :data:`PLATFORM_THICKNESS` thick."""
    plan_p = [
        r for r in map(pl.rect, pl.fills["platform"]) if r[2] - r[0] >= params.min_board_length
    ]
    decks = sorted(frame.decks)
    if not plan_p or not decks:
        return []
    toes = [r for r in map(fr.rect, fr.fills["toe"]) if r[2] - r[0] >= params.min_board_length]
    if toes:
        levels = [d for d in decks if any(abs(r[1] - d) <= 2 * tol for r in toes)]
    else:
        levels = decks[1:]
    items: list[Item] = []
    for z in levels:
        for a0, b0, a1, b1 in plan_p:
            corners = [[a0, b0, z], [a1, b0, z], [a1, b1, z], [a0, b1, z]]
            board = Board(as_floats(corners), thickness=PLATFORM_THICKNESS)
            items.append((ComponentKind.PLATFORM, board, {}))
    return items


def _platform_pieces(
    fr: ImageView, pl: ImageView, problems: list[str], params: RasterParams
) -> list[tuple[float, float, float, float, list[Rect]]]:
    """The front view's platform fills (a0, b0, a1, b1) with the plan fills sharing more than
    half their length; where boards side by side fused across the upright between them
    (blurred monochrome), one piece per plan fill within the edge."""
    plan_p = [pl.rect(r) for r in pl.fills["platform"]]
    share = params.board_share
    pieces: list[tuple[float, float, float, float, list[Rect]]] = []
    for fa0, fb0, fa1, fb1 in (fr.rect(r) for r in fr.fills["platform"]):
        if fa1 - fa0 < params.min_board_length:
            continue

        def shared(r: Rect) -> float:
            lo, hi = overlap((fa0, fa1), (r[0], r[2]))  # noqa: B023
            return hi - lo

        inplan = [r for r in plan_p if shared(r) > share * (fa1 - fa0)]
        if inplan:
            pieces.append((fa0, fb0, fa1, fb1, inplan))
            continue
        within = [r for r in plan_p if shared(r) > share * (r[2] - r[0])]
        if len(within) < 2:
            problems.append(f"a platform edge at x {fa0:.2f}-{fa1:.2f} m has no plan fill")
            continue
        for r in within:
            pieces.append((max(fa0, r[0]), fb0, min(fa1, r[2]), fb1, [r]))
    return pieces


def toe_boards(
    fr: ImageView, sd: ImageView, pl: ImageView, frame: TubeFrame, params: RasterParams
) -> list[Item]:
    """Toe-boards: thin plan fills x front (along x) or side (along y) fills sharing at least
    half their length, on the face away from the grid's centre."""
    xs, ys = frame.xs, frame.ys
    cx = (min(xs) + max(xs)) / 2 if xs else 0.0
    cy = (min(ys) + max(ys)) / 2 if ys else 0.0
    items: list[Item] = []
    for key, other, ax in (("toe_h", fr, 0), ("toe_v", sd, 1)):
        for a0, b0, a1, b1 in (pl.rect(r) for r in pl.fills[key]):
            lo_p, hi_p = (a0, a1) if ax == 0 else (b0, b1)
            for oa0, ob0, oa1, ob1 in (other.rect(r) for r in other.fills["toe"]):
                lo, hi = overlap((lo_p, hi_p), (oa0, oa1))
                if (
                    hi - lo < params.board_share * (oa1 - oa0)
                    or oa1 - oa0 < params.min_board_length
                ):
                    continue
                if ax == 0:
                    yf = b1 if (b0 + b1) / 2 > cy else b0
                    corners = [[oa0, yf, ob0], [oa1, yf, ob0], [oa1, yf, ob1], [oa0, yf, ob1]]
                    th = b1 - b0
                else:
                    xf = a1 if (a0 + a1) / 2 > cx else a0
                    corners = [[xf, oa0, ob0], [xf, oa1, ob0], [xf, oa1, ob1], [xf, oa0, ob1]]
                    th = a1 - a0
                items.append((ComponentKind.TOE_BOARD, Board(as_floats(corners), thickness=th), {}))
    return items


def _mono_plan_bases(
    fr: ImageView,
    sd: ImageView,
    pl: ImageView,
    ups: list[tuple[float, float, float, float]],
    near: float,
) -> list[tuple[float, float, float, float]]:
    """Monochrome plan base plates (drawn as outlines, cut by the tubes over them): under an
    upright, the front fill's x extent x the side fill's y extent, where the plan shows the
    square's two sides."""
    front = [fr.rect(r) for r in fr.fills["base"]]
    side = [sd.rect(r) for r in sd.fills["base"]]
    blk = cv2.dilate(pl.masks.black.astype(np.uint8), np.ones((5, 5), np.uint8)) > 0
    h, w = blk.shape
    out = []
    for x, y, *_ in ups:
        fx = [r for r in front if abs((r[0] + r[2]) / 2 - x) < near]
        sy = [r for r in side if abs((r[0] + r[2]) / 2 - y) < near]
        if not fx or not sy:
            continue
        a0, a1 = fx[0][0], fx[0][2]
        b0, b1 = sy[0][0], sy[0][2]
        ok = True
        for a, b in ((a0, y), (a1, y), (x, b0), (x, b1)):
            u, v = (int(np.rint(c)) for c in pl.uv(np.array([a, b])))
            ok = ok and 0 <= u < w and 0 <= v < h and bool(blk[v, u])
        if ok:
            out.append((a0, b0, a1, b1))
    return out


def stairs(fr: ImageView, pl: ImageView, problems: list[str], params: RasterParams) -> list[Item]:
    """Stair flights: the front view's treads (alike in size) grouped into flights going one
    way at a steady rise, each fitted (tread k at foot + k step), its width from the plan's
    stair fills over it; a lone tread or a flight with no plan is a problem."""
    rects = [fr.rect(r) for r in fr.treads]
    if rects:
        # treads are alike: a blob of another size (stringer caps meeting at a landing) is none
        w = np.array([r[2] - r[0] for r in rects])
        h = np.array([r[3] - r[1] for r in rects])
        mw, mh = float(np.median(w)), float(np.median(h))
        rects = [
            r
            for r, a, b in zip(rects, w, h, strict=True)
            if abs(a - mw) <= params.tread_alike * mw and abs(b - mh) <= params.tread_alike * mh
        ]
    treads = [((a0 + a1) / 2, b1) for a0, _, a1, b1 in rects]
    if not treads:
        return []
    treads.sort(key=lambda t: t[1])
    flights: list[list[tuple[float, float]]] = [[treads[0]]]
    for t in treads[1:]:
        cur = flights[-1]
        if len(cur) >= 2:
            step = cur[-1][0] - cur[-2][0]
            dz = cur[-1][1] - cur[-2][1]
            # a tread hidden under a tube drawn over it (a filled bar) leaves a gap of a step
            gap = (t[1] - cur[-1][1]) / dz if dz > 0 else 0.0
            steps = (t[0] - cur[-1][0]) / step if step else 0.0
            same = (
                np.sign(t[0] - cur[-1][0]) == np.sign(step)
                and gap < 2.5
                and (gap < 1.5 or abs(steps - gap) < 0.3)
            )
        else:
            same = t[1] - cur[-1][1] < 0.4 and abs(t[0] - cur[-1][0]) < 0.6
        if same:
            cur.append(t)
        else:
            flights.append([t])
    out: list[Item] = []
    for fl in flights:
        if len(fl) < 2:
            problems.append(f"a stair tread at z {fl[0][1]:.2f} m belongs to no flight")
            continue
        x = np.array([t[0] for t in fl])
        z = np.array([t[1] for t in fl])
        rise = float(np.median(np.diff(z)))
        k = 1.0 + np.round((z - z[0]) / rise) if rise > 0 else np.arange(1.0, len(fl) + 1)
        bx, ax_ = np.polyfit(k, x, 1)
        bz, az = np.polyfit(k, z, 1)
        n = int(k[-1])
        foot_x, head_x = ax_, ax_ + (n + 1) * bx
        zf, zh = az, az + (n + 1) * bz
        lo, hi = sorted((foot_x, head_x))
        ys = []
        for a0, b0, a1, b1 in (pl.rect(r) for r in fill_rects(pl.masks.stair, pl.masks.stair)):
            if overlap((lo, hi), (a0, a1))[1] - overlap((lo, hi), (a0, a1))[0] > 0:
                ys += [b0, b1]
        if not ys:
            problems.append(f"a stair flight at x {lo:.2f}-{hi:.2f} m has no plan: skipped")
            continue
        ya, yb = min(ys), max(ys)
        corners = [[foot_x, ya, zf], [foot_x, yb, zf], [head_x, yb, zh], [head_x, ya, zh]]
        out.append(
            (
                ComponentKind.STAIR,
                Stair(as_floats(corners), n_steps=n, rise=abs(bz), going=abs(bx)),
                {},
            )
        )
    return out
