"""Patrol helpers on simulated trajectories: waypoints every N seconds, arrival within the
radius, a replay that passes every goal in order."""

import numpy as np
import pytest

from scaffscan.bev import arrived, read_route, read_trajectory, record_waypoints, replay_route
from scaffscan.errors import InvalidInputError


def _loop(rng, *, speed=0.5, hz=10.0, laps=1.0, noise=0.02):
    """A robot walking round a 12 x 4 m rectangle at ``speed`` m/s, poses at ``hz``."""
    corners = np.array([[0, 0], [12, 0], [12, 4], [0, 4], [0, 0]], dtype=float)
    seg = np.diff(corners, axis=0)
    length = np.hypot(*seg.T)
    total = length.sum() * laps
    t = np.arange(0.0, total / speed, 1.0 / hz)
    s = (t * speed) % length.sum()
    edges = np.concatenate([[0], np.cumsum(length)])
    i = np.clip(np.searchsorted(edges, s, side="right") - 1, 0, 3)
    xy = corners[i] + seg[i] * ((s - edges[i]) / length[i])[:, None]
    xyz = np.column_stack([xy, np.zeros(len(t))]) + rng.normal(0, noise, (len(t), 3))
    return t, xyz


def test_waypoints_are_kept_every_n_seconds():
    rng = np.random.default_rng(41)
    t, xyz = _loop(rng)
    wps = record_waypoints(t, xyz, every=4.0)
    step = np.hypot(*np.diff(wps[:, :2], axis=0).T)
    # 4 s at 0.5 m/s is 2 m along the path (less across a corner), the last one shorter
    assert np.all(step[:-1] <= 2.0 + 0.1)
    assert np.median(step[:-1]) == pytest.approx(2.0, abs=0.1)
    assert len(wps) == int(np.floor(t[-1] / 4.0)) + 1 + (t[-1] % 4.0 > 0)


def test_a_replay_passes_every_goal_in_order():
    rng = np.random.default_rng(42)
    t, xyz = _loop(rng)
    wps = record_waypoints(t, xyz, every=4.0)
    _, again = _loop(np.random.default_rng(43), noise=0.1)  # the patrol walks it less exactly
    goals = [i for i, _ in replay_route(wps, again, radius=0.6)]
    assert goals[-1] == len(wps)  # done
    assert np.all(np.diff(goals) >= 0)
    assert set(range(1, len(wps) + 1)) <= set(goals)


def test_a_robot_that_stops_short_keeps_its_goal():
    wps = np.array([[0, 0, 0], [5, 0, 0]], dtype=float)
    path = np.column_stack([np.linspace(0, 4.3, 50), np.zeros(50), np.zeros(50)])
    goals = [i for i, _ in replay_route(wps, path, radius=0.6)]
    assert goals[-1] == 1  # 0.7 m short of the second waypoint: not arrived
    assert arrived([4.5, 0.3, 9.0], [5, 0, 0], radius=0.6)  # plan distance: height ignored


def test_trajectories_read_from_tum_and_csv(tmp_path):
    rng = np.random.default_rng(44)
    t, xyz = _loop(rng, laps=0.2)
    tum = tmp_path / "traj.txt"
    tum.write_text(
        "# t x y z qx qy qz qw\n"
        + "".join(f"{a} {x} {y} {z} 0 0 0 1\n" for a, (x, y, z) in zip(t, xyz, strict=True))
    )
    csv = tmp_path / "traj.csv"
    csv.write_text(
        "timestamp,x,y,z\n"
        + "".join(f"{a},{x},{y},{z}\n" for a, (x, y, z) in zip(t, xyz, strict=True))
    )
    for path in (tum, csv):
        tt, pp = read_trajectory(path)
        assert np.allclose(tt, t)
        assert np.allclose(pp, xyz)


def test_bad_trajectories_and_routes_are_refused(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("a,b,c\n1,2,3\n")
    with pytest.raises(InvalidInputError, match="header"):
        read_trajectory(bad)
    back = tmp_path / "back.txt"
    back.write_text("1 0 0 0\n0 1 1 1\n")
    with pytest.raises(InvalidInputError, match="increase"):
        read_trajectory(back)
    with pytest.raises(InvalidInputError, match="x,y,z"):
        read_route(bad)
