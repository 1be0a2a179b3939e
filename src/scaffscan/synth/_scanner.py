"""What the terrestrial and the SLAM scanner share: returns, intensity and the site checks.

Rays are cast by :class:`scaffscan.geometry.RayCaster` (Embree, single precision, in a frame
centred on the mesh; points are rebuilt in float64 in the site's local frame); it is imported
here and re-exported by :mod:`scaffscan.synth` as before.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from scaffscan._validate import check_positive, check_range
from scaffscan.cloud import PointCloud
from scaffscan.errors import InvalidInputError
from scaffscan.geometry import RayCaster
from scaffscan.model import SemanticClass
from scaffscan.synth._site import Site
from scaffscan.typing import FloatArray, IntArray

__all__ = ["INTENSITY_MAX", "MAX_RAYS", "RayCaster"]

INTENSITY_MAX = 65535.0
"""Intensity is reported on the LAS scale, 0..65535 (stored as float32)."""

MAX_RAYS = 2_000_000_000
"""A scan that would cast more rays than this is refused as a mistake in its parameters."""

CHUNK_RAYS = 1 << 20
"""Rays cast per Embree call: bounds memory to a few hundred MB whatever the scan size."""

# Diffuse reflectance per semantic class: galvanised steel tubes are bright, boards less so,
# ground and wall (background) darker.
_REFLECTANCE = np.full(256, 0.35, dtype=np.float32)
_REFLECTANCE[SemanticClass.VERTICAL] = 0.70
_REFLECTANCE[SemanticClass.HORIZONTAL] = 0.70
_REFLECTANCE[SemanticClass.BRACING] = 0.70
_REFLECTANCE[SemanticClass.RAKER] = 0.70
_REFLECTANCE[SemanticClass.PLATFORM] = 0.55
_REFLECTANCE[SemanticClass.STAIR] = 0.60

_INTENSITY_RANGE = 30.0  # metres at which the range term has fallen to a half
_INTENSITY_NOISE = 0.03  # relative

Progress = Callable[[float], None]


@dataclass
class Returns:
    """Returns of one batch of rays, before they become a PointCloud (internal)."""

    xyz: FloatArray
    face: npt.NDArray[np.int32]
    intensity: npt.NDArray[np.float32]
    ray: IntArray

    def to_cloud(
        self,
        caster: RayCaster,
        *,
        station: int,
        xyz: FloatArray | None = None,
        **extra: npt.ArrayLike,
    ) -> PointCloud:
        """The returns as a labelled cloud: ``label``, ``component`` from the faces hit,
        ``station``, ``intensity`` and any ``extra`` fields; ``xyz`` replaces the hit points
        (after drift or mixed pixels)."""
        pts = self.xyz if xyz is None else xyz
        fields: dict[str, npt.ArrayLike] = {
            "label": caster.face_label[self.face],
            "component": caster.face_component[self.face],
            "station": np.full(len(pts), station, dtype=np.int16),
            "intensity": self.intensity,
            **extra,
        }
        return PointCloud(pts, fields, copy=False)


def make_returns(
    caster: RayCaster,
    origins: FloatArray,
    directions: FloatArray,
    *,
    min_range: float,
    max_range: float,
    range_noise: float,
    rng: np.random.Generator,
) -> Returns:
    """Cast rays and turn first hits into noisy returns with intensity.

    A first hit closer than ``min_range`` blocks the beam and gives no return, as on a real
    scanner. Noise is Gaussian along the ray with standard deviation ``range_noise``.

    Parameters
    ----------
    origins : ndarray of shape (n, 3) or (3,)
    directions : ndarray of shape (n, 3)
        Unit vectors, float64.
    """
    t, face = caster.cast(origins, directions, max_range=max_range)
    ray = np.flatnonzero((face >= 0) & (t >= min_range))
    face = face[ray]
    r = t[ray].astype(np.float64)
    if range_noise > 0:
        r += rng.normal(0.0, range_noise, size=len(ray))
    d = directions[ray]
    o = np.asarray(origins, dtype=np.float64)
    o = o if o.ndim == 1 else o[ray]
    xyz = o + d * r[:, None]
    cos_inc = np.abs(np.einsum("ij,ij->i", d.astype(np.float32), caster.face_normal[face]))
    intensity = _intensity(r, cos_inc, caster.face_label[face], rng)
    return Returns(xyz=xyz, face=face, intensity=intensity, ray=ray.astype(np.int64))


def _intensity(
    r: FloatArray,
    cos_inc: npt.NDArray[np.float32],
    label: npt.NDArray[np.uint8],
    rng: np.random.Generator,
) -> npt.NDArray[np.float32]:
    """Return strength on 0..65535: reflectance x incidence term x range term x noise."""
    rho = _REFLECTANCE[label]
    range_term = 1.0 / (1.0 + (r / _INTENSITY_RANGE) ** 2)
    noise = 1.0 + _INTENSITY_NOISE * rng.standard_normal(len(r))
    value = rho * (0.2 + 0.8 * cos_inc) * range_term * noise
    return (np.clip(value, 0.0, 1.0) * INTENSITY_MAX).astype(np.float32)


def check_site(site: object) -> Site:
    if not isinstance(site, Site):
        raise InvalidInputError(f"site must be a scaffscan.synth.Site; got {type(site).__name__}")
    return site


def check_progress(progress: object) -> Progress | None:
    if progress is not None and not callable(progress):
        raise InvalidInputError(
            f"progress must be a callable taking a fraction, or None; got {type(progress).__name__}"
        )
    return progress


def check_ranges(*, min_range: float, max_range: float, range_noise: float) -> tuple[float, ...]:
    lo = check_positive(min_range, name="min_range", allow_zero=True)
    hi = check_positive(max_range, name="max_range")
    if hi <= lo:
        raise InvalidInputError(
            f"max_range must exceed min_range; got max_range={max_range!r}, min_range={min_range!r}"
        )
    sigma = check_positive(range_noise, name="range_noise", allow_zero=True)
    return lo, hi, sigma


def check_angle_step(value: float, *, name: str) -> float:
    check_positive(value, name=name)
    return check_range(value, name=name, low=1e-4, high=45.0)


def check_count(value: object, *, name: str, low: int = 1) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or int(value) < low:
        raise InvalidInputError(f"{name} must be an integer >= {low}; got {value!r}")
    return int(value)


def check_ray_budget(n_rays: int) -> None:
    if n_rays > MAX_RAYS:
        raise InvalidInputError(
            f"this scan would cast {n_rays:.3g} rays (more than {MAX_RAYS:.0e}); use a coarser "
            "angular resolution or fewer stations"
        )


def region_of_interest(site: Site, caster: RayCaster, *, margin: float = 2.0) -> FloatArray:
    """Box ``[[x0, y0, z0], [x1, y1, z1]]`` that every scan should cover, metres.

    The scaffold's faces (component >= 0) widened by ``margin`` in plan, reaching from just
    behind the wall (``site.wall_y``) to 1 m above the top and 0.1 m below the lowest point;
    the whole mesh where there is no scaffold face.
    """
    mesh = site.mesh
    scaffold = mesh.face_component >= 0
    if not scaffold.any():
        return caster.bounds.copy()
    v = np.asarray(mesh.vertices, dtype=np.float64)[np.unique(mesh.faces[scaffold])]
    lo, hi = v.min(axis=0), v.max(axis=0)
    lo = lo - [margin, margin, 0.1]
    hi = hi + [margin, margin, 1.0]
    if site.wall_y is not None:
        lo[1] = min(lo[1], float(site.wall_y) - 0.5)
    return np.stack([lo, hi])


def ground_z(caster: RayCaster, xy: FloatArray, *, default: float) -> FloatArray:
    """Ground height near each plan point (n, 2), metres, or ``default`` where none is found.

    The lowest background face hit by vertical rays on a 5 x 5 grid 4 m across around the
    point, so that a pallet or a board stack under the point does not count as the ground.
    """
    top = caster.bounds[1, 2] + 1.0
    offsets = np.stack(np.meshgrid(np.linspace(-2, 2, 5), np.linspace(-2, 2, 5)), -1).reshape(-1, 2)
    probe = (xy[:, None, :] + offsets[None]).reshape(-1, 2)
    origins = np.column_stack([probe, np.full(len(probe), top)])
    down = np.tile([0.0, 0.0, -1.0], (len(probe), 1))
    t, face = caster.cast(origins, down, max_range=top - caster.bounds[0, 2] + 2.0)
    ok = face >= 0
    ok[ok] = caster.face_component[face[ok]] < 0
    z = np.where(ok, top - t.astype(np.float64), np.inf).reshape(len(xy), -1).min(axis=1)
    # Embree's float32 distances: round to the micrometre so a flat ground reads exactly
    return np.where(np.isfinite(z), np.round(z, 6), float(default))


def clear_spot(caster: RayCaster, head: FloatArray, *, clearance: float = 0.6) -> FloatArray:
    """``head`` moved along x by up to 4 m, in 0.5 m steps, until nothing lies within
    ``clearance`` metres of it (tested with a ring of rays around and one up); unchanged where
    no such spot is found."""
    ring = np.linspace(0, 2 * np.pi, 48, endpoint=False)
    dirs = np.column_stack([np.cos(ring), np.sin(ring), np.zeros_like(ring)])
    dirs = np.concatenate([dirs, [[0.0, 0.0, 1.0]]])
    for dx in (0.0, *[s * k * 0.5 for k in range(1, 9) for s in (1, -1)]):
        trial = head + [dx, 0.0, 0.0]
        t, _ = caster.cast(trial, dirs, max_range=clearance)
        if not np.isfinite(t).any():
            return np.asarray(trial, dtype=np.float64)
    return head
