"""The wall mask: the wall is where its face is seen, and goes on behind a sheet in front of it."""

import numpy as np
import pytest

from scaffscan.detect._level_masks import _behind_face

WALL_TOL = 0.05  # metres either side of the wall's plane y = 0
GROUND_TOL = 0.1  # the ground band, metres


def _wall(rng, x0, x1, z0, z1, n):
    """``n`` points on the wall's face (y about 0) over x0..x1 and heights z0..z1."""
    x = rng.uniform(x0, x1, n)
    z = rng.uniform(z0, z1, n)
    y = rng.normal(0.0, 0.005, n)
    return np.column_stack([x, y, z])


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_wall_above_a_sheet_is_wall_and_a_run_past_its_end_is_not(seed):
    rng = np.random.default_rng(seed)
    # a 12 m wall, 7.5 m tall, seen whole except between x 3 and 8, where a sheet in front of
    # it hides it below 5.2 m; past x 12 a run round the building's corner crosses the plane
    # behind it (y < 0) at a few heights only
    full = np.vstack([_wall(rng, 0, 3, 0, 7.5, 6000), _wall(rng, 8, 12, 0, 7.5, 8000)])
    above = _wall(rng, 3, 8, 5.2, 7.5, 3000)
    tubes = []
    for x in (13.0, 15.0):
        for zt in (2.0, 4.0):
            k = 80
            tubes.append(
                np.column_stack([np.full(k, x), rng.uniform(-3, 0, k), rng.normal(zt, 0.02, k)])
            )
    run = np.vstack(tubes)
    p = np.vstack([full, above, run])
    mask = _behind_face(p, p[:, 2], WALL_TOL, GROUND_TOL)
    n_full, n_above = len(full), len(above)
    assert mask[:n_full].mean() > 0.99
    assert mask[n_full : n_full + n_above].mean() > 0.99  # the wall above the sheet
    assert not mask[n_full + n_above :].any()  # the run past the wall's end


def test_a_wall_seen_nowhere_in_a_long_gap_ends_there():
    rng = np.random.default_rng(3)
    # two stretches of face with 4 m between them where nothing is on the plane at all but a
    # few tube crossings: the gap is not wall (two buildings, or a run between them)
    a = _wall(rng, 0, 4, 0, 7.5, 6000)
    b = _wall(rng, 8, 12, 0, 7.5, 6000)
    k = 60
    cross = np.column_stack([np.full(k, 6.0), rng.uniform(-2, 0, k), rng.normal(3.0, 0.02, k)])
    p = np.vstack([a, b, cross])
    mask = _behind_face(p, p[:, 2], WALL_TOL, GROUND_TOL)
    assert mask[: len(a) + len(b)].mean() > 0.99
    assert not mask[len(a) + len(b) :].any()


def _face(rng, n, along, across, normal, z1=6.0):
    """``n`` points of a vertical face: ``along(t)`` and ``across`` give x, y; its normal."""
    t = rng.uniform(0.0, 1.0, n)
    xy = along(t) + rng.normal(0.0, 0.005, (n, 2)) * np.abs(across)
    pts = np.column_stack([xy, rng.uniform(0.2, z1, n)])
    return pts, np.tile(normal, (n, 1))


def test_a_run_behind_the_wall_along_the_far_face_stays_scaffold():
    from scaffscan.detect import LevelParams
    from scaffscan.detect._level_facade import _other_faces

    rng = np.random.default_rng(4)
    # a building 6 m deep seen from its side face (the wall, y = 0, x 0..6): its front face
    # across it at x = 6, its far face parallel at y = -6, a run along the far face beyond
    # it (y -7.3..-6.3) and a sheet in front of the wall (y = 1.3), neither a face
    wall, nw = _face(rng, 3000, lambda t: np.c_[6 * t, 0 * t], np.r_[0, 1], [0.0, 1.0, 0.0])
    front, nf = _face(rng, 3000, lambda t: np.c_[6 + 0 * t, -6 * t], np.r_[1, 0], [1.0, 0, 0])
    far, nb = _face(rng, 3000, lambda t: np.c_[6 * t, -6 + 0 * t], np.r_[0, 1], [0.0, -1.0, 0])
    sheet, ns = _face(rng, 1500, lambda t: np.c_[6 * t, 1.3 + 0 * t], np.r_[0, 1], [0, 1.0, 0])
    k = 400
    run = np.column_stack(
        [rng.uniform(0.5, 5.5, k), rng.choice([-6.3, -7.3], k), rng.uniform(0.5, 4, k)]
    )
    p = np.vstack([wall, front, far, sheet, run])
    normal = np.vstack([nw, nf, nb, ns, np.tile([0.0, 0.0, 1.0], (k, 1))])
    faces = _other_faces(p, normal, LevelParams(), 0.05)
    got = sorted((tuple(np.round(n2, 2)), round(d, 1)) for n2, d in faces)
    assert got == [((0.0, -1.0), 6.0), ((1.0, 0.0), 6.0)]
    mask = _behind_face(p, p[:, 2], WALL_TOL, GROUND_TOL)
    for n2, d in faces:
        mask &= p[:, :2] @ n2 < d + WALL_TOL
    n_wall = len(wall) + len(front) + len(far)
    assert mask[:n_wall].mean() > 0.99  # every face of the building
    assert not mask[n_wall:].any()  # the sheet in front, the run behind the far face
