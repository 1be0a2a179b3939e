"""Bird's-eye views of scaffold scans: rasters, units judged safe / unsafe / not observed,
live map sources and patrol helpers (the robot-dog study, built in two stages).

Rasters (:func:`render_bev`, :class:`BevAccumulator`) keep density, highest and lowest point
and a 64-slice occupancy word a pixel, with their pixel <-> metre transform (:class:`BevGrid`).
Units come from the as-built bays (:func:`units_from_bays`) or from the raster
(:func:`detect_units`), and :func:`judge_units` gives each a verdict from what the map shows;
:func:`classify_units` then runs the learned stage, a small CNN on each lift's crop
(:func:`lift_crops`), with the geometric verdict kept as the safety check.
"""

from scaffscan.bev._classify import (
    LIFT_CLASSES,
    ClassifierVerdict,
    UnitClassifier,
    classifier_disagreements,
    classify_units,
    default_classifier,
)
from scaffscan.bev._crops import CROP_SHAPE, N_CHANNELS, lift_crops
from scaffscan.bev._draw import STATUS_COLOURS, draw_bev, write_atomic, write_png
from scaffscan.bev._find_units import detect_units, find_uprights
from scaffscan.bev._grid import BevGrid
from scaffscan.bev._params import BevParams
from scaffscan.bev._patrol import (
    ARRIVAL_RADIUS,
    WAYPOINT_EVERY,
    arrived,
    read_route,
    read_trajectory,
    record_waypoints,
    replay_route,
)
from scaffscan.bev._raster import N_SLICES, BevAccumulator, BevImage, render_bev
from scaffscan.bev._sources import (
    BAG_SUFFIXES,
    SNAPSHOT_SUFFIXES,
    BagCloud,
    decode_pointcloud2,
    is_bag,
    latest_snapshot,
    read_bag_clouds,
)
from scaffscan.bev._train import TrainResult, simulated_lift_crops, train_unit_classifier
from scaffscan.bev._units import (
    LiftState,
    Unit,
    UnitStatus,
    judge_units,
    site_levels,
    units_from_bays,
)

__all__ = [
    "ARRIVAL_RADIUS",
    "BAG_SUFFIXES",
    "CROP_SHAPE",
    "LIFT_CLASSES",
    "N_CHANNELS",
    "N_SLICES",
    "SNAPSHOT_SUFFIXES",
    "STATUS_COLOURS",
    "WAYPOINT_EVERY",
    "BagCloud",
    "BevAccumulator",
    "BevGrid",
    "BevImage",
    "BevParams",
    "ClassifierVerdict",
    "LiftState",
    "TrainResult",
    "Unit",
    "UnitClassifier",
    "UnitStatus",
    "arrived",
    "classifier_disagreements",
    "classify_units",
    "decode_pointcloud2",
    "default_classifier",
    "detect_units",
    "draw_bev",
    "find_uprights",
    "is_bag",
    "judge_units",
    "latest_snapshot",
    "lift_crops",
    "read_bag_clouds",
    "read_route",
    "read_trajectory",
    "record_waypoints",
    "render_bev",
    "replay_route",
    "simulated_lift_crops",
    "site_levels",
    "train_unit_classifier",
    "units_from_bays",
    "write_atomic",
    "write_png",
]
