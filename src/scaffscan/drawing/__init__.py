"""Design drawings to a 3D design model: raster sheets, DXF, PDF and IFC (docs/drawings.md).

Every reader returns a :class:`DesignResult`: the design as a ``ScaffoldModel`` (``source``
``"design"``, in the design frame: metres, origin at the scaffold's minimum corner, x along the
façade, z up) and what could not be read.
"""

from scaffscan.drawing._dxf import read_dxf_design
from scaffscan.drawing._ifc import read_ifc_design
from scaffscan.drawing._model import DesignResult, assemble_design, design_origin
from scaffscan.drawing._params import DxfParams, RasterParams
from scaffscan.drawing._pdf import PDF_PARAMS, read_pdf_design
from scaffscan.drawing._raster import read_raster_design
from scaffscan.drawing._registry import (
    DESIGN_READERS,
    RASTER_SUFFIXES,
    DesignReader,
    read_design_file,
)

__all__ = [
    "DESIGN_READERS",
    "PDF_PARAMS",
    "RASTER_SUFFIXES",
    "DesignReader",
    "DesignResult",
    "DxfParams",
    "RasterParams",
    "assemble_design",
    "design_origin",
    "read_design_file",
    "read_dxf_design",
    "read_ifc_design",
    "read_pdf_design",
    "read_raster_design",
]
