"""What every export shares: the report's components with their status, stable IFC GUIDs (the
BCF topics and the IFC file name the same objects), a near origin for float32 formats, and the
solids of one component."""

from __future__ import annotations

import uuid
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from scaffscan.geometry import SceneMesh
from scaffscan.model import Report, ScaffoldModel, mesh_scaffold
from scaffscan.report import component_statuses
from scaffscan.typing import FloatArray

__all__ = ["ExportScene", "component_mesh", "ifc_guid", "scene_of"]

_NAMESPACE = uuid.UUID("4d1f6a52-6c2e-4b8e-9a51-5ca1f5ca0001")
_B64 = "0123456789ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz_$"


def _compress(u: uuid.UUID) -> str:
    """The 22-character IFC form of a UUID (as ``ifcopenshell.guid.compress``)."""
    n = u.int
    out = [_B64[(n >> (6 * i)) & 63] for i in range(21, -1, -1)]
    return "".join(out)


def ifc_guid(report_key: str, component_id: str) -> str:
    """A stable IFC GlobalId for a component of a report: the same ids give the same GUID, so
    a BCF file written later still names the objects of the IFC file.

    Examples
    --------
    >>> ifc_guid("site.laz", "U1") == ifc_guid("site.laz", "U1") != ifc_guid("site.laz", "U2")
    True
    >>> len(ifc_guid("site.laz", "U1"))
    22
    """
    return _compress(uuid.uuid5(_NAMESPACE, f"{report_key}\n{component_id}"))


@dataclass(frozen=True)
class ExportScene:
    """A report ready to export: its model, each component's status and GUID, and an origin
    (3,), metres, a rounded point near the scaffold that float32 formats subtract."""

    report: Report
    statuses: tuple[str, ...]
    guids: tuple[str, ...]
    origin: FloatArray
    mesh: SceneMesh

    @property
    def model(self) -> ScaffoldModel:
        return self.report.model

    @property
    def key(self) -> str:
        return "" if self.report.input is None else self.report.input.path


def scene_of(report: Report) -> ExportScene:
    """The :class:`ExportScene` of ``report``."""
    key = "" if report.input is None else report.input.path
    comps = report.model.components
    centre = np.mean([c.shape.centre for c in comps], axis=0) if comps else np.zeros(3)
    return ExportScene(
        report=report,
        statuses=component_statuses(report),
        guids=tuple(ifc_guid(key, c.id) for c in comps),
        mesh=mesh_scaffold(report.model, tube_sections=16),
        origin=np.asarray(np.round(np.asarray(centre, dtype=np.float64)), dtype=np.float64),
    )


def component_mesh(scene: ExportScene, index: int) -> tuple[FloatArray, npt.NDArray[np.int64]]:
    """The closed solids of component ``index`` as the whole model meshes them (a toe-board
    knows its bay's side from the model): vertices (m, 3) metres and triangles (k, 3)."""
    mesh = scene.mesh
    faces = mesh.faces[mesh.face_component == index]
    used, inverse = np.unique(faces, return_inverse=True)
    return mesh.vertices[used], inverse.reshape(-1, 3).astype(np.int64)
