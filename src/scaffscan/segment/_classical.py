"""The segmenter contract and the classical segmenter: covariance features and gradient boosting."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Protocol, Self, runtime_checkable

import numpy as np
import numpy.typing as npt

from scaffscan.cloud import PointCloud
from scaffscan.errors import InvalidInputError, MissingFieldError, NotFittedError
from scaffscan.model import SemanticClass
from scaffscan.segment._features import (
    feature_names,
    features_near_lines,
    voxel_features,
    voxelize,
)
from scaffscan.segment._params import SegmentParams
from scaffscan.typing import RngLike

__all__ = ["N_CLASSES", "ClassicalSegmenter", "Segmenter"]

N_CLASSES = len(SemanticClass)
"""Seven classes: 0 background, 1 vertical, 2 horizontal, 3 platform (toe-boards included),
4 stair, 5 raker, 6 bracing (:class:`scaffscan.model.SemanticClass`)."""

_BACKGROUND_SHARE = 0.35
"""Share of a training scan's drawn voxels left to background (most of a scan's voxels are
ground and wall); the sample weights restore the scan's own mix."""


@runtime_checkable
class Segmenter(Protocol):
    """Labels every point of a cloud with a :class:`~scaffscan.model.SemanticClass`.

    ``fit`` learns from labelled clouds and returns the segmenter itself; what it learned is in
    attributes ending in ``_``. ``predict`` before ``fit`` raises
    :class:`~scaffscan.errors.NotFittedError`.
    """

    def fit(
        self, clouds: PointCloud | Sequence[PointCloud], labels: Any = None
    ) -> Self:  # pragma: no cover - protocol
        ...

    def predict(self, cloud: PointCloud) -> npt.NDArray[np.uint8]:  # pragma: no cover
        ...


def _as_clouds(clouds: PointCloud | Sequence[PointCloud]) -> list[PointCloud]:
    items = [clouds] if isinstance(clouds, PointCloud) else list(clouds)
    if not items:
        raise InvalidInputError("fit needs at least one labelled cloud; got none")
    for i, c in enumerate(items):
        if not isinstance(c, PointCloud):
            raise InvalidInputError(f"clouds[{i}] must be a PointCloud; got {type(c).__name__}")
        if len(c) == 0:
            raise InvalidInputError(f"clouds[{i}] has no points; give clouds with points")
    return items


def _as_labels(cloud: PointCloud, labels: Any, i: int) -> npt.NDArray[np.int64]:
    if labels is None:
        if "label" not in cloud:
            raise MissingFieldError(
                f"clouds[{i}] has no 'label' field; pass labels=[...] (one class per point) "
                "or a simulated scan, which carries them"
            )
        labels = cloud["label"]
    y = np.asarray(labels).ravel()
    if len(y) != len(cloud):
        raise InvalidInputError(
            f"labels[{i}] has {len(y)} values for {len(cloud)} points; give one per point"
        )
    if y.size and (y.min() < 0 or y.max() >= N_CLASSES):
        raise InvalidInputError(
            f"labels[{i}] must be classes 0..{N_CLASSES - 1}; got values {int(y.min())}.."
            f"{int(y.max())}"
        )
    return y.astype(np.int64)


def _seed_of(rng: RngLike) -> int:
    """An integer seed from a seed or a Generator (``None``: fresh entropy)."""
    if isinstance(rng, np.random.Generator):
        return int(rng.integers(0, 2**63 - 1))
    if rng is None:
        return int(np.random.SeedSequence().generate_state(1)[0])
    return int(rng)


