"""Design-to-scan alignment: its result types, the mirror image, and the driver (the upright
pair search's distinct candidates refined by ICP on the members' axes, then ranked)."""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from scipy.spatial import cKDTree as KDTree

from scaffscan._units import LENGTH_UNITS
from scaffscan._validate import as_points, check_positive, check_range
from scaffscan.errors import InvalidInputError
from scaffscan.geometry import RigidTransform
from scaffscan.model import (
    Board,
    ScaffoldModel,
    Stair,
    Tube,
)
from scaffscan.register._icp import Target, icp, make_target
from scaffscan.register._pairs import (
    Candidate,
    pair_search,
    refine_on_uprights,
    score_uprights,
    typical_spacing,
    yaw_transform,
)
from scaffscan.register._params import AlignParams
from scaffscan.register._samples import member_samples, model_ground, upright_feet
from scaffscan.typing import FloatArray

__all__ = ["Alignment", "AlignmentFailure", "align_design", "mirror_model"]

_UNIT_RATIOS: tuple[tuple[float, str | None], ...] = (
    (1.0 / LENGTH_UNITS["mm"], "mm"),
    (1.0 / LENGTH_UNITS["cm"], "cm"),
    (10.0, None),  # decimetres: a ratio to recognise, not a unit anyone names
    (1.0 / LENGTH_UNITS["ft"], "ft"),
    (1.0 / LENGTH_UNITS["in"], "in"),
)
"""Design spacing / scan spacing of a design drawn in another unit than metres, and the unit."""


@dataclass(frozen=True)
class Alignment:
    """A design aligned to an as-built model; truthy.

    Attributes
    ----------
    transform : RigidTransform
        Design frame (mirrored first, see :func:`mirror_model`, when ``mirrored``) to the
        as-built model's frame.
    rmse : float
        RMS plan distance of the inlier uprights after refinement, metres.
    member_rmse : float
        RMS distance of the design's member axes from the as-built ones (ICP residual), metres.
    n_inliers, n_design, n_scan : int
        Design uprights within the inlier distance of a scan upright; design uprights; scan
        upright positions used.
    mirrored : bool
        The design fitted only as its mirror image (x -> -x).
    ambiguous : bool
        A clearly different transform (e.g. one bay along a regular grid) fitted as well.
    warnings : tuple of str
        One-line, user-facing.
    """

    transform: RigidTransform
    rmse: float
    member_rmse: float
    n_inliers: int
    n_design: int
    n_scan: int
    mirrored: bool = False
    ambiguous: bool = False
    warnings: tuple[str, ...] = ()

    def __bool__(self) -> bool:
        return True

    def to_dict(self) -> dict[str, Any]:
        """The report.json form: ``transform`` as a 4 x 4 list and the numbers."""
        return {
            "transform": self.transform.matrix.tolist(),
            "rmse": float(self.rmse),
            "member_rmse": float(self.member_rmse),
            "n_inliers": int(self.n_inliers),
            "n_design_uprights": int(self.n_design),
            "n_scan_uprights": int(self.n_scan),
            "mirrored": bool(self.mirrored),
            "ambiguous": bool(self.ambiguous),
            "warnings": list(self.warnings),
        }


@dataclass(frozen=True)
class AlignmentFailure:
    """A design that could not be aligned; falsy (an expected failure is a value).

    ``reason`` is ``"too_few_uprights"``, ``"no_overlap"`` or ``"units"``; ``message`` is one line
    saying what to check. For ``"units"``, ``scale`` is the ratio of the design's upright spacing
    to the scan's (about 1000 for a design in mm, 3.28 for one in feet; below 1 when the design is
    the smaller) and ``units`` the unit the design seems to be in (``"mm"``, ``"cm"``, ``"ft"``,
    ``"in"``; ``None`` where no unit of the CLI's explains the ratio).
    """

    reason: str
    message: str
    n_inliers: int
    n_design: int
    n_scan: int
    scale: float | None = None
    units: str | None = None

    def __bool__(self) -> bool:
        return False

    def to_dict(self) -> dict[str, Any]:
        return {
            "reason": self.reason,
            "message": self.message,
            "n_inliers": int(self.n_inliers),
            "n_design_uprights": int(self.n_design),
            "n_scan_uprights": int(self.n_scan),
            "scale": self.scale,
            "units": self.units,
        }


