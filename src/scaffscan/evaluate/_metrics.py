"""Detection scores and geometric errors of a model against the truth.

How things are counted
----------------------
One matching (:func:`~scaffscan.evaluate.match_components`) pairs the detected components with
the truth ones; tubes of any kind may pair with tubes of any kind. From it, for a kind ``k``:

* ``tp``: pairs whose truth and detected components are both of kind ``k`` (a tube found but
  named wrongly is no true positive of either kind);
* ``fp``: detected components of kind ``k`` that are not such a pair (unmatched, or matched to a
  truth component of another kind);
* ``fn``: truth components of kind ``k`` that are not such a pair.

For a group (``"horizontal"``: ledger, transom, guardrail; ``"tube"``: all tube kinds) a pair
counts when both kinds are in the group, so ``"tube"`` scores detection regardless of role.
``role_accuracy`` is the fraction of matched tube pairs whose kinds agree.
``precision = tp / (tp + fp)``, ``recall = tp / (tp + fn)``, ``f1 = 2 tp / (2 tp + fp + fn)``;
each is NaN (``None`` in JSON) where its denominator is 0.

Unobservable truth
------------------
With ``truth_points`` (scan points per truth component, see :func:`points_per_component`),
truth components with fewer than ``min_points`` points are *unobservable*: no scanner station
saw them well enough to find them. They are listed, and left out of every count; a detected
component matched to one is left out too (neither a true nor a false positive) and listed as
ignored. The matching itself is made with every truth component, so such a detection is not
turned into a false positive.

Geometric errors are taken over the pairs of observable truth components, grouped by the truth
kind (for tubes, whatever kind the detection was given): the mean and largest absolute value and
the mean signed value (bias, detected minus truth).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from scaffscan.cloud import PointCloud
from scaffscan.errors import InvalidInputError
from scaffscan.model import (
    TUBE_KINDS,
    ComponentKind,
    MatchedPair,
    Matching,
    MatchTolerances,
    ScaffoldModel,
    match_components,
)

__all__ = [
    "GROUPS",
    "SCORE_KEYS",
    "ErrorStat",
    "Evaluation",
    "KindScore",
    "StairScore",
    "evaluate",
    "points_per_component",
]

HORIZONTAL = frozenset({ComponentKind.LEDGER, ComponentKind.TRANSOM, ComponentKind.GUARDRAIL})
GROUPS: Mapping[str, frozenset[ComponentKind]] = MappingProxyType(
    {
        **{k.value: frozenset({k}) for k in ComponentKind},
        "horizontal": HORIZONTAL,
        "tube": TUBE_KINDS,
    }
)
"""What each score key covers: every kind alone, ``"horizontal"`` and ``"tube"`` (all tubes)."""
SCORE_KEYS: tuple[str, ...] = tuple(GROUPS)

_TUBE_ERRORS = ("position", "angle_deg", "length", "diameter")
_ERRORS: Mapping[str, tuple[str, ...]] = MappingProxyType(
    {
        **{k.value: _TUBE_ERRORS for k in TUBE_KINDS},
        "horizontal": _TUBE_ERRORS,
        "tube": _TUBE_ERRORS,
        "platform": ("centre", "length", "width", "tilt_deg"),
        "toe_board": ("centre", "length", "height", "top"),
        "base_plate": ("centre",),
        "stair": ("centre", "angle_deg", "steps"),
    }
)


def _ratio(num: float, den: float) -> float:
    return num / den if den > 0 else float("nan")


def _jf(v: float) -> float | None:
    f = float(v)
    return f if np.isfinite(f) else None


@dataclass(frozen=True)
class KindScore:
    """Counts and scores of one kind or group: ``truth`` (observable) and ``detected`` counts."""

    key: str
    truth: int
    detected: int
    tp: int
    fp: int
    fn: int

    @property
    def precision(self) -> float:
        return _ratio(self.tp, self.tp + self.fp)

    @property
    def recall(self) -> float:
        return _ratio(self.tp, self.tp + self.fn)

    @property
    def f1(self) -> float:
        return _ratio(2 * self.tp, 2 * self.tp + self.fp + self.fn)

    def to_dict(self) -> dict[str, Any]:
        return {
            "truth": self.truth,
            "detected": self.detected,
            "tp": self.tp,
            "fp": self.fp,
            "fn": self.fn,
            "precision": _jf(self.precision),
            "recall": _jf(self.recall),
            "f1": _jf(self.f1),
        }


@dataclass(frozen=True)
class ErrorStat:
    """One geometric error over ``n`` pairs: mean and max of the absolute value, and the bias
    (mean signed value); NaN where ``n == 0``. Metres, degrees or steps, as the quantity."""

    n: int
    mean: float
    max: float
    bias: float

    @classmethod
    def of(cls, values: Any) -> ErrorStat:
        v = np.asarray(values, dtype=np.float64)
        if v.size == 0:
            nan = float("nan")
            return cls(0, nan, nan, nan)
        a = np.abs(v)
        return cls(int(v.size), float(a.mean()), float(a.max()), float(v.mean()))

    def to_dict(self) -> dict[str, Any]:
        return {"n": self.n, "mean": _jf(self.mean), "max": _jf(self.max), "bias": _jf(self.bias)}


@dataclass(frozen=True)
class StairScore:
    """Stair flights: observable ``truth``, ``found`` (matched), ``steps_exact`` (matched with
    the right number of treads)."""

    truth: int
    found: int
    steps_exact: int

    @property
    def steps_exact_fraction(self) -> float:
        """Of the flights found, the fraction with the exact number of treads."""
        return _ratio(self.steps_exact, self.found)

    def to_dict(self) -> dict[str, Any]:
        return {
            "truth": self.truth,
            "found": self.found,
            "steps_exact": self.steps_exact,
            "steps_exact_fraction": _jf(self.steps_exact_fraction),
        }


@dataclass(frozen=True)
class Evaluation:
    """What :func:`evaluate` found; ``to_dict`` gives the JSON form.

    Attributes
    ----------
    scores : mapping of str to KindScore
        Keyed by :data:`SCORE_KEYS` (every kind, ``"horizontal"``, ``"tube"``).
    role_pairs, role_correct : int
        Matched tube pairs (observable truth) and those whose kinds agree.
    role_confusion : mapping
        ``{truth_kind: {detected_kind: n}}`` over the matched tube pairs.
    errors : mapping
        ``{key: {quantity: ErrorStat}}``; tubes (every tube kind, ``"horizontal"``, ``"tube"``):
        ``position``, ``angle_deg``, ``length``, ``diameter``; ``platform``: ``centre``,
        ``length``, ``width``, ``tilt_deg``; ``toe_board``: ``centre``, ``length``, ``height``
        (the board's shorter side), ``top`` (z of its top edge); ``base_plate``: ``centre``;
        ``stair``: ``centre``, ``angle_deg``, ``steps``. See :class:`MatchedPair` for what each
        deviation measures.
    stairs : StairScore
    unobservable : tuple of str
        Truth ids left out for having fewer than ``min_points`` scan points.
    ignored_detected : tuple of str
        Detected ids matched to unobservable truth, left out of the counts.
    matching : Matching
    min_points : int or None
        The threshold used, ``None`` where no ``truth_points`` were given.
    tolerances : MatchTolerances
    """

    scores: Mapping[str, KindScore]
    role_pairs: int
    role_correct: int
    role_confusion: Mapping[str, Mapping[str, int]]
    errors: Mapping[str, Mapping[str, ErrorStat]]
    stairs: StairScore
    unobservable: tuple[str, ...]
    ignored_detected: tuple[str, ...]
    matching: Matching
    min_points: int | None
    tolerances: MatchTolerances = field(default_factory=MatchTolerances)

    @property
    def role_accuracy(self) -> float:
        """Fraction of matched tube pairs whose kinds agree (NaN with no pair)."""
        return _ratio(self.role_correct, self.role_pairs)

    def to_dict(self) -> dict[str, Any]:
        """The JSON-ready form.

        Keys: ``scores`` ``{key: {truth, detected, tp, fp, fn, precision, recall, f1}}``;
        ``role`` ``{pairs, correct, accuracy, confusion}``; ``errors``
        ``{key: {quantity: {n, mean, max, bias}}}``; ``stairs`` ``{truth, found, steps_exact,
        steps_exact_fraction}``; ``observability`` ``{min_points, unobservable,
        ignored_detected}``; ``matching`` ``{pairs, unmatched_detected, unmatched_truth}``;
        ``tolerances``. NaN becomes ``None``; lengths in metres, angles in degrees.
        """
        return {
            "scores": {k: s.to_dict() for k, s in self.scores.items()},
            "role": {
                "pairs": self.role_pairs,
                "correct": self.role_correct,
                "accuracy": _jf(self.role_accuracy),
                "confusion": {k: dict(v) for k, v in self.role_confusion.items()},
            },
            "errors": {k: {q: e.to_dict() for q, e in qs.items()} for k, qs in self.errors.items()},
            "stairs": self.stairs.to_dict(),
            "observability": {
                "min_points": self.min_points,
                "unobservable": list(self.unobservable),
                "ignored_detected": list(self.ignored_detected),
            },
            "matching": self.matching.to_dict(),
            "tolerances": self.tolerances.to_dict(),
        }


def points_per_component(cloud: PointCloud, truth: ScaffoldModel) -> dict[str, int]:
    """Scan points per truth component, from the cloud's ``component`` field.

    Parameters
    ----------
    cloud : PointCloud
        A simulated scan; its ``component`` field holds, per point, the index into
        ``truth.components`` (-1 for background).
    truth : ScaffoldModel
        The model the scan was simulated from (same component order).

    Returns
    -------
    dict
        Every truth id, with 0 for a component no point hit.

    Examples
    --------
    >>> from scaffscan.model import Component, ScaffoldModel, Tube
    >>> truth = ScaffoldModel([Component(f"U{i}", "upright", Tube([i, 0, 0], [i, 0, 2]))
    ...                        for i in range(2)])
    >>> cloud = PointCloud([[0, 0, 1], [0, 0, 1.5], [5, 5, 0]], fields={"component": [0, 0, -1]})
    >>> points_per_component(cloud, truth)
    {'U0': 2, 'U1': 0}
    """
    if not isinstance(cloud, PointCloud):
        raise InvalidInputError(f"cloud must be a PointCloud; got {type(cloud).__name__}")
    if not isinstance(truth, ScaffoldModel):
        raise InvalidInputError(f"truth must be a ScaffoldModel; got {type(truth).__name__}")
    comp = np.asarray(cloud["component"]).astype(np.int64)
    comp = comp[comp >= 0]
    n = len(truth)
    if comp.size and int(comp.max()) >= n:
        raise InvalidInputError(
            f"the cloud's component field refers to component {int(comp.max())} but the truth "
            f"has {n}; pass the truth the cloud was simulated from"
        )
    counts = np.bincount(comp, minlength=n)
    return {c.id: int(k) for c, k in zip(truth.components, counts, strict=True)}


def evaluate(
    detected: ScaffoldModel,
    truth: ScaffoldModel,
    *,
    tolerances: MatchTolerances | None = None,
    truth_points: Mapping[str, int] | None = None,
    min_points: int = 20,
) -> Evaluation:
    """Score ``detected`` against ``truth``: detection per kind, roles, geometric errors.

    Parameters
    ----------
    detected, truth : ScaffoldModel
        In the same frame.
    tolerances : MatchTolerances, optional
        Matching gates (default :class:`MatchTolerances()`).
    truth_points : mapping of str to int, optional
        Scan points per truth id (:func:`points_per_component`); ids not in it count 0. With it,
        truth components below ``min_points`` are unobservable and left out (see the module
        notes); without it, every truth component counts.
    min_points : int
        Fewest scan points for a truth component to count as observable (default 20).

    Returns
    -------
    Evaluation

    Examples
    --------
    >>> from scaffscan.model import Component, ScaffoldModel, Tube
    >>> truth = ScaffoldModel([Component(f"U{i}", "upright", Tube([i, 0, 0], [i, 0, 2]))
    ...                        for i in range(4)])
    >>> detected = ScaffoldModel(truth.components[:3])
    >>> ev = evaluate(detected, truth)
    >>> s = ev.scores["upright"]
    >>> s.tp, s.fp, s.fn, round(s.recall, 2)
    (3, 0, 1, 0.75)
    >>> evaluate(detected, truth, truth_points={"U0": 50, "U1": 50, "U2": 50}).scores[
    ...     "upright"].recall
    1.0
    """
    tol = MatchTolerances() if tolerances is None else tolerances
    matching = match_components(detected, truth, tolerances=tol)
    if int(min_points) != min_points or min_points < 0:
        raise InvalidInputError(f"min_points must be a non-negative integer; got {min_points!r}")
    unseen: set[str] = set()
    if truth_points is not None:
        unseen = {c.id for c in truth if int(truth_points.get(c.id, 0)) < min_points}
    ignored = {p.detected for p in matching.pairs if p.truth in unseen}
    pairs = [p for p in matching.pairs if p.truth not in unseen]
    truth_kinds = [c.kind for c in truth if c.id not in unseen]
    det_kinds = [c.kind for c in detected if c.id not in ignored]

    scores = {}
    for key, kinds in GROUPS.items():
        tp = sum(1 for p in pairs if p.truth_kind in kinds and p.detected_kind in kinds)
        n_t = sum(1 for k in truth_kinds if k in kinds)
        n_d = sum(1 for k in det_kinds if k in kinds)
        scores[key] = KindScore(key, n_t, n_d, tp, n_d - tp, n_t - tp)

    tube_pairs = [p for p in pairs if p.family == "tube"]
    confusion: dict[str, dict[str, int]] = {}
    for p in tube_pairs:
        row = confusion.setdefault(p.truth_kind.value, {})
        row[p.detected_kind.value] = row.get(p.detected_kind.value, 0) + 1

    errors: dict[str, dict[str, ErrorStat]] = {}
    for key, quantities in _ERRORS.items():
        kinds = GROUPS[key]
        mine = [p for p in pairs if p.truth_kind in kinds]
        errors[key] = {q: ErrorStat.of([_deviation(p, q) for p in mine]) for q in quantities}

    stair_pairs = [p for p in pairs if p.family == "stair"]
    stairs = StairScore(
        truth=scores["stair"].truth,
        found=len(stair_pairs),
        steps_exact=sum(1 for p in stair_pairs if p.deviations["steps"] == 0),
    )
    return Evaluation(
        scores=MappingProxyType(scores),
        role_pairs=len(tube_pairs),
        role_correct=sum(1 for p in tube_pairs if p.same_kind),
        role_confusion=MappingProxyType(confusion),
        errors=MappingProxyType(errors),
        stairs=stairs,
        unobservable=tuple(c.id for c in truth if c.id in unseen),
        ignored_detected=tuple(c.id for c in detected if c.id in ignored),
        matching=matching,
        min_points=None if truth_points is None else int(min_points),
        tolerances=tol,
    )


def _deviation(pair: MatchedPair, quantity: str) -> float:
    if quantity == "height":
        return float(pair.deviations["width"])
    return float(pair.deviations[quantity])
