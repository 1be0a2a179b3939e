"""Bays placed behind sheeting that hides the whole scaffold.

Where a scan shows sheeting but no bay (a scaffold wrapped in tarpaulin on every face the
scanner saw: no upright, no ledger), :func:`complete_bays` has nothing to complete. The sheet
is still evidence of the scaffold: it hangs on one, so the scaffold stands behind it, along
its width. :func:`bays_behind_sheets` places the bays there, none of them judged:

1. **The face.** The widest sheet is the scaffold's face; sheets across it near its ends
   (``end``: within ``SheetBayParams.end_reach`` of an end, in plan) are its end frames.
2. **The side.** The scaffold stands on the side of the face the end sheets reach to; else the
   side of the building wall; else the side with fewer ground points within
   ``SheetBayParams.ground_reach`` (the scanner saw the ground in front of the sheet, not
   behind it).
3. **The run.** From end sheet to end sheet (or the face's own width where one is not seen),
   as many bays of equal length as ``SheetBayParams.bay_length`` fits in it (one more for a
   last part of at least ``SheetBayParams.last_share`` of one), at least one; their
   outer line ``SheetBayParams.offset`` behind the face, ``SheetBayParams.bay_width`` deep.

The bays have no uprights (``""`` at every corner) and no lifts, so the rules judge every one
``not_observed``; the note says where they came from and that their sizes are assumed.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from scaffscan.detect._param_check import check_param_fields, check_params_type
from scaffscan.errors import InvalidInputError
from scaffscan.model import Bay, Board, Component, ComponentKind
from scaffscan.typing import FloatArray

__all__ = ["SheetBayParams", "SheetBays", "bays_behind_sheets"]


@dataclass(frozen=True, kw_only=True)
class SheetBayParams:
    """The assumptions of :func:`bays_behind_sheets`, one documented field each; metres.

    Examples
    --------
    >>> SheetBayParams().bay_length
    2.07
    """

    bay_length: float = 2.07
    """The bay length assumed behind a sheet: the commonest system ledger (2.07 m)."""
    bay_width: float = 0.73
    """The bay width assumed: the narrowest common system transom (0.73 m)."""
    offset: float = 0.1
    """The outer upright line stands this far behind the face sheet (its ledgers between)."""
    end_reach: float = 0.6
    """A sheet across the face whose plane lies within this of one of its ends is an end
    sheet."""
    ground_reach: float = 4.0
    """Ground points within this plan distance of the face sheet tell its open side."""
    last_share: float = 0.75
    """The run holds as many bays as whole bay lengths fit in it, one more where at least this
    share of one is left (a sheet wraps past the end frames), in (0, 1]."""
    min_width: float = 1.0
    """A face sheet narrower than this places no bay."""

    def __post_init__(self) -> None:
        check_param_fields(self)
        if not (self.bay_length > 0 and self.bay_width > 0 and 0 < self.last_share <= 1):
            raise InvalidInputError(
                "SheetBayParams: bay_length and bay_width must be above 0 and last_share in "
                f"(0, 1]; got {self.bay_length!r}, {self.bay_width!r}, {self.last_share!r}"
            )


@dataclass(frozen=True)
class SheetBays:
    """What :func:`bays_behind_sheets` returns: the ``bays`` placed (``B1``, ... along the
    face), their ids as ``placed`` and the ``notes`` the report must carry."""

    bays: tuple[Bay, ...]
    placed: tuple[str, ...]
    notes: tuple[str, ...]


def bays_behind_sheets(
    sheets: Sequence[Component],
    *,
    ground_z: float = 0.0,
    wall_y: float | None = None,
    ground_xy: FloatArray | None = None,
    params: SheetBayParams | None = None,
) -> SheetBays:
    """Bays placed behind sheeting where no bay was found (see the module notes).

    Parameters
    ----------
    sheets : sequence of Component
        The ``sheeting`` components (:func:`sheeting_components`), in the levelled frame.
    ground_z : float
        The ground's height: the bays' corners stand there.
    wall_y : float, optional
        The building wall's plane ``y = wall_y`` of the levelled frame, where one was found.
    ground_xy : ndarray of shape (m, 2), optional
        The ground points in plan (to tell the sheet's open side without end sheets or wall).
    params : SheetBayParams, optional

    Returns
    -------
    SheetBays
        Empty where no sheet is wide enough to place a bay behind.

    Examples
    --------
    >>> face = Component("SH1", "sheeting", Board([[-0.3, 1.2, 0], [9.1, 1.2, 0],
    ...                  [9.1, 1.2, 5], [-0.3, 1.2, 5]], thickness=0.0))
    >>> got = bays_behind_sheets([face], wall_y=0.0)
    >>> got.placed, round(got.bays[0].length, 2), round(float(got.bays[0].centre[1]), 3)
    (('B1', 'B2', 'B3', 'B4'), 2.35, 0.735)
    """
    prm = check_params_type(params, SheetBayParams)
    boards = [
        (c, np.asarray(c.shape.corners, dtype=np.float64))
        for c in sheets
        if c.kind is ComponentKind.SHEETING and isinstance(c.shape, Board)
    ]
    if not boards:
        return SheetBays((), (), ())
    face, fk = max(boards, key=lambda b: _width(b[1]))
    width = _width(fk)
    if width < prm.min_width:
        return SheetBays((), (), ())
    p0, p1 = np.asarray(fk[0, :2], dtype=np.float64), np.asarray(fk[1, :2], dtype=np.float64)
    along = (p1 - p0) / width
    normal = np.array([-along[1], along[0]])
    ends = []
    for c, ck in boards:
        if c is face:
            continue
        d = ck[1, :2] - ck[0, :2]
        if abs(float(d @ along)) > 0.5 * float(np.linalg.norm(d)):
            continue  # not across the face
        at = float((ck[:2, :2].mean(axis=0) - p0) @ along)
        if abs(at) <= prm.end_reach or abs(at - width) <= prm.end_reach:
            ends.append((c, ck, at))
    side = _side(ends, p0, along, width, wall_y, ground_xy, prm)
    s0, s1 = 0.0, width
    for _, _, at in ends:
        if at < 0.5 * width:
            s0 = at
        else:
            s1 = at
    run = s1 - s0
    n_bays = max(1, int(np.floor(run / prm.bay_length + 1.0 - prm.last_share)))
    outer = p0 + side * prm.offset * normal
    inner = outer + side * prm.bay_width * normal
    bays = []
    for j in range(n_bays):
        a, b = s0 + j * run / n_bays, s0 + (j + 1) * run / n_bays
        plan = np.stack(
            [inner + a * along, inner + b * along, outer + b * along, outer + a * along]
        )
        corners = np.column_stack([plan, np.full(4, ground_z)])
        bays.append(Bay(f"B{j + 1}", corners, uprights=("", "", "", "")))
    placed = tuple(b.id for b in bays)
    names = ", ".join(c.id for c, _ in boards)
    note = (
        f"no bay was seen: sheeting ({names}) hides the scaffold; bays {placed[0]}..{placed[-1]} "
        f"were placed behind {face.id} ({width:.1f} m wide, "
        f"{float(fk[:, 2].max() - fk[:, 2].min()):.1f} m tall"
        + (f", between end sheets {', '.join(c.id for c, _, _ in ends)}" if ends else "")
        + f"), assuming {prm.bay_length:.2f} m bays {prm.bay_width:.2f} m deep: their number, "
        "sizes and members are not observed and nothing there is judged; inspect the scaffold "
        "in person or rescan from where the sheeting does not hide it"
    )
    if len(placed) == 1:
        note = note.replace(f"bays {placed[0]}..{placed[-1]} were", f"bay {placed[0]} was")
    return SheetBays(tuple(bays), placed, (note,))


def _width(corners: FloatArray) -> float:
    return float(np.linalg.norm(corners[1, :2] - corners[0, :2]))


def _side(
    ends: Sequence[tuple[Component, FloatArray, float]],
    p0: FloatArray,
    along: FloatArray,
    width: float,
    wall_y: float | None,
    ground_xy: FloatArray | None,
    prm: SheetBayParams,
) -> float:
    """+1 or -1: the side of the face (``normal``, ``along`` turned left) the scaffold stands
    on."""
    normal = np.array([-along[1], along[0]])
    if ends:
        t = float(np.mean([(k[:2, :2].mean(axis=0) - p0) @ normal for _, k, _ in ends]))
        if abs(t) > 0.05:
            return 1.0 if t > 0 else -1.0
    if wall_y is not None and abs(normal[1]) > 0.7:
        t = (wall_y - float(p0[1])) * float(normal[1])
        if abs(t) > 0.05:
            return 1.0 if t > 0 else -1.0
    if ground_xy is not None and len(ground_xy):
        q = np.asarray(ground_xy, dtype=np.float64) - p0
        t, s = q @ normal, q @ along
        near = (np.abs(t) <= prm.ground_reach) & (s >= 0.0) & (s <= width)
        front, back = int((t[near] > 0).sum()), int((t[near] < 0).sum())
        if front != back:
            return -1.0 if front > back else 1.0
    return 1.0
