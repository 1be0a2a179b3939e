"""Deviations of a matched pair, measured against the anchored design, and their verdict.

``position``, ``length``, ``orientation_deg``, ``width`` / ``height`` and ``steps`` of the
as-built component against its design (see step 3 of :mod:`scaffscan.compliance._check`),
each against its tolerance: ``present`` or ``deviates``; a member seen only in part is
``not_observed``. Spare as-built pieces of a designed component are given to it first
(:func:`assign_parts`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from scaffscan.compliance._anchor import at_height, foot
from scaffscan.compliance._extent import board_extent, tube_span
from scaffscan.compliance._params import EvidenceParams
from scaffscan.compliance._scan import Scan
from scaffscan.compliance._sight import see_through
from scaffscan.compliance._types import ComplianceItem, ComplianceTolerances, Verdict
from scaffscan.geometry import Line
from scaffscan.model import Board, Component, ComponentKind, ScaffoldModel, Stair, Tube
from scaffscan.typing import BoolArray, FloatArray

__all__ = ["assign_parts", "matched_item"]

_HORIZONTAL = {ComponentKind.LEDGER, ComponentKind.TRANSOM, ComponentKind.GUARDRAIL}
"""Kinds of one family: a spare tube of any of them can be a piece of a designed one."""

_Measured = tuple[dict[str, float], dict[str, float], FloatArray, BoolArray, float]


def _angle(u: FloatArray, v: FloatArray) -> float:
    """Angle between two axes (3,), degrees in [0, 90] (the sign of either does not count)."""
    c = abs(float(u @ v)) / max(float(np.linalg.norm(u) * np.linalg.norm(v)), 1e-12)
    return float(np.degrees(np.arccos(min(1.0, c))))


def _line_distance(q: FloatArray, a: FloatArray, b: FloatArray) -> float:
    """Distance of point ``q`` (3,) from the infinite line through ``a`` and ``b``, metres."""
    u = (b - a) / max(float(np.linalg.norm(b - a)), 1e-12)
    return float(Line(point=a, direction=u, rms=0.0).distance(q[None])[0])


def assign_parts(
    expected: ScaffoldModel,
    as_built: ScaffoldModel,
    parts: dict[str, list[str]],
    unmatched: Sequence[str],
    tol: ComplianceTolerances,
    p: EvidenceParams,
) -> list[str]:
    """Give each unmatched as-built piece of a designed component to it (in place in ``parts``:
    designed id -> as-built ids, the matched one first); return the pieces left (extras).

    A tube detected in pieces (a shadow, a coupler) or a deck detected as two boards is one
    designed component: a spare tube lying along a designed one of the same family (within
    ``tube_angle_deg`` and ``part_offset`` of its axis, at least ``part_inside`` of it within
    its length), or a spare board of the same kind with its centre inside a designed board's
    rectangle (within ``part_board_offset`` of its plane), is a part of it.
    """
    spare: list[str] = []
    for bid in unmatched:
        piece = as_built[bid]
        best: tuple[float, str] | None = None
        for c in expected:
            fit = _part_fit(piece, c, tol, p)
            if fit is not None and (best is None or fit < best[0]):
                best = (fit, c.id)
        if best is None:
            spare.append(bid)
        else:
            parts.setdefault(best[1], []).append(bid)
    return spare


def _part_fit(
    piece: Component, c: Component, tol: ComplianceTolerances, p: EvidenceParams
) -> float | None:
    """How far (m) ``piece`` lies from designed ``c`` where it can be a part of it, else None."""
    s, d = piece.shape, c.shape
    same = piece.kind is c.kind or {piece.kind, c.kind} <= _HORIZONTAL
    if not same:
        return None
    if isinstance(s, Tube) and isinstance(d, Tube):
        if _angle(s.end - s.start, d.end - d.start) > tol.tube_angle_deg:
            return None
        off = max(_line_distance(q, d.start, d.end) for q in (s.start, s.end))
        if off > p.part_offset:
            return None
        t = np.sort([(q - d.start) @ d.direction for q in (s.start, s.end)])
        inside = max(0.0, min(t[1], d.length) - max(t[0], 0.0))
        return off if inside >= p.part_inside * max(t[1] - t[0], 1e-9) else None
    if isinstance(s, Board) and isinstance(d, Board):
        if _angle(s.normal, d.normal) > tol.board_angle_deg:
            return None
        o, e1, e2 = d.corners[0], d.corners[1] - d.corners[0], d.corners[3] - d.corners[0]
        q = s.centre - o
        u, v = (q @ e1) / (e1 @ e1), (q @ e2) / (e2 @ e2)
        dist = abs(float(q @ d.normal))
        if 0 <= u <= 1 and 0 <= v <= 1 and dist <= p.part_board_offset:
            return dist
    return None


def matched_item(
    comp: Component,
    anchored: Component,
    built: Sequence[Component],
    scan: Scan,
    inward: Sequence[FloatArray],
    tol: ComplianceTolerances,
    p: EvidenceParams,
) -> ComplianceItem:
    """The verdict on a designed component matched with ``built`` (the matched as-built
    component first, then any further pieces of it)."""
    dev, lim, short, short_seen, ref = _measure(comp, anchored, built, scan, tol, p)
    exceeded = tuple(k for k, v in dev.items() if abs(v) > lim[k] + 1e-9)
    ids = ", ".join(c.id for c in built)
    name = f"{comp.kind.value} {comp.id}"
    evidence: dict[str, float] = {}
    shorter = [k for k in exceeded if k in ("length", "width", "height") and dev[k] < 0]
    if shorter and len(short):
        evidence, why = _rest_of_place(short, short_seen, ref, scan, inward, tol, p)
        if why:
            what = " and ".join(shorter)
            return ComplianceItem(
                design_id=comp.id,
                kind=comp.kind,
                status=Verdict.NOT_OBSERVED,
                location=comp.centre,
                as_built=built[0].id,
                deviation=dev,
                tolerance=lim,
                evidence=evidence,
                bay=comp.bay,
                lift=comp.lift,
                message=(
                    f"{name} seen only in part as {ids} ({what} {_fmt('length', dev[shorter[0]])}"
                    f"); not judged: {why}"
                ),
            )
    status = Verdict.DEVIATES if exceeded else Verdict.PRESENT
    if exceeded:
        parts = ", ".join(f"{k} {_fmt(k, dev[k])} (tolerance {_fmt(k, lim[k])})" for k in exceeded)
        msg = f"{name} deviates: {parts}"
    else:
        msg = f"{name} present as {ids}"
    return ComplianceItem(
        design_id=comp.id,
        kind=comp.kind,
        status=status,
        location=comp.centre,
        as_built=built[0].id,
        deviation=dev,
        tolerance=lim,
        exceeded=exceeded,
        evidence=evidence,
        bay=comp.bay,
        lift=comp.lift,
        message=msg,
    )


def _measure(
    comp: Component,
    anchored: Component,
    built: Sequence[Component],
    scan: Scan,
    tol: ComplianceTolerances,
    p: EvidenceParams,
) -> _Measured:
    """The deviations of ``built`` from the design and their tolerances (by name), the
    designed pieces beyond what the as-built shows (k, 3) with whether each holds points
    (k,), and how well the part seen was seen (see :mod:`scaffscan.compliance._extent`)."""
    d, a, b = comp.shape, anchored.shape, built[0].shape
    if isinstance(d, Tube) and isinstance(b, Tube) and isinstance(a, Tube):
        return _tube_deviation(comp, d, a, b, built, scan, tol, p)
    if isinstance(d, Board) and isinstance(b, Board) and isinstance(a, Board):
        boards = [c.shape for c in built if isinstance(c.shape, Board)]
        centre, length, width, short, short_seen, ref = board_extent(a, boards, scan, tol, p)
        size = "height" if comp.kind is ComponentKind.TOE_BOARD else "width"
        return (
            {
                "position": float(np.linalg.norm(centre - a.centre)),
                "length": length - d.length,
                size: width - d.width,
                "orientation_deg": _angle(b.normal, d.normal),
            },
            {
                "position": tol.position,
                "length": tol.length,
                size: tol.board_size,
                "orientation_deg": tol.orientation_deg,
            },
            short,
            short_seen,
            ref,
        )
    dev: dict[str, float] = {}
    lim: dict[str, float] = {}
    if isinstance(d, Stair) and isinstance(b, Stair) and isinstance(a, Stair):
        dev["position"] = float(np.linalg.norm(b.centre - a.centre))
        dev["steps"] = float(b.n_steps - d.n_steps)
        lim = {"position": tol.stair_position, "steps": float(tol.steps)}
    return dev, lim, np.zeros((0, 3)), np.zeros(0, dtype=bool), 0.0


def _tube_deviation(
    comp: Component,
    d: Tube,
    a: Tube,
    b: Tube,
    built: Sequence[Component],
    scan: Scan,
    tol: ComplianceTolerances,
    p: EvidenceParams,
) -> _Measured:
    """As :func:`_measure`, for a tube: designed ``d``, anchored ``a``, matched as-built ``b``.
    An upright's position is its plan distance at the designed foot, unanchored."""
    dev: dict[str, float] = {}
    vertical = _angle(d.end - d.start, np.array([0.0, 0.0, 1.0])) <= p.vertical_deg
    foot_b = at_height(b, float(foot(d)[2]), p) if vertical else None
    if comp.kind is ComponentKind.UPRIGHT and foot_b is not None:
        dev["position"] = float(np.linalg.norm(foot_b - foot(d)[:2]))
    else:
        dev["position"] = _line_distance((a.start + a.end) / 2, b.start, b.end)
    upright = comp.kind is ComponentKind.UPRIGHT
    tubes = [c.shape for c in built if isinstance(c.shape, Tube)]
    length, short, short_seen, ref = tube_span(a, tubes, scan, tol, p, upright=upright)
    dev["length"] = length - d.length
    dev["orientation_deg"] = _angle(b.end - b.start, d.end - d.start)
    diagonal = comp.kind in (ComponentKind.BRACE, ComponentKind.RAKER)
    lim = {
        "position": tol.position,
        "length": tol.diagonal_length if diagonal else tol.length,
        "orientation_deg": tol.orientation_deg,
    }
    return dev, lim, short, short_seen, ref


