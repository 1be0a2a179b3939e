"""Set a scaffold on a site: its mesh, ground, building wall, material stacks, people.

The scaffold is meshed by :func:`scaffscan.model.mesh_scaffold` (imported here and re-exported
by :mod:`scaffscan.synth` as before): every scaffold face carries the semantic class of its
component and the component's index in ``model.components``; background faces carry class 0
and component -1.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import replace
from typing import Any, cast

import numpy as np

from scaffscan.geometry import SceneMesh
from scaffscan.model import Board, ComponentKind, ScaffoldModel, SemanticClass, mesh_scaffold
from scaffscan.model._mesh import MeshParts, labelled_mesh
from scaffscan.synth._ground import ground_height
from scaffscan.synth._site import Sheeting, Site, face_sheeting_mesh, sheeted_bay_ids, sheeting_mesh
from scaffscan.typing import FloatArray, RngLike

__all__ = ["build_site", "mesh_scaffold"]

_GROUND_HALF = 40.0
_WALL_THICKNESS = 0.45
_WINDOW_DEPTH = 0.15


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
    sheeting: Sequence[Sheeting] = (),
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
        A flat ground square 80 m across at z = 0, centred on the scaffold; sloped or stepped
        where ``model.metadata["ground"]`` says so (see :func:`set_on_ground`), and then the
        wall reaches below its lowest point and the clutter and the person in front stand on
        it.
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
    sheeting : sequence of Sheeting
        Sheets hung on a face (see :class:`scaffscan.synth.Sheeting` and
        :func:`scaffscan.synth.draw_sheeting`): edges anywhere, opaque or see-through netting.
        Each is recorded in ``metadata["background"]`` and, with its outline, in
        ``model.metadata["sheeting"]``; none draws no random number, so a site without them is
        the same as before.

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
    bg = MeshParts(int(tube_sections))
    objects: list[dict[str, Any]] = []
    shape = model.metadata.get("ground") if ground else None
    foot = 0.0
    if shape is not None:
        bg.extra.append(_shaped_ground(lo, hi, shape))
        objects.append({"name": "ground", "shape": dict(shape), "half_size": _GROUND_HALF})
        foot = _lowest_ground(lo, hi, shape)
    elif ground:
        bg.extra.append(_ground(lo, hi))
        objects.append({"name": "ground", "z": 0.0, "half_size": _GROUND_HALF})
    hz = _height_at(shape)
    plan = model.metadata.get("plan")
    if wall and isinstance(plan, Mapping) and plan.get("kind") in ("L", "U", "O"):
        left, back = plan.get("left_x"), plan.get("back_y")
        objects.append(
            _corner_building(
                bg,
                lo,
                hi,
                float(plan["corner_x"]),
                None if left is None else float(left),
                None if back is None else float(back),
            )
        )
    elif wall and isinstance(plan, Mapping) and plan.get("kind") == "A":
        objects.append(
            _angled_building(bg, lo, hi, np.asarray(plan["corner"]), float(plan["angle_deg"]))
        )
    elif wall:
        objects.append(_wall(bg, lo, hi, z0=min(-0.3, foot - 0.3)))
    if clutter:
        objects += _clutter(bg, gen, lo, hi, hz)
    if people:
        objects += _people(bg, gen, model, lo, hi, hz)
    faces, face_records = face_sheeting_mesh(model, tuple(sheeting))
    sheeting_bays, records = sheeting_mesh(model, sheeted, wall_y=0.0 if wall else None)
    objects += records
    objects += face_records
    mesh = SceneMesh.concat([scaffold, bg.mesh(), sheeting_bays, faces])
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
    if face_records:
        model = replace(model, metadata={**model.metadata, "sheeting": face_records})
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
    return labelled_mesh(verts, faces, np.zeros(n), np.full(n, -1), 1)


def _height_at(shape: Mapping[str, Any] | None) -> Callable[[float, float], float]:
    """The ground's height at a plan point (0 everywhere on the flat ground)."""
    if shape is None:
        return lambda x, y: 0.0
    return lambda x, y: float(ground_height(dict(shape), [[x, y]])[0])


def _lowest_ground(lo: FloatArray, hi: FloatArray, shape: Mapping[str, Any]) -> float:
    """The lowest ground height over the wall's plan extent, metres."""
    xs = [lo[0] - 4.0, hi[0] + 4.0]
    pts = [[x, y] for x in xs for y in (-_WALL_THICKNESS, 0.0)]
    return float(ground_height(dict(shape), pts).min())


