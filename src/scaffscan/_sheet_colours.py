"""The colours of a design sheet (docs/drawings.md gives them as RGB hex), shared by the sheet
renderer (:mod:`scaffscan.synth`) and the sheet reader (:mod:`scaffscan.drawing`).

BGR, as OpenCV holds images. A top-level module just above :mod:`scaffscan.model`: the
renderer and the reader are sibling layers that cannot import each other, and colours are no
part of the scaffold model.
"""

from __future__ import annotations

__all__ = [
    "BASE_PLATE_BGR",
    "BLACK",
    "PLATFORM_BGR",
    "SHEET_PALETTE",
    "STAIR_BGR",
    "TOE_BOARD_BGR",
    "TUBE_BGR",
    "WHITE",
]

TUBE_BGR = (160, 0, 0)  # #0000A0
PLATFORM_BGR = (0, 200, 255)  # #FFC800
TOE_BOARD_BGR = (0, 160, 0)  # #00A000
STAIR_BGR = (0, 0, 200)  # #C80000
BASE_PLATE_BGR = (128, 128, 128)
BLACK = (0, 0, 0)
WHITE = (255, 255, 255)
SHEET_PALETTE = (TUBE_BGR, STAIR_BGR, BLACK, PLATFORM_BGR, TOE_BOARD_BGR, BASE_PLATE_BGR, WHITE)
"""Every colour a colour sheet is drawn in: the inks (tube, stair, black), the platform,
toe-board and base plate fills, the paper."""