# ---------------------------------------------------------------------------------------------
# mirror


def _flip(points: FloatArray) -> FloatArray:
    return np.asarray(points * np.array([-1.0, 1.0, 1.0]))


def _mirror_shape(shape: Tube | Board | Stair) -> Tube | Board | Stair:
    if isinstance(shape, Tube):
        return replace(shape, start=_flip(shape.start[None])[0], end=_flip(shape.end[None])[0])
    if isinstance(shape, Board):
        planks = tuple(p for p in (_mirror_shape(p) for p in shape.planks) if isinstance(p, Board))
        return replace(shape, corners=_flip(shape.corners), planks=planks)
    return replace(shape, corners=_flip(shape.corners))


def mirror_model(model: ScaffoldModel) -> ScaffoldModel:
    """The mirror image x -> -x of a model: every component, bay and lift, ids kept.

    A reflection is no rigid motion; a drawing drawn from the other side of the scaffold (or a
    scaffold built mirrored) fits the scan only after it.

    Examples
    --------
    >>> from scaffscan.model import Component
    >>> m = ScaffoldModel([Component("U1", "upright", Tube([2, 1, 0], [2, 1, 3]))])
    >>> mirror_model(m)["U1"].shape.start.tolist()
    [-2.0, 1.0, 0.0]
    """
    comps = tuple(replace(c, shape=_mirror_shape(c.shape)) for c in model.components)
    bays = tuple(replace(b, corners=_flip(b.corners)) for b in model.bays)
    return replace(model, components=comps, bays=bays)


# ---------------------------------------------------------------------------------------------
# candidates and their refinement


def _apart(a: RigidTransform, b: RigidTransform, corners: FloatArray, params: AlignParams) -> bool:
    """Clearly different transforms: the design's corners move more than ``distinct_shift``
    apart, or turn more than ``distinct_deg``."""
    shift = float(np.linalg.norm(a.apply(corners) - b.apply(corners), axis=1).max())
    return shift > params.distinct_shift or (a.inverse() @ b).angle_deg > params.distinct_deg


def _bbox_corners(p: FloatArray) -> FloatArray:
    lo, hi = p.min(axis=0), p.max(axis=0)
    g = np.array(np.meshgrid([0, 1], [0, 1], [0, 1], indexing="ij")).reshape(3, -1).T
    return np.asarray(lo + g * (hi - lo))


@dataclass(frozen=True, eq=False)
class _Fit:
    """One refined candidate, ranked by :meth:`key` (inliers, then agreement, then RMSE)."""

    transform: RigidTransform
    n_inliers: int
    rmse: float
    agreement: float  # fraction of design samples with an as-built sample within the last gate
    member_rmse: float

    def key(self) -> tuple[int, float, float]:
        return (self.n_inliers, self.agreement, -self.rmse)


def _align_one(
    design: ScaffoldModel,
    s2: FloatArray,
    tree: KDTree,
    dst: Target | None,
    *,
    ground_z: float,
    inlier: float,
    params: AlignParams,
) -> list[_Fit]:
    """Refined candidate fits of one design (proper or mirrored), best first."""
    d_feet = upright_feet(design, merge=params.foot_merge)
    tz = float(ground_z) - model_ground(design, d_feet)
    cands = pair_search(d_feet[:, :2], s2, inlier, tz, tree, params)
    if not cands:
        return []
    kept, n_kept = _distinct_candidates(cands, _bbox_corners(d_feet), params)
    src = member_samples(design, params.design_step)
    if dst is not None and len(kept) > params.n_refine:
        kept = _preranked(kept, n_kept, src.xyz[:: params.coarse_every], dst, params)
    fits: list[_Fit] = []
    for T in kept:
        T = refine_on_uprights(T, d_feet, s2, tree, inlier, params)
        if dst is None:
            fits.append(_Fit(T, *score_uprights(T, d_feet, tree, inlier)[:2], 0.0, float("inf")))
            continue
        T, agree, mrms = icp(T, src, dst, params)
        n, rmse, _ = score_uprights(T, d_feet, tree, inlier)
        fits.append(_Fit(T, n, rmse, agree, mrms))
    fits.sort(key=lambda f: f.key(), reverse=True)
    return fits


