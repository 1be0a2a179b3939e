"""Registration: a design aligned to a scan (uprights from slices, a pair search, ICP on the
members), and station scans registered into one survey (no initial pose needed)."""

from scaffscan.register._align import Alignment, AlignmentFailure, align_design, mirror_model
from scaffscan.register._params import AlignParams, UprightParams
from scaffscan.register._station_params import StationParams
from scaffscan.register._stations import (
    MIN_STATION_POINTS,
    PairFit,
    Registration,
    UnplacedStation,
    register_stations,
)
from scaffscan.register._uprights import upright_positions

__all__ = [
    "MIN_STATION_POINTS",
    "AlignParams",
    "Alignment",
    "AlignmentFailure",
    "PairFit",
    "Registration",
    "StationParams",
    "UnplacedStation",
    "UprightParams",
    "align_design",
    "mirror_model",
    "register_stations",
    "upright_positions",
]
