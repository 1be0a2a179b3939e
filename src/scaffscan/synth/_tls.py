"""Terrestrial laser scanning: a scanner on a tripod at a few stations around the scaffold."""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable

import numpy as np

from scaffscan._validate import as_points
from scaffscan.cloud import PointCloud
from scaffscan.errors import InvalidInputError
from scaffscan.model import Board, ComponentKind
from scaffscan.synth._scanner import (
    CHUNK_RAYS,
    Progress,
    RayCaster,
    check_angle_step,
    check_progress,
    check_ranges,
    check_ray_budget,
    check_site,
    clear_spot,
    ground_z,
    make_returns,
    region_of_interest,
)
from scaffscan.synth._site import Site
from scaffscan.typing import ArrayLike, FloatArray, RngLike

__all__ = ["SCAN_PLANS", "default_stations", "scan_tls"]

HEAD_HEIGHT = 1.5
"""Height of the scanner's centre above the ground or the deck it stands on, metres."""

MIN_ELEVATION_DEG = -60.0
"""Below this the tripod shadows the beam, as on common phase-shift scanners: a blind cone of
30° half-angle under the head (a 300° vertical field of view, as the FARO Focus and the Leica
RTC360 have). A station 1.5 m above a deck leaves a round hole about 1.73 m across in it."""

SCAN_PLANS: tuple[str, ...] = ("front", "front+ends", "front+lifts", "front+ends+lifts")
"""The scanning plans :func:`default_stations` knows: stations in front of the scaffold, at its
two ends, and on every working lift."""

LIFT_STATION_SPACING = 6.0
"""A plan with ``lifts`` puts one station on each working lift for about this many metres of
façade, metres."""

END_STATION_DISTANCE = 4.0
"""End stations stand this far beyond the end frames, metres."""

_WINDOW_MARGIN_DEG = 2.0


def default_stations(
    site: Site, *, lift_station: bool = True, plan: str | None = None, rng: RngLike = None
) -> FloatArray:
    """Scanner positions a surveyor would choose for this site, shape (k, 3), metres.

    Two to four stations stand in front of the scaffold, 6 to 8 m beyond its outer face (the
    ends 3 m past the end frames, looking at them at an angle, the others spread evenly between),
    one for about every 6 m of façade, with the head 1.5 m above the ground there (the lowest
    background surface within 2 m) and moved along x, where needed, to stand clear of clutter. With
    ``lift_station``, one more stands on the top working lift, on the platform nearest the
    middle of the façade, head 1.5 m above the deck, so that the far sides of the tubes and the
    decks are seen too; never in a sheeted bay (``site.metadata["sheeted_bays"]``): the top
    lift of the bays left open is used. Sites without such a platform get no lift station.

    A ``plan`` (one of :data:`SCAN_PLANS`) replaces that choice: ``"front"`` the front stations
    alone; ``ends`` adds one station beyond each end frame (4 m out, 1 m in front of the outer
    face, head 1.5 m above the ground); ``lifts`` adds stations standing on every working lift
    (each level of level decks outside sheeted bays), one for about every 6 m of façade, each at
    a place along its stretch drawn from ``rng`` (so a blind spot may fall mid-bay, straddle a
    transom or cover most of a short bay), on the deck found there, head 1.5 m above it, moved
    along the deck where a person or an object stands within 0.5 m of the head.

    Parameters
    ----------
    site : Site
        A site in the local frame: façade along +x, wall at small y, scaffold at larger y.
    lift_station : bool
        Add the station on a working lift (ignored with a ``plan``).
    plan : str, optional
        A scanning plan from :data:`SCAN_PLANS`; ``None``: the front stations and, with
        ``lift_station``, the one on the top lift, as before plans existed.
    rng : int, numpy.random.Generator or None
        Draws the places of the lift stations of a plan with ``lifts`` (nothing else is drawn).

    Returns
    -------
    ndarray of shape (k, 3)
        Scanner centres (the origin of every ray), front stations first.

    Examples
    --------
    >>> from scaffscan.synth._testscene import small_site
    >>> default_stations(small_site(), lift_station=False).shape
    (2, 3)
    """
    site = check_site(site)
    parts = check_plan(plan)
    caster = RayCaster(site)
    if parts is None:
        return _default_stations(site, caster, lift_station=bool(lift_station))
    return _plan_stations(site, caster, parts, np.random.default_rng(rng))


