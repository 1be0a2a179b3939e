"""The whole bay grid: bays whose uprights the scan did not show, placed from what it did show.

:func:`detect_bays` needs the uprights: where sheeting hides a column (or two), it finds one
long bay over the hidden column, or no bay at all across the gap, and the ledgers seen on
either side of the sheet read as one long member. :func:`complete_bays` puts back the bays the
scaffold must have there, from everything seen:

1. **The run.** The bays found, in façade order (``s`` along the ledgers, ``t`` across, outwards),
   and the *regular bay length* of the system: the length most of the fully seen bays share
   (``BayParams.regular_share`` apart count as one length; ties go to the shorter).
2. **Hidden places.** The spans along the façade that a ``sheeting`` component on the outer or
   inner face covers, widened by ``BayParams.hidden_margin``.
3. **A long bay over a hidden column.** A bay about ``k >= 2`` regular lengths long (within
   ``BayParams.regular_share`` of ``k`` of them, at least ``side_tolerance``) whose ``k - 1``
   inner column places all lie in hidden spans is ``k`` bays. Else a bay whose length is none
   of ``BayParams.system_lengths`` but two of them, with the column between them in a hidden
   span, is those two (the split on a sheet's edge first, then the one nearest the regular
   length: sheets are often hung from upright to upright).
4. **A gap in the run.** Between two bays found, a gap longer than ``min_side`` that hidden
   spans cover for at least ``BayParams.gap_hidden`` of its length, or that ledger or guardrail
   pieces reach into, holds ``k`` bays evenly spaced: ``k = round(gap / x)`` for the system
   length ``x`` (or the regular one, preferred by 2 cm) whose multiple fits the gap best.
5. **A hidden end.** Where a hidden span runs on past the first or the last bay by at least
   half a regular length, the scaffold's real end is hidden (the last bay found is no end):
   bays stand up to the farthest upright seen there (as in a gap), then on to the span's end
   in regular lengths (``round(rest / regular)`` of them).

Without sheeting the bays found are the grid, unchanged.
6. **Members.** A ledger or guardrail that crosses a column placed here (by more than
   ``BayParams.hidden_margin``) is cut there, as a system member ends at each node; a piece is
   kept only where points show it (``min_points`` of the cloud within ``BayParams.piece_reach``
   of its axis, ``node_margin`` from its ends left out), so no member is reported, and no
   length claimed, across a place nobody saw. Pieces are ``<id>.<k>``, ``attrs["cut"]`` True.

A placed bay's corner takes the upright found there, or one seen only in part (half behind a
sheet's edge: points up most of its height, too few for the tube detector; a new ``upright``
component with ``attrs["partial"]``). A corner without either is ``""`` in ``Bay.uprights``
(the rules then judge the bay ``not_observed``); it has the lifts of the bays beside it (their
shared levels). Bays are numbered anew along the façade and every member's ``bay`` follows.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import cast

import numpy as np

from scaffscan.detect._bays import BayParams, _members_and_lifts
from scaffscan.detect._param_check import check_params_type
from scaffscan.model import Bay, Board, Component, ComponentKind, Lift, Tube
from scaffscan.typing import FloatArray

__all__ = ["BayGap", "GridCompletion", "bay_gaps", "complete_bays"]

_CUT = (ComponentKind.LEDGER, ComponentKind.GUARDRAIL)
"""Members cut at a placed column (transoms run across and are not)."""


@dataclass(frozen=True)
class GridCompletion:
    """What :func:`complete_bays` returns.

    ``bays`` the whole grid in façade order; ``components`` the input with members cut at the
    placed columns and every ``bay`` renumbered; ``placed`` the ids (in ``bays``) of the bays
    placed without their uprights; ``regular`` the regular bay length used (metres, ``None``
    where no bay was fully seen); ``notes`` what the report must say about them.
    """

    bays: tuple[Bay, ...]
    components: list[Component]
    placed: tuple[str, ...]
    regular: float | None
    notes: tuple[str, ...]


@dataclass
class _Slot:
    """One bay of the run in the façade frame: its span ``s0..s1`` along, its plan corners
    (4, 2) inner-start, inner-end, outer-end, outer-start, the upright id at each and the bay
    found it comes from (``None`` for a bay placed in a gap or at an end)."""

    s0: float
    s1: float
    corners: FloatArray
    uprights: list[str]
    source: Bay | None
    placed: bool


def complete_bays(
    bays: Sequence[Bay],
    components: Sequence[Component],
    *,
    sheets: Sequence[Component] = (),
    cloud: FloatArray | None = None,
    side_tolerance: float = 0.06,
    min_side: float = 0.3,
    edge_tolerance: float = 0.15,
    min_points: int = 10,
    params: BayParams | None = None,
) -> GridCompletion:
    """Complete the bay grid of :func:`detect_bays` where sheeting hid uprights.

    Parameters
    ----------
    bays : sequence of Bay
        From :func:`detect_bays`, in façade order.
    components : sequence of Component
        Its components (the members with their bays).
    sheets : sequence of Component
        The ``sheeting`` components (see :func:`scaffscan.detect.find_surfaces`).
    cloud : ndarray of shape (n, 3), optional
        The scaffold points the members were found in; a cut piece is kept only where they
        show it. Without it, a piece is kept where it lies outside every hidden span.
    side_tolerance, min_side, edge_tolerance : float
        As :func:`detect_bays`'s, metres.
    min_points : int
        Points a cut piece needs along its axis.
    params : BayParams, optional

    Returns
    -------
    GridCompletion

    Examples
    --------
    >>> from scaffscan.detect import detect_bays
    >>> ups = [Component(f"U{i}", "upright", Tube([x, y, 0.15], [x, y, 4.0]))
    ...        for i, (x, y) in enumerate([(x, y) for x in (0, 2.07, 6.21, 8.28)
    ...                                    for y in (0.3, 1.03)])]
    >>> found, comps = detect_bays(ups)
    >>> [round(b.length, 2) for b in found]  # the column at x = 4.14 is hidden
    [2.07, 4.14, 2.07]
    >>> tarp = Component("SH1", "sheeting", Board([[2.0, 1.2, 0], [6.3, 1.2, 0], [6.3, 1.2, 4],
    ...                                           [2.0, 1.2, 4]], thickness=0.0))
    >>> done = complete_bays(found, comps, sheets=[tarp])
    >>> [round(b.length, 2) for b in done.bays], done.placed
    ([2.07, 2.07, 2.07, 2.07], ('B2', 'B3'))
    """
    p = check_params_type(params, BayParams)
    comps = list(components)
    if not bays:
        return GridCompletion((), comps, (), None, ())
    a, b, origin = _facade(bays)
    slots = [_slot(bay, a, b, origin) for bay in bays]
    slots.sort(key=lambda sl: sl.s0)
    regular = _regular_length(slots, p.regular_share)
    hidden = _hidden_spans(sheets, a, origin, p.hidden_margin)
    if regular is None or not hidden:  # nothing hidden: the bays found are the grid
        return GridCompletion(tuple(bays), comps, (), regular, ())
    grid = _Grid(
        regular=regular,
        tol=max(side_tolerance, p.regular_share * regular),
        lengths=p.system_lengths,
        hidden=tuple(hidden),
        edges=tuple(e for h in hidden for e in (h[0] + p.hidden_margin, h[1] - p.hidden_margin)),
        min_side=min_side,
        margin=p.hidden_margin,
    )
    run: list[_Slot] = []
    for k, sl in enumerate(slots):
        if k:
            run += _gap(run[-1], sl, grid, comps, a, origin, p)
        run += _split(sl, grid)
    feet = [
        float((c.shape.centre[:2] - origin) @ a)
        for c in comps
        if c.kind is ComponentKind.UPRIGHT and isinstance(c.shape, Tube)
    ]
    run = _ends(run, grid, feet, p)
    if not any(sl.placed for sl in run):
        return GridCompletion(tuple(bays), comps, (), regular, ())
    new_cols = _placed_columns(run)
    comps = _cut_members(comps, new_cols, a, origin, hidden, cloud, min_points, p)
    z0 = float(np.mean([bay.corners[:, 2].mean() for bay in bays]))
    comps = _corner_uprights(run, comps, cloud, z0, p)
    new_bays, plan_corners = _numbered(run, bays)
    done, comps = _members_and_lifts(comps, new_bays, plan_corners, edge_tolerance)
    done = _neighbour_lifts(done, [sl.placed for sl in run])
    placed = tuple(bay.id for bay, sl in zip(done, run, strict=True) if sl.placed)
    notes = _notes(done, run, placed, sheets, regular)
    return GridCompletion(done, comps, placed, regular, notes)


# ------------------------------------------------------------------------------ the run
def _facade(bays: Sequence[Bay]) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Unit plan vectors along (towards the bays' corner 1) and across (towards corner 3) the
    façade, and an origin (2,): the first bay's inner-start corner."""
    along = np.sum([bay.corners[1, :2] - bay.corners[0, :2] for bay in bays], axis=0)
    across = np.sum([bay.corners[3, :2] - bay.corners[0, :2] for bay in bays], axis=0)
    a = along / max(float(np.linalg.norm(along)), 1e-12)
    b = across - (across @ a) * a
    b = b / max(float(np.linalg.norm(b)), 1e-12)
    return a, b, np.asarray(bays[0].corners[0, :2], dtype=np.float64)


