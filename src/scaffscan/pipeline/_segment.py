"""Semantic segmentation jobs: label a scan's points, and train the shipped segmenter.

Labelled clouds keep every input point in its order and field, and add:

- ``semantic`` (uint8): the :class:`~scaffscan.model.SemanticClass`, 0 background,
  1 vertical, 2 horizontal, 3 platform (toe-boards included), 4 stair, 5 raker, 6 bracing;
- ``classification`` (LAS): ASPRS 1 (unclassified) for background, else ``64 + class``
  (the user-definable range of LAS 1.4): 65 vertical .. 70 bracing, the codes of the labelled
  clouds of ``inspect --formats`` (:data:`scaffscan.export.CLASSIFICATION`). An input
  ``classification`` is replaced.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from scaffscan.cloud import PointCloud
from scaffscan.errors import InvalidInputError
from scaffscan.export import CLASSIFICATION
from scaffscan.io import read_cloud, write_cloud
from scaffscan.model import SemanticClass
from scaffscan.pipeline._simulate import simulate
from scaffscan.report import check_output
from scaffscan.segment import (
    ClassicalSegmenter,
    SegmentParams,
    load_segmenter,
    save_segmenter,
)
from scaffscan.synth import DEFECTS

__all__ = [
    "SEGMENT_MODELS",
    "TRAIN_SCENES",
    "SegmentResult",
    "classification_codes",
    "segment",
    "segment_file",
    "train_segmenter",
    "training_scene",
    "write_trained",
]

SEGMENT_MODELS = ("classical",)
"""Segmenters ``segment`` can run (shipped trained)."""

TRAIN_SCENES = 24
"""Simulated scans the shipped segmenter was trained on (seeds ``seed`` .. ``seed + 23``)."""

_LABELLED_SUFFIXES = (".las", ".laz", ".ply")

_GRID = (835000.0, 817000.0, 35.0)
"""Site-grid coordinates some training scans are delivered at, metres."""


def training_scene(seed: int) -> dict[str, Any]:
    """The :func:`~scaffscan.pipeline.simulate` options of training scan ``seed``.

    Drawn from ``seed``: TLS (60 %) or SLAM, 2-4 bays, 1-3 lifts, 0-2 defects, a stair bay in
    three scans of four, clutter and people in most, any yaw, a tilt up to 3 degrees in two of
    five, site-grid coordinates in three of ten, a sheeted bay in one of five; TLS steps 0.09 to
    0.2 degrees with 1-5 mm noise, SLAM steps 0.3 to 0.5 degrees with 8-20 mm noise.
    """
    g = np.random.default_rng(seed)
    scanner = "tls" if g.random() < 0.6 else "slam"
    n_bays = int(g.integers(2, 5))
    n_lifts = int(g.integers(1, 4))
    names = [d for d in DEFECTS if d != "missing_stair_step"]
    defects = tuple(str(d) for d in g.choice(names, int(g.integers(0, 3)), replace=False))
    opts: dict[str, Any] = {
        "n_bays": n_bays,
        "n_lifts": n_lifts,
        "scanner": scanner,
        "defects": defects,
        "stair": bool(g.random() < 0.75),
        "clutter": bool(g.random() < 0.85),
        "yaw_deg": float(g.uniform(0, 360)),
        "tilt_deg": float(g.uniform(0, 3)) if g.random() < 0.4 else 0.0,
        "offset": _GRID if g.random() < 0.3 else (0.0, 0.0, 0.0),
        "sheeted_bays": (f"B{int(g.integers(1, n_bays + 1))}",) if g.random() < 0.2 else (),
        "rng": seed,
    }
    if scanner == "tls":
        opts["resolution_deg"] = float(g.uniform(0.09, 0.2))
        opts["noise"] = float(g.uniform(0.001, 0.005))
    else:
        opts["resolution_deg"] = float(g.uniform(0.3, 0.5))
        opts["noise"] = float(g.uniform(0.008, 0.02))
    return opts


def _labelled_scene(seed: int) -> PointCloud:
    scan = simulate(**training_scene(seed))
    return PointCloud(scan.cloud.xyz, {"label": scan.cloud["label"]}, copy=False)


def train_segmenter(
    *,
    seed: int = 0,
    n_scenes: int = TRAIN_SCENES,
    params: SegmentParams | None = None,
    progress: Callable[[float], None] | None = None,
) -> ClassicalSegmenter:
    """Train the classical segmenter on ``n_scenes`` simulated scans (:func:`training_scene` of
    seeds ``seed`` .. ``seed + n_scenes - 1``); the shipped one is ``seed=0`` with the default
    parameters. Deterministic: the same arguments give the same segmenter."""
    if isinstance(n_scenes, bool) or not isinstance(n_scenes, int) or n_scenes < 1:
        raise InvalidInputError(f"n_scenes must be an integer >= 1; got {n_scenes!r}")
    clouds = []
    for k in range(n_scenes):
        clouds.append(_labelled_scene(seed + k))
        if progress is not None:
            progress(0.8 * (k + 1) / n_scenes)
    seg = ClassicalSegmenter(params, rng=seed).fit(clouds)
    if progress is not None:
        progress(1.0)
    return seg


def write_trained(
    path: str | os.PathLike[str], *, seed: int = 0, n_scenes: int = TRAIN_SCENES, **kw: Any
) -> tuple[ClassicalSegmenter, Path]:
    """:func:`train_segmenter` and save it to ``path`` (checked writable before training)."""
    target = check_output(path)
    seg = train_segmenter(seed=seed, n_scenes=n_scenes, **kw)
    training = {"seeds": [seed, seed + n_scenes - 1], "scenes": "pipeline.training_scene"}
    return seg, save_segmenter(seg, target, training=training)


def classification_codes(semantic: npt.NDArray[np.uint8]) -> npt.NDArray[np.uint8]:
    """LAS classification of each semantic class (see the module docstring)."""
    lut = np.zeros(256, dtype=np.uint8)
    for s, code in CLASSIFICATION.items():
        lut[int(s)] = code
    out: npt.NDArray[np.uint8] = lut[semantic]
    return out


def segment(
    cloud: PointCloud, *, model: str = "classical", weights: str | os.PathLike[str] | None = None
) -> npt.NDArray[np.uint8]:
    """The semantic class of every point of ``cloud`` (metres, z up), in its order."""
    if model not in SEGMENT_MODELS:
        raise InvalidInputError(
            f"unknown segmenter {model!r}; expected one of {', '.join(SEGMENT_MODELS)}"
        )
    return load_segmenter(weights, model=model).predict(cloud)


@dataclass(frozen=True)
class SegmentResult:
    """What :func:`segment_file` wrote: the file, its points, their count per class, seconds."""

    path: Path
    n_points: int
    counts: dict[str, int]
    seconds: float


def segment_file(
    scan: str | os.PathLike[str],
    out: str | os.PathLike[str],
    *,
    model: str = "classical",
    weights: str | os.PathLike[str] | None = None,
) -> SegmentResult:
    """Read ``scan``, segment it and write ``out`` (``.las``, ``.laz`` or ``.ply``) with the
    ``semantic`` and ``classification`` fields (see the module docstring); ``out`` is checked
    before the work starts and appears only when complete."""
    target = check_output(out)
    if target.suffix.lower() not in _LABELLED_SUFFIXES:
        raise InvalidInputError(
            f"{target}: a labelled cloud is written as {', '.join(_LABELLED_SUFFIXES)}; got "
            f"{target.suffix or 'no suffix'}"
        )
    seg = load_segmenter(weights, model=model) if model in SEGMENT_MODELS else None
    if seg is None:
        raise InvalidInputError(
            f"unknown segmenter {model!r}; expected one of {', '.join(SEGMENT_MODELS)}"
        )
    cloud = read_cloud(scan)
    if len(cloud) == 0:
        raise InvalidInputError(f"{scan}: the cloud has no points; give a scan with points")
    t0 = time.perf_counter()
    semantic = seg.predict(cloud)
    seconds = time.perf_counter() - t0
    base = cloud.without_fields(*(n for n in ("semantic", "classification") if n in cloud))
    labelled = base.with_fields(semantic=semantic, classification=classification_codes(semantic))
    write_cloud(labelled, target)
    counts = np.bincount(semantic, minlength=len(SemanticClass))
    return SegmentResult(
        path=target,
        n_points=len(cloud),
        counts={s.name.lower(): int(counts[int(s)]) for s in SemanticClass},
        seconds=seconds,
    )
