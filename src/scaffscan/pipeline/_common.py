"""The types the pipeline's jobs share."""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from typing import Literal

from scaffscan._units import LENGTH_UNITS
from scaffscan.model import ScaffoldModel

Progress = Callable[[float], None]
DesignInput = ScaffoldModel | str | os.PathLike[str] | Sequence[str | os.PathLike[str]]
"""A design: a model, one file, or several files (up to three view images, or designs of the
same scaffold to be checked against each other)."""
Scanner = Literal["tls", "slam"]


UNITS = LENGTH_UNITS
"""Length units a cloud or a design may arrive in, and their size in metres."""