def _distinct_candidates(
    cands: list[Candidate],
    corners: FloatArray,
    params: AlignParams,
) -> tuple[list[RigidTransform], list[int]]:
    """The clearly distinct candidates near the best's inlier count, best first (at most
    ``n_prescore``), and their inlier counts."""
    best_n = cands[0][0]
    floor_n = best_n - max(params.floor_min, int(np.ceil(params.floor_fraction * best_n)))
    kept: list[RigidTransform] = []
    n_kept: list[int] = []
    for n, _, (th, tx, ty, tz_) in cands:
        if n < floor_n or len(kept) >= params.n_prescore:
            break
        T = yaw_transform(th, np.array([tx, ty]), tz_)
        if all(_apart(T, k, corners, params) for k in kept):
            kept.append(T)
            n_kept.append(n)
    return kept, n_kept


def _preranked(
    kept: list[RigidTransform],
    n_kept: list[int],
    coarse: FloatArray,
    dst: Target,
    params: AlignParams,
) -> list[RigidTransform]:
    """The ``n_refine`` best candidates by inliers, then by the coarse design samples'
    (m, 3) agreement with the as-built members, before any ICP."""
    pre = []
    for T in kept:
        q = T.apply(coarse) - dst.centre
        gate = params.prescore_gate
        dist, _ = dst.tree.query(np.ascontiguousarray(q), k=1, distance_upper_bound=gate)
        pre.append(float(np.mean(dist < gate)))
    order = sorted(range(len(kept)), key=lambda i: (n_kept[i], pre[i]), reverse=True)
    return [kept[i] for i in order[: params.n_refine]]


def _best_fits(
    design: ScaffoldModel,
    as_built: ScaffoldModel,
    s2: FloatArray,
    *,
    ground_z: float,
    inlier: float,
    allow_mirror: bool,
    params: AlignParams,
) -> tuple[list[_Fit], bool]:
    """The design's refined fits, best first; or its mirror image's, where that fits clearly
    better (more inlier uprights, or as many and a better member agreement), and ``True``."""
    tree = KDTree(s2)
    ab = member_samples(as_built, params.scan_step)
    dst = make_target(ab, ab.xyz.mean(axis=0)) if len(ab.xyz) else None
    fits = _align_one(design, s2, tree, dst, ground_z=ground_z, inlier=inlier, params=params)
    if allow_mirror:
        mdesign = mirror_model(design)
        mfits = _align_one(mdesign, s2, tree, dst, ground_z=ground_z, inlier=inlier, params=params)
        if mfits and (
            not fits
            or mfits[0].n_inliers > fits[0].n_inliers
            or (
                mfits[0].n_inliers == fits[0].n_inliers
                and mfits[0].agreement > fits[0].agreement + params.mirror_margin
            )
        ):
            return mfits, True
    return fits, False


def _units_check(sd: float, ss: float, params: AlignParams) -> tuple[float, str | None] | None:
    ratio = sd / ss
    for f, unit in _UNIT_RATIOS:
        for g, name in ((f, unit), (1.0 / f, None)):
            if abs(np.log(ratio / g)) < params.unit_tolerance:
                return g, name
    return None


def _describe(T: RigidTransform, ref: RigidTransform, centre: FloatArray) -> str:
    a = T.apply(centre[None])[0]
    b = ref.apply(centre[None])[0]
    dx, dy = (a - b)[:2]
    ang = (ref.inverse() @ T).angle_deg
    return f"shifted by ({dx:+.2f}, {dy:+.2f}) m and turned {ang:.1f} deg from the chosen one"


