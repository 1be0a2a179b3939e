"""Compare two inspections of one scaffold: align the old as-built model onto the new one, pair
their components, and judge what is absent with the new report's evidence.

Steps
-----
1. **Align.** The old model plays the design's part in :func:`scaffscan.register.align_design`
   (the upright pair search, then ICP on the members; no mirror image: it is the same scaffold).
   Everything is then located in the new scan's frame.
2. **Pair, in place.** Within each family (tubes of any kind, boards of one kind, stairs),
   an optimal one-to-one assignment pairs components that lie within
   ``ChangeParams.move_tolerance`` of each other and whose axes agree within ``angle_deg``. A
   tube's shift is its axis' distance across the axis where the two cover the same stretch
   (at least ``min_overlap`` of the shorter): a scan's tube ends where its points end, so a
   slide along its own axis is not told. A board's shift is its centre's where the two are of
   one size, its height's where one was seen in part. A pair of another kind (role) or
   diameter is ``changed``; of another length or width too, but only between models that know
   their ends (truth, design), never between two as-built models.
3. **Pair, moved.** The components left over are paired again, same kind, shifted by less than
   ``max_move``: each pair is ``moved``.
4. **Judge the rest.** A new component left over is ``added`` (the new scan's points show it;
   the same evidence read in the old report says whether its place was seen empty before).
   An old one left over is ``removed`` only with evidence that the new scan saw its place, in
   this order: ``not_observed`` where the new report says the bay (or its lift) was not
   observed; ``removed`` where the new report's rules call a component of its kind missing
   there (``missing_guardrail``, ``missing_toe_board``, ``missing_platform``,
   ``missing_brace``: the rules weigh each side's coverage); ``not_observed`` where the frame
   around the lift (``Lift.coverage["frame"]``) was seen less than ``min_coverage``; else by
   its surroundings: ``removed`` where at least ``min_surround`` of the old components within
   ``surround_radius`` (and ``min_neighbours`` of them) were found again, ``not_observed``
   otherwise. The scan clouds are not needed: both reports carry what is read.
5. **Findings.** Findings of the same rule and defect within ``finding_distance`` (in the new
   frame) are one finding still ``open``; the others are ``new`` or ``gone``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
from scipy.optimize import linear_sum_assignment

from scaffscan.changes._params import ChangeParams
from scaffscan.changes._points import (
    ModelPieces,
    ScanPoints,
    find_moved,
    point_evidence,
    refit_tube,
)
from scaffscan.changes._types import Change, Changes, FindingChange
from scaffscan.errors import InvalidInputError
from scaffscan.geometry import RigidTransform
from scaffscan.model import (
    TUBE_KINDS,
    Board,
    Component,
    ComponentKind,
    Finding,
    ModelSource,
    Report,
    ScaffoldModel,
    Stair,
    Tube,
)
from scaffscan.register import AlignmentFailure, align_design
from scaffscan.typing import FloatArray

__all__ = ["compare_reports"]

_MISSING = {
    "guardrail": "missing_guardrail",
    "toe_board": "missing_toe_board",
    "platform": "missing_platform",
    "brace": "missing_brace",
}
"""The defect a rule pack raises where a component of each kind is missing: the new report's
own verdict, made with the side-by-side evidence of the scan (see :mod:`scaffscan.rules`)."""


_BIG = 1e9
"""The cost of a pair outside the tolerances (never made)."""

_LIFT_MARGIN = 0.1
"""A place this far below a deck still belongs to that deck's lift, metres."""

_IN_BAY = 0.05
"""A place this far outside a bay's plan rectangle is still in it, metres (a rail on its edge)."""


def _family(c: Component) -> str:
    return "tube" if c.kind in TUBE_KINDS else str(c.kind)


def _axis(c: Component) -> FloatArray | None:
    s = c.shape
    if isinstance(s, Tube):
        return s.direction
    if isinstance(s, Board) and s.length > 1.5 * s.width:
        k = np.asarray(s.corners)
        sides = [k[1] - k[0], k[3] - k[0]]
        d = max(sides, key=lambda v: float(np.linalg.norm(v)))
        return np.asarray(d / np.linalg.norm(d))
    return None