def check_plan(plan: object) -> frozenset[str] | None:
    """The parts (``front``, ``ends``, ``lifts``) of a scanning plan; ``None`` for none."""
    if plan is None:
        return None
    if not isinstance(plan, str) or plan not in SCAN_PLANS:
        raise InvalidInputError(f"plan must be one of {', '.join(SCAN_PLANS)}; got {plan!r}")
    return frozenset(plan.split("+"))


def _plan_stations(
    site: Site, caster: RayCaster, parts: frozenset[str], rng: np.random.Generator
) -> FloatArray:
    """The stations of a scanning plan: front, then the ends, then the lifts."""
    out = [_default_stations(site, caster, lift_station=False)]
    box = region_of_interest(site, caster, margin=0.0)
    (x0, _, z0), (x1, y1, _) = box
    if "ends" in parts:
        xs = np.array([x0 - END_STATION_DISTANCE, x1 + END_STATION_DISTANCE])
        ys = np.full(2, y1 + 1.0)
        z = ground_z(caster, np.column_stack([xs, ys]), default=z0 + 0.1) + HEAD_HEIGHT
        out.append(np.array([clear_spot(caster, h) for h in np.column_stack([xs, ys, z])]))
    if "lifts" in parts:
        lifts = _lifts_stations(site, caster, rng, x0=x0, x1=x1)
        if len(lifts):
            out.append(lifts)
    return np.concatenate(out)


def _lifts_stations(
    site: Site, caster: RayCaster, rng: np.random.Generator, *, x0: float, x1: float
) -> FloatArray:
    """Stations on every working lift (k, 3): for each level of level decks, one per stretch
    of about :data:`LIFT_STATION_SPACING` metres, at an x drawn in the stretch, on the deck
    there (the nearest one where none is), head 1.5 m above it."""
    sheeted = _sheeted(site)
    decks = [
        np.asarray(c.shape.corners, dtype=np.float64)
        for c in site.model.of_kind(ComponentKind.PLATFORM)
        if isinstance(c.shape, Board)
        and c.bay not in sheeted
        and not _inside_any(c.shape.centre, sheeted.values())
        and float(np.ptp(c.shape.corners[:, 2])) < 0.02
    ]
    if not decks:
        return np.zeros((0, 3))
    tops = np.array([float(k[:, 2].mean()) for k in decks])
    order = np.argsort(tops)
    levels: list[list[int]] = []
    for i in order:
        if levels and tops[i] - tops[levels[-1][0]] < 0.3:
            levels[-1].append(int(i))
        else:
            levels.append([int(i)])
    n = max(1, round((x1 - x0) / LIFT_STATION_SPACING))
    edges = np.linspace(x0, x1, n + 1)
    heads = []
    for level in levels:
        for a, b in itertools.pairwise(edges):
            x = float(rng.uniform(a, b))
            heads.append(_on_a_deck(caster, [decks[i] for i in level], x))
    return np.array(heads)


def _on_a_deck(caster: RayCaster, decks: list[FloatArray], x: float) -> FloatArray:
    """A head 1.5 m above the deck under plan position ``x`` (the deck nearest in x where
    none is under it), at the deck's middle across, moved along the deck in 0.25 m steps
    (up to 1 m) where something stands within 0.5 m of the head."""
    lo = np.array([k[:, 0].min() for k in decks])
    hi = np.array([k[:, 0].max() for k in decks])
    gap = np.maximum(lo - x, 0.0) + np.maximum(x - hi, 0.0)
    k = decks[int(np.argmin(gap))]
    x = float(np.clip(x, k[:, 0].min() + 0.1, k[:, 0].max() - 0.1))
    head = np.array([x, float(k[:, 1].mean()), float(k[:, 2].mean()) + HEAD_HEIGHT])
    ring = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    dirs = np.column_stack([np.cos(ring), np.sin(ring), np.zeros_like(ring)])
    for dx in (0.0, *[s * j * 0.25 for j in range(1, 5) for s in (1, -1)]):
        trial = head + [dx, 0.0, 0.0]
        t, _ = caster.cast(trial, dirs, max_range=0.5)
        if not np.isfinite(t).any():
            return np.asarray(trial, dtype=np.float64)
    return head


