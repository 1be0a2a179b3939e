"""The as-built scaffold in the tools engineers use: IFC4, FreeCAD (FCStd), glTF (GLB), 3D DXF,
BCF 3.0 topics, and labelled clouds (LAS/LAZ, PLY).

Each writer takes a :class:`~scaffscan.model.Report` (and the cloud where the format holds
points) and writes atomically: a temporary name beside the target, renamed when complete.
The IFC GUIDs are stable (:func:`ifc_guid`), so the BCF topics name the IFC file's objects.
"""

from scaffscan.export._bcf import topic_guids, write_bcf
from scaffscan.export._cloud import CLASSIFICATION, label_cloud, write_labelled
from scaffscan.export._common import ExportScene, ifc_guid, scene_of
from scaffscan.export._dxf import APP_ID, layer_of, write_dxf
from scaffscan.export._fcstd import write_fcstd
from scaffscan.export._glb import STATUS_RGBA, build_glb_scene, write_glb
from scaffscan.export._ifc import IFC_CLASS, build_ifc, write_ifc

__all__ = [
    "APP_ID",
    "CLASSIFICATION",
    "IFC_CLASS",
    "STATUS_RGBA",
    "ExportScene",
    "build_glb_scene",
    "build_ifc",
    "ifc_guid",
    "label_cloud",
    "layer_of",
    "scene_of",
    "topic_guids",
    "write_bcf",
    "write_dxf",
    "write_fcstd",
    "write_glb",
    "write_ifc",
    "write_labelled",
]