def _rest_of_place(
    short: FloatArray,
    short_seen: BoolArray,
    ref: float,
    scan: Scan,
    inward: Sequence[FloatArray],
    tol: ComplianceTolerances,
    p: EvidenceParams,
) -> tuple[dict[str, float], str]:
    """The evidence on the rest of a designed place beyond a member built short, and why it
    cannot be called empty ("" where it can). "Built short" claims it empty: the evidence
    ``missing`` needs (no points there, the scan saw through it, and saw the part that is
    there well)."""
    cover = float(short_seen.mean())
    through = float(see_through(scan, short, inward, p).mean())
    evidence = {"short_coverage": cover, "short_see_through": through, "seen_part": ref}
    if cover > tol.max_place_coverage:
        why = f"{cover:.0%} of the rest of its place holds points"
    elif through < tol.min_see_through:
        why = f"the scan saw through only {through:.0%} of the rest of its place"
    elif ref < tol.min_surround_coverage:
        why = f"points cover only {ref:.0%} of the part seen, too few to call the rest empty"
    else:
        why = ""
    return evidence, why


def _fmt(key: str, v: float) -> str:
    """A deviation or tolerance as the message writes it: metres, degrees or steps."""
    if key == "steps":
        return f"{round(v):+d}"
    if key.endswith("_deg"):
        return f"{v:.1f}°"
    return f"{v:+.3f} m" if key == "length" else f"{v:.3f} m"
