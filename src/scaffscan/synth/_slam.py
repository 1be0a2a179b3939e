"""Mobile (SLAM) scanning: a spinning multi-beam sensor carried along a path, passes that drift."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from scaffscan._validate import as_points, check_positive, check_range
from scaffscan.cloud import PointCloud
from scaffscan.errors import InvalidInputError
from scaffscan.geometry import RigidTransform, rotation_matrix
from scaffscan.synth._scanner import (
    CHUNK_RAYS,
    Progress,
    RayCaster,
    check_angle_step,
    check_count,
    check_progress,
    check_ranges,
    check_ray_budget,
    check_site,
    ground_z,
    make_returns,
    region_of_interest,
)
from scaffscan.synth._site import Site
from scaffscan.typing import ArrayLike, FloatArray, RngLike

__all__ = ["default_path", "scan_slam"]

SENSOR_HEIGHT = 1.2
"""Height of the sensor above the ground on the default path (robot or handheld), metres."""

PATH_OFFSET = 4.0
"""Distance of the default path in front of the scaffold's outer face, metres."""


def default_path(site: Site) -> FloatArray:
    """The default walk, waypoints of shape (2, 3), metres.

    A straight line 4 m in front of the scaffold's outer face, from 2 m before the first end
    frame to 2 m past the last, with the sensor 1.2 m above the ground.
    """
    site = check_site(site)
    return _default_path(site, RayCaster(site))


def _default_path(site: Site, caster: RayCaster) -> FloatArray:
    (x0, _, z0), (x1, y1, _) = region_of_interest(site, caster, margin=0.0)
    xy = np.array([[x0 - 2.0, y1 + PATH_OFFSET], [x1 + 2.0, y1 + PATH_OFFSET]])
    z = ground_z(caster, xy, default=z0 + 0.1) + SENSOR_HEIGHT
    return np.column_stack([xy, z])


def scan_slam(
    site: Site,
    *,
    path: ArrayLike | None = None,
    n_passes: int = 2,
    n_beams: int = 16,
    vertical_fov_deg: tuple[float, float] = (-15.0, 15.0),
    horizontal_resolution_deg: float = 0.2,
    rotation_hz: float = 10.0,
    speed: float = 0.6,
    range_noise: float = 0.015,
    max_range: float = 40.0,
    min_range: float = 0.5,
    tilt_deg: float = 90.0,
    drift: float = 0.01,
    drift_deg: float = 0.1,
    rng: RngLike = None,
    progress: Progress | None = None,
) -> PointCloud:
    """Simulate a SLAM scan: a spinning multi-beam lidar carried along a path in passes.

    The sensor (VLP-16-like) has ``n_beams`` beams spread evenly over ``vertical_fov_deg`` and
    spins at ``rotation_hz``, firing all beams every ``horizontal_resolution_deg`` of its turn.
    It is carried at ``speed`` along the polyline ``path``; passes alternate direction (there and
    back). The pose is interpolated for every firing, and the body faces along the path.
    The spin axis is tilted forward by ``tilt_deg`` from the vertical: 90° (the default, as on
    backpack and handheld rigs) spins the beams in the vertical plane across the path, so the
    scan reaches the top lift; 0° is the car-roof mounting.

    Pass 0 defines the map frame. Every later pass is moved by its own rigid drift, as a SLAM map
    that does not close its loop exactly: a translation of length ``drift`` in a random
    direction and a rotation of ``drift_deg`` about a random axis through the pass's mid point.
    Surfaces seen in two passes therefore appear doubled.

    Parameters
    ----------
    site : Site
        The scene in its local frame.
    path : array_like of shape (m, 3), optional
        Sensor waypoints, metres, m >= 2; default ``default_path(site)``: 4 m in front of the
        outer face, 1.2 m above the ground, 2 m past both ends.
    n_passes : int
        Traversals of the path, >= 1.
    n_beams : int
        Beams, >= 1.
    vertical_fov_deg : (float, float)
        Lowest and highest beam angle from the sensor's spin plane, degrees, in [-90, 90].
    horizontal_resolution_deg : float
        Spin angle between firings, degrees, in (0, 45].
    rotation_hz : float
        Turns per second.
    speed : float
        Walking speed, m/s.
    range_noise : float
        Standard deviation of the range error, metres.
    max_range, min_range : float
        Range limits, metres.
    tilt_deg : float
        Forward tilt of the spin axis from the vertical, degrees, in [0, 90].
    drift : float
        Translation drift of each pass after the first, metres (>= 0).
    drift_deg : float
        Rotation drift of each pass after the first, degrees (>= 0).
    rng : int, numpy.random.Generator or None
        Seed or generator for noise and drift.
    progress : callable, optional
        Called with the fraction of rays cast after each batch.

    Returns
    -------
    PointCloud
        Points in the site's frame with fields ``label``, ``component``, ``intensity`` (as for
        :func:`scan_tls`, 0..65535), ``station`` (int16 pass index) and ``gps_time`` (float64
        firing time in seconds from the start of pass 0; passes follow one another).

    Raises
    ------
    InvalidInputError
        Bad parameters, a path of zero length or a site without faces.
    MissingDependencyError
        Where ``embreex`` cannot be imported (``pip install embreex``).

    Examples
    --------
    >>> from scaffscan.synth._testscene import small_site
    >>> cloud = scan_slam(small_site(), horizontal_resolution_deg=2.0, speed=2.0, rng=0)
    >>> sorted(set(cloud["station"].tolist()))
    [0, 1]
    """
    site = check_site(site)
    passes = check_count(n_passes, name="n_passes")
    beams = check_count(n_beams, name="n_beams")
    fov = _check_fov(vertical_fov_deg, n_beams=beams)
    hres = check_angle_step(horizontal_resolution_deg, name="horizontal_resolution_deg")
    hz = check_positive(rotation_hz, name="rotation_hz")
    v = check_positive(speed, name="speed")
    min_r, max_r, sigma = check_ranges(
        min_range=min_range, max_range=max_range, range_noise=range_noise
    )
    tilt = check_range(tilt_deg, name="tilt_deg", low=0.0, high=90.0)
    drift_m = check_positive(drift, name="drift", allow_zero=True)
    drift_a = check_positive(drift_deg, name="drift_deg", allow_zero=True)
    report = check_progress(progress)
    caster = RayCaster(site)
    waypoints, length = _walk(path, site, caster)
    gen = np.random.default_rng(rng)
    rig = _Rig(
        caster=caster,
        elevation=np.radians(np.linspace(fov[0], fov[1], beams)),
        mount=rotation_matrix([0, 1, 0], tilt),  # sensor z (spin axis) tilts towards body +x
        rotation_hz=hz,
        firing_rate=hz * 360.0 / hres,  # firings per second
        speed=v,
        ranges=(min_r, max_r, sigma),
    )
    parts = _scan_passes(
        rig, waypoints, length, passes, drift=(drift_m, drift_a), rng=gen, report=report
    )
    return PointCloud.concat(parts)