def _default_stations(site: Site, caster: RayCaster, *, lift_station: bool) -> FloatArray:
    box = region_of_interest(site, caster, margin=0.0)
    (x0, _, z0), (x1, y1, _) = box
    n_front = int(np.clip(round((x1 - x0) / 6.0) + 1, 2, 4))
    xs = np.linspace(x0 - 3.0, x1 + 3.0, n_front)
    ys = np.full(n_front, y1 + 8.0)
    ys[[0, -1]] = y1 + 6.0
    z = ground_z(caster, np.column_stack([xs, ys]), default=z0 + 0.1) + HEAD_HEIGHT
    front = np.column_stack([xs, ys, z])
    stations = [np.array([clear_spot(caster, head) for head in front])]
    if lift_station:
        lift = _lift_station(site, xmid=(x0 + x1) / 2)
        if lift is not None:
            stations.append(lift[None, :])
    return np.concatenate(stations)


def _lift_station(site: Site, *, xmid: float) -> FloatArray | None:
    sheeted = _sheeted(site)
    decks = [
        c
        for c in site.model.of_kind(ComponentKind.PLATFORM)
        if c.bay not in sheeted and not _inside_any(c.shape.centre, sheeted.values())
    ]
    if not decks:
        return None
    centres = np.array([c.shape.centre for c in decks])
    top = centres[:, 2].max()
    level = centres[centres[:, 2] > top - 0.3]
    best = level[np.argmin(np.abs(level[:, 0] - xmid))]
    return np.array([best[0], best[1], best[2] + HEAD_HEIGHT])


def _sheeted(site: Site) -> dict[str, FloatArray]:
    """Plan footprints (4, 2) of the site's sheeted bays, by bay id."""
    ids = site.metadata.get("sheeted_bays", ())
    known = {b.id: b for b in site.model.bays}
    if not isinstance(ids, list | tuple):
        return {}
    return {str(i): known[i].corners[:, :2] for i in ids if i in known}


def _inside_any(point: FloatArray, footprints: Iterable[FloatArray]) -> bool:
    """Whether ``point``'s plan position lies in the bounding box of any footprint."""
    p = np.asarray(point, dtype=np.float64)[:2]
    return any(bool(np.all(p >= f.min(axis=0)) and np.all(p <= f.max(axis=0))) for f in footprints)