class ClassicalSegmenter:
    """Per-point classes from voxel features and a gradient-boosted classifier.

    The cloud is reduced to voxels of ``params.voxel``; each voxel gets multi-scale covariance
    features (linearity, planarity, scattering, verticality, normal z, the directions of its
    line and normal along and across the façade, at ``params.radii``), its height above the
    ground, its density, and its plan distance to the nearest vertical line
    (:mod:`scaffscan.segment._features`). scikit-learn's ``HistGradientBoostingClassifier``
    labels the voxels and every input point takes its voxel's class; voxels farther than
    ``params.max_line_distance`` in plan from every vertical line are background without
    being classified (no scaffold member stands that far from its uprights).

    Parameters
    ----------
    params : SegmentParams, optional
        Voxel, radii and the classifier's settings.
    rng : seed or Generator
        Draws the training voxels and seeds the classifier.

    Attributes
    ----------
    classifier_ : HistGradientBoostingClassifier
        Set by :meth:`fit` (or by :func:`scaffscan.segment.load_segmenter`).
    feature_names_ : tuple of str
        The feature columns, :func:`scaffscan.segment.feature_names`.
    n_train_voxels_ : int
        Voxels the classifier was trained on.

    Examples
    --------
    >>> from scaffscan.segment import ClassicalSegmenter, SegmentParams
    >>> seg = ClassicalSegmenter(SegmentParams(max_iter=5))
    >>> seg.predict(PointCloud(np.zeros((3, 3))))  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    scaffscan.errors.NotFittedError: this ClassicalSegmenter is not fitted; call fit(clouds) ...
    """

    def __init__(self, params: SegmentParams | None = None, *, rng: RngLike = 0) -> None:
        if params is not None and not isinstance(params, SegmentParams):
            raise InvalidInputError(f"params must be a SegmentParams; got {type(params).__name__}")
        self.params = params or SegmentParams()
        self.rng = rng

    # ------------------------------------------------------------------------------ learning
    def fit(self, clouds: PointCloud | Sequence[PointCloud], labels: Any = None) -> Self:
        """Learn from labelled clouds; returns ``self``.

        Parameters
        ----------
        clouds : PointCloud or sequence of PointCloud
            Scans in metres, z up.
        labels : sequence of arrays of shape (n_i,), optional
            The class of every point of each cloud; default each cloud's ``label`` field (a
            simulated scan's truth).
        """
        items = _as_clouds(clouds)
        if labels is not None and isinstance(items, list) and isinstance(clouds, PointCloud):
            labels = [labels]
        if labels is not None and len(labels) != len(items):
            raise InvalidInputError(
                f"got {len(labels)} label arrays for {len(items)} clouds; give one per cloud"
            )
        seeds = np.random.SeedSequence(_seed_of(self.rng)).spawn(len(items) + 1)
        xs, ys, ws = [], [], []
        for i, cloud in enumerate(items):
            y = _as_labels(cloud, None if labels is None else labels[i], i)
            x, yv, w = self.training_voxels(cloud, y, seeds[i])
            xs.append(x)
            ys.append(yv)
            ws.append(w)
        return self.fit_voxels(xs, ys, ws, seed=seeds[-1])

    def fit_voxels(
        self,
        xs: Sequence[npt.NDArray[np.float32]],
        ys: Sequence[npt.NDArray[np.int64]],
        ws: Sequence[npt.NDArray[np.float64]],
        *,
        seed: np.random.SeedSequence,
    ) -> Self:
        """Fit the classifier on the :meth:`training_voxels` of each scan; returns ``self``."""
        from sklearn.ensemble import HistGradientBoostingClassifier

        x_all, y_all, w_all = np.concatenate(xs), np.concatenate(ys), np.concatenate(ws)
        p = self.params
        clf = HistGradientBoostingClassifier(
            max_iter=p.max_iter,
            learning_rate=p.learning_rate,
            max_leaf_nodes=p.max_leaf_nodes,
            l2_regularization=p.l2_regularization,
            early_stopping=False,
            random_state=int(seed.generate_state(1)[0] % (2**31 - 1)),
        )
        clf.fit(x_all, y_all, sample_weight=w_all)
        self.classifier_ = clf
        self.feature_names_ = feature_names(p)
        self.n_train_voxels_ = len(y_all)
        return self

    def training_voxels(
        self, cloud: PointCloud, y: npt.NDArray[np.int64], seed: np.random.SeedSequence
    ) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.int64], npt.NDArray[np.float64]]:
        """Features, majority class and weight of the voxels drawn from one scan (``seed``
        draws them): what :meth:`fit` learns from, scan by scan."""
        gen = np.random.default_rng(seed)
        vox = voxelize(cloud.xyz, self.params.voxel)
        m = len(vox.counts)
        votes = np.bincount(vox.inverse * N_CLASSES + y, minlength=m * N_CLASSES)
        yv = votes.reshape(m, N_CLASSES).argmax(axis=1)
        budget = self.params.max_train_voxels
        weight = vox.counts.astype(np.float64)  # voxels stand for their points
        bg = np.flatnonzero(yv == 0)
        fg = np.flatnonzero(yv != 0)
        n_fg = min(len(fg), int(budget * (1 - _BACKGROUND_SHARE)))
        n_bg = min(len(bg), budget - n_fg)
        pick_fg = gen.choice(fg, n_fg, replace=False) if n_fg < len(fg) else fg
        pick_bg = gen.choice(bg, n_bg, replace=False) if n_bg < len(bg) else bg
        w_fg = weight[pick_fg] * (len(fg) / max(n_fg, 1))
        w_bg = weight[pick_bg] * (len(bg) / max(n_bg, 1))
        pick = np.concatenate([pick_fg, pick_bg])
        w = np.concatenate([w_fg, w_bg])
        x = voxel_features(vox, self.params, rows=pick)
        return x, yv[pick], w / w.mean()

    # ------------------------------------------------------------------------------ predicting
    def predict(self, cloud: PointCloud) -> npt.NDArray[np.uint8]:
        """The class of every point of ``cloud``, in its order: uint8 of shape (n,).

        The cloud is in metres with z up (a scan levelled to within a few degrees)."""
        clf = getattr(self, "classifier_", None)
        if clf is None:
            raise NotFittedError(
                f"this {type(self).__name__} is not fitted; call fit(clouds) or load the "
                "shipped one with scaffscan.segment.load_segmenter()"
            )
        if not isinstance(cloud, PointCloud):
            raise InvalidInputError(f"expected a PointCloud; got {type(cloud).__name__}")
        if len(cloud) == 0:
            return np.zeros(0, dtype=np.uint8)
        vox = voxelize(cloud.xyz, self.params.voxel)
        x, rows = features_near_lines(vox, self.params)
        per_voxel = np.zeros(len(vox.counts), dtype=np.uint8)  # far from every line: background
        if len(rows):
            classes = clf.classes_.astype(np.uint8)
            per_voxel[rows] = classes[np.argmax(clf.predict_proba(x), axis=1)]
        out: npt.NDArray[np.uint8] = per_voxel[vox.inverse]
        return out

    def __repr__(self) -> str:
        fitted = "fitted" if hasattr(self, "classifier_") else "not fitted"
        return f"ClassicalSegmenter({fitted}, voxel={self.params.voxel}, radii={self.params.radii})"
