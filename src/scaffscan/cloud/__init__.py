"""PointCloud and array operations on clouds."""

from scaffscan.cloud._fields import FIELDS, FieldSpec
from scaffscan.cloud._ops import nearest_spacing, voxel_downsample
from scaffscan.cloud._pointcloud import PointCloud

__all__ = ["FIELDS", "FieldSpec", "PointCloud", "nearest_spacing", "voxel_downsample"]
