"""Geometric primitives, fits and rigid transforms. Knows nothing of scaffolds."""

from scaffscan.geometry._distance import segment_distance
from scaffscan.geometry._fit import (
    Circle2D,
    FitFailure,
    Line,
    Plane,
    fit_circle,
    fit_line,
    fit_plane,
)
from scaffscan.geometry._frame import perpendicular_frame
from scaffscan.geometry._plan_boxes import near_plan_boxes
from scaffscan.geometry._raycast import RayCaster, SceneMesh
from scaffscan.geometry._transform import RigidTransform, rotation_matrix

__all__ = [
    "Circle2D",
    "FitFailure",
    "Line",
    "Plane",
    "RayCaster",
    "RigidTransform",
    "SceneMesh",
    "fit_circle",
    "fit_line",
    "fit_plane",
    "near_plan_boxes",
    "perpendicular_frame",
    "rotation_matrix",
    "segment_distance",
]
