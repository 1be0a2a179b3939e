"""glTF binary (GLB) through trimesh: one node per component, coloured by status, the cloud as
points.

glTF stores float32, so every position is relative to the scene origin (metres), which the
scene's extras hold (``origin``), with the report's verdict; each component's mesh carries its
id, kind, status, bay, lift and (for tubes) its axis in the input frame as extras. Node names
are component ids; the cloud (a subset, coloured by status) is the node ``cloud``.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from scaffscan.cloud import PointCloud
from scaffscan.export._common import component_mesh, scene_of
from scaffscan.model import Report, Tube
from scaffscan.report import STATUS_CODES, atomic_output, label_points, verdict
from scaffscan.typing import RngLike

__all__ = ["STATUS_RGBA", "build_glb_scene", "write_glb"]

STATUS_RGBA: dict[str, tuple[int, int, int, int]] = {
    "none": (158, 163, 171, 255),
    "ok": (46, 158, 69, 255),
    "finding": (240, 117, 0, 255),
    "missing": (224, 31, 31, 255),
    "not_observed": (112, 72, 232, 255),
}
"""The colour of each status (RGBA, 0-255), as in the report's 3D view."""


def build_glb_scene(
    report: Report, *, cloud: PointCloud | None = None, max_points: int = 500_000, rng: RngLike = 0
) -> Any:
    """The ``trimesh.Scene`` that :func:`write_glb` exports."""
    import trimesh

    scene = scene_of(report)
    o = scene.origin
    out = trimesh.Scene()
    rows = zip(scene.model.components, scene.statuses, scene.guids, strict=True)
    for i, (c, status, guid) in enumerate(rows):
        v, t = component_mesh(scene, i)
        colours = np.tile(np.array(STATUS_RGBA[status], dtype=np.uint8), (len(t), 1))
        mesh = trimesh.Trimesh(vertices=v - o, faces=t, face_colors=colours, process=False)
        extras: dict[str, Any] = {
            "id": c.id,
            "kind": c.kind.value,
            "status": status,
            "ifc_guid": guid,
            "bay": c.bay,
            "lift": c.lift,
        }
        if isinstance(c.shape, Tube):
            extras["axis"] = c.shape.axis.tolist()
        mesh.metadata.update(extras)
        out.add_geometry(mesh, node_name=c.id, geom_name=c.id)
    if cloud is not None and len(cloud):
        gen = np.random.default_rng(rng)
        n = len(cloud)
        pick = np.sort(gen.choice(n, size=max_points, replace=False)) if n > max_points else None
        xyz = cloud.xyz if pick is None else cloud.xyz[pick]
        comp = label_points(scene.model, xyz, rng=gen)
        names = [*scene.statuses, "none"]
        rgba = np.array([STATUS_RGBA[s] for s in names], dtype=np.uint8)
        colours = rgba[np.where(comp >= 0, comp, len(scene.statuses))]
        pc = trimesh.PointCloud(xyz - o, colors=colours)  # type: ignore[no-untyped-call]
        out.add_geometry(pc, node_name="cloud", geom_name="cloud")
    out.metadata.update(
        {
            "generator": "scaffscan",
            "origin": o.tolist(),
            "units": "m",
            "verdict": verdict(report).verdict,
            "status_codes": dict(STATUS_CODES),
        }
    )
    return out


def write_glb(
    report: Report,
    path: str | os.PathLike[str],
    *,
    cloud: PointCloud | None = None,
    max_points: int = 500_000,
    rng: RngLike = 0,
) -> Path:
    """Write ``report`` (and a subset of at most ``max_points`` of ``cloud``) as GLB."""
    data = build_glb_scene(report, cloud=cloud, max_points=max_points, rng=rng).export(
        file_type="glb"
    )
    target = Path(path)
    with atomic_output(target) as tmp:
        tmp.write_bytes(data)
    return target
