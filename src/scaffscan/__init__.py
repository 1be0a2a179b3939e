"""scaffscan: inspect steel scaffolds from 3D scans.

>>> import scaffscan
>>> cloud = scaffscan.PointCloud([[0.0, 0.0, 0.0]])
>>> len(cloud)
1
"""

from scaffscan._version import __version__
from scaffscan.cloud import PointCloud
from scaffscan.errors import (
    InvalidInputError,
    MissingDependencyError,
    MissingFieldError,
    ScaffscanError,
    UnsupportedFormatError,
)
from scaffscan.io import read_cloud, read_report, write_cloud, write_report
from scaffscan.model import Component, ComponentKind, Finding, Report, ScaffoldModel
from scaffscan.pipeline import inspect, simulate

__all__ = [
    "Component",
    "ComponentKind",
    "Finding",
    "InvalidInputError",
    "MissingDependencyError",
    "MissingFieldError",
    "PointCloud",
    "Report",
    "ScaffoldModel",
    "ScaffscanError",
    "UnsupportedFormatError",
    "__version__",
    "inspect",
    "read_cloud",
    "read_report",
    "simulate",
    "write_cloud",
    "write_report",
]