def _angle_deg(a: Component, b: Component) -> float:
    u, v = _axis(a), _axis(b)
    if u is None or v is None:
        return 0.0
    return float(np.degrees(np.arccos(np.clip(abs(float(u @ v)), 0.0, 1.0))))


def _length(c: Component) -> float | None:
    s = c.shape
    return float(s.length) if isinstance(s, Tube | Board) else None


def _size_change(
    old: Component, new: Component, p: ChangeParams, *, lengths: bool
) -> dict[str, float | str]:
    """What changed in place: kind, a tube's diameter and, where ``lengths`` (both models know
    their components' ends), length (and a board's width)."""
    out: dict[str, float | str] = {}
    if old.kind != new.kind:
        out["old_kind"] = str(old.kind)
    so, sn = old.shape, new.shape
    lo, ln = _length(old), _length(new)
    if lengths and lo is not None and ln is not None and abs(ln - lo) >= p.length_tolerance:
        out["length"] = ln - lo
    if (
        lengths
        and isinstance(so, Board)
        and isinstance(sn, Board)
        and abs(sn.width - so.width) >= p.length_tolerance
    ):
        out["width"] = sn.width - so.width
    if (
        isinstance(so, Tube)
        and isinstance(sn, Tube)
        and abs(sn.diameter - so.diameter) >= p.diameter_tolerance
    ):
        out["diameter"] = sn.diameter - so.diameter
    return out


def _tube_shift(a: Tube, b: Tube, p: ChangeParams) -> float:
    """How far ``b``'s axis lies from ``a``'s, perpendicular to ``a``, at the middle of the
    stretch both cover (metres); ``inf`` where they cover less than ``min_overlap`` of the
    shorter. A scan's tube ends where its points end, so a shift along the axis is not told."""
    u = a.direction
    la = float(a.length)
    tb = sorted((float((b.start - a.start) @ u), float((b.end - a.start) @ u)))
    overlap = min(la, tb[1]) - max(0.0, tb[0])
    if overlap < p.min_overlap * min(la, float(b.length)):
        return float("inf")
    q = a.start + u * (max(0.0, tb[0]) + overlap / 2)
    v = b.direction
    w = q - b.start
    return float(np.linalg.norm(w - (w @ v) * v))


def _inside(x: FloatArray, b: Board | Stair) -> bool:
    """Whether ``x`` (3,) projects onto the board's (or flight's) rectangle, along its normal."""
    k = b.corners
    o, u, v = k[0], k[1] - k[0], k[3] - k[0]
    s = float((x - o) @ u) / max(float(u @ u), 1e-12)
    t = float((x - o) @ v) / max(float(v @ v), 1e-12)
    return 0.0 <= s <= 1.0 and 0.0 <= t <= 1.0


def _normal(b: Board) -> FloatArray:
    k = b.corners
    n = np.cross(k[1] - k[0], k[3] - k[0])
    return np.asarray(n / max(float(np.linalg.norm(n)), 1e-12))


def _board_shift(a: Board, b: Board, p: ChangeParams, *, along: FloatArray | None = None) -> float:
    """The centres' distance where the two boards are about one size (less its part along
    ``along``, where given, for two that cover the same stretch of it, at least
    ``min_overlap`` of the shorter: a toe-board ends where its points end, its ends hidden by
    the uprights, so a slide along its length is not told); else (one seen in part) their
    distance across their plane (a deck's height, a toe-board's offset) where either's centre
    lies on the other, else ``inf``."""
    same_size = (
        abs(a.length - b.length) < p.length_tolerance
        and abs(a.width - b.width) < p.length_tolerance
    )
    if same_size:
        d = a.centre - b.centre
        if along is None:
            return float(np.linalg.norm(d))
        ta, tb = np.asarray(a.corners) @ along, np.asarray(b.corners) @ along
        overlap = min(ta.max(), tb.max()) - max(ta.min(), tb.min())
        if overlap < p.min_overlap * min(np.ptp(ta), np.ptp(tb)):
            return float("inf")  # not the same stretch: a neighbour in line with it
        return float(np.linalg.norm(d - (d @ along) * along))
    if _inside(a.centre, b) or _inside(b.centre, a):
        return abs(float((a.centre - b.centre) @ _normal(b)))
    return float("inf")


