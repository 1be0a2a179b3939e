"""The learned stage: a small CNN classifies each lift of a unit from its bird's-eye crop, and
its verdict is combined with the geometric one.

The network (``unit_cnn.onnx`` beside this module, trained by ``scaffscan train-bev`` on
simulated units, see :mod:`scaffscan.bev._train`) takes the crops of :func:`lift_crops` and
gives each lift the probabilities of ``LIFT_CLASSES``: a deck, a stair, nothing to stand on
(missing), not observed. A unit's classifier verdict is ``unsafe`` where a lift is missing with
probability ``missing_p`` or more, else ``not_observed`` where a lift's most likely class is
not observed, else ``safe``.

The geometric judgement (:func:`judge_units`) stays the safety check; the classifier can make a
unit less safe, never safer:

- geometric ``unsafe`` stays ``unsafe`` (the map shows the frame and nothing to stand on);
- geometric ``safe`` stays ``safe`` only where the classifier also says ``safe``; where it says
  ``unsafe`` the unit becomes ``not_observed`` (the two disagree: look at it);
- geometric ``not_observed`` becomes ``unsafe`` where the classifier finds a lift missing with
  probability ``confident_p`` or more, the geometric judgement saw no deck there, the map shows
  the ground or a lower deck through the place (``SEEN_THROUGH``) and all four corners of the
  unit (the study's blind spot: an unsafe unit with few points), else stays ``not_observed``.

Every unit whose two verdicts differ is listed as a disagreement.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass, replace
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from scaffscan.bev._crops import CROP_MARGIN, CROP_SHAPE, N_CHANNELS, lift_crops
from scaffscan.bev._params import BevParams
from scaffscan.bev._raster import BevImage
from scaffscan.bev._units import Unit, UnitStatus, _closed, _ground
from scaffscan.errors import InvalidInputError, MissingDependencyError

__all__ = [
    "LIFT_CLASSES",
    "ClassifierVerdict",
    "UnitClassifier",
    "classifier_disagreements",
    "classify_units",
    "default_classifier",
]

LIFT_CLASSES = ("deck", "stair", "missing", "not_observed")
"""The classes the network gives each lift, in the order of its output."""
MODEL_FILE = "unit_cnn.onnx"
"""The shipped network, beside this module."""


@dataclass(frozen=True)
class ClassifierVerdict:
    """The classifier's verdict on a unit: its status, the probability behind it (0..1), and
    each lift's class probabilities (in ``LIFT_CLASSES`` order)."""

    status: UnitStatus
    score: float
    lifts: tuple[tuple[float, ...], ...]

    def to_dict(self) -> dict[str, Any]:
        return {
            "status": self.status.value,
            "score": round(self.score, 3),
            "lifts": [
                {c: round(float(v), 3) for c, v in zip(LIFT_CLASSES, lf, strict=True)}
                for lf in self.lifts
            ],
        }


