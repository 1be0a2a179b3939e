"""Read and write point clouds (LAS/LAZ, PLY, PCD, E57, text) and ``report.json`` files; read
TOML data files (rule packs) and scanner station positions.

One private module per format, registered by suffix in ``_registry``. Every reader checks the
file's header against its size before allocating or looping, rejects NaN / Inf coordinates and
turns a library's error, a native panic included, into an
:class:`~scaffscan.errors.InvalidInputError` whose message starts with the file name (the reader
contract, ``docs/formats.md``); when a library fails the registry tries the format's next one.
Every writer writes to a temporary file and moves it into place.

>>> cloud_format("scan.PLY"), "e57" in SUPPORTED_FORMATS
('ply', True)
"""

from scaffscan.io._chunks import CHUNK_POINTS, read_chunks
from scaffscan.io._common import PlanarCloudError
from scaffscan.io._e57 import read_e57_poses, write_e57_stations
from scaffscan.io._registry import SUPPORTED_FORMATS, cloud_format, read_cloud, write_cloud
from scaffscan.io._report import read_report, write_report
from scaffscan.io._stations import read_stations, write_stations
from scaffscan.io._toml import read_toml

__all__ = [
    "CHUNK_POINTS",
    "SUPPORTED_FORMATS",
    "PlanarCloudError",
    "cloud_format",
    "read_chunks",
    "read_cloud",
    "read_e57_poses",
    "read_report",
    "read_stations",
    "read_toml",
    "write_cloud",
    "write_e57_stations",
    "write_report",
    "write_stations",
]
