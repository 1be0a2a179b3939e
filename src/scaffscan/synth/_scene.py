"""Mesh a scaffold model and set it on a site: ground, building wall, material stacks, people.

Every scaffold face carries the semantic class of its component and the component's index in
``model.components``; background faces carry class 0 and component -1.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from typing import Any, cast

import numpy as np
import numpy.typing as npt

from scaffscan._validate import check_range
from scaffscan.errors import InvalidInputError
from scaffscan.geometry import perpendicular_frame
from scaffscan.model import (
    Board,
    Component,
    ComponentKind,
    ScaffoldModel,
    SemanticClass,
    Stair,
    Tube,
    semantic_class,
)
from scaffscan.synth._scaffold import (
    STRINGER_SECTION,
    TREAD_THICKNESS,
    stair_stringers,
    stair_treads,
)
from scaffscan.synth._site import SceneMesh, Site, sheeted_bay_ids, sheeting_mesh
from scaffscan.typing import FloatArray, RngLike

__all__ = ["build_site", "mesh_scaffold"]

_JACK_DIAMETER = 0.038
_GROUND_HALF = 40.0
_WALL_THICKNESS = 0.45
_WINDOW_DEPTH = 0.15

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


class _Parts:
    """Collects boxes and cylinders with their labels, then meshes them in one go."""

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


def _labelled(
    vertices: FloatArray, faces: npt.NDArray[np.int64], labels: Any, comps: Any, per: int
) -> SceneMesh:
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
    return _labelled(verts.reshape(-1, 3), faces, [b[2] for b in items], [b[3] for b in items], 12)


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
    return _labelled(
        verts.reshape(-1, 3), faces, [t[3] for t in items], [t[4] for t in items], 4 * n
    )


def _add_component(parts: _Parts, model: ScaffoldModel, index: int, c: Component) -> None:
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


def _add_stair(parts: _Parts, s: Stair, c: Component, label: int, index: int) -> None:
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
    tw, td, tt = c.attrs.get("tread_size", (width - 2 * sw, 0.9 * s.going, TREAD_THICKNESS))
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
    >>> from scaffscan.synth import generate_scaffold
    >>> m = generate_scaffold(n_bays=1, n_lifts=1, stair=False)
    >>> mesh = mesh_scaffold(m, tube_sections=8)
    >>> sorted(set(mesh.face_component.tolist())) == list(range(len(m)))
    True
    """
    if not isinstance(model, ScaffoldModel):
        raise InvalidInputError(f"model must be a ScaffoldModel; got {type(model).__name__}")
    sections = int(check_range(tube_sections, name="tube_sections", low=3, high=64))
    parts = _Parts(sections)
    for i, c in enumerate(model.components):
        _add_component(parts, model, i, c)
    return parts.mesh()