def _slot(bay: Bay, a: FloatArray, b: FloatArray, origin: FloatArray) -> _Slot:
    q = np.asarray(bay.corners[:, :2], dtype=np.float64)
    s = (q - origin) @ a
    ups = list(bay.uprights) if len(bay.uprights) == 4 else ["", "", "", ""]
    return _Slot(float((s[0] + s[3]) / 2), float((s[1] + s[2]) / 2), q, ups, bay, placed=False)


@dataclass(frozen=True)
class BayGap:
    """A place along a run between two bays found where no bay was modelled (local frame).

    ``before`` and ``after`` are the bays either side, ``length`` the gap along the run and
    ``centre`` (2,) its plan centre, metres."""

    before: str
    after: str
    length: float
    centre: FloatArray


def bay_gaps(bays: Sequence[Bay], *, min_gap: float = 0.3) -> tuple[BayGap, ...]:
    """The gaps longer than ``min_gap`` (metres) between consecutive bays of one run.

    A run's bays stand side by side, sharing their uprights; a gap between two of them is a
    part of the scaffold no bay holds (its members unseen, too few to make a bay) or two
    scaffolds apart. Either way nothing there was judged, and the report must say so.

    Examples
    --------
    >>> from scaffscan.detect import detect_bays
    >>> ups = [Component(f"U{i}", "upright", Tube([x, y, 0.15], [x, y, 4.0]))
    ...        for i, (x, y) in enumerate([(x, y) for x in (0, 2.07, 4.14, 6.21)
    ...                                    for y in (0.3, 1.03)])]
    >>> found, _ = detect_bays(ups)
    >>> bay_gaps(found)
    ()
    >>> [(g.before, g.after, round(g.length, 2)) for g in bay_gaps([found[0], found[2]])]
    [('B1', 'B3', 2.07)]
    """
    if len(bays) < 2:
        return ()
    a, b, origin = _facade(bays)
    slots = sorted((_slot(bay, a, b, origin) for bay in bays), key=lambda sl: sl.s0)
    out = []
    for prev, nxt in itertools.pairwise(slots):
        length = nxt.s0 - prev.s1
        if length > min_gap and prev.source is not None and nxt.source is not None:
            ends = np.stack([prev.corners[1], prev.corners[2], nxt.corners[0], nxt.corners[3]])
            out.append(BayGap(prev.source.id, nxt.source.id, float(length), ends.mean(axis=0)))
    return tuple(out)


