"""The one orchestrator: plain calls, top to bottom.

Each function here is a job a user runs; the CLI is a thin shell over them. One module a job:
simulated scans (``_simulate``), designs (``_design``), inspection (``_inspect``), the
bird's-eye monitor (``_bev``), change since the last inspection (``_changes``), station scans
registered into one cloud (``_register``), large sites in tiles (``_tiled``; on Dask:
``_dask``) and the built-in example (``_demo``).
"""

from scaffscan.pipeline._bev import (
    BEV_SCHEMA,
    BevResult,
    LiveMap,
    WatchUpdate,
    bev,
    bev_file,
    train_bev,
    watch,
    write_bev,
)
from scaffscan.pipeline._changes import diff, report_scan, with_changes, write_changes
from scaffscan.pipeline._common import UNITS, DesignInput, Progress, Scanner
from scaffscan.pipeline._dask import dask_runner
from scaffscan.pipeline._demo import DemoResult, demo
from scaffscan.pipeline._describe import CloudSummary, describe_cloud
from scaffscan.pipeline._design import PlannedDesign, design, read_design, read_designs
from scaffscan.pipeline._evaluate import evaluate_report
from scaffscan.pipeline._inspect import MIN_POINTS, inspect
from scaffscan.pipeline._inspect_file import inspect_file
from scaffscan.pipeline._outputs import (
    ALL_FORMATS,
    FILE_NAMES,
    NEEDS_CLOUD,
    check_out_dir,
    parse_formats,
    write_output,
    write_outputs,
)
from scaffscan.pipeline._register import register, registered_stations, station_scans
from scaffscan.pipeline._segment import (
    SEGMENT_MODELS,
    TRAIN_SCENES,
    SegmentResult,
    classification_codes,
    segment,
    segment_file,
    train_segmenter,
    training_scene,
    write_trained,
)
from scaffscan.pipeline._simulate import (
    SyntheticScan,
    simulate,
    stations_path_for,
    synth,
    trajectory_path_for,
    truth_path_for,
    write_synthetic,
)
from scaffscan.pipeline._stations import (
    MAX_TRAJECTORY_STATIONS,
    STATION_SOURCES,
    TRAJECTORY_SPACING,
    StationSource,
    carried_stations,
    poses_path_for,
    resolve_stations,
    stations_line,
    trajectory_stations,
    write_poses,
)
from scaffscan.pipeline._tiled import (
    TILE_OVERLAP,
    Tile,
    TileJob,
    inspect_tile,
    inspect_tiled,
    plan_tiles,
    run_here,
)

__all__ = [
    "ALL_FORMATS",
    "BEV_SCHEMA",
    "FILE_NAMES",
    "MAX_TRAJECTORY_STATIONS",
    "MIN_POINTS",
    "NEEDS_CLOUD",
    "SEGMENT_MODELS",
    "STATION_SOURCES",
    "TILE_OVERLAP",
    "TRAIN_SCENES",
    "TRAJECTORY_SPACING",
    "UNITS",
    "BevResult",
    "CloudSummary",
    "DemoResult",
    "DesignInput",
    "LiveMap",
    "PlannedDesign",
    "Progress",
    "Scanner",
    "SegmentResult",
    "StationSource",
    "SyntheticScan",
    "Tile",
    "TileJob",
    "WatchUpdate",
    "bev",
    "bev_file",
    "carried_stations",
    "check_out_dir",
    "classification_codes",
    "dask_runner",
    "demo",
    "describe_cloud",
    "design",
    "diff",
    "evaluate_report",
    "inspect",
    "inspect_file",
    "inspect_tile",
    "inspect_tiled",
    "parse_formats",
    "plan_tiles",
    "poses_path_for",
    "read_design",
    "read_designs",
    "register",
    "registered_stations",
    "report_scan",
    "resolve_stations",
    "run_here",
    "segment",
    "segment_file",
    "simulate",
    "station_scans",
    "stations_line",
    "stations_path_for",
    "synth",
    "train_bev",
    "train_segmenter",
    "training_scene",
    "trajectory_path_for",
    "trajectory_stations",
    "truth_path_for",
    "watch",
    "with_changes",
    "write_bev",
    "write_changes",
    "write_output",
    "write_outputs",
    "write_poses",
    "write_synthetic",
    "write_trained",
]
