"""A terrestrial scanning survey: one scan per station, each in its scanner's own frame, with
the true poses kept."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from scaffscan.cloud import PointCloud
from scaffscan.errors import InvalidInputError
from scaffscan.geometry import RigidTransform, rotation_matrix
from scaffscan.synth._scanner import RayCaster, check_site, clear_spot, ground_z, region_of_interest
from scaffscan.synth._site import Site
from scaffscan.synth._tls import HEAD_HEIGHT, default_stations, scan_tls
from scaffscan.typing import ArrayLike, RngLike

__all__ = ["StationSurvey", "scan_survey", "survey_stations"]

FRONT_DISTANCE = (4.0, 10.0)
"""Front stations stand this far (least, greatest) beyond the scaffold's outer face, metres."""

MAX_TILT_DEG = 0.01
"""A levelled scanner's residual tilt is drawn up to this, degrees (a dual-axis compensator
levels to about 0.01°)."""


@dataclass(frozen=True, eq=False)
class StationSurvey:
    """Station scans of one site, each in its scanner's frame, and where each scanner stood.

    Attributes
    ----------
    scans : tuple of PointCloud
        One cloud a station, in that scanner's frame (origin at the scanner's centre, z up
        within the levelling's tilt, a random heading); the fields of :func:`scan_tls` but
        ``station``.
    poses : tuple of RigidTransform
        Each scanner's frame to the site's frame: ``poses[i].apply(scans[i].xyz)`` are the
        points where the site has them; ``poses[i].translation`` is where the scanner stood.
    stations : ndarray of shape (k, 3)
        The scanner centres in the site's frame, metres.
    """

    scans: tuple[PointCloud, ...]
    poses: tuple[RigidTransform, ...]
    stations: np.ndarray

    def relative_poses(self, reference: int = 0) -> tuple[RigidTransform, ...]:
        """Each scanner's frame to the frame of station ``reference``: the poses a registration
        of the scans finds."""
        inv = self.poses[reference].inverse()
        return tuple(inv @ p for p in self.poses)


def survey_stations(site: Site, n_stations: int, *, rng: RngLike = None) -> np.ndarray:
    """``n_stations`` scanner positions (n, 3) a surveyor might use on this site, metres.

    The stations of the plan ``"front+ends+lifts"`` of :func:`default_stations` (in a random
    order, as many as are asked for), then more in front of the scaffold, each at an x drawn
    along the façade (3 m beyond the end frames at most) and 4 to 10 m in front of its outer
    face, head 1.5 m above the ground there, moved along x to stand clear of clutter.

    Examples
    --------
    >>> from scaffscan.synth._testscene import small_site
    >>> survey_stations(small_site(), 3, rng=0).shape
    (3, 3)
    """
    n = int(n_stations)
    if n < 1 or n != n_stations:
        raise InvalidInputError(f"n_stations must be a whole number >= 1; got {n_stations!r}")
    site = check_site(site)
    gen = np.random.default_rng(rng)
    plan = default_stations(site, plan="front+ends+lifts", rng=gen.spawn(1)[0])
    plan = plan[gen.permutation(len(plan))][:n]
    caster = RayCaster(site)
    (x0, _, z0), (x1, y1, _) = region_of_interest(site, caster, margin=0.0)
    k = n - len(plan)
    if k <= 0:
        return plan
    xs = gen.uniform(x0 - 3.0, x1 + 3.0, k)
    ys = y1 + gen.uniform(*FRONT_DISTANCE, k)
    z = ground_z(caster, np.column_stack([xs, ys]), default=z0 + 0.1) + HEAD_HEIGHT
    extra = [clear_spot(caster, h) for h in np.column_stack([xs, ys, z])]
    return np.concatenate([plan, np.reshape(extra, (-1, 3))])


def scan_survey(
    site: Site,
    *,
    stations: ArrayLike | None = None,
    n_stations: int = 4,
    max_tilt_deg: float = MAX_TILT_DEG,
    angular_resolution_deg: float | ArrayLike = 0.1,
    range_noise: float = 0.002,
    rng: RngLike = None,
) -> StationSurvey:
    """Scan ``site`` from each station on its own, and give each scan in its scanner's frame.

    Each scanner's frame has its origin at the scanner's centre, a heading drawn uniformly over
    the full circle and a tilt of at most ``max_tilt_deg`` about a random horizontal axis (a
    levelled scanner); the pose taking it to the site's frame is kept as the truth.

    Parameters
    ----------
    site : Site
        The scene, in its local frame.
    stations : array_like of shape (k, 3), optional
        Scanner centres in the site's frame; default ``survey_stations(site, n_stations)``.
    n_stations : int
        Stations drawn where ``stations`` is not given.
    max_tilt_deg : float
        Largest residual tilt of a scanner, degrees (>= 0).
    angular_resolution_deg : float or array_like of shape (k,)
        As in :func:`scan_tls`; one a station where a sequence.
    range_noise : float
        As in :func:`scan_tls`.
    rng : int, numpy.random.Generator or None
        Draws the stations, the headings, the tilts and the range noise.

    Returns
    -------
    StationSurvey

    Examples
    --------
    >>> from scaffscan.synth._testscene import small_site
    >>> s = scan_survey(small_site(), n_stations=2, angular_resolution_deg=1.0, rng=0)
    >>> len(s.scans), bool(np.allclose(s.poses[0].translation, s.stations[0]))
    (2, True)
    """
    tilt = float(max_tilt_deg)
    if not 0.0 <= tilt < 5.0:
        raise InvalidInputError(f"max_tilt_deg must be in [0, 5); got {max_tilt_deg!r}")
    gen = np.random.default_rng(rng)
    heads = (
        survey_stations(site, n_stations, rng=gen.spawn(1)[0])
        if stations is None
        else np.asarray(stations, dtype=np.float64).reshape(-1, 3)
    )
    steps = np.broadcast_to(np.asarray(angular_resolution_deg, dtype=np.float64), len(heads))
    scans: list[PointCloud] = []
    poses: list[RigidTransform] = []
    for head, step in zip(heads, steps, strict=True):
        yaw = float(gen.uniform(0.0, 360.0))
        axis_angle = float(gen.uniform(0.0, 2 * np.pi))
        tilt_deg = float(gen.uniform(0.0, tilt))
        level = rotation_matrix([np.cos(axis_angle), np.sin(axis_angle), 0.0], tilt_deg)
        pose = RigidTransform(rotation=level @ rotation_matrix([0, 0, 1], yaw), translation=head)
        cloud = scan_tls(
            site,
            stations=head[None, :],
            angular_resolution_deg=float(step),
            range_noise=range_noise,
            rng=gen.spawn(1)[0],
        )
        scans.append(cloud.without_fields("station").transformed(pose.inverse()))
        poses.append(pose)
    return StationSurvey(scans=tuple(scans), poses=tuple(poses), stations=heads.copy())