def _regular_length(slots: Sequence[_Slot], share: float) -> float | None:
    """The length most fully seen bays share (the shorter of a tie), metres."""
    lengths = sorted(sl.s1 - sl.s0 for sl in slots if "" not in sl.uprights)
    if not lengths:
        return None
    best: tuple[int, float] | None = None
    for x in lengths:
        group = [y for y in lengths if abs(y - x) <= share * x]
        if best is None or len(group) > best[0]:
            best = (len(group), float(np.median(group)))
    return None if best is None else best[1]


def _hidden_spans(
    sheets: Sequence[Component], a: FloatArray, origin: FloatArray, margin: float
) -> list[tuple[float, float]]:
    """The spans (s0, s1) along the façade that sheeting on the outer or inner face hides."""
    out = []
    for c in sheets:
        if c.kind is not ComponentKind.SHEETING or c.attrs.get("face") == "end":
            continue
        k = cast(Board, c.shape).corners[:2, :2]
        s = sorted(float(v) for v in (k - origin) @ a)
        out.append((s[0] - margin, s[1] + margin))
    return out


def _covered(s0: float, s1: float, hidden: Sequence[tuple[float, float]]) -> float:
    """The fraction of s0..s1 that the hidden spans cover."""
    if s1 <= s0:
        return 0.0
    grid = np.linspace(s0, s1, 41)
    hit = np.zeros(len(grid), dtype=bool)
    for h0, h1 in hidden:
        hit |= (grid >= h0) & (grid <= h1)
    return float(hit.mean())


