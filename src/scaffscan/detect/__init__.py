"""As-built extraction: levelling, tubes, roles, bays and lifts, platforms, toe-boards, stairs."""

from scaffscan.detect._base_plate_params import BasePlateParams
from scaffscan.detect._base_plates import detect_base_plates
from scaffscan.detect._bay_grid import GridCompletion, complete_bays
from scaffscan.detect._bays import BayParams, detect_bays
from scaffscan.detect._blind_spots import infer_stations
from scaffscan.detect._coverage import ZONES, observe_bays
from scaffscan.detect._coverage_params import CoverageParams
from scaffscan.detect._features import Features, point_features, spatial_order
from scaffscan.detect._level import level_cloud
from scaffscan.detect._level_jacks import (
    BaseJack,
    base_jacks,
    frame_ground,
    ground_under,
    trim_to_foot,
)
from scaffscan.detect._level_params import LevelParams
from scaffscan.detect._level_reference import LEVEL_MODES, LevelRecord
from scaffscan.detect._platform_params import PlatformParams
from scaffscan.detect._platforms import deck_coverage, detect_platforms, fill_lifts
from scaffscan.detect._role_grid import facade_frame
from scaffscan.detect._role_params import RoleParams
from scaffscan.detect._roles import assign_roles
from scaffscan.detect._scanner_position import ScannerParams, locate_scanner
from scaffscan.detect._sheet_bays import SheetBayParams, SheetBays, bays_behind_sheets
from scaffscan.detect._sheeting import sheeting_components
from scaffscan.detect._stair_params import StairParams
from scaffscan.detect._stairs import detect_stairs, fill_stairs, stair_doubts
from scaffscan.detect._surface_params import SurfaceParams
from scaffscan.detect._surfaces import Surface, find_surfaces, mask_surfaces
from scaffscan.detect._toe_board_params import ToeBoardParams
from scaffscan.detect._toe_boards import detect_toe_boards
from scaffscan.detect._tube_params import TubeParams
from scaffscan.detect._tubes import detect_tubes
from scaffscan.detect._types import Levelled, TubeFit

__all__ = [
    "LEVEL_MODES",
    "ZONES",
    "BaseJack",
    "BasePlateParams",
    "BayParams",
    "CoverageParams",
    "Features",
    "GridCompletion",
    "LevelParams",
    "LevelRecord",
    "Levelled",
    "PlatformParams",
    "RoleParams",
    "ScannerParams",
    "SheetBayParams",
    "SheetBays",
    "StairParams",
    "Surface",
    "SurfaceParams",
    "ToeBoardParams",
    "TubeFit",
    "TubeParams",
    "assign_roles",
    "base_jacks",
    "bays_behind_sheets",
    "complete_bays",
    "deck_coverage",
    "detect_base_plates",
    "detect_bays",
    "detect_platforms",
    "detect_stairs",
    "detect_toe_boards",
    "detect_tubes",
    "facade_frame",
    "fill_lifts",
    "fill_stairs",
    "find_surfaces",
    "frame_ground",
    "ground_under",
    "infer_stations",
    "level_cloud",
    "locate_scanner",
    "mask_surfaces",
    "observe_bays",
    "point_features",
    "sheeting_components",
    "spatial_order",
    "stair_doubts",
    "trim_to_foot",
]
