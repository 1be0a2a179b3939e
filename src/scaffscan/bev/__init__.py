"""Bird's-eye views of scaffold scans: rasters, units judged safe / unsafe / not observed,
live map sources and patrol helpers (the robot-dog study, built in two stages).

Rasters (:func:`render_bev`, :class:`BevAccumulator`) keep density, highest and lowest point
and a 64-slice occupancy word a pixel, with their pixel <-> metre transform (:class:`BevGrid`).
Units come from the as-built bays (:func:`units_from_bays`) or from the raster
(:func:`detect_units`), and :func:`judge_units` gives each a verdict from what the map shows.
"""

from scaffscan.bev._draw import STATUS_COLOURS, draw_bev, write_atomic, write_png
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
from scaffscan.bev._units import (
    LiftState,
    Unit,
    UnitStatus,
    detect_units,
    find_uprights,
    judge_units,
    site_levels,
    units_from_bays,
)

__all__ = [
    "ARRIVAL_RADIUS",
    "BAG_SUFFIXES",
    "N_SLICES",
    "SNAPSHOT_SUFFIXES",
    "STATUS_COLOURS",
    "WAYPOINT_EVERY",
    "BagCloud",
    "BevAccumulator",
    "BevGrid",
    "BevImage",
    "BevParams",
    "LiftState",
    "Unit",
    "UnitStatus",
    "arrived",
    "decode_pointcloud2",
    "detect_units",
    "draw_bev",
    "find_uprights",
    "is_bag",
    "judge_units",
    "latest_snapshot",
    "read_bag_clouds",
    "read_route",
    "read_trajectory",
    "record_waypoints",
    "render_bev",
    "replay_route",
    "site_levels",
    "units_from_bays",
    "write_atomic",
    "write_png",
]