def _between(q: FloatArray, f: float) -> tuple[FloatArray, FloatArray]:
    """The plan points (2,) at fraction ``f`` along a bay's inner (0->1) and outer (3->2)
    edges."""
    return q[0] + f * (q[1] - q[0]), q[3] + f * (q[2] - q[3])


def _cut_slot(sl: _Slot, cuts: Sequence[float]) -> list[_Slot]:
    """The bay cut at the places ``cuts`` (s along the façade, inside it) into placed bays;
    the corners at the cuts have no upright."""
    length = sl.s1 - sl.s0
    bounds = [sl.s0, *cuts, sl.s1]
    q = sl.corners
    out = []
    for j in range(len(bounds) - 1):
        f0, f1 = (bounds[j] - sl.s0) / length, (bounds[j + 1] - sl.s0) / length
        i0, o0 = _between(q, f0)
        i1, o1 = _between(q, f1)
        first, last = j == 0, j == len(bounds) - 2
        ups = [
            sl.uprights[0] if first else "",
            sl.uprights[1] if last else "",
            sl.uprights[2] if last else "",
            sl.uprights[3] if first else "",
        ]
        out.append(_Slot(bounds[j], bounds[j + 1], np.stack([i0, i1, o1, o0]), ups, None, True))
    return out


def _split(sl: _Slot, g: _Grid) -> list[_Slot]:
    """The bay as several where it spans hidden columns: ``k`` regular lengths over ``k - 1``
    hidden columns, else (a length no system ledger has) two system lengths with the column
    between them hidden, the one on a sheet's edge first."""
    length = sl.s1 - sl.s0
    k = round(length / g.regular)
    if k >= 2 and abs(length - k * g.regular) <= g.tol * k:
        cols = [sl.s0 + j * length / k for j in range(1, k)]
        if all(g.hidden_at(c) for c in cols):
            return _cut_slot(sl, cols)
    if g.is_system(length):
        return [sl]
    best: tuple[tuple[int, float], float] | None = None
    for x in g.lengths:
        for c in (sl.s0 + x, sl.s1 - x):
            rest = min(c - sl.s0, sl.s1 - c)
            if rest < g.min_side or not g.hidden_at(c):
                continue
            if not g.is_system(c - sl.s0) or not g.is_system(sl.s1 - c):
                continue
            score = (0 if g.near_edge(c) else 1, abs(x - g.regular))
            if best is None or score < best[0]:
                best = (score, c)
    if best is None:
        return [sl]
    return _cut_slot(sl, [best[1]])