def build_site(
    model: ScaffoldModel,
    *,
    wall: bool = True,
    ground: bool = True,
    clutter: bool = True,
    people: bool = True,
    rng: RngLike = None,
    tube_sections: int = 16,
    sheeted_bays: Sequence[str] = (),
) -> Site:
    """The scaffold on its site, ready for the scanner simulator.

    Parameters
    ----------
    model : ScaffoldModel
        In the local frame of :func:`generate_scaffold` (façade along +x, wall at y = 0, ground
        at z = 0).
    wall : bool
        The building behind: a 0.45 m thick box at y <= 0, 2.5 m taller than the scaffold and
        4 m wider on each side, with window recesses 0.15 m deep, one row per 3 m storey.
    ground : bool
        A flat ground square 80 m across at z = 0, centred on the scaffold.
    clutter : bool
        Material stacks on the ground in front of and beside the scaffold (a stack of tubes, a
        stack of boards, a pallet), at least 1 m clear of every scaffold component.
    people : bool
        Two simple figures 1.75 m tall: one on the ground in front, one on a level platform of the
        lowest lift (none where there is no such platform).
    rng : seed or Generator
        Places the clutter and the people.
    tube_sections : int
        Facets around each tube.
    sheeted_bays : sequence of str
        Ids of bays (``"B2"``) wrapped in opaque sheeting (debris netting, tarpaulin), so that
        nothing inside them can be seen from any scanner position: an outer sheet 0.15 m
        outside the outer uprights, side sheets in the planes of the bay's columns (just inside
        a column shared with a neighbour bay, so the shared uprights and transoms stay outside;
        0.05 m outside an end column) from the wall plane to the outer sheet, and a roof sheet,
        from the ground to 0.2 m above the highest guardrail; the wall closes the fourth side.
        Sheeting faces are background (class 0, component -1).

    Returns
    -------
    Site
        ``wall_y`` 0.0 (``None`` without a wall); ``metadata`` lists the background objects
        (one ``"sheeting"`` record per sheeted bay) and ``"sheeted_bays"``; with sheeted bays,
        ``model.metadata["sheeted_bays"]`` lists them too.

    Raises
    ------
    InvalidInputError
        A sheeted bay id the model does not have.

    Examples
    --------
    >>> from scaffscan.synth import generate_scaffold
    >>> site = build_site(generate_scaffold(n_bays=2, n_lifts=1), rng=1)
    >>> site.wall_y, bool((site.mesh.face_component == -1).any())
    (0.0, True)
    """
    scaffold = mesh_scaffold(model, tube_sections=tube_sections)
    sheeted = sheeted_bay_ids(model, sheeted_bays)
    gen = np.random.default_rng(rng)
    if len(scaffold.vertices):
        lo, hi = scaffold.vertices.min(axis=0), scaffold.vertices.max(axis=0)
    else:
        lo, hi = np.zeros(3), np.array([1.0, 1.0, 1.0])
    bg = _Parts(int(tube_sections))
    objects: list[dict[str, Any]] = []
    if ground:
        bg.extra.append(_ground(lo, hi))
        objects.append({"name": "ground", "z": 0.0, "half_size": _GROUND_HALF})
    if wall:
        objects.append(_wall(bg, lo, hi))
    if clutter:
        objects += _clutter(bg, gen, lo, hi)
    if people:
        objects += _people(bg, gen, model, lo, hi)
    sheeting, records = sheeting_mesh(model, sheeted, wall_y=0.0 if wall else None)
    objects += records
    mesh = SceneMesh.concat([scaffold, bg.mesh(), sheeting])
    meta: dict[str, object] = {
        "generator": "scaffscan.synth.build_site",
        "tube_sections": int(tube_sections),
        "n_faces": len(mesh.faces),
        "n_scaffold_faces": len(scaffold.faces),
        "scaffold_bounds": [lo.tolist(), hi.tolist()],
        "background": objects,
        "sheeted_bays": list(sheeted),
    }
    if sheeted:
        model = replace(model, metadata={**model.metadata, "sheeted_bays": list(sheeted)})
    return Site(model=model, mesh=mesh, wall_y=0.0 if wall else None, metadata=meta)


