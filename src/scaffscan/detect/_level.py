"""Levelling and cleaning: the local frame every detector works in, and what to ignore.

:func:`level_cloud` runs the steps in turn: thin the scan, draw the frame sample, find the
vertical (:mod:`scaffscan.detect._level_vertical`) and the ground
(:mod:`scaffscan.detect._level_ground`), turn the façade onto +x
(:mod:`scaffscan.detect._level_facade`), shift the ground to z = 0 and the wall to y = 0, and
mask what is not scaffold (:mod:`scaffscan.detect._level_masks`). Every threshold is a field of
:class:`LevelParams`.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from scaffscan._validate import check_positive
from scaffscan.cloud import PointCloud
from scaffscan.detect._features import Features, point_features
from scaffscan.detect._level_facade import _facade_yaw, _other_faces, _refine_wall
from scaffscan.detect._level_geometry import _rotate, _rotation_to_z, _voxel_first, _yaw_matrix
from scaffscan.detect._level_ground import _ground_area, _ground_level, _trimmed_plane
from scaffscan.detect._level_masks import _masks
from scaffscan.detect._level_params import LevelParams
from scaffscan.detect._level_reference import (
    LEVEL_MODES,
    LevelRecord,
    Plane,
    choose_vertical,
    measure_verticals,
)
from scaffscan.detect._level_vertical import _find_vertical
from scaffscan.detect._param_check import check_params_type
from scaffscan.detect._types import Levelled
from scaffscan.errors import InvalidInputError
from scaffscan.geometry import RigidTransform
from scaffscan.typing import FloatArray, IntArray, RngLike

__all__ = ["level_cloud"]


def level_cloud(
    cloud: PointCloud,
    *,
    voxel: float = 0.01,
    rng: RngLike = None,
    reference: str = "auto",
    params: LevelParams | None = None,
) -> Levelled:
    """Move a scan into a levelled local frame and mask what is not scaffold.

    Parameters
    ----------
    cloud : PointCloud
        A scan in any frame: site-grid coordinates, any yaw, a tilt of up to about 10°, or a
        frame whose up axis is x or y (the vertical is found from the data).
    voxel : float
        Edge of the voxel grid the cloud is thinned to (one point, the first, per voxel), metres.
    rng : seed or Generator
        Seeds the sample the point spacing is estimated from (and, spawned from it, the ground
        plane's RANSAC).
    reference : {"auto", "input", "structure"}
        Which vertical to level on: the input's own (z, or the input axis nearest the data's
        vertical: terrestrial scanners and SLAM maps carry gravity), the structure's (the
        uprights' common direction and the decks' normal), or ``auto``: the input's unless the
        structure and the ground agree with each other and disagree with the input by more
        than ``params.agree_deg`` (see :mod:`scaffscan.detect._level_reference`).
    params : LevelParams, optional
        The thresholds of the frame estimate and of the masks; ``LevelParams()`` where
        ``None`` (the numbers in the Notes are its defaults).

    Returns
    -------
    Levelled
        ``cloud``: the thinned points in the local frame, with the input's fields and
        ``input_index`` (int64, the row of each point in the input cloud). The local frame has
        +z up (the ground's normal, or the uprights' mean direction where little ground is seen),
        z = 0 on the ground, x along the façade and +y away from the building wall, with the
        wall's face at y = 0 where a wall is seen (detectors downstream assume this
        axis-aligned façade). ``to_input`` maps local coordinates back to the input's frame
        exactly (float64; the yaw, tilt and offset are all in it). ``ground_z`` is the ground
        level at the scaffold in the local frame (0 by construction). Where no ground is seen
        (a scaffold on a roof, a scan cropped above the ground: the lowest large level is a
        deck, more than 0.3 m above the feet of the uprights), z = 0 is the lowest common base
        of the uprights (the lowest low end of their runs that another is within 10 cm of) and
        the ``ground`` mask is empty. ``masks`` holds boolean
        (n,) arrays over ``cloud``: ``ground`` (within a few noise widths of the ground surface,
        but for the feet of structure standing on it), ``wall`` (the building face and
        everything behind it, up to its other faces seen), ``noise`` (isolated specks),
        ``clutter`` (ground-standing objects lower than 2.5 m and away from the scaffold's
        footprint: material stacks, people) and
        ``scaffold`` (the rest: what detectors look at). ``level`` records the vertical
        chosen, the angles measured against the input's and why; ``ground_plane`` the ground
        in the local frame (sloped where the ground slopes under a plumb scaffold).

    Notes
    -----
    The frame is estimated on a sample (every k-th thinned point, at most 1M, on 5 cm voxels,
    coarser on big scans: at most 80k). The vertical is chosen among the dominant normals of planar
    patches near the input's three axes: the one along which long runs of linear structure
    (uprights) stand, off the large planes (scan lines on the ground or the wall are linear too).
    The upright evidence outranks plane size: where the candidate with the largest planes (the
    wall's normal, when no ground is seen) has under half the run length of another, the
    vertical is, among the candidates with at least half the most run length (the uprights; the
    ledgers along the façade run as long) and an extended plane across them, the one whose
    planes (the decks) have the largest area. A ground outranks the runs: a candidate whose
    dominant plane has (almost) nothing beyond one side of it (everything stands on the ground;
    decks have uprights below them, and on an L or a U the other runs stand past each wall's
    plane, their ledgers running as long as the uprights) is the vertical where it is the
    input's own axis, or where the runs' choice is not. It is signed so the large plane at its
    low end (the ground) is below most points; where that plane is not at the uprights' base
    (no ground), so that the uprights rise further below the lowest deck (a lift) than above
    the highest (the guardrails). It is then refined by a trimmed plane fit of the ground
    where there is one.
    The façade direction is the normal of the dominant vertical plane (the wall), refined by a
    line fit of the wall face, else the dominant horizontal direction of linear structure
    (ledgers); y points away from the wall, to the side holding more points within 1.5 m of
    its face along its seen extent (the run in front of it; the building behind is opaque),
    else to the side most points off the wall lie on (without a wall, the sign nearest the
    input's own axes is kept). The building's other faces seen (across the wall at its ends,
    or parallel to it behind) bound the wall mask, so a run standing along them is kept.

    Every mask threshold follows the scan: the ground and wall bands are a few times the noise
    of the fitted planes (at least 2 cm and 6 cm), and the noise and clutter rules group the rest
    into connected clusters of cubic cells whose edge (the linking distance) grows with the
    point spacing there (three times its 90th percentile nearest-neighbour distance, 10 to 30 cm). A
    cluster of fewer than 4 points is noise; a cluster is clutter only when it stands on the
    ground, stays below 2.5 m and lies mostly outside the footprint (widened by 0.5 m) of the
    tall clusters (the scaffold) or, when none is tall, of the largest one.

    Examples
    --------
    >>> from scaffscan.synth._testscene import small_site
    >>> from scaffscan.synth import scan_tls
    >>> lev = level_cloud(scan_tls(small_site(), angular_resolution_deg=0.5, rng=0))
    >>> sorted(lev.masks)
    ['clutter', 'ground', 'noise', 'scaffold', 'wall']
    """
    v = check_positive(voxel, name="voxel")
    if len(cloud) < 10:
        raise InvalidInputError(f"levelling needs at least 10 points; got {len(cloud)}")
    prm = check_params_type(params, LevelParams)
    if reference not in LEVEL_MODES:
        raise InvalidInputError(
            f"reference must be one of {', '.join(LEVEL_MODES)}; got {reference!r}"
        )
    if "input_index" in cloud:
        cloud = cloud.without_fields("input_index")
    gen = np.random.default_rng(rng)
    keep, origin, pts = _thin(cloud.xyz, v, prm)
    sample, coarse, cv = _frame_sample(pts, v, prm)
    feats = point_features(coarse, k=prm.neighbours)
    rot, g0, no_ground, record, plane, mids = _up_rotation(
        coarse, feats, sample, cv, gen.spawn(1)[0], reference, prm
    )
    rot1 = rot
    rot, s_loc, wall_y, wall_sigma = _facade_rotation(coarse, feats, sample, rot, g0, cv, prm)
    turn = rot @ rot1.T  # the yaw (and the wall's refinement) after the vertical
    if plane is not None:
        plane = Plane(turn @ plane.normal, plane.offset, plane.rms, plane.count)
    centre = (turn @ mids.mean(axis=0))[:2] if len(mids) else np.zeros(2)
    shift, g_rms, plane = _ground_shift(s_loc, g0, no_ground, wall_y, plane, centre, prm)
    p_loc = _rotate(pts, rot, shift)
    s_loc = s_loc + shift
    if plane is not None:
        n = plane.normal
        record = replace(
            record,
            ground_slope_along_deg=float(np.degrees(np.arctan2(-n[0], n[2]))),
            ground_slope_across_deg=float(np.degrees(np.arctan2(-n[1], n[2]))),
        )
    to_local = RigidTransform(rotation=rot, translation=shift - rot @ origin)
    to_input = to_local.inverse()

    faces = (
        []
        if wall_y is None
        else _other_faces(_rotate(coarse, rot, shift), _rotate(feats.normal, rot), prm, cv)
    )
    fields = {k: cloud[k][keep] for k in cloud.field_names}
    fields["input_index"] = keep.astype(np.int64)
    out = PointCloud(p_loc, fields, copy=False)
    masks = _masks(
        p_loc,
        s_loc,
        ground_rms=g_rms,
        wall_rms=wall_sigma if wall_y is not None else None,
        no_ground=no_ground,
        plane=None if plane is None else (plane.normal, plane.offset),
        faces=faces,
        gen=gen,
        prm=prm,
    )
    return Levelled(
        cloud=out,
        to_input=to_input,
        ground_z=0.0,
        masks=masks,
        level=record,
        ground_plane=None if plane is None else _plane_tuple(plane),
    )


def _plane_tuple(plane: Plane) -> tuple[float, float, float, float]:
    """``(nx, ny, nz, d)`` of a plane, Python floats."""
    nx, ny, nz = (float(v) for v in plane.normal)
    return nx, ny, nz, float(plane.offset)


# ---------------------------------------------------------------------------- steps


def _thin(
    xyz: FloatArray, voxel: float, prm: LevelParams
) -> tuple[IntArray, FloatArray, FloatArray]:
    """The rows kept (one per ``voxel``), the local origin (3,) and the kept points about it."""
    step0 = max(1, len(xyz) // prm.origin_sample)
    origin = np.floor(np.median(xyz[::step0], axis=0))
    keep = _voxel_first(xyz, voxel)
    return keep, origin, xyz[keep] - origin


def _frame_sample(
    pts: FloatArray, voxel: float, prm: LevelParams
) -> tuple[FloatArray, FloatArray, float]:
    """The sample (every k-th point, at most ``max_sample``), its coarse voxel thinning (at most
    ``max_coarse`` points) and the coarse voxel, metres."""
    step = max(1, -(-len(pts) // prm.max_sample))
    sample = pts[::step]
    cv = max(prm.coarse_voxel, voxel)
    coarse = sample[_voxel_first(sample, cv)]
    while len(coarse) > prm.max_coarse:
        cv *= prm.coarse_growth
        coarse = coarse[_voxel_first(coarse, cv)]
    return sample, coarse, cv


def _up_rotation(
    coarse: FloatArray,
    feats: Features,
    sample: FloatArray,
    cv: float,
    gen: np.random.Generator,
    reference: str,
    prm: LevelParams,
) -> tuple[FloatArray, float, bool, LevelRecord, Plane | None, FloatArray]:
    """The rotation (3, 3) that takes the chosen vertical to +z, the ground level in the first
    vertical's frame (or the uprights' base), whether no ground is seen, the record of the
    choice, the ground plane and the upright runs' mean points (k, 3) in the rotated frame."""
    up, base, plan = _find_vertical(coarse, feats, cv, prm)
    rot = _rotation_to_z(up)
    c_rot, c_norm = _rotate(coarse, rot), _rotate(feats.normal, rot)
    g0 = _ground_level(c_rot, c_norm, prm)
    # no ground: the lowest large level stands well above the uprights' feet (a deck), or it is
    # smaller than their plan (the tops of ledgers and stacks)
    no_ground = base is not None and (
        g0 > base + prm.no_ground or _ground_area(c_rot, c_norm, g0, cv, prm) < plan
    )
    if no_ground:
        assert base is not None
        g0 = base
    # gravity first: the input's axis nearest the data's vertical, against the structure and
    # the ground measured in the first vertical's frame
    k = int(np.argmax(np.abs(up)))
    axis = np.zeros(3)
    axis[k] = np.sign(up[k]) or 1.0
    f_rot = replace(feats, normal=c_norm, direction=_rotate(feats.direction, rot))
    measured = measure_verticals(
        c_rot,
        f_rot,
        _rotate(sample, rot),
        voxel=cv,
        base=base,
        no_ground=no_ground,
        gen=gen,
        prm=prm,
    )
    vertical, record = choose_vertical(measured, rot @ axis, reference, prm)
    turn = _rotation_to_z(vertical)
    plane = measured.ground
    if plane is not None:
        plane = Plane(turn @ plane.normal, plane.offset, plane.rms, plane.count)
    mids = _rotate(measured.mids, turn) if len(measured.mids) else np.zeros((0, 3))
    return turn @ rot, g0, no_ground, record, plane, mids


def _facade_rotation(
    coarse: FloatArray,
    feats: Features,
    sample: FloatArray,
    rot: FloatArray,
    g0: float,
    voxel: float,
    prm: LevelParams,
) -> tuple[FloatArray, FloatArray, float | None, float]:
    """``rot`` turned about z so the façade runs along +x: the rotation, the sample in it, the
    wall face's y (None: no wall) and its noise, metres."""
    c_rot = _rotate(coarse, rot)
    c_norm = _rotate(feats.normal, rot)
    c_dir = _rotate(feats.direction, rot)
    yaw, wall_y = _facade_yaw(c_rot, c_norm, c_dir, feats, prm, voxel)
    rot = _yaw_matrix(yaw) @ rot
    s_loc = _rotate(sample, rot)
    wall_sigma = 0.0
    if wall_y is not None:
        dyaw, wall_y, wall_sigma = _refine_wall(s_loc, wall_y, g0, prm)
        rot = _yaw_matrix(dyaw) @ rot
        s_loc = _rotate(sample, rot)
    return rot, s_loc, wall_y, wall_sigma


def _ground_shift(
    s_loc: FloatArray,
    g0: float,
    no_ground: bool,
    wall_y: float | None,
    plane: Plane | None,
    centre: FloatArray,
    prm: LevelParams,
) -> tuple[FloatArray, float, Plane | None]:
    """The shift (3,) that puts the ground at z = 0 (at ``centre``, the uprights' plan centre,
    where the ground slopes) and the wall at y = 0, the ground plane's rms and the plane after
    the shift (no ground: the uprights' base, no plane)."""
    if no_ground or plane is None:
        g_off, g_rms, n_ground = g0, 0.0, 0
        if not no_ground:  # no plane measured: the horizontal band at g0, as ever
            near = np.abs(s_loc[:, 2] - g0) < prm.ground_band
            _, g_off, g_rms, n_ground = _trimmed_plane(s_loc[near], prm)
        shift = np.array([0.0, 0.0, -g_off if n_ground >= 3 else -g0])
        out = None
    else:
        near = np.abs(s_loc @ plane.normal - plane.offset) < prm.ground_band
        normal, off, g_rms, n_ground = _trimmed_plane(
            s_loc[near], prm, start=(plane.normal, plane.offset)
        )
        if n_ground < 3:
            normal, off = plane.normal, plane.offset
        fitted = Plane(normal, off, g_rms, n_ground)
        z0 = float(fitted.height(centre[None, :])[0])
        shift = np.array([0.0, 0.0, -z0])
        out = Plane(normal, off - normal[2] * z0, g_rms, n_ground)
    if wall_y is not None:
        shift[1] = -wall_y
        if out is not None:
            out = Plane(out.normal, out.offset - out.normal[1] * wall_y, out.rms, out.count)
    return shift, g_rms, out
