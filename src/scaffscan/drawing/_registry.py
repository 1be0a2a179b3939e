"""The design readers by suffix (as :mod:`scaffscan.io` reads clouds): up to three drawing
images, a DXF, a PDF or an IFC, one entry point, :func:`read_design_file`."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from types import MappingProxyType
from typing import Protocol

from scaffscan.drawing._dxf import read_dxf_design
from scaffscan.drawing._ifc import read_ifc_design
from scaffscan.drawing._model import DesignResult
from scaffscan.drawing._pdf import read_pdf_design
from scaffscan.drawing._raster import read_raster_design
from scaffscan.errors import InvalidInputError

__all__ = ["DESIGN_READERS", "RASTER_SUFFIXES", "DesignReader", "read_design_file"]

RASTER_SUFFIXES = (".png", ".jpg", ".jpeg", ".tif", ".tiff", ".bmp")
"""The suffixes of drawing images (:func:`~scaffscan.drawing.read_raster_design`); up to three
of them are one design."""


class DesignReader(Protocol):
    """A reader of one design file: its path, the drawing units where the file may not say
    them, strict or ``recover``."""

    def __call__(
        self, path: str | os.PathLike[str], *, units: str | None, recover: bool
    ) -> DesignResult: ...


def _read_ifc(path: str | os.PathLike[str], *, units: str | None, recover: bool) -> DesignResult:
    """An IFC declares its units: ``units`` is not used."""
    return read_ifc_design(path, recover=recover)


def _read_pdf(path: str | os.PathLike[str], *, units: str | None, recover: bool) -> DesignResult:
    """A PDF states its scale (``SCALE 1:50``) and its dimensions: ``units`` is not used."""
    return read_pdf_design(path, recover=recover)


DESIGN_READERS: Mapping[str, DesignReader] = MappingProxyType(
    {".dxf": read_dxf_design, ".ifc": _read_ifc, ".pdf": _read_pdf}
)
"""The reader of each single-file design format, by its suffix (lower case)."""


def read_design_file(
    paths: str | os.PathLike[str] | Sequence[str | os.PathLike[str]],
    *,
    units: str | None = None,
    recover: bool = False,
    readers: Mapping[str, DesignReader] | None = None,
) -> DesignResult:
    """Read a design from its file(s), by suffix: one sheet image or up to three view images
    (:data:`RASTER_SUFFIXES`), or one file of a format in :data:`DESIGN_READERS`.

    Parameters
    ----------
    paths : path or sequence of paths
        The design's files; each must exist.
    units : {"mm", "cm", "m", "in", "ft"}, optional
        For a DXF that does not declare its units.
    recover : bool
        Keep going past what cannot be read and list it in ``problems``.
    readers : mapping of suffix to DesignReader, optional
        Readers of more formats, on top of :data:`DESIGN_READERS`:
        :func:`scaffscan.pipeline.read_design` adds the ``design.json`` it writes (the report
        reader lies in :mod:`scaffscan.io`, a layer this one does not import), which the
        messages below name.

    Raises
    ------
    InvalidInputError
        No file, a missing file, more than three images, several files that are not all
        images, or a suffix no reader knows.
    """
    table = {**DESIGN_READERS, **(readers or {})}
    items = [paths] if isinstance(paths, str | os.PathLike) else list(paths)
    if not items:
        raise InvalidInputError("no design given; pass a drawing, a DXF, an IFC or a design.json")
    suffixes = {Path(p).suffix.lower() for p in items}
    for p in items:
        if not Path(p).is_file():
            raise InvalidInputError(f"{p}: no such file; check the path")
    if suffixes <= set(RASTER_SUFFIXES):
        if len(items) > 3:
            raise InvalidInputError(
                f"{len(items)} images given; a design is one sheet or up to three views"
            )
        return read_raster_design([str(p) for p in items], recover=recover)
    if len(items) > 1:
        raise InvalidInputError(
            "give one DXF, PDF, IFC or design.json, or up to three drawing images; got "
            + ", ".join(str(p) for p in items)
        )
    path = items[0]
    suffix = Path(path).suffix.lower()
    reader = table.get(suffix)
    if reader is None:
        raise InvalidInputError(
            f"{path}: unknown design format {suffix or '(no suffix)'}; expected an image (.png, "
            ".jpg, .tif), .dxf, .pdf, .ifc or design.json"
        )
    return reader(path, units=units, recover=recover)
