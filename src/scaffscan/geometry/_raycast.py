"""First-hit rays against a labelled triangle mesh: the mesh type and the Embree ray caster.

Rays are cast with Embree (the ``embreex`` package, the engine behind trimesh's fast ray queries)
in single precision, so the scene is moved to a frame centred on the mesh's bounding box before
it is handed over; hit distances come back in float32 (micrometre error at tens of metres) and
points are rebuilt in float64 in the mesh's frame.

Each face carries an integer class code and the index of the part it belongs to, so a hit says
what it hit: the scanner simulator (:mod:`scaffscan.synth`) meshes a site with semantic classes
and component indices, design compliance re-casts a station's beams on the design.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
import numpy.typing as npt

from scaffscan.errors import InvalidInputError, MissingDependencyError
from scaffscan.typing import FloatArray

__all__ = ["RayCaster", "SceneMesh"]


@dataclass(frozen=True)
class SceneMesh:
    """Triangles with, per face, the semantic class and the index of the component they belong to.

    Parameters
    ----------
    vertices : ndarray of shape (m, 3)
        Metres, float64, in the scene's frame (a simulated site's: ground at z = 0, façade
        along +x).
    faces : ndarray of shape (k, 3)
        Vertex indices.
    face_label : ndarray of shape (k,)
        Class code of each face (``scaffscan.model.SemanticClass`` for a scaffold).
    face_component : ndarray of shape (k,)
        Index of the component each face belongs to (into ``Site.model.components`` for a
        simulated site), -1 for background.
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


def _embree() -> tuple[Any, Any]:
    try:
        from embreex import rtcore_scene
        from embreex.mesh_construction import TriangleMesh
    except ImportError as exc:  # pragma: no cover - embreex is a dependency on x86_64
        raise MissingDependencyError(
            "the scanner simulator casts rays with Embree, but the 'embreex' package cannot be "
            f"imported ({exc}); install it with 'pip install embreex' (wheels exist for x86_64 "
            "Linux, macOS and Windows)"
        ) from None
    return rtcore_scene, TriangleMesh


class HasMesh(Protocol):
    """Anything that holds a :class:`SceneMesh` as ``mesh`` (a simulated ``Site``)."""

    @property
    def mesh(self) -> SceneMesh: ...


class RayCaster:
    """First-hit ray casting against a labelled mesh, built once per scan.

    Parameters
    ----------
    scene : SceneMesh or an object with a ``mesh`` (a ``scaffscan.synth.Site``)
        The triangles to cast against; at least one face.
    """

    def __init__(self, scene: SceneMesh | HasMesh) -> None:
        mesh = scene if isinstance(scene, SceneMesh) else scene.mesh
        if len(mesh.faces) == 0:
            raise InvalidInputError("the site's mesh has no faces; there is nothing to scan")
        rtcore_scene, triangle_mesh = _embree()
        v = np.asarray(mesh.vertices, dtype=np.float64)
        f = np.asarray(mesh.faces, dtype=np.int64)
        if f.min() < 0 or f.max() >= len(v):
            raise InvalidInputError(
                f"the site's mesh faces index vertices 0..{len(v) - 1}; got {f.min()}..{f.max()}"
            )
        lo, hi = v.min(axis=0), v.max(axis=0)
        self.offset: FloatArray = (lo + hi) / 2
        local = v - self.offset
        self._scene = rtcore_scene.EmbreeScene()
        triangle_mesh(
            scene=self._scene,
            vertices=local.astype(np.float32),
            indices=f.astype(np.int32),
        )
        tri = local[f]
        n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        norm = np.linalg.norm(n, axis=1, keepdims=True)
        self.face_normal: npt.NDArray[np.float32] = np.divide(
            n, norm, out=np.zeros_like(n), where=norm > 0
        ).astype(np.float32)
        self.face_label: npt.NDArray[np.uint8] = np.asarray(mesh.face_label, dtype=np.uint8)
        self.face_component: npt.NDArray[np.int32] = np.asarray(mesh.face_component, dtype=np.int32)
        self.bounds: FloatArray = np.stack([lo, hi])

    def cast(
        self, origins: FloatArray, directions: npt.NDArray[np.floating[Any]], *, max_range: float
    ) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.int32]]:
        """Distance to and face of the first hit of each ray (inf and -1 for a miss).

        Parameters
        ----------
        origins : ndarray of shape (n, 3) or (3,)
            Ray origins in the mesh's frame, metres; one row is used for every ray.
        directions : ndarray of shape (n, 3)
            Unit directions.
        max_range : float
            Hits farther than this, metres, count as misses.
        """
        n = len(directions)
        o = np.asarray(origins, dtype=np.float64) - self.offset
        o32 = np.empty((n, 3), dtype=np.float32)
        o32[:] = o.astype(np.float32)
        d32 = np.ascontiguousarray(directions, dtype=np.float32)
        dist = np.full(n, max_range, dtype=np.float32)
        out = self._scene.run(o32, d32, dists=dist, output=1)
        face = np.asarray(out["primID"], dtype=np.int32)
        t = np.asarray(out["tfar"], dtype=np.float32)
        t[face < 0] = np.inf
        return t, face