class UnitClassifier:
    """The lift classifier, an ONNX network run with onnxruntime on the CPU.

    Parameters
    ----------
    model : path or bytes
        The ONNX file (or its bytes): input ``crops`` (n, N_CHANNELS, *CROP_SHAPE) float32,
        output ``logits`` (n, len(LIFT_CLASSES)).
    missing_p : float
        A lift is missing for the unit's verdict from this probability on.
    confident_p : float
        ...and overrides a geometric ``not_observed`` from this one on.
    """

    def __init__(
        self,
        model: str | os.PathLike[str] | bytes,
        *,
        missing_p: float = 0.5,
        confident_p: float = 0.9,
    ) -> None:
        try:
            import onnxruntime as ort
        except ImportError as e:  # pragma: no cover - a dependency
            raise MissingDependencyError("the unit classifier needs onnxruntime") from e
        data = model if isinstance(model, bytes) else Path(model).read_bytes()
        opts = ort.SessionOptions()
        opts.intra_op_num_threads = 1
        opts.inter_op_num_threads = 1
        try:
            self._session = ort.InferenceSession(
                data, sess_options=opts, providers=["CPUExecutionProvider"]
            )
        except Exception as e:  # onnxruntime raises its own types for a bad file
            name = "the model bytes" if isinstance(model, bytes) else str(model)
            raise InvalidInputError(
                f"{name}: not an ONNX network onnxruntime can load ({e}); pass a file that "
                "scaffscan train-bev wrote"
            ) from e
        inp = self._session.get_inputs()[0]
        if list(inp.shape[1:]) != [N_CHANNELS, *CROP_SHAPE]:
            raise InvalidInputError(
                f"the network takes input {inp.shape}; the crops are "
                f"(n, {N_CHANNELS}, {CROP_SHAPE[0]}, {CROP_SHAPE[1]}): retrain with "
                "scaffscan train-bev"
            )
        self._input = inp.name
        self.missing_p = float(missing_p)
        self.confident_p = float(confident_p)

    def predict(self, crops: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """Class probabilities (n, len(LIFT_CLASSES)) of crops (n, N_CHANNELS, *CROP_SHAPE)."""
        x = np.ascontiguousarray(crops, dtype=np.float32)
        if x.ndim != 4 or x.shape[1:] != (N_CHANNELS, *CROP_SHAPE):
            raise InvalidInputError(
                f"crops must have shape (n, {N_CHANNELS}, {CROP_SHAPE[0]}, {CROP_SHAPE[1]}); "
                f"got {x.shape}"
            )
        if not len(x):
            return np.zeros((0, len(LIFT_CLASSES)))
        logits = np.asarray(self._session.run(None, {self._input: x})[0], dtype=np.float64)
        logits -= logits.max(axis=1, keepdims=True)
        e = np.exp(logits)
        out: npt.NDArray[np.float64] = e / e.sum(axis=1, keepdims=True)
        return out

    def verdict(self, probs: npt.NDArray[np.float64]) -> ClassifierVerdict:
        """A unit's verdict from its lifts' probabilities (see the module docstring)."""
        lifts = tuple(tuple(float(v) for v in row) for row in probs)
        if not len(probs):
            return ClassifierVerdict(UnitStatus.NOT_OBSERVED, 0.0, lifts)
        miss = probs[:, LIFT_CLASSES.index("missing")]
        if miss.max() >= self.missing_p:
            return ClassifierVerdict(UnitStatus.UNSAFE, float(miss.max()), lifts)
        unseen = probs[:, LIFT_CLASSES.index("not_observed")]
        if (probs.argmax(axis=1) == LIFT_CLASSES.index("not_observed")).any():
            return ClassifierVerdict(UnitStatus.NOT_OBSERVED, float(unseen.max()), lifts)
        served = probs[:, 0] + probs[:, 1]
        return ClassifierVerdict(UnitStatus.SAFE, float(served.min()), lifts)


_DEFAULT: UnitClassifier | None = None


def default_classifier() -> UnitClassifier:
    """The shipped network (loaded once)."""
    global _DEFAULT
    if _DEFAULT is None:
        data = resources.files("scaffscan.bev").joinpath(MODEL_FILE).read_bytes()
        _DEFAULT = UnitClassifier(data)
    return _DEFAULT


SEEN_THROUGH = 0.5
"""The classifier may call a lift missing that the geometric check left undecided only where
this share of the bay's interior shows points half a metre or more below the lift (the ground or
a lower deck seen through the empty place): inside a sheeted bay the map shows nothing below."""


def _seen_through(crops: npt.NDArray[np.float32]) -> npt.NDArray[np.float64]:
    """For each lift's crop, the share of the bay's interior whose lowest point lies 0.5 m or
    more below the lift (channel 5 under 0.375, see :func:`lift_crops`)."""
    rows, cols = CROP_SHAPE
    r = round(CROP_MARGIN / (0.73 + 2 * CROP_MARGIN) * rows)
    c = round(CROP_MARGIN / (2.07 + 2 * CROP_MARGIN) * cols)
    inner = crops[:, :, r : rows - r, c : cols - c]
    low = (inner[:, 3] > 0) & (inner[:, 5] < 0.375)
    out: npt.NDArray[np.float64] = low.mean(axis=(1, 2)).astype(np.float64)
    return out


def _combine(
    unit: Unit, cv: ClassifierVerdict, clf: UnitClassifier, through: npt.NDArray[np.float64]
) -> Unit:
    geo = unit.status
    out = replace(unit, geometric_status=geo, classifier=cv)
    if geo is UnitStatus.SAFE and cv.status is UnitStatus.UNSAFE:
        return replace(
            out,
            status=UnitStatus.NOT_OBSERVED,
            score=0.0,
            reason=f"the classifier finds a lift missing (p {cv.score:.2f}) where the geometric "
            f"check saw every level served ({unit.reason}): check the unit",
        )
    if geo is UnitStatus.NOT_OBSERVED and cv.status is UnitStatus.UNSAFE:
        # the lifts where the geometric check saw neither a deck nor a stair
        open_lifts = [
            (lf[LIFT_CLASSES.index("missing")], geo_lift.z)
            for lf, geo_lift, seen in zip(cv.lifts, unit.lifts, through, strict=True)
            if geo_lift.state not in ("deck", "stair") and seen >= SEEN_THROUGH
        ]
        if open_lifts and unit.n_corners_seen == 4:
            p_miss, z = max(open_lifts)
            if p_miss >= clf.confident_p:
                return replace(
                    out,
                    status=UnitStatus.UNSAFE,
                    score=float(p_miss),
                    reason=f"the classifier finds no deck nor stair at {z:.2f} m (p "
                    f"{p_miss:.2f}); the geometric check could not decide: {unit.reason}",
                )
    return out


def classify_units(
    image: BevImage,
    units: Sequence[Unit],
    *,
    classifier: UnitClassifier | None = None,
    params: BevParams | None = None,
) -> tuple[Unit, ...]:
    """Units judged by :func:`judge_units`, each classified lift by lift from its crops and
    given the combined status (see the module docstring); ``geometric_status`` keeps the
    geometric verdict and ``classifier`` the network's.

    Parameters
    ----------
    image : BevImage
    units : sequence of Unit
        Judged units (their ``lifts`` set the crops' levels).
    classifier : UnitClassifier, optional
        Default: the shipped network (:func:`default_classifier`).
    params : BevParams, optional
    """
    p = params or BevParams()
    clf = classifier or default_classifier()
    if any(u.status is None for u in units):
        raise InvalidInputError("classify_units takes judged units: run judge_units first")
    occ = _closed(image, p.close_gaps)
    ground = _ground(image)
    crops: list[npt.NDArray[np.float32]] = []
    spans: list[tuple[int, int]] = []
    start = 0
    for u in units:
        zs = [lf.z for lf in u.lifts]
        below = [ground, *zs[:-1]]
        c = lift_crops(image, u.corners, list(zip(zs, below, strict=True)), closed=occ, params=p)
        spans.append((start, len(c)))
        start += len(c)
        crops.append(c)
    if not crops:
        return ()
    x = np.concatenate(crops)
    probs = clf.predict(x)
    through = _seen_through(x)
    return tuple(
        _combine(u, clf.verdict(probs[a : a + n]), clf, through[a : a + n])
        for u, (a, n) in zip(units, spans, strict=True)
    )


def classifier_disagreements(units: Sequence[Unit]) -> tuple[dict[str, Any], ...]:
    """The units whose geometric and classifier verdicts differ."""
    out = []
    for u in units:
        if u.classifier is None or u.geometric_status is None:
            continue
        if u.classifier.status is not u.geometric_status:
            out.append(
                {
                    "unit": u.id,
                    "bay": u.bay,
                    "between": "geometry/classifier",
                    "geometric": u.geometric_status.value,
                    "classifier": u.classifier.status.value,
                    "classifier_score": round(u.classifier.score, 3),
                    "status": None if u.status is None else u.status.value,
                }
            )
    return tuple(out)