def _shaped_ground(
    lo: FloatArray, hi: FloatArray, shape: Mapping[str, Any], cells: int = 8
) -> SceneMesh:
    """The ground square of ``_ground`` on the sloped planes of ``shape``, with a vertical
    riser at its step (if any)."""
    g = dict(shape)
    cx, cy = (lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2
    x0, x1 = cx - _GROUND_HALF, cx + _GROUND_HALF
    y0, y1 = cy - _GROUND_HALF, cy + _GROUND_HALF
    step = g.get("step_x")
    spans = [(x0, x1)] if step is None else [(x0, float(step)), (float(step), x1)]
    verts: list[FloatArray] = []
    faces: list[Any] = []
    base = 0
    for k, (a, b) in enumerate(spans):
        xs = np.linspace(a, b, cells + 1)
        ys = np.linspace(y0, y1, cells + 1)
        gx, gy = np.meshgrid(xs, ys, indexing="ij")
        xy = np.column_stack([gx.ravel(), gy.ravel()])
        # each span on its own plane (the step's edge belongs to the span beyond it)
        probe = xy.copy()
        probe[:, 0] = np.clip(probe[:, 0], a + 1e-6, b - 1e-6) if k == 0 else probe[:, 0]
        z = ground_height(g, probe)
        verts.append(np.column_stack([xy, z]))
        i, j = np.meshgrid(np.arange(cells), np.arange(cells), indexing="ij")
        p00 = (i * (cells + 1) + j).ravel() + base
        p10, p01 = p00 + cells + 1, p00 + 1
        p11 = p10 + 1
        faces += [np.stack([p00, p10, p11], 1), np.stack([p00, p11, p01], 1)]
        base += len(xy)
    if step is not None:
        s = float(step)
        lo_z = ground_height(g, [[s - 1e-6, y0], [s - 1e-6, y1]])
        hi_z = ground_height(g, [[s, y0], [s, y1]])
        riser = np.array([[s, y0, lo_z[0]], [s, y1, lo_z[1]], [s, y1, hi_z[1]], [s, y0, hi_z[0]]])
        verts.append(riser)
        faces.append(np.array([[base, base + 1, base + 2], [base, base + 2, base + 3]]))
    v = np.concatenate(verts)
    f = np.concatenate(faces)
    n = len(f)
    return labelled_mesh(v, f, np.zeros(n), np.full(n, -1), 1)


def _wall(bg: MeshParts, lo: FloatArray, hi: FloatArray, *, z0: float = -0.3) -> dict[str, Any]:
    x0, x1 = lo[0] - 4.0, hi[0] + 4.0
    top = hi[2] + 2.5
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


def _corner_building(
    bg: MeshParts,
    lo: FloatArray,
    hi: FloatArray,
    corner_x: float,
    left_x: float | None = None,
    back_y: float | None = None,
) -> dict[str, Any]:
    """An L plan's building: one solid block at x <= ``corner_x``, y <= 0, its front face the
    plane y = 0 and its side face the plane x = ``corner_x``, 2.5 m taller than the scaffold; a
    U plan's also ends at x = ``left_x`` (its left face), a closed plan's at y = ``back_y``
    (its back face)."""
    lo3 = [
        lo[0] - 4.0 if left_x is None else left_x,
        min(lo[1], 0.0) - 4.0 if back_y is None else back_y,
        -0.3,
    ]
    hi3 = [corner_x, 0.0, hi[2] + 2.5]
    bg.slab(lo3, hi3)
    return {"name": "building", "bounds": [lo3, hi3], "corner_x": corner_x}


def _angled_building(
    bg: MeshParts, lo: FloatArray, hi: FloatArray, corner: FloatArray, angle_deg: float
) -> dict[str, Any]:
    """An angled plan's building: a block behind the front face y = 0 up to the ``corner``
    (2,) and one behind the second face, which runs from the corner along ``(cos a, -sin a)``,
    each 8 m deep and 2.5 m taller than the scaffold (the two solid together: an obtuse
    external corner)."""
    a = np.radians(angle_deg)
    u = np.array([np.cos(a), -np.sin(a), 0.0])
    n = np.array([np.sin(a), np.cos(a), 0.0])
    top, depth = float(hi[2]) + 2.5, 8.0
    x0 = float(lo[0]) - 4.0
    bg.slab([x0, -depth, -0.3], [float(corner[0]), 0.0, top])
    reach = float(np.linalg.norm(hi[:2] - lo[:2])) + 4.0
    c = np.array([corner[0], corner[1], 0.0])
    centre = c + u * reach / 2 - n * depth / 2 + np.array([0.0, 0.0, (top - 0.3) / 2])
    half = [u * reach / 2, n * depth / 2, [0.0, 0.0, (top + 0.3) / 2]]
    bg.box(centre, half, int(SemanticClass.BACKGROUND), -1)
    return {
        "name": "building",
        "corner": [float(corner[0]), float(corner[1])],
        "angle_deg": angle_deg,
    }


def _clutter(
    bg: MeshParts,
    rng: np.random.Generator,
    lo: FloatArray,
    hi: FloatArray,
    hz: Callable[[float, float], float] | None = None,
) -> list[dict[str, Any]]:
    hz = hz or (lambda x, y: 0.0)
    front = hi[1] + 1.5
    out: list[dict[str, Any]] = []
    # a stack of tubes lying along x: rows of 6, layers of 4, 5, 6... 3 layers
    length = float(rng.uniform(3.0, 4.0))
    x = float(rng.uniform(lo[0], max(lo[0], hi[0] - length)))
    y = front + float(rng.uniform(0.5, 2.0))
    z0 = hz(x + length / 2, y)
    r = 0.0483 / 2
    for layer in range(3):
        for k in range(6 - layer):
            cy = y + (k + layer / 2) * 2 * r
            cz = z0 + r + layer * r * np.sqrt(3)
            bg.tube([x, cy, cz], [x + length, cy, cz], r, SemanticClass.BACKGROUND, -1)
    out.append({"name": "tube_stack", "origin": [x, y, z0], "length": length})
    # a stack of boards beside the scaffold's end
    x = hi[0] + 1.5 + float(rng.uniform(0.0, 1.5))
    y = float(rng.uniform(lo[1], hi[1] + 2.0))
    size = [0.6, 3.0, float(rng.uniform(0.3, 0.7))]
    z0 = hz(x + size[0] / 2, y + size[1] / 2)
    bg.slab([x, y, z0], [x + size[0], y + size[1], z0 + size[2]])
    out.append({"name": "board_stack", "origin": [x, y, z0], "size": size})
    # a pallet with boxed fittings in front
    x = float(rng.uniform(lo[0], hi[0]))
    y = front + float(rng.uniform(2.5, 4.0))
    z0 = hz(x + 0.6, y + 0.4)
    bg.slab([x, y, z0], [x + 1.2, y + 0.8, z0 + 0.15])
    h = float(rng.uniform(0.4, 0.9))
    bg.slab([x + 0.1, y + 0.05, z0 + 0.15], [x + 1.1, y + 0.75, z0 + 0.15 + h])
    out.append({"name": "pallet", "origin": [x, y, z0], "size": [1.2, 0.8, 0.15 + h]})
    return out


def _person(bg: MeshParts, foot: FloatArray) -> None:
    x, y, z = (float(v) for v in foot)
    b = int(SemanticClass.BACKGROUND)
    for dx in (-0.1, 0.1):
        bg.tube([x + dx, y, z], [x + dx, y, z + 0.85], 0.07, b, -1)
    bg.slab([x - 0.2, y - 0.12, z + 0.85], [x + 0.2, y + 0.12, z + 1.45])
    for dx in (-0.25, 0.25):
        bg.tube([x + dx, y, z + 0.8], [x + dx, y, z + 1.42], 0.045, b, -1)
    bg.tube([x, y, z + 1.45], [x, y, z + 1.75], 0.1, b, -1)


def _people(
    bg: MeshParts,
    rng: np.random.Generator,
    model: ScaffoldModel,
    lo: FloatArray,
    hi: FloatArray,
    hz: Callable[[float, float], float] | None = None,
) -> list[dict[str, Any]]:
    out: list[dict[str, Any]] = []
    ground = np.array([float(rng.uniform(lo[0], hi[0])), hi[1] + float(rng.uniform(1.0, 1.6)), 0.0])
    if hz is not None:
        ground[2] = hz(float(ground[0]), float(ground[1]))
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
