"""Which component each point of a cloud shows: the nearest component surface within reach.

The as-built model's surfaces (tubes as cylinders, boards as boxes, stairs as treads and
stringers, :func:`scaffscan.model.mesh_scaffold`) are sampled evenly and every point takes the
component of its nearest sample when that sample lies within reach (4 cm); other points are no
component (-1). The labelled cloud exports and the report's 3D view colour points this way.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from scaffscan._validate import as_points, check_positive
from scaffscan.model import ScaffoldModel, mesh_scaffold, semantic_class
from scaffscan.typing import ArrayLike, FloatArray, RngLike

__all__ = ["LabelParams", "label_points", "semantic_labels"]


@dataclass(frozen=True)
class LabelParams:
    """How points are given to components.

    Attributes
    ----------
    reach : float
        Largest distance from a point to its component's surface, metres (scan noise and the
        model's fit error together; 3 cm). A point is given to the component of its nearest
        surface sample when that sample lies within ``reach + spacing`` (4 cm).
    spacing : float
        Mean spacing of the surface samples, metres (1 cm); widened so no more than
        ``max_samples`` are drawn.
    max_samples : int
        Cap on the surface samples (memory and time on large sites).
    """

    reach: float = 0.03
    spacing: float = 0.01
    max_samples: int = 3_000_000

    def __post_init__(self) -> None:
        check_positive(self.reach, name="reach")
        check_positive(self.spacing, name="spacing")
        check_positive(self.max_samples, name="max_samples")


def _surface_samples(
    model: ScaffoldModel, params: LabelParams, rng: np.random.Generator
) -> tuple[FloatArray, npt.NDArray[np.int32]]:
    mesh = mesh_scaffold(model, tube_sections=12)
    tri = mesh.vertices[mesh.faces]  # (k, 3, 3)
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    total = float(area.sum())
    if total <= 0.0:
        return np.empty((0, 3)), np.empty(0, dtype=np.int32)
    n = int(min(params.max_samples, max(1.0, total / params.spacing**2)))
    face = rng.choice(len(area), size=n, p=area / total)
    u, v = rng.random(n), rng.random(n)
    flip = u + v > 1.0
    u[flip], v[flip] = 1.0 - u[flip], 1.0 - v[flip]
    t = tri[face]
    pts = t[:, 0] + u[:, None] * (t[:, 1] - t[:, 0]) + v[:, None] * (t[:, 2] - t[:, 0])
    return pts, mesh.face_component[face].astype(np.int32)


def label_points(
    model: ScaffoldModel,
    xyz: ArrayLike,
    *,
    params: LabelParams | None = None,
    rng: RngLike = 0,
) -> npt.NDArray[np.int32]:
    """The component index (into ``model.components``) each point shows, -1 for none.

    Parameters
    ----------
    model : ScaffoldModel
        The as-built model, in the frame of ``xyz`` (metres).
    xyz : array_like of shape (n, 3)
        The points, metres.
    params : LabelParams, optional
        The reach and the sampling.
    rng : int or Generator
        Seeds the surface sampling.

    Returns
    -------
    ndarray of shape (n,), int32

    Examples
    --------
    >>> from scaffscan.model import Component, Tube
    >>> m = ScaffoldModel([Component("U1", "upright", Tube([0, 0, 0], [0, 0, 2]))])
    >>> label_points(m, [[0.024, 0, 1.0], [1.0, 0, 1.0]]).tolist()
    [0, -1]
    """
    p = params or LabelParams()
    pts = as_points(xyz, name="points")
    out = np.full(len(pts), -1, dtype=np.int32)
    if len(model) == 0 or len(pts) == 0:
        return out
    samples, comp = _surface_samples(model, p, np.random.default_rng(rng))
    if len(samples) == 0:
        return out
    from pykdtree.kdtree import KDTree

    origin = samples.mean(axis=0)
    tree = KDTree(np.ascontiguousarray(samples - origin))
    q = np.ascontiguousarray(pts - origin)
    dist, idx = tree.query(q, k=1, distance_upper_bound=p.reach + p.spacing)
    hit = np.isfinite(dist) & (idx < len(samples))
    out[hit] = comp[idx[hit]]
    return out


def semantic_labels(model: ScaffoldModel, component: ArrayLike) -> npt.NDArray[np.uint8]:
    """Per point, the :class:`~scaffscan.model.SemanticClass` of its component (0 for -1)."""
    comp = np.asarray(component, dtype=np.int64)
    table = np.array([int(semantic_class(c.kind)) for c in model.components] + [0], dtype=np.uint8)
    return table[np.where(comp >= 0, comp, len(model))]
