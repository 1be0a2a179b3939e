"""Rigid transforms in float64, safe for site-grid coordinates."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from scaffscan._validate import as_points, as_vector
from scaffscan.errors import InvalidInputError
from scaffscan.typing import ArrayLike, FloatArray

__all__ = ["RigidTransform", "rotation_matrix"]


def rotation_matrix(axis: ArrayLike, angle_deg: float) -> FloatArray:
    """Rotation matrix of shape (3, 3) about ``axis`` by ``angle_deg`` (right-handed).

    Examples
    --------
    >>> np.round(rotation_matrix([0, 0, 1], 90) @ [1, 0, 0], 12).tolist()
    [0.0, 1.0, 0.0]
    """
    a = as_vector(axis, name="axis")
    norm = float(np.linalg.norm(a))
    if norm == 0.0:
        raise InvalidInputError("axis must be non-zero; got [0, 0, 0]")
    x, y, z = a / norm
    t = np.deg2rad(float(angle_deg))
    c, s = np.cos(t), np.sin(t)
    C = 1.0 - c
    return np.array(
        [
            [c + x * x * C, x * y * C - z * s, x * z * C + y * s],
            [y * x * C + z * s, c + y * y * C, y * z * C - x * s],
            [z * x * C - y * s, z * y * C + x * s, c + z * z * C],
        ]
    )


@dataclass(frozen=True, eq=False)
class RigidTransform:
    """``p' = rotation @ p + translation``; rotation (3, 3) orthonormal, translation (3,) metres.

    Examples
    --------
    >>> T = RigidTransform.from_yaw_deg(90, translation=[835000.0, 817000.0, 0.0])
    >>> T.apply([[1.0, 0.0, 0.0]]).round(9).tolist()
    [[835000.0, 817001.0, 0.0]]
    >>> np.allclose((T.inverse() @ T).matrix, np.eye(4))
    True
    """

    rotation: FloatArray = field(default_factory=lambda: np.eye(3))
    translation: FloatArray = field(default_factory=lambda: np.zeros(3))

    def __post_init__(self) -> None:
        r = np.array(self.rotation, dtype=np.float64)
        t = as_vector(self.translation, name="translation")
        if r.shape != (3, 3) or not np.isfinite(r).all():
            raise InvalidInputError(f"rotation must be a finite (3, 3) matrix; got {r.shape}")
        if not np.allclose(r @ r.T, np.eye(3), atol=1e-6) or np.linalg.det(r) < 0:
            raise InvalidInputError("rotation must be orthonormal with determinant +1")
        r.flags.writeable = False
        t = t.copy()
        t.flags.writeable = False
        object.__setattr__(self, "rotation", r)
        object.__setattr__(self, "translation", t)

    @classmethod
    def identity(cls) -> RigidTransform:
        return cls()

    @classmethod
    def from_matrix(cls, matrix: ArrayLike) -> RigidTransform:
        """From a homogeneous (4, 4) matrix."""
        m = np.asarray(matrix, dtype=np.float64)
        if m.shape != (4, 4) or not np.allclose(m[3], [0, 0, 0, 1]):
            raise InvalidInputError(f"matrix must be homogeneous (4, 4); got shape {m.shape}")
        return cls(rotation=m[:3, :3], translation=m[:3, 3])

    @classmethod
    def from_yaw_deg(cls, yaw_deg: float, *, translation: ArrayLike = (0, 0, 0)) -> RigidTransform:
        """Rotation about +z by ``yaw_deg`` followed by ``translation``."""
        return cls(
            rotation=rotation_matrix([0, 0, 1], yaw_deg),
            translation=as_vector(translation, name="translation"),
        )

    @classmethod
    def from_axis_angle_deg(
        cls, axis: ArrayLike, angle_deg: float, *, translation: ArrayLike = (0, 0, 0)
    ) -> RigidTransform:
        return cls(
            rotation=rotation_matrix(axis, angle_deg),
            translation=as_vector(translation, name="translation"),
        )

    @property
    def matrix(self) -> FloatArray:
        """Homogeneous matrix of shape (4, 4)."""
        m = np.eye(4)
        m[:3, :3] = self.rotation
        m[:3, 3] = self.translation
        return m

    def apply(self, points: ArrayLike) -> FloatArray:
        """Transform points of shape (n, 3); returns a new float64 array."""
        p = as_points(points)
        return p @ self.rotation.T + self.translation

    def apply_vectors(self, vectors: ArrayLike) -> FloatArray:
        """Rotate direction vectors of shape (n, 3) (no translation)."""
        v = as_points(vectors, name="vectors")
        return v @ self.rotation.T

    def inverse(self) -> RigidTransform:
        rt = self.rotation.T
        return RigidTransform(rotation=rt, translation=-(rt @ self.translation))

    def __matmul__(self, other: RigidTransform) -> RigidTransform:
        """``(a @ b).apply(p) == a.apply(b.apply(p))``."""
        return RigidTransform(
            rotation=self.rotation @ other.rotation,
            translation=self.rotation @ other.translation + self.translation,
        )

    @property
    def angle_deg(self) -> float:
        """Rotation angle in degrees, in [0, 180]."""
        c = (np.trace(self.rotation) - 1.0) / 2.0
        return float(np.degrees(np.arccos(np.clip(c, -1.0, 1.0))))
