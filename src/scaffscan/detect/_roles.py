"""Roles of detected tubes: uprights, ledgers, transoms, guardrails, braces and rakers.

The detector hands over straight tubes with no meaning. This stage finds the scaffold's grid in
them and gives every tube its trade role:

1. **Façade frame.** The façade direction is the principal axis of the uprights in plan (or, where
   they do not show one, the length-weighted mean direction of the horizontals modulo 180°), refined
   by the horizontals running along or across it; see :func:`facade_frame`. Its sign is chosen to
   point towards +x. The across direction points from the inner upright line (the wall side) to the
   outer one: the line with more horizontals along it is the outer one (it carries the guardrails as
   well as the ledgers).
2. **Uprights.** Tubes within ``max_upright_tilt_deg`` of the vertical, grouped in plan by their
   axes extended to the ground (fragments and stacked standards of one column fall together). A
   group is an upright column when its lowest tube starts within ``max_foot_height`` of the ground
   (where no foot was seen anywhere, when its tubes total ``min_upright_length``); any other group
   only when it stands on an upright line or column of those: at a node of the grid (on both) as a
   fragment of a standard, on a line or a column only as a column whose foot was not seen, when its
   tubes total ``min_upright_length`` (a stair's stringers meeting the next flight's at a landing
   stack up into a short vertical near an upright line; isolated verticals off the grid, such as a
   person standing on a deck, are left out). Collinear pieces of one column
   (``RoleParams.upright_piece_deg``, ``upright_piece_offset``, ``upright_piece_gap``) are one
   upright, as the standard is one member. A tilted upright stays an upright: its tilt is a finding
   for the rules, not a change of role. Upright lines (across) and columns (along) are 1-D clusters
   of the column bases.
3. **Levels.** Horizontal tubes are clustered by height; only tubes on the grid (an upright line or
   column) make a level, and a level within ``RoleParams.shadow_gap`` of one with more tube length
   on the grid is its shadow (a deck edge or toe-board fitted as a tube) and left out. A level is a
   ledger level where a tube crosses between the lines at an inner column (end guardrails only
   stand at the end columns); a level without one is a rail level when it lies a rail height above
   a ledger level (even where the inner line carries a horizontal: a free-standing tower has rails
   on its inner side too), else a ledger level. A ledger level is a deck (lift 1, 2, ... from
   below) when rails stand above it or it is at least ``min_deck_height`` above the ground; lower
   ledger frames without rails are lift 0.
4. **Per-bay members.** A horizontal line is split at the upright columns it crosses (or, across, at
   the upright lines), as system members are: one member per bay, each ending at the upright
   centrelines. A sub-member is reported only where points show it: with ``cloud`` given, the tube's
   points along that bay must cover ``min_coverage`` of its bins (``RoleParams.coverage_bin``) and
   number ``min_points``; without a cloud, the tubes' axis extents must cover ``min_coverage`` of
   the bay. A margin next to each upright does not count (``RoleParams.node_margin``: a member
   fitted a little past its node shows nothing in the next bay), and a tenth is enough by default: a
   partly seen member is shown. A ledger the fit bridged across a bay where none was built therefore
   leaves that bay empty. A member's geometry is that of the tube nearest the grid line and level
   among those that show most of the bay (a deck edge fitted beside a ledger does not replace it),
   or of a tube showing part of the bay (``RoleParams.part_share``) that is more than
   ``RoleParams.beside`` nearer (a ledger seen in part below a toe-board's edge that shows all of
   it); tubes further than ``beside`` from that tube's axis are not among the member's tubes. Where
   that tube turns off the grid line in plan by more than ``RoleParams.skew_deg``, or is a noisy fit
   (residual over ``RoleParams.noisy_rms``: a mobile scan's strip lies centimetres off the axis,
   towards the scanner), the member's ends are put on the grid line in plan (at the tube's height).
5. **Inclined tubes.** A tube whose low end lies outside the footprint in plan is a raker (or a
   fragment of one); one lying in the plane of an upright line or of a column's end frame (on it or
   outside it, at most ``face_inset`` inside) is a brace, and collinear fragments of one brace or
   raker are merged. Inclined tubes inside the footprint and off every face (a stair stringer, a
   handrail) get no tube role and are left out, as are tubes shorter than ``min_length`` and
   horizontals off the grid. So is a short, shallow inclined tube whose middle lies near a level
   tube's axis, or its line a little past its ends (``RoleParams.level_piece_length``,
   ``level_piece_deg``, ``level_piece_offset``): a piece of that member fitted a few degrees off (a
   noisy scan sees a guardrail in pieces), not a brace.

Component ids are sequential per kind (``U``, ``L``, ``T``, ``G``, ``BR``, ``R``); ``bay`` is the
provisional ``"B<k>"`` of the k-th column interval along the façade (:func:`detect_bays` sets it
from the bays it finds). ``attrs`` hold ``side`` ("inner", "outer", "middle", "end"), ``column``
or ``columns`` (1-based along the façade), ``rail`` ("top", "mid") for guardrails and ``tubes``,
the indices of the input tubes that show the component.

The steps live in their own modules: the frame and grid (``_role_grid``), uprights
(``_role_uprights``), levels (``_role_levels``), per-bay members (``_role_members``), inclined
tubes (``_role_braces``); the thresholds they share are one :class:`RoleParams`
(``_role_params``). This module validates the input, runs the steps in order and numbers the
components.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from scaffscan._validate import as_points
from scaffscan.cloud import PointCloud
from scaffscan.detect._role_braces import inclined_drafts, merge_collinear
from scaffscan.detect._role_grid import facade_frame, facade_grid, horizontal_directions
from scaffscan.detect._role_levels import horizontal_levels
from scaffscan.detect._role_members import member_drafts
from scaffscan.detect._role_params import RoleParams
from scaffscan.detect._role_types import DraftComponent, RoleOptions, TubeSet
from scaffscan.detect._role_uprights import upright_columns, upright_drafts
from scaffscan.detect._types import TubeFit
from scaffscan.errors import InvalidInputError
from scaffscan.model import Component, ComponentKind
from scaffscan.typing import ArrayLike, FloatArray

__all__ = ["assign_roles"]


def assign_roles(
    tubes: Sequence[TubeFit],
    *,
    ground_z: float = 0.0,
    cloud: PointCloud | ArrayLike | None = None,
    max_upright_tilt_deg: float = 10.0,
    max_horizontal_tilt_deg: float = 6.0,
    min_length: float = 0.25,
    min_upright_length: float = 1.0,
    max_foot_height: float = 1.0,
    grid_tolerance: float = 0.15,
    face_inset: float = 0.06,
    level_gap: float = 0.1,
    min_deck_height: float = 1.0,
    mid_rail: tuple[float, float] = (0.3, 0.75),
    top_rail: tuple[float, float] = (0.75, 1.4),
    min_coverage: float = 0.1,
    min_points: int = 10,
    params: RoleParams | None = None,
) -> list[Component]:
    """Give detected tubes their roles and split horizontal lines into per-bay members.

    Parameters
    ----------
    tubes : sequence of TubeFit
        Tubes in the levelled frame (+z up); the yaw may be anything.
    ground_z : float
        Ground level, metres.
    cloud : PointCloud or array_like of shape (n, 3), optional
        The cloud the tubes' ``point_index`` refers to; with it, a split member needs points
        along its own bay (a bridged gap is not reported) and gets its own point count.
        Without it, members are judged by axis extent and points are shared out by length.
    max_upright_tilt_deg, max_horizontal_tilt_deg : float
        Angles from the vertical (uprights) and from the horizontal (ledgers, transoms, rails)
        within which a tube has those roles, degrees; tubes between are braces or rakers.
    min_length : float
        Shorter tubes are left out (uprights' fragments in a column excepted), metres.
    min_upright_length : float
        Total length a vertical group needs to count as an upright when its foot is not seen and
        it does not stand at a node of the grid of the others (on an upright line and a column),
        metres.
    max_foot_height : float
        An upright column's lowest tube starts at most this far above the ground, metres.
    grid_tolerance : float
        Plan distance within which a tube is on an upright line or column, metres.
    face_inset : float
        How far inside the footprint an inclined tube may lie and still be a brace in the face of
        an upright line or end frame, metres (outwards ``grid_tolerance`` applies).
    level_gap : float
        Horizontal tubes whose heights differ by more than this are on different levels, metres.
    min_deck_height : float
        A ledger level without rails above it is a deck only from this height up, metres.
    mid_rail, top_rail : (float, float)
        Height ranges above a deck of the mid and top guardrails, metres.
    min_coverage : float
        Fraction of a bay's span (less 10 cm at each upright, where neighbouring members
        overshoot) a split member must show, in (0, 1].
    min_points : int
        Points a split member needs along its bay when ``cloud`` is given.
    params : RoleParams, optional
        The stage's other thresholds (see :class:`RoleParams`); default ``RoleParams()``.

    Returns
    -------
    list of Component
        Tube components with ``n_points``, ``confidence``, ``lift`` and provisional ``bay``; see
        the module notes for ``attrs``.

    Raises
    ------
    InvalidInputError
        For tubes that are not TubeFit, a ``point_index`` outside ``cloud`` or ``params`` that
        is not a RoleParams.

    Examples
    --------
    >>> import numpy as np
    >>> from scaffscan.model import Tube
    >>> def fit(a, b):
    ...     return TubeFit(Tube(a, b), np.arange(200), 0.002, 10, 10)
    >>> tubes = [fit([x, y, 0.15], [x, y, 4.0]) for x in (0, 2.07) for y in (0.3, 1.03)]
    >>> tubes += [fit([0, y, 1.976], [2.07, y, 1.976]) for y in (0.3, 1.03)]
    >>> tubes += [fit([x, 0.3, 1.976], [x, 1.03, 1.976]) for x in (0, 2.07)]
    >>> tubes += [fit([0, 1.03, 1.976 + dz], [2.07, 1.03, 1.976 + dz]) for dz in (0.5, 1.0)]
    >>> [c.id + ":" + c.kind.value for c in assign_roles(tubes)][4:]
    ['L1:ledger', 'L2:ledger', 'T1:transom', 'T2:transom', 'G1:guardrail', 'G2:guardrail']
    """
    tubes = list(tubes)
    for i, t in enumerate(tubes):
        if not isinstance(t, TubeFit):
            raise InvalidInputError(f"tubes[{i}] must be a TubeFit; got {type(t).__name__}")
    opts = RoleOptions(
        ground_z=ground_z,
        max_upright_tilt_deg=max_upright_tilt_deg,
        max_horizontal_tilt_deg=max_horizontal_tilt_deg,
        min_length=min_length,
        min_upright_length=min_upright_length,
        max_foot_height=max_foot_height,
        grid_tolerance=grid_tolerance,
        face_inset=face_inset,
        level_gap=level_gap,
        min_deck_height=min_deck_height,
        mid_rail=mid_rail,
        top_rail=top_rail,
        min_coverage=min_coverage,
        min_points=min_points,
    )
    xyz = _checked_cloud(cloud, tubes)
    p = _checked_params(params)
    if not tubes:
        return []
    return _numbered(merge_collinear(_drafts(tubes, xyz, opts, p), p))


def _drafts(
    tubes: list[TubeFit], xyz: FloatArray | None, opts: RoleOptions, p: RoleParams
) -> list[DraftComponent]:
    """The steps in order: the frame, uprights, the grid, levels, members, inclined tubes."""
    ts = TubeSet.of(tubes, opts)
    a, b = facade_frame(
        [t.tube for t in tubes],
        max_upright_tilt_deg=opts.max_upright_tilt_deg,
        max_horizontal_tilt_deg=opts.max_horizontal_tilt_deg,
        params=p,
    )
    cols = upright_columns(ts, a, b, opts, p)
    runs_along, runs_across = horizontal_directions(ts, a, b, p)
    grid = facade_grid(cols.st_base, cols.kept, ts, runs_along, a, b, opts, p)
    outs = upright_drafts(ts, cols, grid, p)
    levels = horizontal_levels(ts, grid, runs_along, runs_across, opts, p)
    outs += member_drafts(ts, grid, levels, xyz, opts, p)
    outs += inclined_drafts(ts, grid, levels, p)
    return outs


def _checked_cloud(
    cloud: PointCloud | ArrayLike | None, tubes: Sequence[TubeFit]
) -> FloatArray | None:
    """The cloud's points (n, 3), after checking every tube's ``point_index`` lies in it."""
    if cloud is None:
        return None
    xyz = cloud.xyz if isinstance(cloud, PointCloud) else as_points(cloud, name="cloud")
    for i, t in enumerate(tubes):
        idx = t.point_index
        if len(idx) and (idx.min() < 0 or idx.max() >= len(xyz)):
            raise InvalidInputError(
                f"tubes[{i}].point_index reaches outside the cloud of {len(xyz)} points; "
                "pass the cloud the tubes were detected in"
            )
    return xyz


def _checked_params(params: RoleParams | None) -> RoleParams:
    if params is None:
        return RoleParams()
    if not isinstance(params, RoleParams):
        raise InvalidInputError(f"params must be a RoleParams; got {type(params).__name__}")
    return params


_PREFIX = {
    ComponentKind.UPRIGHT: "U",
    ComponentKind.LEDGER: "L",
    ComponentKind.TRANSOM: "T",
    ComponentKind.GUARDRAIL: "G",
    ComponentKind.BRACE: "BR",
    ComponentKind.RAKER: "R",
}
"""Id prefix of each tube kind, in the order the components are returned."""


def _numbered(outs: list[DraftComponent]) -> list[Component]:
    """The drafts as components, numbered per kind in the order of their keys."""
    result: list[Component] = []
    for kind, p in _PREFIX.items():
        mine = sorted((o for o in outs if o.kind is kind), key=lambda o: _sort_key(o.key))
        for n, o in enumerate(mine, start=1):
            result.append(
                Component(
                    f"{p}{n}", kind, o.shape, o.n_points, o.confidence, o.bay, o.lift, o.attrs
                )
            )
    return result


def _sort_key(key: tuple[Any, ...]) -> tuple[tuple[int, Any], ...]:
    return tuple(
        (0, float(v)) if isinstance(v, int | float | np.number) else (1, str(v)) for v in key
    )