@dataclass(frozen=True)
class _Grid:
    """What the splits and gaps are judged by: the ``regular`` bay length and its ``tol``, the
    system ``lengths``, the ``hidden`` spans and the sheets' ``edges`` along the façade."""

    regular: float
    tol: float
    lengths: tuple[float, ...]
    hidden: tuple[tuple[float, float], ...]
    edges: tuple[float, ...]
    min_side: float
    margin: float

    def hidden_at(self, s: float) -> bool:
        return _covered(s - 0.05, s + 0.05, self.hidden) >= 1.0

    def is_system(self, length: float) -> bool:
        return min(abs(length - x) for x in self.lengths) <= self.tol

    def near_edge(self, s: float) -> bool:
        return any(abs(s - e) <= 1.5 * self.margin for e in self.edges)

    def fit(self, gap: float) -> tuple[int, float]:
        """The count and the length of the bays that fill ``gap`` best: ``round(gap / x)`` of
        the system length (or the regular one) whose multiple misses it least, the regular
        length where it misses by no more than 2 cm more."""
        best: tuple[float, int, float] | None = None
        for x in (self.regular, *self.lengths):
            k = max(1, round(gap / x))
            miss = abs(gap - k * x) - (0.02 if x == self.regular else 0.0)
            if best is None or miss < best[0]:
                best = (miss, k, x)
        assert best is not None
        return best[1], best[2]


def _gap(
    prev: _Slot,
    nxt: _Slot,
    g: _Grid,
    comps: Sequence[Component],
    a: FloatArray,
    origin: FloatArray,
    p: BayParams,
) -> list[_Slot]:
    """The bays placed in the gap between two bays found, where something shows one."""
    g0, g1 = prev.s1, nxt.s0
    if g1 - g0 <= g.min_side:
        return []
    shown = _covered(g0, g1, g.hidden) >= p.gap_hidden or _pieces_inside(comps, g0, g1, a, origin)
    if not shown:
        return []
    k, _ = g.fit(g1 - g0)
    # the gap's corners: the previous bay's end edge and the next one's start edge
    start = np.stack([prev.corners[1], prev.corners[2]])  # inner, outer
    end = np.stack([nxt.corners[0], nxt.corners[3]])
    out = []
    for j in range(k):
        f0, f1 = j / k, (j + 1) / k
        c0, c1 = start + f0 * (end - start), start + f1 * (end - start)
        ups = [
            prev.uprights[1] if j == 0 else "",
            nxt.uprights[0] if j == k - 1 else "",
            nxt.uprights[3] if j == k - 1 else "",
            prev.uprights[2] if j == 0 else "",
        ]
        out.append(
            _Slot(
                g0 + f0 * (g1 - g0),
                g0 + f1 * (g1 - g0),
                np.stack([c0[0], c1[0], c1[1], c0[1]]),
                ups,
                None,
                placed=True,
            )
        )
    return out


def _pieces_inside(
    comps: Sequence[Component], g0: float, g1: float, a: FloatArray, origin: FloatArray
) -> bool:
    """Whether a ledger or guardrail piece reaches into the span g0..g1 (by 10 cm or more)."""
    for c in comps:
        if c.kind not in _CUT or not isinstance(c.shape, Tube):
            continue
        s = (c.shape.axis[:, :2] - origin) @ a
        if min(s.max(), g1) - max(s.min(), g0) >= 0.1:
            return True
    return False


def _ends(run: list[_Slot], g: _Grid, feet: Sequence[float], p: BayParams) -> list[_Slot]:
    """The run with the bays placed past its first and last bay where a hidden span runs on
    past them: up to the farthest upright seen there (bays of the system length that fits that
    span best), then on to the hidden span's end in regular lengths."""
    lo = min(h[0] + p.hidden_margin for h in g.hidden)
    hi = max(h[1] - p.hidden_margin for h in g.hidden)
    first, last = run[0], run[-1]
    half = 0.5 * g.regular
    before = _end_lengths(first.s0 - min([*feet, first.s0]), first.s0 - lo, g, half)
    after = _end_lengths(max([*feet, last.s1]) - last.s1, hi - last.s1, g, half)
    return [*_extend(first, before, backwards=True)[::-1], *run, *_extend(last, after)]


