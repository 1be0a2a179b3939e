"""bays_behind_sheets: the bays of a scaffold that sheeting hides on every face, placed from the
sheets' outlines, none judged."""

from __future__ import annotations

import numpy as np
import pytest

from scaffscan.detect import SheetBayParams, bays_behind_sheets
from scaffscan.errors import InvalidInputError
from scaffscan.model import Board, Component


def _sheet(cid: str, a: np.ndarray, b: np.ndarray, top: float) -> Component:
    corners = np.array([[*a, 0.0], [*b, 0.0], [*b, top], [*a, top]])
    return Component(cid, "sheeting", Board(corners, thickness=0.0))


def _wrapped(
    n_bays: int, length: float, gen: np.random.Generator, *, ends: bool, turn: float = 0.0
) -> tuple[list[Component], np.ndarray, np.ndarray]:
    """A run of ``n_bays`` bays of ``length`` (inner line y = 0.3, outer 1.03, turned ``turn``
    radians about the origin), a face sheet 0.15 m outside with an overhang drawn at random,
    end sheets 0.05 m outside the end frames; and the true bay centres (n, 2), the rotation."""
    c, s = np.cos(turn), np.sin(turn)
    rot = np.array([[c, -s], [s, c]])
    run = n_bays * length
    over = gen.uniform(0.0, 0.4, 2)
    top = float(gen.uniform(4.0, 7.0))
    sheets = [_sheet("SH2", rot @ [-over[0], 1.18], rot @ [run + over[1], 1.18], top)]
    if ends:
        sheets.append(_sheet("SH1", rot @ [-0.05, 0.0], rot @ [-0.05, 1.18], top))
        sheets.append(_sheet("SH3", rot @ [run + 0.05, 0.0], rot @ [run + 0.05, 1.18], top))
    centres = np.array([rot @ [(j + 0.5) * length, 0.665] for j in range(n_bays)])
    return sheets, centres, rot


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_bays_stand_behind_the_face_between_the_end_sheets(seed: int) -> None:
    gen = np.random.default_rng(seed)
    n = int(gen.integers(2, 6))
    turn = float(gen.uniform(-np.pi, np.pi))
    sheets, centres, _ = _wrapped(n, 2.07, gen, ends=True, turn=turn)
    got = bays_behind_sheets(sheets, ground_z=0.2)
    assert len(got.bays) == n
    assert got.placed == tuple(f"B{j + 1}" for j in range(n))
    for bay in got.bays:
        assert bay.uprights == ("", "", "", "")  # nothing seen: the rules judge none
        assert not bay.lifts
        assert np.allclose(bay.corners[:, 2], 0.2)
        assert abs(bay.width - 0.73) < 1e-9
    # each placed bay is at a true bay's place (sheet to outer line assumed 0.1 m, truly
    # 0.15; the run 0.1 m longer than the bays', between the end sheets)
    mine = np.array([b.centre[:2] for b in got.bays])
    d = np.linalg.norm(mine[:, None, :] - centres[None, :, :], axis=2).min(axis=1)
    assert d.max() < 0.25
    [note] = got.notes
    assert "SH2" in note
    assert "not observed" in note
    assert "2.07" in note


def test_without_end_sheets_the_wall_then_the_ground_tell_the_side() -> None:
    gen = np.random.default_rng(4)
    sheets, _, _ = _wrapped(4, 2.07, gen, ends=False)
    # the wall at y = 0: the scaffold is between it and the sheet
    got = bays_behind_sheets(sheets, wall_y=0.0)
    assert all(0.3 < float(b.centre[1]) < 1.1 for b in got.bays)
    # no wall: the scanner saw the ground in front of the sheet (y > 1.18), not behind it
    front = np.column_stack([gen.uniform(-2, 10, 3000), gen.uniform(1.3, 8.0, 3000)])
    back = np.column_stack([gen.uniform(-2, 10, 50), gen.uniform(-1.0, 1.1, 50)])
    got = bays_behind_sheets(sheets, ground_xy=np.vstack([front, back]))
    assert all(0.3 < float(b.centre[1]) < 1.1 for b in got.bays)
    # the ground seen behind it instead: the bays go to the other side
    got = bays_behind_sheets(sheets, ground_xy=np.column_stack([front[:, 0], 2.36 - front[:, 1]]))
    assert all(float(b.centre[1]) > 1.18 for b in got.bays)
    # the run is the face's width: 4 bays within the sheet
    assert len(got.bays) == 4
    lo = min(float(b.corners[:, 0].min()) for b in got.bays)
    hi = max(float(b.corners[:, 0].max()) for b in got.bays)
    k = sheets[0].shape.corners  # type: ignore[union-attr]
    assert abs(lo - float(k[0, 0])) < 1e-9
    assert abs(hi - float(k[1, 0])) < 1e-9


def test_nothing_is_placed_without_a_sheet_wide_enough() -> None:
    assert bays_behind_sheets([]).bays == ()
    narrow = _sheet("SH1", np.array([0.0, 1.2]), np.array([0.8, 1.2]), 3.0)
    assert bays_behind_sheets([narrow]).bays == ()
    got = bays_behind_sheets([narrow], params=SheetBayParams(min_width=0.5))
    assert got.placed == ("B1",)
    assert "bay B1 was placed" in got.notes[0]
    for bad in ({"bay_length": -1.0}, {"bay_length": 0.0}, {"last_share": 0.0}):
        with pytest.raises(InvalidInputError):
            SheetBayParams(**bad)
