"""Semantic segmentation: the class of every point (background, vertical, horizontal, platform,
stair, raker, bracing), from features of the cloud and a learned classifier."""

from scaffscan.segment._classical import N_CLASSES, ClassicalSegmenter, Segmenter
from scaffscan.segment._features import (
    Voxels,
    covariance_features,
    feature_names,
    voxel_features,
    voxelize,
)
from scaffscan.segment._params import SegmentParams
from scaffscan.segment._scores import SegmentScores, segment_scores
from scaffscan.segment._shipped import (
    FORMAT,
    MODELS,
    load_segmenter,
    save_segmenter,
    segmenter_info,
)

__all__ = [
    "FORMAT",
    "MODELS",
    "N_CLASSES",
    "ClassicalSegmenter",
    "SegmentParams",
    "SegmentScores",
    "Segmenter",
    "Voxels",
    "covariance_features",
    "feature_names",
    "load_segmenter",
    "save_segmenter",
    "segment_scores",
    "segmenter_info",
    "voxel_features",
    "voxelize",
]