def _end_lengths(to_upright: float, to_hidden: float, g: _Grid, half: float) -> list[float]:
    """The lengths of the bays placed past an end: the span to the farthest upright seen
    beyond it filled with bays of the length that fits best, then regular bays on to the end
    of the hidden span (where it runs on by at least ``half``)."""
    out: list[float] = []
    if to_hidden < half:
        return out
    if to_upright >= half:
        k, _ = g.fit(to_upright)
        out += [to_upright / k] * k
    rest = to_hidden - sum(out)
    if rest >= half:
        out += [g.regular] * round(rest / g.regular)
    return out


def _extend(sl: _Slot, lengths: Sequence[float], *, backwards: bool = False) -> list[_Slot]:
    """Bays of ``lengths`` placed one after another past ``sl`` (before it where
    ``backwards``), nearest first, their corners on its edges' lines; none has an upright but
    the corners it shares with ``sl``."""
    q = sl.corners
    span = max(sl.s1 - sl.s0, 1e-9)
    d_in, d_out = (q[1] - q[0]) / span, (q[2] - q[3]) / span
    sign = -1.0 if backwards else 1.0
    inner, outer = (q[0], q[3]) if backwards else (q[1], q[2])
    s_at = sl.s0 if backwards else sl.s1
    out = []
    for n, length in enumerate(lengths):
        i1, o1 = inner + sign * length * d_in, outer + sign * length * d_out
        s1 = s_at + sign * length
        near = (
            ["", ""]
            if n
            else (
                [sl.uprights[0], sl.uprights[3]] if backwards else [sl.uprights[1], sl.uprights[2]]
            )
        )
        if backwards:
            corners, ups, span_s = (
                np.stack([i1, inner, outer, o1]),
                ["", near[0], near[1], ""],
                (s1, s_at),
            )
        else:
            corners, ups, span_s = (
                np.stack([inner, i1, o1, outer]),
                [near[0], "", "", near[1]],
                (s_at, s1),
            )
        out.append(_Slot(span_s[0], span_s[1], corners, ups, None, True))
        inner, outer, s_at = i1, o1, s1
    return out


def _placed_columns(run: Sequence[_Slot]) -> list[float]:
    """The column places (s along the façade) where a placed bay has a corner with no
    upright."""
    cols: set[float] = set()
    for sl in run:
        if not sl.placed:
            continue
        if sl.uprights[0] == "" or sl.uprights[3] == "":
            cols.add(round(sl.s0, 4))
        if sl.uprights[1] == "" or sl.uprights[2] == "":
            cols.add(round(sl.s1, 4))
    return sorted(cols)


# ------------------------------------------------------------------------------ members
def _cut_members(
    comps: list[Component],
    cols: Sequence[float],
    a: FloatArray,
    origin: FloatArray,
    hidden: Sequence[tuple[float, float]],
    cloud: FloatArray | None,
    min_points: int,
    p: BayParams,
) -> list[Component]:
    """Ledgers and guardrails cut at the placed columns they cross; pieces kept where points
    show them (see the module notes)."""
    if not cols:
        return comps
    out: list[Component] = []
    for c in comps:
        if c.kind not in _CUT or not isinstance(c.shape, Tube):
            out.append(c)
            continue
        t = c.shape
        s_start, s_end = (float(v) for v in (t.axis[:, :2] - origin) @ a)
        lo, hi = min(s_start, s_end), max(s_start, s_end)
        inside = [x for x in cols if lo + p.hidden_margin < x < hi - p.hidden_margin]
        if not inside:
            out.append(c)
            continue
        cuts = [lo, *inside, hi]
        k = 0
        for c0, c1 in itertools.pairwise(cuts):
            f0, f1 = ((c0 - s_start) / (s_end - s_start), (c1 - s_start) / (s_end - s_start))
            f0, f1 = sorted((f0, f1))
            a3 = t.start + f0 * (t.end - t.start)
            b3 = t.start + f1 * (t.end - t.start)
            n = _points_along(cloud, a3, b3, p) if cloud is not None else None
            if n is None:
                if _covered(c0 + p.node_margin, c1 - p.node_margin, hidden) > 0.5:
                    continue
                n = round(c.n_points * (f1 - f0))
            elif n < min_points:
                continue
            k += 1
            out.append(
                replace(
                    c,
                    id=f"{c.id}.{k}",
                    shape=Tube(a3, b3, diameter=t.diameter, straightness=t.straightness),
                    n_points=n,
                    attrs={**c.attrs, "cut": True},
                )
            )
    return out


