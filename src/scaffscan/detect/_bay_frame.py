"""A bay's plan frame: its corner, unit axes along and across it, and its size."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from scaffscan.model import Bay
from scaffscan.typing import BoolArray, FloatArray

__all__ = ["_Frame"]


@dataclass(frozen=True)
class _Frame:
    """A bay's plan frame: ``origin`` (corner 0), unit ``u`` (corners 0 to 1), ``v`` (0 to 3)."""

    origin: FloatArray
    u: FloatArray
    v: FloatArray
    length: float
    width: float

    @classmethod
    def of(cls, bay: Bay) -> _Frame:
        c = bay.corners
        e1 = np.array([*(c[1, :2] - c[0, :2]), 0.0])
        e2 = np.array([*(c[3, :2] - c[0, :2]), 0.0])
        u = e1 / np.linalg.norm(e1)
        v = e2 - (e2 @ u) * u
        v = v / np.linalg.norm(v)
        return cls(np.array([c[0, 0], c[0, 1], 0.0]), u, v, bay.length, float(e2 @ v))

    def local(self, xyz: FloatArray) -> tuple[FloatArray, FloatArray]:
        d = xyz - self.origin
        return d @ self.u, d @ self.v

    def inside(self, xyz: FloatArray, inset: tuple[float, float]) -> BoolArray:
        a, b = self.local(xyz)
        iu, iv = inset
        out: BoolArray = (a > iu) & (a < self.length - iu) & (b > iv) & (b < self.width - iv)
        return out