def _ground(lo: FloatArray, hi: FloatArray, cells: int = 8) -> SceneMesh:
    cx, cy = (lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2
    xs = np.linspace(cx - _GROUND_HALF, cx + _GROUND_HALF, cells + 1)
    ys = np.linspace(cy - _GROUND_HALF, cy + _GROUND_HALF, cells + 1)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    verts = np.column_stack([gx.ravel(), gy.ravel(), np.zeros(gx.size)])
    i, j = np.meshgrid(np.arange(cells), np.arange(cells), indexing="ij")
    p00 = (i * (cells + 1) + j).ravel()
    p10, p01 = p00 + cells + 1, p00 + 1
    p11 = p10 + 1
    faces = np.concatenate([np.stack([p00, p10, p11], 1), np.stack([p00, p11, p01], 1)])
    n = len(faces)
    return _labelled(verts, faces, np.zeros(n), np.full(n, -1), 1)


def _wall(bg: _Parts, lo: FloatArray, hi: FloatArray) -> dict[str, Any]:
    x0, x1 = lo[0] - 4.0, hi[0] + 4.0
    top = hi[2] + 2.5
    z0 = -0.3
    bg.slab([x0, -_WALL_THICKNESS, z0], [x1, -_WINDOW_DEPTH, top])
    storey, sill, head, win, pitch = 3.0, 0.9, 2.3, 1.2, 2.6
    centres = np.arange(x0 + pitch / 2, x1 - pitch / 2 + 1e-9, pitch)
    n_windows = 0
    z = 0.0
    bg.slab([x0, -_WINDOW_DEPTH, z0], [x1, 0.0, 0.0])
    while z < top - 1e-9:
        z_top = min(z + storey, top)
        if z + head > z_top:  # a partial storey: solid
            bg.slab([x0, -_WINDOW_DEPTH, z], [x1, 0.0, z_top])
            break
        bg.slab([x0, -_WINDOW_DEPTH, z], [x1, 0.0, z + sill])
        bg.slab([x0, -_WINDOW_DEPTH, z + head], [x1, 0.0, z_top])
        edges = [x0, *[e for c in centres for e in (c - win / 2, c + win / 2)], x1]
        for a, b in zip(edges[::2], edges[1::2], strict=True):
            bg.slab([a, -_WINDOW_DEPTH, z + sill], [b, 0.0, z + head])
        n_windows += len(centres)
        z = z_top
    return {
        "name": "wall",
        "bounds": [[x0, -_WALL_THICKNESS, z0], [x1, 0.0, top]],
        "windows": n_windows,
    }


def _clutter(
    bg: _Parts, rng: np.random.Generator, lo: FloatArray, hi: FloatArray
) -> list[dict[str, Any]]:
    front = hi[1] + 1.5
    out: list[dict[str, Any]] = []
    # a stack of tubes lying along x: rows of 6, layers of 4, 5, 6... 3 layers
    length = float(rng.uniform(3.0, 4.0))
    x = float(rng.uniform(lo[0], max(lo[0], hi[0] - length)))
    y = front + float(rng.uniform(0.5, 2.0))
    r = 0.0483 / 2
    for layer in range(3):
        for k in range(6 - layer):
            cy = y + (k + layer / 2) * 2 * r
            cz = r + layer * r * np.sqrt(3)
            bg.tube([x, cy, cz], [x + length, cy, cz], r, SemanticClass.BACKGROUND, -1)
    out.append({"name": "tube_stack", "origin": [x, y, 0.0], "length": length})
    # a stack of boards beside the scaffold's end
    x = hi[0] + 1.5 + float(rng.uniform(0.0, 1.5))
    y = float(rng.uniform(lo[1], hi[1] + 2.0))
    size = [0.6, 3.0, float(rng.uniform(0.3, 0.7))]
    bg.slab([x, y, 0.0], [x + size[0], y + size[1], size[2]])
    out.append({"name": "board_stack", "origin": [x, y, 0.0], "size": size})
    # a pallet with boxed fittings in front
    x = float(rng.uniform(lo[0], hi[0]))
    y = front + float(rng.uniform(2.5, 4.0))
    bg.slab([x, y, 0.0], [x + 1.2, y + 0.8, 0.15])
    h = float(rng.uniform(0.4, 0.9))
    bg.slab([x + 0.1, y + 0.05, 0.15], [x + 1.1, y + 0.75, 0.15 + h])
    out.append({"name": "pallet", "origin": [x, y, 0.0], "size": [1.2, 0.8, 0.15 + h]})
    return out


def _person(bg: _Parts, foot: FloatArray) -> None:
    x, y, z = (float(v) for v in foot)
    b = int(SemanticClass.BACKGROUND)
    for dx in (-0.1, 0.1):
        bg.tube([x + dx, y, z], [x + dx, y, z + 0.85], 0.07, b, -1)
    bg.slab([x - 0.2, y - 0.12, z + 0.85], [x + 0.2, y + 0.12, z + 1.45])
    for dx in (-0.25, 0.25):
        bg.tube([x + dx, y, z + 0.8], [x + dx, y, z + 1.42], 0.045, b, -1)
    bg.tube([x, y, z + 1.45], [x, y, z + 1.75], 0.1, b, -1)


def _people(
    bg: _Parts, rng: np.random.Generator, model: ScaffoldModel, lo: FloatArray, hi: FloatArray
) -> list[dict[str, Any]]:
    out: list[dict[str, Any]] = []
    ground = np.array([float(rng.uniform(lo[0], hi[0])), hi[1] + float(rng.uniform(1.0, 1.6)), 0.0])
    _person(bg, ground)
    out.append({"name": "person", "foot": ground.tolist()})
    decks = [
        c
        for c in model.of_kind(ComponentKind.PLATFORM)
        if cast(Board, c.shape).tilt_deg < 0.5 and cast(Board, c.shape).width > 0.5
    ]
    if decks:
        lowest = min(cast(Board, c.shape).centre[2] for c in decks)
        level = [c for c in decks if cast(Board, c.shape).centre[2] < lowest + 0.1]
        deck = level[int(rng.integers(len(level)))]
        board = cast(Board, deck.shape)
        k = board.corners
        foot = k[0] + 0.3 * (k[1] - k[0]) + 0.5 * (k[3] - k[0])
        _person(bg, foot)
        out.append({"name": "person", "foot": foot.tolist(), "on": deck.id})
    return out