def _points_along(cloud: FloatArray, a3: FloatArray, b3: FloatArray, p: BayParams) -> int:
    """Points of ``cloud`` within ``piece_reach`` of the segment a3-b3, ``node_margin`` from
    either end left out."""
    d = b3 - a3
    length = float(np.linalg.norm(d))
    if length <= 2 * p.node_margin:
        return 0
    lo = np.minimum(a3, b3) - p.piece_reach
    hi = np.maximum(a3, b3) + p.piece_reach
    box = np.all((cloud >= lo) & (cloud <= hi), axis=1)
    pts = cloud[box]
    if len(pts) == 0:
        return 0
    u = d / length
    along = (pts - a3) @ u
    off = np.linalg.norm(pts - a3 - along[:, None] * u, axis=1)
    keep = (off <= p.piece_reach) & (along >= p.node_margin) & (along <= length - p.node_margin)
    return int(keep.sum())


# ------------------------------------------------------------------------------ uprights
def _corner_uprights(
    run: Sequence[_Slot],
    comps: list[Component],
    cloud: FloatArray | None,
    ground_z: float,
    p: BayParams,
) -> list[Component]:
    """Fill the placed bays' corners that have no upright: with an upright found there (its
    foot within ``BayParams.corner_reach``), else with one seen only in part (half behind a
    sheet's edge, too few points for the tube detector): points within ``corner_reach`` of the
    corner in plan over at least ``BayParams.upright_bins`` of the 0.25 m height bins from the
    ground to the tallest upright's top. Such an upright is a new ``upright`` component,
    ``attrs["partial"]`` True, from its points' lowest to their highest; ``run`` is updated in
    place."""
    ups = [c for c in comps if c.kind is ComponentKind.UPRIGHT and isinstance(c.shape, Tube)]
    feet = np.array([cast(Tube, c.shape).centre[:2] for c in ups]).reshape(-1, 2)
    top = max((float(cast(Tube, c.shape).axis[:, 2].max()) for c in ups), default=ground_z + 2)
    n_next = 1 + max((int(c.id[1:]) for c in ups if c.id[1:].isdigit()), default=0)
    made: dict[tuple[int, int], str] = {}
    out = list(comps)
    for sl in run:
        for k in range(4):
            if sl.uprights[k]:
                continue
            corner = sl.corners[k]
            if len(feet):
                d = np.linalg.norm(feet - corner, axis=1)
                j = int(np.argmin(d))
                if d[j] <= p.corner_reach:
                    sl.uprights[k] = ups[j].id
                    continue
            key = (round(corner[0] / p.corner_reach), round(corner[1] / p.corner_reach))
            if key in made:
                sl.uprights[k] = made[key]
                continue
            if cloud is None:
                continue
            found = _partial_upright(cloud, corner, ground_z, top, p)
            if found is None:
                continue
            lo, hi, n = found
            cid = f"U{n_next}"
            n_next += 1
            out.append(
                Component(
                    cid,
                    ComponentKind.UPRIGHT,
                    Tube(
                        np.array([corner[0], corner[1], lo]), np.array([corner[0], corner[1], hi])
                    ),
                    n_points=n,
                    confidence=0.5,
                    attrs={"side": "inner" if k in (0, 1) else "outer", "partial": True},
                )
            )
            made[key] = cid
            sl.uprights[k] = cid
    return out


