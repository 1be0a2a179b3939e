"""The drawing style of a design sheet: line weights, fonts, captions, title blocks, dimensions."""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields
from typing import Any, Literal

import cv2
import numpy as np

from scaffscan._validate import check_range
from scaffscan.errors import InvalidInputError
from scaffscan.typing import RngLike

FONTS = (
    cv2.FONT_HERSHEY_SIMPLEX,
    cv2.FONT_HERSHEY_DUPLEX,
    cv2.FONT_HERSHEY_COMPLEX,
    cv2.FONT_HERSHEY_TRIPLEX,
    cv2.FONT_HERSHEY_PLAIN,
    cv2.FONT_HERSHEY_SIMPLEX | cv2.FONT_ITALIC,
    cv2.FONT_HERSHEY_COMPLEX_SMALL,
)
"""The fonts a :class:`Style` may draw its text in (OpenCV's Hershey fonts), the first the
default; each scaled to the default's cap height."""
_CHOICES: dict[str, tuple[Any, ...]] = {
    "caption": ("below", "above", "beside", "absent"),
    "projection": ("third", "first"),
    "title": ("plain", "office"),
    "tube": ("outline", "filled", "centre"),
    "board": ("fill", "hatch", "outline"),
    "dim_end": ("arrow", "tick", "dot"),
    "dim_text": ("above", "below", "inside"),
    "vertical_text": ("up", "down"),
}


@dataclass(frozen=True)
class Style:
    """How a sheet is drawn: independent choices, each a field; the defaults are the
    project's own sheets (:func:`render_sheet` without a style draws exactly these).

    Attributes
    ----------
    caption : {"below", "above", "beside", "absent"}
        Each view's caption (``FRONT VIEW``): centred under the view, at its top left above it,
        right of it at its top, or none.
    separate : bool
        One image per view instead of one sheet.
    projection : {"third", "first"}
        A sheet's layout: third angle (plan above the front view, side view right of it) or
        first angle (plan below, side view left).
    title : {"plain", "office"}
        The title block: the project's (``SCALE 4 mm/px``) or an office's (``SCALE 1:50``, a
        drawing number, a revision; no pixel scale).
    border, grid, notes, north_arrow : bool
        A frame round the sheet; grid lines with bubbles (``1 2 3`` over the front view's
        columns, ``A B`` at the plan's lines); a block of general notes; a north arrow beside
        the plan.
    tube : {"outline", "filled", "centre"}
        Tubes as the outlines of their real width, as filled bars, or as single centre lines
        (a tube seen end on: a circle, a disc, a circle).
    board : {"fill", "hatch", "outline"}
        Boards filled (monochrome: hatched), hatched in their colour, or outlined only.
    dim_end : {"arrow", "tick", "dot"}
        The ends of the dimension lines.
    dim_text : {"above", "below", "inside"}
        A dimension's number above its line (left of a vertical one), below it (right) or in a
        break of the line.
    vertical_text : {"up", "down"}
        Vertical numbers read upwards (rotated counter-clockwise) or downwards.
    font : int
        One of :data:`FONTS`.
    colour : bool
        The palette (tubes blue, platforms yellow, ...) or black only.
    line_px : int
        Line weight of the tubes, pixels (1 to 3).
    mm_per_px : float
        Scale, millimetres per pixel (0.5 to 50).
    skew_deg, blur_px, jpeg_quality, noise
        Degradations as from a scanned print (see :func:`render_sheet`).
    drawing_number : str
        The office title block's drawing number.
    """

    caption: Literal["below", "above", "beside", "absent"] = "below"
    separate: bool = False
    projection: Literal["third", "first"] = "third"
    title: Literal["plain", "office"] = "plain"
    border: bool = False
    grid: bool = False
    notes: bool = False
    north_arrow: bool = False
    tube: Literal["outline", "filled", "centre"] = "outline"
    board: Literal["fill", "hatch", "outline"] = "fill"
    dim_end: Literal["arrow", "tick", "dot"] = "arrow"
    dim_text: Literal["above", "below", "inside"] = "above"
    vertical_text: Literal["up", "down"] = "up"
    font: int = cv2.FONT_HERSHEY_SIMPLEX
    colour: bool = True
    line_px: int = 1
    mm_per_px: float = 4.0
    skew_deg: float = 0.0
    blur_px: float = 0.0
    jpeg_quality: int | None = None
    noise: float = 0.0
    drawing_number: str = "SC-0417"

    def __post_init__(self) -> None:
        for name, allowed in _CHOICES.items():
            if getattr(self, name) not in allowed:
                raise InvalidInputError(
                    f"style {name} must be one of {', '.join(map(str, allowed))}; "
                    f"got {getattr(self, name)!r}"
                )
        if self.font not in FONTS:
            raise InvalidInputError(f"style font must be one of {FONTS}; got {self.font!r}")
        check_range(self.mm_per_px, name="mm_per_px", low=0.5, high=50.0)
        lp = self.line_px
        if isinstance(lp, bool) or int(lp) != lp or not 1 <= lp <= 3:
            raise InvalidInputError(f"line_px must be an integer from 1 to 3; got {lp!r}")
        if self.jpeg_quality is not None:
            check_range(self.jpeg_quality, name="jpeg_quality", low=10, high=100)
        check_range(self.blur_px, name="blur_px", low=0.0, high=10.0)
        check_range(self.skew_deg, name="skew_deg", low=-10.0, high=10.0)
        check_range(self.noise, name="noise", low=0.0, high=0.2)

    @classmethod
    def random(cls, rng: RngLike = None, *, degrade: bool = True) -> Style:
        """A style with every choice drawn at random (each independently, uniformly among its
        options; 2 to 10 mm per pixel; with ``degrade``, half the styles as a scanned print:
        skew up to 1°, blur up to 1 px, JPEG 60-95, speckle up to 0.1 %)."""
        gen = np.random.default_rng(rng)

        def pick(options: tuple[Any, ...]) -> Any:
            return options[int(gen.integers(len(options)))]

        kw: dict[str, Any] = {name: pick(opts) for name, opts in _CHOICES.items()}
        kw.update(
            separate=bool(gen.random() < 0.5),
            border=bool(gen.random() < 0.5),
            grid=bool(gen.random() < 0.5),
            notes=bool(gen.random() < 0.5),
            north_arrow=bool(gen.random() < 0.5),
            font=pick(FONTS),
            colour=bool(gen.random() < 0.7),
            line_px=int(gen.integers(1, 3)),
            mm_per_px=float(np.round(gen.uniform(2.0, 10.0), 1)),
            drawing_number=f"SC-{int(gen.integers(100, 10000)):04d}",
        )
        if degrade and gen.random() < 0.5:
            kw.update(
                skew_deg=float(np.round(gen.uniform(-1.0, 1.0), 2)),
                blur_px=float(np.round(gen.uniform(0.0, 1.0), 2)),
                jpeg_quality=int(gen.integers(60, 96)),
                noise=float(np.round(gen.uniform(0.0, 0.001), 5)),
            )
        return cls(**kw)

    def to_dict(self) -> dict[str, Any]:
        """The style's fields (JSON-ready)."""
        return asdict(self)

    def changed(self) -> dict[str, Any]:
        """The fields that differ from the default style."""
        base = Style()
        return {
            f.name: getattr(self, f.name)
            for f in fields(self)
            if getattr(self, f.name) != getattr(base, f.name)
        }
