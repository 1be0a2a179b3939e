"""Mesh a scaffold model: every component as closed solids in one labelled triangle mesh.

Tubes become cylinders, boards boxes of their thickness, stairs stringer and tread boxes. Every
face carries the semantic class of its component and the component's index in
``model.components``, so a ray that hits the mesh says which component it hit: the scanner
simulator (:mod:`scaffscan.synth`) scans it on a site, design compliance re-casts a station's
beams on the design (:mod:`scaffscan.compliance`).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

from scaffscan._validate import check_range
from scaffscan.errors import InvalidInputError
from scaffscan.geometry import SceneMesh, perpendicular_frame
from scaffscan.model._component import (
    Board,
    Component,
    ComponentKind,
    SemanticClass,
    Stair,
    Tube,
    semantic_class,
)
from scaffscan.model._scaffold import ScaffoldModel
from scaffscan.model._stair_parts import (
    STRINGER_SECTION,
    TREAD_THICKNESS,
    stair_stringers,
    stair_treads,
)
from scaffscan.typing import FloatArray

__all__ = ["MeshParts", "labelled_mesh", "mesh_scaffold"]

_JACK_DIAMETER = 0.038
"""Diameter of a base jack's stem, metres."""

# unit cube: vertex i has signs (x, y, z) below; faces wound outwards
_CUBE_SIGNS = np.array(
    [
        [-1, -1, -1],
        [1, -1, -1],
        [1, 1, -1],
        [-1, 1, -1],
        [-1, -1, 1],
        [1, -1, 1],
        [1, 1, 1],
        [-1, 1, 1],
    ],
    dtype=np.float64,
)
_CUBE_FACES = np.array(
    [
        [0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7], [0, 1, 5], [0, 5, 4],
        [2, 3, 7], [2, 7, 6], [0, 4, 7], [0, 7, 3], [1, 2, 6], [1, 6, 5],
    ],
    dtype=np.int64,
)  # fmt: skip


class MeshParts:
    """Collects boxes and cylinders with their labels, then meshes them in one go.

    ``sections`` is the number of facets around each cylinder.
    """

    def __init__(self, sections: int) -> None:
        self.sections = sections
        self.boxes: list[tuple[FloatArray, FloatArray, int, int]] = []
        self.tubes: list[tuple[FloatArray, FloatArray, float, int, int]] = []
        self.extra: list[SceneMesh] = []

    def box(self, centre: Any, half_axes: Any, label: int, component: int) -> None:
        """``half_axes`` (3, 3): rows are the half-extent vectors, any orientation."""
        ax = np.array(half_axes, dtype=np.float64)
        if np.dot(np.cross(ax[0], ax[1]), ax[2]) < 0:
            ax[2] = -ax[2]
        self.boxes.append((np.asarray(centre, dtype=np.float64), ax, label, component))

    def slab(
        self, lo: Any, hi: Any, label: int = SemanticClass.BACKGROUND, component: int = -1
    ) -> None:
        """An axis-aligned box from ``lo`` to ``hi`` (3,)."""
        lo_a, hi_a = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
        self.box((lo_a + hi_a) / 2, np.diag((hi_a - lo_a) / 2), label, component)

    def board(
        self, corners: FloatArray, thickness: float, down: FloatArray, label: int, comp: int
    ) -> None:
        """A box whose face ``corners`` (4, 3) is extruded by ``thickness`` along ``down``."""
        t = max(float(thickness), 1e-3)
        self.box(
            corners.mean(axis=0) + down * t / 2,
            [(corners[1] - corners[0]) / 2, (corners[3] - corners[0]) / 2, down * t / 2],
            label,
            comp,
        )

    def tube(self, start: Any, end: Any, radius: float, label: int, component: int) -> None:
        self.tubes.append(
            (np.asarray(start, np.float64), np.asarray(end, np.float64), radius, label, component)
        )

    def mesh(self) -> SceneMesh:
        parts = [*self.extra]
        if self.boxes:
            parts.append(_boxes(self.boxes))
        if self.tubes:
            parts.append(_cylinders(self.tubes, self.sections))
        return SceneMesh.concat(parts)


def labelled_mesh(
    vertices: FloatArray, faces: npt.NDArray[np.int64], labels: Any, comps: Any, per: int
) -> SceneMesh:
    """A mesh of parts of ``per`` faces each: part i's faces carry ``labels[i]`` and
    ``comps[i]``."""
    return SceneMesh(
        vertices=np.ascontiguousarray(vertices, dtype=np.float64),
        faces=np.ascontiguousarray(faces, dtype=np.int64),
        face_label=np.repeat(np.asarray(labels, dtype=np.uint8), per),
        face_component=np.repeat(np.asarray(comps, dtype=np.int32), per),
    )


def _boxes(items: list[tuple[FloatArray, FloatArray, int, int]]) -> SceneMesh:
    centres = np.stack([b[0] for b in items])  # (k, 3)
    axes = np.stack([b[1] for b in items])  # (k, 3, 3)
    verts = centres[:, None, :] + np.einsum("vj,kjd->kvd", _CUBE_SIGNS, axes)
    k = len(items)
    faces = (_CUBE_FACES[None, :, :] + 8 * np.arange(k)[:, None, None]).reshape(-1, 3)
    return labelled_mesh(
        verts.reshape(-1, 3), faces, [b[2] for b in items], [b[3] for b in items], 12
    )


