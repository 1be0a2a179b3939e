"""A site ready to scan: the truth model and one labelled triangle mesh of everything in it."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from scaffscan.errors import InvalidInputError
from scaffscan.model import ScaffoldModel
from scaffscan.typing import FloatArray

__all__ = ["SceneMesh", "Site"]


@dataclass(frozen=True)
class SceneMesh:
    """Triangles with, per face, the semantic class and the index of the component they belong to.

    Parameters
    ----------
    vertices : ndarray of shape (m, 3)
        Metres, float64, in the site's local frame (ground at z = 0, façade along +x).
    faces : ndarray of shape (k, 3)
        Vertex indices.
    face_label : ndarray of shape (k,)
        ``scaffscan.model.SemanticClass`` code of each face.
    face_component : ndarray of shape (k,)
        Index into ``Site.model.components`` of each face, -1 for background.
    """

    vertices: FloatArray
    faces: npt.NDArray[np.int64]
    face_label: npt.NDArray[np.uint8]
    face_component: npt.NDArray[np.int32]

    def __post_init__(self) -> None:
        k = len(self.faces)
        if self.vertices.ndim != 2 or self.vertices.shape[1] != 3:
            raise InvalidInputError(f"vertices must have shape (m, 3); got {self.vertices.shape}")
        if self.faces.shape != (k, 3) or self.face_label.shape != (k,):
            raise InvalidInputError("faces, face_label and face_component must agree in length")
        if self.face_component.shape != (k,):
            raise InvalidInputError("faces, face_label and face_component must agree in length")

    @classmethod
    def concat(cls, parts: list[SceneMesh]) -> SceneMesh:
        """Join meshes, renumbering vertices."""
        if not parts:
            return cls(
                np.empty((0, 3)),
                np.empty((0, 3), np.int64),
                np.empty(0, np.uint8),
                np.empty(0, np.int32),
            )
        offsets = np.cumsum([0] + [len(p.vertices) for p in parts[:-1]])
        return cls(
            vertices=np.concatenate([p.vertices for p in parts]),
            faces=np.concatenate([p.faces + o for p, o in zip(parts, offsets, strict=True)]),
            face_label=np.concatenate([p.face_label for p in parts]),
            face_component=np.concatenate([p.face_component for p in parts]),
        )


@dataclass(frozen=True)
class Site:
    """What the scanner simulator scans.

    ``model`` is the ground truth in the local frame; ``mesh`` holds the scaffold and the
    background (ground, wall, material stacks, people). ``wall_y`` is the y of the building
    wall's face (the scaffold stands at y > wall_y); ``metadata`` records how it was made.
    """

    model: ScaffoldModel
    mesh: SceneMesh
    wall_y: float | None = None
    metadata: dict[str, object] = field(default_factory=dict)