def align_design(
    design: ScaffoldModel,
    as_built: ScaffoldModel,
    *,
    uprights: FloatArray | None = None,
    ground_z: float = 0.0,
    inlier_distance: float = 0.1,
    min_inliers: int = 4,
    min_fraction: float = 0.3,
    allow_mirror: bool = True,
    params: AlignParams | None = None,
) -> Alignment | AlignmentFailure:
    """Align a design to an as-built model (and the uprights seen in its scan).

    Both are levelled (z up). The design's uprights (their feet, in plan) are matched to the
    scan's: every pair of design uprights against every pair of scan uprights of the same length
    gives a yaw and a translation (the design-compliance study's exhaustive search, through a
    sorted pair-length index, with a seeded random sample when the candidates are very many),
    scored by the design uprights that land within ``inlier_distance`` of a scan upright, ties
    broken by RMSE. The best distinct candidates are refined by ICP on all members (point-to-line
    on tube axes and stair stringers, point-to-plane on boards, with a shrinking gate:
    ``AlignParams.gates``), then ranked by inlier uprights, member agreement (the fraction of the
    design's axis samples with as-built ones within the last gate) and RMSE. The design's z
    offset starts at ``ground_z`` minus the design's ground (its lowest geometry) and is refined
    by the ICP.

    Parameters
    ----------
    design : ScaffoldModel
        The design in its own frame, metres.
    as_built : ScaffoldModel
        The detected scaffold (the pipeline's local levelled frame).
    uprights : array_like of shape (k, 2), optional
        Upright plan positions seen in the scan (:func:`upright_positions`), merged with the
        as-built uprights' feet (a foot within ``inlier_distance`` of one of these counts once).
    ground_z : float
        Ground level in the as-built frame, metres.
    inlier_distance : float
        A design upright within this plan distance of a scan upright is an inlier, metres.
    min_inliers : int
    min_fraction : float
        The best fit must have at least ``min_inliers`` inliers and ``min_fraction`` of the
        design's uprights; otherwise the design does not fit (``AlignmentFailure``).
    allow_mirror : bool
        Also try the design's mirror image (x -> -x); it is taken only where it fits clearly
        better (more inlier uprights, or a clearly better member agreement).
    params : AlignParams, optional
        The search's, refinement's and ranking's thresholds; default ``AlignParams()``.

    Returns
    -------
    Alignment or AlignmentFailure
        A falsy ``AlignmentFailure`` where the design has too few uprights, seems to be in other
        units, or fits nowhere.

    Examples
    --------
    >>> from scaffscan.model import Component, Tube
    >>> pos = [(0, 0), (2, 0), (4, 0), (0, 1), (2, 1), (4.5, 1)]
    >>> up = [Component(f"U{i}", "upright", Tube([*p, 0], [*p, 4])) for i, p in enumerate(pos)]
    >>> design = ScaffoldModel(up)
    >>> T = RigidTransform.from_yaw_deg(30, translation=[5.0, -2.0, 0.0])
    >>> a = align_design(design, design.transformed(T))
    >>> a.n_inliers, np.allclose(a.transform.matrix, T.matrix, atol=1e-6)
    (6, True)
    """
    p = _check_params(params)
    inl = check_positive(inlier_distance, name="inlier_distance")
    frac = check_range(min_fraction, name="min_fraction", low=0.0, high=1.0)
    if int(min_inliers) < 1:
        raise InvalidInputError(f"min_inliers must be >= 1; got {min_inliers}")
    gz = float(ground_z)
    if not np.isfinite(gz):
        raise InvalidInputError(f"ground_z must be finite; got {ground_z!r}")
    d_feet = upright_feet(design, merge=p.foot_merge)
    s2 = _scan_uprights(as_built, uprights, inlier=inl, params=p)
    nd, ns = len(d_feet), len(s2)
    if nd < p.min_uprights or ns < p.min_uprights:
        return _too_few_uprights(nd, ns, p)
    sd, ss = typical_spacing(d_feet[:, :2]), typical_spacing(s2)
    units = _units_check(sd, ss, p) if ss > 0 and sd > 0 else None
    if units is not None and (units[0] >= p.unit_ratio_high or units[0] <= p.unit_ratio_low):
        return _units_failure(units, sd, ss, nd, ns)
    fits, mirrored = _best_fits(
        design, as_built, s2, ground_z=gz, inlier=inl, allow_mirror=allow_mirror, params=p
    )
    need = max(int(min_inliers), int(np.ceil(frac * nd)))
    best_n = fits[0].n_inliers if fits else 0
    if best_n < need:
        if units is not None:
            return _units_failure(units, sd, ss, nd, ns)
        return _no_overlap(best_n, need, inl, nd, ns)
    return _alignment(design, fits, mirrored, nd, ns, p)


def _check_params(params: object) -> AlignParams:
    if params is None:
        return AlignParams()
    if not isinstance(params, AlignParams):
        raise InvalidInputError(f"params must be an AlignParams; got {type(params).__name__}")
    return params


