"""Tiny hand-built sites from trimesh primitives, for the scanner's doctests and tests.

These are not the scaffold generator: a few tubes, a deck, the ground and a wall, enough to check
what the scanner sees. Internal; use ``scaffscan.synth.build_site`` for real sites.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import trimesh

from scaffscan.model import (
    TUBE_DIAMETER,
    Board,
    Component,
    ComponentKind,
    ScaffoldModel,
    SemanticClass,
    Tube,
    semantic_class,
)
from scaffscan.synth._site import SceneMesh, Site
from scaffscan.typing import ArrayLike

__all__ = ["box_mesh", "scene_site", "small_site", "tube_mesh"]

TUBE_SECTIONS = 32


def _part(mesh: trimesh.Trimesh, label: int, component: int) -> SceneMesh:
    k = len(mesh.faces)
    return SceneMesh(
        vertices=np.asarray(mesh.vertices, dtype=np.float64),
        faces=np.asarray(mesh.faces, dtype=np.int64),
        face_label=np.full(k, label, dtype=np.uint8),
        face_component=np.full(k, component, dtype=np.int32),
    )


def tube_mesh(
    start: ArrayLike, end: ArrayLike, *, diameter: float = TUBE_DIAMETER
) -> trimesh.Trimesh:
    """A closed cylinder of ``diameter`` metres around the axis from ``start`` to ``end``."""
    seg = np.array([start, end], dtype=np.float64)
    mesh: trimesh.Trimesh = trimesh.creation.cylinder(
        radius=diameter / 2, segment=seg, sections=TUBE_SECTIONS
    )
    return mesh


def box_mesh(lo: ArrayLike, hi: ArrayLike) -> trimesh.Trimesh:
    """An axis-aligned box from corner ``lo`` to corner ``hi`` (3,), metres."""
    lo_, hi_ = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
    box: trimesh.Trimesh = trimesh.creation.box(extents=hi_ - lo_)
    box.apply_translation((lo_ + hi_) / 2)
    return box


def scene_site(
    components: Sequence[Component],
    *,
    background: Sequence[trimesh.Trimesh] = (),
    wall_y: float | None = 0.0,
) -> Site:
    """A site from tube and flat board components plus background meshes.

    Tubes become closed cylinders; boards become boxes hanging ``thickness`` below their corners
    (axis-aligned boards only).
    """
    parts = []
    for i, comp in enumerate(components):
        shape = comp.shape
        if isinstance(shape, Tube):
            mesh = tube_mesh(shape.start, shape.end, diameter=shape.diameter)
        elif isinstance(shape, Board):
            lo, hi = shape.corners.min(axis=0), shape.corners.max(axis=0)
            mesh = box_mesh(lo - [0, 0, shape.thickness], hi)
        else:  # pragma: no cover - the test scenes hold no stairs
            raise TypeError(f"no mesh for {type(shape).__name__}")
        parts.append(_part(mesh, int(semantic_class(comp.kind)), i))
    parts += [_part(m, int(SemanticClass.BACKGROUND), -1) for m in background]
    return Site(
        model=ScaffoldModel(tuple(components)),
        mesh=SceneMesh.concat(parts),
        wall_y=wall_y,
        metadata={"builder": "scaffscan.synth._testscene"},
    )


def ground_and_wall(*, x: tuple[float, float] = (-15.0, 25.0)) -> list[trimesh.Trimesh]:
    """Ground (top face z = 0) and a building wall (front face y = 0, 8 m high)."""
    return [
        box_mesh([x[0], -3.0, -0.2], [x[1], 30.0, 0.0]),
        box_mesh([x[0] + 5, -0.4, 0.0], [x[1] - 5, 0.0, 8.0]),
    ]


def small_site(
    *, n_bays: int = 2, n_lifts: int = 1, bay_length: float = 2.07, deck_z: float = 2.0
) -> Site:
    """A plain scaffold: uprights at y = 0.3 and 1.03, and per lift (2 m apart from ``deck_z``)
    two ledgers under the decks, a guardrail 1 m above them and one deck per bay.

    Component order: uprights (inner row then outer), then per lift ledgers, guardrail, decks.
    """
    xs = np.arange(n_bays + 1) * bay_length
    levels = deck_z + 2.0 * np.arange(n_lifts)
    top = levels[-1] + 1.5
    comps: list[Component] = []
    for row, y in (("i", 0.3), ("o", 1.03)):
        comps += [
            Component(
                f"U{row}{j}",
                ComponentKind.UPRIGHT,
                Tube(np.array([x, y, 0.0]), np.array([x, y, top])),
            )
            for j, x in enumerate(xs)
        ]
    for k, z in enumerate(levels, start=1):
        for row, y in (("i", 0.3), ("o", 1.03)):
            comps.append(
                Component(
                    f"L{row}{k}",
                    ComponentKind.LEDGER,
                    Tube(
                        np.array([xs[0] - 0.1, y + 0.05, z - 0.06]),
                        np.array([xs[-1] + 0.1, y + 0.05, z - 0.06]),
                    ),
                )
            )
        comps.append(
            Component(
                f"G{k}",
                ComponentKind.GUARDRAIL,
                Tube(
                    np.array([xs[0] - 0.1, 1.08, z + 1.0]),
                    np.array([xs[-1] + 0.1, 1.08, z + 1.0]),
                ),
            )
        )
        for j in range(n_bays):
            x0, x1 = xs[j] + 0.05, xs[j + 1] - 0.05
            corners = [[x0, 0.35, z], [x1, 0.35, z], [x1, 0.98, z], [x0, 0.98, z]]
            comps.append(Component(f"P{k}-{j}", ComponentKind.PLATFORM, Board(np.array(corners))))
    return scene_site(comps, background=ground_and_wall(x=(-15.0, xs[-1] + 15.0)))