def _shift(a: Component, b: Component, p: ChangeParams) -> float:
    """How far ``b`` lies from ``a`` (metres; ``inf``: not one component)."""
    if _angle_deg(a, b) > p.angle_deg:
        return float("inf")
    sa, sb = a.shape, b.shape
    if isinstance(sa, Tube) and isinstance(sb, Tube):
        return _tube_shift(sa, sb, p)
    if isinstance(sa, Board) and isinstance(sb, Board):
        along = _axis(a) if a.kind == ComponentKind.TOE_BOARD else None
        return _board_shift(sa, sb, p, along=along)
    if isinstance(sa, Stair) and isinstance(sb, Stair):
        return _stair_shift(sa, sb)
    return float(np.linalg.norm(a.centre - b.centre))


def _stair_shift(a: Stair, b: Stair) -> float:
    """A flight's plan offset across its walking direction where either's centre lies on the
    other's footprint (a flight seen in part ends where its points end), else the centres'
    distance."""
    d = a.centre - b.centre
    if _inside(a.centre, b) or _inside(b.centre, a):
        w = a.direction[:2] / max(float(np.linalg.norm(a.direction[:2])), 1e-12)
        return abs(float(d[0] * w[1] - d[1] * w[0]))
    return float(np.linalg.norm(d))


def _assign(
    old: Sequence[Component],
    new: Sequence[Component],
    cost: Callable[[Component, Component], float],
) -> list[tuple[int, int]]:
    """The optimal one-to-one pairs (old index, new index) of finite cost, most pairs first."""
    if not old or not new:
        return []
    c = np.array([[cost(a, b) for b in new] for a in old], dtype=np.float64)
    c = np.where(np.isfinite(c), c, _BIG)
    rows, cols = linear_sum_assignment(c)
    return [(int(i), int(j)) for i, j in zip(rows, cols, strict=True) if c[i, j] < _BIG]


def _in_place(p: ChangeParams) -> Callable[[Component, Component], float]:
    def cost(a: Component, b: Component) -> float:
        d = _shift(a, b, p)
        return d if d < p.move_tolerance else float("inf")

    return cost


def _moved(p: ChangeParams) -> Callable[[Component, Component], float]:
    def cost(a: Component, b: Component) -> float:
        if a.kind != b.kind:
            return float("inf")
        d = _shift(a, b, p)
        return d if d < p.max_move else float("inf")

    return cost


def _place(model: ScaffoldModel, xyz: FloatArray) -> tuple[str | None, int | None]:
    """The bay of ``model`` whose plan rectangle holds ``xyz`` (3,), and its lift there."""
    for b in model.bays:
        k = b.corners[:, :2]
        o, u, v = k[0], k[1] - k[0], k[3] - k[0]
        s = float((xyz[:2] - o) @ u) / float(u @ u)
        t = float((xyz[:2] - o) @ v) / float(v @ v)
        mu, mv = _IN_BAY / np.sqrt(float(u @ u)), _IN_BAY / np.sqrt(float(v @ v))
        if -mu <= s <= 1 + mu and -mv <= t <= 1 + mv:
            below = [lf for lf in b.lifts if lf.z <= xyz[2] + _LIFT_MARGIN]
            return b.id, (max(below, key=lambda lf: lf.z).lift if below else None)
    return None, None


def _not_observed_finding(findings: Sequence[Finding], bay: str, lift: int | None) -> bool:
    for f in findings:
        if f.defect != "not_observed":
            continue
        if (f.bay == bay or bay in f.bays) and (f.lift is None or lift is None or f.lift == lift):
            return True
    return False