@dataclass(frozen=True, eq=False)
class _Rig:
    """The spinning multi-beam sensor and how it is carried: what every firing needs."""

    caster: RayCaster
    """The site's ray caster."""
    elevation: FloatArray
    """Beam angles from the sensor's spin plane, radians, shape (n_beams,)."""
    mount: FloatArray
    """Sensor frame to body frame, (3, 3): the spin axis (sensor z) tilted towards body +x."""
    rotation_hz: float
    """Turns per second."""
    firing_rate: float
    """Firings (of all beams at once) per second."""
    speed: float
    """Walking speed along the path, m/s."""
    ranges: tuple[float, float, float]
    """The least and the greatest range and the range noise's standard deviation, metres."""

    @property
    def n_beams(self) -> int:
        return len(self.elevation)

    def directions(self, t: FloatArray, heading: FloatArray) -> FloatArray:
        """Unit ray directions (f * n_beams, 3) in the site frame, firing by firing, beam by
        beam, of the firings at times ``t`` (f,) with the body's x along ``heading`` (f, 2)."""
        elev = self.elevation
        phi = 2 * np.pi * ((t * self.rotation_hz) % 1.0)
        # Beam directions in the sensor frame, per beam: elevation from the spin plane.
        d_sensor = np.empty((len(t), len(elev), 3))
        ce = np.cos(elev)
        d_sensor[..., 0] = np.cos(phi)[:, None] * ce
        d_sensor[..., 1] = np.sin(phi)[:, None] * ce
        d_sensor[..., 2] = np.sin(elev)
        d_body = d_sensor @ self.mount.T  # (f, b, 3)
        # Yaw into the world: body x along the heading, z up.
        ch, sh = heading[:, 0][:, None], heading[:, 1][:, None]
        d = np.empty_like(d_body)
        d[..., 0] = ch * d_body[..., 0] - sh * d_body[..., 1]
        d[..., 1] = sh * d_body[..., 0] + ch * d_body[..., 1]
        d[..., 2] = d_body[..., 2]
        return d.reshape(-1, 3)


def _walk(path: ArrayLike | None, site: Site, caster: RayCaster) -> tuple[FloatArray, float]:
    """The path's waypoints (m, 3) without repeats and its length, metres."""
    if path is None:
        waypoints = _default_path(site, caster)
    else:
        waypoints = as_points(path, min_count=2, name="path")
    seg = np.linalg.norm(np.diff(waypoints, axis=0), axis=1)
    if seg.sum() <= 0:
        raise InvalidInputError("path must have a length > 0; its waypoints all coincide")
    return np.concatenate([waypoints[:1], waypoints[1:][seg > 0]]), float(seg.sum())


