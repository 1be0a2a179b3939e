"""Stair flights: treads at regularly spaced heights inside a bay, one flight per lift.

In each bay (every bay: the evidence decides), near-horizontal points away from the bay's decks
are clustered with DBSCAN in (position along the bay, height): each cluster is one face of a
tread. Faces at the same place 4–7 cm apart (a tread's top and underside) are merged, treads of
unequal size are dropped (the treads of a flight are all alike), and between two deck levels
(the ground and the lifts) the treads that fall on a regular rise make the flight. The number of
steps counts the tread positions on that rise between the two levels, so one tread hidden from
the scanner does not change it (``attrs["n_treads_seen"]`` says how many were seen).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from scaffscan.cloud import PointCloud
from scaffscan.detect._platforms import (
    _check_bays,
    _check_cloud,
    _check_normals,
    _estimate_normals,
    _Frame,
)
from scaffscan.errors import InvalidInputError
from scaffscan.model import Bay, Board, Component, ComponentKind, Stair
from scaffscan.typing import FloatArray

__all__ = ["detect_stairs", "fill_stairs"]

_INSET = 0.03


def detect_stairs(
    cloud: PointCloud,
    *,
    bays: Sequence[Bay],
    platforms: Sequence[Component] = (),
    uprights: Sequence[Component] | None = None,
    normals: Any = None,
    ground_z: float = 0.0,
    min_treads: int = 3,
) -> list[Component]:
    """Stair flights in the bays, one per lift that has one.

    Parameters
    ----------
    cloud : PointCloud
        In the local levelled frame, metres.
    bays : sequence of Bay
        With their lifts (deck levels); a flight of lift ``i`` climbs from the level below
        (the ground for lift 1) to lift ``i``'s deck.
    platforms : sequence of Component
        Platforms found; their decks are left out of the search in their bay.
    uprights : sequence of Component, optional
        Accepted for the pipeline; the bay corners already bound the search.
    normals : array_like of shape (n, 3), optional
        Unit normals of ``cloud``; estimated in the bays if not given.
    ground_z : float
        Ground level, metres.
    min_treads : int
        Fewest treads seen for a flight.

    Returns
    -------
    list of Component
        Kind ``stair``, ids ``S1``, ... by bay then lift; ``Stair`` with footprint corners (foot
        ``[0, 1]``, head ``[3, 2]``), ``n_steps`` (treads), ``rise`` and ``going``; ``bay``,
        ``lift``; attrs ``n_treads_seen``, ``missing_treads`` (1-based positions on the rise
        with no tread seen), ``tread_size`` [width, depth], ``direction`` (+1 climbing along the
        bay's first side, -1 against).
    """
    xyz = _check_cloud(cloud)
    nrm_all = None if normals is None else _check_normals(normals, len(xyz))
    bays_t = _check_bays(bays)
    for p in platforms:
        if not isinstance(p, Component):
            raise InvalidInputError(f"platforms must be Components; got {type(p).__name__}")
    if int(min_treads) < 2:
        raise InvalidInputError(f"min_treads must be >= 2; got {min_treads}")
    decks: dict[str, list[float]] = {}
    for p in platforms:
        if p.kind is ComponentKind.PLATFORM and p.bay is not None and isinstance(p.shape, Board):
            c = p.shape.corners
            decks.setdefault(p.bay, []).extend([float(c[:, 2].min()), float(c[:, 2].max())])
    found: list[tuple[Stair, str, int, dict[str, Any], int]] = []
    for bay in bays_t:
        if not bay.lifts:
            continue
        found.extend(_bay_flights(xyz, nrm_all, bay, decks.get(bay.id, []), ground_z, min_treads))
    return [
        Component(
            f"S{i + 1}",
            ComponentKind.STAIR,
            s,
            n_points=n,
            confidence=float(np.clip(attrs["n_treads_seen"] / max(1, s.n_steps), 0.05, 1.0)),
            bay=bay,
            lift=lift,
            attrs=attrs,
        )
        for i, (s, bay, lift, attrs, n) in enumerate(found)
    ]


def _bay_flights(
    xyz: FloatArray,
    normals: FloatArray | None,
    bay: Bay,
    deck_z: list[float],
    ground_z: float,
    min_treads: int,
) -> list[tuple[Stair, str, int, dict[str, Any], int]]:
    from dbscan import DBSCAN

    fr = _Frame.of(bay)
    levels = [float(ground_z)] + [lf.z for lf in bay.lifts]
    inside = fr.inside(xyz, (_INSET, _INSET))
    inside &= (xyz[:, 2] > levels[0] + 0.03) & (xyz[:, 2] < levels[-1] + 0.05)
    if inside.sum() < 10:
        return []
    p_all = xyz[inside]
    nrm = normals[inside] if normals is not None else _estimate_normals(p_all)
    # tread faces: tops and undersides (normal vertical), nosings and backs (normal along the
    # bay); the stringers' sides (normal across) and sloping edges (neither) are left out
    cos15 = np.cos(np.radians(15.0))
    keep = (np.abs(nrm[:, 2]) >= cos15) | (np.abs(nrm @ fr.u) >= cos15)
    for zd in deck_z:
        keep &= np.abs(p_all[:, 2] - zd) > 0.08
    p = p_all[keep]
    if len(p) < 10:
        return []
    a, b = fr.local(p)
    z = p[:, 2]
    # a tread's faces (top, nosing, back, underside) share one 4 cm band of heights
    zz = np.ascontiguousarray(np.stack([z, np.zeros_like(z)], axis=1))
    labels, _ = DBSCAN(zz, eps=0.01, min_samples=3)
    labels = np.asarray(labels)
    segs = []
    for lab in np.unique(labels[labels >= 0]):
        sel = labels == lab
        if sel.sum() < 5:
            continue
        a0, a1 = np.percentile(a[sel], [2, 98])
        b0, b1 = np.percentile(b[sel], [2, 98])
        z0, z1 = np.percentile(z[sel], [2, 98])
        if z1 - z0 > 0.08 or a1 - a0 > 0.6 or b1 - b0 < 0.1:
            continue
        segs.append([float(a0), float(a1), float(b0), float(b1), float(z1), int(sel.sum())])
    treads = _merge_faces(segs)
    out = []
    for k in range(1, len(levels)):
        lo, hi = levels[k - 1], levels[k]
        cand = [t for t in treads if lo + 0.05 < t[4] < hi - 0.03]
        flight = _flight(cand, lo, hi, min_treads)
        if flight is None:
            continue
        stair, attrs, n = flight
        # footprint across: the stringers' outer faces where seen, else the treads' ends
        foot_a, head_a = attrs.pop("_foot_a"), attrs.pop("_head_a")
        ta, tb = fr.local(p_all)
        amin, amax = min(foot_a, head_a), max(foot_a, head_a)
        box = (ta > amin) & (ta < amax) & (p_all[:, 2] > lo + 0.1) & (p_all[:, 2] < hi - 0.1)
        t_b0 = min(t[2] for t in cand)
        t_b1 = max(t[3] for t in cand)
        if box.sum() >= 20:
            b0, b1 = (float(v) for v in np.percentile(tb[box], [0.5, 99.5]))
            b0, b1 = min(b0, t_b0), max(b1, t_b1)
        else:
            b0, b1 = t_b0, t_b1

        def pt(aa: float, bb: float, zz: float) -> FloatArray:
            return np.asarray(fr.origin + aa * fr.u + bb * fr.v + np.array([0.0, 0.0, zz]))

        corners = np.stack(
            [pt(foot_a, b0, lo), pt(foot_a, b1, lo), pt(head_a, b1, hi), pt(head_a, b0, hi)]
        )
        stair = Stair(corners, n_steps=stair.n_steps, rise=stair.rise, going=stair.going)
        out.append((stair, bay.id, bay.lifts[k - 1].lift, attrs, n))
    return out


def _merge_faces(segs: list[list[float]]) -> list[list[float]]:
    """Join a tread's top and underside: same place along the bay, 2–7 cm apart in height."""
    segs = sorted(segs, key=lambda s: -s[4])
    used = [False] * len(segs)
    out = []
    for i, s in enumerate(segs):
        if used[i]:
            continue
        used[i] = True
        cur = list(s)
        for j in range(i + 1, len(segs)):
            t = segs[j]
            if used[j] or cur[4] - t[4] > 0.07:
                continue
            overlap = min(cur[1], t[1]) - max(cur[0], t[0])
            if overlap > 0.5 * min(cur[1] - cur[0], t[1] - t[0]):
                used[j] = True
                cur = [
                    min(cur[0], t[0]),
                    max(cur[1], t[1]),
                    min(cur[2], t[2]),
                    max(cur[3], t[3]),
                    cur[4],
                    cur[5] + t[5],
                ]
        out.append(cur)
    return out


def _flight(
    treads: list[list[float]], lo: float, hi: float, min_treads: int
) -> tuple[Stair, dict[str, Any], int] | None:
    if len(treads) < min_treads:
        return None
    arr = np.asarray(treads)
    depth = arr[:, 1] - arr[:, 0]
    width = arr[:, 3] - arr[:, 2]
    md, mw = np.max(np.median(depth)), np.median(width)
    # treads of a flight are alike; a face seen alone (the nosing) is thinner, not wider
    alike = (depth < 1.6 * md + 0.03) & (width > 0.5 * mw) & (width < 1.5 * mw)
    arr = arr[alike]
    if len(arr) < min_treads:
        return None
    arr = arr[np.argsort(arr[:, 4])]
    z = arr[:, 4]
    # the rise: the fewest equal risers between the levels that put every tread on one
    best_n, best_fit = 0, 0
    for n in range(2, int((hi - lo) / 0.08) + 1):
        r = (hi - lo) / n
        kk = np.round((z - lo) / r)
        on = int(np.count_nonzero((np.abs(z - lo - kk * r) < 0.15 * r) & (kk >= 1) & (kk < n)))
        if on > best_fit:
            best_n, best_fit = n, on
    n_risers = best_n
    if n_risers < 2:
        return None
    rise = (hi - lo) / n_risers
    k = np.round((z - lo) / rise).astype(np.int64)
    ok = (np.abs(z - lo - k * rise) < 0.3 * rise) & (k >= 1) & (k <= n_risers - 1)
    arr, k = arr[ok], k[ok]
    _, first = np.unique(k, return_index=True)
    arr, k = arr[first], k[first]
    if len(arr) < min_treads:
        return None
    centre = (arr[:, 0] + arr[:, 1]) / 2
    line = np.polyfit(k.astype(np.float64), centre, 1)
    going_signed, foot = float(line[0]), float(line[1])
    resid = centre - np.polyval(line, k)
    if abs(going_signed) < 0.05 or np.abs(resid).max() > 0.7 * abs(going_signed):
        return None
    n_steps = n_risers - 1
    head = foot + (n_steps + 1) * going_signed
    seen = set(k.tolist())
    attrs: dict[str, Any] = {
        "n_treads_seen": len(seen),
        "missing_treads": [i for i in range(1, n_steps + 1) if i not in seen],
        "tread_size": [
            round(float(np.median(arr[:, 3] - arr[:, 2])), 4),
            round(float(np.median(arr[:, 1] - arr[:, 0])), 4),
        ],
        "direction": 1 if going_signed > 0 else -1,
        "_foot_a": foot,
        "_head_a": head,
    }
    dummy = np.array([[0, 0, 0], [0, 1, 0], [1, 1, 1], [1, 0, 1]], dtype=np.float64)
    stair = Stair(dummy, n_steps=n_steps, rise=rise, going=abs(going_signed))
    return stair, attrs, int(arr[:, 5].sum())


def fill_stairs(bays: Sequence[Bay], stairs: Sequence[Component]) -> tuple[Bay, ...]:
    """Bays whose ``stair`` names the first flight (lowest lift) found in them (else ``None``)."""
    first: dict[str, tuple[int, str]] = {}
    for s in stairs:
        if s.kind is ComponentKind.STAIR and s.bay is not None:
            key = (s.lift if s.lift is not None else 0, s.id)
            if s.bay not in first or key < first[s.bay]:
                first[s.bay] = key
    return tuple(
        replace(b, stair=first[b.id][1] if b.id in first else None) for b in _check_bays(bays)
    )