def _evidence(
    c: Component,
    new: Report,
    old_centres: FloatArray,
    old_found: np.ndarray,
    k: int,
    p: ChangeParams,
    *,
    frame: RigidTransform | None = None,
) -> tuple[str, dict[str, float | str]]:
    """``removed`` or ``not_observed`` for the old component ``c`` (k-th, in the new frame):
    whether ``new`` saw its place. ``frame`` takes ``c`` into ``new``'s frame where it is not
    (to ask the same of the old report about a new component)."""
    x = c.centre if frame is None else frame.apply(c.centre[None])[0]
    bay, lift = _place(new.model, x)
    if bay is not None and _not_observed_finding(new.findings, bay, lift):
        return "not_observed", {"evidence": "bay_not_observed"}
    missing = _MISSING.get(str(c.kind))
    if bay is not None and missing is not None:
        for f in new.findings:
            if f.defect == missing and (f.bay == bay or bay in f.bays) and f.lift in (None, lift):
                return "removed", {"evidence": f"finding_{f.rule}"}
    if bay is not None and lift is not None:
        lf = next(lf for lf in new.model.bay(bay).lifts if lf.lift == lift)
        if "frame" in lf.coverage and float(lf.coverage["frame"]) < p.min_coverage:
            return "not_observed", {"evidence": "coverage_frame", "coverage": lf.coverage["frame"]}
    dist = np.linalg.norm(old_centres - c.centre, axis=1)
    near = (dist <= p.surround_radius) & (np.arange(len(old_centres)) != k)
    n = int(near.sum())
    share = float(old_found[near].mean()) if n else 0.0
    seen = n >= p.min_neighbours and share >= p.min_surround
    return ("removed" if seen else "not_observed"), {"evidence": "surroundings", "found": share}


def _ground(model: ScaffoldModel) -> float:
    zs = [
        float(min(c.shape.start[2], c.shape.end[2]))
        if isinstance(c.shape, Tube)
        else float(c.shape.corners[:, 2].min())
        for c in model.components
    ]
    return min(zs) if zs else 0.0


def _finding_changes(
    old: Sequence[Finding],
    new: Sequence[Finding],
    T: RigidTransform,
    new_model: ScaffoldModel,
    p: ChangeParams,
) -> list[FindingChange]:
    old_loc = [T.apply(np.asarray(f.location, dtype=np.float64)[None])[0] for f in old]
    new_loc = [np.asarray(f.location, dtype=np.float64) for f in new]
    c = np.full((len(old), len(new)), _BIG)
    for i, a in enumerate(old):
        for j, b in enumerate(new):
            d = float(np.linalg.norm(old_loc[i] - new_loc[j]))
            if a.rule == b.rule and a.defect == b.defect and d <= p.finding_distance:
                c[i, j] = d
    pairs: dict[int, int] = {}
    if len(old) and len(new):
        rows, cols = linear_sum_assignment(c)
        pairs = {int(i): int(j) for i, j in zip(rows, cols, strict=True) if c[i, j] < _BIG}
    back = {j: i for i, j in pairs.items()}
    out: list[FindingChange] = []

    def one(change: str, f: Finding, loc: FloatArray, i: int | None, j: int | None) -> None:
        bay, lift = _place(new_model, loc)
        out.append(
            FindingChange(
                change=change,
                rule=f.rule,
                defect=f.defect,
                severity=str(f.severity),
                location=loc,
                bay=bay if bay is not None else f.bay,
                lift=lift if bay is not None else f.lift,
                old_index=i,
                new_index=j,
                message=f.message,
                measured=f.measured,
                limit=f.limit,
            )
        )

    for j, f in enumerate(new):
        one("open" if j in back else "new", f, new_loc[j], back.get(j), j)
    for i, f in enumerate(old):
        if i not in pairs:
            one("gone", f, old_loc[i], i, None)
    return out