def _scan_passes(
    rig: _Rig,
    waypoints: FloatArray,
    length: float,
    n_passes: int,
    *,
    drift: tuple[float, float],
    rng: np.random.Generator,
    report: Progress | None,
) -> list[PointCloud]:
    """The returns of every pass along the path of ``length`` metres, there and back, in
    batches of firings; a pass after the first moved by its own ``drift`` (metres, degrees).
    ``report`` hears the fraction of all rays cast after each batch."""
    n_fire = max(1, int(length / rig.speed * rig.firing_rate))
    check_ray_budget(n_fire * rig.n_beams * n_passes)
    total = n_fire * rig.n_beams * n_passes
    fires_per_chunk = max(1, CHUNK_RAYS // rig.n_beams)
    parts: list[PointCloud] = []
    done = 0
    for p in range(n_passes):
        pts = waypoints if p % 2 == 0 else waypoints[::-1]
        drift_tf = _drift(rng, pts, *drift) if p > 0 else None
        t0 = p * n_fire / rig.firing_rate
        for start in range(0, n_fire, fires_per_chunk):
            k = np.arange(start, min(n_fire, start + fires_per_chunk))
            t = k / rig.firing_rate
            parts.append(_scan_firings(rig, pts, t, t0=t0, station=p, drift_tf=drift_tf, rng=rng))
            done += len(k) * rig.n_beams
            if report is not None:
                report(done / total)
    return parts


def _scan_firings(
    rig: _Rig,
    waypoints: FloatArray,
    t: FloatArray,
    *,
    t0: float,
    station: int,
    drift_tf: RigidTransform | None,
    rng: np.random.Generator,
) -> PointCloud:
    """The returns of the firings at times ``t`` (f,) seconds into the pass (which starts
    ``t0`` after pass 0), as seen in the pass's drifted map frame."""
    pos, heading = _along(waypoints, rig.speed * t)
    d = rig.directions(t, heading)
    origins = np.repeat(pos, rig.n_beams, axis=0)
    min_r, max_r, sigma = rig.ranges
    ret = make_returns(
        rig.caster, origins, d, min_range=min_r, max_range=max_r, range_noise=sigma, rng=rng
    )
    xyz = ret.xyz if drift_tf is None else drift_tf.apply(ret.xyz)
    return ret.to_cloud(
        rig.caster, station=station, xyz=xyz, gps_time=t0 + t[ret.ray // rig.n_beams]
    )


def _check_fov(fov: object, *, n_beams: int) -> tuple[float, float]:
    try:
        lo, hi = (float(a) for a in fov)  # type: ignore[attr-defined]
    except (TypeError, ValueError):
        raise InvalidInputError(
            f"vertical_fov_deg must be two angles (lowest, highest) in degrees; got {fov!r}"
        ) from None
    check_range(lo, name="vertical_fov_deg[0]", low=-90.0, high=90.0)
    check_range(hi, name="vertical_fov_deg[1]", low=-90.0, high=90.0)
    if hi < lo or (hi == lo and n_beams > 1):
        raise InvalidInputError(
            f"vertical_fov_deg must rise from lowest to highest beam; got ({lo}, {hi})"
        )
    return lo, hi


def _along(waypoints: FloatArray, s: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Positions (n, 3) at arc lengths ``s`` along the polyline, and plan headings (n, 2)."""
    seg = np.diff(waypoints, axis=0)
    length = np.linalg.norm(seg, axis=1)
    cum = np.concatenate([[0.0], np.cumsum(length)])
    s = np.clip(s, 0.0, cum[-1])
    i = np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(seg) - 1)
    frac = (s - cum[i]) / length[i]
    pos = waypoints[i] + seg[i] * frac[:, None]
    plan = seg[:, :2]
    norm = np.linalg.norm(plan, axis=1, keepdims=True)
    head = np.divide(plan, norm, out=np.tile([1.0, 0.0], (len(seg), 1)), where=norm > 1e-12)
    return pos, head[i]


def _drift(
    gen: np.random.Generator, waypoints: FloatArray, dist: float, deg: float
) -> RigidTransform:
    """A rigid transform: rotation of ``deg`` about a random axis through the path's mid point,
    then a translation of length ``dist`` in a random direction."""
    axis = gen.normal(size=3)
    axis /= np.linalg.norm(axis)
    shift = gen.normal(size=3)
    shift *= dist / np.linalg.norm(shift)
    centre = waypoints.mean(axis=0)
    r = rotation_matrix(axis, deg)
    return RigidTransform(rotation=r, translation=centre - r @ centre + shift)