def scan_tls(
    site: Site,
    *,
    stations: ArrayLike | None = None,
    angular_resolution_deg: float = 0.05,
    range_noise: float = 0.002,
    max_range: float = 60.0,
    min_range: float = 0.6,
    lift_station: bool = True,
    plan: str | None = None,
    mixed_pixel_fraction: float = 0.0,
    min_elevation_deg: float = MIN_ELEVATION_DEG,
    rng: RngLike = None,
    progress: Progress | None = None,
) -> PointCloud:
    """Simulate a terrestrial laser scan of a site from one or more stations.

    At each station the scanner sweeps a regular grid of azimuth and elevation angles, spaced
    ``angular_resolution_deg`` apart, over the window that covers the scaffold seen from there
    (the scaffold's box widened by 2 m in plan, down to the ground and back to the wall, plus a
    2° margin; the full circle from a station inside that box, such as the lift station;
    elevation never below -60°, where the tripod is). Each ray returns its first hit only, so
    occlusion comes from the geometry: a tube is seen as a partial cylinder and whatever stands
    behind it is shadowed. Hits closer than ``min_range`` block the beam without a return, hits
    beyond ``max_range`` are lost. The range is perturbed by Gaussian noise along the ray.

    Parameters
    ----------
    site : Site
        The scene, in its local frame (coordinates of tens of metres: Embree works in float32).
    stations : array_like of shape (k, 3), optional
        Scanner centres, metres. Default: ``default_stations(site, lift_station=lift_station)``.
    angular_resolution_deg : float
        Step between neighbouring rays in azimuth and in elevation, degrees, in (0, 45].
        The point count grows as its inverse square.
    range_noise : float
        Standard deviation of the range error, metres (>= 0).
    max_range, min_range : float
        Range limits, metres; ``0 <= min_range < max_range``.
    lift_station : bool
        With default stations, add one on the top working lift; ignored with ``stations``.
    plan : str, optional
        With default stations, a scanning plan of :func:`default_stations` (its lift stations
        drawn from a stream of their own, spawned from ``rng``); ignored with ``stations``.
    mixed_pixel_fraction : float
        Probability, in [0, 1], that a return on a range discontinuity (its neighbour in azimuth
        is 0.1 m farther, or missing) is a mixed pixel: its range is drawn uniformly between the
        two surfaces (up to 1 m beyond, next to a miss). Mixed pixels keep the label and
        component of the surface the ray hit, so they are the outliers a labelled scan has.
    min_elevation_deg : float
        The lowest ray, degrees below the horizon as a negative number in [-90, 0): the
        scanner is blind in the cone below (-60: a cone of 30° half-angle, a 300° vertical
        field of view).
    rng : int, numpy.random.Generator or None
        Seed or generator for the noise.
    progress : callable, optional
        Called with the fraction of rays cast, in (0, 1], after each batch.

    Returns
    -------
    PointCloud
        Points (n, 3) in the site's frame, metres, with fields ``label`` (uint8 semantic class
        of the face hit), ``component`` (int32 index into ``site.model.components``, -1 for
        background), ``station`` (int16 row of ``stations``) and ``intensity`` (float32 on the
        LAS scale 0..65535, falling with range and incidence angle, 3 % noise).

    Raises
    ------
    InvalidInputError
        Bad parameters or a site without faces.
    MissingDependencyError
        Where ``embreex`` cannot be imported.

    Examples
    --------
    >>> from scaffscan.synth._testscene import small_site
    >>> cloud = scan_tls(small_site(), angular_resolution_deg=1.0, rng=0)
    >>> sorted(cloud.field_names)
    ['component', 'intensity', 'label', 'station']
    """
    site = check_site(site)
    res = check_angle_step(angular_resolution_deg, name="angular_resolution_deg")
    min_r, max_r, sigma = check_ranges(
        min_range=min_range, max_range=max_range, range_noise=range_noise
    )
    mixed = float(mixed_pixel_fraction)
    if not 0.0 <= mixed <= 1.0:
        raise InvalidInputError(
            f"mixed_pixel_fraction must be in [0, 1]; got {mixed_pixel_fraction!r}"
        )
    report = check_progress(progress)
    lowest = float(min_elevation_deg)
    if not -90.0 <= lowest < 0.0:
        raise InvalidInputError(f"min_elevation_deg must be in [-90, 0); got {min_elevation_deg!r}")
    plan_parts = check_plan(plan)
    caster = RayCaster(site)
    gen = np.random.default_rng(rng)
    mix_gen = gen.spawn(1)[0]  # its own stream: mixing leaves every other draw unchanged
    if stations is not None:
        heads = as_points(stations, min_count=1, name="stations")
    elif plan_parts is None:
        heads = _default_stations(site, caster, lift_station=bool(lift_station))
    else:  # its own stream too: a plan leaves the noise of every other scan unchanged
        heads = _plan_stations(site, caster, plan_parts, gen.spawn(1)[0])
    box = region_of_interest(site, caster)
    grids = [_angle_grid(head, box, res, lowest) for head in heads]
    parts = _scan_stations(
        caster,
        heads,
        grids,
        ranges=(min_r, max_r, sigma),
        mixed=mixed,
        rng=gen,
        mix_rng=mix_gen,
        report=report,
    )
    return PointCloud.concat(parts)