def _cylinders(items: list[tuple[FloatArray, FloatArray, float, int, int]], n: int) -> SceneMesh:
    """Closed cylinders: 2n side faces and 2n cap faces each."""
    s = np.stack([t[0] for t in items])
    e = np.stack([t[1] for t in items])
    r = np.array([t[2] for t in items])
    d = e - s
    d = d / np.linalg.norm(d, axis=1, keepdims=True)
    u, v = perpendicular_frame(d)
    theta = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    ring = (
        np.cos(theta)[None, :, None] * u[:, None, :] + np.sin(theta)[None, :, None] * v[:, None, :]
    ) * r[:, None, None]  # (k, n, 3)
    verts = np.concatenate(
        [s[:, None] + ring, e[:, None] + ring, s[:, None], e[:, None]], axis=1
    )  # (k, 2n + 2, 3)
    i = np.arange(n)
    j = (i + 1) % n
    a, b = i, j
    top_a, top_b = n + i, n + j
    cs, ce = np.full(n, 2 * n), np.full(n, 2 * n + 1)
    one = np.concatenate(
        [
            np.stack([a, b, top_b], axis=1),
            np.stack([a, top_b, top_a], axis=1),
            np.stack([cs, b, a], axis=1),
            np.stack([ce, top_a, top_b], axis=1),
        ]
    )
    k = len(items)
    faces = (one[None] + (2 * n + 2) * np.arange(k)[:, None, None]).reshape(-1, 3)
    return labelled_mesh(
        verts.reshape(-1, 3), faces, [t[3] for t in items], [t[4] for t in items], 4 * n
    )


def _add_component(parts: MeshParts, model: ScaffoldModel, index: int, c: Component) -> None:
    label = int(semantic_class(c.kind))
    s = c.shape
    if isinstance(s, Tube):
        parts.tube(s.start, s.end, s.diameter / 2, label, index)
    elif isinstance(s, Board):
        if c.kind is ComponentKind.TOE_BOARD:
            n = s.normal
            towards = _bay_centre(model, c.bay)
            sign = -1.0 if towards is None else float(np.sign(np.dot(towards - s.centre, n)))
            parts.board(s.corners, s.thickness, n * (sign or -1.0), label, index)
        else:
            for plank in s.planks or (s,):
                parts.board(plank.corners, plank.thickness, -plank.normal, label, index)
        if c.kind is ComponentKind.BASE_PLATE:
            jack = float(c.attrs.get("jack_height", 0.0))
            if jack > 0:
                parts.tube(s.centre, s.centre + s.normal * jack, _JACK_DIAMETER / 2, label, index)
    else:
        _add_stair(parts, s, c, label, index)


def _bay_centre(model: ScaffoldModel, bay: str | None) -> FloatArray | None:
    if bay is None or not any(b.id == bay for b in model.bays):
        return None
    centre = model.bay(bay).centre.copy()
    return np.asarray(centre)


def _add_stair(parts: MeshParts, s: Stair, c: Component, label: int, index: int) -> None:
    sw, sd = (float(v) for v in c.attrs.get("stringer_section", STRINGER_SECTION))
    k = s.corners
    across = k[1] - k[0]
    width = float(np.linalg.norm(across))
    across = across / width
    along = s.direction
    for foot, head in stair_stringers(s, width=sw):
        axis = head - foot
        up = np.cross(axis / np.linalg.norm(axis), across)
        up = up if up[2] >= 0 else -up
        parts.box((foot + head) / 2, [axis / 2, across * sw / 2, up * sd / 2], label, index)
    # tread_size: [width, depth, thickness] from the simulator, [width, depth] from detection
    # (width 0 where the treads' ends were not seen): what is missing takes the default
    size = [float(v) for v in c.attrs.get("tread_size", ())]
    tw = size[0] if size and size[0] > 0 else width - 2 * sw
    td = size[1] if len(size) > 1 and size[1] > 0 else 0.9 * s.going
    tt = size[2] if len(size) > 2 and size[2] > 0 else TREAD_THICKNESS
    z = np.array([0.0, 0.0, 1.0])
    for top in stair_treads(s):
        parts.box(
            top - z * float(tt) / 2,
            [along * float(td) / 2, across * float(tw) / 2, z * float(tt) / 2],
            label,
            index,
        )


def mesh_scaffold(model: ScaffoldModel, *, tube_sections: int = 16) -> SceneMesh:
    """The scaffold alone as a labelled triangle mesh.

    Tubes become closed cylinders of ``tube_sections`` facets, boards boxes of their thickness
    (platforms their individual planks, toe-boards extruded towards their bay), base plates thin
    boxes with their jack stem, stairs two stringer boxes and one box per tread.

    Parameters
    ----------
    model : ScaffoldModel
    tube_sections : int
        Facets around each tube, 3 to 64.

    Returns
    -------
    SceneMesh
        ``face_component`` the index in ``model.components``, ``face_label`` its semantic class.

    Examples
    --------
    >>> from scaffscan.model import Board, Component, ScaffoldModel, Tube
    >>> deck = Board([[0, 0, 2], [2, 0, 2], [2, 0.6, 2], [0, 0.6, 2]], thickness=0.04)
    >>> m = ScaffoldModel([
    ...     Component("U1", "upright", Tube([0, 0, 0], [0, 0, 2])),
    ...     Component("P1", "platform", deck),
    ... ])
    >>> mesh = mesh_scaffold(m, tube_sections=8)
    >>> len(mesh.faces), sorted(set(mesh.face_component.tolist()))
    (44, [0, 1])
    """
    if not isinstance(model, ScaffoldModel):
        raise InvalidInputError(f"model must be a ScaffoldModel; got {type(model).__name__}")
    sections = int(check_range(tube_sections, name="tube_sections", low=3, high=64))
    parts = MeshParts(sections)
    for i, c in enumerate(model.components):
        _add_component(parts, model, i, c)
    return parts.mesh()
