"""PointCloud: float64 xyz in metres plus named per-point fields; immutable."""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from types import MappingProxyType
from typing import Any

import numpy as np
import numpy.typing as npt

from scaffscan._validate import as_points
from scaffscan.cloud._fields import FIELDS
from scaffscan.errors import InvalidInputError, MissingFieldError
from scaffscan.geometry import RigidTransform
from scaffscan.typing import ArrayLike, FloatArray

__all__ = ["PointCloud"]

_NAME_OK = set("abcdefghijklmnopqrstuvwxyz0123456789_")


def _frozen(a: npt.NDArray[Any]) -> npt.NDArray[Any]:
    a.flags.writeable = False
    return a


def _check_fits(name: str, arr: npt.NDArray[Any], dtype: np.dtype[Any]) -> None:
    """Refuse a cast to an integer field that would wrap or truncate values."""
    if dtype.kind not in "iu" or arr.size == 0 or arr.dtype.kind not in "biuf":
        return
    info = np.iinfo(dtype)
    lo, hi = arr.min(), arr.max()
    if lo < info.min or hi > info.max:
        raise InvalidInputError(
            f"field {name!r} holds values {lo}..{hi} that do not fit its type {dtype.name} "
            f"({info.min}..{info.max}); store them under another field name"
        )
    if arr.dtype.kind == "f" and not np.array_equal(arr, np.round(arr)):
        raise InvalidInputError(f"field {name!r} must hold whole numbers; got fractions")


def _as_field(name: str, values: ArrayLike, n: int, *, copy: bool) -> npt.NDArray[Any]:
    if not name or not set(name) <= _NAME_OK or name[0].isdigit() or name in {"x", "y", "z"}:
        raise InvalidInputError(
            f"field name {name!r} must be lower-case letters, digits and '_' (not x, y or z)"
        )
    spec = FIELDS.get(name)
    arr = np.asarray(values)
    if spec is not None and arr.dtype != spec.dtype:
        _check_fits(name, arr, spec.dtype)
        arr = arr.astype(spec.dtype)
    if arr.dtype.kind not in "biuf":
        raise InvalidInputError(f"field {name!r} must be numeric; got dtype {arr.dtype}")
    if arr.ndim == 0 or arr.shape[0] != n:
        raise InvalidInputError(
            f"field {name!r} must have one row per point ({n}); got shape {arr.shape}"
        )
    if spec is not None:
        want = (n,) if spec.width == 1 else (n, spec.width)
        if arr.shape != want:
            raise InvalidInputError(f"field {name!r} must have shape {want}; got {arr.shape}")
    elif arr.ndim > 2:
        raise InvalidInputError(f"field {name!r} must be 1-D or 2-D; got shape {arr.shape}")
    # A read-only view never freezes the caller's own array.
    return _frozen(np.array(arr, copy=True) if copy else arr.view())


