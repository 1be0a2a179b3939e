"""What the alignment matches: samples along a model's members, its upright feet, its ground."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree as KDTree

from scaffscan.model import (
    Board,
    ComponentKind,
    ScaffoldModel,
    Stair,
    Tube,
)
from scaffscan.typing import FloatArray

__all__ = ["Samples", "member_samples", "model_ground", "upright_feet"]


@dataclass(frozen=True, eq=False)
class Samples:
    """Points along the members (n, 3), their unit directions (n, 3) (zero: a point sample)
    and normals (n, 3) (non-zero: a plane sample)."""

    xyz: FloatArray
    direction: FloatArray
    normal: FloatArray


def _line_samples(a: FloatArray, b: FloatArray, step: float) -> tuple[FloatArray, FloatArray]:
    d = b - a
    length = float(np.linalg.norm(d))
    n = max(2, int(np.ceil(length / step)) + 1)
    t = np.linspace(0.0, 1.0, n)[:, None]
    u = d / length if length > 0 else np.zeros(3)
    return a + t * d, np.tile(u, (n, 1))


def member_samples(model: ScaffoldModel, step: float) -> Samples:
    """Samples ``step`` metres apart along tube axes and stair stringers (line samples) and a
    grid ``2 * step`` apart inside boards other than base plates (plane samples)."""
    xyz: list[FloatArray] = []
    dirs: list[FloatArray] = []
    nrm: list[FloatArray] = []
    for c in model.components:
        shape = c.shape
        if isinstance(shape, Tube):
            p, d = _line_samples(shape.start, shape.end, step)
            xyz.append(p)
            dirs.append(d)
            nrm.append(np.zeros_like(p))
        elif isinstance(shape, Stair):
            k = shape.corners
            for a, b in ((k[0], k[3]), (k[1], k[2])):  # the stringers, foot to head
                p, d = _line_samples(a, b, step)
                xyz.append(p)
                dirs.append(d)
                nrm.append(np.zeros_like(p))
        elif isinstance(shape, Board) and c.kind != ComponentKind.BASE_PLATE:
            k = shape.corners
            e1, e2 = k[1] - k[0], k[3] - k[0]
            n1 = max(2, int(np.ceil(np.linalg.norm(e1) / (2 * step))) + 1)
            n2 = max(2, int(np.ceil(np.linalg.norm(e2) / (2 * step))) + 1)
            u, v = np.meshgrid(np.linspace(0.05, 0.95, n1), np.linspace(0.05, 0.95, n2))
            p = k[0] + u.reshape(-1, 1) * e1 + v.reshape(-1, 1) * e2
            xyz.append(p)
            dirs.append(np.zeros_like(p))
            nrm.append(np.tile(shape.normal, (len(p), 1)))
    if not xyz:
        return Samples(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 3)))
    return Samples(np.concatenate(xyz), np.concatenate(dirs), np.concatenate(nrm))


def upright_feet(model: ScaffoldModel, *, merge: float) -> FloatArray:
    """The lowest foot (3,) of the uprights at each plan position (within ``merge`` metres),
    (k, 3): an upright drawn or detected in pieces, one per lift, counts once."""
    ups = [c.shape for c in model.components if c.kind == ComponentKind.UPRIGHT]
    feet = [s.start if s.start[2] <= s.end[2] else s.end for s in ups if isinstance(s, Tube)]
    f = np.asarray(feet, dtype=np.float64).reshape(-1, 3)
    if len(f) < 2:
        return f
    f = f[np.argsort(f[:, 2], kind="stable")]
    pairs = KDTree(f[:, :2]).query_pairs(merge, output_type="ndarray")
    drop = np.zeros(len(f), dtype=bool)
    for i, j in sorted(map(tuple, pairs)):  # keep the lower (earlier) of each close pair
        if not drop[i]:
            drop[j] = True
    return np.asarray(f[~drop])


def model_ground(model: ScaffoldModel, feet: FloatArray) -> float:
    """The design's ground: its lowest geometry (base plates stand on it), else the feet."""
    zs = [float(feet[:, 2].min())] if len(feet) else []
    for c in model.components:
        s = c.shape
        if isinstance(s, Tube):
            zs.append(float(min(s.start[2], s.end[2])))
        else:
            zs.append(float(s.corners[:, 2].min()))
    return min(zs) if zs else 0.0