def _up(report: Report) -> FloatArray:
    """The vertical in the report's frame: the levelled frame's z carried into it."""
    frame = report.extra.get("frame", {}) if isinstance(report.extra, Mapping) else {}
    m = frame.get("local_to_input") if isinstance(frame, Mapping) else None
    if m is None:
        return np.array([0.0, 0.0, 1.0])
    r = np.asarray(m, dtype=np.float64)[:3, :3]
    up = r @ np.array([0.0, 0.0, 1.0])
    return np.asarray(up / np.linalg.norm(up))


def _change(
    model: ScaffoldModel,
    change: str,
    c: Component,
    o: Component | None,
    n: Component | None,
    dev: Mapping[str, Any],
) -> Change:
    bay, lift = _place(model, c.centre)
    return Change(
        change=change,
        kind=str(c.kind),
        old_id=None if o is None else o.id,
        new_id=None if n is None else n.id,
        location=np.asarray(c.centre),
        bay=bay,
        lift=lift,
        deviation=dev,
    )


class _Judge:
    """The verdict on a component one model lacks, from the other scan's points where they
    are at hand, else from the reports (see the module doc, step 4); it counts the components
    whose place the other scan's points show (``n_confirmed``) and the new ones its own points
    do not (``n_unsupported``)."""

    def __init__(
        self,
        old: Report,
        new: Report,
        T: RigidTransform,
        oc: Sequence[Component],
        p: ChangeParams,
        *,
        old_scan: ScanPoints | None,
        new_scan: ScanPoints | None,
    ) -> None:
        self.old, self.new, self.T, self.back, self.oc, self.p = old, new, T, T.inverse(), oc, p
        self.old_scan, self.new_scan = old_scan, new_scan
        self.up_old, self.up_new = _up(old), _up(new)
        step = p.piece / 2
        self.old_pieces = None if old_scan is None else ModelPieces(old.model.components, step)
        self.new_pieces = None if new_scan is None else ModelPieces(new.model.components, step)
        self._old_here: ModelPieces | None = None  # the old model in the new frame
        self.old_centres = np.array([c.centre for c in oc]).reshape(-1, 3)
        self.new_centres = np.array([c.centre for c in new.model.components]).reshape(-1, 3)
        self.n_confirmed = self.n_unsupported = 0

    def measured_shift(self, i: int, a: Component, b: Component) -> float | None:
        """A moved tube's shift measured on the points: its axis refitted in each scan (the
        old one's carried into the new frame), ``None`` where a scan or a fit is missing."""
        if self.old_scan is None or self.new_scan is None:
            return None
        if self.old_pieces is None or self.new_pieces is None:
            return None
        sa, sb = self.old.model.components[i].shape, b.shape
        if not isinstance(sa, Tube) or not isinstance(sb, Tube):
            return None
        fa = refit_tube(self.old_scan, sa, self.old_pieces, self.p, skip=a.id)
        fb = refit_tube(self.new_scan, sb, self.new_pieces, self.p, skip=b.id)
        if fa is None or fb is None:
            return None
        d = _tube_shift(fa.transformed(self.T), fb, self.p)
        return d if np.isfinite(d) else None

    def new_only(self, j: int, b: Component, new_found: np.ndarray) -> tuple[str, Any] | None:
        """``added``, ``not_observed`` or ``None`` (no change) for the new ``b`` (j-th)."""
        p, here = self.p, {}
        if self.new_scan is not None and self.new_pieces is not None:
            own = point_evidence(self.new_scan, b, self.new_pieces, p, up=self.up_new, skip=b.id)
            here = {f"new_{k}": v for k, v in own.to_dict().items()}
            if own.verdict == "absent":  # the new scan saw its place empty: no component
                self.n_unsupported += 1
                return None
            if own.verdict != "present" and own.shown <= p.max_shown:  # never "added" unshown
                return "not_observed", {"basis": self.new_scan.basis, **here}
        if self.old_scan is not None and self.old_pieces is not None:
            e = point_evidence(
                self.old_scan, b.transformed(self.back), self.old_pieces, p, up=self.up_old
            )
            if e.verdict == "present":  # there before too: the old detector missed it
                self.n_confirmed += 1
                return None
            why = {"basis": self.old_scan.basis, **e.to_dict(), **here}
            if e.verdict == "absent":
                return "added", {**why, "before": "absent"}
            if e.why != "no_stations":
                return "not_observed", why
        # was its place seen before? (the same evidence, read in the old report)
        seen, model = _evidence(b, self.old, self.new_centres, new_found, j, p, frame=self.back)
        before = "absent" if seen == "removed" else "unseen"
        dev = {"basis": "model", **model, **here, "before": before}
        if self.old_scan is None and self.new_scan is None:
            return "added", dev
        return ("added" if seen == "removed" else "not_observed"), dev

    def old_only(
        self, i: int, a: Component, found: np.ndarray
    ) -> tuple[str, Component, Any] | None:
        """``removed``, ``moved`` (found shifted in the new points), ``not_observed`` or
        ``None`` (no change) for the old ``a`` (i-th, in the new frame), and where it is."""
        p, scan, pieces = self.p, self.new_scan, self.new_pieces
        if scan is None or pieces is None:
            verdict, why = _evidence(a, self.new, self.old_centres, found, i, p)
            return verdict, a, {"basis": "model", **why}
        e = point_evidence(scan, a, pieces, p, up=self.up_new)
        if e.verdict == "present":  # still there: the new detector missed it
            self.n_confirmed += 1
            return None
        if e.shown <= p.max_shown:  # gone from its place: moved? its points show where
            self._old_here = self._old_here or ModelPieces(self.oc, p.piece / 2)
            shifted = find_moved(scan, a, pieces, self._old_here, p)
            if shifted is not None:
                offset, there = shifted
                dev = {
                    "distance": float(np.linalg.norm(offset)),
                    "angle_deg": 0.0,
                    "basis": scan.basis,
                    "found_in": "points",
                    **{f"there_{k}": v for k, v in there.to_dict().items()},
                    **e.to_dict(),
                }
                return "moved", a.transformed(RigidTransform(translation=offset)), dev
        if e.verdict == "absent":
            return "removed", a, {"basis": scan.basis, **e.to_dict()}
        if e.why != "no_stations":
            return "not_observed", a, {"basis": scan.basis, **e.to_dict()}
        verdict, why = _evidence(a, self.new, self.old_centres, found, i, p)
        return verdict, a, {"basis": "model", **why, **e.to_dict()}