class PointCloud:
    """Points in metres (float64, any frame, site-grid coordinates kept exact) and fields.

    Parameters
    ----------
    xyz : array_like of shape (n, 3)
        Coordinates in metres; finite.
    fields : mapping of str to array_like
        Per-point fields, each with n rows. Standard names (see ``scaffscan.cloud.FIELDS``) are
        cast to their dtype and shape; other names keep theirs.
    copy : bool
        Copy the arrays (default). Readers that own their arrays pass ``False``.

    Examples
    --------
    >>> cloud = PointCloud([[0, 0, 0], [1, 0, 0]], fields={"intensity": [10, 20]})
    >>> len(cloud), cloud.field_names, cloud["intensity"].dtype.name
    (2, ('intensity',), 'float32')
    >>> cloud.with_fields(label=[1, 2])["label"].tolist()
    [1, 2]
    """

    __slots__ = ("_fields", "_xyz")

    def __init__(
        self,
        xyz: ArrayLike,
        fields: Mapping[str, ArrayLike] | None = None,
        *,
        copy: bool = True,
    ) -> None:
        pts = as_points(xyz, name="xyz")
        self._xyz: FloatArray = _frozen(np.array(pts, copy=True) if copy else pts.view())
        n = len(pts)
        self._fields = MappingProxyType(
            {k: _as_field(k, v, n, copy=copy) for k, v in (fields or {}).items()}
        )

    # ----------------------------------------------------------------- access
    @property
    def xyz(self) -> FloatArray:
        """Coordinates of shape (n, 3), metres, read-only."""
        return self._xyz

    @property
    def fields(self) -> Mapping[str, npt.NDArray[Any]]:
        """Read-only mapping of field name to array."""
        return self._fields

    @property
    def field_names(self) -> tuple[str, ...]:
        return tuple(self._fields)

    def __len__(self) -> int:
        return len(self._xyz)

    def __contains__(self, name: object) -> bool:
        return name in self._fields

    def __getitem__(self, name: str) -> npt.NDArray[Any]:
        try:
            return self._fields[name]
        except KeyError:
            have = ", ".join(self._fields) or "none"
            raise MissingFieldError(f"the cloud has no field {name!r}; it has: {have}") from None

    def __repr__(self) -> str:
        return f"PointCloud(n={len(self)}, fields={list(self._fields)})"

    @property
    def bounds(self) -> FloatArray:
        """``[[xmin, ymin, zmin], [xmax, ymax, zmax]]``; NaN for an empty cloud."""
        if len(self) == 0:
            return np.full((2, 3), np.nan)
        return np.stack([self._xyz.min(axis=0), self._xyz.max(axis=0)])

    # -------------------------------------------------------------- new clouds
    def with_fields(self, **fields: ArrayLike) -> PointCloud:
        """A new cloud with these fields added or replaced."""
        n = len(self)
        merged: dict[str, ArrayLike] = dict(self._fields)
        merged.update({k: _as_field(k, v, n, copy=True) for k, v in fields.items()})
        return self._make(self._xyz, merged)

    def without_fields(self, *names: str) -> PointCloud:
        """A new cloud without these fields (missing names raise)."""
        for name in names:
            self[name]
        return self._make(self._xyz, {k: v for k, v in self._fields.items() if k not in names})

    def with_xyz(self, xyz: ArrayLike) -> PointCloud:
        """A new cloud with other coordinates (same count) and the same fields."""
        pts = as_points(xyz, name="xyz")
        if len(pts) != len(self):
            raise InvalidInputError(f"xyz must have {len(self)} rows; got {len(pts)}")
        return self._make(np.array(pts, copy=True), dict(self._fields))

    def select(self, index: ArrayLike) -> PointCloud:
        """A new cloud of the points picked by a boolean mask (n,) or an index array."""
        idx = np.asarray(index)
        if idx.dtype == bool and idx.shape != (len(self),):
            raise InvalidInputError(f"mask must have shape ({len(self)},); got {idx.shape}")
        if idx.dtype != bool and idx.dtype.kind not in "iu":
            raise InvalidInputError(f"index must be a boolean mask or integers; got {idx.dtype}")
        return self._make(self._xyz[idx], {k: v[idx] for k, v in self._fields.items()})

    def transformed(self, transform: RigidTransform) -> PointCloud:
        """A new cloud moved by a rigid transform; normals are rotated with it."""
        fields = dict(self._fields)
        if "normal" in fields:
            fields["normal"] = transform.apply_vectors(fields["normal"]).astype(np.float32)
        return self._make(transform.apply(self._xyz), fields)

    @classmethod
    def concat(cls, clouds: Iterable[PointCloud]) -> PointCloud:
        """Join clouds; a field is kept only where every cloud has it."""
        parts = list(clouds)
        if not parts:
            return cls(np.empty((0, 3)))
        names = [k for k in parts[0].field_names if all(k in c for c in parts)]
        xyz = np.concatenate([c.xyz for c in parts])
        fields = {k: np.concatenate([c[k] for c in parts]) for k in names}
        return cls._make(xyz, fields)

    @classmethod
    def _make(cls, xyz: FloatArray, fields: Mapping[str, ArrayLike]) -> PointCloud:
        """Build from trusted arrays without copying (internal)."""
        obj = cls.__new__(cls)
        obj._xyz = _frozen(np.asarray(xyz, dtype=np.float64).view())
        n = len(obj._xyz)
        obj._fields = MappingProxyType(
            {k: _as_field(k, v, n, copy=False) for k, v in fields.items()}
        )
        return obj