def _scan_uprights(
    as_built: ScaffoldModel,
    uprights: FloatArray | None,
    *,
    inlier: float,
    params: AlignParams,
) -> FloatArray:
    """The scan's upright plan positions (k, 2): those ``uprights`` seen in the scan, then the
    as-built uprights' feet farther than ``inlier`` from all of them."""
    s_list = upright_feet(as_built, merge=params.foot_merge)[:, :2]
    if uprights is not None:
        given = as_points(uprights, dim=2, name="uprights")
        if len(given) and len(s_list):
            dist, _ = KDTree(np.ascontiguousarray(given)).query(np.ascontiguousarray(s_list), k=1)
            s_list = s_list[dist > inlier]
        s_list = np.concatenate([given, s_list]) if len(s_list) else given
    return np.ascontiguousarray(s_list, dtype=np.float64)


def _alignment(
    design: ScaffoldModel,
    fits: list[_Fit],
    mirrored: bool,
    nd: int,
    ns: int,
    params: AlignParams,
) -> Alignment:
    """The best fit as an :class:`Alignment`, with a warning where it is mirrored and where a
    clearly different fit ties it."""
    best = fits[0]
    warnings: list[str] = []
    if mirrored:
        warnings.append(
            "the design fits only mirrored (x -> -x): the drawing may be drawn from the other "
            "side, or the scaffold was built mirrored"
        )
    feet = upright_feet(mirror_model(design) if mirrored else design, merge=params.foot_merge)
    ambiguity = _ambiguity(fits, _bbox_corners(feet), params)
    if ambiguity is not None:
        warnings.append(ambiguity)
    return Alignment(
        transform=best.transform,
        rmse=best.rmse,
        member_rmse=best.member_rmse,
        n_inliers=best.n_inliers,
        n_design=nd,
        n_scan=ns,
        mirrored=mirrored,
        ambiguous=ambiguity is not None,
        warnings=tuple(warnings),
    )


def _ambiguity(fits: list[_Fit], corners: FloatArray, params: AlignParams) -> str | None:
    """The warning where a clearly different fit (the design's box ``corners`` (8, 3) moved
    apart) has as many inliers and about the best's member agreement; else ``None``."""
    best = fits[0]
    for alt in fits[1:]:
        if (
            alt.n_inliers >= best.n_inliers
            and alt.agreement >= best.agreement - params.agreement_tie
            and _apart(alt.transform, best.transform, corners, params)
        ):
            where = _describe(alt.transform, best.transform, corners.mean(axis=0))
            return (
                f"the alignment is ambiguous: the design fits as well {where} (a regular grid "
                "seen only in part); check the design's position"
            )
    return None


def _too_few_uprights(nd: int, ns: int, params: AlignParams) -> AlignmentFailure:
    which = "design" if nd < params.min_uprights else "scan"
    return AlignmentFailure(
        reason="too_few_uprights",
        message=(
            f"cannot align the design: the {which} has {min(nd, ns)} uprights (at least "
            f"{params.min_uprights} needed); check that the design holds uprights and that the "
            "scan shows the scaffold's uprights"
        ),
        n_inliers=0,
        n_design=nd,
        n_scan=ns,
    )


def _no_overlap(best_n: int, need: int, inlier: float, nd: int, ns: int) -> AlignmentFailure:
    return AlignmentFailure(
        reason="no_overlap",
        message=(
            f"the design does not fit the scan: at best {best_n} of {nd} design uprights "
            f"land within {inlier * 100:.0f} cm of a scan upright (at least {need} needed); "
            "check that the design is of this scaffold and in metres"
        ),
        n_inliers=best_n,
        n_design=nd,
        n_scan=ns,
    )


def _units_failure(
    units: tuple[float, str | None], sd: float, ss: float, nd: int, ns: int
) -> AlignmentFailure:
    scale, unit = units
    if scale > 1 and unit is not None:
        hint = f"the design seems to be in {unit}: pass --design-units {unit}"
    elif scale > 1:
        hint = f"the design seems to be {scale:.0f}x too large: check its units"
    else:
        hint = (
            f"the design seems {1 / scale:.4g}x too small: check its units and the scan's (--units)"
        )
    return AlignmentFailure(
        reason="units",
        message=(
            f"the design's uprights stand {sd:.3g} apart, the scan's {ss:.3g} m (ratio "
            f"{sd / ss:.4g}); {hint}"
        ),
        n_inliers=0,
        n_design=nd,
        n_scan=ns,
        scale=float(scale),
        units=unit,
    )