def compare_reports(
    old: Report,
    new: Report,
    *,
    params: ChangeParams | None = None,
    old_scan: ScanPoints | None = None,
    new_scan: ScanPoints | None = None,
) -> Changes | AlignmentFailure:
    """What changed on a scaffold between two inspections (see the module doc for the steps).

    Parameters
    ----------
    old, new : Report
        The earlier and the later inspection (each in its own scan's frame, levelled, metres).
    params : ChangeParams, optional
        The tolerances; default ``ChangeParams()``.
    old_scan, new_scan : ScanPoints, optional
        Each report's scan, in its report's frame (see
        :mod:`scaffscan.changes._points`): a component one model lacks is looked for in the
        other scan's points first. Shown there, it is no change (its detector missed it);
        ``removed`` (``added``) only where the new (old) scan saw its place empty, and
        ``added`` only where the new scan's points show it; ``not_observed`` where the points
        neither show nor rule it out. Where a scan is not given, or its stations are not known
        and its points do not rule the place out, the reports' own evidence decides (each
        such entry says ``"basis": "model"``).

    Returns
    -------
    Changes or AlignmentFailure
        Every change located in the new scan's frame; a falsy ``AlignmentFailure`` where the
        two models cannot be aligned (too few uprights, no overlap).

    Examples
    --------
    >>> from scaffscan.synth import generate_scaffold
    >>> m = generate_scaffold(n_bays=3, n_lifts=2, stair=False)
    >>> T = RigidTransform.from_yaw_deg(20, translation=[3.0, 1.0, 0.0])
    >>> ch = compare_reports(Report(m), Report(m.transformed(T)))
    >>> ch.counts()["removed"], ch.n_unchanged == len(m)
    (0, True)
    """
    if params is None:
        params = ChangeParams()
    elif not isinstance(params, ChangeParams):
        raise InvalidInputError(f"params must be a ChangeParams; got {type(params).__name__}")
    p = params
    aligned = align_design(
        old.model,
        new.model,
        ground_z=_ground(new.model),
        inlier_distance=p.inlier_distance,
        min_fraction=p.min_fraction,
        allow_mirror=False,
    )
    if isinstance(aligned, AlignmentFailure):
        return aligned
    T = aligned.transform
    old_m = old.model.transformed(T)
    oc, nc = old_m.components, new.model.components
    old_pair: dict[int, tuple[int, bool]] = {}  # old index -> (new index, moved)
    families = sorted({_family(c) for c in (*oc, *nc)})
    for moved, cost in ((False, _in_place(p)), (True, _moved(p))):
        taken = {j for j, _ in old_pair.values()}
        for fam in families:
            oi = [i for i, c in enumerate(oc) if _family(c) == fam and i not in old_pair]
            ni = [j for j, c in enumerate(nc) if _family(c) == fam and j not in taken]
            for ka, kb in _assign([oc[i] for i in oi], [nc[j] for j in ni], cost):
                old_pair[oi[ka]] = (ni[kb], moved)
    lengths = ModelSource.AS_BUILT not in (old.model.source, new.model.source)
    found = np.array([i in old_pair for i in range(len(oc))], dtype=bool)
    taken = {j for j, _ in old_pair.values()}
    judge = _Judge(old, new, T, oc, p, old_scan=old_scan, new_scan=new_scan)
    changes: list[Change] = []
    n_unchanged = 0

    def add(change: str, c: Component, o: Component | None, n: Component | None, dev: Any) -> None:
        changes.append(_change(new.model, change, c, o, n, dev))

    for i, (j, moved) in sorted(old_pair.items()):
        a, b = oc[i], nc[j]
        size = _size_change(a, b, p, lengths=lengths)
        dev: dict[str, Any] = {"distance": _shift(a, b, p), "angle_deg": _angle_deg(a, b)}
        if moved:
            measured = judge.measured_shift(i, a, b)
            if measured is not None:
                dev.update(measured_distance=measured, basis="points")
                if measured < p.move_tolerance:  # the points place it where it was
                    judge.n_confirmed += 1
                    moved = False
        if moved:
            add("moved", b, a, b, {**dev, **size})
        elif size:
            add("changed", b, a, b, size)
        else:
            n_unchanged += 1
    new_found = np.array([j in taken for j in range(len(nc))], dtype=bool)
    for j, b in enumerate(nc):
        if j not in taken:
            verdict = judge.new_only(j, b, new_found)
            if verdict is not None:
                add(verdict[0], b, None, b, verdict[1])
    for i, a in enumerate(oc):
        if not found[i]:
            out = judge.old_only(i, a, found)
            if out is not None:
                add(out[0], out[1], a, None, out[2])
    findings = _finding_changes(old.findings, new.findings, T, new.model, p)
    basis = {
        "old": "model" if old_scan is None else old_scan.basis,
        "new": "model" if new_scan is None else new_scan.basis,
    }
    notes = [
        f"the {side} scan's points were not at hand: what its model lacks is judged on the "
        "reports alone"
        for side, b in basis.items()
        if b == "model"
    ]
    return Changes(
        changes=tuple(changes),
        findings=tuple(findings),
        alignment=aligned.to_dict(),
        n_unchanged=n_unchanged + judge.n_confirmed,
        params=p,
        warnings=tuple(aligned.warnings),
        evidence={
            **basis,
            "n_confirmed": judge.n_confirmed,
            "n_unsupported": judge.n_unsupported,
            "notes": notes,
        },
    )
