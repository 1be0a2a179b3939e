"""One-to-one matching of the components of two scaffold models in the same frame.

The matching knows nothing of detection: it pairs any two models (as-built against truth, or
as-built against design) family by family and reports, for each pair, how far apart they are.

Families
--------
tube
    Every tube kind (upright, ledger, transom, guardrail, brace, raker) against every tube kind,
    so that finding a tube and naming its role can be scored separately.
board
    Platforms against platforms, toe-boards against toe-boards, base plates against base plates.
stair
    Stair flights against stair flights.

Within a family the assignment is optimal (:func:`scipy.optimize.linear_sum_assignment`): it
first makes as many pairs as the tolerances allow, then, among those, the geometrically closest.
A pair outside any tolerance is never made.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np
from scipy.optimize import linear_sum_assignment

from scaffscan._validate import check_positive, check_range
from scaffscan.errors import InvalidInputError
from scaffscan.model._component import TUBE_KINDS, Board, Component, ComponentKind, Stair, Tube
from scaffscan.model._scaffold import ScaffoldModel
from scaffscan.typing import BoolArray, FloatArray

__all__ = ["MatchTolerances", "MatchedPair", "Matching", "match_components"]

_BOARD_ORDER = (ComponentKind.PLATFORM, ComponentKind.TOE_BOARD, ComponentKind.BASE_PLATE)
_ELONGATED = 1.5
"""A board is oriented in its plane (its long side has a direction) when length/width >= this."""


@dataclass(frozen=True, kw_only=True)
class MatchTolerances:
    """How far apart two components may be and still be the same one.

    Parameters
    ----------
    tube_angle_deg : float
        Largest angle between two tube axes, degrees (default 10).
    tube_offset : float
        Largest distance between the two axes' midpoints measured perpendicular to the truth
        (second model's) axis, metres (default 0.05).
    tube_overlap : float
        Smallest overlap of the two tubes' extents along the truth axis, as a fraction of the
        shorter of the two (default 0.5).
    board_centre : float
        Largest distance between two boards' centres, metres (default 0.25; base plates stand
        0.73 m apart, toe-boards and platforms further).
    board_size : float
        Largest length and width error, each as a fraction of the truth board's own length and
        width (default 0.5).
    board_angle_deg : float
        Largest angle between the boards' normals and, where both boards are elongated (length at
        least 1.5 times the width), between their long sides, degrees (default 20).
    stair_centre : float
        Largest distance between the centres of two flights' footprints, metres (default 0.5).
    stair_angle_deg : float
        Largest angle between two flights' walking directions in plan, degrees (default 30; the
        flights of consecutive lifts climb in opposite directions).

    Examples
    --------
    >>> MatchTolerances(tube_offset=0.03).tube_offset
    0.03
    """

    tube_angle_deg: float = 10.0
    tube_offset: float = 0.05
    tube_overlap: float = 0.5
    board_centre: float = 0.25
    board_size: float = 0.5
    board_angle_deg: float = 20.0
    stair_centre: float = 0.5
    stair_angle_deg: float = 30.0

    def __post_init__(self) -> None:
        for name in ("tube_offset", "board_centre", "board_size", "stair_centre"):
            object.__setattr__(self, name, check_positive(getattr(self, name), name=name))
        for name in ("tube_angle_deg", "board_angle_deg", "stair_angle_deg"):
            value = check_range(getattr(self, name), name=name, low=0.0, high=180.0)
            object.__setattr__(self, name, check_positive(value, name=name))
        object.__setattr__(
            self, "tube_overlap", check_range(self.tube_overlap, name="tube_overlap", low=0, high=1)
        )

    def to_dict(self) -> dict[str, float]:
        return {k: float(v) for k, v in asdict(self).items()}


@dataclass(frozen=True)
class MatchedPair:
    """A detected (first model) and a truth (second model) component taken to be the same.

    ``deviations`` says how far apart they are; its keys depend on ``family``. Signed values are
    detected minus truth; metres and degrees.

    ``"tube"``
        ``position``: distance from the truth axis' midpoint to the detected axis (the infinite
        line through it), i.e. how far apart the two axes are at the truth midpoint;
        ``offset``: distance between the midpoints perpendicular to the truth axis (the
        quantity gated by ``tube_offset``); ``angle_deg``: angle between the axes (0 to 90);
        ``length`` and ``diameter``: signed errors; ``overlap``: fraction of the shorter tube
        that overlaps the other along the truth axis.
    ``"board"``
        ``centre``: distance between the centres; ``length``, ``width``: signed errors of the
        longer and shorter side (a toe-board's width is its height); ``tilt_deg``: signed error
        of the tilt from the horizontal; ``normal_angle_deg``: angle between the normals;
        ``top``: signed error of the highest corner's z (a toe-board's top edge).
    ``"stair"``
        ``centre``: distance between the footprint centres; ``angle_deg``: angle between the
        walking directions; ``steps``: detected minus truth number of treads; ``rise``,
        ``going``: signed errors.
    """

    detected: str
    truth: str
    family: str
    detected_kind: ComponentKind
    truth_kind: ComponentKind
    deviations: Mapping[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "deviations", MappingProxyType(dict(self.deviations)))

    @property
    def same_kind(self) -> bool:
        return self.detected_kind is self.truth_kind

    def to_dict(self) -> dict[str, Any]:
        return {
            "detected": self.detected,
            "truth": self.truth,
            "family": self.family,
            "detected_kind": self.detected_kind.value,
            "truth_kind": self.truth_kind.value,
            "deviations": {k: _json_float(v) for k, v in self.deviations.items()},
        }


@dataclass(frozen=True)
class Matching:
    """The result of :func:`match_components`.

    ``pairs`` are one-to-one; ``unmatched_detected`` and ``unmatched_truth`` hold the ids of the
    first and second model's components in no pair, in model order.
    """

    pairs: tuple[MatchedPair, ...]
    unmatched_detected: tuple[str, ...]
    unmatched_truth: tuple[str, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "pairs", tuple(self.pairs))
        object.__setattr__(self, "unmatched_detected", tuple(self.unmatched_detected))
        object.__setattr__(self, "unmatched_truth", tuple(self.unmatched_truth))

    @property
    def by_truth(self) -> dict[str, MatchedPair]:
        """Truth id -> its pair."""
        return {p.truth: p for p in self.pairs}

    @property
    def by_detected(self) -> dict[str, MatchedPair]:
        """Detected id -> its pair."""
        return {p.detected: p for p in self.pairs}

    def to_dict(self) -> dict[str, Any]:
        return {
            "pairs": [p.to_dict() for p in self.pairs],
            "unmatched_detected": list(self.unmatched_detected),
            "unmatched_truth": list(self.unmatched_truth),
        }


def _json_float(v: float) -> float | None:
    f = float(v)
    return f if np.isfinite(f) else None


def match_components(
    detected: ScaffoldModel,
    truth: ScaffoldModel,
    *,
    tolerances: MatchTolerances | None = None,
) -> Matching:
    """Pair the components of ``detected`` with those of ``truth``, one to one, family by family.

    Parameters
    ----------
    detected, truth : ScaffoldModel
        Two models in the same frame (e.g. an as-built model and the simulator's truth, or an
        as-built model and a registered design).
    tolerances : MatchTolerances, optional
        The gates; default :class:`MatchTolerances()`.

    Returns
    -------
    Matching
        Pairs (with deviations, see :class:`MatchedPair`) in truth-model order, and the ids left
        over on either side.

    Examples
    --------
    >>> from scaffscan.model import Component, ScaffoldModel, Tube
    >>> truth = ScaffoldModel([Component("U1", "upright", Tube([0, 0, 0], [0, 0, 2]))])
    >>> det = ScaffoldModel([Component("d1", "ledger", Tube([0.004, 0, 0.1], [0.004, 0, 1.9]))])
    >>> m = match_components(det, truth)
    >>> p = m.pairs[0]
    >>> p.detected, p.truth, p.same_kind, round(p.deviations["position"], 4)
    ('d1', 'U1', False, 0.004)
    """
    for name, model in (("detected", detected), ("truth", truth)):
        if not isinstance(model, ScaffoldModel):
            raise InvalidInputError(f"{name} must be a ScaffoldModel; got {type(model).__name__}")
    tol = MatchTolerances() if tolerances is None else tolerances
    if not isinstance(tol, MatchTolerances):
        raise InvalidInputError(
            f"tolerances must be a MatchTolerances; got {type(tolerances).__name__}"
        )
    pairs: list[MatchedPair] = []
    pairs += _match_tubes(_tubes(detected), _tubes(truth), tol)
    for kind in _BOARD_ORDER:
        pairs += _match_boards(detected.of_kind(kind), truth.of_kind(kind), tol)
    pairs += _match_stairs(detected.of_kind("stair"), truth.of_kind("stair"), tol)
    order = {c.id: i for i, c in enumerate(truth.components)}
    pairs.sort(key=lambda p: order[p.truth])
    used_d = {p.detected for p in pairs}
    used_t = {p.truth for p in pairs}
    return Matching(
        pairs=tuple(pairs),
        unmatched_detected=tuple(c.id for c in detected if c.id not in used_d),
        unmatched_truth=tuple(c.id for c in truth if c.id not in used_t),
    )


def _tubes(model: ScaffoldModel) -> tuple[Component, ...]:
    return tuple(c for c in model if c.kind in TUBE_KINDS)


def _assign(cost: FloatArray, ok: BoolArray) -> list[tuple[int, int]]:
    """Most pairs within ``ok``, then least total cost; returns (row, col) pairs."""
    if cost.size == 0 or not ok.any():
        return []
    rows = np.flatnonzero(ok.any(axis=1))
    cols = np.flatnonzero(ok.any(axis=0))
    sub_ok = ok[np.ix_(rows, cols)]
    sub = np.where(sub_ok, cost[np.ix_(rows, cols)], 0.0)
    # a forbidden pair costs more than all allowed pairs together: the count comes first
    big = float(np.abs(sub).max() + 1.0) * (min(sub.shape) + 1)
    sub = np.where(sub_ok, sub, big)
    r, c = linear_sum_assignment(sub)
    keep = sub_ok[r, c]
    return [(int(rows[i]), int(cols[j])) for i, j in zip(r[keep], c[keep], strict=True)]


def _angle_deg(cos: FloatArray) -> FloatArray:
    return np.asarray(np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))))


def _match_tubes(
    det: Sequence[Component], tru: Sequence[Component], tol: MatchTolerances
) -> list[MatchedPair]:
    if not det or not tru:
        return []
    ds = np.array([_tube(c).start for c in det])
    de = np.array([_tube(c).end for c in det])
    ts = np.array([_tube(c).start for c in tru])
    te = np.array([_tube(c).end for c in tru])
    ud = _unit(de - ds)
    lt = np.linalg.norm(te - ts, axis=1)
    ut = (te - ts) / lt[:, None]
    angle = _angle_deg(np.abs(ud @ ut.T))  # (nd, nt)
    md, mt = (ds + de) / 2, (ts + te) / 2
    diff = md[:, None, :] - mt[None, :, :]  # (nd, nt, 3)
    along = np.einsum("ijk,jk->ij", diff, ut)
    offset = np.linalg.norm(diff - along[..., None] * ut[None], axis=2)
    # the detected extent along each truth axis, in [0, lt] coordinates
    a = np.einsum("ijk,jk->ij", ds[:, None, :] - ts[None, :, :], ut)
    b = np.einsum("ijk,jk->ij", de[:, None, :] - ts[None, :, :], ut)
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    inter = np.clip(np.minimum(hi, lt[None, :]) - np.maximum(lo, 0.0), 0.0, None)
    shorter = np.maximum(np.minimum(hi - lo, lt[None, :]), 1e-12)
    overlap = inter / shorter
    ok = (angle <= tol.tube_angle_deg) & (offset <= tol.tube_offset) & (overlap >= tol.tube_overlap)
    cost = offset / tol.tube_offset + angle / tol.tube_angle_deg + (1.0 - overlap)
    out = []
    for i, j in _assign(cost, ok):
        dt, tt = _tube(det[i]), _tube(tru[j])
        w = mt[j] - ds[i]
        position = float(np.linalg.norm(w - (w @ ud[i]) * ud[i]))
        dev = {
            "position": position,
            "offset": float(offset[i, j]),
            "angle_deg": float(angle[i, j]),
            "length": dt.length - tt.length,
            "diameter": dt.diameter - tt.diameter,
            "overlap": float(overlap[i, j]),
        }
        out.append(MatchedPair(det[i].id, tru[j].id, "tube", det[i].kind, tru[j].kind, dev))
    return out


def _tube(c: Component) -> Tube:
    shape = c.shape
    if not isinstance(shape, Tube):  # the model guarantees it; keeps mypy exact
        raise InvalidInputError(f"component {c.id} is a {c.kind.value} without a tube shape")
    return shape


def _board(c: Component) -> Board:
    shape = c.shape
    if not isinstance(shape, Board):
        raise InvalidInputError(f"component {c.id} is a {c.kind.value} without a board shape")
    return shape


def _stair(c: Component) -> Stair:
    shape = c.shape
    if not isinstance(shape, Stair):
        raise InvalidInputError(f"component {c.id} is a stair without a stair shape")
    return shape


def _unit(v: FloatArray) -> FloatArray:
    return np.asarray(v / np.linalg.norm(v, axis=-1, keepdims=True))


def _board_arrays(boards: Iterable[Board]) -> dict[str, FloatArray]:
    bs = list(boards)
    corners = np.array([b.corners for b in bs])  # (n, 4, 3)
    s1 = np.linalg.norm(corners[:, 1] - corners[:, 0], axis=1)
    s3 = np.linalg.norm(corners[:, 3] - corners[:, 0], axis=1)
    long_vec = np.where(
        (s1 >= s3)[:, None], corners[:, 1] - corners[:, 0], corners[:, 3] - corners[:, 0]
    )
    return {
        "centre": corners.mean(axis=1),
        "length": np.maximum(s1, s3),
        "width": np.minimum(s1, s3),
        "normal": np.array([b.normal for b in bs]),
        "long": _unit(long_vec),
        "tilt": np.array([b.tilt_deg for b in bs]),
        "top": corners[:, :, 2].max(axis=1),
    }


def _match_boards(
    det: Sequence[Component], tru: Sequence[Component], tol: MatchTolerances
) -> list[MatchedPair]:
    if not det or not tru:
        return []
    d = _board_arrays(_board(c) for c in det)
    t = _board_arrays(_board(c) for c in tru)
    centre = np.linalg.norm(d["centre"][:, None] - t["centre"][None], axis=2)
    dl = d["length"][:, None] - t["length"][None]
    dw = d["width"][:, None] - t["width"][None]
    normal_angle = _angle_deg(np.abs(d["normal"] @ t["normal"].T))
    long_angle = _angle_deg(np.abs(d["long"] @ t["long"].T))
    elongated = (d["length"] >= _ELONGATED * d["width"])[:, None] & (
        t["length"] >= _ELONGATED * t["width"]
    )[None]
    long_angle = np.where(elongated, long_angle, 0.0)
    ok = (
        (centre <= tol.board_centre)
        & (np.abs(dl) <= tol.board_size * t["length"][None])
        & (np.abs(dw) <= tol.board_size * t["width"][None])
        & (normal_angle <= tol.board_angle_deg)
        & (long_angle <= tol.board_angle_deg)
    )
    cost = centre / tol.board_centre + (normal_angle + long_angle) / tol.board_angle_deg
    out = []
    for i, j in _assign(cost, ok):
        dev = {
            "centre": float(centre[i, j]),
            "length": float(dl[i, j]),
            "width": float(dw[i, j]),
            "tilt_deg": float(d["tilt"][i] - t["tilt"][j]),
            "normal_angle_deg": float(normal_angle[i, j]),
            "top": float(d["top"][i] - t["top"][j]),
        }
        out.append(MatchedPair(det[i].id, tru[j].id, "board", det[i].kind, tru[j].kind, dev))
    return out


def _match_stairs(
    det: Sequence[Component], tru: Sequence[Component], tol: MatchTolerances
) -> list[MatchedPair]:
    if not det or not tru:
        return []
    ds = [_stair(c) for c in det]
    ts = [_stair(c) for c in tru]
    dc = np.array([s.centre for s in ds])
    tc = np.array([s.centre for s in ts])
    centre = np.linalg.norm(dc[:, None] - tc[None], axis=2)
    angle = _angle_deg(np.array([s.direction for s in ds]) @ np.array([s.direction for s in ts]).T)
    ok = (centre <= tol.stair_centre) & (angle <= tol.stair_angle_deg)
    cost = centre / tol.stair_centre + angle / tol.stair_angle_deg
    out = []
    for i, j in _assign(cost, ok):
        dev = {
            "centre": float(centre[i, j]),
            "angle_deg": float(angle[i, j]),
            "steps": float(ds[i].n_steps - ts[j].n_steps),
            "rise": ds[i].rise - ts[j].rise,
            "going": ds[i].going - ts[j].going,
        }
        out.append(MatchedPair(det[i].id, tru[j].id, "stair", det[i].kind, tru[j].kind, dev))
    return out
