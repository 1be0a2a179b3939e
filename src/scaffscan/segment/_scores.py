"""Per-class precision, recall, F1 and the confusion matrix of a segmentation."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from scaffscan.errors import InvalidInputError
from scaffscan.model import SemanticClass

__all__ = ["SegmentScores", "segment_scores"]


@dataclass(frozen=True)
class SegmentScores:
    """Scores of predicted classes against the truth, point by point.

    Attributes
    ----------
    confusion : ndarray of shape (7, 7)
        ``confusion[t, p]``: points of true class ``t`` predicted ``p``.
    precision, recall, f1 : ndarray of shape (7,)
        Per class; NaN for a class with neither true nor predicted points.
    """

    confusion: npt.NDArray[np.int64]
    precision: npt.NDArray[np.float64]
    recall: npt.NDArray[np.float64]
    f1: npt.NDArray[np.float64]

    @property
    def mean_f1(self) -> float:
        """Mean F1 over the classes present (true or predicted)."""
        return float(np.nanmean(self.f1))

    def to_dict(self) -> dict[str, Any]:
        def num(v: float) -> float | None:
            return None if np.isnan(v) else round(float(v), 4)

        return {
            "classes": [s.name.lower() for s in SemanticClass],
            "precision": [num(v) for v in self.precision],
            "recall": [num(v) for v in self.recall],
            "f1": [num(v) for v in self.f1],
            "mean_f1": num(self.mean_f1),
            "confusion": self.confusion.tolist(),
        }


def segment_scores(truth: npt.ArrayLike, predicted: npt.ArrayLike) -> SegmentScores:
    """Score ``predicted`` classes against ``truth`` (both shape (n,), classes 0..6).

    Examples
    --------
    >>> s = segment_scores([0, 1, 1, 2], [0, 1, 2, 2])
    >>> s.f1[:3].round(3).tolist(), s.confusion[1].tolist()[:3]
    ([1.0, 0.667, 0.667], [0, 1, 1])
    """
    t = np.asarray(truth).ravel().astype(np.int64)
    p = np.asarray(predicted).ravel().astype(np.int64)
    k = len(SemanticClass)
    if t.shape != p.shape:
        raise InvalidInputError(f"truth has {len(t)} points, predicted {len(p)}; give the same")
    if t.size and (min(t.min(), p.min()) < 0 or max(t.max(), p.max()) >= k):
        raise InvalidInputError(f"classes must be 0..{k - 1}")
    confusion = np.bincount(t * k + p, minlength=k * k).reshape(k, k)
    tp = np.diag(confusion).astype(np.float64)
    n_pred = confusion.sum(axis=0).astype(np.float64)
    n_true = confusion.sum(axis=1).astype(np.float64)
    with np.errstate(invalid="ignore", divide="ignore"):
        precision = np.where(n_pred > 0, tp / n_pred, np.where(n_true > 0, 0.0, np.nan))
        recall = np.where(n_true > 0, tp / n_true, np.where(n_pred > 0, 0.0, np.nan))
        denom = n_pred + n_true
        f1 = np.where(denom > 0, 2 * tp / denom, np.nan)
    return SegmentScores(confusion=confusion, precision=precision, recall=recall, f1=f1)