def _scan_stations(
    caster: RayCaster,
    heads: FloatArray,
    grids: list[tuple[FloatArray, FloatArray]],
    *,
    ranges: tuple[float, float, float],
    mixed: float,
    rng: np.random.Generator,
    mix_rng: np.random.Generator,
    report: Progress | None,
) -> list[PointCloud]:
    """The returns of every station's grid of azimuths and elevations, in batches of rows.

    ``ranges`` are the least and greatest range and the range noise, metres; ``mixed`` the
    fraction of edge returns made mixed pixels (drawn from ``mix_rng``); ``report`` hears the
    fraction of all rays cast after each batch.
    """
    min_r, max_r, sigma = ranges
    total = sum(len(az) * len(el) for az, el in grids)
    check_ray_budget(total)
    parts: list[PointCloud] = []
    done = 0
    for k, (head, (az, el)) in enumerate(zip(heads, grids, strict=True)):
        cos_az, sin_az = np.cos(az), np.sin(az)
        rows = max(1, CHUNK_RAYS // max(1, len(az)))
        for start in range(0, len(el), rows):
            d = _grid_directions(el[start : start + rows], cos_az, sin_az)
            ret = make_returns(
                caster, head, d, min_range=min_r, max_range=max_r, range_noise=sigma, rng=rng
            )
            xyz = ret.xyz
            if mixed > 0 and len(ret.ray):
                xyz = _mix_pixels(ret.xyz, ret.ray, head, d, len(az), len(d), mixed, mix_rng)
            parts.append(ret.to_cloud(caster, station=k, xyz=xyz))
            done += len(d)
            if report is not None:
                report(done / total)
    return parts


def _grid_directions(e: FloatArray, cos_az: FloatArray, sin_az: FloatArray) -> FloatArray:
    """Unit ray directions (len(e) * n_az, 3), row by row, of the elevations ``e`` (radians)
    and the azimuths given by their cosines and sines (n_az,)."""
    ce, se = np.cos(e)[:, None], np.sin(e)[:, None]
    grid = np.empty((len(e), len(cos_az), 3))
    grid[..., 0] = ce * cos_az
    grid[..., 1] = ce * sin_az
    grid[..., 2] = se
    return grid.reshape(-1, 3)


def _angle_grid(
    head: FloatArray, box: FloatArray, res_deg: float, lowest_deg: float = MIN_ELEVATION_DEG
) -> tuple[FloatArray, FloatArray]:
    """Azimuths and elevations (radians) of the rays that cover ``box`` from ``head``, none
    below ``lowest_deg``.

    Angles are whole multiples of the resolution, as on a real scanner's encoder, so that
    windows of different stations share one grid.
    """
    (x0, y0, z0), (x1, y1, z1) = box
    hx = min(max(head[0], x0), x1) - head[0]
    hy = min(max(head[1], y0), y1) - head[1]
    near = math.hypot(hx, hy)  # plan distance from the head to the box, 0 inside
    corners = np.array([[x, y] for x in (x0, x1) for y in (y0, y1)]) - head[:2]
    far = float(np.hypot(corners[:, 0], corners[:, 1]).max())
    m = math.radians(_WINDOW_MARGIN_DEG)
    if near <= 1e-9:
        az_lo, az_hi = -math.pi, math.pi - 1e-12
    else:
        centre = math.atan2((y0 + y1) / 2 - head[1], (x0 + x1) / 2 - head[0])
        rel = np.arctan2(corners[:, 1], corners[:, 0]) - centre
        rel = (rel + math.pi) % (2 * math.pi) - math.pi
        az_lo, az_hi = centre + rel.min() - m, centre + rel.max() + m
    up, down = z1 - head[2], z0 - head[2]
    el_hi = math.atan2(up, near if up > 0 else far)
    el_lo = math.atan2(down, near if down < 0 else far)
    el_lo = max(el_lo - m, math.radians(lowest_deg))
    el_hi = min(el_hi + m, math.pi / 2)
    step = math.radians(res_deg)
    az = np.arange(math.ceil(az_lo / step), math.floor(az_hi / step) + 1, dtype=np.float64) * step
    el = np.arange(math.ceil(el_lo / step), math.floor(el_hi / step) + 1, dtype=np.float64) * step
    return az, el


def _mix_pixels(
    xyz: FloatArray,
    ray: np.ndarray,
    head: FloatArray,
    d: FloatArray,
    n_az: int,
    n_rays: int,
    fraction: float,
    gen: np.random.Generator,
) -> FloatArray:
    """Move a fraction of the returns on range edges to a range between the two surfaces."""
    r = np.full(n_rays, np.inf)
    r[ray] = np.linalg.norm(xyz - head, axis=1)
    nxt = np.full(n_rays, np.inf)
    same_row = (np.arange(n_rays) % n_az) < n_az - 1
    nxt[:-1][same_row[:-1]] = r[1:][same_row[:-1]]
    rn = nxt[ray]
    mine = r[ray]
    edge = ~(rn < mine + 0.1)
    pick = edge & (gen.random(len(ray)) < fraction)
    far = np.where(np.isfinite(rn), rn, mine + 1.0)
    new_r = mine[pick] + gen.random(int(pick.sum())) * (far[pick] - mine[pick])
    out = xyz.copy()
    out[pick] = head + d[ray[pick]] * new_r[:, None]
    return out
