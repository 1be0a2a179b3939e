"""What the steps of role assignment share: the caller's options, the tubes' ends, a draft
component and its confidence."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from scaffscan._validate import check_positive, check_range
from scaffscan.detect._role_params import RoleParams
from scaffscan.detect._types import TubeFit
from scaffscan.model import ComponentKind, Tube
from scaffscan.typing import BoolArray, FloatArray

__all__ = ["DraftComponent", "RoleOptions", "TubeSet", "confidence", "slice_evidence"]


@dataclass(frozen=True, kw_only=True)
class RoleOptions:
    """The keyword options of :func:`assign_roles` (see its parameters), checked on creation:
    ``ground_z``, the tilts, ``grid_tolerance`` and ``min_coverage`` are made floats in range."""

    ground_z: float
    max_upright_tilt_deg: float
    max_horizontal_tilt_deg: float
    min_length: float
    min_upright_length: float
    max_foot_height: float
    grid_tolerance: float
    face_inset: float
    level_gap: float
    min_deck_height: float
    mid_rail: tuple[float, float]
    top_rail: tuple[float, float]
    min_coverage: float
    min_points: int

    def __post_init__(self) -> None:
        def put(name: str, value: float) -> None:
            object.__setattr__(self, name, value)

        put("ground_z", float(check_range(self.ground_z, name="ground_z", low=-1e7, high=1e7)))
        for name in ("max_upright_tilt_deg", "max_horizontal_tilt_deg"):
            put(name, check_range(getattr(self, name), name=name, low=0.0, high=45.0))
        put("grid_tolerance", check_positive(self.grid_tolerance, name="grid_tolerance"))
        put(
            "min_coverage",
            check_range(self.min_coverage, name="min_coverage", low=1e-6, high=1.0),
        )


@dataclass(frozen=True, eq=False)
class TubeSet:
    """The input tubes with their ends low end first, and their classes by tilt.

    ``lo``, ``hi``, ``vec`` (= ``hi - lo``) and ``mid`` have shape (n, 3), ``length`` (n,);
    ``vertical``, ``horizontal``, ``inclined`` and ``long_enough`` are boolean (n,) masks.
    """

    fits: list[TubeFit]
    lo: FloatArray
    hi: FloatArray
    vec: FloatArray
    length: FloatArray
    mid: FloatArray
    vertical: BoolArray
    horizontal: BoolArray
    inclined: BoolArray
    long_enough: BoolArray

    @classmethod
    def of(cls, tubes: Sequence[TubeFit], opts: RoleOptions) -> TubeSet:
        """The tubes (a non-empty sequence) classed by the options' tilt limits (degrees from
        the vertical, from the horizontal) and ``min_length`` (metres)."""
        start = np.array([t.tube.start for t in tubes])
        end = np.array([t.tube.end for t in tubes])
        low_first = start[:, 2] <= end[:, 2]
        lo = np.where(low_first[:, None], start, end)
        hi = np.where(low_first[:, None], end, start)
        vec = hi - lo
        length = np.linalg.norm(vec, axis=1)
        tilt = np.degrees(np.arccos(np.clip(vec[:, 2] / length, -1.0, 1.0)))
        vertical = tilt <= opts.max_upright_tilt_deg
        horizontal = tilt >= 90.0 - opts.max_horizontal_tilt_deg
        return cls(
            fits=list(tubes),
            lo=lo,
            hi=hi,
            vec=vec,
            length=length,
            mid=(lo + hi) / 2,
            vertical=vertical,
            horizontal=horizontal,
            inclined=~vertical & ~horizontal,
            long_enough=length >= opts.min_length,
        )


@dataclass
class DraftComponent:
    """A component before its id: ``key`` orders the components of one kind for numbering."""

    kind: ComponentKind
    shape: Tube
    n_points: int
    confidence: float
    bay: str | None
    lift: int | None
    attrs: dict[str, Any]
    key: tuple[Any, ...]


def confidence(
    n_points: float, rms: float, valid: float, coverage: float, params: RoleParams
) -> float:
    """Evidence in [0, 1]: enough points, a tight fit, plausible slices, the span covered."""
    pts = 1.0 - np.exp(-n_points / params.confidence_points)
    fit = 1.0 / (1.0 + (rms / params.confidence_rms) ** 2)
    return float(
        np.clip(pts * fit * valid * min(1.0, coverage / params.confidence_coverage), 0.0, 1.0)
    )


def slice_evidence(fit: TubeFit) -> tuple[float, float]:
    """A tube's fit residual (metres) and the share of its slices whose circle was plausible."""
    valid = fit.n_valid_slices / fit.n_slices if fit.n_slices > 0 else 1.0
    return float(fit.rms), float(valid)
