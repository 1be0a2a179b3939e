"""Design-to-scan alignment: uprights from slices, a pair search, ICP on the members."""

from scaffscan.register._align import Alignment, AlignmentFailure, align_design, mirror_model
from scaffscan.register._params import AlignParams, UprightParams
from scaffscan.register._uprights import upright_positions

__all__ = [
    "AlignParams",
    "Alignment",
    "AlignmentFailure",
    "UprightParams",
    "align_design",
    "mirror_model",
    "upright_positions",
]