def _partial_upright(
    cloud: FloatArray, corner: FloatArray, ground_z: float, top: float, p: BayParams
) -> tuple[float, float, int] | None:
    """(lowest z, highest z, count) of the points that show an upright at ``corner``, or None."""
    box = (np.abs(cloud[:, 0] - corner[0]) <= p.corner_reach) & (
        np.abs(cloud[:, 1] - corner[1]) <= p.corner_reach
    )
    pts = cloud[box]
    pts = pts[np.linalg.norm(pts[:, :2] - corner, axis=1) <= p.corner_reach]
    if len(pts) == 0 or top <= ground_z:
        return None
    edges = np.arange(ground_z, top + 0.25, 0.25)
    held = np.histogram(pts[:, 2], bins=edges)[0] >= 2
    if held.mean() < p.upright_bins:
        return None
    return float(pts[:, 2].min()), float(pts[:, 2].max()), len(pts)


# ------------------------------------------------------------------------------ bays
def _numbered(run: Sequence[_Slot], found: Sequence[Bay]) -> tuple[list[Bay], list[FloatArray]]:
    """The run's bays ``B1``, ``B2``, ... (corners on the ground of the bays found), with no
    lifts yet, and their plan corners."""
    z = float(np.mean([bay.corners[:, 2].mean() for bay in found]))
    bays, plans = [], []
    for n, sl in enumerate(run, start=1):
        if sl.source is not None:
            corners = np.asarray(sl.source.corners, dtype=np.float64)
            stair = sl.source.stair
        else:
            corners = np.column_stack([sl.corners, np.full(4, z)])
            stair = None
        bays.append(Bay(f"B{n}", corners, uprights=tuple(sl.uprights), stair=stair))
        plans.append(np.asarray(corners[:, :2], dtype=np.float64))
    return bays, plans


def _neighbour_lifts(bays: Sequence[Bay], placed: Sequence[bool]) -> tuple[Bay, ...]:
    """Placed bays without lifts get the lifts of the nearest bays found beside them (their
    levels, no platform)."""
    out = list(bays)
    seen = [j for j, bay in enumerate(bays) if not placed[j] and bay.lifts]
    for j, bay in enumerate(bays):
        if not placed[j] or not seen:
            continue
        near = sorted(seen, key=lambda i: abs(i - j))[:2]
        levels: dict[int, list[float]] = {}
        for i in near:
            for lf in bays[i].lifts:
                levels.setdefault(lf.lift, []).append(lf.z)
        have = {lf.lift for lf in bay.lifts}
        extra = [Lift(k, float(np.median(zs))) for k, zs in levels.items() if k not in have]
        if extra:
            lifts = sorted([*bay.lifts, *extra], key=lambda lf: lf.lift)
            out[j] = replace(bay, lifts=tuple(lifts))
    return tuple(out)


def _notes(
    bays: Sequence[Bay],
    run: Sequence[_Slot],
    placed: Sequence[str],
    sheets: Sequence[Component],
    regular: float,
) -> tuple[str, ...]:
    """One note for the placed bays: which, where from and why not judged."""
    if not placed:
        return ()
    n_hidden = sum(1 for bay in bays if bay.id in placed for u in bay.uprights if u == "")
    behind = ", ".join(c.id for c in sheets if c.kind is ComponentKind.SHEETING)
    why = f" behind sheeting {behind}" if behind else ""
    del run
    return (
        f"bays {', '.join(placed)}: {n_hidden} upright place(s) not seen{why}; the bays were "
        f"placed from the bays and members seen beside them (regular bay length {regular:.2f} m) "
        "and are not observed: their size and members were not checked there; inspect them "
        "in person or rescan from where the sheeting does not hide them",
    )
